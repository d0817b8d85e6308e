//! Everything one joint's compensator needs, as a drive's firmware holds it: the network with its
//! scaling, the torque bounds, the network's input, the fuzzy table and rule, and the gains per
//! sense to start from. [`crate::blob`] writes and reads it; [`crate::drive_loop`] runs it.

use crate::fuzzy::FuzzyTable;
use crate::guard::{FuzzyRule, GAIN_BOUNDS};
use crate::law::{NetworkInput, TorqueBounds};
use crate::network::{Weights, MAX_HIDDEN};
use crate::real::Real;

/// One joint's compensator parameters (nn_fuzzy: the network times the fuzzy gain of the sense).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CompensatorParams<R = f64> {
    /// The trained network with its input and output scaling.
    pub weights: Weights<R>,
    /// The torque limit, the friction envelope and the rest bound.
    pub bounds: TorqueBounds<R>,
    /// What the network sees as its torque input.
    pub input: NetworkInput,
    /// The fuzzy table (Table II).
    pub table: FuzzyTable<R>,
    /// Which windows the gain learns from.
    pub rule: FuzzyRule,
    /// The paper rule's step down on a hunting window (`None`: none).
    pub hunting_step: Option<R>,
    /// The gains to start from, `[+ sense, − sense]` (1 before any adaptation).
    pub initial_gain: [R; 2],
}

/// Which parameter is out of its range: what a loader or an initialiser reports.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum ParamFault {
    /// The hidden neuron count is not 1 to [`MAX_HIDDEN`].
    HiddenCount,
    /// A weight or a bias is not finite.
    Weight,
    /// A scale is not finite and positive (torque, velocity, friction, knee, gate speed).
    Scaling,
    /// The torque limit is not finite and positive, or the envelope is not positive (it may be ∞).
    TorqueBound,
    /// The rest bound is not `0 < loop_gain < 1`, `speed > 0`, `0 ≤ floor ≤ loop_gain`.
    RestBound,
    /// The fuzzy table's breakpoints are not finite, positive and increasing, or a factor is not
    /// finite and positive.
    Table,
    /// The hunting step is not finite and above 1.
    HuntingStep,
    /// An initial gain is outside [`GAIN_BOUNDS`].
    Gain,
}

fn positive<R: Real>(x: R) -> bool {
    x.is_finite() && x > R::ZERO
}

impl<R: Real> CompensatorParams<R> {
    /// Checks every parameter's range; the first one out of range is named.
    pub fn check(&self) -> Result<(), ParamFault> {
        let w = &self.weights;
        if w.hidden == 0 || w.hidden > MAX_HIDDEN {
            return Err(ParamFault::HiddenCount);
        }
        let finite = w
            .hidden_weights
            .iter()
            .flatten()
            .chain(w.hidden_bias.iter())
            .chain(w.output_weights.iter())
            .all(|x| x.is_finite());
        if !finite || !w.output_bias.is_finite() {
            return Err(ParamFault::Weight);
        }
        let s = &w.scaling;
        let optional = |x: Option<R>| x.is_none_or(positive);
        if !(positive(s.torque)
            && positive(s.velocity)
            && positive(s.friction)
            && optional(s.velocity_knee)
            && optional(s.torque_gate))
        {
            return Err(ParamFault::Scaling);
        }
        let b = &self.bounds;
        // The envelope may be ∞ (not bounded), never NaN or below zero.
        if !(positive(b.torque_limit) && b.friction_envelope > R::ZERO) {
            return Err(ParamFault::TorqueBound);
        }
        if let Some(r) = b.rest {
            let ok = r.loop_gain > R::ZERO
                && r.loop_gain < R::ONE
                && positive(r.speed)
                && r.floor >= R::ZERO
                && r.floor <= r.loop_gain;
            if !ok {
                return Err(ParamFault::RestBound);
            }
        }
        let t = &self.table;
        let mut last = R::ZERO;
        for e in t.error_deg {
            if !(positive(e) && e > last) {
                return Err(ParamFault::Table);
            }
            last = e;
        }
        if !t.factors.iter().all(|f| positive(*f)) {
            return Err(ParamFault::Table);
        }
        if self
            .hunting_step
            .is_some_and(|h| !(h.is_finite() && h > R::ONE))
        {
            return Err(ParamFault::HuntingStep);
        }
        let (lo, hi) = (R::from_f64(GAIN_BOUNDS[0]), R::from_f64(GAIN_BOUNDS[1]));
        if !self.initial_gain.iter().all(|g| *g >= lo && *g <= hi) {
            return Err(ParamFault::Gain);
        }
        Ok(())
    }
}
