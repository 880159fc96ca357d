//! `[link]` in scenario files: the four-state loss model, profiles and per-stream
//! overrides load as written, and a bad value is refused with the file, the line and the
//! full key (`link.master_to_slave.profile[1].loss.p13_percent`).

mod common;
use common::scratch;

use teleop_shared::transport::Stream;
use teleop_sim::impair::{LossConfig, Schedule};
use teleop_sim::scenario::Scenario;

/// Writes `text` as a scenario file and loads it.
fn load(name: &str, text: &str) -> (Result<Scenario, String>, String) {
    let path = scratch(name).join("scenario.toml");
    std::fs::write(&path, text).unwrap();
    let shown = path.display().to_string();
    (Scenario::load(&path).map_err(|e| e.to_string()), shown)
}

const PROFILE: &str = "\
[link.master_to_slave]
delay_ms = 0.0

[[link.master_to_slave.profile]]
at_s = 0.0
ramp_s = 60.0
delay_ms = 500.0

[[link.master_to_slave.profile]]
at_s = 60.0
outage_s = 2.0

[[link.master_to_slave.profile]]
at_s = 62.0
[link.master_to_slave.profile.loss]
model = \"four-state\"
p13_percent = 5.0

[link.master_to_slave.status]
delay_ms = 80.0
[link.master_to_slave.status.jitter]
ms = 4.0
";

#[test]
fn a_profile_and_a_status_override_load_as_written() {
    let (sc, _) = load("profile-ok", PROFILE);
    let d = sc.unwrap().link.master_to_slave;
    assert_eq!(d.profile.len(), 3);
    assert_eq!(d.profile[1].outage_s, Some(2.0));
    // netem's defaults for `loss state 5%`.
    assert_eq!(
        d.profile[2].loss,
        Some(LossConfig::FourState {
            p13_percent: 5.0,
            p31_percent: 95.0,
            p32_percent: 0.0,
            p23_percent: 100.0,
            p14_percent: 0.0,
        })
    );
    let status = d.for_stream(Stream::Status);
    assert_eq!((status.delay_ms, status.jitter.ms), (80.0, 4.0));
    assert_eq!(
        status.profile, d.profile,
        "the direction's profile applies too"
    );
    let control = d.for_stream(Stream::Control);
    assert_eq!((control.delay_ms, control.jitter.ms), (0.0, 0.0));
    assert_eq!(Schedule::new(&control).at(30.0).delay_ms, 250.0);
}

/// `PROFILE` with `old` replaced by `new`, loaded: the error.
fn broken(name: &str, old: &str, new: &str) -> (String, String) {
    assert!(PROFILE.contains(old), "{old}");
    let (sc, path) = load(name, &PROFILE.replacen(old, new, 1));
    (sc.unwrap_err(), path)
}

#[test]
fn a_bad_loss_value_in_a_segment_names_file_line_and_key() {
    let (e, path) = broken("bad-p13", "p13_percent = 5.0", "p13_percent = 150.0");
    let want = format!("{path}:17: key `link.master_to_slave.profile[2].loss.p13_percent`");
    assert!(e.starts_with(&want), "expected {want} in: {e}");
    assert!(e.contains("percentage"), "{e}");
}

#[test]
fn four_state_probabilities_leaving_a_state_may_not_exceed_one() {
    let (e, path) = broken(
        "bad-sum",
        "p13_percent = 5.0",
        "p13_percent = 5.0\np31_percent = 80.0\np32_percent = 30.0",
    );
    let want = format!("{path}:19: key `link.master_to_slave.profile[2].loss.p32_percent`");
    assert!(e.starts_with(&want), "expected {want} in: {e}");
}

#[test]
fn segments_out_of_order_name_the_late_one() {
    let (e, path) = broken("order", "at_s = 62.0", "at_s = 30.0");
    let want = format!("{path}:14: key `link.master_to_slave.profile[2].at_s`");
    assert!(e.starts_with(&want), "expected {want} in: {e}");
    assert!(e.contains("increasing"), "{e}");
    // A segment may not start inside the previous one's ramp.
    let (e, path) = broken("ramp", "at_s = 60.0", "at_s = 50.0");
    let want = format!("{path}:10: key `link.master_to_slave.profile[1].at_s`");
    assert!(e.starts_with(&want), "expected {want} in: {e}");
    assert!(e.contains("ramp"), "{e}");
}

#[test]
fn a_bad_override_names_the_stream_table() {
    let (e, path) = broken("override", "ms = 4.0", "ms = -4.0");
    let want = format!("{path}:22: key `link.master_to_slave.status.jitter.ms`");
    assert!(e.starts_with(&want), "expected {want} in: {e}");
}

#[test]
fn an_unknown_key_in_a_segment_is_refused_with_its_line() {
    let (e, path) = broken("unknown", "outage_s = 2.0", "outage = 2.0");
    assert!(e.starts_with(&format!("{path}:11:")), "{e}");
    assert!(e.contains("outage"), "{e}");
}

#[test]
fn correlated_bernoulli_loss_reads_netems_old_syntax() {
    let text =
        "[link.slave_to_master.loss]\nmodel = \"bernoulli\"\npercent = 5.0\ncorrelation = 0.25\n";
    let (sc, _) = load("correlated", text);
    assert_eq!(
        sc.unwrap().link.slave_to_master.loss,
        LossConfig::CorrelatedBernoulli {
            percent: 5.0,
            correlation: 0.25
        }
    );
    let (e, path) = load("correlated-bad", &text.replace("0.25", "2.0"));
    let want = format!("{path}:4: key `link.slave_to_master.loss.correlation`");
    assert!(e.unwrap_err().starts_with(&want));
}

#[test]
fn the_commented_examples_of_the_degraded_scenario_load() {
    // Between `# >>> example` and `# <<< example`, every line is `# ` and TOML.
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let text = std::fs::read_to_string(root.join("config/session-degraded.toml")).unwrap();
    let mut out = Vec::new();
    let mut inside = false;
    for line in text.lines() {
        match line.trim() {
            "# >>> example" => inside = true,
            "# <<< example" => inside = false,
            _ if inside => out.push(line.strip_prefix("# ").unwrap_or(line).to_string()),
            _ => out.push(line.to_string()),
        }
    }
    assert!(out.len() == text.lines().count() - 2 * text.matches("# >>> example").count());
    assert!(text.contains("# >>> example"));
    let (sc, _) = load("degraded-examples", &out.join("\n"));
    let link = sc.unwrap().link;
    assert_eq!(link.slave_to_master.profile.len(), 3);
    assert!(link.master_to_slave.status.is_some());
}
