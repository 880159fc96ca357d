//! Everything one site measures about its link to the other.

use super::{Arrival, EchoTimes, Histogram, OffsetEstimator, SequenceTracker};
use crate::msg::{Echo, Header, LinkReport};

/// What to do with an incoming control sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// Newest sample: apply it.
    Apply,
    /// Arrived after a newer one: drop it.
    OutOfOrder,
    /// Seen before: drop it.
    Duplicate,
    /// Older than the maximum age: drop it.
    Stale,
    /// Sequence number outside the window around the stream's (forged or corrupted, or a
    /// restarted peer not yet resynchronised): drop it.
    Jump,
}

/// Outcome of accepting a sample, for the caller's bookkeeping.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Accepted {
    /// What to do with it.
    pub verdict: Verdict,
    /// Estimated age of the sample on arrival (ns), when the clock offset is known.
    pub age_ns: Option<i64>,
}

const ANSWER_RING: usize = 4096;

/// Link accounting for one site: incoming sequence, echoes of our own samples, delays.
#[derive(Debug, Clone)]
pub struct LinkMonitor {
    max_age_ns: u64,
    seq: SequenceTracker,
    offset: OffsetEstimator,
    rtt: Histogram,
    rtt_net: Histogram,
    owd_in: Histogram,
    owd_out: Histogram,
    hlc_delay: Histogram,
    /// Sequence number stored in each slot of the answered ring, 0 when empty.
    ring_seq: Vec<u64>,
    ring_answered: Vec<bool>,
    sent: u64,
    answered: u64,
    received: u64,
    stale: u64,
    rejected: u64,
    overflow: u64,
    drain_capped: u64,
    last_jump_ns: Option<u64>,
    last_echo: Option<Echo>,
    measured_seq: Option<u64>,
}

impl LinkMonitor {
    /// A monitor that drops samples older than `max_age_ns` once the offset is known.
    pub fn new(max_age_ns: u64) -> Self {
        Self {
            max_age_ns,
            seq: SequenceTracker::new(),
            offset: OffsetEstimator::new(500),
            rtt: Histogram::new(),
            rtt_net: Histogram::new(),
            owd_in: Histogram::new(),
            owd_out: Histogram::new(),
            hlc_delay: Histogram::new(),
            ring_seq: vec![0; ANSWER_RING],
            ring_answered: vec![false; ANSWER_RING],
            sent: 0,
            answered: 0,
            received: 0,
            stale: 0,
            rejected: 0,
            overflow: 0,
            drain_capped: 0,
            last_jump_ns: None,
            last_echo: None,
            measured_seq: None,
        }
    }

    /// Notes that we sent our sample `seq`.
    pub fn note_sent(&mut self, seq: u64) {
        let slot = (seq as usize) % ANSWER_RING;
        self.ring_seq[slot] = seq;
        self.ring_answered[slot] = false;
        self.sent += 1;
    }

    /// Counts a payload that did not decode.
    pub fn note_rejected(&mut self) {
        self.rejected += 1;
    }

    /// Counts `n` payloads the transport refused before queueing them (as rejected).
    pub fn note_refused(&mut self, n: u64) {
        self.rejected += n;
    }

    /// Counts a tick whose drain stopped at the per-tick limit.
    pub fn note_drain_capped(&mut self) {
        self.drain_capped += 1;
    }

    /// Counts samples the receive queue had to drop.
    pub fn note_overflow(&mut self, n: u64) {
        self.overflow += n;
    }

    /// Records the delay from a Zenoh HLC timestamp to arrival (call it for accepted
    /// samples only, so that garbage does not shape the statistic).
    pub fn note_hlc(&mut self, hlc_ns: u64, received_ns: u64) {
        self.hlc_delay.record(received_ns.saturating_sub(hlc_ns));
    }

    /// Accounts for a decoded control sample received at `received_ns` (our clock). A
    /// sample that jumps outside the sequence window is dropped before anything else: its
    /// echo is not used.
    pub fn accept(&mut self, header: &Header, echo: Option<&Echo>, received_ns: u64) -> Accepted {
        let arrival = self.seq.observe(header.seq);
        if arrival == Arrival::Jump {
            self.last_jump_ns = Some(received_ns);
            return Accepted {
                verdict: Verdict::Jump,
                age_ns: None,
            };
        }
        if let Some(e) = echo {
            self.take_echo(e, header, received_ns);
        }
        let age_ns = self
            .offset
            .estimate()
            .map(|off| received_ns as i64 - (header.sent_ns as i64 - off));
        let new = matches!(arrival, Arrival::New { .. } | Arrival::Resync);
        let verdict = match arrival {
            Arrival::New { .. } | Arrival::Resync => {
                if age_ns.is_some_and(|a| a > self.max_age_ns as i64) {
                    self.stale += 1;
                    Verdict::Stale
                } else {
                    if let Some(a) = age_ns {
                        self.owd_in.record(a.max(0) as u64);
                    }
                    Verdict::Apply
                }
            }
            Arrival::Late | Arrival::TooOld => Verdict::OutOfOrder,
            Arrival::Duplicate => Verdict::Duplicate,
            Arrival::Jump => Verdict::Jump,
        };
        if verdict == Verdict::Apply {
            self.received += 1;
        }
        if new {
            self.last_echo = Some(Echo {
                seq: header.seq,
                sent_ns: header.sent_ns,
                received_ns,
                received_mask: 0,
            });
        }
        Accepted { verdict, age_ns }
    }

    fn take_echo(&mut self, e: &Echo, header: &Header, received_ns: u64) {
        let slot = (e.seq as usize) % ANSWER_RING;
        if e.seq == 0 || self.ring_seq[slot] != e.seq {
            return; // not a sample of ours that we still remember
        }
        for i in 0..64u64 {
            if e.received_mask & (1 << i) == 0 || i >= e.seq {
                continue;
            }
            let s = e.seq - i;
            let slot = (s as usize) % ANSWER_RING;
            if self.ring_seq[slot] == s && !self.ring_answered[slot] {
                self.ring_answered[slot] = true;
                self.answered += 1;
            }
        }
        let times = EchoTimes {
            t1: e.sent_ns,
            t2: e.received_ns,
            t3: header.sent_ns,
            t4: received_ns,
        };
        // Only the first echo of a given sample measures its round trip.
        if self.last_measured_seq() != Some(e.seq) {
            self.rtt.record(times.round_trip().max(0) as u64);
            self.rtt_net
                .record(times.network_round_trip().max(0) as u64);
            self.measured_seq = Some(e.seq);
        }
        if let Some(off) = self.offset.observe(&times) {
            let out = e.received_ns as i64 - off - e.sent_ns as i64;
            self.owd_out.record(out.max(0) as u64);
        }
    }

    fn last_measured_seq(&self) -> Option<u64> {
        self.measured_seq
    }

    /// The echo to put in our next outgoing sample.
    pub fn echo(&self) -> Option<Echo> {
        self.last_echo.map(|e| Echo {
            received_mask: self.seq.mask(),
            ..e
        })
    }

    /// When (our clock, ns) the latest sample outside the sequence window arrived.
    pub fn last_jump_ns(&self) -> Option<u64> {
        self.last_jump_ns
    }

    /// Estimated clock offset, theirs minus ours (ns).
    pub fn clock_offset_ns(&self) -> Option<i64> {
        self.offset.estimate()
    }

    /// Statistics so far.
    pub fn report(&self) -> LinkReport {
        LinkReport {
            sent: self.sent,
            answered: self.answered,
            answered_fraction: if self.sent == 0 {
                0.0
            } else {
                self.answered as f64 / self.sent as f64
            },
            received: self.received,
            lost: self.seq.lost(),
            reordered: self.seq.late(),
            duplicates: self.seq.duplicates(),
            stale: self.stale,
            rejected: self.rejected,
            overflow: self.overflow,
            jumps: self.seq.jumps(),
            resyncs: self.seq.resyncs(),
            drain_capped: self.drain_capped,
            rtt_p50_us: self.rtt.quantile_us(0.5),
            rtt_p99_us: self.rtt.quantile_us(0.99),
            rtt_net_p50_us: self.rtt_net.quantile_us(0.5),
            owd_in_p50_us: self.owd_in.quantile_us(0.5),
            owd_out_p50_us: self.owd_out.quantile_us(0.5),
            clock_offset_us: self.offset.estimate().map(|o| o as f64 / 1000.0),
            hlc_delay_p50_us: self.hlc_delay.quantile_us(0.5),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn hdr(seq: u64, sent_ns: u64) -> Header {
        Header { seq, sent_ns }
    }

    /// Two monitors exchanging samples over a path of `d` ns each way, with the other
    /// clock `off` ns ahead and a hold time of `h` ns at the other side.
    #[test]
    fn echoes_measure_round_trip_offset_and_answers() {
        let (d, off, h) = (200_000u64, 5_000_000_000u64, 300_000u64);
        let mut us = LinkMonitor::new(50_000_000);
        let mut them = LinkMonitor::new(50_000_000);
        let mut t = 1_000_000u64;
        for seq in 1..=100u64 {
            // We send `seq` at t; they receive at t + d (their clock + off).
            us.note_sent(seq);
            let got = them.accept(&hdr(seq, t), None, t + d + off);
            assert_eq!(got.verdict, Verdict::Apply);
            // They reply h later with an echo.
            let echo = them.echo().unwrap();
            let reply_sent = t + d + h + off;
            them.note_sent(seq);
            let back = us.accept(&hdr(seq, reply_sent), Some(&echo), t + 2 * d + h);
            assert_eq!(back.verdict, Verdict::Apply);
            t += 1_000_000;
        }
        let r = us.report();
        assert_eq!(r.sent, 100);
        assert_eq!(r.answered, 100);
        assert!((r.answered_fraction - 1.0).abs() < 1e-12);
        let rtt = r.rtt_p50_us.unwrap();
        assert!((rtt - 700.0).abs() < 25.0, "rtt {rtt}");
        let net = r.rtt_net_p50_us.unwrap();
        assert!((net - 400.0).abs() < 15.0, "net {net}");
        assert!((r.clock_offset_us.unwrap() - off as f64 / 1000.0).abs() < 1.0);
        assert!((r.owd_in_p50_us.unwrap() - 200.0).abs() < 10.0);
        assert!((r.owd_out_p50_us.unwrap() - 200.0).abs() < 10.0);
    }

    #[test]
    fn lost_commands_are_not_answered() {
        let mut us = LinkMonitor::new(u64::MAX);
        let mut them = LinkMonitor::new(u64::MAX);
        for seq in 1..=10u64 {
            us.note_sent(seq);
            if seq % 5 != 0 {
                them.accept(&hdr(seq, seq * 1000), None, seq * 1000 + 10);
            }
        }
        let echo = them.echo().unwrap();
        us.accept(&hdr(1, 20_000), Some(&echo), 20_100);
        assert_eq!(us.report().answered, 8, "seq 5 and 10 never arrived");
        assert_eq!(them.report().lost, 1, "10 is not known to be lost yet");
    }

    #[test]
    fn out_of_order_duplicate_and_stale_are_dropped() {
        let mut m = LinkMonitor::new(10_000_000);
        assert_eq!(m.accept(&hdr(2, 0), None, 100).verdict, Verdict::Apply);
        assert_eq!(m.accept(&hdr(1, 0), None, 100).verdict, Verdict::OutOfOrder);
        assert_eq!(m.accept(&hdr(2, 0), None, 100).verdict, Verdict::Duplicate);
        // Give the monitor an offset estimate of zero with a fast echo.
        m.note_sent(7);
        let e = Echo {
            seq: 7,
            sent_ns: 1000,
            received_ns: 1100,
            received_mask: 1,
        };
        m.accept(&hdr(3, 1200), Some(&e), 1300);
        // Sample sent 50 ms before arrival: stale.
        let a = m.accept(&hdr(4, 1_000_000), None, 51_000_000);
        assert_eq!(a.verdict, Verdict::Stale);
        let r = m.report();
        assert_eq!((r.reordered, r.duplicates, r.stale), (1, 1, 1));
        assert_eq!(r.received, 2);
    }

    #[test]
    fn far_future_sample_is_not_applied_and_the_stream_goes_on() {
        let mut m = LinkMonitor::new(u64::MAX);
        for seq in 1..=5u64 {
            assert_eq!(m.accept(&hdr(seq, 0), None, seq).verdict, Verdict::Apply);
        }
        assert_eq!(m.last_jump_ns(), None);
        let forged = m.accept(&hdr(1 << 62, 0), None, 77);
        assert_eq!(forged.verdict, Verdict::Jump);
        assert_eq!(m.last_jump_ns(), Some(77));
        assert_eq!(m.echo().unwrap().seq, 5, "the echo ignores the jump");
        for seq in 6..=10u64 {
            let a = m.accept(&hdr(seq, 0), None, 100 + seq);
            assert_eq!(a.verdict, Verdict::Apply, "real sample {seq}");
        }
        assert_eq!(m.last_jump_ns(), Some(77), "reading it consumes nothing");
        let r = m.report();
        assert_eq!((r.received, r.jumps, r.resyncs, r.lost), (10, 1, 0, 0));
        assert_eq!(r.reordered, 0);
    }

    #[test]
    fn restarted_peer_is_followed_after_a_run() {
        let mut m = LinkMonitor::new(u64::MAX);
        for seq in 1..=3000u64 {
            m.accept(&hdr(seq, 0), None, seq);
        }
        let verdicts: Vec<Verdict> = (1..=10u64)
            .map(|seq| m.accept(&hdr(seq, 0), None, 5000 + seq).verdict)
            .collect();
        assert_eq!(&verdicts[..7], &[Verdict::Jump; 7]);
        assert_eq!(&verdicts[7..], &[Verdict::Apply; 3]);
        assert_eq!(m.echo().unwrap().seq, 10);
        let r = m.report();
        assert_eq!((r.jumps, r.resyncs, r.received), (7, 1, 3003));
    }
}
