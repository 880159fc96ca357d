//! Error measures of the seed papers, as small pure functions:
//!
//! - [`rmse`]: the root-mean-square error of one axis, seed 000 eq. 9,
//!   `ε = √(Σᵢ (F̂ᵢ − Fᵢ)² / n)`;
//! - [`axis_rmse`]: ε for x, y and z, their mean `ε̄ = (ε_x + ε_y + ε_z) / 3` (eq. 10, the
//!   figure of seed 000 Table 1) and their sum (the "overall" row of Tables 2–3);
//! - [`euclidean_stats`]: the Euclidean norm of each 3-D error, `‖F̂ᵢ − Fᵢ‖`, summarised by
//!   its mean, standard deviation and maximum (seed 003 Table I: ∆̄F, σ(∆F), ∆F_max);
//! - [`wrench_errors`]: the same statistics for the forces and for the torques of 6-D
//!   wrenches (seed 003 Table I, both column groups).
//!
//! Every function refuses empty input, inputs of different lengths and non-finite values,
//! so that a summary never silently holds a NaN.

use serde::{Deserialize, Serialize};

/// Why an error measure cannot be computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MetricsError {
    /// No samples.
    #[error("no samples: an error measure needs at least one")]
    Empty,
    /// The predictions and the measurements differ in number.
    #[error("{predicted} predictions but {measured} measurements")]
    LengthMismatch {
        /// Predictions given.
        predicted: usize,
        /// Measurements given.
        measured: usize,
    },
    /// A value is NaN or infinite.
    #[error("sample {index}: a non-finite value")]
    NonFinite {
        /// 0-based index of the sample.
        index: usize,
    },
}

/// Per-axis RMSE of a 3-D quantity (seed 000 eqs. 9–10, Tables 1–3).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct AxisRmse {
    /// ε_x (eq. 9), in the unit of the data.
    pub x: f64,
    /// ε_y (eq. 9).
    pub y: f64,
    /// ε_z (eq. 9).
    pub z: f64,
    /// ε̄ = (ε_x + ε_y + ε_z) / 3 (eq. 10; Table 1).
    pub mean: f64,
    /// ε_x + ε_y + ε_z (the "overall" row of Tables 2–3).
    pub sum: f64,
    /// Number of samples n.
    pub samples: usize,
}

/// Mean, standard deviation and maximum of the Euclidean error (seed 003 Table I).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EuclideanStats {
    /// Mean of `‖ŷᵢ − yᵢ‖` (∆̄).
    pub mean: f64,
    /// Sample standard deviation of `‖ŷᵢ − yᵢ‖` (σ(∆), divisor n − 1; 0 for one sample).
    pub std: f64,
    /// Largest `‖ŷᵢ − yᵢ‖` (∆_max).
    pub max: f64,
    /// Number of samples n.
    pub samples: usize,
}

/// Seed 003 Table I for 6-D wrenches: the force and the torque error statistics.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct WrenchErrors {
    /// Force error ∆F (N): from the first three components.
    pub force: EuclideanStats,
    /// Torque error ∆τ (N·m): from the last three components.
    pub torque: EuclideanStats,
}

/// Checks that two sample sequences can be compared, and that every value is finite.
fn check<const N: usize>(
    predicted: &[[f64; N]],
    measured: &[[f64; N]],
) -> Result<(), MetricsError> {
    if predicted.len() != measured.len() {
        return Err(MetricsError::LengthMismatch {
            predicted: predicted.len(),
            measured: measured.len(),
        });
    }
    if predicted.is_empty() {
        return Err(MetricsError::Empty);
    }
    let finite = |v: &[f64; N]| v.iter().all(|x| x.is_finite());
    match predicted
        .iter()
        .zip(measured)
        .position(|(p, m)| !(finite(p) && finite(m)))
    {
        Some(index) => Err(MetricsError::NonFinite { index }),
        None => Ok(()),
    }
}

/// Seed 000 eq. 9: `√(Σᵢ (predictedᵢ − measuredᵢ)² / n)` for one axis.
pub fn rmse(predicted: &[f64], measured: &[f64]) -> Result<f64, MetricsError> {
    let as_rows = |v: &[f64]| v.iter().map(|&x| [x]).collect::<Vec<_>>();
    let (p, m) = (as_rows(predicted), as_rows(measured));
    check(&p, &m)?;
    Ok(rmse_unchecked(&p, &m, 0))
}

/// Eq. 9 on component `axis` of checked, non-empty rows.
fn rmse_unchecked<const N: usize>(p: &[[f64; N]], m: &[[f64; N]], axis: usize) -> f64 {
    let ss: f64 = p
        .iter()
        .zip(m)
        .map(|(a, b)| (a[axis] - b[axis]).powi(2))
        .sum();
    (ss / p.len() as f64).sqrt()
}

/// Seed 000 eqs. 9–10: ε per axis, their mean ε̄ and their sum, for 3-D samples.
pub fn axis_rmse(predicted: &[[f64; 3]], measured: &[[f64; 3]]) -> Result<AxisRmse, MetricsError> {
    check(predicted, measured)?;
    let [x, y, z] = [0, 1, 2].map(|k| rmse_unchecked(predicted, measured, k));
    Ok(AxisRmse {
        x,
        y,
        z,
        mean: (x + y + z) / 3.0,
        sum: x + y + z,
        samples: predicted.len(),
    })
}

/// Seed 003 Table I: mean, standard deviation and maximum of `‖predictedᵢ − measuredᵢ‖`.
pub fn euclidean_stats(
    predicted: &[[f64; 3]],
    measured: &[[f64; 3]],
) -> Result<EuclideanStats, MetricsError> {
    check(predicted, measured)?;
    let norms: Vec<f64> = predicted
        .iter()
        .zip(measured)
        .map(|(p, m)| {
            p.iter()
                .zip(m)
                .map(|(a, b)| (a - b).powi(2))
                .sum::<f64>()
                .sqrt()
        })
        .collect();
    Ok(stats(&norms))
}

/// Mean, sample standard deviation (n − 1) and maximum of non-empty values.
fn stats(v: &[f64]) -> EuclideanStats {
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    let var = if v.len() > 1 {
        v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)
    } else {
        0.0
    };
    EuclideanStats {
        mean,
        std: var.sqrt(),
        max: v.iter().copied().fold(0.0, f64::max),
        samples: v.len(),
    }
}

/// Seed 003 Table I for 6-D wrenches `[fx, fy, fz, tx, ty, tz]`: force and torque
/// Euclidean error statistics.
pub fn wrench_errors(
    predicted: &[[f64; 6]],
    measured: &[[f64; 6]],
) -> Result<WrenchErrors, MetricsError> {
    check(predicted, measured)?;
    let part = |v: &[[f64; 6]], k: usize| -> Vec<[f64; 3]> {
        v.iter().map(|w| [w[k], w[k + 1], w[k + 2]]).collect()
    };
    Ok(WrenchErrors {
        force: euclidean_stats(&part(predicted, 0), &part(measured, 0))?,
        torque: euclidean_stats(&part(predicted, 3), &part(measured, 3))?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() < 1e-12
    }

    #[test]
    fn rmse_of_a_hand_computed_example_eq9() {
        // Errors 1, −2, 2: √((1 + 4 + 4) / 3) = √3.
        let e = rmse(&[1.0, 0.0, 5.0], &[0.0, 2.0, 3.0]).unwrap();
        assert!(close(e, 3f64.sqrt()), "{e}");
        assert_eq!(rmse(&[1.0], &[1.0]).unwrap(), 0.0);
    }

    #[test]
    fn axis_rmse_mean_and_sum_eq10() {
        // x errors 3, 3 → 3; y errors 0, 4 → √8; z errors 1, −1 → 1.
        let p = [[3.0, 0.0, 1.0], [3.0, 4.0, -1.0]];
        let m = [[0.0; 3], [0.0; 3]];
        let r = axis_rmse(&p, &m).unwrap();
        assert!(
            close(r.x, 3.0) && close(r.y, 8f64.sqrt()) && close(r.z, 1.0),
            "{r:?}"
        );
        assert!(close(r.mean, (4.0 + 8f64.sqrt()) / 3.0));
        assert!(close(r.sum, 4.0 + 8f64.sqrt()));
        assert_eq!(r.samples, 2);
    }

    #[test]
    fn euclidean_statistics_of_a_hand_computed_example() {
        // Error norms 5 (3-4-0), 0 and 1: mean 2, sample variance ((9 + 4 + 1) / 2) = 7.
        let p = [[3.0, 4.0, 0.0], [1.0, 1.0, 1.0], [0.0, 0.0, 2.0]];
        let m = [[0.0; 3], [1.0, 1.0, 1.0], [0.0, 0.0, 1.0]];
        let s = euclidean_stats(&p, &m).unwrap();
        assert!(
            close(s.mean, 2.0) && close(s.std, 7f64.sqrt()) && close(s.max, 5.0),
            "{s:?}"
        );
        let one = euclidean_stats(&p[..1], &m[..1]).unwrap();
        assert_eq!((one.mean, one.std, one.max), (5.0, 0.0, 5.0));
    }

    #[test]
    fn wrench_errors_split_force_and_torque() {
        let p = [[3.0, 4.0, 0.0, 0.0, 0.0, 0.1], [0.0; 6]];
        let m = [[0.0; 6], [0.0, 0.0, 1.0, 0.0, 0.3, 0.0]];
        let w = wrench_errors(&p, &m).unwrap();
        assert!(close(w.force.mean, 3.0) && close(w.force.max, 5.0));
        assert!(close(w.torque.mean, 0.2) && close(w.torque.max, 0.3));
        assert!(close(w.force.std, 8f64.sqrt()), "{:?}", w.force);
        let json = serde_json::to_value(w).unwrap();
        assert_eq!(json["force"]["samples"], 2);
    }

    #[test]
    fn bad_input_is_refused() {
        assert_eq!(rmse(&[], &[]), Err(MetricsError::Empty));
        assert_eq!(
            rmse(&[1.0], &[1.0, 2.0]),
            Err(MetricsError::LengthMismatch {
                predicted: 1,
                measured: 2
            })
        );
        let p = [[0.0; 3], [0.0, f64::NAN, 0.0]];
        assert_eq!(
            axis_rmse(&p, &[[0.0; 3]; 2]),
            Err(MetricsError::NonFinite { index: 1 })
        );
        assert_eq!(euclidean_stats(&[], &[]), Err(MetricsError::Empty));
    }
}
