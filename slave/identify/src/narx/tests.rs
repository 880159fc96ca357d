use super::open_loop::regressors;
use super::*;
use crate::mlp::SplitMix64;

/// `y(t) = 0.8 y(t−1) + 0.5 u₀(t) + 0.3 tanh(2 u₁(t))`: first-order, with a nonlinear
/// input term; u₀, u₁ are sums of two random sines, u₂…u₄ irrelevant slow signals.
fn system_cycle(n: usize, rng: &mut SplitMix64) -> Cycle {
    let mut sine = || {
        let (w1, w2) = (0.02 + 0.08 * rng.uniform(), 0.1 + 0.2 * rng.uniform());
        let (p1, p2) = (6.0 * rng.uniform(), 6.0 * rng.uniform());
        move |t: f64| (w1 * t + p1).sin() + 0.5 * (w2 * t + p2).sin()
    };
    let (s0, s1, s2) = (sine(), sine(), sine());
    let mut y = 0.0;
    let mut c = Cycle {
        inputs: Vec::new(),
        outputs: Vec::new(),
    };
    for k in 0..n {
        let t = k as f64;
        let u = [s0(t), s1(t), s2(t), 0.1 * t / n as f64, s2(t) * 0.2];
        y = 0.8 * y + 0.5 * u[0] + 0.3 * (2.0 * u[1]).tanh();
        c.inputs.push(u);
        c.outputs.push(y);
    }
    c
}

fn cycles(count: usize, n: usize, seed: u64) -> Vec<Cycle> {
    let mut rng = SplitMix64::new(seed);
    (0..count).map(|_| system_cycle(n, &mut rng)).collect()
}

const CFG: NarxConfig = NarxConfig {
    hidden: 6,
    delays: 2,
    seed: 3,
    max_iterations: 60,
};

fn std_of(v: &[f64]) -> f64 {
    let m = v.iter().sum::<f64>() / v.len() as f64;
    (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / v.len() as f64).sqrt()
}

#[test]
fn learns_a_first_order_system_and_simulates_new_cycles() {
    let train = cycles(8, 250, 1);
    let t0 = std::time::Instant::now();
    let model = fit(
        &train,
        &NarxConfig {
            max_iterations: 80,
            ..CFG
        },
    )
    .unwrap();
    let elapsed = t0.elapsed();
    assert_eq!(model.validation_cycles, vec![3, 7]);
    assert_eq!(model.train_samples, 6 * 248);
    assert_eq!(model.validation_samples, 2 * 248);
    let (mut pred, mut meas) = (Vec::new(), Vec::new());
    for c in cycles(3, 300, 99) {
        let p = model.predict_closed_loop(&c).unwrap();
        assert_eq!(p[..2], c.outputs[..2]);
        pred.extend_from_slice(&p[2..]);
        meas.extend_from_slice(&c.outputs[2..]);
    }
    let m = evaluate(&pred, &meas).unwrap();
    let spread = std_of(&meas);
    println!(
        "{elapsed:.2?}, {:?}, {m:?}, target std {spread}",
        model.report.stop
    );
    // Predicting the mean would give an RMSE of `spread`; the closed loop accumulates the
    // one-step errors through the pole 0.8 (gain 5).
    assert!(
        m.rmse < 0.1 * spread,
        "closed-loop {m:?}, target std {spread}"
    );
    assert!((m.slope - 1.0).abs() < 0.05, "{m:?}");
}

#[test]
fn open_loop_uses_measured_outputs_and_closed_loop_its_own() {
    let train = cycles(4, 200, 5);
    let model = fit(&train, &CFG).unwrap();
    let mut c = cycles(1, 200, 6).remove(0);
    let open = model.predict_open_loop(&c).unwrap();
    let closed = model.predict_closed_loop(&c).unwrap();
    assert_eq!(open.len(), c.len());
    assert_eq!(open[..2], closed[..2]);
    assert_ne!(open[2..], closed[2..]);
    // Changing a measured output at t changes the open-loop prediction at t + 1 (and only
    // from there), but not the closed-loop one after the first d samples.
    c.outputs[100] += 1.0;
    let open2 = model.predict_open_loop(&c).unwrap();
    assert_eq!(open[..101], open2[..101]);
    assert_ne!(open[101], open2[101]);
    assert_eq!(closed, model.predict_closed_loop(&c).unwrap());
}

/// Gaussian samples by Box–Muller.
fn gauss(rng: &mut SplitMix64) -> f64 {
    let (a, b) = (rng.uniform().max(1e-300), rng.uniform());
    (-2.0 * a.ln()).sqrt() * (std::f64::consts::TAU * b).cos()
}

#[test]
fn closed_loop_training_removes_the_equation_error_bias() {
    // With noise on the measured outputs, the open-loop (equation-error) fit regresses on
    // noisy past outputs and is biased; the closed-loop (output-error) fit is not.
    let noise = 0.3;
    let mut rng = SplitMix64::new(21);
    let noisy = |mut c: Cycle, rng: &mut SplitMix64| {
        c.outputs.iter_mut().for_each(|y| *y += noise * gauss(rng));
        c
    };
    let train: Vec<Cycle> = cycles(8, 250, 1)
        .into_iter()
        .map(|c| noisy(c, &mut rng))
        .collect();
    let model = fit(&train, &CFG).unwrap();
    let [open, closed] = [0, 1].map(|i| model.candidates[i]);
    println!("{open:?} {closed:?}");
    assert_eq!(open.weights, NarxWeights::OpenLoop);
    assert_eq!(
        (closed.weights, model.weights),
        (NarxWeights::ClosedLoop, NarxWeights::ClosedLoop)
    );
    assert!(closed.validation_rmse < open.validation_rmse);
    // Against the noise-free truth of new cycles, the closed loop filters the noise out.
    let (mut pred, mut truth) = (Vec::new(), Vec::new());
    for c in cycles(3, 300, 99) {
        let mut start = noisy(c.clone(), &mut rng);
        start.outputs[..2].copy_from_slice(&c.outputs[..2]);
        pred.extend_from_slice(&model.predict_closed_loop(&start).unwrap()[2..]);
        truth.extend_from_slice(&c.outputs[2..]);
    }
    let m = evaluate(&pred, &truth).unwrap();
    println!("against the truth: {m:?}");
    assert!(m.rmse < 0.5 * noise, "{m:?}");
    assert!(closed.validation_rmse < 1.2 * noise, "{closed:?}");
}

#[test]
fn the_estimator_is_the_closed_loop_sample_for_sample() {
    let model = fit(&cycles(3, 150, 31), &CFG).unwrap();
    let c = cycles(2, 120, 32);
    let mut est = model
        .estimator()
        .with_initial_outputs(&c[0].outputs[..2])
        .unwrap();
    assert_eq!(est.delays(), 2);
    for _ in 0..2 {
        let streamed: Vec<f64> = c[0].inputs.iter().map(|u| est.step(u)).collect();
        assert_eq!(streamed, model.predict_closed_loop(&c[0]).unwrap());
        est.reset();
    }
    // By default a cycle starts from zero outputs.
    let mut at_rest = c[1].clone();
    at_rest.outputs[..2].fill(0.0);
    let mut est = model.estimator();
    let streamed: Vec<f64> = at_rest.inputs.iter().map(|u| est.step(u)).collect();
    assert_eq!(streamed, model.predict_closed_loop(&at_rest).unwrap());
    let wrong = model.estimator().with_initial_outputs(&[1.0]).unwrap_err();
    assert_eq!(
        wrong,
        NarxError::InitialOutputs {
            found: 1,
            delays: 2
        }
    );
    assert_eq!(
        model
            .estimator()
            .with_initial_outputs(&[0.0, f64::NAN])
            .unwrap_err(),
        NarxError::InitialOutputs {
            found: 2,
            delays: 2
        }
    );
}

#[test]
fn old_model_files_load_as_open_loop_models() {
    let model = fit(
        &cycles(2, 120, 41),
        &NarxConfig {
            max_iterations: 3,
            ..CFG
        },
    )
    .unwrap();
    let mut json = serde_json::to_value(&model).unwrap();
    let fields = json.as_object_mut().unwrap();
    for new in ["closed_loop_report", "candidates", "weights"] {
        assert!(fields.remove(new).is_some(), "{new}");
    }
    let old: NarxModel = serde_json::from_value(json).unwrap();
    assert_eq!(old.weights, NarxWeights::OpenLoop);
    assert!(old.closed_loop_report.is_none() && old.candidates.is_empty());
    assert_eq!(old.net, model.net);
    assert_eq!(NarxConfig::default().hidden, 15);
    assert_eq!(NarxConfig::default().delays, 2);
}

#[test]
fn delays_never_cross_cycles() {
    let d = 2;
    let a = Cycle {
        inputs: vec![[1000.0; N_INPUTS]; 5],
        outputs: vec![1000.0; 5],
    };
    let b = Cycle {
        inputs: (0..4).map(|k| [k as f64; N_INPUTS]).collect(),
        outputs: (0..4).map(|k| -(k as f64)).collect(),
    };
    let (x, y) = regressors(&[&a, &b], d);
    let len = regressor_len(d);
    assert_eq!(len, 17);
    assert_eq!(y.len(), (5 - d) + (4 - d));
    let rows: Vec<&[f64]> = x.chunks_exact(len).collect();
    assert!(rows[..3].iter().all(|r| r.iter().all(|&v| v == 1000.0)));
    // Cycle b at t = 2: u(2), u(1), u(0), y(1), y(0) of b only.
    let mut want = vec![2.0; 5];
    want.extend([1.0; 5]);
    want.extend([0.0; 5]);
    want.extend([-1.0, 0.0]);
    assert_eq!(rows[3], &want[..]);
    assert_eq!(y[3], -2.0);
    // split_cycles starts a new cycle where the id changes.
    let ids = [0.0, 0.0, 1.0, 1.0, 1.0, 0.0];
    let split = split_cycles(&[[0.0; N_INPUTS]; 6], &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0], &ids);
    let lens: Vec<usize> = split.iter().map(Cycle::len).collect();
    assert_eq!(lens, vec![2, 3, 1]);
    assert_eq!(split[1].outputs, vec![3.0, 4.0, 5.0]);
}

#[test]
fn closed_loop_restarts_at_each_cycle() {
    let model = fit(&cycles(3, 150, 7), &CFG).unwrap();
    let c = cycles(2, 150, 8);
    let alone = model.predict_closed_loop(&c[1]).unwrap();
    let mut after = model.predict_closed_loop(&c[0]).unwrap();
    after.extend(model.predict_closed_loop(&c[1]).unwrap());
    assert_eq!(alone[..], after[150..]);
    assert_eq!(validation_cycles(3), vec![2]);
    assert_eq!(validation_cycles(9), vec![3, 7]);
}

#[test]
fn json_round_trip() {
    let model = fit(
        &cycles(2, 120, 11),
        &NarxConfig {
            max_iterations: 5,
            ..CFG
        },
    )
    .unwrap();
    let json = serde_json::to_string(&model).unwrap();
    let back: NarxModel = serde_json::from_str(&json).unwrap();
    let c = cycles(1, 80, 12).remove(0);
    let (p, q) = (model.predict_closed_loop(&c), back.predict_closed_loop(&c));
    // serde_json's float parsing may differ in the last bit.
    for (a, b) in p.unwrap().iter().zip(q.unwrap()) {
        assert!((a - b).abs() < 1e-9, "{a} {b}");
    }
    assert_eq!(back.delays, 2);
}

#[test]
fn refusals_name_what_is_wrong() {
    let good = cycles(2, 120, 13);
    let no = |cfg: NarxConfig| fit(&good, &cfg).unwrap_err();
    assert_eq!(
        no(NarxConfig { hidden: 0, ..CFG }),
        NarxError::NoHiddenUnits
    );
    assert_eq!(no(NarxConfig { delays: 0, ..CFG }), NarxError::NoDelays);
    let one = fit(&good[..1], &CFG).unwrap_err();
    assert_eq!(
        one,
        NarxError::TooFewCycles {
            found: 1,
            needed: 2
        }
    );
    let mut short = good.clone();
    short[1].inputs.truncate(2);
    short[1].outputs.truncate(2);
    let e = fit(&short, &CFG).unwrap_err();
    assert!(matches!(
        e,
        NarxError::CycleTooShort {
            cycle: 1,
            samples: 2,
            needed: 3,
            ..
        }
    ));
    let mut bad = good.clone();
    bad[0].inputs[7][3] = f64::NAN;
    assert_eq!(
        fit(&bad, &CFG).unwrap_err(),
        NarxError::NonFinite { cycle: 0, index: 7 }
    );
    let mut odd = good.clone();
    odd[1].outputs.pop();
    assert!(matches!(
        fit(&odd, &CFG).unwrap_err(),
        NarxError::LengthMismatch { cycle: 1, .. }
    ));
    let tiny = cycles(2, 20, 14);
    assert!(matches!(
        fit(&tiny, &CFG).unwrap_err(),
        NarxError::TooFewSamples { found: 18, .. }
    ));
    let model = fit(
        &good,
        &NarxConfig {
            max_iterations: 2,
            ..CFG
        },
    )
    .unwrap();
    assert_eq!(
        model.predict_closed_loop(&short[1]),
        Err(NarxError::CycleTooShort {
            cycle: 0,
            samples: 2,
            delays: 2,
            needed: 3
        })
    );
    assert_eq!(
        model.predict_open_loop(&bad[0]),
        Err(NarxError::NonFinite { cycle: 0, index: 7 })
    );
}

#[test]
fn metrics_of_a_hand_computed_example() {
    // ŷ = 2 y + 1 exactly: slope 2, intercept 1; errors y + 1 = 1, 2, 3.
    let m = evaluate(&[1.0, 3.0, 5.0], &[0.0, 1.0, 2.0]).unwrap();
    assert!((m.slope - 2.0).abs() < 1e-12 && (m.intercept - 1.0).abs() < 1e-12);
    assert!((m.error_mean - 2.0).abs() < 1e-12 && (m.error_std - 1.0).abs() < 1e-12);
    assert!((m.rmse - (14.0f64 / 3.0).sqrt()).abs() < 1e-12);
    assert!((m.r - 1.0).abs() < 1e-12);
    let anti = evaluate(&[2.0, 1.0, 0.5], &[0.0, 1.0, 2.0]).unwrap();
    assert!(anti.r < -0.9 && anti.r > -1.0, "{anti:?}");
    assert!(evaluate(&[1.0, 1.0], &[0.0, 1.0]).unwrap().r.is_nan());
    assert_eq!(
        evaluate(&[1.0, 2.0], &[1.0, 1.0]),
        Err(NarxError::ConstantTarget)
    );
    assert!(matches!(evaluate(&[], &[]), Err(NarxError::Metrics(_))));
}
