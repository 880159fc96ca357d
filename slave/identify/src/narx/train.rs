//! The training of seed 002's NARX network (§3.2: weights by Levenberg–Marquardt), in the
//! two configurations of the NARX literature, each early-stopped after
//! [`MAX_VALIDATION_FAILURES`] consecutive failures on the validation cycles:
//!
//! 1. **Open loop** (series-parallel, [`OpenLoop`]), as seed 002 and MATLAB's `narxnet`
//!    train, early-stopped on the open-loop validation error. Its fit learns mostly
//!    `y(t) ≈ y(t−1)`, and its errors accumulate once the estimate is fed back (on the
//!    simulator's needle data: about 0.015 N one step ahead, 0.4–0.9 N closed loop).
//! 2. **Closed loop** (parallel, [`ClosedLoop`]: the simulation error of whole cycles, its
//!    Jacobian by real-time recurrent learning, weight decay [`CLOSED_LOOP_WEIGHT_DECAY`]),
//!    early-stopped on the closed-loop validation error, from the INITIAL weights (those
//!    the open-loop stage started from).
//! 3. **Selection.** Of the two, the weights with the lower closed-loop validation error
//!    are kept (the open-loop fit only if the closed-loop run failed).
//!
//! Why stage 2 does not continue from the open-loop fit, as MATLAB's `closeloop` and
//! retrain would (measured on the simulator's needle data, 3 data seeds × 3 weight seeds):
//! that fit is usually unstable in closed loop, so over a whole cycle its sensitivities
//! overflow and the solver cannot take a step; over growing horizons (8, 40, 200
//! estimates, then whole cycles) it converges, to weights as good as stage 2's on the
//! validation cycles, but on unseen cycles it reached 0.015–0.64 N (three of nine above
//! 0.08 N, one divergent), where stage 2 from the initial weights reached 0.014–0.025 N
//! in all nine. A small random network is stable in closed loop, and stays so while the
//! solver lowers the simulation error.

use super::closed_loop::ClosedLoop;
use super::open_loop::{initial_network, regressors, OpenLoop};
use super::{regressor_len, Candidate, Cycle, NarxConfig, NarxError, NarxWeights};
use super::{CLOSED_LOOP_WEIGHT_DECAY, MAX_VALIDATION_FAILURES};
use crate::lm::{self, LmOptions, LmOutcome, LmReport};
use crate::mlp::{Mlp, Shape};

/// The trained network and what [`train`] did.
pub(super) struct Trained {
    pub net: Mlp,
    pub open_loop: LmReport,
    pub closed_loop: LmReport,
    pub candidates: Vec<Candidate>,
    pub weights: NarxWeights,
    pub train_samples: usize,
}

/// The data and settings the stages share.
struct Stages<'a> {
    /// The network's shape and normalisations (its weights are the solver's).
    net: &'a Mlp,
    train: &'a [&'a Cycle],
    val: &'a [&'a Cycle],
    cfg: &'a NarxConfig,
}

impl Stages<'_> {
    /// The solver's options of a stage.
    fn options(&self) -> LmOptions {
        LmOptions {
            max_iterations: self.cfg.max_iterations,
            max_validation_failures: MAX_VALIDATION_FAILURES,
            ..LmOptions::default()
        }
    }

    /// The open-loop stage on the regressors `x` and targets `y` of the training cycles,
    /// from `p0`.
    fn open_loop(&self, x: &[f64], y: &[f64], p0: &[f64]) -> Result<LmOutcome, NarxError> {
        let problem = OpenLoop::new(self.net, x, y);
        let (xv, yv) = regressors(self.val, self.cfg.delays);
        let val_problem = OpenLoop::new(self.net, &xv, &yv);
        let mut score = |p: &[f64]| lm::cost(&val_problem, p);
        let out = lm::minimise_with_validation(&problem, p0, &self.options(), &mut score)?;
        Ok(out)
    }

    /// The closed-loop stage from `p0`.
    fn closed_loop(&self, p0: &[f64]) -> Result<LmOutcome, NarxError> {
        let d = self.cfg.delays;
        let problem = ClosedLoop::new(self.net, self.train, d, CLOSED_LOOP_WEIGHT_DECAY);
        let val_problem = ClosedLoop::new(self.net, self.val, d, 0.0);
        let mut score = |p: &[f64]| lm::cost(&val_problem, p);
        let out = lm::minimise_with_validation(&problem, p0, &self.options(), &mut score)?;
        Ok(out)
    }

    /// The candidates' closed-loop RMSE (N) on the validation cycles, and the index of the
    /// lowest (the last of equals; NaN is the highest).
    fn select(&self, candidates: &[(NarxWeights, &[f64])]) -> (Vec<Candidate>, usize) {
        let d = self.cfg.delays;
        let problem = ClosedLoop::new(self.net, self.val, d, 0.0);
        let n: usize = self.val.iter().map(|c| c.len() - d).sum();
        let scale = self.net.output.std[0];
        let rmse = |p: &[f64]| (2.0 * lm::cost(&problem, p) / n as f64).sqrt() * scale;
        let scored: Vec<Candidate> = candidates
            .iter()
            .map(|&(weights, p)| Candidate {
                weights,
                validation_rmse: rmse(p),
            })
            .collect();
        let score = |i: &usize| scored[*i].validation_rmse;
        let best = (0..scored.len())
            .rev()
            .min_by(|a, b| score(a).total_cmp(&score(b)))
            .unwrap_or(0);
        (scored, best)
    }
}

/// The network of `cfg` for the training regressors `x` (targets `y`), or why there are
/// too few of them.
fn network(x: &[f64], y: &[f64], cfg: &NarxConfig) -> Result<Mlp, NarxError> {
    let shape = Shape {
        inputs: regressor_len(cfg.delays),
        hidden: cfg.hidden,
        outputs: 1,
    };
    if y.len() < shape.n_params() {
        return Err(NarxError::TooFewSamples {
            found: y.len(),
            needed: shape.n_params(),
        });
    }
    Ok(initial_network(shape, x, y, cfg.seed))
}

/// Trains seed 002's network on the `train` cycles, early-stopped on the `val` cycles
/// (module docs).
pub(super) fn train(
    train: &[&Cycle],
    val: &[&Cycle],
    cfg: &NarxConfig,
) -> Result<Trained, NarxError> {
    let (x, y) = regressors(train, cfg.delays);
    let mut net = network(&x, &y, cfg)?;
    let stages = Stages {
        net: &net,
        train,
        val,
        cfg,
    };
    let initial = net.params();
    let open = stages.open_loop(&x, &y, &initial)?;
    let closed = stages.closed_loop(&initial)?;
    let runs = [
        (NarxWeights::OpenLoop, &open.params[..]),
        (NarxWeights::ClosedLoop, &closed.params[..]),
    ];
    let (candidates, best) = stages.select(&runs);
    let weights = runs[best].0;
    net.set_params(runs[best].1);
    Ok(Trained {
        net,
        open_loop: open.report,
        closed_loop: closed.report,
        candidates,
        weights,
        train_samples: y.len(),
    })
}
