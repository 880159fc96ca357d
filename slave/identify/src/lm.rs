//! A Levenberg–Marquardt least-squares solver with adaptive damping, the training
//! algorithm of seed 000 §III-B (there for the network of eq. 6, here also for the curve
//! fit of eq. 4).
//!
//! It minimises the cost `C(p) = ½ Σᵢ rᵢ(p)²` over the parameters p. Each iteration solves
//! the damped normal equations `(JᵀJ + μI) δ = −Jᵀr` and tries `p + δ`: a step that lowers
//! the cost is accepted and μ is decreased (`μ · mu_decrease`, 0.1), a failed one is
//! rejected and μ is increased (`μ · mu_increase`, 10) until a step succeeds or μ exceeds
//! `mu_max`, as MATLAB's `trainlm` does (the defaults are its defaults). Large μ makes the
//! step a short gradient-descent step (the update of seed 000 eq. 7), small μ a
//! Gauss–Newton step. Seed 000's "1.05 ratio to increase learning rate" belongs to the
//! gradient-descent form of eq. 7 and has no counterpart in `trainlm`; the damping factors
//! are options here.
//!
//! The problem is given sample by sample ([`Problem`]): `JᵀJ` and `Jᵀr` are accumulated
//! row by row, so the full Jacobian is never stored (a network trained on 40 000 samples
//! with hundreds of weights needs only the n × n normal matrix). The Jacobian rows are the
//! caller's analytic ones when [`Problem::residuals_and_jacobian`] gives them, otherwise
//! forward differences.
//!
//! It stops on a small gradient (`‖Jᵀr‖∞`), a small step, a cost at or below the goal, the
//! iteration limit, or μ above its bound; with a validation callback
//! ([`minimise_with_validation`]) also after `max_validation_failures` consecutive
//! iterations that did not improve the validation cost (seed 000 uses 6), and then returns
//! the parameters of the best validation cost.

use nalgebra::{DMatrix, DVector};

mod options;
mod report;
mod validation;

pub use options::LmOptions;
pub use report::{LmError, LmOutcome, LmReport, StopReason, ValidationReport};
use validation::Validation;
pub use validation::ValidationFn;

/// A least-squares problem, given block by block: block b (a sample) has
/// [`Problem::block_rows`] residual rows.
pub trait Problem {
    /// Number of parameters n.
    fn n_params(&self) -> usize;
    /// Number of blocks (samples).
    fn n_blocks(&self) -> usize;
    /// Residual rows per block (e.g. 3 for a 3-D force).
    fn block_rows(&self) -> usize;
    /// Writes the residuals of block `b` at parameters `p` into `r` (`block_rows` long).
    fn residuals(&self, p: &[f64], b: usize, r: &mut [f64]);
    /// Writes the residuals into `r` and the analytic Jacobian rows `∂rᵢ/∂pⱼ` into `jac`
    /// (row-major, `block_rows × n_params`) and returns true; or returns false (the
    /// default) to have the solver use forward differences of [`Problem::residuals`].
    fn residuals_and_jacobian(
        &self,
        _p: &[f64],
        _b: usize,
        _r: &mut [f64],
        _jac: &mut [f64],
    ) -> bool {
        false
    }
}

/// Minimises `½ Σ r(p)²` from `p0` (see the module documentation).
pub fn minimise<P: Problem + ?Sized>(
    problem: &P,
    p0: &[f64],
    opts: &LmOptions,
) -> Result<LmOutcome, LmError> {
    run(problem, p0, opts, None)
}

/// As [`minimise`], evaluating `validation(p)` (a cost to minimise, e.g. the error on a
/// held-out set) at the start and after every accepted step; stops after
/// `max_validation_failures` consecutive steps that did not lower the best validation
/// cost and returns the parameters of the best one.
pub fn minimise_with_validation<P: Problem + ?Sized>(
    problem: &P,
    p0: &[f64],
    opts: &LmOptions,
    validation: &mut ValidationFn,
) -> Result<LmOutcome, LmError> {
    run(problem, p0, opts, Some(validation))
}

/// The cost `½ Σ r(p)²` of every block.
pub fn cost<P: Problem + ?Sized>(problem: &P, p: &[f64]) -> f64 {
    let mut r = vec![0.0; problem.block_rows()];
    let mut sum = 0.0;
    for b in 0..problem.n_blocks() {
        problem.residuals(p, b, &mut r);
        sum += r.iter().map(|x| x * x).sum::<f64>();
    }
    0.5 * sum
}

/// The normal equations at a point: `JᵀJ`, `Jᵀr` and the cost.
struct Normal {
    jtj: DMatrix<f64>,
    jtr: DVector<f64>,
    cost: f64,
}

/// Residuals and Jacobian rows of block `b`, analytic or by forward differences
/// (`hⱼ = √ε · max(|pⱼ|, 1)`, taken as the representable difference).
fn block_jacobian<P: Problem + ?Sized>(
    problem: &P,
    p: &mut [f64],
    b: usize,
    r: &mut [f64],
    jac: &mut [f64],
    r_h: &mut [f64],
) {
    if problem.residuals_and_jacobian(p, b, r, jac) {
        return;
    }
    problem.residuals(p, b, r);
    let n = p.len();
    for j in 0..n {
        let pj = p[j];
        p[j] = pj + f64::EPSILON.sqrt() * pj.abs().max(1.0);
        let h = p[j] - pj;
        problem.residuals(p, b, r_h);
        p[j] = pj;
        for (i, (rh, r0)) in r_h.iter().zip(r.iter()).enumerate() {
            jac[i * n + j] = (rh - r0) / h;
        }
    }
}

/// Jacobian rows gathered before each `JᵀJ` update (a matrix product, not row by row).
const CHUNK_ROWS: usize = 256;

/// Accumulates `JᵀJ` and `Jᵀr`, [`CHUNK_ROWS`] Jacobian rows at a time.
fn normal_equations<P: Problem + ?Sized>(problem: &P, p: &[f64]) -> Normal {
    let (n, rows) = (problem.n_params(), problem.block_rows());
    let (mut r, mut r_h, mut jac) = (vec![0.0; rows], vec![0.0; rows], vec![0.0; rows * n]);
    let mut pw = p.to_vec();
    let chunk = CHUNK_ROWS.max(rows);
    let (mut jc, mut rc) = (DMatrix::zeros(chunk, n), DVector::zeros(chunk));
    let (mut jtj, mut jtr) = (DMatrix::zeros(n, n), DVector::zeros(n));
    let (mut sum, mut filled) = (0.0, 0);
    for b in 0..problem.n_blocks() {
        block_jacobian(problem, &mut pw, b, &mut r, &mut jac, &mut r_h);
        if filled + rows > chunk {
            add_chunk(&mut jtj, &mut jtr, &jc, &rc, filled);
            filled = 0;
        }
        for (i, &ri) in r.iter().enumerate() {
            sum += ri * ri;
            rc[filled] = ri;
            for (j, &v) in jac[i * n..(i + 1) * n].iter().enumerate() {
                jc[(filled, j)] = v;
            }
            filled += 1;
        }
    }
    add_chunk(&mut jtj, &mut jtr, &jc, &rc, filled);
    Normal {
        jtj,
        jtr,
        cost: 0.5 * sum,
    }
}

/// `JᵀJ += J_cᵀJ_c`, `Jᵀr += J_cᵀr_c` for the first `filled` rows of the chunk.
fn add_chunk(
    jtj: &mut DMatrix<f64>,
    jtr: &mut DVector<f64>,
    jc: &DMatrix<f64>,
    rc: &DVector<f64>,
    filled: usize,
) {
    if filled == 0 {
        return;
    }
    let (j, r) = (jc.rows(0, filled), rc.rows(0, filled));
    jtj.gemm_tr(1.0, &j, &j, 1.0);
    jtr.gemv_tr(1.0, &j, &r, 1.0);
}

/// Solves `(JᵀJ + μI) δ = −Jᵀr`; `None` when the damped matrix is not positive definite.
fn damped_step(normal: &Normal, mu: f64) -> Option<DVector<f64>> {
    let n = normal.jtr.len();
    let a = &normal.jtj + DMatrix::identity(n, n) * mu;
    let chol = a.cholesky()?;
    let step = chol.solve(&(-&normal.jtr));
    step.iter().all(|x| x.is_finite()).then_some(step)
}

/// One damped step from `p`: raises μ until the cost decreases. Returns the new point and
/// the length of the step, or `None` when μ passed `mu_max`.
fn accept_step<P: Problem + ?Sized>(
    problem: &P,
    p: &[f64],
    normal: &Normal,
    mu: &mut f64,
    opts: &LmOptions,
) -> Option<(Vec<f64>, f64)> {
    while *mu <= opts.mu_max {
        if let Some(step) = damped_step(normal, *mu) {
            let trial: Vec<f64> = p.iter().zip(step.iter()).map(|(a, d)| a + d).collect();
            let c = cost(problem, &trial);
            if c < normal.cost {
                *mu = (*mu * opts.mu_decrease).max(opts.mu_min);
                return Some((trial, step.norm()));
            }
        }
        *mu *= opts.mu_increase;
    }
    None
}

/// Checks the problem and the start, and forms the first normal equations.
fn start<P: Problem + ?Sized>(problem: &P, p0: &[f64]) -> Result<Normal, LmError> {
    if p0.len() != problem.n_params() {
        return Err(LmError::Dimension {
            found: p0.len(),
            expected: problem.n_params(),
        });
    }
    if problem.n_params() == 0 || problem.n_blocks() == 0 || problem.block_rows() == 0 {
        return Err(LmError::Empty);
    }
    finite(normal_equations(problem, p0), 0)
}

/// Refuses normal equations that hold a NaN or an infinity.
fn finite(normal: Normal, iteration: usize) -> Result<Normal, LmError> {
    let jac_ok = || {
        normal
            .jtj
            .iter()
            .chain(normal.jtr.iter())
            .all(|x| x.is_finite())
    };
    let what = match (normal.cost.is_finite(), jac_ok()) {
        (true, true) => return Ok(normal),
        (false, _) => "cost",
        (true, false) => "Jacobian",
    };
    Err(LmError::NonFinite { what, iteration })
}

/// The iteration loop shared by [`minimise`] and [`minimise_with_validation`].
fn run<P: Problem + ?Sized>(
    problem: &P,
    p0: &[f64],
    opts: &LmOptions,
    validation: Option<&mut ValidationFn>,
) -> Result<LmOutcome, LmError> {
    let mut normal = start(problem, p0)?;
    let initial_cost = normal.cost;
    let mut val = validation.map(|f| Validation::new(f, p0));
    let (mut p, mut mu, mut it) = (p0.to_vec(), opts.mu_initial, 0);
    let stop = loop {
        if let Some(reason) = converged(&normal, it, opts) {
            break reason;
        }
        let Some((next, step)) = accept_step(problem, &p, &normal, &mut mu, opts) else {
            break StopReason::DampingLimit;
        };
        it += 1;
        let small = step <= opts.step_tolerance * (norm(&p) + opts.step_tolerance);
        p = next;
        normal = finite(normal_equations(problem, &p), it)?;
        let max_fail = opts.max_validation_failures;
        if val.as_mut().is_some_and(|v| v.check(&p, it, max_fail)) {
            break StopReason::ValidationFailures;
        }
        if small {
            break StopReason::StepSize;
        }
    };
    let report = LmReport {
        iterations: it,
        initial_cost,
        final_cost: normal.cost,
        gradient_norm: normal.jtr.amax(),
        mu,
        stop,
        validation: val.as_ref().map(Validation::report),
    };
    Ok(best_of(problem, p, report, val))
}

/// With validation, swaps in the best-validation parameters and their cost.
fn best_of<P: Problem + ?Sized>(
    problem: &P,
    params: Vec<f64>,
    mut report: LmReport,
    val: Option<Validation>,
) -> LmOutcome {
    match val {
        Some(v) if v.best_p != params => {
            report.final_cost = cost(problem, &v.best_p);
            LmOutcome {
                params: v.best_p,
                report,
            }
        }
        _ => LmOutcome { params, report },
    }
}

/// The stopping tests made before each step.
fn converged(normal: &Normal, it: usize, opts: &LmOptions) -> Option<StopReason> {
    if normal.jtr.amax() <= opts.gradient_tolerance {
        Some(StopReason::Gradient)
    } else if normal.cost <= opts.cost_goal {
        Some(StopReason::CostGoal)
    } else if it >= opts.max_iterations {
        Some(StopReason::MaxIterations)
    } else {
        None
    }
}

/// Euclidean norm of a slice.
fn norm(p: &[f64]) -> f64 {
    p.iter().map(|x| x * x).sum::<f64>().sqrt()
}

#[cfg(test)]
mod tests;
