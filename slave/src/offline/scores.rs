//! Scoring a trained model on a data table, in the papers' terms: per-axis RMSE (seed 000
//! eqs. 9–10, Tables 1–3), Euclidean error statistics (seed 003 Table I), and for the NARX
//! estimator seed 002's RMSE, error mean ± std and regression slope, open and closed loop.

use std::time::Instant;

use nalgebra::UnitQuaternion;
use serde::Serialize;

use super::data::DataTable;
use super::methods::{states, MethodError};
use super::samples;
use crate::identify::metrics::{self, AxisRmse, EuclideanStats};
use crate::identify::narx::{self, NarxMetrics};
use crate::tool_model::ToolModel;

/// A tool model's errors on one table (prediction − measured raw reading).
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

/// The NARX estimator's errors on one table.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct NarxScores {
    /// One step ahead, measured outputs fed back.
    pub open_loop: NarxMetrics,
    /// Simulation, the model's own outputs fed back (how it is used).
    pub closed_loop: NarxMetrics,
}

/// The scores of a model on one table.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(untagged)]
pub enum Scores {
    /// A tool compensation model.
    Tool(ToolScores),
    /// The NARX estimator.
    Narx(NarxScores),
}

/// Scores with the time inference took.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Scored {
    /// The errors.
    pub scores: Scores,
    /// Rows scored.
    pub rows: usize,
    /// Wall-clock inference time per sample, over every row of the table (µs).
    pub inference_us_per_sample: f64,
}

/// Scores `model` on `t`, reading orientations turned by `rotate` (as it was trained).
pub fn score(
    model: &ToolModel,
    t: &DataTable,
    rotate: Option<&UnitQuaternion<f64>>,
) -> Result<Scored, MethodError> {
    if let ToolModel::Narx(m) = model {
        return score_narx(m, t);
    }
    let st = states(t, rotate)?;
    let (f, tau) = (samples::forces(t)?, samples::torques(t)?);
    let insertion = t.column("insertion_m").ok();
    let started = Instant::now();
    let loads: Vec<_> = st
        .iter()
        .enumerate()
        .map(|(i, s)| {
            let at = insertion.map(|c| c[i]);
            model
                .predict_load(s, at)
                .expect("a tool model predicts a load")
        })
        .collect();
    let elapsed = started.elapsed().as_secs_f64();
    let pf: Vec<[f64; 3]> = loads.iter().map(|l| l.force.into()).collect();
    let mf = samples::arrays(&f);
    let mut out = ToolScores {
        force_rmse: metrics::axis_rmse(&pf, &mf)?,
        force: metrics::euclidean_stats(&pf, &mf)?,
        torque_rmse: None,
        torque: None,
    };
    if loads.iter().all(|l| l.torque.is_some()) {
        let pt: Vec<[f64; 3]> = loads
            .iter()
            .filter_map(|l| l.torque)
            .map(Into::into)
            .collect();
        let mt = samples::arrays(&tau);
        out.torque_rmse = Some(metrics::axis_rmse(&pt, &mt)?);
        out.torque = Some(metrics::euclidean_stats(&pt, &mt)?);
    }
    Ok(Scored {
        scores: Scores::Tool(out),
        rows: st.len(),
        inference_us_per_sample: 1e6 * elapsed / st.len().max(1) as f64,
    })
}

fn score_narx(m: &narx::NarxModel, t: &DataTable) -> Result<Scored, MethodError> {
    let cycles = samples::needle_cycles(t)?;
    let (mut open, mut closed, mut target) = (Vec::new(), Vec::new(), Vec::new());
    let started = Instant::now();
    for c in &cycles {
        closed.extend(m.predict_closed_loop(c)?);
    }
    let elapsed = started.elapsed().as_secs_f64();
    for c in &cycles {
        open.extend(m.predict_open_loop(c)?);
        target.extend_from_slice(&c.outputs);
    }
    Ok(Scored {
        scores: Scores::Narx(NarxScores {
            open_loop: narx::evaluate(&open, &target)?,
            closed_loop: narx::evaluate(&closed, &target)?,
        }),
        rows: target.len(),
        inference_us_per_sample: 1e6 * elapsed / target.len().max(1) as f64,
    })
}
