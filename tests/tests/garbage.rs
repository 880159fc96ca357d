//! Garbage published on the command key over a real Zenoh session, into a real slave
//! process: the slave counts and drops every bad sample (random bytes, truncated, bad CRC,
//! wrong version or kind, trailing bytes, non-finite numbers, a zero quaternion, out of
//! order, duplicated) and keeps running; a forged far-future sequence number is counted as
//! a jump and does not disable the stream.

use std::path::PathBuf;
use std::time::Duration;

use teleop_shared::msg::codec::{seal, CRC_LEN};
use teleop_shared::msg::{
    encode, Command, CommandFlags, FaultFlags, Feedback, FeedbackFlags, Header, Pose, Twist, Wrench,
};
use teleop_tests::{config_file, free_port, read_summary, scratch, Observer, Proc};
use zenoh::pubsub::Publisher;
use zenoh::qos::CongestionControl;
use zenoh::Wait;

const COMMAND: &str = "teleop/default/master/command";
const SLAVE_STATUS: &str = "teleop/default/slave/status";

fn command(seq: u64) -> Command {
    Command {
        header: Header { seq, sent_ns: 1 },
        echo: None,
        pose: Pose::default(),
        twist: Twist::default(),
        // Not engaged: the slave must not move for the test's commands.
        flags: CommandFlags::new(false, true, false),
        gripper: 0.0,
        energy_in_j: 0.0,
    }
}

/// Deterministic junk: a simple linear congruential byte stream.
fn junk(n: usize, seed: u64) -> Vec<u8> {
    let mut x = seed;
    (0..n)
        .map(|_| {
            x = x
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (x >> 56) as u8
        })
        .collect()
}

/// `bytes` with the 8 bytes of `from` (its last occurrence) replaced by `to`, resealed
/// with a correct CRC so that the decoder, not the checksum, has to refuse it.
fn patched(bytes: &[u8], from: f64, to: f64) -> Vec<u8> {
    let mut frame = bytes[..bytes.len() - CRC_LEN].to_vec();
    let at = frame
        .windows(8)
        .rposition(|w| w == from.to_le_bytes())
        .unwrap();
    frame[at..at + 8].copy_from_slice(&to.to_le_bytes());
    seal(frame)
}

fn bad_payloads() -> Vec<Vec<u8>> {
    let mut out: Vec<Vec<u8>> = (0..100).map(|i| junk(1 + i * 3, i as u64)).collect();
    let good = encode(&command(1)).unwrap();
    out.push(good[..good.len() - 5].to_vec()); // truncated (the CRC no longer matches)
    let mut v = good.clone();
    v[2] = 99; // another protocol version
    out.push(v);
    let mut crc = good.clone();
    crc[20] ^= 0x01; // one bit flipped in the body: bad CRC
    out.push(crc);
    let fb = Feedback {
        header: Header { seq: 1, sent_ns: 1 },
        echo: None,
        wrench: Wrench::default(),
        pose: Pose::default(),
        flags: FeedbackFlags::default(),
        energy_in_j: 0.0,
    };
    out.push(encode(&fb).unwrap()); // wrong kind
    let mut t = good[..good.len() - CRC_LEN].to_vec();
    t.extend_from_slice(&[0, 1, 2]);
    out.push(seal(t)); // trailing bytes under a valid CRC
    let mut c = command(1);
    c.gripper = 0.125;
    out.push(patched(&encode(&c).unwrap(), 0.125, f64::NAN)); // non-finite
    out.push(patched(&good, 1.0, 0.0)); // quaternion w = 1 → 0: a zero quaternion
    out
}

/// A slave process running 6 s, an observer of its status, and its summary file.
fn start_slave(test: &str) -> (Proc, Observer, PathBuf) {
    let dir = scratch(test);
    let summary = dir.join("slave.json");
    let listen = format!("tcp/127.0.0.1:{}", free_port());
    let args = [
        "--listen",
        &listen,
        "--duration",
        "6",
        "--summary-json",
        summary.to_str().unwrap(),
    ];
    let slave = Proc::start(
        "teleop-slave",
        &config_file("slave.toml"),
        &args,
        &dir,
        "slave",
    );
    let obs = Observer::connect(std::slice::from_ref(&listen), &[SLAVE_STATUS]);
    obs.wait_for(Duration::from_secs(10), "a slave status", |_| true)
        .unwrap_or_else(|e| panic!("{e}\n{}", slave.output()));
    (slave, obs, summary)
}

fn publisher(obs: &Observer) -> Publisher<'static> {
    obs.session
        .declare_publisher(COMMAND)
        .congestion_control(CongestionControl::Block)
        .wait()
        .unwrap()
}

fn put(publisher: &Publisher<'static>, payload: Vec<u8>) {
    publisher.put(payload).wait().unwrap();
    std::thread::sleep(Duration::from_millis(2));
}

/// Waits for the slave to end by itself and returns the link of its summary.
fn link_at_exit(slave: &mut Proc, summary: &std::path::Path) -> serde_json::Value {
    assert!(slave.running(), "the slave died:\n{}", slave.output());
    assert!(
        slave.wait_exit(Duration::from_secs(20)).success(),
        "{}",
        slave.output()
    );
    let link = read_summary(summary)["status"]["link"].clone();
    println!("slave link at exit: {link}");
    link
}

#[test]
fn garbage_on_the_command_key_is_counted_and_dropped() {
    let (mut slave, obs, summary) = start_slave("garbage");
    let publisher = publisher(&obs);
    let bad = bad_payloads();
    for p in &bad {
        put(&publisher, p.clone());
    }
    // Valid commands, then one out of order and one duplicated.
    for seq in [10u64, 11, 12, 9, 12] {
        put(&publisher, encode(&command(seq)).unwrap());
    }
    obs.clear();
    let (_, st) = obs
        .wait_for(Duration::from_secs(3), "every bad payload counted", |s| {
            s.link.rejected >= bad.len() as u64
        })
        .unwrap_or_else(|e| panic!("{e}\n{}", slave.output()));
    let link = link_at_exit(&mut slave, &summary);
    assert_eq!(link["rejected"].as_u64(), Some(bad.len() as u64));
    assert_eq!(link["reordered"].as_u64(), Some(1));
    assert_eq!(link["duplicates"].as_u64(), Some(1));
    assert_eq!(link["jumps"].as_u64(), Some(0));
    assert_eq!(
        link["received"].as_u64(),
        Some(3),
        "only 10, 11, 12 are applied"
    );
    assert!(st.uptime_s > 0.0);
    assert!(
        slave.output().contains("rejected command sample"),
        "the slave says why it dropped"
    );
}

#[test]
fn a_far_future_command_is_a_jump_and_the_stream_goes_on() {
    let (mut slave, obs, summary) = start_slave("far-future");
    let publisher = publisher(&obs);
    for seq in 1..=5u64 {
        put(&publisher, encode(&command(seq)).unwrap());
    }
    put(&publisher, encode(&command(1 << 62)).unwrap()); // forged
    for seq in 6..=20u64 {
        put(&publisher, encode(&command(seq)).unwrap());
    }
    let (_, st) = obs
        .wait_for(Duration::from_secs(3), "the jump flagged", |s| {
            s.faults.has(FaultFlags::SEQUENCE_JUMP) && s.link.received == 20
        })
        .unwrap_or_else(|e| panic!("{e}\n{}", slave.output()));
    assert_eq!(st.link.jumps, 1);
    let link = link_at_exit(&mut slave, &summary);
    assert_eq!(
        link["received"].as_u64(),
        Some(20),
        "every real command is applied"
    );
    assert_eq!(link["jumps"].as_u64(), Some(1));
    assert_eq!(link["resyncs"].as_u64(), Some(0));
    assert_eq!(link["lost"].as_u64(), Some(0), "a jump is not loss");
    assert_eq!(link["reordered"].as_u64(), Some(0));
    assert_eq!(link["rejected"].as_u64(), Some(0));
}
