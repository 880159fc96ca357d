use std::path::Path;

use super::*;
use crate::force_estimator::{ForceEstimatorFile, ForceEstimatorModel};
use crate::inertial::MotionState;
use crate::model_file::ModelFileError;
use crate::testkit::{ls_model, narx_model, scratch};

fn dir() -> std::path::PathBuf {
    scratch("teleop-model")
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
    let load = back.model.predict_load(&state, None);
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

#[test]
fn a_narx_file_is_refused_as_a_tool_model_naming_its_format() {
    let p = dir().join("narx.json");
    let file = ForceEstimatorFile::new(
        ForceEstimatorModel::Narx(narx_model()),
        Path::new("needle.csv"),
        120,
    );
    file.save(&p).unwrap();
    let e = ModelFile::load(&p).unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.contains("a NARX force-estimator model, not a tool-compensation model")
            && msg.contains("\"teleop-force-estimator\"")
            && msg.contains("narx.json"),
        "{msg}"
    );
    let ModelFileError::Incompatible { path, .. } = e else {
        panic!("{msg}")
    };
    assert_eq!(path, p);
    // An older build wrote NARX models as tool models: they are refused the same way.
    let text = std::fs::read_to_string(&p)
        .unwrap()
        .replace("teleop-force-estimator", MODEL_FORMAT);
    std::fs::write(&p, text).unwrap();
    let msg = ModelFile::load(&p).unwrap_err().to_string();
    assert!(
        msg.contains("a NARX force-estimator model, not a tool-compensation model")
            && msg.contains("written by an older build"),
        "{msg}"
    );
}

#[test]
fn a_tool_model_file_is_refused_as_a_force_estimator() {
    let p = dir().join("ls-as-narx.json");
    ModelFile::new(ToolModel::Ls(ls_model()), Path::new("t.csv"), 3)
        .save(&p)
        .unwrap();
    let msg = ForceEstimatorFile::load(&p).unwrap_err().to_string();
    assert!(
        msg.contains("a tool-compensation model, not a force estimator")
            && msg.contains("\"teleop-tool-model\""),
        "{msg}"
    );
}
