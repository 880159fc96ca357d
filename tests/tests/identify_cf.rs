//! Seed 000 eq. 4 curve fitting (`teleop_identify::cf`) on the simulator's
//! free-motion data set: it finds the true mass and installation deviation, and its testing
//! error stays well above the sensor noise, because the recording holds effects eq. 4
//! cannot represent (a tilted installation and an orientation-dependent disturbance).

use std::path::Path;

use teleop_identify::cf::{self, CfError, CfOptions, Eq4Params};
use teleop_identify::metrics::{self, AxisRmse};
use teleop_identify::pairs::PairFault;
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
fn generate(dir: &Path, part: Part) -> (std::path::PathBuf, serde_json::Value) {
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

fn row(name: &str, r: &AxisRmse) -> String {
    format!(
        "{name:<9} {:>8.4} {:>8.4} {:>8.4} {:>8.4} {:>8.4}",
        r.x, r.y, r.z, r.mean, r.sum
    )
}

#[test]
fn fits_the_free_motion_set_and_stays_above_the_noise() {
    let dir = scratch("identify-cf");
    let (train_csv, truth) = generate(&dir, Part::Train);
    let (test_csv, _) = generate(&dir, Part::Test);
    let sensor = &truth["truth"]["sensor"];
    let gravity: [f64; 3] = serde_json::from_value(sensor["gravity_m_s2"].clone()).unwrap();
    let true_mass = sensor["tool"]["mass_kg"].as_f64().unwrap();
    let true_d = sensor["tool"]["installation_deviation_rad"]
        .as_f64()
        .unwrap();
    let noise = sensor["sensor"]["force_noise_std_n"].as_f64().unwrap();
    assert_eq!((true_mass, true_d, noise), (0.3434, 1.401, 0.08));

    let opts = CfOptions {
        gravity_m_s2: gravity,
        ..CfOptions::default()
    };
    let (q_train, f_train) = load(&train_csv);
    let (q_test, f_test) = load(&test_csv);
    let fit = cf::fit(&q_train, &f_train, &opts).unwrap();
    let p = fit.params;
    let rmse = |q: &[[f64; 4]], f: &[[f64; 3]]| {
        let predicted = cf::predict(&p, q, gravity).unwrap();
        metrics::axis_rmse(&predicted, f).unwrap()
    };
    let (train, test) = (rmse(&q_train, &f_train), rmse(&q_test, &f_test));
    let euclid =
        metrics::euclidean_stats(&cf::predict(&p, &q_test, gravity).unwrap(), &f_test).unwrap();

    println!(
        "eq. 4 fit: m = {:.4} kg (true {true_mass}), d = {:.4} rad (true {true_d}), \
         offsets = [{:.3}, {:.3}, {:.3}] N; {} iterations, stop {:?}",
        p.mass_kg,
        p.deviation_rad,
        p.offsets_n[0],
        p.offsets_n[1],
        p.offsets_n[2],
        fit.report.iterations,
        fit.report.stop
    );
    println!("RMSE [N]      ε_x      ε_y      ε_z   ε̄ (10)  overall");
    println!("{}", row("training", &train));
    println!("{}", row("testing", &test));
    println!(
        "testing Euclidean error: mean {:.4} N, std {:.4} N, max {:.4} N",
        euclid.mean, euclid.std, euclid.max
    );

    // The same minimum from a poor start: the solver, not the linear start, finds it.
    let poor = CfOptions {
        initial: Some(Eq4Params {
            mass_kg: 1.0,
            deviation_rad: 0.0,
            offsets_n: [0.0; 3],
        }),
        ..opts.clone()
    };
    let again = cf::fit(&q_train, &f_train, &poor).unwrap();
    println!(
        "from m = 1 kg, d = 0, offsets 0: {} iterations, stop {:?}",
        again.report.iterations, again.report.stop
    );
    assert!(again.report.iterations > 3, "{:?}", again.report);
    let (a, b) = (again.params, p);
    let diff = [
        a.mass_kg - b.mass_kg,
        a.deviation_rad - b.deviation_rad,
        a.offsets_n[2] - b.offsets_n[2],
    ];
    assert!(diff.iter().all(|x| x.abs() < 1e-6), "{a:?} vs {b:?}");

    assert!((p.mass_kg - true_mass).abs() < 0.05 * true_mass, "{p:?}");
    assert!((p.deviation_rad - true_d).abs() < 0.05, "{p:?}");
    assert!(
        test.mean > 1.5 * noise,
        "eq. 4 cannot model the tilt and the disturbance: {test:?}"
    );
    assert!(train.mean > noise, "{train:?}");
}

#[test]
fn short_mismatched_non_finite_and_non_unit_input_is_refused() {
    // Flange z straight down, turned about the vertical: unit quaternions.
    let q: Vec<[f64; 4]> = (0..10)
        .map(|k| {
            let h = 0.1 * k as f64;
            [0.0, h.cos(), h.sin(), 0.0]
        })
        .collect();
    let f = vec![[0.0; 3]; 10];
    let opts = CfOptions::default();
    let e = cf::fit(&q[..1], &f[..1], &opts).unwrap_err();
    assert_eq!(
        e,
        CfError::TooFewSamples {
            found: 1,
            needed: 2
        }
    );
    assert!(e.to_string().contains("too few"), "{e}");
    let e = cf::fit(&q, &f[..9], &opts).unwrap_err();
    assert_eq!(
        e,
        CfError::Input(PairFault::LengthMismatch {
            orientations: 10,
            forces: 9
        })
    );
    let mut bad = f.clone();
    bad[3][1] = f64::NAN;
    let e = cf::fit(&q, &bad, &opts).unwrap_err();
    assert_eq!(
        e,
        CfError::Input(PairFault::NonFinite {
            input: "force",
            index: 3
        })
    );
    let mut bad = q.clone();
    bad[4] = [2.0, 0.0, 0.0, 0.0];
    let e = cf::fit(&bad, &f, &opts).unwrap_err();
    assert!(
        matches!(
            e,
            CfError::Input(PairFault::NotUnitQuaternion { index: 4, .. })
        ),
        "{e}"
    );
    bad[4][0] = f64::INFINITY;
    let p = Eq4Params {
        mass_kg: 0.3,
        deviation_rad: 0.0,
        offsets_n: [0.0; 3],
    };
    let e = cf::predict(&p, &bad, [0.0, 0.0, -9.81]);
    assert_eq!(
        e,
        Err(CfError::Input(PairFault::NonFinite {
            input: "orientation",
            index: 4
        }))
    );
    let no_gravity = CfOptions {
        gravity_m_s2: [0.0; 3],
        ..opts
    };
    assert_eq!(
        cf::fit(&q, &f, &no_gravity).unwrap_err(),
        CfError::Gravity([0.0; 3])
    );
}
