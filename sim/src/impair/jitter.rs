//! Jitter draws: zero-mean, of the configured size and distribution, correlated with the
//! previous draw as netem correlates them.

use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution as _, Pareto, StandardNormal};

use super::config::{Distribution, JitterConfig};

/// Shape of the Pareto distribution (netem's tables use 3).
const PARETO_SHAPE: f64 = 3.0;
/// Mean and standard deviation of Pareto(scale 1, shape 3): 3/2 and √3 / 2.
const PARETO_MEAN: f64 = 1.5;
const PARETO_STD: f64 = 0.866_025_403_784_438_6;

/// Draws the jitter of successive samples.
#[derive(Debug, Clone)]
pub struct Jitter {
    cfg: JitterConfig,
    last: f64,
}

impl Jitter {
    /// A sampler for `cfg`.
    pub fn new(cfg: JitterConfig) -> Self {
        Self { cfg, last: 0.0 }
    }

    /// Changes the size, shape or correlation (a time-varying profile); the correlation
    /// goes on from the last draw.
    pub fn set(&mut self, cfg: JitterConfig) {
        self.cfg = cfg;
    }

    /// A zero-mean, unit-variance (or, for uniform, unit half-width) draw of the shape.
    fn unit(&self, rng: &mut ChaCha8Rng) -> f64 {
        let pareto = |rng: &mut ChaCha8Rng| {
            let p = Pareto::new(1.0, PARETO_SHAPE)
                .expect("valid constants")
                .sample(rng);
            (p - PARETO_MEAN) / PARETO_STD
        };
        match self.cfg.distribution {
            Distribution::Uniform => rng.gen_range(-1.0..=1.0),
            Distribution::Normal => StandardNormal.sample(rng),
            Distribution::Pareto => pareto(rng),
            Distribution::ParetoNormal => {
                let n: f64 = StandardNormal.sample(rng);
                // ¾ P + ¼ N has variance 9/16 + 1/16 = 10/16.
                (0.75 * pareto(rng) + 0.25 * n) / (10.0f64 / 16.0).sqrt()
            }
        }
    }

    /// The next sample's jitter (ms). With correlation ρ the draw is `(1 − ρ) new + ρ last`
    /// (netem's correlation: it narrows the spread as ρ grows).
    pub fn next_ms(&mut self, rng: &mut ChaCha8Rng) -> f64 {
        if self.cfg.ms == 0.0 {
            return 0.0;
        }
        let rho = self.cfg.correlation;
        let v = (1.0 - rho) * self.unit(rng) * self.cfg.ms + rho * self.last;
        self.last = v;
        v
    }
}
