//! The loop's timing contract and its hand-off of reports to a printer.

use std::cell::Cell;

use super::*;

const MS: u64 = 1_000_000;

/// Records every tick's start and deadline, and how often it was asked for a report.
struct Counter {
    log: Vec<(u64, u64)>,
    asked: Cell<u64>,
}

impl Counter {
    fn new() -> Self {
        Self {
            log: Vec::with_capacity(10_000),
            asked: Cell::new(0),
        }
    }
}

impl Tickable for Counter {
    type Report = u64;

    fn tick(&mut self, now_ns: u64, deadline_ns: u64) {
        self.log.push((now_ns, deadline_ns));
    }

    fn report(&self, _now_ns: u64) -> u64 {
        self.asked.set(self.asked.get() + 1);
        self.log.len() as u64
    }
}

fn opts(rate_hz: f64, duration: Option<Duration>, report_every: Duration) -> LoopOptions {
    LoopOptions {
        rate_hz,
        duration,
        report_every,
        thread_name: "test-loop".into(),
    }
}

/// The gap from one deadline to the next the loop must leave after a tick that started
/// at `now` for `deadline`.
fn expected_gap(now: u64, deadline: u64, period: u64) -> u64 {
    let behind = (now - deadline) / period;
    if behind > MAX_CATCH_UP {
        (1 + behind) * period
    } else {
        period
    }
}

#[test]
fn runs_at_absolute_deadlines_for_the_duration() {
    let clock = Arc::new(RealClock::new());
    let period = 2 * MS; // 500 Hz for 200 ms: deadlines start + k · 2 ms, k < 100
    let o = opts(
        500.0,
        Some(Duration::from_millis(200)),
        Duration::from_secs(10),
    );
    let stop = Arc::new(AtomicBool::new(false));
    let before = clock.now_ns();
    let (c, end) = spawn(Counter::new(), clock.clone(), o, stop)
        .unwrap()
        .join()
        .unwrap();
    let after = clock.now_ns();
    let start = c.log[0].1;
    assert!(
        before <= start && start <= c.log[0].0,
        "first deadline is the start"
    );
    for &(now, deadline) in &c.log {
        assert!(
            now >= deadline,
            "tick at {now} before its deadline {deadline}"
        );
        assert_eq!((deadline - start) % period, 0, "deadline off the grid");
    }
    for w in c.log.windows(2) {
        let ((now, d), (_, next)) = (w[0], w[1]);
        assert_eq!(next - d, expected_gap(now, d, period), "after ({now}, {d})");
    }
    // Every deadline in [start, start + 200 ms) was either ticked or skipped.
    assert_eq!(end.ticks, c.log.len() as u64);
    assert_eq!(end.ticks + end.skipped, 100, "{end:?}");
    let (last_now, last) = *c.log.last().unwrap();
    assert!(last < start + 100 * period);
    assert!(last + expected_gap(last_now, last, period) >= start + 100 * period);
    if end.skipped == 0 {
        assert_eq!(c.log.len(), 100);
        assert_eq!(last, start + 99 * period);
    }
    assert!(after >= start + 99 * period, "ran for the duration");
}

#[test]
fn deadlines_are_skipped_only_past_the_catch_up_limit() {
    let p = MS;
    assert_eq!(deadlines_to_advance(5 * p, 5 * p, p), 1);
    assert_eq!(deadlines_to_advance(5 * p + p / 2, 5 * p, p), 1);
    assert_eq!(
        deadlines_to_advance(15 * p, 5 * p, p),
        1,
        "10 periods: catch up"
    );
    assert_eq!(
        deadlines_to_advance(16 * p, 5 * p, p),
        12,
        "11 periods: skip them"
    );
    assert_eq!(deadlines_to_advance(4 * p, 5 * p, p), 1, "early start");
}

#[test]
fn stop_flag_ends_the_loop() {
    let clock = Arc::new(RealClock::new());
    let stop = Arc::new(AtomicBool::new(false));
    let o = opts(1000.0, None, Duration::from_secs(10));
    let running = spawn(Counter::new(), clock, o, stop.clone()).unwrap();
    std::thread::sleep(Duration::from_millis(20));
    stop.store(true, Ordering::SeqCst);
    let (c, end) = running.join().unwrap();
    assert!(!c.log.is_empty());
    assert_eq!(end.ticks, c.log.len() as u64);
}

#[test]
fn a_lagging_printer_loses_reports_but_never_slows_the_loop() {
    let clock = Arc::new(RealClock::new());
    let stop = Arc::new(AtomicBool::new(false));
    // A report every tick for 300 ms; the printer takes 40 ms per report.
    let o = opts(
        1000.0,
        Some(Duration::from_millis(300)),
        Duration::from_millis(1),
    );
    let running = spawn(Counter::new(), clock, o, stop).unwrap();
    let mut got = Vec::new();
    let (c, end) = running
        .drain(|d: Delivered<u64>| {
            got.push(d);
            std::thread::sleep(Duration::from_millis(40));
        })
        .unwrap();
    assert_eq!(end.ticks + end.skipped, 300, "{end:?}");
    // A blocking hand-off would have held the loop 40 ms per report: under 20 ticks.
    assert!(end.ticks >= 150, "the loop was held back: {end:?}");
    assert!(end.reports_dropped > 0, "{end:?}");
    assert_eq!(got.len() as u64 + end.reports_dropped, c.asked.get());
    assert!(
        got.len() <= 300 / 40 + REPORT_QUEUE + 4,
        "{} delivered",
        got.len()
    );
    assert!(got.windows(2).all(|w| w[0].dropped <= w[1].dropped));
    assert!(got.windows(2).all(|w| w[0].report < w[1].report));
    assert!(got.last().unwrap().dropped <= end.reports_dropped);
}
