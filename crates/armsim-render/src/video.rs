//! Frames to video: H.264 in MP4 through openh264 (Cisco's encoder, built from source) and muxide
//! (pure-Rust MP4), so that a fresh machine needs no system package; raw frames piped to `ffmpeg`
//! as an option; PNG frames on request. The caller renders and [`VideoWriter::push`]es frames;
//! colour conversion (and PNG writing) runs on one thread and encoding on another, joined by
//! bounded queues. The MP4 is written to a temporary file beside the final name and renamed only
//! when complete: an error or an interrupt leaves no truncated MP4 under the final name.

use armsim_output::limits::{MAX_IMAGE_PIXELS, MAX_IMAGE_SIDE};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::mpsc::{sync_channel, Receiver, SyncSender};
use std::thread::JoinHandle;

pub use crate::i420::{rgba_parts_to_i420, rgba_to_i420, I420Converter};
use std::time::Instant;

use crate::error::RenderError;
use crate::image::{temp_path, Image};

/// Largest frame rate accepted \[frames/s\].
pub const MAX_FPS: f64 = 240.0;

/// Which encoder makes the MP4.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EncoderKind {
    /// openh264 + muxide, in process (default).
    OpenH264,
    /// `ffmpeg` on PATH (libx264), fed raw RGBA frames on its standard input.
    Ffmpeg,
}

impl std::str::FromStr for EncoderKind {
    type Err = RenderError;
    fn from_str(s: &str) -> Result<Self, RenderError> {
        match s {
            "openh264" => Ok(EncoderKind::OpenH264),
            "ffmpeg" => Ok(EncoderKind::Ffmpeg),
            _ => Err(RenderError::invalid(
                "--encoder",
                format!("`{s}`: expected openh264 or ffmpeg"),
            )),
        }
    }
}

/// What to write.
#[derive(Debug, Clone, PartialEq)]
pub struct VideoConfig {
    /// Frame width \[px\], even.
    pub width: u32,
    /// Frame height \[px\], even.
    pub height: u32,
    /// Frames per second, in (0, [`MAX_FPS`]].
    pub fps: f64,
    /// The encoder.
    pub encoder: EncoderKind,
    /// Target bit rate \[bit/s\]; `None`: 0.12 bit per pixel per frame (about 3.3 Mbit/s at
    /// 1280×720, 30 fps).
    pub bitrate: Option<u32>,
}

/// Checks a frame rate; the error names `--fps`.
pub fn validate_fps(fps: f64) -> Result<(), RenderError> {
    if !(fps.is_finite() && fps > 0.0 && fps <= MAX_FPS) {
        return Err(RenderError::invalid(
            "--fps",
            format!("{fps}: expected frames per second, 0 < fps <= {MAX_FPS}"),
        ));
    }
    Ok(())
}

impl VideoConfig {
    /// Checks the frame rate and that the size suits H.264's 4:2:0 sampling (even sides).
    pub fn validate(&self) -> Result<(), RenderError> {
        validate_fps(self.fps)?;
        if !self.width.is_multiple_of(2) || !self.height.is_multiple_of(2) {
            return Err(RenderError::invalid(
                "--size",
                format!(
                    "{}x{}: H.264 video needs an even width and height",
                    self.width, self.height
                ),
            ));
        }
        if let Some(b) = self.bitrate {
            if b < 10_000 {
                return Err(RenderError::invalid(
                    "--bitrate",
                    format!("{b}: expected at least 10000 bit/s"),
                ));
            }
        }
        Ok(())
    }

    /// Checks the size against the H.264 encoder's limits ([`MAX_IMAGE_SIDE`] a side and
    /// [`MAX_IMAGE_PIXELS`] a frame, level 5.2's 36 864 macroblocks), before anything is drawn.
    pub fn validate_encoder_size(&self) -> Result<(), RenderError> {
        let pixels = u64::from(self.width.div_ceil(16)) * u64::from(self.height.div_ceil(16)) * 256;
        if self.width > MAX_IMAGE_SIDE || self.height > MAX_IMAGE_SIDE || pixels > MAX_IMAGE_PIXELS
        {
            return Err(RenderError::invalid(
                "--size",
                format!(
                    "{}x{}: the H.264 encoder codes at most {MAX_IMAGE_SIDE} pixels a side and {MAX_IMAGE_PIXELS} pixels a frame (4096x2304); write PNG frames with --frames for larger images",
                    self.width, self.height
                ),
            ));
        }
        Ok(())
    }

    fn bitrate_bps(&self) -> u32 {
        self.bitrate.unwrap_or_else(|| {
            (0.12 * self.width as f64 * self.height as f64 * self.fps).clamp(2e5, 5e7) as u32
        })
    }
}

/// Whether an `ffmpeg` runs from PATH.
pub fn ffmpeg_available() -> bool {
    Command::new("ffmpeg")
        .arg("-version")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .map(|s| s.success())
        .unwrap_or(false)
}

/// What a finished video took.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct VideoStats {
    /// Frames written.
    pub frames: usize,
    /// Bytes of the MP4 (0 without one).
    pub bytes: u64,
    /// Seconds the conversion thread worked (RGBA → YUV and PNG frames), not waiting.
    pub convert_s: f64,
    /// Seconds the encoding thread worked (H.264 and MP4, or feeding ffmpeg), not waiting.
    pub encode_s: f64,
}

enum Encoded {
    Yuv(Vec<u8>),
    Rgba(Vec<u8>),
}

type StageResult = Result<f64, RenderError>;

/// Writes a video (and/or PNG frames) from frames pushed in order.
pub struct VideoWriter {
    to_convert: Option<SyncSender<Vec<Image>>>,
    convert: Option<JoinHandle<StageResult>>,
    encode: Option<JoinHandle<Result<(f64, u64), RenderError>>>,
    mp4: Option<(PathBuf, PathBuf)>,
    config: VideoConfig,
    pushed: usize,
}

impl VideoWriter {
    /// Starts the threads. `mp4`: the final MP4 path (written at `temp_path(mp4)` until
    /// [`VideoWriter::finish`]); `frames_dir`: a folder for `frame_00001.png`, …; at least one.
    pub fn create(
        mp4: Option<&Path>,
        frames_dir: Option<&Path>,
        config: VideoConfig,
    ) -> Result<Self, RenderError> {
        config.validate()?;
        if mp4.is_none() && frames_dir.is_none() {
            return Err(RenderError::invalid(
                "--out",
                "nothing to write: give an MP4 path or a frames folder",
            ));
        }
        if config.encoder == EncoderKind::Ffmpeg && mp4.is_some() && !ffmpeg_available() {
            return Err(RenderError::invalid(
                "--encoder",
                "ffmpeg: no working `ffmpeg` on PATH (install it, e.g. `apt-get install ffmpeg`, or use the default openh264 encoder)",
            ));
        }
        if let Some(dir) = frames_dir {
            std::fs::create_dir_all(dir).map_err(|e| RenderError::io(dir, e))?;
        }
        let mp4 = match mp4 {
            Some(p) => {
                if let Some(parent) = p.parent().filter(|d| !d.as_os_str().is_empty()) {
                    std::fs::create_dir_all(parent).map_err(|e| RenderError::io(parent, e))?;
                }
                Some((p.to_path_buf(), temp_path(p)))
            }
            None => None,
        };
        let (to_convert, convert_rx) = sync_channel::<Vec<Image>>(3);
        let (to_encode, encode_rx) = sync_channel::<Encoded>(3);
        let encode = match &mp4 {
            Some((_, tmp)) => {
                let tmp = tmp.clone();
                let cfg = config.clone();
                Some(
                    std::thread::Builder::new()
                        .name("armsim-encode".into())
                        .spawn(move || encode_thread(encode_rx, &tmp, &cfg))
                        .map_err(|e| RenderError::Encode(format!("starting a thread: {e}")))?,
                )
            }
            None => {
                drop(encode_rx);
                None
            }
        };
        let frames_dir = frames_dir.map(Path::to_path_buf);
        let wants_video = mp4.is_some();
        let kind = config.encoder;
        let convert = std::thread::Builder::new()
            .name("armsim-convert".into())
            .spawn(move || {
                convert_thread(
                    convert_rx,
                    wants_video.then_some(to_encode),
                    frames_dir,
                    kind,
                )
            })
            .map_err(|e| RenderError::Encode(format!("starting a thread: {e}")))?;
        Ok(VideoWriter {
            to_convert: Some(to_convert),
            convert: Some(convert),
            encode,
            mp4,
            config,
            pushed: 0,
        })
    }

    /// Frames pushed so far.
    pub fn frames(&self) -> usize {
        self.pushed
    }

    /// Queues the next frame (blocks while the queues are full).
    pub fn push(&mut self, frame: Image) -> Result<(), RenderError> {
        self.push_parts(vec![frame])
    }

    /// Queues the next frame as `parts` side by side, left to right (equal heights, even widths
    /// that add up to the video's): the conversion reads them where they are.
    pub fn push_parts(&mut self, parts: Vec<Image>) -> Result<(), RenderError> {
        let width: u32 = parts.iter().map(|p| p.width).sum();
        let height = parts.first().map_or(0, |p| p.height);
        let even = parts
            .iter()
            .all(|p| p.height == height && p.width.is_multiple_of(2));
        if (width, height) != (self.config.width, self.config.height) || !even {
            return Err(RenderError::Encode(format!(
                "frame {} is {}x{} in {} parts ({}); the video is {}x{}",
                self.pushed + 1,
                width,
                height,
                parts.len(),
                parts
                    .iter()
                    .map(|p| format!("{}x{}", p.width, p.height))
                    .collect::<Vec<_>>()
                    .join(", "),
                self.config.width,
                self.config.height
            )));
        }
        let sent = self
            .to_convert
            .as_ref()
            .map(|tx| tx.send(parts).is_ok())
            .unwrap_or(false);
        if !sent {
            // A stage stopped: its error says why.
            return Err(self
                .join()
                .err()
                .unwrap_or_else(|| RenderError::Encode("the video pipeline stopped".into())));
        }
        self.pushed += 1;
        Ok(())
    }

    fn join(&mut self) -> Result<VideoStats, RenderError> {
        self.to_convert = None;
        let convert = match self.convert.take() {
            Some(h) => h
                .join()
                .map_err(|_| RenderError::Encode("the conversion thread panicked".into()))?,
            None => Ok(0.0),
        };
        let encode = match self.encode.take() {
            Some(h) => h
                .join()
                .map_err(|_| RenderError::Encode("the encoding thread panicked".into()))?,
            None => Ok((0.0, 0)),
        };
        let convert_s = convert?;
        let (encode_s, bytes) = encode?;
        Ok(VideoStats {
            frames: self.pushed,
            bytes,
            convert_s,
            encode_s,
        })
    }

    /// Drains the queues, finishes the MP4 and renames it to its final name.
    pub fn finish(mut self) -> Result<VideoStats, RenderError> {
        let stats = self.join()?;
        if stats.frames == 0 {
            return Err(RenderError::Encode("no frames to write".into()));
        }
        if let Some((path, tmp)) = self.mp4.take() {
            if let Err(e) = std::fs::rename(&tmp, &path) {
                let _ = std::fs::remove_file(&tmp);
                return Err(RenderError::io(&path, e));
            }
        }
        Ok(stats)
    }
}

impl Drop for VideoWriter {
    /// Not finished (an error or an interrupt): stop the threads and delete the partial MP4.
    fn drop(&mut self) {
        let _ = self.join();
        if let Some((_, tmp)) = self.mp4.take() {
            let _ = std::fs::remove_file(tmp);
        }
    }
}

fn convert_thread(
    rx: Receiver<Vec<Image>>,
    tx: Option<SyncSender<Encoded>>,
    frames_dir: Option<PathBuf>,
    kind: EncoderKind,
) -> StageResult {
    let mut busy = 0.0;
    let mut index = 0usize;
    let mut converter = I420Converter::default();
    while let Ok(mut parts) = rx.recv() {
        let t0 = Instant::now();
        index += 1;
        // A frame of one part is whole; the others are composed only where whole RGBA is needed
        // (PNG frames, ffmpeg).
        let whole_needed = frames_dir.is_some() || (tx.is_some() && kind == EncoderKind::Ffmpeg);
        if parts.len() > 1 && whole_needed {
            parts = vec![Image::side_by_side(&parts)];
        }
        if let Some(dir) = &frames_dir {
            parts[0].write_png(&dir.join(format!("frame_{index:05}.png")))?;
        }
        let msg = match (&tx, kind) {
            (None, _) => None,
            (Some(_), EncoderKind::OpenH264) => {
                let mut yuv = Vec::new();
                converter.convert(parts, &mut yuv);
                Some(Encoded::Yuv(yuv))
            }
            (Some(_), EncoderKind::Ffmpeg) => Some(Encoded::Rgba(parts.swap_remove(0).rgba)),
        };
        busy += t0.elapsed().as_secs_f64();
        if let (Some(tx), Some(msg)) = (&tx, msg) {
            if tx.send(msg).is_err() {
                // The encoder stopped; its own error is reported by `join`.
                break;
            }
        }
    }
    Ok(busy)
}

fn encode_thread(
    rx: Receiver<Encoded>,
    tmp: &Path,
    cfg: &VideoConfig,
) -> Result<(f64, u64), RenderError> {
    let result = match cfg.encoder {
        EncoderKind::OpenH264 => encode_openh264(rx, tmp, cfg),
        EncoderKind::Ffmpeg => encode_ffmpeg(rx, tmp, cfg),
    };
    if result.is_err() {
        let _ = std::fs::remove_file(tmp);
    }
    result
}

fn encode_openh264(
    rx: Receiver<Encoded>,
    tmp: &Path,
    cfg: &VideoConfig,
) -> Result<(f64, u64), RenderError> {
    use openh264::encoder::{
        BitRate, Encoder, EncoderConfig, FrameRate, FrameType, IntraFramePeriod, RateControlMode,
        VuiConfig,
    };
    let enc_err = |e: &dyn std::fmt::Display| RenderError::Encode(format!("openh264: {e}"));
    let config = EncoderConfig::new()
        .bitrate(BitRate::from_bps(cfg.bitrate_bps()))
        .max_frame_rate(FrameRate::from_hz(cfg.fps as f32))
        .rate_control_mode(RateControlMode::Bufferbased)
        .skip_frames(false)
        .intra_frame_period(IntraFramePeriod::from_num_frames(
            (2.0 * cfg.fps).round().max(1.0) as u32,
        ))
        .vui(VuiConfig::bt709());
    let mut encoder = Encoder::with_api_config(openh264::OpenH264API::from_source(), config)
        .map_err(|e| enc_err(&e))?;
    let file = std::fs::File::create(tmp).map_err(|e| RenderError::io(tmp, e))?;
    let mut muxer = muxide::api::MuxerBuilder::new(BufWriter::new(file))
        .video(
            muxide::api::VideoCodec::H264,
            cfg.width,
            cfg.height,
            cfg.fps,
        )
        .with_fast_start(true)
        .build()
        .map_err(|e| RenderError::Encode(format!("muxide: {e}")))?;
    let mut busy = 0.0;
    let mut n = 0usize;
    let mut annex_b = Vec::new();
    while let Ok(msg) = rx.recv() {
        let t0 = Instant::now();
        let Encoded::Yuv(yuv) = msg else {
            return Err(RenderError::Encode("openh264 got an RGBA frame".into()));
        };
        let source =
            openh264::formats::YUVBuffer::from_vec(yuv, cfg.width as usize, cfg.height as usize);
        let bits = encoder.encode(&source).map_err(|e| enc_err(&e))?;
        let key = matches!(bits.frame_type(), FrameType::IDR | FrameType::I);
        annex_b.clear();
        bits.write_vec(&mut annex_b);
        if annex_b.is_empty() {
            return Err(RenderError::Encode(format!(
                "openh264 gave no data for frame {}",
                n + 1
            )));
        }
        muxer
            .write_video(n as f64 / cfg.fps, &annex_b, key)
            .map_err(|e| RenderError::Encode(format!("muxide, frame {}: {e}", n + 1)))?;
        n += 1;
        busy += t0.elapsed().as_secs_f64();
    }
    let t0 = Instant::now();
    if n == 0 {
        return Ok((0.0, 0));
    }
    muxer
        .finish()
        .map_err(|e| RenderError::Encode(format!("muxide: {e}")))?;
    busy += t0.elapsed().as_secs_f64();
    let bytes = std::fs::metadata(tmp).map(|m| m.len()).unwrap_or(0);
    Ok((busy, bytes))
}

fn encode_ffmpeg(
    rx: Receiver<Encoded>,
    tmp: &Path,
    cfg: &VideoConfig,
) -> Result<(f64, u64), RenderError> {
    let mut child = Command::new("ffmpeg")
        .args(["-hide_banner", "-loglevel", "error", "-y", "-f", "rawvideo"])
        .args(["-pix_fmt", "rgba", "-s"])
        .arg(format!("{}x{}", cfg.width, cfg.height))
        .arg("-r")
        .arg(format!("{}", cfg.fps))
        .args(["-i", "-", "-an", "-c:v", "libx264", "-pix_fmt", "yuv420p"])
        .args(["-b:v", &cfg.bitrate_bps().to_string()])
        .args(["-movflags", "+faststart", "-f", "mp4"])
        .arg(tmp)
        .stdin(Stdio::piped())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .map_err(|e| RenderError::Encode(format!("starting ffmpeg: {e}")))?;
    let mut busy = 0.0;
    let mut n = 0usize;
    {
        let mut stdin = child.stdin.take().expect("piped stdin");
        while let Ok(msg) = rx.recv() {
            let t0 = Instant::now();
            let Encoded::Rgba(rgba) = msg else {
                return Err(RenderError::Encode("ffmpeg got a YUV frame".into()));
            };
            if let Err(e) = stdin.write_all(&rgba) {
                drop(stdin);
                let out = child.wait_with_output().ok();
                let msg = out
                    .map(|o| String::from_utf8_lossy(&o.stderr).trim().to_string())
                    .unwrap_or_default();
                return Err(RenderError::Encode(format!(
                    "ffmpeg stopped at frame {}: {e}; {msg}",
                    n + 1
                )));
            }
            n += 1;
            busy += t0.elapsed().as_secs_f64();
        }
    }
    let t0 = Instant::now();
    let out = child
        .wait_with_output()
        .map_err(|e| RenderError::Encode(format!("ffmpeg: {e}")))?;
    busy += t0.elapsed().as_secs_f64();
    if !out.status.success() {
        return Err(RenderError::Encode(format!(
            "ffmpeg failed ({}): {}",
            out.status,
            String::from_utf8_lossy(&out.stderr).trim()
        )));
    }
    if n == 0 {
        return Ok((0.0, 0));
    }
    let bytes = std::fs::metadata(tmp).map(|m| m.len()).unwrap_or(0);
    Ok((busy, bytes))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn i420_of_flat_colours_matches_bt709_limited_range() {
        // Closed forms: white → (235, 128, 128), black → (16, 128, 128), pure red →
        // Y = 16 + 219·0.2126 = 62.6, U = 128 − 112·0.2126/0.9278 = 102.3, V = 240.
        for (rgb, yuv) in [
            ([255u8, 255, 255], [235.0, 128.0, 128.0]),
            ([0, 0, 0], [16.0, 128.0, 128.0]),
            ([255, 0, 0], [62.6, 102.3, 240.0]),
            ([0, 0, 255], [31.8, 240.0, 118.2]),
        ] {
            let rgba: Vec<u8> = (0..16)
                .flat_map(|_| [rgb[0], rgb[1], rgb[2], 255])
                .collect();
            let mut out = Vec::new();
            rgba_to_i420(&rgba, 4, 4, &mut out);
            assert_eq!(out.len(), 16 + 4 + 4);
            for (plane, want) in [
                (&out[..16], yuv[0]),
                (&out[16..20], yuv[1]),
                (&out[20..], yuv[2]),
            ] {
                for &v in plane {
                    assert!((v as f64 - want).abs() <= 1.0, "{rgb:?}: {v} vs {want}");
                }
            }
        }
    }

    /// Each sample of a varied frame against the BT.709 formulas in floating point, at its own place:
    /// Y of its pixel, U and V of its 2×2 block's mean (within 1 level of the fixed point's
    /// rounding), so that a plane or block out of place shows.
    #[test]
    fn i420_of_a_varied_frame_puts_every_sample_in_its_place() {
        let (w, h) = (10usize, 6usize);
        let rgba: Vec<u8> = (0..w * h)
            .flat_map(|i| {
                let (x, y) = (i % w, i / w);
                [
                    (37 * x + 11 * y) as u8,
                    (23 * y * y + 5 * x) as u8,
                    (61 * x * y) as u8,
                    255,
                ]
            })
            .collect();
        let mut out = Vec::new();
        rgba_to_i420(&rgba, w, h, &mut out);
        let (cw, ch) = (w / 2, h / 2);
        assert_eq!(out.len(), w * h + 2 * cw * ch);
        let px = |x: usize, y: usize, k: usize| rgba[(y * w + x) * 4 + k] as f64;
        for y in 0..h {
            for x in 0..w {
                let want = 16.0
                    + 219.0 / 255.0
                        * (0.2126 * px(x, y, 0) + 0.7152 * px(x, y, 1) + 0.0722 * px(x, y, 2));
                let got = out[y * w + x] as f64;
                assert!((got - want).abs() <= 1.0, "Y({x}, {y}): {got} vs {want}");
            }
        }
        for cy in 0..ch {
            for cx in 0..cw {
                let mean = |k: usize| {
                    (px(2 * cx, 2 * cy, k)
                        + px(2 * cx + 1, 2 * cy, k)
                        + px(2 * cx, 2 * cy + 1, k)
                        + px(2 * cx + 1, 2 * cy + 1, k))
                        / 4.0
                };
                let (r, g, b) = (mean(0), mean(1), mean(2));
                let luma = 0.2126 * r + 0.7152 * g + 0.0722 * b;
                let u = (128.0 + 224.0 / 255.0 * (b - luma) / 1.8556).clamp(16.0, 240.0);
                let v = (128.0 + 224.0 / 255.0 * (r - luma) / 1.5748).clamp(16.0, 240.0);
                let (gu, gv) = (
                    out[w * h + cy * cw + cx] as f64,
                    out[w * h + cw * ch + cy * cw + cx] as f64,
                );
                assert!((gu - u).abs() <= 1.0, "U({cx}, {cy}): {gu} vs {u}");
                assert!((gv - v).abs() <= 1.0, "V({cx}, {cy}): {gv} vs {v}");
            }
        }
    }

    #[test]
    fn bad_rates_and_sizes_are_refused_by_name() {
        for fps in [0.0, -1.0, f64::NAN, 1000.0] {
            assert!(validate_fps(fps)
                .unwrap_err()
                .to_string()
                .starts_with("--fps"));
        }
        let cfg = VideoConfig {
            width: 641,
            height: 480,
            fps: 30.0,
            encoder: EncoderKind::OpenH264,
            bitrate: None,
        };
        let e = cfg.validate().unwrap_err().to_string();
        assert!(e.starts_with("--size") && e.contains("even"), "{e}");
        assert!("x264".parse::<EncoderKind>().is_err());
    }
}
