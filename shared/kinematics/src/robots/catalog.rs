//! The robots a configuration file can name, each with its chain and home configuration.

use serde::{Deserialize, Serialize};

use super::lwr4::{lwr4_home, lwr4_plus};
use super::mc2e::Mc2e;
use super::panda::{panda, panda_ready};
use super::rcm_arm::{rcm4_arm, rcm4_home};
use crate::chain::SerialChain;

/// A robot model, as written in a configuration file (`kind = "lwr4_plus"`, …).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum RobotModel {
    /// KUKA LWR4+, the slave of seed 000 (see [`super::lwr4`]); the default.
    #[default]
    Lwr4Plus,
    /// Franka Emika Panda, the robot of seed 003 (see [`mod@super::panda`]).
    Panda,
    /// MC²E of seed 001 (see [`super::mc2e`]), with its two twist angles.
    Mc2e {
        /// α1 (rad).
        #[serde(default = "default_alpha")]
        alpha1_rad: f64,
        /// α2 (rad).
        #[serde(default = "default_alpha")]
        alpha2_rad: f64,
    },
    /// The generic 4-DoF RCM arm standing in for seed 002's (see [`super::rcm_arm`]).
    Rcm4,
    /// Any chain given in full, with an optional home configuration (else the middle of
    /// each joint's range).
    Custom {
        /// The chain.
        chain: Box<SerialChain>,
        /// Home configuration.
        #[serde(default)]
        home: Option<Vec<f64>>,
    },
}

fn default_alpha() -> f64 {
    Mc2e::default().alpha1_rad
}

impl RobotModel {
    /// Every named robot of the catalogue, with its default parameters (not
    /// [`RobotModel::Custom`]).
    pub fn catalogue() -> [RobotModel; 4] {
        let mc2e = Mc2e::default();
        [
            Self::Lwr4Plus,
            Self::Panda,
            Self::Mc2e {
                alpha1_rad: mc2e.alpha1_rad,
                alpha2_rad: mc2e.alpha2_rad,
            },
            Self::Rcm4,
        ]
    }

    /// The kinematic chain.
    pub fn chain(&self) -> SerialChain {
        match self {
            Self::Lwr4Plus => lwr4_plus(),
            Self::Panda => panda(),
            Self::Mc2e {
                alpha1_rad,
                alpha2_rad,
            } => Mc2e {
                alpha1_rad: *alpha1_rad,
                alpha2_rad: *alpha2_rad,
            }
            .chain(),
            Self::Rcm4 => rcm4_arm(),
            Self::Custom { chain, .. } => (**chain).clone(),
        }
    }

    /// The configuration a simulated robot starts in.
    pub fn home(&self) -> Vec<f64> {
        match self {
            Self::Lwr4Plus => lwr4_home(),
            Self::Panda => panda_ready(),
            Self::Mc2e { .. } => Mc2e::home(),
            Self::Rcm4 => rcm4_home(),
            Self::Custom { home: Some(h), .. } => h.clone(),
            Self::Custom { chain, home: None } => chain
                .joints
                .iter()
                .map(|j| 0.5 * (j.limits.min + j.limits.max))
                .collect(),
        }
    }

    /// Checks the values; returns the offending field and why.
    pub fn check(&self) -> Result<(), (&'static str, String)> {
        if let Self::Mc2e {
            alpha1_rad,
            alpha2_rad,
        } = self
        {
            Mc2e {
                alpha1_rad: *alpha1_rad,
                alpha2_rad: *alpha2_rad,
            }
            .check()?;
        }
        let chain = self.chain();
        chain.check()?;
        let home = self.home();
        chain.check_joint_vector(&home).map_err(|e| ("home", e))?;
        if !chain.within_limits(&home) {
            return Err(("home", format!("{home:?} is outside the joint limits")));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_model_is_valid_and_starts_inside_its_limits() {
        let custom = RobotModel::Custom {
            chain: Box::new(panda()),
            home: None,
        };
        let mc2e: RobotModel = serde_json::from_str(r#"{"kind":"mc2e"}"#).unwrap();
        assert!(RobotModel::catalogue().contains(&mc2e));
        for m in [
            RobotModel::Lwr4Plus,
            RobotModel::Panda,
            RobotModel::Rcm4,
            custom,
            mc2e,
        ] {
            assert!(m.check().is_ok(), "{m:?}");
            assert_eq!(m.home().len(), m.chain().dof());
        }
    }

    #[test]
    fn files_name_models_and_bad_ones_are_refused() {
        let m: RobotModel = serde_json::from_str(r#"{"kind":"mc2e","alpha1_rad":0.9}"#).unwrap();
        assert_eq!(
            m,
            RobotModel::Mc2e {
                alpha1_rad: 0.9,
                alpha2_rad: Mc2e::default().alpha2_rad
            }
        );
        assert!(serde_json::from_str::<RobotModel>(r#"{"kind":"mc2e","alpha3_rad":0.9}"#).is_err());
        assert!(serde_json::from_str::<RobotModel>(r#"{"kind":"puma"}"#).is_err());
        let m: RobotModel = serde_json::from_str(r#"{"kind":"lwr4_plus"}"#).unwrap();
        assert_eq!(m, RobotModel::Lwr4Plus);
        let bad = RobotModel::Custom {
            chain: Box::new(panda()),
            home: Some(vec![0.0; 7]),
        };
        assert_eq!(bad.check().unwrap_err().0, "home");
        let bad = RobotModel::Mc2e {
            alpha1_rad: 0.0,
            alpha2_rad: 0.5,
        };
        assert_eq!(bad.check().unwrap_err().0, "alpha1_rad");
        let custom = RobotModel::Custom {
            chain: Box::new(rcm4_arm()),
            home: None,
        };
        let text = serde_json::to_string(&custom).unwrap();
        assert_eq!(serde_json::from_str::<RobotModel>(&text).unwrap(), custom);
    }
}
