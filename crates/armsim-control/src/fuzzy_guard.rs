//! A fuzzy gain that cannot run away (DESIGN §7): the paper's update (Eqs. 9-11, [`FuzzyGain`]) behind
//! three guards, each reported.
//!
//! - A window in which the motor torque saturated (at the torque limit or the friction envelope)
//!   says nothing about the gain: the gain is kept.
//! - A raise that did not reduce |e_ss| is taken back, and the gain is not raised again.
//! - The gain stays within [`GAIN_BOUNDS`].
//!
//! A window in which the joint had not settled is not learned from: e_ss is still a transient
//! there, and the gain is kept ([`Adaptation::Unsettled`]).

use serde::Serialize;

use crate::fuzzy::{FuzzyGain, FuzzyTable};

/// The range a guarded gain stays in: [0.5, 2]. The paper's converged gain is 1.1991; a gain of 2
/// would mean the network's estimate is half the real friction, a network to retrain.
pub const GAIN_BOUNDS: [f64; 2] = [0.5, 2.0];

/// What the last update of a gain did.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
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
    /// is set ([`GuardedGain::hunting_step`]): the gain was divided by it.
    Hunting,
}

/// How trustworthy the window an update learns from is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct WindowQuality {
    /// The motor torque hit its torque limit or the friction envelope inside the window.
    pub saturated: bool,
    /// The joint was at rest over the whole window (see the arm's metrics).
    pub settled: bool,
    /// The window had not settled because the sliding rotor kept reversing: a limit cycle.
    pub hunting: bool,
}

/// One joint's gain in one sense, with the guards' memory.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GuardedGain {
    /// The gain applied now.
    pub gain: f64,
    /// What the last update did.
    pub status: Adaptation,
    previous: Option<(f64, f64)>,
    raises_stopped: bool,
    /// Where set (> 1), a hunting window divides the gain by it (at most down to the lower bound):
    /// the paper's rule learns nothing from an unsettled window, and a limit cycle of
    /// over-compensation does not end by itself. `None` (the default): the gain stays.
    pub hunting_step: Option<f64>,
}

impl GuardedGain {
    /// A gain starting at `initial` (the paper's N = g = 1).
    pub fn new(initial: f64) -> Self {
        GuardedGain {
            gain: initial,
            status: Adaptation::Initial,
            previous: None,
            raises_stopped: false,
            hunting_step: None,
        }
    }

    /// One update after a repetition from its e_ss \[deg\], the move's sign and the window's quality.
    /// Returns the new gain.
    pub fn update(
        &mut self,
        table: &FuzzyTable,
        error_deg: f64,
        move_sign: f64,
        window: WindowQuality,
    ) -> f64 {
        let abs = error_deg.abs();
        // A limit cycle of over-compensation drives the command into its clamp itself, so a
        // hunting window is judged before the saturation guard.
        if let (true, false, Some(step)) = (window.hunting, window.settled, self.hunting_step) {
            self.gain = (self.gain / step).max(GAIN_BOUNDS[0]);
            self.previous = None;
            self.status = Adaptation::Hunting;
            return self.gain;
        }
        if window.saturated || !error_deg.is_finite() {
            self.status = Adaptation::Saturated;
            return self.gain;
        }
        if !window.settled {
            self.status = Adaptation::Unsettled;
            return self.gain;
        }
        // The last change was a raise: did it reduce |e_ss|?
        if let Some((before_gain, before_abs)) = self.previous {
            if self.gain > before_gain && abs >= before_abs {
                self.gain = before_gain;
                self.raises_stopped = true;
                self.previous = None;
                self.status = Adaptation::NotImproving;
                return self.gain;
            }
        }
        if abs < table.error_deg[0] {
            self.status = Adaptation::InDeadBand;
            self.previous = None;
            return self.gain;
        }
        let mut next = FuzzyGain::new(self.gain).update(table, error_deg, move_sign);
        let mut status = Adaptation::Adapting;
        if self.raises_stopped && next > self.gain {
            next = self.gain;
            status = Adaptation::NotImproving;
        }
        if !(GAIN_BOUNDS[0]..=GAIN_BOUNDS[1]).contains(&next) {
            next = next.clamp(GAIN_BOUNDS[0], GAIN_BOUNDS[1]);
            status = Adaptation::AtBound;
        }
        self.previous = Some((self.gain, abs));
        self.gain = next;
        self.status = status;
        next
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SETTLED: WindowQuality = WindowQuality {
        saturated: false,
        settled: true,
        hunting: false,
    };

    #[test]
    fn a_saturated_window_keeps_the_gain() {
        let t = FuzzyTable::default();
        let mut g = GuardedGain::new(1.0);
        let w = WindowQuality {
            saturated: true,
            settled: true,
            hunting: false,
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
