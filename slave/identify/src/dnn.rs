//! Seed 003's model-free 6D tool compensation: a fully connected network from the sensor's
//! motion to the wrench the tool puts on it (§III: three fully connected layers of 8 tanh
//! units were the best trade-off; reduced input X' = [θ, V_θ, A_P, A_θ]; mean-adjusted
//! inputs; output F = [fx, fy, fz, τx, τy, τz]).
//!
//! **Inputs** ([`features`], [`INPUTS`] = 15): the orientation as a 6D rotation
//! representation, then the angular velocity (3), linear acceleration (3) and angular
//! acceleration (3), by default rotated into the sensor frame ([`InputFrame`]; on the
//! simulator's dynamic-motion set base-frame vectors left the network's force error ~10 %
//! above the inertial model's, sensor-frame ones ~10 % below). The 6D representation is the second and
//! third rows of `R_BS`, i.e. the base y and z axes seen in the sensor frame: two rows of a
//! rotation matrix determine it (the third is their cross product), the map is continuous and
//! one-to-one (unlike the quaternion, whose q and −q are the same orientation and whose
//! Euler angles wrap), and with a level base the gravity the sensor sees is `−g` times the
//! base z axis in the sensor frame, so the dominant term of the wrench is linear in the
//! inputs.
//!
//! **Network**: `z₀ = (x − μₓ) / σₓ`; for each hidden layer `zₗ₊₁ = tanh(Wₗ zₗ + bₗ)`; the
//! last layer is linear; `F = μ_F + σ_F ŷ`. The normalisations are those of the training
//! part ([`Normaliser`]). The parameters are one vector, layer after layer, each layer
//! `Wₗ` (out × in, row-major) then `bₗ`.
//!
//! **Training** ([`fit`]): the loss is the mean squared error of the normalised outputs,
//! its gradient by backpropagation; Adam (β₁ 0.9, β₂ 0.999, ε 1e-8) on shuffled
//! mini-batches; a seeded random [`DnnConfig::validation_fraction`] of the samples (seed
//! 003: 10 %) is held out and training stops when its loss has not improved for
//! [`DnnConfig::patience`] epochs, returning the weights of the best validation epoch.
//! Seed 003 trained with Torch and does not give its optimiser settings; ours are the
//! defaults of [`DnnConfig`] (learning rate 3e-3 decayed ×0.98 per epoch, batches of 32,
//! at most 300 epochs, patience 30). Glorot-uniform initial weights, zero biases, everything drawn from
//! [`SplitMix64`], so a fit is a deterministic function of the data and the seed.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use super::inertial::{MotionSample, MotionState};
use super::mlp::{Normaliser, SplitMix64};
use crate::Progress;

mod training;

use training::{init, prepare, split, train_loop};

/// Network inputs: 6D orientation, angular velocity, linear and angular acceleration.
pub const INPUTS: usize = 15;
/// Network outputs: `[fx, fy, fz, τx, τy, τz]`.
pub const OUTPUTS: usize = 6;
/// Widest accepted hidden layer (the forward pass works on the stack).
pub const MAX_WIDTH: usize = 64;
/// Fewest samples accepted.
pub const MIN_SAMPLES: usize = 20;

/// The frame the angular velocity and the accelerations are given to the network in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum InputFrame {
    /// As recorded, robot base frame.
    Base,
    /// Rotated into the sensor frame by the sample's orientation (no physics, only a change
    /// of frame: the wrench is then a simpler function of the inputs).
    Sensor,
}

/// Architecture and training settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DnnConfig {
    /// Widths of the hidden layers (seed 003: [8, 8, 8]).
    pub hidden: Vec<usize>,
    /// Frame of the vector inputs (default [`InputFrame::Sensor`]).
    pub frame: InputFrame,
    /// Adam step size.
    pub learning_rate: f64,
    /// Factor applied to the step size after each epoch, in (0, 1].
    pub learning_rate_decay: f64,
    /// Samples per mini-batch.
    pub batch_size: usize,
    /// Most passes over the training part.
    pub max_epochs: usize,
    /// Epochs without a better validation loss before stopping.
    pub patience: usize,
    /// Part of the samples held out for validation, in (0, 0.5] (seed 003: 0.1).
    pub validation_fraction: f64,
    /// Seed of the split, the initial weights and the batch order.
    pub seed: u64,
}

impl Default for DnnConfig {
    fn default() -> Self {
        Self {
            hidden: vec![8, 8, 8],
            frame: InputFrame::Sensor,
            learning_rate: 3e-3,
            learning_rate_decay: 0.98,
            batch_size: 32,
            max_epochs: 300,
            patience: 30,
            validation_fraction: 0.1,
            seed: 1,
        }
    }
}

/// Why a network cannot be trained.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DnnError {
    /// Fewer samples than [`MIN_SAMPLES`].
    #[error("{found} samples are too few: the network needs at least {needed}")]
    TooFew {
        /// Samples given.
        found: usize,
        /// Samples needed.
        needed: usize,
    },
    /// A value of a sample is NaN or infinite.
    #[error("sample {index}: the {what} is not finite")]
    NonFinite {
        /// 0-based sample.
        index: usize,
        /// Which value.
        what: &'static str,
    },
    /// No hidden layer was asked for.
    #[error("the network needs at least one hidden layer")]
    NoLayers,
    /// A hidden layer is empty or wider than [`MAX_WIDTH`].
    #[error("hidden layer {layer} has {width} units; 1 to {MAX_WIDTH} are accepted")]
    BadWidth {
        /// 0-based hidden layer.
        layer: usize,
        /// Units asked for.
        width: usize,
    },
    /// A training setting is out of range.
    #[error("the training setting {what} is out of range")]
    BadSetting {
        /// Which setting, and its range.
        what: &'static str,
    },
}

/// How the training went.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrainingReport {
    /// Training-part loss (normalised MSE) after each epoch.
    pub training_loss: Vec<f64>,
    /// Validation loss after each epoch.
    pub validation_loss: Vec<f64>,
    /// Epoch of the kept weights (0: the initial weights).
    pub best_epoch: usize,
    /// Validation loss of the kept weights.
    pub best_validation_loss: f64,
    /// Samples trained on.
    pub training_samples: usize,
    /// Samples held out.
    pub validation_samples: usize,
}

/// A trained network with its normalisations. Serialisable, e.g. as JSON.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DnnModel {
    /// Frame of the vector inputs.
    pub frame: InputFrame,
    /// Layer widths, `[INPUTS, hidden…, OUTPUTS]`.
    pub widths: Vec<usize>,
    /// The weights (module docs' order).
    pub params: Vec<f64>,
    /// Input normalisation.
    pub input: Normaliser,
    /// Output normalisation.
    pub output: Normaliser,
    /// How the training went.
    pub report: TrainingReport,
}

impl DnnModel {
    /// The wrench `[fx, fy, fz, τx, τy, τz]` the tool puts on the sensor in this motion
    /// (compensated = measured − predicted). Allocates nothing.
    pub fn predict(&self, state: &MotionState) -> [f64; OUTPUTS] {
        let mut z = [0.0; INPUTS];
        self.input.apply(&features(state, self.frame), &mut z);
        let mut y = [0.0; OUTPUTS];
        eval(&self.widths, &self.params, &z, &mut y);
        self.output.invert(&mut y);
        y
    }
}

/// The network inputs of a motion state (module docs).
pub fn features(state: &MotionState, frame: InputFrame) -> [f64; INPUTS] {
    let r = state.orientation.to_rotation_matrix();
    let m = r.matrix();
    let mut x = [0.0; INPUTS];
    for c in 0..3 {
        x[c] = m[(1, c)];
        x[3 + c] = m[(2, c)];
    }
    let to_s = |v: &Vector3<f64>| match frame {
        InputFrame::Base => *v,
        InputFrame::Sensor => state.orientation.inverse_transform_vector(v),
    };
    x[6..9].copy_from_slice(to_s(&state.angular_velocity).as_slice());
    x[9..12].copy_from_slice(to_s(&state.linear_acceleration).as_slice());
    x[12..15].copy_from_slice(to_s(&state.angular_acceleration).as_slice());
    x
}

/// The target `[f, τ]` of a sample.
fn target(s: &MotionSample) -> [f64; OUTPUTS] {
    let (f, t) = (s.force, s.torque);
    [f.x, f.y, f.z, t.x, t.y, t.z]
}

/// Number of weights of a network of these widths.
fn n_params(widths: &[usize]) -> usize {
    widths.windows(2).map(|w| w[1] * (w[0] + 1)).sum()
}

/// `out = W a + b` for one layer whose weights start the slice `p`.
fn affine(p: &[f64], a: &[f64], out: &mut [f64]) {
    let n_in = a.len();
    let bias = &p[out.len() * n_in..];
    for (o, y) in out.iter_mut().enumerate() {
        let row = &p[o * n_in..(o + 1) * n_in];
        *y = bias[o] + row.iter().zip(a).map(|(w, x)| w * x).sum::<f64>();
    }
}

/// Normalised outputs at the normalised input `z`, on the stack.
fn eval(widths: &[usize], p: &[f64], z: &[f64], y: &mut [f64]) {
    let (mut a, mut b) = ([0.0; MAX_WIDTH], [0.0; MAX_WIDTH]);
    a[..z.len()].copy_from_slice(z);
    let last = widths.len() - 2;
    let mut off = 0;
    for l in 0..=last {
        let (n_in, n_out) = (widths[l], widths[l + 1]);
        affine(&p[off..], &a[..n_in], &mut b[..n_out]);
        if l < last {
            b[..n_out].iter_mut().for_each(|v| *v = v.tanh());
        }
        std::mem::swap(&mut a, &mut b);
        off += n_out * (n_in + 1);
    }
    y.copy_from_slice(&a[..y.len()]);
}

/// Refuses an empty or too wide layer list and out-of-range settings.
fn check_config(cfg: &DnnConfig) -> Result<(), DnnError> {
    if cfg.hidden.is_empty() {
        return Err(DnnError::NoLayers);
    }
    let too = |w: &usize| *w == 0 || *w > MAX_WIDTH;
    if let Some((layer, &width)) = cfg.hidden.iter().enumerate().find(|(_, w)| too(w)) {
        return Err(DnnError::BadWidth { layer, width });
    }
    let (lr, decay, vf) = (
        cfg.learning_rate,
        cfg.learning_rate_decay,
        cfg.validation_fraction,
    );
    let bad = [
        (!(lr > 0.0 && lr.is_finite()), "learning_rate (> 0)"),
        (!(decay > 0.0 && decay <= 1.0), "learning_rate_decay (0, 1]"),
        (cfg.batch_size == 0, "batch_size (≥ 1)"),
        (cfg.max_epochs == 0, "max_epochs (≥ 1)"),
        (!(vf > 0.0 && vf <= 0.5), "validation_fraction (0, 0.5]"),
    ];
    match bad.iter().find(|(b, _)| *b) {
        Some(&(_, what)) => Err(DnnError::BadSetting { what }),
        None => Ok(()),
    }
}

/// Refuses too few samples and non-finite values, naming the first.
fn check_samples(samples: &[MotionSample]) -> Result<(), DnnError> {
    if samples.len() < MIN_SAMPLES {
        let (found, needed) = (samples.len(), MIN_SAMPLES);
        return Err(DnnError::TooFew { found, needed });
    }
    for (index, s) in samples.iter().enumerate() {
        let st = &s.state;
        let parts: [(&[f64], &'static str); 6] = [
            (st.orientation.coords.as_slice(), "orientation"),
            (st.angular_velocity.as_slice(), "angular velocity"),
            (st.linear_acceleration.as_slice(), "linear acceleration"),
            (st.angular_acceleration.as_slice(), "angular acceleration"),
            (s.force.as_slice(), "force"),
            (s.torque.as_slice(), "torque"),
        ];
        if let Some(&(_, what)) = parts.iter().find(|(v, _)| v.iter().any(|x| !x.is_finite())) {
            return Err(DnnError::NonFinite { index, what });
        }
    }
    Ok(())
}

/// Trains the network of `cfg` on the samples (module docs), refusing too few samples,
/// non-finite values and bad settings.
pub fn fit(samples: &[MotionSample], cfg: &DnnConfig) -> Result<DnnModel, DnnError> {
    fit_with_progress(samples, cfg, &mut |_, _, _| {})
}

/// [`fit`], telling `progress(epoch, max_epochs, validation_loss)` after every epoch.
pub fn fit_with_progress(
    samples: &[MotionSample],
    cfg: &DnnConfig,
    progress: &mut Progress<'_>,
) -> Result<DnnModel, DnnError> {
    check_config(cfg)?;
    check_samples(samples)?;
    let mut rng = SplitMix64::new(cfg.seed);
    let (val, train) = split(samples.len(), cfg.validation_fraction, &mut rng);
    let (data, input, output) = prepare(samples, &train, cfg.frame);
    let mut widths = vec![INPUTS];
    widths.extend(&cfg.hidden);
    widths.push(OUTPUTS);
    let p = init(&widths, &mut rng);
    let (params, report) = train_loop(&widths, p, &data, (&train, &val), cfg, &mut rng, progress);
    Ok(DnnModel {
        frame: cfg.frame,
        widths,
        params,
        input,
        output,
        report,
    })
}

#[cfg(test)]
mod tests;
