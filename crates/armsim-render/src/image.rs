//! RGBA8 frames: PNG in and out (written atomically), and the comparisons the golden tests use.

use std::io::Write;
use std::path::Path;

use crate::error::RenderError;

/// An 8-bit sRGB RGBA image, rows top to bottom.
#[derive(Debug, Clone, PartialEq)]
pub struct Image {
    /// Width \[px\].
    pub width: u32,
    /// Height \[px\].
    pub height: u32,
    /// `width × height × 4` bytes.
    pub rgba: Vec<u8>,
}

impl Image {
    /// `parts` of equal height side by side, left to right, as one image.
    pub fn side_by_side(parts: &[Image]) -> Image {
        let height = parts.first().map_or(0, |p| p.height);
        let width: u32 = parts.iter().map(|f| f.width).sum();
        let mut rgba = Vec::with_capacity((width * height * 4) as usize);
        for y in 0..height as usize {
            for f in parts {
                let row = f.width as usize * 4;
                rgba.extend_from_slice(&f.rgba[y * row..(y + 1) * row]);
            }
        }
        Image {
            width,
            height,
            rgba,
        }
    }
    /// The PNG encoding.
    pub fn to_png(&self) -> Result<Vec<u8>, RenderError> {
        let mut out = Vec::new();
        {
            let mut enc = png::Encoder::new(&mut out, self.width, self.height);
            enc.set_color(png::ColorType::Rgba);
            enc.set_depth(png::BitDepth::Eight);
            enc.set_compression(png::Compression::Fast);
            let mut w = enc
                .write_header()
                .map_err(|e| RenderError::Encode(format!("PNG: {e}")))?;
            w.write_image_data(&self.rgba)
                .map_err(|e| RenderError::Encode(format!("PNG: {e}")))?;
        }
        Ok(out)
    }

    /// Writes a PNG to `path` through a temporary file in the same folder, then a rename.
    pub fn write_png(&self, path: &Path) -> Result<(), RenderError> {
        write_atomic(path, &self.to_png()?)
    }

    /// Reads an 8-bit RGB or RGBA PNG.
    pub fn read_png(path: &Path) -> Result<Image, RenderError> {
        let file = std::fs::File::open(path).map_err(|e| RenderError::io(path, e))?;
        let bad = |m: String| RenderError::Recording {
            path: path.to_path_buf(),
            message: m,
        };
        let mut dec = png::Decoder::new(std::io::BufReader::new(file));
        dec.set_transformations(png::Transformations::EXPAND);
        let mut reader = dec
            .read_info()
            .map_err(|e| bad(format!("not a PNG: {e}")))?;
        let mut buf = vec![0u8; reader.output_buffer_size()];
        let info = reader
            .next_frame(&mut buf)
            .map_err(|e| bad(format!("PNG: {e}")))?;
        if info.bit_depth != png::BitDepth::Eight {
            return Err(bad(format!(
                "{:?} bits per channel; expected 8",
                info.bit_depth
            )));
        }
        let rgba = match info.color_type {
            png::ColorType::Rgba => buf[..info.buffer_size()].to_vec(),
            png::ColorType::Rgb => buf[..info.buffer_size()]
                .chunks(3)
                .flat_map(|p| [p[0], p[1], p[2], 255])
                .collect(),
            other => return Err(bad(format!("{other:?} PNG; expected RGB or RGBA"))),
        };
        Ok(Image {
            width: info.width,
            height: info.height,
            rgba,
        })
    }

    /// Mean absolute difference per colour channel (RGB), in levels of 255; `None` when the
    /// sizes differ.
    pub fn mean_abs_error(&self, other: &Image) -> Option<f64> {
        if (self.width, self.height) != (other.width, other.height) {
            return None;
        }
        let mut sum = 0u64;
        for (a, b) in self.rgba.chunks(4).zip(other.rgba.chunks(4)) {
            for k in 0..3 {
                sum += (a[k] as i32 - b[k] as i32).unsigned_abs() as u64;
            }
        }
        Some(sum as f64 / (3.0 * self.width as f64 * self.height as f64))
    }

    /// The pixel at column `x`, row `y`.
    pub fn pixel(&self, x: u32, y: u32) -> [u8; 4] {
        let i = ((y * self.width + x) * 4) as usize;
        [
            self.rgba[i],
            self.rgba[i + 1],
            self.rgba[i + 2],
            self.rgba[i + 3],
        ]
    }
}

/// Writes `bytes` to `path` through a temporary file in the same folder, then a rename, so that
/// `path` holds either its old content or the whole new one.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), RenderError> {
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => std::path::PathBuf::from("."),
    };
    std::fs::create_dir_all(&dir).map_err(|e| RenderError::io(&dir, e))?;
    let tmp = temp_path(path);
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if let Err(e) = result {
        let _ = std::fs::remove_file(&tmp);
        return Err(RenderError::io(path, e));
    }
    Ok(())
}

/// `.NAME.partial-PID` beside `path`.
pub fn temp_path(path: &Path) -> std::path::PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".into());
    path.with_file_name(format!(".{name}.partial-{}", std::process::id()))
}
