//! The real-time driver: a fixed-rate loop on its own thread that calls a site's `tick` at
//! absolute deadlines `start + k · period` (no drift), and stops on a flag or after a
//! duration. This is the only place that sleeps.
//!
//! Contract:
//! - Each tick starts at or after its deadline. A tick that starts more than
//!   `MAX_CATCH_UP` periods late skips the deadlines it missed (whole periods), so an
//!   overload never runs ticks back to back; otherwise every deadline gets its tick.
//! - Once per report interval the loop asks the site for a report (`Tickable::report`,
//!   read-only, plain `Copy` data) and offers it to a bounded queue with `try_send`. It
//!   never formats, prints or waits: when the printer lags, the report is dropped and
//!   counted. The printer runs on the thread that calls [`Running::drain`] (the main
//!   thread of a site process).
//! - [`run_process`] stops the loop on SIGINT, SIGTERM or SIGHUP like at the end of its
//!   duration: summary printed and written, link closed, exit status 0.

mod process;

pub use process::{
    run_process, start_site, stop_on_signals, write_json, Finish, RunError, Started,
};

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, SyncSender, TrySendError};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::Duration;

use crate::time::{Clock, RealClock};

/// Something the loop drives.
pub trait Tickable: Send + 'static {
    /// What the site reports once per report interval: plain data the loop copies to the
    /// printer's thread.
    type Report: Copy + Send + 'static;
    /// One control period, started at `now_ns` for the deadline `deadline_ns`.
    fn tick(&mut self, now_ns: u64, deadline_ns: u64);
    /// The site's figures at `now_ns`. Read-only: asking for it changes nothing the site
    /// publishes, however often it is asked.
    fn report(&self, now_ns: u64) -> Self::Report;
}

/// How to drive the loop.
#[derive(Debug, Clone)]
pub struct LoopOptions {
    /// Loop rate (Hz).
    pub rate_hz: f64,
    /// Stop after this long (run until stopped when `None`).
    pub duration: Option<Duration>,
    /// Offer a report to the printer this often.
    pub report_every: Duration,
    /// Name of the loop thread.
    pub thread_name: String,
}

/// Falling further behind than this many periods skips the missed ticks instead of
/// running them back to back.
pub const MAX_CATCH_UP: u64 = 10;

/// Reports the queue to the printer holds; one more while it lags is dropped.
pub const REPORT_QUEUE: usize = 4;

/// A report as the printer receives it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Delivered<R> {
    /// The site's report.
    pub report: R,
    /// Reports the loop dropped so far because the queue was full.
    pub dropped: u64,
}

/// What the loop did, known when it has stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct LoopEnd {
    /// Ticks run.
    pub ticks: u64,
    /// Deadlines (within the duration) skipped because the loop was too far behind.
    pub skipped: u64,
    /// Reports dropped because the printer lagged.
    pub reports_dropped: u64,
}

/// How many deadlines to move on after a tick that started at `now_ns` for
/// `deadline_ns`: one, or past every missed deadline when more than [`MAX_CATCH_UP`]
/// periods late.
pub fn deadlines_to_advance(now_ns: u64, deadline_ns: u64, period_ns: u64) -> u64 {
    let behind = now_ns.saturating_sub(deadline_ns) / period_ns;
    if behind > MAX_CATCH_UP {
        1 + behind
    } else {
        1
    }
}

/// A loop thread running, with the queue its reports arrive on.
pub struct Running<T: Tickable> {
    handle: JoinHandle<(T, LoopEnd)>,
    reports: Receiver<Delivered<T::Report>>,
    thread: String,
}

impl<T: Tickable> Running<T> {
    /// Hands each report to `sink` on the calling thread as it arrives, until the loop
    /// stops; then returns the site and what the loop did.
    pub fn drain(
        self,
        mut sink: impl FnMut(Delivered<T::Report>),
    ) -> Result<(T, LoopEnd), RunError> {
        // Ends when the loop thread returns (or panics) and drops its sender.
        for d in self.reports.iter() {
            sink(d);
        }
        self.handle.join().map_err(|_| RunError::LoopPanicked {
            thread: self.thread,
        })
    }

    /// Waits for the loop to stop, discarding its reports.
    pub fn join(self) -> Result<(T, LoopEnd), RunError> {
        self.drain(|_| {})
    }
}

/// Starts the loop thread; [`Running::drain`] or [`Running::join`] returns the site when
/// it stops.
pub fn spawn<T: Tickable>(
    site: T,
    clock: Arc<RealClock>,
    opts: LoopOptions,
    stop: Arc<AtomicBool>,
) -> Result<Running<T>, RunError> {
    let (tx, reports) = std::sync::mpsc::sync_channel(REPORT_QUEUE);
    let thread = opts.thread_name.clone();
    let handle = std::thread::Builder::new()
        .name(thread.clone())
        .spawn(move || run_loop(site, &clock, &opts, &stop, tx))
        .map_err(|source| RunError::LoopSpawn {
            thread: thread.clone(),
            source,
        })?;
    Ok(Running {
        handle,
        reports,
        thread,
    })
}

/// Offers a report to the printer once per interval, never waiting for it.
struct ReportGate<R> {
    tx: SyncSender<Delivered<R>>,
    every_ns: u64,
    next_ns: u64,
    dropped: u64,
}

impl<R> ReportGate<R> {
    fn offer(&mut self, now_ns: u64, report: impl FnOnce() -> R) {
        if now_ns < self.next_ns {
            return;
        }
        self.next_ns += self.every_ns;
        if self.next_ns <= now_ns {
            self.next_ns = now_ns + self.every_ns;
        }
        let d = Delivered {
            report: report(),
            dropped: self.dropped,
        };
        // A printer that has gone (receiver dropped) just means nobody reads.
        if let Err(TrySendError::Full(_)) = self.tx.try_send(d) {
            self.dropped += 1;
        }
    }
}

fn run_loop<T: Tickable>(
    mut site: T,
    clock: &RealClock,
    opts: &LoopOptions,
    stop: &AtomicBool,
    tx: SyncSender<Delivered<T::Report>>,
) -> (T, LoopEnd) {
    let period = (1e9 / opts.rate_hz).round().max(1.0) as u64;
    let start = clock.now_ns();
    // Deadlines start + k · period for k < slots fall within the duration.
    let slots = opts
        .duration
        .map_or(u64::MAX, |d| (d.as_nanos() as u64).div_ceil(period));
    let every_ns = opts.report_every.as_nanos().max(1) as u64;
    let mut gate = ReportGate {
        tx,
        every_ns,
        next_ns: start + every_ns,
        dropped: 0,
    };
    let (mut k, mut ticks) = (0u64, 0u64);
    while k < slots && !stop.load(Ordering::Relaxed) {
        let deadline = start + k * period;
        let mut now = clock.now_ns();
        if now < deadline {
            std::thread::sleep(Duration::from_nanos(deadline - now));
            now = clock.now_ns().max(deadline);
        }
        site.tick(now, deadline);
        ticks += 1;
        k += deadlines_to_advance(now, deadline, period);
        gate.offer(now, || site.report(now));
    }
    let end = LoopEnd {
        ticks,
        skipped: k.min(slots) - ticks,
        reports_dropped: gate.dropped,
    };
    (site, end)
}

/// Runs `site` on its own loop thread until the duration ends or the process receives
/// SIGINT/SIGTERM/SIGHUP, handing its reports to `sink` on the calling thread; returns
/// the site and what the loop did.
pub fn run_until_stopped<T: Tickable>(
    site: T,
    clock: Arc<RealClock>,
    opts: LoopOptions,
    sink: impl FnMut(Delivered<T::Report>),
) -> Result<(T, LoopEnd), RunError> {
    let stop = stop_on_signals()?;
    spawn(site, clock, opts, stop)?.drain(sink)
}

#[cfg(test)]
mod tests;
