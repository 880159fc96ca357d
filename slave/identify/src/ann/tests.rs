use super::*;
use crate::lm::StopReason;
use crate::metrics;
use crate::mlp::SplitMix64;
use crate::pairs::PairFault;
use nalgebra::Quaternion;
use nalgebra::Vector3;

const MASS: f64 = 0.34;
const OFFSETS: [f64; 3] = [0.6, 1.1, 2.0];

/// A hanging tool (flange z down, so θx ≈ ±π) tilted by up to ±0.8 rad about x and y
/// and turned by up to ±1 rad about the vertical.
fn orientations(n: usize, seed: u64) -> Vec<[f64; 4]> {
    let mut rng = SplitMix64::new(seed);
    let down = UnitQuaternion::from_euler_angles(PI, 0.0, 0.0);
    (0..n)
        .map(|_| {
            let (a, b) = (0.8 * rng.uniform_pm1(), 0.8 * rng.uniform_pm1());
            let yaw = rng.uniform_pm1();
            let q = UnitQuaternion::from_euler_angles(a, b, yaw) * down;
            [q.w, q.i, q.j, q.k]
        })
        .collect()
}

/// The tool's weight seen in the flange frame, `R_BFᵀ m g + offsets`, plus uniform noise.
fn forces(qs: &[[f64; 4]], noise: f64, seed: u64) -> Vec<[f64; 3]> {
    let mut rng = SplitMix64::new(seed);
    let g = Vector3::new(0.0, 0.0, -9.81 * MASS);
    qs.iter()
        .map(|q| {
            let q = UnitQuaternion::from_quaternion(Quaternion::new(q[0], q[1], q[2], q[3]));
            let f = q.inverse_transform_vector(&g);
            [0, 1, 2].map(|k| f[k] + OFFSETS[k] + noise * rng.uniform_pm1())
        })
        .collect()
}

#[test]
fn euler_convention_and_wrapping() {
    let q = UnitQuaternion::from_euler_angles(0.3, -0.2, 1.1);
    let a = euler_angles(&q);
    assert!((a[0] - 0.3).abs() < 1e-12 && (a[1] + 0.2).abs() < 1e-12);
    let r = nalgebra::Rotation3::from_axis_angle(&Vector3::z_axis(), 1.1)
        * nalgebra::Rotation3::from_axis_angle(&Vector3::y_axis(), -0.2)
        * nalgebra::Rotation3::from_axis_angle(&Vector3::x_axis(), 0.3);
    assert!((r.matrix() - q.to_rotation_matrix().matrix()).norm() < 1e-12);
    assert!((wrap_about(-3.1, 3.0) - (2.0 * PI - 3.1)).abs() < 1e-12);
    assert!((wrap_about(0.5, 0.0) - 0.5).abs() < 1e-15);
    let c = circular_means(&[[3.1, 0.0, 0.0], [-3.1, 0.0, 0.0]]);
    assert!((c[0].abs() - PI).abs() < 1e-9, "{c:?}");
}

#[test]
fn learns_rotated_gravity_with_ten_hidden_units() {
    let qs = orientations(2000, 1);
    let fs = forces(&qs, 0.0, 2);
    let t0 = std::time::Instant::now();
    let model = fit(&qs, &fs, 10, 7, 100).unwrap();
    let elapsed = t0.elapsed();
    let test_q = orientations(500, 3);
    let test_f = forces(&test_q, 0.0, 4);
    let rmse = metrics::axis_rmse(&model.predict(&test_q).unwrap(), &test_f).unwrap();
    println!(
        "rotated gravity, 10 hidden: test RMSE x {:.2e} y {:.2e} z {:.2e} mean {:.2e} N; \
         {} iterations, stop {:?}, {:.2?}",
        rmse.x, rmse.y, rmse.z, rmse.mean, model.report.iterations, model.report.stop, elapsed
    );
    assert_eq!((model.train_samples, model.validation_samples), (1715, 285));
    assert!(rmse.mean < 1e-2, "{rmse:?}");
    let q = UnitQuaternion::from_quaternion(Quaternion::from(nalgebra::Vector4::from([
        test_q[0][1],
        test_q[0][2],
        test_q[0][3],
        test_q[0][0],
    ])));
    assert_eq!(
        model.predict_one(&q),
        model.predict(&test_q[..1]).unwrap()[0]
    );
}

#[test]
fn early_stopping_ends_an_over_parameterised_fit_of_noisy_data() {
    let qs = orientations(240, 5);
    let fs = forces(&qs, 0.5, 6);
    let model = fit(&qs, &fs, 30, 1, 500).unwrap();
    let v = model.report.validation.unwrap();
    println!(
        "30 hidden on 240 noisy samples: stop {:?} after {} iterations, best at {}",
        model.report.stop, model.report.iterations, v.best_iteration
    );
    assert_eq!(model.report.stop, StopReason::ValidationFailures);
    assert_eq!(v.failures, MAX_VALIDATION_FAILURES);
    assert!(v.best_iteration + MAX_VALIDATION_FAILURES <= model.report.iterations);
}

#[test]
fn json_round_trip_and_determinism() {
    let qs = orientations(300, 8);
    let fs = forces(&qs, 0.05, 9);
    let model = fit(&qs, &fs, 4, 3, 30).unwrap();
    assert_eq!(model, fit(&qs, &fs, 4, 3, 30).unwrap());
    let text = serde_json::to_string(&model).unwrap();
    let back: AnnModel = serde_json::from_str(&text).unwrap();
    let (a, b) = (model.predict(&qs).unwrap(), back.predict(&qs).unwrap());
    for (fa, fb) in a.iter().zip(&b) {
        for k in 0..3 {
            assert!((fa[k] - fb[k]).abs() < 1e-12, "{fa:?} vs {fb:?}");
        }
    }
}

#[test]
fn refuses_bad_input() {
    let qs = orientations(100, 10);
    let fs = forces(&qs, 0.0, 11);
    assert_eq!(fit(&qs, &fs, 0, 0, 10), Err(AnnError::NoHiddenUnits));
    let needed = samples_needed(20);
    assert_eq!(needed, 20 * 4 + 3 * 21);
    let too_few = AnnError::TooFewSamples {
        found: 100,
        needed,
        hidden: 20,
    };
    assert_eq!(fit(&qs, &fs, 20, 0, 10), Err(too_few));
    assert!(matches!(
        fit(&qs[..99], &fs, 2, 0, 10),
        Err(AnnError::Input(PairFault::LengthMismatch { .. }))
    ));
    let mut bad_f = fs.clone();
    bad_f[17][1] = f64::NAN;
    let nf = AnnError::Input(PairFault::NonFinite {
        input: "force",
        index: 17,
    });
    assert_eq!(fit(&qs, &bad_f, 2, 0, 10), Err(nf));
    let mut bad_q = qs.clone();
    bad_q[5][0] = f64::INFINITY;
    let nf = AnnError::Input(PairFault::NonFinite {
        input: "orientation",
        index: 5,
    });
    assert_eq!(fit(&bad_q, &fs, 2, 0, 10), Err(nf));
    bad_q[5] = [1.0, 1.0, 0.0, 0.0];
    assert!(matches!(
        fit(&bad_q, &fs, 2, 0, 10),
        Err(AnnError::Input(PairFault::NotUnitQuaternion {
            index: 5,
            ..
        }))
    ));
    let model = fit(&qs, &fs, 2, 0, 5).unwrap();
    assert!(matches!(
        model.predict(&bad_q),
        Err(AnnError::Input(PairFault::NotUnitQuaternion { index: 5, norm }))
            if (norm - 2f64.sqrt()).abs() < 1e-12
    ));
}
