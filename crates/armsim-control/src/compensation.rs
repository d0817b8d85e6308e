//! The compensation law (paper Eq. 12; DESIGN §7).
//!
//! `T_m(k+1) = sat(T_c(k) + g · NN(T_in(k), θ̇_r(k)))`, applied over the next control period (one
//! period of delay). `T_in` is the applied motor torque on a single joint and the resulting torque
//! `T_m − g_j(q)/n` on a loaded arm joint. On a loaded joint the friction-relevant part
//! `T_m − load` is also bounded by the joint's friction envelope, or the rotor can be pushed past the
//! fit's peak and run away.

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
/// input `T_in` \[N·m\] and the rotor velocity θ̇_r \[rad/s\].
pub trait FrictionEstimator {
    /// The estimated friction torque \[N·m\].
    fn estimate(&self, torque: f64, rotor_velocity: f64) -> f64;
}

impl FrictionEstimator for FrictionNet {
    fn estimate(&self, torque: f64, rotor_velocity: f64) -> f64 {
        self.predict(torque, rotor_velocity)
    }
}

/// The friction model itself as the estimate: the Gomes-Rosa algorithm at `(θ̇_r, T_in)`, the
/// stick reaction at rest and the sliding friction in motion (what a network is trained on).
impl FrictionEstimator for armsim_actuator::FrictionModel {
    fn estimate(&self, torque: f64, rotor_velocity: f64) -> f64 {
        self.evaluate(rotor_velocity, torque).torque
    }
}

/// What the network sees as its torque input on a loaded joint.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum NetworkInput {
    /// The resulting torque `T_m − g_j(q)/n` (DESIGN §5): the friction-relevant torque. The default.
    #[default]
    Resulting,
    /// The motor torque `T_m` (ignores the gravity load; for comparison).
    Motor,
}

/// The compensation's bound at rest: while `|θ̇_r|` is below `speed` (the friction's stick-slip
/// speed θ̇_lim), `|g·T̂_at| ≤ loop_gain·|T_in|`.
///
/// At rest the friction is the stick reaction, which balances the torque that loads the drive and
/// never exceeds it, so a correct network has `∂NN/∂T = 1` there and Eq. 12 at rest,
/// `T_m(k+1) = T_c + g·NN(T_m(k) − load, 0)`, is an integrator with loop gain `g·∂NN/∂T`: above one
/// it walks the torque out to breakaway whatever the error, and the hold hunts. With the bound the
/// map is a contraction of factor `loop_gain < 1`: the resulting torque settles at most at
/// `|T_c − load|/(1 − loop_gain)`, so the joint sticks wherever `|T_c − load| < (1 − loop_gain)·f_s*`
/// (docs/model.md, "When a hold settles").
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RestBound {
    /// The at-rest loop gain, in (0, 1).
    pub loop_gain: f64,
    /// The rotor speed below which the bound applies \[rad/s\].
    pub speed: f64,
    /// The hold floor ρ in [0, loop_gain]: while the reference holds still and the rotor is below
    /// `speed`, a network's compensation in the servo's direction is at least `ρ·|T_in|` (0: no
    /// floor). At rest the friction is the stick reaction, `T_at = T_in` up to breakaway, so a
    /// correct estimate there is `T_in` itself; the floor keeps the hold's stick band at most
    /// `(1 − ρ)·f_s/Kp` whatever the network's curve near breakaway (docs/model.md, "When a hold
    /// settles").
    pub floor: f64,
}

/// Saturation and envelope of one joint's motor torque.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TorqueBounds {
    /// |T_m| ≤ this \[N·m\].
    pub torque_limit: f64,
    /// |T_m − load| ≤ this \[N·m\] (∞ when not bounded).
    pub friction_envelope: f64,
    /// The compensation's bound at rest; `None` (the paper's law): unbounded.
    pub rest: Option<RestBound>,
}

/// What the reference does during the period, as the compensator needs it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ReferencePhase {
    /// The reference moves (or the law is the paper's): the compensation acts as Eq. 12 says.
    #[default]
    Moving,
    /// The reference holds still (a hold, or a joint that the segment does not move): the
    /// compensation acts only in the direction in which the servo pushes, `sign(T_c − load)`,
    /// and is 0 against it. Friction compensation helps the servo close the error; once the joint
    /// has passed the reference and the servo brakes, cancelling the friction would only carry it
    /// on (docs/model.md, "When a hold settles").
    Holding,
}

impl TorqueBounds {
    /// Clamps `motor_torque` so that |T_m| ≤ limit and |T_m − load| ≤ envelope.
    pub fn clamp(&self, motor_torque: f64, load: f64) -> f64 {
        let t = motor_torque.clamp(load - self.friction_envelope, load + self.friction_envelope);
        t.clamp(-self.torque_limit, self.torque_limit)
    }
}

/// The compensator's state between control instants.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Compensator {
    /// `T_m(k)`, the motor torque being applied now \[N·m\].
    pub motor_torque: f64,
    /// `T̂_at(k)`, the last network estimate as applied \[N·m\]: the network's output, or where the
    /// rest bound clipped the compensation, the clipped compensation over the gain.
    pub estimated_friction: f64,
    /// `T_in(k)`, the last network torque input \[N·m\].
    pub network_torque_input: f64,
    /// Whether the last command was clamped by the torque limit or the friction envelope.
    pub saturated: bool,
}

impl Compensator {
    /// One control instant: from the control torque `T_c(k)`, the rotor velocity `θ̇_r(k)` and the
    /// rotor-side load `g_j/n` (0 for a free joint), returns `T_m(k+1)` and keeps the estimate.
    /// The network's torque input is `T_m(k) − g_j/n` ([`NetworkInput::Resulting`]) or `T_m(k)`.
    /// With `net = None` it is PD alone (still saturated and delayed by one period). `phase` says
    /// whether the reference holds still ([`ReferencePhase`]).
    /// `net` is the network, or any [`FrictionEstimator`] in its place (the ablation's nominal
    /// friction model).
    #[allow(clippy::too_many_arguments)] // the law's own inputs; a struct would only rename them
    pub fn next_motor_torque(
        &mut self,
        net: Option<&dyn FrictionEstimator>,
        gain: f64,
        control_torque: f64,
        rotor_velocity: f64,
        rotor_load: f64,
        input: NetworkInput,
        bounds: &TorqueBounds,
        phase: ReferencePhase,
    ) -> f64 {
        let input = match input {
            NetworkInput::Resulting => self.motor_torque - rotor_load,
            NetworkInput::Motor => self.motor_torque,
        };
        self.network_torque_input = input;
        self.estimated_friction = match net {
            Some(net) => net.estimate(input, rotor_velocity),
            None => 0.0,
        };
        let mut compensation = gain * self.estimated_friction;
        if let Some(rest) = bounds.rest.filter(|r| rotor_velocity.abs() < r.speed) {
            let cap = rest.loop_gain * input.abs();
            if compensation.abs() > cap {
                compensation = compensation.clamp(-cap, cap);
                self.estimated_friction = compensation / gain;
            }
        }
        if phase == ReferencePhase::Holding {
            let servo = control_torque - rotor_load;
            if let Some(rest) = bounds.rest.filter(|r| {
                net.is_some()
                    && r.floor > 0.0
                    && rotor_velocity.abs() < r.speed
                    && input * servo > 0.0
            }) {
                // A gain above one raises the floor with the compensation, up to the bound.
                let floor = (rest.floor * gain.max(1.0)).min(rest.loop_gain) * input;
                if compensation.abs() < floor.abs() {
                    compensation = floor;
                    self.estimated_friction = compensation / gain;
                }
            }
            if compensation * servo <= 0.0 {
                compensation = 0.0;
                self.estimated_friction = 0.0;
            }
        }
        let wanted = control_torque + compensation;
        let next = bounds.clamp(wanted, rotor_load);
        self.saturated = next != wanted;
        next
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

impl Compensator {
    /// One control instant of a joint's loop, the sequence the single-joint loop, the training
    /// patterns and the arm's step share: `T_c = Kp e + Kd ė` (+ the feed-forward), then
    /// `T_m(k+1)` by [`Compensator::next_motor_torque`]. `T_m(k)` stays in
    /// [`Compensator::motor_torque`] until the caller moves `next` there.
    #[allow(clippy::too_many_arguments)] // the law's own inputs, as next_motor_torque's
    pub fn command(
        &mut self,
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
        let applied = self.motor_torque;
        let next = self.next_motor_torque(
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
}
