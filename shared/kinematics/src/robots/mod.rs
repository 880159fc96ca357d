//! The published robots, each with its sources in its module doc, and the catalogue that
//! names them in configuration files.
//!
//! - [`lwr4::lwr4_plus`]: KUKA LWR4+, standard D-H (seed 000's slave).
//! - [`panda::panda`]: Franka Emika Panda, modified D-H (Franka's documentation).
//! - [`mc2e::Mc2e`]: the MC²E RCM robot of seed 001 (Table III and eqs. 1–5), with its own
//!   closed-form forward kinematics, Jacobian and singularity test.
//! - [`rcm_arm::rcm4_arm`]: a generic 4-DoF RCM arm standing in for seed 002's, which
//!   publishes no parameters.
//! - [`catalog::RobotModel`]: the robot a configuration file names (`kind = "panda"`, …),
//!   or a chain given in full.
//!
//! Values a source does not give are marked as assumptions in the robot's module doc.

pub mod catalog;
pub mod lwr4;
pub mod mc2e;
pub mod panda;
pub mod rcm_arm;

pub use catalog::RobotModel;
pub use lwr4::{lwr4_home, lwr4_plus};
pub use mc2e::{Mc2e, Mc2eSingularity};
pub use panda::{panda, panda_ready};
pub use rcm_arm::{rcm4_arm, rcm4_home};
