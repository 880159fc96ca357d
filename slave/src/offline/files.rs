//! Writing the files of `teleop-slave identify`, each announced on standard output as
//! `wrote PATH` (the toolkit's writers print nothing).

use std::path::Path;

use teleop_identify::model_file::{self, ModelFileError};

use super::identify_cmd::IdentifyError;

/// The `written_by` of the files the commands write.
pub const WRITTEN_BY: &str = concat!("teleop-slave ", env!("CARGO_PKG_VERSION"));

/// Says that `path` was written, once `written` says it was.
pub fn saved(written: Result<(), ModelFileError>, path: &Path) -> Result<(), IdentifyError> {
    written?;
    println!("wrote {}", path.display());
    Ok(())
}

/// Writes any serialisable value as pretty JSON (and says so).
pub fn write_json<T: serde::Serialize>(path: &Path, value: &T) -> Result<(), IdentifyError> {
    saved(model_file::write_json(path, value), path)
}
