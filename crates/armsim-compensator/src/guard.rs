//! A fuzzy gain that cannot run away (DESIGN §7), generic over the number type: the paper's update (Eqs. 9-11, [`FuzzyGain`]) behind
//! three guards, each reported.
//!
//! - A window in which the motor torque saturated (at the torque limit or the friction envelope)
//!   says nothing about the gain: the gain is kept.
//! - A raise that did not reduce |e_ss| is taken back, and the gain is not raised again.
//! - The gain stays within [`GAIN_BOUNDS`].
//!
//! Under the paper's rule ([`FuzzyRule::Paper`]) a window in which the joint had not settled is not
//! learned from: e_ss is still a transient there, and the gain is kept ([`Adaptation::Unsettled`]).
//! The evidence rule ([`FuzzyRule::Evidence`], the arm's default) learns from every window:
//!
//! - a hunting window (a limit cycle) is over-compensation: its swing goes through the mirrored
//!   table (Eq. 9's `2 − w`), so the gain falls by 5-20% with the cycle's size;
//! - an approaching window (still closing or opening one way) is judged by the paper's rule on its
//!   error, so that a hold that never settles does not freeze the gain;
//! - after a settled update, a second settled window in the same sense gives the slope of e_ss
//!   against g; the step is lengthened along it toward e_ss = 0 (a secant step), never against the
//!   paper's direction and at most by the table's largest factor w4 (or 2 − w4 downward);
//! - a raise is judged by the no-improvement guard only once it adds up to the table's smallest
//!   factor w1: a smaller one is inside the scatter of where a stick-slip hold lands.

use crate::fuzzy::{FuzzyGain, FuzzyTable};
use crate::real::Real;

/// The range a guarded gain stays in: [0.5, 2]. The paper's converged gain is 1.1991; a gain of 2
/// would mean the network's estimate is half the real friction, a network to retrain.
pub const GAIN_BOUNDS: [f64; 2] = [0.5, 2.0];

/// What the last update of a gain did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize),
    serde(rename_all = "snake_case")
)]
#[repr(u8)]
pub enum Adaptation {
    /// No update yet.
    Initial,
    /// The gain moved by the fuzzy rule.
    Adapting,
    /// |e_ss| is inside the dead band (below e1): the gain stays.
    InDeadBand,
    /// The window's motor torque saturated: the gain stays.
    Saturated,
    /// The last raise did not reduce |e_ss|: taken back, and no more raises.
    NotImproving,
    /// The rule asked for a gain beyond [`GAIN_BOUNDS`]: held at the bound.
    AtBound,
    /// The window's joint had not settled (e_ss was still drifting): the gain stays.
    Unsettled,
    /// The window hunted (a limit cycle of an over-compensating drive) and the guard's hunting step
    /// is set ([`GuardedGain::hunting_step`]): the gain was divided by it; or under the evidence
    /// rule, multiplied by the mirrored table's factor at the cycle's swing.
    Hunting,
    /// The evidence rule: the window was still approaching (not settled, not hunting), and the
    /// paper's rule moved the gain on its error.
    Approaching,
}

/// Which windows a gain learns from, and how.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(rename_all = "snake_case")
)]
#[repr(u8)]
pub enum FuzzyRule {
    /// The paper's rule (Eqs. 9-11) behind the guards, learning from settled windows only.
    #[default]
    Paper,
    /// The paper's rule, plus what hunting and approaching windows say, and secant steps (module
    /// docs).
    Evidence,
}

/// How trustworthy the window an update learns from is.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct WindowQuality<R = f64> {
    /// The motor torque hit its torque limit or the friction envelope inside the window.
    pub saturated: bool,
    /// The joint was at rest over the whole window (see the arm's metrics).
    pub settled: bool,
    /// The window had not settled because the sliding rotor kept reversing: a limit cycle.
    pub hunting: bool,
    /// Half the peak-to-peak of e through the hunting hold's second half \[deg\] (0 where it did
    /// not hunt).
    pub swing_deg: R,
}

/// One joint's gain in one sense, with the guards' memory.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GuardedGain<R = f64> {
    /// The gain applied now.
    pub gain: R,
    /// What the last update did.
    pub status: Adaptation,
    previous: Option<(R, R)>,
    raises_stopped: bool,
    /// The last settled window's gain and error in the move's direction, `e·sign(move)` \[deg\].
    last_settled: Option<(R, R)>,
    /// Which windows it learns from ([`FuzzyRule::Paper`] by default).
    pub rule: FuzzyRule,
    /// Where set (> 1), a hunting window divides the gain by it (at most down to the lower bound):
    /// the paper's rule learns nothing from an unsettled window, and a limit cycle of
    /// over-compensation does not end by itself. `None` (the default): the gain stays.
    pub hunting_step: Option<R>,
}

impl<R: Real> GuardedGain<R> {
    /// A gain starting at `initial` (the paper's N = g = 1).
    pub fn new(initial: R) -> Self {
        GuardedGain {
            gain: initial,
            status: Adaptation::Initial,
            previous: None,
            raises_stopped: false,
            last_settled: None,
            rule: FuzzyRule::Paper,
            hunting_step: None,
        }
    }

    /// A gain starting at `initial` that learns under `rule`, with the paper rule's `hunting_step`
    /// (a spec's `fuzzy_rule` and `fuzzy_hunting_step`).
    pub fn with_rule(initial: R, rule: FuzzyRule, hunting_step: Option<R>) -> Self {
        GuardedGain {
            rule,
            hunting_step,
            ..GuardedGain::new(initial)
        }
    }

    /// One update after a repetition from its e_ss \[deg\], the move's sign and the window's quality.
    /// Returns the new gain.
    pub fn update(
        &mut self,
        table: &FuzzyTable<R>,
        error_deg: R,
        move_sign: R,
        window: WindowQuality<R>,
    ) -> R {
        let evidence = self.rule == FuzzyRule::Evidence;
        let two = R::from_f64(2.0);
        let (lower, upper) = (R::from_f64(GAIN_BOUNDS[0]), R::from_f64(GAIN_BOUNDS[1]));
        let [w1, _, _, w4, _] = table.factors;
        // A limit cycle of over-compensation drives the command into its clamp itself, so a
        // hunting window is judged before the saturation guard.
        if window.hunting && !window.settled {
            let lowered = match (self.hunting_step, evidence) {
                (Some(step), _) => Some(self.gain / step),
                (None, true) => {
                    let [e1, ..] = table.error_deg;
                    let swing = window.swing_deg.max(e1);
                    Some(self.gain * (two - table.factor(swing, R::ONE)))
                }
                (None, false) => None,
            };
            if let Some(lowered) = lowered {
                self.gain = lowered.max(lower);
                self.previous = None;
                self.last_settled = None;
                self.status = Adaptation::Hunting;
                return self.gain;
            }
        }
        if window.saturated || !error_deg.is_finite() {
            self.status = Adaptation::Saturated;
            return self.gain;
        }
        if !window.settled && !evidence {
            self.status = Adaptation::Unsettled;
            return self.gain;
        }
        let abs = error_deg.abs();
        // The last change was a raise: did it reduce |e_ss|? (Under the evidence rule, only once the
        // raises since that point add up to the table's smallest factor.)
        if let Some((before_gain, before_abs)) = self.previous {
            let judged = !evidence || self.gain >= before_gain * w1 - R::from_f64(1e-12);
            if judged && self.gain > before_gain && abs >= before_abs {
                self.gain = before_gain;
                self.raises_stopped = true;
                self.previous = None;
                self.last_settled = None;
                self.status = Adaptation::NotImproving;
                return self.gain;
            }
        }
        let [e1, ..] = table.error_deg;
        if abs < e1 {
            self.status = if window.settled {
                Adaptation::InDeadBand
            } else {
                Adaptation::Unsettled
            };
            self.previous = None;
            return self.gain;
        }
        let mut next = FuzzyGain::new(self.gain).update(table, error_deg, move_sign);
        let mut status = if window.settled {
            Adaptation::Adapting
        } else {
            Adaptation::Approaching
        };
        let along = error_deg * move_sign;
        if evidence && window.settled {
            if let Some(secant) = self.secant_gain(along) {
                let (w_up, w_down) = (w4, two - w4);
                if next > self.gain {
                    next = next.max(secant.min(self.gain * w_up));
                } else {
                    next = next.min(secant.max(self.gain * w_down));
                }
            }
            self.last_settled = Some((self.gain, along));
        }
        if self.raises_stopped && next > self.gain {
            next = self.gain;
            status = Adaptation::NotImproving;
        }
        if !(lower..=upper).contains(&next) {
            next = next.clamp_to(lower, upper);
            status = Adaptation::AtBound;
        }
        // A judged raise is measured from where the raises began.
        let keep_reference =
            evidence && next > self.gain && self.previous.is_some_and(|(g, _)| self.gain < g * w1);
        if !keep_reference {
            self.previous = Some((self.gain, abs));
        }
        self.gain = next;
        self.status = status;
        next
    }

    /// The gain at which the line through the last settled window's `(g, e·sign)` and this one's
    /// reaches e = 0, where the two say that raising g lowers the error (`None` otherwise).
    fn secant_gain(&self, along: R) -> Option<R> {
        let (g0, e0) = self.last_settled?;
        let (dg, de) = (self.gain - g0, along - e0);
        if dg.abs() < R::from_f64(1e-9) || de * dg >= R::ZERO {
            return None;
        }
        Some(self.gain - along * dg / de)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SETTLED: WindowQuality = WindowQuality {
        saturated: false,
        settled: true,
        hunting: false,
        swing_deg: 0.0,
    };

    #[test]
    fn a_saturated_window_keeps_the_gain() {
        let t = FuzzyTable::default();
        let mut g = GuardedGain::new(1.0);
        let w = WindowQuality {
            saturated: true,
            settled: true,
            hunting: false,
            swing_deg: 0.0,
        };
        assert_eq!(g.update(&t, 2.0, 1.0, w), 1.0);
        assert_eq!(g.status, Adaptation::Saturated);
    }

    #[test]
    fn a_raise_that_does_not_help_is_taken_back_and_not_repeated() {
        let t = FuzzyTable::default();
        let mut g = GuardedGain::new(1.0);
        // |e| = 1.5° is VH: ×1.20.
        assert!((g.update(&t, 1.5, 1.0, SETTLED) - 1.2).abs() < 1e-12);
        assert_eq!(g.status, Adaptation::Adapting);
        // Worse after the raise: back to 1.0, and no further raise.
        assert_eq!(g.update(&t, 1.6, 1.0, SETTLED), 1.0);
        assert_eq!(g.status, Adaptation::NotImproving);
        assert_eq!(g.update(&t, 1.6, 1.0, SETTLED), 1.0);
        assert_eq!(g.status, Adaptation::NotImproving);
        // Lowering is still allowed (over-compensation: e of the other sign).
        assert!(g.update(&t, -1.6, 1.0, SETTLED) < 1.0);
    }

    #[test]
    fn the_gain_stays_within_its_bounds_and_the_dead_band_stops_it() {
        let t = FuzzyTable::default();
        let mut g = GuardedGain::new(1.9);
        assert_eq!(g.update(&t, 1.5, 1.0, SETTLED), GAIN_BOUNDS[1]);
        assert_eq!(g.status, Adaptation::AtBound);
        let mut g = GuardedGain::new(1.0);
        assert_eq!(g.update(&t, 0.01, 1.0, SETTLED), 1.0);
        assert_eq!(g.status, Adaptation::InDeadBand);
        // An unsettled window (|e| = 0.4° would raise the gain) keeps it.
        let mut g = GuardedGain::new(1.0);
        let kept = g.update(
            &t,
            0.4,
            1.0,
            WindowQuality {
                saturated: false,
                settled: false,
                hunting: false,
                swing_deg: 0.0,
            },
        );
        assert_eq!(kept, 1.0);
        assert_eq!(g.status, Adaptation::Unsettled);
    }

    #[test]
    fn a_hunting_window_lowers_the_gain_only_with_a_hunting_step() {
        let t = FuzzyTable::default();
        let hunting = WindowQuality {
            saturated: false,
            settled: false,
            hunting: true,
            swing_deg: 0.0,
        };
        // The paper's rule: nothing is learned from it.
        let mut g = GuardedGain::new(1.0);
        assert_eq!(g.update(&t, 0.4, 1.0, hunting), 1.0);
        assert_eq!(g.status, Adaptation::Unsettled);
        // With a step: divided by it, down to the lower bound and no further.
        let mut g = GuardedGain::new(1.0);
        g.hunting_step = Some(1.05);
        assert!((g.update(&t, 0.4, 1.0, hunting) - 1.0 / 1.05).abs() < 1e-15);
        assert_eq!(g.status, Adaptation::Hunting);
        let mut g = GuardedGain::new(0.51);
        g.hunting_step = Some(1.05);
        assert_eq!(g.update(&t, 0.4, 1.0, hunting), GAIN_BOUNDS[0]);
        // A settled window afterwards adapts as usual.
        assert!(g.update(&t, 0.4, 1.0, SETTLED) > GAIN_BOUNDS[0]);
        // A hunting window that also saturated (the limit cycle drives the command into its
        // clamp) lowers it too.
        let mut g = GuardedGain::new(1.0);
        g.hunting_step = Some(1.05);
        let both = WindowQuality {
            saturated: true,
            ..hunting
        };
        assert!(g.update(&t, 0.4, 1.0, both) < 1.0);
    }
}
