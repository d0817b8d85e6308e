//! A recorded run to video: sample the joint angles at the frame times, render each frame and
//! push it down the [`crate::video`] pipeline; stop cleanly on a cancel flag.

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

use armsim_model::RobotModel;

use crate::camera::{Camera, CameraSpec};
use crate::error::RenderError;
use crate::gpu::Gpu;
use crate::image::Image;
use crate::recording::Recording;
use crate::renderer::{RenderOptions, Renderer, Stage};
use crate::scene::RobotScene;
use crate::video::{EncoderKind, VideoConfig, VideoStats, VideoWriter};

/// What to make of a recording.
#[derive(Debug, Clone)]
pub struct MovieJob {
    /// Frame look and size.
    pub options: RenderOptions,
    /// The camera (default: framing every sampled pose).
    pub camera: CameraSpec,
    /// Frames per second.
    pub fps: f64,
    /// Playback speed: 2 plays the run twice as fast (half the frames). Default 1.
    pub speed: f64,
    /// The encoder.
    pub encoder: EncoderKind,
    /// The MP4 to write (atomically).
    pub mp4: Option<PathBuf>,
    /// A folder for PNG frames.
    pub frames_dir: Option<PathBuf>,
    /// A caption burnt into each frame after the time (`t = 12.34 s   CAPTION`), e.g. the mode
    /// and repetition; `None`: no overlay.
    pub caption: Option<String>,
    /// A sweep chart of each joint's tracking error, [`CHART_WINDOW`] seconds across, with
    /// this dead band ±\[deg\] marked (`None`: none; also none where the recording has no
    /// `JOINT.e_rad` columns).
    pub error_chart: Option<f64>,
    /// The reference arm (q_ref) drawn translucent over the arm, where the recording has
    /// `JOINT.q_ref_rad` columns.
    pub ghost: bool,
    /// The end effector's path over the last [`TRAIL_WINDOW`] seconds drawn over the frame
    /// ([`crate::trail::draw_trail`]).
    pub trail: bool,
}

/// Seconds of end-effector path the trail shows.
pub const TRAIL_WINDOW: f64 = 3.0;
/// Points per trail.
pub const TRAIL_POINTS: usize = 90;

/// Seconds of tracking error the strip chart shows.
pub const CHART_WINDOW: f64 = 5.0;

/// What a movie took.
#[derive(Debug, Clone, Default)]
pub struct MovieStats {
    /// The writer's figures.
    pub video: VideoStats,
    /// Seconds on the rendering thread (posing, drawing, reading back, queueing).
    pub render_s: f64,
    /// Seconds in all.
    pub wall_s: f64,
    /// Frames (of every side) the GPU drew.
    pub frames_drawn: usize,
    /// Frames (of every side) that repeated that side's last drawn frame, nothing having moved by
    /// [`crate::renderer::REPEAT_TOLERANCE_PX`] of a pixel.
    pub frames_repeated: usize,
    /// Of the drawn frames' pixels, the share rasterised: partial redraws draw only the region
    /// their moved parts can reach (1 with every frame drawn whole).
    pub drawn_share: f64,
    /// Of the drawn frames' shadow maps, the share of texels redrawn (mean over the sides).
    pub shadow_share: f64,
}

/// Frames for a recording of `duration` seconds: `round(duration · fps / speed)`, at least 1.
pub fn frame_count(duration: f64, fps: f64, speed: f64) -> usize {
    ((duration * fps / speed).round() as usize).max(1)
}

/// Renders `recording` of `model` as `job` asks. `progress(done, total)` after each frame;
/// `cancel` stops at the next frame with [`RenderError::Interrupted`] and no partial MP4.
pub fn render_recording(
    gpu: Arc<Gpu>,
    model: &RobotModel,
    recording: &Recording,
    job: &MovieJob,
    cancel: &AtomicBool,
    progress: &dyn Fn(usize, usize),
) -> Result<MovieStats, RenderError> {
    render_sides(
        gpu,
        model,
        &[(recording, job.caption.clone())],
        job,
        cancel,
        progress,
    )
}

/// Renders recordings of `model` side by side in one video, on one clock from their starts: each
/// gets `job.options.width / n` of the frame (the width must divide into even parts), its own
/// caption (`t = …   CAPTION`), ghost, trail and error chart, under one camera framing every
/// recording's poses. The video lasts as long as the last recording (the mode of interest); the
/// others run on the same clock, holding their last pose if shorter, and are cut where longer (PD
/// alone's holds that go on to settle put it behind).
pub fn render_comparison(
    gpu: Arc<Gpu>,
    model: &RobotModel,
    sides: &[(&Recording, String)],
    job: &MovieJob,
    cancel: &AtomicBool,
    progress: &dyn Fn(usize, usize),
) -> Result<MovieStats, RenderError> {
    let n = sides.len() as u32;
    if n == 0 || !job.options.width.is_multiple_of(2 * n) {
        return Err(RenderError::invalid(
            "--size",
            format!(
                "{}x{}: the width must split into {n} even parts for a comparison",
                job.options.width, job.options.height
            ),
        ));
    }
    let sides: Vec<(&Recording, Option<String>)> = sides
        .iter()
        .map(|(r, c)| (*r, job.caption.as_ref().map(|_| c.clone())))
        .collect();
    render_sides(gpu, model, &sides, job, cancel, progress)
}

/// One recording's part of a movie.
struct Side<'a> {
    recording: &'a Recording,
    columns: Vec<usize>,
    renderer: Renderer,
    caption_text: Option<String>,
    caption: Option<crate::overlay::Caption>,
    chart: Option<crate::overlay::ErrorChart>,
    chart_caption: crate::overlay::Caption,
    ghost: bool,
    /// Frames back from the renderer, labelled, not yet written.
    ready: std::collections::VecDeque<Image>,
    /// Frames labelled so far (the next one's index).
    labelled: usize,
    /// Scratch for the trail's forward kinematics.
    trail_ws: armsim_dynamics::Workspace,
    trail_q: Vec<f64>,
}

impl Side<'_> {
    fn time_of(&self, k: usize, job: &MovieJob) -> f64 {
        self.recording.times[0] + k as f64 * job.speed / job.fps
    }

    fn label(&mut self, mut frame: Image, job: &MovieJob, trail: Option<(&RobotScene, &Camera)>) {
        let k = self.labelled;
        self.labelled += 1;
        let t0 = self.recording.times[0];
        let t = self.time_of(k, job);
        if let Some((scene, camera)) = trail {
            let start = (t - TRAIL_WINDOW).max(t0);
            let mut points = Vec::with_capacity(TRAIL_POINTS);
            for i in 0..TRAIL_POINTS {
                let ti = start + (t - start) * i as f64 / (TRAIL_POINTS - 1) as f64;
                self.recording.sample(ti, &self.columns, &mut self.trail_q);
                let p = scene.end_effector_position(&mut self.trail_ws, &self.trail_q);
                points.extend(self.renderer.project(camera, &p));
            }
            let width = (frame.height as f32 / 240.0).max(1.5);
            crate::trail::draw_trail(&mut frame, &points, width);
        }
        if let (Some(c), Some(text)) = (self.caption.as_mut(), self.caption_text.as_ref()) {
            c.draw(&mut frame, &format!("t = {:6.2} s   {text}", t - t0));
        }
        if let Some(chart) = &self.chart {
            let (recording, columns) = (self.recording, &self.columns);
            chart.draw(&mut frame, &mut self.chart_caption, t, &mut |t, out| {
                // Before the recording starts there is nothing to draw.
                if t < t0 {
                    out.clear();
                    out.resize(columns.len(), f64::NAN);
                } else {
                    recording.sample_errors(t, columns, out);
                }
            });
        }
        self.ready.push_back(frame);
    }
}

/// The bounds of every side's poses at 32 instants over the movie's `total` frames, and each
/// recording's columns in the scene's joint order.
#[allow(clippy::type_complexity)] // the bounds and, per side, its columns
fn sampled_bounds(
    scene: &RobotScene,
    sides: &[(&Recording, Option<String>)],
    total: usize,
    job: &MovieJob,
) -> Result<(Vec<crate::scene::Bounds>, Vec<Vec<usize>>), RenderError> {
    let mut ws = scene.workspace();
    let (mut q, mut poses) = (Vec::new(), Vec::new());
    let mut bounds = Vec::new();
    let mut columns_of = Vec::new();
    for (recording, _) in sides {
        let columns = recording.columns_for(scene.joint_names())?;
        let t0 = recording.times[0];
        for s in 0..32 {
            let k = s * (total - 1).max(1) / 31;
            recording.sample(t0 + k as f64 * job.speed / job.fps, &columns, &mut q);
            scene.pose(&mut ws, &q, &mut poses);
            bounds.extend(scene.bounds(&poses));
        }
        columns_of.push(columns);
    }
    Ok((bounds, columns_of))
}

/// What the movie cost and how much of it was drawn.
fn movie_stats(parts: &[Side], video: VideoStats, render_s: f64, start: Instant) -> MovieStats {
    MovieStats {
        video,
        render_s,
        wall_s: start.elapsed().as_secs_f64(),
        frames_drawn: parts.iter().map(|p| p.renderer.frames_drawn()).sum(),
        frames_repeated: parts.iter().map(|p| p.renderer.frames_repeated()).sum(),
        drawn_share: {
            let (drawn, whole) = parts.iter().fold((0u64, 0u64), |(d, a), p| {
                let o = p.renderer.options();
                (
                    d + p.renderer.pixels_drawn(),
                    a + p.renderer.frames_drawn() as u64 * o.width as u64 * o.height as u64,
                )
            });
            drawn as f64 / whole.max(1) as f64
        },
        shadow_share: parts.iter().map(|p| p.renderer.shadow_share()).sum::<f64>()
            / parts.len().max(1) as f64,
    }
}

/// Checks `job` for a recording of `duration` seconds before anything is drawn (camera, size,
/// speed, the encoder's limits and the ceiling on frames,
/// [`armsim_output::limits::MAX_VIDEO_FRAMES`]); returns the video's config.
pub fn check_movie(job: &MovieJob, duration: f64) -> Result<VideoConfig, RenderError> {
    job.camera.validate()?;
    job.options.validate("--size")?;
    if !(job.speed.is_finite() && job.speed > 0.0 && job.speed <= 1e4) {
        return Err(RenderError::invalid(
            "--speed",
            format!(
                "{}: expected a positive playback speed of at most 10000",
                job.speed
            ),
        ));
    }
    let config = VideoConfig {
        width: job.options.width,
        height: job.options.height,
        fps: job.fps,
        encoder: job.encoder,
        bitrate: None,
    };
    config.validate()?;
    if job.mp4.is_some() {
        config.validate_encoder_size()?;
    }
    let frames = duration * job.fps / job.speed;
    armsim_output::limits::Ceiling::check(
        "video frames",
        frames,
        armsim_output::limits::MAX_VIDEO_FRAMES,
        &format!(
            "a recording of {duration} s at {} fps and --speed {}: raise --speed or lower --fps",
            job.fps, job.speed
        ),
    )
    .map_err(|e| RenderError::invalid("--speed", e.to_string()))?;
    Ok(config)
}

// Long: the frame loop of a side-by-side video: per frame each side's pose, ghost, trail and
// strip chart, the partial redraw and the encoder, which share the frame's cancel and progress.
fn render_sides(
    gpu: Arc<Gpu>,
    model: &RobotModel,
    sides: &[(&Recording, Option<String>)],
    job: &MovieJob,
    cancel: &AtomicBool,
    progress: &dyn Fn(usize, usize),
) -> Result<MovieStats, RenderError> {
    let start = Instant::now();
    let duration = sides.last().map_or(0.0, |(r, _)| r.duration());
    let config = check_movie(job, duration)?;
    let scene = RobotScene::new(model)?;
    // The last side's recording sets the length (the mode of interest, after its baseline); the
    // others run on the same clock and hold their last pose if they are shorter.
    let total = sides
        .last()
        .map(|(r, _)| frame_count(r.duration(), job.fps, job.speed))
        .unwrap_or(1);
    let part = RenderOptions {
        width: job.options.width / sides.len().max(1) as u32,
        ..job.options
    };
    // Frame the union of every recording's poses at 32 instants so that the whole motion stays in
    // view.
    let (bounds, columns_of) = sampled_bounds(&scene, sides, total, job)?;
    let mut ws = scene.workspace();
    let (mut q, mut poses) = (Vec::new(), Vec::new());
    let stage = Stage::covering(&bounds);
    let camera = job
        .camera
        .resolve_box(stage.lo, stage.hi, part.width as f64 / part.height as f64);
    let mut parts: Vec<Side> = Vec::new();
    for ((recording, caption_text), columns) in sides.iter().zip(columns_of) {
        let chart = job
            .error_chart
            .filter(|_| recording.errors.is_some())
            .map(|dead_band| {
                // One scale for every side, so that the charts compare.
                let largest = sides
                    .iter()
                    .filter_map(|(r, _)| r.errors.as_ref())
                    .flatten()
                    .flat_map(|row| columns.iter().map(move |&c| row[c].abs()))
                    .fold(0.0_f64, f64::max)
                    .to_degrees();
                crate::overlay::ErrorChart {
                    window: CHART_WINDOW,
                    dead_band,
                    full_scale: largest.max(2.0 * dead_band),
                    joints: scene.joint_names().to_vec(),
                    origin: recording.times[0],
                }
            });
        parts.push(Side {
            recording,
            renderer: Renderer::new(gpu.clone(), &scene, part, stage)?,
            caption: caption_text
                .as_ref()
                .map(|_| crate::overlay::Caption::for_height(part.height)),
            caption_text: caption_text.clone(),
            chart,
            chart_caption: crate::overlay::Caption::new((part.height as f32 / 50.0).max(9.0)),
            ghost: job.ghost && recording.q_ref.is_some(),
            columns,
            ready: Default::default(),
            labelled: 0,
            trail_ws: scene.workspace(),
            trail_q: Vec::new(),
        });
    }
    let mut writer = VideoWriter::create(job.mp4.as_deref(), job.frames_dir.as_deref(), config)?;
    let (mut q_ref, mut ghost_poses) = (Vec::new(), Vec::new());
    let mut render_s = 0.0;
    let write_ready =
        |parts: &mut Vec<Side>, writer: &mut VideoWriter| -> Result<(), RenderError> {
            while parts.iter().all(|p| !p.ready.is_empty()) {
                let frames: Vec<Image> = parts
                    .iter_mut()
                    .map(|p| p.ready.pop_front().expect("checked"))
                    .collect();
                // The sides go to the writer as they are: the conversion composes them while it
                // reads them, so the frame is never copied into one image here.
                writer.push_parts(frames)?;
                progress(writer.frames(), total);
            }
            Ok(())
        };
    for k in 0..total {
        if cancel.load(Ordering::SeqCst) {
            return Err(RenderError::Interrupted {
                frames: writer.frames(),
                total,
            });
        }
        let t = Instant::now();
        for side in parts.iter_mut() {
            let time = side.time_of(k, job);
            side.recording.sample(time, &side.columns, &mut q);
            scene.pose(&mut ws, &q, &mut poses);
            let done = if side.ghost {
                side.recording
                    .sample_reference(time, &side.columns, &mut q_ref);
                scene.pose(&mut ws, &q_ref, &mut ghost_poses);
                side.renderer
                    .submit_with_ghost(&camera, &poses, Some(&ghost_poses))?
            } else {
                side.renderer.submit(&camera, &poses)?
            };
            if let Some(frame) = done {
                side.label(frame, job, job.trail.then_some((&scene, &camera)));
            }
        }
        render_s += t.elapsed().as_secs_f64();
        write_ready(&mut parts, &mut writer)?;
    }
    let t = Instant::now();
    for side in parts.iter_mut() {
        for frame in side.renderer.flush()? {
            side.label(frame, job, job.trail.then_some((&scene, &camera)));
        }
    }
    render_s += t.elapsed().as_secs_f64();
    write_ready(&mut parts, &mut writer)?;
    if cancel.load(Ordering::SeqCst) {
        return Err(RenderError::Interrupted {
            frames: writer.frames(),
            total,
        });
    }
    let video = writer.finish()?;
    Ok(movie_stats(&parts, video, render_s, start))
}
