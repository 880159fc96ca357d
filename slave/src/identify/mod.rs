//! Tool identification: the methods of the seed papers that turn raw force/torque sensor
//! readings into the tool's parameters (or a model of its load), so that the slave can
//! subtract the tool and keep only the interaction wrench.
//!
//! - [`lm`]: a Levenberg–Marquardt solver with adaptive damping (seed 000 §III-B).
//! - [`cf`]: seed 000 eq. 4 curve fitting.
//! - [`mlp`]: a one-hidden-layer network with normalisation and its weight Jacobian.
//! - [`ann`]: seed 000 eq. 6: Euler angles → force by that network, trained by LM with
//!   early stopping after 6 validation failures.
//! - [`dnn`]: seed 003's 6D compensation network (three fully connected layers of 8),
//!   trained by Adam with early stopping.
//! - [`narx`]: seed 002's NARX force estimator (open-loop training, then closed-loop training by real-time recurrent learning; closed-loop use, streaming by `NarxEstimator`).
//! - [`pairs`]: the input checks the orientation → force methods share.
//! - [`metrics`]: per-axis RMSE (seed 000 eqs. 9–10) and Euclidean error statistics (seed
//!   003 Table I).
//! - [`ls`]: seed 001's two-step linear least squares (eqs. 16–26) and full-wrench
//!   compensation (eq. 15).
//! - [`linear`]: column-normalised linear least squares that reports what the data leave
//!   undetermined.
//! - [`inertial`]: seed 003's model-based baseline: inertial parameters and offsets by linear
//!   least squares on motion data.

pub mod ann;
pub mod cf;
pub mod dnn;
pub mod inertial;
pub mod linear;
pub mod lm;
pub mod ls;
pub mod metrics;
pub mod mlp;
pub mod narx;
pub mod pairs;
