//! Configuration: TOML files loaded into serde structs that deny unknown keys, with errors
//! that name the file, the line and the key; and the sections both sites share (the Zenoh
//! session and the key expressions).

mod keys;
mod load;
mod loop_section;
mod safety_section;
mod simulated_only;
mod zenoh_section;

pub use keys::{KeyPlan, ResolvedKeys};
pub use load::{line_of_key, load_checked, load_toml, parse_toml, Source, Validate};
pub use loop_section::{check_range, LoopSection};
pub use safety_section::SafetySection;
pub use simulated_only::{simulated_refusal, SimulatedOnly};
pub use zenoh_section::{SessionMode, ZenohSection};
