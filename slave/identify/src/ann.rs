//! Seed 000 §III-B, eq. 6: the tool's load as a feed-forward network with one hidden
//! sigmoid layer ([`super::mlp`], `tansig` units, linear outputs) from the Euler angles
//! (θx, θy, θz) of the end-effector to the sensor force (Fx, Fy, Fz), trained by
//! Levenberg–Marquardt ([`super::lm`], analytic Jacobian) on the mean squared error, with
//! early stopping after 6 validation failures (the paper's, MATLAB `trainlm`'s default).
//!
//! - **Euler convention.** θx, θy, θz are roll, pitch, yaw of the flange orientation `R_BF`
//!   (`qw, qx, qy, qz`, flange in base frame) with `R_BF = R_z(θz) R_y(θy) R_x(θx)`
//!   (rotations about the fixed base axes x, then y, then z; nalgebra's `euler_angles`).
//!   θy is in [−π/2, π/2]; θx and θz are angles on a circle, and a network cannot follow
//!   their jump at ±π (a tool hanging straight down has θx ≈ ±π). So each of them is
//!   wrapped into `(c − π, c + π]` about its circular mean c over the training data; the
//!   centres are part of the model and applied again in [`AnnModel::predict`].
//! - **Split.** Every [`VALIDATION_EVERY`]-th sample (indices 6, 13, 20, …, about 14 %)
//!   is the validation set, the rest trains (MATLAB draws a random 70/15/15 split; an
//!   interleaved one is deterministic and, on a recorded trajectory, covers the same poses
//!   as the training set). The normalisations come from the training samples.
//! - **Cost.** The residuals are the normalised outputs minus the normalised targets, so
//!   each axis weighs by its spread; minimising `½ Σ r²` minimises their mean square.

use nalgebra::UnitQuaternion;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

use super::lm::{self, LmError, LmOptions, LmReport, Problem};
use super::mlp::{Mlp, Normaliser, Shape};
use super::pairs::{check_lengths, check_values, PairFault};
use crate::Progress;

/// Every this-many-th sample (the last of each group) is held out for validation.
pub const VALIDATION_EVERY: usize = 7;

/// Consecutive validation failures that stop the training (seed 000 §III-B).
pub const MAX_VALIDATION_FAILURES: usize = 6;

/// Fewest samples whatever the network size (and at least one per weight, see [`fit`]).
pub const MIN_SAMPLES: usize = 2 * VALIDATION_EVERY;

pub use super::pairs::UNIT_TOLERANCE;

/// A trained eq. 6 network.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AnnModel {
    /// The network: 3 inputs (θx, θy, θz, rad), 3 outputs (Fx, Fy, Fz, N).
    pub net: Mlp,
    /// Centres c of the angle wrapping `(c − π, c + π]` (module docs), rad.
    pub angle_centres: [f64; 3],
    /// What the solver did (costs in normalised units, training set).
    pub report: LmReport,
    /// Samples trained on.
    pub train_samples: usize,
    /// Samples validated on.
    pub validation_samples: usize,
}

/// Why eq. 6 cannot be trained on, or evaluated at, the data given.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AnnError {
    /// The network was asked for no hidden unit.
    #[error("the network needs at least one hidden unit")]
    NoHiddenUnits,
    /// Fewer samples than the network needs.
    #[error("{found} samples are too few: a network of {hidden} hidden units needs {needed}")]
    TooFewSamples {
        /// Samples given.
        found: usize,
        /// Samples needed.
        needed: usize,
        /// Hidden units asked for.
        hidden: usize,
    },
    /// The inputs are inconsistent: counts, non-finite values, non-unit quaternions.
    #[error(transparent)]
    Input(#[from] PairFault),
    /// The solver could not run.
    #[error("Levenberg–Marquardt: {0}")]
    Solver(#[from] LmError),
}

/// (θx, θy, θz) of `q` (rad, module docs' convention, not yet wrapped).
pub fn euler_angles(q: &UnitQuaternion<f64>) -> [f64; 3] {
    let (x, y, z) = q.euler_angles();
    [x, y, z]
}

/// `a` wrapped into `(c − π, c + π]`.
fn wrap_about(a: f64, c: f64) -> f64 {
    let d = (a - c).rem_euclid(2.0 * PI);
    c + if d > PI { d - 2.0 * PI } else { d }
}

/// Circular mean `atan2(Σ sin a, Σ cos a)` of each angle (0 when undefined).
fn circular_means(angles: &[[f64; 3]]) -> [f64; 3] {
    let mut c = [0.0; 3];
    for (k, ck) in c.iter_mut().enumerate() {
        let (s, co) = angles
            .iter()
            .fold((0.0, 0.0), |(s, co), a| (s + a[k].sin(), co + a[k].cos()));
        *ck = if s == 0.0 && co == 0.0 {
            0.0
        } else {
            s.atan2(co)
        };
    }
    c
}

/// The Euler angles of every orientation, refusing non-finite and non-unit quaternions.
fn all_angles(orientations: &[[f64; 4]]) -> Result<Vec<[f64; 3]>, AnnError> {
    let quats = check_values(orientations, &[])?;
    Ok(quats.iter().map(euler_angles).collect())
}

/// Samples a network of `hidden` units needs: one per weight (3 equations each), and at
/// least [`MIN_SAMPLES`].
pub fn samples_needed(hidden: usize) -> usize {
    let shape = Shape {
        inputs: 3,
        hidden,
        outputs: 3,
    };
    shape.n_params().max(MIN_SAMPLES)
}

/// Checks the inputs; returns the Euler angles of every sample.
fn checked(
    orientations: &[[f64; 4]],
    forces: &[[f64; 3]],
    hidden: usize,
) -> Result<Vec<[f64; 3]>, AnnError> {
    if hidden == 0 {
        return Err(AnnError::NoHiddenUnits);
    }
    check_lengths(orientations, forces)?;
    let needed = samples_needed(hidden);
    if forces.len() < needed {
        let found = forces.len();
        return Err(AnnError::TooFewSamples {
            found,
            needed,
            hidden,
        });
    }
    let quats = check_values(orientations, forces)?;
    Ok(quats.iter().map(euler_angles).collect())
}

/// The training (or validation) set in normalised units, as an LM problem.
struct NetProblem {
    shape: Shape,
    inputs: Vec<[f64; 3]>,
    targets: Vec<[f64; 3]>,
}

impl NetProblem {
    /// Normalises the samples `index` of `x`, `y`.
    fn new(shape: Shape, net: &Mlp, x: &[[f64; 3]], y: &[[f64; 3]], index: &[usize]) -> Self {
        let norm = |n: &Normaliser, v: &[f64; 3]| {
            let mut z = [0.0; 3];
            n.apply(v, &mut z);
            z
        };
        Self {
            shape,
            inputs: index.iter().map(|&i| norm(&net.input, &x[i])).collect(),
            targets: index.iter().map(|&i| norm(&net.output, &y[i])).collect(),
        }
    }
}

impl Problem for NetProblem {
    fn n_params(&self) -> usize {
        self.shape.n_params()
    }

    fn n_blocks(&self) -> usize {
        self.inputs.len()
    }

    fn block_rows(&self) -> usize {
        3
    }

    fn residuals(&self, p: &[f64], b: usize, r: &mut [f64]) {
        self.shape.weights(p).eval(&self.inputs[b], r);
        r.iter_mut()
            .zip(&self.targets[b])
            .for_each(|(r, t)| *r -= t);
    }

    fn residuals_and_jacobian(&self, p: &[f64], b: usize, r: &mut [f64], jac: &mut [f64]) -> bool {
        self.shape.weights(p).jacobian(&self.inputs[b], r, jac);
        r.iter_mut()
            .zip(&self.targets[b])
            .for_each(|(r, t)| *r -= t);
        true
    }
}

/// Trains eq. 6 with `hidden` units on `forces` (N, sensor frame) read at `orientations`
/// (`qw, qx, qy, qz`, flange in base frame): initial weights from `seed`, at most
/// `max_iterations` LM steps, early stop after [`MAX_VALIDATION_FAILURES`] validation
/// failures keeping the best-validation weights.
pub fn fit(
    orientations: &[[f64; 4]],
    forces: &[[f64; 3]],
    hidden: usize,
    seed: u64,
    max_iterations: usize,
) -> Result<AnnModel, AnnError> {
    let data = (orientations, forces);
    fit_with_progress(data, hidden, seed, max_iterations, &mut |_, _, _| {})
}

/// The untrained network of `hidden` units, normalised on the training samples `train`
/// of the inputs `x` (wrapped angles) and `forces`, its weights drawn from `seed`.
fn initial_network(
    (x, forces): (&[[f64; 3]], &[[f64; 3]]),
    train: &[usize],
    hidden: usize,
    seed: u64,
) -> (Shape, Mlp) {
    let pick = |v: &[[f64; 3]]| train.iter().map(|&i| v[i]).collect::<Vec<_>>();
    let shape = Shape {
        inputs: 3,
        hidden,
        outputs: 3,
    };
    let input = Normaliser::from_rows(&pick(x), 3);
    let output = Normaliser::from_rows(&pick(forces), 3);
    (shape, Mlp::new(shape, input, output, seed))
}

/// [`fit`] on `(orientations, forces)`, telling `progress(step, max_iterations,
/// validation_cost)` at every Levenberg–Marquardt step.
pub fn fit_with_progress(
    (orientations, forces): (&[[f64; 4]], &[[f64; 3]]),
    hidden: usize,
    seed: u64,
    max_iterations: usize,
    progress: &mut Progress<'_>,
) -> Result<AnnModel, AnnError> {
    let raw = checked(orientations, forces, hidden)?;
    let is_val = |i: usize| i % VALIDATION_EVERY == VALIDATION_EVERY - 1;
    let (val, train): (Vec<usize>, Vec<usize>) = (0..raw.len()).partition(|&i| is_val(i));
    let train_angles: Vec<[f64; 3]> = train.iter().map(|&i| raw[i]).collect();
    let centres = circular_means(&train_angles);
    let x: Vec<[f64; 3]> = raw.iter().map(|a| wrapped(a, &centres)).collect();
    let (shape, mut net) = initial_network((&x, forces), &train, hidden, seed);
    let train_p = NetProblem::new(shape, &net, &x, forces, &train);
    let val_p = NetProblem::new(shape, &net, &x, forces, &val);
    let opts = LmOptions {
        max_iterations,
        max_validation_failures: MAX_VALIDATION_FAILURES,
        ..LmOptions::default()
    };
    let mut steps = 0;
    let mut score = |p: &[f64]| {
        let c = lm::cost(&val_p, p);
        steps += 1;
        progress(steps, max_iterations, c);
        c
    };
    let out = lm::minimise_with_validation(&train_p, &net.params(), &opts, &mut score)?;
    net.set_params(&out.params);
    Ok(AnnModel {
        net,
        angle_centres: centres,
        report: out.report,
        train_samples: train.len(),
        validation_samples: val.len(),
    })
}

/// The angles wrapped about the centres (θy is never moved: it lies in [−π/2, π/2]).
fn wrapped(a: &[f64; 3], c: &[f64; 3]) -> [f64; 3] {
    [wrap_about(a[0], c[0]), a[1], wrap_about(a[2], c[2])]
}

impl AnnModel {
    /// The network's inputs for one orientation: (θx, θy, θz) wrapped about the centres.
    pub fn inputs(&self, q: &UnitQuaternion<f64>) -> [f64; 3] {
        wrapped(&euler_angles(q), &self.angle_centres)
    }

    /// Eq. 6 at one orientation: the force (N, sensor frame). Allocates nothing.
    pub fn predict_one(&self, q: &UnitQuaternion<f64>) -> [f64; 3] {
        let mut y = [0.0; 3];
        self.net.forward_into(&self.inputs(q), &mut y);
        y
    }

    /// Eq. 6 at every orientation `qw, qx, qy, qz` (flange in base frame).
    pub fn predict(&self, orientations: &[[f64; 4]]) -> Result<Vec<[f64; 3]>, AnnError> {
        let angles = all_angles(orientations)?;
        let one = |a: &[f64; 3]| {
            let mut y = [0.0; 3];
            self.net
                .forward_into(&wrapped(a, &self.angle_centres), &mut y);
            y
        };
        Ok(angles.iter().map(one).collect())
    }
}

#[cfg(test)]
mod tests;
