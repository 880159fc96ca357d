//! Scoring a trained model on a data table, in the papers' terms (the figures are
//! `teleop_identify::scores`'): per-axis RMSE (seed 000 eqs. 9–10, Tables 1–3), Euclidean
//! error statistics (seed 003 Table I), and for the NARX estimator seed 002's RMSE, error
//! mean ± std and regression slope, open and closed loop; with the time inference took.

use std::time::Instant;

use nalgebra::UnitQuaternion;
use serde::Serialize;
use teleop_identify::force_estimator::ForceEstimatorModel;
use teleop_identify::narx::NarxModel;
use teleop_identify::tool_model::ToolModel;

use super::data::DataTable;
use super::methods::{states, MethodError, Trained};
use super::samples;

pub use teleop_identify::scores::{NarxScores, ToolScores};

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
    model: &Trained,
    t: &DataTable,
    rotate: Option<&UnitQuaternion<f64>>,
) -> Result<Scored, MethodError> {
    match model {
        Trained::Tool(m) => score_tool(m, t, rotate),
        Trained::Estimator(ForceEstimatorModel::Narx(m)) => score_narx(m, t),
    }
}

fn score_tool(
    model: &ToolModel,
    t: &DataTable,
    rotate: Option<&UnitQuaternion<f64>>,
) -> Result<Scored, MethodError> {
    let st = states(t, rotate)?;
    let (f, tau) = (samples::forces(t)?, samples::torques(t)?);
    let insertion = t.column("insertion_m").ok();
    let started = Instant::now();
    let loads: Vec<_> = st
        .iter()
        .enumerate()
        .map(|(i, s)| model.predict_load(s, insertion.map(|c| c[i])))
        .collect();
    let elapsed = started.elapsed().as_secs_f64();
    Ok(Scored {
        scores: Scores::Tool(ToolScores::new(&loads, &f, &tau)?),
        rows: st.len(),
        inference_us_per_sample: 1e6 * elapsed / st.len().max(1) as f64,
    })
}

fn score_narx(m: &NarxModel, t: &DataTable) -> Result<Scored, MethodError> {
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
        scores: Scores::Narx(NarxScores::new(&open, &closed, &target)?),
        rows: target.len(),
        inference_us_per_sample: 1e6 * elapsed / target.len().max(1) as f64,
    })
}
