//! Seed 000 eq. 4 curve fitting (`teleop_identify::cf`) against the simulator's own eq. 4
//! and its simulated F/T sensor (`teleop_plants::sensor`): the angles are the simulator's,
//! and a noiseless, untilted sensor is fitted exactly.

use nalgebra::{UnitQuaternion, Vector3};
use teleop_identify::cf::{angles, fit, predict, CfOptions, Eq4Params};
use teleop_plants::sensor::eq4::eq4_angles;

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

fn max_abs_diff(a: &[[f64; 3]], b: &[[f64; 3]]) -> f64 {
    let d = a
        .iter()
        .zip(b)
        .flat_map(|(a, b)| (0..3).map(move |k| (a[k] - b[k]).abs()));
    d.fold(0.0, f64::max)
}

fn to_vec(p: &Eq4Params) -> [f64; 5] {
    let [a, b, c] = p.offsets_n;
    [p.mass_kg, p.deviation_rad, a, b, c]
}

fn assert_close(found: &Eq4Params, want: &Eq4Params, tol: f64) {
    let (f, w) = (to_vec(found), to_vec(want));
    assert!(
        f.iter().zip(w).all(|(a, b)| (a - b).abs() < tol),
        "{found:?} vs {want:?}"
    );
}

#[test]
fn angles_are_the_simulators() {
    let g = Vector3::new(0.0, 0.0, -9.81);
    for q in sweep(500, 1.2) {
        let (t1, t2) = eq4_angles(&q, &g);
        let a = angles(&q, &g);
        assert!(
            (a.theta1 - t1).abs() < 1e-7 && (a.theta2 - t2).abs() < 1e-9,
            "{a:?}"
        );
    }
}

#[test]
fn fits_the_simulators_noiseless_untilted_sensor_exactly() {
    use teleop_plants::sensor::{FtModel, FtSensorConfig, ReadingInputs, SensorParams};
    let mut cfg = FtSensorConfig {
        sensor: SensorParams::ideal(),
        ..FtSensorConfig::default()
    };
    cfg.sensor.force_offset_n = TRUTH.offsets_n;
    let model = FtModel::new(&cfg);
    let q = sweep(2000, 1.1);
    let zero = teleop_plants::sensor::dynamics::zero();
    let f: Vec<[f64; 3]> = q
        .iter()
        .map(|q| {
            model
                .noiseless(&ReadingInputs::at_rest(*q), &zero)
                .force
                .into()
        })
        .collect();
    let fit = fit(&quat_rows(&q), &f, &CfOptions::default()).unwrap();
    assert_close(&fit.params, &TRUTH, 1e-8);
    let back = predict(&fit.params, &quat_rows(&q), cfg.gravity_m_s2).unwrap();
    let worst = max_abs_diff(&back, &f);
    assert!(worst < 1e-6, "{worst} N");
}
