//! The calibration file: a [`Calibration`] with the data it came from, as versioned JSON
//! (`format` [`CALIBRATION_FORMAT`], `version` [`CALIBRATION_VERSION`]), what `teleop-slave
//! calibrate` writes and what `identify --calibration` and the slave's `[compensation]`
//! read back ([`load_rotation`]).

use std::path::{Path, PathBuf};

use nalgebra::{Quaternion, UnitQuaternion};
use serde::{Deserialize, Serialize};

use super::Calibration;
use crate::model_file::{write_json, ModelFileError};

/// The `format` field of a calibration file.
pub const CALIBRATION_FORMAT: &str = "teleop-calibration";
/// Version of the calibration file format.
pub const CALIBRATION_VERSION: u32 = 1;

/// Largest accepted `|‖q‖ − 1|` of a file's `sensor_in_flange`.
pub const UNIT_TOLERANCE: f64 = 1e-3;

/// The calibration file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CalibrationFile {
    /// Always [`CALIBRATION_FORMAT`].
    pub format: String,
    /// [`CALIBRATION_VERSION`].
    pub version: u32,
    /// The data file it came from.
    pub data: PathBuf,
    /// Whether the robot forces were rotated into the flange frame by `qw..qz`.
    pub flange_orientation_used: bool,
    /// The result.
    #[serde(flatten)]
    pub calibration: Calibration,
}

/// Why a calibration file cannot be read or written.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{}: {reason}", path.display())]
pub struct CalibrationFileError {
    /// File named.
    pub path: PathBuf,
    /// What is wrong, with the line and column where the parser gives them.
    pub reason: String,
}

impl CalibrationFile {
    /// The file of `calibration`, found from the pairs of `data`.
    pub fn new(calibration: Calibration, data: &Path, flange_orientation_used: bool) -> Self {
        Self {
            format: CALIBRATION_FORMAT.into(),
            version: CALIBRATION_VERSION,
            data: data.to_path_buf(),
            flange_orientation_used,
            calibration,
        }
    }

    /// Writes the file as pretty JSON (printing nothing).
    pub fn save(&self, path: &Path) -> Result<(), ModelFileError> {
        write_json(path, self)
    }
}

/// The fields of a calibration file that its users read.
#[derive(Debug, Deserialize)]
struct CalibrationHead {
    format: String,
    version: u32,
    sensor_in_flange: [f64; 4],
}

/// Reads a calibration file and returns the sensor frame in the flange frame, `R_FS`.
pub fn load_rotation(path: &Path) -> Result<UnitQuaternion<f64>, CalibrationFileError> {
    let bad = |reason: String| CalibrationFileError {
        path: path.to_path_buf(),
        reason,
    };
    let text = std::fs::read_to_string(path).map_err(|e| bad(format!("cannot read: {e}")))?;
    let head: CalibrationHead = serde_json::from_str(&text).map_err(|e| bad(e.to_string()))?;
    if head.format != CALIBRATION_FORMAT {
        return Err(bad(format!(
            "`format` is \"{}\", not \"{CALIBRATION_FORMAT}\"",
            head.format
        )));
    }
    if head.version != CALIBRATION_VERSION {
        return Err(bad(format!(
            "calibration file version {}; this build reads version {CALIBRATION_VERSION}",
            head.version
        )));
    }
    let [w, x, y, z] = head.sensor_in_flange;
    let q = Quaternion::new(w, x, y, z);
    if !(q.norm() - 1.0).abs().lt(&UNIT_TOLERANCE) {
        return Err(bad(format!(
            "`sensor_in_flange` has norm {:.4}, not a unit quaternion",
            q.norm()
        )));
    }
    Ok(UnitQuaternion::from_quaternion(q))
}
