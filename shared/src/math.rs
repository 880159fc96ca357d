//! The pose type of the cores (from the hardware seam) and its conversion to and from the
//! plain arrays the wire messages carry.

use nalgebra::{Quaternion, UnitQuaternion, Vector3};

use crate::msg::{Pose, Wrench};
pub use teleop_hw::pose::{clamp_norm, Iso};

/// Conversion between [`Iso`] and the wire's [`Pose`].
pub trait WirePose {
    /// From the wire form. The decoder has refused non-unit quaternions already; what
    /// remains is normalised (a zero quaternion, which only a caller that skipped the
    /// decoder could pass, becomes the identity).
    fn from_wire(p: &Pose) -> Self;
    /// To the wire form (`qw, qx, qy, qz`).
    fn to_wire(&self) -> Pose;
}

impl WirePose for Iso {
    fn from_wire(p: &Pose) -> Self {
        let [w, x, y, z] = p.orientation;
        let q = Quaternion::new(w, x, y, z);
        let rotation = if q.norm() > 1e-9 {
            UnitQuaternion::from_quaternion(q)
        } else {
            UnitQuaternion::identity()
        };
        Iso {
            position: Vector3::from(p.position),
            rotation,
        }
    }

    fn to_wire(&self) -> Pose {
        let q = self.rotation.quaternion();
        Pose {
            position: self.position.into(),
            orientation: [q.w, q.i, q.j, q.k],
        }
    }
}

/// Force and torque of a wire wrench as vectors.
pub fn wrench_vectors(w: &Wrench) -> (Vector3<f64>, Vector3<f64>) {
    (Vector3::from(w.force), Vector3::from(w.torque))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wire_round_trip_keeps_the_pose() {
        let r = UnitQuaternion::from_euler_angles(0.4, -0.9, 2.2);
        let iso = Iso::new(Vector3::new(0.1, -0.2, 0.3), r);
        let back = Iso::from_wire(&iso.to_wire());
        assert_eq!(back.position, iso.position);
        assert!(back.rotation.angle_to(&r) < 1e-12);
        let p = iso.to_wire();
        let q = r.quaternion();
        assert_eq!(p.orientation, [q.w, q.i, q.j, q.k]);
    }
}
