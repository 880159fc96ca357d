//! Franka Emika Panda (7-DoF), modified D-H (Craig).
//!
//! Parameters from Franka's documentation ("Robot and interface specifications",
//! Denavit–Hartenberg parameters of the Panda, `frankaemika.github.io/docs`), rows
//! `a_{i−1}, d_i, α_{i−1}, θ_i`:
//!
//! | joint | a (m)   | d (m) | α (rad) |
//! |-------|---------|-------|---------|
//! | 1     | 0       | 0.333 | 0       |
//! | 2     | 0       | 0     | −π/2    |
//! | 3     | 0       | 0.316 | π/2     |
//! | 4     | 0.0825  | 0     | π/2     |
//! | 5     | −0.0825 | 0.384 | −π/2    |
//! | 6     | 0       | 0     | π/2     |
//! | 7     | 0.088   | 0     | π/2     |
//! | flange| 0       | 0.107 | 0       |
//!
//! Limits from the same documentation ("Limits for Panda"): q_max = 2.8973, 1.7628,
//! 2.8973, −0.0698, 2.8973, 3.7525, 2.8973 rad; q_min = −2.8973, −1.7628, −2.8973,
//! −3.0718, −2.8973, −0.0175, −2.8973 rad; q̇_max = 2.1750 rad/s (joints 1–4) and
//! 2.6100 rad/s (joints 5–7).

use std::f64::consts::{FRAC_PI_2, FRAC_PI_4};

use crate::chain::{DhConvention, DhJoint, JointLimits, Placement, SerialChain};

const Q_MIN: [f64; 7] = [
    -2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973,
];
const Q_MAX: [f64; 7] = [2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973];
const QD_MAX: [f64; 7] = [2.1750, 2.1750, 2.1750, 2.1750, 2.6100, 2.6100, 2.6100];

/// The Panda chain; the flange (d = 0.107 m along z7) is the tool point until a tool is
/// set with [`SerialChain::with_tool`].
pub fn panda() -> SerialChain {
    let a = [0.0, 0.0, 0.0, 0.0825, -0.0825, 0.0, 0.088];
    let d = [0.333, 0.0, 0.316, 0.0, 0.384, 0.0, 0.0];
    let alpha = [
        0.0, -FRAC_PI_2, FRAC_PI_2, FRAC_PI_2, -FRAC_PI_2, FRAC_PI_2, FRAC_PI_2,
    ];
    let joints = (0..7)
        .map(|i| {
            let lim = JointLimits {
                min: Q_MIN[i],
                max: Q_MAX[i],
                max_velocity: QD_MAX[i],
            };
            DhJoint::revolute(a[i], alpha[i], d[i], 0.0, lim)
        })
        .collect();
    SerialChain {
        name: "Franka Emika Panda".into(),
        convention: DhConvention::Modified,
        joints,
        base: Placement::default(),
        flange: Placement::translation(0.0, 0.0, 0.107),
        tool: Placement::default(),
    }
}

/// The "ready" pose Franka's examples move to, `[0, −π/4, 0, −3π/4, 0, π/2, π/4]`, inside
/// the limits (q = 0 is not: joint 4 must stay below −0.0698 rad).
pub fn panda_ready() -> Vec<f64> {
    vec![
        0.0,
        -FRAC_PI_4,
        0.0,
        -3.0 * FRAC_PI_4,
        0.0,
        FRAC_PI_2,
        FRAC_PI_4,
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Matrix3, Vector3};

    fn close(a: Vector3<f64>, b: Vector3<f64>) -> bool {
        (a - b).norm() < 1e-9
    }

    #[test]
    fn zero_pose_flange_by_hand() {
        // Hand computation, frame by frame (modified: Rx(α) Tx(a) then Rz(θ) Tz(d)):
        // o1 = (0, 0, 0.333); twists −π/2 then +π/2 give R3 = I, o3 = o1 + 0.316 z =
        // (0, 0, 0.649); a3 = 0.0825 along x → o4 = (0.0825, 0, 0.649), R4 = Rx(π/2);
        // a4 = −0.0825 along x, twist back to R5 = I, d5 = 0.384 up → o5 = (0, 0, 1.033);
        // R6 = Rx(π/2); a6 = 0.088 along x → o7 = (0.088, 0, 1.033), R7 = Rx(π), so z7
        // points down and the flange (0.107 along z7) is at (0.088, 0, 0.926) with
        // orientation diag(1, −1, −1).
        let t = panda().tool_pose(&[0.0; 7]);
        assert!(close(t.position, Vector3::new(0.088, 0.0, 0.926)), "{t:?}");
        let r = t.rotation.to_rotation_matrix().into_inner();
        assert!(
            (r - Matrix3::from_diagonal(&Vector3::new(1.0, -1.0, -1.0)))
                .abs()
                .max()
                < 1e-12
        );
    }

    #[test]
    fn elbow_at_minus_a_right_angle() {
        // Hand computation: joint 4 turns about z4 = Rx(π/2)·z = −y through
        // o4 = (0.0825, 0, 0.649). At q = 0 the flange is at o4 + (0.0055, 0, 0.277)
        // (0.088 − 0.0825 across, 0.384 − 0.107 up). q4 = −π/2 about −y is +π/2 about +y,
        // (x, y, z) → (z, y, −x): offset (0.277, 0, −0.0055), flange at
        // (0.3595, 0, 0.6435); the flange z axis (−z at q = 0) turns to −x.
        let mut q = [0.0; 7];
        q[3] = -FRAC_PI_2;
        let t = panda().tool_pose(&q);
        assert!(
            close(t.position, Vector3::new(0.3595, 0.0, 0.6435)),
            "{t:?}"
        );
        assert!(close(t.rotation * Vector3::z(), -Vector3::x()));
    }

    #[test]
    fn shoulder_at_a_right_angle_then_base_turned() {
        // Hand computation: joint 2 turns about z2 = Rx(−π/2)·z = +y through
        // o2 = (0, 0, 0.333). The flange offset from o2 at q = 0 is (0.088, 0, 0.593);
        // +π/2 about +y gives (0.593, 0, −0.088): flange at (0.593, 0, 0.245), z axis −x.
        // Joint 1 at +π/2 turns it about the vertical: (0, 0.593, 0.245), z axis −y.
        let mut q = [0.0; 7];
        q[1] = FRAC_PI_2;
        let t = panda().tool_pose(&q);
        assert!(close(t.position, Vector3::new(0.593, 0.0, 0.245)), "{t:?}");
        assert!(close(t.rotation * Vector3::z(), -Vector3::x()));
        q[0] = FRAC_PI_2;
        let t = panda().tool_pose(&q);
        assert!(close(t.position, Vector3::new(0.0, 0.593, 0.245)), "{t:?}");
        assert!(close(t.rotation * Vector3::z(), -Vector3::y()));
    }

    #[test]
    fn limits_are_franka_s_and_ready_is_inside_them() {
        let chain = panda();
        assert!(chain.check().is_ok());
        assert!(chain.within_limits(&panda_ready()));
        assert!(
            !chain.within_limits(&[0.0; 7]),
            "q4 = 0 is past its upper limit"
        );
        assert_eq!(chain.joints[3].limits.max, -0.0698);
        assert_eq!(chain.joints[6].limits.max_velocity, 2.61);
    }
}
