//! A log-linear histogram of durations fine enough to tell a 20 ms delay from 20.1 ms:
//! 2048 sub-buckets per power of two (buckets 0.05 to 0.1 % wide: 8 µs at 20 ms, so a
//! quantile is within 4 µs; exact below 2048 ns), values up to about 2^40 ns (18
//! minutes), constant memory (about 490 kB), exact count, minimum and maximum. The
//! shared `stats::Histogram` (3 %) is too coarse to check a delay against its configured
//! value to half a millisecond.

/// Sub-buckets per power of two.
const SUB: usize = 2048;
/// log2(SUB).
const SUB_BITS: u32 = 11;
/// Octaves above the first linear range (the last holds values up to 2^40 ns).
const OCTAVES: usize = 29;
const LEN: usize = SUB * (OCTAVES + 1);

/// Histogram of values in nanoseconds.
#[derive(Debug, Clone)]
pub struct FineHistogram {
    counts: Vec<u64>,
    total: u64,
    min: u64,
    max: u64,
}

impl Default for FineHistogram {
    fn default() -> Self {
        Self::new()
    }
}

impl FineHistogram {
    /// An empty histogram.
    pub fn new() -> Self {
        Self {
            counts: vec![0; LEN],
            total: 0,
            min: u64::MAX,
            max: 0,
        }
    }

    fn index(v: u64) -> usize {
        if v < SUB as u64 {
            return v as usize;
        }
        let msb = 63 - v.leading_zeros();
        let octave = (msb - SUB_BITS + 1) as usize;
        let sub = (v >> (msb - SUB_BITS)) as usize - SUB;
        (octave * SUB + sub).min(LEN - 1)
    }

    fn lower(i: usize) -> u64 {
        if i < SUB {
            return i as u64;
        }
        let (octave, sub) = (i / SUB, i % SUB);
        ((SUB + sub) as u64) << (octave - 1)
    }

    /// Records one value.
    pub fn record(&mut self, v: u64) {
        self.counts[Self::index(v)] += 1;
        self.total += 1;
        self.min = self.min.min(v);
        self.max = self.max.max(v);
    }

    /// Adds every record of `other`.
    pub fn merge(&mut self, other: &FineHistogram) {
        for (a, b) in self.counts.iter_mut().zip(&other.counts) {
            *a += b;
        }
        self.total += other.total;
        self.min = self.min.min(other.min);
        self.max = self.max.max(other.max);
    }

    /// Values recorded.
    pub fn count(&self) -> u64 {
        self.total
    }

    /// Largest value recorded.
    pub fn max(&self) -> Option<u64> {
        (self.total > 0).then_some(self.max)
    }

    /// The value below which a fraction `q` of the records lie: the middle of its bucket,
    /// never outside the recorded range.
    pub fn quantile(&self, q: f64) -> Option<u64> {
        if self.total == 0 {
            return None;
        }
        let rank = ((q.clamp(0.0, 1.0) * self.total as f64).ceil() as u64).max(1);
        let mut seen = 0;
        for (i, c) in self.counts.iter().enumerate() {
            seen += c;
            if seen >= rank {
                let mid = if i < SUB || i + 1 >= LEN {
                    Self::lower(i)
                } else {
                    (Self::lower(i) + Self::lower(i + 1)) / 2
                };
                return Some(mid.clamp(self.min, self.max));
            }
        }
        Some(self.max)
    }

    /// `quantile` in microseconds.
    pub fn quantile_us(&self, q: f64) -> Option<f64> {
        self.quantile(q).map(|ns| ns as f64 / 1e3)
    }

    /// `max` in microseconds.
    pub fn max_us(&self) -> Option<f64> {
        self.max().map(|ns| ns as f64 / 1e3)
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
    fn a_20_ms_delay_is_resolved_to_4_microseconds() {
        let mut h = FineHistogram::new();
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
        let mut h = FineHistogram::new();
        for v in [3, 3, 3, 2000] {
            h.record(v);
        }
        assert_eq!(h.quantile(0.5), Some(3));
        assert_eq!(h.quantile(1.0), Some(2000));
        for v in [2048u64, 2049, 4095, 4096, 1_000_000, 123_456_789, 1 << 39] {
            let i = FineHistogram::index(v);
            assert!(
                FineHistogram::lower(i) <= v && v < FineHistogram::lower(i + 1),
                "{v}"
            );
        }
    }

    #[test]
    fn merge_adds_and_clear_forgets() {
        let (mut a, mut b) = (FineHistogram::new(), FineHistogram::new());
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
