//! The force/torque sensor and the tool mounted on it.
//!
//! # Contract
//!
//! - **What it reports.** [`ForceTorqueSensor::read`] returns the raw wrench the tool exerts
//!   on the sensor, in the sensor frame S, torque about the sensor origin, in N and N·m: a
//!   static tool reads its weight, `f = m g_S` and `τ = c × m g_S`. Nothing is compensated;
//!   removing the tool and rotating to the base frame is the slave's work.
//! - **Frames.** Base B, with gravity 9.81 m/s² along −z_B by default
//!   ([`FtSensorConfig::gravity_m_s2`]); flange F from the robot ([`ReadingInputs`]); sensor
//!   `R_FS = R_mis · Rz(−d)`, `R_mis` the sensor's mounting misalignment
//!   ([`SensorParams::misalignment_rpy_rad`], what an SVD calibration finds together with
//!   d) and d seed 000's installation deviation ([`ToolParams::installation_deviation_rad`]),
//!   which makes the model reduce to seed 000 eq. 4 when `R_mis = I` ([`eq4`]).
//! - **Effects**, summed in this order: (a) gravity through the true centre of mass (seed 001
//!   eq. 15 form), (b) the tool's inertia by Newton–Euler, (c) the tip interaction moved to S
//!   ([`dynamics`]), (d) offsets with a slow drift ([`drift`]), (e) a smooth
//!   orientation-dependent disturbance eq. 4 does not model ([`disturbance`]), (f) white
//!   Gaussian noise; then saturation at ±range and quantisation to whole counts
//!   ([`digitise`]), at ATI Nano43 figures by default ([`params`]).
//! - **Truth.** [`FtModel`] is the pure model: [`FtModel::parts`] gives (a)–(e) separately,
//!   [`FtModel::noiseless`] their sum, [`FtModel::reading`] the full reading for a given
//!   noise sample. [`ForceTorqueSensor::read_noiseless`] is the truth at a time, and
//!   [`FtSensorConfig`] serialised as JSON is the ground truth of a data set.
//! - **Time and determinism.** Time is passed in. The drift advances in fixed sub-steps on
//!   its own `ChaCha8Rng` stream, the noise is drawn per reading from another, both from
//!   [`FtSensorConfig::seed`]: the same seed and calls give the same readings, and the drift
//!   at a time does not depend on how often the sensor was read.
//! - **Hardware seam.** [`MountedSensor`] implements [`teleop_hw::WrenchSensor`] for
//!   a sensor carried by anything that gives its flange state ([`FlangeMotion`], or a
//!   closure `FnMut(u64) -> ReadingInputs`); a robot plant can also hold a
//!   [`ForceTorqueSensor`] and call [`ForceTorqueSensor::read`] itself.

pub mod config;
pub mod digitise;
pub mod disturbance;
pub mod drift;
pub mod dynamics;
pub mod eq4;
pub mod ft_sensor;
pub mod model;
pub mod params;
pub mod tool;

pub use config::FtSensorConfig;
pub use ft_sensor::{FlangeMotion, ForceTorqueSensor, MountedSensor};
pub use model::{FtModel, ReadingInputs, WrenchParts};
pub use params::{DisturbanceParams, DriftParams, SensorParams};
pub use tool::{InstrumentParams, ToolParams};
