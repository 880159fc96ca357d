//! A direction's timer thread: it sleeps until the next release time less the spin
//! window, spins the rest on the clock, then republishes every sample due.
//!
//! The Zenoh callbacks offer samples through [`Shared::offer`], which wakes the timer only
//! when the next release moved earlier. While the timer spins it watches the next release
//! time (an atomic), so a sample that arrives during the spin and is due sooner still
//! leaves on time. The wait is a condition variable with the time left as its timeout,
//! never a fixed polling period. The clock is injected ([`Clock`]); the thread stamps each
//! republication with it and hands the figures to [`DirectionStats`] under one short lock
//! per batch; it never prints.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Condvar, Mutex, MutexGuard};
use std::thread::JoinHandle;
use std::time::Duration;

use teleop_shared::time::Clock;
use teleop_shared::transport::Stream;

use super::schedule::{Release, Scheduler};
use super::stats::{DirectionStats, Released};

/// Longest wait without a sample due (the stop flag wakes the thread anyway).
const IDLE: Duration = Duration::from_millis(100);

/// Where a direction republishes.
pub trait Sink: Send + Sync {
    /// Republishes `payload` on `stream`'s outgoing key; false when it was refused.
    fn publish(&self, stream: Stream, payload: Vec<u8>) -> bool;
}

/// A direction's schedule, shared by the Zenoh callbacks (offering), the timer thread
/// (releasing) and the reporter (counting).
pub struct Shared {
    scheduler: Mutex<Scheduler>,
    wake: Condvar,
    head_ns: AtomicU64,
    stop: AtomicBool,
}

impl Shared {
    /// A schedule to share.
    pub fn new(scheduler: Scheduler) -> Self {
        Self {
            scheduler: Mutex::new(scheduler),
            wake: Condvar::new(),
            head_ns: AtomicU64::new(u64::MAX),
            stop: AtomicBool::new(false),
        }
    }

    fn lock(&self) -> MutexGuard<'_, Scheduler> {
        self.scheduler.lock().unwrap_or_else(|e| e.into_inner())
    }

    fn publish_head(&self, s: &Scheduler) {
        let head = s.next_release_ns().unwrap_or(u64::MAX);
        self.head_ns.store(head, Ordering::Release);
    }

    /// A sample that arrived at `now_ns`; wakes the timer when it is due sooner than any
    /// waiting one.
    pub fn offer(&self, stream: Stream, payload: Vec<u8>, now_ns: u64) {
        let mut s = self.lock();
        let sooner = s.offer(stream, payload, now_ns);
        self.publish_head(&s);
        drop(s);
        if sooner {
            self.wake.notify_one();
        }
    }

    /// Reads the schedule (for the reporter's counts).
    pub fn read<R>(&self, f: impl FnOnce(&Scheduler) -> R) -> R {
        f(&self.lock())
    }

    /// Stops the timer thread.
    pub fn stop(&self) {
        self.stop.store(true, Ordering::SeqCst);
        let _s = self.lock();
        self.wake.notify_all();
    }

    fn stopped(&self) -> bool {
        self.stop.load(Ordering::SeqCst)
    }
}

/// What the timer does next.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Plan {
    /// Sleep (woken early by a sooner sample or the stop).
    Wait(Duration),
    /// The next release is within the spin window: spin to it.
    Spin,
    /// Something is due: release it.
    Due,
}

/// The plan at `now_ns` with the next release at `next_ns`.
pub fn plan(now_ns: u64, next_ns: Option<u64>, spin_ns: u64) -> Plan {
    match next_ns {
        None => Plan::Wait(IDLE),
        Some(t) if t <= now_ns => Plan::Due,
        Some(t) if t - now_ns <= spin_ns => Plan::Spin,
        Some(t) => Plan::Wait(Duration::from_nanos(t - now_ns - spin_ns).min(IDLE)),
    }
}

/// Spins until the next release time (which a new sample may bring forward) or the stop.
fn spin_until_due(shared: &Shared, clock: &dyn Clock) {
    while !shared.stopped() && clock.now_ns() < shared.head_ns.load(Ordering::Acquire) {
        std::hint::spin_loop();
    }
}

/// Takes every sample due at the clock's time, republishes each (stamped just before it
/// is handed to the sink) and records them; returns how many left. `batch` and `done`
/// are the caller's buffers, kept between calls so the hot path does not allocate.
pub fn release_due(
    shared: &Shared,
    clock: &dyn Clock,
    sink: &dyn Sink,
    stats: &Mutex<DirectionStats>,
    batch: &mut Vec<Release>,
    done: &mut Vec<Released>,
) -> usize {
    let now = clock.now_ns();
    {
        let mut s = shared.lock();
        while let Some(r) = s.pop_due(now) {
            batch.push(r);
        }
        shared.publish_head(&s);
    }
    for r in batch.drain(..) {
        let left = clock.now_ns();
        let figures = Released::of(&r, left, true);
        let published = sink.publish(r.stream, r.payload);
        done.push(Released {
            published,
            ..figures
        });
    }
    let n = done.len();
    if n > 0 {
        let mut st = stats.lock().unwrap_or_else(|e| e.into_inner());
        done.drain(..).for_each(|r| st.record(&r));
    }
    n
}

/// The timer loop, until [`Shared::stop`].
pub fn run_timer(
    shared: &Shared,
    clock: &dyn Clock,
    sink: &dyn Sink,
    stats: &Mutex<DirectionStats>,
    spin_ns: u64,
) {
    let (mut batch, mut done) = (Vec::with_capacity(64), Vec::with_capacity(64));
    loop {
        let s = shared.lock();
        if shared.stopped() {
            return;
        }
        match plan(clock.now_ns(), s.next_release_ns(), spin_ns) {
            Plan::Wait(d) => {
                drop(shared.wake.wait_timeout(s, d));
            }
            Plan::Spin => {
                drop(s);
                spin_until_due(shared, clock);
            }
            Plan::Due => {
                drop(s);
                release_due(shared, clock, sink, stats, &mut batch, &mut done);
            }
        }
    }
}

/// Everything a timer thread holds.
pub struct TimerParts {
    /// The schedule.
    pub shared: Arc<Shared>,
    /// The clock.
    pub clock: Arc<dyn Clock>,
    /// Where it republishes.
    pub sink: Box<dyn Sink>,
    /// Where it records.
    pub stats: Arc<Mutex<DirectionStats>>,
    /// The spin window (ns).
    pub spin_ns: u64,
}

/// Starts a timer thread named `name`.
pub fn spawn_timer(name: &str, p: TimerParts) -> std::io::Result<JoinHandle<()>> {
    std::thread::Builder::new()
        .name(name.into())
        .spawn(move || run_timer(&p.shared, &*p.clock, &*p.sink, &p.stats, p.spin_ns))
}

#[cfg(test)]
mod tests;
