//! `armsim snapshot` and `armsim render`: headless images and videos of a robot.

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

use anyhow::{anyhow, bail, Context, Result};
use armsim_model::RobotModel;
use armsim_render::video::EncoderKind;
use armsim_render::{
    describe, parse_size, render_recording, Antialias, CameraSpec, Gpu, MovieJob, MovieStats,
    Recording, RenderOptions,
};
use clap::Args;

/// Where the camera is: an orbit by default, a look-at with --eye (`snapshot`, `render` and
/// `bench render`).
#[derive(Debug, Clone, Args)]
pub struct ViewArgs {
    /// Orbit azimuth around the target, from +x towards +y [deg; default 45].
    #[arg(long, allow_hyphen_values = true)]
    pub azimuth: Option<f64>,
    /// Orbit elevation above the target [deg, -90 to 90; default 25].
    #[arg(long, allow_hyphen_values = true)]
    pub elevation: Option<f64>,
    /// Eye to target [m; default: the whole robot in view].
    #[arg(long, allow_hyphen_values = true)]
    pub distance: Option<f64>,
    /// The point looked at, X,Y,Z [m; default: the centre of the robot].
    #[arg(long, value_parser = crate::robot_args::parse_vec3, allow_hyphen_values = true)]
    pub target: Option<[f64; 3]>,
    /// Look-at camera from this eye, X,Y,Z [m] (instead of the orbit).
    #[arg(long, value_parser = crate::robot_args::parse_vec3, allow_hyphen_values = true)]
    pub eye: Option<[f64; 3]>,
    /// Vertical field of view [deg; default 40].
    #[arg(long, allow_hyphen_values = true)]
    pub fov: Option<f64>,
}

impl ViewArgs {
    pub fn spec(&self) -> Result<CameraSpec> {
        let spec = CameraSpec {
            azimuth_deg: self.azimuth,
            elevation_deg: self.elevation,
            distance: self.distance,
            target: self.target,
            eye: self.eye,
            fov_deg: self.fov,
        };
        spec.validate()?;
        Ok(spec)
    }
}

/// Camera and look options shared by `snapshot` and `render`.
#[derive(Debug, Clone, Args)]
pub struct CameraArgs {
    #[command(flatten)]
    pub view: ViewArgs,
    /// No shadows.
    #[arg(long)]
    pub no_shadows: bool,
    /// No ground grid.
    #[arg(long)]
    pub no_grid: bool,
    /// The light at the eye, pointing where the camera looks (MuJoCo's headlight), without shadows.
    /// MuJoCo's look: --headlight --no-grid --aa msaa.
    #[arg(long)]
    pub headlight: bool,
    /// Anti-aliasing: auto (4x MSAA on a GPU, the post-process smoothing pass on a software
    /// rasteriser), msaa (4x MSAA where the adapter has it), smooth (the smoothing pass) or off.
    #[arg(long, default_value = "auto", value_parser = parse_antialias)]
    pub aa: Antialias,
    /// How far simplifying a mesh file's triangles may move its surface, in pixels where the robot
    /// comes nearest the camera (0 to 16; 0 draws every mesh as loaded; primitives never change).
    #[arg(long, default_value_t = armsim_render::DEFAULT_DETAIL_PX, allow_hyphen_values = true, value_parser = parse_detail)]
    pub detail: f64,
}

impl CameraArgs {
    pub fn spec(&self) -> Result<CameraSpec> {
        self.view.spec()
    }

    pub fn options(&self, size: (u32, u32)) -> RenderOptions {
        RenderOptions {
            width: size.0,
            height: size.1,
            antialias: self.aa,
            shadows: !self.no_shadows,
            grid: !self.no_grid,
            headlight: self.headlight,
            detail_px: self.detail,
            ..Default::default()
        }
    }
}

/// The largest |joint value| `--q` takes: 1000 rad (159 turns) or, for a prismatic joint, 1000 m.
const JOINT_VALUE_LIMIT: f64 = 1e3;

/// Parses `NAME=RAD`.
pub fn parse_joint_value(s: &str) -> Result<(String, f64), String> {
    match s.split_once('=') {
        Some((name, v)) if !name.is_empty() => match v.trim().parse::<f64>() {
            Ok(x) if x.is_finite() && x.abs() <= JOINT_VALUE_LIMIT => Ok((name.to_string(), x)),
            _ => Err(format!(
                "`{s}`: expected NAME=RADIANS with an angle within ±{JOINT_VALUE_LIMIT} (metres for a \
                 prismatic joint)"
            )),
        },
        _ => Err(format!("`{s}`: expected NAME=RADIANS")),
    }
}

fn parse_antialias(s: &str) -> Result<Antialias, String> {
    s.parse()
}

fn parse_detail(s: &str) -> Result<f64, String> {
    let max = armsim_render::MAX_DETAIL_PX;
    match s.trim().parse::<f64>() {
        Ok(x) if x.is_finite() && (0.0..=max).contains(&x) => Ok(x),
        _ => Err(format!(
            "`{s}`: expected pixels from 0 (every mesh as loaded) to {max}"
        )),
    }
}

/// Opens the GPU (software or real), naming it and how `antialias` smooths edges on it on
/// stderr.
pub fn open_gpu(quiet: bool, antialias: Antialias) -> Result<Arc<Gpu>> {
    let gpu = armsim_render::open()?;
    if !quiet {
        eprintln!("rendering on {}", describe(&gpu.info));
        let is_gl = gpu.info.backend == wgpu_backend_gl();
        if antialias == Antialias::Msaa4 && is_gl {
            eprintln!(
                "note: on the GL backend edges are smoothed by a post-process pass instead of 4x \
                 MSAA (Vulkan has MSAA: install mesa-vulkan-drivers for lavapipe)"
            );
        } else if antialias == Antialias::Auto
            && gpu.info.device_type == armsim_render::DeviceType::Cpu
        {
            eprintln!(
                "note: a software rasteriser: edges are smoothed by a post-process pass (`--aa \
                 msaa` for 4x MSAA{}, about 2x slower here)",
                if is_gl { ", not on GL" } else { "" }
            );
        }
    }
    Ok(Arc::new(gpu))
}

/// The configuration of `model` from `NAME=RAD` pairs, every other joint at 0.
pub fn configuration(model: &RobotModel, values: &[(String, f64)]) -> Result<Vec<f64>> {
    let mut q = vec![0.0; model.dof()];
    for (name, v) in values {
        let Some(i) = model.joint_index(name) else {
            let names: Vec<&str> = model.joints.iter().map(|j| j.name.as_str()).collect();
            bail!(
                "--q {name}={v}: no joint `{name}` in {}; its joints: {}",
                model.source.display(),
                names.join(", ")
            );
        };
        let j = &model.joints[i];
        if j.lower < j.upper && (*v < j.lower || *v > j.upper) {
            eprintln!(
                "warning: --q {name}={v} is outside the joint's limits [{}, {}]",
                j.lower, j.upper
            );
        }
        q[i] = *v;
    }
    Ok(q)
}

fn refuse_existing(path: &Path, force: bool) -> Result<()> {
    if path.exists() && !force {
        bail!("{} exists; pass --force to replace it", path.display());
    }
    Ok(())
}

#[allow(clippy::too_many_arguments)]
pub fn snapshot(
    urdf: &Path,
    package_path: &[(String, PathBuf)],
    q: &[(String, f64)],
    size: &str,
    camera: &CameraArgs,
    out: &Path,
    force: bool,
) -> Result<()> {
    // Every option is checked before the GPU is opened or the mesh files are read.
    let size = parse_size(size)?;
    let spec = camera.spec()?;
    refuse_existing(out, force)?;
    let model = crate::robot_args::load_drawn(urdf, package_path, true)?;
    let q = configuration(&model, q)?;
    let gpu = open_gpu(false, camera.aa)?;
    let img = armsim_render::snapshot(gpu, &model, &q, &spec, camera.options(size))
        .with_context(|| format!("rendering {}", urdf.display()))?;
    img.write_png(out)?;
    println!(
        "armsim snapshot: {} ({}x{}) -> {}",
        model.name,
        size.0,
        size.1,
        out.display()
    );
    Ok(())
}

/// Options of `armsim render`.
pub struct RenderJob<'a> {
    pub run_dir: &'a Path,
    pub out: Option<PathBuf>,
    pub fps: f64,
    pub size: &'a str,
    pub mode: &'a str,
    pub repetition: Option<usize>,
    pub encoder: &'a str,
    pub frames: Option<PathBuf>,
    pub speed: f64,
    pub urdf: Option<PathBuf>,
    pub package_path: &'a [(String, PathBuf)],
    pub camera: &'a CameraArgs,
    pub overlay: bool,
    pub no_chart: bool,
    pub no_ghost: bool,
    pub no_trail: bool,
    pub compare: Option<&'a str>,
    pub force: bool,
}

/// The fuzzy dead band \[deg\] of the run in `run_dir` (its spec.toml's, else Table I's).
fn run_dead_band(run_dir: &Path) -> f64 {
    crate::read_text(&run_dir.join("spec.toml"))
        .ok()
        .and_then(|text| armsim_arm::spec::ExperimentSpec::parse(&text, "spec.toml").ok())
        .map(|spec| spec.fuzzy_dead_band_deg)
        .unwrap_or(armsim_control::FuzzyTable::default().error_deg[0])
}

/// The robot of a run directory: `--urdf` (a URDF or a robot folder), else the robot its
/// `spec.toml` names, with its actuators' and the spec's locked joints (absolute paths since robot
/// folders; older runs' relative folders from here or from the source tree).
fn run_model(
    run_dir: &Path,
    urdf: Option<&Path>,
    package_path: &[(String, PathBuf)],
) -> Result<armsim_model::RobotModel> {
    if let Some(u) = urdf {
        return crate::robot_args::load(u, package_path, true);
    }
    let spec_path = run_dir.join("spec.toml");
    let text = crate::read_text(&spec_path).with_context(|| {
        format!(
            "is {} a directory that `armsim run` wrote?",
            run_dir.display()
        )
    })?;
    let mut spec =
        armsim_arm::spec::ExperimentSpec::parse(&text, &spec_path.display().to_string())?;
    if !spec.robot.exists() {
        if let Some(root) = crate::robot_args::default_urdf()
            .parent()
            .and_then(Path::parent)
            .and_then(Path::parent)
        {
            spec.robot = root.join(&spec.robot);
        }
    }
    let source = spec
        .robot_source(&spec_path.display().to_string(), package_path)
        .map_err(|e| anyhow!("{e}; give the URDF or robot folder with --urdf"))?;
    let locked = source.locked(&spec.locked)?;
    let model = source.load_model(locked)?;
    for w in &model.warnings {
        eprintln!("warning: {w}");
    }
    Ok(model)
}

pub fn render(a: RenderJob<'_>, cancel: &AtomicBool) -> Result<()> {
    if a.run_dir.is_file() {
        bail!(
            "{}: a file: expected a run folder (what `armsim run` writes); to draw a robot at one pose, `armsim snapshot {} --out pose.png`",
            a.run_dir.display(),
            a.run_dir.display()
        );
    }
    if !a.run_dir.exists() {
        bail!(
            "{}: no such folder: expected a run folder (what `armsim run` writes)",
            a.run_dir.display()
        );
    }
    let size = parse_size(a.size)?;
    let spec = a.camera.spec()?;
    let encoder: EncoderKind = a.encoder.parse()?;
    armsim_render::video::validate_fps(a.fps)?;
    let out = match (&a.out, &a.frames) {
        (Some(o), _) => Some(o.clone()),
        (None, Some(_)) => None,
        (None, None) => Some(a.run_dir.join("video.mp4")),
    };
    if let Some(o) = &out {
        refuse_existing(o, a.force)?;
    }
    if let Some(f) = &a.frames {
        if f.exists()
            && std::fs::read_dir(f)
                .map(|mut d| d.next().is_some())
                .unwrap_or(true)
            && !a.force
        {
            bail!(
                "{} exists and is not empty; pass --force to write into it",
                f.display()
            );
        }
    }
    if let Some(list) = a.compare {
        return compare(&a, list, size, spec, encoder, out, cancel);
    }
    let csv = Recording::csv_path(a.run_dir, a.mode, a.repetition)?;
    let recording = Recording::read(&csv)?;
    let model = run_model(a.run_dir, a.urdf.as_deref(), a.package_path)?;
    let caption = a.overlay.then(|| {
        format!(
            "{}   repetition {}   {}",
            a.mode,
            repetition_of(&csv),
            model.name
        )
    });
    let job = movie_job(&a, size, spec, encoder, out.clone(), caption);
    // Every limit is checked before the graphics adapter opens.
    armsim_render::check_movie(&job, recording.duration())?;
    let gpu = open_gpu(false, a.camera.aa)?;
    let stats = movie(gpu, &model, &recording, &job, cancel)?;
    println!(
        "armsim render: {} of {} ({} frames, {}x{} at {} fps) -> {}",
        a.mode,
        csv.display(),
        stats.video.frames,
        size.0,
        size.1,
        a.fps,
        destination(&out, &a.frames)
    );
    print_stats(&stats);
    Ok(())
}

/// The movie `a` asks for: its size, camera, rate, encoder, outputs and overlays, with `caption`.
fn movie_job(
    a: &RenderJob<'_>,
    size: (u32, u32),
    camera: CameraSpec,
    encoder: EncoderKind,
    mp4: Option<PathBuf>,
    caption: Option<String>,
) -> MovieJob {
    MovieJob {
        options: a.camera.options(size),
        camera,
        fps: a.fps,
        speed: a.speed,
        encoder,
        mp4,
        frames_dir: a.frames.clone(),
        caption,
        error_chart: (!a.no_chart).then(|| run_dead_band(a.run_dir)),
        ghost: !a.no_ghost,
        trail: !a.no_trail,
    }
}

/// Where a render went: the MP4, else the frames folder.
fn destination(mp4: &Option<PathBuf>, frames: &Option<PathBuf>) -> String {
    mp4.as_ref()
        .or(frames.as_ref())
        .map(|p| p.display().to_string())
        .unwrap_or_default()
}

/// The repetition number of a `repNN.csv` path (0 if it is not one).
fn repetition_of(csv: &Path) -> usize {
    csv.file_stem()
        .and_then(|s| s.to_str())
        .and_then(|s| s.strip_prefix("rep"))
        .and_then(|s| s.parse::<usize>().ok())
        .unwrap_or(0)
}

/// `armsim render RUN_DIR --compare A,B`: the modes side by side.
fn compare(
    a: &RenderJob<'_>,
    list: &str,
    size: (u32, u32),
    spec: CameraSpec,
    encoder: EncoderKind,
    out: Option<PathBuf>,
    cancel: &AtomicBool,
) -> Result<()> {
    let modes: Vec<&str> = list
        .split(',')
        .map(str::trim)
        .filter(|m| !m.is_empty())
        .collect();
    if !(2..=4).contains(&modes.len()) {
        bail!("--compare {list}: expected 2 to 4 modes separated by commas, e.g. none,nn_fuzzy");
    }
    let mut recordings = Vec::new();
    for m in &modes {
        let csv = Recording::csv_path(a.run_dir, m, a.repetition)?;
        recordings.push((Recording::read(&csv)?, repetition_of(&csv), *m));
    }
    let model = run_model(a.run_dir, a.urdf.as_deref(), a.package_path)?;
    let job = movie_job(
        a,
        size,
        spec,
        encoder,
        out.clone(),
        a.overlay.then(String::new),
    );
    let sides: Vec<(&Recording, String)> = recordings
        .iter()
        .map(|(r, rep, m)| (r, format!("{m}   repetition {rep}   {}", model.name)))
        .collect();
    // The last side sets the video's length; every limit is checked before the adapter opens.
    armsim_render::check_movie(&job, sides.last().map_or(0.0, |(r, _)| r.duration()))?;
    let gpu = open_gpu(false, a.camera.aa)?;
    let stats = compare_movie(gpu, &model, &sides, &job, cancel)?;
    println!(
        "armsim render: {} side by side ({} frames, {}x{} at {} fps) -> {}",
        modes.join(" | "),
        stats.video.frames,
        size.0,
        size.1,
        a.fps,
        destination(&out, &a.frames)
    );
    print_stats(&stats);
    Ok(())
}

/// As [`movie`], the recordings side by side.
pub fn compare_movie(
    gpu: Arc<Gpu>,
    model: &RobotModel,
    sides: &[(&Recording, String)],
    job: &MovieJob,
    cancel: &AtomicBool,
) -> Result<MovieStats> {
    let total = sides
        .last()
        .map(|(r, _)| armsim_render::frame_count(r.duration(), job.fps, job.speed))
        .unwrap_or(1);
    let pb = crate::bar(total as u64, "frames");
    let result = armsim_render::render_comparison(gpu, model, sides, job, cancel, &|done, _| {
        pb.set_position(done as u64)
    });
    pb.finish_and_clear();
    Ok(result?)
}

/// Renders with a progress bar; an interrupt is reported as such.
pub fn movie(
    gpu: Arc<Gpu>,
    model: &RobotModel,
    recording: &Recording,
    job: &MovieJob,
    cancel: &AtomicBool,
) -> Result<MovieStats> {
    let total = armsim_render::frame_count(recording.duration(), job.fps, job.speed);
    let pb = crate::bar(total as u64, "frames");
    let result = render_recording(gpu, model, recording, job, cancel, &|done, _| {
        pb.set_position(done as u64)
    });
    pb.finish_and_clear();
    Ok(result?)
}

pub fn print_stats(s: &MovieStats) {
    let fps = |secs: f64| {
        // Under a millisecond of work in all (ffmpeg's RGBA pass-through): no rate to speak of.
        if secs > 1e-3 {
            format!("{:.0} fps", s.video.frames as f64 / secs)
        } else {
            "–".into()
        }
    };
    println!(
        "  {:.1} s: render {} , colour conversion {}, encoding {} (each stage's own rate); {:.1} MB; \
         {} of {} frames drawn ({:.0}% of their pixels, {:.0}% of their shadow maps), the rest still (repeated)",
        s.wall_s,
        fps(s.render_s),
        fps(s.video.convert_s),
        fps(s.video.encode_s),
        s.video.bytes as f64 / 1e6,
        s.frames_drawn,
        s.frames_drawn + s.frames_repeated,
        100.0 * s.drawn_share,
        100.0 * s.shadow_share
    );
}

fn wgpu_backend_gl() -> armsim_render::Backend {
    armsim_render::Backend::Gl
}

/// `armsim snapshot`'s arguments.
#[derive(Debug, clap::Args)]
pub struct SnapshotArgs {
    /// A URDF or a robot folder (its locked joints merged) [default: robots/ur5/robot.urdf].
    pub urdf: Option<PathBuf>,
    /// A joint angle, NAME=RAD (repeatable; other joints at 0).
    #[arg(long = "q", value_parser = crate::render_cmd::parse_joint_value, allow_hyphen_values = true)]
    pub q: Vec<(String, f64)>,
    /// Where `package://NAME` is (repeatable): NAME=DIR.
    #[arg(long = "package-path", value_parser = crate::robot_args::parse_package_path)]
    pub package_path: Vec<(String, PathBuf)>,
    /// Image size, WIDTHxHEIGHT [px].
    #[arg(long, default_value = "1280x720")]
    pub size: String,
    #[command(flatten)]
    pub camera: crate::render_cmd::CameraArgs,
    /// The PNG to write.
    #[arg(long)]
    pub out: PathBuf,
    /// Replace an existing file.
    #[arg(long)]
    pub force: bool,
}

/// `armsim render`'s arguments.
#[derive(Debug, clap::Args)]
pub struct RenderArgs {
    /// The run directory.
    pub run_dir: PathBuf,
    /// The MP4 to write [default: RUN_DIR/video.mp4; none with only --frames].
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Frames per second.
    #[arg(long, default_value_t = 30.0)]
    pub fps: f64,
    /// Frame size, WIDTHxHEIGHT [px], even sides.
    #[arg(long, default_value = "1280x720")]
    pub size: String,
    /// The compensation mode whose repetition is shown.
    #[arg(long, default_value = "nn_fuzzy")]
    pub mode: String,
    /// The repetition (1-based) [default: the last].
    #[arg(long)]
    pub repetition: Option<usize>,
    /// openh264 (built in) or ffmpeg (from PATH).
    #[arg(long, default_value = "openh264")]
    pub encoder: String,
    /// Also write every frame as PNG into this folder.
    #[arg(long)]
    pub frames: Option<PathBuf>,
    /// Playback speed (2: twice as fast).
    #[arg(long, default_value_t = 1.0)]
    pub speed: f64,
    /// The robot's URDF or robot folder [default: the `robot` of RUN_DIR/spec.toml].
    #[arg(long)]
    pub urdf: Option<PathBuf>,
    /// Where `package://NAME` is (repeatable): NAME=DIR.
    #[arg(long = "package-path", value_parser = crate::robot_args::parse_package_path)]
    pub package_path: Vec<(String, PathBuf)>,
    #[command(flatten)]
    pub camera: crate::render_cmd::CameraArgs,
    /// No caption (time, mode, repetition) in the frames.
    #[arg(long)]
    pub no_overlay: bool,
    /// No strip chart of the joints' tracking errors.
    #[arg(long)]
    pub no_chart: bool,
    /// No translucent reference arm (q_ref) over the arm.
    #[arg(long)]
    pub no_ghost: bool,
    /// No trail of the end effector's last 3 s.
    #[arg(long)]
    pub no_trail: bool,
    /// Modes side by side, synchronised, e.g. none,nn_fuzzy (2 to 4; --mode is not used).
    #[arg(long)]
    pub compare: Option<String>,
    /// Replace an existing video.
    #[arg(long)]
    pub force: bool,
}

/// `armsim snapshot`.
pub fn snapshot_cmd(a: SnapshotArgs) -> Result<()> {
    snapshot(
        &a.urdf.unwrap_or_else(crate::robot_args::default_urdf),
        &a.package_path,
        &a.q,
        &a.size,
        &a.camera,
        &a.out,
        a.force,
    )
}

/// `armsim render`.
pub fn render_cmd(a: RenderArgs, cancel: &AtomicBool) -> Result<()> {
    render(
        RenderJob {
            run_dir: &a.run_dir,
            out: a.out,
            fps: a.fps,
            size: &a.size,
            mode: &a.mode,
            repetition: a.repetition,
            encoder: &a.encoder,
            frames: a.frames,
            speed: a.speed,
            urdf: a.urdf,
            package_path: &a.package_path,
            camera: &a.camera,
            overlay: !a.no_overlay,
            no_chart: a.no_chart,
            no_ghost: a.no_ghost,
            no_trail: a.no_trail,
            compare: a.compare.as_deref(),
            force: a.force,
        },
        cancel,
    )
}
