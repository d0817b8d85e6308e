//! `armsim bench render`: the headless renderer's frames per second per look and size, with the
//! fraction of the frame the robot covers, so that a comparison with another renderer
//! (scripts/compare_mujoco.py) can show that both draw the same robot as large.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::Result;
use armsim_model::RobotModel;
use armsim_render::{
    Antialias, Camera, Image, RenderOptions, Renderer, RobotScene, DEFAULT_DETAIL_PX,
};
use serde_json::json;

/// `armsim bench render [URDF] [OPTIONS]`.
#[derive(Debug, clap::Args)]
pub struct RenderBenchArgs {
    /// The URDF [default: robots/ur5/robot.urdf].
    pub urdf: Option<PathBuf>,
    /// Where `package://NAME/...` meshes are, NAME=DIR (repeatable; then ROS_PACKAGE_PATH).
    #[arg(long = "package-path", value_parser = crate::robot_args::parse_package_path)]
    pub package_path: Vec<(String, PathBuf)>,
    /// Frames per case.
    #[arg(long, default_value_t = 150)]
    pub frames: usize,
    /// Frame sizes, WxH, comma-separated.
    #[arg(long, default_value = "640x480,1280x720")]
    pub sizes: String,
    /// The poses: `first` sweeps the first joint about the UR5's home pose (q_0 = home_0 +
    /// 0.5 sin(0.05 k)); `all` sweeps every joint about zero, q_i = 0.5 sin(0.05 k + i), as
    /// scripts/compare_mujoco.py poses MuJoCo's model.
    #[arg(long, default_value = "first", value_parser = ["first", "all"])]
    pub sweep: String,
    /// The looks to time, comma-separated keys [default: all]: default, loaded (the default look
    /// with every mesh as loaded), msaa, smooth, off, no-shadows, mujoco, headlight, cheapest.
    #[arg(long)]
    pub looks: Option<String>,
    #[command(flatten)]
    pub view: crate::render_cmd::ViewArgs,
    /// Print JSON only.
    #[arg(long)]
    pub json: bool,
}

/// One look the bench times.
#[derive(Debug, Clone, Copy)]
pub struct BenchLook {
    /// Its key for `--looks`.
    pub key: &'static str,
    /// How the look is named in the table and the JSON.
    pub name: &'static str,
    pub shadows: bool,
    pub grid: bool,
    pub headlight: bool,
    pub antialias: Antialias,
    /// [`RenderOptions::detail_px`].
    pub detail_px: f64,
}

const fn look(
    key: &'static str,
    name: &'static str,
    (shadows, grid, headlight): (bool, bool, bool),
    antialias: Antialias,
) -> BenchLook {
    BenchLook {
        key,
        name,
        shadows,
        grid,
        headlight,
        antialias,
        detail_px: DEFAULT_DETAIL_PX,
    }
}

/// The looks `armsim bench render` times, the default first.
#[rustfmt::skip]
pub const LOOKS: [BenchLook; 9] = [
    look("default", "default (shadows, grid, --aa auto)", (true, true, false), Antialias::Auto),
    BenchLook {
        detail_px: 0.0,
        ..look("loaded", "default, meshes as loaded (--detail 0)", (true, true, false), Antialias::Auto)
    },
    look("msaa", "shadows, grid, --aa msaa", (true, true, false), Antialias::Msaa4),
    look("smooth", "shadows, grid, --aa smooth", (true, true, false), Antialias::Smooth),
    look("off", "shadows, grid, --aa off", (true, true, false), Antialias::Off),
    look("no-shadows", "no shadows, --aa smooth", (false, true, false), Antialias::Smooth),
    look("mujoco", "MuJoCo's (--headlight, no grid, --aa msaa)", (false, false, true), Antialias::Msaa4),
    look("headlight", "--headlight, no grid, --aa auto", (false, false, true), Antialias::Auto),
    look("cheapest", "no shadows, no grid, --aa off", (false, false, false), Antialias::Off),
];

/// The poses of frame `k`: see [`RenderBenchArgs::sweep`].
fn sweep_pose(all: bool, home: &[f64], k: usize, q: &mut [f64]) {
    let phase = 0.05 * k as f64;
    for (i, qi) in q.iter_mut().enumerate() {
        *qi = if all {
            0.5 * (phase + i as f64).sin()
        } else if i == 0 {
            home[0] + 0.5 * phase.sin()
        } else {
            home[i]
        };
    }
}

/// The two renderers that measure the robot's share of a `size` frame: without anti-aliasing,
/// shadows or grid, over a black and over a white background.
fn fraction_renderers(
    gpu: &std::sync::Arc<armsim_render::Gpu>,
    scene: &RobotScene,
    stage: armsim_render::Stage,
    size: (u32, u32),
) -> Result<[Renderer; 2]> {
    let make = |background: [f32; 3]| -> Result<Renderer> {
        let options = RenderOptions {
            width: size.0,
            height: size.1,
            shadows: false,
            grid: false,
            headlight: true,
            antialias: Antialias::Off,
            background,
            ..Default::default()
        };
        Ok(Renderer::new(gpu.clone(), scene, options, stage)?)
    };
    Ok([make([0.0; 3])?, make([1.0; 3])?])
}

/// The fraction of the frame the robot covers at `poses`, drawn by [`fraction_renderers`]: a
/// pixel is the robot's where both frames agree (the robot's shading does not depend on the
/// background; without anti-aliasing no pixel is part robot).
fn robot_fraction(
    [black, white]: &mut [Renderer; 2],
    camera: &Camera,
    poses: &[nalgebra::Matrix4<f64>],
) -> Result<f64> {
    let (black, white): (Image, Image) =
        (black.render(camera, poses)?, white.render(camera, poses)?);
    let robot = black
        .rgba
        .chunks_exact(4)
        .zip(white.rgba.chunks_exact(4))
        .filter(|(a, b)| a[..3] == b[..3])
        .count();
    Ok(robot as f64 / (black.width as f64 * black.height as f64))
}

/// Times each look at each size on `model`: frames per second of render only (posed, drawn and
/// read back) and of render + encode (openh264 + muxide through the threaded pipeline), and the
/// robot's pixel fraction per size (the mean over the first, middle and last frame's poses).
pub fn bench_render(
    model: &RobotModel,
    sizes: &[(u32, u32)],
    frames: usize,
    looks: &[BenchLook],
    view: &armsim_render::CameraSpec,
    sweep_all: bool,
) -> Result<serde_json::Value> {
    use armsim_render::video::{EncoderKind, VideoConfig, VideoWriter};
    let gpu = std::sync::Arc::new(armsim_render::open()?);
    let scene = RobotScene::new(model)?;
    let mut ws = scene.workspace();
    let n = model.dof();
    let home: Vec<f64> = (0..n)
        .map(|i| [0.0, -0.8, 1.2, -1.0, -std::f64::consts::FRAC_PI_2, 0.0][i % 6])
        .collect();
    let mut q = vec![0.0; n];
    sweep_pose(sweep_all, &home, 0, &mut q);
    let mut poses = Vec::new();
    scene.pose(&mut ws, &q, &mut poses);
    let stage = Renderer::stage_for(&scene, &poses);
    let mut cases = Vec::new();
    let mut fractions = Vec::new();
    for &(w, h) in sizes {
        let camera = view.resolve_box(stage.lo, stage.hi, w as f64 / h as f64);
        let mut fraction = 0.0;
        let mut pair = fraction_renderers(&gpu, &scene, stage, (w, h))?;
        for k in [0, frames / 2, frames.saturating_sub(1)] {
            sweep_pose(sweep_all, &home, k, &mut q);
            scene.pose(&mut ws, &q, &mut poses);
            fraction += robot_fraction(&mut pair, &camera, &poses)? / 3.0;
        }
        fractions.push(json!({"size": format!("{w}x{h}"), "robot_pixel_fraction": fraction}));
        for l in looks {
            let options = RenderOptions {
                width: w,
                height: h,
                shadows: l.shadows,
                grid: l.grid,
                headlight: l.headlight,
                antialias: l.antialias,
                detail_px: l.detail_px,
                ..Default::default()
            };
            let mut r = Renderer::new(gpu.clone(), &scene, options, stage)?;
            // Every frame drawn whole: the rasteriser's rate, as a renderer without partial
            // redraws (MuJoCo's, say) has it.
            r.set_partial_redraw(false);
            let mut frame = |r: &mut Renderer, k: usize| -> Result<Option<Image>> {
                sweep_pose(sweep_all, &home, k, &mut q);
                scene.pose(&mut ws, &q, &mut poses);
                Ok(r.submit(&camera, &poses)?)
            };
            // Warm-up (pipelines compile on first use).
            for k in 0..5 {
                frame(&mut r, k)?;
            }
            r.flush()?;
            let t = Instant::now();
            for k in 0..frames {
                frame(&mut r, k)?;
            }
            r.flush()?;
            let render_fps = frames as f64 / t.elapsed().as_secs_f64();
            let dir = tempfile::tempdir()?;
            let mp4 = dir.path().join("bench.mp4");
            let cfg = VideoConfig {
                width: w,
                height: h,
                fps: 30.0,
                encoder: EncoderKind::OpenH264,
                bitrate: None,
            };
            let mut writer = VideoWriter::create(Some(&mp4), None, cfg)?;
            let t = Instant::now();
            for k in 0..frames {
                if let Some(img) = frame(&mut r, k)? {
                    writer.push(img)?;
                }
            }
            for img in r.flush()? {
                writer.push(img)?;
            }
            let stats = writer.finish()?;
            let wall = t.elapsed().as_secs_f64();
            cases.push(json!({
                "size": format!("{w}x{h}"),
                "key": l.key,
                "look": l.name,
                "samples": r.samples(),
                "triangles_drawn": r.triangles(),
                "edge_smoothing": r.edge_smoothing().describe(),
                "render_fps": render_fps,
                "render_encode_fps": frames as f64 / wall,
                "convert_fps": frames as f64 / stats.convert_s.max(1e-9),
                "encode_fps": frames as f64 / stats.encode_s.max(1e-9),
            }));
        }
    }
    Ok(json!({
        "adapter": armsim_render::describe(&gpu.info),
        "frames": frames,
        "triangles": scene
            .drawables
            .iter()
            .map(|d| scene.meshes[d.mesh].indices.len() / 3)
            .sum::<usize>(),
        "sizes": fractions,
        "cases": cases,
    }))
}

/// Parses `--sizes`.
fn parse_sizes(s: &str) -> Result<Vec<(u32, u32)>> {
    s.split(',')
        .map(|one| Ok(armsim_render::parse_size(one.trim())?))
        .collect()
}

/// `armsim bench render`.
pub fn render_cmd(a: RenderBenchArgs) -> Result<()> {
    let urdf = a.urdf.unwrap_or_else(crate::robot_args::default_urdf);
    let sizes = parse_sizes(&a.sizes).map_err(|e| anyhow::anyhow!("--sizes: {e}"))?;
    let view = a.view.spec()?;
    let model = crate::robot_args::load_drawn(&urdf, &a.package_path, !a.json)?;
    let looks: Vec<BenchLook> = match &a.looks {
        None => LOOKS.to_vec(),
        Some(list) => list
            .split(',')
            .map(|key| {
                let known = LOOKS.iter().find(|l| l.key == key.trim()).copied();
                known.ok_or_else(|| {
                    let keys: Vec<&str> = LOOKS.iter().map(|l| l.key).collect();
                    anyhow::anyhow!(
                        "--looks: `{key}` is not a look; expected some of {}",
                        keys.join(", ")
                    )
                })
            })
            .collect::<Result<_>>()?,
    };
    let value = bench_render(
        &model,
        &sizes,
        a.frames.max(1),
        &looks,
        &view,
        a.sweep == "all",
    )?;
    if a.json {
        println!("{}", serde_json::to_string(&value)?);
        return Ok(());
    }
    println!(
        "armsim bench render: {} ({} triangles) on {}, {} frames per case",
        urdf.display(),
        value["triangles"],
        value["adapter"].as_str().unwrap_or(""),
        a.frames
    );
    for s in value["sizes"].as_array().into_iter().flatten() {
        println!(
            "  {}: the robot covers {:.1}% of the frame",
            s["size"].as_str().unwrap_or(""),
            100.0 * s["robot_pixel_fraction"].as_f64().unwrap_or(f64::NAN)
        );
    }
    println!("  size      look                                        edges             triangles   render fps   render+encode fps   (convert, encode alone)");
    for c in value["cases"].as_array().into_iter().flatten() {
        println!(
            "  {:<9} {:<43} {:<16} {:>10} {:>12.0}   {:>17.0}   ({:.0}, {:.0})",
            c["size"].as_str().unwrap_or(""),
            c["look"].as_str().unwrap_or(""),
            c["edge_smoothing"].as_str().unwrap_or(""),
            c["triangles_drawn"],
            c["render_fps"].as_f64().unwrap_or(f64::NAN),
            c["render_encode_fps"].as_f64().unwrap_or(f64::NAN),
            c["convert_fps"].as_f64().unwrap_or(f64::NAN),
            c["encode_fps"].as_f64().unwrap_or(f64::NAN)
        );
    }
    Ok(())
}
