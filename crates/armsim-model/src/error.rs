//! Errors and warnings of model loading; each names the file and, where the XML gives it, the line.

use std::fmt;
use std::path::{Path, PathBuf};

use thiserror::Error;

/// Where in a file something was found.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Location {
    /// The file.
    pub file: PathBuf,
    /// 1-based line, when known.
    pub line: Option<u32>,
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.line {
            Some(l) => write!(f, "{}:{l}", self.file.display()),
            None => write!(f, "{}", self.file.display()),
        }
    }
}

/// A model could not be built. One line: `file:line: <element name="...">: what is wrong`.
#[derive(Debug, Clone, Error, PartialEq)]
#[error("{location}: {element}: {message}")]
#[non_exhaustive]
pub struct ModelError {
    /// File and line.
    pub location: Location,
    /// The element, e.g. `<joint name="elbow">`, or a TOML table.
    pub element: String,
    /// What is wrong and what was expected.
    pub message: String,
}

/// Something suspicious that does not stop loading (e.g. a missing mesh, an odd inertia).
#[derive(Debug, Clone, PartialEq)]
pub struct ModelWarning {
    /// File and line.
    pub location: Location,
    /// The element.
    pub element: String,
    /// The warning.
    pub message: String,
}

impl fmt::Display for ModelWarning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}: {}", self.location, self.element, self.message)
    }
}

/// Reads a whole text file; a failure names the file.
/// It must be a regular file (not a device, a pipe or a folder) of at most [`MAX_TEXT_BYTES`].
pub(crate) fn read_text(path: &Path) -> Result<String, ModelError> {
    let bad = |message: String| ModelError {
        location: Location {
            file: path.to_path_buf(),
            line: None,
        },
        element: "file".into(),
        message,
    };
    let meta = std::fs::metadata(path).map_err(|e| bad(format!("cannot read: {e}")))?;
    if !meta.is_file() {
        return Err(bad(
            "not a regular file (a folder, a device or a pipe): expected a file".into(),
        ));
    }
    if meta.len() > MAX_TEXT_BYTES {
        return Err(bad(format!(
            "{} bytes, more than the ceiling of {MAX_TEXT_BYTES} bytes",
            meta.len()
        )));
    }
    std::fs::read_to_string(path).map_err(|e| bad(format!("cannot read: {e}")))
}

/// The largest URDF, robot or actuators file read \[bytes\]: 256 MiB (the ceiling
/// `armsim_output::limits::MAX_TEXT_BYTES` of the other readers).
pub const MAX_TEXT_BYTES: u64 = 256 << 20;
