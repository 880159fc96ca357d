//! Haptic device models (Sigma.7, Phantom Omni) behind the `hw` handle and force traits.
//!
//! Contract:
//! - A [`HapticDevice`] is a plain struct parameterised by a [`DeviceSpec`] (the
//!   manufacturer's published figures; presets [`DeviceSpec::sigma7`] and
//!   [`DeviceSpec::phantom_omni`], each figure cited in [`spec`]).
//! - Time is always passed in. Every call advances the physics to the given time in
//!   fixed sub-steps ([`crate::integrate::Stepper`]), so the same calls give the same
//!   results on any clock.
//! - The handle moves under the forces on it: the rendered force (the last command,
//!   latched at the device's servo rate and saturated to its force limit, which folds
//!   back from the peak to the continuous rating under a thermal rule), the operator's
//!   hand ([`HandLoad`]), viscous and smoothly regularised Coulomb friction, and the
//!   workspace end-stops, which push the handle back and never pull it.
//! - Readings ([`teleop_hw::HandleSensor`]) are quantised to the encoder
//!   resolutions; `engaged` is the foot pedal, `operator_present` the operator's hand, both
//!   set through [`DeviceInputs`] by whoever plays the operator.
//! - [`teleop_hw::ForceActuator::apply_force`] refuses non-finite forces with a
//!   `DeviceError` and leaves the device untouched.
//! - Frame (all devices): origin at the workspace centre, x towards the operator, y to the
//!   right, z up.

pub mod device;
pub mod limits;
pub mod spec;
pub mod wrist;

#[cfg(test)]
mod tests;

pub use device::{DeviceInputs, HandLoad, HapticDevice, Kinematics};
pub use limits::{Thermal, Workspace};
pub use spec::{DeviceModel, DeviceSpec};
