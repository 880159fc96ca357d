//! Seed 002 §3.2 NARX network (`teleop_identify::narx`) on the simulator's
//! needle-insertion data set: trained on the training recording (its cycles split about
//! 65 / 20 / 15 into training, validation and a held-out part, as seed 002's 5672 / 1745 /
//! 1308 samples), evaluated closed loop on the held-out cycles and on the unseen testing
//! recording.
//!
//! Seed 002 (§6.2, Fig. 10), closed loop on unseen data: RMSE 0.15 N, error −0.01 ±
//! 0.09 N, regression slope 0.95. Measured here (15 hidden, d = 2, default budget; test
//! file, closed loop; the figures are printed with `--nocapture`):
//!
//! | data seed / weight seed | RMSE (N) | slope | R |
//! |---|---|---|---|
//! | 1 / 1 | 0.025 | 0.989 | 0.9985 |
//! | 2 / 2 | 0.016 | 1.000 | 0.9994 |
//! | 3 / 3 | 0.021 | 0.994 | 0.9989 |
//!
//! (0.014–0.025 N over all nine pairs of data seeds 1–3 and weight seeds 1–3; training
//! 16–32 s in release on two shared cores.) The open-loop fit alone (seed 002's
//! series-parallel training, this module's previous state) gave 0.011 N one step ahead
//! but 0.42 N (slope 0.35) closed loop; the proximal force norm taken as `F_r` gives
//! 0.13 N.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use teleop_identify::narx::{self, Cycle, NarxConfig, NarxMetrics, NarxModel, NarxWeights};
use teleop_sim::dataset::{self, Kind, Options, Part};
use teleop_slave::offline::data::DataTable;
use teleop_slave::offline::samples;
use teleop_tests::scratch;

/// The closed-loop RMSE asserted on unseen cycles (N): the largest measured over nine
/// data × weight seeds was 0.025 N; seed 002 reports 0.15 N.
const CLOSED_LOOP_BOUND_N: f64 = 0.05;

/// The cycles of a needle-insertion CSV, and the tool-force norm per cycle (the naive
/// baseline: the proximal sensor's reading taken as `F_r`).
fn load(path: &Path) -> (Vec<Cycle>, Vec<Vec<f64>>) {
    let cycles = samples::needle_cycles(&DataTable::load(path).unwrap()).unwrap();
    let norms = cycles
        .iter()
        .map(|c| {
            c.inputs
                .iter()
                .map(|u| (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]).sqrt())
                .collect()
        })
        .collect();
    (cycles, norms)
}

fn generate(dir: &Path, part: Part, seed: u64) -> PathBuf {
    let path = dir.join(format!("needle-{part:?}-{seed}.csv"));
    let opts = Options {
        seed,
        samples: None,
        part,
    };
    dataset::generate(Kind::NeedleInsertion, &opts, &path).unwrap();
    path
}

/// Closed-loop metrics and the baseline's over cycles, skipping the first d samples of
/// each (they are the measurements the loop starts from).
fn closed_loop(
    model: &NarxModel,
    cycles: &[Cycle],
    norms: &[Vec<f64>],
) -> (NarxMetrics, NarxMetrics) {
    let d = model.delays;
    let (mut pred, mut base, mut target) = (Vec::new(), Vec::new(), Vec::new());
    for (c, n) in cycles.iter().zip(norms) {
        pred.extend_from_slice(&model.predict_closed_loop(c).unwrap()[d..]);
        base.extend_from_slice(&n[d..]);
        target.extend_from_slice(&c.outputs[d..]);
    }
    let m = narx::evaluate(&pred, &target).unwrap();
    (m, narx::evaluate(&base, &target).unwrap())
}

/// One-step-ahead metrics over cycles (the first d samples skipped).
fn open_loop(model: &NarxModel, cycles: &[Cycle]) -> NarxMetrics {
    let d = model.delays;
    let (mut pred, mut target) = (Vec::new(), Vec::new());
    for c in cycles {
        pred.extend_from_slice(&model.predict_open_loop(c).unwrap()[d..]);
        target.extend_from_slice(&c.outputs[d..]);
    }
    narx::evaluate(&pred, &target).unwrap()
}

fn show(name: &str, m: &NarxMetrics) {
    println!(
        "{name:<28} RMSE {:.3} N, error {:+.3} ± {:.3} N, slope {:.3} (intercept {:+.3}), R {:.4}, n {}",
        m.rmse, m.error_mean, m.error_std, m.slope, m.intercept, m.r, m.samples
    );
}

/// The number of leading cycles fitted: the last cycles holding about 15 % of the
/// samples are held out (fit() validates on every 4th of the rest, about 20 % of all).
fn fitted_cycles(cycles: &[Cycle]) -> usize {
    let rows: usize = cycles.iter().map(Cycle::len).sum();
    let mut n = cycles.len();
    while n > 3 && cycles[n - 1..].iter().map(Cycle::len).sum::<usize>() * 100 < 15 * rows {
        n -= 1;
    }
    n
}

/// What one training run gave.
struct Run {
    model: NarxModel,
    elapsed: Duration,
    held: NarxMetrics,
    held_base: NarxMetrics,
    test: NarxMetrics,
    test_open: NarxMetrics,
    test_base: NarxMetrics,
    /// Standard deviation of the test file's F_r (the RMSE of predicting the mean).
    spread: f64,
    test_cycles: Vec<Cycle>,
    /// Samples in the training recording.
    train_rows: usize,
}

/// Generates both recordings of `data_seed`, fits the default configuration with
/// `weight_seed` and evaluates it, printing the figures.
fn run(name: &str, data_seed: u64, weight_seed: u64) -> Run {
    let dir = scratch(name);
    let (train_all, train_norms) = load(&generate(&dir, Part::Train, data_seed));
    let (test, test_norms) = load(&generate(&dir, Part::Test, data_seed));
    let fit_n = fitted_cycles(&train_all);
    let cfg = NarxConfig {
        seed: weight_seed,
        ..NarxConfig::default()
    };
    let t0 = Instant::now();
    let model = narx::fit(&train_all[..fit_n], &cfg).unwrap();
    let elapsed = t0.elapsed();
    println!("data seed {data_seed}, weight seed {weight_seed}: {} cycles, {fit_n} fit ({} train / {} validation samples, validation cycles {:?}), trained in {elapsed:.2?}",
        train_all.len(), model.train_samples, model.validation_samples, model.validation_cycles);
    let (held, held_base) = closed_loop(&model, &train_all[fit_n..], &train_norms[fit_n..]);
    let (test_m, test_base) = closed_loop(&model, &test, &test_norms);
    let all: Vec<f64> = test.iter().flat_map(|c| c.outputs[2..].to_vec()).collect();
    let mean = all.iter().sum::<f64>() / all.len() as f64;
    let spread = (all.iter().map(|y| (y - mean).powi(2)).sum::<f64>() / all.len() as f64).sqrt();
    let r = Run {
        test_open: open_loop(&model, &test),
        model,
        elapsed,
        held,
        held_base,
        test: test_m,
        test_base,
        spread,
        test_cycles: test,
        train_rows: train_all.iter().map(Cycle::len).sum(),
    };
    report(&r);
    r
}

/// Prints a run's training reports and figures.
fn report(r: &Run) {
    let (o, c) = (&r.model.report, r.model.closed_loop_report.as_ref());
    println!(
        "open loop: {} LM steps, stop {:?}, best validation at {:?}",
        o.iterations,
        o.stop,
        o.validation.map(|v| v.best_iteration)
    );
    if let Some(c) = c {
        println!(
            "closed loop: {} LM steps, stop {:?}, best validation at {:?}, training cost {:.3} -> {:.3}",
            c.iterations,
            c.stop,
            c.validation.map(|v| v.best_iteration),
            c.initial_cost,
            c.final_cost
        );
    }
    for cand in &r.model.candidates {
        println!(
            "  {:?}: closed-loop validation RMSE {:.3} N",
            cand.weights, cand.validation_rmse
        );
    }
    println!("  kept: {:?}", r.model.weights);
    show("held-out cycles, closed loop", &r.held);
    show("held-out, |tool force|", &r.held_base);
    show("test file, closed loop", &r.test);
    show("test file, open loop", &r.test_open);
    show("test file, |tool force|", &r.test_base);
    println!(
        "test file: F_r std {:.3} N (RMSE of predicting the mean)",
        r.spread
    );
}

#[test]
fn narx_predicts_the_needle_force_closed_loop_on_unseen_cycles() {
    let r = run("identify-narx", 1, NarxConfig::default().seed);
    assert_eq!(r.train_rows, 8725);
    assert_eq!(r.model.weights, NarxWeights::ClosedLoop);
    // Closed loop on unseen cycles: within the bound (seed 002: 0.15 N, slope 0.95), an
    // unbiased fit, and far better than the proximal sensor alone or the mean.
    for m in [&r.test, &r.held] {
        assert!(m.rmse <= CLOSED_LOOP_BOUND_N, "{m:?}");
    }
    assert!(
        (r.test.slope - 1.0).abs() < 0.05 && r.test.r > 0.99,
        "{:?}",
        r.test
    );
    assert!(r.test.error_mean.abs() < 0.02, "{:?}", r.test);
    assert!(
        r.test.rmse < 0.5 * r.test_base.rmse,
        "{:?} vs {:?}",
        r.test,
        r.test_base
    );
    assert!(
        r.test.rmse < 0.2 * r.spread,
        "{:?} vs F_r std {}",
        r.test,
        r.spread
    );
    // One step ahead it stays better than the baseline too.
    assert!(
        r.test_open.rmse < 0.5 * r.test_base.rmse,
        "{:?}",
        r.test_open
    );
    // The streaming estimator is the closed loop, sample for sample.
    let c = &r.test_cycles[0];
    let mut est = r
        .model
        .estimator()
        .with_initial_outputs(&c.outputs[..2])
        .unwrap();
    let streamed: Vec<f64> = c.inputs.iter().map(|u| est.step(u)).collect();
    assert_eq!(streamed, r.model.predict_closed_loop(c).unwrap());
}

#[test]
fn the_closed_loop_bound_holds_for_other_data_and_weight_seeds() {
    for seed in [2, 3] {
        let r = run(&format!("identify-narx-{seed}"), seed, seed);
        assert!(
            r.test.rmse <= CLOSED_LOOP_BOUND_N,
            "seed {seed}: {:?}",
            r.test
        );
        assert!(
            (r.test.slope - 1.0).abs() < 0.05,
            "seed {seed}: {:?}",
            r.test
        );
        println!("seed {seed}: trained in {:.2?}", r.elapsed);
    }
}
