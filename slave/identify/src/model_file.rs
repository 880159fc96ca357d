//! What the versioned JSON model files of this crate share: every file is one JSON object
//! whose `format` names the kind of file and whose `version` the layout, read with errors
//! that name the file, and the line and column where the parser gives them.
//!
//! The kinds: [`crate::tool_model::MODEL_FORMAT`] (a tool-compensation model),
//! [`crate::force_estimator::FORCE_ESTIMATOR_FORMAT`] (a force estimator) and
//! [`crate::calibration::file::CALIBRATION_FORMAT`] (a sensor calibration).

use std::path::{Path, PathBuf};

/// Why a model file cannot be read or written.
#[derive(Debug, thiserror::Error)]
pub enum ModelFileError {
    /// The file could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// File named.
        path: PathBuf,
        /// Underlying error.
        source: std::io::Error,
    },
    /// The file is not valid JSON, or a field is missing or wrong.
    #[error("{}:{line}:{column}: {reason}", path.display())]
    Parse {
        /// File named.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// What the parser said.
        reason: String,
    },
    /// The file is another kind of file, or a version this build does not read.
    #[error("{}: {reason}", path.display())]
    Incompatible {
        /// File named.
        path: PathBuf,
        /// Why.
        reason: String,
    },
}

/// The `format` and `version` every file starts with, and the text to parse further.
pub(crate) struct Head {
    /// The file's text.
    pub text: String,
    /// Its `format`, when it is a string.
    pub format: Option<String>,
    /// Its `version`, when it is a number.
    pub version: Option<u64>,
    /// Its `model.method`, when it has one.
    pub method: Option<String>,
}

/// Reads `path` and its head.
pub(crate) fn read_head(path: &Path) -> Result<Head, ModelFileError> {
    let text = std::fs::read_to_string(path).map_err(|source| ModelFileError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let v: serde_json::Value = parse(path, &text)?;
    let string = |v: Option<&serde_json::Value>| v.and_then(|f| f.as_str()).map(String::from);
    Ok(Head {
        format: string(v.get("format")),
        version: v.get("version").and_then(|v| v.as_u64()),
        method: string(v.pointer("/model/method")),
        text,
    })
}

/// Refuses a file whose version is not `version`.
pub(crate) fn check_version(path: &Path, head: &Head, version: u32) -> Result<(), ModelFileError> {
    match head.version {
        Some(v) if v == u64::from(version) => Ok(()),
        v => Err(incompatible(
            path,
            format!("model file version {v:?}; this build reads version {version}"),
        )),
    }
}

/// The [`ModelFileError::Incompatible`] of `path`.
pub(crate) fn incompatible(path: &Path, reason: String) -> ModelFileError {
    ModelFileError::Incompatible {
        path: path.to_path_buf(),
        reason,
    }
}

/// Parses `text` (read from `path`) as a `T`.
pub(crate) fn parse<T: serde::de::DeserializeOwned>(
    path: &Path,
    text: &str,
) -> Result<T, ModelFileError> {
    serde_json::from_str(text).map_err(|e| ModelFileError::Parse {
        path: path.to_path_buf(),
        line: e.line(),
        column: e.column(),
        reason: e.to_string(),
    })
}

/// Writes `value` to `path` as pretty JSON with a final newline, creating the directory.
/// Prints nothing: saying so is the caller's business.
pub fn write_json<T: serde::Serialize>(path: &Path, value: &T) -> Result<(), ModelFileError> {
    let io = |source| ModelFileError::Io {
        path: path.to_path_buf(),
        source,
    };
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(io)?;
    }
    let text = serde_json::to_string_pretty(value).map_err(|e| io(std::io::Error::other(e)))?;
    std::fs::write(path, text + "\n").map_err(io)
}

/// The `written_by` of a file this crate writes, unless its caller names itself.
pub fn writer() -> String {
    format!("teleop-identify {}", env!("CARGO_PKG_VERSION"))
}
