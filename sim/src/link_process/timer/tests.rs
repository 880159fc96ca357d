//! The timer's plan, its release step on a mock clock, and the thread on the real clock.

use super::*;
use crate::impair::DirectionConfig;
use teleop_shared::time::{RealClock, VirtualClock, NS_PER_MS};

/// A sink that keeps what it was given, with the mock or real time it got it.
struct Recorder {
    clock: Arc<dyn Clock>,
    got: Mutex<Vec<(u64, Stream, Vec<u8>)>>,
}

impl Sink for Recorder {
    fn publish(&self, stream: Stream, payload: Vec<u8>) -> bool {
        let at = self.clock.now_ns();
        self.got.lock().unwrap().push((at, stream, payload));
        true
    }
}

fn delayed(ms: f64) -> DirectionConfig {
    DirectionConfig {
        delay_ms: ms,
        ..Default::default()
    }
}

#[test]
fn the_plan_sleeps_to_the_spin_window_then_spins_then_releases() {
    let spin = 200_000;
    assert_eq!(plan(0, None, spin), Plan::Wait(IDLE));
    assert_eq!(
        plan(0, Some(20 * NS_PER_MS), spin),
        Plan::Wait(Duration::from_nanos(20 * NS_PER_MS - spin))
    );
    assert_eq!(plan(0, Some(spin), spin), Plan::Spin);
    assert_eq!(plan(5, Some(5), spin), Plan::Due);
    assert_eq!(plan(9, Some(5), spin), Plan::Due);
    assert_eq!(plan(0, Some(10_000 * NS_PER_MS), spin), Plan::Wait(IDLE));
}

#[test]
fn release_due_leaves_nothing_early_and_everything_due_on_a_mock_clock() {
    let clock = VirtualClock::starting_at(NS_PER_MS);
    let shared = Shared::new(Scheduler::new(&delayed(20.0), 1, 0));
    let rec = Recorder {
        clock: Arc::new(clock.clone()),
        got: Mutex::new(Vec::new()),
    };
    let stats = Mutex::new(DirectionStats::default());
    let (mut batch, mut done) = (Vec::new(), Vec::new());
    let mut step = |c: &VirtualClock| release_due(&shared, c, &rec, &stats, &mut batch, &mut done);
    shared.offer(Stream::Control, vec![1], clock.now_ns());
    shared.offer(Stream::Status, vec![2], clock.now_ns());
    assert_eq!(shared.head_ns.load(Ordering::SeqCst), 21 * NS_PER_MS);
    clock.set(21 * NS_PER_MS - 1);
    assert_eq!(step(&clock), 0);
    clock.set(21 * NS_PER_MS);
    assert_eq!(step(&clock), 2);
    assert_eq!(shared.head_ns.load(Ordering::SeqCst), u64::MAX);
    let got = rec.got.lock().unwrap();
    assert_eq!(got[0], (21 * NS_PER_MS, Stream::Control, vec![1]));
    assert_eq!(got[1].1, Stream::Status);
    let st = stats.lock().unwrap();
    assert_eq!(st.control.delay.quantile(0.5), Some(20 * NS_PER_MS));
    assert_eq!(st.status.late.max(), Some(0));
    assert_eq!(st.interval.delivered, 2);
}

/// Offers 300 control samples 1 ms apart to a timer thread on the real clock; returns the
/// payloads in the order they left and the figures.
fn run_real_timer(delay_ms: f64) -> (Vec<Vec<u8>>, DirectionStats) {
    let clock: Arc<dyn Clock> = Arc::new(RealClock::new());
    let shared = Arc::new(Shared::new(Scheduler::new(
        &delayed(delay_ms),
        1,
        clock.now_ns(),
    )));
    let stats = Arc::new(Mutex::new(DirectionStats::default()));
    let rec = Arc::new(Recorder {
        clock: clock.clone(),
        got: Mutex::new(Vec::new()),
    });
    let parts = TimerParts {
        shared: shared.clone(),
        clock: clock.clone(),
        sink: Box::new(ToRecorder(rec.clone())),
        stats: stats.clone(),
        spin_ns: 200_000,
    };
    let handle = spawn_timer("test-timer", parts).unwrap();
    let start = clock.now_ns();
    for i in 0..300u64 {
        while clock.now_ns() < start + i * NS_PER_MS {
            std::thread::sleep(Duration::from_micros(100));
        }
        shared.offer(Stream::Control, i.to_le_bytes().to_vec(), clock.now_ns());
    }
    std::thread::sleep(Duration::from_millis(20) + Duration::from_secs_f64(delay_ms / 1e3));
    shared.stop();
    handle.join().unwrap();
    let got = rec
        .got
        .lock()
        .unwrap()
        .iter()
        .map(|g| g.2.clone())
        .collect();
    let st = stats.lock().unwrap().clone();
    (got, st)
}

/// A sink handing over to a shared recorder.
struct ToRecorder(Arc<Recorder>);

impl Sink for ToRecorder {
    fn publish(&self, stream: Stream, payload: Vec<u8>) -> bool {
        self.0.publish(stream, payload)
    }
}

/// The thread on the real clock. The bound here is loose (unit tests share the machine
/// with every other test); the link's integration test and its report measure the
/// precision.
#[test]
fn the_thread_releases_each_sample_at_its_time_on_the_real_clock() {
    let (got, st) = run_real_timer(5.0);
    assert_eq!(got.len(), 300);
    let in_order = got
        .iter()
        .enumerate()
        .all(|(i, g)| *g == (i as u64).to_le_bytes());
    assert!(in_order);
    let late_p50 = st.control.late.quantile_us(0.5).unwrap();
    let late_p99 = st.control.late.quantile_us(0.99).unwrap();
    let delay_p50 = st.control.delay.quantile_us(0.5).unwrap();
    println!("5 ms delay: measured p50 {delay_p50:.1} µs; late p50 {late_p50:.1} µs p99 {late_p99:.1} µs");
    assert!(late_p50 < 1000.0, "late p50 {late_p50} µs");
    assert!(
        (delay_p50 - 5000.0).abs() < 1000.0,
        "delay p50 {delay_p50} µs"
    );
}
