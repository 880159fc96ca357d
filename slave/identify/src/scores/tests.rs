use super::*;

#[test]
fn tool_scores_are_the_metrics_of_the_loads() {
    let forces = [Vector3::new(1.0, 2.0, 3.0), Vector3::new(-1.0, 0.0, 0.5)];
    let torques = [Vector3::new(0.1, 0.0, 0.0), Vector3::zeros()];
    let off = Vector3::new(0.3, -0.4, 0.0);
    let loads: Vec<ToolLoad> = forces
        .iter()
        .zip(&torques)
        .map(|(f, t)| ToolLoad {
            force: f + off,
            torque: Some(*t),
        })
        .collect();
    let s = ToolScores::new(&loads, &forces, &torques).unwrap();
    assert!((s.force_rmse.x - 0.3).abs() < 1e-12 && (s.force_rmse.y - 0.4).abs() < 1e-12);
    assert_eq!(s.force_rmse.z, 0.0);
    assert!((s.force.mean - 0.5).abs() < 1e-12 && (s.force.max - 0.5).abs() < 1e-12);
    assert_eq!(s.torque.map(|t| t.max), Some(0.0));
    // A force-only model has no torque figures.
    let force_only: Vec<ToolLoad> = loads
        .iter()
        .map(|l| ToolLoad { torque: None, ..*l })
        .collect();
    let s = ToolScores::new(&force_only, &forces, &torques).unwrap();
    assert_eq!((s.torque_rmse, s.torque), (None, None));
    assert_eq!(
        ToolScores::new(&loads[..1], &forces, &torques),
        Err(MetricsError::LengthMismatch {
            predicted: 1,
            measured: 2
        })
    );
}

#[test]
fn narx_scores_are_seed_002s_figures_of_both_loops() {
    let target = [0.0, 1.0, 2.0, 3.0];
    let open = [0.0, 1.0, 2.0, 3.0];
    let closed = [0.5, 1.5, 2.5, 3.5];
    let s = NarxScores::new(&open, &closed, &target).unwrap();
    assert_eq!((s.open_loop.rmse, s.open_loop.samples), (0.0, 4));
    assert!((s.closed_loop.rmse - 0.5).abs() < 1e-12);
    assert!((s.closed_loop.error_mean - 0.5).abs() < 1e-12);
    assert!((s.closed_loop.slope - 1.0).abs() < 1e-12);
}
