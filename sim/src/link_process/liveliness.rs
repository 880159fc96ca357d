//! The proxy liveliness tokens: the link declares a token on the key each site watches
//! (`keys.*_alive.to`) on behalf of the other site, only while it sees that site's real
//! token (`keys.*_alive.from`) and that site's direction (its control stream's outages
//! and profile cuts) is not in an outage that has lasted `lease_ms` or longer (see the
//! module docs of [`super`]).
//!
//! [`ProxyState`] is the pure rule; [`spawn_supervisor`] the thread (`link-liveliness`)
//! that applies it: woken at once when a real token comes or goes, and every 5 ms to see
//! an outage pass the lease. Declaring and withdrawing happen on that thread, never in a
//! Zenoh callback.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{sync_channel, Receiver, SyncSender};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::Duration;

use serde::Serialize;
use teleop_shared::time::{seconds_between, Clock};
use teleop_shared::TransportError;
use zenoh::liveliness::LivelinessToken;
use zenoh::pubsub::Subscriber;
use zenoh::sample::{Sample, SampleKind};
use zenoh::{Session, Wait};

use crate::impair::Impairment;

/// How often the supervisor looks at the outage schedule without a token change.
const CHECK_EVERY: Duration = Duration::from_millis(5);

/// One change of a proxy token.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TokenEvent {
    /// Seconds since the link's origin.
    pub at_s: f64,
    /// The proxy key.
    pub key: String,
    /// Declared (true) or withdrawn.
    pub declared: bool,
    /// Why: `peer-present`, `peer-gone`, `outage-beyond-lease` or `link-stopped`.
    pub reason: &'static str,
}

/// Whether a proxy token is declared.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ProxyState {
    declared: bool,
}

impl ProxyState {
    /// The change to make, if any, when the real token is `peer_alive` and the direction's
    /// outage has `lease_expired`: `(declare, reason)`.
    pub fn update(
        &mut self,
        peer_alive: bool,
        lease_expired: bool,
    ) -> Option<(bool, &'static str)> {
        let want = peer_alive && !lease_expired;
        if want == self.declared {
            return None;
        }
        self.declared = want;
        let reason = match (want, peer_alive) {
            (true, _) => "peer-present",
            (false, false) => "peer-gone",
            (false, true) => "outage-beyond-lease",
        };
        Some((want, reason))
    }
}

/// One site's presence as the link relays it.
pub struct Proxy {
    /// The key the other site watches.
    pub key: String,
    /// The site's real token is there.
    pub alive: Arc<AtomicBool>,
    /// An engine with the direction's configuration, only asked about its outages.
    pub probe: Impairment,
    state: ProxyState,
    token: Option<LivelinessToken>,
}

impl Proxy {
    /// The proxy on `key` for a site whose presence `alive` holds, its direction's outages
    /// as `probe` schedules them.
    pub fn new(key: String, alive: Arc<AtomicBool>, probe: Impairment) -> Self {
        Self {
            key,
            alive,
            probe,
            state: ProxyState::default(),
            token: None,
        }
    }

    /// Applies the rule at `now_ns`; returns the change made.
    fn step(
        &mut self,
        session: &Session,
        now_ns: u64,
    ) -> Result<Option<(bool, &'static str)>, TransportError> {
        let alive = self.alive.load(Ordering::SeqCst);
        let change = self.state.update(alive, self.probe.lease_expired(now_ns));
        match change {
            Some((true, _)) => self.token = Some(declare(session, &self.key)?),
            Some((false, _)) => self.withdraw(),
            None => {}
        }
        Ok(change)
    }

    fn withdraw(&mut self) {
        if let Some(t) = self.token.take() {
            let _ = t.undeclare().wait();
        }
    }
}

fn declare(session: &Session, key: &str) -> Result<LivelinessToken, TransportError> {
    session
        .liveliness()
        .declare_token(key.to_string())
        .wait()
        .map_err(|e| TransportError::Declare {
            what: "liveliness token",
            key: key.to_string(),
            reason: e.to_string(),
        })
}

/// Watches a site's real token on `key`; `alive` follows it and `wake` is nudged on each
/// change.
pub fn watch(
    session: &Session,
    key: &str,
    alive: Arc<AtomicBool>,
    wake: SyncSender<()>,
) -> Result<Subscriber<()>, TransportError> {
    session
        .liveliness()
        .declare_subscriber(key.to_string())
        .history(true)
        .callback(move |s: Sample| {
            alive.store(s.kind() == SampleKind::Put, Ordering::SeqCst);
            let _ = wake.try_send(());
        })
        .wait()
        .map_err(|e| TransportError::Declare {
            what: "liveliness subscriber",
            key: key.to_string(),
            reason: e.to_string(),
        })
}

/// A channel to wake the supervisor with.
pub fn wake_channel() -> (SyncSender<()>, Receiver<()>) {
    sync_channel(16)
}

/// Everything the supervisor thread holds.
pub struct SupervisorParts {
    /// The link's session.
    pub session: Session,
    /// One proxy per site.
    pub proxies: Vec<Proxy>,
    /// The link's clock.
    pub clock: Arc<dyn Clock>,
    /// Outages are counted from here (ns).
    pub origin_ns: u64,
    /// Nudged on each real token change.
    pub wake: Receiver<()>,
    /// Set at exit.
    pub stop: Arc<AtomicBool>,
    /// Where the changes go.
    pub events: Arc<Mutex<Vec<TokenEvent>>>,
}

fn note(p: &SupervisorParts, key: &str, now_ns: u64, declared: bool, reason: &'static str) {
    let at_s = seconds_between(p.origin_ns, now_ns);
    let e = TokenEvent {
        at_s,
        key: key.to_string(),
        declared,
        reason,
    };
    p.events.lock().unwrap_or_else(|e| e.into_inner()).push(e);
}

fn supervise(mut p: SupervisorParts) -> Result<(), TransportError> {
    let mut proxies = std::mem::take(&mut p.proxies);
    while !p.stop.load(Ordering::SeqCst) {
        let _ = p.wake.recv_timeout(CHECK_EVERY);
        for proxy in &mut proxies {
            let now = p.clock.now_ns();
            if let Some((declared, reason)) = proxy.step(&p.session, now)? {
                note(&p, &proxy.key, now, declared, reason);
            }
        }
    }
    for proxy in &mut proxies {
        if proxy.token.is_some() {
            proxy.withdraw();
            note(&p, &proxy.key, p.clock.now_ns(), false, "link-stopped");
        }
    }
    Ok(())
}

/// Starts the `link-liveliness` thread; it withdraws every proxy token when `stop` is set.
pub fn spawn_supervisor(
    parts: SupervisorParts,
) -> std::io::Result<JoinHandle<Result<(), TransportError>>> {
    std::thread::Builder::new()
        .name("link-liveliness".into())
        .spawn(move || supervise(parts))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::impair::{DirectionConfig, Outage};
    use teleop_shared::time::NS_PER_MS;

    #[test]
    fn the_proxy_follows_the_peer_and_withdraws_past_the_lease() {
        let mut s = ProxyState::default();
        assert_eq!(s.update(false, false), None);
        assert_eq!(s.update(true, false), Some((true, "peer-present")));
        assert_eq!(s.update(true, false), None);
        assert_eq!(s.update(true, true), Some((false, "outage-beyond-lease")));
        assert_eq!(s.update(true, true), None);
        assert_eq!(s.update(true, false), Some((true, "peer-present")));
        assert_eq!(s.update(false, false), Some((false, "peer-gone")));
    }

    #[test]
    fn the_lease_expires_lease_ms_into_an_outage() {
        let cfg = DirectionConfig {
            outages: vec![Outage {
                from_s: 1.0,
                to_s: 3.0,
            }],
            lease_ms: 500.0,
            ..Default::default()
        };
        let probe = Impairment::new(cfg, 0, 0);
        let at = |ms: u64| probe.lease_expired(ms * NS_PER_MS);
        assert!(!at(999) && !at(1000) && !at(1499));
        assert!(at(1501) && at(2999));
        assert!(!at(3000));
    }
}
