//! The slow temperature drift of the sensor offsets (seed 001 §IV-B-2 notes the offset
//! depends on the preload and on temperature).
//!
//! Each of the six axes follows an Ornstein–Uhlenbeck process `dx = −x/T dt + σ √(2/T) dW`,
//! sampled exactly on fixed sub-steps h: `x ← ρ x + σ √(1 − ρ²) n`, with `ρ = e^{−h/T}` and
//! `n ~ N(0, 1)` from its own `ChaCha8Rng` stream. Because the sub-steps are fixed (the
//! [`Stepper`]) and the stream is the drift's own, the drift at a given time depends only on
//! the seed and the start time, never on how often the sensor is read.

use nalgebra::Vector3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use teleop_hw::SensorWrench;

use super::params::DriftParams;
use crate::integrate::Stepper;

/// The `ChaCha8Rng` stream the drift draws from.
pub const DRIFT_STREAM: u64 = 1;

/// The drift state: zero at the first call's time, then a random walk towards its
/// stationary spread.
#[derive(Debug, Clone)]
pub struct OffsetDrift {
    stepper: Stepper,
    rng: ChaCha8Rng,
    rho: f64,
    gain_f: f64,
    gain_t: f64,
    force: Vector3<f64>,
    torque: Vector3<f64>,
}

impl OffsetDrift {
    /// A drift process with parameters `p`, seeded by `seed`.
    pub fn new(p: &DriftParams, seed: u64) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(DRIFT_STREAM);
        let step_ns = (p.step_s * 1e9).round().max(1.0) as u64;
        let h = step_ns as f64 * 1e-9;
        let rho = (-h / p.time_constant_s).exp();
        let k = (1.0 - rho * rho).max(0.0).sqrt();
        Self {
            stepper: Stepper::new(step_ns),
            rng,
            rho,
            gain_f: p.force_std_n * k,
            gain_t: p.torque_std_nm * k,
            force: Vector3::zeros(),
            torque: Vector3::zeros(),
        }
    }

    /// Advances the process to `now_ns` in whole sub-steps (the first call sets the start;
    /// time never goes back).
    pub fn advance(&mut self, now_ns: u64) {
        for _ in 0..self.stepper.steps_to(now_ns) {
            self.step();
        }
    }

    /// One exact OU sub-step; always six draws, so the stream does not depend on the gains.
    fn step(&mut self) {
        let mut n = || -> f64 { StandardNormal.sample(&mut self.rng) };
        let nf = Vector3::new(n(), n(), n());
        let nt = Vector3::new(n(), n(), n());
        self.force = self.force * self.rho + nf * self.gain_f;
        self.torque = self.torque * self.rho + nt * self.gain_t;
    }

    /// The current drift of the offsets (sensor frame).
    pub fn value(&self) -> SensorWrench {
        SensorWrench::new(self.force, self.torque)
    }

    /// Time the process has reached (ns).
    pub fn time_ns(&self) -> u64 {
        self.stepper.time_ns()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const S: u64 = 1_000_000_000;

    #[test]
    fn starts_at_zero_and_is_independent_of_the_read_pattern() {
        let p = DriftParams::default();
        let (mut a, mut b) = (OffsetDrift::new(&p, 3), OffsetDrift::new(&p, 3));
        a.advance(5 * S);
        assert_eq!(a.value().force, Vector3::zeros());
        b.advance(5 * S);
        a.advance(65 * S);
        for k in 0..6000 {
            b.advance(5 * S + k * 10_000_000 + 3);
        }
        b.advance(65 * S);
        assert_eq!(a.value(), b.value());
        assert!(a.value().force.norm() > 0.0);
    }

    #[test]
    fn moves_slowly_bounded_over_one_second() {
        let p = DriftParams::default();
        // Over Δ the change has standard deviation σ √(1 − e^{−2Δ/T}) per axis.
        let sd = |sigma: f64| sigma * (1.0 - (-2.0 / p.time_constant_s).exp()).sqrt();
        for seed in 0..20 {
            let mut d = OffsetDrift::new(&p, seed);
            d.advance(0);
            d.advance(600 * S);
            let before = d.value();
            d.advance(601 * S);
            let after = d.value();
            let (df, dt) = (after.force - before.force, after.torque - before.torque);
            assert!(df.amax() < 6.0 * sd(p.force_std_n), "seed {seed}: {df}");
            assert!(dt.amax() < 6.0 * sd(p.torque_std_nm), "seed {seed}: {dt}");
            assert!(
                df.amax() < 0.05,
                "well under the 0.6–2 N offsets themselves"
            );
            assert!(before.force.amax() > 1e-3, "it did move over 10 min");
        }
    }

    #[test]
    fn stationary_spread_matches_sigma() {
        let p = DriftParams {
            time_constant_s: 1.0,
            force_std_n: 0.1,
            torque_std_nm: 0.0,
            step_s: 0.01,
        };
        let mut d = OffsetDrift::new(&p, 11);
        d.advance(0);
        let (mut sum2, mut n) = (0.0, 0.0);
        for k in 1..=2000u64 {
            d.advance(k * S / 2);
            sum2 += d.value().force.norm_squared();
            n += 3.0;
        }
        let sd = (sum2 / n).sqrt();
        assert!((sd - 0.1).abs() < 0.015, "{sd}");
        assert_eq!(d.value().torque, Vector3::zeros(), "zero sigma disables");
    }

    #[test]
    fn seeds_differ() {
        let p = DriftParams::default();
        let (mut a, mut b) = (OffsetDrift::new(&p, 1), OffsetDrift::new(&p, 2));
        for d in [&mut a, &mut b] {
            d.advance(0);
            d.advance(10 * S);
        }
        assert_ne!(a.value(), b.value());
        assert_eq!(a.time_ns(), 10 * S);
    }
}
