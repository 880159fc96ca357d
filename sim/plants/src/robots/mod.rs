//! Simulated serial robots: joint servos moving a chain of `teleop_kinematics`.
//!
//! The kinematics themselves (D-H chains, forward kinematics, Jacobians and the robot
//! catalogue) are product code and live in the `teleop-kinematics` crate. Here
//! [`SimulatedRobot`] moves one of its chains through per-joint second-order servos in
//! fixed sub-steps, clamping commands to the position limits and speeds to the velocity
//! limits, and implements [`teleop_hw::JointStateSensor`],
//! [`teleop_hw::JointPositionActuator`] and [`teleop_hw::ToolPoseSensor`]. Time is always
//! passed in; nothing here reads a clock, spawns a thread or does I/O.

pub mod servo;

pub use servo::{JointServoConfig, SimulatedRobot, SimulatedRobotConfig};
