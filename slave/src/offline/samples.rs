//! The rows of a data set as each method's samples: the column names `teleop-sim dataset`
//! writes (and any CSV that uses them), checked row by row so a bad row is named by its
//! file line.
//!
//! - orientation `qw, qx, qy, qz` (unit quaternion) and raw wrench `fx, fy, fz, tx, ty,
//!   tz` (sensor frame): every tool-compensation method;
//! - `insertion_m` (optional, 0 when absent): seed 001's instrument translation;
//! - `angular_velocity_*`, `linear_acceleration_*`, `angular_acceleration_*` (base frame):
//!   the motion methods (`inertial`, `dnn`);
//! - `tool_force_x..z`, `needle_angle_rad`, `needle_rate_rad_s`, `interaction_force_n`,
//!   `cycle`: seed 002's NARX estimator.

use std::path::PathBuf;

use nalgebra::{Quaternion, UnitQuaternion, Vector3};

use teleop_identify::inertial::{MotionSample, MotionState};
use teleop_identify::ls::StaticSample;
use teleop_identify::narx::{split_cycles, Cycle, N_INPUTS};

use super::data::{DataError, DataTable};

/// Largest accepted `|‖q‖ − 1|` of an orientation row.
pub const QUATERNION_TOLERANCE: f64 = 1e-3;

/// Why rows cannot be turned into samples.
#[derive(Debug, thiserror::Error)]
pub enum SampleError {
    /// A column is missing or the table is otherwise refused.
    #[error(transparent)]
    Data(#[from] DataError),
    /// A row's orientation is not a unit quaternion.
    #[error("{}:{line}: the orientation qw,qx,qy,qz has norm {norm:.4}, not 1", path.display())]
    BadQuaternion {
        /// File named.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// Its norm.
        norm: f64,
    },
}

/// The orientation of every row; `rotate` (the sensor frame in the flange frame) is
/// applied on the right when given, turning flange orientations into sensor orientations.
pub fn orientations(
    t: &DataTable,
    rotate: Option<&UnitQuaternion<f64>>,
) -> Result<Vec<UnitQuaternion<f64>>, SampleError> {
    let [w, x, y, z] = t.columns(["qw", "qx", "qy", "qz"])?;
    (0..t.rows())
        .map(|i| {
            let q = Quaternion::new(w[i], x[i], y[i], z[i]);
            if (q.norm() - 1.0).abs() > QUATERNION_TOLERANCE {
                return Err(SampleError::BadQuaternion {
                    path: t.path().to_path_buf(),
                    line: t.line_of(i),
                    norm: q.norm(),
                });
            }
            let q = UnitQuaternion::from_quaternion(q);
            Ok(rotate.map_or(q, |r| q * r))
        })
        .collect()
}

/// Three columns, named in order x, y, z, as vectors.
pub fn vectors(t: &DataTable, names: [&str; 3]) -> Result<Vec<Vector3<f64>>, SampleError> {
    let [a, b, c] = t.columns(names)?;
    Ok((0..t.rows())
        .map(|i| Vector3::new(a[i], b[i], c[i]))
        .collect())
}

/// The raw force `fx, fy, fz` of every row (N, sensor frame).
pub fn forces(t: &DataTable) -> Result<Vec<Vector3<f64>>, SampleError> {
    vectors(t, ["fx", "fy", "fz"])
}

/// The raw torque `tx, ty, tz` of every row (N·m, sensor frame).
pub fn torques(t: &DataTable) -> Result<Vec<Vector3<f64>>, SampleError> {
    vectors(t, ["tx", "ty", "tz"])
}

/// Every row as a still pose (seed 001): orientation, insertion (0 without the column),
/// force and torque.
pub fn static_samples(
    t: &DataTable,
    rotate: Option<&UnitQuaternion<f64>>,
) -> Result<Vec<StaticSample>, SampleError> {
    let q = orientations(t, rotate)?;
    let (f, tau) = (forces(t)?, torques(t)?);
    let zeros = vec![0.0; t.rows()];
    let s = t.column("insertion_m").unwrap_or(&zeros);
    Ok((0..t.rows())
        .map(|i| StaticSample {
            orientation: q[i],
            insertion_m: s[i],
            force: f[i],
            torque: tau[i],
        })
        .collect())
}

fn motion_vectors(t: &DataTable, prefix: &str) -> Result<Vec<Vector3<f64>>, SampleError> {
    let names = ["x", "y", "z"].map(|a| format!("{prefix}_{a}"));
    vectors(t, [&names[0], &names[1], &names[2]])
}

/// Every row as a motion sample (seed 003): orientation, angular velocity, linear and
/// angular acceleration, force and torque.
pub fn motion_samples(
    t: &DataTable,
    rotate: Option<&UnitQuaternion<f64>>,
) -> Result<Vec<MotionSample>, SampleError> {
    let q = orientations(t, rotate)?;
    let w = motion_vectors(t, "angular_velocity")?;
    let a = motion_vectors(t, "linear_acceleration")?;
    let al = motion_vectors(t, "angular_acceleration")?;
    let (f, tau) = (forces(t)?, torques(t)?);
    Ok((0..t.rows())
        .map(|i| MotionSample {
            state: MotionState {
                orientation: q[i],
                angular_velocity: w[i],
                angular_acceleration: al[i],
                linear_acceleration: a[i],
            },
            force: f[i],
            torque: tau[i],
        })
        .collect())
}

/// The rows as NARX insertion cycles (a new cycle wherever `cycle` changes).
pub fn needle_cycles(t: &DataTable) -> Result<Vec<Cycle>, SampleError> {
    let [fx, fy, fz, th, dth] = t.columns([
        "tool_force_x",
        "tool_force_y",
        "tool_force_z",
        "needle_angle_rad",
        "needle_rate_rad_s",
    ])?;
    let [y, id] = t.columns(["interaction_force_n", "cycle"])?;
    let u: Vec<[f64; N_INPUTS]> = (0..t.rows())
        .map(|i| [fx[i], fy[i], fz[i], th[i], dth[i]])
        .collect();
    Ok(split_cycles(&u, y, id))
}

/// `[x, y, z]` arrays of vectors.
pub fn arrays(v: &[Vector3<f64>]) -> Vec<[f64; 3]> {
    v.iter().map(|v| [v.x, v.y, v.z]).collect()
}

/// `[w, x, y, z]` arrays of orientations.
pub fn quaternion_arrays(q: &[UnitQuaternion<f64>]) -> Vec<[f64; 4]> {
    q.iter().map(|q| [q.w, q.i, q.j, q.k]).collect()
}
