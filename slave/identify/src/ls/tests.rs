//! Unit tests of the seed 001 least-squares identification, on poses whose wrenches are
//! eq. 15's own (the simulator's sensor is used in `tests/tests/identify_vs_sensor_ls.rs`).
use super::*;

/// Seed 001 §V-A's tool and offsets: 0.373 kg, gravity tilted by 3°.
fn truth() -> LsModel {
    let tilt = 3f64.to_radians();
    let g = Vector3::new(0.0, -9.81 * tilt.sin(), -9.81 * tilt.cos());
    LsModel {
        force_offset_n: Vector3::new(0.64, 2.8, 1.28),
        torque_offset_nm: Vector3::new(-0.111, 0.0241, 0.0041),
        weight_base_n: g * 0.373,
        mass_kg: 0.373,
        com_m: Vector3::new(0.00144, -0.00442, -0.0422),
        reference_insertion_m: 0.0,
        instrument_mass_kg: 0.0,
        force_singular_values: Vec::new(),
        torque_singular_values: Vec::new(),
        force_fit_rms_n: 0.0,
        torque_fit_rms_nm: 0.0,
    }
}

fn orientation(k: usize) -> UnitQuaternion<f64> {
    let t = k as f64;
    let (r, p) = (2.5 * (1.3 * t).sin(), 1.2 * (0.7 * t + 0.4).sin());
    UnitQuaternion::from_euler_angles(r, p, 3.0 * (0.37 * t).cos())
}

fn pose(m: &LsModel, q: UnitQuaternion<f64>) -> StaticSample {
    let w = m.predict(&q, 0.0);
    StaticSample {
        orientation: q,
        insertion_m: 0.0,
        force: w.force,
        torque: w.torque,
    }
}

fn poses(m: &LsModel, n: usize) -> Vec<StaticSample> {
    (0..n).map(|k| pose(m, orientation(k))).collect()
}

#[test]
fn eq_15s_own_poses_give_every_parameter_exactly() {
    let t = truth();
    let m = identify(&poses(&t, 37), &LsConfig::default()).unwrap();
    assert!((m.mass_kg - 0.373).abs() < 1e-9, "{}", m.mass_kg);
    assert!((m.com_m - t.com_m).norm() < 1e-9, "{}", m.com_m);
    assert!((m.force_offset_n - t.force_offset_n).norm() < 1e-9);
    assert!((m.torque_offset_nm - t.torque_offset_nm).norm() < 1e-9);
    assert!((m.weight_base_n - t.weight_base_n).norm() < 1e-9);
    assert!(m.force_fit_rms_n < 1e-10 && m.torque_fit_rms_nm < 1e-10);
    let c = m.compensate(&pose(&t, orientation(100)));
    assert!(c.force.norm() < 1e-9 && c.torque.norm() < 1e-9, "{c:?}");
}

#[test]
fn one_orientation_is_refused_at_step_1() {
    let same: Vec<_> = (0..5).map(|_| pose(&truth(), orientation(1))).collect();
    let e = identify(&same, &LsConfig::default()).unwrap_err();
    assert!(matches!(e, LsError::ForceRank { .. }), "{e}");
    let e = e.to_string();
    assert!(
        e.contains("step 1") && e.contains("are all the same"),
        "{e}"
    );
}

#[test]
fn few_and_non_finite_poses_are_refused() {
    let mut data = poses(&truth(), 6);
    assert_eq!(
        identify(&data[..2], &LsConfig::default()),
        Err(LsError::TooFew {
            found: 2,
            needed: 3
        })
    );
    data[4].force.x = f64::NAN;
    assert_eq!(
        identify(&data, &LsConfig::default()),
        Err(LsError::NonFinite {
            index: 4,
            what: "force"
        })
    );
}
