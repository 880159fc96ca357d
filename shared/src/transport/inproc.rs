//! Two sites joined in one process: each payload is delivered to the other end's queue,
//! stamped with the shared clock when it is taken. Deterministic on a virtual clock.
//!
//! Like the Zenoh link, each receive queue holds at most [`QUEUE_LEN`] payloads (the
//! excess is counted as overflow) and admits only payloads whose envelope passes its
//! [`Gate`] for the kind the receiving site expects; refusals are counted, never queued.

use std::collections::VecDeque;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};

use super::{Datagram, Gate, Presence, Refusals, RxKinds, SiteLink, Stream, QUEUE_LEN};
use crate::error::TransportError;
use crate::msg::Site;
use crate::time::Clock;

/// One receive queue: the gate, the payloads with their send times, the overflow count.
struct Inbox {
    gate: Gate,
    queue: Mutex<VecDeque<(Vec<u8>, u64)>>,
    overflow: AtomicU64,
}

impl Inbox {
    fn new(kind: u8) -> Arc<Self> {
        Arc::new(Self {
            gate: Gate::new(kind),
            queue: Mutex::new(VecDeque::new()),
            overflow: AtomicU64::new(0),
        })
    }

    fn deliver(&self, payload: &[u8], sent_ns: u64) {
        if !self.gate.admit(payload) {
            return;
        }
        let Ok(mut q) = self.queue.lock() else {
            return;
        };
        if q.len() >= QUEUE_LEN {
            self.overflow.fetch_add(1, Ordering::Relaxed);
        } else {
            q.push_back((payload.to_vec(), sent_ns));
        }
    }
}

/// A site's two receive queues, control then status.
type Inboxes = [Arc<Inbox>; 2];

fn inboxes(kinds: RxKinds) -> Inboxes {
    [Inbox::new(kinds.control), Inbox::new(kinds.status)]
}

/// One end of an in-process link.
pub struct InProcLink {
    clock: Arc<dyn Clock>,
    tx: Inboxes,
    rx: Inboxes,
    me_alive: Arc<AtomicBool>,
    peer_alive: Arc<AtomicBool>,
    stamp_hlc: bool,
}

fn idx(s: Stream) -> usize {
    match s {
        Stream::Control => 0,
        Stream::Status => 1,
    }
}

/// A connected pair of in-process links on `clock`: the master's end (it receives
/// feedback) and the slave's end (it receives commands).
pub fn pair(clock: Arc<dyn Clock>) -> (InProcLink, InProcLink) {
    let to_master = inboxes(RxKinds::for_site(Site::Master));
    let to_slave = inboxes(RxKinds::for_site(Site::Slave));
    let (m_alive, s_alive) = (
        Arc::new(AtomicBool::new(true)),
        Arc::new(AtomicBool::new(true)),
    );
    let master = InProcLink {
        clock: clock.clone(),
        tx: to_slave.clone(),
        rx: to_master.clone(),
        me_alive: m_alive.clone(),
        peer_alive: s_alive.clone(),
        stamp_hlc: false,
    };
    let slave = InProcLink {
        clock,
        tx: to_master,
        rx: to_slave,
        me_alive: s_alive,
        peer_alive: m_alive,
        stamp_hlc: false,
    };
    (master, slave)
}

impl InProcLink {
    /// This end, stamping what it receives with an HLC time (the send time on the shared
    /// clock), as Zenoh stamps samples. Off by default.
    pub fn stamping_hlc(mut self) -> Self {
        self.stamp_hlc = true;
        self
    }
}

impl Drop for InProcLink {
    fn drop(&mut self) {
        self.me_alive.store(false, Ordering::SeqCst);
    }
}

impl SiteLink for InProcLink {
    fn send(&mut self, stream: Stream, payload: &[u8]) -> Result<(), TransportError> {
        self.tx[idx(stream)].deliver(payload, self.clock.now_ns());
        Ok(())
    }

    fn try_recv(&mut self, stream: Stream) -> Option<Datagram> {
        let (payload, sent_ns) = self.rx[idx(stream)].queue.lock().ok()?.pop_front()?;
        Some(Datagram {
            payload,
            received_ns: self.clock.now_ns(),
            hlc_ns: self.stamp_hlc.then_some(sent_ns),
        })
    }

    fn presence(&self) -> Presence {
        if self.peer_alive.load(Ordering::SeqCst) {
            Presence::Alive
        } else {
            Presence::Lost
        }
    }

    fn take_overflow(&mut self) -> u64 {
        self.rx
            .iter()
            .map(|i| i.overflow.swap(0, Ordering::Relaxed))
            .sum()
    }

    fn take_refused(&mut self, stream: Stream) -> Refusals {
        self.rx[idx(stream)].gate.take()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::msg::codec::{seal, WIRE_VERSION};
    use crate::msg::{Command, Feedback, SiteStatus, WireMessage};
    use crate::time::VirtualClock;

    /// A valid envelope of `kind` whose body is `body` (the gate does not parse it).
    fn env(kind: u8, body: &[u8]) -> Vec<u8> {
        let mut v = vec![b'T', b'L', WIRE_VERSION, kind];
        v.extend_from_slice(body);
        seal(v)
    }

    #[test]
    fn delivers_in_order_stamped_with_the_clock_and_tracks_presence() {
        let clock = VirtualClock::starting_at(100);
        let (mut a, b) = pair(Arc::new(clock.clone()));
        let mut b = b.stamping_hlc();
        let (one, two) = (env(Command::KIND, b"one"), env(Command::KIND, b"two"));
        a.send(Stream::Control, &one).unwrap();
        clock.advance(2);
        a.send(Stream::Control, &two).unwrap();
        a.send(Stream::Status, &env(SiteStatus::KIND, b"st"))
            .unwrap();
        clock.advance(5);
        let d = b.try_recv(Stream::Control).unwrap();
        assert_eq!((d.payload, d.received_ns, d.hlc_ns), (one, 107, Some(100)));
        assert_eq!(b.try_recv(Stream::Control).unwrap().payload, two);
        assert!(b.try_recv(Stream::Control).is_none());
        assert!(b.try_recv(Stream::Status).is_some());
        assert!(a.try_recv(Stream::Control).is_none());
        assert_eq!(b.presence(), Presence::Alive);
        drop(a);
        assert_eq!(b.presence(), Presence::Lost);
    }

    #[test]
    fn refuses_bad_envelopes_and_bounds_the_queue() {
        let clock = VirtualClock::starting_at(0);
        let (mut master, mut slave) = pair(Arc::new(clock));
        // The slave receives commands: feedback, garbage and a bad CRC are refused.
        master
            .send(Stream::Control, &env(Feedback::KIND, b"x"))
            .unwrap();
        master.send(Stream::Control, b"garbage").unwrap();
        let mut bad = env(Command::KIND, b"x");
        bad[4] ^= 1;
        master.send(Stream::Control, &bad).unwrap();
        for _ in 0..QUEUE_LEN + 3 {
            master
                .send(Stream::Control, &env(Command::KIND, b"x"))
                .unwrap();
        }
        let refused = slave.take_refused(Stream::Control);
        assert_eq!(refused.count, 3);
        assert_eq!(slave.take_refused(Stream::Status).count, 0);
        assert_eq!(slave.take_overflow(), 3);
        let queued = std::iter::from_fn(|| slave.try_recv(Stream::Control)).count();
        assert_eq!(queued, QUEUE_LEN);
        // The master receives feedback, not commands.
        slave
            .send(Stream::Control, &env(Command::KIND, b"x"))
            .unwrap();
        assert_eq!(master.take_refused(Stream::Control).count, 1);
    }
}
