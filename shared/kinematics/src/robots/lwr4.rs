//! KUKA LWR4+ (7-DoF), standard D-H.
//!
//! Seed 000 (Su et al., IEEE Access 2019, §II) models its slave, a KUKA LWR4+, with
//! standard D-H parameters "as presented in \[19\], \[33\]" and shows them only as a figure
//! (Fig. 1, not in the text we have). We use the table of its reference \[19\] (Gaz, Flacco
//! & De Luca, *Identifying the dynamic model used by the KUKA LWR*, ICRA 2014, Table I):
//! `a = 0` for all joints, `α = π/2, −π/2, −π/2, π/2, π/2, −π/2, 0`, `d3 = 0.4 m`
//! (upper arm), `d5 = 0.39 m` (forearm), with
//!
//! - `d1 = 0.3105 m`, base plate to shoulder axis: \[19\] puts its frame 0 at the shoulder;
//!   0.3105 m is the KUKA dimension drawing value as carried by the KUKA LWR 4+ robot
//!   description of ISIR (`kuka-isir/rtt_lwr`, `lwr.urdf.xacro`: 0.102 + 0.2085 m). Papers
//!   also round it to 0.31 m.
//! - `d7 = 0.078 m`, last axis to the flange (same description: joint 6 → 7 offset).
//!
//! Limits (KUKA LBR 4+ specification, "range of motion" and "speed with rated payload"):
//! A1, A3, A5, A7 ±170°; A2, A4, A6 ±120°; speeds 110, 110, 128, 128, 204, 184, 184 °/s.
//! The ranges agree with the ISIR description; the speeds we could not check against the
//! KUKA sheet here (that description uses 112.5 °/s, 180 °/s for A5) and are quoted from
//! the commonly cited specification — treat them as unverified.
//!
//! At `q = 0` the arm stands straight up (all twists cancel), the flange at
//! `z = 0.3105 + 0.4 + 0.39 + 0.078 = 1.1785 m` with the base orientation.

use std::f64::consts::FRAC_PI_2;

use crate::chain::{DhConvention, DhJoint, JointLimits, Placement, SerialChain};

/// Base plate to shoulder axis (m); see the module doc for the source.
pub const LWR4_D1: f64 = 0.3105;
/// Shoulder to elbow (m), \[19\] Table I.
pub const LWR4_D3: f64 = 0.4;
/// Elbow to wrist (m), \[19\] Table I.
pub const LWR4_D5: f64 = 0.39;
/// Wrist to flange (m).
pub const LWR4_D7: f64 = 0.078;

/// The KUKA LWR4+ chain (flange as tool point; set a tool with
/// [`SerialChain::with_tool`]).
pub fn lwr4_plus() -> SerialChain {
    let alpha = [
        FRAC_PI_2, -FRAC_PI_2, -FRAC_PI_2, FRAC_PI_2, FRAC_PI_2, -FRAC_PI_2, 0.0,
    ];
    let d = [LWR4_D1, 0.0, LWR4_D3, 0.0, LWR4_D5, 0.0, LWR4_D7];
    let range_deg = [170.0, 120.0, 170.0, 120.0, 170.0, 120.0, 170.0];
    let speed_deg_s = [110.0, 110.0, 128.0, 128.0, 204.0, 184.0, 184.0];
    let joints = (0..7)
        .map(|i| {
            let lim = JointLimits::degrees(-range_deg[i], range_deg[i], speed_deg_s[i]);
            DhJoint::revolute(0.0, alpha[i], d[i], 0.0, lim)
        })
        .collect();
    SerialChain {
        name: "KUKA LWR4+".into(),
        convention: DhConvention::Standard,
        joints,
        base: Placement::default(),
        flange: Placement::default(),
        tool: Placement::default(),
    }
}

/// The straight-up home configuration.
pub fn lwr4_home() -> Vec<f64> {
    vec![0.0; 7]
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{UnitQuaternion, Vector3};

    fn close(a: Vector3<f64>, b: Vector3<f64>) -> bool {
        (a - b).norm() < 1e-9
    }

    #[test]
    fn zero_pose_is_straight_up() {
        let t = lwr4_plus().tool_pose(&lwr4_home());
        assert!(close(t.position, Vector3::new(0.0, 0.0, 1.1785)), "{t:?}");
        assert!(t.rotation.angle() < 1e-12);
    }

    #[test]
    fn shoulder_bent_by_a_right_angle() {
        // Hand computation: joint 2 turns about z1. z1 = Rx(π/2)·z0 = −y0, through the
        // shoulder at (0, 0, 0.3105). Everything above the shoulder (0.4 + 0.39 + 0.078 =
        // 0.868 m along +z) turns by +90° about −y, which takes +z to −x:
        // flange at (−0.868, 0, 0.3105), its z axis along −x.
        let mut q = lwr4_home();
        q[1] = FRAC_PI_2;
        let t = lwr4_plus().tool_pose(&q);
        assert!(
            close(t.position, Vector3::new(-0.868, 0.0, 0.3105)),
            "{t:?}"
        );
        assert!(close(t.rotation * Vector3::z(), -Vector3::x()));
    }

    #[test]
    fn jacobian_with_the_shoulder_bent_by_hand() {
        // Hand computation at q2 = π/2 (flange at p = (−0.868, 0, 0.3105), see above):
        // joint 1 turns about +z through the origin: [z × p; z] = [(0, −0.868, 0); z];
        // joint 2 about −y through the shoulder o1 = (0, 0, 0.3105):
        // [−y × (p − o1); −y] = [−y × (−0.868 x); −y] = [(0, 0, −0.868); −y];
        // joint 3 about the upper arm, now along −x, with the flange on that line:
        // [0; −x].
        let mut q = lwr4_home();
        q[1] = FRAC_PI_2;
        let j = lwr4_plus().jacobian(&q);
        let col = |i: usize| -> (Vector3<f64>, Vector3<f64>) {
            (
                j.fixed_view::<3, 1>(0, i).into_owned(),
                j.fixed_view::<3, 1>(3, i).into_owned(),
            )
        };
        let (v, w) = col(0);
        assert!(close(v, Vector3::new(0.0, -0.868, 0.0)), "{v}");
        assert!(close(w, Vector3::z()), "{w}");
        let (v, w) = col(1);
        assert!(close(v, Vector3::new(0.0, 0.0, -0.868)), "{v}");
        assert!(close(w, -Vector3::y()), "{w}");
        let (v, w) = col(2);
        assert!(close(v, Vector3::zeros()), "{v}");
        assert!(close(w, -Vector3::x()), "{w}");
    }

    #[test]
    fn elbow_bent_then_base_turned() {
        // Hand computation: joint 4 turns about z3. The twists before it add to
        // π/2 − π/2 − π/2 = −π/2, so z3 = Rx(−π/2)·z0 = +y0, through the elbow at
        // z = 0.3105 + 0.4 = 0.7105. The forearm and flange (0.39 + 0.078 = 0.468 m up)
        // turn +90° about +y, which takes +z to +x: flange at (0.468, 0, 0.7105), rotated
        // Ry(90°). Joint 1 at +90° then turns all of it about the vertical: x → y.
        let mut q = lwr4_home();
        q[3] = FRAC_PI_2;
        let t = lwr4_plus().tool_pose(&q);
        assert!(close(t.position, Vector3::new(0.468, 0.0, 0.7105)), "{t:?}");
        let ry = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), FRAC_PI_2);
        assert!(t.rotation.angle_to(&ry) < 1e-9);
        q[0] = FRAC_PI_2;
        let t = lwr4_plus().tool_pose(&q);
        assert!(close(t.position, Vector3::new(0.0, 0.468, 0.7105)), "{t:?}");
    }

    #[test]
    fn wrist_roll_only_turns_the_flange() {
        // Joint 7 spins about the flange's own axis: position and z axis unchanged.
        let mut q = vec![0.3, -0.4, 0.5, 1.0, -0.2, 0.6, 0.0];
        let chain = lwr4_plus();
        let a = chain.tool_pose(&q);
        q[6] = 1.2;
        let b = chain.tool_pose(&q);
        assert!(close(a.position, b.position));
        assert!(close(a.rotation * Vector3::z(), b.rotation * Vector3::z()));
        assert!((a.rotation.angle_to(&b.rotation) - 1.2).abs() < 1e-9);
        let rolled = a.rotation * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 1.2);
        assert!(
            rolled.angle_to(&b.rotation) < 1e-9,
            "about the flange's own z"
        );
    }

    #[test]
    fn limits_are_the_published_ones() {
        let chain = lwr4_plus();
        assert!(chain.check().is_ok());
        assert!((chain.joints[1].limits.max - 120f64.to_radians()).abs() < 1e-12);
        assert!((chain.joints[4].limits.max_velocity - 204f64.to_radians()).abs() < 1e-12);
        assert!(!chain.within_limits(&[0.0, 2.2, 0.0, 0.0, 0.0, 0.0, 0.0]));
    }
}
