//! Seed 002 §3.2: the needle–tissue interaction force `F_r` from the instrument's proximal
//! force sensor and the needle motor by a NARX (nonlinear autoregressive with exogenous
//! inputs) recurrent network, seed 002 eq. 3,
//!
//! `ŷ(t) = f(u(t), u(t−1), …, u(t−d), ŷ(t−1), …, ŷ(t−d))`, `u = [f_x, f_y, f_z, θ, θ̇]`,
//!
//! with `f` eqs. 1–2: the one-hidden-layer `tansig` network of [`super::mlp`] (normalised
//! inputs and output; the paper chose 15 hidden units and d = 2). The paper's eq. 3 starts
//! at `u(t−1)`; the current sample `u(t)` is included here (it is available online).
//!
//! - **Regressor.** `[u(t), u(t−1), …, u(t−d), y(t−1), …, y(t−d)]`, `5 (d + 1) + d` values.
//! - **Episodes.** The data come in insertion cycles ([`Cycle`]); delays never cross a
//!   cycle: in each cycle the first regressor is at `t = d`, and the state restarts.
//! - **Training** (`narx/train.rs`), by Levenberg–Marquardt ([`super::lm`]) on the
//!   normalised output error, analytic Jacobians, in two stages: **open loop**
//!   (series-parallel, as seed 002 trains: the past outputs in the regressor are the
//!   MEASURED ones), early-stopped on the open-loop validation error; and **closed loop**
//!   (parallel: the network's own past estimates fed back, as the model is used; the
//!   Jacobian by real-time recurrent learning, `narx/closed_loop.rs`), early-stopped on
//!   the closed-loop validation error, from the initial weights. The weights with the
//!   lower closed-loop validation error are kept ([`NarxModel::weights`]).
//! - **Validation.** Cycles 3, 7, 11, … (every [`VALIDATION_EVERY`]-th; the last cycle when
//!   there are fewer) are held out; each stage stops after [`MAX_VALIDATION_FAILURES`]
//!   consecutive failures and keeps its best weights.
//! - **Closed loop (parallel) prediction.** The past outputs are the model's own
//!   predictions; the first d outputs of a cycle are initialised from the MEASUREMENTS
//!   (and returned unchanged as the first d predictions). [`NarxEstimator`] is the same,
//!   one sample at a time, for the online loop.
//! - **Metrics** ([`evaluate`]): RMSE, error `ŷ − y` mean ± sample std, and the
//!   least-squares regression `ŷ ≈ slope · y + intercept` (WITH intercept, as MATLAB's
//!   regression plot from which seed 002 reports its slope 0.95) with its R.
//!
//! Seed 002's figures (§3.2, §6.2, Fig. 10): 8725 samples split 5672 / 1745 / 1308 into
//! training, validation and test; hidden units 10–50 and delays 1–5 searched, 15 and 2
//! chosen, training MSE 10⁻⁴; on unseen data the estimate's error is −0.01 ± 0.09 N, its
//! RMSE 0.15 N and its regression slope 0.95.

use serde::{Deserialize, Serialize};

use super::lm::LmReport;
use super::mlp::Mlp;

mod check;
mod closed_loop;
mod figures;
mod open_loop;
mod stream;
mod train;

pub use check::NarxError;
pub use figures::{evaluate, NarxMetrics};
pub use stream::NarxEstimator;

/// Exogenous inputs per sample: `f_x, f_y, f_z` (N), `θ` (rad), `θ̇` (rad/s).
pub const N_INPUTS: usize = 5;

/// Every this-many-th cycle (the last of each group) is the validation set.
pub const VALIDATION_EVERY: usize = 4;

/// Consecutive validation failures that stop each training stage (MATLAB `trainlm`'s
/// default).
pub const MAX_VALIDATION_FAILURES: usize = 6;

/// Weight decay λ of the closed-loop stage: `½ λ ‖p‖²` added to the cost `½ Σ r²` (weights
/// of the normalised network, whose residual per sample is about 0.05 once trained).
pub const CLOSED_LOOP_WEIGHT_DECAY: f64 = 0.01;

/// Fewest cycles [`fit`] accepts: one to train on, one to validate on.
pub const MIN_CYCLES: usize = 2;

/// One insertion cycle: exogenous inputs and the measured output, sample by sample.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Cycle {
    /// `u(t) = [f_x, f_y, f_z, θ, θ̇]`.
    pub inputs: Vec<[f64; N_INPUTS]>,
    /// `y(t) = F_r` (N).
    pub outputs: Vec<f64>,
}

impl Cycle {
    /// Number of samples (of the outputs).
    pub fn len(&self) -> usize {
        self.outputs.len()
    }

    /// True when the cycle has no sample.
    pub fn is_empty(&self) -> bool {
        self.outputs.is_empty()
    }
}

/// Splits rows into cycles: a new cycle starts wherever `cycle_id` changes. The three
/// slices are read up to the shortest.
pub fn split_cycles(inputs: &[[f64; N_INPUTS]], outputs: &[f64], cycle_id: &[f64]) -> Vec<Cycle> {
    let mut cycles: Vec<Cycle> = Vec::new();
    let mut last: Option<f64> = None;
    for ((u, y), id) in inputs.iter().zip(outputs).zip(cycle_id) {
        if last != Some(*id) {
            cycles.push(Cycle {
                inputs: Vec::new(),
                outputs: Vec::new(),
            });
            last = Some(*id);
        }
        let c = cycles.last_mut().expect("a cycle was just pushed");
        c.inputs.push(*u);
        c.outputs.push(*y);
    }
    cycles
}

/// Network size, delays and training budget. The default is seed 002's network (15
/// hidden units, d = 2); on the simulator's needle data (about 5800 training samples) it
/// trains in about 15–30 s on two cores.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct NarxConfig {
    /// Hidden `tansig` units (seed 002: 15).
    pub hidden: usize,
    /// Delays d of the inputs and of the fed-back output (seed 002: 2).
    pub delays: usize,
    /// Seed of the initial weights.
    pub seed: u64,
    /// Largest number of Levenberg–Marquardt steps of each stage (open loop, closed loop).
    pub max_iterations: usize,
}

impl Default for NarxConfig {
    fn default() -> Self {
        Self {
            hidden: 15,
            delays: 2,
            seed: 1,
            max_iterations: 100,
        }
    }
}

/// A trained NARX model. Serialisable, e.g. as JSON.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NarxModel {
    /// The network: `5 (d + 1) + d` inputs (module docs' regressor), 1 output (N).
    pub net: Mlp,
    /// Delays d.
    pub delays: usize,
    /// What the open-loop stage did (costs in normalised units, training set).
    pub report: LmReport,
    /// What the closed-loop stage did (costs: the normalised simulation error of the
    /// training cycles plus the weight decay); `None` in files written before it existed.
    #[serde(default)]
    pub closed_loop_report: Option<LmReport>,
    /// The weights the selection compared (empty in files written before it existed).
    #[serde(default)]
    pub candidates: Vec<Candidate>,
    /// Which of them the network holds.
    #[serde(default)]
    pub weights: NarxWeights,
    /// Regressors (samples) trained on.
    pub train_samples: usize,
    /// Regressors (samples) validated on.
    pub validation_samples: usize,
    /// Cycles validated on (indices into the cycles given to [`fit`]).
    pub validation_cycles: Vec<usize>,
}

/// Where a model's weights come from (`narx/train.rs`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum NarxWeights {
    /// The open-loop (series-parallel) fit: all that models trained before the closed-loop
    /// stage existed hold.
    #[default]
    OpenLoop,
    /// The closed-loop (parallel) fit.
    ClosedLoop,
}

/// A candidate of the final selection and its score.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Candidate {
    /// Which weights.
    pub weights: NarxWeights,
    /// Their closed-loop RMSE on the validation cycles (N).
    pub validation_rmse: f64,
}

/// Number of regressor values for `delays`: `5 (d + 1) + d`.
pub fn regressor_len(delays: usize) -> usize {
    N_INPUTS * (delays + 1) + delays
}

/// Writes the regressor of seed 002 eq. 3 at `t` (≥ d) of a cycle into `out`, the past
/// outputs taken from `y` (measured or predicted, same cycle).
fn regressor(inputs: &[[f64; N_INPUTS]], y: &[f64], t: usize, d: usize, out: &mut [f64]) {
    let (u_part, y_part) = out.split_at_mut(N_INPUTS * (d + 1));
    for (k, chunk) in u_part.chunks_exact_mut(N_INPUTS).enumerate() {
        chunk.copy_from_slice(&inputs[t - k]);
    }
    for (k, v) in y_part.iter_mut().enumerate() {
        *v = y[t - 1 - k];
    }
}

/// Indices of the validation cycles (module docs).
pub fn validation_cycles(n: usize) -> Vec<usize> {
    let v: Vec<usize> = (0..n)
        .filter(|i| i % VALIDATION_EVERY == VALIDATION_EVERY - 1)
        .collect();
    if v.is_empty() && n > 0 {
        vec![n - 1]
    } else {
        v
    }
}

/// Trains the NARX model of the module docs on `cycles` (training and validation cycles
/// chosen by [`validation_cycles`]): open loop and closed loop, each stage early-stopped
/// on its own validation error, keeping the weights that are better in closed loop.
pub fn fit(cycles: &[Cycle], cfg: &NarxConfig) -> Result<NarxModel, NarxError> {
    check::check(cycles, cfg)?;
    let val_idx = validation_cycles(cycles.len());
    let pick = |want: bool| -> Vec<&Cycle> {
        let keep = |(i, _): &(usize, &Cycle)| val_idx.contains(i) == want;
        cycles
            .iter()
            .enumerate()
            .filter(keep)
            .map(|(_, c)| c)
            .collect()
    };
    let (val, train) = (pick(true), pick(false));
    let out = train::train(&train, &val, cfg)?;
    Ok(NarxModel {
        net: out.net,
        delays: cfg.delays,
        report: out.open_loop,
        closed_loop_report: Some(out.closed_loop),
        candidates: out.candidates,
        weights: out.weights,
        train_samples: out.train_samples,
        validation_samples: val.iter().map(|c| c.len() - cfg.delays).sum(),
        validation_cycles: val_idx,
    })
}

/// The network at regressor `x` (physical units), `z` a scratch buffer as long as `x`:
/// seed 002 eqs. 1–2.
fn net_output(net: &Mlp, x: &[f64], z: &mut [f64]) -> f64 {
    net.input.apply(x, z);
    let mut y = [0.0];
    net.weights().eval(z, &mut y);
    net.output.invert(&mut y);
    y[0]
}

impl NarxModel {
    /// One-step-ahead (open-loop) predictions of a cycle: the past outputs are the
    /// measured ones. The first d values are the measurements.
    pub fn predict_open_loop(&self, cycle: &Cycle) -> Result<Vec<f64>, NarxError> {
        self.predict(cycle, false)
    }

    /// Closed-loop (simulation) predictions of a cycle, seed 002 eq. 3 as used: the past
    /// outputs are the model's own, the first d initialised from (and equal to) the
    /// measurements.
    pub fn predict_closed_loop(&self, cycle: &Cycle) -> Result<Vec<f64>, NarxError> {
        self.predict(cycle, true)
    }

    /// The predictions of a cycle, the past outputs fed back (`closed`) or measured.
    fn predict(&self, cycle: &Cycle, closed: bool) -> Result<Vec<f64>, NarxError> {
        let d = self.delays;
        check::check_cycle(cycle, 0, d)?;
        let mut y: Vec<f64> = cycle.outputs[..d].to_vec();
        let (mut x, mut z) = (vec![0.0; regressor_len(d)], vec![0.0; regressor_len(d)]);
        for t in d..cycle.len() {
            let past = if closed { &y[..] } else { &cycle.outputs[..] };
            regressor(&cycle.inputs, past, t, d, &mut x);
            y.push(net_output(&self.net, &x, &mut z));
        }
        Ok(y)
    }

    /// A streaming closed-loop estimator of this model, for the online loop: one
    /// [`NarxEstimator::step`] per sample gives what [`NarxModel::predict_closed_loop`]
    /// gives for the whole cycle. Starts from zero outputs (see [`NarxEstimator`]).
    pub fn estimator(&self) -> NarxEstimator {
        NarxEstimator::new(self.net.clone(), self.delays)
    }
}

#[cfg(test)]
mod tests;
