//! The reader of the model layer's files (URDFs, robot folders and both actuator formats): a regular
//! file under a size ceiling; and TOML parse errors as a line, a column and the key of the value,
//! from the parser's span, for every TOML armsim reads (the specs too, through [`parse_toml`]).
//! (The CLI's and the sweep's streaming reader of logs and specs is `armsim_output::limits`.)

use std::fmt;
use std::path::Path;

/// The largest URDF, robot, actuators or spec file read \[bytes\]: 256 MiB (the ceiling
/// `armsim_output::limits::MAX_TEXT_BYTES` of the other readers).
pub const MAX_TEXT_BYTES: u64 = 256 << 20;

/// Why a text file could not be read.
#[derive(Debug)]
#[non_exhaustive]
pub enum TextFileError {
    /// The operating system refused (missing, no permission, not UTF-8…).
    Io(std::io::Error),
    /// A folder, a device or a pipe.
    NotRegular,
    /// Larger than [`MAX_TEXT_BYTES`].
    TooLarge {
        /// The file's size \[bytes\].
        bytes: u64,
    },
}

impl fmt::Display for TextFileError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            TextFileError::Io(e) => write!(f, "cannot read: {e}"),
            TextFileError::NotRegular => {
                f.write_str("not a regular file (a folder, a device or a pipe): expected a file")
            }
            TextFileError::TooLarge { bytes } => write!(
                f,
                "{bytes} bytes, more than the ceiling of {MAX_TEXT_BYTES} bytes"
            ),
        }
    }
}

impl std::error::Error for TextFileError {}

/// Reads a whole text file: a regular file (not a device, a pipe or a folder) of at most
/// [`MAX_TEXT_BYTES`].
pub fn read_text_file(path: &Path) -> Result<String, TextFileError> {
    let meta = std::fs::metadata(path).map_err(TextFileError::Io)?;
    if !meta.is_file() {
        return Err(TextFileError::NotRegular);
    }
    if meta.len() > MAX_TEXT_BYTES {
        return Err(TextFileError::TooLarge { bytes: meta.len() });
    }
    std::fs::read_to_string(path).map_err(TextFileError::Io)
}

/// Where and why a TOML document did not match its schema.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TomlError {
    /// 1-based line, where the parser gave a span.
    pub line: Option<u32>,
    /// 1-based column \[bytes\], where the parser gave a span.
    pub column: Option<u32>,
    /// The key whose value is wrong, where the span is a value (`key = value`).
    pub key: Option<String>,
    /// The parser's own message, on one line.
    pub message: String,
}

impl TomlError {
    /// The error `error` of parsing `text`.
    pub fn new(text: &str, error: &toml::de::Error) -> Self {
        let mut message = error.message().trim().replace('\n', " ");
        // A JSON document (a weights file, a summary) where TOML is expected: say so, as the
        // parser's "invalid key" at its first brace does not. No TOML document opens with `{`.
        if text.trim_start().starts_with('{') {
            message.push_str(": this is a JSON document (it opens with `{`), expected TOML");
        }
        let Some(span) = error.span() else {
            return TomlError {
                line: None,
                column: None,
                key: None,
                message,
            };
        };
        let before = text.get(..span.start).unwrap_or(text);
        let line_start = before.rfind('\n').map_or(0, |i| i + 1);
        // Where the error is a value (`key = value`), name its key too.
        let key = before[line_start..]
            .trim_end()
            .strip_suffix('=')
            .map(str::trim)
            .filter(|k| !k.is_empty() && !k.contains(['{', ',', '[', '#']))
            .map(str::to_string);
        TomlError {
            line: Some(line_of(text, span.start)),
            column: Some((before.len() - line_start + 1) as u32),
            key,
            message,
        }
    }
}

impl fmt::Display for TomlError {
    /// `line L, column C (`key`): message`, or the message alone where the parser gave no span.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match (self.line, self.column, &self.key) {
            (Some(l), Some(c), Some(k)) => {
                write!(f, "line {l}, column {c} (`{k}`): {}", self.message)
            }
            (Some(l), Some(c), None) => write!(f, "line {l}, column {c}: {}", self.message),
            _ => f.write_str(&self.message),
        }
    }
}

/// `text` as TOML into `T`.
pub fn parse_toml<T: serde::de::DeserializeOwned>(text: &str) -> Result<T, TomlError> {
    toml::from_str(text).map_err(|e| TomlError::new(text, &e))
}

/// The 1-based line of byte `offset` in `text`.
pub fn line_of(text: &str, offset: usize) -> u32 {
    let bytes = text.as_bytes();
    bytes[..offset.min(bytes.len())]
        .iter()
        .filter(|&&b| b == b'\n')
        .count() as u32
        + 1
}
