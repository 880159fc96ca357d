//! Online tool compensation: every control period, the raw sensor reading (sensor frame)
//! becomes the interaction wrench in the robot base frame.
//!
//! `interaction = R_BS (raw − load)`, with `R_BS = R_BF R_FS` (the flange orientation and
//! the calibration of seed 000 §III-C) and `load` the tool's wrench on the sensor that the
//! trained model predicts for the present motion (seed 000 eq. 4 or 6, seed 001 eq. 15,
//! seed 003's inertial model or network). Force-only models (`cf`, `ann`) leave the torque
//! uncompensated. The motion the `inertial` and `dnn` models need (angular velocity, linear
//! and angular acceleration) is estimated from the flange pose by finite differences
//! through a first-order low-pass.
//!
//! [`Compensator::step`] is pure: the pose, the reading and the period are passed in.

use nalgebra::{UnitQuaternion, Vector3};
use teleop_shared::hw::{BaseWrench, SensorWrench};
use teleop_shared::math::Iso;

use teleop_identify::inertial::MotionState;
use teleop_identify::tool_model::{ModelFile, OrientationFrame, ToolModel};

/// Largest accepted angle (degrees) between the calibration a model was trained with and
/// the one the slave is configured with.
pub const CALIBRATION_MISMATCH_DEG: f64 = 0.1;

/// Why a model cannot be used online.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CompensationError {
    /// The model was trained on sensor orientations made with another calibration.
    #[error("the model was trained with a sensor-in-flange rotation {angle_deg:.2}° away from the configured calibration")]
    CalibrationMismatch {
        /// Angle between the two (degrees).
        angle_deg: f64,
    },
    /// A setting is out of range.
    #[error("the motion filter time constant must be a positive number of seconds, got {0}")]
    BadFilter(f64),
}

/// Flange velocities and accelerations from successive poses: finite differences filtered
/// by a first-order low-pass of time constant `tau`.
#[derive(Debug, Clone)]
pub struct MotionEstimator {
    tau_s: f64,
    last: Option<Iso>,
    velocity: Vector3<f64>,
    angular_velocity: Vector3<f64>,
    acceleration: Vector3<f64>,
    angular_acceleration: Vector3<f64>,
}

impl MotionEstimator {
    /// An estimator with low-pass time constant `tau_s` (s).
    pub fn new(tau_s: f64) -> Self {
        Self {
            tau_s,
            last: None,
            velocity: Vector3::zeros(),
            angular_velocity: Vector3::zeros(),
            acceleration: Vector3::zeros(),
            angular_acceleration: Vector3::zeros(),
        }
    }

    /// Takes the pose at the end of a period of `dt` seconds; returns the motion state
    /// (orientation left as given).
    pub fn step(&mut self, pose: &Iso, dt: f64) -> MotionState {
        if let (Some(last), true) = (self.last, dt > 0.0) {
            let k = dt / (self.tau_s + dt);
            let v = (pose.position - last.position) / dt;
            let w = (pose.rotation * last.rotation.inverse()).scaled_axis() / dt;
            // Each derivative is taken of the filtered one before it, then filtered.
            let (v0, w0) = (self.velocity, self.angular_velocity);
            self.velocity += k * (v - self.velocity);
            self.angular_velocity += k * (w - self.angular_velocity);
            let a = (self.velocity - v0) / dt;
            let al = (self.angular_velocity - w0) / dt;
            self.acceleration += k * (a - self.acceleration);
            self.angular_acceleration += k * (al - self.angular_acceleration);
        }
        self.last = Some(*pose);
        MotionState {
            orientation: pose.rotation,
            angular_velocity: self.angular_velocity,
            angular_acceleration: self.angular_acceleration,
            linear_acceleration: self.acceleration,
        }
    }
}

/// The compensator's output for one period.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Compensated {
    /// The interaction wrench, base frame (N, N·m about the sensor origin).
    pub interaction: BaseWrench,
    /// The tool load subtracted (sensor frame), when a model is loaded.
    pub load: Option<SensorWrench>,
}

/// Raw reading → interaction wrench in the base frame.
#[derive(Debug, Clone)]
pub struct Compensator {
    model: Option<ToolModel>,
    frame: OrientationFrame,
    sensor_in_flange: UnitQuaternion<f64>,
    motion: MotionEstimator,
}

/// Default low-pass time constant of the motion estimate (s).
pub const MOTION_FILTER_S: f64 = 0.01;

impl Compensator {
    /// No model: the reading is only rotated into the base frame by `sensor_in_flange`.
    pub fn rotation_only(sensor_in_flange: UnitQuaternion<f64>) -> Self {
        Self {
            model: None,
            frame: OrientationFrame::Sensor,
            sensor_in_flange,
            motion: MotionEstimator::new(MOTION_FILTER_S),
        }
    }

    /// A compensator with the model of `file` and the calibration `sensor_in_flange`;
    /// refuses a model that does not compensate the tool, or one trained with another
    /// calibration.
    pub fn new(
        file: ModelFile,
        sensor_in_flange: UnitQuaternion<f64>,
        motion_filter_s: f64,
    ) -> Result<Self, CompensationError> {
        if !(motion_filter_s.is_finite() && motion_filter_s > 0.0) {
            return Err(CompensationError::BadFilter(motion_filter_s));
        }
        if let Some([w, x, y, z]) = file.sensor_in_flange {
            let trained = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(w, x, y, z));
            let angle_deg = trained.angle_to(&sensor_in_flange).to_degrees();
            if angle_deg > CALIBRATION_MISMATCH_DEG {
                return Err(CompensationError::CalibrationMismatch { angle_deg });
            }
        }
        Ok(Self {
            model: Some(file.model),
            frame: file.orientation,
            sensor_in_flange,
            motion: MotionEstimator::new(motion_filter_s),
        })
    }

    /// The loaded model's method, if any.
    pub fn method(&self) -> Option<&'static str> {
        self.model.as_ref().map(ToolModel::method)
    }

    /// One period: `raw` (sensor frame) read with the flange at `flange` (base frame), `dt`
    /// seconds after the previous call. Only a sensor-frame reading can be passed: a
    /// base-frame source is used as it is by the site and never comes here.
    pub fn step(&mut self, raw: &SensorWrench, flange: &Iso, dt: f64) -> Compensated {
        // Only the inertial and dnn models read the motion; the others skip its estimate.
        let mut state = match &self.model {
            Some(m) if m.needs_motion() => self.motion.step(flange, dt),
            _ => MotionState {
                orientation: flange.rotation,
                angular_velocity: Vector3::zeros(),
                angular_acceleration: Vector3::zeros(),
                linear_acceleration: Vector3::zeros(),
            },
        };
        let r_bs = flange.rotation * self.sensor_in_flange;
        if self.frame == OrientationFrame::Sensor {
            state.orientation = r_bs;
        }
        let load = self
            .model
            .as_ref()
            .map(|m| m.predict_load(&state, None).wrench());
        let contact = match &load {
            Some(l) => *raw - *l,
            None => *raw,
        };
        Compensated {
            interaction: contact.in_base(&r_bs),
            load,
        }
    }
}

#[cfg(test)]
mod tests;
