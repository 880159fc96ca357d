//! The `[safety]` section: the watchdog on a site's incoming control stream.

use serde::{Deserialize, Serialize};

use super::{check_range, Source};
use crate::error::ConfigError;
use crate::time::NS_PER_MS;

fn d_timeout() -> f64 {
    100.0
}

/// Watchdog and sample-age limits of the incoming control stream (commands at the slave,
/// feedback at the master).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SafetySection {
    /// Input older than this trips the watchdog (ms): the slave holds, the master fades
    /// its force out. dVRK uses 30 ms, many open-source systems 200 ms.
    #[serde(default = "d_timeout")]
    pub input_timeout_ms: f64,
    /// A sample whose estimated age on arrival exceeds this is dropped as stale (ms).
    #[serde(default = "d_timeout")]
    pub max_sample_age_ms: f64,
    /// Whether samples from a peer that announces simulated hardware in its status are
    /// applied. Set it to false on a site that drives a patient: a simulated master
    /// (or slave) is then refused, and nothing from the peer is applied until its status
    /// says it drives real hardware.
    #[serde(default = "d_allow_sim")]
    pub allow_simulated_peer: bool,
}

fn d_allow_sim() -> bool {
    true
}

impl Default for SafetySection {
    fn default() -> Self {
        Self {
            input_timeout_ms: d_timeout(),
            max_sample_age_ms: d_timeout(),
            allow_simulated_peer: d_allow_sim(),
        }
    }
}

impl SafetySection {
    /// Checks the values; `table` is the section's dotted name in the file.
    pub fn validate(&self, src: &Source, table: &str) -> Result<(), ConfigError> {
        check_range(
            src,
            table,
            "input_timeout_ms",
            self.input_timeout_ms,
            1.0,
            60_000.0,
        )?;
        check_range(
            src,
            table,
            "max_sample_age_ms",
            self.max_sample_age_ms,
            1.0,
            60_000.0,
        )
    }

    /// Watchdog timeout (ns).
    pub fn timeout_ns(&self) -> u64 {
        (self.input_timeout_ms * NS_PER_MS as f64) as u64
    }

    /// Maximum sample age (ns).
    pub fn max_age_ns(&self) -> u64 {
        (self.max_sample_age_ms * NS_PER_MS as f64) as u64
    }
}
