//! A Cartesian robot that tracks its commanded tool pose and presses into a compliant wall.
//!
//! The robot's own servo is a spring–damper towards the target, critically damped:
//!
//! `m ẍ = K (x_target − x) − 2√(K m) ẋ + F_contact`
//!
//! The wall is a unilateral Kelvin–Voigt contact on the plane through `wall_point` with
//! outward normal `n`: with penetration `δ = (p_w − x)·n > 0`,
//! `F_contact = n · max(0, k δ − b ẋ·n)`, so a contact pushes and never pulls. The wrench
//! sensor reads the contact force at the tool (already free of tool gravity: the tool model
//! comes with the sensor simulator).
//!
//! Integrated by semi-implicit Euler in sub-steps of `h` ([`substep_ns`]). For
//! `m ẍ = −k x − b ẋ` that scheme is stable iff `h² k / m + 2 h b / m < 4`; in contact
//! `k = K + k_wall`, `b = 2√(K m) + b_wall`. The sub-step is 0.25 ms, halved until
//! `h √(k/m) ≤ 0.05` and `h b / m ≤ 0.05` (well inside that bound, and accurate), so the
//! plant is stable on its own at any stiffness: with the shipped 4000 N/m servo and 2 kg,
//! walls up to 7.6·10⁴ N/m keep 0.25 ms. An oscillation of a session comes from its loop
//! (the link's delay, the force feedback), not from the plant.

use nalgebra::{UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};
use teleop_hw::{
    BaseWrench, DeviceError, DeviceErrorKind, DeviceState, Iso, Lifecycle, LifecycleLatch,
    SensedWrench, ToolPoseActuator, ToolPoseSensor, ToolState, WrenchSensor,
};

use crate::integrate::Stepper;

const DEVICE: &str = "spring-wall robot";

fn d_start() -> [f64; 3] {
    [0.4, 0.0, 0.3]
}
fn d_rpy() -> [f64; 3] {
    [0.0; 3]
}
fn d_wall_point() -> [f64; 3] {
    [0.4, 0.0, 0.28]
}
fn d_normal() -> [f64; 3] {
    [0.0, 0.0, 1.0]
}
fn d_k_wall() -> f64 {
    800.0
}
fn d_b_wall() -> f64 {
    5.0
}
fn d_k_servo() -> f64 {
    4000.0
}
fn d_mass() -> f64 {
    2.0
}

/// Parameters of the robot and its wall.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpringWallConfig {
    /// Initial tool position (m, robot base frame).
    #[serde(default = "d_start")]
    pub start: [f64; 3],
    /// Initial tool orientation, roll-pitch-yaw (degrees, base frame); `[180, 0, 0]` points
    /// the tool's z axis down.
    #[serde(default = "d_rpy")]
    pub start_rpy_deg: [f64; 3],
    /// A point of the wall plane (m).
    #[serde(default = "d_wall_point")]
    pub wall_point: [f64; 3],
    /// Outward normal of the wall (normalised on use).
    #[serde(default = "d_normal")]
    pub wall_normal: [f64; 3],
    /// Wall stiffness (N/m).
    #[serde(default = "d_k_wall")]
    pub wall_stiffness_n_per_m: f64,
    /// Wall damping (N·s/m).
    #[serde(default = "d_b_wall")]
    pub wall_damping_n_s_per_m: f64,
    /// Stiffness of the robot's position servo (N/m).
    #[serde(default = "d_k_servo")]
    pub servo_stiffness_n_per_m: f64,
    /// Moving mass of the tool (kg).
    #[serde(default = "d_mass")]
    pub mass_kg: f64,
}

impl Default for SpringWallConfig {
    fn default() -> Self {
        Self {
            start: d_start(),
            start_rpy_deg: d_rpy(),
            wall_point: d_wall_point(),
            wall_normal: d_normal(),
            wall_stiffness_n_per_m: d_k_wall(),
            wall_damping_n_s_per_m: d_b_wall(),
            servo_stiffness_n_per_m: d_k_servo(),
            mass_kg: d_mass(),
        }
    }
}

impl SpringWallConfig {
    /// Checks the values; returns the offending field and why.
    pub fn check(&self) -> Result<(), (&'static str, String)> {
        for (k, v) in [
            ("wall_stiffness_n_per_m", self.wall_stiffness_n_per_m),
            ("servo_stiffness_n_per_m", self.servo_stiffness_n_per_m),
            ("mass_kg", self.mass_kg),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err((k, format!("must be a positive number, got {v}")));
            }
        }
        if !(self.wall_damping_n_s_per_m.is_finite() && self.wall_damping_n_s_per_m >= 0.0) {
            return Err(("wall_damping_n_s_per_m", "must be zero or positive".into()));
        }
        for (k, v) in [
            ("start", self.start),
            ("start_rpy_deg", self.start_rpy_deg),
            ("wall_point", self.wall_point),
            ("wall_normal", self.wall_normal),
        ] {
            if !v.iter().all(|x| x.is_finite()) {
                return Err((k, format!("must be finite, got {v:?}")));
            }
        }
        if Vector3::from(self.wall_normal).norm() < 1e-9 {
            return Err(("wall_normal", "must not be the zero vector".into()));
        }
        Ok(())
    }
}

/// Base sub-step of the integrator (ns).
const BASE_STEP_NS: u64 = 250_000;
/// Largest `h √(k/m)` and `h b / m` the sub-step may reach.
const STEP_MARGIN: f64 = 0.05;

/// The integrator's sub-step for `cfg` (ns): 0.25 ms, halved until the stiffest (in
/// contact) and most damped dynamics are well resolved (see the module docs).
pub fn substep_ns(cfg: &SpringWallConfig) -> u64 {
    let m = cfg.mass_kg;
    let k = cfg.servo_stiffness_n_per_m + cfg.wall_stiffness_n_per_m;
    let b = 2.0 * (cfg.servo_stiffness_n_per_m * m).sqrt() + cfg.wall_damping_n_s_per_m;
    let rate = (k / m).sqrt().max(b / m);
    let mut h = BASE_STEP_NS;
    while h > 1_000 && rate * h as f64 * 1e-9 > STEP_MARGIN {
        h /= 2;
    }
    h
}

/// The simulated robot, wall and wrench sensor.
#[derive(Debug, Clone)]
pub struct SpringWallRobot {
    cfg: SpringWallConfig,
    normal: Vector3<f64>,
    stepper: Stepper,
    x: Vector3<f64>,
    v: Vector3<f64>,
    rotation: UnitQuaternion<f64>,
    target: Iso,
    life: LifecycleLatch,
}

impl SpringWallRobot {
    /// A robot at rest at its start position, targeting it.
    pub fn new(cfg: SpringWallConfig) -> Self {
        let x = Vector3::from(cfg.start);
        let normal = Vector3::from(cfg.wall_normal).normalize();
        let [r, p, y] = cfg.start_rpy_deg.map(f64::to_radians);
        let rotation = UnitQuaternion::from_euler_angles(r, p, y);
        Self {
            normal,
            stepper: Stepper::new(substep_ns(&cfg)),
            x,
            v: Vector3::zeros(),
            rotation,
            target: Iso {
                position: x,
                rotation,
            },
            // A simulated robot comes up enabled, as one whose pendant released the brakes.
            life: LifecycleLatch::new(DeviceState::Enabled),
            cfg,
        }
    }

    /// The tool's acceleration now (m/s², base frame): the servo, damping and contact
    /// forces over the mass.
    pub fn acceleration(&self) -> Vector3<f64> {
        let (k, m) = (self.cfg.servo_stiffness_n_per_m, self.cfg.mass_kg);
        let d = 2.0 * (k * m).sqrt();
        let f = self.contact_force(&self.x, &self.v);
        (k * (self.target.position - self.x) - d * self.v + f) / m
    }

    /// Contact force at position `x` moving at `v` (never pulls).
    pub fn contact_force(&self, x: &Vector3<f64>, v: &Vector3<f64>) -> Vector3<f64> {
        let depth = (Vector3::from(self.cfg.wall_point) - x).dot(&self.normal);
        if depth <= 0.0 {
            return Vector3::zeros();
        }
        let push = self.cfg.wall_stiffness_n_per_m * depth
            - self.cfg.wall_damping_n_s_per_m * v.dot(&self.normal);
        self.normal * push.max(0.0)
    }

    fn advance(&mut self, now_ns: u64) {
        let n = self.stepper.steps_to(now_ns);
        let dt = self.stepper.dt();
        for _ in 0..n {
            let a = self.acceleration();
            self.v += a * dt;
            self.x += self.v * dt;
        }
        self.rotation = self.target.rotation;
    }
}

impl ToolPoseSensor for SpringWallRobot {
    fn read_tool(&mut self, now_ns: u64) -> Result<ToolState, DeviceError> {
        self.advance(now_ns);
        Ok(ToolState {
            pose: Iso {
                position: self.x,
                rotation: self.rotation,
            },
            linear_velocity: self.v,
        })
    }
}

impl ToolPoseActuator for SpringWallRobot {
    fn command_tool(&mut self, target: Iso, now_ns: u64) -> Result<(), DeviceError> {
        if !target.position.iter().all(|v| v.is_finite()) {
            return Err(DeviceError::new(
                DEVICE,
                DeviceErrorKind::OutOfRange,
                format!("refused non-finite target {:?}", target.position),
            ));
        }
        self.life.check(DEVICE)?;
        self.advance(now_ns);
        self.target = target;
        Ok(())
    }
}

impl Lifecycle for SpringWallRobot {
    fn enable(&mut self, now_ns: u64) -> Result<(), DeviceError> {
        self.advance(now_ns);
        self.life.enable();
        Ok(())
    }

    fn estop(&mut self, now_ns: u64) {
        // Stop where it is: the servo holds the present position.
        self.advance(now_ns);
        self.target.position = self.x;
        self.life.estop();
    }

    fn state(&self) -> DeviceState {
        self.life.state()
    }
}

impl WrenchSensor for SpringWallRobot {
    fn read_wrench(&mut self, now_ns: u64) -> Result<SensedWrench, DeviceError> {
        self.advance(now_ns);
        // The ideal contact force, already in the base frame (the wall is in the world).
        Ok(SensedWrench::Base(BaseWrench::new(
            self.contact_force(&self.x, &self.v),
            Vector3::zeros(),
        )))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MS: u64 = 1_000_000;

    fn press(depth_target: f64) -> (SpringWallRobot, f64) {
        let cfg = SpringWallConfig::default();
        let mut r = SpringWallRobot::new(cfg.clone());
        r.read_tool(0).unwrap();
        let mut target = Iso::identity();
        target.position = Vector3::new(0.4, 0.0, 0.28 - depth_target);
        r.command_tool(target, 0).unwrap();
        let f = r.read_wrench(2000 * MS).unwrap().base().unwrap().force;
        (r, f.z)
    }

    #[test]
    fn pressing_into_the_wall_settles_at_the_series_stiffness() {
        let (_, fz) = press(0.01);
        // Servo (4000 N/m) in series with the wall (800 N/m): 666.7 N/m × 10 mm.
        assert!((fz - 6.667).abs() < 0.05, "fz {fz}");
    }

    #[test]
    fn free_space_reads_no_force_and_tracks_the_target() {
        let mut r = SpringWallRobot::new(SpringWallConfig::default());
        r.read_tool(0).unwrap();
        let mut target = Iso::identity();
        target.position = Vector3::new(0.45, 0.02, 0.31);
        r.command_tool(target, 0).unwrap();
        let s = r.read_tool(1000 * MS).unwrap();
        assert!((s.pose.position - target.position).norm() < 1e-4);
        assert_eq!(
            r.read_wrench(1000 * MS).unwrap().base().unwrap().force,
            Vector3::zeros()
        );
    }

    #[test]
    fn non_finite_parameters_are_refused_by_name() {
        let cfg = SpringWallConfig {
            wall_normal: [0.0, f64::NAN, 1.0],
            ..SpringWallConfig::default()
        };
        assert_eq!(cfg.check().unwrap_err().0, "wall_normal");
        let cfg = SpringWallConfig {
            start: [f64::INFINITY, 0.0, 0.0],
            ..SpringWallConfig::default()
        };
        assert_eq!(cfg.check().unwrap_err().0, "start");
    }

    #[test]
    fn contact_never_pulls() {
        let r = SpringWallRobot::new(SpringWallConfig::default());
        // Inside the wall but moving out fast: damping would pull, the contact must not.
        let x = Vector3::new(0.4, 0.0, 0.279);
        let v = Vector3::new(0.0, 0.0, 5.0);
        assert_eq!(r.contact_force(&x, &v), Vector3::zeros());
        let v = Vector3::new(0.0, 0.0, -0.1);
        assert!(r.contact_force(&x, &v).z > 0.0);
    }
}
