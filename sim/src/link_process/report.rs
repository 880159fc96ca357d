//! What the link reports: a live line per direction per interval, and at exit a report
//! per direction and stream (delivered, dropped by cause, duplicated, reordered,
//! corrupted, and the measured delay against the configured one), as text and as JSON
//! (`--summary-json`).

use serde::Serialize;

use super::liveliness::TokenEvent;
use super::stats::{IntervalStats, StreamStats};
use super::Direction;
use crate::impair::{Counts, DirectionConfig};

/// One stream (or both together) over the run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StreamReport {
    /// Samples that reached the link.
    pub offered: u64,
    /// Copies republished (duplicates included).
    pub delivered: u64,
    /// Dropped by the loss model.
    pub lost: u64,
    /// Dropped by an outage.
    pub partitioned: u64,
    /// Dropped because the rate-limited queue was full.
    pub queue_full: u64,
    /// Extra copies made.
    pub duplicated: u64,
    /// Released after a later arrival.
    pub reordered: u64,
    /// Copies with a flipped bit.
    pub corrupted: u64,
    /// Copies still waiting for their release when the link stopped.
    pub pending_at_exit: u64,
    /// Republications Zenoh refused.
    pub publish_errors: u64,
    /// Measured delay, arrival at the link to republication (µs).
    pub delay_p50_us: Option<f64>,
    /// 99th percentile of the measured delay (µs).
    pub delay_p99_us: Option<f64>,
    /// Largest measured delay (µs).
    pub delay_max_us: Option<f64>,
    /// Median of the delays the engine drew from the configuration (µs).
    pub scheduled_p50_us: Option<f64>,
    /// 99th percentile of the scheduled delays (µs).
    pub scheduled_p99_us: Option<f64>,
    /// Median of measured less scheduled: how late the timer was (µs).
    pub late_p50_us: Option<f64>,
    /// 99th percentile of the lateness (µs).
    pub late_p99_us: Option<f64>,
    /// Largest lateness (µs).
    pub late_max_us: Option<f64>,
    /// The engine's own counts (its `delivered` and `reordered` mean scheduled).
    pub engine: Counts,
}

impl StreamReport {
    /// The report of a stream whose engine counted `c`, whose timer measured `s`, with
    /// `pending` copies left.
    pub fn new(c: Counts, s: &StreamStats, pending: u64) -> Self {
        Self {
            offered: c.offered,
            delivered: s.delivered,
            lost: c.lost,
            partitioned: c.partitioned,
            queue_full: c.queue_full,
            duplicated: c.duplicated,
            reordered: s.reordered,
            corrupted: c.corrupted,
            pending_at_exit: pending,
            publish_errors: s.publish_errors,
            delay_p50_us: s.delay.quantile_us(0.5),
            delay_p99_us: s.delay.quantile_us(0.99),
            delay_max_us: s.delay.max_us(),
            scheduled_p50_us: s.scheduled.quantile_us(0.5),
            scheduled_p99_us: s.scheduled.quantile_us(0.99),
            late_p50_us: s.late.quantile_us(0.5),
            late_p99_us: s.late.quantile_us(0.99),
            late_max_us: s.late.max_us(),
            engine: c,
        }
    }

    /// Fraction of the offered samples lost to the loss model.
    pub fn loss_fraction(&self) -> f64 {
        self.lost as f64 / self.offered.max(1) as f64
    }
}

/// One direction.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DirectionReport {
    /// Its configuration.
    pub configured: DirectionConfig,
    /// Measured median delay less the configured `delay_ms`, both streams (µs).
    pub delay_p50_error_us: Option<f64>,
    /// Both streams together.
    pub total: StreamReport,
    /// Command or feedback.
    pub control: StreamReport,
    /// Status.
    pub status: StreamReport,
}

/// The whole run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LinkSummary {
    /// Seconds the link bridged.
    pub duration_s: f64,
    /// The time outages are counted from, on the link's clock (ns since the Unix epoch).
    pub origin_unix_ns: u64,
    /// The seed.
    pub seed: u64,
    /// Master → slave.
    pub master_to_slave: DirectionReport,
    /// Slave → master.
    pub slave_to_master: DirectionReport,
    /// Every proxy liveliness token change, in order.
    pub liveliness: Vec<TokenEvent>,
    /// Whether the Zenoh session closed within its timeout.
    pub closed_cleanly: bool,
}

impl LinkSummary {
    /// A direction's report.
    pub fn direction(&self, dir: Direction) -> &DirectionReport {
        match dir {
            Direction::MasterToSlave => &self.master_to_slave,
            Direction::SlaveToMaster => &self.slave_to_master,
        }
    }

    /// The printed report.
    pub fn to_text(&self) -> String {
        let mut out = format!(
            "teleop-sim link: {:.1} s, seed {}, session closed {}\n",
            self.duration_s,
            self.seed,
            if self.closed_cleanly {
                "cleanly"
            } else {
                "late (abandoned)"
            }
        );
        for dir in Direction::BOTH {
            out.push_str(&direction_text(dir, self.direction(dir)));
        }
        for e in &self.liveliness {
            out.push_str(&format!(
                "  token {:>8.3} s  {} {} ({})\n",
                e.at_s,
                if e.declared { "declared " } else { "withdrawn" },
                e.key,
                e.reason
            ));
        }
        out
    }
}

fn us(v: Option<f64>) -> String {
    v.map_or("-".into(), |v| format!("{:.3}", v / 1e3))
}

fn direction_text(dir: Direction, d: &DirectionReport) -> String {
    let c = &d.configured;
    let mut out = format!(
        "{} (configured: delay {} ms, jitter {} ms {:?}, loss {:?}, duplicate {} %, corrupt {} %, {} outage(s)); median delay error {} µs\n",
        dir.label(),
        c.delay_ms,
        c.jitter.ms,
        c.jitter.distribution,
        c.loss,
        c.duplicate_percent,
        c.corrupt_percent,
        c.outages.len(),
        d.delay_p50_error_us.map_or("-".into(), |e| format!("{e:+.1}")),
    );
    for (name, s) in [
        ("control", &d.control),
        ("status", &d.status),
        ("total", &d.total),
    ] {
        out.push_str(&format!(
            "  {name:<7} offered {}, delivered {}; dropped: lost {} ({:.2} %), partitioned {}, queue full {}; duplicated {}, reordered {}, corrupted {}, pending {}, publish errors {}\n\
             \x20         delay p50 {} ms p99 {} ms max {} ms (scheduled p50 {} p99 {}); late p50 {} ms p99 {} ms max {} ms\n",
            s.offered, s.delivered, s.lost, 100.0 * s.loss_fraction(), s.partitioned, s.queue_full,
            s.duplicated, s.reordered, s.corrupted, s.pending_at_exit, s.publish_errors,
            us(s.delay_p50_us), us(s.delay_p99_us), us(s.delay_max_us),
            us(s.scheduled_p50_us), us(s.scheduled_p99_us),
            us(s.late_p50_us), us(s.late_p99_us), us(s.late_max_us),
        ));
    }
    out
}

/// Both streams' engine counts added (a field the engine gains later stays at zero here
/// until it is added).
#[allow(clippy::needless_update)]
pub fn sum_counts(a: Counts, b: Counts) -> Counts {
    Counts {
        offered: a.offered + b.offered,
        delivered: a.delivered + b.delivered,
        lost: a.lost + b.lost,
        partitioned: a.partitioned + b.partitioned,
        duplicated: a.duplicated + b.duplicated,
        corrupted: a.corrupted + b.corrupted,
        reordered: a.reordered + b.reordered,
        queue_full: a.queue_full + b.queue_full,
        ..Counts::default()
    }
}

/// `now − before`, field by field.
#[allow(clippy::needless_update)]
pub fn counts_since(now: Counts, before: Counts) -> Counts {
    Counts {
        offered: now.offered - before.offered,
        delivered: now.delivered - before.delivered,
        lost: now.lost - before.lost,
        partitioned: now.partitioned - before.partitioned,
        duplicated: now.duplicated - before.duplicated,
        corrupted: now.corrupted - before.corrupted,
        reordered: now.reordered - before.reordered,
        queue_full: now.queue_full - before.queue_full,
        ..Counts::default()
    }
}

/// The live line of one direction over the last interval: `c` the engines' counts over
/// it (both streams), `i` what the timer released.
pub fn live_line(dir: Direction, elapsed_s: f64, c: Counts, i: &IntervalStats) -> String {
    format!(
        "{elapsed_s:7.1} s  {:<12}  delivered {:5}  dropped: lost {} partitioned {} queue-full {}  duplicated {}  reordered {}  corrupted {}  delay p50 {} ms p99 {} ms",
        dir.label(),
        i.delivered,
        c.lost,
        c.partitioned,
        c.queue_full,
        c.duplicated,
        i.reordered,
        c.corrupted,
        us(i.delay.quantile_us(0.5)),
        us(i.delay.quantile_us(0.99)),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::link_process::stats::{DirectionStats, Released};
    use teleop_shared::transport::Stream;

    fn stats() -> DirectionStats {
        let mut d = DirectionStats::default();
        for i in 0..1000u64 {
            let arrival_ns = i * 1_000_000;
            d.record(&Released {
                stream: Stream::Control,
                arrival_ns,
                release_ns: arrival_ns + 20_000_000,
                left_ns: arrival_ns + 20_000_000 + (i % 100) * 1_000,
                reordered: false,
                published: true,
            });
        }
        d
    }

    #[test]
    fn a_stream_report_combines_engine_counts_and_timer_figures() {
        let c = Counts {
            offered: 1100,
            lost: 100,
            delivered: 1000,
            ..Default::default()
        };
        let r = StreamReport::new(c, &stats().control, 0);
        assert_eq!((r.offered, r.delivered, r.lost), (1100, 1000, 100));
        assert!((r.loss_fraction() - 100.0 / 1100.0).abs() < 1e-12);
        let p50 = r.delay_p50_us.unwrap();
        assert!((p50 - 20_050.0).abs() < 25.0, "{p50}");
        assert_eq!(r.scheduled_p50_us, Some(20_000.0));
        let late99 = r.late_p99_us.unwrap();
        assert!((late99 - 98.0).abs() < 0.1, "{late99}");
        assert_eq!(r.late_max_us, Some(99.0));
    }

    #[test]
    fn the_live_line_shows_counts_and_delays() {
        let d = stats();
        let c = Counts {
            lost: 7,
            ..Default::default()
        };
        let line = live_line(Direction::MasterToSlave, 3.0, c, &d.interval);
        assert!(line.contains("master→slave"), "{line}");
        assert!(line.contains("delivered  1000"), "{line}");
        assert!(line.contains("lost 7"), "{line}");
        assert!(line.contains("delay p50 20.0"), "{line}");
    }

    #[test]
    fn counts_add_and_subtract_field_by_field() {
        let a = Counts {
            offered: 5,
            lost: 2,
            ..Default::default()
        };
        let s = sum_counts(a, a);
        assert_eq!((s.offered, s.lost), (10, 4));
        assert_eq!(counts_since(s, a), a);
    }
}
