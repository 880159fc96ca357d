//! Seed 002 §6.2's figures of a force estimate against its target (Fig. 10): the RMSE, the
//! error's mean and standard deviation, and the first-order least-squares line through the
//! (target, estimate) pairs, with MATLAB's regression-plot R.

use serde::{Deserialize, Serialize};

use super::NarxError;
use crate::metrics;

/// Seed 002's figures of a prediction against its target.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct NarxMetrics {
    /// Root-mean-square error (seed 002: 0.15 N).
    pub rmse: f64,
    /// Mean of the error `ŷ − y` (seed 002: −0.01 N).
    pub error_mean: f64,
    /// Sample standard deviation (n − 1) of the error (seed 002: 0.09 N).
    pub error_std: f64,
    /// Slope m of the least-squares fit `ŷ ≈ m y + b` (seed 002: 0.95).
    pub slope: f64,
    /// Intercept b of that fit.
    pub intercept: f64,
    /// Correlation coefficient R of estimate and target (MATLAB's regression plot; NaN
    /// when read from a file written before it was recorded, or when the estimate is
    /// constant).
    #[serde(default = "not_recorded")]
    pub r: f64,
    /// Number of samples n.
    pub samples: usize,
}

/// The value of a figure a file does not hold.
fn not_recorded() -> f64 {
    f64::NAN
}

/// Mean of a non-empty slice.
fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

/// RMSE, error mean ± std and the regression of `predicted` on `target` (with intercept),
/// the figures of seed 002 §6.2.
pub fn evaluate(predicted: &[f64], target: &[f64]) -> Result<NarxMetrics, NarxError> {
    let rmse = metrics::rmse(predicted, target)?;
    let n = predicted.len() as f64;
    let e: Vec<f64> = predicted.iter().zip(target).map(|(p, t)| p - t).collect();
    let error_mean = mean(&e);
    let var = e.iter().map(|v| (v - error_mean).powi(2)).sum::<f64>() / (n - 1.0).max(1.0);
    let (mp, mt) = (mean(predicted), mean(target));
    let stt: f64 = target.iter().map(|t| (t - mt).powi(2)).sum();
    if stt <= 0.0 {
        return Err(NarxError::ConstantTarget);
    }
    let spp: f64 = predicted.iter().map(|p| (p - mp).powi(2)).sum();
    let spt: f64 = predicted
        .iter()
        .zip(target)
        .map(|(p, t)| (p - mp) * (t - mt))
        .sum();
    let slope = spt / stt;
    let r = if spp > 0.0 {
        spt / (spp * stt).sqrt()
    } else {
        f64::NAN
    };
    Ok(NarxMetrics {
        rmse,
        error_mean,
        error_std: var.sqrt(),
        slope,
        intercept: mp - slope * mt,
        r,
        samples: predicted.len(),
    })
}
