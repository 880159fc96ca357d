//! The slave's simulated robot and sensor (the `sim` feature): the spring-wall robot read
//! through its ideal contact force (base frame) or through a simulated force/torque sensor
//! with its tool (sensor frame), built from the data set's hardware JSON.

use std::path::Path;

use teleop_plants::instrumented::InstrumentedRobot;
use teleop_plants::sensor::{ForceTorqueSensor, FtSensorConfig};
use teleop_plants::spring_wall::SpringWallRobot;

use crate::config::{RobotSection, SensorSection};
use crate::setup::{named, SetupError};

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
