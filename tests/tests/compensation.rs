//! Online tool compensation end to end: a model identified on a simulated data set is
//! loaded from the slave's configuration, and the slave feeds back the interaction force
//! instead of the raw reading (tool weight, inertia, offsets and all) — in the embedded
//! session (through the link to the master's rendering) and in a real `teleop-slave run`.

use std::path::{Path, PathBuf};
use std::process::Command;

use teleop_identify::tool_model::ModelFile;
use teleop_sim::dataset::{self, Kind, Options, Part};
use teleop_sim::scenario::Scenario;
use teleop_sim::session;
use teleop_slave::offline::data::DataTable;
use teleop_slave::offline::methods::{self, Method, Settings, Trained};
use teleop_tests::{bin, free_port, read_summary, scratch};

/// A dynamic-motion data set (seed 003's 1.2 kg tool) and the models trained on it.
fn models(dir: &Path) -> PathBuf {
    let data = dir.join("dyn.csv");
    let opts = Options {
        seed: 5,
        samples: Some(4000),
        part: Part::Train,
    };
    dataset::generate(Kind::DynamicMotion, &opts, &data).unwrap();
    let table = DataTable::load(&data).unwrap();
    for m in [Method::Ls, Method::Inertial] {
        let Trained::Tool(model) = methods::train(m, &table, &Settings::default()).unwrap() else {
            panic!("{} trains a tool model", m.name())
        };
        let path = dir.join(format!("{}.json", m.name()));
        ModelFile::new(model, &data, table.rows())
            .save(&path)
            .unwrap();
    }
    data.with_extension("json")
}

fn scenario(dir: &Path, model: Option<&str>) -> Scenario {
    let comp = model.map_or(String::new(), |m| {
        format!("[slave.compensation]\nmodel = \"{m}.json\"\ncontact_threshold_n = 0.6\n")
    });
    let text = format!(
        "[slave.robot]\nkind = \"spring-wall\"\nstart_rpy_deg = [180.0, 0.0, 0.0]\n\
         [slave.sensor]\nkind = \"simulated\"\nhardware = \"dyn.json\"\n{comp}"
    );
    let path = dir.join(format!("session-{}.toml", model.unwrap_or("raw")));
    std::fs::write(&path, text).unwrap();
    Scenario::load(&path).unwrap()
}

#[test]
fn the_session_feeds_back_the_compensated_force() {
    let dir = scratch("compensation-session");
    models(&dir);
    let ideal = session::run(&Scenario::default(), None).unwrap().metrics;
    let raw = session::run(&scenario(&dir, None), None).unwrap().metrics;
    println!(
        "ideal sensor: max env {:.2} N; raw reading: error RMS {:.3} N (max env {:.2} N)",
        ideal.max_env_force_n, raw.compensation_error_rms_n, raw.max_env_force_n
    );
    assert!(raw.compensation_error_rms_n > 5.0, "the 1.2 kg tool shows");
    for m in ["ls", "inertial"] {
        let r = session::run(&scenario(&dir, Some(m)), None)
            .unwrap()
            .metrics;
        println!(
            "{m}: compensated − true contact RMS {:.3} N, max {:.3} N; max env {:.2} N, \
             rendered − α_F·env RMS {:.3} N",
            r.compensation_error_rms_n,
            r.compensation_error_max_n,
            r.max_env_force_n,
            r.force_error_rms_n
        );
        assert!(r.compensation_error_rms_n < 0.5, "{m}: {r:?}");
        assert!(
            (r.max_env_force_n - ideal.max_env_force_n).abs() < 1.5,
            "{m}: {r:?}"
        );
        // With the contact threshold above the compensated noise, contact is flagged about
        // as often as with the ideal sensor.
        let (c, c0) = (r.contact_fraction, ideal.contact_fraction);
        println!("  contact {c:.3} of the time (ideal sensor {c0:.3})");
        assert!((c - c0).abs() < 0.1, "{m}: {r:?}");
    }
}

fn run_slave(dir: &Path, comp: Option<&str>) -> (bool, String, Option<serde_json::Value>) {
    let comp = comp.map_or(String::new(), |c| format!("[compensation]\n{c}\n"));
    let cfg = dir.join("slave.toml");
    std::fs::write(
        &cfg,
        format!(
            "[robot]\nkind = \"spring-wall\"\nstart_rpy_deg = [180.0, 0.0, 0.0]\n\
             [sensor]\nkind = \"simulated\"\nhardware = \"dyn.json\"\n{comp}"
        ),
    )
    .unwrap();
    let summary = dir.join("summary.json");
    let _ = std::fs::remove_file(&summary);
    let listen = format!("tcp/127.0.0.1:{}", free_port());
    let o = Command::new(bin("teleop-slave"))
        .args(["run", "--config"])
        .arg(&cfg)
        .args(["--listen", &listen, "--duration", "0.6", "--summary-json"])
        .arg(&summary)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&o.stdout).to_string() + &String::from_utf8_lossy(&o.stderr);
    let s = summary.exists().then(|| read_summary(&summary));
    (o.status.success(), text, s)
}

#[test]
fn teleop_slave_run_loads_the_model_from_its_config_and_refuses_a_bad_one() {
    let dir = scratch("compensation-run");
    models(&dir);
    let force =
        |s: &Option<serde_json::Value>| s.as_ref().unwrap()["status"]["force_n"].as_f64().unwrap();
    let (ok, text, raw) = run_slave(&dir, None);
    assert!(ok, "{text}");
    let (ok, text, comp) = run_slave(&dir, Some("model = \"ls.json\""));
    assert!(ok && text.contains("tool compensation: ls model"), "{text}");
    println!(
        "force at rest: raw {:.3} N, compensated {:.3} N",
        force(&raw),
        force(&comp)
    );
    assert!(force(&raw) > 8.0 && force(&comp) < 0.5);
    let (ok, text, _) = run_slave(&dir, Some("model = \"missing.json\""));
    assert!(
        !ok && text.contains("`compensation.model`") && text.contains("missing.json"),
        "{text}"
    );
    std::fs::write(
        dir.join("bad.json"),
        "{\"format\": \"teleop-tool-model\", \"version\": 9}",
    )
    .unwrap();
    let (ok, text, _) = run_slave(&dir, Some("model = \"bad.json\""));
    assert!(!ok && text.contains("version Some(9)"), "{text}");
    let calib = "model = \"ls.json\"\ncalibration = \"no-calib.json\"";
    let (ok, text, _) = run_slave(&dir, Some(calib));
    assert!(
        !ok && text.contains("`compensation.calibration`") && text.contains("no-calib.json"),
        "{text}"
    );
}
