//! MC²E, the 4-DoF spherical remote-centre-of-motion robot of seed 001 (Zemiti et al.,
//! *Mechatronic Design of a New Robot for Force Control in Minimally Invasive Surgery*, §III).
//!
//! Table III (modified D-H, rows `α, a, Θ, d`):
//!
//! | transform | α    | a | Θ  | d    |
//! |-----------|------|---|----|------|
//! | T 0→1     | α1   | 0 | Θ1 | 0    |
//! | T 1→2     | −α1  | 0 | Θ2 | 0    |
//! | T 2→3     | −α2  | 0 | Θ3 | 0    |
//! | T 3→4     | 0    | 0 | 0  | −d4  |
//!
//! Θ1, Θ2 turn the spherical lower part, whose axes meet at the trocar centre (the fulcrum,
//! origin of F0); Θ3 turns the instrument about its own axis z3; d4 translates it along
//! that axis. Every `a` and every `d` but the last are zero, so O1 = O2 = O3 = the fulcrum and
//! the instrument tip `x = −d4 · z3` lies on the instrument axis through it for every
//! configuration.
//!
//! **Not given by the paper:** the numerical values of α1 and α2 (Table III keeps them as
//! symbols; the text only says \[22\] uses "the same DH parameters, up to a few degrees"),
//! and the joint and speed limits (only that Θ2 = π is out of reach, and Table I's
//! configurations Θ1 = 60°, Θ2 = 100°). The defaults here, α1 = α2 = 45°, Θ1 ∈ ±90°,
//! Θ2 ∈ ±120°, Θ3 ∈ ±180°, d4 ∈ [0, 0.2] m, 1 rad/s, 1 rad/s, 3 rad/s and 0.05 m/s, are
//! assumptions of this simulator.

use std::f64::consts::{FRAC_PI_4, PI};

use nalgebra::{Matrix4, Matrix6x4, UnitQuaternion, Vector3, Vector6};
use serde::{Deserialize, Serialize};
use teleop_hw::Iso;

use crate::chain::{DhConvention, DhJoint, JointLimits, Placement, SerialChain};

fn d_alpha() -> f64 {
    FRAC_PI_4
}

/// Which singularity of seed 001 a configuration is at.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mc2eSingularity {
    /// Eq. 4, `d4 = 0`: the tip is at the fulcrum (second order: the rank drops by two).
    TipAtFulcrum,
    /// Eq. 5, `Θ2 = ±kπ`: the axes z1, z2 and the instrument axis z3 are coplanar.
    CoplanarAxes,
}

/// The MC²E geometry: the two twist angles of Table III.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Mc2e {
    /// α1 (rad): angle between z0 and the first joint axis (and, negated, z1 to z2).
    #[serde(default = "d_alpha")]
    pub alpha1_rad: f64,
    /// α2 (rad): angle between the second joint axis and the instrument axis.
    #[serde(default = "d_alpha")]
    pub alpha2_rad: f64,
}

impl Default for Mc2e {
    fn default() -> Self {
        Self {
            alpha1_rad: d_alpha(),
            alpha2_rad: d_alpha(),
        }
    }
}

fn rx(a: f64) -> UnitQuaternion<f64> {
    UnitQuaternion::from_axis_angle(&Vector3::x_axis(), a)
}
fn rz(a: f64) -> UnitQuaternion<f64> {
    UnitQuaternion::from_axis_angle(&Vector3::z_axis(), a)
}

impl Mc2e {
    /// Checks the values; returns the offending field and why.
    pub fn check(&self) -> Result<(), (&'static str, String)> {
        for (k, v) in [
            ("alpha1_rad", self.alpha1_rad),
            ("alpha2_rad", self.alpha2_rad),
        ] {
            if !(v.is_finite() && v.sin().abs() > 1e-6) {
                return Err((
                    k,
                    format!("must be finite and not a multiple of π, got {v}"),
                ));
            }
        }
        Ok(())
    }

    /// Table III as a generic chain (joints Θ1, Θ2, Θ3, d4; d4 enters reversed).
    pub fn chain(&self) -> SerialChain {
        let (a1, a2) = (self.alpha1_rad, self.alpha2_rad);
        let theta1 = JointLimits::degrees(-90.0, 90.0, 1f64.to_degrees());
        let theta2 = JointLimits::degrees(-120.0, 120.0, 1f64.to_degrees());
        let theta3 = JointLimits::symmetric(PI, 3.0);
        let insertion = JointLimits {
            min: 0.0,
            max: 0.2,
            max_velocity: 0.05,
        };
        let mut d4 = DhJoint::prismatic(0.0, 0.0, 0.0, 0.0, insertion);
        d4.reversed = true;
        SerialChain {
            name: "MC2E".into(),
            convention: DhConvention::Modified,
            joints: vec![
                DhJoint::revolute(0.0, a1, 0.0, 0.0, theta1),
                DhJoint::revolute(0.0, -a1, 0.0, 0.0, theta2),
                DhJoint::revolute(0.0, -a2, 0.0, 0.0, theta3),
                d4,
            ],
            base: Placement::default(),
            flange: Placement::default(),
            tool: Placement::default(),
        }
    }

    /// A configuration away from both singularities: Θ2 = 30°, tip 50 mm past the fulcrum.
    pub fn home() -> Vec<f64> {
        vec![0.0, 30f64.to_radians(), 0.0, 0.05]
    }

    /// Rotations `R_{0→1}, R_{0→2}, R_{0→3}` at `q = [Θ1, Θ2, Θ3, d4]`.
    fn rotations(&self, q: &[f64; 4]) -> [UnitQuaternion<f64>; 3] {
        let r1 = rx(self.alpha1_rad) * rz(q[0]);
        let r2 = r1 * rx(-self.alpha1_rad) * rz(q[1]);
        let r3 = r2 * rx(-self.alpha2_rad) * rz(q[2]);
        [r1, r2, r3]
    }

    /// The joint axes z1, z2, z3 (the last is the instrument axis) in F0.
    pub fn axes(&self, q: &[f64; 4]) -> [Vector3<f64>; 3] {
        self.rotations(q).map(|r| r * Vector3::z())
    }

    /// Eq. 1: `T_{0→4} = T_{0→1} T_{1→2} T_{2→3} T_{3→4}`, in closed form: orientation
    /// `R_{0→3}` (T 3→4 is a pure translation) and tip `x = −d4 · z3`.
    ///
    /// The pose is the instrument frame F4 in F0 (the robot base frame, at the fulcrum).
    pub fn forward(&self, q: &[f64; 4]) -> Iso {
        let r3 = self.rotations(q)[2];
        let x = -q[3] * (r3 * Vector3::z());
        Iso::new(x, r3)
    }

    /// Eq. 3: the Jacobian mapping `[Θ̇1, Θ̇2, Θ̇3, ḋ4]` to the twist `[⁰v(O4); ⁰ω]`. All
    /// three rotation axes pass through the fulcrum, so column `i ≤ 3` is
    /// `[zᵢ × x; zᵢ] = [−d4 zᵢ × z3; zᵢ]` and the insertion column is `[−z3; 0]`.
    pub fn jacobian(&self, q: &[f64; 4]) -> Matrix6x4<f64> {
        let [z1, z2, z3] = self.axes(q);
        let x = -q[3] * z3;
        let col = |lin: Vector3<f64>, ang: Vector3<f64>| {
            Vector6::new(lin.x, lin.y, lin.z, ang.x, ang.y, ang.z)
        };
        Matrix6x4::from_columns(&[
            col(z1.cross(&x), z1),
            col(z2.cross(&x), z2),
            col(Vector3::zeros(), z3),
            col(-z3, Vector3::zeros()),
        ])
    }

    /// The Jacobian of the task vector of eq. 2, `p = [x(Θ1, Θ2, d4); Θ3]`: the linear
    /// rows of eq. 3 on top, then `∂Θ3/∂q = [0, 0, 1, 0]`.
    pub fn task_jacobian(&self, q: &[f64; 4]) -> Matrix4<f64> {
        let j = self.jacobian(q);
        let mut t = Matrix4::zeros();
        t.fixed_view_mut::<3, 4>(0, 0)
            .copy_from(&j.fixed_view::<3, 4>(0, 0));
        t[(3, 2)] = 1.0;
        t
    }

    /// `det` of [`Mc2e::task_jacobian`] in closed form: expanding along the Θ3 row and using
    /// `det(a×c, b×c, c) = det(a, b, c)` for unit `c` gives `d4² · det(z1, z2, z3)`, and in
    /// F1 `det(z1, z2, z3) = sin α1 · sin α2 · sin Θ2`. It vanishes exactly at eqs. 4–5.
    pub fn task_determinant(&self, q: &[f64; 4]) -> f64 {
        q[3] * q[3] * self.alpha1_rad.sin() * self.alpha2_rad.sin() * q[1].sin()
    }

    /// The singularity test of §III: eq. 4 (`|d4| ≤ tol_m`) first, then eq. 5
    /// (`|sin Θ2| ≤ tol_rad`, i.e. Θ2 within `tol_rad` of a multiple of π).
    pub fn singularity(&self, q: &[f64; 4], tol_m: f64, tol_rad: f64) -> Option<Mc2eSingularity> {
        if q[3].abs() <= tol_m {
            Some(Mc2eSingularity::TipAtFulcrum)
        } else if q[1].sin().abs() <= tol_rad.sin() {
            Some(Mc2eSingularity::CoplanarAxes)
        } else {
            None
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::chain::finite_difference_jacobian;
    use proptest::prelude::*;

    fn arb_q() -> impl Strategy<Value = [f64; 4]> {
        (-1.5..1.5f64, -2.0..2.0f64, -3.0..3.0f64, -0.05..0.2f64)
            .prop_map(|(a, b, c, d)| [a, b, c, d])
    }

    fn arb_mc2e() -> impl Strategy<Value = Mc2e> {
        (0.2..1.4f64, 0.2..1.4f64).prop_map(|(alpha1_rad, alpha2_rad)| Mc2e {
            alpha1_rad,
            alpha2_rad,
        })
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(128))]

        #[test]
        fn closed_form_matches_the_generic_chain(m in arb_mc2e(), q in arb_q()) {
            let a = m.forward(&q);
            let b = m.chain().tool_pose(&q);
            prop_assert!((a.position - b.position).norm() < 1e-12);
            prop_assert!(a.rotation.angle_to(&b.rotation) < 1e-9);
            let ja = m.jacobian(&q);
            let jb = m.chain().jacobian(&q);
            let jf = finite_difference_jacobian(&m.chain(), &q, 1e-6);
            prop_assert!((ja - jb).abs().max() < 1e-12);
            prop_assert!((ja - jf).abs().max() < 1e-6);
        }

        #[test]
        fn the_instrument_axis_always_passes_through_the_fulcrum(m in arb_mc2e(), q in arb_q()) {
            let poses = m.chain().poses(&q);
            for f in &poses.frames[..4] {
                prop_assert!(f.position.norm() < 1e-12, "O0..O3 at the fulcrum");
            }
            // Distance from the fulcrum (origin) to the tool axis line: |p × z|.
            let p = poses.tool.position;
            let z = poses.tool.rotation * Vector3::z();
            prop_assert!(p.cross(&z).norm() < 1e-12);
            // The tip is at −d4 along the instrument axis, a vector, not just a distance.
            prop_assert!((p + q[3] * z).norm() < 1e-12, "tip {} not at −d4·z3", p);
        }

        #[test]
        fn task_determinant_is_the_closed_form(m in arb_mc2e(), q in arb_q()) {
            let det = m.task_jacobian(&q).determinant();
            prop_assert!((det - m.task_determinant(&q)).abs() < 1e-12, "{} vs {}", det, m.task_determinant(&q));
        }
    }

    #[test]
    fn home_and_a_hand_worked_configuration() {
        let m = Mc2e::default();
        // q = 0: R03 = Rx(α1) Rx(−α1) Rx(−α2) = Rx(−α2), so z3 = (0, sin α2, cos α2) and
        // the tip, 0.1 m in, is at −0.1 · z3 = (0, −0.0707, −0.0707) for α2 = 45°.
        let h = std::f64::consts::FRAC_1_SQRT_2;
        let t = m.forward(&[0.0, 0.0, 0.0, 0.1]);
        assert!((t.position - Vector3::new(0.0, -0.1 * h, -0.1 * h)).norm() < 1e-12);
        // Θ2 = π: z3 = Rx(α1)·Rx(−α1)·Rz(π)·Rx(−α2)·z = Rz(π)·(0, sin α2, cos α2)
        // = (0, −sin α2, cos α2): the tip is mirrored to (0, +0.0707, −0.0707).
        let t = m.forward(&[0.0, PI, 0.0, 0.1]);
        assert!((t.position - Vector3::new(0.0, 0.1 * h, -0.1 * h)).norm() < 1e-12);
        assert!(m.chain().within_limits(&Mc2e::home()));
        assert_eq!(
            m.singularity(&Mc2e::home().try_into().unwrap(), 1e-4, 1e-3),
            None
        );
    }

    #[test]
    fn singularities_drop_the_rank_as_the_paper_says() {
        let m = Mc2e {
            alpha1_rad: 0.9,
            alpha2_rad: 0.6,
        };
        let rank = |q: [f64; 4]| m.task_jacobian(&q).rank(1e-9);
        assert_eq!(rank([0.3, 0.7, 0.1, 0.08]), 4);
        // Eq. 4: d4 = 0, second order — two rows of the position part vanish.
        let q = [0.3, 0.7, 0.1, 0.0];
        assert_eq!(rank(q), 2);
        assert_eq!(
            m.singularity(&q, 1e-6, 1e-6),
            Some(Mc2eSingularity::TipAtFulcrum)
        );
        // Eq. 5: Θ2 = 0 and Θ2 = π, rank 3; the full 6×4 Jacobian of eq. 3 drops too.
        for t2 in [0.0, PI, -PI] {
            let q = [0.3, t2, 0.1, 0.08];
            assert_eq!(rank(q), 3);
            assert_eq!(m.jacobian(&q).rank(1e-9), 3);
            assert_eq!(
                m.singularity(&q, 1e-6, 1e-6),
                Some(Mc2eSingularity::CoplanarAxes)
            );
        }
        assert_eq!(m.singularity(&[0.3, 0.01, 0.1, 0.08], 1e-6, 1e-3), None);
    }

    #[test]
    fn check_refuses_degenerate_twists() {
        assert!(Mc2e::default().check().is_ok());
        let bad = Mc2e {
            alpha1_rad: 0.0,
            ..Mc2e::default()
        };
        assert_eq!(bad.check().unwrap_err().0, "alpha1_rad");
        let bad = Mc2e {
            alpha2_rad: f64::NAN,
            ..Mc2e::default()
        };
        assert_eq!(bad.check().unwrap_err().0, "alpha2_rad");
        assert!(Mc2e::default().chain().check().is_ok());
    }
}
