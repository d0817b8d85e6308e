//! The mutable arm: what one repetition changes as it steps (MuJoCo's `mjData`). The link side
//! (q, q̇) lives in the engine; this holds the rotors, the compensators and the per-period values.

use armsim_actuator::{FrictionEval, RotorState, Sense};
use armsim_control::Compensator;
use armsim_dynamics::{gravity, Workspace};

use crate::engine::LinkEngine;
use crate::model::ArmModel;

/// Per joint values of one control instant, as recorded (the recording's row, armsim-output).
pub use armsim_output::recording::JointSample;

/// The state of the arm between control periods.
pub struct ArmState {
    /// Control periods done.
    pub period: usize,
    /// Per joint rotor angle and velocity (motor side).
    pub rotors: Vec<RotorState>,
    /// Per joint compensator: `T_m(k)` now applied, the last network input and estimate.
    pub compensators: Vec<Compensator>,
    /// Per joint `T_m(k+1)`, applied from the next period.
    pub next_motor_torque: Vec<f64>,
    /// Per joint, the friction evaluated in the last physics step.
    pub friction: Vec<FrictionEval>,
    /// Per joint, physics steps so far with the rotor beyond the friction fit.
    pub beyond_fit_steps: Vec<usize>,
    /// Per joint, the sense of the current (or last) move: it picks the fuzzy gain.
    pub sense: Vec<Sense>,
    /// Per joint, whether its reference holds still this period (in a hold, or not moved by the
    /// segment): the compensation then acts only in the servo's direction.
    pub holding: Vec<bool>,
    /// Per joint, whether this period's motor torque command was clamped (torque limit or friction
    /// envelope).
    pub saturated: Vec<bool>,
    /// The segment of the current period.
    pub segment: usize,
    /// Control periods by which holds that went on past their nominal end have delayed the
    /// trajectory: its clock is `period − hold_shift`.
    pub hold_shift: usize,
    /// Per joint values of the current period.
    pub sample: Vec<JointSample>,
    /// q and q̇ sensed at the start of the period \[rad, rad/s\].
    pub(crate) q: Vec<f64>,
    pub(crate) qd: Vec<f64>,
    /// g(q) at the start of the period \[N·m\], link side.
    pub(crate) gravity_torque: Vec<f64>,
    /// Per joint, its network's velocity divisor (`scaling.velocity_divisor()`), computed once from
    /// the model's networks when the state is made (0 for a joint without one): a state is stepped
    /// with the model it was made from.
    pub(crate) velocity_divisors: Vec<f64>,
    /// The measured rotor velocity of the rehearsal's joint ([`crate::rehearsal`]).
    pub(crate) measured: Option<crate::rehearsal::MeasuredVelocity>,
    /// Each joint's reference at the start of the period.
    pub(crate) reference: Vec<armsim_control::Reference>,
    /// The reference as RNEA takes it, and τ(q_ref, q̇_ref, q̈_ref) \[N·m\], link side (inverse
    /// dynamics feed-forward only).
    pub(crate) q_ref: Vec<f64>,
    pub(crate) qd_ref: Vec<f64>,
    pub(crate) qdd_ref: Vec<f64>,
    pub(crate) feedforward_torque: Vec<f64>,
    /// `feedforward_torque` and `gravity_at_reference` are those of `q_ref`, `qd_ref`, `qdd_ref`
    /// (false until the first period computes them).
    pub(crate) feedforward_current: bool,
    /// g(q_ref) \[N·m\], link side: an ideal joint's inverse-dynamics feed-forward swaps it for g(q).
    pub(crate) gravity_at_reference: Vec<f64>,
    /// Per joint, the sum over the period's physics steps of the friction (a drive) or of the
    /// servo's torque (an ideal joint) \[N·m\].
    pub(crate) friction_sum: Vec<f64>,
    /// Each drive's LuGre bristle deflection \[rad\], rotor side (0 on the other laws).
    pub bristles: Vec<f64>,
    /// Each compliant drive's hysteresis torque `h` \[N·m\], link side (0 elsewhere).
    pub hysteresis: Vec<f64>,
    /// Each compliant drive's effective twist `b(δ)` after the last physics step \[rad\].
    pub effective_twist: Vec<f64>,
    /// The springs the engine takes this step: the model's, with each compliant drive's
    /// linearised about its current twist.
    pub(crate) springs: armsim_dynamics::DriveSprings,
    pub(crate) target_q: Vec<f64>,
    pub(crate) target_qd: Vec<f64>,
    pub(crate) workspace: Workspace,
    /// The engine this state was made with integrates the model's own multibody
    /// ([`LinkEngine::integrates`]): g(q) is then taken from it ([`LinkEngine::gravity`], the same
    /// bits), whose next step reuses the joint transforms. A state is stepped with its engine.
    pub(crate) engine_gravity: bool,
}

impl ArmState {
    /// Drive `j`'s link torque `τ_s` \[N·m\] with the link at `q`, `qd`: its compliance's where it
    /// has one (with this state's hysteresis), else the linear spring's.
    pub fn link_torque(&self, model: &ArmModel, j: usize, q: f64, qd: f64) -> f64 {
        let rotor = &self.rotors[j];
        match &model.joints[j].compliance {
            Some(c) => c.link_torque(self.hysteresis[j], rotor.angle, rotor.velocity, q, qd),
            None => model.joints[j]
                .elastic
                .link_torque(rotor.angle, rotor.velocity, q, qd),
        }
    }

    /// The arm at rest at home, in static equilibrium: each drive twisted to carry its gravity load
    /// (`θ_r = n (q + g_j/K)`) and the motor holding it (`T_m = g_j/n`). Puts `engine` at home.
    pub fn at_home(model: &ArmModel, engine: &mut dyn LinkEngine) -> Self {
        let n = model.joints.len();
        let mut workspace = model.multibody.workspace();
        let mut g = vec![0.0; n];
        gravity(&model.multibody, &mut workspace, &model.home, &mut g);
        let rotors: Vec<RotorState> = (0..n)
            .map(|j| RotorState {
                angle: match &model.joints[j].compliance {
                    Some(c) => c.rotor_angle_carrying(model.home[j], g[j]),
                    None => {
                        model.joints[j].gear_ratio()
                            * (model.home[j] + g[j] / model.springs.stiffness[j])
                    }
                },
                velocity: 0.0,
            })
            .collect();
        let effective_twist = (0..n)
            .map(|j| match &model.joints[j].compliance {
                Some(c) => c.effective_twist(rotors[j].angle, model.home[j]),
                None => 0.0,
            })
            .collect();
        let compensators = (0..n)
            .map(|j| Compensator {
                motor_torque: g[j] / model.joints[j].gear_ratio(),
                ..Compensator::default()
            })
            .collect();
        engine.set_state(&model.home, &vec![0.0; n]);
        let measured = model
            .settings
            .measurement
            .map(|m| crate::rehearsal::MeasuredVelocity::at_rest(&m, rotors[m.joint]));
        ArmState {
            period: 0,
            rotors,
            compensators,
            next_motor_torque: vec![0.0; n],
            friction: model
                .joints
                .iter()
                .map(|jt| jt.friction.evaluate(0.0, 0.0))
                .collect(),
            beyond_fit_steps: vec![0; n],
            sense: model.trajectory.first_senses(n),
            holding: vec![true; n],
            saturated: vec![false; n],
            segment: 0,
            hold_shift: 0,
            sample: vec![JointSample::default(); n],
            q: vec![0.0; n],
            qd: vec![0.0; n],
            gravity_torque: g,
            velocity_divisors: model
                .joints
                .iter()
                .map(|jt| {
                    jt.net
                        .as_ref()
                        .map_or(0.0, |n| n.scaling.velocity_divisor())
                })
                .collect(),
            measured,
            reference: vec![armsim_control::Reference::default(); n],
            q_ref: vec![0.0; n],
            qd_ref: vec![0.0; n],
            qdd_ref: vec![0.0; n],
            feedforward_torque: vec![0.0; n],
            feedforward_current: false,
            gravity_at_reference: vec![0.0; n],
            friction_sum: vec![0.0; n],
            bristles: vec![0.0; n],
            hysteresis: vec![0.0; n],
            effective_twist,
            springs: model.springs.clone(),
            target_q: vec![0.0; n],
            target_qd: vec![0.0; n],
            workspace,
            engine_gravity: engine.integrates(&model.multibody),
        }
    }

    /// q at the last sensing \[rad or m\] ([`crate::step::observe`]).
    pub fn link_angles(&self) -> &[f64] {
        &self.q
    }

    /// q̇ at the last sensing \[rad/s or m/s\].
    pub fn link_velocities(&self) -> &[f64] {
        &self.qd
    }

    /// g(q) at the last sensing \[N·m or N\], link side.
    pub fn gravity_torques(&self) -> &[f64] {
        &self.gravity_torque
    }

    /// Each joint's reference (q_ref, q̇_ref, q̈_ref) at the last sensing.
    pub fn references(&self) -> &[armsim_control::Reference] {
        &self.reference
    }

    /// The time at the start of the current period \[s\].
    pub fn time(&self, model: &ArmModel) -> f64 {
        self.period as f64 * model.settings.control_period
    }

    /// The trajectory's clock at the start of the current period \[s\]: [`Self::time`] less the
    /// time that extended holds have added.
    pub fn trajectory_time(&self, model: &ArmModel) -> f64 {
        (self.period - self.hold_shift) as f64 * model.settings.control_period
    }
}
