//! Early stopping for the Levenberg–Marquardt solver of [`super`]: the validation
//! callback, and the state that counts its failures and keeps the best parameters.

use super::ValidationReport;

/// A validation callback: the validation cost (lower is better) at some parameters.
pub type ValidationFn<'a> = dyn FnMut(&[f64]) -> f64 + 'a;

/// The validation state: the callback, the best cost and its parameters.
pub(super) struct Validation<'a> {
    f: &'a mut ValidationFn<'a>,
    best: f64,
    pub(super) best_p: Vec<f64>,
    best_iteration: usize,
    failures: usize,
}

impl<'a> Validation<'a> {
    pub(super) fn new(f: &'a mut ValidationFn<'a>, p0: &[f64]) -> Self {
        let best = f(p0);
        Self {
            f,
            best: if best.is_nan() { f64::INFINITY } else { best },
            best_p: p0.to_vec(),
            best_iteration: 0,
            failures: 0,
        }
    }

    /// Scores `p` after iteration `it`; true when the failures reach `max` (> 0). As in
    /// `trainlm`, a lower cost resets the count, an equal one leaves it, a higher (or
    /// non-finite) one adds a failure.
    pub(super) fn check(&mut self, p: &[f64], it: usize, max: usize) -> bool {
        let v = (self.f)(p);
        if v < self.best {
            (self.best, self.best_iteration, self.failures) = (v, it, 0);
            self.best_p.copy_from_slice(p);
        } else if v != self.best {
            self.failures += 1;
        }
        max > 0 && self.failures >= max
    }

    pub(super) fn report(&self) -> ValidationReport {
        ValidationReport {
            best_cost: self.best,
            best_iteration: self.best_iteration,
            failures: self.failures,
        }
    }
}
