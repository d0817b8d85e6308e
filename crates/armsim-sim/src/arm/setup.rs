//! From a spec to a ready arm: robot, actuators, validated trajectory, and each joint's network
//! (trained in parallel, cached under a hash of what it was trained for).

use std::path::{Path, PathBuf};

use armsim_actuator::{DriveParams, FrictionModel, Sense};
use armsim_control::{FrictionNet, MinimumJerkMove, PdGains, TrainedWeights};
use armsim_dynamics::{crba, gravity, Multibody};
use armsim_model::{load_urdf, ActuatorsFile, LoadOptions, PackagePaths, RobotModel};
use nalgebra::{DMatrix, Vector3};
use rayon::prelude::*;
use thiserror::Error;

use crate::arm::spec::ExperimentSpec;
use crate::engine::DriveSprings;
use crate::paper::train_network;

/// The spec cannot be run; says what and where.
#[derive(Debug, Error)]
#[error("{0}")]
pub struct SetupError(pub String);

/// One joint of the arm, everything the loop needs.
#[derive(Debug, Clone)]
pub struct ArmJoint {
    /// Joint name.
    pub name: String,
    /// Gear ratio n.
    pub gear_ratio: f64,
    /// Rotor inertia \[kg·m²\].
    pub rotor_inertia: f64,
    /// The plant's friction (actuator's, times the experiment's variation).
    pub friction: FrictionModel,
    /// The variation applied (1 = nominal).
    pub friction_variation: f64,
    /// The actuator's size factor of friction.
    pub friction_scale: f64,
    /// |T_m| limit \[N·m\].
    pub torque_limit: f64,
    /// |T_m − g_j/n| bound \[N·m\]: 0.44 N·m × the size factor.
    pub friction_envelope: f64,
    /// PD gains.
    pub pd: PdGains,
    /// M_jj at home \[kg·m²\].
    pub link_inertia: f64,
    /// The network (after training).
    pub net: Option<FrictionNet>,
    /// The drive the network was trained for.
    pub training_drive: DriveParams,
}

/// A resolved segment of the trajectory.
#[derive(Debug, Clone, PartialEq)]
pub struct ResolvedSegment {
    /// Per joint move (start, end, rest before it = segment start time).
    pub moves: Vec<MinimumJerkMove>,
    /// Start time of the move \[s\].
    pub start: f64,
    /// End of the hold \[s\].
    pub end: f64,
    /// Per joint: the sense of its move, if it moves.
    pub senses: Vec<Option<Sense>>,
}

/// A prepared arm.
pub struct Arm {
    /// The resolved spec.
    pub spec: ExperimentSpec,
    /// The robot.
    pub model: RobotModel,
    /// Its actuators.
    pub actuators: ActuatorsFile,
    /// Dynamics constants (for gravity and the reference engine).
    pub multibody: Multibody,
    /// Joints.
    pub joints: Vec<ArmJoint>,
    /// Drive springs (link side).
    pub springs: DriveSprings,
    /// Home pose \[rad\].
    pub home: Vec<f64>,
    /// Segments.
    pub segments: Vec<ResolvedSegment>,
    /// Total time of one repetition \[s\].
    pub total_time: f64,
}

fn err<T>(s: String) -> Result<T, SetupError> {
    Err(SetupError(s))
}

/// Loads and validates everything the spec names; fails before any simulation.
pub fn prepare(spec: &ExperimentSpec, source: &str) -> Result<Arm, SetupError> {
    let s = spec;
    if !(s.physics_dt.is_finite() && s.physics_dt > 0.0) {
        return err(format!(
            "{source}: `physics_dt` = {}: expected a positive step",
            s.physics_dt
        ));
    }
    let ratio = s.control_period / s.physics_dt;
    if !(ratio >= 1.0 - 1e-9 && (ratio - ratio.round()).abs() < 1e-6) {
        return err(format!(
            "{source}: `control_period` = {} must be a whole multiple of `physics_dt` = {}",
            s.control_period, s.physics_dt
        ));
    }
    if s.repetitions == 0 {
        return err(format!("{source}: `repetitions` = 0: expected at least 1"));
    }
    if s.modes.is_empty() {
        return err(format!(
            "{source}: `modes` is empty: expected some of \"none\", \"nn\", \"nn_fuzzy\""
        ));
    }
    if !(s.steady_state_window.is_finite() && s.steady_state_window > 0.0) {
        return err(format!("{source}: `steady_state_window` must be positive"));
    }
    if s.outputs.video {
        let o = &s.outputs;
        let [w, h] = o.video_size;
        if !(16..=8192).contains(&w) || !(16..=8192).contains(&h) || w % 2 != 0 || h % 2 != 0 {
            return err(format!(
                "{source}: `outputs.video_size` = [{w}, {h}]: expected an even width and height, 16 to 8192 pixels"
            ));
        }
        if !(o.video_fps.is_finite() && o.video_fps > 0.0 && o.video_fps <= 240.0) {
            return err(format!(
                "{source}: `outputs.video_fps` = {}: expected frames per second, 0 < fps <= 240",
                o.video_fps
            ));
        }
        if !s.modes.contains(&o.video_mode) {
            return err(format!(
                "{source}: `outputs.video_mode` = \"{}\" is not one of `modes`",
                o.video_mode.name()
            ));
        }
        if !o.csv {
            return err(format!(
                "{source}: `outputs.video = true` needs `outputs.csv = true` (the video is rendered from the CSVs)"
            ));
        }
    }
    if s.self_collision && s.engine != crate::engine::EngineKind::Rapier {
        return err(format!("{source}: `self_collision = true` needs `engine = \"rapier\"` (the reference engine has no contacts)"));
    }
    let urdf = s.robot.join("robot.urdf");
    let act_path = s.robot.join("actuators.toml");
    if !urdf.is_file() {
        return err(format!(
            "{source}: `robot` = {:?}: no robot.urdf in that folder",
            s.robot.display().to_string()
        ));
    }
    let model = load_urdf(
        &urdf,
        &LoadOptions {
            package_paths: PackagePaths::from_flags_and_env(&[]),
        },
    )
    .map_err(|e| SetupError(e.to_string()))?;
    let actuators =
        ActuatorsFile::load(&act_path, &model).map_err(|e| SetupError(e.to_string()))?;
    let n = model.dof();
    let joint = |name: &str, field: &str| -> Result<usize, SetupError> {
        model.joint_index(name).ok_or_else(|| {
            SetupError(format!(
                "{source}: `{field}`: no moving joint `{name}` in {} (joints: {})",
                urdf.display(),
                model
                    .joints
                    .iter()
                    .map(|j| j.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            ))
        })
    };
    for (name, v) in &s.friction_variation {
        joint(name, "friction_variation")?;
        if !(v.is_finite() && *v > 0.0) {
            return err(format!(
                "{source}: `friction_variation.{name}` = {v}: expected a positive factor"
            ));
        }
    }
    if let Some(z) = s.damping_ratio {
        if !(z.is_finite() && z >= 0.0) {
            return err(format!("{source}: `damping_ratio` = {z}: expected ζ ≥ 0"));
        }
    }
    let within = |j: usize, q: f64, what: String| -> Result<(), SetupError> {
        let jm = &model.joints[j];
        if !(q.is_finite() && q >= jm.lower && q <= jm.upper) {
            return err(format!(
                "{source}: {what} = {q}: outside the limits [{}, {}] of `{}`",
                jm.lower, jm.upper, jm.name
            ));
        }
        Ok(())
    };
    let mut home = vec![0.0; n];
    for (name, q) in &s.trajectory.home {
        let j = joint(name, "trajectory.home")?;
        within(j, *q, format!("`trajectory.home.{name}`"))?;
        home[j] = *q;
    }
    for (j, q) in home.iter().enumerate() {
        within(j, *q, format!("home of `{}`", model.joints[j].name))?;
    }
    if s.trajectory.segments.is_empty() {
        return err(format!(
            "{source}: `trajectory.segments` is empty: expected at least one"
        ));
    }
    // Dynamics at home: M_jj for the drives and the networks.
    let mb = Multibody::new(&model, Vector3::from(s.gravity));
    let mut ws = mb.workspace();
    let mut m = DMatrix::zeros(n, n);
    crba(&mb, &mut ws, &home, &mut m);
    let mut joints = Vec::with_capacity(n);
    let mut springs = DriveSprings {
        stiffness: vec![0.0; n],
        damping: vec![0.0; n],
    };
    for (j, a) in actuators.joints.iter().enumerate() {
        let name = model.joints[j].name.clone();
        let variation = s.friction_variation.get(&name).copied().unwrap_or(1.0);
        let nominal = a.scaled_friction();
        let friction = FrictionModel::new(nominal.scaled(variation))
            .map_err(|e| SetupError(format!("{}: [joints.{name}]: {e}", act_path.display())))?;
        let link_inertia = m[(j, j)];
        let zeta = s.damping_ratio.unwrap_or(a.damping_ratio);
        springs.stiffness[j] = a.stiffness;
        springs.damping[j] = 2.0 * zeta * (a.stiffness * link_inertia).sqrt();
        let equivalent = a.rotor_inertia + link_inertia / (a.gear_ratio * a.gear_ratio);
        let pd = PdGains {
            kp: a.kp,
            kd: a
                .kd
                .unwrap_or_else(|| PdGains::critically_damped(a.kp, equivalent, a.gear_ratio).kd),
        };
        let envelope = 0.44 * a.friction_scale;
        let training_drive = DriveParams {
            gear_ratio: a.gear_ratio,
            rotor_inertia: a.rotor_inertia,
            link_inertia,
            stiffness: a.stiffness,
            damping_ratio: zeta,
            torque_limit: envelope,
            friction: nominal,
        };
        training_drive
            .validate(&format!("{}: [joints.{name}].", act_path.display()))
            .map_err(|e| SetupError(e.to_string()))?;
        joints.push(ArmJoint {
            name,
            gear_ratio: a.gear_ratio,
            rotor_inertia: a.rotor_inertia,
            friction,
            friction_variation: variation,
            friction_scale: a.friction_scale,
            torque_limit: a.torque_limit,
            friction_envelope: envelope,
            pd,
            link_inertia,
            net: None,
            training_drive,
        });
    }
    // Segments, with the checks that need the dynamics.
    let mut segments = Vec::new();
    let mut t = s.trajectory.rest;
    let mut at = home.clone();
    let mut g = vec![0.0; n];
    for (k, seg) in s.trajectory.segments.iter().enumerate() {
        if !(seg.duration.is_finite() && seg.duration > 0.0) {
            return err(format!(
                "{source}: `trajectory.segments[{k}].duration` = {}: expected a positive time",
                seg.duration
            ));
        }
        if seg.hold.is_nan() || seg.hold < s.steady_state_window {
            return err(format!("{source}: `trajectory.segments[{k}].hold` = {}: expected at least the steady_state_window ({})", seg.hold, s.steady_state_window));
        }
        let mut to = at.clone();
        for (name, q) in &seg.targets {
            let j = joint(name, &format!("trajectory.segments[{k}].targets"))?;
            within(j, *q, format!("`trajectory.segments[{k}].targets.{name}`"))?;
            to[j] = *q;
        }
        let mut moves = Vec::with_capacity(n);
        let mut senses = Vec::with_capacity(n);
        for j in 0..n {
            let mv = MinimumJerkMove {
                start: at[j],
                end: to[j],
                rest: t,
                duration: seg.duration,
                hold: seg.hold,
            };
            let sense = (to[j] != at[j]).then(|| Sense::of(to[j] - at[j]));
            if let Some(sense) = sense {
                let rotor_peak = joints[j].gear_ratio * mv.peak_velocity();
                let fit = joints[j].friction.peak_velocity(sense).abs();
                if rotor_peak >= fit {
                    return err(format!(
                        "{source}: `trajectory.segments[{k}]`: joint `{}` would need a rotor speed of {rotor_peak:.3} rad/s, beyond the friction fit's range ({fit:.3} rad/s): make the move slower or smaller",
                        joints[j].name
                    ));
                }
            }
            moves.push(mv);
            senses.push(sense);
        }
        // Gravity along the move: the torque limit must hold it.
        for step in 0..=10 {
            let tt = t + seg.duration * step as f64 / 10.0;
            let q: Vec<f64> = moves.iter().map(|mv| mv.sample(tt).position).collect();
            gravity(&mb, &mut ws, &q, &mut g);
            for j in 0..n {
                let load = g[j].abs() / joints[j].gear_ratio;
                if load > joints[j].torque_limit {
                    return err(format!(
                        "{source}: `trajectory.segments[{k}]`: the gravity load of joint `{}` reaches {load:.3} N·m (rotor side), above its torque_limit {} in {}",
                        joints[j].name, joints[j].torque_limit, act_path.display()
                    ));
                }
            }
        }
        let end = t + seg.duration + seg.hold;
        segments.push(ResolvedSegment {
            moves,
            start: t,
            end,
            senses,
        });
        t = end;
        at = to;
    }
    Ok(Arm {
        spec: spec.clone(),
        model,
        actuators,
        multibody: mb,
        joints,
        springs,
        home,
        segments,
        total_time: t,
    })
}

/// Stable 64-bit FNV-1a.
fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in bytes {
        h ^= u64::from(*b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// Where trained networks are cached: `$ARMSIM_CACHE`, else `$XDG_CACHE_HOME/armsim`, else
/// `~/.cache/armsim`, else none.
pub fn default_cache_dir() -> Option<PathBuf> {
    if let Some(d) = std::env::var_os("ARMSIM_CACHE") {
        return Some(PathBuf::from(d));
    }
    if let Some(d) = std::env::var_os("XDG_CACHE_HOME") {
        return Some(PathBuf::from(d).join("armsim"));
    }
    std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".cache/armsim"))
}

/// Trains (or loads from `cache`) every joint's network, in parallel. Returns per joint whether it
/// came from the cache.
pub fn train_networks(arm: &mut Arm, cache: Option<&Path>) -> Result<Vec<bool>, SetupError> {
    let spec = &arm.spec;
    let results: Vec<Result<(TrainedWeights, bool), SetupError>> = arm
        .joints
        .par_iter()
        .enumerate()
        .map(|(j, joint)| {
            let seed = spec.seed.wrapping_add(1_000_003 * j as u64);
            let key = serde_json::json!({
                "format": armsim_control::WEIGHTS_FORMAT,
                "drive": joint.training_drive,
                "pd": joint.pd,
                "training": spec.training,
                "patterns": spec.patterns,
                "seed": seed,
            });
            let hash = fnv1a(key.to_string().as_bytes());
            let file = cache.map(|c| c.join(format!("net-{hash:016x}.json")));
            if let Some(f) = &file {
                if let Ok(text) = std::fs::read_to_string(f) {
                    if let Ok(w) = TrainedWeights::from_json(&text, f) {
                        return Ok((w, true));
                    }
                }
            }
            let (w, _) = train_network(
                &joint.training_drive,
                &joint.pd,
                &spec.training,
                &spec.patterns,
                seed,
                |_| true,
            )
            .map_err(|e| SetupError(format!("joint `{}`: {e}", joint.name)))?;
            if let Some(f) = &file {
                // A cache that cannot be written only costs a retrain next time.
                let _ = crate::io::write_atomic(f, w.to_json().as_bytes(), true);
            }
            Ok((w, false))
        })
        .collect();
    let mut cached = Vec::new();
    for (joint, r) in arm.joints.iter_mut().zip(results) {
        let (w, hit) = r?;
        joint.net = Some(w.network);
        cached.push(hit);
    }
    Ok(cached)
}

/// A rapier engine for `arm` at home, with the spec's self-collision setting.
pub fn rapier_engine(arm: &Arm) -> Result<crate::engine::RapierEngine, armsim_rapier::RapierError> {
    crate::engine::RapierEngine::new(
        &arm.model,
        arm.spec.gravity,
        &arm.springs,
        &arm.home,
        arm.spec.self_collision,
    )
}
