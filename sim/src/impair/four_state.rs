//! The 4-state Markov loss model of netem (`loss state p13 p31 p32 p23 p14`), the GI
//! ("general and intuitive") model of S. Salsano, F. Ludovici, A. Ordine, *Definition of a
//! general and intuitive loss model for packet networks and its implementation in the
//! Netem module in the Linux kernel* (2009), as `loss_4state` in Linux's
//! `net/sched/sch_netem.c` implements it (with the contiguous probability ranges of its
//! 2026 fix).
//!
//! States, numbered as the paper and the `pij` names number them:
//!
//! | state | netem name | what the sample does |
//! |---|---|---|
//! | 1 | `TX_IN_GAP_PERIOD` | received, in a gap (good reception) |
//! | 2 | `TX_IN_BURST_PERIOD` | received within a burst |
//! | 3 | `LOST_IN_BURST_PERIOD` | lost within a burst |
//! | 4 | `LOST_IN_GAP_PERIOD` | lost alone in a gap (isolated loss) |
//!
//! Transitions (one uniform draw `u` per sample, the sample takes the new state's fate):
//! from 1, `u < p14` → 4, else `u < p14 + p13` → 3, else stay; from 2, `u < p23` → 3, else
//! stay; from 3, `u < p32` → 2, else `u < p32 + p31` → 1, else stay; from 4, always → 1.

/// A state of the chain; the chain starts in [`State::GapReceived`] (netem's initial state).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum State {
    /// 1: received in a gap.
    #[default]
    GapReceived,
    /// 2: received within a burst.
    BurstReceived,
    /// 3: lost within a burst.
    BurstLost,
    /// 4: an isolated loss in a gap.
    GapLost,
}

impl State {
    /// Whether a sample in this state is lost (3 and 4).
    pub fn is_loss(self) -> bool {
        matches!(self, State::BurstLost | State::GapLost)
    }
}

/// The transition probabilities, as fractions (0 to 1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Probabilities {
    /// 1 → 3.
    pub p13: f64,
    /// 3 → 1.
    pub p31: f64,
    /// 3 → 2.
    pub p32: f64,
    /// 2 → 3.
    pub p23: f64,
    /// 1 → 4.
    pub p14: f64,
}

impl Probabilities {
    /// From percentages, in netem's argument order.
    pub fn from_percent(p13: f64, p31: f64, p32: f64, p23: f64, p14: f64) -> Self {
        Self {
            p13: p13 / 100.0,
            p31: p31 / 100.0,
            p32: p32 / 100.0,
            p23: p23 / 100.0,
            p14: p14 / 100.0,
        }
    }
}

/// The state after `state` given the uniform draw `u` in `[0, 1)` (netem's `loss_4state`).
pub fn step(state: State, p: &Probabilities, u: f64) -> State {
    match state {
        State::GapReceived if u < p.p14 => State::GapLost,
        State::GapReceived if u < p.p14 + p.p13 => State::BurstLost,
        State::GapReceived => State::GapReceived,
        State::BurstReceived if u < p.p23 => State::BurstLost,
        State::BurstReceived => State::BurstReceived,
        State::BurstLost if u < p.p32 => State::BurstReceived,
        State::BurstLost if u < p.p32 + p.p31 => State::GapReceived,
        State::BurstLost => State::BurstLost,
        State::GapLost => State::GapReceived,
    }
}

/// The long-run fraction of samples in each state `[π1, π2, π3, π4]`, starting from state 1.
///
/// Balance of the chain: `π4 = p14 π1` (4 always returns to 1), `π3 (p31 + p32) = p13 π1 +
/// p23 π2` and `π2 p23 = π3 p32`, hence `π3 = (p13 / p31) π1`, `π2 = (p13 p32 / (p31 p23))
/// π1`, and `π1 = 1 / (1 + p14 + p13 / p31 + p13 p32 / (p31 p23))`. The degenerate chains
/// (a burst that never ends into a gap, a state 2 never left) end in their closed class.
pub fn stationary(p: &Probabilities) -> [f64; 4] {
    let Probabilities {
        p13: a,
        p31: b,
        p32: c,
        p23: d,
        p14: e,
    } = *p;
    let w = if a == 0.0 {
        [1.0, 0.0, 0.0, e] // never enters a burst: 1 ↔ 4 only
    } else if b == 0.0 && c == 0.0 {
        [0.0, 0.0, 1.0, 0.0] // state 3 is never left
    } else if b == 0.0 {
        [0.0, c, d, 0.0] // 2 ↔ 3 only: π2 p23 = π3 p32
    } else if c > 0.0 && d == 0.0 {
        [0.0, 1.0, 0.0, 0.0] // state 2 is reached and never left
    } else {
        let w2 = if c == 0.0 { 0.0 } else { a * c / (b * d) };
        [1.0, w2, a / b, e]
    };
    let sum: f64 = w.iter().sum();
    w.map(|x| x / sum)
}

/// The long-run loss fraction, `π3 + π4`.
pub fn loss_rate(p: &Probabilities) -> f64 {
    let pi = stationary(p);
    pi[2] + pi[3]
}

/// The mean length of a run of consecutive losses: runs of state 3 end at the rate
/// `π3 (p31 + p32)`, and each visit to state 4 is a run of one (it returns to 1, a
/// reception), so the mean is `(π3 + π4) / (π3 (p31 + p32) + π4)`; infinite when losses
/// never end.
pub fn mean_loss_run(p: &Probabilities) -> f64 {
    let pi = stationary(p);
    let ends = pi[2] * (p.p31 + p.p32) + pi[3];
    if ends == 0.0 {
        if pi[2] > 0.0 {
            f64::INFINITY
        } else {
            0.0
        }
    } else {
        (pi[2] + pi[3]) / ends
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_transitions_are_netems() {
        let p = Probabilities::from_percent(10.0, 30.0, 20.0, 40.0, 5.0);
        let s = |from, u| step(from, &p, u);
        assert_eq!(s(State::GapReceived, 0.049), State::GapLost);
        assert_eq!(s(State::GapReceived, 0.05), State::BurstLost);
        assert_eq!(s(State::GapReceived, 0.149), State::BurstLost);
        assert_eq!(s(State::GapReceived, 0.151), State::GapReceived);
        assert_eq!(s(State::BurstReceived, 0.39), State::BurstLost);
        assert_eq!(s(State::BurstReceived, 0.4), State::BurstReceived);
        assert_eq!(s(State::BurstLost, 0.19), State::BurstReceived);
        assert_eq!(s(State::BurstLost, 0.49), State::GapReceived);
        assert_eq!(s(State::BurstLost, 0.501), State::BurstLost);
        assert_eq!(s(State::GapLost, 0.0), State::GapReceived);
    }

    #[test]
    fn the_stationary_distribution_balances_the_chain() {
        let p = Probabilities::from_percent(5.0, 30.0, 10.0, 40.0, 2.0);
        let pi = stationary(&p);
        // Flows into each state equal the flows out of it.
        let into1 = pi[2] * p.p31 + pi[3];
        let out1 = pi[0] * (p.p13 + p.p14);
        assert!((into1 - out1).abs() < 1e-12);
        assert!((pi[2] * p.p32 - pi[1] * p.p23).abs() < 1e-12);
        assert!((pi.iter().sum::<f64>() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn netems_default_state_model_is_a_simple_gilbert_chain() {
        // `loss state 10%`: p31 = 90 %, p32 = 0, p23 = 100 %, p14 = 0: a two-state chain
        // with rate p13 / (p13 + p31) = 0.1 and runs of 1 / p31.
        let p = Probabilities::from_percent(10.0, 90.0, 0.0, 100.0, 0.0);
        assert!((loss_rate(&p) - 0.1).abs() < 1e-12);
        assert!((mean_loss_run(&p) - 1.0 / 0.9).abs() < 1e-12);
    }

    #[test]
    fn degenerate_chains_end_in_their_closed_class() {
        let never_ends = Probabilities::from_percent(10.0, 0.0, 0.0, 100.0, 0.0);
        assert_eq!(loss_rate(&never_ends), 1.0);
        assert_eq!(mean_loss_run(&never_ends), f64::INFINITY);
        let in_burst = Probabilities::from_percent(10.0, 0.0, 20.0, 60.0, 0.0);
        assert!((loss_rate(&in_burst) - 0.75).abs() < 1e-12);
        let stuck_receiving = Probabilities::from_percent(10.0, 30.0, 20.0, 0.0, 0.0);
        assert_eq!(loss_rate(&stuck_receiving), 0.0);
        let isolated = Probabilities::from_percent(0.0, 100.0, 0.0, 100.0, 25.0);
        assert!((loss_rate(&isolated) - 0.2).abs() < 1e-12);
        assert_eq!(mean_loss_run(&isolated), 1.0);
    }
}
