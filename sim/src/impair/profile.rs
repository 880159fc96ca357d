//! Time-varying impairments: a direction's `profile`, segments that change the delay,
//! jitter, loss, duplication, corruption and rate from their start time on, at once or
//! ramping linearly, and that may cut the link for a while.
//!
//! netem itself has no schedule (one changes it with `tc qdisc change` from a script); a
//! profile is that script, written in the scenario and evaluated at each sample's arrival
//! time, so it is pure and replays with the seed like the rest of the engine.
//!
//! ```toml
//! [[link.master_to_slave.profile]]   # ramp the delay from the base 0 to 500 ms over 60 s
//! at_s = 0.0
//! ramp_s = 60.0
//! delay_ms = 500.0
//! [[link.master_to_slave.profile]]   # then a 2 s partition
//! at_s = 60.0
//! outage_s = 2.0
//! [[link.master_to_slave.profile]]   # then 20 % bursty loss
//! at_s = 62.0
//! loss = { model = "gilbert-elliott", p_percent = 5.0, r_percent = 20.0 }
//! ```

use serde::{Deserialize, Serialize};

use super::config::{DirectionConfig, JitterConfig, JitterPatch, LossConfig, Outage};

/// One segment of a profile (`[[link.<direction>.profile]]`). Keys it does not give keep
/// the value in effect before it (the previous segment's, or the direction's own).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Segment {
    /// Start (s since the start); segments are in increasing `at_s`, each after the ramp
    /// of the one before it has ended.
    pub at_s: f64,
    /// Over this long (s) from `at_s` the numeric values (delay, jitter size and
    /// correlation, percentages, rate, the parameters of the same loss model) move
    /// linearly from the values in effect before to this segment's; 0: at once. What
    /// cannot be interpolated (the jitter distribution, another loss model, a rate
    /// appearing or going) switches at `at_s`.
    #[serde(default)]
    pub ramp_s: f64,
    /// Constant one-way delay (ms).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub delay_ms: Option<f64>,
    /// Jitter keys to change.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub jitter: Option<JitterPatch>,
    /// The loss model (the whole `loss` table: model and parameters).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub loss: Option<LossConfig>,
    /// Probability (%) that a sample is delivered twice.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub duplicate_percent: Option<f64>,
    /// Probability (%) that one random bit of a sample is flipped.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub corrupt_percent: Option<f64>,
    /// Link rate (kbit/s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rate_kbit_s: Option<f64>,
    /// A partition of this long (s) from `at_s`, as an entry of `outages` would be.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub outage_s: Option<f64>,
}

/// The values a profile changes, as in effect at one moment.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Params {
    /// Constant one-way delay (ms).
    pub delay_ms: f64,
    /// Jitter.
    pub jitter: JitterConfig,
    /// Loss.
    pub loss: LossConfig,
    /// Duplication (%).
    pub duplicate_percent: f64,
    /// Corruption (%).
    pub corrupt_percent: f64,
    /// Link rate (kbit/s).
    pub rate_kbit_s: Option<f64>,
}

impl Params {
    /// The direction's own values (before any segment).
    pub fn of(cfg: &DirectionConfig) -> Self {
        Self {
            delay_ms: cfg.delay_ms,
            jitter: cfg.jitter,
            loss: cfg.loss,
            duplicate_percent: cfg.duplicate_percent,
            corrupt_percent: cfg.corrupt_percent,
            rate_kbit_s: cfg.rate_kbit_s,
        }
    }

    /// These values with the keys that `s` gives replaced.
    pub fn patched(&self, s: &Segment) -> Self {
        Self {
            delay_ms: s.delay_ms.unwrap_or(self.delay_ms),
            jitter: s.jitter.map_or(self.jitter, |j| j.apply(self.jitter)),
            loss: s.loss.unwrap_or(self.loss),
            duplicate_percent: s.duplicate_percent.unwrap_or(self.duplicate_percent),
            corrupt_percent: s.corrupt_percent.unwrap_or(self.corrupt_percent),
            rate_kbit_s: s.rate_kbit_s.or(self.rate_kbit_s),
        }
    }

    /// A fraction `f` (0 to 1) of the way from `self` to `to`: `self + f (to − self)` for
    /// every number; the loss model by [`LossConfig::lerp`]; the rest is `to`'s.
    pub fn lerp(&self, to: &Self, f: f64) -> Self {
        let mix = |a: f64, b: f64| a + (b - a) * f;
        Self {
            delay_ms: mix(self.delay_ms, to.delay_ms),
            jitter: JitterConfig {
                ms: mix(self.jitter.ms, to.jitter.ms),
                distribution: to.jitter.distribution,
                correlation: mix(self.jitter.correlation, to.jitter.correlation),
            },
            loss: LossConfig::lerp(&self.loss, &to.loss, f),
            duplicate_percent: mix(self.duplicate_percent, to.duplicate_percent),
            corrupt_percent: mix(self.corrupt_percent, to.corrupt_percent),
            rate_kbit_s: match (self.rate_kbit_s, to.rate_kbit_s) {
                (Some(a), Some(b)) => Some(mix(a, b)),
                (_, b) => b,
            },
        }
    }
}

/// One segment, resolved: from which values to which, when and how fast.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Step {
    at_s: f64,
    ramp_s: f64,
    from: Params,
    to: Params,
}

/// A direction's values as a function of time.
#[derive(Debug, Clone, PartialEq)]
pub struct Schedule {
    base: Params,
    steps: Vec<Step>,
}

impl Schedule {
    /// The schedule of `cfg` (its own values, then its profile's segments in order).
    pub fn new(cfg: &DirectionConfig) -> Self {
        let base = Params::of(cfg);
        let mut before = base;
        let steps = cfg
            .profile
            .iter()
            .map(|s| {
                let to = before.patched(s);
                let step = Step {
                    at_s: s.at_s,
                    ramp_s: s.ramp_s,
                    from: before,
                    to,
                };
                before = to;
                step
            })
            .collect();
        Self { base, steps }
    }

    /// The values in effect `t_s` seconds after the start: the latest segment that has
    /// started, partway through its ramp or at its own values.
    pub fn at(&self, t_s: f64) -> Params {
        let started = self.steps.partition_point(|s| s.at_s <= t_s);
        let Some(s) = started.checked_sub(1).map(|i| &self.steps[i]) else {
            return self.base;
        };
        let into = t_s - s.at_s;
        if s.ramp_s > 0.0 && into < s.ramp_s {
            s.from.lerp(&s.to, into / s.ramp_s)
        } else {
            s.to
        }
    }
}

/// Every partition of `cfg`: its `outages` and its profile's `outage_s`, sorted, those
/// that overlap or touch merged into one (so an outage's age counts from its true start).
pub fn outages(cfg: &DirectionConfig) -> Vec<Outage> {
    let from_profile = cfg.profile.iter().filter_map(|s| {
        s.outage_s.map(|d| Outage {
            from_s: s.at_s,
            to_s: s.at_s + d,
        })
    });
    let mut all: Vec<Outage> = cfg.outages.iter().copied().chain(from_profile).collect();
    all.sort_by(|a, b| a.from_s.total_cmp(&b.from_s));
    let mut merged: Vec<Outage> = Vec::with_capacity(all.len());
    for o in all {
        match merged.last_mut() {
            Some(m) if o.from_s <= m.to_s => m.to_s = m.to_s.max(o.to_s),
            _ => merged.push(o),
        }
    }
    merged
}
