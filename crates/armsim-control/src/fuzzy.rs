//! The fuzzy gain of the paper (Section 6, Tables I-II; DESIGN §6).
//!
//! Input: `|e|` in degrees, the steady-state error at the end of a repetition. Sets Z, S, M, H, VH
//! partition `[0, ∞)` with triangles on the breakpoints `e1..e5`: Z is 1 on `[0, e1]` and falls to 0
//! at `e2`; S, M, H peak at `e2`, `e3`, `e4`; VH rises from `e4` to 1 at `e5` and stays there.
//! Output: factors relative to the nominal gain N, Z -> 1, S -> w1, M -> w2, H -> w3, VH -> w4,
//! combined by height (weighted-mean) defuzzification into `ŵ`; then `g = N·ŵ` and `N = g` (Eq. 11).
//! Over-compensation (Eq. 9): when `e·sign(θ_fin − θ_ini) < 0` the joint passed the reference and
//! the factors are mirrored, `w -> 2 − w`, for that evaluation only.

use serde::{Deserialize, Serialize};

/// Breakpoints and output factors (Table II). Defaults are the paper's.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FuzzyTable {
    /// `e1..e5` \[deg\]. Default 0.05, 0.3, 0.5, 0.7, 1.0.
    pub error_deg: [f64; 5],
    /// `w1..w5`. Default 1.05, 1.10, 1.15, 1.20, 1.25 (w5 is unused by height defuzzification:
    /// it would be VH's right foot for a centroid).
    pub factors: [f64; 5],
}

impl Default for FuzzyTable {
    fn default() -> Self {
        FuzzyTable {
            error_deg: [0.05, 0.3, 0.5, 0.7, 1.0],
            factors: [1.05, 1.10, 1.15, 1.20, 1.25],
        }
    }
}

fn rising(x: f64, a: f64, b: f64) -> f64 {
    ((x - a) / (b - a)).clamp(0.0, 1.0)
}

impl FuzzyTable {
    /// Memberships of `|e|` \[deg\] in Z, S, M, H, VH.
    pub fn memberships(&self, abs_error_deg: f64) -> [f64; 5] {
        let x = abs_error_deg.abs();
        let e = self.error_deg;
        let tri = |a: f64, b: f64, c: f64| rising(x, a, b).min(1.0 - rising(x, b, c));
        [
            1.0 - rising(x, e[0], e[1]),
            tri(e[0], e[1], e[2]),
            tri(e[1], e[2], e[3]),
            tri(e[2], e[3], e[4]),
            rising(x, e[3], e[4]),
        ]
    }

    /// The defuzzified factor `ŵ` for a signed error `e` \[deg\] after a move of sign `move_sign`
    /// (`sign(θ_fin − θ_ini)`).
    pub fn factor(&self, error_deg: f64, move_sign: f64) -> f64 {
        let mu = self.memberships(error_deg);
        let over = error_deg * move_sign < 0.0;
        let out = [
            1.0,
            self.factors[0],
            self.factors[1],
            self.factors[2],
            self.factors[3],
        ];
        let (mut num, mut den) = (0.0, 0.0);
        for k in 0..5 {
            let w = if over { 2.0 - out[k] } else { out[k] };
            num += mu[k] * w;
            den += mu[k];
        }
        if den > 0.0 {
            num / den
        } else {
            1.0
        }
    }
}

/// The adapted gain of one joint in one rotation sense: nominal `N` and current `g`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FuzzyGain {
    /// The current gain `g` applied to the network's output.
    pub gain: f64,
}

impl Default for FuzzyGain {
    fn default() -> Self {
        FuzzyGain { gain: 1.0 }
    }
}

impl FuzzyGain {
    /// A gain starting at `N = g = initial`.
    pub fn new(initial: f64) -> Self {
        FuzzyGain { gain: initial }
    }

    /// One evaluation after a repetition (algorithm 10 and Eq. 11): `g = N·ŵ(e)`, then `N = g`.
    /// Returns the new gain.
    pub fn update(&mut self, table: &FuzzyTable, error_deg: f64, move_sign: f64) -> f64 {
        self.gain *= table.factor(error_deg, move_sign);
        self.gain
    }
}
