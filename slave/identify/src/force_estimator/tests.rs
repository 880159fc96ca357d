use super::*;
use crate::testkit::{narx_model, scratch};

fn file() -> ForceEstimatorFile {
    let model = ForceEstimatorModel::Narx(narx_model());
    ForceEstimatorFile::new(model, Path::new("needle.csv"), 120)
}

#[test]
fn a_narx_file_round_trips_under_its_own_format() {
    let p = scratch("teleop-estimator").join("narx.json");
    let file = file();
    file.save(&p).unwrap();
    let text = std::fs::read_to_string(&p).unwrap();
    assert!(
        text.contains("\"format\": \"teleop-force-estimator\"")
            && text.contains("\"method\": \"narx\"")
            && text.contains("\"version\": 1"),
        "{text}"
    );
    let back = ForceEstimatorFile::load(&p).unwrap();
    assert_eq!(
        (
            &back.format,
            back.version,
            &back.trained_on,
            back.train_rows
        ),
        (&file.format, 1, &file.trained_on, 120)
    );
    assert_eq!(back.model.method(), "narx");
    let (ForceEstimatorModel::Narx(a), ForceEstimatorModel::Narx(b)) = (&file.model, &back.model);
    let cycle = crate::narx::Cycle {
        inputs: (0..20)
            .map(|k| [(0.2 * k as f64).cos(), 0.0, 0.0, 0.0, 0.0])
            .collect(),
        outputs: vec![0.1; 20],
    };
    let (pa, pb) = (
        a.predict_closed_loop(&cycle).unwrap(),
        b.predict_closed_loop(&cycle).unwrap(),
    );
    assert_eq!(pa.len(), pb.len());
    // serde_json's float parsing may differ in the last bit.
    for (x, y) in pa.iter().zip(&pb) {
        assert!((x - y).abs() < 1e-9, "{x} {y}");
    }
}

#[test]
fn other_formats_and_versions_are_refused() {
    let p = scratch("teleop-estimator").join("bad.json");
    std::fs::write(&p, "{\"format\": \"teleop-calibration\", \"version\": 1}").unwrap();
    let e = ForceEstimatorFile::load(&p).unwrap_err().to_string();
    assert!(
        e.contains("not a force estimator") && e.contains("\"teleop-calibration\""),
        "{e}"
    );
    let text = serde_json::to_string_pretty(&file())
        .unwrap()
        .replace("\"version\": 1", "\"version\": 3");
    std::fs::write(&p, text).unwrap();
    let e = ForceEstimatorFile::load(&p).unwrap_err().to_string();
    assert!(
        e.contains("version Some(3)") && e.contains("reads version 1"),
        "{e}"
    );
}
