//! Per-stream overrides: a direction's `status` (or `control`) table changes that stream
//! only, through [`DirectionConfig::for_stream`] and on the streams of an [`ImpairedLink`].

use std::collections::VecDeque;

use proptest::prelude::*;
use teleop_shared::time::VirtualClock;

use super::*;
use crate::impair::config::{JitterConfig, JitterPatch, LossConfig};
use crate::impair::stream::StreamOverride;

/// A link that hands out whatever the test pushed, stamped when it was pushed.
#[derive(Default)]
struct Fake {
    rx: [VecDeque<Datagram>; 2],
}

impl Fake {
    fn push(&mut self, stream: Stream, payload: &[u8], at_ns: u64) {
        self.rx[stream as usize].push_back(Datagram {
            payload: payload.to_vec(),
            received_ns: at_ns,
            hlc_ns: None,
        });
    }
}

impl SiteLink for Fake {
    fn send(&mut self, _: Stream, _: &[u8]) -> Result<(), TransportError> {
        Ok(())
    }
    fn try_recv(&mut self, stream: Stream) -> Option<Datagram> {
        self.rx[stream as usize].pop_front()
    }
    fn presence(&self) -> Presence {
        Presence::Alive
    }
    fn take_overflow(&mut self) -> u64 {
        0
    }
    fn take_refused(&mut self, _: Stream) -> Refusals {
        Refusals::default()
    }
}

const MS: u64 = 1_000_000;

#[test]
fn a_status_override_delays_the_status_stream_only() {
    let cfg = DirectionConfig {
        delay_ms: 10.0,
        status: Some(StreamOverride {
            delay_ms: Some(50.0),
            ..StreamOverride::default()
        }),
        ..DirectionConfig::default()
    };
    let clock = VirtualClock::starting_at(0);
    let mut link = ImpairedLink::new(Fake::default(), &cfg, 3, Arc::new(clock.clone()));
    link.inner.push(Stream::Control, b"c", 0);
    link.inner.push(Stream::Status, b"s", 0);
    clock.set(10 * MS);
    let c = link.try_recv(Stream::Control).expect("control after 10 ms");
    assert_eq!((c.payload.as_slice(), c.received_ns), (&b"c"[..], 10 * MS));
    assert!(link.try_recv(Stream::Status).is_none(), "status not yet");
    clock.set(50 * MS);
    let s = link.try_recv(Stream::Status).expect("status after 50 ms");
    assert_eq!(s.received_ns, 50 * MS);
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    /// A status override resolves into the status stream's configuration, key by key, and
    /// leaves the control stream's the direction's own.
    #[test]
    fn a_status_override_applies_to_the_status_stream_only(
        delay in 0.0f64..100.0,
        jitter in 0.0f64..10.0,
        status_delay in proptest::option::of(0.0f64..100.0),
        status_jitter in proptest::option::of(0.0f64..10.0),
        status_loss in proptest::option::of(0.0f64..50.0),
        status_reorder in proptest::option::of(any::<bool>()),
    ) {
        let base = DirectionConfig {
            delay_ms: delay,
            jitter: JitterConfig { ms: jitter, correlation: 0.5, ..JitterConfig::default() },
            duplicate_percent: 2.0,
            ..DirectionConfig::default()
        };
        let o = StreamOverride {
            delay_ms: status_delay,
            jitter: status_jitter.map(|ms| JitterPatch { ms: Some(ms), ..JitterPatch::default() }),
            loss: status_loss.map(|percent| LossConfig::Bernoulli { percent }),
            reorder: status_reorder,
            ..StreamOverride::default()
        };
        let cfg = DirectionConfig { status: Some(o), ..base.clone() };
        prop_assert_eq!(cfg.for_stream(Stream::Control), base.clone());
        let s = cfg.for_stream(Stream::Status);
        prop_assert_eq!(s.delay_ms, status_delay.unwrap_or(delay));
        prop_assert_eq!(s.jitter.ms, status_jitter.unwrap_or(jitter));
        prop_assert_eq!(s.jitter.correlation, 0.5, "a jitter patch keeps the other keys");
        prop_assert_eq!(s.loss, status_loss.map_or(LossConfig::None, |percent| LossConfig::Bernoulli { percent }));
        prop_assert_eq!(s.reorder, status_reorder.unwrap_or(true));
        prop_assert_eq!(s.duplicate_percent, 2.0);
        prop_assert!(s.status.is_none() && s.control.is_none());
        prop_assert!(cfg.check().is_ok());
    }
}
