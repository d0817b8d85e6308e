//! The closed loop of one joint: PD (+ compensation) -> drive plant, sub-stepped inside the control
//! period, with one control period of delay (DESIGN §7).

use armsim_actuator::{FrictionBranch, JointPlant};
use serde::Serialize;
use thiserror::Error;

use crate::compensation::{
    command, Compensator, FrictionEstimator, JointCommand, JointReading, NetworkInput,
    ReferencePhase, TorqueBounds,
};
use crate::network::FrictionNet;
use crate::pd::PdGains;
use crate::trajectory::{MinimumJerkMove, Reference};

/// Timing and gains of a single-joint loop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoopConfig {
    /// Control period \[s\] (1 ms in the paper scenario).
    pub control_period: f64,
    /// Physics sub-steps per control period (1 for the rigid plant at 1 ms; 10 for the elastic one).
    pub substeps: usize,
    /// PD gains on the link angle.
    pub pd: PdGains,
    /// Width of the window at the end of the hold over which e_ss is averaged \[s\].
    pub steady_state_window: f64,
    /// Rotor speed above which the run is declared blown up \[rad/s\].
    pub runaway_rotor_velocity: f64,
}

/// One recorded control instant.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LoopSample {
    /// Time \[s\].
    pub t: f64,
    /// θ_ref \[rad\].
    pub reference: f64,
    /// θ_s \[rad\].
    pub link_angle: f64,
    /// e = θ_ref − θ_s \[rad\].
    pub error: f64,
    /// θ̇_r \[rad/s\].
    pub rotor_velocity: f64,
    /// T_m applied over this period \[N·m\].
    pub motor_torque: f64,
    /// T_c(k) \[N·m\].
    pub control_torque: f64,
    /// T̂_at(k) \[N·m\].
    pub estimated_friction: f64,
    /// T_at, mean over the period \[N·m\].
    pub friction: f64,
    /// Friction branch at the end of the period.
    pub branch: FrictionBranch,
    /// Gain g on the network output.
    pub gain: f64,
}

/// The outcome of one move.
#[derive(Debug, Clone, PartialEq)]
pub struct MoveRun {
    /// e_ss: the mean error over the last `steady_state_window` of the hold \[rad\].
    pub steady_state_error: f64,
    /// The samples, when recording was asked for.
    pub samples: Vec<LoopSample>,
    /// Control instants at which the rotor velocity lay beyond the friction fit.
    pub beyond_fit_samples: usize,
}

/// A run stopped because a quantity became non-finite or ran away.
#[derive(Debug, Clone, Error, PartialEq)]
#[error("blow-up at t = {time:.4} s on joint `{joint}`: {quantity} = {value}")]
pub struct BlowUp {
    /// Simulated time \[s\].
    pub time: f64,
    /// The joint's name.
    pub joint: String,
    /// Which quantity.
    pub quantity: &'static str,
    /// Its value.
    pub value: f64,
}

/// Runs `trajectory` on `plant` from rest at its start, with the network (if any) at `gain`.
pub fn run_move(
    plant: &dyn JointPlant,
    trajectory: &MinimumJerkMove,
    config: &LoopConfig,
    net: Option<&FrictionNet>,
    gain: f64,
    record: bool,
) -> Result<MoveRun, BlowUp> {
    let drive = *plant.drive();
    let bounds = TorqueBounds {
        torque_limit: drive.torque_limit,
        friction_envelope: f64::INFINITY,
        rest: None,
    };
    let mut state = plant.rest(trajectory.start);
    let mut comp = Compensator::default();
    let steps = (trajectory.total_time() / config.control_period).round() as usize;
    let dt = config.control_period / config.substeps as f64;
    let window_start = trajectory.total_time() - config.steady_state_window;
    let (mut window_sum, mut window_n) = (0.0, 0usize);
    let mut samples = Vec::with_capacity(if record { steps } else { 0 });
    let mut beyond = 0usize;
    for k in 0..steps {
        let t = k as f64 * config.control_period;
        let Reference {
            position, velocity, ..
        } = trajectory.sample(t);
        let error = position - state.link_angle;
        let reading = JointReading {
            position_error: error,
            velocity_error: velocity - state.link_velocity,
            rotor_velocity: state.rotor_velocity,
            rotor_load: 0.0,
            feedforward: None,
        };
        let JointCommand {
            control_torque: control,
            applied,
            next,
        } = command(
            &mut comp,
            &config.pd,
            &reading,
            net.map(|n| n as &dyn FrictionEstimator),
            gain,
            NetworkInput::Resulting,
            &bounds,
            ReferencePhase::Moving,
        );
        let rotor_velocity = state.rotor_velocity;
        let mut friction_sum = 0.0;
        for _ in 0..config.substeps {
            plant.step(&mut state, applied, 0.0, dt);
            friction_sum += state.friction.torque;
            if state.friction.beyond_fit {
                beyond += 1;
            }
        }
        check(
            t + config.control_period,
            "rotor_velocity",
            state.rotor_velocity,
            config,
        )?;
        check(
            t + config.control_period,
            "link_angle",
            state.link_angle,
            config,
        )?;
        comp.motor_torque = next;
        if t >= window_start - 1e-12 {
            window_sum += error;
            window_n += 1;
        }
        if record {
            samples.push(LoopSample {
                t,
                reference: position,
                link_angle: position - error,
                error,
                rotor_velocity,
                motor_torque: applied,
                control_torque: control,
                estimated_friction: comp.estimated_friction,
                friction: friction_sum / config.substeps as f64,
                branch: state.friction.branch,
                gain,
            });
        }
    }
    Ok(MoveRun {
        steady_state_error: window_sum / window_n.max(1) as f64,
        samples,
        beyond_fit_samples: beyond,
    })
}

fn check(time: f64, quantity: &'static str, value: f64, config: &LoopConfig) -> Result<(), BlowUp> {
    let bad = !value.is_finite()
        || (quantity == "rotor_velocity" && value.abs() > config.runaway_rotor_velocity);
    if bad {
        Err(BlowUp {
            time,
            joint: "joint".into(),
            quantity,
            value,
        })
    } else {
        Ok(())
    }
}
