//! Force estimators: models that estimate a force from other signals instead of
//! compensating a force sensor — seed 002's NARX network, which estimates the needle–tissue
//! force from the instrument's proximal force sensor and the needle motor's state
//! ([`crate::narx`]).
//!
//! They are not [`crate::tool_model::ToolModel`]s and are stored in their own versioned
//! JSON file ([`ForceEstimatorFile`], `format` [`FORCE_ESTIMATOR_FORMAT`]), which
//! [`crate::tool_model::ModelFile::load`] refuses by name, so a compensator can never be
//! given one.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::model_file::{self, ModelFileError};
use crate::narx::NarxModel;
use crate::tool_model::MODEL_FORMAT;

/// The `format` field of a force-estimator file.
pub const FORCE_ESTIMATOR_FORMAT: &str = "teleop-force-estimator";
/// The version of the force-estimator file this build writes and reads.
pub const FORCE_ESTIMATOR_VERSION: u32 = 1;

/// One trained force estimator of any method.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "method", content = "parameters", rename_all = "kebab-case")]
pub enum ForceEstimatorModel {
    /// Seed 002's NARX needle-force estimator.
    Narx(NarxModel),
}

impl ForceEstimatorModel {
    /// The method's command-line name.
    pub fn method(&self) -> &'static str {
        match self {
            ForceEstimatorModel::Narx(_) => "narx",
        }
    }
}

/// A force-estimator file: the model with what it was trained on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ForceEstimatorFile {
    /// Always [`FORCE_ESTIMATOR_FORMAT`].
    pub format: String,
    /// [`FORCE_ESTIMATOR_VERSION`] when written by this build.
    pub version: u32,
    /// The program that wrote it.
    pub written_by: String,
    /// The training data file.
    pub trained_on: PathBuf,
    /// Training rows used.
    pub train_rows: usize,
    /// The model: `{"method": …, "parameters": …}`.
    pub model: ForceEstimatorModel,
}

impl ForceEstimatorFile {
    /// A file for `model` written by this build (`written_by` [`model_file::writer`]).
    pub fn new(model: ForceEstimatorModel, trained_on: &Path, train_rows: usize) -> Self {
        Self {
            format: FORCE_ESTIMATOR_FORMAT.into(),
            version: FORCE_ESTIMATOR_VERSION,
            written_by: model_file::writer(),
            trained_on: trained_on.to_path_buf(),
            train_rows,
            model,
        }
    }

    /// Reads and checks a force-estimator file; a tool-model file is refused as "a
    /// tool-compensation model, not a force estimator".
    pub fn load(path: &Path) -> Result<Self, ModelFileError> {
        let head = model_file::read_head(path)?;
        match head.format.as_deref() {
            Some(FORCE_ESTIMATOR_FORMAT) => {}
            Some(MODEL_FORMAT) => {
                let reason = format!(
                    "a tool-compensation model, not a force estimator (its `format` is \
                     \"{MODEL_FORMAT}\", not \"{FORCE_ESTIMATOR_FORMAT}\")"
                );
                return Err(model_file::incompatible(path, reason));
            }
            other => {
                let found = other.map_or("missing".into(), |f| format!("\"{f}\""));
                let reason = format!(
                    "not a force estimator (its `format` is {found}, not \
                     \"{FORCE_ESTIMATOR_FORMAT}\")"
                );
                return Err(model_file::incompatible(path, reason));
            }
        }
        model_file::check_version(path, &head, FORCE_ESTIMATOR_VERSION)?;
        model_file::parse(path, &head.text)
    }

    /// Writes the file as pretty JSON (printing nothing).
    pub fn save(&self, path: &Path) -> Result<(), ModelFileError> {
        model_file::write_json(path, self)
    }
}

#[cfg(test)]
mod tests;
