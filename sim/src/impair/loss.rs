//! Loss models: Bernoulli and the Gilbert–Elliott two-state chain (netem's `gemodel`).

use rand::Rng;
use rand_chacha::ChaCha8Rng;

use super::config::LossConfig;

/// The loss process of one stream.
#[derive(Debug, Clone)]
pub struct Loss {
    cfg: LossConfig,
    bad: bool,
}

impl Loss {
    /// A loss process for `cfg`, starting in the good state.
    pub fn new(cfg: LossConfig) -> Self {
        Self { cfg, bad: false }
    }

    /// Whether the next sample is lost. Gilbert–Elliott moves the state first (good → bad
    /// with p, bad → good with r), then loses with the new state's probability.
    pub fn lose(&mut self, rng: &mut ChaCha8Rng) -> bool {
        match self.cfg {
            LossConfig::None => false,
            LossConfig::Bernoulli { percent } => rng.gen_bool(percent / 100.0),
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
        }
    }

    /// The long-run loss fraction the configuration implies (for reports and tests): for
    /// Gilbert–Elliott, `(p·l_bad + r·l_good) / (p + r)`, the stationary mix of the states.
    pub fn expected_rate(cfg: &LossConfig) -> f64 {
        match *cfg {
            LossConfig::None => 0.0,
            LossConfig::Bernoulli { percent } => percent / 100.0,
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
        }
    }
}
