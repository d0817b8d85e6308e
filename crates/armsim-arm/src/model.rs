//! The immutable arm: everything a repetition reads and never writes (MuJoCo's `mjModel`). Built by
//! [`crate::setup::prepare`]; the networks are filled in by [`crate::networks`].

use armsim_actuator::{DriveParams, ElasticDrive, FrictionModel, Sense};
use armsim_control::{Accuracy, FrictionNet, JointPath, PdGains, TorqueBounds};
use armsim_dynamics::Multibody;
use armsim_model::{ActuatorsFile, RobotModel};
use serde::Serialize;

use crate::engine::DriveSprings;
use crate::spec::ExperimentSpec;

/// How well a joint's network fits its training patterns, as trained (or loaded from the cache).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct NetworkQuality {
    /// `1 − RMS/range`, R², RMS \[N·m\] and the number of patterns.
    pub accuracy: Accuracy,
    /// `∂NN/∂T` at rest (T = 0, θ̇_r = 0): near 1 means the network learned the identity (DESIGN §5).
    pub dnn_dtorque_at_rest: f64,
    /// The largest ratio of the network's estimate to the nominal friction it was trained on, over
    /// the sliding speeds from θ̇_lim to the fit's junction in both senses, `max NN(0, v)/T_at(v)`:
    /// above 1 the network alone (g = 1) over-compensates near breakaway by that factor, which
    /// under the paper's law feeds a slide past the reference (docs/model.md, §2).
    pub breakaway_ratio: f64,
    /// The operating range the patterns cover (rotor speeds; the velocity map's knee).
    pub range: armsim_control::OperatingRange,
    /// RMS error per speed band (creep, stick-slip, fit, beyond the fit).
    pub bands: Vec<armsim_control::BandAccuracy>,
    /// Whether the weights came from the cache (not written: a rerun must give the same files).
    #[serde(skip)]
    pub from_cache: bool,
}

/// ω·dt of an ideal joint's servo: its bandwidth ω = 1/dt at the physics step dt.
pub const IDEAL_SERVO_BANDWIDTH_STEPS: f64 = 1.0;

/// An ideal joint's position servo (`ideal` in actuators.toml or the spec): no rotor, friction,
/// network or fuzzy gain. It is the drive spring of the engines, critically damped, pulling the link
/// toward `q_ref(t + dt) + τ_ff/K` with the reference's mean velocity over the step, where the
/// feed-forward τ_ff is `g_j(q) + M_jj q̈_ref` (with `feedforward = "inverse_dynamics"`: the
/// reference's inverse dynamics, its gravity swapped for g_j(q)).
/// Both engines integrate it implicitly, so it is stable at any bandwidth; with ω = 1/dt a
/// disturbance left over by the feed-forward, τ_u, displaces the link by τ_u/K and decays by about
/// half per step.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct IdealServo {
    /// The link inertia it is tuned for, M_jj at home \[kg·m²\].
    pub inertia: f64,
    /// K = M_jj ω² \[N·m/rad\], link side.
    pub stiffness: f64,
    /// D = 2 M_jj ω \[N·m·s/rad\], link side (critical damping).
    pub damping: f64,
}

impl IdealServo {
    /// The servo of a link of inertia `inertia` at physics step `dt`, ω·dt =
    /// [`IDEAL_SERVO_BANDWIDTH_STEPS`].
    pub fn new(inertia: f64, dt: f64) -> Self {
        let omega = IDEAL_SERVO_BANDWIDTH_STEPS / dt;
        IdealServo {
            inertia,
            stiffness: inertia * omega * omega,
            damping: 2.0 * inertia * omega,
        }
    }
}

/// One joint of the arm, everything the step needs.
///
/// An ideal joint ([`Self::ideal`]) has a neutral drive in the drive fields that nothing reads as a
/// drive: gear ratio 1, its servo's K and D as the elastic coupling, no torque bounds, no network;
/// its "rotor" is the servo's set-point (`θ_r = q_ref + τ_ff/K`) and its motor torque the torque the
/// servo exerts, link side.
#[derive(Debug, Clone)]
pub struct ArmJoint {
    /// Joint name.
    pub name: String,
    /// `Some` for an ideal joint (no drive model), `None` for a harmonic drive.
    pub ideal: Option<IdealServo>,
    /// The elastic coupling: gear ratio n, rotor inertia I_r \[kg·m²\], K and D (link side).
    pub elastic: ElasticDrive,
    /// The plant's friction: the actuator's (its `friction_scale`) times the experiment's
    /// `friction_variation`.
    pub friction: FrictionModel,
    /// The law the plant's rotor feels: [`ArmJoint::friction`] (the paper's plant) unless the joint
    /// or the spec names another law or a load-dependent term.
    pub plant: armsim_actuator::PlantFriction,
    /// The drive's catalogue compliance where actuators.toml gives any (and the spec keeps it):
    /// the link torque is then [`armsim_actuator::Compliance::link_torque`], not `elastic`'s.
    pub compliance: Option<armsim_actuator::Compliance>,
    /// The actuator's own friction, without the experiment's variation (what the network is trained on).
    pub nominal_friction: FrictionModel,
    /// The experiment's friction variation on this joint (1 = nominal, 1.2 = +20%).
    pub friction_variation: f64,
    /// The actuator's friction size factor (`friction_scale` in actuators.toml).
    pub friction_scale: f64,
    /// |T_m| ≤ torque limit and |T_m − g_j/n| ≤ friction envelope
    /// ([`armsim_actuator::PAPER_FRICTION_ENVELOPE`] × `friction_scale`) \[N·m\], rotor side.
    pub bounds: TorqueBounds,
    /// PD gains (rotor N·m per link rad and rad/s).
    pub pd: PdGains,
    /// M_jj at home \[kg·m²\].
    pub link_inertia: f64,
    /// The network (after training).
    pub net: Option<FrictionNet>,
    /// How well it fits (after training).
    pub network_quality: Option<NetworkQuality>,
    /// The operating range its network is trained for, from the trajectory's peak rotor speed.
    pub operating_range: armsim_control::OperatingRange,
    /// The drive the network is trained for: the actuator with I_s = M_jj at home, the nominal
    /// friction, and the friction envelope as its torque range.
    pub training_drive: DriveParams,
    /// The friction law the network is trained on (the spec's `trained_on`, else the plant's own
    /// law), with the joint's nominal Stribeck and LuGre constants (without the experiment's
    /// friction variation).
    pub training_law: armsim_actuator::FrictionLaw,
}

impl ArmJoint {
    /// Whether the joint is ideal (no drive model).
    pub fn is_ideal(&self) -> bool {
        self.ideal.is_some()
    }

    /// Whether the joint is a harmonic drive (the paper's joint, with its network and fuzzy gain).
    pub fn is_drive(&self) -> bool {
        self.ideal.is_none()
    }

    /// The rotor speed limit (the drive's input-speed rating) \[rad/s\].
    pub fn rotor_speed_limit(&self) -> f64 {
        self.training_drive.rotor_speed_limit
    }

    /// Gear ratio n.
    pub fn gear_ratio(&self) -> f64 {
        self.elastic.gear_ratio
    }
}

/// A resolved segment of the trajectory.
#[derive(Debug, Clone, PartialEq)]
pub struct ResolvedSegment {
    /// The segment's kind.
    pub kind: crate::spec::SegmentKind,
    /// Per joint reference over the segment (at rest before its start, held after its motion).
    pub moves: Vec<JointPath>,
    /// End of the motion, start of the hold \[s\].
    pub motion_end: f64,
    /// Start time of the move \[s\].
    pub start: f64,
    /// End of the hold \[s\] (its nominal end where the hold may go on, see `hold_extension`).
    pub end: f64,
    /// How long the hold may go on past `end` while a joint is still settling (`hold_max − hold`;
    /// 0 for a fixed hold) \[s\].
    pub hold_extension: f64,
    /// Per joint: the sense in which it last moved before the hold, if it moves.
    pub senses: Vec<Option<Sense>>,
    /// Cartesian segments: the link whose origin follows the path (a model link index).
    pub cartesian_link: Option<usize>,
}

/// The trajectory, sampled by time.
#[derive(Debug, Clone, PartialEq)]
pub struct ArmTrajectory {
    /// Segments in order; at least one.
    pub segments: Vec<ResolvedSegment>,
    /// Total time of one repetition with every hold at its nominal length \[s\].
    pub total_time: f64,
}

impl ArmTrajectory {
    /// The longest a repetition can take: every hold at its `hold_max` \[s\].
    pub fn max_total_time(&self) -> f64 {
        self.total_time + self.segments.iter().map(|s| s.hold_extension).sum::<f64>()
    }

    /// The segment that holds time `t` (the last one past the end).
    pub fn segment_at(&self, t: f64) -> usize {
        self.segments
            .iter()
            .position(|s| t < s.end)
            .unwrap_or(self.segments.len() - 1)
    }

    /// Joint `j`'s reference (q_ref, q̇_ref, q̈_ref) at trajectory time `t` \[s\] (the trajectory's
    /// clock, which extended holds stop; past the end, the last segment's).
    pub fn reference(&self, j: usize, t: f64) -> armsim_control::Reference {
        self.segments[self.segment_at(t)].moves[j].sample(t)
    }

    /// Per joint, the sense of its first move (+ where it never moves).
    pub fn first_senses(&self, n: usize) -> Vec<Sense> {
        (0..n)
            .map(|j| {
                self.segments
                    .iter()
                    .find_map(|seg| seg.senses[j])
                    .unwrap_or(Sense::Pos)
            })
            .collect()
    }
}

/// What the step reads of the spec, resolved once: timing and the control law's switches.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepSettings {
    /// Physics step \[s\].
    pub physics_dt: f64,
    /// Control period \[s\], a whole number of physics steps.
    pub control_period: f64,
    /// Physics steps per control period.
    pub substeps: usize,
    /// PD + G: the model's g_j(q)/n added to the PD torque.
    pub gravity_feedforward: bool,
    /// Inverse-dynamics feed-forward of the reference instead of g_j(q)/n.
    pub inverse_dynamics: bool,
    /// The network's torque input.
    pub network_input: armsim_control::NetworkInput,
    /// Window at the end of each hold over which e_ss is averaged \[s\].
    pub steady_state_window: f64,
    /// One joint's compensator on a measured rotor velocity (the rehearsal); `None` in a run.
    pub measurement: Option<crate::rehearsal::Measurement>,
}

impl StepSettings {
    /// The settings of `spec` (validated: the control period is a whole number of steps).
    pub fn of(spec: &ExperimentSpec) -> Self {
        StepSettings {
            physics_dt: spec.physics_dt,
            control_period: spec.control_period,
            substeps: (spec.control_period / spec.physics_dt).round() as usize,
            gravity_feedforward: spec.gravity_feedforward,
            inverse_dynamics: spec.feedforward == crate::spec::Feedforward::InverseDynamics,
            network_input: spec.network_input,
            steady_state_window: spec.steady_state_window,
            measurement: None,
        }
    }
}

/// A prepared arm: immutable during a run.
#[derive(Clone)]
pub struct ArmModel {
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
    /// Drive springs (link side), as the engines take them.
    pub springs: DriveSprings,
    /// Home pose \[rad\].
    pub home: Vec<f64>,
    /// The trajectory.
    pub trajectory: ArmTrajectory,
    /// What the step reads of the spec.
    pub settings: StepSettings,
    /// Per joint, the worst gravity load along the trajectory, signed \[N·m\], rotor side.
    pub worst_gravity_load: Vec<f64>,
    /// The link whose origin is the end effector of the tracking metrics (a model link index).
    pub end_effector: usize,
    /// What the reference asks of each drive (speeds, torques), as resolved.
    pub needs: crate::trajectory::TrajectoryNeeds,
    /// Warnings found while preparing (an undersized drive allowed by `allow_undersized`).
    pub warnings: Vec<String>,
}

impl ArmModel {
    /// Total time of one repetition \[s\].
    pub fn total_time(&self) -> f64 {
        self.trajectory.total_time
    }

    /// Physics steps per control period.
    pub fn substeps(&self) -> usize {
        self.settings.substeps
    }

    /// Control periods in one repetition with every hold at its nominal length.
    pub fn control_steps(&self) -> usize {
        (self.trajectory.total_time / self.settings.control_period).round() as usize
    }

    /// The most control periods one repetition can take (holds at their `hold_max`).
    pub fn max_control_steps(&self) -> usize {
        (self.trajectory.max_total_time() / self.settings.control_period).round() as usize
    }
}
