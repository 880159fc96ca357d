//! Loss processes, as netem draws them: Bernoulli with netem's optional correlation
//! (`loss random`), the Gilbert–Elliott two-state chain (`loss gemodel`) and the 4-state
//! Markov chain (`loss state`, [`super::four_state`]).

use rand::Rng;
use rand_chacha::ChaCha8Rng;

use super::config::LossConfig;
use super::four_state::{self, Probabilities, State};

/// The loss process of one stream.
#[derive(Debug, Clone)]
pub struct Loss {
    cfg: LossConfig,
    /// Gilbert–Elliott: in the bad state.
    bad: bool,
    /// The 4-state chain's state.
    four: State,
    /// Correlated Bernoulli: the previous draw (netem draws its first at configuration).
    last: Option<f64>,
}

impl Loss {
    /// A loss process for `cfg`, starting in the good state (state 1 for the 4-state chain).
    pub fn new(cfg: LossConfig) -> Self {
        Self {
            cfg,
            bad: false,
            four: State::default(),
            last: None,
        }
    }

    /// Changes the parameters (a time-varying profile). The same model keeps its state;
    /// another model starts from its initial state.
    pub fn set(&mut self, cfg: LossConfig) {
        if !cfg.same_model(&self.cfg) {
            *self = Self::new(cfg);
        } else {
            self.cfg = cfg;
        }
    }

    /// Whether the next sample is lost.
    pub fn lose(&mut self, rng: &mut ChaCha8Rng) -> bool {
        match self.cfg {
            LossConfig::None => false,
            LossConfig::Bernoulli { percent } => rng.gen_bool(percent / 100.0),
            LossConfig::CorrelatedBernoulli {
                percent,
                correlation,
            } => self.correlated(percent / 100.0, correlation, rng),
            LossConfig::GilbertElliott {
                p_percent,
                r_percent,
                loss_bad_percent,
                loss_good_percent,
            } => {
                let flip = if self.bad { r_percent } else { p_percent };
                if rng.gen_bool(flip / 100.0) {
                    self.bad = !self.bad;
                }
                let p = if self.bad {
                    loss_bad_percent
                } else {
                    loss_good_percent
                };
                rng.gen_bool(p / 100.0)
            }
            LossConfig::FourState { .. } => {
                let p = probabilities(&self.cfg).expect("four-state");
                self.four = four_state::step(self.four, &p, rng.gen::<f64>());
                self.four.is_loss()
            }
        }
    }

    /// netem's `loss random p ρ` (`get_crandom`): the correlated uniform `u = (1 − ρ) new +
    /// ρ last`, lost when `u < p`.
    fn correlated(&mut self, p: f64, rho: f64, rng: &mut ChaCha8Rng) -> bool {
        let last = match self.last {
            Some(l) => l,
            None => rng.gen::<f64>(),
        };
        let u = (1.0 - rho) * rng.gen::<f64>() + rho * last;
        self.last = Some(u);
        u < p
    }

    /// The long-run loss fraction the configuration implies (for reports and tests): for
    /// Gilbert–Elliott, `(p·l_bad + r·l_good) / (p + r)`, the stationary mix of the states;
    /// for the 4-state chain, `π3 + π4` ([`four_state::loss_rate`]). For a correlated
    /// Bernoulli, `percent`, which is exact only at 50 % (see
    /// [`LossConfig::CorrelatedBernoulli`]).
    pub fn expected_rate(cfg: &LossConfig) -> f64 {
        match *cfg {
            LossConfig::None => 0.0,
            LossConfig::Bernoulli { percent } => percent / 100.0,
            LossConfig::CorrelatedBernoulli { percent, .. } => percent / 100.0,
            LossConfig::GilbertElliott {
                p_percent: p,
                r_percent: r,
                loss_bad_percent: lb,
                loss_good_percent: lg,
            } => {
                if p + r == 0.0 {
                    lg / 100.0
                } else {
                    (p * lb + r * lg) / (p + r) / 100.0
                }
            }
            LossConfig::FourState { .. } => {
                four_state::loss_rate(&probabilities(cfg).expect("four-state"))
            }
        }
    }
}

/// The 4-state chain's transition probabilities, for a four-state configuration.
pub fn probabilities(cfg: &LossConfig) -> Option<Probabilities> {
    match *cfg {
        LossConfig::FourState {
            p13_percent,
            p31_percent,
            p32_percent,
            p23_percent,
            p14_percent,
        } => Some(Probabilities::from_percent(
            p13_percent,
            p31_percent,
            p32_percent,
            p23_percent,
            p14_percent,
        )),
        _ => None,
    }
}
