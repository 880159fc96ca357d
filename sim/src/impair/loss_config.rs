//! `loss`: the TOML schema of the loss models (netem's `loss random`, `loss gemodel` and
//! `loss state`), and how a profile moves from one loss configuration to another.

use serde::{Deserialize, Serialize};

/// `loss`: which samples are dropped. In TOML, `model = "none" | "bernoulli" |
/// "gilbert-elliott" | "four-state"` and the model's keys.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(from = "LossToml", into = "LossToml")]
pub enum LossConfig {
    /// Nothing is lost.
    #[default]
    None,
    /// netem `loss random percent`: each sample is lost with probability `percent` / 100,
    /// independently (TOML: `model = "bernoulli"`, no `correlation` or 0).
    Bernoulli {
        /// Loss probability (%).
        percent: f64,
    },
    /// netem `loss random percent correlation`, netem's old correlated loss (TOML: `model =
    /// "bernoulli"` with `correlation` above 0): a sample is lost when a uniform draw
    /// correlated with the previous one, `u = (1 − ρ) new + ρ last`, is below `percent` /
    /// 100. The correlation narrows the draws around ½, so the long-run rate moves from
    /// `percent` towards 50 % as ρ grows (the flaw for which netem added the Markov models).
    CorrelatedBernoulli {
        /// Loss probability (%).
        percent: f64,
        /// ρ, 0 to 1.
        correlation: f64,
    },
    /// The Gilbert–Elliott two-state model (netem `gemodel p r 1-h 1-k`): a good and a
    /// bad state, with a loss probability in each.
    GilbertElliott {
        /// Probability (%) per sample of going from good to bad.
        p_percent: f64,
        /// Probability (%) per sample of going from bad back to good (mean burst length
        /// 100 / r samples).
        r_percent: f64,
        /// Loss probability (%) in the bad state (netem's 1 − h; default 100).
        loss_bad_percent: f64,
        /// Loss probability (%) in the good state (netem's 1 − k; default 0).
        loss_good_percent: f64,
    },
    /// netem `loss state p13 [p31 [p32 [p23 [p14]]]]`: the 4-state Markov model of
    /// Salsano et al. (GI model; see [`super::four_state`]). States: 1 reception in a gap,
    /// 2 reception within a burst, 3 loss within a burst, 4 isolated loss in a gap.
    FourState {
        /// 1 → 3 (%): a burst starts.
        p13_percent: f64,
        /// 3 → 1 (%): the burst ends (default 100 − p13, as netem).
        p31_percent: f64,
        /// 3 → 2 (%): a reception within the burst (default 0).
        p32_percent: f64,
        /// 2 → 3 (%): back to losing within the burst (default 100).
        p23_percent: f64,
        /// 1 → 4 (%): an isolated loss (default 0).
        p14_percent: f64,
    },
}

fn hundred() -> f64 {
    100.0
}

/// What the file says: the same models, with netem's defaults (`p31` depends on `p13`, so
/// it is resolved after parsing).
#[derive(Serialize, Deserialize)]
#[serde(tag = "model", rename_all = "kebab-case", deny_unknown_fields)]
enum LossToml {
    None,
    Bernoulli {
        percent: f64,
        #[serde(default)]
        correlation: f64,
    },
    GilbertElliott {
        p_percent: f64,
        r_percent: f64,
        #[serde(default = "hundred")]
        loss_bad_percent: f64,
        #[serde(default)]
        loss_good_percent: f64,
    },
    FourState {
        p13_percent: f64,
        #[serde(default)]
        p31_percent: Option<f64>,
        #[serde(default)]
        p32_percent: f64,
        #[serde(default = "hundred")]
        p23_percent: f64,
        #[serde(default)]
        p14_percent: f64,
    },
}

impl From<LossToml> for LossConfig {
    fn from(t: LossToml) -> Self {
        match t {
            LossToml::None => Self::None,
            LossToml::Bernoulli {
                percent,
                correlation,
            } => Self::bernoulli(percent, correlation),
            LossToml::GilbertElliott {
                p_percent,
                r_percent,
                loss_bad_percent,
                loss_good_percent,
            } => Self::GilbertElliott {
                p_percent,
                r_percent,
                loss_bad_percent,
                loss_good_percent,
            },
            LossToml::FourState {
                p13_percent,
                p31_percent,
                p32_percent,
                p23_percent,
                p14_percent,
            } => Self::FourState {
                p13_percent,
                p31_percent: p31_percent.unwrap_or(100.0 - p13_percent),
                p32_percent,
                p23_percent,
                p14_percent,
            },
        }
    }
}

impl From<LossConfig> for LossToml {
    fn from(c: LossConfig) -> Self {
        match c {
            LossConfig::None => Self::None,
            LossConfig::Bernoulli { percent } => Self::Bernoulli {
                percent,
                correlation: 0.0,
            },
            LossConfig::CorrelatedBernoulli {
                percent,
                correlation,
            } => Self::Bernoulli {
                percent,
                correlation,
            },
            LossConfig::GilbertElliott {
                p_percent,
                r_percent,
                loss_bad_percent,
                loss_good_percent,
            } => Self::GilbertElliott {
                p_percent,
                r_percent,
                loss_bad_percent,
                loss_good_percent,
            },
            LossConfig::FourState {
                p13_percent,
                p31_percent,
                p32_percent,
                p23_percent,
                p14_percent,
            } => Self::FourState {
                p13_percent,
                p31_percent: Some(p31_percent),
                p32_percent,
                p23_percent,
                p14_percent,
            },
        }
    }
}

impl LossConfig {
    /// netem `loss random percent correlation`: [`Self::Bernoulli`] without correlation,
    /// [`Self::CorrelatedBernoulli`] with it.
    pub fn bernoulli(percent: f64, correlation: f64) -> Self {
        if correlation == 0.0 {
            Self::Bernoulli { percent }
        } else {
            Self::CorrelatedBernoulli {
                percent,
                correlation,
            }
        }
    }

    /// netem `loss state p13` with netem's defaults for the other four.
    pub fn four_state(p13_percent: f64) -> Self {
        LossToml::FourState {
            p13_percent,
            p31_percent: None,
            p32_percent: 0.0,
            p23_percent: 100.0,
            p14_percent: 0.0,
        }
        .into()
    }

    /// Whether `self` and `other` are the same model (then a ramp interpolates their
    /// parameters); Bernoulli with and without correlation are one model.
    pub fn same_model(&self, other: &Self) -> bool {
        let family = |c: &Self| match c {
            Self::CorrelatedBernoulli { .. } => {
                std::mem::discriminant(&Self::Bernoulli { percent: 0.0 })
            }
            c => std::mem::discriminant(c),
        };
        family(self) == family(other)
    }

    /// The same model with the probabilities that start losing set to zero (Bernoulli's
    /// percent, Gilbert–Elliott's p and good-state loss, the four-state p13 and p14): a
    /// loss-free point from which a ramp out of `none` can grow the model.
    pub fn zero_like(&self) -> Self {
        match *self {
            Self::None => Self::None,
            Self::Bernoulli { .. } => Self::Bernoulli { percent: 0.0 },
            Self::CorrelatedBernoulli { correlation, .. } => Self::CorrelatedBernoulli {
                percent: 0.0,
                correlation,
            },
            Self::GilbertElliott {
                r_percent,
                loss_bad_percent,
                ..
            } => Self::GilbertElliott {
                p_percent: 0.0,
                r_percent,
                loss_bad_percent,
                loss_good_percent: 0.0,
            },
            Self::FourState {
                p31_percent,
                p32_percent,
                p23_percent,
                ..
            } => Self::FourState {
                p13_percent: 0.0,
                p31_percent,
                p32_percent,
                p23_percent,
                p14_percent: 0.0,
            },
        }
    }

    /// The parameters of the model as numbers, in a fixed order (for interpolation).
    fn values(&self) -> [f64; 5] {
        match *self {
            Self::None => [0.0; 5],
            Self::Bernoulli { percent } => [percent, 0.0, 0.0, 0.0, 0.0],
            Self::CorrelatedBernoulli {
                percent,
                correlation,
            } => [percent, correlation, 0.0, 0.0, 0.0],
            Self::GilbertElliott {
                p_percent: p,
                r_percent: r,
                loss_bad_percent: b,
                loss_good_percent: g,
            } => [p, r, b, g, 0.0],
            Self::FourState {
                p13_percent: a,
                p31_percent: b,
                p32_percent: c,
                p23_percent: d,
                p14_percent: e,
            } => [a, b, c, d, e],
        }
    }

    /// `self`'s model with the parameters `v` (the inverse of `values`).
    fn with_values(&self, v: [f64; 5]) -> Self {
        match self {
            Self::None => Self::None,
            Self::Bernoulli { .. } | Self::CorrelatedBernoulli { .. } => {
                Self::bernoulli(v[0], v[1])
            }
            Self::GilbertElliott { .. } => Self::GilbertElliott {
                p_percent: v[0],
                r_percent: v[1],
                loss_bad_percent: v[2],
                loss_good_percent: v[3],
            },
            Self::FourState { .. } => Self::FourState {
                p13_percent: v[0],
                p31_percent: v[1],
                p32_percent: v[2],
                p23_percent: v[3],
                p14_percent: v[4],
            },
        }
    }

    /// A fraction `f` (0 to 1) of the way from `from` to `to`. The same model: every
    /// parameter linearly. `none` and a model: from (or to) that model's
    /// [`zero_like`](Self::zero_like), so loss grows from nothing. Two different models:
    /// `to` from the start (the switch happens when the segment starts).
    pub fn lerp(from: &Self, to: &Self, f: f64) -> Self {
        let (a, b) = match (from, to) {
            (Self::None, Self::None) => return Self::None,
            (Self::None, t) => (t.zero_like(), *t),
            (s, Self::None) if f < 1.0 => (*s, s.zero_like()),
            (s, t) if s.same_model(t) => (*s, *t),
            _ => return *to,
        };
        let (va, vb) = (a.values(), b.values());
        a.with_values(std::array::from_fn(|i| va[i] + (vb[i] - va[i]) * f))
    }
}
