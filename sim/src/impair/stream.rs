//! Per-stream overrides: a direction's keys apply to both its streams (control and status)
//! unless `[link.<direction>.control]` or `[link.<direction>.status]` gives another value
//! for that stream only.
//!
//! ```toml
//! [link.master_to_slave]          # commands and the master's status
//! delay_ms = 20.0
//! [link.master_to_slave.status]   # the status only: slower and lossier
//! delay_ms = 80.0
//! loss = { model = "bernoulli", percent = 10.0 }
//! ```

use serde::{Deserialize, Serialize};
use teleop_shared::transport::Stream;

use super::config::{DirectionConfig, JitterPatch, LossConfig, Outage};
use super::profile::Segment;

/// The keys of one stream that differ from its direction's. Each replaces the direction's
/// value; `jitter` replaces only the jitter keys it gives; `loss`, `outages` and `profile`
/// replace the whole model or list (`profile = []` drops the direction's profile for this
/// stream; without `profile` the direction's profile applies on top of these values).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StreamOverride {
    /// Constant one-way delay (ms).
    pub delay_ms: Option<f64>,
    /// Jitter keys to change.
    pub jitter: Option<JitterPatch>,
    /// Whether jitter may reorder samples.
    pub reorder: Option<bool>,
    /// Loss model.
    pub loss: Option<LossConfig>,
    /// Duplication (%).
    pub duplicate_percent: Option<f64>,
    /// Corruption (%).
    pub corrupt_percent: Option<f64>,
    /// Partitions.
    pub outages: Option<Vec<Outage>>,
    /// Link rate (kbit/s).
    pub rate_kbit_s: Option<f64>,
    /// Samples that may wait for the rate-limited link.
    pub queue_limit: Option<usize>,
    /// Outage length after which the peer reads as lost (ms).
    pub lease_ms: Option<f64>,
    /// Time-varying profile.
    pub profile: Option<Vec<Segment>>,
}

impl StreamOverride {
    /// `base` with these keys replaced, without overrides of its own.
    pub fn apply(&self, base: &DirectionConfig) -> DirectionConfig {
        let b = base;
        DirectionConfig {
            delay_ms: self.delay_ms.unwrap_or(b.delay_ms),
            jitter: self.jitter.map_or(b.jitter, |j| j.apply(b.jitter)),
            reorder: self.reorder.unwrap_or(b.reorder),
            loss: self.loss.unwrap_or(b.loss),
            duplicate_percent: self.duplicate_percent.unwrap_or(b.duplicate_percent),
            corrupt_percent: self.corrupt_percent.unwrap_or(b.corrupt_percent),
            outages: self.outages.clone().unwrap_or_else(|| b.outages.clone()),
            rate_kbit_s: self.rate_kbit_s.or(b.rate_kbit_s),
            queue_limit: self.queue_limit.unwrap_or(b.queue_limit),
            lease_ms: self.lease_ms.unwrap_or(b.lease_ms),
            profile: self.profile.clone().unwrap_or_else(|| b.profile.clone()),
            control: None,
            status: None,
        }
    }

    /// Whether this override gives the direction-level key `key` (its first component).
    pub fn gives(&self, key: &str) -> bool {
        match key {
            "delay_ms" => self.delay_ms.is_some(),
            "jitter" => self.jitter.is_some(),
            "reorder" => self.reorder.is_some(),
            "loss" => self.loss.is_some(),
            "duplicate_percent" => self.duplicate_percent.is_some(),
            "corrupt_percent" => self.corrupt_percent.is_some(),
            "outages" => self.outages.is_some(),
            "rate_kbit_s" => self.rate_kbit_s.is_some(),
            "queue_limit" => self.queue_limit.is_some(),
            "lease_ms" => self.lease_ms.is_some(),
            "profile" => self.profile.is_some(),
            _ => false,
        }
    }
}

impl DirectionConfig {
    /// The configuration of `stream`: this direction's keys with that stream's override
    /// applied, and no overrides left.
    pub fn for_stream(&self, stream: Stream) -> DirectionConfig {
        let o = match stream {
            Stream::Control => &self.control,
            Stream::Status => &self.status,
        };
        match o {
            Some(o) => o.apply(self),
            None => DirectionConfig {
                control: None,
                status: None,
                ..self.clone()
            },
        }
    }
}
