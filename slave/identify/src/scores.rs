//! A trained model's errors in the papers' terms: for a tool model, per-axis RMSE (seed 000
//! eqs. 9–10, Tables 1–3) and Euclidean error statistics (seed 003 Table I) of its
//! predicted load against the measured raw reading; for the NARX estimator, seed 002's
//! RMSE, error mean ± std and regression slope, open and closed loop.

use nalgebra::Vector3;
use serde::Serialize;

use crate::metrics::{self, AxisRmse, EuclideanStats, MetricsError};
use crate::narx::{self, NarxError, NarxMetrics};
use crate::tool_model::ToolLoad;

/// A tool model's errors on one data set (prediction − measured raw reading).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ToolScores {
    /// Per-axis force RMSE (N).
    pub force_rmse: AxisRmse,
    /// Euclidean force error (N).
    pub force: EuclideanStats,
    /// Per-axis torque RMSE (N·m), when the model predicts torque.
    pub torque_rmse: Option<AxisRmse>,
    /// Euclidean torque error (N·m), when the model predicts torque.
    pub torque: Option<EuclideanStats>,
}

/// The NARX estimator's errors on one data set.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct NarxScores {
    /// One step ahead, measured outputs fed back.
    pub open_loop: NarxMetrics,
    /// Simulation, the model's own outputs fed back (how it is used).
    pub closed_loop: NarxMetrics,
}

fn arrays(v: impl Iterator<Item = Vector3<f64>>) -> Vec<[f64; 3]> {
    v.map(Into::into).collect()
}

impl ToolScores {
    /// The errors of the predicted `loads` against the measured `forces` and `torques`
    /// (one of each per sample); the torque figures only when every load has a torque.
    pub fn new(
        loads: &[ToolLoad],
        forces: &[Vector3<f64>],
        torques: &[Vector3<f64>],
    ) -> Result<Self, MetricsError> {
        let pf = arrays(loads.iter().map(|l| l.force));
        let mf = arrays(forces.iter().copied());
        let mut out = ToolScores {
            force_rmse: metrics::axis_rmse(&pf, &mf)?,
            force: metrics::euclidean_stats(&pf, &mf)?,
            torque_rmse: None,
            torque: None,
        };
        if loads.iter().all(|l| l.torque.is_some()) {
            let pt = arrays(loads.iter().filter_map(|l| l.torque));
            let mt = arrays(torques.iter().copied());
            out.torque_rmse = Some(metrics::axis_rmse(&pt, &mt)?);
            out.torque = Some(metrics::euclidean_stats(&pt, &mt)?);
        }
        Ok(out)
    }
}

impl NarxScores {
    /// The errors of the `open`-loop and `closed`-loop predictions against `target`.
    pub fn new(open: &[f64], closed: &[f64], target: &[f64]) -> Result<Self, NarxError> {
        Ok(Self {
            open_loop: narx::evaluate(open, target)?,
            closed_loop: narx::evaluate(closed, target)?,
        })
    }
}

#[cfg(test)]
mod tests;
