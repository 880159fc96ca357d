//! Time-varying profiles through the engine: a ramp gives the configured delay at any
//! time, segments step, switch and persist as documented, profile partitions merge with
//! the outages, and the same seed gives the same schedule.

use proptest::prelude::*;

use super::tests::{run, MS};
use super::*;
use crate::impair::config::{Distribution, JitterConfig, JitterPatch, LossConfig, Outage};
use crate::impair::profile::{Schedule, Segment};

fn segment(at_s: f64, ramp_s: f64) -> Segment {
    Segment {
        at_s,
        ramp_s,
        ..Segment::default()
    }
}

/// Base delay `d0`, ramping to `d1` over `ramp_s` from `at_s`.
fn ramp(d0: f64, d1: f64, at_s: f64, ramp_s: f64) -> DirectionConfig {
    DirectionConfig {
        delay_ms: d0,
        profile: vec![Segment {
            delay_ms: Some(d1),
            ..segment(at_s, ramp_s)
        }],
        ..DirectionConfig::default()
    }
}

/// The delay (ms) the engine gives a sample offered at each of `times_ns`.
fn delays(cfg: DirectionConfig, times_ns: &[u64]) -> Vec<f64> {
    let mut e = Impairment::new(cfg, 1, 0);
    let mut got = vec![f64::NAN; times_ns.len()];
    for (i, &t) in times_ns.iter().enumerate() {
        e.offer((i as u64).to_le_bytes().to_vec(), t);
    }
    while let Some((p, at)) = e.poll(u64::MAX) {
        let i = u64::from_le_bytes(p[..8].try_into().unwrap()) as usize;
        got[i] = (at - times_ns[i]) as f64 / MS as f64;
    }
    got
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    /// Before the segment the base delay, during the ramp `d0 + (d1 − d0)(t − at) / ramp`,
    /// after it `d1`; exact to the engine's rounding to whole nanoseconds.
    #[test]
    fn a_ramp_gives_the_configured_delay_at_sampled_times(
        d0 in 0.0f64..200.0,
        d1 in 0.0f64..500.0,
        at_s in 0.0f64..5.0,
        ramp_s in 0.01f64..10.0,
        mut times in proptest::collection::vec(0u64..20_000_000_000, 1..200),
    ) {
        times.sort_unstable();
        let got = delays(ramp(d0, d1, at_s, ramp_s), &times);
        for (&t, &d) in times.iter().zip(&got) {
            let s = t as f64 * 1e-9;
            let f = ((s - at_s) / ramp_s).clamp(0.0, 1.0);
            let want = if s < at_s { d0 } else { d0 + (d1 - d0) * f };
            prop_assert!((d - want).abs() < 1e-6, "at {s} s: {d} ms, want {want} ms");
        }
    }

    /// A profile's schedule, like the rest, depends on the seed only.
    #[test]
    fn the_same_seed_gives_the_same_schedule_with_a_profile(
        seed in any::<u64>(),
        loss in 1.0f64..40.0,
        jitter in 0.0f64..20.0,
        ramp_s in 0.0f64..1.0,
    ) {
        let cfg = DirectionConfig {
            delay_ms: 5.0,
            profile: vec![
                Segment {
                    jitter: Some(JitterPatch { ms: Some(jitter), ..JitterPatch::default() }),
                    loss: Some(LossConfig::four_state(loss)),
                    ..segment(0.2, ramp_s)
                },
                Segment { duplicate_percent: Some(5.0), outage_s: Some(0.1), ..segment(1.5, 0.0) },
            ],
            ..DirectionConfig::default()
        };
        let a = run(cfg.clone(), seed, 3000);
        let b = run(cfg.clone(), seed, 3000);
        prop_assert_eq!(&a.0, &b.0);
        prop_assert_eq!(a.1, b.1);
        let c = run(cfg, seed.wrapping_add(1), 3000);
        prop_assert_ne!(a.0, c.0);
    }
}

#[test]
fn segments_step_persist_and_switch_what_cannot_be_interpolated() {
    let cfg = DirectionConfig {
        delay_ms: 10.0,
        jitter: JitterConfig {
            ms: 2.0,
            distribution: Distribution::Normal,
            correlation: 0.0,
        },
        profile: vec![
            Segment {
                delay_ms: Some(50.0),
                loss: Some(LossConfig::Bernoulli { percent: 10.0 }),
                ..segment(1.0, 0.0)
            },
            Segment {
                jitter: Some(JitterPatch {
                    ms: Some(6.0),
                    distribution: Some(Distribution::Pareto),
                    correlation: None,
                }),
                loss: Some(LossConfig::four_state(5.0)),
                ..segment(2.0, 2.0)
            },
        ],
        ..DirectionConfig::default()
    };
    let s = Schedule::new(&cfg);
    assert_eq!(s.at(0.999).delay_ms, 10.0);
    assert_eq!(s.at(1.0).delay_ms, 50.0, "a step at at_s");
    let mid = s.at(3.0);
    assert_eq!(mid.delay_ms, 50.0, "a key a segment does not give persists");
    assert!((mid.jitter.ms - 4.0).abs() < 1e-12, "halfway from 2 to 6");
    assert_eq!(
        mid.jitter.distribution,
        Distribution::Pareto,
        "switched at at_s"
    );
    assert_eq!(
        mid.loss,
        LossConfig::four_state(5.0),
        "another model: switched"
    );
    assert_eq!(s.at(100.0).jitter.ms, 6.0);
}

#[test]
fn the_same_loss_model_ramps_its_parameters_and_none_grows_into_a_model() {
    let ge = |p: f64| LossConfig::GilbertElliott {
        p_percent: p,
        r_percent: 20.0,
        loss_bad_percent: 100.0,
        loss_good_percent: 0.0,
    };
    let cfg = DirectionConfig {
        profile: vec![
            Segment {
                loss: Some(ge(4.0)),
                ..segment(0.0, 10.0)
            },
            Segment {
                loss: Some(ge(8.0)),
                ..segment(10.0, 4.0)
            },
        ],
        ..DirectionConfig::default()
    };
    let s = Schedule::new(&cfg);
    assert_eq!(s.at(0.0).loss, ge(0.0), "from none: the model with p = 0");
    assert_eq!(s.at(5.0).loss, ge(2.0));
    assert_eq!(s.at(12.0).loss, ge(6.0));
    assert_eq!(s.at(14.0).loss, ge(8.0));
}

#[test]
fn the_documented_profile_ramps_cuts_and_then_loses_in_bursts() {
    // Ramp 0 → 500 ms over 60 s, a 2 s partition at 60 s, then 20 % bursty loss
    // (Gilbert–Elliott p 5 %, r 20 %: rate p / (p + r) = 0.2).
    let cfg = DirectionConfig {
        profile: vec![
            Segment {
                delay_ms: Some(500.0),
                ..segment(0.0, 60.0)
            },
            Segment {
                outage_s: Some(2.0),
                ..segment(60.0, 0.0)
            },
            Segment {
                loss: Some(LossConfig::GilbertElliott {
                    p_percent: 5.0,
                    r_percent: 20.0,
                    loss_bad_percent: 100.0,
                    loss_good_percent: 0.0,
                }),
                ..segment(62.0, 0.0)
            },
        ],
        ..DirectionConfig::default()
    };
    let n = 100_000; // 100 s at 1 kHz
    let (out, c) = run(cfg, 47, n);
    assert_eq!(c.partitioned, 2000);
    let at = |i: u64| out.iter().find(|x| x.0 == i).map(|x| x.1);
    assert_eq!(at(30_000), Some(250.0), "halfway up the ramp");
    assert_eq!(at(59_999).map(|d| (d - 500.0).abs() < 0.01), Some(true));
    let before = out.iter().filter(|x| x.0 < 60_000).count();
    assert_eq!(before, 60_000, "no loss before the lossy segment");
    // 38 000 samples from 62 s; bursts of 5 make the standard error ≈ 0.006.
    let rate = c.lost as f64 / 38_000.0;
    assert!((rate - 0.2).abs() < 0.03, "loss after 62 s: {rate}");
}

#[test]
fn profile_partitions_merge_with_the_outages() {
    let cfg = DirectionConfig {
        outages: vec![Outage {
            from_s: 1.0,
            to_s: 1.3,
        }],
        profile: vec![Segment {
            outage_s: Some(0.5),
            ..segment(1.2, 0.0)
        }],
        ..DirectionConfig::default()
    };
    let e = Impairment::new(cfg, 1, 0);
    assert_eq!(e.outage_age_s(1_100 * MS).map(|a| a > 0.099), Some(true));
    assert!(
        e.lease_expired(1_500 * MS),
        "one partition from 1.0 to 1.7 s"
    );
    assert!(!e.lease_expired(1_700 * MS));
}
