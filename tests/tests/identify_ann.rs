//! Seed 000 eq. 6 network (`teleop_identify::ann`) against the eq. 4 curve fit
//! (`teleop_identify::cf`) on the simulator's free-motion data set: the network,
//! which is not tied to eq. 4's form, has the lower testing mean RMSE (eq. 10).
//!
//! It needs enough data: with 3000 samples per part the testing trajectory reaches poses
//! (θy up to 1.27 rad, θz over ±2.7 rad) outside the training one (θy ≤ 1.03, θz in
//! [−2.1, 1.6]) and the network, at the noise level on its training set, extrapolates
//! worse than eq. 4 (testing ε̄ 0.32–0.60 N against 0.21 N); with 8000 it wins.

use std::path::{Path, PathBuf};
use std::time::Instant;

use teleop_identify::ann;
use teleop_identify::cf::{self, CfOptions};
use teleop_identify::metrics;
use teleop_sim::dataset::{self, Kind, Options, Part};
use teleop_slave::offline::data::DataTable;
use teleop_slave::offline::samples;
use teleop_tests::scratch;

/// Orientations `qw, qx, qy, qz` and forces `fx, fy, fz` of a free-motion CSV, read as
/// `teleop-slave identify` reads them.
fn load(path: &Path) -> (Vec<[f64; 4]>, Vec<[f64; 3]>) {
    let table = DataTable::load(path).unwrap();
    let q = samples::orientations(&table, None).unwrap();
    let f = samples::forces(&table).unwrap();
    (samples::quaternion_arrays(&q), samples::arrays(&f))
}

/// Generates one part of the free-motion set; returns the CSV path and the truth JSON.
fn generate(dir: &Path, part: Part) -> (PathBuf, serde_json::Value) {
    let path = dir.join(format!("free-{part:?}.csv"));
    let opts = Options {
        seed: 1,
        samples: Some(8000),
        part,
    };
    dataset::generate(Kind::FreeMotion, &opts, &path).unwrap();
    let text = std::fs::read_to_string(path.with_extension("json")).unwrap();
    (path, serde_json::from_str(&text).unwrap())
}

#[test]
fn the_network_beats_the_curve_fit_on_free_motion_data() {
    let dir = scratch("identify-ann");
    let (train_csv, truth) = generate(&dir, Part::Train);
    let (test_csv, _) = generate(&dir, Part::Test);
    let sensor = &truth["truth"]["sensor"];
    let gravity: [f64; 3] = serde_json::from_value(sensor["gravity_m_s2"].clone()).unwrap();
    let (q_train, f_train) = load(&train_csv);
    let (q_test, f_test) = load(&test_csv);

    let opts = CfOptions {
        gravity_m_s2: gravity,
        ..CfOptions::default()
    };
    let p = cf::fit(&q_train, &f_train, &opts).unwrap().params;
    let cf_pred = cf::predict(&p, &q_test, gravity).unwrap();
    let cf_rmse = metrics::axis_rmse(&cf_pred, &f_test).unwrap();

    let t0 = Instant::now();
    let model = ann::fit(&q_train, &f_train, 20, 1, 150).unwrap();
    let elapsed = t0.elapsed();
    let ann_rmse = metrics::axis_rmse(&model.predict(&q_test).unwrap(), &f_test).unwrap();

    println!(
        "eq. 6, 20 hidden: {} iterations, stop {:?}, best validation at {:?}, {elapsed:.2?}",
        model.report.iterations,
        model.report.stop,
        model.report.validation.map(|v| v.best_iteration)
    );
    println!("testing RMSE [N]   ε_x      ε_y      ε_z   ε̄ (10)");
    for (name, r) in [("eq. 4 (cf)", &cf_rmse), ("eq. 6 (ann)", &ann_rmse)] {
        println!(
            "{name:<12} {:>8.4} {:>8.4} {:>8.4} {:>8.4}",
            r.x, r.y, r.z, r.mean
        );
    }
    assert!(
        ann_rmse.mean < cf_rmse.mean,
        "ann {ann_rmse:?} vs cf {cf_rmse:?}"
    );
    // Close to the sensor noise (seed 000's best, 0.103 N, is 1.3× its own noise floor
    // if that is 0.08 N like the simulator's); eq. 4 stays well above it.
    let noise = sensor["sensor"]["force_noise_std_n"].as_f64().unwrap();
    println!(
        "noise {noise} N: ann ε̄ {:.2}× noise, cf {:.2}×",
        ann_rmse.mean / noise,
        cf_rmse.mean / noise
    );
    assert!(ann_rmse.mean < 2.0 * noise, "ann {ann_rmse:?}");
    assert!(cf_rmse.mean > 2.5 * noise, "cf {cf_rmse:?}");
}
