//! The NARX estimator in streaming form, for the online loop: seed 002 eq. 3 run closed
//! loop (the parallel configuration), one sample at a time, with the delayed inputs and
//! the fed-back outputs kept inside.
//!
//! The regressor `[u(t), u(t−1), …, u(t−d), ŷ(t−1), …, ŷ(t−d)]` is held as one buffer
//! that each step shifts in place, so [`NarxEstimator::step`] allocates nothing. As
//! [`super::NarxModel::predict_closed_loop`], a cycle starts from d known outputs, which
//! are also the first d estimates: by default zero (seed 002 §3.2 biases the force
//! sensors before each insertion cycle, and the needle is free of the tissue then), or the
//! values given to [`NarxEstimator::with_initial_outputs`].

use super::{check::NarxError, N_INPUTS};
use crate::mlp::Mlp;

/// One closed-loop NARX estimator: the model's network and the recurrence's state.
#[derive(Debug, Clone, PartialEq)]
pub struct NarxEstimator {
    net: Mlp,
    delays: usize,
    /// The regressor being built (physical units).
    x: Vec<f64>,
    /// Its normalised copy (scratch).
    z: Vec<f64>,
    /// The d outputs a cycle starts from.
    initial: Vec<f64>,
    /// Samples seen in this cycle, up to d.
    seen: usize,
}

impl NarxEstimator {
    /// An estimator of `net` (inputs `5 (d + 1) + d`) with `delays` d, at the start of a
    /// cycle, starting from zero outputs.
    pub(super) fn new(net: Mlp, delays: usize) -> Self {
        let len = net.shape().inputs;
        Self {
            net,
            delays,
            x: vec![0.0; len],
            z: vec![0.0; len],
            initial: vec![0.0; delays],
            seen: 0,
        }
    }

    /// The estimator starting each cycle from the outputs `y(0) … y(d−1)` given
    /// (measured, or the rest value), instead of zero.
    pub fn with_initial_outputs(mut self, y: &[f64]) -> Result<Self, NarxError> {
        if y.len() != self.delays || y.iter().any(|v| !v.is_finite()) {
            return Err(NarxError::InitialOutputs {
                found: y.len(),
                delays: self.delays,
            });
        }
        self.initial.copy_from_slice(y);
        self.reset();
        Ok(self)
    }

    /// Delays d.
    pub fn delays(&self) -> usize {
        self.delays
    }

    /// Starts a new cycle: the delayed inputs and outputs are forgotten.
    pub fn reset(&mut self) {
        self.x.fill(0.0);
        self.seen = 0;
    }

    /// One closed-loop step (seed 002 eq. 3 with the estimate fed back): takes `u(t)` and
    /// returns `ŷ(t)` (N); the first d steps of a cycle return the initial outputs.
    /// Allocates nothing. A non-finite input makes this and the following estimates
    /// non-finite until [`NarxEstimator::reset`].
    pub fn step(&mut self, input: &[f64; N_INPUTS]) -> f64 {
        let (d, u_len) = (self.delays, N_INPUTS * (self.delays + 1));
        self.x.copy_within(0..u_len - N_INPUTS, N_INPUTS);
        self.x[..N_INPUTS].copy_from_slice(input);
        let y = if self.seen < d {
            self.seen += 1;
            self.initial[self.seen - 1]
        } else {
            self.net.input.apply(&self.x, &mut self.z);
            let mut o = [0.0];
            self.net.weights().eval(&self.z, &mut o);
            self.net.output.invert(&mut o);
            o[0]
        };
        self.x.copy_within(u_len..u_len + d - 1, u_len + 1);
        self.x[u_len] = y;
        y
    }
}
