//! A fixed rigid transform of a chain (base, flange, tool), as a configuration file writes
//! it.

use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};
use teleop_hw::Iso;

fn identity_orientation() -> [f64; 4] {
    [1.0, 0.0, 0.0, 0.0]
}

/// A fixed rigid transform, as written in a configuration file: the pose of a child frame
/// in its parent frame (the field that holds it names both).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Placement {
    /// Translation (m).
    #[serde(default)]
    pub position: [f64; 3],
    /// Rotation as a unit quaternion `qw, qx, qy, qz` (normalised on use).
    #[serde(default = "identity_orientation")]
    pub orientation: [f64; 4],
}

impl Default for Placement {
    fn default() -> Self {
        Self {
            position: [0.0; 3],
            orientation: identity_orientation(),
        }
    }
}

impl Placement {
    /// A pure translation (m).
    pub fn translation(x: f64, y: f64, z: f64) -> Self {
        Self {
            position: [x, y, z],
            ..Self::default()
        }
    }

    /// The placement of a pose.
    pub fn from_iso(iso: &Iso) -> Self {
        let q = iso.rotation.quaternion();
        Self {
            position: iso.position.into(),
            orientation: [q.w, q.i, q.j, q.k],
        }
    }

    /// The pose this placement describes (the quaternion normalised).
    pub fn iso(&self) -> Iso {
        let [w, x, y, z] = self.orientation;
        let rotation = UnitQuaternion::from_quaternion(Quaternion::new(w, x, y, z));
        Iso::new(Vector3::from(self.position), rotation)
    }

    /// Checks the values; `field` names the placement in the error.
    pub fn check(&self, field: &'static str) -> Result<(), (&'static str, String)> {
        let finite = self
            .position
            .iter()
            .chain(&self.orientation)
            .all(|v| v.is_finite());
        let norm = self.orientation.iter().map(|v| v * v).sum::<f64>().sqrt();
        if !finite || norm < 1e-9 {
            return Err((
                field,
                format!("needs finite values and a non-zero quaternion, got {self:?}"),
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn placements_round_trip_through_poses() {
        let r = UnitQuaternion::from_euler_angles(0.4, -0.9, 2.1);
        let pose = Iso::new(Vector3::new(0.1, -0.2, 0.3), r);
        let back = Placement::from_iso(&pose).iso();
        assert!((back.position - pose.position).norm() < 1e-15);
        assert!(back.rotation.angle_to(&pose.rotation) < 1e-12);
        // A written quaternion need not be unit: it is normalised on use.
        let p = Placement {
            position: [0.0; 3],
            orientation: [2.0, 0.0, 0.0, 2.0],
        };
        let x = p.iso().rotation * Vector3::x();
        assert!((x - Vector3::y()).norm() < 1e-12, "{x}");
    }
}
