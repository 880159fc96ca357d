//! `teleop-sim link` between a real slave and a real master: three processes on loopback
//! over real Zenoh sessions, the sites with the shipped `*-via-link.toml` files (both
//! connect to the link), the link with a `link.toml` written into a scratch folder. The
//! sites measure the link with their own echo statistics; the link reports what it did.
//!
//! The tests run one at a time (each starts two 1 kHz sites and the link on a 2-core
//! machine); together about 30 s.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::Mutex;
use std::time::{Duration, Instant};

use serde_json::Value;
use teleop_shared::msg::{FaultFlags, Site, SiteStatus};
use teleop_tests::{bin, config_file, free_port, read_summary, scratch, Observer, Proc};

static SERIAL: Mutex<()> = Mutex::new(());

const SLAVE_STATUS: &str = "teleop/default/slave/status";
const MASTER_STATUS: &str = "teleop/default/master/status";
/// `safety.input_timeout_ms` of the shipped site configurations.
const TIMEOUT_MS: f64 = 100.0;
/// How late a site's watchdog may see a trip on this 2-core machine (its check runs once
/// per tick, and a tick is now and then 10–20 ms late; see multi_process.rs).
const TRIP_JITTER_MS: f64 = 25.0;
/// The link's two directions, as its file and summary name them.
const DIRECTIONS: [&str; 2] = ["master_to_slave", "slave_to_master"];
/// Seconds the slave and the master run in the delay and loss tests.
const SHORT: [f64; 2] = [6.5, 5.0];

fn ep(port: u16) -> String {
    format!("tcp/127.0.0.1:{port}")
}

fn logs(procs: &[&Proc]) -> String {
    procs
        .iter()
        .map(|p| format!("--- {} ---\n{}", p.log.display(), p.output()))
        .collect()
}

/// Writes `dir/link.toml` (listening on `port`, then `body`) and starts the link; returns
/// once it bridges (its start line is out).
fn start_link(dir: &Path, port: u16, body: &str, args: &[&str]) -> Proc {
    let cfg = dir.join("link.toml");
    let text = format!(
        "seed = 11\n\n[zenoh]\nlisten = [\"{}\"]\n\n{body}",
        ep(port)
    );
    std::fs::write(&cfg, text).unwrap();
    let log = dir.join("link.log");
    let out = std::fs::File::create(&log).unwrap();
    let child = Command::new(bin("teleop-sim"))
        .arg("link")
        .arg("--config")
        .arg(&cfg)
        .arg("--summary-json")
        .arg(dir.join("link.json"))
        .args(args)
        .stdin(Stdio::null())
        .stdout(out.try_clone().unwrap())
        .stderr(out)
        .spawn()
        .unwrap();
    let link = Proc { child, log };
    let t0 = Instant::now();
    while !link.output().contains("teleop-sim link:") {
        assert!(t0.elapsed() < Duration::from_secs(10), "{}", link.output());
        std::thread::sleep(Duration::from_millis(20));
    }
    link
}

/// Starts a site with its `*-via-link.toml`, connecting to the link on `port`.
fn start_site(site: Site, dir: &Path, port: u16, seconds: f64, extra: &[&str]) -> Proc {
    let (binary, label) = match site {
        Site::Master => ("teleop-master", "master"),
        Site::Slave => ("teleop-slave", "slave"),
    };
    let (connect, duration) = (ep(port), seconds.to_string());
    let summary = dir.join(format!("{label}.json"));
    let mut args = vec!["--connect", &connect, "--duration", &duration];
    args.extend_from_slice(&["--summary-json", summary.to_str().unwrap()]);
    args.extend_from_slice(extra);
    let cfg = config_file(&format!("{label}-via-link.toml"));
    Proc::start(binary, &cfg, &args, dir, label)
}

/// The three processes of a run and where their summaries go.
struct Trio {
    dir: PathBuf,
    link: Proc,
    slave: Proc,
    master: Proc,
}

impl Trio {
    /// The link (`body` of its file), then the slave, then the master, which stops first;
    /// `seconds` and `site_args` are the slave's and the master's.
    fn start(
        test: &str,
        body: &str,
        link_args: &[&str],
        seconds: [f64; 2],
        site_args: [&[&str]; 2],
    ) -> Self {
        let dir = scratch(test);
        let port = free_port();
        let link = start_link(&dir, port, body, link_args);
        let slave = start_site(Site::Slave, &dir, port, seconds[0], site_args[0]);
        let master = start_site(Site::Master, &dir, port, seconds[1], site_args[1]);
        Self {
            dir,
            link,
            slave,
            master,
        }
    }

    fn logs(&self) -> String {
        logs(&[&self.link, &self.slave, &self.master])
    }

    /// Waits for both sites to finish; returns their summaries (slave, master).
    fn wait_sites(&mut self) -> (Value, Value) {
        let m = self.master.wait_exit(Duration::from_secs(30));
        let s = self.slave.wait_exit(Duration::from_secs(30));
        let log = self.logs();
        assert!(
            m.success() && s.success(),
            "master {m:?}, slave {s:?}\n{log}"
        );
        let s = read_summary(&self.dir.join("slave.json"));
        let m = read_summary(&self.dir.join("master.json"));
        (s, m)
    }

    /// Waits for the link to end by itself; returns its summary.
    fn wait_link(&mut self) -> Value {
        let status = self.link.wait_exit(Duration::from_secs(30));
        assert!(status.success(), "link: {status:?}\n{}", self.logs());
        read_summary(&self.dir.join("link.json"))
    }
}

fn f(v: &Value, path: &str) -> f64 {
    path.split('.')
        .fold(v, |v, k| &v[k])
        .as_f64()
        .unwrap_or_else(|| panic!("no number at {path} in {v}"))
}

/// A link body with the same `per_direction` text (`DIR` standing for the table) in both
/// directions.
fn both_ways(per_direction: &str) -> String {
    DIRECTIONS
        .iter()
        .map(|d| format!("[{d}]\n{}\n", per_direction.replace("DIR", d)))
        .collect()
}

/// The link's own figures: each control sample left 20 ms after it arrived.
fn check_link_delay(l: &Value, log: &str) {
    for dir in DIRECTIONS {
        let c = &l[dir]["control"];
        let (p50, p99) = (f(c, "delay_p50_us"), f(c, "delay_p99_us"));
        let (late50, late99) = (f(c, "late_p50_us"), f(c, "late_p99_us"));
        println!(
            "link {dir}: delay p50 {p50:.1} µs p99 {p99:.1} µs; late p50 {late50:.1} µs p99 \
             {late99:.1} µs; {} delivered",
            c["delivered"]
        );
        assert!(c["delivered"].as_u64().unwrap() > 3000, "{dir}: {c}\n{log}");
        // The target: the median within 0.5 ms of the configured delay.
        assert!((p50 - 20_000.0).abs() <= 500.0, "{dir} p50 {p50} µs\n{log}");
        // The idle-machine target is ±2 ms at p99 (measured here: 20.03 to 20.26 ms idle,
        // 20.9 to 21.1 ms with both cores kept busy); other builds and tests share these 2
        // cores and can delay a wake-up by a scheduler slice, so the assertion allows 5 ms.
        assert!(
            (p99 - 20_000.0).abs() <= 5_000.0,
            "{dir} p99 {p99} µs\n{log}"
        );
    }
}

/// The sites' own echo statistics: 40 ms round trip, 20 ms each way.
fn check_site_delays(s: &Value, m: &Value, log: &str) {
    let link = &m["status"]["link"];
    let (rtt, net) = (f(link, "rtt_p50_us"), f(link, "rtt_net_p50_us"));
    let (owd_in, owd_out) = (f(link, "owd_in_p50_us"), f(link, "owd_out_p50_us"));
    let slave_in = f(&s["status"]["link"], "owd_in_p50_us");
    println!(
        "master: rtt p50 {rtt} µs (network {net} µs), one-way in {owd_in} µs out {owd_out} \
         µs; slave one-way in {slave_in} µs"
    );
    // Round trip = 2 × 20 ms + four loopback Zenoh hops + the slave's hold (< 1 tick, not
    // in the network figure). The sites' histograms have 3 % buckets (1.05 ms wide at
    // 40 ms, 0.52 ms at 20 ms): measured here, network 40.37 ms idle and 41.42 ms (the
    // next bucket) with both cores busy, round trip 40.37 or 41.42 ms idle, one-way
    // 20.19 ms idle and 20.71 ms busy. The bounds allow one bucket more.
    assert!((39_400.0..=43_000.0).contains(&rtt), "rtt {rtt} µs\n{log}");
    assert!(
        (39_400.0..=42_500.0).contains(&net),
        "network rtt {net} µs\n{log}"
    );
    for (what, v) in [("in", owd_in), ("out", owd_out), ("slave in", slave_in)] {
        assert!(
            (19_600.0..=21_300.0).contains(&v),
            "one-way {what} {v} µs\n{log}"
        );
    }
    assert_eq!(link["rejected"].as_u64(), Some(0), "{log}");
}

/// (1) 20 ms each way: the link's timer releases each sample 20 ms after it arrived, and
/// the sites' own echoes show the round trip and the one-way delays.
#[test]
fn a_20_ms_link_delays_each_way_by_20_ms_as_both_sides_measure() {
    let _g = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let body = both_ways("delay_ms = 20.0");
    let link_args = ["--duration", "7.5"];
    let mut t = Trio::start("link-delay", &body, &link_args, SHORT, [&[], &[]]);
    let (s, m) = t.wait_sites();
    let l = t.wait_link();
    let log = t.logs();
    check_link_delay(&l, &log);
    check_site_delays(&s, &m, &log);
}

/// Whether `n` losses of `offered` samples are within four standard deviations (plus
/// `slack`) of probability `p`.
fn loss_within(n: f64, offered: f64, p: f64, slack: f64) -> bool {
    let sigma = (p * (1.0 - p) / offered).sqrt();
    (n / offered - p).abs() <= 4.0 * sigma + slack
}

/// The link's loss count in `dir` and the receiving site's (`site`, named `name`).
fn check_loss(l: &Value, dir: &str, site: &Value, name: &str, log: &str) {
    let c = &l[dir]["control"];
    let (offered, lost) = (f(c, "offered"), f(c, "lost"));
    let sl = &site["status"]["link"];
    let (site_lost, received) = (f(sl, "lost"), f(sl, "received"));
    let seen = site_lost / (site_lost + received);
    println!(
        "{dir}: link lost {lost} of {offered} ({:.2} %); the {name} counted {site_lost} lost \
         of {} ({:.2} %)",
        100.0 * lost / offered,
        site_lost + received,
        100.0 * seen
    );
    assert!(offered > 3000.0, "{dir}: {c}\n{log}");
    assert!(loss_within(lost, offered, 0.10, 0.0), "{dir}: {c}\n{log}");
    // The site counts the gaps between the first and last sample it received, plus any
    // loss of the loopback itself: 1 % more slack.
    let site_ok = loss_within(site_lost, site_lost + received, 0.10, 0.01);
    assert!(site_ok, "{name}: {sl}\n{log}");
    // The same draws seen from both ends (the slave runs longer than the master, so
    // compare fractions, not counts).
    let at_link = lost / offered;
    assert!(
        (seen - at_link).abs() <= 0.01,
        "{name} {seen} vs link {at_link}\n{log}"
    );
}

/// (2) 10 % Bernoulli loss each way: the link's counts and the sites' sequence counts both
/// show it. The link is stopped by SIGTERM, which still writes its report.
#[test]
fn a_10_percent_loss_is_counted_by_the_link_and_seen_by_both_sites() {
    let _g = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let body = both_ways("delay_ms = 2.0\n[DIR.loss]\nmodel = \"bernoulli\"\npercent = 10.0");
    let mut t = Trio::start("link-loss", &body, &[], SHORT, [&[], &[]]);
    let (s, m) = t.wait_sites();
    t.link.signal("TERM");
    let l = t.wait_link();
    let log = t.logs();
    let printed = t.link.output();
    assert!(printed.contains("slave→master (configured"), "{log}");
    check_loss(&l, "master_to_slave", &s, "slave", &log);
    check_loss(&l, "slave_to_master", &m, "master", &log);
}

fn engaged(s: &SiteStatus) -> bool {
    s.uptime_s > 0.5
        && !s.faults.has(FaultFlags::HOLDING)
        && !s.faults.has(FaultFlags::WAITING_FOR_PEER)
}

/// A status of `site` sent at or after `from_ns` that satisfies `pred`, among those the
/// observer has seen.
fn seen(
    obs: &Observer,
    site: Site,
    from_ns: u64,
    what: &str,
    pred: impl Fn(&SiteStatus) -> bool,
) -> SiteStatus {
    obs.wait_for(Duration::from_millis(50), what, |s| {
        s.site == site && s.header.sent_ns >= from_ns && pred(s)
    })
    .unwrap_or_else(|e| panic!("{site}: {e}"))
    .1
}

fn ms_after(t_ns: u64, origin_ns: u64) -> f64 {
    (t_ns as f64 - origin_ns as f64) / 1e6
}

/// What `site` did around the outage `from..to` (ns on the common clock), as its statuses
/// say: engaged before, tripped within its watchdog, peer lost after the lease, engaged
/// again after.
fn check_reactions(obs: &Observer, site: Site, from: u64, to: u64, log: &str) {
    let before = seen(obs, site, 0, "engaged before the outage", |s| {
        engaged(s) && s.header.sent_ns < from
    });
    assert_eq!(before.trips, 0, "{site} tripped before the outage\n{log}");
    let tripped = seen(obs, site, from, "a watchdog trip", |s| {
        s.trips >= 1 && s.faults.has(FaultFlags::HOLDING)
    });
    let trip_at = ms_after(tripped.last_trip_ns.unwrap(), from);
    let age = tripped.last_trip_age_ns.unwrap() as f64 / 1e6;
    let lost = seen(obs, site, from, "the peer lost", |s| {
        s.faults.has(FaultFlags::PEER_LOST)
    });
    let lost_at = ms_after(lost.header.sent_ns, from);
    let back_at = ms_after(
        seen(obs, site, to, "re-engaged", engaged).header.sent_ns,
        to,
    );
    println!(
        "{site}: tripped {trip_at:.1} ms into the outage (input age {age:.1} ms), peer lost in \
         a status sent {lost_at:.1} ms in, re-engaged in a status sent {back_at:.1} ms after it"
    );
    // The last samples sent before the outage still arrive 5 ms into it.
    let trip_ok = trip_at <= TIMEOUT_MS + 5.0 + TRIP_JITTER_MS;
    assert!(trip_ok, "{site} trip {trip_at} ms\n{log}");
    assert!(
        age <= TIMEOUT_MS + TRIP_JITTER_MS,
        "{site} input age {age} ms\n{log}"
    );
    assert!(
        lost.header.sent_ns < to,
        "{site}: peer lost only after the outage\n{log}"
    );
    // Not before the lease; within it plus a status period (10 Hz) and margin.
    let lost_ok = (495.0..=500.0 + 100.0 + 150.0).contains(&lost_at);
    assert!(lost_ok, "{site} peer lost {lost_at} ms\n{log}");
    assert!(
        back_at < 1000.0,
        "{site} re-engaged {back_at} ms after\n{log}"
    );
}

/// The link's side of the outage: both proxy tokens withdrawn at the lease, and the
/// samples of the 2 s dropped.
fn check_link_outage(l: &Value, log: &str) {
    let withdrawn: Vec<f64> = l["liveliness"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|e| e["reason"] == "outage-beyond-lease")
        .map(|e| e["at_s"].as_f64().unwrap())
        .collect();
    assert_eq!(withdrawn.len(), 2, "{}", l["liveliness"]);
    let at_lease = withdrawn.iter().all(|&t| (4.5..4.56).contains(&t));
    assert!(at_lease, "{withdrawn:?}");
    for dir in DIRECTIONS {
        let parted = l[dir]["control"]["partitioned"].as_u64().unwrap();
        assert!(parted > 1800, "{dir}: {parted} partitioned\n{log}");
    }
}

/// (3) A 2-s partition in both directions, from 4 s to 6 s of the link's clock: the slave
/// holds and the master fades within their watchdog time, both see the peer lost once the
/// outage passes the lease, and both re-engage when it ends. The sites also listen on a
/// port of their own, for the test's observer.
#[test]
fn an_outage_in_the_link_makes_the_slave_hold_and_the_master_fade_then_both_recover() {
    let _g = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let body =
        both_ways("delay_ms = 5.0\nlease_ms = 500.0\n[[DIR.outages]]\nfrom_s = 4.0\nto_s = 6.0");
    let (sl, ml) = (ep(free_port()), ep(free_port()));
    let site_args: [&[&str]; 2] = [&["--listen", &sl], &["--listen", &ml]];
    let mut t = Trio::start(
        "link-outage",
        &body,
        &["--duration", "9.5"],
        [8.5, 7.5],
        site_args,
    );
    let obs = Observer::connect(&[sl.clone(), ml.clone()], &[SLAVE_STATUS, MASTER_STATUS]);
    let (s, m) = t.wait_sites();
    let l = t.wait_link();
    let log = t.logs();
    let origin = l["origin_unix_ns"].as_u64().unwrap();
    let (from, to) = (origin + 4_000_000_000, origin + 6_000_000_000);
    for site in [Site::Slave, Site::Master] {
        check_reactions(&obs, site, from, to, &log);
    }
    for (site, v) in [("slave", &s), ("master", &m)] {
        let trips = v["status"]["trips"].as_u64().unwrap();
        assert!(trips >= 1, "{site}: {v}\n{log}");
    }
    check_link_outage(&l, &log);
}
