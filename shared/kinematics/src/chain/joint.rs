//! One row of a Denavit–Hartenberg table: the link transform in either convention, the
//! joint's kind and its limits.
//!
//! Two conventions are supported, each giving the transform from frame `i−1` to frame `i`:
//!
//! - **standard** (Denavit & Hartenberg 1955, as written in Spong, Hutchinson & Vidyasagar,
//!   *Robot Modeling and Control*, eq. 3.10): `A_i = Rz(θ_i) · Tz(d_i) · Tx(a_i) · Rx(α_i)`;
//!   joint `i` moves about / along `z_{i−1}`;
//! - **modified** (Craig, *Introduction to Robotics*, eq. 3.6):
//!   `T_i = Rx(α_{i−1}) · Tx(a_{i−1}) · Rz(θ_i) · Tz(d_i)`; joint `i` moves about / along
//!   `z_i`. A row of a modified table holds `α_{i−1}, a_{i−1}, θ_i, d_i`, the way Craig,
//!   Franka and seed 001 (Table III) print them.
//!
//! For a revolute joint `θ_i = theta + s·q_i`, for a prismatic one `d_i = d + s·q_i`, with
//! `s = −1` when the joint is `reversed` (MC²E, seed 001 Table III: `d = −d4`), else `+1`.

use nalgebra::{Unit, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};
use teleop_hw::Iso;

/// Which Denavit–Hartenberg convention a table is written in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DhConvention {
    /// Denavit–Hartenberg: `Rz(θ) Tz(d) Tx(a) Rx(α)`, joint `i` about `z_{i−1}`.
    Standard,
    /// Craig: `Rx(α_{i−1}) Tx(a_{i−1}) Rz(θ) Tz(d)`, joint `i` about `z_i`.
    Modified,
}

/// How a joint moves.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum JointKind {
    /// Rotates about its axis; the variable is an angle (rad).
    Revolute,
    /// Slides along its axis; the variable is a length (m).
    Prismatic,
}

/// Position and velocity limits of one joint (rad, rad/s for revolute joints; m, m/s for
/// prismatic ones).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointLimits {
    /// Lowest position.
    pub min: f64,
    /// Highest position.
    pub max: f64,
    /// Largest speed, either way.
    pub max_velocity: f64,
}

impl JointLimits {
    /// Symmetric limits `±pos`, speed `vel`.
    pub fn symmetric(pos: f64, vel: f64) -> Self {
        Self {
            min: -pos,
            max: pos,
            max_velocity: vel,
        }
    }

    /// Limits given in degrees and degrees per second.
    pub fn degrees(min: f64, max: f64, vel: f64) -> Self {
        Self {
            min: min.to_radians(),
            max: max.to_radians(),
            max_velocity: vel.to_radians(),
        }
    }
}

/// One row of a D-H table with the joint's kind and limits.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DhJoint {
    /// Revolute or prismatic.
    pub kind: JointKind,
    /// Link length `a` (m); `a_{i−1}` in the modified convention.
    #[serde(default)]
    pub a: f64,
    /// Link twist `α` (rad); `α_{i−1}` in the modified convention.
    #[serde(default)]
    pub alpha: f64,
    /// Link offset `d` (m); the offset added to the variable of a prismatic joint.
    #[serde(default)]
    pub d: f64,
    /// Joint angle `θ` (rad); the offset added to the variable of a revolute joint.
    #[serde(default)]
    pub theta: f64,
    /// The joint variable enters with a minus sign.
    #[serde(default)]
    pub reversed: bool,
    /// Position and velocity limits.
    pub limits: JointLimits,
}

impl DhJoint {
    /// A joint of `kind` with the given D-H constants (`theta` and `d` are the offsets of
    /// the variable one).
    pub fn new(
        kind: JointKind,
        a: f64,
        alpha: f64,
        d: f64,
        theta: f64,
        limits: JointLimits,
    ) -> Self {
        Self {
            kind,
            a,
            alpha,
            d,
            theta,
            reversed: false,
            limits,
        }
    }

    /// A revolute joint with the given `a, α, d` and angle offset.
    pub fn revolute(a: f64, alpha: f64, d: f64, theta: f64, limits: JointLimits) -> Self {
        Self::new(JointKind::Revolute, a, alpha, d, theta, limits)
    }

    /// A prismatic joint with the given `a, α, θ` and length offset.
    pub fn prismatic(a: f64, alpha: f64, d: f64, theta: f64, limits: JointLimits) -> Self {
        Self::new(JointKind::Prismatic, a, alpha, d, theta, limits)
    }

    /// `+1`, or `−1` for a reversed joint.
    pub fn sign(&self) -> f64 {
        if self.reversed {
            -1.0
        } else {
            1.0
        }
    }

    /// `(θ, d)` at joint position `q`.
    pub fn theta_d(&self, q: f64) -> (f64, f64) {
        match self.kind {
            JointKind::Revolute => (self.theta + self.sign() * q, self.d),
            JointKind::Prismatic => (self.theta, self.d + self.sign() * q),
        }
    }

    /// The link transform at joint position `q` in the given convention (the module doc
    /// gives both products).
    ///
    /// The result is frame `i` in frame `i−1`.
    pub fn transform(&self, convention: DhConvention, q: f64) -> Iso {
        let (theta, d) = self.theta_d(q);
        let rz = Iso::new(Vector3::new(0.0, 0.0, d), rot(Vector3::z_axis(), theta));
        let rx = Iso::new(
            Vector3::new(self.a, 0.0, 0.0),
            rot(Vector3::x_axis(), self.alpha),
        );
        match convention {
            // Rz(θ)·Tz(d) then Tx(a)·Rx(α).
            DhConvention::Standard => rz.compose(&rx),
            // Rx(α)·Tx(a) then Rz(θ)·Tz(d); Tx(a)·Rx(α) = Rx(α)·Tx(a) as both act on x.
            DhConvention::Modified => rx.compose(&rz),
        }
    }

    /// Checks the values of joint `i`; returns the offending field and why.
    pub fn check(&self, i: usize) -> Result<(), (&'static str, String)> {
        for (field, v) in [
            ("a", self.a),
            ("alpha", self.alpha),
            ("d", self.d),
            ("theta", self.theta),
        ] {
            if !v.is_finite() {
                return Err((field, format!("joint {i}: must be finite, got {v}")));
            }
        }
        let l = self.limits;
        if !(l.min.is_finite() && l.max.is_finite() && l.min < l.max) {
            return Err((
                "limits",
                format!("joint {i}: needs finite min < max, got {l:?}"),
            ));
        }
        if !(l.max_velocity.is_finite() && l.max_velocity > 0.0) {
            return Err((
                "max_velocity",
                format!("joint {i}: must be positive, got {}", l.max_velocity),
            ));
        }
        Ok(())
    }
}

fn rot(axis: Unit<Vector3<f64>>, angle: f64) -> UnitQuaternion<f64> {
    UnitQuaternion::from_axis_angle(&axis, angle)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_2;

    fn lim() -> JointLimits {
        JointLimits::symmetric(3.0, 1.0)
    }

    #[test]
    fn link_transforms_follow_each_convention() {
        // a = 0.1, α = π/2, d = 0.2, θ = π/2.
        let j = DhJoint::revolute(0.1, FRAC_PI_2, 0.2, 0.0, lim());
        // Standard: rotate θ about z, rise d, then move a along the rotated x (= y).
        let s = j.transform(DhConvention::Standard, FRAC_PI_2);
        assert!((s.position - Vector3::new(0.0, 0.1, 0.2)).norm() < 1e-12);
        // Modified: move a along x, twist α about x (z → −y), then rise d along the new z.
        let m = j.transform(DhConvention::Modified, FRAC_PI_2);
        assert!((m.position - Vector3::new(0.1, -0.2, 0.0)).norm() < 1e-12);
        // Either way the new z axis is the old x axis twisted: standard z → Rz(θ)Rx(α)z.
        let zs = s.rotation * Vector3::z();
        assert!((zs - Vector3::new(1.0, 0.0, 0.0)).norm() < 1e-12, "{zs}");
        let zm = m.rotation * Vector3::z();
        assert!((zm - Vector3::new(0.0, -1.0, 0.0)).norm() < 1e-12, "{zm}");
    }

    #[test]
    fn prismatic_and_reversed_joints_move_along_z() {
        let mut j = DhJoint::prismatic(0.0, 0.0, 0.05, 0.0, lim());
        let t = j.transform(DhConvention::Modified, 0.1);
        assert!((t.position.z - 0.15).abs() < 1e-12);
        j.reversed = true;
        let t = j.transform(DhConvention::Modified, 0.1);
        assert!((t.position.z + 0.05).abs() < 1e-12);
    }
}
