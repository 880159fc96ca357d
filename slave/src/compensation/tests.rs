use super::*;
use std::path::Path;
use teleop_identify::ls::LsModel;

/// A seed 001 model with round numbers.
fn ls_model() -> LsModel {
    LsModel {
        force_offset_n: Vector3::new(0.5, -0.2, 1.0),
        torque_offset_nm: Vector3::new(0.01, 0.0, -0.02),
        weight_base_n: Vector3::new(0.0, 0.0, -3.0),
        mass_kg: 3.0 / 9.81,
        com_m: Vector3::new(0.0, 0.01, 0.05),
        reference_insertion_m: 0.0,
        instrument_mass_kg: 0.0,
        force_singular_values: vec![1.0],
        torque_singular_values: vec![1.0],
        force_fit_rms_n: 0.0,
        torque_fit_rms_nm: 0.0,
    }
}

const DT: f64 = 1e-3;

fn ls_file(frame: OrientationFrame, trained_with: Option<[f64; 4]>) -> ModelFile {
    let model = ToolModel::Ls(ls_model());
    let mut f = ModelFile::new(model, Path::new("t.csv"), 37);
    f.orientation = frame;
    f.sensor_in_flange = trained_with;
    f
}

fn pose(rpy: [f64; 3]) -> Iso {
    Iso {
        position: Vector3::new(0.4, 0.0, 0.3),
        rotation: UnitQuaternion::from_euler_angles(rpy[0], rpy[1], rpy[2]),
    }
}

#[test]
fn the_motion_estimate_recovers_a_constant_acceleration_and_spin() {
    let mut est = MotionEstimator::new(0.01);
    let (a, w) = (Vector3::new(0.5, -1.0, 2.0), Vector3::new(0.0, 0.3, -0.2));
    let mut last = MotionState {
        orientation: UnitQuaternion::identity(),
        angular_velocity: Vector3::zeros(),
        angular_acceleration: Vector3::zeros(),
        linear_acceleration: Vector3::zeros(),
    };
    for k in 0..2000 {
        let t = k as f64 * DT;
        let p = Iso {
            position: 0.5 * a * t * t,
            rotation: UnitQuaternion::from_scaled_axis(w * t),
        };
        last = est.step(&p, DT);
    }
    assert!(
        (last.linear_acceleration - a).norm() < 0.01 * a.norm(),
        "{last:?}"
    );
    assert!((last.angular_velocity - w).norm() < 0.01 * w.norm());
    assert!(last.angular_acceleration.norm() < 0.01);
}

#[test]
fn a_still_tool_compensates_to_zero_at_every_orientation_and_turns_to_the_base_frame() {
    let r_fs = UnitQuaternion::from_euler_angles(0.05, -0.1, 0.3);
    let file = ls_file(OrientationFrame::Sensor, None);
    let model = file.model.clone();
    let mut c = Compensator::new(file, r_fs, MOTION_FILTER_S).unwrap();
    let contact = Vector3::new(0.0, 0.0, 2.5); // base frame
    for rpy in [[0.0, 0.0, 0.0], [3.1, 0.2, -0.5], [1.0, -0.8, 2.0]] {
        let p = pose(rpy);
        let r_bs = p.rotation * r_fs;
        let state = MotionState {
            orientation: r_bs,
            angular_velocity: Vector3::zeros(),
            angular_acceleration: Vector3::zeros(),
            linear_acceleration: Vector3::zeros(),
        };
        let load = model.predict_load(&state, None);
        let raw = SensorWrench::new(load.force + r_bs.inverse() * contact, load.torque.unwrap());
        let mut out = c.step(&raw, &p, DT);
        for _ in 0..5 {
            out = c.step(&raw, &p, DT);
        }
        assert!(
            (out.interaction.force - contact).norm() < 1e-9,
            "{rpy:?}: {out:?}"
        );
        assert!(out.interaction.torque.norm() < 1e-9);
        // Uncompensated, the tool's weight and offsets show.
        let bare = Compensator::rotation_only(r_fs).step(&raw, &p, DT);
        assert!((bare.interaction.force - contact).norm() > 2.0);
    }
}

#[test]
fn mismatched_calibrations_and_bad_filters_are_refused() {
    let trained = UnitQuaternion::from_euler_angles(0.0, 0.0, 0.2);
    let q = [trained.w, trained.i, trained.j, trained.k];
    let file = ls_file(OrientationFrame::Sensor, Some(q));
    assert!(Compensator::new(file.clone(), trained, MOTION_FILTER_S).is_ok());
    let other = UnitQuaternion::from_euler_angles(0.0, 0.0, 0.21);
    match Compensator::new(file.clone(), other, MOTION_FILTER_S) {
        Err(CompensationError::CalibrationMismatch { angle_deg }) => {
            assert!((angle_deg - 0.573).abs() < 0.01, "{angle_deg}")
        }
        r => panic!("{r:?}"),
    }
    assert!(matches!(
        Compensator::new(file, trained, 0.0),
        Err(CompensationError::BadFilter(_))
    ));
}
