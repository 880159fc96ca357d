//! The Zenoh side of the link: its one session, a subscriber per bridged key that stamps
//! each sample on arrival and offers it to its direction's schedule, and the publishers
//! the timer threads republish on.
//!
//! The link passes bytes through unchecked: it is the network, and refusing garbage is
//! the receiving site's job (its gate counts what the link corrupted). Republication uses
//! the sites' own QoS: control express at `RealTime` priority, status at `InteractiveLow`,
//! both with congestion control `Drop`.

use std::sync::Arc;
use std::time::Duration;

use teleop_shared::config::ZenohSection;
use teleop_shared::time::Clock;
use teleop_shared::transport::Stream;
use teleop_shared::TransportError;
use zenoh::pubsub::{Publisher, Subscriber};
use zenoh::qos::{CongestionControl, Priority};
use zenoh::sample::Sample;
use zenoh::{Session, Wait};

use super::keys::DirectionRoutes;
use super::timer::{Shared, Sink};

fn declare_err(what: &'static str, key: &str, e: impl std::fmt::Display) -> TransportError {
    TransportError::Declare {
        what,
        key: key.to_string(),
        reason: e.to_string(),
    }
}

/// Opens the link's session.
pub fn open(cfg: &ZenohSection) -> Result<Session, TransportError> {
    zenoh::open(cfg.to_zenoh_config()?)
        .wait()
        .map_err(|e| TransportError::Open {
            mode: cfg.mode.as_str().into(),
            listen: cfg.listen.clone(),
            connect: cfg.connect.clone(),
            reason: e.to_string(),
        })
}

/// A direction's two publishers.
pub struct ZenohSink {
    control: Publisher<'static>,
    status: Publisher<'static>,
}

impl ZenohSink {
    /// Declares the publishers of `routes`' outgoing keys.
    pub fn declare(session: &Session, routes: &DirectionRoutes) -> Result<Self, TransportError> {
        let publisher = |key: &str, prio: Priority, express: bool| {
            session
                .declare_publisher(key.to_string())
                .priority(prio)
                .express(express)
                .congestion_control(CongestionControl::Drop)
                .wait()
                .map_err(|e| declare_err("publisher", key, e))
        };
        Ok(Self {
            control: publisher(&routes.control.to, Priority::RealTime, true)?,
            status: publisher(&routes.status.to, Priority::InteractiveLow, false)?,
        })
    }
}

impl Sink for ZenohSink {
    fn publish(&self, stream: Stream, payload: Vec<u8>) -> bool {
        let p = match stream {
            Stream::Control => &self.control,
            Stream::Status => &self.status,
        };
        p.put(payload).wait().is_ok()
    }
}

/// Subscribes to `routes`' incoming keys; each sample is stamped with `clock` on arrival
/// and offered to `shared`.
pub fn subscribe(
    session: &Session,
    routes: &DirectionRoutes,
    shared: &Arc<Shared>,
    clock: &Arc<dyn Clock>,
) -> Result<Vec<Subscriber<()>>, TransportError> {
    let mut subs = Vec::new();
    for (stream, key) in [
        (Stream::Control, &routes.control.from),
        (Stream::Status, &routes.status.from),
    ] {
        let (shared, clock) = (shared.clone(), clock.clone());
        let sub = session
            .declare_subscriber(key.clone())
            .callback(move |s: Sample| {
                let now = clock.now_ns();
                let bytes = s.payload().to_bytes().into_owned();
                shared.offer(stream, bytes, now);
            })
            .wait()
            .map_err(|e| declare_err("subscriber", key, e))?;
        subs.push(sub);
    }
    Ok(subs)
}

/// Closes the session, waiting at most `timeout` (Zenoh's close can hang under loss);
/// returns whether it closed in time.
pub fn close(session: Session, timeout: Duration) -> bool {
    let (tx, rx) = std::sync::mpsc::channel();
    let spawned = std::thread::Builder::new()
        .name("zenoh-close".into())
        .spawn(move || {
            let ok = session.close().wait().is_ok();
            let _ = tx.send(ok);
        });
    spawned.is_ok() && rx.recv_timeout(timeout).unwrap_or(false)
}
