//! `link.toml`: the Zenoh session of the link process, the keys it bridges, the seed, the
//! timer's spin window and both directions' impairments (`[master_to_slave]` and
//! `[slave_to_master]`, the schema of a session scenario's `[link.*]`). Unknown keys are
//! errors; every error names the file, the line and the key.

use std::path::Path;

use serde::{Deserialize, Serialize};
use teleop_shared::config::{load_checked, Source, Validate, ZenohSection};
use teleop_shared::ConfigError;

use super::keys::LinkKeys;
use super::Direction;
use crate::impair::DirectionConfig;

fn d_spin_us() -> f64 {
    200.0
}
fn d_report() -> f64 {
    1.0
}

/// The whole `link.toml`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LinkConfig {
    /// Seed of every random draw of the link (loss, jitter, duplication, corruption).
    #[serde(default)]
    pub seed: u64,
    /// The timer sleeps until this long before a release, then spins (µs).
    #[serde(default = "d_spin_us")]
    pub spin_us: f64,
    /// Seconds between live lines.
    #[serde(default = "d_report")]
    pub report_interval_s: f64,
    /// The link's Zenoh session (the sites' `[zenoh]` schema).
    #[serde(default)]
    pub zenoh: ZenohSection,
    /// What is bridged to what.
    #[serde(default)]
    pub keys: LinkKeys,
    /// Commands, the master's status and presence.
    #[serde(default)]
    pub master_to_slave: DirectionConfig,
    /// Feedback, the slave's status and presence.
    #[serde(default)]
    pub slave_to_master: DirectionConfig,
}

impl Default for LinkConfig {
    fn default() -> Self {
        Self {
            seed: 0,
            spin_us: d_spin_us(),
            report_interval_s: d_report(),
            zenoh: ZenohSection::default(),
            keys: LinkKeys::default(),
            master_to_slave: DirectionConfig::default(),
            slave_to_master: DirectionConfig::default(),
        }
    }
}

impl LinkConfig {
    /// Loads and checks a `link.toml`.
    pub fn load(path: &Path) -> Result<Self, ConfigError> {
        load_checked(path).map(|(c, _): (Self, _)| c)
    }

    /// The impairments of `dir`.
    pub fn direction(&self, dir: Direction) -> &DirectionConfig {
        match dir {
            Direction::MasterToSlave => &self.master_to_slave,
            Direction::SlaveToMaster => &self.slave_to_master,
        }
    }

    /// The seed of `dir`'s engines (as the embedded session seeds its two directions).
    pub fn seed_of(&self, dir: Direction) -> u64 {
        match dir {
            Direction::MasterToSlave => self.seed.wrapping_add(1),
            Direction::SlaveToMaster => self.seed,
        }
    }

    /// The spin window (ns).
    pub fn spin_ns(&self) -> u64 {
        (self.spin_us * 1e3).round() as u64
    }
}

impl Validate for LinkConfig {
    fn validate(&self, src: &Source) -> Result<(), ConfigError> {
        top_level_range(src, "spin_us", self.spin_us, 0.0, 10_000.0)?;
        top_level_range(
            src,
            "report_interval_s",
            self.report_interval_s,
            0.05,
            3600.0,
        )?;
        self.zenoh.validate(src, "zenoh")?;
        self.keys.validate(src, "keys")?;
        for dir in Direction::BOTH {
            self.direction(dir)
                .check()
                .map_err(|(k, m)| src.invalid(&format!("{}.{k}", dir.table()), m))?;
        }
        Ok(())
    }
}

/// `check_range` for a key outside any table.
fn top_level_range(src: &Source, key: &str, v: f64, lo: f64, hi: f64) -> Result<(), ConfigError> {
    if v.is_finite() && (lo..=hi).contains(&v) {
        Ok(())
    } else {
        Err(src.invalid(key, format!("{v} is outside {lo}..={hi}")))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use teleop_shared::config::parse_toml;

    fn parse(text: &str) -> Result<LinkConfig, String> {
        let file = Path::new("link.toml");
        let c: LinkConfig = parse_toml(text, file).map_err(|e| e.to_string())?;
        let src = Source {
            file: file.into(),
            text: text.into(),
        };
        c.validate(&src).map_err(|e| e.to_string())?;
        Ok(c)
    }

    #[test]
    fn an_empty_file_is_the_default() {
        assert_eq!(parse("").unwrap(), LinkConfig::default());
    }

    #[test]
    fn directions_use_the_session_schema() {
        let c = parse(
            "seed = 3\n[master_to_slave]\ndelay_ms = 20.0\n[master_to_slave.loss]\n\
             model = \"bernoulli\"\npercent = 10.0\n[slave_to_master]\ndelay_ms = 5.0\n",
        )
        .unwrap();
        assert_eq!(c.master_to_slave.delay_ms, 20.0);
        assert_eq!(c.slave_to_master.delay_ms, 5.0);
        assert_eq!(c.seed_of(Direction::MasterToSlave), 4);
    }

    #[test]
    fn errors_name_file_line_and_key() {
        let e = parse("[master_to_slave]\ndelay_ms = -1.0\n").unwrap_err();
        assert!(
            e.starts_with("link.toml:2: key `master_to_slave.delay_ms`"),
            "{e}"
        );
        let e = parse("[slave_to_master]\ndelay = 1.0\n").unwrap_err();
        assert!(e.starts_with("link.toml:2:"), "{e}");
        assert!(e.contains("slave_to_master.delay"), "{e}");
        let e = parse("spin_us = 1e9\n").unwrap_err();
        assert!(e.starts_with("link.toml:1: key `spin_us`"), "{e}");
        let e = parse("[zenoh]\nlisten = [\"nowhere\"]\n").unwrap_err();
        assert!(e.starts_with("link.toml:2: key `zenoh.listen`"), "{e}");
    }
}
