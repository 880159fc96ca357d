//! Frames as types, and the wrench that carries its frame.
//!
//! Conventions (ARCHITECTURE.md has the full table):
//! - [`SensorFrame`]: the force/torque sensor's own axes, origin at its measuring point.
//!   What a sensor reads before any compensation.
//! - [`RobotBase`]: the slave robot's base frame. Tool poses, the interaction wrench on
//!   the wire and every contact force of the simulated world are expressed here.
//! - [`DeviceBase`]: the haptic device's base frame on the master side. Handle poses and
//!   rendered forces are expressed here.
//!
//! A wrench changes frame in exactly one place: [`Wrench::in_base`], sensor → robot base.

use std::marker::PhantomData;

use nalgebra::{UnitQuaternion, Vector3};

/// A frame a vector can be expressed in.
pub trait Frame: Copy + std::fmt::Debug + PartialEq + Send + Sync + 'static {
    /// Its name, for reports and errors.
    const NAME: &'static str;
}

/// The force/torque sensor's frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SensorFrame;
impl Frame for SensorFrame {
    const NAME: &'static str = "sensor";
}

/// The slave robot's base frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RobotBase;
impl Frame for RobotBase {
    const NAME: &'static str = "robot base";
}

/// The haptic device's base frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DeviceBase;
impl Frame for DeviceBase {
    const NAME: &'static str = "device base";
}

/// Force (N) and torque (N·m) expressed in frame `F`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wrench<F: Frame> {
    /// Force (N).
    pub force: Vector3<f64>,
    /// Torque (N·m).
    pub torque: Vector3<f64>,
    frame: PhantomData<F>,
}

/// A wrench in the sensor frame: what a force/torque sensor reads.
pub type SensorWrench = Wrench<SensorFrame>;
/// A wrench in the robot base frame: what the feedback carries.
pub type BaseWrench = Wrench<RobotBase>;

impl<F: Frame> Wrench<F> {
    /// A wrench of `force` and `torque` in `F`.
    pub fn new(force: Vector3<f64>, torque: Vector3<f64>) -> Self {
        Self {
            force,
            torque,
            frame: PhantomData,
        }
    }

    /// The zero wrench.
    pub fn zero() -> Self {
        Self::new(Vector3::zeros(), Vector3::zeros())
    }

    /// The frame's name.
    pub fn frame(&self) -> &'static str {
        F::NAME
    }

    /// Whether every component is finite.
    pub fn is_finite(&self) -> bool {
        self.force
            .iter()
            .chain(self.torque.iter())
            .all(|v| v.is_finite())
    }
}

impl<F: Frame> std::ops::Sub for Wrench<F> {
    type Output = Wrench<F>;
    fn sub(self, rhs: Self) -> Self {
        Self::new(self.force - rhs.force, self.torque - rhs.torque)
    }
}

impl<F: Frame> std::ops::Add for Wrench<F> {
    type Output = Wrench<F>;
    fn add(self, rhs: Self) -> Self {
        Self::new(self.force + rhs.force, self.torque + rhs.torque)
    }
}

impl Wrench<SensorFrame> {
    /// The same wrench expressed in the robot base frame, given the sensor frame's
    /// orientation in the base frame `r_base_sensor` (`R_BS = R_BF R_FS`: the flange
    /// orientation times the sensor-in-flange calibration). Torque stays about the
    /// sensor's origin. This is the one sensor → base conversion of the product.
    pub fn in_base(&self, r_base_sensor: &UnitQuaternion<f64>) -> Wrench<RobotBase> {
        Wrench::new(r_base_sensor * self.force, r_base_sensor * self.torque)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn in_base_is_the_rotation_of_both_vectors(
            axis in prop::array::uniform3(-1.0f64..1.0),
            angle in -3.1f64..3.1,
            f in prop::array::uniform3(-50.0f64..50.0),
            t in prop::array::uniform3(-5.0f64..5.0),
        ) {
            let axis = Vector3::from(axis);
            prop_assume!(axis.norm() > 1e-3);
            let r = UnitQuaternion::from_scaled_axis(axis.normalize() * angle);
            let w = SensorWrench::new(Vector3::from(f), Vector3::from(t));
            let b = w.in_base(&r);
            // Compared as vectors: the matrix form of the same rotation.
            let m = r.to_rotation_matrix();
            prop_assert!((b.force - m * Vector3::from(f)).norm() < 1e-9);
            prop_assert!((b.torque - m * Vector3::from(t)).norm() < 1e-9);
            // Back with the inverse gives the reading again.
            let back = r.inverse() * b.force;
            prop_assert!((back - w.force).norm() < 1e-9);
        }
    }

    #[test]
    fn frames_name_themselves() {
        assert_eq!(SensorWrench::zero().frame(), "sensor");
        assert_eq!(BaseWrench::zero().frame(), "robot base");
    }
}
