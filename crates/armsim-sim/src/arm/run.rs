//! One repetition of the trajectory in one compensation mode: control -> actuators -> engine.

#![allow(clippy::needless_range_loop)] // per-joint loops index several parallel arrays

use armsim_actuator::{rotor_velocity_step, FrictionIntegrator, Sense};
use armsim_control::{BlowUp, CompensationMode};
use armsim_dynamics::gravity;

use crate::arm::setup::Arm;
use crate::arm::spec::NetworkInput;
use crate::engine::LinkEngine;

/// Per joint values recorded at one control instant.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct JointSample {
    /// q_ref \[rad\].
    pub q_ref: f64,
    /// q \[rad\].
    pub q: f64,
    /// e = q_ref − q \[rad\].
    pub e: f64,
    /// θ_r \[rad\].
    pub rotor_angle: f64,
    /// θ̇_r \[rad/s\].
    pub rotor_velocity: f64,
    /// T_m applied over the period \[N·m\].
    pub motor_torque: f64,
    /// T_c \[N·m\].
    pub control_torque: f64,
    /// T_in, the network's torque input \[N·m\].
    pub network_input: f64,
    /// T̂_at \[N·m\].
    pub estimated_friction: f64,
    /// T_at, mean over the period \[N·m\].
    pub friction: f64,
    /// g on the network output.
    pub gain: f64,
    /// Friction branch code at the end of the period.
    pub branch: u8,
}

/// What one repetition produced.
#[derive(Debug, Clone, PartialEq)]
pub struct Repetition {
    /// e_ss per joint per sense \[rad\] (`None` where the joint made no move in that sense).
    pub steady_state_error: Vec<[Option<f64>; 2]>,
    /// RMS of e over the repetition per joint \[rad\].
    pub rms_error: Vec<f64>,
    /// Max |e| per joint \[rad\].
    pub max_abs_error: Vec<f64>,
    /// Physics steps with the rotor beyond the friction fit, per joint.
    pub envelope_violations: Vec<usize>,
    /// Recorded samples: (t, per joint), every `csv_every` control instants.
    pub samples: Vec<(f64, Vec<JointSample>)>,
    /// Physics steps taken.
    pub physics_steps: usize,
}

fn sense_index(s: Sense) -> usize {
    match s {
        Sense::Pos => 0,
        Sense::Neg => 1,
    }
}

/// Runs one repetition from rest at home. `gains[j][sense]` multiplies joint j's network output
/// during moves in that sense (nn_fuzzy); `record_every` > 0 keeps samples.
pub fn run_repetition(
    arm: &Arm,
    engine: &mut dyn LinkEngine,
    mode: CompensationMode,
    gains: &[[f64; 2]],
    record_every: usize,
) -> Result<Repetition, BlowUp> {
    let spec = &arm.spec;
    let n = arm.joints.len();
    let mb = &arm.multibody;
    let mut ws = mb.workspace();
    let mut g = vec![0.0; n];
    gravity(mb, &mut ws, &arm.home, &mut g);
    // Start in static equilibrium: each drive twisted to carry its gravity load, the motor holding it.
    let mut rotor_angle: Vec<f64> = (0..n)
        .map(|j| arm.joints[j].gear_ratio * (arm.home[j] + g[j] / arm.springs.stiffness[j]))
        .collect();
    let mut rotor_velocity = vec![0.0; n];
    let mut motor_torque: Vec<f64> = (0..n).map(|j| g[j] / arm.joints[j].gear_ratio).collect();
    let mut friction_eval: Vec<_> = arm
        .joints
        .iter()
        .map(|jt| jt.friction.evaluate(0.0, 0.0))
        .collect();
    engine.set_state(&arm.home, &vec![0.0; n]);
    let substeps = (spec.control_period / spec.physics_dt).round() as usize;
    let dt = spec.physics_dt;
    let steps = (arm.total_time / spec.control_period).round() as usize;
    let mut target_q = vec![0.0; n];
    let mut target_qd = vec![0.0; n];
    let mut window_sum = vec![[0.0f64; 2]; n];
    let mut window_n = vec![[0usize; 2]; n];
    let mut sum_sq = vec![0.0; n];
    let mut max_abs = vec![0.0f64; n];
    let mut violations = vec![0usize; n];
    let mut samples = Vec::new();
    let mut current_sense = vec![Sense::Pos; n];
    let mut row = vec![JointSample::default(); n];
    // Per-period buffers, reused: nothing is allocated inside the loop but recorded samples.
    let (mut q, mut qd) = (vec![0.0; n], vec![0.0; n]);
    let mut next = vec![0.0; n];
    let mut friction_sum = vec![0.0; n];
    for (j, s) in current_sense.iter_mut().enumerate() {
        if let Some(first) = arm.segments.iter().find_map(|seg| seg.senses[j]) {
            *s = first;
        }
    }
    for k in 0..steps {
        let t = k as f64 * spec.control_period;
        let seg_index = arm
            .segments
            .iter()
            .position(|s| t < s.end)
            .unwrap_or(arm.segments.len() - 1);
        let seg = &arm.segments[seg_index];
        q.copy_from_slice(engine.q());
        qd.copy_from_slice(engine.qd());
        gravity(mb, &mut ws, &q, &mut g);
        let in_window = t >= seg.end - spec.steady_state_window - 1e-12;
        for j in 0..n {
            let jt = &arm.joints[j];
            let r = seg.moves[j].sample(t);
            if let Some(s) = seg.senses[j] {
                if t >= seg.start {
                    current_sense[j] = s;
                }
            }
            let e = r.position - q[j];
            let load = g[j] / jt.gear_ratio;
            let mut control = jt.pd.torque(e, r.velocity - qd[j]);
            if spec.gravity_feedforward {
                control += load;
            }
            let input = match spec.network_input {
                NetworkInput::Resulting => motor_torque[j] - load,
                NetworkInput::Motor => motor_torque[j],
            };
            let (estimate, gain) = match (mode, &jt.net) {
                (CompensationMode::None, _) | (_, None) => (0.0, 1.0),
                (CompensationMode::Nn, Some(net)) => (net.predict(input, rotor_velocity[j]), 1.0),
                (CompensationMode::NnFuzzy, Some(net)) => (
                    net.predict(input, rotor_velocity[j]),
                    gains[j][sense_index(current_sense[j])],
                ),
            };
            let wanted = control + gain * estimate;
            let bounded = wanted.clamp(load - jt.friction_envelope, load + jt.friction_envelope);
            next[j] = bounded.clamp(-jt.torque_limit, jt.torque_limit);
            if in_window {
                if let Some(s) = seg.senses[j] {
                    window_sum[j][sense_index(s)] += e;
                    window_n[j][sense_index(s)] += 1;
                }
            }
            sum_sq[j] += e * e;
            max_abs[j] = max_abs[j].max(e.abs());
            row[j] = JointSample {
                q_ref: r.position,
                q: q[j],
                e,
                rotor_angle: rotor_angle[j],
                rotor_velocity: rotor_velocity[j],
                motor_torque: motor_torque[j],
                control_torque: control,
                network_input: input,
                estimated_friction: estimate,
                friction: 0.0,
                gain,
                branch: friction_eval[j].branch.code(),
            };
        }
        friction_sum.fill(0.0);
        for _ in 0..substeps {
            for j in 0..n {
                let ng = arm.joints[j].gear_ratio;
                target_q[j] = rotor_angle[j] / ng;
                target_qd[j] = rotor_velocity[j] / ng;
            }
            engine.step(&arm.springs, &target_q, &target_qd, dt);
            let (q1, qd1) = (engine.q(), engine.qd());
            for j in 0..n {
                let jt = &arm.joints[j];
                let ng = jt.gear_ratio;
                let link_torque = arm.springs.stiffness[j] * (rotor_angle[j] / ng - q1[j])
                    + arm.springs.damping[j] * (rotor_velocity[j] / ng - qd1[j]);
                let rotor_load = link_torque / ng;
                let resulting = motor_torque[j] - rotor_load;
                let (v, eval) = rotor_velocity_step(
                    &jt.friction,
                    FrictionIntegrator::SemiImplicit,
                    jt.rotor_inertia,
                    rotor_velocity[j],
                    resulting,
                    resulting,
                    dt,
                );
                rotor_velocity[j] = v;
                rotor_angle[j] += dt * v;
                friction_sum[j] += eval.torque;
                if eval.beyond_fit {
                    violations[j] += 1;
                }
                friction_eval[j] = eval;
            }
        }
        let time = t + spec.control_period;
        for j in 0..n {
            let checks = [
                ("link angle q", engine.q()[j], f64::INFINITY),
                ("link velocity q̇", engine.qd()[j], 100.0),
                ("rotor velocity θ̇_r", rotor_velocity[j], 100.0),
            ];
            for (quantity, value, limit) in checks {
                if !value.is_finite() || value.abs() > limit {
                    return Err(BlowUp {
                        time,
                        joint: arm.joints[j].name.clone(),
                        quantity,
                        value,
                    });
                }
            }
        }
        motor_torque.copy_from_slice(&next);
        if record_every > 0 && k % record_every == 0 {
            for j in 0..n {
                row[j].friction = friction_sum[j] / substeps as f64;
            }
            samples.push((t, row.clone()));
        }
    }
    let steady_state_error = (0..n)
        .map(|j| {
            let f =
                |s: usize| (window_n[j][s] > 0).then(|| window_sum[j][s] / window_n[j][s] as f64);
            [f(0), f(1)]
        })
        .collect();
    Ok(Repetition {
        steady_state_error,
        rms_error: sum_sq.iter().map(|s| (s / steps as f64).sqrt()).collect(),
        max_abs_error: max_abs,
        envelope_violations: violations,
        samples,
        physics_steps: steps * substeps,
    })
}
