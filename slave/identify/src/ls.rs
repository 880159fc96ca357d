//! Seed 001 (MC²E) §IV-B: gravity compensation of the full wrench (eq. 15) and the two-step
//! linear least-squares identification of its parameters (eqs. 16–26): step 1 finds the
//! force offsets and the weight vector in the base frame from the forces (eqs. 17–19), the
//! mass follows from its norm (eq. 26), step 2 finds the torque offsets and the centre of
//! mass from the torques (eqs. 20–21), and the centre of mass is moved with the instrument's
//! translation (eqs. 22–25), the instrument's own mass m₁ being known in advance (eq. 22).
//!
//! **Sign.** This project's sensor reports the wrench the tool exerts *on* the sensor, in
//! the sensor frame: a static tool reads `f = f_off + R_SB (m ⁰g)` and
//! `τ = τ_off + c × R_SB (m ⁰g)`, with `R_SB` the base-to-sensor rotation and `c = G − S` the
//! centre of mass in the sensor frame. Seed 001 (eqs. 14–16) writes the opposite sign,
//! `f = f_off − R (ᵐg)`, and the lever `d_GS = S − G = −c`. Here step 1 therefore uses
//! `A_i = [I₃  R_SB,i]` in place of eq. 17's `[I₃  −R_SB,i]`, so the weight `w = m ⁰g` found
//! is minus the paper's ᵐg and points along gravity; the torque matrix of eq. 20,
//! `B_i = [I₃  −[R_SB,i ŵ]×]`, keeps its form (both signs flip) and yields `c` instead of
//! `d_G0S`. [`LsModel::d_gs_at`] gives the paper's vector.
//!
//! [`fit_linear`] is the least-squares solver the identification methods share: it decides
//! from the singular values of the column-normalised regressor whether the data determine
//! every parameter, and which ones they do not.

use nalgebra::{DMatrix, DVector, Matrix3, UnitQuaternion, Vector3};

pub use super::linear::{describe_unresolved, fit_linear, LinearFit};
use serde::{Deserialize, Serialize};
use teleop_hw::SensorWrench;

mod error;

pub use error::LsError;
use error::{force_deficiency, torque_deficiency};

/// The gravity norm seed 001 divides by in eq. 26 (m/s²).
pub const SEED001_GRAVITY_M_S2: f64 = 9.81;
/// Default smallest accepted ratio σ_min/σ_max of a column-normalised regressor: below it a
/// parameter combination is taken as undetermined.
pub const MIN_SINGULAR_RATIO: f64 = 1e-3;
/// Fewest poses: any two orientations differ by a turn about a single axis, which leaves a
/// weight component and a force offset inseparable (see [`LsError::ForceRank`]).
pub const MIN_POSES: usize = 3;

/// One identification or validation pose (seed 001 §V-A): the tool still, touching nothing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StaticSample {
    /// Sensor frame in the robot base frame (`R_BS`, from the kinematic model).
    pub orientation: UnitQuaternion<f64>,
    /// Instrument translation `s = d₄ − d₄₀` along z_s (m).
    pub insertion_m: f64,
    /// Measured force of the tool on the sensor, sensor frame (N).
    pub force: Vector3<f64>,
    /// Measured torque about the sensor origin, sensor frame (N·m).
    pub torque: Vector3<f64>,
}

/// What the identification needs besides the data.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LsConfig {
    /// Mass m₁ of the translating instrument (kg), known in advance (eq. 22); 0 if none.
    pub instrument_mass_kg: f64,
    /// Gravity norm of eq. 26 (m/s²).
    pub gravity_norm_m_s2: f64,
    /// Smallest accepted σ_min/σ_max of each step's column-normalised regressor.
    pub min_singular_ratio: f64,
}

impl Default for LsConfig {
    fn default() -> Self {
        Self {
            instrument_mass_kg: 0.0,
            gravity_norm_m_s2: SEED001_GRAVITY_M_S2,
            min_singular_ratio: MIN_SINGULAR_RATIO,
        }
    }
}

/// The identified parameters of eq. 15 (this project's sign, see the module doc).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LsModel {
    /// Force offset ^s f_off, sensor frame (N).
    pub force_offset_n: Vector3<f64>,
    /// Torque offset ^s t_off, sensor frame (N·m).
    pub torque_offset_nm: Vector3<f64>,
    /// Weight `w = m ⁰g` in the base frame (N): minus the paper's ᵐg.
    pub weight_base_n: Vector3<f64>,
    /// Total mass m̂ = ‖w‖ / g (kg), eq. 26.
    pub mass_kg: f64,
    /// Centre of mass `c = G₀ − S` at the reference insertion, sensor frame (m): `−d_G0S`.
    pub com_m: Vector3<f64>,
    /// Reference insertion s₀ (m): the mean insertion of the identification poses (the
    /// paper's d₄₀, constant during its identification).
    pub reference_insertion_m: f64,
    /// Instrument mass m₁ used by eq. 25 (kg).
    pub instrument_mass_kg: f64,
    /// Step 1 singular values (normalised regressor), largest first.
    pub force_singular_values: Vec<f64>,
    /// Step 2 singular values (normalised regressor), largest first.
    pub torque_singular_values: Vec<f64>,
    /// RMS of the force residual components on the identification poses (N).
    pub force_fit_rms_n: f64,
    /// RMS of the torque residual components on the identification poses (N·m).
    pub torque_fit_rms_nm: f64,
}

impl LsModel {
    /// Gravity in the base frame, `⁰ĝ = w / m̂` (m/s²; its norm is the eq. 26 constant).
    pub fn gravity_base_m_s2(&self) -> Vector3<f64> {
        self.weight_base_n / self.mass_kg
    }

    /// Eq. 25 (our sign, `c = −d_GS`): the centre of mass when the instrument is at
    /// insertion `s`, `c(s) = c₀ + (m₁ / m̂)(s − s₀) z_s`.
    pub fn com_at(&self, insertion_m: f64) -> Vector3<f64> {
        let shift =
            self.instrument_mass_kg / self.mass_kg * (insertion_m - self.reference_insertion_m);
        self.com_m + Vector3::z() * shift
    }

    /// Seed 001's ^s d_GS at insertion `s` (the vector from G to S, eq. 25 as printed).
    pub fn d_gs_at(&self, insertion_m: f64) -> Vector3<f64> {
        -self.com_at(insertion_m)
    }

    /// Eq. 15: the wrench the tool alone puts on the sensor at orientation `R_BS` and
    /// insertion `s`, offsets included: `f = f_off + R_SB w`, `τ = τ_off + c(s) × R_SB w`.
    pub fn predict(&self, orientation: &UnitQuaternion<f64>, insertion_m: f64) -> SensorWrench {
        let f_g = orientation.inverse_transform_vector(&self.weight_base_n);
        SensorWrench::new(
            self.force_offset_n + f_g,
            self.torque_offset_nm + self.com_at(insertion_m).cross(&f_g),
        )
    }

    /// Eq. 15: the compensated wrench, measured − predicted (the interaction, sensor frame).
    pub fn compensate(&self, sample: &StaticSample) -> SensorWrench {
        let p = self.predict(&sample.orientation, sample.insertion_m);
        SensorWrench::new(sample.force - p.force, sample.torque - p.torque)
    }
}

/// Identifies the eq. 15 parameters from still, contact-free poses: step 1 (eq. 19), the mass
/// (eq. 26), step 2 (eq. 21). With a constant insertion this is the paper's procedure
/// exactly; if the insertion varies, its known moment (eq. 25, m₁ given) is removed from each
/// torque before step 2, so the centre of mass is found at the mean insertion.
pub fn identify(samples: &[StaticSample], cfg: &LsConfig) -> Result<LsModel, LsError> {
    check_inputs(samples, cfg)?;
    let n = samples.len();
    let r_sb: Vec<Matrix3<f64>> = samples
        .iter()
        .map(|s| s.orientation.inverse().to_rotation_matrix().into_inner())
        .collect();
    // Step 1, eqs. 17–19 (our sign): f_i = [I₃  R_SB,i] [f_off; w].
    let step1 = solve_step(n, cfg, |i| (r_sb[i], samples[i].force));
    let (force_offset_n, weight_base_n, sv1) = step1.map_err(|fit| LsError::ForceRank {
        detail: force_deficiency(&fit, n),
        singular_values: fit.singular_values,
    })?;
    let mass_kg = weight_base_n.norm() / cfg.gravity_norm_m_s2; // eq. 26
    let residual = |i: usize| samples[i].force - force_offset_n - r_sb[i] * weight_base_n;
    let rms_n = rms((0..n).map(residual));
    check_weight(weight_base_n.norm(), rms_n, mass_kg, cfg.instrument_mass_kg)?;
    let s0 = samples.iter().map(|s| s.insertion_m).sum::<f64>() / n as f64;
    let lever = cfg.instrument_mass_kg / mass_kg;
    let (torque_offset_nm, com_m, sv2) = step2(samples, &r_sb, &weight_base_n, lever, s0, cfg)?;
    let mut model = LsModel {
        force_offset_n,
        torque_offset_nm,
        weight_base_n,
        mass_kg,
        com_m,
        reference_insertion_m: s0,
        instrument_mass_kg: cfg.instrument_mass_kg,
        force_singular_values: sv1,
        torque_singular_values: sv2,
        force_fit_rms_n: rms_n,
        torque_fit_rms_nm: 0.0,
    };
    model.torque_fit_rms_nm = rms(samples.iter().map(|s| model.compensate(s).torque));
    Ok(model)
}

/// Step 2, eqs. 20–21: `τ_i − (m₁/m̂)(s_i − s₀) z × g_i = [I₃  −[g_i]×] [t_off; c]` with
/// `g_i = R_SB,i ŵ`; the left-hand correction is eq. 25's known moment of the instrument's
/// translation, zero when the insertion is constant as in the paper.
fn step2(
    samples: &[StaticSample],
    r_sb: &[Matrix3<f64>],
    w: &Vector3<f64>,
    lever: f64,
    s0: f64,
    cfg: &LsConfig,
) -> Result<Step, LsError> {
    let step = solve_step(samples.len(), cfg, |i| {
        let (g, s) = (r_sb[i] * w, &samples[i]);
        let known = (Vector3::z() * (lever * (s.insertion_m - s0))).cross(&g);
        (-g.cross_matrix(), s.torque - known)
    });
    step.map_err(|fit| LsError::TorqueRank {
        detail: torque_deficiency(&fit, samples.len()),
        singular_values: fit.singular_values,
    })
}

fn check_inputs(samples: &[StaticSample], cfg: &LsConfig) -> Result<(), LsError> {
    let (m1, g) = (cfg.instrument_mass_kg, cfg.gravity_norm_m_s2);
    let config = |field, why: String| Err(LsError::Config { field, why });
    if !(m1.is_finite() && m1 >= 0.0) {
        return config(
            "instrument_mass_kg",
            format!("must be a finite mass ≥ 0, got {m1}"),
        );
    }
    if !(g.is_finite() && g > 0.0) {
        return config("gravity_norm_m_s2", format!("must be positive, got {g}"));
    }
    let r = cfg.min_singular_ratio;
    if !(0.0..1.0).contains(&r) {
        return config("min_singular_ratio", format!("must be in [0, 1), got {r}"));
    }
    if samples.len() < MIN_POSES {
        let (found, needed) = (samples.len(), MIN_POSES);
        return Err(LsError::TooFew { found, needed });
    }
    let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
    for (index, s) in samples.iter().enumerate() {
        let what = [
            (finite(s.orientation.coords.as_slice()), "orientation"),
            (s.insertion_m.is_finite(), "insertion"),
            (finite(s.force.as_slice()), "force"),
            (finite(s.torque.as_slice()), "torque"),
        ];
        if let Some(&(_, what)) = what.iter().find(|(ok, _)| !ok) {
            return Err(LsError::NonFinite { index, what });
        }
    }
    Ok(())
}

/// The weight must stand out of the force residual for eq. 26 and step 2 to mean anything,
/// and eq. 22 needs m₁ ≤ m̂.
fn check_weight(
    weight_n: f64,
    rms_n: f64,
    mass_kg: f64,
    instrument_kg: f64,
) -> Result<(), LsError> {
    if !(weight_n > 1e-9 && weight_n > 10.0 * rms_n) {
        return Err(LsError::Weightless { weight_n, rms_n });
    }
    if instrument_kg > mass_kg {
        return Err(LsError::InstrumentTooHeavy {
            instrument_kg,
            mass_kg,
        });
    }
    Ok(())
}

/// A solved step: the two 3-vectors of unknowns and the singular values.
type Step = (Vector3<f64>, Vector3<f64>, Vec<f64>);

/// One step: stacks `y_i = [I₃  X_i] [p; q]` over the poses (`row(i) = (X_i, y_i)`) and
/// solves it; returns `(p, q, singular values)`, or the deficient fit.
fn solve_step(
    n: usize,
    cfg: &LsConfig,
    row: impl Fn(usize) -> (Matrix3<f64>, Vector3<f64>),
) -> Result<Step, LinearFit> {
    let (mut a, mut b) = (DMatrix::zeros(3 * n, 6), DVector::zeros(3 * n));
    for i in 0..n {
        let (x, y) = row(i);
        a.fixed_view_mut::<3, 3>(3 * i, 0).fill_with_identity();
        a.fixed_view_mut::<3, 3>(3 * i, 3).copy_from(&x);
        b.fixed_rows_mut::<3>(3 * i).copy_from(&y);
    }
    let fit = fit_linear(&a, &b, cfg.min_singular_ratio);
    match &fit.x {
        Some(x) => Ok((
            x.fixed_rows::<3>(0).into(),
            x.fixed_rows::<3>(3).into(),
            fit.singular_values,
        )),
        None => Err(fit),
    }
}

/// RMS of the components of 3-vectors.
fn rms(it: impl Iterator<Item = Vector3<f64>>) -> f64 {
    let (mut sum, mut n) = (0.0, 0usize);
    for v in it {
        sum += v.norm_squared();
        n += 3;
    }
    (sum / n.max(1) as f64).sqrt()
}

#[cfg(test)]
mod tests;
