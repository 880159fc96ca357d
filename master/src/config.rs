//! `master.toml`: the master site's configuration.

use std::path::Path;

use serde::{Deserialize, Serialize};
#[cfg(feature = "sim")]
use teleop_plants::{
    devices::DeviceModel, operator::OperatorConfig, scripted_hand::ScriptedHandConfig,
};
#[cfg(not(feature = "sim"))]
use teleop_shared::config::SimulatedOnly;

use teleop_shared::config::{
    check_range, load_checked, KeyPlan, LoopSection, SafetySection, Source, Validate, ZenohSection,
};
use teleop_shared::error::ConfigError;
use teleop_shared::passivity::PassivitySection;

fn d_force_scale() -> f64 {
    0.5
}
fn d_max_force() -> f64 {
    8.0
}
fn d_fade() -> f64 {
    50.0
}

/// `[haptics]`: how the feedback force is rendered.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HapticsSection {
    /// Force scaling α_F from the slave's environment force to the rendered force
    /// (seed 002 uses 0.5).
    #[serde(default = "d_force_scale")]
    pub force_scale: f64,
    /// Saturation of the rendered force (N); the device's own maximum also applies.
    #[serde(default = "d_max_force")]
    pub max_force_n: f64,
    /// Time to fade the force in or out when feedback starts or stops (ms).
    #[serde(default = "d_fade")]
    pub fade_ms: f64,
    /// Orientation of the slave robot's base frame in the haptic device's base frame,
    /// roll-pitch-yaw (degrees): the feedback force (robot base frame) is rotated by it
    /// into the frame the device renders in. Zero when the two frames are aligned.
    #[serde(default)]
    pub robot_in_device_rpy_deg: [f64; 3],
}

impl Default for HapticsSection {
    fn default() -> Self {
        Self {
            force_scale: d_force_scale(),
            max_force_n: d_max_force(),
            fade_ms: d_fade(),
            robot_in_device_rpy_deg: [0.0; 3],
        }
    }
}

/// The parameters of `[device] kind = "scripted-hand"`.
#[cfg(feature = "sim")]
pub type ScriptedHandSection = ScriptedHandConfig;
/// The parameters of `[device] kind = "scripted-hand"` (not buildable without `sim`).
#[cfg(not(feature = "sim"))]
pub type ScriptedHandSection = SimulatedOnly;

/// `[device] kind = "haptic"`: a modelled device and the operator holding it.
#[cfg(feature = "sim")]
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HapticSection {
    /// `sigma7` or `phantom_omni`.
    pub model: DeviceModel,
    /// The simulated operator: hand impedance and intent trajectory.
    #[serde(default)]
    pub operator: OperatorConfig,
}
/// The parameters of `[device] kind = "haptic"` (not buildable without `sim`).
#[cfg(not(feature = "sim"))]
pub type HapticSection = SimulatedOnly;

/// `[device]`: which haptic device drives the master. Both kinds are simulated (the
/// `sim` feature, on by default); a build without it refuses them when it starts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum DeviceSection {
    /// A simulated handle moved by a scripted hand.
    ScriptedHand(ScriptedHandSection),
    /// A modelled Sigma.7 or Phantom Omni held by a simulated operator.
    Haptic(HapticSection),
}

impl DeviceSection {
    /// The `kind` as written in the file.
    pub fn kind(&self) -> &'static str {
        match self {
            DeviceSection::ScriptedHand(_) => "scripted-hand",
            DeviceSection::Haptic(_) => "haptic",
        }
    }
}

impl Default for DeviceSection {
    fn default() -> Self {
        DeviceSection::ScriptedHand(ScriptedHandSection::default())
    }
}

/// The whole `master.toml`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MasterConfig {
    /// Loop rate and reporting.
    #[serde(default)]
    pub site: LoopSection,
    /// The Zenoh session.
    #[serde(default)]
    pub zenoh: ZenohSection,
    /// Key expressions.
    #[serde(default)]
    pub keys: KeyPlan,
    /// Force rendering.
    #[serde(default)]
    pub haptics: HapticsSection,
    /// Feedback watchdog.
    #[serde(default)]
    pub safety: SafetySection,
    /// The haptic device.
    #[serde(default)]
    pub device: DeviceSection,
    /// The passivity layer of the master port.
    #[serde(default)]
    pub passivity: PassivitySection,
}

impl HapticsSection {
    /// Checks the values.
    pub fn validate(&self, src: &Source, table: &str) -> Result<(), ConfigError> {
        check_range(src, table, "force_scale", self.force_scale, 0.0, 100.0)?;
        check_range(src, table, "max_force_n", self.max_force_n, 0.0, 100.0)?;
        check_range(src, table, "fade_ms", self.fade_ms, 0.0, 10_000.0)?;
        for (i, v) in self.robot_in_device_rpy_deg.iter().enumerate() {
            if !(v.is_finite() && v.abs() <= 360.0) {
                return Err(src.invalid(
                    &format!("{table}.robot_in_device_rpy_deg"),
                    format!("angle {i} must be a finite number of degrees in ±360, got {v}"),
                ));
            }
        }
        Ok(())
    }

    /// The robot base frame's orientation in the device base frame.
    pub fn device_from_robot(&self) -> nalgebra::UnitQuaternion<f64> {
        let [r, p, y] = self.robot_in_device_rpy_deg.map(f64::to_radians);
        nalgebra::UnitQuaternion::from_euler_angles(r, p, y)
    }
}

impl DeviceSection {
    /// Checks the device's parameters (a build without `sim` checks them when it
    /// refuses to build the device).
    #[cfg(not(feature = "sim"))]
    pub fn validate(&self, _src: &Source, _table: &str) -> Result<(), ConfigError> {
        Ok(())
    }

    /// Checks the device's parameters.
    #[cfg(feature = "sim")]
    pub fn validate(&self, src: &Source, table: &str) -> Result<(), ConfigError> {
        match self {
            DeviceSection::ScriptedHand(c) => c
                .check()
                .map_err(|(k, m)| src.invalid(&format!("{table}.{k}"), m)),
            DeviceSection::Haptic(h) => h
                .model
                .spec()
                .check()
                .map_err(|(k, m)| src.invalid(&format!("{table}.model"), format!("{k}: {m}")))
                .and_then(|_| {
                    h.operator
                        .check()
                        .map_err(|(k, m)| src.invalid(&format!("{table}.operator.{k}"), m))
                }),
        }
    }
}

impl MasterConfig {
    /// Loads and validates a file.
    pub fn load(path: &Path) -> Result<(Self, Source), ConfigError> {
        load_checked(path)
    }
}

impl Validate for MasterConfig {
    fn validate(&self, src: &Source) -> Result<(), ConfigError> {
        self.site.validate(src, "site")?;
        self.zenoh.validate(src, "zenoh")?;
        self.keys.validate(src, "keys")?;
        self.haptics.validate(src, "haptics")?;
        self.safety.validate(src, "safety")?;
        self.device.validate(src, "device")?;
        self.passivity.validate(src, "passivity")
    }
}
