//! `teleop-slave identify --method ann --sweep`: seed 000 Table 1, the mean RMSE ε̄ (eq. 10)
//! of eq. 6 networks with more and more hidden units, on the training and the testing data:
//! too few units under-fit both, too many fit the training data better and the testing
//! data worse.

use indicatif::{ProgressBar, ProgressStyle};
use serde::Serialize;
use teleop_identify::ann::AnnModel;
use teleop_identify::tool_model::{ModelFile, ToolModel};

use super::data::DataTable;
use super::files::{saved, write_json, WRITTEN_BY};
use super::identify_cmd::{train_and_score, IdentifyArgs, IdentifyError};
use super::methods::{Method, Settings, Trained};
use super::scores::Scores;

/// Table 1's hidden sizes.
pub const TABLE1_NEURONS: [usize; 9] = [2, 4, 8, 10, 15, 20, 30, 40, 50];

/// Seed 000's Table 1 (training 41729 samples, testing 32047): hidden units, training ε̄,
/// testing ε̄ (N).
pub const TABLE1: [(usize, f64, f64); 9] = [
    (2, 0.4412, 0.4248),
    (4, 0.3413, 0.3758),
    (8, 0.0732, 0.1065),
    (10, 0.0707, 0.1042),
    (15, 0.0698, 0.1035),
    (20, 0.0695, 0.1039),
    (30, 0.0693, 0.1030),
    (40, 0.0692, 0.1116),
    (50, 0.0691, 0.1118),
];

/// One row of the sweep.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SweepRow {
    /// Hidden units.
    pub hidden: usize,
    /// Training ε̄ (N).
    pub train_mean_rmse: f64,
    /// Testing ε̄ (N), when a testing file was given.
    pub test_mean_rmse: Option<f64>,
    /// Levenberg–Marquardt steps taken.
    pub iterations: usize,
    /// Training time (s).
    pub train_time_s: f64,
}

fn mean_rmse(s: &Scores) -> f64 {
    match s {
        Scores::Tool(t) => t.force_rmse.mean,
        Scores::Narx(n) => n.closed_loop.rmse,
    }
}

fn one(
    hidden: usize,
    s: &Settings,
    train: &DataTable,
    test: Option<&DataTable>,
) -> Result<(SweepRow, AnnModel), IdentifyError> {
    let settings = Settings {
        hidden: Some(hidden),
        ..s.clone()
    };
    let data = (train, test);
    let (model, r) = train_and_score(Method::Ann, data, &settings, &mut |_, _, _| {})?;
    let Trained::Tool(ToolModel::Ann(model)) = model else {
        unreachable!("`ann` trains an eq. 6 network, not {}", model.method())
    };
    let row = SweepRow {
        hidden,
        train_mean_rmse: mean_rmse(&r.train.scores),
        test_mean_rmse: r.test.map(|t| mean_rmse(&t.scores)),
        iterations: model.report.iterations,
        train_time_s: r.train_time_s,
    };
    Ok((row, model))
}

/// The printed table, beside the paper's.
pub fn render(rows: &[SweepRow], train_rows: usize, test_rows: Option<usize>) -> String {
    let mut out = format!(
        "Seed 000 Table 1: ε̄ (N) of eq. 6 networks, training on {train_rows} rows{}; the \
         paper's figures beside (41729 / 32047 samples)\n\
         {:>7} {:>11} {:>11} {:>7} {:>9} │ {:>11} {:>11}\n",
        test_rows.map_or(String::new(), |n| format!(", testing on {n}")),
        "hidden",
        "train ε̄",
        "test ε̄",
        "steps",
        "train s",
        "paper train",
        "paper test",
    );
    for r in rows {
        let paper = TABLE1.iter().find(|p| p.0 == r.hidden);
        let cell = |v: Option<f64>| v.map_or(format!("{:>11}", "—"), |v| format!("{v:>11.4}"));
        out += &format!(
            "{:>7} {:>11.4} {} {:>7} {:>9.1} │ {} {}\n",
            r.hidden,
            r.train_mean_rmse,
            cell(r.test_mean_rmse),
            r.iterations,
            r.train_time_s,
            cell(paper.map(|p| p.1)),
            cell(paper.map(|p| p.2)),
        );
    }
    out
}

/// The hidden sizes to sweep: `--neurons`, or Table 1's.
fn neurons(a: &IdentifyArgs) -> Result<Vec<usize>, IdentifyError> {
    if a.method != Method::Ann {
        return Err(IdentifyError::Usage(format!(
            "--sweep reproduces seed 000 Table 1 and needs --method ann, not {}",
            a.method.name()
        )));
    }
    let neurons = a.neurons.clone().unwrap_or(TABLE1_NEURONS.to_vec());
    if neurons.is_empty() || neurons.contains(&0) {
        return Err(IdentifyError::Usage(
            "--neurons needs hidden sizes of at least 1".into(),
        ));
    }
    Ok(neurons)
}

/// Trains a network of each size, with a progress bar; returns the rows and the network
/// of lowest testing ε̄ (training ε̄ without a testing file).
fn sweep(
    neurons: &[usize],
    s: &Settings,
    train: &DataTable,
    test: Option<&DataTable>,
) -> Result<(Vec<SweepRow>, Option<AnnModel>), IdentifyError> {
    let bar = ProgressBar::new(neurons.len() as u64);
    if let Ok(style) =
        ProgressStyle::with_template("{bar:30} {pos}/{len} networks {msg} [{elapsed}]")
    {
        bar.set_style(style);
    }
    let mut rows: Vec<SweepRow> = Vec::new();
    let mut best: Option<(f64, AnnModel)> = None;
    for &h in neurons {
        bar.set_message(format!("training {h} hidden units"));
        let (row, model) = one(h, s, train, test)?;
        let key = row.test_mean_rmse.unwrap_or(row.train_mean_rmse);
        if best.as_ref().is_none_or(|(b, _)| key < *b) {
            best = Some((key, model));
        }
        rows.push(row);
        bar.inc(1);
    }
    bar.finish_and_clear();
    Ok((rows, best.map(|(_, m)| m)))
}

/// Runs the sweep of `--sweep` (only `ann` sweeps).
pub fn run(
    a: &IdentifyArgs,
    s: &Settings,
    train: &DataTable,
    test: Option<&DataTable>,
) -> Result<Vec<SweepRow>, IdentifyError> {
    let (rows, best) = sweep(&neurons(a)?, s, train, test)?;
    print!("{}", render(&rows, train.rows(), test.map(DataTable::rows)));
    if let (Some(out), Some(model)) = (&a.out, best) {
        println!(
            "keeping the network of {} hidden units",
            model.net.shape().hidden
        );
        let mut file = ModelFile::new(ToolModel::Ann(model), train.path(), train.rows());
        file.written_by = WRITTEN_BY.into();
        saved(file.save(out), out)?;
    }
    if let Some(p) = &a.report_json {
        write_json(p, &rows)?;
    }
    Ok(rows)
}
