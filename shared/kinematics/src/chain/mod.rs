//! A serial chain: D-H rows (see [`joint`]) from the base out, with fixed base, flange
//! and tool transforms ([`placement`]); its forward kinematics, joint-limit helpers and
//! geometric Jacobian ([`jacobian`]).
//!
//! The tool pose is `base · T_1 ⋯ T_n · flange · tool` (each `T_i` the link transform of
//! [`DhJoint::transform`]), in the robot base frame.

pub mod jacobian;
pub mod joint;
pub mod placement;

use serde::{Deserialize, Serialize};
use teleop_hw::Iso;

pub use jacobian::finite_difference_jacobian;
pub use joint::{DhConvention, DhJoint, JointKind, JointLimits};
pub use placement::Placement;

/// All frames of a chain at one configuration, each a pose in the robot base frame.
#[derive(Debug, Clone, PartialEq)]
pub struct ChainPoses {
    /// D-H frames `0..=n`: `frames[0]` is the base placement, `frames[i]` is frame `i`.
    pub frames: Vec<Iso>,
    /// The flange (frame `n` times the flange transform).
    pub flange: Iso,
    /// The tool point (flange times the tool transform).
    pub tool: Iso,
}

/// A serial robot: a D-H table, its convention, limits, and fixed base, flange and tool
/// transforms.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SerialChain {
    /// Name, used in device errors.
    pub name: String,
    /// The convention the table is written in.
    pub convention: DhConvention,
    /// The rows, from the base out.
    pub joints: Vec<DhJoint>,
    /// D-H frame 0 in the robot base frame.
    #[serde(default)]
    pub base: Placement,
    /// The flange in the last D-H frame.
    #[serde(default)]
    pub flange: Placement,
    /// The tool point in the flange frame.
    #[serde(default)]
    pub tool: Placement,
}

impl SerialChain {
    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    /// Checks the values; returns the offending field and why.
    pub fn check(&self) -> Result<(), (&'static str, String)> {
        if self.joints.is_empty() {
            return Err(("joints", "a chain needs at least one joint".into()));
        }
        for (i, j) in self.joints.iter().enumerate() {
            j.check(i)?;
        }
        self.base.check("base")?;
        self.flange.check("flange")?;
        self.tool.check("tool")
    }

    /// Replaces the tool transform (flange to tool point).
    pub fn with_tool(mut self, tool: Placement) -> Self {
        self.tool = tool;
        self
    }

    /// All frames at joint positions `q` (forward kinematics, the product in the module doc).
    ///
    /// # Panics
    /// If `q` does not hold one value per joint.
    pub fn poses(&self, q: &[f64]) -> ChainPoses {
        assert_eq!(q.len(), self.dof(), "{}: one position per joint", self.name);
        let mut frames = Vec::with_capacity(self.dof() + 1);
        let mut t = self.base.iso();
        frames.push(t);
        for (j, &qi) in self.joints.iter().zip(q) {
            t = t.compose(&j.transform(self.convention, qi));
            frames.push(t);
        }
        let flange = t.compose(&self.flange.iso());
        let tool = flange.compose(&self.tool.iso());
        ChainPoses {
            frames,
            flange,
            tool,
        }
    }

    /// The tool pose at `q`, in the robot base frame.
    ///
    /// # Panics
    /// If `q` does not hold one value per joint.
    pub fn tool_pose(&self, q: &[f64]) -> Iso {
        self.poses(q).tool
    }

    /// Whether every position lies within its joint's limits.
    pub fn within_limits(&self, q: &[f64]) -> bool {
        q.len() == self.dof()
            && self
                .joints
                .iter()
                .zip(q)
                .all(|(j, &v)| v >= j.limits.min && v <= j.limits.max)
    }

    /// `q` with every position clamped into its joint's limits.
    pub fn clamp_to_limits(&self, q: &[f64]) -> Vec<f64> {
        self.joints
            .iter()
            .zip(q)
            .map(|(j, &v)| v.clamp(j.limits.min, j.limits.max))
            .collect()
    }

    /// Checks a joint vector: one finite value per joint. The error says what is wrong.
    pub fn check_joint_vector(&self, q: &[f64]) -> Result<(), String> {
        if q.len() != self.dof() {
            return Err(format!(
                "expected {} joint values, got {}",
                self.dof(),
                q.len()
            ));
        }
        match q.iter().position(|v| !v.is_finite()) {
            Some(i) => Err(format!("joint {i} value is not finite ({})", q[i])),
            None => Ok(()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{UnitQuaternion, Vector3};
    use std::f64::consts::FRAC_PI_2;

    fn lim() -> JointLimits {
        JointLimits::symmetric(3.0, 1.0)
    }

    #[test]
    fn base_flange_and_tool_compose() {
        let chain = SerialChain {
            name: "one".into(),
            convention: DhConvention::Standard,
            joints: vec![DhJoint::revolute(0.5, 0.0, 0.0, 0.0, lim())],
            base: Placement::translation(0.0, 0.0, 1.0),
            flange: Placement::translation(0.1, 0.0, 0.0),
            tool: Placement::translation(0.0, 0.0, 0.2),
        };
        // θ = π/2: link along y (0.5), flange 0.1 further along the link's x (= y), tool up.
        let p = chain.tool_pose(&[FRAC_PI_2]).position;
        assert!((p - Vector3::new(0.0, 0.6, 1.2)).norm() < 1e-12, "{p}");
        assert_eq!(chain.poses(&[0.0]).frames.len(), 2);
    }

    #[test]
    fn a_rotated_base_rotates_the_whole_chain() {
        // Hand computation: base turned +90° about x (y → z, z → −y). One revolute joint
        // with a = 0.5 at θ = π/2 puts its link along the base-of-chain y, which the base
        // turns to +z; the tool 0.2 along the link's z (= chain z) lands along −y.
        let rx90 = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), FRAC_PI_2);
        let chain = SerialChain {
            name: "one".into(),
            convention: DhConvention::Standard,
            joints: vec![DhJoint::revolute(0.5, 0.0, 0.0, 0.0, lim())],
            base: Placement::from_iso(&Iso::new(Vector3::new(0.0, 0.0, 1.0), rx90)),
            flange: Placement::default(),
            tool: Placement::translation(0.0, 0.0, 0.2),
        };
        let poses = chain.poses(&[FRAC_PI_2]);
        let link = poses.frames[1].position;
        assert!(
            (link - Vector3::new(0.0, 0.0, 1.5)).norm() < 1e-12,
            "{link}"
        );
        let tool = poses.tool.position;
        assert!(
            (tool - Vector3::new(0.0, -0.2, 1.5)).norm() < 1e-12,
            "{tool}"
        );
        // Frame 1's x axis is the link direction, +z in the base frame.
        let x1 = poses.frames[1].rotation * Vector3::x();
        assert!((x1 - Vector3::z()).norm() < 1e-12, "{x1}");
    }

    #[test]
    fn limits_are_checked_and_clamped() {
        let mut chain = SerialChain {
            name: "one".into(),
            convention: DhConvention::Modified,
            joints: vec![DhJoint::revolute(0.0, 0.0, 0.0, 0.0, lim()); 2],
            base: Placement::default(),
            flange: Placement::default(),
            tool: Placement::default(),
        };
        assert!(chain.check().is_ok());
        assert_eq!(chain.clamp_to_limits(&[5.0, -5.0]), vec![3.0, -3.0]);
        assert!(chain.within_limits(&[2.9, -2.9]));
        assert!(!chain.within_limits(&[3.1, 0.0]));
        assert!(chain
            .check_joint_vector(&[0.0])
            .unwrap_err()
            .contains("expected 2"));
        assert!(chain
            .check_joint_vector(&[0.0, f64::NAN])
            .unwrap_err()
            .contains("joint 1"));
        chain.joints[1].limits.max_velocity = 0.0;
        assert_eq!(chain.check().unwrap_err().0, "max_velocity");
        chain.joints[1].limits = JointLimits::symmetric(-1.0, 1.0);
        assert_eq!(chain.check().unwrap_err().0, "limits");
        chain.joints[1].limits = lim();
        chain.tool.orientation = [0.0; 4];
        assert_eq!(chain.check().unwrap_err().0, "tool");
    }

    #[test]
    fn chains_round_trip_through_json_and_refuse_unknown_fields() {
        let chain = SerialChain {
            name: "one".into(),
            convention: DhConvention::Standard,
            joints: vec![DhJoint::prismatic(0.0, 0.0, 0.0, 0.0, lim())],
            base: Placement::default(),
            flange: Placement::default(),
            tool: Placement::default(),
        };
        let text = serde_json::to_string(&chain).unwrap();
        let back: SerialChain = serde_json::from_str(&text).unwrap();
        assert_eq!(back, chain);
        let bad = text.replace("\"reversed\"", "\"reverse\"");
        assert!(serde_json::from_str::<SerialChain>(&bad).is_err());
    }
}
