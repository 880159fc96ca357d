use super::*;
use crate::identify::inertial::MotionState;
use nalgebra::Vector3;

/// A seed 001 model with round numbers (also the compensation tests' fixture).
pub(crate) fn ls_model() -> LsModel {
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

fn dir() -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("teleop-model-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn a_model_file_round_trips_and_predicts_what_its_model_does() {
    let file = ModelFile::new(ToolModel::Ls(ls_model()), Path::new("train.csv"), 37);
    let p = dir().join("ls.json");
    file.save(&p).unwrap();
    let back = ModelFile::load(&p).unwrap();
    assert_eq!(back, file);
    let q = UnitQuaternion::from_euler_angles(0.3, -0.7, 1.1);
    let state = MotionState {
        orientation: q,
        angular_velocity: Vector3::zeros(),
        angular_acceleration: Vector3::zeros(),
        linear_acceleration: Vector3::zeros(),
    };
    let load = back.model.predict_load(&state, None).unwrap();
    let w = ls_model().predict(&q, 0.0);
    assert_eq!((load.force, load.torque), (w.force, Some(w.torque)));
    let text = std::fs::read_to_string(&p).unwrap();
    assert!(text.contains("\"method\": \"ls\"") && text.contains("\"version\": 1"));
}

#[test]
fn other_files_versions_and_broken_json_are_refused_with_where() {
    let p = dir().join("bad.json");
    std::fs::write(&p, "{\"format\": \"teleop-calibration\", \"version\": 1}").unwrap();
    let e = ModelFile::load(&p).unwrap_err().to_string();
    assert!(e.contains("not a tool model"), "{e}");
    let file = ModelFile::new(ToolModel::Ls(ls_model()), Path::new("t.csv"), 3);
    let text = serde_json::to_string_pretty(&file)
        .unwrap()
        .replace("\"version\": 1", "\"version\": 2");
    std::fs::write(&p, text).unwrap();
    let e = ModelFile::load(&p).unwrap_err().to_string();
    assert!(
        e.contains("version Some(2)") && e.contains("reads version 1"),
        "{e}"
    );
    std::fs::write(
        &p,
        "{\n  \"format\": \"teleop-tool-model\",\n  \"version\": 1,\n  oops\n}",
    )
    .unwrap();
    match ModelFile::load(&p).unwrap_err() {
        ModelFileError::Parse { line, .. } => assert_eq!(line, 4),
        e => panic!("{e}"),
    }
}
