//! Unit tests of the Levenberg–Marquardt solver.
use super::*;

/// Rosenbrock as least squares: r = (10 (p₁ − p₀²), 1 − p₀), analytic Jacobian.
struct Rosenbrock;

impl Problem for Rosenbrock {
    fn n_params(&self) -> usize {
        2
    }
    fn n_blocks(&self) -> usize {
        1
    }
    fn block_rows(&self) -> usize {
        2
    }
    fn residuals(&self, p: &[f64], _: usize, r: &mut [f64]) {
        r.copy_from_slice(&[10.0 * (p[1] - p[0] * p[0]), 1.0 - p[0]]);
    }
    fn residuals_and_jacobian(&self, p: &[f64], b: usize, r: &mut [f64], j: &mut [f64]) -> bool {
        self.residuals(p, b, r);
        j.copy_from_slice(&[-20.0 * p[0], 10.0, -1.0, 0.0]);
        true
    }
}

/// A problem of one-row blocks given by a residual closure (forward differences).
struct Fit<F>(usize, usize, F);

impl<F: Fn(&[f64], usize) -> f64> Problem for Fit<F> {
    fn n_params(&self) -> usize {
        self.0
    }
    fn n_blocks(&self) -> usize {
        self.1
    }
    fn block_rows(&self) -> usize {
        1
    }
    fn residuals(&self, p: &[f64], b: usize, r: &mut [f64]) {
        r[0] = (self.2)(p, b);
    }
}

#[test]
fn solves_rosenbrock_from_the_classic_poor_start() {
    let out = minimise(&Rosenbrock, &[-1.2, 1.0], &LmOptions::default()).unwrap();
    let [x, y] = [out.params[0], out.params[1]];
    assert!((x - 1.0).abs() < 1e-7 && (y - 1.0).abs() < 1e-7, "{out:?}");
    assert!(out.report.final_cost < 1e-15 && out.report.initial_cost > 12.0);
    assert!(matches!(
        out.report.stop,
        StopReason::Gradient | StopReason::CostGoal
    ));
    assert!(out.report.iterations > 3, "a real nonlinear path: {out:?}");
}

#[test]
fn fits_an_exponential_decay_with_forward_differences() {
    // y = A e^(−k t) + C at t = 0, 0.1, …, 5.9.
    let truth = [2.5, 1.7, -0.4];
    let model = |p: &[f64], t: f64| p[0] * (-p[1] * t).exp() + p[2];
    let decay = Fit(3, 60, |p: &[f64], b| {
        let t = b as f64 * 0.1;
        model(p, t) - model(&truth, t)
    });
    let out = minimise(&decay, &[1.0, 0.1, 1.0], &LmOptions::default()).unwrap();
    for (p, t) in out.params.iter().zip(truth) {
        assert!((p - t).abs() < 1e-6, "{out:?}");
    }
    assert!(out.report.validation.is_none());
}

#[test]
fn early_stop_after_six_validation_failures_keeps_the_best() {
    // μ held at 9: each step goes a tenth of the way, p_k = 10 (1 − 0.9^k) = 1, 1.9,
    // 2.71, 3.439, … The validation optimum is 3: best at k = 3, failures k = 4..9.
    let opts = LmOptions {
        mu_initial: 9.0,
        mu_decrease: 1.0,
        ..LmOptions::default()
    };
    let mut seen = 0;
    let mut val = |p: &[f64]| {
        seen += 1;
        (p[0] - 3.0).powi(2)
    };
    let towards_10 = Fit(1, 1, |p: &[f64], _| p[0] - 10.0);
    let out = minimise_with_validation(&towards_10, &[0.0], &opts, &mut val).unwrap();
    let v = out.report.validation.unwrap();
    assert_eq!(out.report.stop, StopReason::ValidationFailures);
    assert_eq!(
        (out.report.iterations, v.best_iteration, v.failures),
        (9, 3, 6)
    );
    // Forward differences: the slope 1 is exact to about 1e-8.
    assert!((out.params[0] - 2.71).abs() < 1e-6, "{out:?}");
    assert!((v.best_cost - 0.29f64.powi(2)).abs() < 1e-6);
    assert!((out.report.final_cost - 0.5 * 7.29f64.powi(2)).abs() < 1e-6);
    assert_eq!(seen, 10, "the start and each of the 9 steps");
}

#[test]
fn refuses_a_wrong_start_and_a_non_finite_cost() {
    let e = minimise(&Rosenbrock, &[1.0], &LmOptions::default()).unwrap_err();
    assert_eq!(
        e,
        LmError::Dimension {
            found: 1,
            expected: 2
        }
    );
    let e = minimise(&Rosenbrock, &[f64::NAN, 0.0], &LmOptions::default()).unwrap_err();
    assert_eq!(
        e,
        LmError::NonFinite {
            what: "cost",
            iteration: 0
        }
    );
}

#[test]
fn stops_at_the_iteration_limit() {
    let opts = LmOptions {
        max_iterations: 2,
        ..LmOptions::default()
    };
    let out = minimise(&Rosenbrock, &[-1.2, 1.0], &opts).unwrap();
    assert_eq!(
        (out.report.iterations, out.report.stop),
        (2, StopReason::MaxIterations)
    );
    assert!(out.report.final_cost < out.report.initial_cost);
}
