//! The force/torque sensing capability. A reading says which frame it is in.

use crate::{BaseWrench, DeviceError, SensorWrench};

/// One reading of a wrench source, tagged with its frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SensedWrench {
    /// A force/torque sensor's raw reading, in its own frame, tool load included: it
    /// must go through the compensator (tool load removed, rotated into the base frame).
    Sensor(SensorWrench),
    /// A contact wrench already in the robot base frame (a robot's own external-force
    /// estimate, or an ideal simulated contact): used as it is, never rotated again.
    Base(BaseWrench),
}

/// Reads a force/torque sensor.
pub trait WrenchSensor {
    /// The wrench at `now_ns`, in the frame the variant names.
    fn read_wrench(&mut self, now_ns: u64) -> Result<SensedWrench, DeviceError>;
}

impl SensedWrench {
    /// The reading when it is a raw sensor-frame one.
    pub fn sensor(self) -> Option<SensorWrench> {
        match self {
            SensedWrench::Sensor(w) => Some(w),
            SensedWrench::Base(_) => None,
        }
    }

    /// The reading when it is already in the base frame.
    pub fn base(self) -> Option<BaseWrench> {
        match self {
            SensedWrench::Base(w) => Some(w),
            SensedWrench::Sensor(_) => None,
        }
    }

    /// The name of the frame the reading is in.
    pub fn frame(&self) -> &'static str {
        match self {
            SensedWrench::Sensor(w) => w.frame(),
            SensedWrench::Base(w) => w.frame(),
        }
    }

    /// Whether every component is finite.
    pub fn is_finite(&self) -> bool {
        match self {
            SensedWrench::Sensor(w) => w.is_finite(),
            SensedWrench::Base(w) => w.is_finite(),
        }
    }
}

impl<T: WrenchSensor + ?Sized> WrenchSensor for Box<T> {
    fn read_wrench(&mut self, now_ns: u64) -> Result<SensedWrench, DeviceError> {
        (**self).read_wrench(now_ns)
    }
}
