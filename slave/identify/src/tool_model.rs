//! A trained tool-compensation model as one value, and its versioned JSON file
//! ([`ModelFile`], `format` [`MODEL_FORMAT`]): what `teleop-slave identify` writes for the
//! compensation methods and what `teleop-slave run` loads to compensate the sensor online.
//!
//! Every model here answers the same question — the wrench the tool alone puts on the
//! sensor (sensor frame, offsets included) in a given motion — so the online compensator
//! treats them alike ([`ToolModel::predict_load`]). Seed 002's NARX estimator answers
//! another question (a force from other signals) and is not a [`ToolModel`]: it has its own
//! type and file ([`crate::force_estimator`]), and [`ModelFile::load`] refuses its file by
//! name.

use nalgebra::{UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};
use teleop_hw::SensorWrench;

use crate::cf::{self, Eq4Params};
use crate::inertial::{InertialModel, MotionState};
use crate::{ann::AnnModel, dnn::DnnModel, ls::LsModel};

mod file;

pub use crate::model_file::ModelFileError;
pub use file::{ModelFile, MODEL_FORMAT, MODEL_VERSION};

/// Which frame the orientation a model takes is of.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum OrientationFrame {
    /// The robot flange in the base frame (`R_BF`): seed 000's θ₁, θ₂ and Euler angles.
    Flange,
    /// The sensor frame in the base frame (`R_BS = R_BF R_FS`): seeds 001 and 003.
    Sensor,
}

/// Seed 000 eq. 4 with the gravity it was fitted under.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CfModel {
    /// The fitted parameters.
    pub params: Eq4Params,
    /// Gravity in the base frame (m/s²).
    pub gravity_m_s2: [f64; 3],
}

/// One trained tool-compensation model of any method.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "method", content = "parameters", rename_all = "kebab-case")]
pub enum ToolModel {
    /// Seed 000 eq. 4 curve fit (force only).
    Cf(CfModel),
    /// Seed 000 eq. 6 network (force only).
    Ann(AnnModel),
    /// Seed 001 least squares, full wrench by eq. 15.
    Ls(LsModel),
    /// Seed 003's model-based inertial baseline.
    Inertial(InertialModel),
    /// Seed 003's 6D network.
    Dnn(DnnModel),
}

/// The tool's load on the sensor predicted by a model (sensor frame, offsets included).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ToolLoad {
    /// Force (N).
    pub force: Vector3<f64>,
    /// Torque (N·m), when the model predicts it (`cf` and `ann` do not).
    pub torque: Option<Vector3<f64>>,
}

impl ToolLoad {
    /// The load as a sensor-frame wrench, a torque the model does not predict as zero
    /// (so that subtracting it leaves the measured torque uncompensated).
    pub fn wrench(&self) -> SensorWrench {
        SensorWrench::new(self.force, self.torque.unwrap_or_else(Vector3::zeros))
    }
}

impl From<SensorWrench> for ToolLoad {
    fn from(w: SensorWrench) -> Self {
        Self {
            force: w.force,
            torque: Some(w.torque),
        }
    }
}

impl ToolModel {
    /// The method's command-line name.
    pub fn method(&self) -> &'static str {
        match self {
            ToolModel::Cf(_) => "cf",
            ToolModel::Ann(_) => "ann",
            ToolModel::Ls(_) => "ls",
            ToolModel::Inertial(_) => "inertial",
            ToolModel::Dnn(_) => "dnn",
        }
    }

    /// Whether the model uses the angular velocity and the accelerations of the state.
    pub fn needs_motion(&self) -> bool {
        matches!(self, ToolModel::Inertial(_) | ToolModel::Dnn(_))
    }

    /// The wrench the tool puts on the sensor in `state` (its orientation in the frame the
    /// model was trained in), with seed 001's instrument at `insertion_m` (`None`: where it
    /// was during the identification). Allocates nothing.
    pub fn predict_load(&self, state: &MotionState, insertion_m: Option<f64>) -> ToolLoad {
        let q: &UnitQuaternion<f64> = &state.orientation;
        match self {
            ToolModel::Cf(m) => {
                let g = Vector3::from(m.gravity_m_s2);
                let a = cf::angles(q, &g);
                ToolLoad {
                    force: cf::force(&m.params, g.norm(), &a).into(),
                    torque: None,
                }
            }
            ToolModel::Ann(m) => ToolLoad {
                force: m.predict_one(q).into(),
                torque: None,
            },
            ToolModel::Ls(m) => m
                .predict(q, insertion_m.unwrap_or(m.reference_insertion_m))
                .into(),
            ToolModel::Inertial(m) => m.predict(state).into(),
            ToolModel::Dnn(m) => {
                let w = m.predict(state);
                ToolLoad {
                    force: Vector3::new(w[0], w[1], w[2]),
                    torque: Some(Vector3::new(w[3], w[4], w[5])),
                }
            }
        }
    }
}

#[cfg(test)]
mod tests;
