//! A recorded run to video: sample the joint angles at the frame times, render each frame and
//! push it down the [`crate::video`] pipeline; stop cleanly on a cancel flag.

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

use armsim_model::RobotModel;

use crate::camera::CameraSpec;
use crate::error::RenderError;
use crate::gpu::Gpu;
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
}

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
    let start = Instant::now();
    job.camera.validate()?;
    job.options.validate("--size")?;
    if !(job.speed.is_finite() && job.speed > 0.0) {
        return Err(RenderError::invalid(
            "--speed",
            format!("{}: expected a positive playback speed", job.speed),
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
    let scene = RobotScene::new(model)?;
    let columns = recording.columns_for(scene.joint_names())?;
    let total = frame_count(recording.duration(), job.fps, job.speed);
    let t0 = recording.times[0];
    let time_of = |k: usize| t0 + k as f64 * job.speed / job.fps;

    // Frame the union of the poses at 32 instants so that the whole motion stays in view.
    let mut ws = scene.workspace();
    let (mut q, mut poses) = (Vec::new(), Vec::new());
    let bounds: Vec<_> = (0..32)
        .filter_map(|s| {
            recording.sample(time_of(s * (total - 1).max(1) / 31), &columns, &mut q);
            scene.pose(&mut ws, &q, &mut poses);
            scene.bounds(&poses)
        })
        .collect();
    let stage = Stage::covering(&bounds);
    let camera = job.camera.resolve_box(
        stage.lo,
        stage.hi,
        job.options.width as f64 / job.options.height as f64,
    );
    let mut renderer = Renderer::new(gpu, &scene, job.options, stage)?;
    let mut writer = VideoWriter::create(job.mp4.as_deref(), job.frames_dir.as_deref(), config)?;
    let mut caption = job
        .caption
        .as_ref()
        .map(|_| crate::overlay::Caption::for_height(job.options.height));
    let chart = job
        .error_chart
        .filter(|_| recording.errors.is_some())
        .map(|dead_band| {
            let largest = recording
                .errors
                .iter()
                .flatten()
                .flat_map(|row| columns.iter().map(move |&c| row[c].abs()))
                .fold(0.0_f64, f64::max)
                .to_degrees();
            crate::overlay::ErrorChart {
                window: CHART_WINDOW,
                dead_band,
                full_scale: largest.max(2.0 * dead_band),
                joints: scene.joint_names().to_vec(),
                origin: t0,
            }
        });
    let mut chart_caption =
        crate::overlay::Caption::new((job.options.height as f32 / 50.0).max(9.0));
    let mut label = |frame: &mut crate::image::Image, k: usize| {
        if let (Some(c), Some(text)) = (caption.as_mut(), job.caption.as_ref()) {
            let t = time_of(k) - t0;
            c.draw(frame, &format!("t = {t:6.2} s   {text}"));
        }
        if let Some(chart) = &chart {
            chart.draw(frame, &mut chart_caption, time_of(k), &mut |t, out| {
                // Before the recording starts there is nothing to draw.
                if t < t0 {
                    out.clear();
                    out.resize(columns.len(), f64::NAN);
                } else {
                    recording.sample_errors(t, &columns, out);
                }
            });
        }
    };
    let ghost = job.ghost && recording.q_ref.is_some();
    let (mut q_ref, mut ghost_poses) = (Vec::new(), Vec::new());
    let mut render_s = 0.0;
    for k in 0..total {
        if cancel.load(Ordering::SeqCst) {
            return Err(RenderError::Interrupted {
                frames: writer.frames(),
                total,
            });
        }
        let t = Instant::now();
        recording.sample(time_of(k), &columns, &mut q);
        scene.pose(&mut ws, &q, &mut poses);
        let done = if ghost {
            recording.sample_reference(time_of(k), &columns, &mut q_ref);
            scene.pose(&mut ws, &q_ref, &mut ghost_poses);
            renderer.submit_with_ghost(&camera, &poses, Some(&ghost_poses))?
        } else {
            renderer.submit(&camera, &poses)?
        };
        render_s += t.elapsed().as_secs_f64();
        if let Some(mut frame) = done {
            label(&mut frame, writer.frames());
            writer.push(frame)?;
            progress(writer.frames(), total);
        }
    }
    let t = Instant::now();
    let rest = renderer.flush()?;
    render_s += t.elapsed().as_secs_f64();
    for mut frame in rest {
        label(&mut frame, writer.frames());
        writer.push(frame)?;
        progress(writer.frames(), total);
    }
    if cancel.load(Ordering::SeqCst) {
        return Err(RenderError::Interrupted {
            frames: writer.frames(),
            total,
        });
    }
    let video = writer.finish()?;
    Ok(MovieStats {
        video,
        render_s,
        wall_s: start.elapsed().as_secs_f64(),
    })
}
