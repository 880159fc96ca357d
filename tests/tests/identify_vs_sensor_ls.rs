//! Seed 001's two-step least-squares identification (`teleop_identify::ls`) on the
//! simulator's F/T sensor (`teleop_plants::sensor`): every parameter exactly from
//! noiseless poses, close from noisy quantised ones, and refusals that name what the poses
//! leave undetermined.

use nalgebra::{UnitQuaternion, Vector3};
use teleop_identify::ls::{identify, LsConfig, LsError, LsModel, StaticSample};
use teleop_plants::sensor::dynamics::zero;
use teleop_plants::sensor::{ForceTorqueSensor, FtModel, FtSensorConfig, ReadingInputs};

/// Seed 001 §V-A's tool and offsets on an ideal sensor, gravity tilted by 3°.
fn cfg() -> FtSensorConfig {
    let tilt = 3f64.to_radians();
    let text = format!(
        r#"{{"tool": {{"mass_kg": 0.373, "com_m": [0.00144, -0.00442, -0.0422],
            "instrument": {{"mass_kg": 0.1}}}},
           "sensor": {{"force_offset_n": [0.64, 2.8, 1.28], "torque_offset_nm": [-0.111, 0.0241, 0.0041],
             "misalignment_rpy_rad": [0, 0, 0], "force_noise_std_n": 0, "torque_noise_std_nm": 0,
             "drift": {{"force_std_n": 0, "torque_std_nm": 0}},
             "disturbance": {{"force_amplitude_n": 0, "torque_amplitude_nm": 0}}}},
           "gravity_m_s2": [0, {}, {}]}}"#,
        -9.81 * tilt.sin(),
        -9.81 * tilt.cos()
    );
    serde_json::from_str(&text).unwrap()
}

fn flange(k: usize) -> UnitQuaternion<f64> {
    let t = k as f64;
    let (r, p) = (2.5 * (1.3 * t).sin(), 1.2 * (0.7 * t + 0.4).sin());
    UnitQuaternion::from_euler_angles(r, p, 3.0 * (0.37 * t).cos())
}

/// The noiseless reading (`sensor` None) or a noisy, quantised one at `k` seconds.
fn pose(
    m: &FtModel,
    sensor: Option<&mut ForceTorqueSensor>,
    q: UnitQuaternion<f64>,
    s: f64,
    k: usize,
) -> StaticSample {
    let inp = ReadingInputs {
        instrument_translation_m: s,
        ..ReadingInputs::at_rest(q)
    };
    let w = match sensor {
        Some(sensor) => sensor.read(&inp, k as u64 * 1_000_000_000),
        None => m.noiseless(&inp, &zero()),
    };
    StaticSample {
        orientation: m.sensor_in_base(&q),
        insertion_m: s,
        force: w.force,
        torque: w.torque,
    }
}

fn poses(m: &FtModel, ks: std::ops::Range<usize>, s: impl Fn(usize) -> f64) -> Vec<StaticSample> {
    ks.map(|k| pose(m, None, flange(k), s(k), k)).collect()
}

const M1: LsConfig = LsConfig {
    instrument_mass_kg: 0.1,
    gravity_norm_m_s2: 9.81,
    min_singular_ratio: 1e-3,
};

fn max_residual(model: &LsModel, data: &[StaticSample]) -> (f64, f64) {
    let norms = data
        .iter()
        .map(|s| model.compensate(s))
        .map(|w| (w.force.norm(), w.torque.norm()));
    norms.fold((0.0, 0.0), |(f, t), (a, b)| (a.max(f), b.max(t)))
}

#[test]
fn noiseless_poses_give_every_parameter_exactly() {
    let (c, m) = (cfg(), FtModel::new(&cfg()));
    let model = identify(&poses(&m, 0..37, |_| 0.0), &M1).unwrap();
    let v = Vector3::from;
    assert!((model.mass_kg - 0.373).abs() < 1e-9, "{}", model.mass_kg);
    assert!(
        (model.com_m - v(c.tool.com_m)).norm() < 1e-9,
        "{}",
        model.com_m
    );
    assert!((model.d_gs_at(0.0) - v([-0.00144, 0.00442, 0.0422])).norm() < 1e-9);
    assert!((model.force_offset_n - v(c.sensor.force_offset_n)).norm() < 1e-9);
    assert!((model.torque_offset_nm - v(c.sensor.torque_offset_nm)).norm() < 1e-9);
    assert!((model.gravity_base_m_s2() - v(c.gravity_m_s2)).norm() < 1e-9);
    let valid = poses(&m, 100..123, |k| 0.0035 * (k - 100) as f64);
    let (f, t) = max_residual(&model, &valid);
    assert!(
        f < 1e-9 && t < 1e-9,
        "eq. 25 with the insertion varying: {f} N, {t} N·m"
    );
    let without = LsModel {
        instrument_mass_kg: 0.0,
        ..model
    };
    assert!(
        max_residual(&without, &valid).1 > 1e-3,
        "the correction matters"
    );
}

#[test]
fn a_varying_identification_insertion_is_corrected_exactly() {
    let (c, m) = (cfg(), FtModel::new(&cfg()));
    let model = identify(&poses(&m, 0..20, |k| 0.02 * (k % 5) as f64), &M1).unwrap();
    assert!((model.reference_insertion_m - 0.04).abs() < 1e-12);
    assert!((model.com_at(0.0) - Vector3::from(c.tool.com_m)).norm() < 1e-9);
    assert!(model.torque_fit_rms_nm < 1e-10 && model.force_fit_rms_n < 1e-10);
}

#[test]
fn noisy_quantised_readings_give_close_parameters() {
    let mut c = cfg();
    (c.sensor.force_noise_std_n, c.sensor.torque_noise_std_nm) = (0.004, 5e-5);
    let (m, mut sensor) = (FtModel::new(&c), ForceTorqueSensor::new(c.clone()).unwrap());
    let mut read = |k: usize, s: f64| pose(&m, Some(&mut sensor), flange(k), s, k);
    let ident: Vec<_> = (0..37).map(|k| read(k, 0.0)).collect();
    let valid: Vec<_> = (100..123)
        .map(|k| read(k, 0.0035 * (k - 100) as f64))
        .collect();
    let model = identify(&ident, &M1).unwrap();
    assert!(
        (model.mass_kg / 0.373 - 1.0).abs() < 2e-3,
        "{}",
        model.mass_kg
    );
    assert!(
        (model.com_m - Vector3::from(c.tool.com_m)).norm() < 5e-4,
        "{}",
        model.com_m
    );
    let (f, t) = max_residual(&model, &valid);
    assert!(f < 0.03 && t < 5e-4, "{f} N, {t} N·m");
}

#[test]
fn orientations_about_one_axis_leave_the_weight_along_it_with_the_offset() {
    let m = FtModel::new(&cfg());
    let axis = Vector3::new(0.3, -0.5, 0.8).normalize();
    let turn = |k: usize| UnitQuaternion::from_scaled_axis(axis * (0.3 * k as f64)) * flange(3);
    let data: Vec<_> = (0..37).map(|k| pose(&m, None, turn(k), 0.0, k)).collect();
    let e = identify(&data, &M1).unwrap_err();
    let (
        msg,
        LsError::ForceRank {
            detail,
            singular_values,
        },
    ) = (e.to_string(), e)
    else {
        panic!()
    };
    println!("{msg}");
    assert!(
        detail.contains("37 orientations only turn about one base-frame axis"),
        "{msg}"
    );
    let named = |s: f64| format!("({:.3}, {:.3}, {:.3})", s * axis.x, s * axis.y, s * axis.z);
    assert!(
        detail.contains(&named(1.0)) || detail.contains(&named(-1.0)),
        "{msg}"
    );
    assert!(
        msg.contains("force offset along its normal") && msg.contains("w.z"),
        "{msg}"
    );
    assert!(singular_values[5] < 1e-10 * singular_values[0]);
}

#[test]
fn one_orientation_or_two_gravity_directions_are_refused_by_name() {
    let mut c = cfg();
    c.gravity_m_s2 = [0.0, 0.0, -9.81];
    let m = FtModel::new(&c);
    let same: Vec<_> = (0..5).map(|k| pose(&m, None, flange(1), 0.0, k)).collect();
    let e = identify(&same, &M1).unwrap_err().to_string();
    println!("{e}");
    assert!(
        e.contains("step 1") && e.contains("are all the same"),
        "{e}"
    );
    // Turns about the vertical do not change the gravity seen by the sensor.
    let yaw = |a: f64, k: usize| UnitQuaternion::from_axis_angle(&Vector3::z_axis(), a) * flange(k);
    let turns = [
        yaw(0.0, 1),
        yaw(0.7, 1),
        yaw(1.9, 1),
        yaw(0.0, 2),
        yaw(1.1, 2),
    ];
    let data: Vec<_> = turns.iter().map(|q| pose(&m, None, *q, 0.0, 0)).collect();
    let e = identify(&data, &M1).unwrap_err();
    assert!(matches!(e, LsError::TorqueRank { .. }), "{e}");
    let e = e.to_string();
    println!("{e}");
    assert!(
        e.contains("takes only two values") && e.contains("centre of mass along"),
        "{e}"
    );
}

#[test]
fn short_non_finite_and_inconsistent_inputs_are_refused() {
    let m = FtModel::new(&cfg());
    let mut data = poses(&m, 0..6, |_| 0.0);
    assert_eq!(
        identify(&data[..2], &M1),
        Err(LsError::TooFew {
            found: 2,
            needed: 3
        })
    );
    let heavy = LsConfig {
        instrument_mass_kg: 0.5,
        ..M1
    };
    assert!(matches!(
        identify(&data, &heavy),
        Err(LsError::InstrumentTooHeavy { .. })
    ));
    let bad = LsConfig {
        instrument_mass_kg: -0.1,
        ..M1
    };
    let e = identify(&data, &bad);
    assert!(matches!(
        e,
        Err(LsError::Config {
            field: "instrument_mass_kg",
            ..
        })
    ));
    data[4].torque.y = f64::NAN;
    assert_eq!(
        identify(&data, &M1),
        Err(LsError::NonFinite {
            index: 4,
            what: "torque"
        })
    );
}

#[test]
fn a_weightless_tool_is_refused() {
    let mut light = cfg();
    (light.tool.mass_kg, light.tool.instrument) = (1e-13, None);
    let data = poses(&FtModel::new(&light), 0..6, |_| 0.0);
    let e = identify(&data, &LsConfig::default()).unwrap_err();
    assert!(matches!(e, LsError::Weightless { .. }), "{e}");
}
