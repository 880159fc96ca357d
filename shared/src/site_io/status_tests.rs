//! Reports and summaries are read-only: asking for them any number of times leaves the
//! published status sequence and its fault flags as they would have been.

use std::sync::Arc;

use super::*;
use crate::time::VirtualClock;
use crate::transport::inproc::{pair, InProcLink};

const MS: u64 = 1_000_000;

fn slave_io() -> (SiteIo<InProcLink>, InProcLink) {
    let (master_end, slave_end) = pair(Arc::new(VirtualClock::starting_at(0)));
    // 1 kHz loop, 100 ms sample age, status every 100 ms.
    let io = SiteIo::new(Site::Slave, slave_end, MS, 100 * MS, 100 * MS);
    (io, master_end)
}

/// Statuses the other end received, oldest first.
fn published(peer: &mut InProcLink) -> Vec<SiteStatus> {
    std::iter::from_fn(|| peer.try_recv(Stream::Status))
        .map(|d| decode::<SiteStatus>(&d.payload).unwrap())
        .collect()
}

/// A tick at `now`, `late` behind its deadline, followed by the status when due.
fn tick(io: &mut SiteIo<InProcLink>, now: u64, late: u64) {
    let snap = SafetySnapshot::default();
    io.begin_tick(now, now - late);
    io.maybe_send_status(now, &snap);
}

/// Asks for everything a printer or a summary would, `n` times, each showing `flag`.
fn ask_repeatedly(io: &SiteIo<InProcLink>, now: u64, n: usize, flag: u32) {
    let snap = SafetySnapshot::default();
    for _ in 0..n {
        let r = io.report(now, &snap);
        assert!(r.status.faults.has(flag));
        let _ = io.status(now, &snap);
        let _ = io.summary(now, &snap, 0);
    }
}

#[test]
fn reports_leave_the_published_sequence_and_the_overrun_flag_alone() {
    let (mut io, mut peer) = slave_io();
    tick(&mut io, 10 * MS, 0);
    let first = published(&mut peer);
    assert_eq!(first.len(), 1);
    assert_eq!(first[0].header.seq, 1);
    assert!(!first[0].faults.has(FaultFlags::OVERRUN));

    // A tick 3 periods late, then 500 reports and summaries before the next status.
    tick(&mut io, 50 * MS, 3 * MS);
    assert!(published(&mut peer).is_empty(), "no status due at 50 ms");
    ask_repeatedly(&io, 60 * MS, 500, FaultFlags::OVERRUN);
    assert_eq!(io.status(60 * MS, &SafetySnapshot::default()).header.seq, 1);

    tick(&mut io, 110 * MS, 0);
    let next = published(&mut peer);
    assert_eq!(next.len(), 1);
    assert_eq!(
        next[0].header.seq, 2,
        "reports must not advance the sequence"
    );
    assert!(
        next[0].faults.has(FaultFlags::OVERRUN),
        "the overrun must reach the next published status"
    );
    assert_eq!(next[0].loop_report.overruns, 1);
}

#[test]
fn overrun_flag_holds_for_the_fault_window_then_clears() {
    let (mut io, mut peer) = slave_io();
    assert_eq!(io.fault_window_ns(), FAULT_WINDOW_NS);
    tick(&mut io, 10 * MS, 2 * MS);
    // Statuses every 100 ms up to 1.2 s, with no further overrun.
    for k in 1..=12 {
        tick(&mut io, 10 * MS + k * 100 * MS, 0);
    }
    let seen = published(&mut peer);
    assert_eq!(seen.len(), 13);
    let seqs: Vec<u64> = seen.iter().map(|s| s.header.seq).collect();
    assert_eq!(seqs, (1..=13).collect::<Vec<_>>());
    let flagged: Vec<bool> = seen
        .iter()
        .map(|s| s.faults.has(FaultFlags::OVERRUN))
        .collect();
    // Set at 10 ms and at every status younger than 1 s after it (up to 910 ms).
    let expected: Vec<bool> = (0..13).map(|k| k < 10).collect();
    assert_eq!(flagged, expected);
}

#[test]
fn simulated_goes_into_the_status() {
    let (io, _peer) = slave_io();
    let snap = SafetySnapshot::default();
    assert!(!io.status(0, &snap).simulated);
    let io = io.with_simulated(true);
    assert!(io.simulated());
    assert!(io.status(0, &snap).simulated);
    assert!(io.report(0, &snap).status.simulated);
}

#[test]
fn sequence_jump_flag_is_read_only_and_holds_for_the_fault_window() {
    let (mut io, _peer) = slave_io();
    let snap = SafetySnapshot::default();
    let header = |seq: u64, sent_ns: u64| Header { seq, sent_ns };
    io.monitor.accept(&header(1, 10 * MS), None, 10 * MS);
    let jump =
        |io: &SiteIo<InProcLink>, t: u64| io.status(t, &snap).faults.has(FaultFlags::SEQUENCE_JUMP);
    assert!(!jump(&io, 20 * MS));
    // Far outside the sequence window: counted, dropped, flagged.
    io.monitor
        .accept(&header(1_000_000, 30 * MS), None, 30 * MS);
    assert_eq!(io.monitor.last_jump_ns(), Some(30 * MS));
    ask_repeatedly(&io, 40 * MS, 100, FaultFlags::SEQUENCE_JUMP);
    let end = 30 * MS + FAULT_WINDOW_NS;
    assert!(jump(&io, end - 1));
    assert!(!jump(&io, end));
}
