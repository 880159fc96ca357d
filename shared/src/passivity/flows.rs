//! The passivity observer's bookkeeping of one port: energy into and out of the channel.

use serde::{Deserialize, Serialize};

/// Cumulative energy through one port of the channel (J, in the normalised units of the
/// module docs).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct PortFlows {
    /// `E_in = Σ max(P, 0) Δt`: energy this port put into the channel.
    pub input_j: f64,
    /// `E_out = Σ max(−P, 0) Δt`: energy the channel delivered through this port.
    pub output_j: f64,
}

impl PortFlows {
    /// Adds one period of power `p` into the channel (W) over `dt` seconds (the TDPN split
    /// of Artigas et al. 2010, eq. for `E_in` / `E_out`).
    pub fn add(&mut self, p: f64, dt: f64) {
        if p > 0.0 {
            self.input_j += p * dt;
        } else {
            self.output_j -= p * dt;
        }
    }

    /// The output this port would have after one more period of power `p`.
    pub fn output_after(&self, p: f64, dt: f64) -> f64 {
        self.output_j + (-p).max(0.0) * dt
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn positive_power_is_input_negative_is_output() {
        let mut f = PortFlows::default();
        f.add(2.0, 0.5);
        f.add(-4.0, 0.25);
        f.add(0.0, 1.0);
        assert_eq!(f.input_j, 1.0);
        assert_eq!(f.output_j, 1.0);
        assert_eq!(f.output_after(-2.0, 1.0), 3.0);
        assert_eq!(f.output_after(2.0, 1.0), 1.0);
    }
}
