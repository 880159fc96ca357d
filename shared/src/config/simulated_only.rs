//! The placeholder a site's configuration parses a simulated hardware section into when
//! the binary was built without its simulation feature: the file still loads (so the
//! error can name the key and say what to do) but the hardware is refused when built.

use serde::{Deserialize, Serialize};

/// The parameters of a simulated device in a build that cannot simulate it.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(transparent)]
pub struct SimulatedOnly(pub toml::Table);

/// The message for a simulated `kind` named by `key` in a build without the feature.
pub fn simulated_refusal(key: &str, kind: &str, binary: &str) -> String {
    format!(
        "`{key} = \"{kind}\"` is simulated hardware, and this {binary} was built without \
         the `sim` feature (a clinical build): name a real driver, or build with \
         `--features sim`"
    )
}
