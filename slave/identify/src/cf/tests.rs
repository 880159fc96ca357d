//! Unit tests of the seed 000 eq. 4 curve fit.
//!
//! The data are eq. 4's own forces; that its angles and forces are the simulator's is
//! checked against `teleop-plants` in `tests/tests/identify_vs_sensor_cf.rs`.
use super::*;

const TRUTH: Eq4Params = Eq4Params {
    mass_kg: 0.3434,
    deviation_rad: 1.401,
    offsets_n: [0.6, 1.1, 2.0],
};

/// A deterministic sweep: tool about straight down, tilted up to ~1 rad, turned about
/// the vertical.
fn sweep(n: usize, tilt: f64) -> Vec<UnitQuaternion<f64>> {
    (0..n)
        .map(|k| {
            let k = k as f64;
            let (r, p, y) = (
                tilt * (0.13 * k).sin(),
                tilt * (0.071 * k).cos(),
                3.0 * (0.011 * k).sin(),
            );
            UnitQuaternion::from_euler_angles(std::f64::consts::PI + r, p, y)
        })
        .collect()
}

fn quat_rows(q: &[UnitQuaternion<f64>]) -> Vec<[f64; 4]> {
    q.iter().map(|q| [q.w, q.i, q.j, q.k]).collect()
}

/// Forces by eq. 4 at the orientations' angles.
fn sim_forces(q: &[UnitQuaternion<f64>], p: &Eq4Params) -> Vec<[f64; 3]> {
    let g = Vector3::new(0.0, 0.0, -9.81);
    q.iter().map(|q| force(p, 9.81, &angles(q, &g))).collect()
}

fn max_abs_diff(a: &[[f64; 3]], b: &[[f64; 3]]) -> f64 {
    let d = a
        .iter()
        .zip(b)
        .flat_map(|(a, b)| (0..3).map(move |k| (a[k] - b[k]).abs()));
    d.fold(0.0, f64::max)
}

fn assert_close(found: &Eq4Params, want: &Eq4Params, tol: f64) {
    let (f, w) = (to_vec(found), to_vec(want));
    assert!(
        f.iter().zip(w).all(|(a, b)| (a - b).abs() < tol),
        "{found:?} vs {want:?}"
    );
}

#[test]
fn recovers_exact_parameters_from_noiseless_data() {
    let q = sweep(400, 1.0);
    let fit = fit(
        &quat_rows(&q),
        &sim_forces(&q, &TRUTH),
        &CfOptions::default(),
    )
    .unwrap();
    assert_close(&fit.params, &TRUTH, 1e-8);
    assert!(fit.report.final_cost < 1e-16, "{:?}", fit.report);
    let back = predict(&fit.params, &quat_rows(&q), [0.0, 0.0, -9.81]).unwrap();
    let worst = max_abs_diff(&back, &sim_forces(&q, &TRUTH));
    assert!(worst < 1e-8, "{worst}");
}

#[test]
fn converges_from_poor_starts_even_a_negative_mass() {
    let q = sweep(400, 1.0);
    let f = sim_forces(&q, &TRUTH);
    for (m, d) in [(1.0, -2.0), (-0.5, 0.0), (0.05, 3.0)] {
        let opts = CfOptions {
            initial: Some(Eq4Params {
                mass_kg: m,
                deviation_rad: d,
                offsets_n: [0.0; 3],
            }),
            ..CfOptions::default()
        };
        let fit = fit(&quat_rows(&q), &f, &opts).unwrap();
        assert_close(&fit.params, &TRUTH, 1e-8);
        assert!(fit.report.iterations > 2, "{:?}", fit.report);
    }
}

#[test]
fn refuses_degenerate_data_naming_the_parameter() {
    // θ₁ ≈ 0 everywhere: the tool hangs straight down and only turns about its axis.
    let q: Vec<_> = (0..200)
        .map(|k| {
            UnitQuaternion::from_euler_angles(std::f64::consts::PI + 1e-4, 0.0, 0.05 * k as f64)
        })
        .collect();
    let e = fit(
        &quat_rows(&q),
        &sim_forces(&q, &TRUTH),
        &CfOptions::default(),
    )
    .unwrap_err();
    assert!(
        matches!(
            e,
            CfError::Unidentifiable {
                parameter: "deviation_rad",
                ..
            }
        ),
        "{e}"
    );
    assert!(e.to_string().contains("`deviation_rad`"), "{e}");
}
