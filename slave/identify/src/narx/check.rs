//! The NARX estimator's error type and the checks of its configuration and data.

use super::{Cycle, NarxConfig, MIN_CYCLES, N_INPUTS};
use crate::lm::LmError;
use crate::metrics::MetricsError;

/// Why a NARX model cannot be trained on, or run on, the data given.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum NarxError {
    /// The network was asked for no hidden unit.
    #[error("the network needs at least one hidden unit")]
    NoHiddenUnits,
    /// The model was asked for no delay (it would not be recurrent).
    #[error("a NARX model needs at least one delay")]
    NoDelays,
    /// Fewer cycles than training and validation need.
    #[error("{found} cycles are too few: training and validation need {needed}")]
    TooFewCycles {
        /// Cycles given.
        found: usize,
        /// Cycles needed.
        needed: usize,
    },
    /// A cycle's inputs and outputs differ in number.
    #[error("cycle {cycle}: {inputs} inputs but {outputs} outputs")]
    LengthMismatch {
        /// 0-based cycle index.
        cycle: usize,
        /// Input samples.
        inputs: usize,
        /// Output samples.
        outputs: usize,
    },
    /// A cycle is too short for the delays.
    #[error("cycle {cycle} has {samples} samples; {delays} delays need at least {needed}")]
    CycleTooShort {
        /// 0-based cycle index.
        cycle: usize,
        /// Samples in it.
        samples: usize,
        /// Delays d.
        delays: usize,
        /// Samples needed (d + 1).
        needed: usize,
    },
    /// A value is NaN or infinite.
    #[error("cycle {cycle}, sample {index}: a non-finite value")]
    NonFinite {
        /// 0-based cycle index.
        cycle: usize,
        /// 0-based sample index in the cycle.
        index: usize,
    },
    /// Fewer training regressors than the network has weights.
    #[error("{found} training samples are too few for {needed} weights")]
    TooFewSamples {
        /// Training regressors.
        found: usize,
        /// Weights of the network.
        needed: usize,
    },
    /// The initial outputs given to a streaming estimator are not d finite values.
    #[error("{found} initial outputs given, the model has {delays} delays (finite values)")]
    InitialOutputs {
        /// Values given.
        found: usize,
        /// Delays d (the number of values needed).
        delays: usize,
    },
    /// The targets are constant: the regression slope is undefined.
    #[error("the targets are constant: no regression slope")]
    ConstantTarget,
    /// An error measure could not be computed.
    #[error("metrics: {0}")]
    Metrics(#[from] MetricsError),
    /// The solver could not run.
    #[error("Levenberg–Marquardt: {0}")]
    Solver(#[from] LmError),
}

/// Checks one cycle for `d` delays (`index` names it in errors).
pub(super) fn check_cycle(c: &Cycle, index: usize, d: usize) -> Result<(), NarxError> {
    if c.inputs.len() != c.outputs.len() {
        return Err(NarxError::LengthMismatch {
            cycle: index,
            inputs: c.inputs.len(),
            outputs: c.outputs.len(),
        });
    }
    if c.len() <= d {
        let (samples, needed) = (c.len(), d + 1);
        return Err(NarxError::CycleTooShort {
            cycle: index,
            samples,
            delays: d,
            needed,
        });
    }
    let finite =
        |(u, y): (&[f64; N_INPUTS], &f64)| u.iter().all(|v| v.is_finite()) && y.is_finite();
    match c.inputs.iter().zip(&c.outputs).position(|s| !finite(s)) {
        Some(i) => Err(NarxError::NonFinite {
            cycle: index,
            index: i,
        }),
        None => Ok(()),
    }
}

/// Checks the configuration and every cycle.
pub(super) fn check(cycles: &[Cycle], cfg: &NarxConfig) -> Result<(), NarxError> {
    if cfg.hidden == 0 {
        return Err(NarxError::NoHiddenUnits);
    }
    if cfg.delays == 0 {
        return Err(NarxError::NoDelays);
    }
    if cycles.len() < MIN_CYCLES {
        return Err(NarxError::TooFewCycles {
            found: cycles.len(),
            needed: MIN_CYCLES,
        });
    }
    let each = |(i, c): (usize, &Cycle)| check_cycle(c, i, cfg.delays);
    cycles.iter().enumerate().try_for_each(each)
}
