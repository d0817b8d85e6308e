//! One control period of the arm, as a staged pipeline:
//!
//! 1. **sense**: q, q̇ from the engine, the gravity torque g(q) (RNEA), the reference q_ref(t);
//! 2. **control**: PD on the link angle, `T_c = Kp e + Kd ė`, plus `g_j(q)/n` with PD + G;
//! 3. **compensate**: `T_m(k+1) = sat(T_c(k) + g·NN(T_in(k), θ̇_r(k)))` (Eq. 12, [`Compensator`])
//!    with `T_in = T_m(k) − g_j/n` (or `T_m`), bounded by the friction envelope and the torque limit;
//! 4. **drive**: per physics step, the engine moves the links under the drive springs toward θ_r/n,
//!    then each rotor steps under `T_m(k)` against the link torque
//!    `K(θ_r/n − q) + D(θ̇_r/n − q̇)` with the Gomes-Rosa friction ([`ElasticDrive`]);
//! 5. **check**: after every physics step, a non-finite or runaway q, q̇ or θ̇_r stops the run with
//!    the time, the joint and the quantity.
//!
//! An ideal joint (no drive model, [`crate::model::IdealServo`]) skips stages 2-4's drive: its
//! servo spring pulls toward `q_ref(t + dt) + τ_ff/K` at every physics step, and it records the
//! servo's torque (link side) as its motor torque, with no control torque, network or friction.
//!
//! Recording and metrics are outside: they read [`ArmState::sample`] after the step.
//!
//! [`Compensator`]: armsim_control::Compensator
//! [`ElasticDrive`]: armsim_actuator::ElasticDrive

#![allow(clippy::needless_range_loop)] // per-joint loops index the model's and the state's arrays

use armsim_actuator::Sense;
use armsim_control::{
    command, BlowUp, CompensationMode, FrictionEstimator, JointCommand, JointReading,
    ReferencePhase,
};
use armsim_dynamics::{gravity, rnea};

use crate::engine::LinkEngine;
use crate::model::ArmModel;
use crate::state::{ArmState, JointSample};

/// Link speed beyond which a joint has run away \[rad/s\].
pub const RUNAWAY_LINK_VELOCITY: f64 = 100.0;
/// A rotor has run away beyond this multiple of its speed limit (the drive's input-speed rating).
pub const RUNAWAY_ROTOR_SPEED_FACTOR: f64 = 2.0;
/// A drive is wound up beyond this torsion `|θ_r/n − q|` \[rad\], link side: one turn. A harmonic
/// drive twists by milliradians at its rated torque; a turn is a state no drive can be in (a spring
/// too soft for its load), even where every number is finite.
pub const RUNAWAY_TORSION: f64 = std::f64::consts::TAU;

/// `gains[j][sense]`: the fuzzy gain of joint j in each rotation sense (index 0 = +, 1 = −).
pub type Gains = [[f64; 2]];

/// The index of a sense in [`Gains`].
pub fn sense_index(s: Sense) -> usize {
    match s {
        Sense::Pos => 0,
        Sense::Neg => 1,
    }
}

/// Advances `state` by one control period in `mode`; `gains` multiply the network output in
/// nn_fuzzy and the nominal friction model's in model_fuzzy (and are ignored otherwise).
pub fn step(
    model: &ArmModel,
    state: &mut ArmState,
    engine: &mut dyn LinkEngine,
    mode: CompensationMode,
    gains: &Gains,
) -> Result<(), BlowUp> {
    let t = state.time(model);
    sense(model, state, engine, state.trajectory_time(model));
    control_and_compensate(model, state, mode, gains);
    drive(model, state, engine, t, state.trajectory_time(model))?;
    for (c, next) in state.compensators.iter_mut().zip(&state.next_motor_torque) {
        c.motor_torque = *next;
    }
    state.period += 1;
    Ok(())
}

/// Stage 1 alone: what a controller reads at the start of the period (q, q̇, g(q), the references,
/// the move senses and holds, the inverse dynamics of the reference) into `state`. [`step`] and
/// [`step_with_motor_torques`] begin with it; calling it first changes nothing.
pub fn observe(model: &ArmModel, state: &mut ArmState, engine: &mut dyn LinkEngine) {
    sense(model, state, engine, state.trajectory_time(model));
}

/// The feed-forward the built-in controller adds to PD for joint `j` after [`observe`] \[N·m\],
/// rotor side: the reference's inverse dynamics plus the rotor's inertia, or the gravity load
/// `g_j/n` with PD + G; `None` for PD alone.
pub fn feedforward(model: &ArmModel, state: &ArmState, j: usize) -> Option<f64> {
    let jt = &model.joints[j];
    let ng = jt.gear_ratio();
    if model.settings.inverse_dynamics {
        Some(
            state.feedforward_torque[j] / ng
                + jt.elastic.rotor_inertia * ng * state.reference[j].acceleration,
        )
    } else if model.settings.gravity_feedforward {
        Some(state.gravity_torque[j] / ng)
    } else {
        None
    }
}

/// One control period under motor torques `T_m` the caller chose (\[N·m\], rotor side, one per
/// joint; an ideal joint's is ignored: it follows its servo): stage 1, the torques applied over the
/// period, then stages 4 and 5. The built-in PD and Eq. 12 are not called, so a controller of the
/// caller's own (armsim's Python `Sim`) is in the loop; with the torques [`step`] would apply, the
/// state is the same bit for bit.
pub fn step_with_motor_torques(
    model: &ArmModel,
    state: &mut ArmState,
    engine: &mut dyn LinkEngine,
    motor_torques: &[f64],
) -> Result<(), BlowUp> {
    let t = state.time(model);
    sense(model, state, engine, state.trajectory_time(model));
    for (j, (c, &tm)) in state.compensators.iter_mut().zip(motor_torques).enumerate() {
        if !model.joints[j].is_ideal() {
            c.motor_torque = tm;
        }
    }
    drive(model, state, engine, t, state.trajectory_time(model))?;
    state.period += 1;
    Ok(())
}

/// Stage 1: q, q̇, g(q), the segment and each joint's current move sense, at trajectory time `t`.
fn sense(model: &ArmModel, state: &mut ArmState, engine: &mut dyn LinkEngine, t: f64) {
    state.segment = model.trajectory.segment_at(t);
    let seg = &model.trajectory.segments[state.segment];
    state.q.copy_from_slice(engine.q());
    state.qd.copy_from_slice(engine.qd());
    if !(state.engine_gravity && engine.gravity(&mut state.gravity_torque)) {
        gravity(
            &model.multibody,
            &mut state.workspace,
            &state.q,
            &mut state.gravity_torque,
        );
    }
    for j in 0..model.joints.len() {
        let r = seg.moves[j].sample(t);
        state.reference[j] = r;
        state.holding[j] = t >= seg.motion_end || (r.velocity == 0.0 && r.acceleration == 0.0);
        if seg.kind == crate::spec::SegmentKind::Targets {
            // A minimum-jerk move takes its sense from the first instant of the segment.
            if let Some(move_sense) = seg.senses[j] {
                if t >= seg.start {
                    state.sense[j] = move_sense;
                }
            }
        } else if r.velocity.abs() > crate::trajectory::MOTION_SPEED {
            // Other paths can reverse: the sense is the direction the reference moves in now.
            state.sense[j] = Sense::of(r.velocity);
        }
    }
    if model.settings.inverse_dynamics {
        // The feed-forward depends on the reference alone: while it holds still, each period's is
        // the last one's, bit for bit, and is not recomputed.
        let mut unchanged = state.feedforward_current;
        for j in 0..model.joints.len() {
            let r = state.reference[j];
            unchanged &= same_bits(state.q_ref[j], r.position)
                && same_bits(state.qd_ref[j], r.velocity)
                && same_bits(state.qdd_ref[j], r.acceleration);
            state.q_ref[j] = r.position;
            state.qd_ref[j] = r.velocity;
            state.qdd_ref[j] = r.acceleration;
        }
        if !unchanged {
            state.feedforward_current = true;
            rnea(
                &model.multibody,
                &mut state.workspace,
                &state.q_ref,
                &state.qd_ref,
                &state.qdd_ref,
                &mut state.feedforward_torque,
            );
            if model.joints.iter().any(|jt| jt.is_ideal()) {
                gravity(
                    &model.multibody,
                    &mut state.workspace,
                    &state.q_ref,
                    &mut state.gravity_at_reference,
                );
            }
        }
    }
}

/// `a` and `b` are the same number bit for bit: zeros of either sign are told apart (RNEA may
/// carry a zero's sign into its torques), and a NaN is the same as nothing, so a NaN reference is
/// always recomputed.
fn same_bits(a: f64, b: f64) -> bool {
    a.to_bits() == b.to_bits() && !a.is_nan()
}

/// Whether the compensator of `joint` runs the hold's one-sided law this period: the reference
/// holds still and the settling law (a rest bound) is on.
pub fn reference_phase(model: &ArmModel, state: &ArmState, joint: usize) -> ReferencePhase {
    if state.holding[joint] && model.joints[joint].bounds.rest.is_some() {
        ReferencePhase::Holding
    } else {
        ReferencePhase::Moving
    }
}

/// Stages 2 and 3: PD (+ G) and the compensation law, per joint.
fn control_and_compensate(
    model: &ArmModel,
    state: &mut ArmState,
    mode: CompensationMode,
    gains: &Gains,
) {
    let settings = &model.settings;
    for j in 0..model.joints.len() {
        let jt = &model.joints[j];
        let r = state.reference[j];
        let (q, qd) = (state.q[j], state.qd[j]);
        let e = r.position - q;
        if jt.is_ideal() {
            let rotor = state.rotors[j];
            state.saturated[j] = false;
            state.next_motor_torque[j] = state.compensators[j].motor_torque;
            state.sample[j] = JointSample {
                q_ref: r.position,
                q,
                e,
                rotor_angle: rotor.angle,
                rotor_velocity: rotor.velocity,
                gain: 1.0,
                ..JointSample::default()
            };
            continue;
        }
        let ng = jt.gear_ratio();
        let load = state.gravity_torque[j] / ng;
        let feedforward = feedforward(model, state, j);
        let fuzzy_gain = gains[j][sense_index(state.sense[j])];
        // The network with its velocity divisor computed when the state was made.
        let prepared = jt
            .net
            .as_ref()
            .map(|n| n.prepared(state.velocity_divisors[j]));
        let (net, gain): (Option<&dyn FrictionEstimator>, f64) = match mode {
            CompensationMode::None => (None, 1.0),
            CompensationMode::Nn => (prepared.as_ref().map(|n| n as _), 1.0),
            CompensationMode::NnFuzzy => (prepared.as_ref().map(|n| n as _), fuzzy_gain),
            CompensationMode::ModelFuzzy => (Some(&jt.nominal_friction), fuzzy_gain),
        };
        let gain = if net.is_some() { gain } else { 1.0 };
        let rotor = state.rotors[j];
        let phase = reference_phase(model, state, j);
        // The rehearsal's joint: its compensator reads the measured velocity.
        let rotor_velocity = match (&model.settings.measurement, state.measured.as_mut()) {
            (Some(m), Some(mv)) if m.joint == j => mv.next(m, rotor, settings.control_period),
            _ => rotor.velocity,
        };
        let comp = &mut state.compensators[j];
        let reading = JointReading {
            position_error: e,
            velocity_error: r.velocity - qd,
            rotor_velocity,
            rotor_load: load,
            feedforward,
        };
        let JointCommand {
            control_torque: control,
            applied,
            next,
        } = command(
            comp,
            &jt.pd,
            &reading,
            net,
            gain,
            settings.network_input,
            &jt.bounds,
            phase,
        );
        state.saturated[j] = comp.saturated;
        state.next_motor_torque[j] = next;
        state.sample[j] = JointSample {
            q_ref: r.position,
            q,
            e,
            rotor_angle: rotor.angle,
            rotor_velocity: rotor.velocity,
            motor_torque: applied,
            control_torque: control,
            network_input: comp.network_torque_input,
            estimated_friction: comp.estimated_friction,
            friction: 0.0,
            gain,
            branch: state.friction[j].branch.code(),
        };
    }
}

/// An ideal joint's servo set-point for the physics step from trajectory time `time` to
/// `time + dt`: `(q_ref(time + dt) + τ_ff/K, (q_ref(time + dt) − q_ref(time))/dt)`, with
/// `τ_ff = g_j(q) + M_jj q̈_ref(time)`, or with that feed-forward the reference's inverse dynamics
/// less its gravity, plus g_j(q).
///
/// The velocity set-point is the reference's mean velocity over the step, because that is what the
/// semi-implicit step's velocity is (`q⁺ = q + dt q̇⁺`): with q̇_ref(time + dt) instead, the damping
/// would see a lag of q̈_ref dt/2 and hold the link q̈_ref dt² behind (2.6e-6 rad on the UR5's wrist).
fn servo_target(model: &ArmModel, state: &ArmState, j: usize, time: f64, dt: f64) -> (f64, f64) {
    let at = |t: f64| model.trajectory.segments[model.trajectory.segment_at(t)].moves[j].sample(t);
    let (now, next) = (at(time), at(time + dt));
    let jt = &model.joints[j];
    let feedforward = if model.settings.inverse_dynamics {
        // The reference's dynamics with the gravity of the arm as it is: where other joints lag
        // their references, g_j(q_ref) would leave the servo (g_j(q) − g_j(q_ref))/K off.
        state.feedforward_torque[j] - state.gravity_at_reference[j] + state.gravity_torque[j]
    } else {
        state.gravity_torque[j] + jt.link_inertia * now.acceleration
    };
    (
        next.position + feedforward / jt.elastic.stiffness,
        (next.position - now.position) / dt,
    )
}

/// Stages 4 and 5: the physics sub-steps, links then rotors, each checked. `t` is the time and
/// `t_trajectory` the trajectory's clock at the start of the period.
fn drive(
    model: &ArmModel,
    state: &mut ArmState,
    engine: &mut dyn LinkEngine,
    t: f64,
    t_trajectory: f64,
) -> Result<(), BlowUp> {
    let substeps = model.substeps();
    let dt = model.settings.physics_dt;
    let n = model.joints.len();
    state.friction_sum.fill(0.0);
    let compliant = model.joints.iter().any(|jt| jt.compliance.is_some());
    for s in 0..substeps {
        for j in 0..n {
            if model.joints[j].is_ideal() {
                let (angle, velocity) =
                    servo_target(model, state, j, t_trajectory + s as f64 * dt, dt);
                state.rotors[j] = armsim_actuator::RotorState { angle, velocity };
            }
            let rotor = state.rotors[j];
            if let Some(c) = &model.joints[j].compliance {
                // About the link angle the step will reach, predicted `q + dt·q̇`: the twist the
                // step's spring acts at is θ_r/n − q⁺, which differs from θ_r/n − q by the link's
                // travel over the step (1.2e-3 rad at the UR5 base's 1.2 rad/s and 1 ms, three times
                // a catalogue drive's first segment), where the curve's kinks, loop and gap lie.
                let predicted = engine.q()[j] + dt * engine.qd()[j];
                let spring =
                    c.linearized(state.hysteresis[j], rotor.angle, rotor.velocity, predicted);
                state.springs.stiffness[j] = spring.stiffness;
                state.target_q[j] = spring.target;
                state.target_qd[j] = spring.target_rate;
                continue;
            }
            let ng = model.joints[j].gear_ratio();
            state.target_q[j] = rotor.angle / ng;
            state.target_qd[j] = rotor.velocity / ng;
        }
        let springs = if compliant {
            &state.springs
        } else {
            &model.springs
        };
        engine.step(springs, &state.target_q, &state.target_qd, dt);
        let (q, qd) = (engine.q(), engine.qd());
        for j in 0..n {
            let jt = &model.joints[j];
            if jt.is_ideal() {
                // The servo's torque as the implicit step applied it (at the step's end state).
                state.friction_sum[j] += state.link_torque(model, j, q[j], qd[j]);
                continue;
            }
            let link_torque = state.link_torque(model, j, q[j], qd[j]);
            if let Some(c) = &jt.compliance {
                // The hysteresis follows the twist the torque was taken at (θ_r before its step,
                // q after the link's), the one the spring acts at.
                let last = state.effective_twist[j];
                let twist = c.static_twist(state.rotors[j].angle, q[j]);
                let (h, b) = c.advance_hysteresis(state.hysteresis[j], last, twist);
                state.hysteresis[j] = h;
                state.effective_twist[j] = b;
            }
            let rotor = &mut state.rotors[j];
            let (eval, _) = jt.plant.rotor_step(
                &jt.elastic,
                rotor,
                &mut state.bristles[j],
                state.compensators[j].motor_torque,
                link_torque,
                dt,
            );
            state.friction_sum[j] += eval.torque;
            if eval.beyond_fit {
                state.beyond_fit_steps[j] += 1;
            }
            state.friction[j] = eval;
        }
        check(model, state, engine, t + (s + 1) as f64 * dt)?;
    }
    for j in 0..n {
        let mean = state.friction_sum[j] / substeps as f64;
        if model.joints[j].is_ideal() {
            state.sample[j].motor_torque = mean;
        } else {
            state.sample[j].friction = mean;
        }
    }
    Ok(())
}

/// Stage 5: non-finite or runaway q, q̇, θ̇_r or torsion θ_r/n − q.
fn check(
    model: &ArmModel,
    state: &ArmState,
    engine: &dyn LinkEngine,
    time: f64,
) -> Result<(), BlowUp> {
    for j in 0..model.joints.len() {
        let checks = [
            ("link angle q", engine.q()[j], f64::INFINITY),
            ("link velocity q̇", engine.qd()[j], RUNAWAY_LINK_VELOCITY),
            // Before the rotor's speed: a link that parted from its rotor winds the spring, whose
            // torque then spins the rotor in the same step; the torsion is the cause to name.
            (
                "drive torsion θ_r/n − q",
                if model.joints[j].is_ideal() {
                    0.0
                } else {
                    state.rotors[j].angle / model.joints[j].gear_ratio() - engine.q()[j]
                },
                RUNAWAY_TORSION,
            ),
            (
                "rotor velocity θ̇_r",
                state.rotors[j].velocity,
                RUNAWAY_ROTOR_SPEED_FACTOR * model.joints[j].rotor_speed_limit(),
            ),
        ];
        for (quantity, value, limit) in checks {
            if !value.is_finite() || value.abs() > limit {
                return Err(BlowUp {
                    time,
                    joint: model.joints[j].name.clone(),
                    quantity,
                    value,
                });
            }
        }
    }
    Ok(())
}
