//! Sequence-number accounting of one incoming stream: loss, reordering, duplicates, jumps.
//!
//! The tracker follows the stream's newest sequence number `high`. A sample up to
//! [`WINDOW`] ahead of it is new (to apply); the numbers it skips count as lost, so one
//! sample adds less than [`WINDOW`] to the loss. A sample less than [`WINDOW`] behind is
//! late, a duplicate, or too old for the 64-sample mask; never applied.
//!
//! Anything further ahead or behind is a *jump* (a forged or corrupted number, or a peer
//! that restarted its sequence): counted, never applied, not loss, and `high` stays. The
//! stream is re-anchored only on a run of [`RESYNC_RUN`] consecutive out-of-window samples
//! consistent with each other (each greater than the previous and at most [`WINDOW`]
//! ahead of it) with no in-window sample in between; the sample completing the run is
//! applied ([`Arrival::Resync`]). So a real stream interleaved with forged samples is never
//! displaced, and a peer that restarts at 1 is followed again after [`RESYNC_RUN`]
//! samples. (A restart less than [`WINDOW`] samples after the stream began is in-window:
//! it is followed once it passes the old `high`.) Without authentication, a burst of
//! [`RESYNC_RUN`] consistent forged samples between two real ones can re-anchor the
//! stream; the real stream then takes it back the same way.

/// How far (in sequence numbers) a sample may be from the newest and still belong to the
/// stream.
pub const WINDOW: u64 = 1000;
/// Consecutive consistent out-of-window samples that re-anchor the stream.
pub const RESYNC_RUN: u32 = 8;

/// How a sample's sequence number relates to what came before.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Arrival {
    /// Newer than anything seen, within the window; `gap` samples in between are (so
    /// far) missing.
    New {
        /// Number of skipped sequence numbers.
        gap: u64,
    },
    /// Older than the newest seen, not seen before: arrived out of order.
    Late,
    /// Seen before.
    Duplicate,
    /// Behind the 64-sample mask but within the window (counted as late, never applied).
    TooOld,
    /// Outside the window ahead or behind: counted as a jump, never applied.
    Jump,
    /// Completed a run of consistent out-of-window samples: the stream is re-anchored on
    /// it and it is the newest sample.
    Resync,
}

/// A run of out-of-window samples that may become the stream.
#[derive(Debug, Clone, Copy)]
struct Run {
    last: u64,
    len: u32,
    /// Bit `i` set when `last - i` was in the run.
    mask: u64,
}

impl Run {
    /// The run with `seq` added: samples within the window of each other, in any order (a
    /// link that reorders must not keep a stream from re-anchoring after an outage).
    fn with(self, seq: u64) -> Run {
        if seq > self.last {
            Run {
                last: seq,
                len: self.len + 1,
                mask: shifted(self.mask, seq - self.last) | 1,
            }
        } else {
            let back = self.last - seq;
            let bit = if back < 64 { 1 << back } else { 0 };
            Run {
                len: self.len + u32::from(self.mask & bit == 0 || bit == 0),
                mask: self.mask | bit,
                ..self
            }
        }
    }
}

/// Tracks the sequence numbers of one stream in a 64-sample mask and a [`WINDOW`].
#[derive(Debug, Clone, Default)]
pub struct SequenceTracker {
    highest: Option<u64>,
    /// Bit `i` set when `highest - i` has been received.
    mask: u64,
    lost: u64,
    late: u64,
    duplicates: u64,
    jumps: u64,
    resyncs: u64,
    run: Option<Run>,
}

fn shifted(mask: u64, by: u64) -> u64 {
    if by >= 64 {
        0
    } else {
        mask << by
    }
}

impl SequenceTracker {
    /// A tracker that has seen nothing.
    pub fn new() -> Self {
        Self::default()
    }

    /// Accounts for one arrival.
    pub fn observe(&mut self, seq: u64) -> Arrival {
        let Some(high) = self.highest else {
            self.highest = Some(seq);
            self.mask = 1;
            return Arrival::New { gap: 0 };
        };
        if seq > high && seq - high <= WINDOW {
            self.run = None;
            return self.advance(high, seq);
        }
        if seq <= high && high - seq < WINDOW {
            self.run = None;
            return self.behind(high - seq);
        }
        self.out_of_window(seq)
    }

    fn advance(&mut self, high: u64, seq: u64) -> Arrival {
        let gap = seq - high - 1;
        self.lost += gap;
        self.mask = shifted(self.mask, seq - high) | 1;
        self.highest = Some(seq);
        Arrival::New { gap }
    }

    fn behind(&mut self, back: u64) -> Arrival {
        if back >= 64 {
            self.late += 1;
            self.lost = self.lost.saturating_sub(1);
            return Arrival::TooOld;
        }
        if self.mask & (1 << back) != 0 {
            self.duplicates += 1;
            return Arrival::Duplicate;
        }
        self.mask |= 1 << back;
        self.late += 1;
        self.lost = self.lost.saturating_sub(1);
        Arrival::Late
    }

    fn out_of_window(&mut self, seq: u64) -> Arrival {
        let run = match self.run {
            Some(r) if seq.abs_diff(r.last) <= WINDOW => r.with(seq),
            _ => Run {
                last: seq,
                len: 1,
                mask: 1,
            },
        };
        if run.len < RESYNC_RUN {
            self.run = Some(run);
            self.jumps += 1;
            return Arrival::Jump;
        }
        self.run = None;
        self.highest = Some(run.last);
        self.mask = run.mask;
        self.resyncs += 1;
        // Only the newest of the run is applied; an older one that completes it (the
        // link reordered the run) re-anchors the stream but is late.
        if seq == run.last {
            Arrival::Resync
        } else {
            Arrival::Late
        }
    }

    /// Newest sequence number seen.
    pub fn highest(&self) -> Option<u64> {
        self.highest
    }

    /// Window of received samples: bit `i` set when `highest - i` was received.
    pub fn mask(&self) -> u64 {
        self.mask
    }

    /// Samples missing (gaps not filled by late arrivals).
    pub fn lost(&self) -> u64 {
        self.lost
    }

    /// Samples that arrived after a newer one.
    pub fn late(&self) -> u64 {
        self.late
    }

    /// Samples received more than once.
    pub fn duplicates(&self) -> u64 {
        self.duplicates
    }

    /// Samples outside the window (not applied, not loss).
    pub fn jumps(&self) -> u64 {
        self.jumps
    }

    /// Times the stream was re-anchored on a run of consistent out-of-window samples.
    pub fn resyncs(&self) -> u64 {
        self.resyncs
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn applied(a: Arrival) -> bool {
        matches!(a, Arrival::New { .. } | Arrival::Resync)
    }

    #[test]
    fn in_order_stream_has_no_loss() {
        let mut t = SequenceTracker::new();
        for s in 1..=100 {
            assert_eq!(t.observe(s), Arrival::New { gap: 0 });
        }
        assert_eq!((t.lost(), t.late(), t.duplicates()), (0, 0, 0));
        assert_eq!(t.mask(), u64::MAX);
    }

    #[test]
    fn gap_then_late_arrival_is_reordering_not_loss() {
        let mut t = SequenceTracker::new();
        t.observe(1);
        assert_eq!(t.observe(4), Arrival::New { gap: 2 });
        assert_eq!(t.lost(), 2);
        assert_eq!(t.observe(3), Arrival::Late);
        assert_eq!(t.lost(), 1);
        assert_eq!(t.late(), 1);
        assert_eq!(t.observe(3), Arrival::Duplicate);
        assert_eq!(t.mask() & 0b1111, 0b1011, "4, 3 and 1 received, 2 missing");
    }

    #[test]
    fn very_old_sample_is_too_old() {
        let mut t = SequenceTracker::new();
        t.observe(1);
        t.observe(200);
        assert_eq!(t.observe(2), Arrival::TooOld);
        assert_eq!(t.mask(), 1);
    }

    #[test]
    fn far_future_sample_is_a_jump_and_the_real_stream_goes_on() {
        let mut t = SequenceTracker::new();
        for s in 1..=10 {
            t.observe(s);
        }
        assert_eq!(t.observe(1 << 62), Arrival::Jump);
        for s in 11..=20 {
            assert_eq!(t.observe(s), Arrival::New { gap: 0 }, "real sample {s}");
        }
        assert_eq!(t.highest(), Some(20));
        assert_eq!((t.jumps(), t.resyncs(), t.lost(), t.late()), (1, 0, 0, 0));
        // A jump far behind (a corrupted small number) is no different.
        for s in 21..=2000 {
            t.observe(s);
        }
        assert_eq!(t.observe(3), Arrival::Jump);
        assert_eq!(t.observe(2001), Arrival::New { gap: 0 });
        assert_eq!((t.jumps(), t.lost()), (2, 0));
    }

    #[test]
    fn restart_at_one_is_resynchronised() {
        let mut t = SequenceTracker::new();
        for s in 1..=5000 {
            t.observe(s);
        }
        let got: Vec<Arrival> = (1..=12).map(|s| t.observe(s)).collect();
        assert!(got[..7].iter().all(|a| *a == Arrival::Jump), "{got:?}");
        assert_eq!(got[7], Arrival::Resync);
        assert!(got[8..].iter().all(|a| *a == Arrival::New { gap: 0 }));
        assert_eq!((t.jumps(), t.resyncs(), t.lost()), (7, 1, 0));
        assert_eq!(t.highest(), Some(12));
        assert_eq!(t.mask() & 0xfff, 0xfff, "the run's samples are in the mask");
    }

    #[test]
    fn interleaved_forger_never_displaces_the_real_stream() {
        let mut t = SequenceTracker::new();
        let forged0 = 1u64 << 62;
        for s in 1..=2000u64 {
            assert!(applied(t.observe(s)), "real sample {s} not applied");
            assert_eq!(t.observe(forged0 + s), Arrival::Jump, "forged after {s}");
        }
        assert_eq!((t.jumps(), t.resyncs(), t.lost()), (2000, 0, 0));
        assert_eq!(t.highest(), Some(2000));
    }

    #[test]
    fn inconsistent_out_of_window_samples_never_form_a_run() {
        let mut t = SequenceTracker::new();
        t.observe(1);
        // Decreasing, or too far apart: each starts a new run.
        let forged = [
            u64::MAX,
            u64::MAX - 1,
            u64::MAX - 2,
            1 << 40,
            1 << 41,
            1 << 42,
        ];
        for _ in 0..10 {
            for f in forged {
                assert_eq!(t.observe(f), Arrival::Jump);
            }
        }
        assert_eq!((t.resyncs(), t.highest()), (0, Some(1)));
    }

    #[test]
    fn lost_never_explodes() {
        let mut t = SequenceTracker::new();
        let mut x = 0x9E37_79B9_7F4A_7C15u64;
        for real in 1..=10_000u64 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            t.observe(x); // forged, random
            t.observe(real);
        }
        // Each random sample that lands in the window ahead may add up to WINDOW - 1;
        // that is one in 2^54 of them. Nothing near 2^62.
        assert!(t.lost() < 2 * WINDOW, "lost {}", t.lost());
        assert!(t.jumps() >= 9_990, "jumps {}", t.jumps());
    }

    #[test]
    fn a_reordered_stream_after_a_long_outage_resynchronises_within_a_run() {
        let mut t = SequenceTracker::new();
        for s in 1..=5000 {
            t.observe(s);
        }
        // 3 s of partition (3000 samples gone), then the stream comes back reordered by
        // jitter: pairs swapped.
        let back: Vec<u64> = (8001..8041)
            .flat_map(|k| [2 * k - 8001 + 1, 2 * k - 8001])
            .collect();
        let arrivals: Vec<Arrival> = back.iter().map(|&s| t.observe(s)).collect();
        let first_resync = arrivals
            .iter()
            .position(|a| matches!(a, Arrival::Resync | Arrival::Late));
        assert_eq!(first_resync, Some(RESYNC_RUN as usize - 1), "{arrivals:?}");
        assert_eq!(t.resyncs, 1);
        // From then on the stream is in the window again: newer samples are applied.
        let applied = arrivals[RESYNC_RUN as usize..]
            .iter()
            .filter(|a| matches!(a, Arrival::New { .. }))
            .count();
        assert!(applied >= 30, "{arrivals:?}");
    }
}
