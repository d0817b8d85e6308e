//! The experiment spec (TOML). Every field has a documented default; unknown keys are refused.

use std::collections::BTreeMap;
use std::path::PathBuf;

pub use armsim_actuator::FrictionLawKind;
use armsim_control::{CompensationMode, PatternProtocol, TrainConfig};
use serde::{Deserialize, Serialize};

use crate::engine::EngineKind;
use crate::error::SetupError;

pub use armsim_control::NetworkInput;

/// A point mass carried by a link: a payload at the end effector (or anywhere on the arm).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PayloadSpec {
    /// The link that carries it; it must move (not the fixed base). Required.
    pub link: String,
    /// Its mass \[kg\], from 0 to 10⁴. Required.
    pub mass: f64,
    /// Its position in the link's frame \[m\]. Default [0, 0, 0].
    #[serde(default)]
    pub com: [f64; 3],
}

/// The feed-forward added to PD.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Feedforward {
    /// g_j(q)/n at the measured q (with `gravity_feedforward = true`; none without). The default.
    #[default]
    Gravity,
    /// Inverse dynamics of the reference plus the rotor inertia.
    InverseDynamics,
}

/// One segment of the trajectory: a motion of one of four kinds ([`Motion`]), then a hold. In the
/// TOML the kind is the key that is present: `targets` (the default; empty targets hold still for
/// `duration`), `waypoints`, `cartesian` or `file` (docs/guide/trajectories.md); a segment with two is
/// refused as it is parsed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "SegmentToml", into = "SegmentToml")]
pub struct Segment {
    /// Duration of the motion \[s\]. Required for `targets` and `cartesian`; not allowed for
    /// `waypoints` (the last `at`) or `file` (the file's last time).
    pub duration: Option<f64>,
    /// Hold after the motion \[s\]; e_ss is measured over the end of it. Required.
    pub hold: f64,
    /// When set, the hold goes on past `hold` until every joint that moved in the segment has
    /// settled over its e_ss window, or hunts (a limit cycle, which waiting does not end), for at
    /// most this long in all \[s\]. Unset (the default): the hold lasts `hold`.
    pub hold_max: Option<f64>,
    /// What moves.
    pub motion: Motion,
}

/// What a segment moves.
#[derive(Debug, Clone, PartialEq)]
pub enum Motion {
    /// Absolute joint targets \[rad\] reached by a minimum-jerk move; joints not listed stay where
    /// they are (none listed: the arm holds still for the segment's duration).
    Targets(BTreeMap<String, f64>),
    /// Timed joint-space waypoints, passed through by a clamped cubic spline (C² inside, at rest at
    /// the segment's ends).
    Waypoints(Vec<Waypoint>),
    /// A straight line or an arc of a link's origin in the world frame, orientation held.
    Cartesian(CartesianSpec),
    /// A recorded joint path: a CSV with `t_s` and one column per joint name, relative to the spec.
    File(PathBuf),
}

/// A segment's kind, as the spec and summary.json name it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SegmentKind {
    /// `targets`: a minimum-jerk move to joint targets.
    Targets,
    /// `waypoints`: a spline through timed joint waypoints.
    Waypoints,
    /// `cartesian`: a line or an arc of a link's origin.
    Cartesian,
    /// `file`: a recorded joint path.
    File,
}

impl SegmentKind {
    /// The kind's name in the spec: `targets`, `waypoints`, `cartesian` or `file`.
    pub fn name(self) -> &'static str {
        match self {
            SegmentKind::Targets => "targets",
            SegmentKind::Waypoints => "waypoints",
            SegmentKind::Cartesian => "cartesian",
            SegmentKind::File => "file",
        }
    }
}

impl std::fmt::Display for SegmentKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// A segment as written in the TOML: every kind's key optional, at most one of them present.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct SegmentToml {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    duration: Option<f64>,
    hold: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    hold_max: Option<f64>,
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    targets: BTreeMap<String, f64>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    waypoints: Vec<Waypoint>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    cartesian: Option<CartesianSpec>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    file: Option<PathBuf>,
}

impl TryFrom<SegmentToml> for Segment {
    type Error = String;

    fn try_from(t: SegmentToml) -> Result<Self, String> {
        let mut motions = Vec::new();
        if !t.targets.is_empty() {
            motions.push(Motion::Targets(t.targets));
        }
        if !t.waypoints.is_empty() {
            motions.push(Motion::Waypoints(t.waypoints));
        }
        if let Some(c) = t.cartesian {
            motions.push(Motion::Cartesian(c));
        }
        if let Some(f) = t.file {
            motions.push(Motion::File(f));
        }
        if motions.len() > 1 {
            return Err(
                "this segment mixes kinds: give one of `targets`, `waypoints`, `cartesian` or `file`"
                    .into(),
            );
        }
        Ok(Segment {
            duration: t.duration,
            hold: t.hold,
            hold_max: t.hold_max,
            motion: motions
                .pop()
                .unwrap_or_else(|| Motion::Targets(BTreeMap::new())),
        })
    }
}

impl From<Segment> for SegmentToml {
    fn from(s: Segment) -> Self {
        let mut t = SegmentToml {
            duration: s.duration,
            hold: s.hold,
            hold_max: s.hold_max,
            targets: BTreeMap::new(),
            waypoints: Vec::new(),
            cartesian: None,
            file: None,
        };
        match s.motion {
            Motion::Targets(x) => t.targets = x,
            Motion::Waypoints(x) => t.waypoints = x,
            Motion::Cartesian(x) => t.cartesian = Some(x),
            Motion::File(x) => t.file = Some(x),
        }
        t
    }
}

/// One timed waypoint of a `waypoints` segment.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Waypoint {
    /// Time from the segment's start \[s\], > 0 and increasing along the list.
    pub at: f64,
    /// Joint angles \[rad\]; unlisted joints keep their last value.
    pub q: BTreeMap<String, f64>,
}

/// The path shape of a Cartesian segment.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum CartesianPath {
    /// A straight line from the start to `to`. The default.
    #[default]
    Line,
    /// The circular arc from the start through `via` to `to`.
    Arc,
}

/// A Cartesian segment: the origin of `link` moves along a line (or an arc) in the world frame with
/// a minimum-jerk time law, its orientation held; joint references by damped least-squares IK.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CartesianSpec {
    /// The link whose origin moves. Required.
    pub link: String,
    /// End position of the link origin in the world frame \[m\]. Required.
    pub to: [f64; 3],
    /// `line` (default) or `arc`.
    #[serde(default)]
    pub path: CartesianPath,
    /// A point the arc passes through \[m\]; required for `arc`, not allowed for `line`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub via: Option<[f64; 3]>,
}

impl Segment {
    /// The segment's kind.
    pub fn kind(&self) -> SegmentKind {
        match self.motion {
            Motion::Targets(_) => SegmentKind::Targets,
            Motion::Waypoints(_) => SegmentKind::Waypoints,
            Motion::Cartesian(_) => SegmentKind::Cartesian,
            Motion::File(_) => SegmentKind::File,
        }
    }
}

/// The trajectory: a home pose, a rest, then segments.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrajectorySpec {
    /// Start pose \[rad\] per joint; unlisted joints start at 0. Default: all 0.
    pub home: BTreeMap<String, f64>,
    /// Rest at home before the first segment \[s\]. Default 0.2.
    pub rest: f64,
    /// The segments, in order. Required (at least one).
    pub segments: Vec<Segment>,
}

impl Default for TrajectorySpec {
    /// Home at 0, a rest of 0.2 s, no segments (a spec must give at least one).
    fn default() -> Self {
        TrajectorySpec {
            home: BTreeMap::new(),
            rest: 0.2,
            segments: Vec::new(),
        }
    }
}

/// What is written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct OutputSpec {
    /// One CSV per mode and repetition. Default true.
    pub csv: bool,
    /// Keep every this many control instants in the CSVs. Default 10 (10 ms rows at 1 ms).
    pub csv_every: usize,
    /// PNG plots and report.md. Default true.
    pub plots: bool,
    /// An MP4 (`video.mp4`) of the last repetition of `video_mode`, beside the last repetition of
    /// `none` (split screen) where both ran and the width splits into even halves, rendered headless
    /// from the CSVs (so `csv` must be on). Default false.
    pub video: bool,
    /// Video frame size \[px\], [width, height], even, 16 to 8192. Default [1280, 720].
    pub video_size: [u32; 2],
    /// Video frames per second, in (0, 240]. Default 30.
    pub video_fps: f64,
    /// The mode whose last repetition the video shows; one of `modes`. Default nn_fuzzy.
    pub video_mode: CompensationMode,
    /// A joint whose compensator is traced in nn_fuzzy at every control period, with its inputs
    /// and output at full precision, in `csv/trace/` (for replaying it on a drive's compensator:
    /// docs/guide/firmware.md). Default: none.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub compensator_trace: Option<String>,
}

impl Default for OutputSpec {
    fn default() -> Self {
        OutputSpec {
            csv: true,
            csv_every: 10,
            plots: true,
            video: false,
            video_size: [1280, 720],
            video_fps: 30.0,
            video_mode: CompensationMode::NnFuzzy,
            compensator_trace: None,
        }
    }
}

/// An arm experiment.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ExperimentSpec {
    /// A robot folder (`robot.urdf` or `robot.toml`, and `actuators.toml`) or a URDF file; relative
    /// to the spec's folder, else to the current directory. Default `robots/ur5`.
    pub robot: PathBuf,
    /// The actuators file (relative as `robot`). Required where `robot` is a URDF; overrides a robot
    /// folder's `actuators.toml`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub actuators: Option<PathBuf>,
    /// `package://NAME/...` lookups, NAME → folder relative to the spec's folder; searched after
    /// `--package-path` flags and `ROS_PACKAGE_PATH`.
    #[serde(skip_serializing_if = "BTreeMap::is_empty")]
    pub package_paths: BTreeMap<String, PathBuf>,
    /// Joints held at a position \[rad or m\] and merged like fixed joints, on top of (and over)
    /// the actuators file's `[locked]` table.
    #[serde(skip_serializing_if = "BTreeMap::is_empty")]
    pub locked: BTreeMap<String, f64>,
    /// Joints that follow their reference ideally (position servos without a drive model: no rotor,
    /// friction, network or fuzzy gain), on top of the actuators file's `ideal` list; a table the
    /// file has for one of them is not used. Default none.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub ideal: Vec<String>,
    /// `rapier` or `featherstone`. Default rapier.
    pub engine: EngineKind,
    /// Physics step \[s\]. Default 1e-3.
    pub physics_dt: f64,
    /// Control period \[s\], a multiple of the physics step. Default 1e-3.
    pub control_period: f64,
    /// Gravity in the world frame \[m/s²\]. Default [0, 0, −9.81].
    pub gravity: [f64; 3],
    /// PD + G: add the model's gravity torque g_j(q)/n to the PD torque. Default true.
    pub gravity_feedforward: bool,
    /// What PD adds besides its own torque: `gravity` (the paper's PD + G, g_j(q)/n at the measured
    /// q; needs `gravity_feedforward = true`) or `inverse_dynamics` (RNEA on the reference,
    /// `τ(q_ref, q̇_ref, q̈_ref)/n`, plus the rotor's own inertia `n·I_r·q̈_ref`, rotor side).
    /// Default gravity.
    pub feedforward: Feedforward,
    /// The network's torque input: `resulting` (T_m − g_j/n) or `motor` (T_m). Default resulting.
    pub network_input: NetworkInput,
    /// Compensation modes to compare. Default ["none", "nn", "nn_fuzzy"].
    pub modes: Vec<CompensationMode>,
    /// Repetitions of the trajectory per mode. Default 10.
    pub repetitions: usize,
    /// Seed of the networks' patterns and weights. Default 1.
    pub seed: u64,
    /// Window at the end of each hold over which e_ss is averaged \[s\]. Default 0.2.
    pub steady_state_window: f64,
    /// Friction variation per joint (1.2 = +20%) on top of the actuator's own friction; the networks
    /// are trained on the nominal friction. Default: none.
    pub friction_variation: BTreeMap<String, f64>,
    /// Overrides every drive's damping ratio ζ (e.g. 0 for the undamped drive). Default: none.
    pub damping_ratio: Option<f64>,
    /// Scales every drive's stiffness K (the damping follows from ζ); the networks are trained for
    /// the scaled drive. Default 1.
    pub stiffness_scale: f64,
    /// The friction law every drive's plant runs on (`gomes_rosa`, `stribeck` or `lugre`), over each
    /// joint's `friction_law` in actuators.toml: with `trained_on = "gomes_rosa"`, the model-mismatch
    /// study (docs/guide/drive.md). Default: each joint's own (Gomes-Rosa where its table names none).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub plant_friction: Option<FrictionLawKind>,
    /// The friction law every network is trained on (`gomes_rosa`, `stribeck` or `lugre`): its
    /// patterns are simulated with that law on the rotor, with the joint's nominal constants.
    /// Default: the law the joint's plant runs (`plant_friction`, else the joint's own), so that a
    /// plant on another law is a mismatch study only where this names it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub trained_on: Option<FrictionLawKind>,
    /// The load-dependent friction coefficient μ of every drive (a Coulomb friction of μ·|τ_s|/n on
    /// the rotor), in [0, 1], over each joint's `load_friction`. Default: each joint's own (0).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub load_friction: Option<f64>,
    /// Whether the drives' catalogue compliance in actuators.toml (`[joints.NAME.compliance]`) is
    /// simulated; `false`: every drive is the linear spring `K`. Default true.
    #[serde(skip_serializing_if = "is_true")]
    pub compliance: bool,
    /// A point mass on a link (`payload = { link, mass, com }`), added to the link's inertia in both
    /// engines, the sizing checks and the networks' training drives. Default: none.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub payload: Option<PayloadSpec>,
    /// The fuzzy table's dead band e1 \[deg\]: |e_ss| below it leaves the gain alone (Table I's
    /// first breakpoint). Above 0 and below the next breakpoint, e2 = 0.3°. Default 0.05.
    pub fuzzy_dead_band_deg: f64,
    /// Where set (in (1, 2]), a sense whose holds hunted (a limit cycle: the compensation exceeds
    /// the friction while sliding) has its nn_fuzzy gain divided by this after the repetition. Not
    /// in the paper, whose rule learns nothing from an unsettled window. Default: none.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub fuzzy_hunting_step: Option<f64>,
    /// Which windows the nn_fuzzy gains learn from: `evidence` (the paper's rule on settled holds,
    /// lengthened by a secant step, plus what hunting and approaching holds say) or `paper` (settled
    /// holds only). Default evidence.
    pub fuzzy_rule: armsim_control::FuzzyRule,
    /// The settling law (docs/model.md, "When a hold settles"): below twice a rotor's stick-slip
    /// speed the compensation is bounded by `rest_loop_gain·|T_in|` ([`armsim_control::RestBound`]),
    /// and while a joint's reference holds still it acts only in the servo's direction
    /// ([`armsim_control::ReferencePhase`]). `false`: Eq. 12 as the paper writes it. Default true.
    pub settling_law: bool,
    /// The settling law's loop gain at rest, in (0, 1), for every drive. Default: per drive,
    /// `1 − e1·Kp/(2 f_s*)` (e1 the fuzzy dead band in rad, f_s* the drive's nominal stiction), so
    /// that a joint stuck at rest is at most half the dead band from its reference at the nominal
    /// friction.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rest_loop_gain: Option<f64>,
    /// The settling law's hold floor ρ in [0, 1), for every drive: while a joint's reference holds
    /// still and its rotor is below twice the stick-slip speed, the network's compensation toward
    /// the reference is at least `ρ·max(g, 1)·|T_in|`, capped by the loop gain
    /// ([`armsim_control::RestBound::floor`]); 0 turns it off. Default: per drive
    /// `1 − e1·Kp/f_s*`, so that a joint stuck at a hold is at most the dead band from its
    /// reference at the nominal friction, whatever the network's curve near breakaway.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rest_floor: Option<f64>,
    /// Self-collision between the links' URDF collision shapes (rapier engine only; jointed neighbours
    /// never collide). Default false: no colliders at all.
    pub self_collision: bool,
    /// Also run the side studies of the report (one repetition each): the network fed T_m instead of
    /// the resulting torque, the undamped drive (ζ = 0) at a 0.1 ms step, and PD without gravity
    /// feed-forward. Written to `studies.json` and report.md. Default false.
    pub studies: bool,
    /// The hardware-in-the-loop rehearsal: one joint's compensator on a measured rotor velocity
    /// (an encoder, a delay), compared with the exact one in report.md and `rehearsal.json`
    /// ([`crate::rehearsal`]). Default: none.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rehearsal: Option<crate::rehearsal::RehearsalSpec>,
    /// Run drives that break the sizing rule (torque limit below
    /// `max(1.5·|g_j/n|, |g_j/n| + 0.44 N·m × friction_scale)` along the trajectory) with a warning
    /// instead of refusing them. Default false.
    pub allow_undersized: bool,
    /// The link whose origin's position error (FK of q against FK of q_ref) the tracking metrics
    /// report \[mm\]. Default: the URDF's end effector (the last link of its longest chain).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub end_effector: Option<String>,
    /// The trajectory. Required: a `[trajectory]` with at least one segment.
    pub trajectory: TrajectorySpec,
    /// The folder the spec's relative paths (`file` segments) are read from; set by the loader, not
    /// by the spec. Default: the current directory.
    #[serde(skip)]
    pub spec_dir: PathBuf,
    /// Outputs.
    pub outputs: OutputSpec,
    /// Network training. Default: [`TrainConfig::default`].
    pub training: TrainConfig,
    /// Training patterns. Default: [`PatternProtocol::default`].
    pub patterns: PatternProtocol,
    /// The `[sweep]` table, as written: a sweep over this experiment, read and checked by
    /// `armsim-sweep` (`armsim sweep`); the arm keeps it opaque and `armsim run` refuses a spec that
    /// has one. Default: none.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sweep: Option<toml::Table>,
}

fn is_true(x: &bool) -> bool {
    *x
}

impl Default for ExperimentSpec {
    /// Every default the field docs state, with an empty trajectory: the one place they are
    /// written (`tests/docs.rs` checks the spec reference against it). A spec without
    /// `[trajectory]` segments is refused by [`ExperimentSpec::validate`].
    fn default() -> Self {
        ExperimentSpec {
            robot: PathBuf::from("robots/ur5"),
            actuators: None,
            package_paths: BTreeMap::new(),
            locked: BTreeMap::new(),
            ideal: Vec::new(),
            engine: EngineKind::Rapier,
            physics_dt: 1e-3,
            control_period: 1e-3,
            gravity: armsim_dynamics::DEFAULT_GRAVITY,
            gravity_feedforward: true,
            feedforward: Feedforward::Gravity,
            network_input: NetworkInput::Resulting,
            modes: vec![
                CompensationMode::None,
                CompensationMode::Nn,
                CompensationMode::NnFuzzy,
            ],
            repetitions: 10,
            seed: 1,
            steady_state_window: 0.2,
            friction_variation: BTreeMap::new(),
            damping_ratio: None,
            stiffness_scale: 1.0,
            plant_friction: None,
            trained_on: None,
            load_friction: None,
            compliance: true,
            payload: None,
            fuzzy_dead_band_deg: armsim_control::FuzzyTable::default().error_deg[0],
            fuzzy_hunting_step: None,
            fuzzy_rule: armsim_control::FuzzyRule::Evidence,
            settling_law: true,
            rest_loop_gain: None,
            rest_floor: None,
            self_collision: false,
            studies: false,
            rehearsal: None,
            allow_undersized: false,
            end_effector: None,
            trajectory: TrajectorySpec::default(),
            spec_dir: PathBuf::new(),
            outputs: OutputSpec::default(),
            training: TrainConfig::default(),
            patterns: PatternProtocol::default(),
            sweep: None,
        }
    }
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
pub use armsim_output::limits::MAX_VIDEO_FRAMES;

/// The bundled default experiment (`armsim run` without a spec): the real-speed UR5 cycle.
pub const DEFAULT_SPEC: &str = include_str!("../../../assets/experiments/default.toml");
/// The bundled small-move experiment of the paper's regime (`assets/experiments/small_moves.toml`).
pub const SMALL_MOVES_SPEC: &str = include_str!("../../../assets/experiments/small_moves.toml");

impl ExperimentSpec {
    /// Parses TOML, naming `source` and the line in errors.
    pub fn parse(text: &str, source: &str) -> Result<Self, SetupError> {
        armsim_model::text_file::parse_toml(text).map_err(|error| SetupError::Parse {
            spec: source.to_string(),
            error,
        })
    }

    /// The fuzzy table's dead band, the hunting step and the settling law's loop gain.
    fn validate_fuzzy_and_settling(
        &self,
        field: &dyn Fn(&str, &dyn std::fmt::Display, &str) -> SetupError,
    ) -> Result<(), SetupError> {
        let s = self;
        let table = armsim_control::FuzzyTable::default();
        let band = s.fuzzy_dead_band_deg;
        if !(band.is_finite() && band > 0.0 && band < table.error_deg[1]) {
            return Err(field(
                "fuzzy_dead_band_deg",
                &band,
                &format!(
                    "an error above 0 and below the next breakpoint e2 = {}°",
                    table.error_deg[1]
                ),
            ));
        }
        if let Some(step) = s.fuzzy_hunting_step {
            if !(step.is_finite() && step > 1.0 && step <= 2.0) {
                return Err(field(
                    "fuzzy_hunting_step",
                    &step,
                    "a factor above 1 and at most 2",
                ));
            }
        }
        if let Some(a) = s.rest_loop_gain {
            if !(a.is_finite() && a > 0.0 && a < 1.0) {
                return Err(field(
                    "rest_loop_gain",
                    &a,
                    "a loop gain above 0 and below 1",
                ));
            }
        }
        if let Some(r) = s.rest_floor {
            if !(r.is_finite() && (0.0..1.0).contains(&r)) {
                return Err(field("rest_floor", &r, "a floor of at least 0 and below 1"));
            }
            if let Some(a) = s.rest_loop_gain.filter(|&a| r > a) {
                return Err(field(
                    "rest_floor",
                    &r,
                    &format!("a floor at most rest_loop_gain ({a})"),
                ));
            }
        }
        Ok(())
    }

    /// The checks that need only the spec itself (the robot's are in
    /// [`crate::setup::prepare`]); errors name `source` and the field.
    // Long: one range check per field, in the spec's order, each naming its field; splitting it
    // would only scatter the list a reader compares with the reference.
    pub fn validate(&self, source: &str) -> Result<(), SetupError> {
        let s = self;
        let field =
            |f: &str, v: &dyn std::fmt::Display, e: &str| SetupError::field(source, f, v, e);
        for (name, v) in &s.locked {
            if !v.is_finite() {
                return Err(field(
                    &format!("locked.{name}"),
                    v,
                    "a finite position [rad or m]",
                ));
            }
        }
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
        if s.feedforward == Feedforward::InverseDynamics && !s.gravity_feedforward {
            return Err(SetupError::Conflict {
                spec: source.into(),
                message: "`feedforward = \"inverse_dynamics\"` includes the gravity term; it cannot be combined with `gravity_feedforward = false`".into(),
            });
        }
        self.validate_modes(source)?;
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
            if !(v.is_finite() && (1e-3..=1e3).contains(v)) {
                return Err(field(
                    &format!("friction_variation.{name}"),
                    v,
                    "a factor from 0.001 to 1000",
                ));
            }
        }
        if let Some(z) = s.damping_ratio {
            if !(z.is_finite() && (0.0..=100.0).contains(&z)) {
                return Err(field("damping_ratio", &z, "ζ from 0 to 100"));
            }
        }
        if !(s.stiffness_scale.is_finite() && (1e-3..=1e3).contains(&s.stiffness_scale)) {
            return Err(field(
                "stiffness_scale",
                &s.stiffness_scale,
                "a factor from 0.001 to 1000",
            ));
        }
        s.validate_fuzzy_and_settling(&field)?;
        s.validate_drive_models(&field)?;
        if let Some(p) = &s.payload {
            if !(p.mass.is_finite() && (0.0..=1e4).contains(&p.mass)) {
                return Err(field("payload.mass", &p.mass, "a mass from 0 to 1e4 kg"));
            }
            for (i, x) in p.com.iter().enumerate() {
                if !(x.is_finite() && x.abs() <= 100.0) {
                    return Err(field(
                        &format!("payload.com[{i}]"),
                        x,
                        "a finite offset, |x| ≤ 100 m",
                    ));
                }
            }
        }
        self.validate_trajectory(source)?;
        match self.repetition_time() {
            Some(time) => self.check_work(source, time),
            None => Ok(()),
        }
    }

    /// The drive models' keys (issue 29): the load-dependent friction and the law trained on.
    fn validate_drive_models(
        &self,
        field: &dyn Fn(&str, &dyn std::fmt::Display, &str) -> SetupError,
    ) -> Result<(), SetupError> {
        if let Some(mu) = self.load_friction {
            if armsim_actuator::check_load_friction("load_friction", mu).is_err() {
                return Err(field(
                    "load_friction",
                    &mu,
                    "a load-dependent friction coefficient from 0 to 1",
                ));
            }
        }
        Ok(())
    }

    /// `modes`: some, each once.
    fn validate_modes(&self, source: &str) -> Result<(), SetupError> {
        let s = self;
        let field =
            |f: &str, v: &dyn std::fmt::Display, e: &str| SetupError::field(source, f, v, e);
        if s.modes.is_empty() {
            return Err(field(
                "modes",
                &"[]",
                "some of \"none\", \"nn\", \"nn_fuzzy\"",
            ));
        }
        if let Some(twice) = s
            .modes
            .iter()
            .enumerate()
            .find_map(|(i, m)| s.modes[..i].contains(m).then_some(m))
        {
            let names: Vec<&str> = s.modes.iter().map(|m| m.name()).collect();
            return Err(field(
                "modes",
                &format!("{names:?}"),
                &format!("each mode once (\"{}\" is listed twice)", twice.name()),
            ));
        }
        Ok(())
    }

    /// The outputs' fields (the video's size, rate and mode).
    fn validate_outputs(&self, source: &str) -> Result<(), SetupError> {
        let s = self;
        let field =
            |f: &str, v: &dyn std::fmt::Display, e: &str| SetupError::field(source, f, v, e);
        if s.outputs.video {
            let o = &s.outputs;
            let [w, h] = o.video_size;
            // The H.264 encoder's limits (level 5.2): 4096 a side, 36 864 macroblocks a frame.
            let macroblocks = u64::from(w.div_ceil(16)) * u64::from(h.div_ceil(16));
            if !(16..=4096).contains(&w)
                || !(16..=4096).contains(&h)
                || w % 2 != 0
                || h % 2 != 0
                || macroblocks * 256 > armsim_output::limits::MAX_IMAGE_PIXELS
            {
                return Err(field(
                    "outputs.video_size",
                    &format!("[{w}, {h}]"),
                    "an even width and height, 16 to 4096 pixels, at most 4096 x 2304 pixels in all (the H.264 encoder's limit)",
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
        if let Some(r) = &s.rehearsal {
            if !(16..=1 << 24).contains(&r.encoder_counts) {
                return Err(field(
                    "rehearsal.encoder_counts",
                    &r.encoder_counts,
                    "counts per rotor turn, 16 to 16777216",
                ));
            }
            if r.delays.is_empty()
                || r.delays.len() > 8
                || r.delays.iter().any(|d| *d > crate::rehearsal::MAX_DELAY)
            {
                return Err(field(
                    "rehearsal.delays",
                    &format!("{:?}", r.delays),
                    "1 to 8 delays, each 0 to 16 control periods",
                ));
            }
            if r.velocity_windows.len() > 8
                || r.velocity_windows
                    .iter()
                    .any(|w| !(2..=crate::rehearsal::MAX_WINDOW).contains(w))
            {
                return Err(field(
                    "rehearsal.velocity_windows",
                    &format!("{:?}", r.velocity_windows),
                    "at most 8 windows, each 2 to 64 control periods",
                ));
            }
            if !s.modes.contains(&CompensationMode::NnFuzzy) {
                return Err(field(
                    "rehearsal.joint",
                    &format!("\"{}\"", r.joint.escape_debug()),
                    "a spec whose `modes` include \"nn_fuzzy\" (the rehearsal runs its last gains)",
                ));
            }
        }
        if let Some(joint) = &s.outputs.compensator_trace {
            let shown = format!("\"{}\"", joint.escape_debug());
            if !s.modes.contains(&CompensationMode::NnFuzzy) {
                return Err(field(
                    "outputs.compensator_trace",
                    &shown,
                    "a spec whose `modes` include \"nn_fuzzy\" (the compensator traced is nn_fuzzy's)",
                ));
            }
            if !s.outputs.csv {
                return Err(field(
                    "outputs.compensator_trace",
                    &shown,
                    "`outputs.csv = true` (the trace is written beside the CSVs)",
                ));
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
            self.validate_segment(source, k, seg)?;
        }
        Ok(())
    }

    /// One segment: one kind, its duration rule, finite values.
    fn validate_segment(&self, source: &str, k: usize, seg: &Segment) -> Result<(), SetupError> {
        let field =
            |f: &str, v: &dyn std::fmt::Display, e: &str| SetupError::field(source, f, v, e);
        let at = |f: &str| format!("trajectory.segments[{k}].{f}");
        let needs_duration = matches!(seg.kind(), SegmentKind::Targets | SegmentKind::Cartesian);
        match (seg.duration, needs_duration) {
            (None, true) => {
                return Err(field(
                    &at("duration"),
                    &"(missing)",
                    &format!("a duration for a `{}` segment", seg.kind()),
                ))
            }
            (Some(d), false) => {
                return Err(SetupError::Conflict {
                    spec: source.into(),
                    message: format!(
                        "`trajectory.segments[{k}].duration` = {d}: a `{}` segment takes its duration from {}; remove `duration`",
                        seg.kind(),
                        if seg.kind() == SegmentKind::File {
                            "the file"
                        } else {
                            "its last `at`"
                        }
                    ),
                })
            }
            (Some(d), true) => {
                if !(d.is_finite() && d > 0.0 && d <= MAX_SEGMENT_TIME) {
                    return Err(field(
                        &at("duration"),
                        &d,
                        &format!("a positive time up to {MAX_SEGMENT_TIME} s"),
                    ));
                }
            }
            (None, false) => {}
        }
        if !(seg.hold.is_finite()
            && seg.hold >= self.steady_state_window
            && seg.hold <= MAX_SEGMENT_TIME)
        {
            return Err(field(
                &at("hold"),
                &seg.hold,
                &format!(
                    "at least the steady_state_window ({}) and at most {MAX_SEGMENT_TIME} s",
                    self.steady_state_window
                ),
            ));
        }
        if let Some(m) = seg.hold_max {
            if !(m.is_finite() && m >= seg.hold && m <= MAX_SEGMENT_TIME) {
                return Err(field(
                    &at("hold_max"),
                    &m,
                    &format!(
                        "at least the segment's hold ({} s) and at most {MAX_SEGMENT_TIME} s",
                        seg.hold
                    ),
                ));
            }
        }
        match &seg.motion {
            Motion::Targets(targets) => {
                for (name, q) in targets {
                    if !q.is_finite() {
                        return Err(field(
                            &at(&format!("targets.{name}")),
                            q,
                            "a finite angle [rad]",
                        ));
                    }
                }
            }
            Motion::Waypoints(waypoints) => validate_waypoints(source, k, waypoints)?,
            Motion::Cartesian(c) => validate_cartesian(source, k, c)?,
            Motion::File(_) => {}
        }
        Ok(())
    }

    /// `path` as the spec means it: absolute, else beside the spec where that exists, else from the
    /// current directory (the bundled specs name `robots/...` from the repository root).
    pub fn resolve_path(&self, path: &std::path::Path) -> PathBuf {
        if path.is_absolute() {
            return path.to_path_buf();
        }
        let beside = self.spec_dir.join(path);
        if !self.spec_dir.as_os_str().is_empty() && beside.exists() {
            beside
        } else {
            path.to_path_buf()
        }
    }

    /// The spec's robot: its folder or URDF, actuators, package paths (`flags` first).
    pub fn robot_source(
        &self,
        source: &str,
        flags: &[(String, PathBuf)],
    ) -> Result<armsim_model::robot::RobotSource, SetupError> {
        let later: Vec<(String, PathBuf)> = self
            .package_paths
            .iter()
            .map(|(k, v)| (k.clone(), self.spec_dir.join(v)))
            .collect();
        let actuators = self.actuators.as_ref().map(|a| self.resolve_path(a));
        armsim_model::robot::resolve_robot(
            &self.resolve_path(&self.robot),
            actuators.as_deref(),
            flags,
            &later,
            true,
        )
        .map_err(|e| SetupError::Robot {
            spec: source.into(),
            source: e,
        })
    }

    /// One repetition's longest duration \[s\] where every segment's duration is in the spec
    /// (`None` with a `file` segment, whose duration is the file's): the rest, then every motion
    /// and hold, each hold at its `hold_max` where it has one.
    pub fn repetition_time(&self) -> Option<f64> {
        let mut t = self.trajectory.rest;
        for seg in &self.trajectory.segments {
            let motion = match &seg.motion {
                Motion::Waypoints(w) => w.last().map(|w| w.at).unwrap_or(0.0),
                Motion::File(_) => return None,
                Motion::Targets(_) | Motion::Cartesian(_) => seg.duration.unwrap_or(0.0),
            };
            t += motion + seg.hold_max.unwrap_or(seg.hold);
        }
        Some(t)
    }

    /// The work ceilings for a repetition of `time` seconds: physics steps of the whole run, video
    /// frames. Checked by [`ExperimentSpec::validate`] where the spec fixes the time, and again on the
    /// resolved trajectory.
    pub fn check_work(&self, source: &str, time: f64) -> Result<(), SetupError> {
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

    /// The spec with its robot, actuators, package paths and recorded-path files made absolute (as
    /// [`Self::resolve_path`] finds them), so that a run's `spec.toml` names the same files from
    /// anywhere.
    pub fn with_absolute_paths(&self) -> Self {
        let absolute = |p: PathBuf| {
            std::fs::canonicalize(&p)
                .unwrap_or_else(|_| std::env::current_dir().map(|d| d.join(&p)).unwrap_or(p))
        };
        let mut s = self.clone();
        s.robot = absolute(self.resolve_path(&self.robot));
        s.actuators = self
            .actuators
            .as_ref()
            .map(|a| absolute(self.resolve_path(a)));
        s.package_paths = self
            .package_paths
            .iter()
            .map(|(k, v)| (k.clone(), absolute(self.spec_dir.join(v))))
            .collect();
        for seg in &mut s.trajectory.segments {
            if let Motion::File(f) = &mut seg.motion {
                *f = absolute(self.spec_dir.join(&*f));
            }
        }
        s
    }

    /// The fuzzy table this spec adapts its gains with: Table I with the spec's dead band.
    pub fn fuzzy_table(&self) -> armsim_control::FuzzyTable {
        let mut table = armsim_control::FuzzyTable::default();
        table.error_deg[0] = self.fuzzy_dead_band_deg;
        table
    }

    /// The spec with every default filled in, as TOML.
    pub fn to_toml(&self) -> String {
        toml::to_string_pretty(self).unwrap_or_default()
    }
}

/// A `waypoints` segment's times (increasing, positive) and angles (finite).
fn validate_waypoints(source: &str, k: usize, waypoints: &[Waypoint]) -> Result<(), SetupError> {
    let field = |f: &str, v: &dyn std::fmt::Display, e: &str| SetupError::field(source, f, v, e);
    let at = |f: &str| format!("trajectory.segments[{k}].{f}");
    let mut last = 0.0;
    for (w, p) in waypoints.iter().enumerate() {
        if !(p.at.is_finite() && p.at > last && p.at <= MAX_SEGMENT_TIME) {
            return Err(field(
                &at(&format!("waypoints[{w}].at")),
                &p.at,
                &format!(
                    "a time after the previous waypoint's ({last} s), at most {MAX_SEGMENT_TIME} s"
                ),
            ));
        }
        last = p.at;
        for (name, q) in &p.q {
            if !q.is_finite() {
                return Err(field(
                    &at(&format!("waypoints[{w}].q.{name}")),
                    q,
                    "a finite angle [rad]",
                ));
            }
        }
    }
    Ok(())
}

/// A `cartesian` segment's points (finite) and its `via` (required by an arc, refused by a line).
fn validate_cartesian(source: &str, k: usize, c: &CartesianSpec) -> Result<(), SetupError> {
    let field = |f: &str, v: &dyn std::fmt::Display, e: &str| SetupError::field(source, f, v, e);
    let at = |f: &str| format!("trajectory.segments[{k}].{f}");
    for (i, x) in c.to.iter().enumerate() {
        if !(x.is_finite() && x.abs() <= 1e3) {
            return Err(field(
                &at(&format!("cartesian.to[{i}]")),
                x,
                "a finite position [m]",
            ));
        }
    }
    match (c.path, c.via) {
        (CartesianPath::Arc, None) => {
            let expected = "a point [x, y, z] for `path = \"arc\"`";
            return Err(field(&at("cartesian.via"), &"(missing)", expected));
        }
        (CartesianPath::Line, Some(_)) => {
            let message = format!(
                "`{}` is for `path = \"arc\"`; a line takes none",
                at("cartesian.via")
            );
            return Err(SetupError::Conflict {
                spec: source.into(),
                message,
            });
        }
        (_, Some(v)) => {
            for (i, x) in v.iter().enumerate() {
                if !(x.is_finite() && x.abs() <= 1e3) {
                    let name = at(&format!("cartesian.via[{i}]"));
                    return Err(field(&name, x, "a finite position [m]"));
                }
            }
        }
        _ => {}
    }
    Ok(())
}
