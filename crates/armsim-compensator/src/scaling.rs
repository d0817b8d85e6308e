//! The network's input and output scaling: `x = T/torque`, `y = T_at/friction`, the velocity
//! linear (`v/velocity`, the paper's) or through the odd compressive map
//! `asinh(v/knee)/asinh(velocity/knee)`, and the torque gate that fades the torque input out above
//! the stick-slip band.

use crate::real::Real;

/// Scales that bring inputs and output to about unit range.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields)
)]
pub struct NetScaling<R = f64> {
    /// Torque scale \[N·m\].
    pub torque: R,
    /// Rotor velocity scale \[rad/s\].
    pub velocity: R,
    /// Friction output scale \[N·m\].
    pub friction: R,
    /// Knee of the compressive velocity map \[rad/s\]; absent: linear.
    #[cfg_attr(
        feature = "serde",
        serde(default, skip_serializing_if = "Option::is_none")
    )]
    pub velocity_knee: Option<R>,
    /// Speed of the torque gate \[rad/s\] ([`torque_gate`]): the torque input is multiplied by
    /// `torque_gate(|θ̇_r|/speed)`, whole up to the speed and gone from twice it, so that above the
    /// stick-slip band the estimate depends on the velocity alone, as the friction does there.
    /// Absent: the torque input is whole at every speed, as the paper's.
    #[cfg_attr(
        feature = "serde",
        serde(default, skip_serializing_if = "Option::is_none")
    )]
    pub torque_gate: Option<R>,
}

/// The torque gate's weight at `x = |θ̇_r|/speed`: 1 up to 1, a smoothstep down to 0 at 2 (C¹), 0
/// beyond.
pub fn torque_gate<R: Real>(x: R) -> R {
    let one = R::ONE;
    let u = (x.abs() - one).clamp_to(R::ZERO, one);
    one - u * u * (R::from_f64(3.0) - R::from_f64(2.0) * u)
}

impl<R: Real> NetScaling<R> {
    /// The velocity input as the network sees it.
    pub fn velocity_input(&self, rotor_velocity: R) -> R {
        self.velocity_input_over(rotor_velocity, self.velocity_divisor())
    }

    /// What the velocity input divides by: `velocity` (the linear input) or
    /// `asinh(velocity/knee)` (the speed map). A constant of the network, which a loop computes
    /// once and hands to [`NetScaling::velocity_input_over`].
    pub fn velocity_divisor(&self) -> R {
        match self.velocity_knee {
            None => self.velocity,
            Some(k) => (self.velocity / k).asinh(),
        }
    }

    /// [`NetScaling::velocity_input`] with its divisor computed before
    /// ([`NetScaling::velocity_divisor`]): the same number, bit for bit, without the speed map's
    /// second asinh.
    #[inline]
    pub fn velocity_input_over(&self, rotor_velocity: R, divisor: R) -> R {
        match self.velocity_knee {
            None => rotor_velocity / divisor,
            Some(k) => (rotor_velocity / k).asinh() / divisor,
        }
    }

    /// The torque input as the network sees it: `T/torque`, gated by speed where the scaling has a
    /// [`NetScaling::torque_gate`].
    pub fn torque_input(&self, torque: R, rotor_velocity: R) -> R {
        torque * self.torque_weight(rotor_velocity) / self.torque
    }

    /// `∂(torque input)/∂T · torque`: the gate's weight at this speed (1 without a gate).
    pub fn torque_weight(&self, rotor_velocity: R) -> R {
        match self.torque_gate {
            None => R::ONE,
            Some(speed) => torque_gate(rotor_velocity / speed),
        }
    }
}
