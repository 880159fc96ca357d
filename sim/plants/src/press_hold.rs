//! The scripted hand's intents: the smooth reach-and-press cosine cycle, and a
//! press-hold-release cycle for stiff contacts.
//!
//! Both move the intent along the reach `r` from the start `x₀`: `x_d(t) = x₀ + r·s(t)`,
//! `ẋ_d(t) = r·ṡ(t)`, with a scalar profile `s ∈ [0, 1]`.
//!
//! - [`Motion::Cycle`] (the default): `s(t) = (1 − cos 2πt/T) / 2`, period `T = period_s`.
//! - [`Motion::PressHoldRelease`]: at rest for `t_a` (`approach_s`), then repeating cycles
//!   of period `T = t_p + t_h + t_r + t_z` (`press_s`, `hold_s`, `release_s`, `rest_s`).
//!   With `u = (t − t_a) mod T` and the minimum-jerk profile `m(τ) = 10τ³ − 15τ⁴ + 6τ⁵`
//!   (see [`crate::operator::min_jerk`]):
//!
//!   | phase | `u` | `s` |
//!   |---|---|---|
//!   | approach | `t < t_a` | `0` |
//!   | press | `[0, t_p)` | `m(u / t_p)` |
//!   | hold | `[t_p, t_p + t_h)` | `1` |
//!   | release | `[t_p + t_h, t_p + t_h + t_r)` | `1 − m((u − t_p − t_h) / t_r)` |
//!   | rest | `[t_p + t_h + t_r, T)` | `0` |
//!
//!   `m` has zero slope and curvature at both ends, so position, velocity and
//!   acceleration of the intent are continuous at every phase boundary; the press peaks at
//!   speed `1.875 |r| / t_p`.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::operator::min_jerk::shape;

/// Which intent the scripted hand follows (`[device] motion`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Motion {
    /// The smooth reach-and-press cosine cycle of period `period_s`.
    #[default]
    Cycle,
    /// Press to the full reach, hold, release, rest, repeating (the `*_s` phase keys).
    PressHoldRelease,
}

/// The phase of a press-hold-release intent at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PressPhase {
    /// At rest at the start before the first press.
    Approach,
    /// Moving to the full reach.
    Press,
    /// At the full reach.
    Hold,
    /// Moving back to the start.
    Release,
    /// At rest at the start between presses.
    Rest,
}

/// Durations of the press-hold-release phases (s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PressHoldRelease {
    /// At rest before the first press.
    pub approach_s: f64,
    /// The minimum-jerk press stroke.
    pub press_s: f64,
    /// At the full reach.
    pub hold_s: f64,
    /// The minimum-jerk release stroke.
    pub release_s: f64,
    /// At rest between a release and the next press.
    pub rest_s: f64,
}

impl PressHoldRelease {
    /// Length of one press-hold-release-rest cycle (s).
    pub fn period(&self) -> f64 {
        self.press_s + self.hold_s + self.release_s + self.rest_s
    }

    /// Checks the values; returns the offending key and why.
    pub fn check(&self) -> Result<(), (&'static str, String)> {
        for (k, v) in [("press_s", self.press_s), ("release_s", self.release_s)] {
            if !(v.is_finite() && v > 0.0) {
                return Err((k, format!("must be a positive number of seconds, got {v}")));
            }
        }
        for (k, v) in [
            ("approach_s", self.approach_s),
            ("hold_s", self.hold_s),
            ("rest_s", self.rest_s),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err((k, format!("must be zero or a positive number, got {v}")));
            }
        }
        Ok(())
    }

    /// The phase at `t` seconds after the start, the index of the cycle (0 during the
    /// approach) and the time since that phase began (s).
    pub fn phase(&self, t: f64) -> (PressPhase, u64, f64) {
        let u = t - self.approach_s;
        if u < 0.0 {
            return (PressPhase::Approach, 0, t.max(0.0));
        }
        let period = self.period();
        let cycle = (u / period).floor();
        let mut u = (u - cycle * period).clamp(0.0, period);
        for (phase, len) in [
            (PressPhase::Press, self.press_s),
            (PressPhase::Hold, self.hold_s),
            (PressPhase::Release, self.release_s),
        ] {
            if u < len {
                return (phase, cycle as u64, u);
            }
            u -= len;
        }
        (PressPhase::Rest, cycle as u64, u)
    }

    /// The profile `(s, ṡ)` at `t` seconds after the start: the fraction of the reach and
    /// its rate (1/s).
    pub fn profile(&self, t: f64) -> (f64, f64) {
        match self.phase(t) {
            (PressPhase::Approach | PressPhase::Rest, _, _) => (0.0, 0.0),
            (PressPhase::Hold, _, _) => (1.0, 0.0),
            (PressPhase::Press, _, u) => {
                let (s, ds, _) = shape(u / self.press_s);
                (s, ds / self.press_s)
            }
            (PressPhase::Release, _, u) => {
                let (s, ds, _) = shape(u / self.release_s);
                (1.0 - s, -ds / self.release_s)
            }
        }
    }
}

/// The cosine cycle's intent `(x_d, ẋ_d)` at `t` for period `period_s`.
pub fn cycle_intent(
    start: &Vector3<f64>,
    reach: &Vector3<f64>,
    period_s: f64,
    t: f64,
) -> (Vector3<f64>, Vector3<f64>) {
    let w = std::f64::consts::TAU / period_s;
    let pos = start + reach * (1.0 - (w * t).cos()) / 2.0;
    let vel = reach * (w * (w * t).sin() / 2.0);
    (pos, vel)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scripted_hand::{ScriptedHand, ScriptedHandConfig};

    fn phases() -> PressHoldRelease {
        PressHoldRelease {
            approach_s: 0.5,
            press_s: 0.4,
            hold_s: 1.0,
            release_s: 0.6,
            rest_s: 0.8,
        }
    }

    #[test]
    fn position_at_the_phase_boundaries() {
        let p = phases();
        let period = p.period();
        assert!((period - 2.8).abs() < 1e-12);
        for cycle in 0..3 {
            let t0 = p.approach_s + cycle as f64 * period;
            let expect = [
                (t0, 0.0, PressPhase::Press),
                (t0 + 0.2, 0.5, PressPhase::Press),
                (t0 + 0.4, 1.0, PressPhase::Hold),
                (t0 + 1.4, 1.0, PressPhase::Release),
                (t0 + 1.7, 0.5, PressPhase::Release),
                (t0 + 2.0, 0.0, PressPhase::Rest),
            ];
            for (t, s, phase) in expect {
                // Just after the boundary, to be clear of rounding in the modulo.
                let t = t + 1e-9;
                assert!((p.profile(t).0 - s).abs() < 1e-6, "s({t}) cycle {cycle}");
                assert_eq!(p.phase(t).0, phase, "phase at {t}");
                assert_eq!(p.phase(t).1, cycle, "cycle at {t}");
            }
        }
        assert_eq!(p.profile(0.0), (0.0, 0.0));
        assert_eq!(p.phase(0.3).0, PressPhase::Approach);
    }

    #[test]
    fn position_and_velocity_are_continuous() {
        let p = phases();
        let (h, mut prev) = (1e-5, p.profile(0.0));
        let mut t = 0.0;
        while t < 3.0 * p.period() {
            t += h;
            let now = p.profile(t);
            assert!((now.0 - prev.0).abs() < 1e-4, "position jumps at {t}");
            assert!((now.1 - prev.1).abs() < 1e-2, "velocity jumps at {t}");
            prev = now;
        }
    }

    #[test]
    fn velocity_is_the_derivative_of_position() {
        let p = phases();
        let h = 1e-7;
        for t in [0.6, 0.75, 0.89, 1.0, 2.0, 2.2, 2.45, 3.4, 5.1] {
            let numeric = (p.profile(t + h).0 - p.profile(t - h).0) / (2.0 * h);
            assert!((numeric - p.profile(t).1).abs() < 1e-5, "at {t}");
        }
        let peak = p.profile(p.approach_s + 0.2).1;
        assert!((peak - 1.875 / 0.4).abs() < 1e-9, "peak rate {peak}");
    }

    #[test]
    fn check_names_the_key() {
        let mut p = phases();
        p.press_s = 0.0;
        assert_eq!(p.check().unwrap_err().0, "press_s");
        p = phases();
        p.hold_s = -1.0;
        assert_eq!(p.check().unwrap_err().0, "hold_s");
        p = phases();
        p.rest_s = f64::NAN;
        assert_eq!(p.check().unwrap_err().0, "rest_s");
        p = phases();
        p.release_s = f64::INFINITY;
        assert_eq!(p.check().unwrap_err().0, "release_s");
        phases().check().unwrap();
    }

    #[test]
    fn the_cycle_is_the_cosine() {
        let (x0, r) = (Vector3::new(0.0, 0.0, 0.1), Vector3::new(0.0, 0.0, -0.04));
        assert_eq!(cycle_intent(&x0, &r, 4.0, 0.0), (x0, Vector3::zeros()));
        assert!((cycle_intent(&x0, &r, 4.0, 2.0).0 - (x0 + r)).norm() < 1e-15);
        let v = cycle_intent(&x0, &r, 4.0, 1.0).1;
        assert!((v - r * (std::f64::consts::PI / 4.0)).norm() < 1e-15);
    }

    #[test]
    fn press_hold_release_holds_the_full_reach_and_returns() {
        let cfg: ScriptedHandConfig = serde_json::from_str(
            r#"{"motion": "press-hold-release", "reach": [0, 0, -0.04], "hold_s": 2.0}"#,
        )
        .unwrap();
        cfg.check().unwrap();
        assert_eq!(cfg.period_s, 4.0, "the other keys keep their defaults");
        let h = ScriptedHand::new(cfg);
        // approach 0.5 s, press 0.5 s, hold 2 s, release 0.5 s, rest 1 s.
        for (t, z) in [
            (0.3, 0.0),
            (1.0, -0.04),
            (2.9, -0.04),
            (3.5, 0.0),
            (4.4, 0.0),
        ] {
            let (x, v) = h.intent(t);
            assert!((x.z - z).abs() < 1e-12 && v.norm() < 1e-12, "at {t}: {x:?}");
        }
        assert!(
            (h.intent(4.5 + 1.0).0.z + 0.04).abs() < 1e-12,
            "the next press"
        );
    }

    #[test]
    fn motion_keys_are_checked_and_the_default_is_the_cycle() {
        let cfg: ScriptedHandConfig = serde_json::from_str("{}").unwrap();
        assert_eq!(cfg, ScriptedHandConfig::default());
        assert_eq!(cfg.motion, Motion::Cycle);
        let bad = serde_json::from_str::<ScriptedHandConfig>(r#"{"motion": "wiggle"}"#);
        assert!(bad.unwrap_err().to_string().contains("press-hold-release"));
        let cfg = ScriptedHandConfig {
            release_s: 0.0,
            ..ScriptedHandConfig::default()
        };
        assert_eq!(cfg.check().unwrap_err().0, "release_s");
    }
}
