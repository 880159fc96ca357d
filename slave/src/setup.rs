//! Building the slave's compensator from its configuration, and the errors of start-up:
//! the files the configuration names (a data set's hardware, a model, a calibration) are
//! read at start-up, with errors that name the configuration file, the key and the file.
//! The robot itself comes from the registry in [`crate::hardware`].

use std::path::{Path, PathBuf};

use nalgebra::UnitQuaternion;

use crate::compensation::Compensator;
use crate::config::{CompensationSection, SensorSection};
use teleop_identify::calibration::load_rotation;
use teleop_identify::tool_model::ModelFile;

/// Why the slave's hardware or compensator cannot be built.
#[derive(Debug, thiserror::Error)]
#[error("{}: `{key}`{}: {reason}", config.display(), file.as_ref().map(|f| format!(" = \"{}\"", f.display())).unwrap_or_default())]
pub struct SetupError {
    /// The configuration file.
    pub config: PathBuf,
    /// The key at fault.
    pub key: &'static str,
    /// The file it names (as resolved), when it names one.
    pub file: Option<PathBuf>,
    /// What is wrong.
    pub reason: String,
}

impl SetupError {
    /// The value of `key` in `config` is refused for `reason`.
    pub fn refused(config: &Path, key: &'static str, reason: String) -> Self {
        Self {
            config: config.to_path_buf(),
            key,
            file: None,
            reason,
        }
    }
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
pub(crate) fn named<'a>(
    config: &'a Path,
    key: &'static str,
    p: &Path,
) -> (PathBuf, impl Fn(String) -> SetupError + 'a) {
    let file = resolve(config, p);
    let named = file.clone();
    let fail = move |reason| SetupError {
        config: config.to_path_buf(),
        key,
        file: Some(named.clone()),
        reason,
    };
    (file, fail)
}

/// The compensator of `[compensation]` for the sensor of `[sensor]`. A base-frame source
/// (`sensor.kind = "contact"`) reads no tool load and needs no rotation, so a model or a
/// calibration named for it is refused rather than silently ignored.
pub fn compensator(
    config: &Path,
    c: &CompensationSection,
    sensor: &SensorSection,
) -> Result<Compensator, SetupError> {
    if matches!(sensor, SensorSection::Contact) {
        let key = match (&c.model, &c.calibration) {
            (Some(_), _) => Some("compensation.model"),
            (None, Some(_)) => Some("compensation.calibration"),
            (None, None) => None,
        };
        if let Some(key) = key {
            let why = "`sensor.kind = \"contact\"` reads contact wrenches already in the base \
                       frame, free of tool load: there is nothing to compensate or rotate \
                       (use `sensor.kind = \"simulated\"` or a real sensor)";
            return Err(SetupError::refused(config, key, why.into()));
        }
    }
    let r_fs = match &c.calibration {
        Some(p) => {
            let (file, fail) = named(config, "compensation.calibration", p);
            load_rotation(&file).map_err(|e| fail(e.to_string()))?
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
