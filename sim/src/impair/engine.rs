//! One stream's impairment: each offered sample is lost, delayed (constant plus jitter),
//! maybe corrupted and duplicated, and queued until its release time; outages drop all.
//! The values in effect are the profile's at the sample's arrival time. Pure and seeded:
//! every time is passed in.

use std::cmp::Reverse;
use std::collections::{BinaryHeap, VecDeque};

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::config::{DirectionConfig, Outage};
use super::jitter::Jitter;
use super::loss::Loss;
use super::profile::{self, Params, Schedule};

/// What the engine did to the samples offered so far.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
pub struct Counts {
    /// Samples offered.
    pub offered: u64,
    /// Copies released (duplicates included).
    pub delivered: u64,
    /// Lost to the loss model.
    pub lost: u64,
    /// Dropped by an outage.
    pub partitioned: u64,
    /// Extra copies made.
    pub duplicated: u64,
    /// Copies with a flipped bit.
    pub corrupted: u64,
    /// Copies released before one offered earlier.
    pub reordered: u64,
    /// Dropped because the rate-limited link's queue was full.
    pub queue_full: u64,
}

/// A sample waiting for its release time; ordered by release time, then by order of
/// scheduling, so that equal times leave in the order they were scheduled.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord)]
struct Pending {
    release_ns: u64,
    order: u64,
    offered: u64,
    payload: Vec<u8>,
}

/// The impairment of one stream in one direction.
#[derive(Debug, Clone)]
pub struct Impairment {
    cfg: DirectionConfig,
    /// The values as a function of time (the profile).
    schedule: Schedule,
    /// Every partition, sorted and merged (`outages` and the profile's `outage_s`).
    outages: Vec<Outage>,
    rng: ChaCha8Rng,
    jitter: Jitter,
    loss: Loss,
    queue: BinaryHeap<Reverse<Pending>>,
    origin_ns: u64,
    last_release_ns: u64,
    scheduled: u64,
    newest_released: Option<u64>,
    /// When each sample waiting for (or on) the rate-limited link leaves it.
    on_wire: VecDeque<u64>,
    counts: Counts,
}

impl Impairment {
    /// The impairment `cfg` with its randomness from `seed`, its outages and profile
    /// counted from `origin_ns` (the configuration must have passed
    /// [`DirectionConfig::check`]; a stream's override, if any, is resolved by
    /// [`DirectionConfig::for_stream`] beforehand: this one's are not read).
    pub fn new(cfg: DirectionConfig, seed: u64, origin_ns: u64) -> Self {
        Self {
            jitter: Jitter::new(cfg.jitter),
            loss: Loss::new(cfg.loss),
            schedule: Schedule::new(&cfg),
            outages: profile::outages(&cfg),
            cfg,
            rng: ChaCha8Rng::seed_from_u64(seed),
            queue: BinaryHeap::new(),
            origin_ns,
            last_release_ns: 0,
            scheduled: 0,
            newest_released: None,
            on_wire: VecDeque::new(),
            counts: Counts::default(),
        }
    }

    /// Whether `now_ns` is inside an outage, and for how long it has been (s).
    pub fn outage_age_s(&self, now_ns: u64) -> Option<f64> {
        let t = self.seconds(now_ns);
        self.outages
            .iter()
            .find(|o| (o.from_s..o.to_s).contains(&t))
            .map(|o| t - o.from_s)
    }

    /// Whether the other site's presence reads as lost at `now_ns`: an outage has lasted
    /// longer than the lease.
    pub fn lease_expired(&self, now_ns: u64) -> bool {
        let lease_s = self.cfg.lease_ms * 1e-3;
        self.outage_age_s(now_ns).is_some_and(|a| a >= lease_s)
    }

    /// Offers a sample that arrived at `now_ns`.
    pub fn offer(&mut self, payload: Vec<u8>, now_ns: u64) {
        self.counts.offered += 1;
        let offered = self.counts.offered;
        if self.outage_age_s(now_ns).is_some() {
            self.counts.partitioned += 1;
            return;
        }
        let p = self.params_at(now_ns);
        if self.loss.lose(&mut self.rng) {
            self.counts.lost += 1;
            return;
        }
        let copies = if self.rng.gen_bool(p.duplicate_percent / 100.0) {
            self.counts.duplicated += 1;
            2
        } else {
            1
        };
        for _ in 0..copies {
            let Some(sent_ns) = self.serialise(payload.len(), now_ns, p.rate_kbit_s) else {
                self.counts.queue_full += 1;
                continue;
            };
            let mut bytes = payload.clone();
            self.maybe_corrupt(&mut bytes, p.corrupt_percent);
            let release_ns = self.release_time(sent_ns, p.delay_ms);
            self.schedule(release_ns, offered, bytes);
        }
    }

    /// Seconds from the origin to `now_ns`.
    fn seconds(&self, now_ns: u64) -> f64 {
        now_ns.saturating_sub(self.origin_ns) as f64 * 1e-9
    }

    /// The values in effect at `now_ns`; the jitter and loss processes take theirs.
    fn params_at(&mut self, now_ns: u64) -> Params {
        let p = self.schedule.at(self.seconds(now_ns));
        self.jitter.set(p.jitter);
        self.loss.set(p.loss);
        p
    }

    /// When a sample of `len` bytes offered at `now_ns` has left the link of `rate`
    /// (queued behind the ones before it, then `8 len / rate` on the wire); `None` when the
    /// queue is full. Without a rate, at once.
    fn serialise(&mut self, len: usize, now_ns: u64, rate: Option<f64>) -> Option<u64> {
        let Some(rate) = rate else {
            return Some(now_ns);
        };
        while self.on_wire.front().is_some_and(|&t| t <= now_ns) {
            self.on_wire.pop_front();
        }
        if self.on_wire.len() >= self.cfg.queue_limit {
            return None;
        }
        let start = self.on_wire.back().map_or(now_ns, |&t| t.max(now_ns));
        let done = start + (len as f64 * 8.0 / (rate * 1e3) * 1e9).round() as u64;
        self.on_wire.push_back(done);
        Some(done)
    }

    fn maybe_corrupt(&mut self, bytes: &mut [u8], percent: f64) {
        if bytes.is_empty() || !self.rng.gen_bool(percent / 100.0) {
            return;
        }
        let bit = self.rng.gen_range(0..bytes.len() * 8);
        bytes[bit / 8] ^= 1 << (bit % 8);
        self.counts.corrupted += 1;
    }

    /// `sent_ns` (arrival, or the end of its time on a rate-limited link) plus the
    /// constant delay `delay_ms` and this sample's jitter (never negative); without
    /// reordering, never before the previous release.
    fn release_time(&mut self, now_ns: u64, delay_ms: f64) -> u64 {
        let delay_ms = (delay_ms + self.jitter.next_ms(&mut self.rng)).max(0.0);
        let mut release = now_ns + (delay_ms * 1e6).round() as u64;
        if !self.cfg.reorder {
            release = release.max(self.last_release_ns);
        }
        self.last_release_ns = self.last_release_ns.max(release);
        release
    }

    fn schedule(&mut self, release_ns: u64, offered: u64, payload: Vec<u8>) {
        self.scheduled += 1;
        self.queue.push(Reverse(Pending {
            release_ns,
            order: self.scheduled,
            offered,
            payload,
        }));
    }

    /// The next sample due at `now_ns`, with its release time.
    pub fn poll(&mut self, now_ns: u64) -> Option<(Vec<u8>, u64)> {
        if self.queue.peek().is_none_or(|p| p.0.release_ns > now_ns) {
            return None;
        }
        let Reverse(p) = self.queue.pop()?;
        self.counts.delivered += 1;
        if self.newest_released.is_some_and(|n| p.offered < n) {
            self.counts.reordered += 1;
        }
        self.newest_released = Some(self.newest_released.map_or(p.offered, |n| n.max(p.offered)));
        Some((p.payload, p.release_ns))
    }

    /// What the engine did so far.
    pub fn counts(&self) -> Counts {
        self.counts
    }
}

#[cfg(test)]
mod four_state_tests;
#[cfg(test)]
mod profile_tests;
#[cfg(test)]
mod tests;
