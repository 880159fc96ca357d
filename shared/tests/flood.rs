//! A flood on the control key, through the in-process link into a slave's `SiteIo`: the
//! gates refuse garbage before it takes a queue slot, so every real command arrives; the
//! loop's work per tick is bounded; only accepted samples shape the HLC delay statistic.

use std::sync::Arc;

use teleop_shared::msg::codec::{seal, MAGIC};
use teleop_shared::msg::{
    encode, Command, CommandFlags, Feedback, Header, LinkReport, Pose, Site, Twist, WireMessage,
    WIRE_VERSION,
};
use teleop_shared::site_io::{SafetySnapshot, SiteIo};
use teleop_shared::time::{Clock, VirtualClock};
use teleop_shared::transport::inproc::{pair, InProcLink};
use teleop_shared::transport::{SiteLink, Stream, DRAIN_PER_TICK};

const US: u64 = 1_000;
const MS: u64 = 1_000_000;

fn command(seq: u64) -> Command {
    Command {
        header: Header { seq, sent_ns: 0 },
        echo: None,
        pose: Pose::default(),
        twist: Twist::default(),
        flags: CommandFlags::new(false, true, false),
        gripper: 0.0,
        energy_in_j: 0.0,
    }
}

fn send(master: &mut InProcLink, payload: &[u8]) {
    master.send(Stream::Control, payload).unwrap();
}

/// A slave's I/O over a link stamping HLC times, the master's end, and the clock.
fn slave() -> (SiteIo<InProcLink>, InProcLink, VirtualClock) {
    let clock = VirtualClock::starting_at(MS);
    let (master_end, slave_end) = pair(Arc::new(clock.clone()) as Arc<dyn Clock>);
    // 1 kHz loop; no age limit (no echo, hence no offset, in these commands anyway).
    let io = SiteIo::new(
        Site::Slave,
        slave_end.stamping_hlc(),
        MS,
        u64::MAX,
        100 * MS,
    );
    (io, master_end, clock)
}

fn report(io: &SiteIo<InProcLink>, now: u64) -> LinkReport {
    io.status(now, &SafetySnapshot::default()).link
}

/// Deterministic junk in three flavours: random bytes, a valid header over a random body
/// (bad CRC), and a valid feedback envelope (wrong kind for a slave).
fn junk(i: u64, x: &mut u64) -> Vec<u8> {
    let mut next = || {
        *x ^= *x << 13;
        *x ^= *x >> 7;
        *x ^= *x << 17;
        *x as u8
    };
    match i % 3 {
        0 => (0..1 + i % 200).map(|_| next()).collect(),
        1 => {
            let mut v = vec![MAGIC[0], MAGIC[1], WIRE_VERSION, Command::KIND];
            v.extend((0..134).map(|_| next()));
            v
        }
        _ => seal(vec![
            MAGIC[0],
            MAGIC[1],
            WIRE_VERSION,
            Feedback::KIND,
            next(),
        ]),
    }
}

#[test]
fn a_garbage_flood_does_not_push_real_commands_out() {
    let (mut io, mut master, clock) = slave();
    let mut x = 0x9E37_79B9_7F4A_7C15u64;
    let (ticks, per_tick) = (300u64, 400u64); // 400 000 garbage payloads/s at 1 kHz
    for seq in 1..=ticks {
        for i in 0..per_tick {
            send(&mut master, &junk(seq * per_tick + i, &mut x));
            if i == per_tick / 2 {
                send(&mut master, &encode(&command(seq)).unwrap());
            }
        }
        clock.advance(100 * US);
        let now = clock.now_ns();
        io.begin_tick(now, now);
        let got = io.drain_control::<Command>().map(|r| r.msg.header.seq);
        assert_eq!(got, Some(seq), "tick {seq}");
        clock.advance(900 * US);
    }
    let r = report(&io, clock.now_ns());
    assert_eq!((r.received, r.lost, r.overflow), (ticks, 0, 0));
    assert_eq!(r.rejected, ticks * per_tick, "every junk payload counted");
    assert_eq!(r.drain_capped, 0, "nothing but real commands was queued");
    let hlc = r.hlc_delay_p50_us.unwrap();
    assert!((hlc - 100.0).abs() < 4.0, "hlc delay {hlc} µs");
}

#[test]
fn the_hlc_delay_only_sees_accepted_samples() {
    let (mut io, mut master, clock) = slave();
    send(&mut master, &encode(&command(1)).unwrap());
    clock.advance(50 * US);
    io.begin_tick(clock.now_ns(), clock.now_ns());
    assert!(io.drain_control::<Command>().is_some());
    // 400 samples that pass the gate but are not accepted, each held 10 ms.
    let mut zero_q = encode(&command(2)).unwrap();
    let at = zero_q
        .windows(8)
        .position(|w| w == 1.0f64.to_le_bytes())
        .unwrap();
    zero_q[at..at + 8].copy_from_slice(&0.0f64.to_le_bytes());
    let zero_q = seal(zero_q[..zero_q.len() - 4].to_vec());
    for i in 0..100u64 {
        send(
            &mut master,
            &seal(vec![b'T', b'L', WIRE_VERSION, Command::KIND, 7]),
        );
        send(&mut master, &zero_q);
        send(&mut master, &encode(&command(1)).unwrap()); // duplicate
        send(&mut master, &encode(&command((1 << 62) - i)).unwrap()); // jumps, no run
    }
    clock.advance(10 * MS);
    for seq in 2..=100 {
        send(&mut master, &encode(&command(seq)).unwrap());
    }
    clock.advance(50 * US);
    for _ in 0..3 {
        io.begin_tick(clock.now_ns(), clock.now_ns());
        io.drain_control::<Command>();
    }
    let r = report(&io, clock.now_ns());
    assert_eq!(
        (r.received, r.duplicates, r.jumps, r.resyncs),
        (100, 100, 100, 0)
    );
    assert_eq!((r.rejected, r.lost), (200, 0));
    let hlc = r.hlc_delay_p50_us.unwrap();
    assert!(
        (hlc - 50.0).abs() < 2.0,
        "hlc delay {hlc} µs counts dropped samples"
    );
}

#[test]
fn the_drain_stops_at_the_per_tick_limit() {
    let (mut io, mut master, clock) = slave();
    let n = 2 * DRAIN_PER_TICK as u64 + 88;
    for seq in 1..=n {
        send(&mut master, &encode(&command(seq)).unwrap());
    }
    let mut newest = Vec::new();
    for _ in 0..4 {
        clock.advance(MS);
        io.begin_tick(clock.now_ns(), clock.now_ns());
        newest.push(io.drain_control::<Command>().map(|r| r.msg.header.seq));
    }
    let k = DRAIN_PER_TICK as u64;
    assert_eq!(newest, [Some(k), Some(2 * k), Some(n), None]);
    let r = report(&io, clock.now_ns());
    assert_eq!((r.received, r.drain_capped, r.lost), (n, 2, 0));
}
