//! Why a spec cannot be run. Every variant names the spec (or actuators file) and the field.

use std::path::PathBuf;

use armsim_actuator::ParamError;
use armsim_model::ModelError;
use thiserror::Error;

/// A spec that cannot be run, found before any simulation.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum SetupError {
    /// The spec text does not parse (TOML syntax, a wrong type, an unknown or missing key).
    #[error("{spec}: {error}")]
    Parse {
        /// The spec's name (its path, or the built-in default's).
        spec: String,
        /// Line, column, key and the parser's message.
        error: armsim_model::TomlError,
    },
    /// A field holds a value outside its range.
    #[error("{spec}: `{field}` = {value}: expected {expected}")]
    Field {
        /// The spec's name.
        spec: String,
        /// Dotted path of the field.
        field: String,
        /// The value found, as written.
        value: String,
        /// What a valid value looks like.
        expected: String,
    },
    /// Two fields contradict each other.
    #[error("{spec}: {message}")]
    Conflict {
        /// The spec's name.
        spec: String,
        /// Which fields, and why.
        message: String,
    },
    /// `robot` names neither a robot folder nor a URDF, or its `robot.toml` is bad.
    #[error("{spec}: {source}")]
    Robot {
        /// The spec's name.
        spec: String,
        /// What was wrong.
        source: armsim_model::robot::RobotError,
    },
    /// A joint name that the robot does not have.
    #[error("{spec}: `{field}`: no moving joint `{joint}` in {urdf} (joints: {joints})")]
    UnknownJoint {
        /// The spec's name.
        spec: String,
        /// The field naming it.
        field: String,
        /// The name given.
        joint: String,
        /// The URDF.
        urdf: String,
        /// The robot's moving joints, comma-separated, then, where the URDF has `joint` but not as
        /// a moving joint, why: `"; `NAME` is locked at …"`, `"… mimics …"`, `"… is a fixed joint"`.
        joints: String,
    },
    /// A joint angle outside the URDF's limits.
    #[error("{spec}: {what} = {value}: outside the limits [{lower}, {upper}] of `{joint}`")]
    JointLimit {
        /// The spec's name.
        spec: String,
        /// Which angle (a field, or "home of `joint`").
        what: String,
        /// The angle \[rad\].
        value: f64,
        /// Lower limit \[rad\].
        lower: f64,
        /// Upper limit \[rad\].
        upper: f64,
        /// The joint.
        joint: String,
    },
    /// Along a segment the gravity load exceeds a drive's torque limit.
    #[error("{spec}: `trajectory.segments[{segment}]`: the gravity load of joint `{joint}` reaches {load:.3} N·m (rotor side), above its torque_limit {torque_limit} in {actuators}")]
    GravityLoad {
        /// The spec's name.
        spec: String,
        /// Segment index.
        segment: usize,
        /// The joint.
        joint: String,
        /// |g_j(q)|/n \[N·m\], rotor side.
        load: f64,
        /// The drive's torque limit \[N·m\].
        torque_limit: f64,
        /// The actuators file.
        actuators: String,
    },
    /// A drive that breaks the sizing rule along the trajectory.
    #[error("{0}")]
    Undersized(Box<UndersizedDrive>),
    /// A move that needs a rotor speed beyond the drive's rotor speed limit.
    #[error("{spec}: `trajectory.segments[{segment}]`: joint `{joint}` would need a rotor speed of {speed:.3} rad/s, beyond its drive's rotor_speed_limit ({limit:.3} rad/s, the input-speed rating): make the move slower or smaller")]
    RotorSpeed {
        /// The spec's name.
        spec: String,
        /// Segment index.
        segment: usize,
        /// The joint.
        joint: String,
        /// Peak rotor speed of the move \[rad/s\].
        speed: f64,
        /// The drive's rotor speed limit \[rad/s\].
        limit: f64,
    },
    /// An actuator parameter that is not physical.
    #[error("{}: [joints.{joint}]: {error}", file.display())]
    Actuator {
        /// The actuators file.
        file: PathBuf,
        /// The joint.
        joint: String,
        /// Which field, and what was expected.
        error: ParamError,
    },
    /// A joint's network could not be trained.
    #[error("joint `{joint}`: {error}")]
    Training {
        /// The joint.
        joint: String,
        /// Which training parameter.
        error: ParamError,
    },
    /// Interrupted (Ctrl-C) while the networks trained: those finished are in the cache.
    #[error("interrupted while training the networks: {finished} of {networks} finished{}", if *finished > 0 && *kept { " (kept in the network cache: the next run goes on from them)" } else { "" })]
    TrainingInterrupted {
        /// Networks trained to the end (or loaded from the cache) before the interrupt.
        finished: usize,
        /// Networks the run needs.
        networks: usize,
        /// Whether there is a cache that keeps them.
        kept: bool,
    },
    /// The URDF or the actuators file.
    #[error(transparent)]
    Model(#[from] ModelError),
}

impl SetupError {
    /// A [`SetupError::Field`] error.
    pub fn field(
        spec: &str,
        field: impl Into<String>,
        value: impl std::fmt::Display,
        expected: impl Into<String>,
    ) -> Self {
        // A huge or tiny number is shown in scientific notation, not as its 300 digits.
        let mut value = value.to_string();
        if value.len() > 20 {
            if let Ok(x) = value.parse::<f64>() {
                value = format!("{x:e}");
            }
        }
        SetupError::Field {
            spec: spec.to_string(),
            field: field.into(),
            value,
            expected: expected.into(),
        }
    }
}

/// A drive whose torque limit breaks the sizing rule ([`armsim_actuator::required_torque`]).
#[derive(Debug, Error)]
#[error("{spec}: joint `{joint}`: torque_limit {torque_limit} N·m in {actuators} cannot carry the gravity load ({load:.3} N·m at the rotor) plus the friction envelope ({envelope:.3} N·m) in the {sense} sense: {missing:.3} N·m missing (the sizing rule asks for {need:.3} N·m; `allow_undersized = true` runs it anyway)")]
pub struct UndersizedDrive {
    /// The spec's name.
    pub spec: String,
    /// The joint.
    pub joint: String,
    /// The sense in which the load adds to the friction ("+" or "−").
    pub sense: &'static str,
    /// Worst |g_j/n| along the trajectory \[N·m\].
    pub load: f64,
    /// 0.44 N·m × friction_scale \[N·m\].
    pub envelope: f64,
    /// The rule's torque \[N·m\].
    pub need: f64,
    /// need − torque_limit \[N·m\].
    pub missing: f64,
    /// The drive's torque limit \[N·m\].
    pub torque_limit: f64,
    /// The actuators file.
    pub actuators: String,
}
