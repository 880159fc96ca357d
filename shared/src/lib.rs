//! # teleop-shared — what both sites speak
//!
//! The master site and the slave site share exactly this crate and nothing else of each
//! other. It holds:
//!
//! - [`msg`]: the wire messages, plain data in files named by direction
//!   (`master_to_slave`, `slave_to_master`, `status`), and [`msg::codec`], the one
//!   versioned encode/decode pair. Decoding never panics: a short, garbled, wrong-version,
//!   trailing-byte or non-finite payload is an [`error::CodecError`].
//! - [`time`]: the injected clock. Nothing in a control core reads the wall clock; a
//!   [`time::RealClock`] drives the real-time processes and a [`time::VirtualClock`]
//!   drives the deterministic simulation.
//! - [`config`]: TOML loading with errors that name the file, line and key, and the Zenoh
//!   and key-expression sections both sites use.
//! - [`transport`]: the [`transport::SiteLink`] trait a site's loop talks through, with a
//!   real Zenoh implementation and an in-process one for the embedded session.
//! - [`stats`]: pure accounting of what the link did (sequence gaps, reordering, round
//!   trip, one-way delay with an estimated clock offset) and of how the loop kept time.
//! - [`safety`]: the staleness watchdog both sites wrap their inputs in.
//! - [`hw`]: the hardware seam, re-exported from the `teleop-hw` crate (no Zenoh there,
//!   so a driver crate builds without this one).
//! - [`site_io`]: the I/O half of a site (drain, stamp, publish, count), and [`report`],
//!   the report lines and JSON summaries both sites print.
//! - [`passivity`]: the time-domain passivity observers and controllers of both ports of
//!   the channel, pure, and the energies the messages carry for them.
//! - [`runner`]: the fixed-rate real-time loop thread that drives a site.

pub mod cli;
pub mod config;
pub mod error;
pub mod math;
pub mod msg;
pub mod passivity;
pub mod report;
pub mod runner;
pub mod safety;
pub mod site_io;
pub mod stats;
pub mod time;
pub mod transport;

pub use error::{CodecError, ConfigError, TransportError};
/// The hardware seam (the `teleop-hw` crate), re-exported for the sites.
pub use teleop_hw as hw;
