//! Building the slave's hardware and compensator from its configuration: the files the
//! configuration names (a data set's hardware, a model, a calibration) are read here, at
//! start-up, with errors that name the configuration file, the key and the file.

use std::path::{Path, PathBuf};

use nalgebra::UnitQuaternion;
use teleop_plants::instrumented::InstrumentedRobot;
use teleop_plants::sensor::{ForceTorqueSensor, FtSensorConfig};
use teleop_plants::spring_wall::SpringWallRobot;

use crate::compensation::Compensator;
use crate::config::{CompensationSection, RobotSection, SensorSection};
use crate::offline::calibrate_cmd;
use crate::tool_model::ModelFile;

/// Why the slave's hardware or compensator cannot be built.
#[derive(Debug, thiserror::Error)]
#[error("{}: `{key}` = \"{}\": {reason}", config.display(), file.display())]
pub struct SetupError {
    /// The configuration file.
    pub config: PathBuf,
    /// The key naming the file.
    pub key: &'static str,
    /// The file it names (as resolved).
    pub file: PathBuf,
    /// What is wrong.
    pub reason: String,
}

/// Paths in a configuration are relative to its directory.
fn resolve(config: &Path, p: &Path) -> PathBuf {
    match config.parent() {
        Some(dir) if p.is_relative() => dir.join(p),
        _ => p.to_path_buf(),
    }
}

/// The file `p` that `key` names, resolved against the configuration, and the error to
/// give about it.
fn named<'a>(
    config: &'a Path,
    key: &'static str,
    p: &Path,
) -> (PathBuf, impl Fn(String) -> SetupError + 'a) {
    let file = resolve(config, p);
    let named = file.clone();
    let fail = move |reason| SetupError {
        config: config.to_path_buf(),
        key,
        file: named.clone(),
        reason,
    };
    (file, fail)
}

/// The sensor and tool of a data set's JSON (`truth.sensor`).
fn hardware(path: &Path) -> Result<FtSensorConfig, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("cannot read: {e}"))?;
    let v: serde_json::Value = serde_json::from_str(&text).map_err(|e| e.to_string())?;
    let sensor = v
        .pointer("/truth/sensor")
        .ok_or("no `truth.sensor` object: not the JSON of a data set with a force sensor")?;
    serde_json::from_value(sensor.clone()).map_err(|e| format!("truth.sensor: {e}"))
}

/// The simulated robot with the configured sensor.
pub fn robot(
    config: &Path,
    robot: &RobotSection,
    sensor: &SensorSection,
) -> Result<InstrumentedRobot, SetupError> {
    let arm = match robot {
        RobotSection::SpringWall(c) => SpringWallRobot::new(c.clone()),
    };
    let sensor = match sensor {
        SensorSection::Contact => None,
        SensorSection::Simulated { hardware: h, seed } => {
            let (file, fail) = named(config, "sensor.hardware", h);
            let mut cfg = hardware(&file).map_err(&fail)?;
            if let Some(s) = seed {
                cfg.seed = *s;
            }
            let s = ForceTorqueSensor::new(cfg).map_err(|(k, why)| fail(format!("{k}: {why}")))?;
            Some(s)
        }
    };
    Ok(InstrumentedRobot::new(arm, sensor))
}

/// The compensator of `[compensation]`.
pub fn compensator(config: &Path, c: &CompensationSection) -> Result<Compensator, SetupError> {
    let r_fs = match &c.calibration {
        Some(p) => {
            let (file, fail) = named(config, "compensation.calibration", p);
            calibrate_cmd::load_rotation(&file).map_err(|e| fail(e.to_string()))?
        }
        None => UnitQuaternion::identity(),
    };
    let Some(p) = &c.model else {
        return Ok(Compensator::rotation_only(r_fs));
    };
    let (file, fail) = named(config, "compensation.model", p);
    let model = ModelFile::load(&file).map_err(|e| fail(e.to_string()))?;
    Compensator::new(model, r_fs, c.motion_filter_s).map_err(|e| fail(e.to_string()))
}
