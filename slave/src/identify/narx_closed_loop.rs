//! The parallel (closed-loop) training problem of the NARX network: seed 002 eq. 3 with
//! the network's own estimates fed back, as the model is used, its residuals the
//! simulation error and its Jacobian propagated forward through the recurrence
//! (real-time recurrent learning, Williams & Zipser 1989):
//!
//! `s(t) = ∂g/∂p |_z(t) + Σₖ₌₁..d (∂g/∂z_yk) (σ_y / σ_yk) s(t−k)`, `s(t) = dô(t)/dp`,
//!
//! with `ô` the normalised output, `g` the normalised network (seed 002 eqs. 1–2), `z_yk`
//! the normalised input holding `ŷ(t−k)` (scale `σ_yk`), and `s = 0` for the d measured
//! outputs a simulation starts from. `∂g/∂z_i = Σⱼ W₂[j] (1 − hⱼ²) W₁[j,i]`: the `b₁` part
//! of `∂g/∂p` times column i of `W₁`.
//!
//! **Horizon.** Each cycle is cut into windows of H estimates; each window is simulated
//! from the d measured outputs before it, and is one solver block (H rows, the last window
//! of a cycle padded with zero rows). H at least a cycle's length is the plain parallel
//! problem. A short H is the k-step-ahead prediction error of the identification
//! literature (multiple shooting): it bounds how far an error, and a sensitivity, can grow
//! through the loop, so the solver can start from an open-loop fit whose closed loop is
//! unstable, where the full-horizon Jacobian overflows.

use super::{regressor, regressor_len, Cycle, N_INPUTS};
use crate::identify::lm::Problem;
use crate::identify::mlp::{Mlp, Weights};

/// One simulation window: cycle, first sample (its d outputs are the measured start),
/// end (exclusive).
#[derive(Debug, Clone, Copy)]
struct Window {
    cycle: usize,
    start: usize,
    end: usize,
}

/// The closed-loop simulation error of windows of cycles, in normalised units.
pub(super) struct ClosedLoop<'a> {
    net: &'a Mlp,
    cycles: Vec<&'a Cycle>,
    windows: Vec<Window>,
    d: usize,
    rows: usize,
    /// `σ_y / σ_yk`, k = 1 … d: how a normalised output moves the normalised input
    /// that holds it k samples later.
    feedback: Vec<f64>,
    pub decay: f64,
}

/// The windows of `horizon` estimates of cycles of these lengths (each > d).
fn windows(lengths: impl Iterator<Item = usize>, d: usize, horizon: usize) -> Vec<Window> {
    let mut out = Vec::new();
    for (cycle, n) in lengths.enumerate() {
        let mut start = 0;
        while start + d < n {
            let end = n.min(start.saturating_add(d).saturating_add(horizon));
            out.push(Window { cycle, start, end });
            start = end - d;
        }
    }
    out
}

impl<'a> ClosedLoop<'a> {
    /// The problem of `cycles` (checked, longer than d) cut into windows of `horizon`
    /// (≥ 1) estimates, with `net`'s shape and normalisations; the weights are the
    /// solver's.
    pub(super) fn new(net: &'a Mlp, cycles: Vec<&'a Cycle>, d: usize, horizon: usize) -> Self {
        let windows = windows(cycles.iter().map(|c| c.len()), d, horizon.max(1));
        let rows = windows.iter().map(|w| w.end - w.start - d).max();
        let first = N_INPUTS * (d + 1);
        let feedback = (0..d)
            .map(|k| net.output.std[0] / net.input.std[first + k])
            .collect();
        Self {
            net,
            cycles,
            windows,
            d,
            rows: rows.unwrap_or(0),
            feedback,
            decay: 0.0,
        }
    }

    fn penalty_blocks(&self) -> usize {
        if self.decay > 0.0 {
            self.net.shape().n_params().div_ceil(self.rows)
        } else {
            0
        }
    }

    fn penalty(&self, p: &[f64], k: usize, r: &mut [f64], jac: Option<&mut [f64]>) {
        let n = p.len();
        r.fill(0.0);
        let mut jac = jac;
        if let Some(j) = jac.as_deref_mut() {
            j.fill(0.0);
        }
        for i in 0..self.rows {
            let idx = k * self.rows + i;
            if idx >= n {
                break;
            }
            r[i] = self.decay * p[idx];
            if let Some(j) = jac.as_deref_mut() {
                j[i * n + idx] = self.decay;
            }
        }
    }

    /// Simulates window `w` closed loop at weights `p` (seed 002 eq. 3 with the estimate
    /// fed back): the normalised errors into `r` (row `t − start − d`), and with `jac` the
    /// real-time recurrent sensitivities `s(t)` of the module docs (row-major).
    fn simulate(&self, p: &[f64], w: Window, r: &mut [f64], mut jac: Option<&mut [f64]>) {
        let (d, net) = (self.d, self.net);
        let weights = net.shape().weights(p);
        let (mu, sigma) = (net.output.mean[0], net.output.std[0]);
        let c = self.cycles[w.cycle];
        let (inputs, outputs) = (&c.inputs[w.start..w.end], &c.outputs[w.start..w.end]);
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
    /// earlier rows of `jac` being those of the same window.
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
        self.windows.len() + self.penalty_blocks()
    }

    fn block_rows(&self) -> usize {
        self.rows
    }

    fn residuals(&self, p: &[f64], b: usize, r: &mut [f64]) {
        if b >= self.windows.len() {
            return self.penalty(p, b - self.windows.len(), r, None);
        }
        self.simulate(p, self.windows[b], r, None);
    }

    fn residuals_and_jacobian(&self, p: &[f64], b: usize, r: &mut [f64], jac: &mut [f64]) -> bool {
        if b >= self.windows.len() {
            self.penalty(p, b - self.windows.len(), r, Some(jac));
            return true;
        }
        self.simulate(p, self.windows[b], r, Some(jac));
        true
    }
}
