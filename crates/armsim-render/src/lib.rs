//! # armsim-render
//!
//! Headless rendering of URDF robots with wgpu: no window, no surface, no GPU needed (Mesa's
//! llvmpipe through GL, or lavapipe through Vulkan, serve on machines without one; a real GPU is
//! used when present). A [`RobotScene`] holds the robot's visuals (tessellated primitives and
//! meshes read once from STL, COLLADA and OBJ files); a [`Renderer`] draws it at a joint
//! configuration with depth, anti-aliasing ([`Antialias`]: 4× MSAA on a GPU, a post-process
//! smoothing pass on a software rasteriser), a directional light with ambient, shadows and a
//! ground grid, and reads the frame back as RGBA8. [`video`] turns a sequence of frames into H.264 in
//! MP4 (openh264 + muxide, no system packages), through `ffmpeg` on request, or into PNG files,
//! with rendering, colour conversion and encoding on separate threads.
//!
//! It is not an interactive viewer and has no textures or reflections, and its only transparency is
//! the one-layer reference ("ghost") arm: colours come from URDF materials and from mesh files'
//! diffuse colours.

mod camera;
mod dirty;
mod error;
mod geometry;
mod gpu;
mod i420;
mod image;
mod movie;
mod overlay;
mod pipelines;
mod recording;
mod renderer;
mod scene;
mod simplify;
pub mod smoothing;
mod solid;
mod trail;
pub mod video;

pub use camera::{Camera, CameraSpec, DEFAULT_AZIMUTH_DEG, DEFAULT_ELEVATION_DEG, DEFAULT_FOV_DEG};
pub use error::RenderError;
pub use geometry::{
    box_mesh, capsule_mesh, cylinder_mesh, is_placeholder_material, sphere_mesh, MeshCache,
    SubMesh, TriMesh, Vertex,
};
pub use gpu::{backends_from_env, describe, open, open_with, Gpu};
pub use image::{temp_path, write_atomic, Image};
pub use movie::{
    check_movie, frame_count, render_comparison, render_recording, MovieJob, MovieStats,
    TRAIL_POINTS, TRAIL_WINDOW,
};
pub use overlay::Caption;
pub use recording::Recording;
pub use renderer::{
    parse_size, Antialias, EdgeSmoothing, RenderOptions, Renderer, Stage, DEFAULT_DETAIL_PX,
    GHOST_COLOR, MAX_DETAIL_PX, MAX_SIZE, MIN_SIZE,
};
pub use scene::{srgb_to_linear, Bounds, Drawable, RobotScene, DEFAULT_COLOR};
pub use trail::{draw_trail, TRAIL_COLOR};

use std::sync::Arc;

/// wgpu's backend names, for callers that report the adapter.
pub use wgpu::{Backend, Backends, DeviceType};

/// Renders `model` at `q` (one angle per joint, in the model's order) with `camera`: the whole
/// snapshot path in one call.
pub fn snapshot(
    gpu: Arc<Gpu>,
    model: &armsim_model::RobotModel,
    q: &[f64],
    camera: &CameraSpec,
    options: RenderOptions,
) -> Result<Image, RenderError> {
    render_still(gpu, model, q, None, camera, options)
}

/// As [`snapshot`], with the reference arm at `q_ref` drawn translucent ([`GHOST_COLOR`]) over the
/// arm at `q`; framed on the arm at `q`.
pub fn snapshot_with_ghost(
    gpu: Arc<Gpu>,
    model: &armsim_model::RobotModel,
    q: &[f64],
    q_ref: &[f64],
    camera: &CameraSpec,
    options: RenderOptions,
) -> Result<Image, RenderError> {
    render_still(gpu, model, q, Some(q_ref), camera, options)
}

fn render_still(
    gpu: Arc<Gpu>,
    model: &armsim_model::RobotModel,
    q: &[f64],
    q_ref: Option<&[f64]>,
    camera: &CameraSpec,
    options: RenderOptions,
) -> Result<Image, RenderError> {
    camera.validate()?;
    options.validate("--size")?;
    let scene = RobotScene::new(model)?;
    let mut ws = scene.workspace();
    let (mut poses, mut ghost) = (Vec::new(), Vec::new());
    scene.pose(&mut ws, q, &mut poses);
    if let Some(q_ref) = q_ref {
        scene.pose(&mut ws, q_ref, &mut ghost);
    }
    let stage = Renderer::stage_for(&scene, &poses);
    let cam = camera.resolve_box(
        stage.lo,
        stage.hi,
        options.width as f64 / options.height as f64,
    );
    let mut r = Renderer::new(gpu, &scene, options, stage)?;
    r.render_with_ghost(&cam, &poses, q_ref.map(|_| ghost.as_slice()))
}
