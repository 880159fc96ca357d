//! # teleop-sim — the simulator
//!
//! [`session`] runs a complete teleoperation session in one process: the same master and
//! slave sites that `teleop-master run` and `teleop-slave run` drive, with the simulated
//! device and robot of [`teleop_plants`], joined by an in-process link and stepped on a
//! virtual clock. It is deterministic (the same scenario gives the same bytes) and runs
//! much faster than real time. [`scenario`] is its configuration file; [`metrics`] the
//! figures it computes from the run; [`contact_metrics`] the figures of contact stability
//! (chattering, peak force, sustained oscillation) from a run's per-tick series.
//!
//! [`impair`] is the link impairment engine (delay, jitter, loss, duplication, corruption,
//! outages) and the `SiteLink` decorator that puts it between the sites; a scenario's
//! `[link]` section runs any session degraded. [`link_process`] is `teleop-sim link`: the
//! same engine between a real master and a real slave, in real time over Zenoh.
//!
//! [`dataset`] generates the data sets shaped like the seed papers' experiments
//! (`teleop-sim dataset <kind>`), with the true parameters of the simulated hardware
//! written beside each, so that identification and calibration can be scored.

pub mod contact_metrics;
pub mod dataset;
pub mod experiment;
pub mod impair;
pub mod link_process;
pub mod metrics;
pub mod scenario;
pub mod session;
