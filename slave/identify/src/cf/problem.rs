//! Seed 000 eq. 4 as the least-squares problem the curve fit of [`super`] hands to the
//! Levenberg–Marquardt solver: the residuals and their analytic Jacobian, the linear
//! start, the solver's parameter vector `[m, d, a, b, c]`, and the check that the data
//! determine the parameters at all.

use nalgebra::{Matrix4, Vector4};

use super::{force, CfError, Eq4Angles, Eq4Params, MIN_HORIZONTAL_SPREAD};
use crate::lm::Problem;

/// Refuses data whose horizontal gravity direction `h = sin θ₁ (cos θ₂, sin θ₂)` does not
/// vary: then `m g R(d) h + (a, b)` cannot tell d from the offsets a, b.
pub(super) fn identifiable(angles: &[Eq4Angles]) -> Result<(), CfError> {
    let h: Vec<[f64; 2]> = angles
        .iter()
        .map(|a| {
            let (s2, c2) = a.theta2.sin_cos();
            [a.theta1.sin() * c2, a.theta1.sin() * s2]
        })
        .collect();
    let spread = widest_spread(&h);
    if spread >= MIN_HORIZONTAL_SPREAD {
        return Ok(());
    }
    let reason = format!(
        "the tool's tilt sin θ₁ (cos θ₂, sin θ₂) barely varies (spread {spread:.2e} < \
         {MIN_HORIZONTAL_SPREAD}): d and the offsets a, b are not separable (with θ₁ fixed, \
         mass_kg and offset c neither); tilt the tool in different directions"
    );
    Err(CfError::Unidentifiable {
        parameter: "deviation_rad",
        reason,
    })
}

/// RMS distance from the mean along the widest direction of 2-D points (the square root
/// of the largest eigenvalue of their covariance).
fn widest_spread(h: &[[f64; 2]]) -> f64 {
    let n = h.len() as f64;
    let mean = h
        .iter()
        .fold([0.0; 2], |m, v| [m[0] + v[0] / n, m[1] + v[1] / n]);
    let (mut sxx, mut syy, mut sxy) = (0.0, 0.0, 0.0);
    for v in h {
        let (dx, dy) = (v[0] - mean[0], v[1] - mean[1]);
        (sxx, syy, sxy) = (sxx + dx * dx / n, syy + dy * dy / n, sxy + dx * dy / n);
    }
    let half_trace = 0.5 * (sxx + syy);
    let det = sxx * syy - sxy * sxy;
    (half_trace + (half_trace * half_trace - det).max(0.0).sqrt()).sqrt()
}

/// The parameter vector of the solver: `[m, d, a, b, c]`.
pub(super) fn to_vec(p: &Eq4Params) -> [f64; 5] {
    let [a, b, c] = p.offsets_n;
    [p.mass_kg, p.deviation_rad, a, b, c]
}

/// Back from `[m, d, a, b, c]`.
fn from_vec(v: &[f64]) -> Eq4Params {
    Eq4Params {
        mass_kg: v[0],
        deviation_rad: v[1],
        offsets_n: [v[2], v[3], v[4]],
    }
}

/// Back from `[m, d, a, b, c]`, with d wrapped to (−π, π].
pub(super) fn normalised(v: &[f64]) -> Eq4Params {
    use std::f64::consts::{PI, TAU};
    let d = v[1].rem_euclid(TAU);
    let deviation_rad = if d > PI { d - TAU } else { d };
    Eq4Params {
        deviation_rad,
        ..from_vec(v)
    }
}

/// Eq. 4 as a least-squares problem: per sample, the three residuals `model − measured`.
pub(super) struct Eq4Problem<'a> {
    pub(super) angles: Vec<Eq4Angles>,
    pub(super) forces: &'a [[f64; 3]],
    pub(super) g: f64,
}

impl Eq4Problem<'_> {
    /// The linear start: least squares of the x–y equations in `P = m cos d`,
    /// `Q = m sin d`, a, b (`F_x = P gu_x − Q gu_y + a`, `F_y = P gu_y + Q gu_x + b`), then
    /// `m = |(P, Q)|`, `d = atan2(Q, P)`, and c the mean of `F_z − m g cos θ₁`.
    pub(super) fn linear_start(&self) -> Result<Eq4Params, CfError> {
        let (mut ata, mut atb) = (Matrix4::zeros(), Vector4::zeros());
        for (a, f) in self.angles.iter().zip(self.forces) {
            let (s2, c2) = a.theta2.sin_cos();
            let (ux, uy) = (-self.g * a.theta1.sin() * c2, -self.g * a.theta1.sin() * s2);
            for (row, y) in [([ux, -uy, 1.0, 0.0], f[0]), ([uy, ux, 0.0, 1.0], f[1])] {
                let row = Vector4::from(row);
                ata += row * row.transpose();
                atb += row * y;
            }
        }
        let x = ata
            .cholesky()
            .map(|c| c.solve(&atb))
            .ok_or_else(|| CfError::Unidentifiable {
                parameter: "deviation_rad",
                reason: "the x–y equations of eq. 4 are singular".into(),
            })?;
        let m = x[0].hypot(x[1]);
        let n = self.forces.len() as f64;
        let c = self
            .angles
            .iter()
            .zip(self.forces)
            .map(|(a, f)| f[2] - m * self.g * a.theta1.cos())
            .sum::<f64>()
            / n;
        Ok(Eq4Params {
            mass_kg: m,
            deviation_rad: x[1].atan2(x[0]),
            offsets_n: [x[2], x[3], c],
        })
    }
}

impl Problem for Eq4Problem<'_> {
    fn n_params(&self) -> usize {
        5
    }
    fn n_blocks(&self) -> usize {
        self.forces.len()
    }
    fn block_rows(&self) -> usize {
        3
    }
    fn residuals(&self, p: &[f64], b: usize, r: &mut [f64]) {
        let f = force(&from_vec(p), self.g, &self.angles[b]);
        for k in 0..3 {
            r[k] = f[k] - self.forces[b][k];
        }
    }
    /// ∂/∂(m, d, a, b, c) of eq. 4, one row per axis.
    fn residuals_and_jacobian(&self, p: &[f64], b: usize, r: &mut [f64], j: &mut [f64]) -> bool {
        self.residuals(p, b, r);
        let a = &self.angles[b];
        let (s1, c1) = a.theta1.sin_cos();
        let (s2d, c2d) = (a.theta2 + p[1]).sin_cos();
        let (g, mg) = (self.g, p[0] * self.g);
        #[rustfmt::skip]
        let rows = [
            -g * s1 * c2d, mg * s1 * s2d, 1.0, 0.0, 0.0,
            -g * s1 * s2d, -mg * s1 * c2d, 0.0, 1.0, 0.0,
            g * c1, 0.0, 0.0, 0.0, 1.0,
        ];
        j.copy_from_slice(&rows);
        true
    }
}
