//! SIGINT (Ctrl-C) and SIGTERM (`docker stop`, systemd) stop a site process cleanly, as
//! README says: exit status 0, the summary printed and written as JSON, the Zenoh session
//! closed within its timeout. Each test starts a real master–slave pair over TCP on
//! loopback, stops one site while its peer runs, then the other with its peer gone.
//!
//! The tests run one at a time (each starts two 1 kHz processes).

use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::Duration;

use teleop_shared::msg::Site;
use teleop_tests::{config_file, free_port, read_summary, scratch, Observer, Proc};

static SERIAL: Mutex<()> = Mutex::new(());

const SLAVE_STATUS: &str = "teleop/default/slave/status";
const MASTER_STATUS: &str = "teleop/default/master/status";

fn ep(port: u16) -> String {
    format!("tcp/127.0.0.1:{port}")
}

/// One site process with the file its summary goes to.
struct SiteProc {
    proc: Proc,
    summary: PathBuf,
    label: String,
}

/// A slave listening on one port and a master connecting to it (and listening on
/// another, for the observer), both running until stopped.
struct Pair {
    slave: SiteProc,
    master: SiteProc,
    _obs: Observer,
}

fn start(binary: &str, config: &str, args: &[&str], dir: &Path, label: &str) -> SiteProc {
    let summary = dir.join(format!("{label}.json"));
    let mut all = args.to_vec();
    all.extend_from_slice(&["--summary-json", summary.to_str().unwrap()]);
    let proc = Proc::start(binary, &config_file(config), &all, dir, label);
    SiteProc {
        proc,
        summary,
        label: label.to_string(),
    }
}

fn logs(sites: &[&SiteProc]) -> String {
    sites
        .iter()
        .map(|s| format!("--- {} ---\n{}", s.proc.log.display(), s.proc.output()))
        .collect()
}

/// Starts the pair and waits until both loops have run past their first report line
/// (`report_interval_s = 1` in the shipped configs).
fn start_pair(test: &str) -> Pair {
    let dir = scratch(test);
    let (sport, mport) = (free_port(), free_port());
    let (slisten, mlisten) = (ep(sport), ep(mport));
    let slave = start(
        "teleop-slave",
        "slave.toml",
        &["--listen", &slisten],
        &dir,
        "slave",
    );
    let margs = ["--connect", slisten.as_str(), "--listen", mlisten.as_str()];
    let master = start("teleop-master", "master.toml", &margs, &dir, "master");
    let obs = Observer::connect(&[slisten.clone(), mlisten], &[SLAVE_STATUS, MASTER_STATUS]);
    for which in [Site::Slave, Site::Master] {
        let what = format!("the {which} running");
        obs.wait_for(Duration::from_secs(20), &what, |s| {
            s.site == which && s.uptime_s > 1.3
        })
        .unwrap_or_else(|e| panic!("{e}\n{}", logs(&[&slave, &master])));
    }
    Pair {
        slave,
        master,
        _obs: obs,
    }
}

/// Sends `sig` to `site` and checks that it stopped cleanly.
fn stop_with(site: &mut SiteProc, sig: &str, other: &SiteProc) {
    site.proc.signal(sig);
    let status = site.proc.wait_exit(Duration::from_secs(20));
    let log = logs(&[site, other]);
    assert_eq!(status.code(), Some(0), "SIG{sig}: {status:?}\n{log}");
    let s = read_summary(&site.summary);
    assert_eq!(
        s["closed_cleanly"],
        serde_json::json!(true),
        "SIG{sig}\n{log}"
    );
    let ticks = s["status"]["loop_report"]["ticks"].as_u64().unwrap();
    assert!(ticks > 1000, "SIG{sig}: only {ticks} ticks\n{log}");
    let out = site.proc.output();
    assert!(
        out.contains("summary ──"),
        "SIG{sig}: no summary printed\n{log}"
    );
    assert!(out.contains("loop stopped after"), "SIG{sig}\n{log}");
    // Report lines still come out, printed off the loop thread.
    let line = format!("[{}] t=", site.label);
    assert!(out.contains(&line), "SIG{sig}: no report line\n{log}");
}

#[test]
fn sigterm_stops_the_slave_and_sigint_the_master_cleanly() {
    let _g = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let Pair {
        mut slave,
        mut master,
        _obs,
    } = start_pair("term-slave");
    stop_with(&mut slave, "TERM", &master);
    assert!(master.proc.running(), "{}", logs(&[&master]));
    stop_with(&mut master, "INT", &slave);
}

#[test]
fn sigterm_stops_the_master_and_sigint_the_slave_cleanly() {
    let _g = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let Pair {
        mut slave,
        mut master,
        _obs,
    } = start_pair("term-master");
    stop_with(&mut master, "TERM", &slave);
    assert!(slave.proc.running(), "{}", logs(&[&slave]));
    stop_with(&mut slave, "INT", &master);
}
