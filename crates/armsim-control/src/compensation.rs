//! The compensation modes, and one control instant of a joint's loop (PD, then Eq. 12). The law
//! itself, `T_m(k+1) = sat(T_c(k) + g · NN(T_in(k), θ̇_r(k)))` with its bounds, is
//! armsim-compensator's ([`Compensator::next_motor_torque`]), re-exported here.

use serde::{Deserialize, Serialize};

use crate::network::FrictionNet;
use crate::pd::PdGains;

/// What the controller adds to the PD torque.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, PartialOrd, Ord)]
#[serde(rename_all = "snake_case")]
pub enum CompensationMode {
    /// PD alone.
    None,
    /// PD plus the network's estimate at a fixed gain.
    Nn,
    /// PD plus the network's estimate times the fuzzy gain adapted over repetitions.
    NnFuzzy,
    /// The gain alone, for the ablation: PD plus the fuzzy gain, adapted as in nn_fuzzy, times the
    /// drive's *nominal* friction model evaluated at the network's inputs (the map the network is
    /// trained to imitate) instead of the network. Not in the paper.
    ModelFuzzy,
}

impl CompensationMode {
    /// `"none"`, `"nn"`, `"nn_fuzzy"` or `"model_fuzzy"`.
    pub fn name(self) -> &'static str {
        match self {
            CompensationMode::None => "none",
            CompensationMode::Nn => "nn",
            CompensationMode::NnFuzzy => "nn_fuzzy",
            CompensationMode::ModelFuzzy => "model_fuzzy",
        }
    }

    /// Whether the fuzzy gains adapt over the repetitions (nn_fuzzy and model_fuzzy).
    pub fn adapts_gain(self) -> bool {
        matches!(
            self,
            CompensationMode::NnFuzzy | CompensationMode::ModelFuzzy
        )
    }
}

/// What the compensation law multiplies by the gain: an estimate of the friction from the torque
/// input `T_in` \[N·m\] and the rotor velocity θ̇_r \[rad/s\] (the network, or the drive's
/// friction model in the ablation).
pub use armsim_compensator::FrictionEstimate as FrictionEstimator;
/// Eq. 12 and its bounds live in armsim-compensator, the law alone (no_std): the simulation and a
/// drive's firmware run the same code.
pub use armsim_compensator::{Compensator, NetworkInput, ReferencePhase, RestBound, TorqueBounds};

impl FrictionEstimator for FrictionNet {
    fn estimate(&self, torque: f64, rotor_velocity: f64) -> f64 {
        self.predict(torque, rotor_velocity)
    }
}

/// A joint at one control instant, as its PD and Eq. 12 read it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointReading {
    /// `e = q_ref − q` \[rad\], link side.
    pub position_error: f64,
    /// `ė = q̇_ref − q̇` \[rad/s\], link side.
    pub velocity_error: f64,
    /// `θ̇_r(k)` \[rad/s\].
    pub rotor_velocity: f64,
    /// The rotor-side load `g_j/n` \[N·m\] (0 for a free joint).
    pub rotor_load: f64,
    /// What PD adds to its own torque \[N·m\], rotor side (the gravity load or the inverse
    /// dynamics); `None`: PD alone.
    pub feedforward: Option<f64>,
}

/// What a joint's loop commands at one control instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointCommand {
    /// `T_c(k)`, PD plus the feed-forward \[N·m\].
    pub control_torque: f64,
    /// `T_m(k)`, applied over the coming period \[N·m\].
    pub applied: f64,
    /// `T_m(k+1)`, from Eq. 12 \[N·m\].
    pub next: f64,
}

/// One control instant of a joint's loop, the sequence the single-joint loop, the training
/// patterns and the arm's step share: `T_c = Kp e + Kd ė` (+ the feed-forward), then `T_m(k+1)`
/// by [`Compensator::next_motor_torque`]. `T_m(k)` stays in [`Compensator::motor_torque`] until
/// the caller moves `next` there.
#[allow(clippy::too_many_arguments)] // the law's own inputs, as next_motor_torque's
pub fn command(
    comp: &mut Compensator,
    pd: &PdGains,
    reading: &JointReading,
    net: Option<&dyn FrictionEstimator>,
    gain: f64,
    input: NetworkInput,
    bounds: &TorqueBounds,
    phase: ReferencePhase,
) -> JointCommand {
    let pd_torque = pd.torque(reading.position_error, reading.velocity_error);
    let control_torque = match reading.feedforward {
        Some(f) => pd_torque + f,
        None => pd_torque,
    };
    let applied = comp.motor_torque;
    let next = comp.next_motor_torque(
        net,
        gain,
        control_torque,
        reading.rotor_velocity,
        reading.rotor_load,
        input,
        bounds,
        phase,
    );
    JointCommand {
        control_torque,
        applied,
        next,
    }
}
