//! The offscreen renderer: a shadow pass, then the lit robot and the ground grid into a
//! multisampled sRGB target with depth, resolved and read back as RGBA8. No window, no surface.
//! Within a video, a frame whose poses did not move is the last drawn one again, and one under the
//! same camera, light and look redraws only the region its moved parts can reach
//! ([`crate::dirty`]), in the frame and in the shadow map.

use std::collections::VecDeque;
use std::sync::{Arc, Mutex};

use bytemuck::{Pod, Zeroable};
use nalgebra::{Matrix4, Vector3};

use crate::camera::{orthographic, Camera};
use crate::dirty::{MeshBox, Rect, ScreenBounds, ShadowSweep};
use crate::error::RenderError;
use crate::gpu::Gpu;
use crate::image::Image;
use crate::pipelines;
use crate::scene::{srgb_to_linear, RobotScene};

/// The reference arm's colour, sRGB, and its opacity.
pub const GHOST_COLOR: [f32; 4] = [0.25, 0.8, 1.0, 0.4];

/// Largest side of a frame \[px\].
pub const MAX_SIZE: u32 = 8192;
/// Smallest side of a frame \[px\].
pub const MIN_SIZE: u32 = 16;
/// [`RenderOptions::detail_px`]'s default \[px\].
pub const DEFAULT_DETAIL_PX: f64 = 0.5;
/// The largest [`RenderOptions::detail_px`] accepted \[px\].
pub const MAX_DETAIL_PX: f64 = 16.0;

/// How frames look.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RenderOptions {
    /// Width \[px\].
    pub width: u32,
    /// Height \[px\].
    pub height: u32,
    /// How edges are smoothed. Default [`Antialias::Auto`].
    pub antialias: Antialias,
    /// Shadows from the directional light. Default true.
    pub shadows: bool,
    /// The ground grid. Default true.
    pub grid: bool,
    /// Background colour, sRGB. Default a light blue-grey.
    pub background: [f32; 3],
    /// Side of the shadow map \[texels\]. Default 1024.
    pub shadow_map_size: u32,
    /// The light at the eye, pointing where the camera looks (MuJoCo's headlight), instead of the
    /// default light from behind the camera's shoulder. A headlight casts no visible shadows (each
    /// falls straight behind what casts it), so none are drawn under it, whatever `shadows` says.
    /// MuJoCo's look is `headlight` with no shadows, no grid and 4x MSAA. Default false.
    pub headlight: bool,
    /// How far simplifying a mesh read from a file may move its surface, in pixels where the
    /// scene (its stage's bounding sphere) comes nearest the camera; 0 draws every mesh as loaded.
    /// A dense mesh then draws fewer triangles ([`crate::simplify`]); primitives draw as
    /// tessellated. Default 0.5.
    pub detail_px: f64,
}

impl Default for RenderOptions {
    fn default() -> Self {
        RenderOptions {
            width: 1280,
            height: 720,
            antialias: Antialias::Auto,
            shadows: true,
            grid: true,
            background: [0.86, 0.89, 0.93],
            shadow_map_size: 1024,
            headlight: false,
            detail_px: DEFAULT_DETAIL_PX,
        }
    }
}

impl RenderOptions {
    /// Whether the shadow pass runs: `shadows`, unless the light is a headlight.
    pub fn casts_shadows(&self) -> bool {
        self.shadows && !self.headlight
    }

    /// Checks the size and the detail; `field` names the size's option in the error (`--size`).
    pub fn validate(&self, field: &str) -> Result<(), RenderError> {
        if !(self.detail_px.is_finite() && (0.0..=MAX_DETAIL_PX).contains(&self.detail_px)) {
            return Err(RenderError::invalid(
                "--detail",
                format!(
                    "{}: expected how far simplification may move a mesh, 0 (off) to \
                     {MAX_DETAIL_PX} pixels",
                    self.detail_px
                ),
            ));
        }
        for (name, v) in [("width", self.width), ("height", self.height)] {
            if !(MIN_SIZE..=MAX_SIZE).contains(&v) {
                return Err(RenderError::invalid(
                    field,
                    format!(
                        "{}x{}: {name} {v} is out of range; expected {MIN_SIZE} to {MAX_SIZE} pixels",
                        self.width, self.height
                    ),
                ));
            }
        }
        Ok(())
    }
}

/// How a frame's edges are smoothed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Antialias {
    /// 4× MSAA on a hardware GPU; the post-process smoothing pass on a software rasteriser
    /// (lavapipe, llvmpipe), where 4× MSAA rasterises, shades and resolves four samples per pixel
    /// (`armsim bench render`: lavapipe's full look at 640×480 falls from 160 to 54 fps), and
    /// wherever the adapter has no working 4× MSAA.
    #[default]
    Auto,
    /// 4× MSAA where the adapter has it (not wgpu's GL here), else the smoothing pass.
    Msaa4,
    /// One sample and the post-process smoothing pass (FXAA-like: an edge direction from the
    /// diagonal neighbours' luma, a blend along it).
    Smooth,
    /// One sample, no smoothing: the fastest look.
    Off,
}

impl Antialias {
    /// The names `--aa` takes.
    pub const NAMES: &'static str = "auto, msaa, smooth or off";
}

impl std::str::FromStr for Antialias {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "auto" => Ok(Antialias::Auto),
            "msaa" | "msaa4" => Ok(Antialias::Msaa4),
            "smooth" | "fxaa" => Ok(Antialias::Smooth),
            "off" | "none" => Ok(Antialias::Off),
            _ => Err(format!("`{s}`: expected {}", Antialias::NAMES)),
        }
    }
}

/// What a renderer does for [`Antialias`] on an adapter.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EdgeSmoothing {
    /// 4× multisampling, resolved.
    Msaa4,
    /// One sample and the post-process smoothing pass.
    Pass,
    /// Nothing.
    None,
}

impl EdgeSmoothing {
    /// What `antialias` becomes on an adapter of `backend` and `device_type` that has (`msaa4`) or
    /// lacks working 4× MSAA for the colour and depth formats.
    pub fn choose(
        antialias: Antialias,
        backend: wgpu::Backend,
        device_type: wgpu::DeviceType,
        msaa4: bool,
    ) -> EdgeSmoothing {
        // wgpu 30's GL backend reads back zeros from a 4× target on Mesa's llvmpipe (its resolve
        // blit and a shader resolve alike): GL never multisamples.
        let has_msaa = msaa4 && backend != wgpu::Backend::Gl;
        match antialias {
            Antialias::Off => EdgeSmoothing::None,
            Antialias::Smooth => EdgeSmoothing::Pass,
            Antialias::Msaa4 if has_msaa => EdgeSmoothing::Msaa4,
            Antialias::Msaa4 => EdgeSmoothing::Pass,
            Antialias::Auto if has_msaa && device_type != wgpu::DeviceType::Cpu => {
                EdgeSmoothing::Msaa4
            }
            Antialias::Auto => EdgeSmoothing::Pass,
        }
    }

    /// Its name in reports.
    pub fn describe(self) -> &'static str {
        match self {
            EdgeSmoothing::Msaa4 => "4x MSAA",
            EdgeSmoothing::Pass => "smoothing pass",
            EdgeSmoothing::None => "no anti-aliasing",
        }
    }
}

/// Parses `WxH` (e.g. `1280x720`) and checks the range.
pub fn parse_size(s: &str) -> Result<(u32, u32), RenderError> {
    let bad = || {
        RenderError::invalid(
            "--size",
            format!("`{s}`: expected WIDTHxHEIGHT in pixels, e.g. 1280x720"),
        )
    };
    let (w, h) = s.split_once(['x', 'X']).ok_or_else(bad)?;
    let w: u32 = w.trim().parse().map_err(|_| bad())?;
    let h: u32 = h.trim().parse().map_err(|_| bad())?;
    RenderOptions {
        width: w,
        height: h,
        ..Default::default()
    }
    .validate("--size")?;
    Ok((w, h))
}

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
pub(crate) struct Globals {
    view_proj: [[f32; 4]; 4],
    light_view_proj: [[f32; 4]; 4],
    light_dir: [f32; 4],
    camera_pos: [f32; 4],
    background: [f32; 4],
    params: [f32; 4],
    grid: [f32; 4],
}

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
pub(crate) struct DrawUniform {
    model: [[f32; 4]; 4],
    normal_matrix: [[f32; 4]; 4],
    color: [f32; 4],
}

fn to_f32(m: &Matrix4<f64>) -> [[f32; 4]; 4] {
    // Column-major, as WGSL's mat4x4 expects.
    let mut out = [[0.0f32; 4]; 4];
    for c in 0..4 {
        for r in 0..4 {
            out[c][r] = m[(r, c)] as f32;
        }
    }
    out
}

pub(crate) struct MeshRange {
    pub(crate) first_index: u32,
    pub(crate) index_count: u32,
    /// Whether the mesh bounds solids seen from outside ([`crate::solid`]): its back faces may be
    /// culled.
    pub(crate) solid: bool,
}

struct Readback {
    buffer: wgpu::Buffer,
    submission: wgpu::SubmissionIndex,
    /// The part of the frame drawn and read back; `None`: all of it.
    region: Option<Rect>,
    /// Bytes per row in `buffer`.
    row_bytes: u32,
}

/// Per drawable, whether its back faces are culled ([`Renderer::cull_flags`]).
#[derive(Debug, Default)]
struct Culled {
    scene: Vec<bool>,
    shadow: Vec<bool>,
}

/// A frame in flight: drawn by the GPU, or the last drawn frame again.
enum Pending {
    Drawn(Readback),
    Repeat,
}

/// How a drawn frame updates the shadow map.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum ShadowUpdate {
    /// Cleared and drawn whole.
    Whole,
    /// Only this region of texels reset and redrawn: the casters that moved, at both poses.
    Region(Rect),
    /// Kept as it is: no caster moved.
    Keep,
}

/// What the last drawn frame was drawn from.
struct DrawnInputs {
    globals: Globals,
    poses: Vec<Matrix4<f64>>,
    ghost: Option<Vec<Matrix4<f64>>>,
}

/// Fraction of a pixel (and of a shadow-map texel) that a vertex may move, since the last drawn
/// frame, for that frame to be repeated instead of drawn. A rasteriser at one sample per pixel
/// places every edge to within half a pixel of where it is; a repeat adds at most half of that.
/// (0.05 drew 3775 of the default video's 5538 side frames, 0.25 draws 1581: 75 s → 42 s.)
pub const REPEAT_TOLERANCE_PX: f64 = 0.25;

/// Where the ground and the light sit for a scene: fixed for a renderer's life so that a video
/// does not shimmer.
#[derive(Debug, Clone, Copy)]
pub struct Stage {
    /// Centre of the scene's bounding sphere \[m\].
    pub centre: [f64; 3],
    /// Its radius \[m\].
    pub radius: f64,
    /// Height of the ground \[m\] (the lowest point of the robot at framing time).
    pub ground_z: f64,
    /// Lowest corner of the robot's bounds \[m\] (for framing).
    pub lo: [f64; 3],
    /// Highest corner \[m\].
    pub hi: [f64; 3],
}

impl Stage {
    /// The stage around the union of `bounds` (several poses of a motion, say): the box's centre,
    /// its half diagonal, the ground at its bottom; a half-metre box at the origin when empty.
    pub fn covering(bounds: &[crate::scene::Bounds]) -> Stage {
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for b in bounds {
            for k in 0..3 {
                lo[k] = lo[k].min(b.lo[k]);
                hi[k] = hi[k].max(b.hi[k]);
            }
        }
        if bounds.is_empty() {
            (lo, hi) = ([-0.25; 3], [0.25; 3]);
        }
        let centre = [0, 1, 2].map(|k| 0.5 * (lo[k] + hi[k]));
        let radius = (0..3)
            .map(|k| (0.5 * (hi[k] - lo[k])).powi(2))
            .sum::<f64>()
            .sqrt();
        Stage {
            centre,
            radius: radius.max(0.05),
            ground_z: lo[2],
            lo,
            hi,
        }
    }
}

/// A renderer for one robot scene at one size.
pub struct Renderer {
    gpu: Arc<Gpu>,
    options: RenderOptions,
    samples: u32,
    smoothing: EdgeSmoothing,
    stage: Stage,
    main_pipeline: wgpu::RenderPipeline,
    /// The main pipeline with back faces culled, for the solids the camera is outside of.
    main_solid_pipeline: wgpu::RenderPipeline,
    ghost_pipeline: wgpu::RenderPipeline,
    grid_pipeline: wgpu::RenderPipeline,
    shadow_pipeline: wgpu::RenderPipeline,
    /// The shadow pipeline with back faces culled, for solids.
    shadow_solid_pipeline: wgpu::RenderPipeline,
    depth_reset_pipeline: wgpu::RenderPipeline,
    globals_buffer: wgpu::Buffer,
    globals_group: wgpu::BindGroup,
    draw_buffer: wgpu::Buffer,
    draw_group: wgpu::BindGroup,
    draw_stride: u64,
    shadow_group: wgpu::BindGroup,
    shadow_view: wgpu::TextureView,
    /// Side of the shadow map \[texels\].
    shadow_size: u32,
    vertex_buffer: wgpu::Buffer,
    index_buffer: wgpu::Buffer,
    meshes: Vec<MeshRange>,
    drawables: Vec<(usize, [f32; 4])>,
    /// Per drawable, whether the frame being encoded culls its back faces: in the scene pass (a
    /// solid, not mirrored, the eye outside it) and in the shadow pass (a solid, not mirrored).
    culled: Culled,
    color_view: wgpu::TextureView,
    resolve_texture: wgpu::Texture,
    resolve_view: wgpu::TextureView,
    depth_view: wgpu::TextureView,
    padded_row: u32,
    in_flight: VecDeque<Pending>,
    drawn: Option<DrawnInputs>,
    last_image: Option<Image>,
    radii: Vec<f64>,
    /// Per drawable, its mesh's box in the mesh frame (`None`: empty).
    boxes: Vec<Option<MeshBox>>,
    /// The meshes as loaded and the tolerance the drawn ones were simplified to.
    detail: crate::simplify::Detail,
    /// The frame with nothing drawn, to restore a region from (partial redraws only).
    empty_texture: Option<wgpu::Texture>,
    /// Whether a frame like the last drawn one redraws only what changed.
    partial_redraw: bool,
    /// The last drawn frame as rasterised, before smoothing.
    last_raw: Option<Vec<u8>>,
    pixels_drawn: u64,
    shadow_texels_drawn: u64,
    frames_drawn: usize,
    frames_repeated: usize,
    spare: Vec<wgpu::Buffer>,
    error: Arc<Mutex<Option<String>>>,
    draw_scratch: Vec<u8>,
    /// Luma scratch of the CPU smoothing pass ([`crate::smoothing`]).
    smoothing_scratch: crate::smoothing::Scratch,
}

pub(crate) const COLOR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;
pub(crate) const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;
/// Frames that may be in flight before [`Renderer::submit`] waits for the oldest. Repeated frames
/// count, so that with 2 a drawn frame often had none beside it; 4 keeps the rasteriser busier
/// (the default video 21.4/21.9 → 20.7/19.7 s, alternating).
const PIPELINE_DEPTH: usize = 4;

impl Renderer {
    /// Uploads `scene`'s meshes and builds the pipelines for `options`; `stage` fixes ground and
    /// light (see [`Renderer::stage_for`]).
    // Long: the device objects in the order wgpu needs them (buffers, textures, bind groups,
    // pipelines, readback), each a descriptor literal.
    pub fn new(
        gpu: Arc<Gpu>,
        scene: &RobotScene,
        options: RenderOptions,
        stage: Stage,
    ) -> Result<Self, RenderError> {
        options.validate("--size")?;
        let max = gpu.device.limits().max_texture_dimension_2d;
        if options.width > max || options.height > max {
            return Err(RenderError::invalid(
                "--size",
                format!(
                    "{}x{}: the adapter's largest texture is {max} pixels a side",
                    options.width, options.height
                ),
            ));
        }
        let error = gpu.errors.clone();
        let device = &gpu.device;
        let features = gpu.adapter.get_texture_format_features(COLOR_FORMAT);
        let depth_features = gpu.adapter.get_texture_format_features(DEPTH_FORMAT);
        let smoothing = EdgeSmoothing::choose(
            options.antialias,
            gpu.info.backend,
            gpu.info.device_type,
            features.flags.sample_count_supported(4)
                && depth_features.flags.sample_count_supported(4),
        );
        let samples = if smoothing == EdgeSmoothing::Msaa4 {
            4
        } else {
            1
        };

        let layouts = pipelines::layouts(device);
        let u = pipelines::uniforms(device, &layouts, scene);
        let shadow_size = if options.casts_shadows() {
            options.shadow_map_size.clamp(256, max)
        } else {
            1
        };
        let (shadow_view, shadow_group) = pipelines::shadow_map(device, &layouts, shadow_size);
        let p = pipelines::pipelines(device, &layouts, samples);
        let (vertex_buffer, index_buffer, meshes) = pipelines::upload_meshes(device, &scene.meshes);

        let size = wgpu::Extent3d {
            width: options.width,
            height: options.height,
            depth_or_array_layers: 1,
        };
        let target_texture = |label, format, samples, usage| {
            device.create_texture(&wgpu::TextureDescriptor {
                label: Some(label),
                size,
                mip_level_count: 1,
                sample_count: samples,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage,
                view_formats: &[],
            })
        };
        let color = target_texture(
            "colour",
            COLOR_FORMAT,
            samples,
            wgpu::TextureUsages::RENDER_ATTACHMENT,
        );
        let color_view = color.create_view(&Default::default());
        let resolve_texture = target_texture(
            "resolved",
            COLOR_FORMAT,
            1,
            wgpu::TextureUsages::RENDER_ATTACHMENT
                | wgpu::TextureUsages::COPY_SRC
                | wgpu::TextureUsages::COPY_DST,
        );
        let depth = target_texture(
            "depth",
            DEPTH_FORMAT,
            samples,
            wgpu::TextureUsages::RENDER_ATTACHMENT,
        );
        let padded_row = (options.width * 4).div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT)
            * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
        let renderer = Renderer {
            options,
            samples,
            smoothing,
            stage,
            main_pipeline: p.main,
            main_solid_pipeline: p.main_solid,
            ghost_pipeline: p.ghost,
            grid_pipeline: p.grid,
            shadow_pipeline: p.shadow,
            shadow_solid_pipeline: p.shadow_solid,
            depth_reset_pipeline: p.depth_reset,
            globals_buffer: u.globals_buffer,
            globals_group: u.globals_group,
            draw_buffer: u.draw_buffer,
            draw_group: u.draw_group,
            draw_stride: u.draw_stride,
            shadow_group,
            shadow_view,
            shadow_size,
            vertex_buffer,
            index_buffer,
            meshes,
            drawables: scene.drawables.iter().map(|d| (d.mesh, d.color)).collect(),
            culled: Culled::default(),
            detail: crate::simplify::Detail::new(scene),
            color_view,
            smoothing_scratch: Default::default(),
            resolve_view: resolve_texture.create_view(&Default::default()),
            resolve_texture,
            depth_view: depth.create_view(&Default::default()),
            padded_row,
            in_flight: VecDeque::new(),
            drawn: None,
            last_image: None,
            radii: scene.drawable_radii(),
            boxes: scene.drawable_boxes(),
            empty_texture: None,
            partial_redraw: std::env::var_os("ARMSIM_FULL_REDRAW").is_none(),
            last_raw: None,
            pixels_drawn: 0,
            shadow_texels_drawn: 0,
            frames_drawn: 0,
            frames_repeated: 0,
            spare: Vec::new(),
            error,
            draw_scratch: vec![0u8; (u.draw_stride * u.n_draws) as usize],
            gpu,
        };
        renderer.check()?;
        Ok(renderer)
    }

    /// Ground and light for a scene whose drawables are posed by `world_from_mesh`.
    pub fn stage_for(scene: &RobotScene, world_from_mesh: &[Matrix4<f64>]) -> Stage {
        Stage::covering(scene.bounds(world_from_mesh).as_slice())
    }

    /// The stage.
    pub fn stage(&self) -> Stage {
        self.stage
    }

    /// Samples per pixel in use (4 with 4× MSAA, else 1).
    pub fn samples(&self) -> u32 {
        self.samples
    }

    /// How edges are smoothed on this adapter.
    pub fn edge_smoothing(&self) -> EdgeSmoothing {
        self.smoothing
    }

    /// The options.
    pub fn options(&self) -> &RenderOptions {
        &self.options
    }

    /// The GPU it renders on.
    pub fn gpu(&self) -> &Gpu {
        &self.gpu
    }

    fn check(&self) -> Result<(), RenderError> {
        let mut slot = self.error.lock().unwrap_or_else(|p| p.into_inner());
        match slot.take() {
            Some(e) => Err(RenderError::Gpu(e)),
            None => Ok(()),
        }
    }

    /// The camera's view-projection as the frames use it (the stage fixes near and far).
    fn view_projection(&self, camera: &Camera) -> Matrix4<f64> {
        let o = &self.options;
        let aspect = o.width as f64 / o.height as f64;
        let (near, far) = self.near_far(camera);
        camera.projection(aspect, near, far) * camera.view()
    }

    /// The distances of the near and far planes from `camera`'s eye \[m\] (the stage fixes them).
    fn near_far(&self, camera: &Camera) -> (f64, f64) {
        let s = &self.stage;
        let centre = Vector3::from(s.centre);
        let dist = (camera.eye.coords - centre).norm();
        let near = (dist - 3.0 * s.radius).max(dist * 0.01).max(1e-3);
        let grid_extent = (3.0 * s.radius).max(1.0);
        let far = dist + 2.0 * grid_extent + 2.0 * s.radius;
        (near, far)
    }

    /// Which drawables the frame of `camera` at `world_from_mesh` draws with their back faces
    /// culled. A solid ([`crate::solid`]) whose pose keeps its winding (a positive determinant:
    /// not mirrored) is culled in the shadow pass, whose light is far outside the stage, and in
    /// the scene pass unless the eye is within its bounding sphere widened by the near plane's
    /// distance, where the camera may be inside it or the near plane cut it open.
    fn cull_flags(&mut self, camera: &Camera, world_from_mesh: &[Matrix4<f64>]) {
        let near = self.near_far(camera).0;
        let c = &mut self.culled;
        c.scene.clear();
        c.shadow.clear();
        for (((mesh, _), m), radius) in self.drawables.iter().zip(world_from_mesh).zip(&self.radii)
        {
            let m3 = m.fixed_view::<3, 3>(0, 0);
            let solid = self.meshes.get(*mesh).is_some_and(|r| r.solid) && m3.determinant() > 0.0;
            let stretch = (0..3).map(|k| m3.column(k).norm()).fold(0.0, f64::max);
            let centre = m.fixed_view::<3, 1>(0, 3);
            let outside = (camera.eye.coords - centre).norm() > radius * stretch + near;
            c.shadow.push(solid);
            c.scene.push(solid && outside);
        }
    }

    /// Where the world point `p` lands in the frame \[px, from the top-left\]; `None` behind the
    /// camera.
    pub fn project(&self, camera: &Camera, p: &Vector3<f64>) -> Option<(f32, f32)> {
        let c = self.view_projection(camera) * nalgebra::Vector4::new(p.x, p.y, p.z, 1.0);
        if c.w <= 1e-9 {
            return None;
        }
        let (x, y) = (c.x / c.w, c.y / c.w);
        Some((
            ((x + 1.0) / 2.0 * self.options.width as f64) as f32,
            ((1.0 - y) / 2.0 * self.options.height as f64) as f32,
        ))
    }

    fn globals(&self, camera: &Camera) -> Globals {
        let o = &self.options;
        let s = &self.stage;
        let centre = Vector3::from(s.centre);
        let grid_extent = (3.0 * s.radius).max(1.0);
        let view_proj = self.view_projection(camera);
        // The light: behind the camera's shoulder, high (about 55° up), fixed in the camera's
        // horizontal frame so that any view is lit from the front-left.
        let back = camera.eye.coords - camera.target.coords;
        let mut back_h = Vector3::new(back.x, back.y, 0.0);
        if back_h.norm() < 1e-9 {
            back_h = Vector3::new(-camera.up.x, -camera.up.y, 0.0);
        }
        let back_h = back_h.try_normalize(1e-12).unwrap_or(Vector3::x());
        let left: Vector3<f64> = Vector3::z().cross(&back_h);
        let light_dir: Vector3<f64> = if o.headlight {
            back.try_normalize(1e-12).unwrap_or(Vector3::z())
        } else {
            (back_h * 0.55 + left * 0.45 + Vector3::z() * 1.2).normalize()
        };
        let reach = self.light_reach();
        let light_eye = centre + light_dir * 4.0 * reach;
        let light_up = if light_dir.cross(&Vector3::z()).norm() < 1e-6 {
            Vector3::y()
        } else {
            Vector3::z()
        };
        let light_view = Matrix4::look_at_rh(&light_eye.into(), &centre.into(), &light_up);
        let light_proj = orthographic(-reach, reach, -reach, reach, 0.01, 8.0 * reach);
        let lin = |c: f32| srgb_to_linear(c);
        Globals {
            view_proj: to_f32(&view_proj),
            light_view_proj: to_f32(&(light_proj * light_view)),
            light_dir: [
                light_dir.x as f32,
                light_dir.y as f32,
                light_dir.z as f32,
                0.0,
            ],
            camera_pos: [
                camera.eye.x as f32,
                camera.eye.y as f32,
                camera.eye.z as f32,
                1.0,
            ],
            background: [
                lin(o.background[0]),
                lin(o.background[1]),
                lin(o.background[2]),
                self.ground_alpha() as f32,
            ],
            params: [
                0.28,
                if o.casts_shadows() { 1.0 } else { 0.0 },
                grid_extent as f32,
                1.0 / o.shadow_map_size.max(1) as f32,
            ],
            grid: [
                s.centre[0] as f32,
                s.centre[1] as f32,
                s.ground_z as f32,
                0.0,
            ],
        }
    }

    /// Starts rendering a frame (camera, world_from_mesh per drawable as from
    /// [`RobotScene::pose`]). Frames come back in order: when [`PIPELINE_DEPTH`] are in flight,
    /// this first waits for the oldest and returns it.
    ///
    /// One frame's passes are recorded in their order into one command encoder (the shadow map, the
    /// region's reset, the robot, grid and ghost, the copy to the readback buffer): the order is the
    /// pipeline.
    pub fn submit(
        &mut self,
        camera: &Camera,
        world_from_mesh: &[Matrix4<f64>],
    ) -> Result<Option<Image>, RenderError> {
        self.submit_with_ghost(camera, world_from_mesh, None)
    }

    /// As [`Renderer::submit`], with the reference arm at `ghost` (world_from_mesh per drawable) drawn
    /// translucent in [`GHOST_COLOR`] over the scene: it casts no shadow, is hidden where the arm is
    /// in front of it, and shows nothing where it coincides with the arm.
    pub fn submit_with_ghost(
        &mut self,
        camera: &Camera,
        world_from_mesh: &[Matrix4<f64>],
        ghost: Option<&[Matrix4<f64>]>,
    ) -> Result<Option<Image>, RenderError> {
        for poses in std::iter::once(world_from_mesh).chain(ghost) {
            if poses.len() != self.drawables.len() {
                return Err(RenderError::Gpu(format!(
                    "{} poses for {} drawables",
                    poses.len(),
                    self.drawables.len()
                )));
            }
        }
        let done = if self.in_flight.len() >= PIPELINE_DEPTH {
            self.finish_oldest()?
        } else {
            None
        };
        // Meshes simplified for this camera (a frame under another camera is drawn whole anyway).
        let tolerance = crate::simplify::tolerance_for(&self.options, &self.stage, camera);
        if let Some(meshes) = self.detail.refit(tolerance) {
            let uploaded = pipelines::upload_meshes(&self.gpu.device, &meshes);
            (self.vertex_buffer, self.index_buffer, self.meshes) = uploaded;
        }
        let globals = self.globals(camera);
        if self.unmoved(camera, &globals, world_from_mesh, ghost) {
            self.in_flight.push_back(Pending::Repeat);
            self.frames_repeated += 1;
            return Ok(done);
        }
        let region = self.changed_region(camera, &globals, world_from_mesh, ghost);
        let shadow_update = self.shadow_update(&globals, world_from_mesh);
        self.shadow_texels_drawn += match shadow_update {
            ShadowUpdate::Whole => Rect::full(self.shadow_size, self.shadow_size).area(),
            ShadowUpdate::Region(r) => r.area(),
            ShadowUpdate::Keep => 0,
        };
        if region.is_some() {
            self.ensure_empty_texture();
        }
        self.pixels_drawn += region
            .unwrap_or(Rect::full(self.options.width, self.options.height))
            .area();
        self.drawn = Some(DrawnInputs {
            globals,
            poses: world_from_mesh.to_vec(),
            ghost: ghost.map(|g| g.to_vec()),
        });
        self.frames_drawn += 1;
        let gpu = self.gpu.clone();
        let (queue, device) = (&gpu.queue, &gpu.device);
        queue.write_buffer(&self.globals_buffer, 0, bytemuck::bytes_of(&globals));
        let n = self.drawables.len();
        self.write_draw_uniforms(world_from_mesh, ghost);
        self.cull_flags(camera, world_from_mesh);

        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("frame"),
        });
        if shadow_update != ShadowUpdate::Keep {
            self.encode_shadow_pass(&mut encoder, shadow_update);
        }
        self.encode_region_reset(&mut encoder, region);
        self.encode_scene_pass(&mut encoder, region, ghost.is_some(), n);
        let (buffer, row_bytes) = self.encode_readback(&mut encoder, region);
        let submission = queue.submit([encoder.finish()]);
        buffer.slice(..).map_async(wgpu::MapMode::Read, |_| {});
        self.in_flight.push_back(Pending::Drawn(Readback {
            buffer,
            submission,
            region,
            row_bytes,
        }));
        self.check()?;
        Ok(done)
    }

    /// Writes every drawable's uniforms (the arm's, then the ghost's at the drawable count's slots).
    fn write_draw_uniforms(
        &mut self,
        world_from_mesh: &[Matrix4<f64>],
        ghost: Option<&[Matrix4<f64>]>,
    ) {
        let queue = &self.gpu.queue;
        let n = self.drawables.len();
        let ghost_color = [
            srgb_to_linear(GHOST_COLOR[0]),
            srgb_to_linear(GHOST_COLOR[1]),
            srgb_to_linear(GHOST_COLOR[2]),
            GHOST_COLOR[3],
        ];
        let arm = self
            .drawables
            .iter()
            .map(|(_, c)| *c)
            .zip(world_from_mesh)
            .enumerate();
        let reference = ghost
            .into_iter()
            .flatten()
            .map(|m| (ghost_color, m))
            .enumerate()
            .map(|(i, x)| (n + i, x));
        for (i, (color, m)) in arm.chain(reference) {
            let color = &color;
            let m3 = m.fixed_view::<3, 3>(0, 0).into_owned();
            let normal3 = m3.try_inverse().map(|inv| inv.transpose()).unwrap_or(m3);
            let mut normal = Matrix4::identity();
            normal.fixed_view_mut::<3, 3>(0, 0).copy_from(&normal3);
            let u = DrawUniform {
                model: to_f32(m),
                normal_matrix: to_f32(&normal),
                color: *color,
            };
            let off = i * self.draw_stride as usize;
            self.draw_scratch[off..off + std::mem::size_of::<DrawUniform>()]
                .copy_from_slice(bytemuck::bytes_of(&u));
        }
        queue.write_buffer(&self.draw_buffer, 0, &self.draw_scratch);
    }

    /// The shadow pass: the whole map cleared and drawn, or a region reset and redrawn.
    fn encode_shadow_pass(&self, encoder: &mut wgpu::CommandEncoder, shadow_update: ShadowUpdate) {
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("shadow"),
            color_attachments: &[],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &self.shadow_view,
                depth_ops: Some(wgpu::Operations {
                    load: match shadow_update {
                        ShadowUpdate::Whole => wgpu::LoadOp::Clear(1.0),
                        _ => wgpu::LoadOp::Load,
                    },
                    store: wgpu::StoreOp::Store,
                }),
                stencil_ops: None,
            }),
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        if let ShadowUpdate::Region(r) = shadow_update {
            // The region starts cleared, as the whole map would; the rest keeps the casters
            // that did not move.
            pass.set_scissor_rect(r.x, r.y, r.width, r.height);
            pass.set_pipeline(&self.depth_reset_pipeline);
            pass.draw(0..3, 0..1);
        }
        if self.options.casts_shadows() {
            pass.set_bind_group(0, &self.globals_group, &[]);
            pass.set_vertex_buffer(0, self.vertex_buffer.slice(..));
            pass.set_index_buffer(self.index_buffer.slice(..), wgpu::IndexFormat::Uint32);
            let pipelines = [&self.shadow_pipeline, &self.shadow_solid_pipeline];
            self.draw_range(&mut pass, 0, Some((pipelines, &self.culled.shadow)));
        }
    }

    /// A partial redraw's region starts as the empty frame; the rest keeps the last drawn frame.
    fn encode_region_reset(&self, encoder: &mut wgpu::CommandEncoder, region: Option<Rect>) {
        if let (Some(r), Some(empty)) = (region, &self.empty_texture) {
            // The region starts as the empty frame; the rest keeps the last drawn frame.
            let at = |texture| wgpu::TexelCopyTextureInfo {
                texture,
                mip_level: 0,
                origin: wgpu::Origin3d {
                    x: r.x,
                    y: r.y,
                    z: 0,
                },
                aspect: wgpu::TextureAspect::All,
            };
            encoder.copy_texture_to_texture(
                at(empty),
                at(&self.resolve_texture),
                wgpu::Extent3d {
                    width: r.width,
                    height: r.height,
                    depth_or_array_layers: 1,
                },
            );
        }
    }

    /// The scene pass: the robot, the grid and the ghost (its uniforms at slot `n` on), within the
    /// region where there is one.
    fn encode_scene_pass(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        region: Option<Rect>,
        ghost: bool,
        n: usize,
    ) {
        let (view, resolve) = if self.samples > 1 {
            (&self.color_view, Some(&self.resolve_view))
        } else {
            (&self.resolve_view, None)
        };
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("scene"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view,
                depth_slice: None,
                resolve_target: resolve,
                ops: wgpu::Operations {
                    load: match region {
                        Some(_) => wgpu::LoadOp::Load,
                        None => wgpu::LoadOp::Clear(self.clear_color()),
                    },
                    // The samples themselves are not needed once resolved.
                    store: if resolve.is_some() {
                        wgpu::StoreOp::Discard
                    } else {
                        wgpu::StoreOp::Store
                    },
                },
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &self.depth_view,
                depth_ops: Some(wgpu::Operations {
                    load: wgpu::LoadOp::Clear(1.0),
                    store: wgpu::StoreOp::Discard,
                }),
                stencil_ops: None,
            }),
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        if let Some(r) = region {
            pass.set_scissor_rect(r.x, r.y, r.width, r.height);
        }
        pass.set_bind_group(0, &self.globals_group, &[]);
        pass.set_bind_group(2, &self.shadow_group, &[]);
        pass.set_vertex_buffer(0, self.vertex_buffer.slice(..));
        pass.set_index_buffer(self.index_buffer.slice(..), wgpu::IndexFormat::Uint32);
        let pipelines = [&self.main_pipeline, &self.main_solid_pipeline];
        self.draw_range(&mut pass, 0, Some((pipelines, &self.culled.scene)));
        if self.options.grid {
            pass.set_pipeline(&self.grid_pipeline);
            pass.set_bind_group(1, &self.draw_group, &[0]);
            pass.draw(0..6, 0..1);
        }
        if ghost {
            pass.set_pipeline(&self.ghost_pipeline);
            self.draw_range(&mut pass, n, None);
        }
    }

    /// The copy of the drawn region (or frame) into a readback buffer, and its padded row length.
    fn encode_readback(
        &mut self,
        encoder: &mut wgpu::CommandEncoder,
        region: Option<Rect>,
    ) -> (wgpu::Buffer, u32) {
        let device = &self.gpu.device;
        let buffer = self.spare.pop().unwrap_or_else(|| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("readback"),
                size: self.padded_row as u64 * self.options.height as u64,
                usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
                mapped_at_creation: false,
            })
        });
        let read = region.unwrap_or(Rect::full(self.options.width, self.options.height));
        let row_bytes = (read.width * 4).div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT)
            * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
        encoder.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo {
                texture: &self.resolve_texture,
                mip_level: 0,
                origin: wgpu::Origin3d {
                    x: read.x,
                    y: read.y,
                    z: 0,
                },
                aspect: wgpu::TextureAspect::All,
            },
            wgpu::TexelCopyBufferInfo {
                buffer: &buffer,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(row_bytes),
                    rows_per_image: Some(read.height),
                },
            },
            wgpu::Extent3d {
                width: read.width,
                height: read.height,
                depth_or_array_layers: 1,
            },
        );
        (buffer, row_bytes)
    }

    /// Every drawable, its uniforms `base` slots on (0: the arm; the drawable count: the ghost).
    /// With `pipelines` ([both sides, back faces culled], and per drawable whether to cull), each
    /// drawable is drawn by its own (set where it changes); without, by the pipeline set.
    fn draw_range(
        &self,
        pass: &mut wgpu::RenderPass<'_>,
        base: usize,
        pipelines: Option<([&wgpu::RenderPipeline; 2], &[bool])>,
    ) {
        let mut set = None;
        for (i, (mesh, _)) in self.drawables.iter().enumerate() {
            if let Some((pair, culled)) = pipelines {
                let cull = culled.get(i).copied().unwrap_or(false);
                if set != Some(cull) {
                    pass.set_pipeline(pair[cull as usize]);
                    set = Some(cull);
                }
            }
            let r = &self.meshes[*mesh];
            let slot = (base + i) as u64 * self.draw_stride;
            pass.set_bind_group(1, &self.draw_group, &[slot as u32]);
            pass.draw_indexed(r.first_index..r.first_index + r.index_count, 0, 0..1);
        }
    }

    fn finish_oldest(&mut self) -> Result<Option<Image>, RenderError> {
        let rb = match self.in_flight.pop_front() {
            None => return Ok(None),
            Some(Pending::Repeat) => {
                // Frames come back in order: the last one back is the last one drawn.
                return Ok(self.last_image.clone());
            }
            Some(Pending::Drawn(rb)) => rb,
        };
        self.gpu
            .device
            .poll(wgpu::PollType::Wait {
                submission_index: Some(rb.submission),
                timeout: None,
            })
            .map_err(|e| RenderError::Gpu(format!("waiting for a frame: {e}")))?;
        let (w, h) = (self.options.width as usize, self.options.height as usize);
        let read = rb
            .region
            .unwrap_or(Rect::full(self.options.width, self.options.height));
        // A partial frame patches the last drawn one, which came back just before it.
        let (mut raw, previous_image) = match rb.region {
            // A whole frame overwrites every byte: the last raw frame's buffer is reused (a fresh
            // 4·w·h allocation per frame costs its page faults).
            None => (
                self.last_raw
                    .take()
                    .filter(|r| r.len() == w * h * 4)
                    .unwrap_or_else(|| vec![0u8; w * h * 4]),
                None,
            ),
            Some(_) => match self.last_raw.take().zip(self.last_image.take()) {
                Some((raw, image)) => (raw, Some(image)),
                None => {
                    return Err(RenderError::Gpu(
                        "a partial frame came back without the frame it patches".into(),
                    ))
                }
            },
        };
        {
            let view = rb
                .buffer
                .get_mapped_range(..)
                .map_err(|e| RenderError::Gpu(format!("reading a frame back: {e}")))?;
            let row = rb.row_bytes as usize;
            let (x0, width) = (read.x as usize, read.width as usize);
            for (i, y) in (read.y as usize..(read.y + read.height) as usize).enumerate() {
                raw[(y * w + x0) * 4..(y * w + x0 + width) * 4]
                    .copy_from_slice(&view[i * row..i * row + width * 4]);
            }
        }
        rb.buffer.unmap();
        self.spare.push(rb.buffer);
        let rgba = match previous_image {
            // Only pixels within the smoothing's reach of the region can change.
            Some(mut image) => {
                let out = read.expanded(crate::smoothing::REACH_PX, w as u32, h as u32);
                let cols = (out.x as usize, out.y as usize);
                let ends = ((out.x + out.width) as usize, (out.y + out.height) as usize);
                if self.smoothing == EdgeSmoothing::Pass {
                    crate::smoothing::smooth_region(
                        &raw,
                        &mut image.rgba,
                        w,
                        h,
                        (cols.0, cols.1, ends.0, ends.1),
                        &mut self.smoothing_scratch,
                    );
                } else {
                    for y in cols.1..ends.1 {
                        let span = (y * w + cols.0) * 4..(y * w + ends.0) * 4;
                        image.rgba[span.clone()].copy_from_slice(&raw[span]);
                    }
                }
                image.rgba
            }
            None => {
                let mut rgba = match self.last_image.take() {
                    Some(last) if last.rgba.len() == raw.len() => {
                        let mut rgba = last.rgba;
                        rgba.copy_from_slice(&raw);
                        rgba
                    }
                    _ => raw.clone(),
                };
                if self.smoothing == EdgeSmoothing::Pass {
                    crate::smoothing::smooth_edges(&mut rgba, w, h, &mut self.smoothing_scratch);
                }
                rgba
            }
        };
        self.last_raw = Some(raw);
        self.check()?;
        let image = Image {
            width: self.options.width,
            height: self.options.height,
            rgba,
        };
        self.last_image = Some(image.clone());
        Ok(Some(image))
    }

    /// The part of the frame that can differ from the last drawn one when it is drawn from
    /// `globals` and these poses ([`crate::dirty`]); `None` to draw all of it: no frame drawn yet,
    /// another camera, light or look, 4× MSAA, partial redraws off, a changed part reaching behind
    /// the camera, or a region of most of the frame.
    fn changed_region(
        &self,
        camera: &Camera,
        globals: &Globals,
        poses: &[Matrix4<f64>],
        ghost: Option<&[Matrix4<f64>]>,
    ) -> Option<Rect> {
        let drawn = self.drawn.as_ref()?;
        if !self.partial_redraw
            || self.samples > 1
            || bytemuck::bytes_of(globals) != bytemuck::bytes_of(&drawn.globals)
            || ghost.is_some() != drawn.ghost.is_some()
        {
            return None;
        }
        let (w, h) = (self.options.width, self.options.height);
        let mut bounds = ScreenBounds::new(self.view_projection(camera), w, h);
        let s = &self.stage;
        let shadow = self.options.casts_shadows().then(|| {
            let texel = self.shadow_texel();
            let l = globals.light_dir;
            ShadowSweep {
                toward_light: Vector3::new(l[0] as f64, l[1] as f64, l[2] as f64),
                ground_z: s.ground_z,
                // The 2×2 filter reads a texel either side of the lookup, and the lookup is
                // offset along the receiver's normal by at most 5 mm (`light_space` in
                // scene.wgsl): 6 mm covers it. The depth bias only ever lights a receiver, so it
                // moves no shadow outside the sweep.
                margin: 2.0 * texel + 0.006,
            }
        });
        let mut add = |now: &[Matrix4<f64>], before: &[Matrix4<f64>], casts: bool| {
            for (m, n, b) in self.moved_boxes(now, before) {
                for pose in [m, n] {
                    bounds.add_box(pose, b, shadow.as_ref().filter(|_| casts));
                }
            }
        };
        add(poses, &drawn.poses, true);
        if let (Some(g), Some(d)) = (ghost, &drawn.ghost) {
            // The reference arm casts no shadow.
            add(g, d, false);
        }
        // Two pixels for the rasteriser's f32 arithmetic against this f64 projection.
        let r = bounds.rect(2)?;
        (r.area() * 4 < Rect::full(w, h).area() * 3).then_some(r)
    }

    /// The drawables whose pose differs between `now` and `before`, with both poses and their
    /// mesh's box (empty meshes left out).
    fn moved_boxes<'a>(
        &'a self,
        now: &'a [Matrix4<f64>],
        before: &'a [Matrix4<f64>],
    ) -> impl Iterator<Item = (&'a Matrix4<f64>, &'a Matrix4<f64>, MeshBox)> + 'a {
        now.iter()
            .zip(before)
            .zip(&self.boxes)
            .filter_map(|((m, n), b)| b.filter(|_| m != n).map(|b| (m, n, b)))
    }

    /// Half the side of the light's orthographic view \[m\]: the stage's sphere and a margin.
    fn light_reach(&self) -> f64 {
        1.6 * self.stage.radius + 0.2
    }

    /// A shadow-map texel's side in the world \[m\].
    fn shadow_texel(&self) -> f64 {
        2.0 * self.light_reach() / self.options.shadow_map_size.max(1) as f64
    }

    /// How a frame drawn from `globals` with the arm at `poses` updates the shadow map: only the
    /// texels the moved casters cover at their old and new poses (the light's orthographic
    /// projection of their boxes, two texels more), nothing when none moved (the ghost casts no
    /// shadow), or all of it (no frame drawn yet, another light, partial redraws off, or a region
    /// of most of the map).
    fn shadow_update(&self, globals: &Globals, poses: &[Matrix4<f64>]) -> ShadowUpdate {
        let Some(drawn) = self.drawn.as_ref() else {
            return ShadowUpdate::Whole;
        };
        if !self.partial_redraw
            || !self.options.casts_shadows()
            || bytemuck::bytes_of(globals) != bytemuck::bytes_of(&drawn.globals)
        {
            return ShadowUpdate::Whole;
        }
        let size = self.shadow_size;
        let mut light = Matrix4::<f64>::zeros();
        for c in 0..4 {
            for r in 0..4 {
                light[(r, c)] = globals.light_view_proj[c][r] as f64;
            }
        }
        let mut bounds = ScreenBounds::new(light, size, size);
        let mut moved = false;
        for (m, n, b) in self.moved_boxes(poses, &drawn.poses) {
            moved = true;
            bounds.add_box(m, b, None);
            bounds.add_box(n, b, None);
        }
        if !moved {
            return ShadowUpdate::Keep;
        }
        match bounds.rect(2) {
            Some(r) if r.area() * 4 < Rect::full(size, size).area() * 3 => ShadowUpdate::Region(r),
            _ => ShadowUpdate::Whole,
        }
    }

    /// Creates the frame with nothing drawn (the background colour) that partial redraws restore
    /// their region from.
    fn ensure_empty_texture(&mut self) {
        if self.empty_texture.is_some() {
            return;
        }
        let device = &self.gpu.device;
        let texture = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("empty frame"),
            size: wgpu::Extent3d {
                width: self.options.width,
                height: self.options.height,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: COLOR_FORMAT,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[],
        });
        let view = texture.create_view(&Default::default());
        let bg = self.clear_color();
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("empty frame"),
        });
        // The same clear as a full frame's, so that a restored region matches it byte for byte.
        encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("empty frame"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: &view,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(bg),
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: None,
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        self.gpu.queue.submit([encoder.finish()]);
        self.empty_texture = Some(texture);
    }

    /// The background as the scene pass (and the empty frame) clears to it, linear.
    fn clear_color(&self) -> wgpu::Color {
        let lin = |c: f32| srgb_to_linear(c) as f64;
        let b = self.options.background;
        wgpu::Color {
            r: lin(b[0]),
            g: lin(b[1]),
            b: lin(b[2]),
            a: self.ground_alpha(),
        }
    }

    /// The alpha the ground and the background are drawn with: 0 under the CPU smoothing pass,
    /// where alpha marks the pixels geometry covers (the robot and the ghost) and the pass smooths
    /// only near them, as MSAA smooths only geometry edges ([`crate::smoothing`]; it sets alpha to
    /// opaque again); else 1.
    fn ground_alpha(&self) -> f64 {
        if self.smoothing == EdgeSmoothing::Pass {
            0.0
        } else {
            1.0
        }
    }

    /// Turns partial redraws on (the default) or off: with them, a frame drawn under the camera,
    /// light and look of the last drawn one redraws only the region its moved parts can reach and
    /// keeps the rest of that frame (see [`crate::dirty`]); the frames are the same either way.
    pub fn set_partial_redraw(&mut self, on: bool) {
        self.partial_redraw = on;
    }

    /// Triangles the last frame drew (each drawable's mesh, simplified or as loaded).
    pub fn triangles(&self) -> usize {
        self.drawables
            .iter()
            .map(|(m, _)| self.meshes[*m].index_count as usize / 3)
            .sum()
    }

    /// Pixels rasterised so far (a partial frame counts its region).
    pub fn pixels_drawn(&self) -> u64 {
        self.pixels_drawn
    }

    /// Of the drawn frames' shadow maps, the share of texels redrawn (1 with every map drawn
    /// whole; a frame whose casters did not move redraws none).
    pub fn shadow_share(&self) -> f64 {
        let whole =
            self.frames_drawn as u64 * Rect::full(self.shadow_size, self.shadow_size).area();
        self.shadow_texels_drawn as f64 / whole.max(1) as f64
    }

    /// Whether a frame from `globals` and these poses would differ from the last drawn one by less
    /// than [`REPEAT_TOLERANCE_PX`]: the same camera, light and look, and no vertex of the arm or
    /// the ghost moved more than that fraction of the smaller of a pixel (at the robot's nearest
    /// possible depth) and a shadow-map texel. A vertex at `r` from its mesh frame's origin moves
    /// at most `‖ΔR‖_F·r + ‖Δt‖` when the frame's pose changes by (ΔR, Δt).
    fn unmoved(
        &self,
        camera: &Camera,
        globals: &Globals,
        poses: &[Matrix4<f64>],
        ghost: Option<&[Matrix4<f64>]>,
    ) -> bool {
        let Some(drawn) = &self.drawn else {
            return false;
        };
        if bytemuck::bytes_of(globals) != bytemuck::bytes_of(&drawn.globals)
            || ghost.is_some() != drawn.ghost.is_some()
        {
            return false;
        }
        let s = &self.stage;
        let dist = (camera.eye.coords - Vector3::from(s.centre)).norm();
        let nearest = (dist - s.radius).max(dist * 0.01).max(1e-3);
        let pixel = 2.0 * nearest * (camera.fov_y * 0.5).tan() / self.options.height as f64;
        let texel = self.shadow_texel();
        let tolerance = REPEAT_TOLERANCE_PX * pixel.min(texel);
        let moved = |a: &[Matrix4<f64>], b: &[Matrix4<f64>]| {
            a.iter().zip(b).zip(&self.radii).any(|((m, n), r)| {
                let d = m - n;
                let rotation = d.fixed_view::<3, 3>(0, 0).norm();
                let translation = d.fixed_view::<3, 1>(0, 3).norm();
                // NaN counts as moved.
                (rotation * r + translation).partial_cmp(&tolerance)
                    != Some(std::cmp::Ordering::Less)
            })
        };
        if moved(poses, &drawn.poses) {
            return false;
        }
        match (ghost, &drawn.ghost) {
            (Some(g), Some(h)) => !moved(g, h),
            _ => true,
        }
    }

    /// Frames drawn by the GPU so far.
    pub fn frames_drawn(&self) -> usize {
        self.frames_drawn
    }

    /// Frames that repeated the last drawn one (nothing moved by [`REPEAT_TOLERANCE_PX`]).
    pub fn frames_repeated(&self) -> usize {
        self.frames_repeated
    }

    /// Waits for every frame in flight and returns them in order.
    pub fn flush(&mut self) -> Result<Vec<Image>, RenderError> {
        let mut out = Vec::new();
        while let Some(img) = self.finish_oldest()? {
            out.push(img);
        }
        Ok(out)
    }

    /// Renders one frame and waits for it.
    pub fn render(
        &mut self,
        camera: &Camera,
        world_from_mesh: &[Matrix4<f64>],
    ) -> Result<Image, RenderError> {
        self.render_with_ghost(camera, world_from_mesh, None)
    }

    /// As [`Renderer::render`], with the reference arm ([`Renderer::submit_with_ghost`]).
    pub fn render_with_ghost(
        &mut self,
        camera: &Camera,
        world_from_mesh: &[Matrix4<f64>],
        ghost: Option<&[Matrix4<f64>]>,
    ) -> Result<Image, RenderError> {
        let mut frames = self.flush()?;
        frames.extend(self.submit_with_ghost(camera, world_from_mesh, ghost)?);
        frames.extend(self.flush()?);
        frames
            .pop()
            .ok_or_else(|| RenderError::Gpu("no frame came back".into()))
    }
}

#[cfg(test)]
mod tests {
    use super::{Antialias, EdgeSmoothing};
    use wgpu::{Backend, DeviceType};

    /// `auto` multisamples on hardware only; `msaa` wherever it works; GL never multisamples;
    /// `smooth` and `off` are what they say everywhere.
    #[test]
    fn edge_smoothing_follows_the_adapter() {
        use EdgeSmoothing::*;
        let cases = [
            (
                Antialias::Auto,
                Backend::Vulkan,
                DeviceType::DiscreteGpu,
                true,
                Msaa4,
            ),
            (
                Antialias::Auto,
                Backend::Vulkan,
                DeviceType::Cpu,
                true,
                Pass,
            ),
            (
                Antialias::Auto,
                Backend::Gl,
                DeviceType::IntegratedGpu,
                true,
                Pass,
            ),
            (
                Antialias::Auto,
                Backend::Vulkan,
                DeviceType::DiscreteGpu,
                false,
                Pass,
            ),
            (
                Antialias::Msaa4,
                Backend::Vulkan,
                DeviceType::Cpu,
                true,
                Msaa4,
            ),
            (Antialias::Msaa4, Backend::Gl, DeviceType::Cpu, true, Pass),
            (
                Antialias::Smooth,
                Backend::Vulkan,
                DeviceType::DiscreteGpu,
                true,
                Pass,
            ),
            (
                Antialias::Off,
                Backend::Vulkan,
                DeviceType::DiscreteGpu,
                true,
                None,
            ),
        ];
        for (aa, backend, kind, msaa4, want) in cases {
            assert_eq!(
                EdgeSmoothing::choose(aa, backend, kind, msaa4),
                want,
                "{aa:?} on {backend:?} {kind:?} (MSAA {msaa4})"
            );
        }
    }

    #[test]
    fn antialias_names_parse_and_others_are_refused() {
        for (name, want) in [
            ("auto", Antialias::Auto),
            ("msaa", Antialias::Msaa4),
            ("smooth", Antialias::Smooth),
            ("off", Antialias::Off),
        ] {
            assert_eq!(name.parse::<Antialias>(), Ok(want));
        }
        let err = "8x".parse::<Antialias>().unwrap_err();
        assert!(
            err.contains("`8x`") && err.contains("auto, msaa, smooth or off"),
            "{err}"
        );
    }
}
