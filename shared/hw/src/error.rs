//! Driver failures.

/// What kind of failure a driver reports; a site treats every kind as "no valid value"
/// and goes safe, the kind says why.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DeviceErrorKind {
    /// The device did not answer in time.
    Timeout,
    /// The device reports an internal fault (or a value that cannot be trusted).
    Fault,
    /// A command or reading lies outside what the device accepts or can measure.
    OutOfRange,
    /// The device has not been enabled (or was disabled).
    NotEnabled,
    /// The device is in emergency stop.
    EStopped,
}

impl DeviceErrorKind {
    /// A short name for reports.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Timeout => "timeout",
            Self::Fault => "fault",
            Self::OutOfRange => "out of range",
            Self::NotEnabled => "not enabled",
            Self::EStopped => "e-stopped",
        }
    }
}

impl std::fmt::Display for DeviceErrorKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// A driver call that failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{device}: {kind}: {reason}")]
pub struct DeviceError {
    /// Which device.
    pub device: String,
    /// What kind of failure.
    pub kind: DeviceErrorKind,
    /// What went wrong, in words.
    pub reason: String,
}

impl DeviceError {
    /// A failure of `device` of `kind`, for `reason`.
    pub fn new(
        device: impl Into<String>,
        kind: DeviceErrorKind,
        reason: impl Into<String>,
    ) -> Self {
        Self {
            device: device.into(),
            kind,
            reason: reason.into(),
        }
    }
}
