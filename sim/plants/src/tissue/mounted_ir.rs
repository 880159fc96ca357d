//! The IR distance sensor behind the hardware-seam trait: a sensor plus whatever tells it
//! the true distance to the tissue along its beam at a given time (the robot's pose and
//! the tissue's geometry), so that the slave reads it as it would read a real one.

use teleop_hw::{DeviceError, DeviceErrorKind, DistanceReading, DistanceSensor};

use super::ir_sensor::IrDistanceSensor;

/// An [`IrDistanceSensor`] with the geometry that gives its true distance at a time.
pub struct MountedIrSensor<F> {
    sensor: IrDistanceSensor,
    true_distance_m: F,
}

impl<F: FnMut(u64) -> f64> MountedIrSensor<F> {
    /// A sensor whose true distance at `now_ns` is `true_distance_m(now_ns)` (m).
    pub fn new(sensor: IrDistanceSensor, true_distance_m: F) -> Self {
        Self {
            sensor,
            true_distance_m,
        }
    }
}

impl<F: FnMut(u64) -> f64> DistanceSensor for MountedIrSensor<F> {
    fn read_distance(&mut self, now_ns: u64) -> Result<Option<DistanceReading>, DeviceError> {
        let d = (self.true_distance_m)(now_ns);
        if !d.is_finite() || d <= 0.0 {
            return Err(DeviceError::new(
                "IR distance sensor",
                DeviceErrorKind::OutOfRange,
                format!("no surface in front of the beam (true distance {d} m)"),
            ));
        }
        Ok(self.sensor.read(now_ns, d).map(|s| DistanceReading {
            time_ns: s.time_ns,
            distance_m: s.distance_m,
            raw: s.voltage_v,
        }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tissue::IrSensorConfig;

    #[test]
    fn reads_a_plane_at_its_distance_at_60_hz_through_the_trait() {
        let cfg = IrSensorConfig {
            noise_sd_v: 0.0,
            outlier_probability: 0.0,
            ..IrSensorConfig::default()
        };
        let mut s = MountedIrSensor::new(IrDistanceSensor::new(cfg, 1), |_| 0.07);
        let mut samples = Vec::new();
        for k in 0..=1000u64 {
            if let Some(r) = s.read_distance(k * 1_000_000).unwrap() {
                samples.push(r);
            }
        }
        assert_eq!(samples.len(), 61, "60 Hz over 1 s, both ends included");
        assert!(samples.iter().all(|r| (r.distance_m - 0.07).abs() < 1e-9));
        let mut none =
            MountedIrSensor::new(IrDistanceSensor::new(IrSensorConfig::default(), 1), |_| {
                -1.0
            });
        assert!(none.read_distance(0).is_err());
    }
}
