//! Seed 000 §III-B, eq. 4: tool-gravity identification by curve fitting,
//!
//! `F_x = −m g sin θ₁ cos(θ₂ + d) + a`, `F_y = −m g sin θ₁ sin(θ₂ + d) + b`,
//! `F_z = m g cos θ₁ + c`,
//!
//! fitted to free-motion recordings (flange orientation, sensor force) by the
//! Levenberg–Marquardt solver of [`super::lm`] with the analytic Jacobian.
//!
//! θ₁, θ₂ are defined from the flange orientation `R_BF` exactly as the simulator defines
//! them (`teleop_plants::sensor::eq4`): the unit gravity direction in the flange frame is
//! `u_F = R_BFᵀ g / |g| = (−sin θ₁ cos θ₂, −sin θ₁ sin θ₂, cos θ₁)`, θ₁ the angle of z_F
//! from straight down, θ₂ the azimuth of "up" in the flange x–y plane (0 when θ₁ is 0 or
//! π). With the sensor turned by d about the tool axis and no other misalignment, eq. 4 is
//! the weight exactly; a tilt of the sensor is the "deviation error on θ₁" the paper says
//! eq. 4 cannot represent.
//!
//! The start of the iteration, unless the caller gives one, is the linear least-squares
//! solution of the x–y equations in `(m cos d, m sin d, a, b)` (eq. 4 is linear in those),
//! and c from the z equation. The data determine the parameters only if the horizontal
//! part of `u_F`, `sin θ₁ (cos θ₂, sin θ₂)`, varies; otherwise the fit is refused.

use nalgebra::{UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use super::lm::{self, LmError, LmOptions, LmReport};
use super::pairs::{check_lengths, check_values, PairFault};

mod problem;

use problem::{identifiable, normalised, to_vec, Eq4Problem};

/// The parameters of eq. 4.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Eq4Params {
    /// Tool mass m (kg); seed 000 eq. 8 found 0.3434.
    pub mass_kg: f64,
    /// Installation deviation d about the tool axis (rad, in (−π, π]); eq. 8: 1.401.
    pub deviation_rad: f64,
    /// Force offsets a, b, c (N); eq. 8: 0.6, 1.1, 2.0.
    pub offsets_n: [f64; 3],
}

/// θ₁, θ₂ of eq. 4 for one orientation (rad).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Eq4Angles {
    /// Angle of the flange z axis from straight down, in [0, π].
    pub theta1: f64,
    /// Azimuth of "up" in the flange x–y plane, in (−π, π].
    pub theta2: f64,
}

/// Settings of [`fit`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CfOptions {
    /// Gravity in the robot base frame (m/s²); its norm is the g of eq. 4. Default 9.81
    /// along −z, the simulator's (seed 000 used g = 9.8; the fitted mass scales as 1/g).
    pub gravity_m_s2: [f64; 3],
    /// Starting parameters; `None` takes the linear least-squares start (module docs).
    pub initial: Option<Eq4Params>,
    /// Solver settings.
    pub lm: LmOptions,
}

impl Default for CfOptions {
    fn default() -> Self {
        Self {
            gravity_m_s2: [0.0, 0.0, -9.81],
            initial: None,
            lm: LmOptions::default(),
        }
    }
}

/// The result of [`fit`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CfFit {
    /// The fitted parameters (d wrapped to (−π, π]).
    pub params: Eq4Params,
    /// What the solver did (costs are `½ Σ r²` over every axis of every sample, N²).
    pub report: LmReport,
    /// Samples used.
    pub samples: usize,
}

/// Why eq. 4 cannot be fitted to, or evaluated on, the data given.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CfError {
    /// Fewer samples than eq. 4 needs.
    #[error("{found} samples are too few: eq. 4 needs at least {needed}")]
    TooFewSamples {
        /// Samples given.
        found: usize,
        /// Samples needed.
        needed: usize,
    },
    /// The inputs are inconsistent: counts, non-finite values, non-unit quaternions.
    #[error(transparent)]
    Input(#[from] PairFault),
    /// Gravity is zero or not finite.
    #[error("gravity {0:?} must be a finite, non-zero vector")]
    Gravity([f64; 3]),
    /// The data cannot determine a parameter.
    #[error("`{parameter}` cannot be determined from these data: {reason}")]
    Unidentifiable {
        /// Field of [`Eq4Params`] that is not determined.
        parameter: &'static str,
        /// Why, and which others go with it.
        reason: String,
    },
    /// The solver could not run.
    #[error("Levenberg–Marquardt: {0}")]
    Solver(#[from] LmError),
}

/// Fewest samples: 2 give 6 equations for the 5 parameters.
pub const MIN_SAMPLES: usize = 2;

/// Smallest accepted spread (RMS about the mean, along its widest direction) of the
/// horizontal gravity direction `sin θ₁ (cos θ₂, sin θ₂)`: 0.02 is about 1.1° of tilt.
pub const MIN_HORIZONTAL_SPREAD: f64 = 0.02;

pub use super::pairs::UNIT_TOLERANCE;

/// θ₁, θ₂ of the flange orientation `flange` (base frame) under `gravity` (base frame),
/// as the module docs define them. θ₁ is computed as `atan2(|u_xy|, u_z)`, equal to the
/// simulator's `acos(u_z)` but accurate near 0 and π.
pub fn angles(flange: &UnitQuaternion<f64>, gravity: &Vector3<f64>) -> Eq4Angles {
    let u = flange.inverse_transform_vector(gravity) / gravity.norm();
    let horizontal = u.x.hypot(u.y);
    Eq4Angles {
        theta1: horizontal.atan2(u.z),
        theta2: if horizontal > 1e-15 {
            (-u.y).atan2(-u.x)
        } else {
            0.0
        },
    }
}

/// Eq. 4: the force (N, sensor frame) for parameters `p`, gravity norm `g` (m/s²) and the
/// angles `a`.
pub fn force(p: &Eq4Params, g: f64, a: &Eq4Angles) -> [f64; 3] {
    let (s1, c1) = a.theta1.sin_cos();
    let (s2d, c2d) = (a.theta2 + p.deviation_rad).sin_cos();
    let mg = p.mass_kg * g;
    let [oa, ob, oc] = p.offsets_n;
    [-mg * s1 * c2d + oa, -mg * s1 * s2d + ob, mg * c1 + oc]
}

/// Eq. 4 for every orientation `qw, qx, qy, qz` (flange in base frame).
pub fn predict(
    p: &Eq4Params,
    orientations: &[[f64; 4]],
    gravity_m_s2: [f64; 3],
) -> Result<Vec<[f64; 3]>, CfError> {
    let g = gravity(gravity_m_s2)?;
    let a = all_angles(orientations, &g)?;
    Ok(a.iter().map(|a| force(p, g.norm(), a)).collect())
}

/// Fits eq. 4 to `forces` (N, sensor frame) read at `orientations` (`qw, qx, qy, qz` of
/// the flange in the base frame).
pub fn fit(
    orientations: &[[f64; 4]],
    forces: &[[f64; 3]],
    opts: &CfOptions,
) -> Result<CfFit, CfError> {
    let (g, angles) = checked_inputs(orientations, forces, opts)?;
    identifiable(&angles)?;
    let problem = Eq4Problem {
        angles,
        forces,
        g: g.norm(),
    };
    let start = match opts.initial {
        Some(p) => p,
        None => problem.linear_start()?,
    };
    let out = solve(&problem, &start, &opts.lm)?;
    Ok(CfFit {
        params: normalised(&out.params),
        report: out.report,
        samples: forces.len(),
    })
}

/// Runs the solver from `start`. If it ends in the spurious minimum m < 0 (x–y fitted with
/// d + π, z not), restarts from its mirror image `(−m, d + π)`, which has the same x–y
/// forces and the right sign of the weight; the report then covers both runs.
fn solve(
    problem: &Eq4Problem,
    start: &Eq4Params,
    opts: &LmOptions,
) -> Result<lm::LmOutcome, CfError> {
    let first = lm::minimise(problem, &to_vec(start), opts)?;
    let p = &first.params;
    if p[0] >= 0.0 {
        return Ok(first);
    }
    let mirror = [-p[0], p[1] + std::f64::consts::PI, p[2], p[3], p[4]];
    let mut out = lm::minimise(problem, &mirror, opts)?;
    out.report.iterations += first.report.iterations;
    out.report.initial_cost = first.report.initial_cost;
    Ok(out)
}

/// Checks gravity and the inputs; returns gravity and the angles of every sample.
fn checked_inputs(
    orientations: &[[f64; 4]],
    forces: &[[f64; 3]],
    opts: &CfOptions,
) -> Result<(Vector3<f64>, Vec<Eq4Angles>), CfError> {
    check_lengths(orientations, forces)?;
    if forces.len() < MIN_SAMPLES {
        return Err(CfError::TooFewSamples {
            found: forces.len(),
            needed: MIN_SAMPLES,
        });
    }
    let quats = check_values(orientations, forces)?;
    let g = gravity(opts.gravity_m_s2)?;
    Ok((g, quats.iter().map(|q| angles(q, &g)).collect()))
}

/// Gravity as a vector, refused when zero or not finite.
fn gravity(g: [f64; 3]) -> Result<Vector3<f64>, CfError> {
    let v = Vector3::from(g);
    match v.iter().all(|x| x.is_finite()) && v.norm() > 0.0 {
        true => Ok(v),
        false => Err(CfError::Gravity(g)),
    }
}

/// The angles of every orientation, refusing non-finite and non-unit quaternions.
fn all_angles(orientations: &[[f64; 4]], g: &Vector3<f64>) -> Result<Vec<Eq4Angles>, CfError> {
    let quats = check_values(orientations, &[])?;
    Ok(quats.iter().map(|q| angles(q, g)).collect())
}

#[cfg(test)]
mod tests;
