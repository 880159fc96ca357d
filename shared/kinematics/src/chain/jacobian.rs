//! The geometric Jacobian of a serial chain and a finite-difference reference for it.
//!
//! The geometric Jacobian (Siciliano, Sciavicco, Villani & Oriolo, *Robotics: Modelling,
//! Planning and Control*, eq. 3.30) maps joint velocities to the tool twist, both in the
//! robot base frame, linear part on top:
//!
//! `[v; ω] = J(q) q̇`, column `i` = `[z_i × (p_tool − p_i); z_i]` for a revolute joint and
//! `[z_i; 0]` for a prismatic one,
//!
//! where `z_i` is the joint's axis and `p_i` a point on it (standard convention: axis
//! `z_{i−1}` at origin `o_{i−1}`; modified convention: axis `z_i` at origin `o_i`). A
//! reversed joint's column changes sign.

use nalgebra::{DVector, Matrix6xX, Vector3, Vector6};

use super::{ChainPoses, DhConvention, JointKind, SerialChain};

impl SerialChain {
    /// The geometric Jacobian at `q` (6 × n, `[v; ω]` of the tool point in the base frame).
    ///
    /// # Panics
    /// If `q` does not hold one value per joint.
    pub fn jacobian(&self, q: &[f64]) -> Matrix6xX<f64> {
        self.jacobian_from(&self.poses(q))
    }

    /// The geometric Jacobian from poses already computed by [`SerialChain::poses`].
    pub fn jacobian_from(&self, poses: &ChainPoses) -> Matrix6xX<f64> {
        let p_tool = poses.tool.position;
        let mut jac = Matrix6xX::zeros(self.dof());
        for (i, joint) in self.joints.iter().enumerate() {
            let frame = match self.convention {
                DhConvention::Standard => &poses.frames[i],
                DhConvention::Modified => &poses.frames[i + 1],
            };
            let z = frame.rotation * Vector3::z();
            let (lin, ang) = match joint.kind {
                JointKind::Revolute => (z.cross(&(p_tool - frame.position)), z),
                JointKind::Prismatic => (z, Vector3::zeros()),
            };
            let col = Vector6::new(lin.x, lin.y, lin.z, ang.x, ang.y, ang.z) * joint.sign();
            jac.set_column(i, &col);
        }
        jac
    }

    /// The tool twist `[v; ω]` at `q` moving at `qd` (eq. 3.30 above times `q̇`), in the
    /// robot base frame (m/s, rad/s).
    ///
    /// # Panics
    /// If `q` or `qd` does not hold one value per joint.
    pub fn tool_twist(&self, q: &[f64], qd: &[f64]) -> Vector6<f64> {
        self.jacobian(q) * DVector::from_column_slice(qd)
    }
}

/// The Jacobian by central differences of the forward kinematics: the linear part from
/// the tool position, the angular part from `log(R(q + h eᵢ) R(q − h eᵢ)ᵀ) / 2h`. A check
/// for [`SerialChain::jacobian`], independent of its axis bookkeeping.
///
/// # Panics
/// If `q` does not hold one value per joint.
pub fn finite_difference_jacobian(chain: &SerialChain, q: &[f64], h: f64) -> Matrix6xX<f64> {
    let mut jac = Matrix6xX::zeros(chain.dof());
    for i in 0..chain.dof() {
        let mut plus = q.to_vec();
        let mut minus = q.to_vec();
        plus[i] += h;
        minus[i] -= h;
        let (tp, tm) = (chain.tool_pose(&plus), chain.tool_pose(&minus));
        let v = (tp.position - tm.position) / (2.0 * h);
        let w = (tp.rotation * tm.rotation.inverse()).scaled_axis() / (2.0 * h);
        jac.set_column(i, &Vector6::new(v.x, v.y, v.z, w.x, w.y, w.z));
    }
    jac
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::chain::Placement;
    use crate::robots::{lwr4::lwr4_plus, mc2e::Mc2e, panda::panda, rcm_arm::rcm4_arm};
    use proptest::prelude::*;

    /// A configuration inside the limits from unit-interval fractions.
    fn config(chain: &SerialChain, u: &[f64]) -> Vec<f64> {
        chain
            .joints
            .iter()
            .zip(u)
            .map(|(j, f)| j.limits.min + f * (j.limits.max - j.limits.min))
            .collect()
    }

    fn worst_gap(chain: &SerialChain, q: &[f64]) -> f64 {
        let analytic = chain.jacobian(q);
        let numeric = finite_difference_jacobian(chain, q, 1e-6);
        (analytic - numeric).abs().max()
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]

        #[test]
        fn lwr4_jacobian_matches_finite_differences(u in prop::collection::vec(0.0..1.0f64, 7)) {
            let chain = lwr4_plus().with_tool(Placement::translation(0.01, -0.02, 0.15));
            let gap = worst_gap(&chain, &config(&chain, &u));
            prop_assert!(gap < 1e-6, "gap {}", gap);
        }

        #[test]
        fn panda_jacobian_matches_finite_differences(u in prop::collection::vec(0.0..1.0f64, 7)) {
            let chain = panda().with_tool(Placement::translation(0.0, 0.03, 0.1));
            let gap = worst_gap(&chain, &config(&chain, &u));
            prop_assert!(gap < 1e-6, "gap {}", gap);
        }

        #[test]
        fn rcm_arms_jacobians_match_finite_differences(u in prop::collection::vec(0.0..1.0f64, 4)) {
            for chain in [Mc2e::default().chain(), rcm4_arm()] {
                let gap = worst_gap(&chain, &config(&chain, &u));
                prop_assert!(gap < 1e-6, "{}: gap {}", chain.name, gap);
            }
        }
    }

    #[test]
    fn twist_of_a_single_joint_is_its_column() {
        let chain = panda();
        let q = [0.1, -0.5, 0.2, -2.0, 0.3, 1.5, 0.4];
        let mut qd = [0.0; 7];
        qd[3] = 0.7;
        let twist = chain.tool_twist(&q, &qd);
        let col = chain.jacobian(&q).column(3) * 0.7;
        assert!((twist - col).norm() < 1e-12);
        // Joint 1 of the Panda rotates about the vertical base axis.
        let j = chain.jacobian(&q);
        assert!((j.fixed_view::<3, 1>(3, 0) - Vector3::z()).norm() < 1e-12);
    }
}
