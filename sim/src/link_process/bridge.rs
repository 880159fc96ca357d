//! The Zenoh side of the link: its one session, a subscriber per bridged key that stamps
//! each sample on arrival and offers it to its direction's schedule, and the publishers
//! the timer threads republish on.
//!
//! The link passes bytes through unchecked: it is the network, and refusing garbage is
//! the receiving site's job (its gate counts what the link corrupted). Republication uses
//! the sites' own QoS: control express at `RealTime` priority, status at `InteractiveLow`,
//! both with congestion control `Drop`.

use std::sync::Arc;

use teleop_shared::time::Clock;
use teleop_shared::transport::zenoh_link::{declare_err, declare_publisher};
use teleop_shared::transport::Stream;
use teleop_shared::TransportError;
use zenoh::pubsub::{Publisher, Subscriber};
use zenoh::sample::Sample;
use zenoh::{Session, Wait};

use super::keys::DirectionRoutes;
use super::timer::{Shared, Sink};

/// A direction's two publishers.
pub struct ZenohSink {
    control: Publisher<'static>,
    status: Publisher<'static>,
}

impl ZenohSink {
    /// Declares the publishers of `routes`' outgoing keys.
    pub fn declare(session: &Session, routes: &DirectionRoutes) -> Result<Self, TransportError> {
        Ok(Self {
            control: declare_publisher(session, &routes.control.to, Stream::Control)?,
            status: declare_publisher(session, &routes.status.to, Stream::Status)?,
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
