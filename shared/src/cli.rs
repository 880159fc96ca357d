//! Command-line options both site processes share for `run`, and the checks on their
//! values ([`ArgError`]).

use std::path::PathBuf;

/// Options of `teleop-master run` and `teleop-slave run`.
#[derive(Debug, Clone, clap::Args)]
pub struct RunArgs {
    /// The site's configuration file.
    #[arg(long, value_name = "FILE")]
    pub config: PathBuf,
    /// Zenoh endpoint to listen on (repeatable); replaces `zenoh.listen` of the file.
    #[arg(long, value_name = "ENDPOINT")]
    pub listen: Vec<String>,
    /// Zenoh endpoint to connect to (repeatable); replaces `zenoh.connect` of the file.
    #[arg(long, value_name = "ENDPOINT")]
    pub connect: Vec<String>,
    /// Stop after this many seconds (default: run until Ctrl-C / SIGTERM).
    #[arg(long, value_name = "SECONDS")]
    pub duration: Option<f64>,
    /// Write the end-of-run summary as JSON to this file.
    #[arg(long, value_name = "FILE")]
    pub summary_json: Option<PathBuf>,
}

/// A command-line option out of range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ArgError {
    /// `--duration` is zero, negative or not finite.
    #[error("--duration must be a positive number of seconds, got {seconds}")]
    Duration {
        /// The value given.
        seconds: f64,
    },
}

impl RunArgs {
    /// The duration, refusing zero, negative or non-finite values.
    pub fn duration(&self) -> Result<Option<std::time::Duration>, ArgError> {
        match self.duration {
            None => Ok(None),
            Some(s) if s.is_finite() && s > 0.0 => Ok(Some(std::time::Duration::from_secs_f64(s))),
            Some(seconds) => Err(ArgError::Duration { seconds }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn with_duration(duration: Option<f64>) -> RunArgs {
        RunArgs {
            config: PathBuf::from("site.toml"),
            listen: Vec::new(),
            connect: Vec::new(),
            duration,
            summary_json: None,
        }
    }

    #[test]
    fn duration_must_be_positive_and_finite() {
        assert_eq!(with_duration(None).duration(), Ok(None));
        assert_eq!(
            with_duration(Some(1.5)).duration(),
            Ok(Some(std::time::Duration::from_millis(1500)))
        );
        for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            let err = with_duration(Some(bad)).duration().unwrap_err();
            assert!(
                matches!(err, ArgError::Duration { seconds } if seconds.to_bits() == bad.to_bits())
            );
            assert!(err.to_string().starts_with("--duration must be a positive"));
        }
    }
}
