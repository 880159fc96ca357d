//! What a direction's timer thread measured, shared with the reporter under a short lock.
//!
//! The timer records each release (one lock per batch of due samples, a few array
//! increments each, no allocation, no formatting); the reporter takes the interval's
//! figures once per live line by swapping in an empty set it keeps, so neither side ever
//! waits for the other's work.

use teleop_shared::transport::Stream;

use super::schedule::Release;
use teleop_shared::stats::Histogram;

/// One stream's releases over the whole run (fine histograms: a delay to a few µs).
#[derive(Debug, Clone)]
pub struct StreamStats {
    /// Samples republished (duplicates included).
    pub delivered: u64,
    /// Released after a later arrival of the same stream.
    pub reordered: u64,
    /// Republications Zenoh refused.
    pub publish_errors: u64,
    /// Measured delay: arrival at the link to republication (ns).
    pub delay: Histogram,
    /// The delay the engine scheduled (ns): the configured delay, jitter and rate.
    pub scheduled: Histogram,
    /// How late the timer republished (ns): measured less scheduled.
    pub late: Histogram,
}

impl Default for StreamStats {
    fn default() -> Self {
        Self {
            delivered: 0,
            reordered: 0,
            publish_errors: 0,
            delay: Histogram::fine(),
            scheduled: Histogram::fine(),
            late: Histogram::fine(),
        }
    }
}

impl StreamStats {
    fn record(&mut self, r: &Released) {
        self.delivered += 1;
        self.reordered += u64::from(r.reordered);
        self.publish_errors += u64::from(!r.published);
        self.delay.record(r.left_ns.saturating_sub(r.arrival_ns));
        self.scheduled
            .record(r.release_ns.saturating_sub(r.arrival_ns));
        self.late.record(r.left_ns.saturating_sub(r.release_ns));
    }

    /// Both streams' figures together.
    pub fn merged(&self, other: &StreamStats) -> StreamStats {
        let mut m = self.clone();
        m.delivered += other.delivered;
        m.reordered += other.reordered;
        m.publish_errors += other.publish_errors;
        m.delay.merge(&other.delay);
        m.scheduled.merge(&other.scheduled);
        m.late.merge(&other.late);
        m
    }
}

/// Both streams' releases since the last live line.
#[derive(Debug, Clone)]
pub struct IntervalStats {
    /// Samples republished.
    pub delivered: u64,
    /// Released after a later arrival.
    pub reordered: u64,
    /// Measured delay (ns).
    pub delay: Histogram,
}

impl Default for IntervalStats {
    fn default() -> Self {
        Self {
            delivered: 0,
            reordered: 0,
            delay: Histogram::fine(),
        }
    }
}

impl IntervalStats {
    /// Forgets everything.
    pub fn clear(&mut self) {
        self.delivered = 0;
        self.reordered = 0;
        self.delay.clear();
    }
}

/// One release as the timer saw it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Released {
    /// Which stream.
    pub stream: Stream,
    /// Arrival at the link (ns).
    pub arrival_ns: u64,
    /// Scheduled release (ns).
    pub release_ns: u64,
    /// When it was handed to Zenoh (ns).
    pub left_ns: u64,
    /// Released after a later arrival.
    pub reordered: bool,
    /// Zenoh accepted it.
    pub published: bool,
}

impl Released {
    /// The figures of `r`, handed to Zenoh at `left_ns`.
    pub fn of(r: &Release, left_ns: u64, published: bool) -> Self {
        Self {
            stream: r.stream,
            arrival_ns: r.arrival_ns,
            release_ns: r.release_ns,
            left_ns,
            reordered: r.reordered,
            published,
        }
    }
}

/// A direction's figures.
#[derive(Debug, Clone, Default)]
pub struct DirectionStats {
    /// The control stream over the run.
    pub control: StreamStats,
    /// The status stream over the run.
    pub status: StreamStats,
    /// Both streams since the last live line.
    pub interval: IntervalStats,
}

impl DirectionStats {
    /// Records one release.
    pub fn record(&mut self, r: &Released) {
        match r.stream {
            Stream::Control => self.control.record(r),
            Stream::Status => self.status.record(r),
        }
        self.interval.delivered += 1;
        self.interval.reordered += u64::from(r.reordered);
        self.interval
            .delay
            .record(r.left_ns.saturating_sub(r.arrival_ns));
    }

    /// Swaps the interval's figures with `spare` (cleared here first): `spare` then holds
    /// the interval that ended.
    pub fn take_interval(&mut self, spare: &mut IntervalStats) {
        spare.clear();
        std::mem::swap(&mut self.interval, spare);
    }

    /// One stream's figures.
    pub fn stream(&self, stream: Stream) -> &StreamStats {
        match stream {
            Stream::Control => &self.control,
            Stream::Status => &self.status,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn released(stream: Stream, arrival_ms: u64, late_us: u64, reordered: bool) -> Released {
        let arrival_ns = arrival_ms * 1_000_000;
        Released {
            stream,
            arrival_ns,
            release_ns: arrival_ns + 20_000_000,
            left_ns: arrival_ns + 20_000_000 + late_us * 1_000,
            reordered,
            published: true,
        }
    }

    #[test]
    fn delays_lateness_and_counts_per_stream_and_interval() {
        let mut d = DirectionStats::default();
        for i in 0..100 {
            d.record(&released(Stream::Control, i, i % 10, i == 50));
        }
        d.record(&released(Stream::Status, 7, 3, false));
        assert_eq!(d.control.delivered, 100);
        assert_eq!(d.control.reordered, 1);
        assert_eq!(d.status.delivered, 1);
        let p50 = d.control.delay.quantile_us(0.5).unwrap();
        assert!((p50 - 20_004.0).abs() < 25.0, "p50 {p50} µs");
        assert_eq!(d.control.scheduled.quantile(0.99), Some(20_000_000));
        let late = d.control.late.quantile_us(0.5).unwrap();
        assert!((late - 4.0).abs() < 0.01, "late p50 {late} µs");
        assert_eq!(d.control.late.max(), Some(9_000));
        let all = d.control.merged(&d.status);
        assert_eq!(all.delivered, 101);
        assert_eq!(all.delay.count(), 101);
    }

    #[test]
    fn taking_the_interval_starts_a_new_one() {
        let mut d = DirectionStats::default();
        let mut spare = IntervalStats::default();
        d.record(&released(Stream::Control, 1, 0, false));
        d.take_interval(&mut spare);
        assert_eq!(spare.delivered, 1);
        assert_eq!(d.interval.delivered, 0);
        d.record(&released(Stream::Control, 2, 0, true));
        d.take_interval(&mut spare);
        assert_eq!((spare.delivered, spare.reordered), (1, 1));
        assert_eq!(d.control.delivered, 2, "the run's figures stay");
    }
}
