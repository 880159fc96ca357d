//! Training of the seed 003 network of [`super`]: the per-sample scratch buffers with the
//! forward and backward passes, the normalised data set and its loss, Adam, the seeded
//! split, shuffle and initial weights, and the epoch loop with early stopping (the module
//! docs of [`super`] give the method).

use super::{affine, features, n_params, target, DnnConfig, InputFrame, TrainingReport};
use super::{INPUTS, OUTPUTS};
use crate::inertial::MotionSample;
use crate::mlp::{Normaliser, SplitMix64};
use crate::Progress;

/// Activations and back-propagated errors of one sample, per layer.
pub(super) struct Scratch {
    acts: Vec<Vec<f64>>,
    deltas: Vec<Vec<f64>>,
}

impl Scratch {
    pub(super) fn new(widths: &[usize]) -> Self {
        let v = || widths.iter().map(|&w| vec![0.0; w]).collect();
        Self {
            acts: v(),
            deltas: v(),
        }
    }

    /// Forward pass keeping every layer's output.
    fn forward(&mut self, widths: &[usize], p: &[f64], z: &[f64]) {
        self.acts[0].copy_from_slice(z);
        let last = widths.len() - 2;
        let mut off = 0;
        for l in 0..=last {
            let (head, tail) = self.acts.split_at_mut(l + 1);
            affine(&p[off..], &head[l], &mut tail[0]);
            if l < last {
                tail[0].iter_mut().for_each(|v| *v = v.tanh());
            }
            off += widths[l + 1] * (widths[l] + 1);
        }
    }

    /// Adds `scale · ∂‖ŷ − y‖²/∂p` to `grad` after [`Scratch::forward`]; returns `‖ŷ − y‖²`.
    fn backward(
        &mut self,
        widths: &[usize],
        p: &[f64],
        y: &[f64],
        scale: f64,
        grad: &mut [f64],
    ) -> f64 {
        let last = widths.len() - 1;
        let mut sq = 0.0;
        for (d, (yh, yt)) in self.deltas[last]
            .iter_mut()
            .zip(self.acts[last].iter().zip(y))
        {
            sq += (yh - yt).powi(2);
            *d = 2.0 * scale * (yh - yt);
        }
        let mut off = n_params(widths);
        for l in (0..last).rev() {
            let (n_in, n_out) = (widths[l], widths[l + 1]);
            off -= n_out * (n_in + 1);
            let (dl, dnext) = self.deltas.split_at_mut(l + 1);
            let (g, w) = (&mut grad[off..], &p[off..]);
            for (o, d) in dnext[0].iter().enumerate() {
                for (i, a) in self.acts[l].iter().enumerate() {
                    g[o * n_in + i] += d * a;
                }
                g[n_out * n_in + o] += d;
            }
            if l > 0 {
                for (i, (di, a)) in dl[l].iter_mut().zip(&self.acts[l]).enumerate() {
                    let s: f64 = (0..n_out).map(|o| w[o * n_in + i] * dnext[0][o]).sum();
                    *di = s * (1.0 - a * a);
                }
            }
        }
        sq
    }
}

/// Normalised inputs and targets.
pub(super) struct Data {
    pub(super) z: Vec<[f64; INPUTS]>,
    pub(super) y: Vec<[f64; OUTPUTS]>,
}

impl Data {
    /// Mean loss over `idx`, its gradient added to `grad` if given.
    pub(super) fn loss(
        &self,
        widths: &[usize],
        p: &[f64],
        idx: &[usize],
        s: &mut Scratch,
        mut grad: Option<&mut [f64]>,
    ) -> f64 {
        let scale = 1.0 / (idx.len() * OUTPUTS) as f64;
        let last = widths.len() - 1;
        let mut total = 0.0;
        for &i in idx {
            s.forward(widths, p, &self.z[i]);
            total += match grad.as_deref_mut() {
                Some(g) => s.backward(widths, p, &self.y[i], scale, g),
                None => s.acts[last]
                    .iter()
                    .zip(&self.y[i])
                    .map(|(a, b)| (a - b).powi(2))
                    .sum(),
            };
        }
        total * scale
    }
}

/// Adam's moment estimates.
struct Adam {
    m: Vec<f64>,
    v: Vec<f64>,
    t: i32,
    lr: f64,
}

impl Adam {
    const B1: f64 = 0.9;
    const B2: f64 = 0.999;
    const EPS: f64 = 1e-8;

    /// Zero moments for `n` weights, step size `lr`.
    fn new(n: usize, lr: f64) -> Self {
        Self {
            m: vec![0.0; n],
            v: vec![0.0; n],
            t: 0,
            lr,
        }
    }

    /// One Adam update of `p` by the gradient `g`.
    fn step(&mut self, p: &mut [f64], g: &[f64]) {
        self.t += 1;
        let (c1, c2) = (1.0 - Self::B1.powi(self.t), 1.0 - Self::B2.powi(self.t));
        for k in 0..p.len() {
            self.m[k] = Self::B1 * self.m[k] + (1.0 - Self::B1) * g[k];
            self.v[k] = Self::B2 * self.v[k] + (1.0 - Self::B2) * g[k] * g[k];
            p[k] -= self.lr * (self.m[k] / c1) / ((self.v[k] / c2).sqrt() + Self::EPS);
        }
    }
}

/// Fisher–Yates shuffle by `rng`.
fn shuffle(v: &mut [usize], rng: &mut SplitMix64) {
    for i in (1..v.len()).rev() {
        let j = (rng.next_u64() % (i as u64 + 1)) as usize;
        v.swap(i, j);
    }
}

/// Glorot-uniform weights, zero biases.
pub(super) fn init(widths: &[usize], rng: &mut SplitMix64) -> Vec<f64> {
    let mut p = Vec::with_capacity(n_params(widths));
    for w in widths.windows(2) {
        let limit = (6.0 / (w[0] + w[1]) as f64).sqrt();
        p.extend((0..w[0] * w[1]).map(|_| limit * rng.uniform_pm1()));
        p.extend(std::iter::repeat_n(0.0, w[1]));
    }
    p
}

/// The seeded random split: (validation, training) sample indices.
pub(super) fn split(n: usize, fraction: f64, rng: &mut SplitMix64) -> (Vec<usize>, Vec<usize>) {
    let mut order: Vec<usize> = (0..n).collect();
    shuffle(&mut order, rng);
    let n_val = ((n as f64 * fraction).round() as usize).max(1);
    let train = order.split_off(n_val);
    (order, train)
}

/// Normalisations from the training part and the normalised data set.
pub(super) fn prepare(
    samples: &[MotionSample],
    train: &[usize],
    frame: InputFrame,
) -> (Data, Normaliser, Normaliser) {
    let x: Vec<[f64; INPUTS]> = samples.iter().map(|s| features(&s.state, frame)).collect();
    let y: Vec<[f64; OUTPUTS]> = samples.iter().map(target).collect();
    let input = Normaliser::from_rows(&train.iter().map(|&i| x[i]).collect::<Vec<_>>(), INPUTS);
    let output = Normaliser::from_rows(&train.iter().map(|&i| y[i]).collect::<Vec<_>>(), OUTPUTS);
    let mut data = Data {
        z: x.clone(),
        y: y.clone(),
    };
    for k in 0..x.len() {
        input.apply(&x[k], &mut data.z[k]);
        output.apply(&y[k], &mut data.y[k]);
    }
    (data, input, output)
}

/// Adam epochs with early stopping; returns the best-validation weights.
pub(super) fn train_loop(
    widths: &[usize],
    mut p: Vec<f64>,
    data: &Data,
    (train, val): (&[usize], &[usize]),
    cfg: &DnnConfig,
    rng: &mut SplitMix64,
    progress: &mut Progress<'_>,
) -> (Vec<f64>, TrainingReport) {
    let mut s = Scratch::new(widths);
    let mut adam = Adam::new(p.len(), cfg.learning_rate);
    let (mut grad, mut order) = (vec![0.0; p.len()], train.to_vec());
    let mut best = (data.loss(widths, &p, val, &mut s, None), 0, p.clone());
    let (mut tl, mut vl) = (Vec::new(), Vec::new());
    for epoch in 1..=cfg.max_epochs {
        shuffle(&mut order, rng);
        for batch in order.chunks(cfg.batch_size) {
            grad.fill(0.0);
            data.loss(widths, &p, batch, &mut s, Some(&mut grad));
            adam.step(&mut p, &grad);
        }
        adam.lr *= cfg.learning_rate_decay;
        tl.push(data.loss(widths, &p, train, &mut s, None));
        vl.push(data.loss(widths, &p, val, &mut s, None));
        progress(epoch, cfg.max_epochs, vl[epoch - 1]);
        if vl[epoch - 1] < best.0 {
            best = (vl[epoch - 1], epoch, p.clone());
        } else if epoch - best.1 >= cfg.patience.max(1) {
            break;
        }
    }
    let (loss, epoch, params) = best;
    (
        params,
        report((tl, vl), (loss, epoch), (train.len(), val.len())),
    )
}

/// The report of a training: the losses of every epoch, the best validation loss and its
/// epoch, and the numbers of training and validation samples.
fn report(
    (training_loss, validation_loss): (Vec<f64>, Vec<f64>),
    (best_validation_loss, best_epoch): (f64, usize),
    (training_samples, validation_samples): (usize, usize),
) -> TrainingReport {
    TrainingReport {
        training_loss,
        validation_loss,
        best_epoch,
        best_validation_loss,
        training_samples,
        validation_samples,
    }
}
