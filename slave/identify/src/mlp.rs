//! A small dense feed-forward network: one hidden layer of `tansig` units and linear
//! outputs, the network of seed 000 eq. 6 (there 3 inputs θx, θy, θz → 3 forces).
//!
//! With the inputs and outputs normalised (`z = (x − μₓ) / σₓ`, `y = μ_y + σ_y ŷ`, each
//! column mean-adjusted and scaled by its standard deviation over the training data), the
//! network is
//!
//! `hⱼ = tansig(Σᵢ W₁[j,i] zᵢ + b₁[j])`, `ŷₒ = Σⱼ W₂[o,j] hⱼ + b₂[o]`,
//!
//! where `tansig(a) = 2 / (1 + e^(−2a)) − 1 = tanh(a)` (MATLAB's hidden-layer default).
//!
//! The weights as one parameter vector (the order of [`Shape`], used by the
//! Levenberg–Marquardt training) are, each matrix column-major:
//! `p = [vec(W₁) (H × I), b₁ (H), vec(W₂) (O × H), b₂ (O)]`.
//! The Jacobian of [`Weights::jacobian`] is that of the normalised outputs ŷ:
//! `∂ŷₒ/∂b₂[o] = 1`, `∂ŷₒ/∂W₂[o,j] = hⱼ`, `∂ŷₒ/∂b₁[j] = W₂[o,j] (1 − hⱼ²)`,
//! `∂ŷₒ/∂W₁[j,i] = W₂[o,j] (1 − hⱼ²) zᵢ`.

use nalgebra::{DMatrix, DMatrixView, DVector, DVectorView};
use serde::{Deserialize, Serialize};

/// Layer sizes: inputs I, hidden units H, outputs O.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shape {
    /// Inputs I.
    pub inputs: usize,
    /// Hidden units H.
    pub hidden: usize,
    /// Outputs O.
    pub outputs: usize,
}

impl Shape {
    /// Number of weights and biases: `H (I + 1) + O (H + 1)`.
    pub fn n_params(&self) -> usize {
        self.hidden * (self.inputs + 1) + self.outputs * (self.hidden + 1)
    }

    /// Views of a parameter vector (module docs' order) as the network's weights.
    ///
    /// # Panics
    /// If `p` is not [`Shape::n_params`] long.
    pub fn weights<'a>(&self, p: &'a [f64]) -> Weights<'a> {
        assert_eq!(p.len(), self.n_params(), "parameter vector length");
        let (i, h, o) = (self.inputs, self.hidden, self.outputs);
        let (w1, rest) = p.split_at(h * i);
        let (b1, rest) = rest.split_at(h);
        let (w2, b2) = rest.split_at(o * h);
        Weights {
            w1: DMatrixView::from_slice(w1, h, i),
            b1: DVectorView::from_slice(b1, h),
            w2: DMatrixView::from_slice(w2, o, h),
            b2: DVectorView::from_slice(b2, o),
        }
    }
}

/// Borrowed weights of a network, from an [`Mlp`] or a parameter vector.
#[derive(Debug, Clone, Copy)]
pub struct Weights<'a> {
    /// W₁ (H × I).
    pub w1: DMatrixView<'a, f64>,
    /// b₁ (H).
    pub b1: DVectorView<'a, f64>,
    /// W₂ (O × H).
    pub w2: DMatrixView<'a, f64>,
    /// b₂ (O).
    pub b2: DVectorView<'a, f64>,
}

impl Weights<'_> {
    /// Hidden unit j at normalised input z: `tanh(W₁[j,:] z + b₁[j])`.
    fn hidden(&self, j: usize, z: &[f64]) -> f64 {
        let a: f64 = z
            .iter()
            .enumerate()
            .map(|(i, zi)| self.w1[(j, i)] * zi)
            .sum();
        (a + self.b1[j]).tanh()
    }

    /// The normalised outputs ŷ at the normalised input `z`, written into `y` (O long).
    /// Allocates nothing.
    pub fn eval(&self, z: &[f64], y: &mut [f64]) {
        y.copy_from_slice(self.b2.as_slice());
        for j in 0..self.b1.len() {
            let h = self.hidden(j, z);
            for (o, yo) in y.iter_mut().enumerate() {
                *yo += self.w2[(o, j)] * h;
            }
        }
    }

    /// ŷ into `y` and `∂ŷₒ/∂pₖ` into `jac` (row-major, O × n_params, module docs' order
    /// and formulas). Allocates nothing.
    pub fn jacobian(&self, z: &[f64], y: &mut [f64], jac: &mut [f64]) {
        let (h_n, i_n, o_n) = (self.b1.len(), z.len(), y.len());
        let n = h_n * (i_n + 1) + o_n * (h_n + 1);
        let (off_b1, off_w2) = (h_n * i_n, h_n * (i_n + 1));
        let off_b2 = off_w2 + o_n * h_n;
        jac.fill(0.0);
        y.copy_from_slice(self.b2.as_slice());
        for j in 0..h_n {
            let h = self.hidden(j, z);
            let dh = 1.0 - h * h;
            for o in 0..o_n {
                let row = &mut jac[o * n..(o + 1) * n];
                let w = self.w2[(o, j)];
                y[o] += w * h;
                row[off_w2 + j * o_n + o] = h;
                row[off_b1 + j] = w * dh;
                for (i, zi) in z.iter().enumerate() {
                    row[i * h_n + j] = w * dh * zi;
                }
            }
        }
        for o in 0..o_n {
            jac[o * n + off_b2 + o] = 1.0;
        }
    }
}

/// Per-column affine normalisation `z = (x − mean) / std`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Normaliser {
    /// Column means.
    pub mean: DVector<f64>,
    /// Column standard deviations (population, divisor n); a constant column gets 1.
    pub std: DVector<f64>,
}

impl Normaliser {
    /// Mean and standard deviation of each column of `rows` (every row `dim` long).
    ///
    /// # Panics
    /// If `rows` is empty or a row is not `dim` long.
    pub fn from_rows<R: AsRef<[f64]>>(rows: &[R], dim: usize) -> Self {
        assert!(!rows.is_empty(), "normaliser of no rows");
        let n = rows.len() as f64;
        let mut mean = DVector::zeros(dim);
        for r in rows {
            mean += DVectorView::from_slice(r.as_ref(), dim);
        }
        mean /= n;
        let mut var = DVector::<f64>::zeros(dim);
        for r in rows {
            for (k, x) in r.as_ref().iter().enumerate() {
                var[k] += (x - mean[k]).powi(2) / n;
            }
        }
        let std = var.map(|v| if v > 0.0 { v.sqrt() } else { 1.0 });
        Self { mean, std }
    }

    /// `z = (x − mean) / std` into `z`.
    pub fn apply(&self, x: &[f64], z: &mut [f64]) {
        for (k, (zk, xk)) in z.iter_mut().zip(x).enumerate() {
            *zk = (xk - self.mean[k]) / self.std[k];
        }
    }

    /// `x = mean + std · z`, in place.
    pub fn invert(&self, z: &mut [f64]) {
        for (k, zk) in z.iter_mut().enumerate() {
            *zk = self.mean[k] + self.std[k] * *zk;
        }
    }
}

/// The network with its normalisations (module docs). Serialisable, e.g. as JSON.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Mlp {
    /// W₁ (H × I).
    pub w1: DMatrix<f64>,
    /// b₁ (H).
    pub b1: DVector<f64>,
    /// W₂ (O × H).
    pub w2: DMatrix<f64>,
    /// b₂ (O).
    pub b2: DVector<f64>,
    /// Input normalisation.
    pub input: Normaliser,
    /// Output normalisation.
    pub output: Normaliser,
}

/// Inputs of at most this many dimensions are normalised on the stack in [`Mlp::forward`].
pub const MAX_INPUTS: usize = 16;

impl Mlp {
    /// A network of `shape` with weights drawn from [`SplitMix64`] seeded by `seed`:
    /// `W₁, b₁ ~ U(−1, 1)` (inputs are normalised to unit spread, so units start in the
    /// sensitive range of tanh), `W₂ ~ U(−1, 1) / √H`, `b₂ = 0`.
    pub fn new(shape: Shape, input: Normaliser, output: Normaliser, seed: u64) -> Self {
        let mut rng = SplitMix64::new(seed);
        let (i, h, o) = (shape.inputs, shape.hidden, shape.outputs);
        let scale2 = 1.0 / (h.max(1) as f64).sqrt();
        Self {
            w1: DMatrix::from_fn(h, i, |_, _| rng.uniform_pm1()),
            b1: DVector::from_fn(h, |_, _| rng.uniform_pm1()),
            w2: DMatrix::from_fn(o, h, |_, _| rng.uniform_pm1() * scale2),
            b2: DVector::zeros(o),
            input,
            output,
        }
    }

    /// The layer sizes.
    pub fn shape(&self) -> Shape {
        Shape {
            inputs: self.w1.ncols(),
            hidden: self.w1.nrows(),
            outputs: self.w2.nrows(),
        }
    }

    /// The weights as one parameter vector (module docs' order).
    pub fn params(&self) -> Vec<f64> {
        let parts = [
            self.w1.as_slice(),
            self.b1.as_slice(),
            self.w2.as_slice(),
            self.b2.as_slice(),
        ];
        parts.concat()
    }

    /// Replaces the weights by the parameter vector `p` (module docs' order).
    ///
    /// # Panics
    /// If `p` is not `shape().n_params()` long.
    pub fn set_params(&mut self, p: &[f64]) {
        let w = self.shape().weights(p);
        self.w1.copy_from(&w.w1);
        self.b1.copy_from(&w.b1);
        self.w2.copy_from(&w.w2);
        self.b2.copy_from(&w.b2);
    }

    /// Borrowed views of the weights.
    pub fn weights(&self) -> Weights<'_> {
        Weights {
            w1: self.w1.as_view(),
            b1: self.b1.as_view(),
            w2: self.w2.as_view(),
            b2: self.b2.as_view(),
        }
    }

    /// The outputs (physical units) at the input `x` (physical units), into `y`.
    /// Allocates nothing.
    ///
    /// # Panics
    /// If `x` has more than [`MAX_INPUTS`] or not I values, or `y` not O.
    pub fn forward_into(&self, x: &[f64], y: &mut [f64]) {
        let s = self.shape();
        assert!(x.len() == s.inputs && x.len() <= MAX_INPUTS && y.len() == s.outputs);
        let mut z = [0.0; MAX_INPUTS];
        let z = &mut z[..x.len()];
        self.input.apply(x, z);
        self.weights().eval(z, y);
        self.output.invert(y);
    }

    /// [`Mlp::forward_into`] returning a new vector.
    pub fn forward(&self, x: &[f64]) -> Vec<f64> {
        let mut y = vec![0.0; self.w2.nrows()];
        self.forward_into(x, &mut y);
        y
    }
}

/// SplitMix64 (Steele, Lea & Flood 2014), a 64-bit generator with a single word of state:
/// `s += 0x9E3779B97F4A7C15`, then the output mixes s by two xor-shift-multiply rounds.
/// Used only to make the initial weights a deterministic function of the seed.
#[derive(Debug, Clone)]
pub struct SplitMix64 {
    state: u64,
}

impl SplitMix64 {
    /// A generator started at `seed`.
    pub fn new(seed: u64) -> Self {
        Self { state: seed }
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1), from the top 53 bits.
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in [−1, 1).
    pub fn uniform_pm1(&mut self) -> f64 {
        2.0 * self.uniform() - 1.0
    }
}

#[cfg(test)]
mod tests;
