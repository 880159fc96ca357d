//! The training problems of the NARX network (seed 002 §3.2: weights by
//! Levenberg–Marquardt), in the two configurations of the NARX literature:
//!
//! - **Series-parallel (open loop)**, [`OpenLoop`]: the fed-back outputs in the regressor
//!   are the MEASURED ones, so every sample is an independent regression row and the
//!   Jacobian is the network's own (seed 002 eqs. 1–2 differentiated, [`super::super::mlp`]).
//! - **Parallel (closed loop)**, [`ClosedLoop`]: the fed-back outputs are the network's
//!   own estimates, as the model is used (seed 002 eq. 3 with `ŷ` on the right). The
//!   residual of a cycle is its simulation error, and each output depends on the weights
//!   also through the past estimates; the Jacobian is propagated forward through the
//!   recurrence (real-time recurrent learning, Williams & Zipser 1989):
//!
//!   `s(t) = ∂g/∂p |_z(t) + Σₖ₌₁..d (∂g/∂z_yk) (σ_y / σ_yk) s(t−k)`, `s(t) = dô(t)/dp`,
//!
//!   with `ô` the normalised output, `g` the normalised network, `z_yk` the normalised
//!   input holding `ŷ(t−k)` (scale `σ_yk`) and `s = 0` for the d measured outputs a cycle
//!   starts from. `∂g/∂z_i = Σⱼ W₂[j] (1 − hⱼ²) W₁[j,i]`, the `b₁` part of `∂g/∂p` times
//!   `W₁`'s column i.
//!
//! [`train`] runs the first to convergence (early stop on the open-loop validation error),
//! then continues from its weights with the second, early-stopped on the CLOSED-loop
//! validation error: the open-loop fit alone learns mostly `y(t) ≈ y(t−1)`, whose errors
//! accumulate once the estimate is fed back.
//!
//! The solver's blocks are samples (open loop) or whole cycles (closed loop). A
//! closed-loop block has as many rows as the longest cycle; shorter cycles are padded with
//! zero residual rows (which change nothing but cost solver time, in proportion to how
//! uneven the cycle lengths are).

use super::closed_loop::ClosedLoop;
use super::{regressor, regressor_len, Cycle, NarxConfig, NarxError, MAX_VALIDATION_FAILURES};
use super::{ClosedLoopStage, CLOSED_LOOP_HORIZONS};
use crate::identify::lm::{self, LmOptions, LmOutcome, LmReport, Problem};
use crate::identify::mlp::{Mlp, Normaliser, Shape};

/// The open-loop regressors of every cycle (rows `t = d … len − 1`, flattened) and their
/// measured targets. Delays never reach into another cycle.
pub(super) fn regressors(cycles: &[&Cycle], d: usize) -> (Vec<f64>, Vec<f64>) {
    let len = regressor_len(d);
    let (mut x, mut y) = (Vec::new(), Vec::new());
    let mut row = vec![0.0; len];
    for c in cycles {
        for t in d..c.len() {
            regressor(&c.inputs, &c.outputs, t, d, &mut row);
            x.extend_from_slice(&row);
            y.push(c.outputs[t]);
        }
    }
    (x, y)
}

/// A network of `shape` normalised on the flattened regressors `x` and targets `y`,
/// initial weights from `seed`.
fn initial_network(shape: Shape, x: &[f64], y: &[f64], seed: u64) -> Mlp {
    let rows: Vec<&[f64]> = x.chunks_exact(shape.inputs).collect();
    let input = Normaliser::from_rows(&rows, shape.inputs);
    let ys: Vec<[f64; 1]> = y.iter().map(|&v| [v]).collect();
    let output = Normaliser::from_rows(&ys, 1);
    Mlp::new(shape, input, output, seed)
}

/// The series-parallel training set in normalised units, one block per sample.
pub(super) struct OpenLoop {
    shape: Shape,
    z: Vec<f64>,
    targets: Vec<f64>,
}

impl OpenLoop {
    /// Normalises the flattened regressors `x` and targets `y` with `net`'s
    /// normalisations.
    fn new(net: &Mlp, x: &[f64], y: &[f64]) -> Self {
        let shape = net.shape();
        let mut z = vec![0.0; x.len()];
        for (zr, xr) in z
            .chunks_exact_mut(shape.inputs)
            .zip(x.chunks_exact(shape.inputs))
        {
            net.input.apply(xr, zr);
        }
        let targets = y
            .iter()
            .map(|v| (v - net.output.mean[0]) / net.output.std[0])
            .collect();
        Self { shape, z, targets }
    }

    fn row(&self, b: usize) -> &[f64] {
        &self.z[b * self.shape.inputs..(b + 1) * self.shape.inputs]
    }
}

impl Problem for OpenLoop {
    fn n_params(&self) -> usize {
        self.shape.n_params()
    }

    fn n_blocks(&self) -> usize {
        self.targets.len()
    }

    fn block_rows(&self) -> usize {
        1
    }

    fn residuals(&self, p: &[f64], b: usize, r: &mut [f64]) {
        self.shape.weights(p).eval(self.row(b), r);
        r[0] -= self.targets[b];
    }

    fn residuals_and_jacobian(&self, p: &[f64], b: usize, r: &mut [f64], jac: &mut [f64]) -> bool {
        self.shape.weights(p).jacobian(self.row(b), r, jac);
        r[0] -= self.targets[b];
        true
    }
}

/// The trained network and what each stage of [`train`] did.
pub(super) struct Trained {
    pub net: Mlp,
    pub open_loop: LmReport,
    pub closed_loop: Vec<ClosedLoopStage>,
    pub train_samples: usize,
}

/// The solver's options of a stage of up to `max_iterations` steps.
fn options(max_iterations: usize) -> LmOptions {
    LmOptions {
        max_iterations,
        max_validation_failures: MAX_VALIDATION_FAILURES,
        ..LmOptions::default()
    }
}

/// The open-loop (series-parallel) stage from `net`'s weights, early-stopped on the
/// open-loop error of the `val` cycles. Also returns, of the iterates it scored, the one
/// whose closed-loop error on the `val` cycles is lowest (the closed-loop stage's start).
fn open_loop_stage(
    net: &Mlp,
    x: &[f64],
    y: &[f64],
    val: &[&Cycle],
    cfg: &NarxConfig,
) -> Result<(LmOutcome, Vec<f64>), NarxError> {
    let problem = OpenLoop::new(net, x, y);
    let (xv, yv) = regressors(val, cfg.delays);
    let val_problem = OpenLoop::new(net, &xv, &yv);
    let simulated = ClosedLoop::new(net, val.to_vec(), cfg.delays, usize::MAX);
    let (mut best, mut start) = (f64::INFINITY, net.params());
    let mut score = |p: &[f64]| {
        let c = lm::cost(&simulated, p);
        if c < best {
            (best, start) = (c, p.to_vec());
        }
        lm::cost(&val_problem, p)
    };
    let opts = options(
        std::env::var("NARX_OL")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(cfg.max_iterations),
    );
    let out = lm::minimise_with_validation(&problem, &net.params(), &opts, &mut score)?;
    Ok((out, start))
}

/// The closed-loop (parallel) stages of [`CLOSED_LOOP_HORIZONS`] from `net`'s weights,
/// each early-stopped on the full closed-loop error of the `val` cycles; `net` ends with
/// the best weights.
fn closed_loop_stages(
    net: &mut Mlp,
    train: &[&Cycle],
    val: &[&Cycle],
    cfg: &NarxConfig,
) -> Result<Vec<ClosedLoopStage>, NarxError> {
    let frozen = net.clone();
    let d = cfg.delays;
    let mut p = net.params();
    let full_val = ClosedLoop::new(&frozen, val.to_vec(), d, usize::MAX);
    let (mut gbest, mut gp) = (lm::cost(&full_val, &p), p.clone());
    let mut stages = Vec::new();
    for &horizon in horizons().iter() {
        let h = horizon.unwrap_or(usize::MAX);
        let mut problem = ClosedLoop::new(&frozen, train.to_vec(), d, h);
        problem.decay = std::env::var("NARX_WD").ok().and_then(|v| v.parse::<f64>().ok()).unwrap_or(0.0).sqrt();
        let vh = if std::env::var("NARX_VFULL").is_ok() {
            usize::MAX
        } else {
            h
        };
        let val_problem = ClosedLoop::new(&frozen, val.to_vec(), d, vh);
        let mut score = |p: &[f64]| {
            let c = lm::cost(&full_val, p);
            if c < gbest {
                (gbest, gp) = (c, p.to_vec());
            }
            lm::cost(&val_problem, p)
        };
        let out = lm::minimise_with_validation(
            &problem,
            &p,
            &options(
                std::env::var("NARX_CL")
                    .ok()
                    .and_then(|v| v.parse().ok())
                    .unwrap_or(cfg.max_iterations),
            ),
            &mut score,
        )?;
        p = out.params;
        stages.push(ClosedLoopStage {
            horizon,
            report: out.report,
        });
    }
    if std::env::var("NARX_GBEST").is_ok() {
        p = gp;
    }
    net.set_params(&p);
    Ok(stages)
}

fn horizons() -> Vec<Option<usize>> {
    match std::env::var("NARX_H") {
        Ok(v) => v
            .split(',')
            .map(|h| h.parse::<usize>().ok().filter(|&h| h > 0))
            .collect(),
        Err(_) => CLOSED_LOOP_HORIZONS.to_vec(),
    }
}

/// Trains seed 002's network on the `train` cycles, early-stopped on the `val` cycles
/// (module docs: open loop, then closed loop over growing horizons).
pub(super) fn train(
    train: &[&Cycle],
    val: &[&Cycle],
    cfg: &NarxConfig,
) -> Result<Trained, NarxError> {
    let shape = Shape {
        inputs: regressor_len(cfg.delays),
        hidden: cfg.hidden,
        outputs: 1,
    };
    let (x, y) = regressors(train, cfg.delays);
    if y.len() < shape.n_params() {
        let needed = shape.n_params();
        return Err(NarxError::TooFewSamples {
            found: y.len(),
            needed,
        });
    }
    let mut net = initial_network(shape, &x, &y, cfg.seed);
    let (open, start) = open_loop_stage(&net, &x, &y, val, cfg)?;
    net.set_params(if std::env::var("NARX_OLD").is_ok() { &open.params } else { &start });
    let closed_loop = closed_loop_stages(&mut net, train, val, cfg)?;
    Ok(Trained {
        net,
        open_loop: open.report,
        closed_loop,
        train_samples: y.len(),
    })
}
