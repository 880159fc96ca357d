//! The sensor's output stage: saturation at the range, then quantisation to whole counts.
//!
//! Per axis: `counts = round(clamp(v, −R, R) / q)`, limited to `±floor(R / q)`, output
//! `counts · q`, so every output is a whole number of counts and never exceeds the range,
//! even when the range is not a multiple of the resolution. A resolution of 0 leaves the
//! value continuous (only clipped).

use nalgebra::Vector3;
use teleop_hw::SensorWrench;

use super::params::SensorParams;

/// One axis: `(output, saturated)` for the value `v`, resolution `q` and range `range`.
pub fn quantise_axis(v: f64, q: f64, range: f64) -> (f64, bool) {
    let saturated = v.abs() > range;
    let clipped = v.clamp(-range, range);
    if q <= 0.0 {
        return (clipped, saturated);
    }
    let max_counts = (range / q + 1e-9).floor();
    let counts = (clipped / q).round().clamp(-max_counts, max_counts);
    (counts * q, saturated)
}

fn vector(v: &Vector3<f64>, q: f64, range: f64, sat: &mut bool) -> Vector3<f64> {
    v.map(|x| {
        let (y, s) = quantise_axis(x, q, range);
        *sat |= s;
        y
    })
}

/// The wrench as the sensor outputs it, and whether any axis saturated.
pub fn digitise(w: &SensorWrench, p: &SensorParams) -> (SensorWrench, bool) {
    let mut sat = false;
    let force = vector(&w.force, p.force_resolution_n, p.force_range_n, &mut sat);
    let torque = vector(
        &w.torque,
        p.torque_resolution_nm,
        p.torque_range_nm,
        &mut sat,
    );
    (SensorWrench::new(force, torque), sat)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn outputs_are_whole_counts_within_range(v in -50.0f64..50.0) {
            let q = 1.0 / 512.0;
            let (y, sat) = quantise_axis(v, q, 36.0);
            prop_assert_eq!((y / q).fract(), 0.0);
            prop_assert!(y.abs() <= 36.0);
            prop_assert_eq!(sat, v.abs() > 36.0);
            if !sat {
                prop_assert!((y - v).abs() <= q / 2.0 + 1e-12);
            }
        }
    }

    #[test]
    fn range_not_a_multiple_of_the_resolution_stays_inside() {
        let (y, sat) = quantise_axis(1.0, 0.3, 0.7);
        assert!(sat);
        assert!((y - 0.6).abs() < 1e-12, "{y}");
        assert_eq!(quantise_axis(0.123, 0.0, 1.0), (0.123, false));
    }

    #[test]
    fn digitise_clips_each_axis_at_its_range() {
        let p = SensorParams::default();
        let w = SensorWrench::new(
            Vector3::new(100.0, -40.0, 1.0),
            Vector3::new(0.0, 0.7, -0.2),
        );
        let (d, sat) = digitise(&w, &p);
        assert!(sat);
        assert_eq!(d.force.x, 36.0);
        assert_eq!(d.force.y, -36.0);
        assert_eq!(d.force.z, 1.0);
        assert!((d.torque.y - 0.5).abs() < 1e-12);
        let (_, sat) = digitise(&SensorWrench::new(w.force * 0.1, w.torque * 0.1), &p);
        assert!(!sat);
    }
}
