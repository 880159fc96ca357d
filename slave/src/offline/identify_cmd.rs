//! `teleop-slave identify`: trains a method (or every applicable one) on a training CSV,
//! scores it on the training and testing CSVs, prints the papers' tables and writes each
//! model as a versioned JSON file.

use std::path::{Path, PathBuf};
use std::time::Instant;

use nalgebra::UnitQuaternion;
use teleop_identify::force_estimator::ForceEstimatorFile;
use teleop_identify::model_file::ModelFileError;
use teleop_identify::tool_model::{ModelFile, OrientationFrame};
use teleop_identify::Progress;

use super::calibrate_cmd::{self, CalibrateError};
use super::data::{DataError, DataTable};
use super::files::{saved, write_json, WRITTEN_BY};
use super::methods::{self, Method, MethodError, Settings, Trained, EVERY_METHOD};
use super::progress::with_progress;
use super::scores;
use super::sweep;
use super::table::{self, MethodResult};

/// What the `qw..qz` columns of the data are.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum FrameArg {
    /// The data set's JSON beside the CSV decides (`static-poses` gives the sensor frame,
    /// every other kind the flange's); without it, the flange.
    Auto,
    /// The robot flange in the base frame.
    Flange,
    /// The sensor frame in the base frame.
    Sensor,
}

/// The options of `teleop-slave identify`.
#[derive(Debug, Clone, clap::Args)]
pub struct IdentifyArgs {
    /// The method; `all` runs every method whose columns the training file has.
    #[arg(long, value_enum)]
    pub method: Method,
    /// Training data (CSV, the columns of `teleop-sim dataset`).
    #[arg(long, value_name = "FILE.csv")]
    pub train: PathBuf,
    /// Testing data, scored but never trained on.
    #[arg(long, value_name = "FILE.csv")]
    pub test: Option<PathBuf>,
    /// Where to write the model; with `--method all`, one file per method, named
    /// `MODEL.<method>.json`; with `--sweep`, the network of lowest testing ε̄ (training ε̄
    /// without a testing file).
    #[arg(long, value_name = "MODEL.json", required_unless_present = "sweep")]
    pub out: Option<PathBuf>,
    /// Hidden units (ann: 30, narx: 15) or width of each of dnn's three layers (8).
    #[arg(long, value_name = "N")]
    pub hidden: Option<usize>,
    /// Seed 000 Table 1: train `ann` with 2, 4, 8, 10, 15, 20, 30, 40 and 50 hidden units
    /// (or `--neurons`) and print the training and testing ε̄ of each.
    #[arg(long)]
    pub sweep: bool,
    /// The hidden sizes of `--sweep`, comma-separated.
    #[arg(long, value_delimiter = ',', value_name = "N,N,…")]
    pub neurons: Option<Vec<usize>>,
    /// Train on at most this many rows, taken evenly over the training file.
    #[arg(long, value_name = "N")]
    pub max_rows: Option<usize>,
    /// A calibration from `teleop-slave calibrate`: flange orientations are turned into
    /// sensor orientations for ls, inertial and dnn.
    #[arg(long, value_name = "CALIB.json")]
    pub calibration: Option<PathBuf>,
    /// What the data's `qw..qz` columns are.
    #[arg(long, value_enum, default_value = "auto")]
    pub orientation: FrameArg,
    /// Mass of seed 001's translating instrument (kg), for its eqs. 22–25.
    #[arg(long, default_value_t = 0.0, value_name = "KG")]
    pub instrument_mass: f64,
    /// Seed of the networks' initial weights and splits.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Largest number of Levenberg–Marquardt steps (ann: 500; narx: 100 per stage).
    #[arg(long, value_name = "N")]
    pub max_iterations: Option<usize>,
    /// Also write every figure printed as JSON.
    #[arg(long, value_name = "REPORT.json")]
    pub report_json: Option<PathBuf>,
}

/// Why `identify` failed.
#[derive(Debug, thiserror::Error)]
pub enum IdentifyError {
    /// A data file was refused.
    #[error(transparent)]
    Data(#[from] DataError),
    /// The calibration file was refused.
    #[error(transparent)]
    Calibration(#[from] CalibrateError),
    /// A method failed on the data.
    #[error("{method} on {}: {reason}{hint}", path.display())]
    Method {
        /// The method.
        method: &'static str,
        /// What may have caused it, or empty.
        hint: &'static str,
        /// The file it was trained on or scored on.
        path: PathBuf,
        /// Why.
        reason: Box<MethodError>,
    },
    /// The training file lacks a column the method reads.
    #[error("{method} cannot run on {}: it has no `{column}` column (the method reads: {needs})", path.display())]
    NotApplicable {
        /// The method.
        method: &'static str,
        /// The file.
        path: PathBuf,
        /// The first missing column.
        column: &'static str,
        /// Every column the method reads.
        needs: String,
    },
    /// `all` found no method that could run on the file.
    #[error("no method could run on {}", path.display())]
    NothingApplicable {
        /// The file.
        path: PathBuf,
    },
    /// An option is wrong.
    #[error("{0}")]
    Usage(String),
    /// A model or report file could not be written.
    #[error(transparent)]
    Write(#[from] ModelFileError),
}

/// Said when a sensor-frame method fails on flange orientations without a calibration.
const FLANGE_HINT: &str = " (the orientation columns are the flange's and no --calibration \
    was given, so the sensor frame was taken as the flange frame)";

/// The frame of the table's orientation columns.
fn frame(arg: FrameArg, path: &Path) -> OrientationFrame {
    match arg {
        FrameArg::Flange => OrientationFrame::Flange,
        FrameArg::Sensor => OrientationFrame::Sensor,
        FrameArg::Auto => {
            let kind = std::fs::read_to_string(path.with_extension("json"))
                .ok()
                .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
                .and_then(|v| v.get("kind").and_then(|k| k.as_str()).map(String::from));
            match kind.as_deref() {
                Some("static-poses") => OrientationFrame::Sensor,
                _ => OrientationFrame::Flange,
            }
        }
    }
}

fn settings(a: &IdentifyArgs) -> Result<Settings, IdentifyError> {
    if a.hidden == Some(0) {
        return Err(IdentifyError::Usage("--hidden must be at least 1".into()));
    }
    if a.max_iterations == Some(0) {
        return Err(IdentifyError::Usage(
            "--max-iterations must be at least 1".into(),
        ));
    }
    if a.max_rows == Some(0) {
        return Err(IdentifyError::Usage("--max-rows must be at least 1".into()));
    }
    if !(a.instrument_mass.is_finite() && a.instrument_mass >= 0.0) {
        return Err(IdentifyError::Usage(format!(
            "--instrument-mass must be a mass in kg (≥ 0), got {}",
            a.instrument_mass
        )));
    }
    let sensor_in_flange = match &a.calibration {
        Some(p) => Some(calibrate_cmd::load_rotation(p)?),
        None => None,
    };
    Ok(Settings {
        frame: frame(a.orientation, &a.train),
        sensor_in_flange,
        hidden: a.hidden,
        instrument_mass_kg: a.instrument_mass,
        seed: a.seed,
        max_iterations: a.max_iterations,
        ..Settings::default()
    })
}

/// The methods to run: the one asked for (checked against the columns), or every one
/// `all` can run, with the skipped ones and why.
fn plan(method: Method, t: &DataTable) -> Result<(Vec<Method>, Vec<String>), IdentifyError> {
    let not_applicable = |m: Method, column| IdentifyError::NotApplicable {
        method: m.name(),
        path: t.path().to_path_buf(),
        column,
        needs: m.columns().join(", "),
    };
    if method != Method::All {
        return match method.missing_column(t) {
            Some(c) => Err(not_applicable(method, c)),
            None => Ok((vec![method], Vec::new())),
        };
    }
    let (mut run, mut skipped) = (Vec::new(), Vec::new());
    for m in EVERY_METHOD {
        match m.missing_column(t) {
            Some(c) => skipped.push(format!("{} (no `{c}` column)", m.name())),
            None => run.push(m),
        }
    }
    if run.is_empty() {
        return Err(IdentifyError::NothingApplicable {
            path: t.path().to_path_buf(),
        });
    }
    Ok((run, skipped))
}

/// The model path of `method` under `--out`.
pub fn model_path(out: &Path, method: Method, all: bool) -> PathBuf {
    if !all {
        return out.to_path_buf();
    }
    let stem = out
        .file_stem()
        .map_or("model".into(), |s| s.to_string_lossy());
    out.with_file_name(format!("{stem}.{}.json", method.name()))
}

/// Trains `m` on the training table, reporting each step to `progress`, and scores it on
/// both tables.
pub fn train_and_score(
    m: Method,
    (train, test): (&DataTable, Option<&DataTable>),
    s: &Settings,
    progress: &mut Progress<'_>,
) -> Result<(Trained, MethodResult), IdentifyError> {
    let hint = match (m, s.frame, s.sensor_in_flange) {
        (Method::Ls | Method::Inertial | Method::Dnn, OrientationFrame::Flange, None) => {
            FLANGE_HINT
        }
        _ => "",
    };
    let failed = |path: &Path| {
        let path = path.to_path_buf();
        move |reason| IdentifyError::Method {
            method: m.name(),
            hint,
            path,
            reason: Box::new(reason),
        }
    };
    let started = Instant::now();
    let model = methods::train_with_progress(m, train, s, progress);
    let took = started.elapsed();
    let model = model.map_err(failed(train.path()))?;
    let rotate = s.input_frame(m).1;
    let rotate = rotate.as_ref();
    let train_scores = scores::score(&model, train, rotate).map_err(failed(train.path()))?;
    let test_scores = match test {
        Some(t) => Some(scores::score(&model, t, rotate).map_err(failed(t.path()))?),
        None => None,
    };
    let result = MethodResult {
        method: m.name().into(),
        train_time_s: took.as_secs_f64(),
        train: train_scores,
        test: test_scores,
    };
    Ok((model, result))
}

/// Trains and scores `m` with a progress bar and writes its model file to `out`.
fn run_method(
    m: Method,
    data: (&DataTable, Option<&DataTable>),
    s: &Settings,
    out: &Path,
) -> Result<MethodResult, IdentifyError> {
    let msg = format!("training {} on {} rows", m.name(), data.0.rows());
    let (model, result) = with_progress(msg, |p| train_and_score(m, data, s, p))?;
    let (trained_on, rows) = (data.0.path(), data.0.rows());
    match model {
        Trained::Tool(model) => {
            let (frame, rotate) = s.input_frame(m);
            let mut file = ModelFile::new(model, trained_on, rows);
            file.written_by = WRITTEN_BY.into();
            file.orientation = frame;
            file.sensor_in_flange = rotate.as_ref().map(quat_array);
            saved(file.save(out), out)?;
        }
        Trained::Estimator(model) => {
            let mut file = ForceEstimatorFile::new(model, trained_on, rows);
            file.written_by = WRITTEN_BY.into();
            saved(file.save(out), out)?;
        }
    }
    Ok(result)
}

fn quat_array(q: &UnitQuaternion<f64>) -> [f64; 4] {
    [q.w, q.i, q.j, q.k]
}

/// The first line printed: the rows, the frame of the orientation columns, the testing
/// file.
fn describe(a: &IdentifyArgs, s: &Settings, train: &DataTable, test: Option<&DataTable>) -> String {
    let frame = match s.frame {
        OrientationFrame::Flange => "flange",
        OrientationFrame::Sensor => "sensor",
    };
    let calibrated = if s.sensor_in_flange.is_some() {
        ", calibration applied"
    } else {
        ""
    };
    let orientation = match train.column("qw") {
        Ok(_) => format!(" (orientation columns: {frame} frame{calibrated})"),
        Err(_) => String::new(),
    };
    let testing = test.map_or(String::new(), |t| {
        format!("; testing on {} rows from {}", t.rows(), t.path().display())
    });
    format!(
        "{} rows from {}{orientation}{testing}",
        train.rows(),
        a.train.display()
    )
}

/// Runs every method of the plan, writing each model file; `all` runs what it can and
/// says what it could not.
fn run_plan(
    plan: Vec<Method>,
    a: &IdentifyArgs,
    s: &Settings,
    data: (&DataTable, Option<&DataTable>),
) -> Result<Vec<MethodResult>, IdentifyError> {
    let all = a.method == Method::All;
    let out = a
        .out
        .as_deref()
        .ok_or_else(|| IdentifyError::Usage("--out MODEL.json is needed".into()))?;
    let mut results = Vec::new();
    for m in plan {
        match run_method(m, data, s, &model_path(out, m, all)) {
            Ok(r) => results.push(r),
            Err(IdentifyError::Method {
                method,
                reason,
                hint,
                ..
            }) if all => {
                println!("not run: {method}: {reason}{hint}");
            }
            Err(e) => return Err(e),
        }
    }
    if results.is_empty() {
        return Err(IdentifyError::NothingApplicable {
            path: a.train.clone(),
        });
    }
    Ok(results)
}

/// Runs the whole command; returns what it printed the tables of.
pub fn run(a: &IdentifyArgs) -> Result<Vec<MethodResult>, IdentifyError> {
    let s = settings(a)?;
    let mut train = DataTable::load(&a.train)?;
    if let Some(n) = a.max_rows {
        train = train.thinned(n);
    }
    let test = a.test.as_deref().map(DataTable::load).transpose()?;
    if a.sweep {
        return sweep::run(a, &s, &train, test.as_ref()).map(|_| Vec::new());
    }
    let (plan, skipped) = plan(a.method, &train)?;
    println!("{}", describe(a, &s, &train, test.as_ref()));
    if !skipped.is_empty() {
        println!("skipped: {}", skipped.join(", "));
    }
    let results = run_plan(plan, a, &s, (&train, test.as_ref()))?;
    print!("{}", table::tool_table(&results));
    print!("{}", table::narx_table(&results));
    if let Some(p) = &a.report_json {
        write_json(p, &results)?;
    }
    Ok(results)
}
