//! The tool-model file: a [`ToolModel`] with what it was trained on and how its inputs are
//! read, as versioned JSON (`format` [`MODEL_FORMAT`], `version` [`MODEL_VERSION`]).

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::{OrientationFrame, ToolModel};
use crate::force_estimator::FORCE_ESTIMATOR_FORMAT;
use crate::model_file::{self, Head, ModelFileError};

/// The `format` field of a tool-model file.
pub const MODEL_FORMAT: &str = "teleop-tool-model";
/// The version of the tool-model file this build writes and reads.
pub const MODEL_VERSION: u32 = 1;

/// A tool-model file: the model with what it was trained on and how its inputs are read.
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

impl ModelFile {
    /// A file for `model` written by this build (`written_by` [`model_file::writer`], flange
    /// orientations, no calibration: set the fields to say otherwise).
    pub fn new(model: ToolModel, trained_on: &Path, train_rows: usize) -> Self {
        Self {
            format: MODEL_FORMAT.into(),
            version: MODEL_VERSION,
            written_by: model_file::writer(),
            trained_on: trained_on.to_path_buf(),
            train_rows,
            orientation: OrientationFrame::Flange,
            sensor_in_flange: None,
            model,
        }
    }

    /// Reads and checks a tool-model file. Another kind of file is refused by what it is:
    /// a force-estimator file (seed 002's NARX) as "a NARX force-estimator model, not a
    /// tool-compensation model", anything else as "not a tool model".
    pub fn load(path: &Path) -> Result<Self, ModelFileError> {
        let head = model_file::read_head(path)?;
        match head.format.as_deref() {
            Some(MODEL_FORMAT) => {}
            Some(FORCE_ESTIMATOR_FORMAT) => {
                let reason = format!(
                    "{} (its `format` is \"{FORCE_ESTIMATOR_FORMAT}\"): it estimates a force \
                     from other signals and cannot compensate a sensor",
                    not_a_tool_model(&head)
                );
                return Err(model_file::incompatible(path, reason));
            }
            other => {
                let found = other.map_or("missing".into(), |f| format!("\"{f}\""));
                let reason =
                    format!("not a tool model (its `format` is {found}, not \"{MODEL_FORMAT}\")");
                return Err(model_file::incompatible(path, reason));
            }
        }
        model_file::check_version(path, &head, MODEL_VERSION)?;
        if head.method.as_deref() == Some("narx") {
            let reason = format!(
                "{} (written by an older build under the `format` \"{MODEL_FORMAT}\"; \
                 `teleop-slave identify --method narx` now writes \"{FORCE_ESTIMATOR_FORMAT}\")",
                not_a_tool_model(&head)
            );
            return Err(model_file::incompatible(path, reason));
        }
        model_file::parse(path, &head.text)
    }

    /// Writes the file as pretty JSON (printing nothing).
    pub fn save(&self, path: &Path) -> Result<(), ModelFileError> {
        model_file::write_json(path, self)
    }
}

/// "a NARX force-estimator model, not a tool-compensation model", naming the file's method.
fn not_a_tool_model(head: &Head) -> String {
    let method = head.method.as_deref().unwrap_or("narx").to_uppercase();
    format!("a {method} force-estimator model, not a tool-compensation model")
}
