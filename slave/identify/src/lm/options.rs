//! The settings of the Levenberg–Marquardt solver of [`super`] (the module docs there
//! describe what each one does).

use serde::{Deserialize, Serialize};

/// Settings of the solver; the defaults are MATLAB `trainlm`'s where it has one.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LmOptions {
    /// Initial damping μ (0.001).
    pub mu_initial: f64,
    /// Factor applied to μ after a successful step (0.1).
    pub mu_decrease: f64,
    /// Factor applied to μ after a failed step (10).
    pub mu_increase: f64,
    /// Lower bound of μ (1e-20).
    pub mu_min: f64,
    /// Upper bound of μ: above it the solver stops (1e10).
    pub mu_max: f64,
    /// Largest number of iterations (accepted steps) (1000).
    pub max_iterations: usize,
    /// Stop when `‖Jᵀr‖∞` is at or below this (1e-7).
    pub gradient_tolerance: f64,
    /// Stop when `‖δ‖ ≤ step_tolerance · (‖p‖ + step_tolerance)` (1e-12).
    pub step_tolerance: f64,
    /// Stop when the cost `½ Σ r²` is at or below this (0).
    pub cost_goal: f64,
    /// Consecutive validation failures that stop the solver (6, seed 000); 0 never stops.
    pub max_validation_failures: usize,
}

impl Default for LmOptions {
    fn default() -> Self {
        Self {
            mu_initial: 1e-3,
            mu_decrease: 0.1,
            mu_increase: 10.0,
            mu_min: 1e-20,
            mu_max: 1e10,
            max_iterations: 1000,
            gradient_tolerance: 1e-7,
            step_tolerance: 1e-12,
            cost_goal: 0.0,
            max_validation_failures: 6,
        }
    }
}
