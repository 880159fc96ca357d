//! Why seed 001's least-squares identification of [`super`] fails: the error type, and the
//! explanations of a rank-deficient step in terms of the poses (which parameters the
//! orientations leave inseparable, and why).

use nalgebra::{DVector, Vector3};

use super::{describe_unresolved, LinearFit};

/// Why the parameters cannot be identified from the data.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LsError {
    /// Fewer poses than [`MIN_POSES`](super::MIN_POSES).
    #[error(
        "{found} poses are too few: at least {needed} are needed (two orientations always \
         differ by a turn about one axis, which leaves the weight along it and a force offset \
         inseparable)"
    )]
    TooFew {
        /// Poses given.
        found: usize,
        /// Poses needed.
        needed: usize,
    },
    /// A value of a pose is NaN or infinite.
    #[error("pose {index}: the {what} is not finite")]
    NonFinite {
        /// 0-based pose.
        index: usize,
        /// Which value.
        what: &'static str,
    },
    /// A configuration value is out of range.
    #[error("configuration `{field}`: {why}")]
    Config {
        /// Field named.
        field: &'static str,
        /// Why.
        why: String,
    },
    /// Step 1 (eqs. 17–19) does not determine every force offset and weight component.
    #[error("step 1 (force offsets and weight, eqs. 17–19) cannot be solved: {detail} (singular values of the normalised regressor {})", fmt_values(.singular_values))]
    ForceRank {
        /// Which parameters cannot be separated, and why.
        detail: String,
        /// Singular values, largest first.
        singular_values: Vec<f64>,
    },
    /// Step 2 (eqs. 20–21) does not determine every torque offset and COM coordinate.
    #[error("step 2 (torque offsets and centre of mass, eqs. 20–21) cannot be solved: {detail} (singular values of the normalised regressor {})", fmt_values(.singular_values))]
    TorqueRank {
        /// Which parameters cannot be separated, and why.
        detail: String,
        /// Singular values, largest first.
        singular_values: Vec<f64>,
    },
    /// The weight found is not above the force noise: no mass, no centre of mass.
    #[error(
        "the identified weight {weight_n:.3e} N is not above the force residual \
         ({rms_n:.3e} N rms): the mass (eq. 26) and the centre of mass cannot be determined"
    )]
    Weightless {
        /// ‖ŵ‖ (N).
        weight_n: f64,
        /// RMS force residual of step 1 (N).
        rms_n: f64,
    },
    /// The known instrument mass exceeds the identified total (eq. 22 needs m₁ ≤ m).
    #[error("the instrument mass {instrument_kg} kg exceeds the identified total mass {mass_kg:.4} kg (eq. 22 needs m₁ ≤ m)")]
    InstrumentTooHeavy {
        /// m₁ (kg).
        instrument_kg: f64,
        /// m̂ (kg).
        mass_kg: f64,
    },
}

fn fmt_values(v: &[f64]) -> String {
    let s: Vec<String> = v.iter().map(|x| format!("{x:.2e}")).collect();
    format!("[{}]", s.join(", "))
}

/// Explains a step-1 null space: `a + R_SB,i b = 0` for every pose means every orientation
/// turns about the base axis b, so the weight along b looks like the offset `a = −R_SB b`.
pub(super) fn force_deficiency(fit: &LinearFit, n: usize) -> String {
    const NAMES: [&str; 6] = ["f_off.x", "f_off.y", "f_off.z", "w.x", "w.y", "w.z"];
    let generic = describe_unresolved(&NAMES, fit);
    if fit.null_space.len() >= 2 {
        return format!("the {n} orientations are all the same: the weight m·g cannot be separated from the force offset ({generic})");
    }
    let v = fit.null_direction(0);
    let (offset, axis) = (fmt_dir(&v, 0), fmt_dir(&v, 3));
    format!(
        "the {n} orientations only turn about one base-frame axis {axis}, so the gravity directions the sensor sees span a plane: \
         the gravity component normal to it (along that axis) and the force offset along its normal {offset} (sensor frame) \
         cannot be separated ({generic})"
    )
}

/// Explains a step-2 null space: `a + c × g_i = 0` for every pose needs `c ∥ g_i − g_j`, so
/// the gravity direction in the sensor frame takes at most two values.
pub(super) fn torque_deficiency(fit: &LinearFit, n: usize) -> String {
    const NAMES: [&str; 6] = ["t_off.x", "t_off.y", "t_off.z", "c.x", "c.y", "c.z"];
    let generic = describe_unresolved(&NAMES, fit);
    if fit.null_space.len() >= 2 {
        return format!("the gravity direction in the sensor frame is the same in all {n} poses: the centre of mass cannot be separated from the torque offset ({generic})");
    }
    let d = fmt_dir(&fit.null_direction(0), 3);
    format!(
        "the gravity direction in the sensor frame takes only two values over the {n} poses: the centre of mass along {d} \
         (sensor frame) cannot be separated from the torque offset ({generic})"
    )
}

/// The unit 3-vector at rows `k..k + 3` of `v`, printed.
fn fmt_dir(v: &DVector<f64>, k: usize) -> String {
    let u: Vector3<f64> = v.fixed_rows::<3>(k).into();
    let u = u.try_normalize(0.0).unwrap_or(u);
    format!("({:.3}, {:.3}, {:.3})", u.x, u.y, u.z)
}
