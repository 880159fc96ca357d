//! # teleop-sim — the simulator
//!
//! [`session`] runs a complete teleoperation session in one process: the same master and
//! slave sites that `teleop-master run` and `teleop-slave run` drive, with the simulated
//! device and robot of [`teleop_plants`], joined by an in-process link and stepped on a
//! virtual clock. It is deterministic (the same scenario gives the same bytes) and runs
//! much faster than real time. [`scenario`] is its configuration file; [`metrics`] the
//! figures it computes from the run.
//!
//! [`impair`] is the link impairment engine (delay, jitter, loss, duplication, corruption,
//! outages) and the `SiteLink` decorator that puts it between the sites; a scenario's
//! `[link]` section runs any session degraded.
//!
//! [`dataset`] generates the data sets shaped like the seed papers' experiments
//! (`teleop-sim dataset <kind>`), with the true parameters of the simulated hardware
//! written beside each, so that identification and calibration can be scored.

pub mod dataset;
pub mod impair;
pub mod metrics;
pub mod scenario;
pub mod session;
