//! The TOML schema of one direction's impairments (`[link.master_to_slave]` in a session
//! scenario), with its time-varying profile and per-stream overrides. Every value is
//! checked ([`super::check`]) with an error that names its key.

use serde::{Deserialize, Serialize};

pub use super::loss_config::LossConfig;
use super::profile::Segment;
use super::stream::StreamOverride;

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

/// A partial `jitter` (in a profile segment or a stream's override): the keys it gives
/// replace those in effect, the others stay.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JitterPatch {
    /// Size of the variation (ms).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ms: Option<f64>,
    /// Its distribution.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub distribution: Option<Distribution>,
    /// Correlation with the previous draw, 0 to 1.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub correlation: Option<f64>,
}

impl JitterPatch {
    /// `j` with the keys this patch gives replaced.
    pub fn apply(&self, j: JitterConfig) -> JitterConfig {
        JitterConfig {
            ms: self.ms.unwrap_or(j.ms),
            distribution: self.distribution.unwrap_or(j.distribution),
            correlation: self.correlation.unwrap_or(j.correlation),
        }
    }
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
    /// How the impairments change over time (`[[link.<direction>.profile]]`), see
    /// [`Segment`]; empty: constant.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub profile: Vec<Segment>,
    /// Keys that differ for the control stream only (`[link.<direction>.control]`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub control: Option<StreamOverride>,
    /// Keys that differ for the status stream only (`[link.<direction>.status]`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub status: Option<StreamOverride>,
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
            profile: Vec::new(),
            control: None,
            status: None,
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
