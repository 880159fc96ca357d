//! A simulated serial robot whose joint servos track commanded joint positions.
//!
//! Each joint is an independent second-order servo towards its (limit-clamped) command
//! `q_c`, with natural frequency `ω = 2π · bandwidth_hz` and damping ratio `ζ`:
//!
//! `q̈ = ω² (q_c − q) − 2 ζ ω q̇`
//!
//! integrated by semi-implicit Euler in fixed sub-steps (the [`Stepper`]); after each
//! velocity update the speed is saturated at the joint's velocity limit, and the position
//! stops at the joint's position limits (the velocity into the stop is zeroed). The tool
//! pose is the chain's forward kinematics, its linear velocity the top of `J(q) q̇`.

use serde::{Deserialize, Serialize};
use teleop_hw::{
    DeviceError, DeviceErrorKind, JointPositionActuator, JointState, JointStateSensor,
    ToolPoseSensor, ToolState,
};
use teleop_kinematics::{RobotModel, SerialChain};

use crate::integrate::Stepper;

fn d_bandwidth() -> f64 {
    8.0
}
fn d_damping() -> f64 {
    1.0
}
fn d_substep() -> u64 {
    250
}

/// Parameters of the joint servos (the same for every joint).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointServoConfig {
    /// Natural frequency of each joint servo (Hz).
    #[serde(default = "d_bandwidth")]
    pub bandwidth_hz: f64,
    /// Damping ratio (1 = critically damped).
    #[serde(default = "d_damping")]
    pub damping_ratio: f64,
    /// Integration sub-step (µs).
    #[serde(default = "d_substep")]
    pub substep_us: u64,
}

impl Default for JointServoConfig {
    fn default() -> Self {
        Self {
            bandwidth_hz: d_bandwidth(),
            damping_ratio: d_damping(),
            substep_us: d_substep(),
        }
    }
}

impl JointServoConfig {
    /// Checks the values; returns the offending field and why.
    pub fn check(&self) -> Result<(), (&'static str, String)> {
        if !(self.bandwidth_hz.is_finite() && self.bandwidth_hz > 0.0) {
            return Err((
                "bandwidth_hz",
                format!("must be a positive number, got {}", self.bandwidth_hz),
            ));
        }
        if !(self.damping_ratio.is_finite() && self.damping_ratio > 0.0) {
            return Err((
                "damping_ratio",
                format!("must be a positive number, got {}", self.damping_ratio),
            ));
        }
        if self.substep_us == 0 {
            return Err(("substep_us", "must be at least 1 µs".into()));
        }
        let w_dt = std::f64::consts::TAU * self.bandwidth_hz * self.substep_us as f64 * 1e-6;
        if w_dt > 0.2 {
            return Err((
                "substep_us",
                format!(
                    "too long for a {} Hz servo (ω·dt = {w_dt:.2} > 0.2)",
                    self.bandwidth_hz
                ),
            ));
        }
        Ok(())
    }
}

/// A simulated robot as written in a configuration file.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimulatedRobotConfig {
    /// Which robot.
    #[serde(default)]
    pub model: RobotModel,
    /// Its joint servos.
    #[serde(default)]
    pub servo: JointServoConfig,
    /// Starting joint positions (default: the model's home).
    #[serde(default)]
    pub start: Option<Vec<f64>>,
}

impl SimulatedRobotConfig {
    /// Checks the values; returns the offending field and why.
    pub fn check(&self) -> Result<(), (&'static str, String)> {
        self.model.check()?;
        self.servo.check()?;
        if let Some(start) = &self.start {
            let chain = self.model.chain();
            chain.check_joint_vector(start).map_err(|e| ("start", e))?;
            if !chain.within_limits(start) {
                return Err(("start", format!("{start:?} is outside the joint limits")));
            }
        }
        Ok(())
    }
}

/// A serial robot with joint servos, behind the joint and tool hardware traits.
#[derive(Debug, Clone)]
pub struct SimulatedRobot {
    chain: SerialChain,
    servo: JointServoConfig,
    stepper: Stepper,
    q: Vec<f64>,
    qd: Vec<f64>,
    target: Vec<f64>,
}

impl SimulatedRobot {
    /// A robot at rest at `start`, targeting it. Refuses invalid values, naming the field.
    pub fn new(
        chain: SerialChain,
        start: Vec<f64>,
        servo: JointServoConfig,
    ) -> Result<Self, (&'static str, String)> {
        chain.check()?;
        servo.check()?;
        chain.check_joint_vector(&start).map_err(|e| ("start", e))?;
        let q = chain.clamp_to_limits(&start);
        Ok(Self {
            stepper: Stepper::new(servo.substep_us * 1000),
            qd: vec![0.0; q.len()],
            target: q.clone(),
            q,
            chain,
            servo,
        })
    }

    /// The robot a configuration describes.
    pub fn from_config(cfg: &SimulatedRobotConfig) -> Result<Self, (&'static str, String)> {
        cfg.check()?;
        let start = cfg.start.clone().unwrap_or_else(|| cfg.model.home());
        Self::new(cfg.model.chain(), start, cfg.servo.clone())
    }

    /// The kinematic chain.
    pub fn chain(&self) -> &SerialChain {
        &self.chain
    }

    /// Joint positions reached so far.
    pub fn positions(&self) -> &[f64] {
        &self.q
    }

    /// Joint velocities reached so far.
    pub fn velocities(&self) -> &[f64] {
        &self.qd
    }

    /// The servo targets (commands clamped to the position limits).
    pub fn target(&self) -> &[f64] {
        &self.target
    }

    fn advance(&mut self, now_ns: u64) {
        let n = self.stepper.steps_to(now_ns);
        let dt = self.stepper.dt();
        for _ in 0..n {
            self.substep(dt);
        }
    }

    /// One semi-implicit Euler step of the servo equation in the module doc.
    fn substep(&mut self, dt: f64) {
        let w = std::f64::consts::TAU * self.servo.bandwidth_hz;
        let zeta = self.servo.damping_ratio;
        for (i, joint) in self.chain.joints.iter().enumerate() {
            let lim = joint.limits;
            let acc = w * w * (self.target[i] - self.q[i]) - 2.0 * zeta * w * self.qd[i];
            let mut v = (self.qd[i] + acc * dt).clamp(-lim.max_velocity, lim.max_velocity);
            let mut p = self.q[i] + v * dt;
            if p >= lim.max {
                (p, v) = (lim.max, v.min(0.0));
            } else if p <= lim.min {
                (p, v) = (lim.min, v.max(0.0));
            }
            self.q[i] = p;
            self.qd[i] = v;
        }
    }

    fn error(&self, kind: DeviceErrorKind, reason: String) -> DeviceError {
        DeviceError::new(format!("{} (simulated)", self.chain.name), kind, reason)
    }
}

impl JointStateSensor for SimulatedRobot {
    fn read_joints(&mut self, now_ns: u64) -> Result<JointState, DeviceError> {
        self.advance(now_ns);
        Ok(JointState {
            position: self.q.clone(),
            velocity: self.qd.clone(),
        })
    }
}

impl JointPositionActuator for SimulatedRobot {
    fn command_joints(&mut self, target: &[f64], now_ns: u64) -> Result<(), DeviceError> {
        self.chain.check_joint_vector(target).map_err(|e| {
            let reason = format!("refused joint command: {e}");
            self.error(DeviceErrorKind::OutOfRange, reason)
        })?;
        self.advance(now_ns);
        self.target = self.chain.clamp_to_limits(target);
        Ok(())
    }
}

impl ToolPoseSensor for SimulatedRobot {
    fn read_tool(&mut self, now_ns: u64) -> Result<ToolState, DeviceError> {
        self.advance(now_ns);
        let poses = self.chain.poses(&self.q);
        let twist =
            self.chain.jacobian_from(&poses) * nalgebra::DVector::from_column_slice(&self.qd);
        Ok(ToolState {
            pose: poses.tool,
            linear_velocity: twist.fixed_rows::<3>(0).into_owned(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use teleop_kinematics::{lwr4_home, lwr4_plus};

    const MS: u64 = 1_000_000;

    fn lwr() -> SimulatedRobot {
        SimulatedRobot::new(lwr4_plus(), lwr4_home(), JointServoConfig::default()).unwrap()
    }

    fn speed_limits(r: &SimulatedRobot) -> Vec<f64> {
        let joints = &r.chain().joints;
        joints.iter().map(|j| j.limits.max_velocity).collect()
    }

    #[test]
    fn servo_reaches_the_target_without_exceeding_speed_limits() {
        let mut r = lwr();
        let goal = [0.5, -0.3, 0.8, 1.0, -0.5, 0.4, 1.2];
        r.command_joints(&goal, 0).unwrap();
        let vmax = speed_limits(&r);
        let (mut prev, mut fastest) = (lwr4_home(), vec![0.0f64; 7]);
        for k in 1..=3000u64 {
            let s = r.read_joints(k * MS).unwrap();
            for i in 0..7 {
                assert!(
                    s.velocity[i].abs() <= vmax[i] + 1e-12,
                    "joint {i} at {} rad/s",
                    s.velocity[i]
                );
                let mean = (s.position[i] - prev[i]).abs() / 1e-3;
                assert!(
                    mean <= vmax[i] * (1.0 + 1e-9),
                    "joint {i} moved at {mean} rad/s"
                );
                fastest[i] = fastest[i].max(s.velocity[i].abs());
            }
            prev = s.position;
        }
        for i in 0..7 {
            assert!(
                (prev[i] - goal[i]).abs() < 1e-6,
                "joint {i} at {} not {}",
                prev[i],
                goal[i]
            );
        }
        // The 1.2 rad move of joint 7 is long enough to hit its 184 °/s limit.
        assert!(
            fastest[6] > 0.999 * vmax[6],
            "limit never reached: {}",
            fastest[6]
        );
    }

    #[test]
    fn commands_are_clamped_to_the_position_limits() {
        let mut r = lwr();
        r.command_joints(&[3.5, -2.5, 0.0, 0.0, 0.0, 0.0, 0.0], 0)
            .unwrap();
        let lim1 = 170f64.to_radians();
        let lim2 = 120f64.to_radians();
        assert_eq!(r.target()[..2], [lim1, -lim2]);
        let mut worst: f64 = 0.0;
        for k in 1..=4000u64 {
            let s = r.read_joints(k * MS).unwrap();
            worst = worst.max(s.position[0] - lim1).max(-lim2 - s.position[1]);
        }
        assert!(worst <= 0.0, "went {worst} rad past a limit");
        assert!((r.positions()[0] - lim1).abs() < 1e-6);
    }

    #[test]
    fn bad_commands_are_refused_with_a_reason() {
        let mut r = lwr();
        let e = r.command_joints(&[0.0; 6], 0).unwrap_err();
        assert!(
            e.device.contains("LWR4+") && e.reason.contains("expected 7"),
            "{e}"
        );
        assert_eq!(e.kind, DeviceErrorKind::OutOfRange);
        let e = r
            .command_joints(&[0.0, 0.0, f64::INFINITY, 0.0, 0.0, 0.0, 0.0], 0)
            .unwrap_err();
        assert!(e.reason.contains("joint 2"), "{e}");
        assert_eq!(
            r.target(),
            &lwr4_home()[..],
            "a refused command changes nothing"
        );
    }

    #[test]
    fn tool_state_is_forward_kinematics_of_the_joints() {
        let cfg: SimulatedRobotConfig =
            serde_json::from_str(r#"{"model":{"kind":"panda"}}"#).unwrap();
        let mut r = SimulatedRobot::from_config(&cfg).unwrap();
        let mut goal = r.positions().to_vec();
        goal[0] += 0.5;
        goal[3] += 0.4;
        r.command_joints(&goal, 0).unwrap();
        let a = r.read_tool(99 * MS).unwrap();
        let mid = r.read_tool(100 * MS).unwrap();
        let fk = r.chain().tool_pose(r.positions());
        assert!((mid.pose.position - fk.position).norm() < 1e-12);
        assert!(mid.pose.rotation.angle_to(&fk.rotation) < 1e-12);
        let b = r.read_tool(101 * MS).unwrap();
        let fd = (b.pose.position - a.pose.position) / 2e-3;
        assert!(fd.norm() > 0.05, "moving");
        assert!(
            (mid.linear_velocity - fd).norm() < 0.02 * fd.norm(),
            "{} vs {fd}",
            mid.linear_velocity
        );
    }

    #[test]
    fn configs_are_checked_field_by_field() {
        assert!(SimulatedRobotConfig::default().check().is_ok());
        let mut c = SimulatedRobotConfig::default();
        c.servo.bandwidth_hz = 0.0;
        assert_eq!(c.check().unwrap_err().0, "bandwidth_hz");
        c.servo = JointServoConfig {
            substep_us: 10_000,
            ..JointServoConfig::default()
        };
        assert_eq!(c.check().unwrap_err().0, "substep_us");
        c.servo = JointServoConfig {
            damping_ratio: -1.0,
            ..JointServoConfig::default()
        };
        assert_eq!(c.check().unwrap_err().0, "damping_ratio");
        c.servo = JointServoConfig::default();
        c.start = Some(vec![0.0, 3.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
        assert_eq!(c.check().unwrap_err().0, "start");
        c.start = Some(vec![0.0; 3]);
        assert_eq!(SimulatedRobot::from_config(&c).unwrap_err().0, "start");
        assert!(
            serde_json::from_str::<SimulatedRobotConfig>(r#"{"servo":{"bandwith_hz":5}}"#).is_err()
        );
    }

    #[test]
    fn same_calls_give_the_same_motion() {
        let run = || {
            let mut r = lwr();
            r.command_joints(&[0.2; 7], 3 * MS).unwrap();
            (1..50u64)
                .map(|k| r.read_joints(k * 7 * MS + 13).unwrap().position[3])
                .collect::<Vec<_>>()
        };
        assert_eq!(run(), run());
    }
}
