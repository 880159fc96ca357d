//! What a run of the Levenberg–Marquardt solver of [`super`] returns: the parameters and
//! the report, why it stopped, its validation history, or why it could not run.

use serde::{Deserialize, Serialize};

/// Why the solver stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StopReason {
    /// `‖Jᵀr‖∞` reached the gradient tolerance.
    Gradient,
    /// The accepted step was below the step tolerance.
    StepSize,
    /// The cost reached the goal.
    CostGoal,
    /// The iteration limit was reached.
    MaxIterations,
    /// μ exceeded `mu_max` without finding a step that lowers the cost.
    DampingLimit,
    /// `max_validation_failures` consecutive iterations did not improve the validation cost.
    ValidationFailures,
}

/// The validation history of a run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ValidationReport {
    /// Best validation cost seen (the value at the returned parameters).
    pub best_cost: f64,
    /// Iteration at which it was reached (0: the starting parameters).
    pub best_iteration: usize,
    /// Consecutive failures when the solver stopped.
    pub failures: usize,
}

/// What a run did.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LmReport {
    /// Accepted steps taken.
    pub iterations: usize,
    /// Cost `½ Σ r²` at the start.
    pub initial_cost: f64,
    /// Cost `½ Σ r²` at the returned parameters.
    pub final_cost: f64,
    /// `‖Jᵀr‖∞` at the last point where the normal equations were formed.
    pub gradient_norm: f64,
    /// Damping μ when the solver stopped.
    pub mu: f64,
    /// Why it stopped.
    pub stop: StopReason,
    /// The validation history, when a validation callback was given.
    pub validation: Option<ValidationReport>,
}

/// The result: the parameters and the report.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LmOutcome {
    /// The parameters found (with validation: those of the best validation cost).
    pub params: Vec<f64>,
    /// What the run did.
    pub report: LmReport,
}

/// Why the solver could not run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LmError {
    /// The starting point has the wrong number of parameters.
    #[error("the starting point has {found} parameters, the problem {expected}")]
    Dimension {
        /// Parameters given.
        found: usize,
        /// Parameters the problem has.
        expected: usize,
    },
    /// The problem has no residual rows or no parameters.
    #[error("the problem has no residuals or no parameters")]
    Empty,
    /// The cost or the Jacobian is not finite at a point the solver reached.
    #[error("the {what} is not finite at iteration {iteration}")]
    NonFinite {
        /// "cost" or "Jacobian".
        what: &'static str,
        /// Iteration (0: the starting point).
        iteration: usize,
    },
}
