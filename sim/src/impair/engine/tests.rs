//! Statistical tests of the engine over many seeded samples: what it measures matches what
//! is configured, within stated tolerances; the same seed gives the same schedule.

use proptest::prelude::*;

use super::*;
use crate::impair::config::{Distribution, JitterConfig, LossConfig, Outage};
use crate::impair::loss::Loss;

pub(super) const MS: u64 = 1_000_000;
const N: u64 = 100_000;

/// Offers `n` samples one per ms (payload = index) and drains at every ms and at the end;
/// returns `(index, delay_ms)` of every released copy in release order.
pub(super) fn run(cfg: DirectionConfig, seed: u64, n: u64) -> (Vec<(u64, f64)>, Counts) {
    let mut e = Impairment::new(cfg, seed, 0);
    let mut out = Vec::new();
    let drain = |e: &mut Impairment, now: u64, out: &mut Vec<(u64, f64)>| {
        while let Some((p, at)) = e.poll(now) {
            let i = u64::from_le_bytes(p[..8].try_into().unwrap());
            out.push((i, (at - i * MS) as f64 / MS as f64));
        }
    };
    for i in 0..n {
        e.offer(i.to_le_bytes().to_vec(), i * MS);
        drain(&mut e, i * MS, &mut out);
    }
    drain(&mut e, u64::MAX, &mut out);
    let c = e.counts();
    (out, c)
}

fn mean_std(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (n - 1.0);
    (m, var.sqrt())
}

fn jittered(ms: f64, distribution: Distribution, correlation: f64) -> DirectionConfig {
    DirectionConfig {
        delay_ms: 100.0,
        jitter: JitterConfig {
            ms,
            distribution,
            correlation,
        },
        ..DirectionConfig::default()
    }
}

#[test]
fn the_default_passes_every_sample_at_once_in_order() {
    let (out, c) = run(DirectionConfig::default(), 1, 1000);
    assert_eq!(out.len(), 1000);
    assert!(out
        .iter()
        .enumerate()
        .all(|(k, &(i, d))| i == k as u64 && d == 0.0));
    assert_eq!((c.delivered, c.lost, c.reordered), (1000, 0, 0));
}

#[test]
fn normal_pareto_and_mixed_jitter_have_the_configured_mean_and_spread() {
    // Delay 100 ms, 10 ms of jitter: far from the clamp at 0, so the moments are exact.
    for d in [
        Distribution::Normal,
        Distribution::Pareto,
        Distribution::ParetoNormal,
    ] {
        let (out, _) = run(jittered(10.0, d, 0.0), 7, N);
        let delays: Vec<f64> = out.iter().map(|x| x.1).collect();
        let (m, s) = mean_std(&delays);
        // Standard error of the mean 10/√N ≈ 0.03 ms; of the std (heavy Pareto tail) a few %.
        assert!((m - 100.0).abs() < 0.15, "{d:?}: mean {m}");
        assert!((s - 10.0).abs() < 0.6, "{d:?}: std {s}");
    }
}

#[test]
fn uniform_jitter_spans_plus_minus_its_size() {
    let (out, _) = run(jittered(20.0, Distribution::Uniform, 0.0), 3, N);
    let delays: Vec<f64> = out.iter().map(|x| x.1).collect();
    let (lo, hi) = delays
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), &x| (a.min(x), b.max(x)));
    assert!((80.0 - 1e-6..80.1).contains(&lo), "min {lo}");
    assert!((119.9..=120.0 + 1e-6).contains(&hi), "max {hi}");
    let (m, s) = mean_std(&delays);
    assert!((m - 100.0).abs() < 0.15, "mean {m}");
    assert!(
        (s - 20.0 / 3f64.sqrt()).abs() < 0.15,
        "std {s} (uniform: half-width / √3)"
    );
}

#[test]
fn correlation_ties_consecutive_delays_together() {
    let (mut out, _) = run(jittered(10.0, Distribution::Normal, 0.8), 5, N);
    out.sort_by_key(|x| x.0); // in the order offered (jitter reorders the releases)
    let d: Vec<f64> = out.iter().map(|x| x.1 - 100.0).collect();
    // x_k = 0.2 n_k + 0.8 x_{k−1}: lag-1 autocorrelation 0.8, std 0.2 σ / √(1 − 0.64).
    let lag1 =
        d.windows(2).map(|w| w[0] * w[1]).sum::<f64>() / d.iter().map(|x| x * x).sum::<f64>();
    assert!((lag1 - 0.8).abs() < 0.02, "lag-1 autocorrelation {lag1}");
    let (_, s) = mean_std(&d);
    assert!((s - 2.0 / 0.6).abs() < 0.1, "std {s}");
}

#[test]
fn jitter_reorders_unless_told_not_to() {
    let (out, c) = run(jittered(5.0, Distribution::Normal, 0.0), 9, 10_000);
    assert!(
        c.reordered > 1000,
        "5 ms of jitter at 1 ms spacing reorders: {}",
        c.reordered
    );
    let mut cfg = jittered(5.0, Distribution::Normal, 0.0);
    cfg.reorder = false;
    let (ordered, c) = run(cfg, 9, 10_000);
    assert_eq!(c.reordered, 0);
    assert!(ordered.windows(2).all(|w| w[0].0 < w[1].0), "in order");
    assert_eq!(out.len(), ordered.len());
}

#[test]
fn bernoulli_loss_matches_its_rate() {
    let cfg = DirectionConfig {
        loss: LossConfig::Bernoulli { percent: 20.0 },
        ..DirectionConfig::default()
    };
    let (out, c) = run(cfg, 11, N);
    let rate = c.lost as f64 / N as f64;
    // σ = √(p(1−p)/N) ≈ 0.0013: within 4σ.
    assert!((rate - 0.2).abs() < 0.005, "loss {rate}");
    assert_eq!(out.len() as u64 + c.lost, N);
}

/// Lengths of the runs of consecutive lost indices.
pub(super) fn bursts(out: &[(u64, f64)], n: u64) -> Vec<u64> {
    let mut got = vec![false; n as usize];
    for &(i, _) in out {
        got[i as usize] = true;
    }
    let mut runs = Vec::new();
    let mut run = 0;
    for g in got {
        if g {
            if run > 0 {
                runs.push(run);
            }
            run = 0;
        } else {
            run += 1;
        }
    }
    runs
}

#[test]
fn gilbert_elliott_loss_has_its_stationary_rate_and_burst_length() {
    let loss = LossConfig::GilbertElliott {
        p_percent: 2.0,
        r_percent: 25.0,
        loss_bad_percent: 100.0,
        loss_good_percent: 0.0,
    };
    let cfg = DirectionConfig {
        loss,
        ..DirectionConfig::default()
    };
    let (out, c) = run(cfg, 13, N);
    let rate = c.lost as f64 / N as f64;
    let expected = Loss::expected_rate(&loss); // 2 / 27 ≈ 0.074
    assert!((rate - expected).abs() < 0.01, "loss {rate} vs {expected}");
    let b = bursts(&out, N);
    let mean = b.iter().sum::<u64>() as f64 / b.len() as f64;
    // Bursts are geometric with mean 1 / r = 4 samples.
    assert!(
        (mean - 4.0).abs() < 0.25,
        "mean burst {mean} over {} bursts",
        b.len()
    );
    // Bernoulli at the same rate would give bursts of mean 1 / (1 − 0.074) ≈ 1.08.
}

#[test]
fn duplication_and_corruption_happen_at_their_rates() {
    let cfg = DirectionConfig {
        duplicate_percent: 10.0,
        corrupt_percent: 5.0,
        ..DirectionConfig::default()
    };
    let mut e = Impairment::new(cfg, 17, 0);
    let payload = vec![0u8; 100];
    let mut flipped = 0u64;
    for i in 0..N {
        e.offer(payload.clone(), i * MS);
        while let Some((p, _)) = e.poll(i * MS) {
            let bits: u32 = p.iter().map(|b| b.count_ones()).sum();
            assert!(bits <= 1, "one bit at most");
            flipped += u64::from(bits);
        }
    }
    let c = e.counts();
    let copies = N + c.duplicated;
    assert!(
        (c.duplicated as f64 / N as f64 - 0.10).abs() < 0.005,
        "{c:?}"
    );
    assert!(
        (c.corrupted as f64 / copies as f64 - 0.05).abs() < 0.004,
        "{c:?}"
    );
    assert_eq!(flipped, c.corrupted);
    assert_eq!(c.delivered, copies);
}

#[test]
fn an_outage_drops_everything_inside_it_and_expires_the_lease() {
    let cfg = DirectionConfig {
        outages: vec![Outage {
            from_s: 1.0,
            to_s: 3.0,
        }],
        ..DirectionConfig::default()
    };
    let (out, c) = run(cfg.clone(), 19, 5000);
    assert_eq!(c.partitioned, 2000);
    assert!(out.iter().all(|&(i, _)| !(1000..3000).contains(&i)));
    let e = Impairment::new(cfg, 19, 0);
    assert!(!e.lease_expired(1400 * MS));
    assert!(e.lease_expired(1500 * MS), "500 ms into the outage");
    assert!(!e.lease_expired(3000 * MS), "healed");
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 16, ..ProptestConfig::default() })]

    /// The same seed gives the same schedule, whatever the configuration.
    #[test]
    fn the_same_seed_gives_the_same_schedule(
        seed in any::<u64>(),
        delay in 0.0f64..50.0,
        jitter in 0.0f64..20.0,
        loss in 0.0f64..50.0,
        dup in 0.0f64..20.0,
    ) {
        let cfg = DirectionConfig {
            delay_ms: delay,
            jitter: JitterConfig { ms: jitter, distribution: Distribution::Pareto, correlation: 0.3 },
            loss: LossConfig::Bernoulli { percent: loss },
            duplicate_percent: dup,
            ..DirectionConfig::default()
        };
        let a = run(cfg.clone(), seed, 2000);
        let b = run(cfg.clone(), seed, 2000);
        prop_assert_eq!(&a.0, &b.0);
        prop_assert_eq!(a.1, b.1);
        if loss > 1.0 {
            let c = run(cfg, seed.wrapping_add(1), 2000);
            prop_assert_ne!(a.0, c.0);
        }
    }
}

#[test]
fn a_rate_limit_serialises_samples_and_drops_when_its_queue_is_full() {
    // 1000-byte samples at 1 kHz are 8 Mbit/s.
    let run_rate = |kbit: f64, limit: usize| {
        let cfg = DirectionConfig {
            rate_kbit_s: Some(kbit),
            queue_limit: limit,
            ..DirectionConfig::default()
        };
        let mut e = Impairment::new(cfg, 23, 0);
        let mut first_delay = None;
        for i in 0..2000u64 {
            e.offer(vec![0u8; 1000], i * MS);
            while let Some((_, at)) = e.poll(i * MS) {
                first_delay.get_or_insert(at);
            }
        }
        while e.poll(u64::MAX).is_some() {}
        (e.counts(), first_delay)
    };
    // 10 Mbit/s: everything passes, each sample 0.8 ms on the wire.
    let (c, first) = run_rate(10_000.0, 10);
    assert_eq!((c.delivered, c.queue_full), (2000, 0));
    assert_eq!(first, Some(800_000), "released 0.8 ms after it was offered");
    // 4 Mbit/s: half the samples fit; the queue of 10 overflows and the rest are dropped.
    let (c, _) = run_rate(4_000.0, 10);
    let passed = c.delivered as f64 / 2000.0;
    assert!((passed - 0.5).abs() < 0.01, "{c:?}");
    assert_eq!(c.delivered + c.queue_full, 2000);
}
