//! Why the link process stopped with an error.

use std::path::PathBuf;

use teleop_shared::{ConfigError, TransportError};

/// A failure of `teleop-sim link`.
#[derive(Debug, thiserror::Error)]
pub enum LinkError {
    /// `link.toml` (or a command-line override) was refused.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// The Zenoh session, a subscriber, a publisher or a token could not be set up.
    #[error(transparent)]
    Transport(#[from] TransportError),
    /// A thread could not start.
    #[error("starting the {thread} thread: {source}")]
    Spawn {
        /// Its name.
        thread: String,
        /// Underlying error.
        #[source]
        source: std::io::Error,
    },
    /// A thread panicked.
    #[error("the {thread} thread panicked")]
    Panicked {
        /// Its name.
        thread: String,
    },
    /// The summary file could not be written.
    #[error("writing {}: {source}", path.display())]
    Summary {
        /// File named.
        path: PathBuf,
        /// Underlying error.
        #[source]
        source: std::io::Error,
    },
}
