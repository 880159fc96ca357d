//! A site process around the loop: stop signals, the Zenoh session, the printer of the
//! report lines (on the main thread, never the loop's), the summary and its JSON.
//!
//! SIGINT (Ctrl-C), SIGTERM (`docker stop`, systemd) and SIGHUP all stop the loop the
//! same way its duration does: the site finishes, prints and writes its summary, closes
//! its link, and the process exits with status 0. The handler is installed once per
//! process, before the session opens, so a signal that arrives while Zenoh starts stops
//! the run as soon as its loop begins.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use super::{run_until_stopped, Delivered, LoopEnd, LoopOptions, Tickable};
use crate::report::{ReportPrinter, SiteReport, SiteSummary};
use crate::time::{Clock, RealClock};

/// A site that can end its run: final summary, link closed.
pub trait Finish {
    /// Closes the link and returns the end-of-run summary at `now_ns`.
    fn finish(&mut self, now_ns: u64) -> SiteSummary;
}

/// Why a site process stopped with an error.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// A command-line option is out of range.
    #[error(transparent)]
    Args(#[from] crate::cli::ArgError),
    /// The configuration (file or command-line override) was refused.
    #[error(transparent)]
    Config(#[from] crate::error::ConfigError),
    /// The Zenoh session could not be started.
    #[error(transparent)]
    Transport(#[from] crate::error::TransportError),
    /// The SIGINT/SIGTERM handler could not be installed.
    #[error("installing the SIGINT/SIGTERM handler: {source}")]
    Signals {
        /// Underlying error.
        #[source]
        source: ctrlc::Error,
    },
    /// The loop thread could not start.
    #[error("starting the control loop thread {thread:?}: {source}")]
    LoopSpawn {
        /// Name of the thread.
        thread: String,
        /// Underlying error.
        #[source]
        source: std::io::Error,
    },
    /// The loop thread panicked.
    #[error("the control loop thread {thread:?} panicked")]
    LoopPanicked {
        /// Name of the thread.
        thread: String,
    },
    /// The summary file could not be written.
    #[error("writing {}: {source}", path.display())]
    Summary {
        /// File named.
        path: PathBuf,
        /// Underlying error.
        #[source]
        source: std::io::Error,
    },
}

/// The process's stop flag, set by SIGINT, SIGTERM or SIGHUP. The handler is installed
/// on the first call; later calls return the same flag.
pub fn stop_on_signals() -> Result<Arc<AtomicBool>, RunError> {
    static FLAG: Mutex<Option<Arc<AtomicBool>>> = Mutex::new(None);
    let mut slot = FLAG.lock().unwrap_or_else(|e| e.into_inner());
    if let Some(flag) = slot.as_ref() {
        return Ok(flag.clone());
    }
    let flag = Arc::new(AtomicBool::new(false));
    let set = flag.clone();
    match ctrlc::set_handler(move || set.store(true, Ordering::SeqCst)) {
        Ok(()) => {}
        // Someone else in this process (an embedding program) owns the signals: the loop
        // then stops on its duration or on that program's flag only.
        Err(ctrlc::Error::MultipleHandlers) => {}
        Err(source) => return Err(RunError::Signals { source }),
    }
    *slot = Some(flag.clone());
    Ok(flag)
}

/// What a site process has once its link is up, before its loop starts.
pub struct Started {
    /// The site's Zenoh link.
    pub link: crate::transport::zenoh_link::ZenohLink,
    /// The real clock the link stamps arrivals with.
    pub clock: Arc<RealClock>,
    /// How to drive the loop.
    pub opts: LoopOptions,
}

/// Installs the stop signals, applies the command-line overrides, opens the site's Zenoh
/// session and prints where it listens, connects, publishes and subscribes.
pub fn start_site(
    site: crate::msg::Site,
    args: &crate::cli::RunArgs,
    zenoh: &mut crate::config::ZenohSection,
    keys: &crate::config::KeyPlan,
    rates: &crate::config::LoopSection,
) -> Result<Started, RunError> {
    stop_on_signals()?;
    let duration = args.duration()?;
    zenoh.apply_overrides(&args.listen, &args.connect)?;
    let keys = keys.resolve(site);
    let clock = Arc::new(RealClock::new());
    let link = crate::transport::zenoh_link::ZenohLink::open(zenoh, &keys, site, clock.clone())?;
    say(&format!(
        "teleop-{site}: {} mode, listen {:?}, connect {:?}, {} Hz\n{}",
        zenoh.mode.as_str(),
        zenoh.listen,
        zenoh.connect,
        rates.rate_hz,
        keys.describe()
    ));
    let opts = LoopOptions {
        rate_hz: rates.rate_hz,
        duration,
        report_every: Duration::from_secs_f64(rates.report_interval_s),
        thread_name: format!("{site}-loop"),
    };
    Ok(Started { link, clock, opts })
}

/// Prints a line on standard output; a closed or failing standard output is ignored (a
/// site keeps controlling whether or not anyone reads it).
fn say(text: &str) {
    let _ = writeln!(std::io::stdout().lock(), "{text}");
}

/// Runs a site process to its end: the loop until its duration ends or a stop signal
/// arrives, with the report lines printed on this thread; then the printed summary (and
/// its JSON when `summary_json` is given) and the link closed.
pub fn run_process<T: Tickable<Report = SiteReport> + Finish>(
    site: T,
    clock: Arc<RealClock>,
    opts: LoopOptions,
    summary_json: Option<&Path>,
) -> Result<SiteSummary, RunError> {
    let mut printer = ReportPrinter::default();
    let print = |d: Delivered<SiteReport>| say(&printer.text(&d.report, d.dropped));
    let (mut site, end) = run_until_stopped(site, clock.clone(), opts, print)?;
    say(&end_line(&end));
    let summary = site.finish(clock.now_ns());
    let _ = write!(std::io::stdout().lock(), "{}", summary.to_text());
    if let Some(path) = summary_json {
        write_json(path, &summary).map_err(|source| RunError::Summary {
            path: path.to_path_buf(),
            source,
        })?;
    }
    Ok(summary)
}

/// The line printed when the loop has stopped.
fn end_line(end: &LoopEnd) -> String {
    format!(
        "loop stopped after {} ticks ({} deadlines skipped, {} report lines dropped)",
        end.ticks, end.skipped, end.reports_dropped
    )
}

/// Writes any serialisable value (a site's summary, a model, a calibration, a report) as
/// pretty JSON, creating the parent folder, and prints where it wrote it.
pub fn write_json<S: serde::Serialize>(path: &Path, value: &S) -> std::io::Result<()> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)?;
    }
    let text = serde_json::to_string_pretty(value).map_err(std::io::Error::other)?;
    std::fs::write(path, text + "\n")?;
    say(&format!("wrote {}", path.display()));
    Ok(())
}
