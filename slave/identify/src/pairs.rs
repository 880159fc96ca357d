//! The checks every orientation → force method makes on its inputs (curve fitting, the
//! eq. 6 network): as many orientations as forces, finite forces, finite unit quaternions.

use nalgebra::{Quaternion, UnitQuaternion};

/// Largest accepted `| |q| − 1 |` of an orientation quaternion.
pub const UNIT_TOLERANCE: f64 = 1e-6;

/// What is wrong with the inputs; each method's error carries it.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum PairFault {
    /// Orientations and forces differ in number.
    #[error("{orientations} orientations but {forces} forces")]
    LengthMismatch {
        /// Orientations given.
        orientations: usize,
        /// Forces given.
        forces: usize,
    },
    /// A value is NaN or infinite.
    #[error("the {input} of sample {index} is not finite")]
    NonFinite {
        /// "orientation" or "force".
        input: &'static str,
        /// 0-based sample index.
        index: usize,
    },
    /// An orientation is not a unit quaternion (wrong columns?).
    #[error("the orientation of sample {index} has norm {norm}, not a unit quaternion")]
    NotUnitQuaternion {
        /// 0-based sample index.
        index: usize,
        /// Its norm.
        norm: f64,
    },
}

/// Refuses orientations and forces of different counts.
pub fn check_lengths(orientations: &[[f64; 4]], forces: &[[f64; 3]]) -> Result<(), PairFault> {
    if orientations.len() == forces.len() {
        Ok(())
    } else {
        Err(PairFault::LengthMismatch {
            orientations: orientations.len(),
            forces: forces.len(),
        })
    }
}

/// Refuses a non-finite force; returns the orientations (`qw, qx, qy, qz`) as unit
/// quaternions, refusing non-finite or non-unit ones.
pub fn check_values(
    orientations: &[[f64; 4]],
    forces: &[[f64; 3]],
) -> Result<Vec<UnitQuaternion<f64>>, PairFault> {
    if let Some(index) = forces.iter().position(|f| !f.iter().all(|x| x.is_finite())) {
        return Err(PairFault::NonFinite {
            input: "force",
            index,
        });
    }
    let one = |(index, q): (usize, &[f64; 4])| {
        if !q.iter().all(|x| x.is_finite()) {
            return Err(PairFault::NonFinite {
                input: "orientation",
                index,
            });
        }
        let q = Quaternion::new(q[0], q[1], q[2], q[3]);
        let norm = q.norm();
        if (norm - 1.0).abs() > UNIT_TOLERANCE {
            return Err(PairFault::NotUnitQuaternion { index, norm });
        }
        Ok(UnitQuaternion::from_quaternion(q))
    };
    orientations.iter().enumerate().map(one).collect()
}
