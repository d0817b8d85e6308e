//! One joint's compensator as a drive's loop runs it: the parameters, the law's state and the
//! guarded gain per sense, stepped once a control period and updated at the end of each hold.
//! What the C ABI (examples/c) wraps; the simulation's arm keeps the same pieces in its own
//! state and calls the same two functions ([`Compensator::next_motor_torque`] and
//! [`GuardedGain::update`]).

use crate::guard::{GuardedGain, WindowQuality};
use crate::law::{Compensator, ReferencePhase};
use crate::params::{CompensatorParams, ParamFault};
use crate::real::Real;

/// A rotation sense: which of the two gains applies.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Sense {
    /// The joint's positive direction (gain 0).
    #[default]
    Positive,
    /// The negative direction (gain 1).
    Negative,
}

impl Sense {
    /// +1 for [`Sense::Positive`], −1 for [`Sense::Negative`]: the sign of the move,
    /// `sign(θ_fin − θ_ini)` of Eq. 9.
    pub fn signum<R: Real>(self) -> R {
        match self {
            Sense::Positive => R::ONE,
            Sense::Negative => -R::ONE,
        }
    }
}

/// Why a step or an update was refused; the state is left as it was.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum StepFault {
    /// An input is NaN or infinite.
    NonFiniteInput,
    /// The law produced a NaN or infinite torque (never with checked parameters and finite
    /// inputs; reported rather than applied).
    NonFiniteOutput,
}

/// One joint's compensator with everything its loop keeps between calls.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DriveCompensator<R = f64> {
    /// The parameters it was made from (read them; new parameters need a new compensator).
    pub params: CompensatorParams<R>,
    /// The law's state: the motor torque being applied, the last estimate and input.
    pub law: Compensator<R>,
    /// The gain per sense, `[+, −]`, with the guards' memory.
    pub gains: [GuardedGain<R>; 2],
    /// The network's velocity divisor, computed once from `params`
    /// ([`crate::NetScaling::velocity_divisor`]): a compensator is made for its parameters, so
    /// new parameters need a new one ([`DriveCompensator::new`]).
    velocity_divisor: R,
}

impl<R: Real> DriveCompensator<R> {
    /// A compensator at rest (no torque applied yet), from checked parameters.
    pub fn new(params: CompensatorParams<R>) -> Result<Self, ParamFault> {
        params.check()?;
        let gain = |g: R| GuardedGain::with_rule(g, params.rule, params.hunting_step);
        let [pos, neg] = params.initial_gain;
        Ok(DriveCompensator {
            params,
            law: Compensator::default(),
            gains: [gain(pos), gain(neg)],
            velocity_divisor: params.weights.scaling.velocity_divisor(),
        })
    }

    /// The gain applied in `sense` now.
    pub fn gain(&self, sense: Sense) -> R {
        match sense {
            Sense::Positive => self.gains[0].gain,
            Sense::Negative => self.gains[1].gain,
        }
    }

    /// One control instant (Eq. 12): from the control torque `T_c` (PD plus any feedforward)
    /// \[N·m\], the rotor velocity θ̇_r \[rad/s\], the rotor-side gravity load `g_j/n` \[N·m\], the
    /// reference's phase and the sense of the current move, returns `T_m(k+1)`, the motor torque to
    /// apply over the next period.
    pub fn step(
        &mut self,
        control_torque: R,
        rotor_velocity: R,
        rotor_load: R,
        phase: ReferencePhase,
        sense: Sense,
    ) -> Result<R, StepFault> {
        if !(control_torque.is_finite() && rotor_velocity.is_finite() && rotor_load.is_finite()) {
            return Err(StepFault::NonFiniteInput);
        }
        let before = self.law;
        let p = &self.params;
        // The hold's one-sided law belongs to the settling law: without a rest bound the law is
        // the paper's, moving or not (as the arm's step has it).
        let phase = if p.bounds.rest.is_some() {
            phase
        } else {
            ReferencePhase::Moving
        };
        // The network with its velocity divisor computed once (the speed map's is an asinh; the
        // linear input's is its scale, [`crate::NetScaling::velocity_divisor`]): the weights'
        // own forward pass bit for bit, called directly rather than through a `dyn`.
        let net = p.weights.prepared(self.velocity_divisor);
        let next = self.law.next_motor_torque(
            Some(&net),
            self.gain(sense),
            control_torque,
            rotor_velocity,
            rotor_load,
            p.input,
            &p.bounds,
            phase,
        );
        if !next.is_finite() {
            self.law = before;
            return Err(StepFault::NonFiniteOutput);
        }
        // The torque returned is applied over the next period: it is `T_m(k)` at the next call.
        self.law.motor_torque = next;
        Ok(next)
    }

    /// Tells the compensator the motor torque the drive applies now \[N·m\], where it is not the
    /// last one [`DriveCompensator::step`] returned: the drive's own current limit clamped it, or
    /// another controller hands over (bumpless transfer). Eq. 12's network input is
    /// `T_m(k) − load` of the torque really applied. A non-finite torque is refused.
    pub fn set_applied(&mut self, motor_torque: R) -> Result<(), StepFault> {
        if !motor_torque.is_finite() {
            return Err(StepFault::NonFiniteInput);
        }
        self.law.motor_torque = motor_torque;
        Ok(())
    }

    /// The fuzzy update at the end of a hold (or a repetition): the error the gain learns from
    /// \[deg\] (e_ss, or the evidence rule's reading of the move), the sense of the move that the
    /// hold ended (its sign is Eq. 9's `sign(θ_fin − θ_ini)`), and the window's quality. Returns
    /// the new gain of that sense.
    pub fn end_of_hold(
        &mut self,
        error_deg: R,
        sense: Sense,
        window: WindowQuality<R>,
    ) -> Result<R, StepFault> {
        if !window.swing_deg.is_finite() {
            return Err(StepFault::NonFiniteInput);
        }
        let table = self.params.table;
        let g = match sense {
            Sense::Positive => &mut self.gains[0],
            Sense::Negative => &mut self.gains[1],
        };
        // A NaN error is the guard's to judge (it keeps the gain, as a saturated window).
        Ok(g.update(&table, error_deg, sense.signum(), window))
    }
}
