//! The stateful simulated sensor (offset drift and noise, reproducible from a seed) and its
//! adapter to the hardware-seam trait [`WrenchSensor`].

use nalgebra::Vector3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use teleop_hw::{DeviceError, SensedWrench, SensorWrench, WrenchSensor};

use super::config::FtSensorConfig;
use super::drift::OffsetDrift;
use super::model::{FtModel, ReadingInputs, WrenchParts};

/// The `ChaCha8Rng` stream the measurement noise draws from.
pub const NOISE_STREAM: u64 = 2;

/// A simulated six-axis force/torque sensor with its tool. Time is passed in; the drift
/// advances in fixed sub-steps on its own random stream, the noise is drawn per reading from
/// another, so the same seed and the same calls give the same readings.
#[derive(Debug, Clone)]
pub struct ForceTorqueSensor {
    cfg: FtSensorConfig,
    model: FtModel,
    drift: OffsetDrift,
    noise_rng: ChaCha8Rng,
    saturated: bool,
}

impl ForceTorqueSensor {
    /// A sensor from a configuration; refuses an invalid one, naming the field.
    pub fn new(cfg: FtSensorConfig) -> Result<Self, (&'static str, String)> {
        cfg.check()?;
        let mut noise_rng = ChaCha8Rng::seed_from_u64(cfg.seed);
        noise_rng.set_stream(NOISE_STREAM);
        Ok(Self {
            model: FtModel::new(&cfg),
            drift: OffsetDrift::new(&cfg.sensor.drift, cfg.seed),
            noise_rng,
            saturated: false,
            cfg,
        })
    }

    /// The configuration: the true parameters (write it as JSON beside a data set).
    pub fn config(&self) -> &FtSensorConfig {
        &self.cfg
    }

    /// The pure model behind the sensor.
    pub fn model(&self) -> &FtModel {
        &self.model
    }

    /// The current drift of the offsets (sensor frame).
    pub fn drift(&self) -> SensorWrench {
        self.drift.value()
    }

    /// Whether the last [`ForceTorqueSensor::read`] saturated on any axis.
    pub fn saturated(&self) -> bool {
        self.saturated
    }

    /// The reading at `now_ns` (sensor frame): drift advanced to `now_ns`, one noise sample
    /// drawn, then saturation and quantisation.
    pub fn read(&mut self, inputs: &ReadingInputs, now_ns: u64) -> SensorWrench {
        self.drift.advance(now_ns);
        let noise = self.draw_noise();
        let (w, sat) = self.model.reading(inputs, &self.drift.value(), &noise);
        self.saturated = sat;
        w
    }

    /// The truth at `now_ns`: effects (a)–(e) with the drift at `now_ns`, without noise,
    /// saturation or quantisation. Does not touch the noise stream.
    pub fn read_noiseless(&mut self, inputs: &ReadingInputs, now_ns: u64) -> SensorWrench {
        self.parts(inputs, now_ns).total()
    }

    /// Each effect (a)–(e) at `now_ns` (drift advanced); does not touch the noise stream.
    pub fn parts(&mut self, inputs: &ReadingInputs, now_ns: u64) -> WrenchParts {
        self.drift.advance(now_ns);
        self.model.parts(inputs, &self.drift.value())
    }

    /// One white Gaussian noise sample, six draws whatever the standard deviations.
    fn draw_noise(&mut self) -> SensorWrench {
        let s = &self.cfg.sensor;
        let mut n = || -> f64 { StandardNormal.sample(&mut self.noise_rng) };
        let f = Vector3::new(n(), n(), n());
        let t = Vector3::new(n(), n(), n());
        SensorWrench::new(f * s.force_noise_std_n, t * s.torque_noise_std_nm)
    }
}

/// Where a mounted sensor learns the flange's state: the robot plant it is mounted on.
pub trait FlangeMotion {
    /// The flange orientation and motion, and the tool-tip interaction, at `now_ns`.
    fn motion(&mut self, now_ns: u64) -> ReadingInputs;
}

impl<F: FnMut(u64) -> ReadingInputs> FlangeMotion for F {
    fn motion(&mut self, now_ns: u64) -> ReadingInputs {
        self(now_ns)
    }
}

/// A sensor mounted on something that moves it: implements [`WrenchSensor`], so the slave
/// reads it exactly as it would read a real driver. It returns the raw reading in the
/// sensor frame (offsets, tool weight and all); compensation and the rotation to the base
/// frame are the slave's job.
#[derive(Debug, Clone)]
pub struct MountedSensor<M> {
    /// The sensor.
    pub sensor: ForceTorqueSensor,
    /// The source of the flange's state.
    pub motion: M,
}

impl<M: FlangeMotion> MountedSensor<M> {
    /// Mounts `sensor` on `motion`.
    pub fn new(sensor: ForceTorqueSensor, motion: M) -> Self {
        Self { sensor, motion }
    }
}

impl<M: FlangeMotion> WrenchSensor for MountedSensor<M> {
    fn read_wrench(&mut self, now_ns: u64) -> Result<SensedWrench, DeviceError> {
        let inputs = self.motion.motion(now_ns);
        Ok(SensedWrench::Sensor(self.sensor.read(&inputs, now_ns)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sensor::params::SensorParams;
    use nalgebra::{Quaternion, UnitQuaternion};
    use proptest::prelude::*;

    const MS: u64 = 1_000_000;

    /// No motion, no contact, no noise, no offset, no disturbance; misaligned and deviated.
    fn ideal() -> ForceTorqueSensor {
        let mut cfg = FtSensorConfig {
            sensor: SensorParams::ideal(),
            ..FtSensorConfig::default()
        };
        cfg.sensor.misalignment_rpy_rad = [0.02, -0.03, 0.1];
        ForceTorqueSensor::new(cfg).unwrap()
    }

    fn rotation() -> impl Strategy<Value = UnitQuaternion<f64>> {
        prop::array::uniform4(-1.0f64..1.0)
            .prop_filter("non-degenerate", |q| {
                q.iter().map(|x| x * x).sum::<f64>() > 0.01
            })
            .prop_map(|[w, x, y, z]| UnitQuaternion::from_quaternion(Quaternion::new(w, x, y, z)))
    }

    proptest! {
        #[test]
        fn static_tool_reads_its_weight_in_every_orientation(q in rotation()) {
            let mut s = ideal();
            let w = s.read_noiseless(&ReadingInputs::at_rest(q), 0);
            let m = s.config().tool.mass_kg;
            prop_assert!((w.force.norm() - m * 9.81).abs() < 1e-12);
            let f_base = s.model().sensor_in_base(&q) * w.force;
            prop_assert!((f_base - Vector3::new(0.0, 0.0, -m * 9.81)).norm() < 1e-12, "{}", f_base);
            let c = Vector3::from(s.config().tool.com_m);
            prop_assert!((w.torque - c.cross(&w.force)).norm() < 1e-14);
        }
    }

    #[test]
    fn constant_spin_about_the_com_axis_adds_no_force() {
        let mut s = ideal();
        let q = UnitQuaternion::from_euler_angles(0.3, -0.7, 1.1);
        let rest = s.read_noiseless(&ReadingInputs::at_rest(q), 0);
        // Spin about the tool axis through the COM, whose principal moments are equal
        // across it: the COM stays, the sensor origin turns round it.
        let r_bs = s.model().sensor_in_base(&q);
        let c_b = r_bs * s.model().tool().com_at(0.0);
        let w_b = r_bs * Vector3::z() * 4.0;
        let inp = ReadingInputs {
            angular_velocity: w_b,
            linear_acceleration: -w_b.cross(&w_b.cross(&c_b)),
            ..ReadingInputs::at_rest(q)
        };
        let spin = s.read_noiseless(&inp, 0);
        assert!((spin.force - rest.force).norm() < 1e-12);
        assert!((spin.torque - rest.torque).norm() < 1e-12);
    }

    #[test]
    fn linear_acceleration_adds_minus_m_a() {
        // The sensor pushes the tool to accelerate it, so the tool pushes back by −m a:
        // accelerating upwards makes the tool read heavier.
        let mut s = ideal();
        let q = UnitQuaternion::from_euler_angles(0.9, 0.2, -0.4);
        let rest = s.read_noiseless(&ReadingInputs::at_rest(q), 0);
        let a_b = Vector3::new(0.0, 0.0, 2.0);
        let inp = ReadingInputs {
            linear_acceleration: a_b,
            ..ReadingInputs::at_rest(q)
        };
        let acc = s.read_noiseless(&inp, 0);
        let m = s.config().tool.mass_kg;
        let a_s = s.model().sensor_in_base(&q).inverse_transform_vector(&a_b);
        assert!((acc.force - rest.force + a_s * m).norm() < 1e-12);
        assert!(acc.force.norm() > rest.force.norm(), "heavier going up");
    }

    #[test]
    fn offsets_add_exactly() {
        let mut base = ideal();
        let mut cfg = base.config().clone();
        cfg.sensor.force_offset_n = [0.6, 1.1, 2.0];
        cfg.sensor.torque_offset_nm = [-0.111, 0.0241, 0.0041];
        let mut off = ForceTorqueSensor::new(cfg).unwrap();
        let inp = ReadingInputs::at_rest(UnitQuaternion::from_euler_angles(0.4, 0.5, 0.6));
        let (a, b) = (base.read_noiseless(&inp, 0), off.read_noiseless(&inp, 0));
        assert!((b.force - a.force - Vector3::new(0.6, 1.1, 2.0)).norm() < 1e-14);
        assert!((b.torque - a.torque - Vector3::new(-0.111, 0.0241, 0.0041)).norm() < 1e-15);
        assert_eq!(off.parts(&inp, 0).offset.force, Vector3::new(0.6, 1.1, 2.0));
    }

    #[test]
    fn readings_are_whole_counts_and_saturate_at_the_range() {
        let mut s = ForceTorqueSensor::new(FtSensorConfig::default()).unwrap();
        let q = UnitQuaternion::from_euler_angles(0.1, 0.2, 0.3);
        let (qf, qt) = (1.0 / 512.0, 1.0 / 40000.0);
        for k in 0..50 {
            let w = s.read(&ReadingInputs::at_rest(q), k * 10 * MS);
            assert!(
                w.force.iter().all(|f| (f / qf).fract() == 0.0),
                "{}",
                w.force
            );
            assert!(w
                .torque
                .iter()
                .all(|t| ((t / qt) - (t / qt).round()).abs() < 1e-9));
            assert!(!s.saturated());
        }
        let push = ReadingInputs {
            contact_force: Vector3::new(100.0, -100.0, 100.0),
            ..ReadingInputs::at_rest(q)
        };
        let w = s.read(&push, 600 * MS);
        assert!(s.saturated());
        assert!(w.force.amax() <= 36.0 && w.torque.amax() <= 0.5 + 1e-12);
        assert!(w.force.iter().any(|f| f.abs() == 36.0), "{}", w.force);
        assert!(
            w.torque.iter().any(|t| (t.abs() - 0.5).abs() < 1e-12),
            "{}",
            w.torque
        );
    }

    fn sequence(seed: u64) -> Vec<SensorWrench> {
        let cfg = FtSensorConfig {
            seed,
            ..FtSensorConfig::default()
        };
        let mut s = ForceTorqueSensor::new(cfg).unwrap();
        let q = UnitQuaternion::from_euler_angles(0.7, -0.2, 0.0);
        (0..200)
            .map(|k| s.read(&ReadingInputs::at_rest(q), k * 10 * MS))
            .collect()
    }

    #[test]
    fn same_seed_same_readings_other_seed_different() {
        let (a, b, c) = (sequence(5), sequence(5), sequence(6));
        assert_eq!(a, b);
        assert_ne!(a, c);
        assert!(
            a.windows(2).any(|w| w[0] != w[1]),
            "noise varies sample to sample"
        );
    }

    #[test]
    fn noiseless_truth_does_not_disturb_the_noise_stream() {
        let cfg = FtSensorConfig::default();
        let (mut a, mut b) = (
            ForceTorqueSensor::new(cfg.clone()).unwrap(),
            ForceTorqueSensor::new(cfg).unwrap(),
        );
        let inp = ReadingInputs::at_rest(UnitQuaternion::identity());
        for k in 0..20 {
            let t = k * 10 * MS;
            let truth = b.read_noiseless(&inp, t);
            let (ra, rb) = (a.read(&inp, t), b.read(&inp, t));
            assert_eq!(ra, rb);
            assert!(
                (rb.force - truth.force).amax() < 0.03,
                "noise + quantisation only"
            );
        }
    }

    #[test]
    fn offset_drift_moves_slowly() {
        let mut s = ForceTorqueSensor::new(FtSensorConfig::default()).unwrap();
        let inp = ReadingInputs::at_rest(UnitQuaternion::identity());
        s.read(&inp, 0);
        let t0 = 300_000 * MS;
        let before = s.parts(&inp, t0).offset;
        let after = s.parts(&inp, t0 + 1000 * MS).offset;
        assert!((after.force - before.force).amax() < 0.05);
        assert!((after.torque - before.torque).amax() < 1e-3);
        assert!(
            (before.force - Vector3::new(0.6, 1.1, 2.0)).amax() > 1e-3,
            "it drifted"
        );
    }

    #[test]
    fn mounted_sensor_reads_through_the_trait() {
        let q = UnitQuaternion::from_euler_angles(std::f64::consts::PI, 0.0, 0.0);
        let sensor = ideal();
        let r_bs = sensor.model().sensor_in_base(&q);
        let mut mounted = MountedSensor::new(sensor, move |_now| ReadingInputs::at_rest(q));
        let dev: &mut dyn WrenchSensor = &mut mounted;
        let w = dev.read_wrench(10 * MS).unwrap().sensor().unwrap();
        let m = 0.3434;
        // The weight, pulling along −z of the base, seen in the sensor frame (as a vector).
        let expected = r_bs.inverse() * Vector3::new(0.0, 0.0, -m * 9.81);
        assert!(
            (w.force - expected).norm() < 0.01,
            "{} vs {expected}",
            w.force
        );
        assert!(w.force.z > 3.0, "tool axis down: the weight loads +z_s");
    }

    #[test]
    fn invalid_config_is_refused_with_the_field() {
        let mut cfg = FtSensorConfig::default();
        cfg.sensor.force_resolution_n = -1.0;
        assert_eq!(
            ForceTorqueSensor::new(cfg).unwrap_err().0,
            "force_resolution_n"
        );
    }
}
