//! The one rigid-pose type of the public surfaces, and small vector helpers.

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

/// A rigid pose: position in metres and orientation as a unit quaternion, of a body frame
/// in a reference frame that the owner of the value names (a tool in the robot base, a
/// handle in the device base).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Iso {
    /// Position (m).
    pub position: Vector3<f64>,
    /// Orientation of the body frame in the reference frame.
    pub rotation: UnitQuaternion<f64>,
}

impl Iso {
    /// The identity pose at the origin.
    pub fn identity() -> Self {
        Self {
            position: Vector3::zeros(),
            rotation: UnitQuaternion::identity(),
        }
    }

    /// A pose from its parts.
    pub fn new(position: Vector3<f64>, rotation: UnitQuaternion<f64>) -> Self {
        Self { position, rotation }
    }

    /// The composition `self ∘ other` (other's frame expressed through self).
    pub fn compose(&self, other: &Iso) -> Iso {
        Iso {
            position: self.position + self.rotation * other.position,
            rotation: self.rotation * other.rotation,
        }
    }

    /// The inverse pose.
    pub fn inverse(&self) -> Iso {
        let r = self.rotation.inverse();
        Iso {
            position: -(r * self.position),
            rotation: r,
        }
    }

    /// Whether every number is finite.
    pub fn is_finite(&self) -> bool {
        self.position.iter().all(|v| v.is_finite())
            && self.rotation.coords.iter().all(|v| v.is_finite())
    }
}

impl From<Isometry3<f64>> for Iso {
    fn from(m: Isometry3<f64>) -> Self {
        Self {
            position: m.translation.vector,
            rotation: m.rotation,
        }
    }
}

impl From<Iso> for Isometry3<f64> {
    fn from(p: Iso) -> Self {
        Isometry3::from_parts(Translation3::from(p.position), p.rotation)
    }
}

/// Scales `v` down so that its norm is at most `max` (returns whether it was clamped).
pub fn clamp_norm(v: Vector3<f64>, max: f64) -> (Vector3<f64>, bool) {
    let n = v.norm();
    if n > max && n > 0.0 {
        (v * (max / n), true)
    } else {
        (v, false)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clamp_norm_limits_only_large_vectors() {
        let (v, c) = clamp_norm(Vector3::new(3.0, 4.0, 0.0), 2.5);
        assert!(c);
        assert!((v - Vector3::new(1.5, 2.0, 0.0)).norm() < 1e-12);
        let (v, c) = clamp_norm(Vector3::new(0.3, 0.4, 0.0), 2.5);
        assert!(!c);
        assert_eq!(v, Vector3::new(0.3, 0.4, 0.0));
    }

    #[test]
    fn compose_with_inverse_is_identity() {
        let r = UnitQuaternion::from_euler_angles(0.3, -1.1, 2.0);
        let p = Iso::new(Vector3::new(0.1, -0.4, 0.7), r);
        let id = p.compose(&p.inverse());
        assert!(id.position.norm() < 1e-12);
        assert!(id.rotation.angle() < 1e-12);
        let m: Isometry3<f64> = p.into();
        let q = Vector3::new(1.0, 2.0, 3.0);
        assert!((m.transform_point(&q.into()).coords - (p.position + r * q)).norm() < 1e-12);
        assert_eq!(Iso::from(m), p);
    }
}
