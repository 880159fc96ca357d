//! # teleop-slave — the slave (robot) site
//!
//! - [`core::SlaveCore`]: the pure control core. Given the newest command, the robot's
//!   measured tool state and the time, it returns the tool target: the master's motion
//!   mapped into the robot's workspace (re-indexed on every engagement, so the robot never
//!   jumps), limited in speed and to the workspace box, or the held pose when the command
//!   stream is stale, the master is lost or the clutch is released. No I/O, no clock.
//! - [`site::SlaveSite`]: the thin glue that reads the robot and its force sensor, drains
//!   the link, steps the core, commands the robot and publishes feedback and status.
//! - [`compensation::Compensator`]: the pure online tool compensation: raw reading and
//!   flange pose → interaction wrench in the base frame, by a trained [`tool_model`].
//! - [`config`]: the `slave.toml` schema and its validation; [`setup`]: the hardware and
//!   compensator it describes, with the files it names read at start-up.
//! - [`offline`]: the offline tools (data-set loading, SVD sensor calibration, the
//!   `identify` command's training, scoring and tables).
//! - [`identify`]: the tool-identification methods of the seeds (pure numerics).
//! - [`tool_model`]: a trained model of any method and its versioned JSON file.

pub mod compensation;
pub mod config;
pub mod core;
pub mod identify;
pub mod offline;
pub mod setup;
pub mod site;
pub mod tool_model;

#[cfg(test)]
mod core_tests;
