//! Unit tests of the seed 003 inertial-parameter identification, on motion whose wrenches
//! are the model's own (the simulator's sensor is used in
//! `tests/tests/identify_vs_sensor_inertial.rs`).
use super::*;

const G: [f64; 3] = [0.3, -0.2, -9.8];

/// A 1.2 kg tool with a full inertia tensor and offsets.
fn truth() -> InertialModel {
    let theta = SVector::<f64, PARAMETERS>::from_column_slice(&[
        1.2, 0.0048, -0.0036, 0.078, // m, h = m c
        7.5e-3, 7.6e-3, 1.1e-3, 1e-4, -5e-5, 2e-5, // I_S
        1.3, -0.8, 2.1, 0.02, -0.015, 0.004, // offsets
    ]);
    InertialModel::from_parameters(&theta, Vector3::from(G))
}

/// A rich, deterministic motion (not integrated: the model is instantaneous).
fn state(k: usize) -> MotionState {
    let t = k as f64 * 0.1;
    let s = f64::sin;
    MotionState {
        orientation: UnitQuaternion::from_euler_angles(
            2.0 * s(0.9 * t),
            1.1 * s(0.6 * t + 1.0),
            2.5 * s(0.45 * t + 2.0),
        ),
        angular_velocity: Vector3::new(1.5 * s(1.7 * t), 1.2 * s(1.1 * t + 0.5), 2.0 * s(0.8 * t)),
        angular_acceleration: Vector3::new(
            4.0 * s(2.3 * t),
            3.0 * s(1.9 * t + 0.5),
            5.0 * s(1.3 * t),
        ),
        linear_acceleration: Vector3::new(
            2.0 * s(2.9 * t),
            1.5 * s(3.1 * t + 1.0),
            2.5 * s(2.1 * t),
        ),
    }
}

fn sample(m: &InertialModel, state: MotionState) -> MotionSample {
    let w = m.predict(&state);
    MotionSample {
        state,
        force: w.force,
        torque: w.torque,
    }
}

fn config() -> InertialConfig {
    InertialConfig {
        gravity_base_m_s2: Vector3::from(G),
        ..InertialConfig::default()
    }
}

#[test]
fn the_models_own_motion_gives_all_sixteen_parameters_exactly() {
    let t = truth();
    let data: Vec<_> = (0..300).map(|k| sample(&t, state(k))).collect();
    let m = identify(&data, &config()).unwrap();
    let worst = (m.parameters() - t.parameters()).abs().max();
    assert!(worst < 1e-9, "{worst}");
    assert!((m.com_m() - Vector3::new(0.004, -0.003, 0.065)).norm() < 1e-9);
    let (p, w) = (m.predict(&state(1000)), t.predict(&state(1000)));
    assert!((p.force - w.force).norm() < 1e-9 && (p.torque - w.torque).norm() < 1e-9);
}

#[test]
fn still_poses_leave_the_inertia_undetermined_and_say_so() {
    let still = |k: usize| MotionState {
        angular_velocity: Vector3::zeros(),
        angular_acceleration: Vector3::zeros(),
        linear_acceleration: Vector3::zeros(),
        ..state(k)
    };
    let data: Vec<_> = (0..50).map(|k| sample(&truth(), still(k))).collect();
    let e = identify(&data, &config()).unwrap_err();
    let msg = e.to_string();
    assert!(matches!(e, InertialError::RankDeficient { .. }), "{msg}");
    assert!(msg.contains("6 undetermined"), "{msg}");
    for name in ["I.xx", "I.yy", "I.zz", "I.xy", "I.xz", "I.yz"] {
        assert!(msg.contains(&format!("{name} 1.00")), "{name}: {msg}");
    }
}

#[test]
fn few_and_non_finite_samples_are_refused() {
    let mut data: Vec<_> = (0..10).map(|k| sample(&truth(), state(k))).collect();
    assert_eq!(
        identify(&data[..2], &config()),
        Err(InertialError::TooFew {
            found: 2,
            needed: 3
        })
    );
    data[7].state.angular_acceleration.z = f64::INFINITY;
    assert_eq!(
        identify(&data, &config()),
        Err(InertialError::NonFinite {
            index: 7,
            what: "angular acceleration"
        })
    );
}
