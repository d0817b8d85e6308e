//! The compensation law (paper Eq. 12; DESIGN §7).
//!
//! `T_m(k+1) = sat(T_c(k) + g · NN(T_in(k), θ̇_r(k)))`, applied over the next control period (one
//! period of delay). `T_in` is the applied motor torque on a single joint and the resulting torque
//! `T_m − g_j(q)/n` on a loaded arm joint. On a loaded joint the friction-relevant part
//! `T_m − load` is also bounded by the joint's friction envelope, or the rotor can be pushed past the
//! fit's peak and run away.

use crate::real::Real;

/// What the law multiplies by the gain: an estimate of the friction from the torque input `T_in`
/// \[N·m\] and the rotor velocity θ̇_r \[rad/s\].
pub trait FrictionEstimate<R: Real = f64> {
    /// The estimated friction torque \[N·m\].
    fn estimate(&self, torque: R, rotor_velocity: R) -> R;
}

/// What the network sees as its torque input on a loaded joint.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(rename_all = "lowercase")
)]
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
pub struct RestBound<R = f64> {
    /// The at-rest loop gain, in (0, 1).
    pub loop_gain: R,
    /// The rotor speed below which the bound applies \[rad/s\].
    pub speed: R,
    /// The hold floor ρ in [0, loop_gain]: while the reference holds still and the rotor is below
    /// `speed`, a network's compensation in the servo's direction is at least `ρ·|T_in|` (0: no
    /// floor). At rest the friction is the stick reaction, `T_at = T_in` up to breakaway, so a
    /// correct estimate there is `T_in` itself; the floor keeps the hold's stick band at most
    /// `(1 − ρ)·f_s/Kp` whatever the network's curve near breakaway (docs/model.md, "When a hold
    /// settles").
    pub floor: R,
}

/// Saturation and envelope of one joint's motor torque.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TorqueBounds<R = f64> {
    /// |T_m| ≤ this \[N·m\].
    pub torque_limit: R,
    /// |T_m − load| ≤ this \[N·m\] (∞ when not bounded).
    pub friction_envelope: R,
    /// The compensation's bound at rest; `None` (the paper's law): unbounded.
    pub rest: Option<RestBound<R>>,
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

impl<R: Real> TorqueBounds<R> {
    /// Clamps `motor_torque` so that |T_m| ≤ limit and |T_m − load| ≤ envelope.
    pub fn clamp(&self, motor_torque: R, load: R) -> R {
        let t = motor_torque.clamp_to(load - self.friction_envelope, load + self.friction_envelope);
        t.clamp_to(-self.torque_limit, self.torque_limit)
    }
}

/// The compensator's state between control instants: what a drive's loop keeps.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Compensator<R = f64> {
    /// `T_m(k)`, the motor torque being applied now \[N·m\].
    pub motor_torque: R,
    /// `T̂_at(k)`, the last network estimate as applied \[N·m\]: the network's output, or where the
    /// rest bound clipped the compensation, the clipped compensation over the gain.
    pub estimated_friction: R,
    /// `T_in(k)`, the last network torque input \[N·m\].
    pub network_torque_input: R,
    /// Whether the last command was clamped by the torque limit or the friction envelope.
    pub saturated: bool,
}

impl<R: Real> Compensator<R> {
    /// One control instant: from the control torque `T_c(k)`, the rotor velocity `θ̇_r(k)` and the
    /// rotor-side load `g_j/n` (0 for a free joint), returns `T_m(k+1)` and keeps the estimate.
    /// The network's torque input is `T_m(k) − g_j/n` ([`NetworkInput::Resulting`]) or `T_m(k)`.
    /// With `net = None` it is PD alone (still saturated and delayed by one period). `phase` says
    /// whether the reference holds still ([`ReferencePhase`]). `net` is any estimate, a
    /// `&dyn FrictionEstimate` included.
    #[inline]
    #[allow(clippy::too_many_arguments)] // the law's own inputs; a struct would only rename them
    pub fn next_motor_torque<N: FrictionEstimate<R> + ?Sized>(
        &mut self,
        net: Option<&N>,
        gain: R,
        control_torque: R,
        rotor_velocity: R,
        rotor_load: R,
        input: NetworkInput,
        bounds: &TorqueBounds<R>,
        phase: ReferencePhase,
    ) -> R {
        let input = match input {
            NetworkInput::Resulting => self.motor_torque - rotor_load,
            NetworkInput::Motor => self.motor_torque,
        };
        self.network_torque_input = input;
        self.estimated_friction = match net {
            Some(net) => net.estimate(input, rotor_velocity),
            None => R::ZERO,
        };
        let mut compensation = gain * self.estimated_friction;
        if let Some(rest) = bounds.rest.filter(|r| rotor_velocity.abs() < r.speed) {
            let cap = rest.loop_gain * input.abs();
            if compensation.abs() > cap {
                compensation = compensation.clamp_to(-cap, cap);
                self.estimated_friction = compensation / gain;
            }
        }
        if phase == ReferencePhase::Holding {
            let servo = control_torque - rotor_load;
            if let Some(rest) = bounds.rest.filter(|r| {
                net.is_some()
                    && r.floor > R::ZERO
                    && rotor_velocity.abs() < r.speed
                    && input * servo > R::ZERO
            }) {
                // A gain above one raises the floor with the compensation, up to the bound.
                let floor = (rest.floor * gain.max(R::ONE)).min(rest.loop_gain) * input;
                if compensation.abs() < floor.abs() {
                    compensation = floor;
                    self.estimated_friction = compensation / gain;
                }
            }
            if compensation * servo <= R::ZERO {
                compensation = R::ZERO;
                self.estimated_friction = R::ZERO;
            }
        }
        let wanted = control_torque + compensation;
        let next = bounds.clamp(wanted, rotor_load);
        self.saturated = next != wanted;
        next
    }
}
