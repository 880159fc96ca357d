//! The parallel (closed-loop) training problem of the NARX network: seed 002 eq. 3 with
//! the network's own estimates fed back, as the model is used. Its residuals are the
//! simulation error, and its Jacobian is propagated forward through the recurrence
//! (real-time recurrent learning, Williams & Zipser 1989):
//!
//! `s(t) = ∂g/∂p |_z(t) + Σₖ₌₁..d (∂g/∂z_yk) (σ_y / σ_yk) s(t−k)`, `s(t) = dô(t)/dp`,
//!
//! with `ô` the normalised output, `g` the normalised network (seed 002 eqs. 1–2), `z_yk`
//! the normalised input holding `ŷ(t−k)` (scale `σ_yk`), and `s = 0` for the d measured
//! outputs a simulation starts from. `∂g/∂z_i = Σⱼ W₂[j] (1 − hⱼ²) W₁[j,i]`: the `b₁` part
//! of `∂g/∂p` times column i of `W₁`.
//!
//! - **Blocks.** One solver block per cycle, simulated from the cycle's d measured first
//!   outputs, with as many rows as the longest cycle has estimates (a shorter cycle's last
//!   rows are zero: they change nothing but cost solver time, in proportion to how uneven
//!   the cycle lengths are).
//! - **Weight decay.** With `λ > 0`, extra blocks hold the rows `√λ pᵢ` (ridge, on the
//!   weights of the normalised network), a mild regulariser of the recurrent fit.

use super::{regressor, regressor_len, Cycle, N_INPUTS};
use crate::lm::Problem;
use crate::mlp::{Mlp, Weights};

/// The closed-loop simulation error of whole cycles in normalised units, plus the weight
/// decay.
pub(super) struct ClosedLoop<'a> {
    net: &'a Mlp,
    cycles: Vec<&'a Cycle>,
    d: usize,
    rows: usize,
    /// `σ_y / σ_yk`, k = 1 … d: how a normalised output moves the normalised input that
    /// holds it k samples later.
    feedback: Vec<f64>,
    /// `√λ`.
    decay: f64,
}

impl<'a> ClosedLoop<'a> {
    /// The problem of `cycles` (checked, longer than d) with weight decay `lambda` (≥ 0)
    /// and `net`'s shape and normalisations; the weights are the solver's.
    pub(super) fn new(net: &'a Mlp, cycles: &[&'a Cycle], d: usize, lambda: f64) -> Self {
        let rows = cycles.iter().map(|c| c.len() - d).max();
        let first = N_INPUTS * (d + 1);
        let feedback = (0..d)
            .map(|k| net.output.std[0] / net.input.std[first + k])
            .collect();
        Self {
            net,
            cycles: cycles.to_vec(),
            d,
            rows: rows.unwrap_or(0),
            feedback,
            decay: lambda.max(0.0).sqrt(),
        }
    }

    /// Blocks of weight-decay rows after the cycles.
    fn decay_blocks(&self) -> usize {
        match self.decay > 0.0 && self.rows > 0 {
            true => self.net.shape().n_params().div_ceil(self.rows),
            false => 0,
        }
    }

    /// Decay block `k`: rows `√λ pᵢ`, `i = k · rows …`, and their Jacobian.
    fn decay_rows(&self, p: &[f64], k: usize, r: &mut [f64], mut jac: Option<&mut [f64]>) {
        let n = p.len();
        r.fill(0.0);
        if let Some(j) = jac.as_deref_mut() {
            j.fill(0.0);
        }
        let first = k * self.rows;
        for (row, i) in (first..n.min(first + self.rows)).enumerate() {
            r[row] = self.decay * p[i];
            if let Some(j) = jac.as_deref_mut() {
                j[row * n + i] = self.decay;
            }
        }
    }

    /// Simulates cycle `c` closed loop at weights `p` (seed 002 eq. 3 with the estimate
    /// fed back): the normalised errors into `r` (row `t − d`), and with `jac` the
    /// real-time recurrent sensitivities `s(t)` of the module docs (row-major).
    fn simulate(&self, p: &[f64], c: &Cycle, r: &mut [f64], mut jac: Option<&mut [f64]>) {
        let (d, net) = (self.d, self.net);
        let weights = net.shape().weights(p);
        let (mu, sigma) = (net.output.mean[0], net.output.std[0]);
        let (inputs, outputs) = (&c.inputs[..], &c.outputs[..]);
        let mut y: Vec<f64> = outputs[..d].to_vec();
        let (mut x, mut z) = (vec![0.0; regressor_len(d)], vec![0.0; regressor_len(d)]);
        let mut gains = vec![0.0; d];
        r.fill(0.0);
        if let Some(j) = jac.as_deref_mut() {
            j.fill(0.0);
        }
        let mut o = [0.0];
        for t in d..outputs.len() {
            regressor(inputs, &y, t, d, &mut x);
            net.input.apply(&x, &mut z);
            match jac.as_deref_mut() {
                Some(j) => self.sensitivity(&weights, &z, t - d, j, &mut gains, &mut o),
                None => weights.eval(&z, &mut o),
            }
            r[t - d] = o[0] - (outputs[t] - mu) / sigma;
            y.push(mu + sigma * o[0]);
        }
    }

    /// Row `row` of the sensitivities (module docs' recurrence) and the output `o`, the
    /// earlier rows of `jac` being those of the same cycle.
    fn sensitivity(
        &self,
        w: &Weights,
        z: &[f64],
        row: usize,
        jac: &mut [f64],
        gains: &mut [f64],
        o: &mut [f64; 1],
    ) {
        let n = self.net.shape().n_params();
        let (hidden, off_b1) = (w.b1.len(), w.b1.len() * z.len());
        let (past, rest) = jac.split_at_mut(row * n);
        let now = &mut rest[..n];
        w.jacobian(z, o, now);
        let first = N_INPUTS * (self.d + 1);
        for (k, g) in gains.iter_mut().enumerate() {
            let dz: f64 = (0..hidden)
                .map(|j| now[off_b1 + j] * w.w1[(j, first + k)])
                .sum();
            *g = dz * self.feedback[k];
        }
        for (k, g) in gains.iter().enumerate().take(row) {
            let prev = &past[(row - 1 - k) * n..(row - k) * n];
            now.iter_mut().zip(prev).for_each(|(a, b)| *a += g * b);
        }
    }
}

impl Problem for ClosedLoop<'_> {
    fn n_params(&self) -> usize {
        self.net.shape().n_params()
    }

    fn n_blocks(&self) -> usize {
        self.cycles.len() + self.decay_blocks()
    }

    fn block_rows(&self) -> usize {
        self.rows
    }

    fn residuals(&self, p: &[f64], b: usize, r: &mut [f64]) {
        match self.cycles.get(b) {
            Some(c) => self.simulate(p, c, r, None),
            None => self.decay_rows(p, b - self.cycles.len(), r, None),
        }
    }

    fn residuals_and_jacobian(&self, p: &[f64], b: usize, r: &mut [f64], jac: &mut [f64]) -> bool {
        match self.cycles.get(b) {
            Some(c) => self.simulate(p, c, r, Some(jac)),
            None => self.decay_rows(p, b - self.cycles.len(), r, Some(jac)),
        }
        true
    }
}

#[cfg(test)]
mod tests;
