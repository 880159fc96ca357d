//! `teleop-sim link`: the impairment engine between two real sites, in real time, over
//! real Zenoh.
//!
//! One process opens one Zenoh session, subscribes to the keys each site publishes and
//! republishes every sample on the keys the other site subscribes to, through an
//! [`Impairment`](crate::impair::Impairment) per direction and per stream (control and
//! status). The sites run unchanged: only their `[keys]` differ (`config/master-via-link.toml`
//! and `config/slave-via-link.toml` against `config/link.toml`).
//!
//! - [`config`]: `link.toml` (`[zenoh]`, `[keys]`, `seed`, `[master_to_slave]` and
//!   `[slave_to_master]` with the schema of a session's `[link.*]`, profiles and
//!   per-stream overrides included: each stream's engine gets
//!   [`DirectionConfig::for_stream`](crate::impair::DirectionConfig::for_stream)).
//! - [`keys`]: which key is bridged to which, and the `[keys]` each site needs.
//! - [`schedule`]: pure; a direction's two engines and the samples waiting for their
//!   release time. Each offered sample is scheduled at once (the engine decides its fate
//!   and release time on arrival, as netem does), so the timer knows when to wake.
//! - [`timer`]: one thread per direction that sleeps until the next release less a spin
//!   window (`spin_us`, 200 µs), spins the rest on the injected clock, and republishes.
//! - [`stats`]: what the timer threads measured (delay from arrival to republication, the
//!   delay the engine scheduled, how late the timer was, in `stats::Histogram::fine`
//!   histograms, a few µs at 20 ms), handed to the
//!   reporter under a short lock; [`report`]: the live line and the final report.
//! - [`liveliness`]: the proxy liveliness tokens (below); [`bridge`]: the Zenoh
//!   subscribers and publishers; [`process`]: the whole run.
//!
//! # Liveliness across the link
//!
//! A site watches the other's liveliness token; through the link it watches a token the
//! link declares **on behalf of** the other site (`keys.*_alive.to`). The link declares
//! the master's proxy token while it sees the master's real token *and* the master →
//! slave direction is not in an outage that has lasted `lease_ms` or longer
//! ([`Impairment::lease_expired`](crate::impair::Impairment::lease_expired) of the
//! direction's control stream: its `outages` and profile cuts); the slave's likewise with
//! the slave → master direction. So a site that leaves (closed session, or
//! its Zenoh lease expiring after it died) is seen as lost on the other side, and a
//! partition in the link is seen by both sites as a lost peer after `lease_ms` — and,
//! earlier, through staleness, within their watchdog times, since no sample passes. When
//! the outage ends the token is declared again. The token is not delayed: presence is a
//! session property, not a sample. Token changes are listed in the summary.

pub mod bridge;
pub mod config;
pub mod error;
pub mod keys;
pub mod liveliness;
pub mod process;
pub mod report;
pub mod schedule;
pub mod stats;
pub mod timer;

pub use config::LinkConfig;
pub use error::LinkError;
pub use process::{run, RunOptions};
pub use report::LinkSummary;

/// One direction of the link.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Direction {
    /// Commands, the master's status and the master's presence.
    MasterToSlave,
    /// Feedback, the slave's status and the slave's presence.
    SlaveToMaster,
}

impl Direction {
    /// Both directions.
    pub const BOTH: [Direction; 2] = [Direction::MasterToSlave, Direction::SlaveToMaster];

    /// Its name in reports.
    pub fn label(self) -> &'static str {
        match self {
            Direction::MasterToSlave => "master→slave",
            Direction::SlaveToMaster => "slave→master",
        }
    }

    /// Its table in `link.toml` and its field in the summary.
    pub fn table(self) -> &'static str {
        match self {
            Direction::MasterToSlave => "master_to_slave",
            Direction::SlaveToMaster => "slave_to_master",
        }
    }

    /// Short name of its threads.
    pub fn short(self) -> &'static str {
        match self {
            Direction::MasterToSlave => "m2s",
            Direction::SlaveToMaster => "s2m",
        }
    }
}
