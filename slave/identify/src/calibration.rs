//! Sensor-frame calibration by SVD (seed 000 §III-C): the rotation between the robot's
//! end-effector (flange) frame and the force sensor's frame, from forces the robot and the
//! sensor measure at the same time. With the flange orientation known for every sample, the
//! robot's base-frame force is first rotated into the flange frame, `f_F = R_BFᵀ f_B`; then
//! `R_FS = argmin Σ |f_F − R f_S|²` over rotations is the orthogonal Procrustes (Kabsch)
//! solution: with `H = Σ f_S f_Fᵀ = U Σ Vᵀ`, `R = V diag(1, 1, det(V Uᵀ)) Uᵀ`.

use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

pub mod file;

pub use file::{load_rotation, CalibrationFile, CalibrationFileError};

/// Why a rotation cannot be determined from the data.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CalibrationError {
    /// Fewer pairs than needed.
    #[error("{found} force pairs are too few: calibration needs at least {needed}")]
    TooFew {
        /// Pairs given.
        found: usize,
        /// Pairs needed.
        needed: usize,
    },
    /// The applied forces do not span two independent directions.
    #[error(
        "the applied forces span only one direction (singular values {s:.3?}): the rotation \
         about it cannot be determined; push the tool in at least two independent directions"
    )]
    Degenerate {
        /// Singular values of the cross-covariance, largest first.
        s: [f64; 3],
    },
}

/// The calibration result.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Calibration {
    /// Sensor frame in the flange frame, `qw, qx, qy, qz`.
    pub sensor_in_flange: [f64; 4],
    /// The same rotation as roll, pitch, yaw (deg), `R = Rz(yaw) Ry(pitch) Rx(roll)`.
    pub rpy_deg: [f64; 3],
    /// RMS of `f_F − R f_S` per flange axis (N).
    pub residual_rms_n: [f64; 3],
    /// Mean Euclidean residual (N).
    pub residual_mean_n: f64,
    /// Singular values of the cross-covariance, largest first (N²).
    pub singular_values: [f64; 3],
    /// Pairs used.
    pub samples: usize,
}

/// A force measured by the robot (flange frame) and by the sensor (sensor frame).
pub type ForcePair = (Vector3<f64>, Vector3<f64>);

/// Smallest ratio of the second to the first singular value accepted: below it the data
/// hold essentially one force direction.
pub const MIN_SPREAD: f64 = 0.02;

/// Finds `R_FS` from pairs (`f_F` in the flange frame, `f_S` in the sensor frame).
pub fn calibrate(pairs: &[ForcePair]) -> Result<Calibration, CalibrationError> {
    if pairs.len() < 3 {
        return Err(CalibrationError::TooFew {
            found: pairs.len(),
            needed: 3,
        });
    }
    let h: Matrix3<f64> = pairs.iter().map(|(f, s)| s * f.transpose()).sum();
    let svd = h.svd(true, true);
    let mut sv = [
        svd.singular_values[0],
        svd.singular_values[1],
        svd.singular_values[2],
    ];
    sv.sort_by(|a, b| b.total_cmp(a));
    if !(sv[0] > 0.0 && sv[1] / sv[0] >= MIN_SPREAD) {
        return Err(CalibrationError::Degenerate { s: sv });
    }
    let (u, vt) = (svd.u.unwrap_or_default(), svd.v_t.unwrap_or_default());
    let v = vt.transpose();
    let d = (v * u.transpose()).determinant().signum();
    let r = v * Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, d)) * u.transpose();
    let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r));
    Ok(summarise(pairs, q, sv))
}

fn summarise(pairs: &[ForcePair], q: UnitQuaternion<f64>, sv: [f64; 3]) -> Calibration {
    let n = pairs.len() as f64;
    let mut sq = Vector3::zeros();
    let mut mean = 0.0;
    for (f, s) in pairs {
        let e = f - q * s;
        sq += e.component_mul(&e);
        mean += e.norm();
    }
    let rms = (sq / n).map(f64::sqrt);
    let (roll, pitch, yaw) = q.euler_angles();
    let c = q.quaternion();
    Calibration {
        sensor_in_flange: [c.w, c.i, c.j, c.k],
        rpy_deg: [roll.to_degrees(), pitch.to_degrees(), yaw.to_degrees()],
        residual_rms_n: rms.into(),
        residual_mean_n: mean / n,
        singular_values: sv,
        samples: pairs.len(),
    }
}

#[cfg(test)]
mod tests;
