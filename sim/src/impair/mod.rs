//! The link impairment engine: what a network does to the samples between the two sites,
//! modelled on `tc netem` (which this machine's kernel lacks), pure and seeded.
//!
//! - [`config::DirectionConfig`]: one direction's impairments, from TOML: constant delay
//!   plus jitter (uniform, normal, Pareto, Pareto-normal; correlated between consecutive
//!   samples as netem correlates them), whether jitter may reorder, loss, duplication,
//!   corruption (a flipped bit, so the codec's checksum refusal is exercised), a rate
//!   limit with a bounded queue, and scheduled outages (partitions).
//! - [`loss_config::LossConfig`] and [`loss::Loss`]: netem's loss models — Bernoulli with
//!   its optional correlation (`loss random p ρ`), Gilbert–Elliott (`loss gemodel`) and
//!   the 4-state Markov model of Salsano et al. (`loss state p13 p31 p32 p23 p14`,
//!   [`four_state`], with its stationary loss rate and mean burst length).
//! - [`profile`]: time-varying impairments, `[[link.<direction>.profile]]` segments that
//!   change the values from their `at_s` on, at once or ramping linearly over `ramp_s`, and
//!   may cut the link (`outage_s`); evaluated at each sample's arrival time.
//! - [`stream`]: per-stream overrides, `[link.<direction>.control]` and `.status`, resolved
//!   by [`DirectionConfig::for_stream`].
//! - [`check`]: the validation of `[link]` ([`LinkSection::check`]), and [`locate`]: the
//!   error at the line of the key at fault, arrays of tables included.
//! - [`engine::Impairment`]: takes each sample with its arrival time and schedules what
//!   leaves and when; the caller passes every time in, so the same seed gives the same
//!   schedule on the virtual clock and on the real one.
//! - [`link::ImpairedLink`]: a [`teleop_shared::transport::SiteLink`] decorator that puts
//!   the engine on a site's incoming streams, each with its stream's configuration, with
//!   no change to the site.

pub mod check;
pub mod config;
pub mod engine;
pub mod four_state;
pub mod jitter;
pub mod link;
pub mod locate;
pub mod loss;
pub mod loss_config;
pub mod profile;
pub mod stream;

pub use config::{DirectionConfig, JitterConfig, JitterPatch, LinkSection, LossConfig, Outage};
pub use engine::{Counts, Impairment};
pub use link::ImpairedLink;
pub use locate::invalid;
pub use profile::{Params, Schedule, Segment};
pub use stream::StreamOverride;
