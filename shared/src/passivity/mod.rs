//! Time-domain passivity of the communication channel (TDPA), for the position–force
//! architecture the sites run: the master sends its handle motion, the slave sends the
//! environment force back.
//!
//! The delayed channel is a two-port between the master port (operator side: force out,
//! velocity in) and the slave port (environment side: velocity out, force in). Following
//! the time-delay power network of Artigas et al. (2010) and the position–force TDPA of
//! Ryu & Preusche (2007), each port splits its power into the energy it puts into the
//! channel and the energy it takes out, and each direction of the channel must be passive
//! on its own: what leaves it at one port never exceeds what entered it at the other,
//! as the other port reported it (delayed). Per port:
//!
//! - **observer** ([`observer::PortObserver`], over [`flows::PortFlows`]): `E_in(n) = Σ max(P, 0) Δt`,
//!   `E_out(n) = Σ max(−P, 0) Δt`, with `P` the power into the channel at this port;
//! - **energy in the samples**: each message carries the sender's cumulative `E_in`
//!   (cumulative values, so a lost sample loses nothing and a late one changes nothing:
//!   the receiver keeps the largest, [`credit::RemoteCredit`]);
//! - **passivity controller**: `E_obs = E_in,remote(n − T) − E_out(n)` must stay ≥ 0.
//!   At the master ([`master::MasterPassivity`]) an adaptive damper on the rendered force
//!   `f' = f − β v_m`, `β = α ΔE / (Δt |v_m|²)`; at the slave ([`slave::SlavePassivity`])
//!   a velocity correction along the environment force `v' = v + γ F_e`,
//!   `γ = ΔE / (Δt |F_e|²)`, whose integral is the position drift, which a
//!   drift-compensation step returns towards zero with energy the observer has to spare;
//! - **repayment**: energy a port puts into the channel while its own observer is in
//!   deficit (the controller could not act in time: no motion to damp, no force to back
//!   off along, a correction at its limit) first repays that deficit, and only the rest is
//!   reported to the other port, so the total stays passive and a deficit never locks a
//!   site out of contact for good.
//!
//! Units: power is normalised to the slave force and the master velocity, so that both
//! ports measure the same channel whatever the force scale `α` and the motion scale `s`:
//! `P_m = −(f / α)·v_m` at the master (rendered force `f`, handle velocity `v_m`, both in
//! the device frame) and `P_s = F_e·(v_s / s)` into the channel at the slave (environment
//! force on the tool `F_e`, tool target velocity `v_s`, both in the robot base frame).
//!
//! Everything here is pure: time and every input are passed in.

pub mod config;
pub mod credit;
pub mod flows;
pub mod master;
pub mod observer;
pub mod slave;

pub use config::{PassivityMethod, PassivitySection};
pub use credit::RemoteCredit;
pub use flows::PortFlows;
pub use master::{MasterPassivity, MasterPcInput, MasterPcOutput};
pub use observer::PortObserver;
pub use slave::{SlavePassivity, SlavePcInput, SlavePcOutput};
