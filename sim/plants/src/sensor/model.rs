//! The reading model as a pure function: the wrench the sensor reports, in the sensor frame,
//! given the flange orientation and motion and the interaction at the tool tip.
//!
//! Frames: base B (gravity `gravity_m_s2`), flange F (`R_BF` given by the robot), sensor S
//! with `R_FS = R_mis · Rz(−d)` (misalignment of [`SensorParams`], installation deviation d of
//! [`ToolParams`]), so `R_BS = R_BF R_FS`. The sensor origin is taken at the flange origin.
//!
//! Reading = (a) gravity + (b) inertia + (c) interaction ([`super::dynamics`]) + (d) offsets
//! with drift + (e) orientation-dependent disturbance ([`super::disturbance`]) + (f) noise,
//! then saturation and quantisation ([`super::digitise`]).

use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use teleop_hw::SensorWrench;

use super::config::FtSensorConfig;
use super::digitise::digitise;
use super::disturbance::Disturbance;
use super::dynamics::{add, gravity_wrench, inertial_wrench, interaction_wrench};
use super::params::SensorParams;
use super::tool::ToolParams;

/// The flange's state and the interaction at one instant. Vectors are in the base frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReadingInputs {
    /// Orientation of the flange in the base frame (`R_BF`).
    pub flange_rotation: UnitQuaternion<f64>,
    /// Linear acceleration of the sensor origin (m/s², base frame), without gravity.
    pub linear_acceleration: Vector3<f64>,
    /// Angular velocity of the flange (rad/s, base frame).
    pub angular_velocity: Vector3<f64>,
    /// Angular acceleration of the flange (rad/s², base frame).
    pub angular_acceleration: Vector3<f64>,
    /// Force the environment applies to the tool tip (N, base frame).
    pub contact_force: Vector3<f64>,
    /// Pure torque the environment applies at the tool tip (N·m, base frame).
    pub contact_torque: Vector3<f64>,
    /// Instrument translation `s = d₄ − d₄₀` along z_s (m; seed 001 eqs. 22–26); ignored
    /// when the tool has no instrument. Its own velocity and acceleration are neglected.
    pub instrument_translation_m: f64,
}

impl ReadingInputs {
    /// The flange held still at `flange_rotation`, nothing touching the tool.
    pub fn at_rest(flange_rotation: UnitQuaternion<f64>) -> Self {
        Self {
            flange_rotation,
            linear_acceleration: Vector3::zeros(),
            angular_velocity: Vector3::zeros(),
            angular_acceleration: Vector3::zeros(),
            contact_force: Vector3::zeros(),
            contact_torque: Vector3::zeros(),
            instrument_translation_m: 0.0,
        }
    }
}

/// The noiseless reading split into its physical causes (sensor frame), for tests and for
/// data sets that write the truth of each effect.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WrenchParts {
    /// (a) Tool gravity through the true centre of mass.
    pub gravity: SensorWrench,
    /// (b) Inertial wrench of the tool (Newton–Euler).
    pub inertial: SensorWrench,
    /// (c) Interaction wrench moved to the sensor origin.
    pub interaction: SensorWrench,
    /// (d) Offsets including their drift.
    pub offset: SensorWrench,
    /// (e) Orientation-dependent disturbance.
    pub disturbance: SensorWrench,
}

impl WrenchParts {
    /// (a) + (b) + (c): what a perfect rigid-body model of the tool would predict.
    pub fn rigid_body(&self) -> SensorWrench {
        add(&add(&self.gravity, &self.inertial), &self.interaction)
    }

    /// (a) + … + (e): the noiseless, unquantised reading.
    pub fn total(&self) -> SensorWrench {
        add(&add(&self.rigid_body(), &self.offset), &self.disturbance)
    }
}

/// A sensor with its tool, ready to evaluate: the configuration plus the quantities derived
/// from it once (rotations, inertia matrix, disturbance shape). Holds no state.
#[derive(Debug, Clone)]
pub struct FtModel {
    tool: ToolParams,
    sensor: SensorParams,
    gravity: Vector3<f64>,
    sensor_in_flange: UnitQuaternion<f64>,
    inertia: Matrix3<f64>,
    disturbance: Disturbance,
}

impl FtModel {
    /// Derives the model from a configuration (which the caller has checked).
    pub fn new(cfg: &FtSensorConfig) -> Self {
        let [r, p, y] = cfg.sensor.misalignment_rpy_rad;
        let mis = UnitQuaternion::from_euler_angles(r, p, y);
        Self {
            sensor_in_flange: mis * cfg.tool.deviation_rotation(),
            inertia: cfg.tool.inertia(),
            disturbance: Disturbance::new(&cfg.sensor.disturbance),
            gravity: Vector3::from(cfg.gravity_m_s2),
            tool: cfg.tool.clone(),
            sensor: cfg.sensor.clone(),
        }
    }

    /// The tool.
    pub fn tool(&self) -> &ToolParams {
        &self.tool
    }

    /// The sensor parameters.
    pub fn sensor(&self) -> &SensorParams {
        &self.sensor
    }

    /// Gravity in the base frame (m/s²).
    pub fn gravity(&self) -> Vector3<f64> {
        self.gravity
    }

    /// The true sensor frame in the flange frame, `R_FS = R_mis · Rz(−d)`: what an SVD
    /// calibration (seed 000 §III-C) must find.
    pub fn sensor_in_flange(&self) -> UnitQuaternion<f64> {
        self.sensor_in_flange
    }

    /// The sensor frame in the base frame, `R_BS = R_BF R_FS`.
    pub fn sensor_in_base(&self, flange_rotation: &UnitQuaternion<f64>) -> UnitQuaternion<f64> {
        flange_rotation * self.sensor_in_flange
    }

    /// Each effect (a)–(e) of the reading, `drift` being the current drift of the offsets.
    pub fn parts(&self, inp: &ReadingInputs, drift: &SensorWrench) -> WrenchParts {
        let r_bs = self.sensor_in_base(&inp.flange_rotation);
        let to_s = |v: &Vector3<f64>| r_bs.inverse_transform_vector(v);
        let g_s = to_s(&self.gravity);
        let s = inp.instrument_translation_m;
        let (com, tip, m) = (self.tool.com_at(s), self.tool.tip_at(s), self.tool.mass_kg);
        let (a, w, al) = (
            to_s(&inp.linear_acceleration),
            to_s(&inp.angular_velocity),
            to_s(&inp.angular_acceleration),
        );
        let offset = SensorWrench::new(
            Vector3::from(self.sensor.force_offset_n) + drift.force,
            Vector3::from(self.sensor.torque_offset_nm) + drift.torque,
        );
        WrenchParts {
            gravity: gravity_wrench(m, &com, &g_s),
            inertial: inertial_wrench(m, &com, &self.inertia, &a, &w, &al),
            interaction: interaction_wrench(
                &tip,
                &to_s(&inp.contact_force),
                &to_s(&inp.contact_torque),
            ),
            offset,
            disturbance: self.disturbance.at(&g_s),
        }
    }

    /// The noiseless, unquantised reading (a)–(e): the truth a data set records.
    pub fn noiseless(&self, inp: &ReadingInputs, drift: &SensorWrench) -> SensorWrench {
        self.parts(inp, drift).total()
    }

    /// The full reading, as a pure function: (a)–(e) plus the given noise sample (f), then
    /// saturated and quantised. Returns the reading and whether any axis saturated.
    pub fn reading(
        &self,
        inp: &ReadingInputs,
        drift: &SensorWrench,
        noise: &SensorWrench,
    ) -> (SensorWrench, bool) {
        digitise(&add(&self.noiseless(inp, drift), noise), &self.sensor)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sensor::dynamics::zero;
    use crate::sensor::eq4::{eq4_angles, eq4_force};
    use crate::sensor::tool::InstrumentParams;
    use proptest::prelude::*;

    fn ideal_cfg() -> FtSensorConfig {
        FtSensorConfig {
            sensor: SensorParams::ideal(),
            ..FtSensorConfig::default()
        }
    }

    fn rotation() -> impl Strategy<Value = UnitQuaternion<f64>> {
        prop::array::uniform4(-1.0f64..1.0)
            .prop_filter("non-degenerate", |q| {
                q.iter().map(|x| x * x).sum::<f64>() > 0.01
            })
            .prop_map(|[w, x, y, z]| {
                UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(w, x, y, z))
            })
    }

    proptest! {
        /// With no misalignment and no disturbance the model is seed 000 eq. 4 exactly:
        /// this pins down how the installation deviation d enters.
        #[test]
        fn static_force_is_seed000_eq4(q in rotation(), com in prop::array::uniform3(-0.1f64..0.1)) {
            let mut cfg = ideal_cfg();
            cfg.tool.com_m = com;
            cfg.sensor.force_offset_n = [0.6, 1.1, 2.0];
            let model = FtModel::new(&cfg);
            let f = model.noiseless(&ReadingInputs::at_rest(q), &zero()).force;
            let (t1, t2) = eq4_angles(&q, &model.gravity());
            let e = eq4_force(0.3434, 9.81, 1.401, [0.6, 1.1, 2.0], t1, t2);
            prop_assert!((f - e).norm() < 1e-9, "{f} vs {e}");
        }
    }

    #[test]
    fn misalignment_tilt_breaks_eq4() {
        let mut cfg = ideal_cfg();
        cfg.sensor.misalignment_rpy_rad = [0.03, 0.0, 0.0];
        let model = FtModel::new(&cfg);
        let q = UnitQuaternion::from_euler_angles(2.5, 0.3, 0.0);
        let f = model.noiseless(&ReadingInputs::at_rest(q), &zero()).force;
        let (t1, t2) = eq4_angles(&q, &model.gravity());
        let e = eq4_force(0.3434, 9.81, 1.401, [0.0; 3], t1, t2);
        assert!(
            (f - e).norm() > 0.05,
            "a 0.03 rad tilt moves ~0.1 N: {}",
            (f - e).norm()
        );
    }

    #[test]
    fn contact_at_the_tip_is_moved_to_the_sensor_origin() {
        let model = FtModel::new(&ideal_cfg());
        let q = UnitQuaternion::from_euler_angles(0.2, -0.4, 1.0);
        let rest = model.parts(&ReadingInputs::at_rest(q), &zero());
        let inp = ReadingInputs {
            contact_force: Vector3::new(0.0, 0.0, 0.5),
            ..ReadingInputs::at_rest(q)
        };
        let p = model.parts(&inp, &zero());
        let f_s = model
            .sensor_in_base(&q)
            .inverse_transform_vector(&inp.contact_force);
        assert!((p.interaction.force - f_s).norm() < 1e-15);
        let tip = Vector3::from(model.tool().tip_m);
        assert!((p.interaction.torque - tip.cross(&f_s)).norm() < 1e-15);
        assert_eq!(
            p.gravity, rest.gravity,
            "contact does not change the weight"
        );
    }

    #[test]
    fn instrument_translation_changes_the_weight_moment_only() {
        let mut cfg = ideal_cfg();
        cfg.tool.instrument = Some(InstrumentParams { mass_kg: 0.1 });
        let model = FtModel::new(&cfg);
        let q = UnitQuaternion::from_euler_angles(1.2, 0.0, 0.0);
        let a = model.parts(&ReadingInputs::at_rest(q), &zero());
        let inp = ReadingInputs {
            instrument_translation_m: 0.04,
            ..ReadingInputs::at_rest(q)
        };
        let b = model.parts(&inp, &zero());
        assert!((a.gravity.force - b.gravity.force).norm() < 1e-15);
        let dc = Vector3::z() * (0.1 / cfg.tool.mass_kg * 0.04);
        let expect = dc.cross(&a.gravity.force);
        assert!((b.gravity.torque - a.gravity.torque - expect).norm() < 1e-14);
        assert!(expect.norm() > 1e-3);
    }

    #[test]
    fn sensor_frame_composes_misalignment_then_deviation() {
        let mut cfg = ideal_cfg();
        cfg.sensor.misalignment_rpy_rad = [0.01, 0.02, 0.03];
        let model = FtModel::new(&cfg);
        let mis = UnitQuaternion::from_euler_angles(0.01, 0.02, 0.03);
        let dev = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), -1.401);
        assert!(model.sensor_in_flange().angle_to(&(mis * dev)) < 1e-12);
        let q = UnitQuaternion::from_euler_angles(0.5, 0.0, -0.2);
        assert!(model.sensor_in_base(&q).angle_to(&(q * mis * dev)) < 1e-12);
    }
}
