//! The slave's hardware registry: `[robot]` and `[sensor]` of `slave.toml` become a robot
//! behind the hardware-seam traits. Simulated robots and sensors are built only with the
//! `sim` feature (on by default); a build without it refuses them with an error that
//! names the key, so a clinical build cannot drive a simulation by accident.

use std::path::Path;

use teleop_shared::hw::{Lifecycle, ToolPoseActuator, ToolPoseSensor, WrenchSensor};

use crate::config::{RobotSection, SensorSection};
use crate::setup::SetupError;

/// Everything the slave site needs of its robot and force sensor.
pub trait SlaveRobot: ToolPoseSensor + ToolPoseActuator + WrenchSensor + Lifecycle + Send {}

impl<T: ToolPoseSensor + ToolPoseActuator + WrenchSensor + Lifecycle + Send> SlaveRobot for T {}

/// A robot built from configuration.
pub struct BuiltRobot {
    /// The robot with its sensor.
    pub robot: Box<dyn SlaveRobot>,
    /// It is a simulation (announced in the site's status, so that the master can refuse
    /// a simulated slave).
    pub simulated: bool,
    /// Its wrench source reads in the sensor frame (so the compensator applies); `false`
    /// when it reads base-frame contact wrenches.
    pub sensor_frame: bool,
}

/// Builds the robot of `[robot]` with the sensor of `[sensor]`; `config` is the file they
/// come from (files they name are relative to it).
pub fn build(
    config: &Path,
    robot: &RobotSection,
    sensor: &SensorSection,
) -> Result<BuiltRobot, SetupError> {
    #[cfg(feature = "sim")]
    {
        let robot = crate::simulated::robot(config, robot, sensor)?;
        Ok(BuiltRobot {
            robot: Box::new(robot),
            simulated: true,
            sensor_frame: !matches!(sensor, SensorSection::Contact),
        })
    }
    #[cfg(not(feature = "sim"))]
    {
        let _ = sensor;
        Err(SetupError::refused(
            config,
            "robot.kind",
            teleop_shared::config::simulated_refusal("robot.kind", robot.kind(), "teleop-slave"),
        ))
    }
}
