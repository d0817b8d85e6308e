//! Images and videos from Python: `Robot.snapshot` and `Run.snapshot` as (H, W, 3) uint8 arrays,
//! `Run.render` an MP4 as `armsim render` writes it; `armsim.Camera` the view, as the CLI's
//! camera flags give it. The graphics adapter (a GPU, or Mesa's software rasteriser) is opened
//! once per process.

use std::path::PathBuf;
use std::sync::{Arc, Mutex};

use armsim_render::video::EncoderKind;
use armsim_render::{
    render_recording, snapshot, snapshot_with_ghost, Antialias, CameraSpec, Gpu, Image, MovieJob,
    Recording, RenderOptions,
};
use numpy::{PyArray1, PyArray3, PyArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use serde_json::json;

use crate::experiment::Run;
use crate::robot::Robot;
use crate::{armsim_error, interruptible};

/// The view: an orbit around the robot by default, a look-at from `eye` where given.
#[pyclass(module = "armsim._native", frozen)]
#[derive(Clone)]
pub struct Camera {
    spec: CameraSpec,
}

#[pymethods]
impl Camera {
    /// `azimuth` from +x towards +y \[deg; default 45\], `elevation` above the target \[deg,
    /// −90 to 90; default 25\], `distance` eye to target \[m; default: the whole robot in view\],
    /// `target` the point looked at \[m; default: the robot's centre\], `eye` a look-at camera's
    /// eye \[m\] (instead of the orbit), `fov` the vertical field of view \[deg; default 40\].
    #[new]
    #[pyo3(signature = (*, azimuth = None, elevation = None, distance = None, target = None, eye = None, fov = None))]
    fn new(
        azimuth: Option<f64>,
        elevation: Option<f64>,
        distance: Option<f64>,
        target: Option<[f64; 3]>,
        eye: Option<[f64; 3]>,
        fov: Option<f64>,
    ) -> PyResult<Self> {
        let spec = CameraSpec {
            azimuth_deg: azimuth,
            elevation_deg: elevation,
            distance,
            target,
            eye,
            fov_deg: fov,
        };
        spec.validate().map_err(armsim_error)?;
        Ok(Camera { spec })
    }

    fn __repr__(&self) -> String {
        format!("Camera({:?})", self.spec)
    }
}

/// The look of an image: its size, camera and options, checked.
pub(crate) struct Look {
    camera: CameraSpec,
    options: RenderOptions,
}

impl Look {
    pub(crate) fn new(
        size: (u32, u32),
        camera: Option<&Camera>,
        shadows: bool,
        grid: bool,
        headlight: bool,
        antialias: &str,
    ) -> PyResult<Look> {
        let antialias: Antialias = antialias
            .parse()
            .map_err(|e: String| PyValueError::new_err(format!("antialias = {e}")))?;
        let options = RenderOptions {
            width: size.0,
            height: size.1,
            antialias,
            shadows,
            grid,
            headlight,
            ..Default::default()
        };
        options.validate("size").map_err(armsim_error)?;
        Ok(Look {
            camera: camera.map(|c| c.spec).unwrap_or_default(),
            options,
        })
    }
}

/// The adapter, opened on first use and kept.
fn gpu() -> Result<Arc<Gpu>, String> {
    static GPU: Mutex<Option<Arc<Gpu>>> = Mutex::new(None);
    let mut g = GPU
        .lock()
        .map_err(|_| "the adapter's lock is poisoned".to_string())?;
    if let Some(gpu) = g.as_ref() {
        return Ok(gpu.clone());
    }
    let gpu = Arc::new(armsim_render::open().map_err(|e| e.to_string())?);
    *g = Some(gpu.clone());
    Ok(gpu)
}

/// An RGBA image as an (H, W, 3) uint8 array, rows top to bottom.
fn rgb<'py>(py: Python<'py>, img: &Image) -> PyResult<Bound<'py, PyArray3<u8>>> {
    let rgb: Vec<u8> = img
        .rgba
        .chunks_exact(4)
        .flat_map(|p| [p[0], p[1], p[2]])
        .collect();
    PyArray1::from_vec(py, rgb).reshape([img.height as usize, img.width as usize, 3])
}

#[pymethods]
impl Robot {
    /// The robot at `q` \[rad or m, one per moving joint; default all 0\] as an (H, W, 3) uint8
    /// sRGB array, `size` = (width, height) \[px\], as `armsim snapshot` draws it.
    #[pyo3(signature = (q = None, size = (640, 480), camera = None, shadows = true, grid = true, headlight = false, antialias = "auto"))]
    fn snapshot<'py>(
        &self,
        py: Python<'py>,
        q: Option<&Bound<'py, PyAny>>,
        size: (u32, u32),
        camera: Option<&Camera>,
        shadows: bool,
        grid: bool,
        headlight: bool,
        antialias: &str,
    ) -> PyResult<Bound<'py, PyArray3<u8>>> {
        let look = Look::new(size, camera, shadows, grid, headlight, antialias)?;
        let q = match q {
            Some(q) => self.q(q, "q")?,
            None => vec![0.0; self.model.dof()],
        };
        let model = &self.model;
        let img = interruptible(py, |_| {
            let gpu = gpu()?;
            snapshot(gpu, model, &q, &look.camera, look.options).map_err(|e| e.to_string())
        })?;
        rgb(py, &img)
    }
}

#[pymethods]
impl Run {
    /// The arm of `mode`'s repetition (1-based, negative from the last) at time `t` \[s from the
    /// repetition's start; default its end\], with the reference arm translucent over it where
    /// `ghost`, as an (H, W, 3) uint8 array.
    #[pyo3(signature = (t = None, mode = "nn_fuzzy", repetition = -1, size = (640, 480), camera = None, ghost = true, shadows = true, grid = true, headlight = false, antialias = "auto"))]
    fn snapshot<'py>(
        &self,
        py: Python<'py>,
        t: Option<f64>,
        mode: &str,
        repetition: isize,
        size: (u32, u32),
        camera: Option<&Camera>,
        ghost: bool,
        shadows: bool,
        grid: bool,
        headlight: bool,
        antialias: &str,
    ) -> PyResult<Bound<'py, PyArray3<u8>>> {
        let look = Look::new(size, camera, shadows, grid, headlight, antialias)?;
        if let Some(t) = t {
            if !t.is_finite() {
                return Err(PyValueError::new_err(format!(
                    "t = {t}: expected a finite time in seconds"
                )));
            }
        }
        let (path, _) = self.recording_path(mode, repetition)?;
        let model = &self.model;
        let img = interruptible(py, |_| {
            let rec = Recording::read(&path).map_err(|e| e.to_string())?;
            let names: Vec<String> = model.joints.iter().map(|j| j.name.clone()).collect();
            let columns = rec.columns_for(&names).map_err(|e| e.to_string())?;
            let at = rec.times.first().copied().unwrap_or(0.0)
                + t.unwrap_or_else(|| rec.duration())
                    .clamp(0.0, rec.duration());
            let (mut q, mut q_ref) = (Vec::new(), Vec::new());
            rec.sample(at, &columns, &mut q);
            rec.sample_reference(at, &columns, &mut q_ref);
            let gpu = gpu()?;
            let img = if ghost && !q_ref.is_empty() {
                snapshot_with_ghost(gpu, model, &q, &q_ref, &look.camera, look.options)
            } else {
                snapshot(gpu, model, &q, &look.camera, look.options)
            };
            img.map_err(|e| e.to_string())
        })?;
        rgb(py, &img)
    }

    /// `mode`'s repetition as an MP4 at `out`, as `armsim render` makes it (refused if `out`
    /// exists, unless `force`): `fps`, `speed` (2: twice as fast), the caption, error chart,
    /// reference ghost and end-effector trail where asked, `encoder` "openh264" (built in) or
    /// "ffmpeg" (from PATH). Ctrl-C stops it with no partial file. Returns frames, bytes and
    /// seconds spent.
    #[pyo3(signature = (out, mode = "nn_fuzzy", repetition = -1, fps = 30.0, size = (1280, 720), speed = 1.0, camera = None, caption = true, chart = true, ghost = true, trail = true, shadows = true, grid = true, headlight = false, antialias = "auto", encoder = "openh264", force = false))]
    fn render<'py>(
        &self,
        py: Python<'py>,
        out: PathBuf,
        mode: &str,
        repetition: isize,
        fps: f64,
        size: (u32, u32),
        speed: f64,
        camera: Option<&Camera>,
        caption: bool,
        chart: bool,
        ghost: bool,
        trail: bool,
        shadows: bool,
        grid: bool,
        headlight: bool,
        antialias: &str,
        encoder: &str,
        force: bool,
    ) -> PyResult<Bound<'py, PyAny>> {
        let look = Look::new(size, camera, shadows, grid, headlight, antialias)?;
        armsim_render::video::validate_fps(fps).map_err(armsim_error)?;
        let encoder: EncoderKind = encoder.parse().map_err(armsim_error)?;
        if out.exists() && !force {
            return Err(armsim_error(format!(
                "{} exists; pass force=True to replace it",
                out.display()
            )));
        }
        let (path, rep) = self.recording_path(mode, repetition)?;
        let job = MovieJob {
            options: look.options,
            camera: look.camera,
            fps,
            speed,
            encoder,
            mp4: Some(out.clone()),
            frames_dir: None,
            caption: caption.then(|| format!("{mode}   repetition {rep}   {}", self.model.name)),
            error_chart: chart.then_some(self.dead_band_deg),
            ghost,
            trail,
        };
        let model = &self.model;
        let stats = interruptible(py, |cancel| {
            let rec = Recording::read(&path).map_err(|e| e.to_string())?;
            armsim_render::check_movie(&job, rec.duration()).map_err(|e| e.to_string())?;
            let gpu = gpu()?;
            render_recording(gpu, model, &rec, &job, cancel, &|_, _| {}).map_err(|e| e.to_string())
        })?;
        let value = json!({
            "out": out.display().to_string(),
            "frames": stats.video.frames,
            "bytes": stats.video.bytes,
            "render_s": stats.render_s,
            "wall_s": stats.wall_s,
        });
        py.import("json")?
            .call_method1("loads", (value.to_string(),))
    }
}
