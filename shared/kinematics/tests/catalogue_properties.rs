//! Properties every robot of the catalogue must have, at random joint configurations
//! inside its limits, with a non-trivial tool and base: the geometric Jacobian is the
//! derivative of the forward kinematics (column by column, as vectors), a base placement
//! carries every frame rigidly, and a D-H table rewritten in the other convention gives
//! the same tool pose and Jacobian.

use nalgebra::{Matrix3, Matrix6xX, UnitQuaternion, Vector3, Vector6};
use proptest::prelude::*;
use teleop_hw::Iso;
use teleop_kinematics::{
    finite_difference_jacobian, DhConvention, DhJoint, Placement, RobotModel, SerialChain,
};

/// A configuration inside the limits from unit-interval fractions (kept off the stops).
fn config(chain: &SerialChain, u: &[f64]) -> Vec<f64> {
    chain
        .joints
        .iter()
        .zip(u)
        .map(|(j, f)| j.limits.min + (0.02 + 0.96 * f) * (j.limits.max - j.limits.min))
        .collect()
}

/// A pose from a translation and Euler angles.
fn pose(p: [f64; 3], rpy: [f64; 3]) -> Iso {
    let r = UnitQuaternion::from_euler_angles(rpy[0], rpy[1], rpy[2]);
    Iso::new(Vector3::from(p), r)
}

fn arb_pose(reach: f64) -> impl Strategy<Value = Iso> {
    let p = prop::array::uniform3(-reach..reach);
    let rpy = prop::array::uniform3(-3.0..3.0f64);
    (p, rpy).prop_map(|(p, rpy)| pose(p, rpy))
}

fn arb_fractions() -> impl Strategy<Value = Vec<f64>> {
    prop::collection::vec(0.0..1.0f64, 7)
}

/// Every catalogue robot, carrying `tool`.
fn catalogue_with(tool: &Iso) -> Vec<SerialChain> {
    RobotModel::catalogue()
        .iter()
        .map(|m| m.chain().with_tool(Placement::from_iso(tool)))
        .collect()
}

fn assert_columns_match(name: &str, a: &Matrix6xX<f64>, b: &Matrix6xX<f64>, tol: f64) {
    for (i, (ca, cb)) in a.column_iter().zip(b.column_iter()).enumerate() {
        let gap = (ca - cb).amax();
        assert!(gap < tol, "{name}: column {i}: {ca} vs {cb}");
    }
}

fn assert_same_pose(name: &str, a: &Iso, b: &Iso, tol: f64) {
    let dp = a.position - b.position;
    assert!(dp.amax() < tol, "{name}: {} vs {}", a.position, b.position);
    let da = a.rotation.angle_to(&b.rotation);
    assert!(da < tol, "{name}: rotations {da} rad apart");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn every_catalogue_jacobian_matches_finite_differences(
        u in arb_fractions(),
        tool in arb_pose(0.15),
    ) {
        for chain in catalogue_with(&tool) {
            let q = config(&chain, &u);
            let analytic = chain.jacobian(&q);
            let numeric = finite_difference_jacobian(&chain, &q, 1e-6);
            assert_columns_match(&chain.name, &analytic, &numeric, 1e-6);
        }
    }

    #[test]
    fn every_catalogue_twist_predicts_the_tool_motion(
        u in arb_fractions(),
        qd in prop::collection::vec(-1.0..1.0f64, 7),
        tool in arb_pose(0.15),
    ) {
        for chain in catalogue_with(&tool) {
            let q = config(&chain, &u);
            let qd = &qd[..chain.dof()];
            let h = 1e-6;
            let step = |s: f64| -> Vec<f64> { q.iter().zip(qd).map(|(a, b)| a + s * b).collect() };
            let (tp, tm) = (chain.tool_pose(&step(h)), chain.tool_pose(&step(-h)));
            let v = (tp.position - tm.position) / (2.0 * h);
            let w = (tp.rotation * tm.rotation.inverse()).scaled_axis() / (2.0 * h);
            let expected = Vector6::new(v.x, v.y, v.z, w.x, w.y, w.z);
            let twist = chain.tool_twist(&q, qd);
            prop_assert!((twist - expected).amax() < 1e-6, "{}: {} vs {}", chain.name, twist, expected);
        }
    }

    #[test]
    fn a_base_placement_carries_every_frame_and_the_jacobian_rigidly(
        u in arb_fractions(),
        tool in arb_pose(0.15),
        mount in arb_pose(1.0),
    ) {
        for chain in catalogue_with(&tool) {
            let q = config(&chain, &u);
            let mut mounted = chain.clone();
            mounted.base = Placement::from_iso(&mount.compose(&chain.base.iso()));
            let (a, b) = (chain.poses(&q), mounted.poses(&q));
            for (fa, fb) in a.frames.iter().zip(&b.frames) {
                assert_same_pose(&chain.name, &mount.compose(fa), fb, 1e-12);
            }
            assert_same_pose(&chain.name, &mount.compose(&a.flange), &b.flange, 1e-12);
            assert_same_pose(&chain.name, &mount.compose(&a.tool), &b.tool, 1e-12);
            let r = mount.rotation.to_rotation_matrix().into_inner();
            let rotated = rotate_twists(&r, &chain.jacobian(&q));
            assert_columns_match(&chain.name, &rotated, &mounted.jacobian(&q), 1e-12);
        }
    }

    #[test]
    fn a_table_rewritten_in_the_other_convention_is_the_same_robot(
        u in arb_fractions(),
        tool in arb_pose(0.15),
    ) {
        for chain in catalogue_with(&tool) {
            let q = config(&chain, &u);
            let other = match chain.convention {
                DhConvention::Standard => standard_to_modified(&chain),
                DhConvention::Modified => modified_to_standard(&chain),
            };
            prop_assert_ne!(other.convention, chain.convention);
            assert_same_pose(&chain.name, &chain.tool_pose(&q), &other.tool_pose(&q), 1e-12);
            assert_columns_match(&chain.name, &chain.jacobian(&q), &other.jacobian(&q), 1e-12);
        }
    }
}

/// Each column `[v; ω]` of `jac` re-expressed through the rotation `r`.
fn rotate_twists(r: &Matrix3<f64>, jac: &Matrix6xX<f64>) -> Matrix6xX<f64> {
    let mut out = jac.clone();
    for i in 0..jac.ncols() {
        let v = r * jac.fixed_view::<3, 1>(0, i);
        let w = r * jac.fixed_view::<3, 1>(3, i);
        out.fixed_view_mut::<3, 1>(0, i).copy_from(&v);
        out.fixed_view_mut::<3, 1>(3, i).copy_from(&w);
    }
    out
}

/// `Tx(a)·Rx(α)` (equal to `Rx(α)·Tx(a)`) as a pose.
fn twist_link(a: f64, alpha: f64) -> Iso {
    let r = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), alpha);
    Iso::new(Vector3::new(a, 0.0, 0.0), r)
}

/// The same robot in the modified convention: row `i` takes the `a, α` of standard row
/// `i − 1` (row 1 none), and the last row's `Tx(a_n) Rx(α_n)` moves into the flange.
fn standard_to_modified(chain: &SerialChain) -> SerialChain {
    let mut out = chain.clone();
    out.convention = DhConvention::Modified;
    let shifted = std::iter::once((0.0, 0.0)).chain(chain.joints.iter().map(|j| (j.a, j.alpha)));
    out.joints = chain
        .joints
        .iter()
        .zip(shifted)
        .map(|(j, (a, alpha))| DhJoint { a, alpha, ..*j })
        .collect();
    let last = chain.joints.last().unwrap();
    let flange = twist_link(last.a, last.alpha).compose(&chain.flange.iso());
    out.flange = Placement::from_iso(&flange);
    out
}

/// The same robot in the standard convention: row `i` takes the `a, α` of modified row
/// `i + 1` (the last row none), and row 1's `Rx(α_0) Tx(a_0)` moves into the base.
fn modified_to_standard(chain: &SerialChain) -> SerialChain {
    let mut out = chain.clone();
    out.convention = DhConvention::Standard;
    let next = chain
        .joints
        .iter()
        .skip(1)
        .map(|j| (j.a, j.alpha))
        .chain(std::iter::once((0.0, 0.0)));
    out.joints = chain
        .joints
        .iter()
        .zip(next)
        .map(|(j, (a, alpha))| DhJoint { a, alpha, ..*j })
        .collect();
    let first = chain.joints[0];
    let base = chain.base.iso().compose(&twist_link(first.a, first.alpha));
    out.base = Placement::from_iso(&base);
    out
}
