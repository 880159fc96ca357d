use super::*;

fn pairs(r: &UnitQuaternion<f64>, forces: &[Vector3<f64>]) -> Vec<(Vector3<f64>, Vector3<f64>)> {
    forces.iter().map(|f| (*f, r.inverse() * f)).collect()
}

#[test]
fn recovers_a_known_rotation_exactly_without_noise() {
    let r = UnitQuaternion::from_euler_angles(0.3, -0.2, 1.4);
    let forces: Vec<_> = (0..20)
        .map(|k| {
            let a = k as f64 * 0.7;
            Vector3::new(a.cos() * 5.0, (1.3 * a).sin() * 4.0, (0.4 * a).cos() * 3.0)
        })
        .collect();
    let c = calibrate(&pairs(&r, &forces)).unwrap();
    let q = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
        c.sensor_in_flange[0],
        c.sensor_in_flange[1],
        c.sensor_in_flange[2],
        c.sensor_in_flange[3],
    ));
    assert!(q.angle_to(&r) < 1e-9);
    assert!(c.residual_mean_n < 1e-9);
    assert!((c.rpy_deg[2] - 1.4f64.to_degrees()).abs() < 1e-6);
}

#[test]
fn refuses_too_few_pairs_and_a_single_direction() {
    let r = UnitQuaternion::identity();
    let one = [Vector3::new(1.0, 0.0, 0.0), Vector3::new(3.0, 0.0, 0.0)];
    assert!(matches!(
        calibrate(&pairs(&r, &one)),
        Err(CalibrationError::TooFew { found: 2, .. })
    ));
    let line: Vec<_> = (1..50).map(|k| Vector3::new(k as f64, 0.0, 0.0)).collect();
    let e = calibrate(&pairs(&r, &line)).unwrap_err();
    assert!(matches!(e, CalibrationError::Degenerate { .. }));
    assert!(e.to_string().contains("two independent directions"));
}

#[test]
fn two_directions_are_enough() {
    let r = UnitQuaternion::from_euler_angles(0.1, 0.2, 0.3);
    let forces: Vec<_> = (0..10)
        .map(|k| {
            if k % 2 == 0 {
                Vector3::new(2.0, 0.0, 0.0)
            } else {
                Vector3::new(0.0, 3.0, 0.0)
            }
        })
        .collect();
    let c = calibrate(&pairs(&r, &forces)).unwrap();
    assert!(c.residual_mean_n < 1e-9, "{c:?}");
}

#[test]
fn a_calibration_file_round_trips_and_its_rotation_loads() {
    let r = UnitQuaternion::from_euler_angles(0.26, 0.17, -0.4);
    let forces: Vec<_> = (0..12)
        .map(|k| {
            Vector3::new(
                (k as f64).cos(),
                (0.5 * k as f64).sin(),
                1.0 + 0.1 * k as f64,
            )
        })
        .collect();
    let c = calibrate(&pairs(&r, &forces)).unwrap();
    let file = CalibrationFile::new(c, std::path::Path::new("pairs.csv"), true);
    let p = crate::testkit::scratch("teleop-calibration").join("calib.json");
    file.save(&p).unwrap();
    let text = std::fs::read_to_string(&p).unwrap();
    assert!(
        text.contains("\"format\": \"teleop-calibration\"") && text.contains("\"version\": 1"),
        "{text}"
    );
    let back: CalibrationFile = serde_json::from_str(&text).unwrap();
    assert_eq!(
        (&back.format, back.version, back.flange_orientation_used),
        (&file.format, 1, true)
    );
    let q = load_rotation(&p).unwrap();
    assert!(q.angle_to(&r) < 1e-9, "{}", q.angle_to(&r));
}

#[test]
fn other_files_and_non_unit_rotations_are_refused_with_the_file() {
    let p = crate::testkit::scratch("teleop-calibration").join("bad-calib.json");
    let write = |text: &str| std::fs::write(&p, text).unwrap();
    write(
        "{\"format\": \"teleop-tool-model\", \"version\": 1, \"sensor_in_flange\": [1, 0, 0, 0]}",
    );
    let e = load_rotation(&p).unwrap_err();
    assert_eq!(e.path, p);
    assert_eq!(
        e.reason,
        "`format` is \"teleop-tool-model\", not \"teleop-calibration\""
    );
    write(
        "{\"format\": \"teleop-calibration\", \"version\": 2, \"sensor_in_flange\": [1, 0, 0, 0]}",
    );
    let e = load_rotation(&p).unwrap_err().to_string();
    assert!(e.contains("calibration file version 2"), "{e}");
    write(
        "{\"format\": \"teleop-calibration\", \"version\": 1, \"sensor_in_flange\": [2, 0, 0, 0]}",
    );
    let e = load_rotation(&p).unwrap_err().to_string();
    assert!(e.contains("has norm 2.0000, not a unit quaternion"), "{e}");
}
