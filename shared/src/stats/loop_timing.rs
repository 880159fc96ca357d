//! How a fixed-rate loop kept time: achieved rate and lateness behind the deadlines.

use super::Histogram;
use crate::msg::LoopReport;

/// Records the lateness of each tick against its deadline.
#[derive(Debug, Clone)]
pub struct LoopMonitor {
    period_ns: u64,
    late: Histogram,
    ticks: u64,
    overruns: u64,
    last_overrun_ns: Option<u64>,
    first_ns: Option<u64>,
    last_ns: u64,
}

impl LoopMonitor {
    /// A monitor for a loop of period `period_ns`.
    pub fn new(period_ns: u64) -> Self {
        Self {
            period_ns,
            late: Histogram::new(),
            ticks: 0,
            overruns: 0,
            last_overrun_ns: None,
            first_ns: None,
            last_ns: 0,
        }
    }

    /// Records a tick that started at `now_ns` for the deadline `deadline_ns`.
    pub fn tick(&mut self, deadline_ns: u64, now_ns: u64) {
        let late = now_ns.saturating_sub(deadline_ns);
        self.late.record(late);
        if late > self.period_ns {
            self.overruns += 1;
            self.last_overrun_ns = Some(now_ns);
        }
        self.ticks += 1;
        self.first_ns.get_or_insert(now_ns);
        self.last_ns = now_ns;
    }

    /// Ticks that started more than a period late.
    pub fn overruns(&self) -> u64 {
        self.overruns
    }

    /// Start time of the latest tick that started more than a period late, if any.
    pub fn last_overrun_ns(&self) -> Option<u64> {
        self.last_overrun_ns
    }

    /// The loop's figures so far.
    pub fn report(&self) -> LoopReport {
        let span = self.first_ns.map_or(0, |f| self.last_ns - f);
        let rate_hz = if span > 0 && self.ticks > 1 {
            (self.ticks - 1) as f64 * 1e9 / span as f64
        } else {
            0.0
        };
        LoopReport {
            ticks: self.ticks,
            rate_hz,
            late_p50_us: self.late.quantile_us(0.5).unwrap_or(0.0),
            late_p99_us: self.late.quantile_us(0.99).unwrap_or(0.0),
            late_max_us: self.late.max().map_or(0.0, |m| m as f64 / 1000.0),
            overruns: self.overruns,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rate_and_lateness_from_deadlines() {
        let mut m = LoopMonitor::new(1_000_000);
        for k in 0..1001u64 {
            let late = if k == 500 { 2_500_000 } else { 20_000 };
            m.tick(k * 1_000_000, k * 1_000_000 + late);
        }
        let r = m.report();
        assert_eq!(r.ticks, 1001);
        assert!((r.rate_hz - 1000.0).abs() < 1.0, "{}", r.rate_hz);
        assert!((r.late_p50_us - 20.0).abs() < 1.0);
        assert!((r.late_max_us - 2500.0).abs() < 1e-9);
        assert_eq!(r.overruns, 1);
        assert_eq!(m.last_overrun_ns(), Some(500 * 1_000_000 + 2_500_000));
    }
}
