use nalgebra::{UnitQuaternion, Vector3};

use super::training::{Data, Scratch};
use super::*;

/// Uniform in [−s, s)³.
fn vec3(rng: &mut SplitMix64, s: f64) -> Vector3<f64> {
    Vector3::new(rng.uniform_pm1(), rng.uniform_pm1(), rng.uniform_pm1()) * s
}

/// A random motion state, the tool within 1 rad of upright (a scaled axis in the unit ball).
fn state(rng: &mut SplitMix64) -> MotionState {
    let axis = loop {
        let v = vec3(rng, 1.0);
        if v.norm() <= 1.0 {
            break v;
        }
    };
    MotionState {
        orientation: UnitQuaternion::from_scaled_axis(axis),
        angular_velocity: vec3(rng, 1.0),
        angular_acceleration: vec3(rng, 2.0),
        linear_acceleration: vec3(rng, 2.0),
    }
}

/// A smooth known wrench: a tool's gravity and inertial load in the sensor frame plus a
/// bounded nonlinear term of the angular velocity, with `noise` (N, N·m) added.
fn wrench(s: &MotionState, rng: &mut SplitMix64, noise: f64) -> (Vector3<f64>, Vector3<f64>) {
    let to_s = |v: &Vector3<f64>| s.orientation.inverse_transform_vector(v);
    let b = to_s(&(Vector3::new(0.0, 0.0, -9.81) - s.linear_acceleration));
    let (w, al) = (to_s(&s.angular_velocity), to_s(&s.angular_acceleration));
    let h = Vector3::new(0.002, -0.001, 0.02);
    let f = b * 0.4 - al.cross(&h) - w.cross(&w.cross(&h)) + Vector3::new(0.5, -0.2, 0.1);
    let t = h.cross(&b) - al * 1e-3 + w.map(|x| 0.05 * x.sin());
    (f + vec3(rng, noise), t + vec3(rng, noise * 0.01))
}

fn samples(n: usize, seed: u64, noise: f64) -> Vec<MotionSample> {
    let mut rng = SplitMix64::new(seed);
    (0..n)
        .map(|_| {
            let state = state(&mut rng);
            let (force, torque) = wrench(&state, &mut rng, noise);
            MotionSample {
                state,
                force,
                torque,
            }
        })
        .collect()
}

/// RMS error over all 6 outputs, relative to the RMS spread of the targets.
fn relative_rms(model: &DnnModel, test: &[MotionSample]) -> f64 {
    let (mut err, mut spread) = (0.0, 0.0);
    for s in test {
        let (p, y) = (model.predict(&s.state), target(s));
        for k in 0..OUTPUTS {
            err += ((p[k] - y[k]) / model.output.std[k]).powi(2);
            spread += ((y[k] - model.output.mean[k]) / model.output.std[k]).powi(2);
        }
    }
    (err / spread).sqrt()
}

#[test]
fn backpropagated_gradient_equals_finite_differences() {
    let widths = [INPUTS, 5, 4, OUTPUTS];
    let mut rng = SplitMix64::new(7);
    let p: Vec<f64> = (0..n_params(&widths)).map(|_| rng.uniform_pm1()).collect();
    let data = Data {
        z: (0..7)
            .map(|_| std::array::from_fn(|_| rng.uniform_pm1()))
            .collect(),
        y: (0..7)
            .map(|_| std::array::from_fn(|_| rng.uniform_pm1()))
            .collect(),
    };
    let idx: Vec<usize> = (0..7).collect();
    let mut s = Scratch::new(&widths);
    let mut grad = vec![0.0; p.len()];
    data.loss(&widths, &p, &idx, &mut s, Some(&mut grad));
    let h = 1e-6;
    for k in 0..p.len() {
        let (mut up, mut dn) = (p.clone(), p.clone());
        up[k] += h;
        dn[k] -= h;
        let fd = (data.loss(&widths, &up, &idx, &mut s, None)
            - data.loss(&widths, &dn, &idx, &mut s, None))
            / (2.0 * h);
        assert!(
            (fd - grad[k]).abs() < 1e-8,
            "param {k}: {} vs {fd}",
            grad[k]
        );
    }
}

#[test]
fn training_fits_a_smooth_known_wrench() {
    let train = samples(2000, 1, 0.0);
    let test = samples(500, 2, 0.0);
    let model = fit(&train, &DnnConfig::default()).unwrap();
    let r = &model.report;
    let first = r.training_loss[0];
    let last = *r.training_loss.last().unwrap();
    assert!(last < 0.1 * first, "training loss {first} → {last}");
    let rel = relative_rms(&model, &test);
    assert!(rel < 0.05, "test relative RMS error {rel}");
    println!(
        "epochs {}, best {}, loss {first:.3e} → {last:.3e}, test relative RMS {rel:.4}",
        r.training_loss.len(),
        r.best_epoch
    );
}

#[test]
fn early_stopping_keeps_the_best_validation_weights() {
    let data = samples(120, 3, 2.0);
    let cfg = DnnConfig {
        hidden: vec![32, 32],
        learning_rate: 1e-2,
        batch_size: 8,
        max_epochs: 400,
        patience: 15,
        validation_fraction: 0.25,
        seed: 5,
        ..DnnConfig::default()
    };
    let model = fit(&data, &cfg).unwrap();
    let r = &model.report;
    // Over-fitting noisy data: stopped before the last epoch, best before the stop.
    assert!(
        r.validation_loss.len() < cfg.max_epochs,
        "did not stop early"
    );
    assert!(r.best_epoch < r.validation_loss.len());
    assert_eq!(r.validation_loss.len(), r.best_epoch + cfg.patience);
    assert!(*r.validation_loss.last().unwrap() > r.best_validation_loss);
    let min = r
        .validation_loss
        .iter()
        .copied()
        .fold(f64::INFINITY, f64::min);
    assert!(r.best_validation_loss <= min);
    // The returned weights have that validation loss.
    let (val, _) = split(
        data.len(),
        cfg.validation_fraction,
        &mut SplitMix64::new(cfg.seed),
    );
    let loss: f64 = val
        .iter()
        .map(|&i| {
            let (p, y) = (model.predict(&data[i].state), target(&data[i]));
            (0..OUTPUTS)
                .map(|k| ((p[k] - y[k]) / model.output.std[k]).powi(2))
                .sum::<f64>()
        })
        .sum::<f64>()
        / (val.len() * OUTPUTS) as f64;
    assert!(
        (loss - r.best_validation_loss).abs() < 1e-10 * loss.max(1.0),
        "{loss} vs {}",
        r.best_validation_loss
    );
}

fn quick() -> DnnConfig {
    DnnConfig {
        max_epochs: 5,
        ..DnnConfig::default()
    }
}

#[test]
fn training_is_deterministic_for_a_seed() {
    let data = samples(200, 4, 0.1);
    let a = fit(&data, &quick()).unwrap();
    let b = fit(&data, &quick()).unwrap();
    assert_eq!(a, b);
    let c = fit(&data, &DnnConfig { seed: 2, ..quick() }).unwrap();
    assert_ne!(a.params, c.params);
}

#[test]
fn json_round_trip_predicts_identically() {
    let data = samples(200, 4, 0.1);
    let model = fit(&data, &quick()).unwrap();
    let json = serde_json::to_string(&model).unwrap();
    let back: DnnModel = serde_json::from_str(&json).unwrap();
    for s in &data[..50] {
        let (a, b) = (model.predict(&s.state), back.predict(&s.state));
        for k in 0..OUTPUTS {
            assert!((a[k] - b[k]).abs() < 1e-12, "{a:?} vs {b:?}");
        }
    }
}

#[test]
fn data_refusals_name_the_sample_and_the_value() {
    let data = samples(50, 6, 0.0);
    let cfg = DnnConfig::default();
    assert_eq!(
        fit(&data[..MIN_SAMPLES - 1], &cfg),
        Err(DnnError::TooFew {
            found: MIN_SAMPLES - 1,
            needed: MIN_SAMPLES
        })
    );
    let mut bad = data.clone();
    bad[3].torque.y = f64::NAN;
    assert_eq!(
        fit(&bad, &cfg),
        Err(DnnError::NonFinite {
            index: 3,
            what: "torque"
        })
    );
    let mut bad = data.clone();
    bad[7].state.linear_acceleration.x = f64::INFINITY;
    let err = fit(&bad, &cfg).unwrap_err();
    assert!(
        err.to_string()
            .contains("sample 7: the linear acceleration"),
        "{err}"
    );
}

#[test]
fn setting_refusals_name_the_setting() {
    let data = samples(50, 6, 0.0);
    let cfg = DnnConfig::default();
    let none = DnnConfig {
        hidden: vec![],
        ..cfg.clone()
    };
    assert_eq!(fit(&data, &none), Err(DnnError::NoLayers));
    let zero = DnnConfig {
        hidden: vec![8, 0],
        ..cfg.clone()
    };
    assert_eq!(
        fit(&data, &zero),
        Err(DnnError::BadWidth { layer: 1, width: 0 })
    );
    let wide = DnnConfig {
        hidden: vec![MAX_WIDTH + 1],
        ..cfg.clone()
    };
    assert!(matches!(
        fit(&data, &wide),
        Err(DnnError::BadWidth { layer: 0, .. })
    ));
    let lr = DnnConfig {
        learning_rate: f64::NAN,
        ..cfg.clone()
    };
    assert!(matches!(fit(&data, &lr), Err(DnnError::BadSetting { .. })));
    let vf = DnnConfig {
        validation_fraction: 0.0,
        ..cfg
    };
    assert!(matches!(fit(&data, &vf), Err(DnnError::BadSetting { .. })));
}
