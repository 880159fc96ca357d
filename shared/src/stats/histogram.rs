//! A log-linear histogram of non-negative durations: constant memory, a relative
//! precision set by its resolution (about 3 % for the sites' statistics, 0.1 % for the
//! link process's delays), exact count, minimum and maximum.

/// Histogram of values in nanoseconds.
#[derive(Debug, Clone)]
pub struct Histogram {
    /// log2 of the sub-buckets per power of two.
    sub_bits: u32,
    counts: Vec<u64>,
    total: u64,
    min: u64,
    max: u64,
}

impl Default for Histogram {
    fn default() -> Self {
        Self::new()
    }
}

impl Histogram {
    /// An empty histogram of about 3 % precision (32 sub-buckets per power of two,
    /// values up to 2^48 ns): the sites' link and loop statistics.
    pub fn new() -> Self {
        Self::with_resolution(5, 44)
    }

    /// An empty histogram fine enough to tell a 20 ms delay from 20.1 ms: 2048
    /// sub-buckets per power of two (0.05 to 0.1 % wide: 8 µs at 20 ms, so a quantile is
    /// within 4 µs; exact below 2048 ns), values up to about 2^40 ns, about 490 kB.
    pub fn fine() -> Self {
        Self::with_resolution(11, 29)
    }

    /// `2^sub_bits` sub-buckets per power of two, `octaves` powers of two above the
    /// first linear range.
    fn with_resolution(sub_bits: u32, octaves: usize) -> Self {
        Self {
            sub_bits,
            counts: vec![0; (1 << sub_bits) * (octaves + 1)],
            total: 0,
            min: u64::MAX,
            max: 0,
        }
    }

    fn sub(&self) -> usize {
        1 << self.sub_bits
    }

    fn index(&self, v: u64) -> usize {
        let sub = self.sub();
        if v < sub as u64 {
            return v as usize;
        }
        let msb = 63 - v.leading_zeros(); // v >= sub → msb >= sub_bits
        let octave = (msb - self.sub_bits + 1) as usize;
        let within = (v >> (msb - self.sub_bits)) as usize - sub;
        (octave * sub + within).min(self.counts.len() - 1)
    }

    /// Lower edge of a bucket.
    fn lower(&self, i: usize) -> u64 {
        let sub = self.sub();
        if i < sub {
            return i as u64;
        }
        ((sub + i % sub) as u64) << (i / sub - 1)
    }

    /// Records one value.
    pub fn record(&mut self, v: u64) {
        let i = self.index(v);
        self.counts[i] += 1;
        self.total += 1;
        self.min = self.min.min(v);
        self.max = self.max.max(v);
    }

    /// Adds every record of `other` (of the same resolution).
    pub fn merge(&mut self, other: &Histogram) {
        debug_assert_eq!(self.sub_bits, other.sub_bits);
        for (a, b) in self.counts.iter_mut().zip(&other.counts) {
            *a += b;
        }
        self.total += other.total;
        self.min = self.min.min(other.min);
        self.max = self.max.max(other.max);
    }

    /// Number of values recorded.
    pub fn count(&self) -> u64 {
        self.total
    }

    /// Largest value recorded.
    pub fn max(&self) -> Option<u64> {
        (self.total > 0).then_some(self.max)
    }

    /// The value below which a fraction `q` (0..=1) of the records lie, to bucket
    /// precision and never outside the recorded range.
    pub fn quantile(&self, q: f64) -> Option<u64> {
        if self.total == 0 {
            return None;
        }
        let rank = ((q.clamp(0.0, 1.0) * self.total as f64).ceil() as u64).max(1);
        let mut seen = 0;
        for (i, c) in self.counts.iter().enumerate() {
            seen += c;
            if seen >= rank {
                let mid = if i < self.sub() || i + 1 >= self.counts.len() {
                    self.lower(i)
                } else {
                    (self.lower(i) + self.lower(i + 1)) / 2
                };
                return Some(mid.clamp(self.min, self.max));
            }
        }
        Some(self.max)
    }

    /// `quantile` in microseconds.
    pub fn quantile_us(&self, q: f64) -> Option<f64> {
        self.quantile(q).map(|ns| ns as f64 / 1000.0)
    }

    /// `max` in microseconds.
    pub fn max_us(&self) -> Option<f64> {
        self.max().map(|ns| ns as f64 / 1000.0)
    }

    /// Forgets every record.
    pub fn clear(&mut self) {
        self.counts.iter_mut().for_each(|c| *c = 0);
        self.total = 0;
        self.min = u64::MAX;
        self.max = 0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_are_within_bucket_precision() {
        let mut h = Histogram::new();
        for v in 1..=10_000u64 {
            h.record(v * 1000);
        }
        let p50 = h.quantile(0.5).unwrap() as f64;
        let p99 = h.quantile(0.99).unwrap() as f64;
        assert!((p50 / 5_000_000.0 - 1.0).abs() < 0.04, "p50 {p50}");
        assert!((p99 / 9_900_000.0 - 1.0).abs() < 0.04, "p99 {p99}");
        assert_eq!(h.quantile(1.0), Some(10_000_000));
        assert_eq!(h.max(), Some(10_000_000));
        assert_eq!(h.count(), 10_000);
    }

    #[test]
    fn small_values_are_exact_and_empty_is_none() {
        let mut h = Histogram::new();
        assert_eq!(h.quantile(0.5), None);
        for v in [3, 3, 3, 7] {
            h.record(v);
        }
        assert_eq!(h.quantile(0.5), Some(3));
        assert_eq!(h.quantile(1.0), Some(7));
        h.clear();
        assert_eq!(h.count(), 0);
    }

    #[test]
    fn huge_values_do_not_overflow_the_table() {
        let mut h = Histogram::new();
        h.record(u64::MAX);
        assert_eq!(h.quantile(0.5), Some(u64::MAX));
    }

    #[test]
    fn a_20_ms_delay_is_resolved_to_4_microseconds() {
        let mut h = Histogram::fine();
        for i in 0..1000u64 {
            h.record(20_000_000 + i * 100); // 20.0 to 20.1 ms
        }
        let p50 = h.quantile(0.5).unwrap() as f64;
        assert!((p50 - 20_050_000.0).abs() < 4_200.0, "p50 {p50}");
        assert_eq!(h.max(), Some(20_099_900));
        let p0 = h.quantile(0.0).unwrap() as f64;
        assert!((p0 - 20_000_000.0).abs() < 4_200.0, "p0 {p0}");
    }

    #[test]
    fn small_values_are_exact_and_bucket_edges_are_consistent() {
        let mut h = Histogram::fine();
        for v in [3, 3, 3, 2000] {
            h.record(v);
        }
        assert_eq!(h.quantile(0.5), Some(3));
        assert_eq!(h.quantile(1.0), Some(2000));
        for v in [2048u64, 2049, 4095, 4096, 1_000_000, 123_456_789, 1 << 39] {
            let i = h.index(v);
            assert!(h.lower(i) <= v && v < h.lower(i + 1), "{v}");
        }
    }

    #[test]
    fn merge_adds_and_clear_forgets() {
        let (mut a, mut b) = (Histogram::fine(), Histogram::fine());
        a.record(1_000);
        b.record(3_000_000);
        a.merge(&b);
        assert_eq!(a.count(), 2);
        assert_eq!(a.max(), Some(3_000_000));
        assert_eq!(a.quantile(0.0), Some(1_000));
        a.clear();
        assert_eq!(a.quantile(0.5), None);
        a.record(u64::MAX);
        assert_eq!(a.quantile(0.5), Some(u64::MAX));
    }
}
