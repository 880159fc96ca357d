//! `teleop-sim experiment …`: experiments that run many embedded sessions and tabulate
//! them.
//!
//! - [`degradation`]: the stiff-contact session over a matrix of round-trip delay, loss and
//!   jitter, with and without the passivity layer; where contact goes unstable, and what
//!   the passivity layer costs (drift, dissipated energy) where it keeps it stable.

pub mod degradation;
pub mod table;
