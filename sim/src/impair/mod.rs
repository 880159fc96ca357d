//! The link impairment engine: what a network does to the samples between the two sites,
//! modelled on `tc netem` (which this machine's kernel lacks), pure and seeded.
//!
//! - [`config::DirectionConfig`]: one direction's impairments, from TOML: constant delay
//!   plus jitter (uniform, normal, Pareto, Pareto-normal; correlated between consecutive
//!   samples as netem correlates them), whether jitter may reorder, loss (Bernoulli or
//!   Gilbert–Elliott), duplication, corruption (a flipped bit, so the codec's checksum
//!   refusal is exercised), a rate limit with a bounded queue, and scheduled outages
//!   (partitions).
//! - [`engine::Impairment`]: takes each sample with its arrival time and schedules what
//!   leaves and when; the caller passes every time in, so the same seed gives the same
//!   schedule on the virtual clock and on the real one.
//! - [`link::ImpairedLink`]: a [`teleop_shared::transport::SiteLink`] decorator that puts
//!   the engine on a site's incoming streams, with no change to the site.
//!
//! Not built yet (the rest of the degraded-link issue): the four-state loss model,
//! time-varying profiles, and the `teleop-sim link` process.

pub mod config;
pub mod engine;
pub mod jitter;
pub mod link;
pub mod loss;

pub use config::{DirectionConfig, JitterConfig, LinkSection, LossConfig, Outage};
pub use engine::{Counts, Impairment};
pub use link::ImpairedLink;
