//! The TOML schema of one direction's impairments (`[link.master_to_slave]` in a session
//! scenario). Every value is checked with an error that names its key.

use serde::{Deserialize, Serialize};

/// How jitter is distributed (netem's `distribution`); each is scaled to zero mean and
/// the configured standard deviation (`uniform` spans ±`jitter_ms`, netem's convention).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Distribution {
    /// Uniform on `[−jitter, +jitter]`.
    #[default]
    Uniform,
    /// Normal, standard deviation `jitter`.
    Normal,
    /// Pareto (shape 3), shifted to zero mean and scaled to standard deviation `jitter`:
    /// a heavy tail of late samples.
    Pareto,
    /// netem's Pareto-normal mix: ¾ Pareto plus ¼ normal, scaled to `jitter`.
    ParetoNormal,
}

/// `jitter`: variation of the delay around its mean.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JitterConfig {
    /// Size of the variation (ms): the standard deviation, or the half-width for
    /// `uniform`.
    #[serde(default)]
    pub ms: f64,
    /// Its distribution.
    #[serde(default)]
    pub distribution: Distribution,
    /// Correlation with the previous sample's draw, 0 to 1 (netem: `next = (1 − ρ) new +
    /// ρ last`).
    #[serde(default)]
    pub correlation: f64,
}

/// `loss`: which samples are dropped.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(tag = "model", rename_all = "kebab-case", deny_unknown_fields)]
pub enum LossConfig {
    /// Nothing is lost.
    #[default]
    None,
    /// Each sample is lost with probability `percent` / 100, independently.
    Bernoulli {
        /// Loss probability (%).
        percent: f64,
    },
    /// The Gilbert–Elliott two-state model (netem `gemodel p r 1-h 1-k`): a good and a
    /// bad state, with a loss probability in each.
    GilbertElliott {
        /// Probability (%) per sample of going from good to bad.
        p_percent: f64,
        /// Probability (%) per sample of going from bad back to good (mean burst length
        /// 100 / r samples).
        r_percent: f64,
        /// Loss probability (%) in the bad state (netem's 1 − h).
        #[serde(default = "hundred")]
        loss_bad_percent: f64,
        /// Loss probability (%) in the good state (netem's 1 − k).
        #[serde(default)]
        loss_good_percent: f64,
    },
}

fn hundred() -> f64 {
    100.0
}

/// A partition: nothing passes from `from_s` to `to_s` (seconds since the start).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Outage {
    /// Start (s).
    pub from_s: f64,
    /// End (s).
    pub to_s: f64,
}

/// One direction's impairments. The default passes every sample at once.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DirectionConfig {
    /// Constant one-way delay (ms).
    #[serde(default)]
    pub delay_ms: f64,
    /// Variation of the delay.
    #[serde(default)]
    pub jitter: JitterConfig,
    /// Whether jitter may reorder samples; when false a sample never leaves before the one
    /// offered before it.
    #[serde(default = "yes")]
    pub reorder: bool,
    /// Loss.
    #[serde(default)]
    pub loss: LossConfig,
    /// Probability (%) that a sample is delivered twice.
    #[serde(default)]
    pub duplicate_percent: f64,
    /// Probability (%) that one random bit of a sample is flipped.
    #[serde(default)]
    pub corrupt_percent: f64,
    /// Partitions.
    #[serde(default)]
    pub outages: Vec<Outage>,
    /// Link rate (kbit/s, netem's `rate`): each sample occupies the link for its size over
    /// this rate, after the one before it; none: unlimited.
    #[serde(default)]
    pub rate_kbit_s: Option<f64>,
    /// Samples that may wait for the rate-limited link (netem's `limit`); one more is
    /// dropped.
    #[serde(default = "d_queue")]
    pub queue_limit: usize,
    /// After this long in an outage (ms) the other site's presence reads as lost, as a
    /// Zenoh lease would expire (the sites' `zenoh.lease_ms`).
    #[serde(default = "d_lease")]
    pub lease_ms: f64,
}

fn yes() -> bool {
    true
}
fn d_lease() -> f64 {
    500.0
}
fn d_queue() -> usize {
    1000
}

impl Default for DirectionConfig {
    fn default() -> Self {
        Self {
            delay_ms: 0.0,
            jitter: JitterConfig::default(),
            reorder: true,
            loss: LossConfig::None,
            duplicate_percent: 0.0,
            corrupt_percent: 0.0,
            outages: Vec::new(),
            rate_kbit_s: None,
            queue_limit: d_queue(),
            lease_ms: d_lease(),
        }
    }
}

/// `[link]` of a session scenario: both directions and the seed of their randomness.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LinkSection {
    /// Seed of every random draw of the link.
    #[serde(default)]
    pub seed: u64,
    /// Commands and the master's status.
    #[serde(default)]
    pub master_to_slave: DirectionConfig,
    /// Feedback and the slave's status.
    #[serde(default)]
    pub slave_to_master: DirectionConfig,
}

fn percent(key: &str, v: f64) -> Result<(), (String, String)> {
    if (0.0..=100.0).contains(&v) {
        Ok(())
    } else {
        Err((
            key.into(),
            format!("must be a percentage from 0 to 100, got {v}"),
        ))
    }
}

impl DirectionConfig {
    /// Checks the values; returns the key at fault (relative to the direction's table)
    /// and why.
    pub fn check(&self) -> Result<(), (String, String)> {
        let ms = |key: &str, v: f64| {
            if v.is_finite() && (0.0..=60_000.0).contains(&v) {
                Ok(())
            } else {
                Err((key.to_string(), format!("must be 0 to 60000 ms, got {v}")))
            }
        };
        ms("delay_ms", self.delay_ms)?;
        ms("jitter.ms", self.jitter.ms)?;
        ms("lease_ms", self.lease_ms)?;
        if !(0.0..=1.0).contains(&self.jitter.correlation) {
            let v = self.jitter.correlation;
            return Err((
                "jitter.correlation".into(),
                format!("must be 0 to 1, got {v}"),
            ));
        }
        percent("duplicate_percent", self.duplicate_percent)?;
        if let Some(r) = self.rate_kbit_s {
            if !(r.is_finite() && r >= 1.0) {
                return Err((
                    "rate_kbit_s".into(),
                    format!("must be at least 1 kbit/s, got {r}"),
                ));
            }
        }
        if self.queue_limit == 0 {
            return Err(("queue_limit".into(), "must be at least 1".into()));
        }
        percent("corrupt_percent", self.corrupt_percent)?;
        self.check_loss()?;
        for (i, o) in self.outages.iter().enumerate() {
            if !(o.from_s.is_finite() && o.to_s.is_finite() && 0.0 <= o.from_s && o.from_s < o.to_s)
            {
                return Err((
                    format!("outages[{i}]"),
                    format!("needs 0 <= from_s < to_s, got {} and {}", o.from_s, o.to_s),
                ));
            }
        }
        Ok(())
    }

    fn check_loss(&self) -> Result<(), (String, String)> {
        match self.loss {
            LossConfig::None => Ok(()),
            LossConfig::Bernoulli { percent: p } => percent("loss.percent", p),
            LossConfig::GilbertElliott {
                p_percent,
                r_percent,
                loss_bad_percent,
                loss_good_percent,
            } => {
                percent("loss.p_percent", p_percent)?;
                percent("loss.r_percent", r_percent)?;
                percent("loss.loss_bad_percent", loss_bad_percent)?;
                percent("loss.loss_good_percent", loss_good_percent)?;
                if r_percent == 0.0 && p_percent > 0.0 {
                    return Err((
                        "loss.r_percent".into(),
                        "0 never leaves the bad state".into(),
                    ));
                }
                Ok(())
            }
        }
    }
}
