//! Seed 003's inertial-parameter identification (`teleop_identify::inertial`) on the
//! simulator's F/T sensor (`teleop_plants::sensor`): all sixteen parameters exactly from
//! noiseless motion, close from noisy quantised motion, and refusals that name what the
//! motion leaves undetermined.

use nalgebra::{UnitQuaternion, Vector3};
use teleop_identify::inertial::{
    identify, InertialConfig, InertialError, MotionSample, MotionState,
};
use teleop_plants::sensor::dynamics::zero;
use teleop_plants::sensor::{
    ForceTorqueSensor, FtModel, FtSensorConfig, ReadingInputs, SensorParams,
};
use teleop_shared::hw::SensorWrench;

/// A 1.2 kg tool with a full inertia tensor, installed turned by seed 000's d, on an
/// ideal sensor with offsets, under a tilted gravity.
fn cfg() -> FtSensorConfig {
    let mut c = FtSensorConfig {
        sensor: SensorParams::ideal(),
        ..FtSensorConfig::default()
    };
    c.tool.mass_kg = 1.2;
    c.tool.com_m = [0.004, -0.003, 0.065];
    c.tool.inertia_kg_m2 = [2.4e-3, 2.6e-3, 1.1e-3, 1e-4, -5e-5, 2e-5];
    c.sensor.force_offset_n = [1.3, -0.8, 2.1];
    c.sensor.torque_offset_nm = [0.02, -0.015, 0.004];
    c.gravity_m_s2 = [0.3, -0.2, -9.8];
    c
}

/// A rich, deterministic motion (not integrated: the model is instantaneous).
fn inputs(k: usize) -> ReadingInputs {
    let t = k as f64 * 0.1;
    let s = f64::sin;
    ReadingInputs {
        linear_acceleration: Vector3::new(
            2.0 * s(2.9 * t),
            1.5 * s(3.1 * t + 1.0),
            2.5 * s(2.1 * t + 2.0),
        ),
        angular_velocity: Vector3::new(
            1.5 * s(1.7 * t),
            1.2 * s(1.1 * t + 0.5),
            2.0 * s(0.8 * t + 0.3),
        ),
        angular_acceleration: Vector3::new(
            4.0 * s(2.3 * t + 1.0),
            3.0 * s(1.9 * t + 0.5),
            5.0 * s(1.3 * t),
        ),
        ..ReadingInputs::at_rest(UnitQuaternion::from_euler_angles(
            2.0 * s(0.9 * t),
            1.1 * s(0.6 * t + 1.0),
            2.5 * s(0.45 * t + 2.0),
        ))
    }
}

fn sample(m: &FtModel, inp: &ReadingInputs, w: SensorWrench) -> MotionSample {
    let state = MotionState {
        orientation: m.sensor_in_base(&inp.flange_rotation),
        angular_velocity: inp.angular_velocity,
        angular_acceleration: inp.angular_acceleration,
        linear_acceleration: inp.linear_acceleration,
    };
    MotionSample {
        state,
        force: w.force,
        torque: w.torque,
    }
}

fn config(c: &FtSensorConfig) -> InertialConfig {
    InertialConfig {
        gravity_base_m_s2: Vector3::from(c.gravity_m_s2),
        ..InertialConfig::default()
    }
}

#[test]
fn noiseless_motion_gives_all_sixteen_parameters_exactly() {
    let (c, m) = (cfg(), FtModel::new(&cfg()));
    let data: Vec<_> = (0..300)
        .map(|k| sample(&m, &inputs(k), m.noiseless(&inputs(k), &zero())))
        .collect();
    let model = identify(&data, &config(&c)).unwrap();
    assert!((model.mass_kg - 1.2).abs() < 1e-9, "{}", model.mass_kg);
    assert!((model.com_m() - Vector3::from(c.tool.com_m)).norm() < 1e-9);
    assert!((model.inertia_about_com() - c.tool.inertia()).abs().max() < 1e-9);
    assert!((model.force_offset_n - Vector3::from(c.sensor.force_offset_n)).norm() < 1e-9);
    assert!((model.torque_offset_nm - Vector3::from(c.sensor.torque_offset_nm)).norm() < 1e-9);
    for k in 1000..1050 {
        let (p, w) = (
            model.predict(&sample(&m, &inputs(k), zero()).state),
            m.noiseless(&inputs(k), &zero()),
        );
        assert!((p.force - w.force).norm() < 1e-9 && (p.torque - w.torque).norm() < 1e-9);
    }
}

#[test]
fn noisy_quantised_motion_gives_close_parameters() {
    let mut c = cfg();
    (c.sensor.force_noise_std_n, c.sensor.torque_noise_std_nm) = (0.05, 1e-3);
    (c.sensor.force_range_n, c.sensor.torque_range_nm) = (100.0, 5.0); // an F6D100-50
    let (m, mut sensor) = (FtModel::new(&c), ForceTorqueSensor::new(c.clone()).unwrap());
    let mut read = |k: usize| {
        sample(
            &m,
            &inputs(k),
            sensor.read(&inputs(k), k as u64 * 10_000_000),
        )
    };
    let data: Vec<_> = (0..3000).map(&mut read).collect();
    let model = identify(&data, &config(&c)).unwrap();
    assert!(
        (model.mass_kg / 1.2 - 1.0).abs() < 1e-3,
        "{}",
        model.mass_kg
    );
    assert!(
        (model.com_m() - Vector3::from(c.tool.com_m)).norm() < 2e-4,
        "{}",
        model.com_m()
    );
    let di = (model.inertia_about_com() - c.tool.inertia()).abs().max();
    let dc = (model.com_m() - Vector3::from(c.tool.com_m)).norm();
    println!(
        "mass {:.5} kg, COM error {dc:.2e} m, inertia error {di:.2e} kg·m²",
        model.mass_kg
    );
    assert!(di < 1e-4, "inertia error {di} kg·m²");
}

#[test]
fn still_poses_leave_the_inertia_undetermined_and_say_so() {
    let (c, m) = (cfg(), FtModel::new(&cfg()));
    let still = |k: usize| ReadingInputs::at_rest(inputs(k).flange_rotation);
    let data: Vec<_> = (0..50)
        .map(|k| sample(&m, &still(k), m.noiseless(&still(k), &zero())))
        .collect();
    let e = identify(&data, &config(&c)).unwrap_err();
    let msg = e.to_string();
    println!("{msg}");
    assert!(matches!(e, InertialError::RankDeficient { .. }), "{msg}");
    assert!(
        msg.contains("do not excite every inertia entry") && msg.contains("6 undetermined"),
        "{msg}"
    );
    for name in ["I.xx", "I.yy", "I.zz", "I.xy", "I.xz", "I.yz"] {
        assert!(msg.contains(&format!("{name} 1.00")), "{name}: {msg}");
    }
    assert!(!msg.contains("m·c.x") && !msg.contains("f_off"), "{msg}");
}

#[test]
fn one_apparent_gravity_leaves_the_mass_with_the_offsets() {
    let (c, m) = (cfg(), FtModel::new(&cfg()));
    let spin = |k: usize| ReadingInputs {
        flange_rotation: UnitQuaternion::identity(),
        linear_acceleration: Vector3::zeros(),
        ..inputs(k)
    };
    let data: Vec<_> = (0..50)
        .map(|k| sample(&m, &spin(k), m.noiseless(&spin(k), &zero())))
        .collect();
    let msg = identify(&data, &config(&c)).unwrap_err().to_string();
    println!("{msg}");
    assert!(
        msg.contains("apparent gravity") && msg.contains("m ") && msg.contains("f_off"),
        "{msg}"
    );
}

#[test]
fn short_and_non_finite_data_are_refused() {
    let (c, m) = (cfg(), FtModel::new(&cfg()));
    let mut data: Vec<_> = (0..10)
        .map(|k| sample(&m, &inputs(k), m.noiseless(&inputs(k), &zero())))
        .collect();
    assert_eq!(
        identify(&data[..2], &config(&c)),
        Err(InertialError::TooFew {
            found: 2,
            needed: 3
        })
    );
    data[7].state.angular_acceleration.z = f64::INFINITY;
    let e = identify(&data, &config(&c));
    assert_eq!(
        e,
        Err(InertialError::NonFinite {
            index: 7,
            what: "angular acceleration"
        })
    );
}
