//! From a spec to a ready [`ArmModel`]: the spec's own checks, the robot and its actuators, each
//! joint's drive, PD and bounds, and the trajectory with the checks that need the dynamics. Fails
//! before any simulation, naming the file and the field.

use armsim_actuator::FrictionModel;
use armsim_control::{PdGains, RestBound, TorqueBounds};
use armsim_dynamics::{crba, Multibody};
use armsim_model::{ActuatorsFile, RobotModel};
use nalgebra::{DMatrix, Vector3};

use crate::engine::DriveSprings;
pub use crate::error::SetupError;
pub use crate::model::{ArmJoint, ArmModel, ArmTrajectory, ResolvedSegment};
pub use crate::networks::{default_cache_dir, train_networks, train_networks_until};
use crate::spec::ExperimentSpec;
use crate::trajectory::{resolve_trajectory, TrajectoryNeeds};

/// Loads and validates everything the spec names; fails before any simulation. `source` names the
/// spec in errors.
pub fn prepare(spec: &ExperimentSpec, source: &str) -> Result<ArmModel, SetupError> {
    spec.validate(source)?;
    let (mut model, actuators) = load_robot(spec, source)?;
    if let Some(payload) = &spec.payload {
        add_payload(&mut model, payload, source)?;
    }
    let names = JointNames {
        model: &model,
        source,
    };
    for name in spec.friction_variation.keys() {
        names.index(name, "friction_variation")?;
    }
    let home = home_pose(spec, &names)?;
    let end_effector_name = spec
        .end_effector
        .clone()
        .unwrap_or_else(|| model.default_end_effector().to_string());
    let end_effector = model.link_index(&end_effector_name).ok_or_else(|| {
        SetupError::field(
            source,
            "end_effector",
            format!("\"{end_effector_name}\""),
            format!("a link of {}", model.source.display()),
        )
    })?;
    let multibody = Multibody::new(&model, Vector3::from(spec.gravity));
    let (mut joints, springs) = build_joints(spec, &model, &actuators, &multibody, &home)?;
    for name in spec.friction_variation.keys() {
        if joints.iter().any(|jt| jt.is_ideal() && jt.name == *name) {
            return Err(SetupError::field(
                source,
                format!("friction_variation.{name}"),
                spec.friction_variation[name],
                format!(
                    "a harmonic drive's joint: `{name}` is ideal (no drive, no friction to vary)"
                ),
            ));
        }
    }
    // The joints whose compensator is rehearsed or traced must have one.
    let compensated = [
        ("rehearsal.joint", spec.rehearsal.as_ref().map(|r| &r.joint)),
        (
            "outputs.compensator_trace",
            spec.outputs.compensator_trace.as_ref(),
        ),
    ];
    for (field, name) in compensated {
        let Some(name) = name else { continue };
        names.index(name, field)?;
        if joints.iter().any(|jt| !jt.is_drive() && jt.name == *name) {
            return Err(SetupError::field(
                source,
                field,
                format!("\"{}\"", name.escape_debug()),
                format!("a harmonic drive's joint: `{name}` has no drive (no compensator)"),
            ));
        }
    }
    let (trajectory, needs) =
        resolve_trajectory(spec, &names, &multibody, &joints, &actuators, &home)?;
    spec.check_work(source, trajectory.max_total_time())?;
    for (jt, (need, speed)) in joints.iter_mut().zip(
        needs
            .friction_relevant_torque
            .iter()
            .zip(&needs.peak_rotor_speed),
    ) {
        if jt.is_ideal() {
            continue;
        }
        jt.operating_range =
            armsim_control::OperatingRange::for_speed(&jt.nominal_friction, *speed);
        // The envelope covers what the reference asks beyond the load, never less than the
        // paper's 0.44 N·m × friction_scale. Inside the fit that is all (the paper's envelope,
        // just below the fit's peak friction); a trajectory beyond the fit's junction gets the
        // sizing rule's headroom of 1.5 for the PD's corrections. The network is trained over it.
        let headroom = if jt.operating_range.velocity_knee.is_some() {
            ENVELOPE_HEADROOM
        } else {
            1.0
        };
        jt.bounds.friction_envelope = jt.bounds.friction_envelope.max(headroom * need);
        jt.training_drive.torque_limit = jt.bounds.friction_envelope;
    }
    let worst_load = needs.worst_gravity_load.clone();
    let mut warnings = model_warnings(&model);
    warnings.extend(check_sizing(spec, source, &joints, &actuators, &needs)?);
    warnings.extend(torsion_warnings(
        spec, &model, &multibody, &springs, &home, &actuators,
    ));
    warnings.extend(actuators.overridden.iter().map(|name| {
        format!(
            "warning: {name}: ideal by the spec's `ideal`; its [joints.{name}] table in {} is not used",
            actuators.path.display()
        )
    }));
    if spec.engine == crate::engine::EngineKind::Rapier {
        warnings.extend(coupling_warnings(&model, spec.physics_dt));
    }
    Ok(ArmModel {
        spec: spec.clone(),
        model,
        actuators,
        multibody,
        joints,
        springs,
        home,
        trajectory,
        settings: crate::model::StepSettings::of(spec),
        worst_gravity_load: worst_load,
        end_effector,
        needs,
        warnings,
    })
}

/// What the URDF loader kept with a warning (swapped limits, an inertia that breaks the triangle
/// inequality, a missing mesh, ...): it conditions every figure of the run, so each is a set-up
/// warning too, first among them.
fn model_warnings(model: &RobotModel) -> Vec<String> {
    model
        .warnings
        .iter()
        .map(|w| format!("warning: {w}"))
        .collect()
}

/// A `<mimic>` follower that rapier's coupling spring lets lag more than this behind
/// `m q_l + o` under its own weight is warned of \[rad\] (0.057°, about the dead band).
pub const COUPLING_LAG_WARNING: f64 = 1e-3;

/// Followers whose rapier coupling is soft: the leader's side limits the spring (a light gripper
/// drive carrying heavier knuckles and fingers), so the follower lags under its own weight.
fn coupling_warnings(model: &RobotModel, dt: f64) -> Vec<String> {
    armsim_rapier::coupling_springs(model)
        .iter()
        .filter(|c| c.gravity_lag(dt) > COUPLING_LAG_WARNING)
        .map(|c| {
            format!(
                "warning: {}: follows `{}` (<mimic>); rapier couples it by a spring of {:.3e} N·m/rad{}, which lets it lag up to {:.3}° behind its leader under its own weight; engine = \"featherstone\" couples it exactly",
                c.follower,
                c.leader,
                c.stiffness(dt),
                if c.inertia < c.follower_inertia {
                    format!(" (limited by `{}`'s side, whose inertia bounds the reaction rapier applies one step late)", c.leader)
                } else {
                    String::new()
                },
                c.gravity_lag(dt).to_degrees()
            )
        })
        .collect()
}

/// Poses sampled for the torsion check of [`prepare`] (besides home).
pub const TORSION_SAMPLES: usize = 512;

/// A drive whose torsion mode √(K/M_jj), at the lightest of home and [`TORSION_SAMPLES`] poses within
/// the limits, turns by more than one radian per physics step (fewer than 2π steps per period) is
/// not resolved: a warning naming the joint (`armsim robot init` keeps ω·dt ≤ 0.6).
fn torsion_warnings(
    spec: &ExperimentSpec,
    model: &RobotModel,
    multibody: &Multibody,
    springs: &DriveSprings,
    home: &[f64],
    actuators: &ActuatorsFile,
) -> Vec<String> {
    let loads = crate::loads::joint_loads(multibody, model, home, TORSION_SAMPLES);
    model
        .joints
        .iter()
        .zip(&loads)
        .zip(&springs.stiffness)
        .zip(&actuators.joints)
        .filter(|(_, drive)| !drive.is_ideal())
        .filter_map(|(((joint, load), &k), _)| {
            let omega = (k / load.inertia[0].max(1e-300)).sqrt();
            (omega * spec.physics_dt > 1.0).then(|| {
                format!(
                    "warning: {}: its torsion mode √(K/M_jj) reaches {omega:.0} rad/s at its lightest pose, {:.2} rad per {} s step: not resolved; lower `stiffness` in {} or the step",
                    joint.name,
                    omega * spec.physics_dt,
                    spec.physics_dt,
                    actuators.path.display()
                )
            })
        })
        .collect()
}

/// The friction envelope's headroom over the torque a trajectory beyond the fit asks beyond the
/// load (the 1.5 of the sizing rule).
pub const ENVELOPE_HEADROOM: f64 = 1.5;

/// The sizing rule ([`armsim_actuator::required_torque`]) for every drive at its worst gravity
/// load along the trajectory, and the motor torque the reference itself needs (inertia, gravity
/// and the plant's friction at the reference speed): an error, or with `allow_undersized` a
/// warning.
fn check_sizing(
    spec: &ExperimentSpec,
    source: &str,
    joints: &[ArmJoint],
    actuators: &ActuatorsFile,
    needs: &TrajectoryNeeds,
) -> Result<Vec<String>, SetupError> {
    let mut warnings = Vec::new();
    for (jt, load) in joints.iter().zip(&needs.worst_gravity_load) {
        if jt.is_ideal() {
            continue;
        }
        let need = armsim_actuator::required_torque(*load, jt.friction_scale);
        let limit = jt.bounds.torque_limit;
        if limit < need {
            let error = SetupError::Undersized(Box::new(crate::error::UndersizedDrive {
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
    for (jt, &(motor, segment, time)) in joints.iter().zip(&needs.motor_torque) {
        if jt.is_drive() && motor > jt.bounds.torque_limit {
            let error = SetupError::Conflict {
                spec: source.into(),
                message: format!(
                    "`trajectory.segments[{segment}]` at t = {time:.3} s into it: joint `{}` needs a motor torque of {motor:.3} N·m (rotor inertia, link dynamics and friction at the reference speed), above its torque_limit {} N·m in {}: make the motion slower or raise the limit (`allow_undersized = true` runs it anyway)",
                    jt.name,
                    jt.bounds.torque_limit,
                    actuators.path.display()
                ),
            };
            if spec.allow_undersized {
                warnings.push(format!("warning: {error}"));
            } else {
                return Err(error);
            }
        }
    }
    Ok(warnings)
}

/// The spec's robot (folder or URDF, [`armsim_model::robot`]) with its locked joints, and its actuators.
fn load_robot(
    spec: &ExperimentSpec,
    source: &str,
) -> Result<(RobotModel, ActuatorsFile), SetupError> {
    spec.robot_source(source, &[])?
        .load(&spec.locked, &spec.ideal)
        .map_err(|e| match e {
            armsim_model::robot::RobotError::Model(m) => SetupError::Model(m),
            e => SetupError::Robot {
                spec: source.into(),
                source: e,
            },
        })
}

/// Adds the spec's payload, a point mass in `link`'s frame, to the moving body that carries the link
/// (and to the link itself), by the parallel-axis theorem.
fn add_payload(
    model: &mut RobotModel,
    payload: &crate::spec::PayloadSpec,
    source: &str,
) -> Result<(), SetupError> {
    let links = || {
        model
            .links
            .iter()
            .filter(|l| l.body.is_some())
            .map(|l| l.name.as_str())
            .collect::<Vec<_>>()
            .join(", ")
    };
    let Some(index) = model.link_index(&payload.link) else {
        return Err(SetupError::field(
            source,
            "payload.link",
            format!("\"{}\"", payload.link),
            format!("a moving link of {}: {}", model.source.display(), links()),
        ));
    };
    let Some(body) = model.links[index].body else {
        return Err(SetupError::field(
            source,
            "payload.link",
            format!("\"{}\"", payload.link),
            format!(
                "a link that moves (this one is welded to the base): {}",
                links()
            ),
        ));
    };
    if payload.mass == 0.0 {
        return Ok(());
    }
    let point = armsim_model::MassProperties {
        mass: payload.mass,
        com: Vector3::from(payload.com),
        inertia_com: nalgebra::Matrix3::zeros(),
    };
    let link = &mut model.links[index];
    link.mass = link.mass.combined(&point);
    let in_body = point.transformed(&link.body_from_link);
    let b = &mut model.bodies[body];
    b.mass = b.mass.combined(&in_body);
    Ok(())
}

/// Joint names as a spec writes them, resolved against the robot.
pub(crate) struct JointNames<'a> {
    pub(crate) model: &'a RobotModel,
    pub(crate) source: &'a str,
}

impl JointNames<'_> {
    /// A refusal of segment `k` for `reason`.
    pub(crate) fn segment_error(&self, k: usize, reason: String) -> SetupError {
        SetupError::Conflict {
            spec: self.source.into(),
            message: format!("`trajectory.segments[{k}]`: {reason}"),
        }
    }

    pub(crate) fn index(&self, name: &str, field: &str) -> Result<usize, SetupError> {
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
                    .join(", ")
                    + &self.not_moving(name),
            })
    }

    /// Why `name`, a joint of the URDF, is not one of the moving joints, or empty.
    fn not_moving(&self, name: &str) -> String {
        let m = self.model;
        if let Some((_, v)) = m.locked_joints.iter().find(|(n, _)| n == name) {
            format!("; `{name}` is locked at {v}, merged into its parent link with no drive")
        } else if let Some(f) = m.mimic_joints.iter().find(|f| f.joint.name == name) {
            format!(
                "; `{name}` mimics `{}`, which it follows: give the leader's value",
                f.leader
            )
        } else if m.fixed_joints.iter().any(|n| n == name) {
            format!("; `{name}` is a fixed joint")
        } else {
            String::new()
        }
    }

    pub(crate) fn within(&self, j: usize, q: f64, what: String) -> Result<(), SetupError> {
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
    for (j, drive) in actuators.joints.iter().enumerate() {
        let name = model.joints[j].name.clone();
        let link_inertia = m[(j, j)];
        let Some(a) = drive.harmonic() else {
            let joint = ideal_joint(
                name,
                link_inertia,
                model.joints[j].velocity,
                spec.physics_dt,
            );
            springs.stiffness[j] = joint.elastic.stiffness;
            springs.damping[j] = joint.elastic.damping;
            joints.push(joint);
            continue;
        };
        let actuator_error = |error| SetupError::Actuator {
            file: actuators.path.clone(),
            joint: name.clone(),
            error,
        };
        let variation = spec.friction_variation.get(&name).copied().unwrap_or(1.0);
        let nominal = a.scaled_friction();
        let friction = FrictionModel::new(nominal.scaled(variation)).map_err(actuator_error)?;
        let nominal_friction = FrictionModel::new(nominal).map_err(actuator_error)?;
        let envelope = a.friction_envelope();
        let training_drive = armsim_actuator::DriveParams {
            gear_ratio: a.gear_ratio,
            rotor_inertia: a.rotor_inertia,
            link_inertia,
            stiffness: a.stiffness * spec.stiffness_scale,
            damping_ratio: spec.damping_ratio.unwrap_or(a.damping_ratio),
            torque_limit: envelope,
            friction: nominal,
            rotor_speed_limit: a.rotor_speed_limit,
        };
        training_drive.validate("").map_err(actuator_error)?;
        let elastic = training_drive.elastic();
        let (plant, training_law) = friction_laws(spec, a, friction, nominal_friction, variation)
            .map_err(actuator_error)?;
        let pd = PdGains::for_drive(a.kp, a.kd, &training_drive);
        springs.stiffness[j] = elastic.stiffness;
        springs.damping[j] = elastic.damping;
        joints.push(ArmJoint {
            name,
            ideal: None,
            elastic,
            friction,
            plant,
            compliance: (spec.compliance && a.compliance.is_on()).then(|| {
                let mut params = a.compliance;
                if let Some(k) = &mut params.stiffness {
                    k.iter_mut().for_each(|k| *k *= spec.stiffness_scale);
                }
                params.compliance(a.gear_ratio, elastic.stiffness, elastic.damping)
            }),
            nominal_friction,
            friction_variation: variation,
            friction_scale: a.friction_scale,
            bounds: TorqueBounds {
                torque_limit: a.torque_limit,
                friction_envelope: envelope,
                rest: spec.settling_law.then(|| {
                    let loop_gain = spec.rest_loop_gain.unwrap_or_else(|| {
                        rest_loop_gain(spec.fuzzy_dead_band_deg, pd.kp, &nominal_friction)
                    });
                    let floor = spec
                        .rest_floor
                        .unwrap_or_else(|| {
                            rest_floor(spec.fuzzy_dead_band_deg, pd.kp, &nominal_friction)
                        })
                        .min(loop_gain);
                    RestBound {
                        loop_gain,
                        speed: 2.0 * nominal_friction.velocity_limit(),
                        floor,
                    }
                }),
            },
            pd,
            link_inertia,
            net: None,
            network_quality: None,
            operating_range: armsim_control::OperatingRange::paper(),
            training_drive,
            training_law,
        });
    }
    Ok((joints, springs))
}

/// The settling law's default loop gain at rest for a drive of proportional gain `kp` \[rotor
/// N·m/rad\] and nominal `friction`: `1 − e1·Kp/(2 f_s*)`, at least 0.5. A joint stuck at rest with
/// the bound binding has `|T_c − load| < (1 − a)·f_s*`, so `|e| < (1 − a)·f_s*/Kp = e1/2`.
pub fn rest_loop_gain(dead_band_deg: f64, kp: f64, friction: &FrictionModel) -> f64 {
    (1.0 - dead_band_deg.to_radians() * kp / (2.0 * friction.stiction_torque()))
        .clamp(0.5, 1.0 - 1e-6)
}

/// The settling law's default hold floor for a drive of proportional gain `kp` \[rotor N·m/rad\]
/// and nominal `friction`: `1 − e1·Kp/f_s*`, at least 0. A joint stuck at a hold with the floor
/// binding has `|T_c − load| < (1 − ρ)·f_s`, so `|e| < e1` at the nominal friction (and
/// `k·e1` where the friction is k times the nominal: a gain above 1 raises the floor toward the
/// loop gain, `e1/2`).
pub fn rest_floor(dead_band_deg: f64, kp: f64, friction: &FrictionModel) -> f64 {
    (1.0 - dead_band_deg.to_radians() * kp / friction.stiction_torque()).max(0.0)
}

/// A drive's plant law (the spec's `plant_friction` over the joint's `friction_law`, with the
/// experiment's friction variation) and the law its network is trained on (the spec's `trained_on`,
/// else the plant's, with the nominal constants), both checked.
fn friction_laws(
    spec: &ExperimentSpec,
    a: &armsim_model::JointActuator,
    friction: FrictionModel,
    nominal_friction: FrictionModel,
    variation: f64,
) -> Result<
    (armsim_actuator::PlantFriction, armsim_actuator::FrictionLaw),
    armsim_actuator::ParamError,
> {
    let plant_law = spec.plant_friction.unwrap_or(a.friction_law);
    let plant = armsim_actuator::PlantFriction::new(
        plant_law,
        friction,
        a.stribeck.scaled(a.friction_scale * variation),
        a.lugre,
        spec.load_friction.unwrap_or(a.load_friction),
        a.rotor_inertia,
        "",
    )?;
    let training_law = armsim_actuator::FrictionLaw::new(
        spec.trained_on.unwrap_or(plant_law),
        a.stribeck.scaled(a.friction_scale),
        a.lugre,
    );
    training_law.plant(nominal_friction, a.rotor_inertia)?;
    Ok((plant, training_law))
}

/// An ideal joint (no drive model) of link inertia `link_inertia` (M_jj at home): its servo
/// ([`crate::model::IdealServo`]) as a neutral drive of gear ratio 1 whose speed limit is the
/// URDF's `velocity_limit` (none where it gives 0). The friction fields hold the paper's law, which
/// nothing steps.
fn ideal_joint(name: String, link_inertia: f64, velocity_limit: f64, dt: f64) -> ArmJoint {
    let servo = crate::model::IdealServo::new(link_inertia, dt);
    let training_drive = armsim_actuator::DriveParams {
        gear_ratio: 1.0,
        rotor_inertia: link_inertia,
        link_inertia,
        stiffness: servo.stiffness,
        damping_ratio: 1.0,
        torque_limit: 0.0,
        friction: armsim_actuator::FrictionParams::paper(),
        rotor_speed_limit: if velocity_limit > 0.0 {
            velocity_limit
        } else {
            f64::INFINITY
        },
    };
    ArmJoint {
        name,
        ideal: Some(servo),
        elastic: armsim_actuator::ElasticDrive {
            gear_ratio: 1.0,
            rotor_inertia: link_inertia,
            stiffness: servo.stiffness,
            damping: servo.damping,
        },
        friction: FrictionModel::paper(),
        plant: armsim_actuator::PlantFriction::gomes_rosa(FrictionModel::paper()),
        compliance: None,
        nominal_friction: FrictionModel::paper(),
        friction_variation: 1.0,
        friction_scale: 0.0,
        bounds: TorqueBounds {
            torque_limit: f64::INFINITY,
            friction_envelope: 0.0,
            rest: None,
        },
        pd: PdGains { kp: 0.0, kd: 0.0 },
        link_inertia,
        net: None,
        network_quality: None,
        operating_range: armsim_control::OperatingRange::paper(),
        training_drive,
        training_law: armsim_actuator::FrictionLaw::default(),
    }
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

/// A fresh engine of `kind` at the arm's home, for [`crate::experiment::run_experiment_to`]. Call
/// [`check_engine`] on the arm first: a rapier model that cannot be built is refused there.
pub fn engine_factory(kind: crate::engine::EngineKind) -> Box<crate::experiment::EngineFactory> {
    use crate::engine::{EngineKind, FeatherstoneEngine, LinkEngine};
    match kind {
        EngineKind::Featherstone => Box::new(|arm: &ArmModel| {
            Box::new(FeatherstoneEngine::new(arm.multibody.clone(), &arm.home))
                as Box<dyn LinkEngine>
        }),
        EngineKind::Rapier => Box::new(|arm: &ArmModel| {
            Box::new(rapier_engine(arm).expect("checked by check_engine before the run"))
                as Box<dyn LinkEngine>
        }),
    }
}

/// Refuses a model the arm's engine cannot build, before any output.
pub fn check_engine(arm: &ArmModel) -> Result<(), SetupError> {
    if arm.spec.engine == crate::engine::EngineKind::Rapier {
        rapier_engine(arm).map_err(|e| SetupError::Conflict {
            spec: arm.model.source.display().to_string(),
            message: e.to_string(),
        })?;
    }
    Ok(())
}
