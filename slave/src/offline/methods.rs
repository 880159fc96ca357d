//! Training each identification method on a data table, with the inputs read the way the
//! method's paper reads them.
//!
//! Orientation: `cf` and `ann` take the flange orientation as seed 000 does (eq. 4 models
//! the installation deviation itself; the network learns it). `ls`, `inertial` and `dnn`
//! take the sensor frame (`R_BS`): the table's quaternion when it is already the sensor's,
//! else the flange's turned by the calibration `R_FS` when one is given, else the flange's
//! (the sensor frame taken as the flange frame).

use nalgebra::{UnitQuaternion, Vector3};

use teleop_identify::force_estimator::ForceEstimatorModel;
use teleop_identify::inertial::{self, InertialConfig, MotionState};
use teleop_identify::tool_model::{CfModel, OrientationFrame, ToolModel};
use teleop_identify::{ann, cf, dnn, ls, metrics, narx, Progress};

use super::data::DataTable;
use super::samples::{self, SampleError};

/// A method of `teleop-slave identify`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Method {
    /// Seed 000 eq. 4 curve fit by Levenberg–Marquardt (force).
    Cf,
    /// Seed 000 eq. 6 one-hidden-layer network by Levenberg–Marquardt (force).
    Ann,
    /// Seed 001 two-step linear least squares, eqs. 16–26 (force and torque, static).
    Ls,
    /// Seed 003's model-based baseline: inertial parameters by least squares (moving).
    Inertial,
    /// Seed 003's 6D network (moving).
    Dnn,
    /// Seed 002's NARX needle-force estimator.
    Narx,
    /// Every method whose columns the training file has.
    All,
}

/// The methods `all` tries, in table order.
pub const EVERY_METHOD: [Method; 6] = [
    Method::Cf,
    Method::Ann,
    Method::Ls,
    Method::Inertial,
    Method::Dnn,
    Method::Narx,
];

impl Method {
    /// The command-line name.
    pub fn name(self) -> &'static str {
        match self {
            Method::Cf => "cf",
            Method::Ann => "ann",
            Method::Ls => "ls",
            Method::Inertial => "inertial",
            Method::Dnn => "dnn",
            Method::Narx => "narx",
            Method::All => "all",
        }
    }

    /// The columns the method reads (besides optional ones).
    pub fn columns(self) -> &'static [&'static str] {
        const WRENCH: &[&str] = &["qw", "qx", "qy", "qz", "fx", "fy", "fz", "tx", "ty", "tz"];
        const FORCE: &[&str] = &["qw", "qx", "qy", "qz", "fx", "fy", "fz"];
        const MOTION: &[&str] = &[
            "qw",
            "qx",
            "qy",
            "qz",
            "angular_velocity_x",
            "angular_velocity_y",
            "angular_velocity_z",
            "linear_acceleration_x",
            "linear_acceleration_y",
            "linear_acceleration_z",
            "angular_acceleration_x",
            "angular_acceleration_y",
            "angular_acceleration_z",
            "fx",
            "fy",
            "fz",
            "tx",
            "ty",
            "tz",
        ];
        const NEEDLE: &[&str] = &[
            "tool_force_x",
            "tool_force_y",
            "tool_force_z",
            "needle_angle_rad",
            "needle_rate_rad_s",
            "interaction_force_n",
            "cycle",
        ];
        match self {
            Method::Cf | Method::Ann => FORCE,
            Method::Ls => WRENCH,
            Method::Inertial | Method::Dnn => MOTION,
            Method::Narx => NEEDLE,
            Method::All => &[],
        }
    }

    /// The first column of [`Method::columns`] the table lacks.
    pub fn missing_column(self, t: &DataTable) -> Option<&'static str> {
        self.columns()
            .iter()
            .copied()
            .find(|c| t.column(c).is_err())
    }
}

/// How a method's inputs are read and its training is set.
#[derive(Debug, Clone, PartialEq)]
pub struct Settings {
    /// The frame of the table's `qw..qz`.
    pub frame: OrientationFrame,
    /// The calibration: the sensor frame in the flange frame.
    pub sensor_in_flange: Option<UnitQuaternion<f64>>,
    /// Gravity in the base frame (m/s²).
    pub gravity_m_s2: [f64; 3],
    /// Hidden units (`ann`, `narx`) or width of each hidden layer (`dnn`); `None`: the
    /// paper's (ann 30, dnn 8, narx 15).
    pub hidden: Option<usize>,
    /// Mass of seed 001's translating instrument (kg), 0 if none.
    pub instrument_mass_kg: f64,
    /// Seed of initial weights and splits.
    pub seed: u64,
    /// Largest number of Levenberg–Marquardt steps (`ann`: [`ANN_MAX_ITERATIONS`];
    /// `narx`: per stage, its default 100); `None`: the default.
    pub max_iterations: Option<usize>,
}

impl Default for Settings {
    fn default() -> Self {
        Self {
            frame: OrientationFrame::Flange,
            sensor_in_flange: None,
            gravity_m_s2: [0.0, 0.0, -9.81],
            hidden: None,
            instrument_mass_kg: 0.0,
            seed: 1,
            max_iterations: None,
        }
    }
}

/// The paper's hidden size of seed 000's network (Table 1's best).
pub const ANN_HIDDEN: usize = 30;
/// Default largest number of Levenberg–Marquardt steps of `ann`.
pub const ANN_MAX_ITERATIONS: usize = 500;

/// Why a method failed on the data (each method's own error).
#[derive(Debug, thiserror::Error)]
pub enum MethodError {
    /// The rows were refused.
    #[error(transparent)]
    Samples(#[from] SampleError),
    /// Eq. 4.
    #[error(transparent)]
    Cf(#[from] cf::CfError),
    /// Eq. 6.
    #[error(transparent)]
    Ann(#[from] ann::AnnError),
    /// Seed 001.
    #[error(transparent)]
    Ls(#[from] ls::LsError),
    /// Seed 003 baseline.
    #[error(transparent)]
    Inertial(#[from] inertial::InertialError),
    /// Seed 003 network.
    #[error(transparent)]
    Dnn(#[from] dnn::DnnError),
    /// Seed 002.
    #[error(transparent)]
    Narx(#[from] narx::NarxError),
    /// The predictions could not be scored.
    #[error(transparent)]
    Metrics(#[from] metrics::MetricsError),
}

impl Settings {
    /// The frame a method's model takes its orientation in, and the rotation applied to the
    /// table's quaternions to get it.
    pub fn input_frame(&self, method: Method) -> (OrientationFrame, Option<UnitQuaternion<f64>>) {
        match (method, self.frame, self.sensor_in_flange) {
            (Method::Cf | Method::Ann, frame, _) => (frame, None),
            (_, OrientationFrame::Flange, Some(r)) => (OrientationFrame::Sensor, Some(r)),
            (_, frame, _) => (frame, None),
        }
    }
}

/// The states of every row in the frame the model takes (zero motion where the table has
/// none).
pub fn states(
    t: &DataTable,
    rotate: Option<&UnitQuaternion<f64>>,
) -> Result<Vec<MotionState>, SampleError> {
    if Method::Inertial.missing_column(t).is_none() {
        return Ok(samples::motion_samples(t, rotate)?
            .into_iter()
            .map(|s| s.state)
            .collect());
    }
    let zero = Vector3::zeros();
    Ok(samples::orientations(t, rotate)?
        .into_iter()
        .map(|orientation| MotionState {
            orientation,
            angular_velocity: zero,
            angular_acceleration: zero,
            linear_acceleration: zero,
        })
        .collect())
}

/// A trained model of any method: a tool-compensation model, or seed 002's force
/// estimator, which is not one and is written to its own kind of file.
#[derive(Debug, Clone, PartialEq)]
pub enum Trained {
    /// `cf`, `ann`, `ls`, `inertial` or `dnn`.
    Tool(ToolModel),
    /// `narx`.
    Estimator(ForceEstimatorModel),
}

impl Trained {
    /// The method's command-line name.
    pub fn method(&self) -> &'static str {
        match self {
            Trained::Tool(m) => m.method(),
            Trained::Estimator(m) => m.method(),
        }
    }
}

/// Trains `method` (not `all`) on the table.
pub fn train(method: Method, t: &DataTable, s: &Settings) -> Result<Trained, MethodError> {
    train_with_progress(method, t, s, &mut |_, _, _| {})
}

/// [`train`], telling `progress(step, most steps, validation loss)` as the iterative
/// methods (`ann`, `dnn`) go.
pub fn train_with_progress(
    method: Method,
    t: &DataTable,
    s: &Settings,
    progress: &mut Progress<'_>,
) -> Result<Trained, MethodError> {
    let (_, rotate) = s.input_frame(method);
    let rotate = rotate.as_ref();
    let tool = match method {
        Method::Cf => fit_cf(t, s)?,
        Method::Ann => fit_ann(t, s, progress)?,
        Method::Ls => fit_ls(t, s, rotate)?,
        Method::Inertial => fit_inertial(t, s, rotate)?,
        Method::Dnn => fit_dnn(t, s, rotate, progress)?,
        Method::Narx => return Ok(Trained::Estimator(fit_narx(t, s)?)),
        Method::All => unreachable!("`all` is expanded by the caller"),
    };
    Ok(Trained::Tool(tool))
}

/// Seed 000's inputs: orientations (flange, `qw..qz`) and forces, as arrays.
type OrientationForces = (Vec<[f64; 4]>, Vec<[f64; 3]>);

/// The table's [`OrientationForces`].
fn orientation_force_arrays(t: &DataTable) -> Result<OrientationForces, MethodError> {
    let q = samples::quaternion_arrays(&samples::orientations(t, None)?);
    Ok((q, samples::arrays(&samples::forces(t)?)))
}

fn fit_cf(t: &DataTable, s: &Settings) -> Result<ToolModel, MethodError> {
    let (q, f) = orientation_force_arrays(t)?;
    let opts = cf::CfOptions {
        gravity_m_s2: s.gravity_m_s2,
        ..cf::CfOptions::default()
    };
    let fit = cf::fit(&q, &f, &opts)?;
    Ok(ToolModel::Cf(CfModel {
        params: fit.params,
        gravity_m_s2: s.gravity_m_s2,
    }))
}

fn fit_ann(
    t: &DataTable,
    s: &Settings,
    progress: &mut Progress<'_>,
) -> Result<ToolModel, MethodError> {
    let (q, f) = orientation_force_arrays(t)?;
    let hidden = s.hidden.unwrap_or(ANN_HIDDEN);
    let steps = s.max_iterations.unwrap_or(ANN_MAX_ITERATIONS);
    let m = ann::fit_with_progress((&q, &f), hidden, s.seed, steps, progress)?;
    Ok(ToolModel::Ann(m))
}

fn fit_ls(
    t: &DataTable,
    s: &Settings,
    rotate: Option<&UnitQuaternion<f64>>,
) -> Result<ToolModel, MethodError> {
    let cfg = ls::LsConfig {
        instrument_mass_kg: s.instrument_mass_kg,
        gravity_norm_m_s2: Vector3::from(s.gravity_m_s2).norm(),
        ..ls::LsConfig::default()
    };
    Ok(ToolModel::Ls(ls::identify(
        &samples::static_samples(t, rotate)?,
        &cfg,
    )?))
}

fn fit_inertial(
    t: &DataTable,
    s: &Settings,
    rotate: Option<&UnitQuaternion<f64>>,
) -> Result<ToolModel, MethodError> {
    let cfg = InertialConfig {
        gravity_base_m_s2: Vector3::from(s.gravity_m_s2),
        ..InertialConfig::default()
    };
    let m = inertial::identify(&samples::motion_samples(t, rotate)?, &cfg)?;
    Ok(ToolModel::Inertial(m))
}

fn fit_dnn(
    t: &DataTable,
    s: &Settings,
    rotate: Option<&UnitQuaternion<f64>>,
    progress: &mut Progress<'_>,
) -> Result<ToolModel, MethodError> {
    let mut cfg = dnn::DnnConfig {
        seed: s.seed,
        ..dnn::DnnConfig::default()
    };
    if let Some(h) = s.hidden {
        cfg.hidden = vec![h; cfg.hidden.len()];
    }
    let samples = samples::motion_samples(t, rotate)?;
    Ok(ToolModel::Dnn(dnn::fit_with_progress(
        &samples, &cfg, progress,
    )?))
}

fn fit_narx(t: &DataTable, s: &Settings) -> Result<ForceEstimatorModel, MethodError> {
    let d = narx::NarxConfig::default();
    let cfg = narx::NarxConfig {
        hidden: s.hidden.unwrap_or(d.hidden),
        seed: s.seed,
        max_iterations: s.max_iterations.unwrap_or(d.max_iterations),
        ..d
    };
    let m = narx::fit(&samples::needle_cycles(t)?, &cfg)?;
    Ok(ForceEstimatorModel::Narx(m))
}
