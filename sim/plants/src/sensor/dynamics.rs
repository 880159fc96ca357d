//! The rigid-body part of the reading: gravity, inertia (Newton–Euler) and the interaction
//! wrench, all in the sensor frame S, torques about the sensor origin S.
//!
//! Sign convention: the sensor reports the wrench the tool exerts on it. The tool (mass m,
//! centre of mass c = G − S, inertia I about G) is pushed by gravity `m g` at G, by the
//! environment `(f_e, τ_e)` at the tip p, and by the sensor `(f_st, τ_st)` at S. Newton and
//! Euler about G give
//!
//! - `m a_G = m g + f_e + f_st`,
//! - `I α + ω × (I ω) = τ_st − c × f_st + (p − c) × f_e + τ_e`   (moments taken about G),
//!
//! and the sensor reads `f = −f_st`, `τ = −τ_st`:
//!
//! - `f = m g + [−m a_G] + f_e`,
//! - `τ = c × m g + [−(I α + ω × (I ω) + c × m a_G)] + (p × f_e + τ_e)`,
//!
//! with `a_G = a_S + α × c + ω × (ω × c)` (rigid body). The three groups are (a) gravity,
//! (b) inertia, (c) interaction. Static, (a) is the seed 001 eq. 15 model: its sensor
//! reading `f_mes − f_off = −R(m g)` is the wrench on the tool side (`w_{4→3}`), the opposite
//! sign of ours, and its `d_GS = −c`. Seed 001 neglects (b) (eq. 12, `w_d ≈ 0`); seed 003
//! learns it.

use nalgebra::{Matrix3, Vector3};
use teleop_hw::SensorWrench;

/// (a) The tool's weight through its centre of mass: `f = m g`, `τ = c × m g` (seed 001
/// eq. 15 form, our sign), `g` being gravity in the sensor frame.
pub fn gravity_wrench(mass: f64, com: &Vector3<f64>, g_s: &Vector3<f64>) -> SensorWrench {
    let f = g_s * mass;
    SensorWrench::new(f, com.cross(&f))
}

/// Acceleration of the centre of mass from the sensor origin's: `a_G = a_S + α × c + ω × (ω × c)`.
pub fn com_acceleration(
    com: &Vector3<f64>,
    a_s: &Vector3<f64>,
    omega: &Vector3<f64>,
    alpha: &Vector3<f64>,
) -> Vector3<f64> {
    a_s + alpha.cross(com) + omega.cross(&omega.cross(com))
}

/// (b) The inertial (d'Alembert) wrench by Newton–Euler: `f = −m a_G`,
/// `τ = −(I α + ω × (I ω)) − c × m a_G` (module doc). `inertia` is about the centre of mass;
/// every vector is in the sensor frame; `a_s` is the acceleration of the sensor origin.
pub fn inertial_wrench(
    mass: f64,
    com: &Vector3<f64>,
    inertia: &Matrix3<f64>,
    a_s: &Vector3<f64>,
    omega: &Vector3<f64>,
    alpha: &Vector3<f64>,
) -> SensorWrench {
    let m_a_g = com_acceleration(com, a_s, omega, alpha) * mass;
    let euler = inertia * alpha + omega.cross(&(inertia * omega));
    SensorWrench::new(-m_a_g, -euler - com.cross(&m_a_g))
}

/// (c) The interaction wrench `(f_e, τ_e)` applied at the tip `p`, moved to the sensor
/// origin: `f = f_e`, `τ = p × f_e + τ_e` (sensor frame).
pub fn interaction_wrench(
    tip: &Vector3<f64>,
    f_e: &Vector3<f64>,
    tau_e: &Vector3<f64>,
) -> SensorWrench {
    SensorWrench::new(*f_e, tip.cross(f_e) + tau_e)
}

/// Inertia about the sensor origin by the parallel-axis theorem:
/// `I_S = I_G + m (|c|² E − c cᵀ)`.
pub fn inertia_about_origin(mass: f64, com: &Vector3<f64>, inertia: &Matrix3<f64>) -> Matrix3<f64> {
    inertia + (Matrix3::identity() * com.norm_squared() - com * com.transpose()) * mass
}

/// Component-wise sum of two wrenches.
pub fn add(a: &SensorWrench, b: &SensorWrench) -> SensorWrench {
    SensorWrench::new(a.force + b.force, a.torque + b.torque)
}

/// The zero wrench.
pub fn zero() -> SensorWrench {
    SensorWrench::new(Vector3::zeros(), Vector3::zeros())
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn v3() -> impl Strategy<Value = Vector3<f64>> {
        prop::array::uniform3(-2.0f64..2.0).prop_map(Vector3::from)
    }

    fn inertia() -> Matrix3<f64> {
        Matrix3::new(2e-3, 1e-4, -2e-4, 1e-4, 3e-3, 5e-5, -2e-4, 5e-5, 1.5e-3)
    }

    proptest! {
        /// The COM form equals the form about the sensor origin,
        /// `τ = −(I_S α + ω × (I_S ω) + m c × a_S)`: a check of the derivation.
        #[test]
        fn newton_euler_about_com_equals_about_origin(
            c in v3(), a in v3(), w in v3(), al in v3()
        ) {
            let (m, c) = (0.4, c * 0.05);
            let i = inertia();
            let got = inertial_wrench(m, &c, &i, &a, &w, &al);
            let i_s = inertia_about_origin(m, &c, &i);
            let expect = -(i_s * al + w.cross(&(i_s * w)) + c.cross(&a) * m);
            prop_assert!((got.torque - expect).norm() < 1e-12, "{} vs {}", got.torque, expect);
        }
    }

    #[test]
    fn constant_spin_about_an_axis_through_the_com_adds_nothing() {
        let (m, c) = (0.35, Vector3::new(0.01, -0.02, 0.05));
        let i = Matrix3::identity() * 1.2e-3; // symmetric (isotropic) inertia
        let w = Vector3::new(1.5, -2.0, 3.0);
        // The COM stays still, so the sensor origin turns round it: a_S = −ω × (ω × c).
        let a_s = -w.cross(&w.cross(&c));
        let r = inertial_wrench(m, &c, &i, &a_s, &w, &Vector3::zeros());
        assert!(r.force.norm() < 1e-12, "{}", r.force);
        assert!(r.torque.norm() < 1e-12, "{}", r.torque);
        // Spinning about an axis through S instead pulls outwards: f = −m ω × (ω × c).
        let r = inertial_wrench(m, &c, &i, &Vector3::zeros(), &w, &Vector3::zeros());
        let outward = -w.cross(&w.cross(&c)) * m;
        assert!((r.force - outward).norm() < 1e-12);
        assert!(
            r.force.dot(&c) > 0.0,
            "centrifugal load points away from the axis"
        );
    }

    #[test]
    fn linear_acceleration_adds_minus_m_a() {
        let (m, c) = (0.3434, Vector3::new(0.0, 0.0, 0.04));
        let a = Vector3::new(0.5, -1.0, 2.0);
        let z = Vector3::zeros();
        let r = inertial_wrench(m, &c, &inertia(), &a, &z, &z);
        assert!((r.force + a * m).norm() < 1e-15);
        assert!((r.torque + c.cross(&(a * m))).norm() < 1e-15);
    }

    #[test]
    fn gravity_and_interaction_moments() {
        let g = Vector3::new(0.0, 0.0, -9.81);
        let w = gravity_wrench(0.373, &Vector3::new(0.1, 0.0, 0.0), &g);
        assert!((w.torque - Vector3::new(0.0, 0.373 * 9.81 * 0.1, 0.0)).norm() < 1e-12);
        let t = interaction_wrench(&Vector3::new(0.0, 0.0, 0.2), &Vector3::x(), &Vector3::z());
        assert_eq!(t.force, Vector3::x());
        assert!((t.torque - Vector3::new(0.0, 0.2, 1.0)).norm() < 1e-15);
    }
}
