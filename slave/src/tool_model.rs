//! A trained tool model as one value, and its versioned JSON file: what `teleop-slave
//! identify` writes and what `teleop-slave run` loads to compensate the sensor online.
//!
//! Every compensation model answers the same question — the wrench the tool alone puts on
//! the sensor (sensor frame, offsets included) in a given motion — so the online
//! compensator treats them alike ([`ToolModel::predict_load`]). The NARX estimator answers
//! another question (the needle–tissue force from the needle motor's state) and is stored
//! here too, but it is not a tool compensation model.

use std::path::{Path, PathBuf};

use nalgebra::{UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use crate::identify::cf::{self, Eq4Params};
use crate::identify::inertial::{InertialModel, MotionState};
use crate::identify::{ann::AnnModel, dnn::DnnModel, ls::LsModel, narx::NarxModel};

/// The `format` field of a model file.
pub const MODEL_FORMAT: &str = "teleop-tool-model";
/// The version of the model file this build writes and reads.
pub const MODEL_VERSION: u32 = 1;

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

/// One trained model of any method.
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
    /// Seed 002's NARX needle-force estimator (not a tool compensation model).
    Narx(NarxModel),
}

/// The tool's load on the sensor predicted by a model (sensor frame, offsets included).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ToolLoad {
    /// Force (N).
    pub force: Vector3<f64>,
    /// Torque (N·m), when the model predicts it (`cf` and `ann` do not).
    pub torque: Option<Vector3<f64>>,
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
            ToolModel::Narx(_) => "narx",
        }
    }

    /// Whether the model uses the angular velocity and the accelerations of the state.
    pub fn needs_motion(&self) -> bool {
        matches!(self, ToolModel::Inertial(_) | ToolModel::Dnn(_))
    }

    /// The wrench the tool puts on the sensor in `state` (its orientation in the frame the
    /// model was trained in), with seed 001's instrument at `insertion_m` (`None`: where it
    /// was during the identification); `None` for the NARX estimator, which does not model
    /// the tool. Allocates nothing.
    pub fn predict_load(&self, state: &MotionState, insertion_m: Option<f64>) -> Option<ToolLoad> {
        let q: &UnitQuaternion<f64> = &state.orientation;
        let load = match self {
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
            ToolModel::Ls(m) => full(m.predict(q, insertion_m.unwrap_or(m.reference_insertion_m))),
            ToolModel::Inertial(m) => full(m.predict(state)),
            ToolModel::Dnn(m) => {
                let w = m.predict(state);
                ToolLoad {
                    force: Vector3::new(w[0], w[1], w[2]),
                    torque: Some(Vector3::new(w[3], w[4], w[5])),
                }
            }
            ToolModel::Narx(_) => return None,
        };
        Some(load)
    }
}

fn full(w: teleop_shared::hw::WrenchReading) -> ToolLoad {
    ToolLoad {
        force: w.force,
        torque: Some(w.torque),
    }
}

/// A model file: the model with what it was trained on and how its inputs are read.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelFile {
    /// Always [`MODEL_FORMAT`].
    pub format: String,
    /// [`MODEL_VERSION`] when written by this build.
    pub version: u32,
    /// The program that wrote it.
    pub written_by: String,
    /// The training data file.
    pub trained_on: PathBuf,
    /// Training rows used.
    pub train_rows: usize,
    /// The frame of the orientation the model takes.
    pub orientation: OrientationFrame,
    /// The sensor frame in the flange frame (`qw, qx, qy, qz`) the training data's flange
    /// orientations were turned into sensor orientations with, if any.
    pub sensor_in_flange: Option<[f64; 4]>,
    /// The model: `{"method": …, "parameters": …}`.
    pub model: ToolModel,
}

/// Why a model file cannot be read or written.
#[derive(Debug, thiserror::Error)]
pub enum ModelFileError {
    /// The file could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// File named.
        path: PathBuf,
        /// Underlying error.
        source: std::io::Error,
    },
    /// The file is not valid JSON, or a field is missing or wrong.
    #[error("{}:{line}:{column}: {reason}", path.display())]
    Parse {
        /// File named.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// What the parser said.
        reason: String,
    },
    /// The file is another kind of file, or a version this build does not read.
    #[error("{}: {reason}", path.display())]
    Incompatible {
        /// File named.
        path: PathBuf,
        /// Why.
        reason: String,
    },
}

impl ModelFile {
    /// A file for `model` written by this build.
    pub fn new(model: ToolModel, trained_on: &Path, train_rows: usize) -> Self {
        Self {
            format: MODEL_FORMAT.into(),
            version: MODEL_VERSION,
            written_by: format!("teleop-slave {}", env!("CARGO_PKG_VERSION")),
            trained_on: trained_on.to_path_buf(),
            train_rows,
            orientation: OrientationFrame::Flange,
            sensor_in_flange: None,
            model,
        }
    }

    /// Reads and checks a model file.
    pub fn load(path: &Path) -> Result<Self, ModelFileError> {
        let text = std::fs::read_to_string(path).map_err(|source| ModelFileError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let incompatible = |reason: String| ModelFileError::Incompatible {
            path: path.to_path_buf(),
            reason,
        };
        let head: serde_json::Value = parse(path, &text)?;
        if head.get("format").and_then(|f| f.as_str()) != Some(MODEL_FORMAT) {
            return Err(incompatible(format!(
                "not a tool model (its `format` is not \"{MODEL_FORMAT}\")"
            )));
        }
        match head.get("version").and_then(|v| v.as_u64()) {
            Some(v) if v == u64::from(MODEL_VERSION) => {}
            v => {
                return Err(incompatible(format!(
                    "model file version {v:?}; this build reads version {MODEL_VERSION}"
                )))
            }
        }
        parse(path, &text)
    }

    /// Writes the file as pretty JSON (and says so on standard output).
    pub fn save(&self, path: &Path) -> Result<(), ModelFileError> {
        teleop_shared::runner::write_json(path, self).map_err(|source| ModelFileError::Io {
            path: path.to_path_buf(),
            source,
        })
    }
}

fn parse<T: serde::de::DeserializeOwned>(path: &Path, text: &str) -> Result<T, ModelFileError> {
    serde_json::from_str(text).map_err(|e| ModelFileError::Parse {
        path: path.to_path_buf(),
        line: e.line(),
        column: e.column(),
        reason: e.to_string(),
    })
}

#[cfg(test)]
#[path = "tool_model_tests.rs"]
pub(crate) mod tests;
