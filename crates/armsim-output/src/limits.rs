//! The ceilings on work and memory, one place for all of them (docs/reference/limits.md lists them).
//! Each is checked before the work starts, and a refusal gives the figure asked for and the
//! ceiling: armsim runs on shared machines with input files from strangers, so no input may ask for
//! unbounded time or memory.

use std::path::Path;

/// The most video frames one render or run may draw: 10⁵ (almost an hour at 30 fps).
pub const MAX_VIDEO_FRAMES: f64 = 1e5;
/// The largest video or image side \[px\]: H.264 level 5.2 codes at most 4096 × 2304 (or 2304 ×
/// 4096); armsim refuses a side over 4096 and a frame over 4096 × 2304 pixels.
pub const MAX_IMAGE_SIDE: u32 = 4096;
/// The most pixels of one frame: 4096 × 2304 (H.264 level 5.2's 36 864 macroblocks).
pub const MAX_IMAGE_PIXELS: u64 = 4096 * 2304;
/// The largest text input armsim reads whole (a spec, a manifest, a point file, a robot file)
/// \[bytes\]: 256 MiB.
pub const MAX_TEXT_BYTES: u64 = 256 << 20;
/// The largest log or recorded-path CSV armsim reads \[bytes\]: 2 GiB, read as a stream.
pub const MAX_LOG_BYTES: u64 = 2 << 30;
/// The most rows of one log or recorded path: 5 × 10⁷ (almost 14 h at 1 kHz).
pub const MAX_LOG_ROWS: usize = 50_000_000;
/// The longest line of a log or recorded path \[bytes\] (a header with many columns fits).
pub const MAX_LINE_BYTES: usize = 1 << 20;
/// The largest mesh file the renderer loads \[bytes\]: 512 MiB (a detailed CAD export is tens of
/// MB), a regular file.
pub const MAX_MESH_BYTES: u64 = 512 << 20;
/// The most samples one synthesized identification log may hold: 5 × 10⁷.
pub const MAX_SYNTH_SAMPLES: f64 = 5e7;
/// The most shards of one sweep plan.
pub const MAX_SHARDS: usize = 100_000;

/// A ceiling exceeded: what was asked, how much, and the most allowed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{what}: {asked} asks for more than the ceiling of {ceiling} ({why})")]
pub struct Ceiling {
    /// What is limited (e.g. "--speed 1e-9: video frames").
    pub what: String,
    /// The figure asked for.
    pub asked: String,
    /// The ceiling.
    pub ceiling: String,
    /// What the ceiling protects, or how to stay under it.
    pub why: String,
}

impl Ceiling {
    /// Ok when `asked <= ceiling`; else the refusal.
    pub fn check(what: &str, asked: f64, ceiling: f64, why: &str) -> Result<(), Ceiling> {
        if asked <= ceiling {
            Ok(())
        } else {
            Err(Ceiling {
                what: what.to_string(),
                asked: format!("{asked:.4e}"),
                ceiling: format!("{ceiling:e}"),
                why: why.to_string(),
            })
        }
    }
}

/// The size of the regular file at `path` \[bytes\], refused with a reason when it is not a
/// regular file (a FIFO, a device such as /dev/zero, a folder) or larger than `ceiling`.
pub fn regular_file_size(path: &Path, ceiling: u64) -> Result<u64, String> {
    let meta = std::fs::metadata(path).map_err(|e| format!("cannot read: {e}"))?;
    if !meta.is_file() {
        return Err("not a regular file (a folder, a device or a pipe): expected a file".into());
    }
    if meta.len() > ceiling {
        return Err(format!(
            "{} bytes, more than the ceiling of {ceiling} bytes",
            meta.len()
        ));
    }
    Ok(meta.len())
}

/// Reads the regular file at `path` as UTF-8 text, refused as [`regular_file_size`] refuses.
pub fn read_text(path: &Path, ceiling: u64) -> Result<String, String> {
    regular_file_size(path, ceiling)?;
    std::fs::read_to_string(path).map_err(|e| format!("cannot read: {e}"))
}

/// A text stream that stops at the first NUL byte or at a line longer than [`MAX_LINE_BYTES`]
/// (an error of kind `InvalidData` saying which line), so that a binary or hostile file is refused
/// at its first bad byte instead of after it has been read whole.
pub struct TextStream<R> {
    inner: R,
    line: usize,
    line_bytes: usize,
}

impl<R: std::io::Read> TextStream<R> {
    /// Guards `inner`.
    pub fn new(inner: R) -> Self {
        TextStream {
            inner,
            line: 1,
            line_bytes: 0,
        }
    }
}

impl<R: std::io::Read> std::io::Read for TextStream<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = self.inner.read(buf)?;
        for &b in &buf[..n] {
            match b {
                b'\n' => {
                    self.line += 1;
                    self.line_bytes = 0;
                }
                0 => {
                    return Err(std::io::Error::new(
                        std::io::ErrorKind::InvalidData,
                        format!("line {}: a NUL byte: not a text file", self.line),
                    ))
                }
                _ => {
                    self.line_bytes += 1;
                    if self.line_bytes > MAX_LINE_BYTES {
                        return Err(std::io::Error::new(
                            std::io::ErrorKind::InvalidData,
                            format!(
                                "line {}: longer than the ceiling of {MAX_LINE_BYTES} bytes",
                                self.line
                            ),
                        ));
                    }
                }
            }
        }
        Ok(n)
    }
}

/// Opens the regular file at `path` (at most `ceiling` bytes) as a [`TextStream`].
pub fn open_text(
    path: &Path,
    ceiling: u64,
) -> Result<TextStream<std::io::BufReader<std::fs::File>>, String> {
    regular_file_size(path, ceiling)?;
    let f = std::fs::File::open(path).map_err(|e| format!("cannot read: {e}"))?;
    Ok(TextStream::new(std::io::BufReader::new(f)))
}
