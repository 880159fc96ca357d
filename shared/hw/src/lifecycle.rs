//! The lifecycle every actuated device has: enable, fault, emergency stop.

use crate::DeviceError;

/// Where a device is in its lifecycle.
#[derive(Debug, Clone, PartialEq)]
pub enum DeviceState {
    /// Powered but not accepting commands.
    Disabled,
    /// Accepting commands.
    Enabled,
    /// Stopped by a fault it reports; needs `enable` again.
    Faulted(DeviceError),
    /// Stopped by an emergency stop; needs `enable` again.
    EStopped,
}

/// Enable / fault / e-stop of a device. A site enables its hardware before its first tick
/// and e-stops it when it ends; a command to a device that is not enabled fails with
/// [`crate::DeviceErrorKind::NotEnabled`] (or `EStopped`).
pub trait Lifecycle {
    /// Brings the device into [`DeviceState::Enabled`] at `now_ns`, clearing an e-stop.
    fn enable(&mut self, now_ns: u64) -> Result<(), DeviceError>;
    /// Stops at once at `now_ns`: a robot holds where it is, a haptic device renders no
    /// force. The device stays stopped until `enable`.
    fn estop(&mut self, now_ns: u64);
    /// The device's present state.
    fn state(&self) -> DeviceState;
}

impl<T: Lifecycle + ?Sized> Lifecycle for Box<T> {
    fn enable(&mut self, now_ns: u64) -> Result<(), DeviceError> {
        (**self).enable(now_ns)
    }
    fn estop(&mut self, now_ns: u64) {
        (**self).estop(now_ns)
    }
    fn state(&self) -> DeviceState {
        (**self).state()
    }
}

/// The bookkeeping half of [`Lifecycle`] that every driver needs: the present state, and
/// the refusal of a command while the device is not enabled.
#[derive(Debug, Clone, PartialEq)]
pub struct LifecycleLatch {
    state: DeviceState,
}

impl LifecycleLatch {
    /// A latch in `state`.
    pub fn new(state: DeviceState) -> Self {
        Self { state }
    }

    /// The present state.
    pub fn state(&self) -> DeviceState {
        self.state.clone()
    }

    /// Enabled from now on.
    pub fn enable(&mut self) {
        self.state = DeviceState::Enabled;
    }

    /// Stopped by an emergency stop.
    pub fn estop(&mut self) {
        self.state = DeviceState::EStopped;
    }

    /// Stopped by `fault`.
    pub fn fault(&mut self, fault: DeviceError) {
        self.state = DeviceState::Faulted(fault);
    }

    /// `Ok` when commands are accepted; otherwise the error a command to `device` gets.
    pub fn check(&self, device: &str) -> Result<(), DeviceError> {
        use crate::DeviceErrorKind as K;
        match &self.state {
            DeviceState::Enabled => Ok(()),
            DeviceState::Disabled => Err(DeviceError::new(device, K::NotEnabled, "not enabled")),
            DeviceState::EStopped => Err(DeviceError::new(device, K::EStopped, "emergency stop")),
            DeviceState::Faulted(e) => Err(DeviceError::new(
                device,
                e.kind,
                format!("faulted: {}", e.reason),
            )),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::DeviceErrorKind;

    #[test]
    fn commands_pass_only_while_enabled() {
        let mut l = LifecycleLatch::new(DeviceState::Disabled);
        assert_eq!(
            l.check("arm").unwrap_err().kind,
            DeviceErrorKind::NotEnabled
        );
        l.enable();
        assert_eq!(l.check("arm"), Ok(()));
        l.estop();
        assert_eq!(l.check("arm").unwrap_err().kind, DeviceErrorKind::EStopped);
        l.fault(DeviceError::new(
            "arm",
            DeviceErrorKind::Timeout,
            "no answer",
        ));
        let e = l.check("arm").unwrap_err();
        assert_eq!(
            (e.kind, e.reason.as_str()),
            (DeviceErrorKind::Timeout, "faulted: no answer")
        );
        l.enable();
        assert_eq!(l.state(), DeviceState::Enabled);
    }
}
