//! The printed tables of `teleop-slave identify`: one row per method and data part.

use std::fmt::Write as _;

use serde::Serialize;

use teleop_identify::metrics::EuclideanStats;
use teleop_identify::narx::NarxMetrics;

use super::scores::{Scored, Scores, ToolScores};

/// One method's outcome: its scores on the training file and, if given, the testing file.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MethodResult {
    /// The method's name.
    pub method: String,
    /// Training wall-clock time (s).
    pub train_time_s: f64,
    /// Scores on the training file.
    pub train: Scored,
    /// Scores on the testing file.
    pub test: Option<Scored>,
}

fn euclid(s: &Option<EuclideanStats>, scale: f64) -> String {
    match s {
        Some(s) => format!(
            "{:>8.4} ± {:<8.4}{:>8.4}",
            s.mean * scale,
            s.std * scale,
            s.max * scale
        ),
        None => format!("{:^27}", "—"),
    }
}

fn tool_row(r: &MethodResult, part: &str, s: &Scored, t: &ToolScores) -> String {
    let e = &t.force_rmse;
    format!(
        "{:<9}{:<6}{:>7} {:>8.4}{:>8.4}{:>8.4}{:>8.4}{:>8.4} │{} │{} │{:>9.2} {:>8.3}\n",
        r.method,
        part,
        s.rows,
        e.x,
        e.y,
        e.z,
        e.mean,
        e.sum,
        euclid(&Some(t.force), 1.0),
        euclid(&t.torque, 1e3),
        r.train_time_s,
        s.inference_us_per_sample,
    )
}

fn narx_row(r: &MethodResult, part: &str, s: &Scored, lp: &str, m: &NarxMetrics) -> String {
    format!(
        "{:<9}{:<6}{:<8}{:>7} {:>8.4} {:>8.4} ± {:<8.4}{:>7.3}{:>9.4} │{:>9.2} {:>8.3}\n",
        r.method,
        part,
        lp,
        s.rows,
        m.rmse,
        m.error_mean,
        m.error_std,
        m.slope,
        m.intercept,
        r.train_time_s,
        s.inference_us_per_sample,
    )
}

fn parts(r: &MethodResult) -> Vec<(&'static str, &Scored)> {
    let mut v = vec![("train", &r.train)];
    if let Some(t) = &r.test {
        v.push(("test", t));
    }
    v
}

/// The tool-compensation table (seed 000 Tables 1–3 and seed 003 Table I in one), or an
/// empty string when no result is a tool model.
pub fn tool_table(results: &[MethodResult]) -> String {
    let mut out = String::new();
    for r in results {
        for (part, s) in parts(r) {
            if let Scores::Tool(t) = &s.scores {
                out += &tool_row(r, part, s, t);
            }
        }
    }
    if out.is_empty() {
        return out;
    }
    let mut head = String::new();
    let _ = writeln!(
        head,
        "Tool load predicted − raw reading. Force RMSE per axis (N, seed 000 eq. 9), ε̄ (eq. 10) \
         and overall (sum, Tables 2–3); Euclidean error mean ± std and max (seed 003 Table I), \
         force in N, torque in mN·m; training time (s) and inference (µs per sample)."
    );
    let _ = writeln!(
        head,
        "{:<9}{:<6}{:>7} {:>8}{:>8}{:>8}{:>8}{:>8} │{:^27} │{:^27} │{:>9} {:>8}",
        "method",
        "part",
        "rows",
        "εx",
        "εy",
        "εz",
        "ε̄",
        "overall",
        "ΔF (N)",
        "Δτ (mN·m)",
        "train s",
        "µs"
    );
    head + &out
}

/// The NARX table (seed 002: RMSE, error mean ± std, regression slope and intercept), or an
/// empty string when no result is a NARX model.
pub fn narx_table(results: &[MethodResult]) -> String {
    let mut out = String::new();
    for r in results {
        for (part, s) in parts(r) {
            if let Scores::Narx(n) = &s.scores {
                out += &narx_row(r, part, s, "open", &n.open_loop);
                out += &narx_row(r, part, s, "closed", &n.closed_loop);
            }
        }
    }
    if out.is_empty() {
        return out;
    }
    let head = format!(
        "Needle–tissue force estimate − target (N), open loop (measured outputs fed back) and \
         closed loop (its own, as used); seed 002 reports 0.15 N RMSE, slope 0.95.\n\
         {:<9}{:<6}{:<8}{:>7} {:>8} {:>8} ± {:<8}{:>7}{:>9} │{:>9} {:>8}\n",
        "method", "part", "loop", "rows", "RMSE", "mean", "std", "slope", "offset", "train s", "µs"
    );
    head + &out
}
