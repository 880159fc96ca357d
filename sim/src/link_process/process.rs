//! The whole run of `teleop-sim link`: open the session, start a timer thread and the
//! subscribers per direction and the liveliness supervisor, print a live line per
//! direction per interval (and each token change) on the calling thread until the stop
//! flag (SIGINT, SIGTERM) or the duration, then stop everything, close the session within
//! `zenoh.close_timeout_ms`, and print (and write) the report.
//!
//! Threads: the caller (reporter), `link-m2s-timer` and `link-s2m-timer`,
//! `link-liveliness`, Zenoh's own (subscriber callbacks: stamp and offer), `zenoh-close`.

use std::io::Write;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::Duration;

use teleop_shared::runner::write_json;
use teleop_shared::time::{seconds_between, secs_to_ns, Clock, RealClock};
use teleop_shared::transport::Stream;
use teleop_shared::TransportError;
use zenoh::pubsub::Subscriber;
use zenoh::Session;

use super::bridge::{self, ZenohSink};
use super::liveliness::{self, Proxy, SupervisorParts, TokenEvent};
use super::report::{
    counts_since, live_line, sum_counts, DirectionReport, LinkSummary, StreamReport,
};
use super::schedule::Scheduler;
use super::stats::{DirectionStats, IntervalStats};
use super::timer::{spawn_timer, Shared, TimerParts};
use super::{Direction, LinkConfig, LinkError};
use crate::impair::{Counts, Impairment};

/// How the run ends and where its summary goes.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// Stop after this long (run until the stop flag when `None`).
    pub duration: Option<Duration>,
    /// Write the summary as JSON here.
    pub summary_json: Option<PathBuf>,
}

/// Longest the reporter sleeps before looking at the stop flag again.
const STOP_CHECK: Duration = Duration::from_millis(20);

/// One direction at work.
struct Running {
    dir: Direction,
    shared: Arc<Shared>,
    stats: Arc<Mutex<DirectionStats>>,
    timer: JoinHandle<()>,
    subs: Vec<Subscriber<()>>,
    last: Counts,
    spare: IntervalStats,
}

fn say(text: &str) {
    let _ = writeln!(std::io::stdout().lock(), "{text}");
}

fn spawn_err(thread: &str) -> impl FnOnce(std::io::Error) -> LinkError + '_ {
    move |source| LinkError::Spawn {
        thread: thread.into(),
        source,
    }
}

fn start_direction(
    cfg: &LinkConfig,
    dir: Direction,
    session: &Session,
    clock: &Arc<dyn Clock>,
    origin_ns: u64,
) -> Result<Running, LinkError> {
    let routes = cfg.keys.routes(dir);
    let scheduler = Scheduler::new(cfg.direction(dir), cfg.seed_of(dir), origin_ns);
    let shared = Arc::new(Shared::new(scheduler));
    let stats = Arc::new(Mutex::new(DirectionStats::default()));
    let name = format!("link-{}-timer", dir.short());
    let parts = TimerParts {
        shared: shared.clone(),
        clock: clock.clone(),
        sink: Box::new(ZenohSink::declare(session, &routes)?),
        stats: stats.clone(),
        spin_ns: cfg.spin_ns(),
    };
    let timer = spawn_timer(&name, parts).map_err(spawn_err(&name))?;
    let subs = bridge::subscribe(session, &routes, &shared, clock)?;
    Ok(Running {
        dir,
        shared,
        stats,
        timer,
        subs,
        last: Counts::default(),
        spare: IntervalStats::default(),
    })
}

/// The liveliness supervisor at work, with its watchers.
struct Liveliness {
    handle: JoinHandle<Result<(), TransportError>>,
    stop: Arc<AtomicBool>,
    events: Arc<Mutex<Vec<TokenEvent>>>,
    watchers: Vec<Subscriber<()>>,
}

fn start_liveliness(
    cfg: &LinkConfig,
    session: &Session,
    clock: &Arc<dyn Clock>,
    origin_ns: u64,
) -> Result<Liveliness, LinkError> {
    let (tx, rx) = liveliness::wake_channel();
    let (mut proxies, mut watchers) = (Vec::new(), Vec::new());
    for dir in Direction::BOTH {
        let alive = cfg.keys.routes(dir).alive;
        let flag = Arc::new(AtomicBool::new(false));
        watchers.push(liveliness::watch(
            session,
            &alive.from,
            flag.clone(),
            tx.clone(),
        )?);
        // The presence travels with the control stream: its outages decide.
        let probe = Impairment::new(cfg.direction(dir).for_stream(Stream::Control), 0, origin_ns);
        proxies.push(Proxy::new(alive.to, flag, probe));
    }
    let (stop, events) = (
        Arc::new(AtomicBool::new(false)),
        Arc::new(Mutex::new(Vec::new())),
    );
    let parts = SupervisorParts {
        session: session.clone(),
        proxies,
        clock: clock.clone(),
        origin_ns,
        wake: rx,
        stop: stop.clone(),
        events: events.clone(),
    };
    let handle = liveliness::spawn_supervisor(parts).map_err(spawn_err("link-liveliness"))?;
    Ok(Liveliness {
        handle,
        stop,
        events,
        watchers,
    })
}

fn print_live(d: &mut Running, elapsed_s: f64) {
    let now = d
        .shared
        .read(|s| sum_counts(s.counts(Stream::Control), s.counts(Stream::Status)));
    let delta = counts_since(now, d.last);
    d.last = now;
    d.stats
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .take_interval(&mut d.spare);
    say(&live_line(d.dir, elapsed_s, delta, &d.spare));
}

fn print_new_events(events: &Mutex<Vec<TokenEvent>>, printed: &mut usize) {
    let ev = events.lock().unwrap_or_else(|e| e.into_inner());
    for e in &ev[*printed..] {
        let what = if e.declared { "declared" } else { "withdrawn" };
        say(&format!(
            "{:7.3} s  token {what} {} ({})",
            e.at_s, e.key, e.reason
        ));
    }
    *printed = ev.len();
}

/// Prints until the stop flag or the end of the duration.
fn report_until_stopped(
    dirs: &mut [Running],
    live: &Liveliness,
    clock: &RealClock,
    origin_ns: u64,
    cfg: &LinkConfig,
    opts: &RunOptions,
    stop: &AtomicBool,
) {
    let every = secs_to_ns(cfg.report_interval_s).max(1);
    let end = opts
        .duration
        .map_or(u64::MAX, |d| origin_ns.saturating_add(d.as_nanos() as u64));
    let (mut next, mut printed) = (origin_ns + every, 0);
    while !stop.load(Ordering::SeqCst) {
        let now = clock.now_ns();
        if now >= end {
            break;
        }
        print_new_events(&live.events, &mut printed);
        if now >= next {
            dirs.iter_mut()
                .for_each(|d| print_live(d, seconds_between(origin_ns, now)));
            next = (next + every).max(now + 1);
        }
        let wait = next.min(end).saturating_sub(now);
        std::thread::sleep(Duration::from_nanos(wait).min(STOP_CHECK));
    }
    print_new_events(&live.events, &mut printed);
}

/// `dir`'s report, once its timer has stopped.
fn direction_report(
    cfg: &LinkConfig,
    dir: Direction,
    shared: &Shared,
    stats: &Mutex<DirectionStats>,
) -> DirectionReport {
    let (cc, sc, cp, sp) = shared.read(|s| {
        (
            s.counts(Stream::Control),
            s.counts(Stream::Status),
            s.pending(Stream::Control),
            s.pending(Stream::Status),
        )
    });
    let st = stats.lock().unwrap_or_else(|e| e.into_inner());
    let total = StreamReport::new(sum_counts(cc, sc), &st.control.merged(&st.status), cp + sp);
    let configured = cfg.direction(dir).clone();
    DirectionReport {
        delay_p50_error_us: total.delay_p50_us.map(|p| p - configured.delay_ms * 1e3),
        configured,
        total,
        control: StreamReport::new(cc, &st.control, cp),
        status: StreamReport::new(sc, &st.status, sp),
    }
}

fn join<T>(h: JoinHandle<T>, thread: &str) -> Result<T, LinkError> {
    h.join().map_err(|_| LinkError::Panicked {
        thread: thread.into(),
    })
}

/// Stops the supervisor (withdrawing the proxy tokens), the subscribers and the timers;
/// returns the token changes.
fn stop_all(dirs: &mut [Running], live: Liveliness) -> Result<Vec<TokenEvent>, LinkError> {
    live.stop.store(true, Ordering::SeqCst);
    join(live.handle, "link-liveliness")??;
    drop(live.watchers);
    for d in dirs.iter_mut() {
        d.subs.clear();
        d.shared.stop();
    }
    let events = std::mem::take(&mut *live.events.lock().unwrap_or_else(|e| e.into_inner()));
    Ok(events)
}

fn start_text(cfg: &LinkConfig) -> String {
    let z = &cfg.zenoh;
    let mut out = format!(
        "teleop-sim link: {} mode, listen {:?}, connect {:?}, seed {}, spin {} µs; outages count from now\n",
        z.mode.as_str(),
        z.listen,
        z.connect,
        cfg.seed,
        cfg.spin_us
    );
    out.push_str(&cfg.keys.describe());
    out
}

/// Runs the link until `stop` is set or the duration ends; prints the live lines and the
/// report, writes the JSON summary when asked, and returns the summary.
pub fn run(
    cfg: &LinkConfig,
    opts: &RunOptions,
    stop: &AtomicBool,
) -> Result<LinkSummary, LinkError> {
    let clock = Arc::new(RealClock::new());
    let dyn_clock: Arc<dyn Clock> = clock.clone();
    let session = teleop_shared::transport::zenoh_link::open_session(&cfg.zenoh)?;
    let origin_ns = clock.now_ns();
    let mut dirs = Direction::BOTH
        .iter()
        .map(|&dir| start_direction(cfg, dir, &session, &dyn_clock, origin_ns))
        .collect::<Result<Vec<_>, _>>()?;
    let live = start_liveliness(cfg, &session, &dyn_clock, origin_ns)?;
    say(&start_text(cfg));
    report_until_stopped(&mut dirs, &live, &clock, origin_ns, cfg, opts, stop);
    let end_ns = clock.now_ns();
    let liveliness = stop_all(&mut dirs, live)?;
    let mut reports = Vec::new();
    for d in dirs {
        join(d.timer, &format!("link-{}-timer", d.dir.short()))?;
        reports.push(direction_report(cfg, d.dir, &d.shared, &d.stats));
    }
    let closed_cleanly = teleop_shared::transport::zenoh_link::close_session(
        session,
        Duration::from_millis(cfg.zenoh.close_timeout_ms),
    );
    let [master_to_slave, slave_to_master]: [DirectionReport; 2] =
        reports.try_into().expect("two directions");
    let summary = LinkSummary {
        duration_s: seconds_between(origin_ns, end_ns),
        origin_unix_ns: origin_ns,
        seed: cfg.seed,
        master_to_slave,
        slave_to_master,
        liveliness,
        closed_cleanly,
    };
    finish(&summary, opts)?;
    Ok(summary)
}

fn finish(summary: &LinkSummary, opts: &RunOptions) -> Result<(), LinkError> {
    let _ = write!(std::io::stdout().lock(), "{}", summary.to_text());
    if let Some(path) = &opts.summary_json {
        write_json(path, summary).map_err(|source| LinkError::Summary {
            path: path.clone(),
            source,
        })?;
    }
    Ok(())
}
