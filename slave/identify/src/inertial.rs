//! Seed 003's model-based baseline (§V: "we compute the inertial parameters of the tool
//! applying the approach presented in \[9\]", Khalil, Gautier & Lemoine, payload
//! identification): the wrench a rigid payload puts on a wrist sensor is linear in its 10
//! inertial parameters, so with the sensor's 6 offsets the 16 unknowns follow from motion
//! data by linear least squares.
//!
//! **Model**, in this project's convention (that of the simulator's
//! `teleop_plants::sensor::dynamics`: the wrench the tool exerts *on* the sensor, sensor
//! frame S, torque about S). With `b = g_S − a_S`
//! (gravity minus the acceleration of the sensor origin), ω and α the angular velocity and
//! acceleration, `h = m c` the first moment and `I_S` the inertia about S:
//!
//! - `f = f_off + m b − (α× + ω×ω×) h`,
//! - `τ = τ_off + h × b − I_S α − ω × (I_S ω)`,
//!
//! which is the simulator's gravity plus Newton–Euler (d'Alembert) wrench about the centre
//! of mass, moved to S by the parallel-axis theorem. So `w = Y(R_BS, ω, α, a) θ` with
//! `θ = [m, h, I_S (xx, yy, zz, xy, xz, yz), f_off, τ_off]` ([`regressor`]), and θ is the
//! least-squares solution of the stacked `Y θ = w` ([`identify`]), refused when the motion
//! does not determine every parameter.

use nalgebra::{DMatrix, DVector, Matrix3, SMatrix, SVector, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};
use teleop_hw::SensorWrench;

use super::ls::{describe_unresolved, fit_linear, LinearFit, MIN_SINGULAR_RATIO};

/// Number of unknowns: 10 inertial parameters and 6 offsets.
pub const PARAMETERS: usize = 16;
/// The unknowns, in the order of θ.
pub const PARAMETER_NAMES: [&str; PARAMETERS] = [
    "m", "m·c.x", "m·c.y", "m·c.z", "I.xx", "I.yy", "I.zz", "I.xy", "I.xz", "I.yz", "f_off.x",
    "f_off.y", "f_off.z", "t_off.x", "t_off.y", "t_off.z",
];
/// Fewest samples: 6 equations each for 16 unknowns.
pub const MIN_SAMPLES: usize = 3;

/// The sensor's motion at one instant. Vectors are in the robot base frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotionState {
    /// Sensor frame in the base frame (`R_BS`).
    pub orientation: UnitQuaternion<f64>,
    /// Angular velocity (rad/s, base frame).
    pub angular_velocity: Vector3<f64>,
    /// Angular acceleration (rad/s², base frame).
    pub angular_acceleration: Vector3<f64>,
    /// Linear acceleration of the sensor origin without gravity (m/s², base frame).
    pub linear_acceleration: Vector3<f64>,
}

/// A motion sample with the wrench measured, free of contact.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotionSample {
    /// The motion.
    pub state: MotionState,
    /// Measured force of the tool on the sensor, sensor frame (N).
    pub force: Vector3<f64>,
    /// Measured torque about the sensor origin, sensor frame (N·m).
    pub torque: Vector3<f64>,
}

/// What the identification needs besides the data.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct InertialConfig {
    /// Gravity in the base frame (m/s²), known (a level base: 9.81 along −z).
    pub gravity_base_m_s2: Vector3<f64>,
    /// Smallest accepted σ_min/σ_max of the column-normalised regressor.
    pub min_singular_ratio: f64,
}

impl Default for InertialConfig {
    fn default() -> Self {
        Self {
            gravity_base_m_s2: Vector3::new(0.0, 0.0, -9.81),
            min_singular_ratio: MIN_SINGULAR_RATIO,
        }
    }
}

/// Why the parameters cannot be identified from the data.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum InertialError {
    /// Fewer samples than [`MIN_SAMPLES`].
    #[error("{found} samples are too few: 16 parameters need at least {needed}")]
    TooFew {
        /// Samples given.
        found: usize,
        /// Samples needed.
        needed: usize,
    },
    /// A value of a sample (or the gravity) is NaN or infinite.
    #[error("sample {index}: the {what} is not finite")]
    NonFinite {
        /// 0-based sample.
        index: usize,
        /// Which value.
        what: &'static str,
    },
    /// The motion does not determine every parameter.
    #[error("the inertial parameters cannot be identified: {detail} (singular values of the normalised regressor {})", fmt_range(.singular_values))]
    RankDeficient {
        /// Which parameters cannot be determined, and the likely cause.
        detail: String,
        /// Singular values, largest first.
        singular_values: Vec<f64>,
    },
}

fn fmt_range(v: &[f64]) -> String {
    match (v.first(), v.last()) {
        (Some(a), Some(b)) => format!("{a:.2e} … {b:.2e}"),
        _ => "none".into(),
    }
}

/// The identified tool and sensor offsets.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct InertialModel {
    /// Mass m (kg).
    pub mass_kg: f64,
    /// First moment `h = m c`, sensor frame (kg·m).
    pub first_moment_kg_m: Vector3<f64>,
    /// Inertia about the sensor origin, sensor axes, `[xx, yy, zz, xy, xz, yz]` (kg·m²).
    pub inertia_origin_kg_m2: [f64; 6],
    /// Force offset, sensor frame (N).
    pub force_offset_n: Vector3<f64>,
    /// Torque offset, sensor frame (N·m).
    pub torque_offset_nm: Vector3<f64>,
    /// Gravity in the base frame the model was identified with (m/s²).
    pub gravity_base_m_s2: Vector3<f64>,
    /// Singular values of the normalised regressor, largest first.
    pub singular_values: Vec<f64>,
}

impl InertialModel {
    /// The model with parameter vector θ (order of [`PARAMETER_NAMES`]).
    pub fn from_parameters(
        theta: &SVector<f64, PARAMETERS>,
        gravity_base_m_s2: Vector3<f64>,
    ) -> Self {
        let v = |k: usize| Vector3::new(theta[k], theta[k + 1], theta[k + 2]);
        let mut inertia = [0.0; 6];
        inertia.copy_from_slice(&theta.as_slice()[4..10]);
        Self {
            mass_kg: theta[0],
            first_moment_kg_m: v(1),
            inertia_origin_kg_m2: inertia,
            force_offset_n: v(10),
            torque_offset_nm: v(13),
            gravity_base_m_s2,
            singular_values: Vec::new(),
        }
    }

    /// The parameter vector θ (order of [`PARAMETER_NAMES`]).
    pub fn parameters(&self) -> SVector<f64, PARAMETERS> {
        let mut t = SVector::<f64, PARAMETERS>::zeros();
        t[0] = self.mass_kg;
        t.fixed_rows_mut::<3>(1).copy_from(&self.first_moment_kg_m);
        t.fixed_rows_mut::<6>(4)
            .copy_from_slice(&self.inertia_origin_kg_m2);
        t.fixed_rows_mut::<3>(10).copy_from(&self.force_offset_n);
        t.fixed_rows_mut::<3>(13).copy_from(&self.torque_offset_nm);
        t
    }

    /// Centre of mass `c = h / m`, sensor frame (m).
    pub fn com_m(&self) -> Vector3<f64> {
        self.first_moment_kg_m / self.mass_kg
    }

    /// Inertia about the sensor origin as a matrix (kg·m²).
    pub fn inertia_origin(&self) -> Matrix3<f64> {
        let [xx, yy, zz, xy, xz, yz] = self.inertia_origin_kg_m2;
        Matrix3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz)
    }

    /// Inertia about the centre of mass by the parallel-axis theorem,
    /// `I_G = I_S − m (|c|² E − c cᵀ)` (kg·m²).
    pub fn inertia_about_com(&self) -> Matrix3<f64> {
        let c = self.com_m();
        self.inertia_origin()
            - (Matrix3::identity() * c.norm_squared() - c * c.transpose()) * self.mass_kg
    }

    /// The wrench the tool alone puts on the sensor in this motion, offsets included:
    /// `Y θ` (module doc). Compensated = measured − predicted.
    pub fn predict(&self, state: &MotionState) -> SensorWrench {
        let w = regressor(state, &self.gravity_base_m_s2) * self.parameters();
        SensorWrench::new(w.fixed_rows::<3>(0).into(), w.fixed_rows::<3>(3).into())
    }
}

/// `L(v)` with `I v = L(v) [xx, yy, zz, xy, xz, yz]ᵀ` for the symmetric I.
fn inertia_map(v: &Vector3<f64>) -> SMatrix<f64, 3, 6> {
    #[rustfmt::skip]
    let l = SMatrix::<f64, 3, 6>::from_row_slice(&[
        v.x, 0.0, 0.0, v.y, v.z, 0.0,
        0.0, v.y, 0.0, v.x, 0.0, v.z,
        0.0, 0.0, v.z, 0.0, v.x, v.y,
    ]);
    l
}

/// The 6 × 16 regressor `Y` of one state (module doc): rows force then torque, columns
/// θ = [m, h, I_S, f_off, τ_off]; every vector is first rotated into the sensor frame.
pub fn regressor(state: &MotionState, gravity_base: &Vector3<f64>) -> SMatrix<f64, 6, PARAMETERS> {
    let to_s = |v: &Vector3<f64>| state.orientation.inverse_transform_vector(v);
    let (w, al) = (
        to_s(&state.angular_velocity),
        to_s(&state.angular_acceleration),
    );
    let b = to_s(&(gravity_base - state.linear_acceleration));
    let wx = w.cross_matrix();
    let mut y = SMatrix::<f64, 6, PARAMETERS>::zeros();
    y.fixed_view_mut::<3, 1>(0, 0).copy_from(&b);
    y.fixed_view_mut::<3, 3>(0, 1)
        .copy_from(&(-(al.cross_matrix() + wx * wx)));
    y.fixed_view_mut::<3, 3>(3, 1)
        .copy_from(&(-b.cross_matrix()));
    y.fixed_view_mut::<3, 6>(3, 4)
        .copy_from(&(-(inertia_map(&al) + wx * inertia_map(&w))));
    y.fixed_view_mut::<6, 6>(0, 10).fill_with_identity();
    y
}

/// Identifies θ by linear least squares over the samples (Khalil–Gautier), refusing data
/// whose column-normalised regressor is rank-deficient and naming the parameters involved.
pub fn identify(
    samples: &[MotionSample],
    cfg: &InertialConfig,
) -> Result<InertialModel, InertialError> {
    check_inputs(samples, cfg)?;
    let n = samples.len();
    let (mut a, mut rhs) = (DMatrix::zeros(6 * n, PARAMETERS), DVector::zeros(6 * n));
    for (i, s) in samples.iter().enumerate() {
        a.fixed_view_mut::<6, PARAMETERS>(6 * i, 0)
            .copy_from(&regressor(&s.state, &cfg.gravity_base_m_s2));
        rhs.fixed_rows_mut::<3>(6 * i).copy_from(&s.force);
        rhs.fixed_rows_mut::<3>(6 * i + 3).copy_from(&s.torque);
    }
    let fit = fit_linear(&a, &rhs, cfg.min_singular_ratio);
    let Some(x) = &fit.x else {
        return Err(InertialError::RankDeficient {
            detail: deficiency(&fit),
            singular_values: fit.singular_values,
        });
    };
    let theta = SVector::<f64, PARAMETERS>::from_column_slice(x.as_slice());
    let mut model = InertialModel::from_parameters(&theta, cfg.gravity_base_m_s2);
    model.singular_values = fit.singular_values;
    Ok(model)
}

fn check_inputs(samples: &[MotionSample], cfg: &InertialConfig) -> Result<(), InertialError> {
    let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
    if !finite(cfg.gravity_base_m_s2.as_slice()) {
        return Err(InertialError::NonFinite {
            index: 0,
            what: "configured gravity",
        });
    }
    if samples.len() < MIN_SAMPLES {
        return Err(InertialError::TooFew {
            found: samples.len(),
            needed: MIN_SAMPLES,
        });
    }
    for (index, s) in samples.iter().enumerate() {
        let what = [
            (finite(s.state.orientation.coords.as_slice()), "orientation"),
            (
                finite(s.state.angular_velocity.as_slice()),
                "angular velocity",
            ),
            (
                finite(s.state.angular_acceleration.as_slice()),
                "angular acceleration",
            ),
            (
                finite(s.state.linear_acceleration.as_slice()),
                "linear acceleration",
            ),
            (finite(s.force.as_slice()), "force"),
            (finite(s.torque.as_slice()), "torque"),
        ];
        if let Some(&(_, what)) = what.iter().find(|(ok, _)| !ok) {
            return Err(InertialError::NonFinite { index, what });
        }
    }
    Ok(())
}

/// Names the undetermined parameters and the likely cause.
fn deficiency(fit: &LinearFit) -> String {
    let inv = fit.involvement();
    let generic = describe_unresolved(&PARAMETER_NAMES, fit);
    let cause = if inv[4..10].iter().any(|&p| p > 0.5) {
        "the angular velocity and acceleration do not excite every inertia entry"
    } else if inv[0] > 0.5 || inv[1..4].iter().any(|&p| p > 0.5) {
        "the apparent gravity g − a takes too few directions in the sensor frame to separate \
         the mass and its first moment from the offsets"
    } else {
        "the motion is too poor"
    };
    format!("{cause}: {generic}")
}

#[cfg(test)]
mod tests;
