//! `teleop-slave identify` as a user runs it: real processes on data sets written by the
//! simulator, figures read back from `--report-json` and model files, and bad input
//! refused with an error that names the file, the line or the parameter.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use teleop_sim::dataset::{self, Kind, Options, Part};
use teleop_tests::{bin, scratch};

fn generate(kind: Kind, part: Part, samples: Option<usize>, path: &Path) -> PathBuf {
    let opts = Options {
        seed: 3,
        samples,
        part,
    };
    dataset::generate(kind, &opts, path).unwrap();
    path.to_path_buf()
}

fn identify(args: &[&str], files: &[(&str, &Path)]) -> Output {
    let mut c = Command::new(bin("teleop-slave"));
    c.arg("identify").args(args);
    for (flag, p) in files {
        c.arg(flag).arg(p);
    }
    c.output().unwrap()
}

fn ok(o: &Output) -> String {
    let text = String::from_utf8_lossy(&o.stdout).to_string();
    assert!(
        o.status.success(),
        "{text}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    text
}

fn err(o: &Output) -> String {
    assert!(
        !o.status.success(),
        "{}",
        String::from_utf8_lossy(&o.stdout)
    );
    String::from_utf8_lossy(&o.stderr).to_string()
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

#[test]
fn ls_on_static_poses_meets_seed001_and_writes_a_versioned_model() {
    let dir = scratch("identify-cli-ls");
    let train = generate(Kind::StaticPoses, Part::Train, None, &dir.join("sp.csv"));
    let test = generate(
        Kind::StaticPoses,
        Part::Test,
        None,
        &dir.join("sp-test.csv"),
    );
    let truth = json(&train.with_extension("json"));
    let tool = &truth["truth"]["sensor"]["tool"];
    let m1 = tool["instrument"]["mass_kg"].as_f64().unwrap().to_string();
    let (model, report) = (dir.join("ls.json"), dir.join("report.json"));
    let o = identify(
        &["--method", "ls", "--instrument-mass", &m1],
        &[
            ("--train", &train),
            ("--test", &test),
            ("--out", &model),
            ("--report-json", &report),
        ],
    );
    let text = ok(&o);
    println!("{text}");
    assert!(text.contains("orientation columns: sensor frame"), "{text}");
    let f = json(&model);
    assert_eq!(f["format"], "teleop-tool-model");
    assert_eq!(f["version"], 1);
    assert_eq!(f["model"]["method"], "ls");
    let p = &f["model"]["parameters"];
    let m = tool["mass_kg"].as_f64().unwrap();
    let mass_err = (p["mass_kg"].as_f64().unwrap() - m) / m;
    let com: Vec<f64> = (0..3).map(|i| p["com_m"][i].as_f64().unwrap()).collect();
    let com_err = (0..3)
        .map(|i| (com[i] - tool["com_m"][i].as_f64().unwrap()).powi(2))
        .sum::<f64>()
        .sqrt();
    let r = &json(&report)[0]["test"]["scores"];
    let (f_max, t_max) = (
        r["force"]["max"].as_f64().unwrap(),
        r["torque"]["max"].as_f64().unwrap(),
    );
    println!("mass error {mass_err:+.4}, COM error {com_err:.5} m, test max {f_max} N {t_max} N·m");
    assert!(mass_err.abs() < 0.01 && com_err < 1e-3);
    assert!(f_max < 0.2 && t_max < 0.008, "{r}");
}

#[test]
fn all_on_dynamic_motion_scores_every_applicable_method_in_one_table() {
    let dir = scratch("identify-cli-all");
    let train = generate(
        Kind::DynamicMotion,
        Part::Train,
        Some(3000),
        &dir.join("d.csv"),
    );
    let test = generate(
        Kind::DynamicMotion,
        Part::Test,
        Some(1500),
        &dir.join("dt.csv"),
    );
    let report = dir.join("report.json");
    let out = dir.join("dyn.json");
    let o = identify(
        &["--method", "all", "--hidden", "8", "--max-iterations", "60"],
        &[
            ("--train", &train),
            ("--test", &test),
            ("--out", &out),
            ("--report-json", &report),
        ],
    );
    let text = ok(&o);
    println!("{text}");
    assert!(
        text.contains("skipped: narx (no `tool_force_x` column)"),
        "{text}"
    );
    let rows = json(&report);
    let names: Vec<&str> = rows
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["method"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["cf", "ann", "ls", "inertial", "dnn"]);
    for m in &names {
        let f = json(&dir.join(format!("dyn.{m}.json")));
        assert_eq!(f["model"]["method"], *m);
        assert!(text.contains(&format!("\n{m:<9}test")), "{m}: {text}");
    }
    let test_mean = |m: usize| rows[m]["test"]["scores"]["force"]["mean"].as_f64().unwrap();
    // The motion models see the inertial load the static least squares cannot.
    assert!(test_mean(3) < test_mean(2), "inertial vs ls: {rows}");
    for r in rows.as_array().unwrap() {
        assert!(r["train"]["inference_us_per_sample"].as_f64().unwrap() > 0.0);
    }
}

#[test]
fn the_sweep_shows_table1s_under_and_over_fitting_and_keeps_the_best_network() {
    let dir = scratch("identify-cli-sweep");
    let train = generate(
        Kind::FreeMotion,
        Part::Train,
        Some(8000),
        &dir.join("fm.csv"),
    );
    let test = generate(
        Kind::FreeMotion,
        Part::Test,
        Some(8000),
        &dir.join("fmt.csv"),
    );
    let (report, out) = (dir.join("sweep.json"), dir.join("best.json"));
    let o = identify(
        &[
            "--method",
            "ann",
            "--sweep",
            "--neurons",
            "2,8,50",
            "--max-rows",
            "2000",
            "--max-iterations",
            "200",
        ],
        &[
            ("--train", &train),
            ("--test", &test),
            ("--out", &out),
            ("--report-json", &report),
        ],
    );
    let text = ok(&o);
    println!("{text}");
    assert!(
        text.contains("training on 2000 rows") && text.contains("0.4412"),
        "{text}"
    );
    let rows = json(&report);
    let get = |i: usize, k: &str| rows[i][k].as_f64().unwrap();
    let (train_e, test_e): (Vec<f64>, Vec<f64>) = (0..3)
        .map(|i| (get(i, "train_mean_rmse"), get(i, "test_mean_rmse")))
        .unzip();
    // Training error falls with every unit added; testing error is lowest in between:
    // 2 units under-fit, 50 over-fit 2000 rows.
    assert!(train_e[0] > train_e[1] && train_e[1] > train_e[2], "{rows}");
    assert!(test_e[0] > test_e[1] && test_e[2] > test_e[1], "{rows}");
    let best = json(&out);
    assert_eq!(best["model"]["method"], "ann");
    assert_eq!(best["train_rows"], 2000);
    assert!(text.contains("the network of 8 hidden units"), "{text}");
}

#[test]
fn bad_data_is_refused_naming_the_line_column_or_parameter() {
    let dir = scratch("identify-cli-bad");
    let out = dir.join("m.json");
    let write = |name: &str, text: &str| {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p
    };
    let head = "qw,qx,qy,qz,fx,fy,fz,tx,ty,tz\n";
    let p = write(
        "nan.csv",
        &format!("{head}1,0,0,0,1,2,3,0,0,0\n1,0,0,0,NaN,2,3,0,0,0\n"),
    );
    let e = err(&identify(
        &["--method", "ls"],
        &[("--train", &p), ("--out", &out)],
    ));
    assert!(e.contains("nan.csv:3: column 5 (`fx`)"), "{e}");
    let p = write("cols.csv", "qw,qx,qy,qz,fx,fy\n1,0,0,0,1,2\n");
    let e = err(&identify(
        &["--method", "cf"],
        &[("--train", &p), ("--out", &out)],
    ));
    assert!(e.contains("no `fz` column"), "{e}");
    // One orientation only: the weight's direction, and so the mass, cannot be separated
    // from the force offset.
    let same: String = (0..40).map(|_| "1,0,0,0,0.5,0.2,-3.0,0.01,0,0\n").collect();
    let p = write("rank.csv", &format!("{head}{same}"));
    let e = err(&identify(
        &["--method", "ls"],
        &[("--train", &p), ("--out", &out)],
    ));
    assert!(e.contains("ls on") && e.contains("rank.csv"), "{e}");
    println!("rank-deficient: {e}");
    let p = write("short.csv", &format!("{head}1,0,0,0,1,2,3,0,0,0\n"));
    let e = err(&identify(
        &["--method", "ann"],
        &[("--train", &p), ("--out", &out)],
    ));
    assert!(e.contains("too few"), "{e}");
    let p = write(
        "quat.csv",
        &format!("{head}1,0,0,0,1,2,3,0,0,0\n2,0,0,0,1,2,3,0,0,0\n"),
    );
    let e = err(&identify(
        &["--method", "ls"],
        &[("--train", &p), ("--out", &out)],
    ));
    assert!(e.contains("quat.csv:3") && e.contains("norm 2.0000"), "{e}");
    assert!(!out.exists(), "no model is written for refused data");
}

#[test]
fn a_calibration_turns_flange_orientations_into_the_sensors_for_least_squares() {
    let dir = scratch("identify-cli-calib");
    let pairs = generate(
        Kind::CalibrationPairs,
        Part::Train,
        None,
        &dir.join("pairs.csv"),
    );
    let calib = dir.join("calib.json");
    let o = Command::new(bin("teleop-slave"))
        .args(["calibrate", "--data"])
        .arg(&pairs)
        .arg("--out")
        .arg(&calib)
        .output()
        .unwrap();
    ok(&o);
    // The same simulated sensor (15° and −10° off the flange) in free motion.
    let train = generate(
        Kind::FreeMotion,
        Part::Train,
        Some(4000),
        &dir.join("fm.csv"),
    );
    let out = dir.join("ls.json");
    let e = err(&identify(
        &["--method", "ls"],
        &[("--train", &train), ("--out", &out)],
    ));
    assert!(e.contains("no --calibration was given"), "{e}");
    let report = dir.join("r.json");
    let files = [
        ("--train", train.as_path()),
        ("--out", &out),
        ("--calibration", &calib),
        ("--report-json", &report),
    ];
    let text = ok(&identify(&["--method", "ls"], &files));
    assert!(text.contains("calibration applied"), "{text}");
    let f = json(&out);
    assert_eq!(f["orientation"], "sensor");
    assert!(f["sensor_in_flange"].is_array());
    let mean = json(&report)[0]["train"]["scores"]["force_rmse"]["mean"]
        .as_f64()
        .unwrap();
    println!("ls with the calibration: training ε̄ {mean:.4} N");
    assert!(mean < 0.2, "{mean}");
}

#[test]
fn narx_writes_a_force_estimator_file_that_is_no_tool_model() {
    let dir = scratch("identify-cli-narx");
    let train = generate(
        Kind::NeedleInsertion,
        Part::Train,
        Some(1500),
        &dir.join("needle.csv"),
    );
    let out = dir.join("narx.json");
    let text = ok(&identify(
        &["--method", "narx", "--hidden", "4", "--max-iterations", "3"],
        &[("--train", &train), ("--out", &out)],
    ));
    assert!(text.contains(&format!("wrote {}", out.display())), "{text}");
    let f = json(&out);
    assert_eq!(f["format"], "teleop-force-estimator");
    assert_eq!(f["version"], 1);
    assert_eq!(f["model"]["method"], "narx");
    assert_eq!(
        f["written_by"],
        format!("teleop-slave {}", env!("CARGO_PKG_VERSION"))
    );
    let back = teleop_identify::force_estimator::ForceEstimatorFile::load(&out).unwrap();
    assert_eq!(back.model.method(), "narx");
    let e = teleop_identify::tool_model::ModelFile::load(&out)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("a NARX force-estimator model, not a tool-compensation model"),
        "{e}"
    );
}
