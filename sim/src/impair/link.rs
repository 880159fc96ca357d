//! [`ImpairedLink`]: the impairment engine on a site's incoming streams, as a decorator of
//! any [`SiteLink`]. The site is unchanged; what reaches it has been delayed, lost,
//! duplicated, corrupted or cut off as the configuration says, stamped with its release
//! time on the site's clock.

use std::sync::Arc;

use teleop_shared::error::TransportError;
use teleop_shared::time::Clock;
use teleop_shared::transport::{Datagram, Presence, Refusals, SiteLink, Stream};

use super::config::DirectionConfig;
use super::engine::{Counts, Impairment};

/// A link whose incoming control and status streams go through an impairment each
/// (independent random streams; each stream's configuration is
/// [`DirectionConfig::for_stream`], the direction's with that stream's override).
pub struct ImpairedLink<L> {
    inner: L,
    clock: Arc<dyn Clock>,
    control: Impairment,
    status: Impairment,
}

impl<L: SiteLink> ImpairedLink<L> {
    /// `inner` with its incoming streams impaired by `cfg` (each stream by its own
    /// resolved configuration), randomness from `seed`, the outage schedule and the
    /// profile counted from now on `clock`.
    pub fn new(inner: L, cfg: &DirectionConfig, seed: u64, clock: Arc<dyn Clock>) -> Self {
        let origin = clock.now_ns();
        Self {
            inner,
            control: Impairment::new(cfg.for_stream(Stream::Control), seed, origin),
            // A different stream of draws for the status (golden-ratio offset of the seed).
            status: Impairment::new(
                cfg.for_stream(Stream::Status),
                seed ^ 0x9E37_79B9_7F4A_7C15,
                origin,
            ),
            clock,
        }
    }

    /// What the control stream's impairment did.
    pub fn control_counts(&self) -> Counts {
        self.control.counts()
    }

    /// What the status stream's impairment did.
    pub fn status_counts(&self) -> Counts {
        self.status.counts()
    }

    fn engine(&mut self, stream: Stream) -> &mut Impairment {
        match stream {
            Stream::Control => &mut self.control,
            Stream::Status => &mut self.status,
        }
    }
}

impl<L: SiteLink> SiteLink for ImpairedLink<L> {
    fn send(&mut self, stream: Stream, payload: &[u8]) -> Result<(), TransportError> {
        self.inner.send(stream, payload)
    }

    /// Moves everything that has arrived into the engine (at its arrival time), then
    /// returns the next sample due now.
    fn try_recv(&mut self, stream: Stream) -> Option<Datagram> {
        while let Some(d) = self.inner.try_recv(stream) {
            self.engine(stream).offer(d.payload, d.received_ns);
        }
        let now = self.clock.now_ns();
        let (payload, released) = self.engine(stream).poll(now)?;
        Some(Datagram {
            payload,
            received_ns: released,
            hlc_ns: None,
        })
    }

    /// The inner link's presence, except that an outage longer than the lease reads as a
    /// lost peer (as a Zenoh session's lease would expire across a real partition); the
    /// control stream's outages and lease decide.
    fn presence(&self) -> Presence {
        if self.control.lease_expired(self.clock.now_ns()) {
            Presence::Lost
        } else {
            self.inner.presence()
        }
    }

    fn take_overflow(&mut self) -> u64 {
        self.inner.take_overflow()
    }

    fn take_refused(&mut self, stream: Stream) -> Refusals {
        self.inner.take_refused(stream)
    }

    fn shutdown(&mut self) -> Option<bool> {
        self.inner.shutdown()
    }
}

#[cfg(test)]
mod tests;
