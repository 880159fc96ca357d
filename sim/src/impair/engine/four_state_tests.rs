//! The loss models added after Gilbert–Elliott, through the whole engine: netem's 4-state
//! chain against its analytic stationary loss rate and mean burst length, and netem's
//! correlated Bernoulli loss.
//!
//! Tolerances are measured, not guessed: the loss rate's standard error comes from batch
//! means (the chain's losses are correlated, so the binomial `√(p(1−p)/N)` would be too
//! small), the mean burst length's from the spread of the burst lengths over their number
//! (bursts of state 3 are independent geometric runs, state-4 losses runs of one); a test
//! passes within 5 standard errors (a chance failure below 1 in 10⁶ per check, and the
//! seeds are fixed, so a run is reproducible).

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::tests::{bursts, run};
use super::*;
use crate::impair::config::LossConfig;
use crate::impair::four_state::{self, Probabilities};
use crate::impair::loss::{probabilities, Loss};

const N: u64 = 200_000;
const BATCHES: usize = 100;

fn lossy(loss: LossConfig) -> DirectionConfig {
    DirectionConfig {
        loss,
        ..DirectionConfig::default()
    }
}

/// Whether each of `n` offered samples was lost.
fn lost_flags(out: &[(u64, f64)], n: u64) -> Vec<bool> {
    let mut lost = vec![true; n as usize];
    for &(i, _) in out {
        lost[i as usize] = false;
    }
    lost
}

/// The loss fraction and its standard error by batch means.
fn rate_and_error(lost: &[bool]) -> (f64, f64) {
    let size = lost.len() / BATCHES;
    let means: Vec<f64> = lost
        .chunks(size)
        .take(BATCHES)
        .map(|c| c.iter().filter(|&&l| l).count() as f64 / c.len() as f64)
        .collect();
    let m = means.iter().sum::<f64>() / BATCHES as f64;
    let var = means.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (BATCHES - 1) as f64;
    (m, (var / BATCHES as f64).sqrt())
}

/// The mean of the burst lengths and its standard error.
fn mean_and_error(b: &[u64]) -> (f64, f64) {
    let n = b.len() as f64;
    let m = b.iter().sum::<u64>() as f64 / n;
    let var = b.iter().map(|&x| (x as f64 - m).powi(2)).sum::<f64>() / (n - 1.0);
    (m, (var / n).sqrt())
}

fn four_state(p13: f64, p31: f64, p32: f64, p23: f64, p14: f64) -> LossConfig {
    LossConfig::FourState {
        p13_percent: p13,
        p31_percent: p31,
        p32_percent: p32,
        p23_percent: p23,
        p14_percent: p14,
    }
}

/// Runs `loss` over [`N`] samples and checks its rate and mean burst length against
/// [`four_state::loss_rate`] and [`four_state::mean_loss_run`].
fn check_against_analytic(loss: LossConfig, seed: u64) -> (f64, f64, f64, f64) {
    let p: Probabilities = probabilities(&loss).unwrap();
    let (out, c) = run(lossy(loss), seed, N);
    assert_eq!(c.lost + c.delivered, N);
    let (rate, rate_se) = rate_and_error(&lost_flags(&out, N));
    let expected = four_state::loss_rate(&p);
    assert!(
        (rate - expected).abs() < 5.0 * rate_se + 1e-4,
        "{loss:?}: loss {rate} vs {expected} (standard error {rate_se})"
    );
    assert!((Loss::expected_rate(&loss) - expected).abs() < 1e-15);
    let (burst, burst_se) = mean_and_error(&bursts(&out, N));
    let expected_burst = four_state::mean_loss_run(&p);
    assert!(
        (burst - expected_burst).abs() < 5.0 * burst_se + 1e-3,
        "{loss:?}: mean burst {burst} vs {expected_burst} (standard error {burst_se})"
    );
    (rate, expected, burst, expected_burst)
}

#[test]
fn four_state_loss_has_its_stationary_rate_and_mean_burst_length() {
    // Every transition in use. Analytic, and the same from an exact rational solution of
    // πP = π in Python: π = (0.814111, 0.033921, 0.135685, 0.016282), loss 112/737 ≈
    // 0.151967, mean burst 28/13 ≈ 2.153846.
    let (rate, expected, burst, expected_burst) =
        check_against_analytic(four_state(5.0, 30.0, 10.0, 40.0, 2.0), 29);
    assert!((expected - 112.0 / 737.0).abs() < 1e-12, "{expected}");
    assert!(
        (expected_burst - 28.0 / 13.0).abs() < 1e-12,
        "{expected_burst}"
    );
    assert!((rate - expected).abs() < 0.01 && (burst - expected_burst).abs() < 0.1);
}

#[test]
fn four_state_loss_matches_its_analysis_over_random_parameters() {
    let mut draw = ChaCha8Rng::seed_from_u64(31);
    for case in 0..8 {
        let p31 = draw.gen_range(5.0..60.0);
        let loss = four_state(
            draw.gen_range(0.5..15.0),
            p31,
            draw.gen_range(0.0..(100.0 - p31).min(30.0)),
            draw.gen_range(5.0..80.0),
            draw.gen_range(0.0..5.0),
        );
        check_against_analytic(loss, 100 + case);
    }
}

#[test]
fn netems_default_four_state_is_bursts_of_one_over_p31() {
    // `loss state 10%`: p31 = 90 %: rate 0.1, bursts of 1 / 0.9 samples.
    let loss = LossConfig::four_state(10.0);
    assert_eq!(loss, four_state(10.0, 90.0, 0.0, 100.0, 0.0));
    let (rate, _, burst, _) = check_against_analytic(loss, 37);
    assert!((rate - 0.1).abs() < 0.005, "{rate}");
    assert!((burst - 1.0 / 0.9).abs() < 0.02, "{burst}");
}

#[test]
fn uncorrelated_bernoulli_is_the_plain_model() {
    assert_eq!(
        LossConfig::bernoulli(20.0, 0.0),
        LossConfig::Bernoulli { percent: 20.0 }
    );
}

#[test]
fn correlated_bernoulli_loss_comes_in_runs_as_netems_does() {
    // At 50 % the correlated draw is symmetric about ½, so the rate stays 50 %; the
    // losses are correlated (lag-1 correlation of the loss flags well above 0).
    let (out, _) = run(lossy(LossConfig::bernoulli(50.0, 0.6)), 41, N);
    let lost = lost_flags(&out, N);
    let (rate, se) = rate_and_error(&lost);
    assert!((rate - 0.5).abs() < 5.0 * se + 1e-4, "{rate} ± {se}");
    let x: Vec<f64> = lost.iter().map(|&l| if l { 0.5 } else { -0.5 }).collect();
    let lag1 =
        x.windows(2).map(|w| w[0] * w[1]).sum::<f64>() / x.iter().map(|v| v * v).sum::<f64>();
    assert!(lag1 > 0.3, "lag-1 correlation {lag1}");
    let (burst, _) = mean_and_error(&bursts(&out, N));
    assert!(burst > 2.5, "runs of {burst} (independent loss at 50 %: 2)");
    // Below 50 % netem's correlation lowers the rate, as its draws gather around ½: 10 %
    // with ρ = 0.5 loses about 0.1 % (0.11 % in a separate Python simulation of netem's
    // recurrence).
    let (_, c) = run(lossy(LossConfig::bernoulli(10.0, 0.5)), 43, N);
    let low = c.lost as f64 / N as f64;
    assert!(low < 0.005 && low > 0.0, "{low}");
}
