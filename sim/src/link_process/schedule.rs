//! One direction's schedule: its two impairment engines (control and status) and every
//! sample waiting for its release time. Pure: every time is passed in.
//!
//! A sample is offered to its stream's engine when it arrives, and whatever the engine
//! makes of it (nothing, one copy, or two, each with its release time) is taken out of the
//! engine at once (`poll` at the end of time) and queued here. So the timer knows the next
//! release time without asking the engine, and the engine still decides everything at
//! arrival, as netem does. Because the engine hands each sample over at once, what it
//! counts as `delivered` and `reordered` means *scheduled*; the link counts delivered and
//! reordered samples itself, when the timer actually releases them ([`Release`]).

use std::cmp::{Ordering, Reverse};
use std::collections::BinaryHeap;

use teleop_shared::transport::Stream;

use crate::impair::{Counts, DirectionConfig, Impairment};

/// The status engine's seed is the control's with this offset (as the embedded session's
/// `ImpairedLink` seeds its two streams).
const STATUS_SEED_OFFSET: u64 = 0x9E37_79B9_7F4A_7C15;

/// A sample due for release.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Release {
    /// Which stream.
    pub stream: Stream,
    /// The bytes to republish (maybe with a bit flipped).
    pub payload: Vec<u8>,
    /// When it reached the link.
    pub arrival_ns: u64,
    /// When the engine said it leaves.
    pub release_ns: u64,
    /// It leaves after a sample of its stream that arrived later.
    pub reordered: bool,
}

#[derive(Debug)]
struct Waiting {
    release_ns: u64,
    order: u64,
    index: u64,
    release: Release,
}

impl PartialEq for Waiting {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == Ordering::Equal
    }
}
impl Eq for Waiting {}
impl PartialOrd for Waiting {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Waiting {
    fn cmp(&self, other: &Self) -> Ordering {
        (self.release_ns, self.order).cmp(&(other.release_ns, other.order))
    }
}

fn slot(stream: Stream) -> usize {
    match stream {
        Stream::Control => 0,
        Stream::Status => 1,
    }
}

/// The engines and the samples waiting in one direction.
#[derive(Debug)]
pub struct Scheduler {
    engines: [Impairment; 2],
    offered: [u64; 2],
    newest_released: [Option<u64>; 2],
    queue: BinaryHeap<Reverse<Waiting>>,
    order: u64,
}

impl Scheduler {
    /// Both streams impaired by `cfg` (each by its own resolved configuration, with the
    /// direction's `[*.control]` or `[*.status]` override if any), randomness from `seed`,
    /// outages and profile counted from `origin_ns`.
    pub fn new(cfg: &DirectionConfig, seed: u64, origin_ns: u64) -> Self {
        let engine = |s: Stream, seed: u64| Impairment::new(cfg.for_stream(s), seed, origin_ns);
        Self {
            engines: [
                engine(Stream::Control, seed),
                engine(Stream::Status, seed ^ STATUS_SEED_OFFSET),
            ],
            offered: [0; 2],
            newest_released: [None; 2],
            queue: BinaryHeap::new(),
            order: 0,
        }
    }

    /// A sample of `stream` that arrived at `now_ns`; returns whether the next release
    /// time moved earlier (the timer must wake).
    pub fn offer(&mut self, stream: Stream, payload: Vec<u8>, now_ns: u64) -> bool {
        let before = self.next_release_ns();
        let s = slot(stream);
        self.offered[s] += 1;
        let index = self.offered[s];
        let engine = &mut self.engines[s];
        engine.offer(payload, now_ns);
        while let Some((payload, release_ns)) = engine.poll(u64::MAX) {
            self.order += 1;
            self.queue.push(Reverse(Waiting {
                release_ns,
                order: self.order,
                index,
                release: Release {
                    stream,
                    payload,
                    arrival_ns: now_ns,
                    release_ns,
                    reordered: false,
                },
            }));
        }
        let after = self.next_release_ns();
        after.is_some() && (before.is_none() || after < before)
    }

    /// When the next sample leaves, if any waits.
    pub fn next_release_ns(&self) -> Option<u64> {
        self.queue.peek().map(|w| w.0.release_ns)
    }

    /// The next sample due at `now_ns`, marked when it leaves after a later one.
    pub fn pop_due(&mut self, now_ns: u64) -> Option<Release> {
        if self.next_release_ns()? > now_ns {
            return None;
        }
        let Reverse(w) = self.queue.pop()?;
        let s = slot(w.release.stream);
        let newest = &mut self.newest_released[s];
        let mut r = w.release;
        r.reordered = newest.is_some_and(|n| w.index < n);
        *newest = Some(newest.map_or(w.index, |n| n.max(w.index)));
        Some(r)
    }

    /// Samples waiting.
    pub fn pending(&self, stream: Stream) -> u64 {
        let s = stream;
        self.queue
            .iter()
            .filter(|w| w.0.release.stream == s)
            .count() as u64
    }

    /// What `stream`'s engine did (its `delivered` and `reordered` mean scheduled).
    pub fn counts(&self, stream: Stream) -> Counts {
        self.engines[slot(stream)].counts()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::impair::{LossConfig, Outage};
    use teleop_shared::time::{Clock, VirtualClock, NS_PER_MS};

    fn delayed(ms: f64) -> DirectionConfig {
        DirectionConfig {
            delay_ms: ms,
            ..Default::default()
        }
    }

    /// Offers one control sample per millisecond on a mock clock and releases what is due
    /// at each step: every sample leaves exactly its delay after it arrived.
    #[test]
    fn each_sample_leaves_its_delay_after_arrival_on_a_mock_clock() {
        let clock = VirtualClock::starting_at(1_000 * NS_PER_MS);
        let mut s = Scheduler::new(&delayed(20.0), 1, clock.now_ns());
        let mut out = Vec::new();
        for step in 0..400u32 {
            if step % 4 == 0 {
                s.offer(Stream::Control, vec![(step / 4) as u8], clock.now_ns());
            }
            while let Some(r) = s.pop_due(clock.now_ns()) {
                out.push((clock.now_ns(), r));
            }
            clock.advance(NS_PER_MS / 4);
        }
        assert_eq!(out.len(), 80, "the last 20 ms are still waiting");
        for (i, (at, r)) in out.iter().enumerate() {
            assert_eq!(r.payload, vec![i as u8]);
            assert_eq!(r.release_ns - r.arrival_ns, 20 * NS_PER_MS);
            assert_eq!(*at, r.release_ns, "released at its time, not a step later");
            assert!(!r.reordered);
        }
    }

    #[test]
    fn the_timer_is_woken_only_when_the_next_release_moves_earlier() {
        let mut s = Scheduler::new(&delayed(20.0), 1, 0);
        assert!(s.offer(Stream::Control, vec![1], 0));
        assert!(!s.offer(Stream::Control, vec![2], NS_PER_MS));
        assert_eq!(s.next_release_ns(), Some(20 * NS_PER_MS));
        assert_eq!(s.pop_due(20 * NS_PER_MS - 1), None);
        assert_eq!(s.pop_due(20 * NS_PER_MS).unwrap().payload, vec![1]);
        assert_eq!(s.pending(Stream::Control), 1);
    }

    #[test]
    fn loss_and_outages_are_the_engines_and_reordering_is_counted_at_release() {
        let cfg = DirectionConfig {
            loss: LossConfig::Bernoulli { percent: 50.0 },
            outages: vec![Outage {
                from_s: 1.0,
                to_s: 2.0,
            }],
            ..delayed(5.0)
        };
        let mut s = Scheduler::new(&cfg, 9, 0);
        for i in 0..3000u64 {
            s.offer(Stream::Status, vec![0], i * NS_PER_MS);
        }
        let c = s.counts(Stream::Status);
        assert_eq!(c.partitioned, 1000);
        assert!((c.lost as f64 - 1000.0).abs() < 120.0, "{c:?}");
        // Two samples released out of order: the later arrival first.
        let mut s = Scheduler::new(&DirectionConfig::default(), 1, 0);
        s.offer(Stream::Control, vec![1], 10);
        s.offer(Stream::Control, vec![2], 5);
        let a = s.pop_due(10).unwrap();
        let b = s.pop_due(10).unwrap();
        assert_eq!((a.payload[0], a.reordered), (2, false));
        assert_eq!((b.payload[0], b.reordered), (1, true));
    }

    #[test]
    fn a_per_stream_override_applies_to_its_stream_only() {
        let text = "delay_ms = 20.0\n[status]\ndelay_ms = 80.0\n";
        let cfg: DirectionConfig =
            teleop_shared::config::parse_toml(text, std::path::Path::new("d.toml")).unwrap();
        let mut s = Scheduler::new(&cfg, 1, 0);
        s.offer(Stream::Status, vec![1], 0);
        s.offer(Stream::Control, vec![2], 0);
        assert_eq!(s.pop_due(u64::MAX).unwrap().release_ns, 20 * NS_PER_MS);
        assert_eq!(s.pop_due(u64::MAX).unwrap().release_ns, 80 * NS_PER_MS);
    }
}
