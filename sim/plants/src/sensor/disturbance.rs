//! The smooth orientation-dependent error that eq. 4 of seed 000 (and eq. 15 of seed 001)
//! does not model: cable drag, mounting compliance, cross-talk. It is what is left for a
//! model-free method (seed 000's network, seed 003's DNN) to learn beyond the rigid-body
//! model.
//!
//! Model (ours, not from a paper): with `u` the unit gravity direction in the sensor frame,
//! each of the six axes reads `A · Σₖ cₖ φₖ(u)` over the eight lowest-order terms
//! `φ(u) = [uₓ, u_y, u_z, uₓu_y, u_yu_z, u_zuₓ, uₓ² − u_y², (3u_z² − 1)/2]`
//! (degree-1 and degree-2 harmonics), every one bounded by 1 on the unit sphere. The
//! coefficients are drawn once from the shape seed and scaled so that `Σₖ |cₖ| = 1`, hence the
//! error never exceeds the amplitude `A` in any orientation, and it is a polynomial in `u`,
//! so smooth: each |∂φₖ/∂u| ≤ 3, so a rotation by δ rad changes an axis by at most `3 A δ`.

use nalgebra::Vector3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use teleop_hw::SensorWrench;

use super::params::DisturbanceParams;

/// Number of basis functions.
const TERMS: usize = 8;

/// The disturbance of one physical sensor, its shape fixed at construction.
#[derive(Debug, Clone, PartialEq)]
pub struct Disturbance {
    /// Coefficients of each axis (fx, fy, fz, tx, ty, tz), amplitude included.
    coeffs: [[f64; TERMS]; 6],
}

impl Disturbance {
    /// Draws the shape from `p.shape_seed` and scales it to the amplitudes.
    pub fn new(p: &DisturbanceParams) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(p.shape_seed);
        let mut coeffs = [[0.0f64; TERMS]; 6];
        for (axis, row) in coeffs.iter_mut().enumerate() {
            for c in row.iter_mut() {
                *c = rng.gen_range(-1.0..=1.0);
            }
            let l1: f64 = row.iter().map(|c| c.abs()).sum();
            let amp = if axis < 3 {
                p.force_amplitude_n
            } else {
                p.torque_amplitude_nm
            };
            let scale = if l1 > 0.0 { amp / l1 } else { 0.0 };
            row.iter_mut().for_each(|c| *c *= scale);
        }
        Self { coeffs }
    }

    /// The basis φ(u) of the module doc.
    pub fn basis(u: &Vector3<f64>) -> [f64; TERMS] {
        let (x, y, z) = (u.x, u.y, u.z);
        [
            x,
            y,
            z,
            x * y,
            y * z,
            z * x,
            x * x - y * y,
            (3.0 * z * z - 1.0) / 2.0,
        ]
    }

    /// The error wrench (sensor frame) when gravity points along `gravity_s` in the sensor
    /// frame (normalised here; a zero vector gives `u = 0`).
    pub fn at(&self, gravity_s: &Vector3<f64>) -> SensorWrench {
        let n = gravity_s.norm();
        let u = if n > 1e-12 {
            gravity_s / n
        } else {
            Vector3::zeros()
        };
        let phi = Self::basis(&u);
        let axis = |i: usize| -> f64 { self.coeffs[i].iter().zip(&phi).map(|(c, p)| c * p).sum() };
        SensorWrench::new(
            Vector3::new(axis(0), axis(1), axis(2)),
            Vector3::new(axis(3), axis(4), axis(5)),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::UnitQuaternion;
    use proptest::prelude::*;

    fn params() -> DisturbanceParams {
        DisturbanceParams {
            force_amplitude_n: 0.25,
            torque_amplitude_nm: 0.005,
            shape_seed: 7,
        }
    }

    fn unit(v: [f64; 3]) -> Vector3<f64> {
        let v = Vector3::from(v);
        v / v.norm()
    }

    proptest! {
        #[test]
        fn bounded_by_the_amplitude(v in prop::array::uniform3(-1.0f64..1.0)) {
            prop_assume!(Vector3::from(v).norm() > 1e-3);
            let w = Disturbance::new(&params()).at(&(unit(v) * 9.81));
            prop_assert!(w.force.amax() <= 0.25 + 1e-12);
            prop_assert!(w.torque.amax() <= 0.005 + 1e-12);
        }

        #[test]
        fn smooth_in_the_orientation(
            v in prop::array::uniform3(-1.0f64..1.0),
            axis in prop::array::uniform3(-1.0f64..1.0),
            delta in 0.0f64..0.05,
        ) {
            prop_assume!(Vector3::from(v).norm() > 1e-3 && Vector3::from(axis).norm() > 1e-3);
            let d = Disturbance::new(&params());
            let u = unit(v);
            let r = UnitQuaternion::from_scaled_axis(unit(axis) * delta);
            let (a, b) = (d.at(&u), d.at(&(r * u)));
            prop_assert!((a.force - b.force).amax() <= 3.0 * 0.25 * delta + 1e-12);
            prop_assert!((a.torque - b.torque).amax() <= 3.0 * 0.005 * delta + 1e-12);
        }
    }

    #[test]
    fn depends_on_orientation_and_seed_and_vanishes_at_zero_amplitude() {
        let d = Disturbance::new(&params());
        let (a, b) = (d.at(&Vector3::z()), d.at(&Vector3::x()));
        assert!((a.force - b.force).norm() > 1e-4, "orientation matters");
        assert!(a.force.norm() > 0.0 && a.torque.norm() > 0.0);
        let other = Disturbance::new(&DisturbanceParams {
            shape_seed: 8,
            ..params()
        });
        assert_ne!(other, d);
        let zero = Disturbance::new(&DisturbanceParams {
            force_amplitude_n: 0.0,
            torque_amplitude_nm: 0.0,
            shape_seed: 7,
        });
        let w = zero.at(&Vector3::new(0.3, -0.2, 0.9));
        assert_eq!((w.force.norm(), w.torque.norm()), (0.0, 0.0));
    }

    #[test]
    fn basis_is_bounded_by_one_on_axes() {
        for u in [Vector3::x(), Vector3::y(), Vector3::z(), -Vector3::z()] {
            assert!(Disturbance::basis(&u).iter().all(|p| p.abs() <= 1.0));
        }
        assert_eq!(Disturbance::basis(&Vector3::z())[7], 1.0);
    }
}
