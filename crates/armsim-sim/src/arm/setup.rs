//! From a spec to a ready [`ArmModel`]: the spec's own checks, the robot and its actuators, each
//! joint's drive, PD and bounds, and the trajectory with the checks that need the dynamics. Fails
//! before any simulation, naming the file and the field.

use armsim_actuator::{FrictionModel, Sense};
use armsim_control::{MinimumJerkMove, PdGains, TorqueBounds};
use armsim_dynamics::{crba, gravity, Multibody};
use armsim_model::{load_urdf, ActuatorsFile, LoadOptions, PackagePaths, RobotModel};
use nalgebra::{DMatrix, Vector3};

pub use crate::arm::error::SetupError;
pub use crate::arm::model::{ArmJoint, ArmModel, ArmTrajectory, ResolvedSegment};
pub use crate::arm::networks::{default_cache_dir, train_networks};
use crate::arm::spec::ExperimentSpec;
use crate::engine::DriveSprings;

/// Loads and validates everything the spec names; fails before any simulation. `source` names the
/// spec in errors.
pub fn prepare(spec: &ExperimentSpec, source: &str) -> Result<ArmModel, SetupError> {
    spec.validate(source)?;
    let (model, actuators) = load_robot(spec, source)?;
    let names = JointNames {
        model: &model,
        source,
    };
    for name in spec.friction_variation.keys() {
        names.index(name, "friction_variation")?;
    }
    let home = home_pose(spec, &names)?;
    let multibody = Multibody::new(&model, Vector3::from(spec.gravity));
    let (joints, springs) = build_joints(spec, &model, &actuators, &multibody, &home)?;
    let (trajectory, worst_load) =
        resolve_trajectory(spec, &names, &multibody, &joints, &actuators, &home)?;
    let warnings = check_sizing(spec, source, &joints, &actuators, &worst_load)?;
    Ok(ArmModel {
        spec: spec.clone(),
        model,
        actuators,
        multibody,
        joints,
        springs,
        home,
        trajectory,
        settings: crate::arm::model::StepSettings::of(spec),
        worst_gravity_load: worst_load,
        warnings,
    })
}

/// The sizing rule ([`armsim_actuator::required_torque`]) for every drive at its worst gravity
/// load along the trajectory: an error, or with `allow_undersized` a warning.
fn check_sizing(
    spec: &ExperimentSpec,
    source: &str,
    joints: &[ArmJoint],
    actuators: &ActuatorsFile,
    worst_load: &[f64],
) -> Result<Vec<String>, SetupError> {
    let mut warnings = Vec::new();
    for (jt, load) in joints.iter().zip(worst_load) {
        let need = armsim_actuator::required_torque(*load, jt.friction_scale);
        let limit = jt.bounds.torque_limit;
        if limit < need {
            let error = SetupError::Undersized(Box::new(crate::arm::error::UndersizedDrive {
                spec: source.into(),
                joint: jt.name.clone(),
                sense: if *load >= 0.0 { "+" } else { "−" },
                load: load.abs(),
                envelope: jt.bounds.friction_envelope,
                need,
                missing: need - limit,
                torque_limit: limit,
                actuators: actuators.path.display().to_string(),
            }));
            if spec.allow_undersized {
                warnings.push(format!("warning: {error}"));
            } else {
                return Err(error);
            }
        }
    }
    Ok(warnings)
}

/// The robot folder's `robot.urdf` and `actuators.toml`.
fn load_robot(
    spec: &ExperimentSpec,
    source: &str,
) -> Result<(RobotModel, ActuatorsFile), SetupError> {
    let urdf = spec.robot.join("robot.urdf");
    if !urdf.is_file() {
        return Err(SetupError::NoRobot {
            spec: source.into(),
            robot: spec.robot.display().to_string(),
        });
    }
    let model = load_urdf(
        &urdf,
        &LoadOptions {
            package_paths: PackagePaths::from_flags_and_env(&[]),
        },
    )?;
    let actuators = ActuatorsFile::load(&spec.robot.join("actuators.toml"), &model)?;
    Ok((model, actuators))
}

/// Joint names as a spec writes them, resolved against the robot.
struct JointNames<'a> {
    model: &'a RobotModel,
    source: &'a str,
}

impl JointNames<'_> {
    fn index(&self, name: &str, field: &str) -> Result<usize, SetupError> {
        self.model
            .joint_index(name)
            .ok_or_else(|| SetupError::UnknownJoint {
                spec: self.source.into(),
                field: field.into(),
                joint: name.into(),
                urdf: self.model.source.display().to_string(),
                joints: self
                    .model
                    .joints
                    .iter()
                    .map(|j| j.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", "),
            })
    }

    fn within(&self, j: usize, q: f64, what: String) -> Result<(), SetupError> {
        let jm = &self.model.joints[j];
        if !(q.is_finite() && q >= jm.lower && q <= jm.upper) {
            return Err(SetupError::JointLimit {
                spec: self.source.into(),
                what,
                value: q,
                lower: jm.lower,
                upper: jm.upper,
                joint: jm.name.clone(),
            });
        }
        Ok(())
    }
}

fn home_pose(spec: &ExperimentSpec, names: &JointNames) -> Result<Vec<f64>, SetupError> {
    let mut home = vec![0.0; names.model.dof()];
    for (name, q) in &spec.trajectory.home {
        let j = names.index(name, "trajectory.home")?;
        names.within(j, *q, format!("`trajectory.home.{name}`"))?;
        home[j] = *q;
    }
    for (j, q) in home.iter().enumerate() {
        names.within(j, *q, format!("home of `{}`", names.model.joints[j].name))?;
    }
    Ok(home)
}

/// Each joint's drive (M_jj at home), friction, PD gains and torque bounds.
fn build_joints(
    spec: &ExperimentSpec,
    model: &RobotModel,
    actuators: &ActuatorsFile,
    multibody: &Multibody,
    home: &[f64],
) -> Result<(Vec<ArmJoint>, DriveSprings), SetupError> {
    let n = model.dof();
    let mut ws = multibody.workspace();
    let mut m = DMatrix::zeros(n, n);
    crba(multibody, &mut ws, home, &mut m);
    let mut joints = Vec::with_capacity(n);
    let mut springs = DriveSprings {
        stiffness: vec![0.0; n],
        damping: vec![0.0; n],
    };
    for (j, a) in actuators.joints.iter().enumerate() {
        let name = model.joints[j].name.clone();
        let actuator_error = |error| SetupError::Actuator {
            file: actuators.path.clone(),
            joint: name.clone(),
            error,
        };
        let variation = spec.friction_variation.get(&name).copied().unwrap_or(1.0);
        let nominal = a.scaled_friction();
        let friction = FrictionModel::new(nominal.scaled(variation)).map_err(actuator_error)?;
        let link_inertia = m[(j, j)];
        let envelope = a.friction_envelope();
        let training_drive = armsim_actuator::DriveParams {
            gear_ratio: a.gear_ratio,
            rotor_inertia: a.rotor_inertia,
            link_inertia,
            stiffness: a.stiffness,
            damping_ratio: spec.damping_ratio.unwrap_or(a.damping_ratio),
            torque_limit: envelope,
            friction: nominal,
        };
        training_drive.validate("").map_err(actuator_error)?;
        let elastic = training_drive.elastic();
        springs.stiffness[j] = elastic.stiffness;
        springs.damping[j] = elastic.damping;
        joints.push(ArmJoint {
            name,
            elastic,
            friction,
            friction_variation: variation,
            friction_scale: a.friction_scale,
            bounds: TorqueBounds {
                torque_limit: a.torque_limit,
                friction_envelope: envelope,
            },
            pd: PdGains::for_drive(a.kp, a.kd, &training_drive),
            link_inertia,
            net: None,
            network_quality: None,
            training_drive,
        });
    }
    Ok((joints, springs))
}

/// The segments, with the checks that need the dynamics: joint limits, the rotor speed within the
/// friction fit, and the gravity load within the torque limit along every move. Also returns each
/// joint's worst gravity load along the trajectory (signed, rotor side \[N·m\]).
fn resolve_trajectory(
    spec: &ExperimentSpec,
    names: &JointNames,
    multibody: &Multibody,
    joints: &[ArmJoint],
    actuators: &ActuatorsFile,
    home: &[f64],
) -> Result<(ArmTrajectory, Vec<f64>), SetupError> {
    let source = names.source;
    let mut worst_load = vec![0.0f64; joints.len()];
    let n = joints.len();
    let mut ws = multibody.workspace();
    let mut segments = Vec::new();
    let mut t = spec.trajectory.rest;
    let mut at = home.to_vec();
    let mut g = vec![0.0; n];
    for (k, seg) in spec.trajectory.segments.iter().enumerate() {
        let mut to = at.clone();
        for (name, q) in &seg.targets {
            let j = names.index(name, &format!("trajectory.segments[{k}].targets"))?;
            names.within(j, *q, format!("`trajectory.segments[{k}].targets.{name}`"))?;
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
                let rotor_peak = joints[j].gear_ratio() * mv.peak_velocity();
                let fit = joints[j].friction.peak_velocity(sense).abs();
                if rotor_peak >= fit {
                    return Err(SetupError::RotorSpeed {
                        spec: source.into(),
                        segment: k,
                        joint: joints[j].name.clone(),
                        speed: rotor_peak,
                        limit: fit,
                    });
                }
            }
            moves.push(mv);
            senses.push(sense);
        }
        // Gravity along the move: the torque limit must hold it.
        for step in 0..=10 {
            let tt = t + seg.duration * step as f64 / 10.0;
            let q: Vec<f64> = moves.iter().map(|mv| mv.sample(tt).position).collect();
            gravity(multibody, &mut ws, &q, &mut g);
            for j in 0..n {
                let signed = g[j] / joints[j].gear_ratio();
                if signed.abs() > worst_load[j].abs() {
                    worst_load[j] = signed;
                }
                let load = signed.abs();
                if load > joints[j].bounds.torque_limit {
                    return Err(SetupError::GravityLoad {
                        spec: source.into(),
                        segment: k,
                        joint: joints[j].name.clone(),
                        load,
                        torque_limit: joints[j].bounds.torque_limit,
                        actuators: actuators.path.display().to_string(),
                    });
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
    Ok((
        ArmTrajectory {
            segments,
            total_time: t,
        },
        worst_load,
    ))
}

/// A rapier engine for `arm` at home, with the spec's self-collision setting.
pub fn rapier_engine(
    arm: &ArmModel,
) -> Result<crate::engine::RapierEngine, armsim_rapier::RapierError> {
    crate::engine::RapierEngine::new(
        &arm.model,
        arm.spec.gravity,
        &arm.springs,
        &arm.home,
        arm.spec.self_collision,
    )
}
