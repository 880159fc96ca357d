//! One port's passivity observer: its energy flows, the credit of the other port's input,
//! and the repayment of its own deficit. Both ports' controllers are built on it.

use super::credit::RemoteCredit;
use super::flows::PortFlows;
use crate::msg::EnergyReport;

/// The observer `E_obs = credit − E_out` of one port, with what its controller did.
#[derive(Debug, Clone)]
pub struct PortObserver {
    flows: PortFlows,
    credit: RemoteCredit,
    /// Output counted before the latest restart of the other port's count.
    output_base: f64,
    /// Deficit carried over a restart (≤ 0) plus what this port repaid since.
    carry: f64,
    dissipated: f64,
    repaid: f64,
    acting: u64,
}

impl PortObserver {
    /// No energy yet; the other port's energy is credited at most `max_power_w` (W).
    pub fn new(max_power_w: f64) -> Self {
        Self {
            flows: PortFlows::default(),
            credit: RemoteCredit::new(max_power_w),
            output_base: 0.0,
            carry: 0.0,
            dissipated: 0.0,
            repaid: 0.0,
            acting: 0,
        }
    }

    fn observed_at(&self, output_j: f64) -> f64 {
        self.credit.credit() - (output_j - self.output_base) + self.carry
    }

    /// `E_obs` now (J).
    pub fn observed(&self) -> f64 {
        self.observed_at(self.flows.output_j)
    }

    /// `E_obs` after one more period of power `p` into the channel over `dt` (J).
    pub fn observed_after(&self, p: f64, dt: f64) -> f64 {
        self.observed_at(self.flows.output_after(p, dt))
    }

    /// Takes the other port's cumulative input energy (if a sample brought one) and moves
    /// the credit on to `now_ns`; a restart of the other port's count starts this
    /// observer's count again, carrying only a deficit.
    pub fn observe(&mut self, remote_input_j: Option<f64>, now_ns: u64) {
        if let Some(e) = remote_input_j {
            if self.credit.observe(e) {
                self.carry = self.observed().min(0.0);
                self.output_base = self.flows.output_j;
            }
        }
        self.credit.advance(now_ns);
    }

    /// Records one period: power `p` flowed into the channel, `p0` would have without the
    /// controller, which acted when `acted`.
    pub fn record(&mut self, p: f64, p0: f64, dt: f64, acted: bool) {
        self.flows.add(p, dt);
        self.repay(p, dt);
        if acted {
            self.acting += 1;
            self.dissipated += (p - p0).max(0.0) * dt;
        }
    }

    /// Energy this port puts into the channel while its own flow is in deficit repays
    /// that deficit first, and only the rest is input for the other port: the overdraft
    /// was stored in this side's environment (or operator), which gave it back, and
    /// counting it twice would credit the other port with energy that is already spent.
    fn repay(&mut self, p: f64, dt: f64) {
        let deficit = -self.observed();
        if p > 0.0 && deficit > 0.0 {
            let r = (p * dt).min(deficit);
            self.flows.input_j -= r;
            self.carry += r;
            self.repaid += r;
        }
    }

    /// This port's cumulative input energy, for the outgoing message (J).
    pub fn input_j(&self) -> f64 {
        self.flows.input_j
    }

    /// The energies so far, with the slave's position drift (m; 0 at the master).
    pub fn report(&self, drift_m: f64) -> EnergyReport {
        EnergyReport {
            input_j: self.flows.input_j,
            output_j: self.flows.output_j,
            credit_j: self.credit.credit(),
            observed_j: self.observed(),
            dissipated_j: self.dissipated,
            repaid_j: self.repaid,
            drift_m,
            acting_ticks: self.acting,
            restarts: self.credit.restarts(),
        }
    }
}
