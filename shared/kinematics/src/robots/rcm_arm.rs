//! A 4-DoF remote-centre-of-motion arm like the MIS robotic arm of seed 002.
//!
//! Seed 002 (Ehrampoosh et al., Sensors 2022, §3.1, Fig. 1c) only says its instrument is
//! carried by "a 4-DOF robotic arm equipped with actuators that rotate the instrument in
//! roll, pitch, and yaw, as well as linearly along the instrument shaft", with "a double
//! parallelogram structure with a remote centre of motion (RCM)". It gives no dimensions,
//! D-H table or limits. This is therefore a generic RCM arm of our own, not that robot's
//! parameters: two rotations about axes through the RCM (yaw, then pitch — what a double
//! parallelogram realises), an insertion along the shaft and a roll about it.
//!
//! Geometry (base frame at the RCM, z up): at `q = 0` the shaft points straight down; the
//! yaw axis is the base y axis, the pitch axis the base −x axis (both horizontal, both
//! through the RCM), so the home pose is well away from the singularity where the shaft
//! lines up with the yaw axis (pitch = ±90°). The tool tip is at depth `q3` below the RCM
//! along the shaft. Modified D-H, built on a D-H frame 0 whose z is the yaw axis and whose
//! x is the shaft at home:
//!
//! | joint      | α    | a | θ offset | d   | kind      |
//! |------------|------|---|----------|-----|-----------|
//! | 1 yaw      | 0    | 0 | 0        | 0   | revolute  |
//! | 2 pitch    | −π/2 | 0 | π/2      | 0   | revolute  |
//! | 3 insertion| π/2  | 0 | 0        | q3  | prismatic |
//! | 4 roll     | 0    | 0 | 0        | 0   | revolute  |
//!
//! Limits are assumptions of this simulator: yaw ±60°, pitch ±45°, insertion 0–0.24 m,
//! roll ±170°; 1.5 rad/s, 1.5 rad/s, 0.1 m/s, 3 rad/s.

use std::f64::consts::FRAC_PI_2;

use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};
use teleop_hw::Iso;

use crate::chain::{DhConvention, DhJoint, JointLimits, Placement, SerialChain};

/// The RCM arm (tool point at the shaft tip).
pub fn rcm4_arm() -> SerialChain {
    let yaw = JointLimits::degrees(-60.0, 60.0, 1.5f64.to_degrees());
    let pitch = JointLimits::degrees(-45.0, 45.0, 1.5f64.to_degrees());
    let insertion = JointLimits {
        min: 0.0,
        max: 0.24,
        max_velocity: 0.1,
    };
    let roll = JointLimits::degrees(-170.0, 170.0, 3f64.to_degrees());
    SerialChain {
        name: "RCM arm (4-DoF)".into(),
        convention: DhConvention::Modified,
        joints: vec![
            DhJoint::revolute(0.0, 0.0, 0.0, 0.0, yaw),
            DhJoint::revolute(0.0, -FRAC_PI_2, 0.0, FRAC_PI_2, pitch),
            DhJoint::prismatic(0.0, FRAC_PI_2, 0.0, 0.0, insertion),
            DhJoint::revolute(0.0, 0.0, 0.0, 0.0, roll),
        ],
        base: rcm4_base(),
        flange: Placement::default(),
        tool: Placement::default(),
    }
}

/// D-H frame 0 in the base: x0 (shaft at home) → −z, y0 → −x, z0 (yaw axis) → +y.
fn rcm4_base() -> Placement {
    let r = Matrix3::from_columns(&[-Vector3::z(), -Vector3::x(), Vector3::y()]);
    let rotation = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r));
    Placement::from_iso(&Iso::new(Vector3::zeros(), rotation))
}

/// Home: shaft vertical, tip 0.1 m below the RCM.
pub fn rcm4_home() -> Vec<f64> {
    vec![0.0, 0.0, 0.1, 0.0]
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn close(a: Vector3<f64>, b: Vector3<f64>) -> bool {
        (a - b).norm() < 1e-12
    }

    #[test]
    fn home_points_straight_down() {
        let t = rcm4_arm().tool_pose(&rcm4_home());
        assert!(close(t.position, Vector3::new(0.0, 0.0, -0.1)), "{t:?}");
        assert!(close(t.rotation * Vector3::z(), -Vector3::z()));
    }

    #[test]
    fn yaw_swings_the_shaft_about_base_y() {
        // Hand computation: yaw θ turns the shaft (−z) about +y: Ry(θ)(0, 0, −1) =
        // (−sin θ, 0, −cos θ); at θ = 30°, 0.2 m in: (−0.1, 0, −0.1732).
        let t = rcm4_arm().tool_pose(&[30f64.to_radians(), 0.0, 0.2, 0.0]);
        let e = Vector3::new(-0.1, 0.0, -0.2 * 30f64.to_radians().cos());
        assert!(close(t.position, e), "{t:?}");
    }

    #[test]
    fn pitch_swings_the_shaft_about_base_minus_x() {
        // Hand computation in D-H frame 0: pitch φ turns the shaft x0 about z2 = y0:
        // (cos φ, 0, −sin φ) = cos φ·x0 − sin φ·z0, and x0 → −z, z0 → +y in the base:
        // (0, −sin φ, −cos φ). At φ = 45°, 0.1 m in: (0, −0.0707, −0.0707).
        let t = rcm4_arm().tool_pose(&[0.0, 45f64.to_radians(), 0.1, 0.0]);
        let h = 0.1 * std::f64::consts::FRAC_1_SQRT_2;
        assert!(close(t.position, Vector3::new(0.0, -h, -h)), "{t:?}");
    }

    #[test]
    fn roll_turns_the_tool_but_not_the_tip() {
        let chain = rcm4_arm();
        let a = chain.tool_pose(&[0.2, -0.3, 0.15, 0.0]);
        let b = chain.tool_pose(&[0.2, -0.3, 0.15, 1.0]);
        assert!(close(a.position, b.position));
        assert!((a.rotation.angle_to(&b.rotation) - 1.0).abs() < 1e-9);
        // As a rotation, not only an angle: the roll is about the tool's own z axis.
        let rolled = a.rotation * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 1.0);
        assert!(rolled.angle_to(&b.rotation) < 1e-9);
        assert!(chain.check().is_ok());
    }

    proptest! {
        #[test]
        fn rcm_stays_on_the_shaft_axis(y in -1.0..1.0f64, p in -0.78..0.78f64, d in 0.0..0.24f64, r in -3.0..3.0f64) {
            let t = rcm4_arm().tool_pose(&[y, p, d, r]);
            let z = t.rotation * Vector3::z();
            prop_assert!(t.position.cross(&z).norm() < 1e-12);
            // The tip is `d` down the shaft from the RCM: p = d·z_tool, as a vector.
            prop_assert!((t.position - d * z).norm() < 1e-12, "tip {}", t.position);
        }
    }
}
