//! Seed 003's model-free network (`teleop_identify::dnn`) against its model-based
//! baseline (`teleop_identify::inertial`, Khalil–Gautier least squares) on the
//! simulator's dynamic-motion data set, both trained on the training recording and scored on
//! the testing recording in seed 003 Table I form (mean, std and max of the Euclidean force
//! and torque errors).
//!
//! Measured (30 000 samples per part, seed 1, default settings, ~11 s of training in
//! release): inertial force 0.170 ± 0.075 N (max 0.58), torque 0.0128 N·m; network force
//! 0.149 ± 0.064 N (max 0.86), torque 0.0059 N·m. The network's largest error is the larger.

use std::path::{Path, PathBuf};
use std::time::Instant;

use teleop_identify::dnn::{self, DnnConfig};
use teleop_identify::inertial::{self, InertialConfig, MotionSample};
use teleop_identify::ls::{self, LsConfig, StaticSample};
use teleop_identify::metrics::{self, WrenchErrors};
use teleop_sim::dataset::{self, Kind, Options, Part};
use teleop_slave::offline::data::DataTable;
use teleop_slave::offline::samples;
use teleop_tests::scratch;

/// Samples per part.
const SAMPLES: usize = 30_000;

/// The motion samples of a dynamic-motion CSV, read as `teleop-slave identify` reads them.
fn load(path: &Path) -> Vec<MotionSample> {
    samples::motion_samples(&DataTable::load(path).unwrap(), None).unwrap()
}

fn generate(dir: &Path, part: Part) -> PathBuf {
    let path = dir.join(format!("dynamic-{part:?}.csv"));
    let opts = Options {
        seed: 1,
        samples: Some(SAMPLES),
        part,
    };
    dataset::generate(Kind::DynamicMotion, &opts, &path).unwrap();
    path
}

fn measured(s: &[MotionSample]) -> Vec<[f64; 6]> {
    s.iter()
        .map(|s| {
            let (f, t) = (s.force, s.torque);
            [f.x, f.y, f.z, t.x, t.y, t.z]
        })
        .collect()
}

fn row(name: &str, e: &WrenchErrors) {
    println!(
        "{name:<10} {:>7.4} ± {:<7.4} {:>7.4}   {:>7.4} ± {:<7.4} {:>7.4}",
        e.force.mean, e.force.std, e.force.max, e.torque.mean, e.torque.std, e.torque.max
    );
}

#[test]
fn the_network_matches_or_beats_the_inertial_model_on_dynamic_motion() {
    let dir = scratch("identify-dnn");
    let train = load(&generate(&dir, Part::Train));
    let test = load(&generate(&dir, Part::Test));
    let truth = measured(&test);

    let model = inertial::identify(&train, &InertialConfig::default()).unwrap();
    let inertial_pred: Vec<[f64; 6]> = test
        .iter()
        .map(|s| {
            let w = model.predict(&s.state);
            [
                w.force.x, w.force.y, w.force.z, w.torque.x, w.torque.y, w.torque.z,
            ]
        })
        .collect();
    let inertial_err = metrics::wrench_errors(&inertial_pred, &truth).unwrap();

    // Seed 001's static least squares on the same samples: gravity and offsets only.
    let still: Vec<StaticSample> = train
        .iter()
        .map(|m| StaticSample {
            orientation: m.state.orientation,
            insertion_m: 0.0,
            force: m.force,
            torque: m.torque,
        })
        .collect();
    let static_model = ls::identify(&still, &LsConfig::default()).unwrap();
    let ls_pred: Vec<[f64; 6]> = test
        .iter()
        .map(|s| {
            let w = static_model.predict(&s.state.orientation, 0.0);
            [
                w.force.x, w.force.y, w.force.z, w.torque.x, w.torque.y, w.torque.z,
            ]
        })
        .collect();
    let ls_err = metrics::wrench_errors(&ls_pred, &truth).unwrap();

    let t0 = Instant::now();
    let net = dnn::fit(&train, &DnnConfig::default()).unwrap();
    let elapsed = t0.elapsed();
    let dnn_pred: Vec<[f64; 6]> = test.iter().map(|s| net.predict(&s.state)).collect();
    let dnn_err = metrics::wrench_errors(&dnn_pred, &truth).unwrap();

    let r = &net.report;
    println!(
        "dnn {:?}: {} epochs, best validation at {}, {elapsed:.2?}",
        &net.widths,
        r.validation_loss.len(),
        r.best_epoch
    );
    println!("test       force [N] mean ± std   max   torque [N·m] mean ± std   max");
    row("ls", &ls_err);
    row("inertial", &inertial_err);
    row("dnn", &dnn_err);
    assert!(dnn_err.force.mean < ls_err.force.mean && dnn_err.torque.mean < ls_err.torque.mean);
    assert!(
        dnn_err.force.mean <= inertial_err.force.mean,
        "dnn {dnn_err:?} vs inertial {inertial_err:?}"
    );
    assert!(dnn_err.torque.mean <= inertial_err.torque.mean);
}
