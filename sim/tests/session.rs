//! The embedded session: deterministic, closed-loop, and the command a new user runs.

mod common;
use common::scratch;
use std::process::Command;

use teleop_sim::scenario::Scenario;
use teleop_sim::session;

#[test]
fn the_same_scenario_gives_the_same_bytes() {
    let dir = scratch("det");
    let mut sc = Scenario::default();
    sc.session.duration_s = 3.0;
    let (a, b) = (dir.join("a.csv"), dir.join("b.csv"));
    session::run(&sc, Some(&a)).unwrap();
    session::run(&sc, Some(&b)).unwrap();
    let (a, b) = (std::fs::read(a).unwrap(), std::fs::read(b).unwrap());
    assert!(a.len() > 100_000, "trace has {} bytes", a.len());
    assert_eq!(a, b);
}

#[test]
fn force_flows_back_scaled_and_the_slave_follows() {
    let r = session::run(&Scenario::default(), None).unwrap();
    let m = &r.metrics;
    assert!(m.max_env_force_n > 2.0, "the tool presses the wall: {m:?}");
    assert!(
        m.contact_fraction > 0.2 && m.contact_fraction < 0.8,
        "{m:?}"
    );
    // Rendered = α_F × environment, one period late.
    assert!(
        (m.max_rendered_force_n - 0.5 * m.max_env_force_n).abs() < 0.1,
        "{m:?}"
    );
    assert!(m.force_error_rms_n < 0.05, "{m:?}");
    assert!(m.following_fraction > 0.95, "{m:?}");
    assert!(m.tracking_rms_mm < 5.0, "{m:?}");
    assert!(r.master.status.link.answered_fraction > 0.999);
    assert_eq!(r.slave.status.link.rejected, 0);
    assert_eq!(r.master.status.trips + r.slave.status.trips, 0);
}

#[test]
fn the_readme_command_runs_and_says_where_it_wrote() {
    let dir = scratch("cli");
    let out = Command::new(env!("CARGO_BIN_EXE_teleop-sim"))
        .args(["session", "--duration", "2", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{text}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        text.contains("── session ──") && text.contains("master summary"),
        "{text}"
    );
    let summary = dir.join("summary.json");
    assert!(
        text.contains(&format!("wrote {}", summary.display())),
        "{text}"
    );
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(summary).unwrap()).unwrap();
    assert!((json["metrics"]["simulated_s"].as_f64().unwrap() - 2.0).abs() < 1e-9);
    assert!(dir.join("trace.csv").exists());
}

#[test]
fn a_bad_scenario_is_refused_with_its_line() {
    let dir = scratch("bad");
    let f = dir.join("s.toml");
    std::fs::write(
        &f,
        "[session]\nduration_s = 2.0\n[slave.robot]\nkind = \"spring-wall\"\nmass_kg = 0.0\n",
    )
    .unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_teleop-sim"))
        .args(["session", "--scenario"])
        .arg(&f)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(
        err.contains(&format!("{}:5: key `slave.robot.mass_kg`", f.display())),
        "{err}"
    );
}

#[test]
fn a_modelled_sigma7_and_phantom_omni_close_the_loop_through_the_same_traits() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../config/session-sigma7.toml");
    let mut sc = Scenario::load(std::path::Path::new(path)).unwrap();
    let r = session::run(&sc, None).unwrap();
    let m = &r.metrics;
    assert!(m.max_env_force_n > 2.0 && m.contact_fraction > 0.2, "{m:?}");
    assert!(
        (m.max_rendered_force_n - 0.5 * m.max_env_force_n).abs() < 0.2,
        "{m:?}"
    );
    assert!(m.following_fraction > 0.9, "{m:?}");
    // The Omni renders at most its 3.3 N peak, whatever the slave feels.
    if let teleop_master::config::DeviceSection::Haptic(h) = &mut sc.master.device {
        h.model = teleop_plants::devices::DeviceModel::PhantomOmni;
    }
    sc.master.haptics.force_scale = 1.0;
    let r = session::run(&sc, None).unwrap();
    assert!(
        r.metrics.max_rendered_force_n <= 3.3 + 1e-9,
        "{:?}",
        r.metrics
    );
    assert!(r.metrics.max_env_force_n > 3.3, "{:?}", r.metrics);
}
