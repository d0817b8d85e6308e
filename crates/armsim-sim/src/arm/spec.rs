//! The experiment spec (TOML). Every field has a documented default; unknown keys are refused.

use std::collections::BTreeMap;
use std::path::PathBuf;

use armsim_control::{CompensationMode, PatternProtocol, TrainConfig};
use serde::{Deserialize, Serialize};

use crate::arm::error::SetupError;
use crate::engine::EngineKind;

pub use armsim_control::NetworkInput;

fn d_robot() -> PathBuf {
    PathBuf::from("robots/ur5")
}
fn d_engine() -> EngineKind {
    EngineKind::Rapier
}
fn d_dt() -> f64 {
    1e-3
}
fn d_gravity() -> [f64; 3] {
    [0.0, 0.0, -9.81]
}
fn d_true() -> bool {
    true
}
fn d_input() -> NetworkInput {
    NetworkInput::Resulting
}
fn d_modes() -> Vec<CompensationMode> {
    vec![
        CompensationMode::None,
        CompensationMode::Nn,
        CompensationMode::NnFuzzy,
    ]
}
fn d_reps() -> usize {
    10
}
fn d_seed() -> u64 {
    1
}
fn d_window() -> f64 {
    0.2
}
fn d_rest() -> f64 {
    0.2
}
fn d_csv_every() -> usize {
    10
}

/// One segment: every listed joint moves by a minimum-jerk profile to its target, then all hold.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Segment {
    /// Duration of the move \[s\]. Required.
    pub duration: f64,
    /// Hold after the move \[s\]; e_ss is measured over the end of it. Required.
    pub hold: f64,
    /// Absolute joint targets \[rad\]; joints not listed stay where they are.
    #[serde(default)]
    pub targets: BTreeMap<String, f64>,
}

/// The trajectory: a home pose, a rest, then segments.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrajectorySpec {
    /// Start pose \[rad\] per joint; unlisted joints start at 0. Default: all 0.
    #[serde(default)]
    pub home: BTreeMap<String, f64>,
    /// Rest at home before the first segment \[s\]. Default 0.2.
    #[serde(default = "d_rest")]
    pub rest: f64,
    /// The segments, in order. Required (at least one).
    pub segments: Vec<Segment>,
}

/// What is written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputSpec {
    /// One CSV per mode and repetition. Default true.
    #[serde(default = "d_true")]
    pub csv: bool,
    /// Keep every this many control instants in the CSVs. Default 10 (10 ms rows at 1 ms).
    #[serde(default = "d_csv_every")]
    pub csv_every: usize,
    /// PNG plots and report.md. Default true.
    #[serde(default = "d_true")]
    pub plots: bool,
    /// An MP4 (`video.mp4`) of the last repetition of `video_mode`, rendered headless from the
    /// CSVs (so `csv` must be on). Default false.
    #[serde(default)]
    pub video: bool,
    /// Video frame size \[px\], [width, height], even, 16 to 8192. Default [1280, 720].
    #[serde(default = "d_video_size")]
    pub video_size: [u32; 2],
    /// Video frames per second, in (0, 240]. Default 30.
    #[serde(default = "d_video_fps")]
    pub video_fps: f64,
    /// The mode whose last repetition the video shows; one of `modes`. Default nn_fuzzy.
    #[serde(default = "d_video_mode")]
    pub video_mode: CompensationMode,
}

fn d_video_size() -> [u32; 2] {
    [1280, 720]
}
fn d_video_fps() -> f64 {
    30.0
}
fn d_video_mode() -> CompensationMode {
    CompensationMode::NnFuzzy
}

impl Default for OutputSpec {
    fn default() -> Self {
        OutputSpec {
            csv: true,
            csv_every: 10,
            plots: true,
            video: false,
            video_size: d_video_size(),
            video_fps: d_video_fps(),
            video_mode: d_video_mode(),
        }
    }
}

/// An arm experiment.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExperimentSpec {
    /// Folder with `robot.urdf` and `actuators.toml`, relative to the current directory.
    /// Default `robots/ur5`.
    #[serde(default = "d_robot")]
    pub robot: PathBuf,
    /// `rapier` or `featherstone`. Default rapier.
    #[serde(default = "d_engine")]
    pub engine: EngineKind,
    /// Physics step \[s\]. Default 1e-3.
    #[serde(default = "d_dt")]
    pub physics_dt: f64,
    /// Control period \[s\], a multiple of the physics step. Default 1e-3.
    #[serde(default = "d_dt")]
    pub control_period: f64,
    /// Gravity in the world frame \[m/s²\]. Default [0, 0, −9.81].
    #[serde(default = "d_gravity")]
    pub gravity: [f64; 3],
    /// PD + G: add the model's gravity torque g_j(q)/n to the PD torque. Default true.
    #[serde(default = "d_true")]
    pub gravity_feedforward: bool,
    /// The network's torque input: `resulting` (T_m − g_j/n) or `motor` (T_m). Default resulting.
    #[serde(default = "d_input")]
    pub network_input: NetworkInput,
    /// Compensation modes to compare. Default ["none", "nn", "nn_fuzzy"].
    #[serde(default = "d_modes")]
    pub modes: Vec<CompensationMode>,
    /// Repetitions of the trajectory per mode. Default 10.
    #[serde(default = "d_reps")]
    pub repetitions: usize,
    /// Seed of the networks' patterns and weights. Default 1.
    #[serde(default = "d_seed")]
    pub seed: u64,
    /// Window at the end of each hold over which e_ss is averaged \[s\]. Default 0.2.
    #[serde(default = "d_window")]
    pub steady_state_window: f64,
    /// Friction variation per joint (1.2 = +20%) on top of the actuator's own friction; the networks
    /// are trained on the nominal friction. Default: none.
    #[serde(default)]
    pub friction_variation: BTreeMap<String, f64>,
    /// Overrides every drive's damping ratio ζ (e.g. 0 for the undamped drive). Default: none.
    #[serde(default)]
    pub damping_ratio: Option<f64>,
    /// Self-collision between the links' URDF collision shapes (rapier engine only; jointed neighbours
    /// never collide). Default false: no colliders at all.
    #[serde(default)]
    pub self_collision: bool,
    /// Also run the side studies of the report (one repetition each): the network fed T_m instead of
    /// the resulting torque, the undamped drive (ζ = 0) at a 0.1 ms step, and PD without gravity
    /// feed-forward. Written to `studies.json` and report.md. Default false.
    #[serde(default)]
    pub studies: bool,
    /// Run drives that break the sizing rule (torque limit below
    /// `max(1.5·|g_j/n|, |g_j/n| + 0.44 N·m × friction_scale)` along the trajectory) with a warning
    /// instead of refusing them. Default false.
    #[serde(default)]
    pub allow_undersized: bool,
    /// The trajectory.
    pub trajectory: TrajectorySpec,
    /// Outputs.
    #[serde(default)]
    pub outputs: OutputSpec,
    /// Network training. Default: [`TrainConfig::default`].
    #[serde(default)]
    pub training: TrainConfig,
    /// Training patterns. Default: [`PatternProtocol::default`].
    #[serde(default)]
    pub patterns: PatternProtocol,
}

/// The most physics steps one run may ask for, all modes and repetitions together: 10⁹ (about
/// 3 hours on the Featherstone engine and 14 on rapier on one core of these machines). A spec beyond
/// it is refused with the figure.
pub const MAX_PHYSICS_STEPS: f64 = 1e9;
/// The most repetitions per mode: 1000.
pub const MAX_REPETITIONS: usize = 1000;
/// The longest time one rest, move or hold may last \[s\]: one day.
pub const MAX_SEGMENT_TIME: f64 = 86_400.0;
/// The most video frames one run may render: 10⁵ (almost an hour at 30 fps).
pub const MAX_VIDEO_FRAMES: f64 = 1e5;

/// The bundled default experiment (`armsim run` without a spec).
pub const DEFAULT_SPEC: &str = include_str!("../../../../assets/experiments/default.toml");

impl ExperimentSpec {
    /// Parses TOML, naming `source` and the line in errors.
    pub fn parse(text: &str, source: &str) -> Result<Self, SetupError> {
        toml::from_str(text).map_err(|e| SetupError::Parse {
            spec: source.to_string(),
            message: armsim_control::toml_message(text, &e),
        })
    }

    /// The checks that need only the spec itself (the robot's are in
    /// [`crate::arm::setup::prepare`]); errors name `source` and the field.
    pub fn validate(&self, source: &str) -> Result<(), SetupError> {
        let s = self;
        let field =
            |f: &str, v: &dyn std::fmt::Display, e: &str| SetupError::field(source, f, v, e);
        if !(s.physics_dt.is_finite() && s.physics_dt >= 1e-6 && s.physics_dt <= 0.1) {
            return Err(field(
                "physics_dt",
                &s.physics_dt,
                "a step from 1e-6 to 0.1 s",
            ));
        }
        if !(s.control_period.is_finite() && s.control_period > 0.0 && s.control_period <= 0.1) {
            return Err(field(
                "control_period",
                &s.control_period,
                "a period from physics_dt to 0.1 s",
            ));
        }
        let ratio = s.control_period / s.physics_dt;
        if !(ratio >= 1.0 - 1e-9 && (ratio - ratio.round()).abs() < 1e-6) {
            return Err(SetupError::Conflict {
                spec: source.into(),
                message: format!(
                    "`control_period` = {} must be a whole multiple of `physics_dt` = {}",
                    s.control_period, s.physics_dt
                ),
            });
        }
        if !(1..=MAX_REPETITIONS).contains(&s.repetitions) {
            return Err(field(
                "repetitions",
                &s.repetitions,
                &format!("from 1 to {MAX_REPETITIONS}"),
            ));
        }
        for (i, g) in s.gravity.iter().enumerate() {
            if !(g.is_finite() && g.abs() <= 1000.0) {
                return Err(field(
                    &format!("gravity[{i}]"),
                    g,
                    "a finite acceleration, |g| ≤ 1000 m/s²",
                ));
            }
        }
        if s.outputs.csv_every == 0 {
            return Err(field("outputs.csv_every", &0, "at least 1"));
        }
        let rest = s.trajectory.rest;
        if !(rest.is_finite() && (0.0..=MAX_SEGMENT_TIME).contains(&rest)) {
            return Err(field(
                "trajectory.rest",
                &rest,
                &format!("a time from 0 to {MAX_SEGMENT_TIME} s"),
            ));
        }
        s.training
            .validate("training.")
            .map_err(|e| field(&e.field, &e.value, &e.expected))?;
        s.patterns
            .validate("patterns.")
            .map_err(|e| field(&e.field, &e.value, &e.expected))?;
        if s.modes.is_empty() {
            return Err(field(
                "modes",
                &"[]",
                "some of \"none\", \"nn\", \"nn_fuzzy\"",
            ));
        }
        if !(s.steady_state_window.is_finite() && s.steady_state_window > 0.0) {
            return Err(field(
                "steady_state_window",
                &s.steady_state_window,
                "a positive time",
            ));
        }
        self.validate_outputs(source)?;
        if s.self_collision && s.engine != EngineKind::Rapier {
            return Err(SetupError::Conflict {
                spec: source.into(),
                message: "`self_collision = true` needs `engine = \"rapier\"` (the reference engine has no contacts)".into(),
            });
        }
        for (name, v) in &s.friction_variation {
            if !(v.is_finite() && *v > 0.0) {
                return Err(field(
                    &format!("friction_variation.{name}"),
                    v,
                    "a positive factor",
                ));
            }
        }
        if let Some(z) = s.damping_ratio {
            if !(z.is_finite() && z >= 0.0) {
                return Err(field("damping_ratio", &z, "ζ ≥ 0"));
            }
        }
        self.validate_trajectory(source)?;
        self.check_work(source)
    }

    /// The outputs' fields (the video's size, rate and mode).
    fn validate_outputs(&self, source: &str) -> Result<(), SetupError> {
        let s = self;
        let field =
            |f: &str, v: &dyn std::fmt::Display, e: &str| SetupError::field(source, f, v, e);
        if s.outputs.video {
            let o = &s.outputs;
            let [w, h] = o.video_size;
            if !(16..=8192).contains(&w) || !(16..=8192).contains(&h) || w % 2 != 0 || h % 2 != 0 {
                return Err(field(
                    "outputs.video_size",
                    &format!("[{w}, {h}]"),
                    "an even width and height, 16 to 8192 pixels",
                ));
            }
            if !(o.video_fps.is_finite() && o.video_fps > 0.0 && o.video_fps <= 240.0) {
                return Err(field(
                    "outputs.video_fps",
                    &o.video_fps,
                    "frames per second, 0 < fps <= 240",
                ));
            }
            if !s.modes.contains(&o.video_mode) {
                return Err(field(
                    "outputs.video_mode",
                    &format!("\"{}\"", o.video_mode.name()),
                    "one of `modes`",
                ));
            }
            if !o.csv {
                return Err(SetupError::Conflict {
                    spec: source.into(),
                    message: "`outputs.video = true` needs `outputs.csv = true` (the video is rendered from the CSVs)".into(),
                });
            }
        }
        Ok(())
    }

    /// The segments' durations, holds and targets.
    fn validate_trajectory(&self, source: &str) -> Result<(), SetupError> {
        let s = self;
        let field =
            |f: &str, v: &dyn std::fmt::Display, e: &str| SetupError::field(source, f, v, e);
        if s.trajectory.segments.is_empty() {
            return Err(field("trajectory.segments", &"[]", "at least one segment"));
        }
        for (k, seg) in s.trajectory.segments.iter().enumerate() {
            if !(seg.duration.is_finite() && seg.duration > 0.0 && seg.duration <= MAX_SEGMENT_TIME)
            {
                return Err(field(
                    &format!("trajectory.segments[{k}].duration"),
                    &seg.duration,
                    &format!("a positive time up to {MAX_SEGMENT_TIME} s"),
                ));
            }
            if !(seg.hold.is_finite()
                && seg.hold >= s.steady_state_window
                && seg.hold <= MAX_SEGMENT_TIME)
            {
                return Err(field(
                    &format!("trajectory.segments[{k}].hold"),
                    &seg.hold,
                    &format!(
                        "at least the steady_state_window ({}) and at most {MAX_SEGMENT_TIME} s",
                        s.steady_state_window
                    ),
                ));
            }
            for (name, q) in &seg.targets {
                if !q.is_finite() {
                    return Err(field(
                        &format!("trajectory.segments[{k}].targets.{name}"),
                        q,
                        "a finite angle [rad]",
                    ));
                }
            }
        }
        Ok(())
    }

    /// One repetition's duration \[s\]: the rest, then every move and hold.
    pub fn repetition_time(&self) -> f64 {
        self.trajectory.rest
            + self
                .trajectory
                .segments
                .iter()
                .map(|s| s.duration + s.hold)
                .sum::<f64>()
    }

    /// The work ceilings: physics steps of the whole run, video frames.
    fn check_work(&self, source: &str) -> Result<(), SetupError> {
        let time = self.repetition_time();
        let steps = self.modes.len() as f64 * self.repetitions as f64 * time / self.physics_dt;
        if steps > MAX_PHYSICS_STEPS {
            return Err(SetupError::Conflict {
                spec: source.into(),
                message: format!(
                    "the run asks for {steps:.3e} physics steps ({} modes × {} repetitions × {time} s / physics_dt {} s), above the ceiling of {MAX_PHYSICS_STEPS:e}: shorten the trajectory, or use fewer repetitions or a longer step",
                    self.modes.len(),
                    self.repetitions,
                    self.physics_dt
                ),
            });
        }
        if self.outputs.video {
            let frames = time * self.outputs.video_fps;
            if frames > MAX_VIDEO_FRAMES {
                return Err(SetupError::field(
                    source,
                    "outputs.video_fps",
                    self.outputs.video_fps,
                    format!(
                        "a rate that keeps one repetition ({time} s) under {MAX_VIDEO_FRAMES:e} frames (this asks for {frames:.0})"
                    ),
                ));
            }
        }
        Ok(())
    }

    /// The spec with every default filled in, as TOML.
    pub fn to_toml(&self) -> String {
        toml::to_string_pretty(self).unwrap_or_default()
    }
}
