//! Sessions over an impaired in-process link (`[link]` of a scenario), deterministic on the
//! virtual clock: the sites' own link statistics see what the link did, a partition makes
//! the slave hold and the master fade, and nothing jumps when it heals.

mod common;
use common::scratch;
use std::path::Path;

use teleop_sim::impair::{DirectionConfig, LossConfig, Outage};
use teleop_sim::scenario::Scenario;
use teleop_sim::session::{self, SessionResult};

fn scenario(m2s: DirectionConfig, s2m: DirectionConfig, seconds: f64) -> Scenario {
    let mut sc = Scenario::default();
    sc.session.duration_s = seconds;
    sc.link.seed = 42;
    sc.link.master_to_slave = m2s;
    sc.link.slave_to_master = s2m;
    sc
}

fn delayed(ms: f64) -> DirectionConfig {
    DirectionConfig {
        delay_ms: ms,
        ..DirectionConfig::default()
    }
}

#[test]
fn the_sites_measure_the_configured_round_trip() {
    let r = session::run(&scenario(delayed(30.0), delayed(20.0), 5.0), None).unwrap();
    let net = r.master.status.link.rtt_net_p50_us.unwrap();
    // 30 + 20 ms on the wire; the site's echo arithmetic removes the slave's hold time.
    assert!(
        (net - 50_000.0).abs() < 1_500.0,
        "network round trip {net} µs"
    );
    assert_eq!(r.link_master_to_slave.lost, 0);
}

#[test]
fn the_sites_count_the_loss_the_link_made() {
    let lossy = DirectionConfig {
        loss: LossConfig::Bernoulli { percent: 20.0 },
        ..DirectionConfig::default()
    };
    let r = session::run(&scenario(lossy.clone(), lossy, 10.0), None).unwrap();
    let c = r.link_master_to_slave;
    let rate = c.lost as f64 / c.offered as f64;
    assert!((rate - 0.2).abs() < 0.02, "link lost {rate}");
    // The slave's sequence tracker sees the same gaps (the last few may still be in flight).
    let seen = r.slave.status.link.lost;
    assert!(
        seen.abs_diff(c.lost) <= 2,
        "slave counted {seen}, link dropped {}",
        c.lost
    );
}

#[test]
fn corrupted_samples_are_refused_by_the_codec_and_counted() {
    let noisy = DirectionConfig {
        corrupt_percent: 5.0,
        ..DirectionConfig::default()
    };
    let r = session::run(&scenario(noisy, DirectionConfig::default(), 5.0), None).unwrap();
    let c = r.link_master_to_slave;
    assert!(c.corrupted > 150, "{c:?}");
    assert_eq!(
        r.slave.status.link.rejected, c.corrupted,
        "every flipped bit is refused"
    );
}

/// Per-tick columns of the trace.
struct Tick {
    t: f64,
    target: [f64; 3],
    rendered_z: f64,
    following: bool,
}

fn ticks(trace: &Path) -> Vec<Tick> {
    let mut r = csv::Reader::from_path(trace).unwrap();
    let h = r.headers().unwrap().clone();
    let col = |n: &str| h.iter().position(|c| c == n).unwrap();
    let (t, tx, ty, tz, rz, f) = (
        col("t"),
        col("target_x"),
        col("target_y"),
        col("target_z"),
        col("rendered_force_z"),
        col("following"),
    );
    r.records()
        .map(|rec| {
            let rec = rec.unwrap();
            let v = |i: usize| rec[i].parse::<f64>().unwrap();
            Tick {
                t: v(t),
                target: [v(tx), v(ty), v(tz)],
                rendered_z: v(rz),
                following: rec[f] == *"1",
            }
        })
        .collect()
}

#[test]
fn a_partition_holds_the_slave_fades_the_master_and_heals_without_a_jump() {
    let cut = DirectionConfig {
        outages: vec![Outage {
            from_s: 2.0,
            to_s: 4.0,
        }],
        ..DirectionConfig::default()
    };
    let dir = scratch("partition");
    let trace = dir.join("trace.csv");
    let r: SessionResult = session::run(&scenario(cut.clone(), cut, 7.0), Some(&trace)).unwrap();
    let ticks = ticks(&trace);
    let at = |s: f64| ticks.iter().position(|k| k.t >= s - 1e-9).unwrap();
    assert!(ticks[at(1.99)].following, "following before the cut");
    // The slave holds within its 100 ms watchdog (plus a tick), and stays held.
    let held = at(2.101);
    assert!(ticks[held..at(4.0)].iter().all(|k| !k.following));
    let frozen = ticks[held].target;
    assert!(
        ticks[held..at(4.0)].iter().all(|k| k.target == frozen),
        "the robot holds"
    );
    // The master fades its force over 50 ms once its own watchdog trips (100 ms).
    assert!(ticks[at(2.151)..at(4.0)]
        .iter()
        .all(|k| k.rendered_z == 0.0));
    // Healed: following again, the target moves on from where it held, the force fades in.
    let back = at(4.2);
    assert!(ticks[back].following, "following again after the partition");
    let steps = ticks[at(3.9)..at(4.5)].windows(2).map(|w| {
        let d: f64 = (0..3)
            .map(|i| (w[1].target[i] - w[0].target[i]).powi(2))
            .sum();
        d.sqrt()
    });
    let max_step = steps.fold(0.0, f64::max);
    assert!(
        max_step <= 0.5 * 1e-3 + 1e-9,
        "largest target step {max_step} m (speed limit)"
    );
    let force_steps = ticks[at(3.9)..at(4.5)]
        .windows(2)
        .map(|w| (w[1].rendered_z - w[0].rendered_z).abs());
    assert!(
        force_steps.fold(0.0, f64::max) < 0.2,
        "the force fades back in"
    );
    assert!(
        r.link_master_to_slave.partitioned > 1900,
        "{:?}",
        r.link_master_to_slave
    );
    assert!(r.slave.status.trips >= 1);
}

#[test]
fn a_bad_link_value_is_refused_with_its_file_line_and_key() {
    let dir = scratch("badlink");
    let path = dir.join("bad.toml");
    let text = "[link.master_to_slave]\ndelay_ms = 20.0\n\n[link.master_to_slave.loss]\nmodel = \"bernoulli\"\npercent = 120.0\n";
    std::fs::write(&path, text).unwrap();
    let e = Scenario::load(&path).unwrap_err().to_string();
    assert!(e.contains("bad.toml"), "{e}");
    assert!(e.contains("link.master_to_slave.loss.percent"), "{e}");
    assert!(e.contains("120"), "{e}");
    std::fs::write(&path, "[link.slave_to_master]\ndelay_msec = 20.0\n").unwrap();
    let e = Scenario::load(&path).unwrap_err().to_string();
    assert!(e.contains(":2:") && e.contains("delay_msec"), "{e}");
}
