//! The other port's input energy, as this port may count on it.
//!
//! Messages carry the sender's cumulative input energy. Because the value only grows, the
//! newest largest value is all that matters: a lost sample loses nothing (the next one
//! carries the total), a late or duplicated one lowers nothing. What is credited is bounded
//! twice, so that no single sample, however forged, can switch the controller off:
//!
//! - the credit grows at most `max_power_w` times the time since the last credit;
//! - a value below what was seen means the other site started again (its energy counts
//!   from zero): the credit starts again from that value, with nothing carried over.

/// Values within this of the largest seen are not a restart (J): rounding of the sender's
/// sums, nothing more.
const RESTART_TOLERANCE_J: f64 = 1e-9;

/// The accepted view of the other port's cumulative input energy.
#[derive(Debug, Clone, PartialEq)]
pub struct RemoteCredit {
    max_power_w: f64,
    /// The other site's value when this count began.
    base: Option<f64>,
    /// Largest value seen since `base`, relative to it.
    seen: f64,
    /// Energy credited so far (≤ `seen`).
    credit: f64,
    last_ns: Option<u64>,
    restarts: u64,
    refused: u64,
}

impl RemoteCredit {
    /// No credit yet; the credit grows at most `max_power_w` (W).
    pub fn new(max_power_w: f64) -> Self {
        Self {
            max_power_w,
            base: None,
            seen: 0.0,
            credit: 0.0,
            last_ns: None,
            restarts: 0,
            refused: 0,
        }
    }

    /// Takes a received cumulative value. Returns true when it shows the other site
    /// started its count again (the caller's observer must start again too).
    pub fn observe(&mut self, value: f64) -> bool {
        if !value.is_finite() || value < 0.0 {
            self.refused += 1;
            return false;
        }
        let Some(base) = self.base else {
            self.base = Some(value);
            return false;
        };
        if value + RESTART_TOLERANCE_J < base + self.seen {
            self.base = Some(value);
            self.seen = 0.0;
            self.credit = 0.0;
            self.restarts += 1;
            return true;
        }
        self.seen = self.seen.max(value - base);
        false
    }

    /// Moves the credit towards what was seen, at most `max_power_w` since the last call;
    /// returns the credit (J).
    pub fn advance(&mut self, now_ns: u64) -> f64 {
        let elapsed = self
            .last_ns
            .map_or(0.0, |t| now_ns.saturating_sub(t) as f64 * 1e-9);
        self.last_ns = Some(now_ns);
        self.credit = self.seen.min(self.credit + self.max_power_w * elapsed);
        self.credit
    }

    /// The credit (J).
    pub fn credit(&self) -> f64 {
        self.credit
    }

    /// Times the other site's count started again.
    pub fn restarts(&self) -> u64 {
        self.restarts
    }

    /// Values refused (negative or not finite).
    pub fn refused(&self) -> u64 {
        self.refused
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MS: u64 = 1_000_000;

    #[test]
    fn counts_from_the_first_value_and_keeps_the_largest() {
        let mut c = RemoteCredit::new(1e6);
        c.observe(5.0);
        assert_eq!(c.advance(0), 0.0);
        c.observe(7.0);
        assert_eq!(c.advance(MS), 2.0);
        // A late sample with an older, smaller total lowers nothing... unless it is a
        // restart; a value equal to the largest is not.
        assert!(!c.observe(7.0));
        assert_eq!(c.advance(2 * MS), 2.0);
    }

    #[test]
    fn a_forged_huge_value_is_credited_no_faster_than_the_power_bound() {
        let mut c = RemoteCredit::new(10.0);
        c.observe(0.0);
        c.advance(0);
        c.observe(1e12);
        // 10 W over 1 ms is 10 mJ.
        assert!((c.advance(MS) - 0.01).abs() < 1e-12);
        assert!((c.advance(2 * MS) - 0.02).abs() < 1e-12);
    }

    #[test]
    fn a_smaller_value_is_a_restart_and_forfeits_the_credit() {
        let mut c = RemoteCredit::new(1e6);
        c.advance(0);
        c.observe(1.0);
        c.observe(3.0);
        assert_eq!(c.advance(MS), 2.0);
        assert!(c.observe(0.5));
        assert_eq!(c.restarts(), 1);
        assert_eq!(c.advance(2 * MS), 0.0);
        c.observe(0.75);
        assert_eq!(c.advance(3 * MS), 0.25);
    }

    #[test]
    fn negative_and_non_finite_values_are_refused() {
        let mut c = RemoteCredit::new(1e6);
        c.advance(0);
        c.observe(1.0);
        for v in [f64::NAN, f64::INFINITY, -1.0] {
            assert!(!c.observe(v));
        }
        assert_eq!(c.refused(), 3);
        c.observe(2.0);
        assert_eq!(c.advance(MS), 1.0);
    }
}
