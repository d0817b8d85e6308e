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

/// Reads a whole text file ([`crate::text_file::read_text_file`]); a failure names the file.
pub(crate) fn read_text(path: &Path) -> Result<String, ModelError> {
    crate::text_file::read_text_file(path).map_err(|e| ModelError {
        location: Location {
            file: path.to_path_buf(),
            line: None,
        },
        element: "file".into(),
        message: e.to_string(),
    })
}
