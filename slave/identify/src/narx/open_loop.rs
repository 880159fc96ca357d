//! The series-parallel (open-loop) training problem of the NARX network: seed 002 eq. 3
//! with the MEASURED past outputs in the regressor, as MATLAB's `narxnet` is trained.
//! Every sample is then an independent regression row of seed 002 eqs. 1–2, whose
//! Jacobian is the network's own ([`crate::mlp::Weights::jacobian`]).

use super::{regressor, regressor_len, Cycle};
use crate::lm::Problem;
use crate::mlp::{Mlp, Normaliser, Shape};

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
pub(super) fn initial_network(shape: Shape, x: &[f64], y: &[f64], seed: u64) -> Mlp {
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
    pub(super) fn new(net: &Mlp, x: &[f64], y: &[f64]) -> Self {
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
