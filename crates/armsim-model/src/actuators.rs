//! `actuators.toml` beside a URDF: the harmonic drive, friction and PD gains of every moving joint.
//!
//! ```toml
//! [joints.shoulder]
//! gear_ratio = 160.0      # n
//! rotor_inertia = 2e-3    # I_r [kg m^2]
//! stiffness = 1e5         # K [N m/rad], link side
//! damping_ratio = 0.05    # ζ, D = 2 ζ sqrt(K M_jj)        (default 0.05)
//! torque_limit = 1.2      # [N m], rotor side
//! friction_scale = 2.0    # the paper's friction times this size factor (default 1)
//! kp = 40.0               # rotor N m per link rad
//! # kd: default 2 sqrt(kp (I_r + M_jj/n^2) n), M_jj at q = 0
//! # [joints.shoulder.friction] overrides single coefficients of the paper's friction
//! # friction_law = "lugre"   # the plant's law: gomes_rosa (default), stribeck or lugre
//! # load_friction = 0.1      # μ: a Coulomb friction of μ |τ_s|/n on the rotor (default 0)
//! # [joints.shoulder.stribeck] and [joints.shoulder.lugre]: those laws' coefficients
//! # [joints.shoulder.compliance]: K1/K2/K3, hysteresis, lost motion, kinematic error (all off)
//!
//! [locked]                # joints held at a position and merged like fixed joints
//! finger_joint = 0.02     # [rad or m], within the joint's limits; no [joints.*] table
//! ```
//!
//! A joint that is not a harmonic drive but follows its reference ideally (a position-controlled
//! servo: no rotor, no friction, no network) is listed before the tables, and has none:
//!
//! ```toml
//! ideal = ["wrist_roll"]  # no [joints.wrist_roll] table
//! ```
//!
//! Locked joints are read first ([`ActuatorsFile::locked`]): they shape the model the rest is
//! matched against.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use armsim_actuator::{
    ComplianceParams, FrictionLawKind, FrictionParams, LugreParams, StribeckParams,
    PAPER_FRICTION_ENVELOPE,
};
use serde::{Deserialize, Serialize};

use crate::error::{Location, ModelError};
use crate::model::RobotModel;
use crate::text_file::line_of;

fn default_damping_ratio() -> f64 {
    0.05
}

fn one() -> f64 {
    1.0
}

/// One joint's actuator.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointActuator {
    /// Gear ratio n > 0. Required.
    pub gear_ratio: f64,
    /// Rotor inertia I_r \[kg·m²\] > 0. Required.
    pub rotor_inertia: f64,
    /// Drive stiffness K \[N·m/rad\], link side, > 0. Required.
    pub stiffness: f64,
    /// Structural damping ratio ζ ≥ 0; D = 2ζ√(K·M_jj). Default 0.05.
    #[serde(default = "default_damping_ratio")]
    pub damping_ratio: f64,
    /// Motor torque limit \[N·m\], rotor side, > 0. Required.
    pub torque_limit: f64,
    /// Size factor of the friction: multiplies the polynomial coefficients. Default 1.
    #[serde(default = "one")]
    pub friction_scale: f64,
    /// Friction coefficients (each defaults to the paper's). Default: the paper's.
    #[serde(default)]
    pub friction: FrictionParams,
    /// PD proportional gain \[rotor N·m per link rad\] > 0. Required.
    pub kp: f64,
    /// PD derivative gain \[rotor N·m per link rad/s\]; default critically damped at q = 0.
    pub kd: Option<f64>,
    /// Rotor speed limit, the drive's input-speed rating \[rad/s\], > 0. Default 366.5 (3500 r/min,
    /// [`armsim_actuator::RATED_INPUT_SPEED`]).
    #[serde(default = "armsim_actuator::default_rotor_speed_limit")]
    pub rotor_speed_limit: f64,
    /// The friction law the plant's rotor feels: `gomes_rosa` (the paper's, `[friction]`),
    /// `stribeck` (`[stribeck]`) or `lugre` (`[lugre]` on the `[stribeck]` curve). The network is
    /// trained on the Gomes-Rosa law whichever it is. Default `gomes_rosa`.
    #[serde(default, skip_serializing_if = "is_default")]
    pub friction_law: FrictionLawKind,
    /// The Stribeck curve (each field defaults to the paper's fit's means, [`StribeckParams`]),
    /// before `friction_scale`. Default: those.
    #[serde(default, skip_serializing_if = "is_default")]
    pub stribeck: StribeckParams,
    /// LuGre's bristles ([`LugreParams`]). Default: σ₀ = F_s/1 mrad, σ₁ = 2√(σ₀ I_r).
    #[serde(default, skip_serializing_if = "is_default")]
    pub lugre: LugreParams,
    /// The load-dependent friction coefficient μ in [0, 1]: a Coulomb friction of μ·|τ_s|/n on the
    /// rotor, on any law. Default 0.
    #[serde(default, skip_serializing_if = "is_default")]
    pub load_friction: f64,
    /// The drive's catalogue compliance (`[joints.NAME.compliance]`): the three-segment stiffness,
    /// hysteresis, lost motion and kinematic error ([`ComplianceParams`]). Default: every part off
    /// (the linear `stiffness`).
    #[serde(default, skip_serializing_if = "is_default")]
    pub compliance: ComplianceParams,
}

fn is_default<T: Default + PartialEq>(x: &T) -> bool {
    *x == T::default()
}

impl JointActuator {
    /// The friction parameters with the size factor applied.
    pub fn scaled_friction(&self) -> FrictionParams {
        self.friction.scaled(self.friction_scale)
    }

    /// The bound on the friction-relevant motor torque `|T_m − g_j/n|` \[N·m\], rotor side:
    /// [`PAPER_FRICTION_ENVELOPE`] (0.44 N·m) × `friction_scale` (DESIGN §7).
    pub fn friction_envelope(&self) -> f64 {
        PAPER_FRICTION_ENVELOPE * self.friction_scale
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Raw {
    #[serde(default)]
    ideal: Vec<toml::Spanned<String>>,
    #[serde(default)]
    joints: BTreeMap<toml::Spanned<String>, toml::Spanned<JointActuator>>,
    #[serde(default)]
    locked: BTreeMap<toml::Spanned<String>, f64>,
}

/// Only the `[locked]` table, for the first pass (the rest is checked by the second).
#[derive(Debug, Deserialize)]
struct RawLocked {
    #[serde(default)]
    locked: BTreeMap<String, toml::Value>,
}

/// What moves a joint: a harmonic drive, or an ideal position servo.
#[derive(Debug, Clone, PartialEq)]
// One per joint, read once: the unboxed table is simpler to match than a Box, at no cost that shows.
#[allow(clippy::large_enum_variant)]
pub enum JointDrive {
    /// The paper's harmonic drive, with its table.
    Harmonic(JointActuator),
    /// Follows its reference ideally: no drive model (`ideal = [...]` in the file or the spec).
    Ideal,
}

impl JointDrive {
    /// The harmonic drive's table, `None` for an ideal joint.
    pub fn harmonic(&self) -> Option<&JointActuator> {
        match self {
            JointDrive::Harmonic(a) => Some(a),
            JointDrive::Ideal => None,
        }
    }

    /// Whether the joint is ideal.
    pub fn is_ideal(&self) -> bool {
        matches!(self, JointDrive::Ideal)
    }
}

/// Every moving joint's actuator, in the model's joint order.
#[derive(Debug, Clone, PartialEq)]
pub struct ActuatorsFile {
    /// The file.
    pub path: PathBuf,
    /// One per moving joint, in `RobotModel::joints` order.
    pub joints: Vec<JointDrive>,
    /// Joints made ideal by the caller (a spec's `ideal`) whose table in this file is not used.
    pub overridden: Vec<String>,
}

impl ActuatorsFile {
    /// The harmonic drive of joint `j`, `None` where it is ideal.
    pub fn drive(&self, j: usize) -> Option<&JointActuator> {
        self.joints.get(j).and_then(JointDrive::harmonic)
    }
}

/// The ideal joints of an actuator file (`ideal`, each with its line) and of the caller
/// (`extra_ideal`, no line), each checked against `model`: listed once, not locked, not a mimic
/// follower, a moving joint.
fn ideal_joints(
    text: &str,
    path: &Path,
    model: &RobotModel,
    listed: &[toml::Spanned<String>],
    extra_ideal: &[String],
) -> Result<BTreeMap<String, Option<u32>>, ModelError> {
    let err = error_at(path);
    let raw_ideal = listed;
    let mut ideal: BTreeMap<String, Option<u32>> = BTreeMap::new();
    for name in raw_ideal {
        let line = line_of(text, name.span().start);
        if ideal.insert(name.get_ref().clone(), Some(line)).is_some() {
            return Err(err(
                Some(line),
                format!("ideal \"{}\"", name.get_ref()),
                "listed twice".into(),
            ));
        }
    }
    for name in extra_ideal {
        ideal.entry(name.clone()).or_insert(None);
    }
    for (name, line) in &ideal {
        let element = format!("ideal \"{name}\"");
        if let Some((_, v)) = model.locked_joints.iter().find(|(n, _)| n == name) {
            return Err(err(
                *line,
                element,
                format!("`{name}` is locked at {v}: a joint is locked or ideal, not both"),
            ));
        }
        if let Some(m) = model.mimic_joints.iter().find(|m| m.joint.name == *name) {
            return Err(err(
                    *line,
                    element,
                    format!(
                        "`{name}` mimics `{}`: it follows its leader and cannot be ideal on its own; make `{}` ideal, or lock it",
                        m.leader, m.leader
                    ),
                ));
        }
        if model.joint_index(name).is_none() {
            let known: Vec<&str> = model.joints.iter().map(|j| j.name.as_str()).collect();
            return Err(err(
                *line,
                element,
                format!(
                    "no moving joint `{name}` in {}: expected one of {}",
                    model.source.display(),
                    known.join(", ")
                ),
            ));
        }
    }
    Ok(ideal)
}

/// Errors attributed to `path`: (line, element, message).
fn error_at(path: &Path) -> impl Fn(Option<u32>, String, String) -> ModelError + '_ {
    move |line, element, message| ModelError {
        location: Location {
            file: path.to_path_buf(),
            line,
        },
        element,
        message,
    }
}

/// `text` as TOML into `T`; the error names the line.
fn parse_toml<T: serde::de::DeserializeOwned>(text: &str, path: &Path) -> Result<T, ModelError> {
    crate::text_file::parse_toml(text).map_err(|e| error_at(path)(e.line, "TOML".into(), e.message))
}

impl ActuatorsFile {
    /// Reads `path` and matches it against `model`'s joints.
    pub fn load(path: &Path, model: &RobotModel) -> Result<Self, ModelError> {
        Self::load_with_ideal(path, model, &[])
    }

    /// As [`Self::load`], with the joints `ideal` (a spec's `ideal`) ideal as well as the file's own;
    /// a table the file has for one of them is not used (listed in [`Self::overridden`]).
    pub fn load_with_ideal(
        path: &Path,
        model: &RobotModel,
        ideal: &[String],
    ) -> Result<Self, ModelError> {
        let text = crate::error::read_text(path)?;
        Self::parse_with_ideal(&text, path, model, ideal)
    }

    /// The `[locked]` table of the file at `path` (empty where it has none): name → position
    /// \[rad or m\], for [`crate::LoadOptions::locked`]. Values must be finite numbers.
    pub fn locked(path: &Path) -> Result<BTreeMap<String, f64>, ModelError> {
        let text = crate::error::read_text(path)?;
        Self::parse_locked(&text, path)
    }

    /// As [`Self::locked`], from `text` attributed to `path`.
    pub fn parse_locked(text: &str, path: &Path) -> Result<BTreeMap<String, f64>, ModelError> {
        let err = error_at(path);
        let raw: RawLocked = parse_toml(text, path)?;
        let mut out = BTreeMap::new();
        for (name, value) in raw.locked {
            let v = match value {
                toml::Value::Float(v) => v,
                toml::Value::Integer(i) => i as f64,
                other => {
                    return Err(err(
                        None,
                        format!("[locked] {name}"),
                        format!("= {other}: expected a position [rad or m]"),
                    ))
                }
            };
            if !v.is_finite() {
                return Err(err(
                    None,
                    format!("[locked] {name}"),
                    format!("= {v}: expected a finite position [rad or m]"),
                ));
            }
            out.insert(name, v);
        }
        Ok(out)
    }

    /// Parses `text` (attributed to `path`) against `model`.
    pub fn parse(text: &str, path: &Path, model: &RobotModel) -> Result<Self, ModelError> {
        Self::parse_with_ideal(text, path, model, &[])
    }

    /// As [`Self::parse`], with the joints `extra_ideal` ideal too ([`Self::load_with_ideal`]).
    pub fn parse_with_ideal(
        text: &str,
        path: &Path,
        model: &RobotModel,
        extra_ideal: &[String],
    ) -> Result<Self, ModelError> {
        let err = error_at(path);
        let raw: Raw = parse_toml(text, path)?;
        let ideal = ideal_joints(text, path, model, &raw.ideal, extra_ideal)?;
        for name in raw.locked.keys() {
            if !model.locked_joints.iter().any(|(n, _)| n == name.get_ref()) {
                return Err(err(
                    Some(line_of(text, name.span().start)),
                    format!("[locked] {}", name.get_ref()),
                    format!(
                        "{} was not loaded with this joint locked: load it with `ActuatorsFile::locked` of this file",
                        model.source.display()
                    ),
                ));
            }
        }
        let mut by_name: BTreeMap<String, (u32, JointActuator)> = BTreeMap::new();
        for (name, spec) in raw.joints {
            let line = line_of(text, name.span().start);
            let joint = name.into_inner();
            if let Some((_, v)) = model.locked_joints.iter().find(|(n, _)| *n == joint) {
                return Err(err(
                    Some(line),
                    format!("[joints.{joint}]"),
                    format!("`{joint}` is locked at {v}: a locked joint has no drive; remove this table or the lock"),
                ));
            }
            if let Some(m) = model.mimic_joints.iter().find(|m| m.joint.name == joint) {
                return Err(err(
                    Some(line),
                    format!("[joints.{joint}]"),
                    format!(
                        "`{joint}` mimics `{}` (q = {} q_{} + {}): it follows its leader's drive and has none of its own; remove this table, or lock it (`[locked] {joint} = VALUE`)",
                        m.leader, m.multiplier, m.leader, m.offset
                    ),
                ));
            }
            if model.joint_index(&joint).is_none() {
                let known: Vec<&str> = model.joints.iter().map(|j| j.name.as_str()).collect();
                return Err(err(
                    Some(line),
                    format!("[joints.{joint}]"),
                    format!(
                        "no moving joint `{joint}` in {}: expected one of {}",
                        model.source.display(),
                        known.join(", ")
                    ),
                ));
            }
            if let Some(own) = ideal.get(&joint) {
                if own.is_some() {
                    return Err(err(
                        Some(line),
                        format!("[joints.{joint}]"),
                        format!("`{joint}` is listed in `ideal`: an ideal joint has no drive; remove this table or the `ideal` entry"),
                    ));
                }
            }
            let spec_line = line_of(text, spec.span().start);
            let a = spec.into_inner();
            validate(&a).map_err(|(field, value, expected)| {
                err(
                    Some(spec_line),
                    format!("[joints.{joint}]"),
                    format!("field `{field}` = {value}: expected {expected}"),
                )
            })?;
            by_name.insert(joint, (line, a));
        }
        let mut joints = Vec::with_capacity(model.dof());
        let mut overridden = Vec::new();
        for j in &model.joints {
            let table = by_name.remove(&j.name);
            if ideal.contains_key(&j.name) {
                if table.is_some() {
                    overridden.push(j.name.clone());
                }
                joints.push(JointDrive::Ideal);
                continue;
            }
            match table {
                Some((_, a)) => joints.push(JointDrive::Harmonic(a)),
                None => {
                    return Err(err(
                        None,
                        format!("[joints.{}]", j.name),
                        format!(
                            "missing: every moving joint of {} needs an actuator, or `ideal = [\"{}\"]` for a joint without a drive model",
                            model.source.display(),
                            j.name
                        ),
                    ))
                }
            }
        }
        Ok(ActuatorsFile {
            path: path.to_path_buf(),
            joints,
            overridden,
        })
    }
}

fn validate(a: &JointActuator) -> Result<(), (String, f64, String)> {
    let positive = [
        ("gear_ratio", a.gear_ratio),
        ("rotor_inertia", a.rotor_inertia),
        ("stiffness", a.stiffness),
        ("torque_limit", a.torque_limit),
        ("friction_scale", a.friction_scale),
        ("kp", a.kp),
        ("rotor_speed_limit", a.rotor_speed_limit),
    ];
    for (f, v) in positive {
        if !(v.is_finite() && v > 0.0) {
            return Err((f.into(), v, "a finite positive number".into()));
        }
        armsim_actuator::check_physical("", f, v).map_err(|e| (e.field, e.value, e.expected))?;
    }
    if !(a.damping_ratio.is_finite() && a.damping_ratio >= 0.0) {
        return Err((
            "damping_ratio".into(),
            a.damping_ratio,
            "a finite number ≥ 0".into(),
        ));
    }
    armsim_actuator::check_physical("", "damping_ratio", a.damping_ratio)
        .map_err(|e| (e.field, e.value, e.expected))?;
    if let Some(kd) = a.kd {
        if !(kd.is_finite() && (0.0..=1e6).contains(&kd)) {
            return Err(("kd".into(), kd, "a gain from 0 to 1e6 N·m·s/rad".into()));
        }
    }
    // The gains and the friction size a real drive can have (docs/reference/limits.md).
    if !(1e-6..=1e6).contains(&a.kp) {
        return Err(("kp".into(), a.kp, "a gain from 1e-6 to 1e6 N·m/rad".into()));
    }
    if !(1e-3..=1e3).contains(&a.friction_scale) {
        return Err((
            "friction_scale".into(),
            a.friction_scale,
            "a factor from 0.001 to 1000".into(),
        ));
    }
    a.friction
        .validate("friction.")
        .map_err(|e| (e.field, e.value, e.expected))?;
    a.stribeck
        .validate("stribeck.")
        .and_then(|()| a.lugre.validate("lugre."))
        .and_then(|()| armsim_actuator::check_load_friction("load_friction", a.load_friction))
        .and_then(|()| a.compliance.validate("compliance."))
        .and_then(|()| a.compliance.validate_with_gear("compliance.", a.gear_ratio))
        .map_err(|e| (e.field, e.value, e.expected))
}
