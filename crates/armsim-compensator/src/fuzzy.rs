//! The fuzzy gain of the paper (Section 6, Tables I-II; DESIGN §6), generic over the number type.
//!
//! Input: `|e|` in degrees, the steady-state error at the end of a repetition. Sets Z, S, M, H, VH
//! partition `[0, ∞)` with triangles on the breakpoints `e1..e5`: Z is 1 on `[0, e1]` and falls to 0
//! at `e2`; S, M, H peak at `e2`, `e3`, `e4`; VH rises from `e4` to 1 at `e5` and stays there.
//! Output: factors relative to the nominal gain N, Z -> 1, S -> w1, M -> w2, H -> w3, VH -> w4,
//! combined by height (weighted-mean) defuzzification into `ŵ`; then `g = N·ŵ` and `N = g` (Eq. 11).
//! Over-compensation (Eq. 9): when `e·sign(θ_fin − θ_ini) < 0` the joint passed the reference and
//! the factors are mirrored, `w -> 2 − w`, for that evaluation only.

use crate::real::Real;

/// Breakpoints and output factors (Table II). Defaults are the paper's.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(
        deny_unknown_fields,
        default,
        bound(
            serialize = "R: serde::Serialize",
            deserialize = "R: Real + serde::Deserialize<'de>"
        )
    )
)]
pub struct FuzzyTable<R = f64> {
    /// `e1..e5` \[deg\]. Default 0.05, 0.3, 0.5, 0.7, 1.0.
    pub error_deg: [R; 5],
    /// `w1..w5`. Default 1.05, 1.10, 1.15, 1.20, 1.25 (w5 is unused by height defuzzification:
    /// it would be VH's right foot for a centroid).
    pub factors: [R; 5],
}

impl<R: Real> Default for FuzzyTable<R> {
    fn default() -> Self {
        let r = R::from_f64;
        FuzzyTable {
            error_deg: [r(0.05), r(0.3), r(0.5), r(0.7), r(1.0)],
            factors: [r(1.05), r(1.10), r(1.15), r(1.20), r(1.25)],
        }
    }
}

fn rising<R: Real>(x: R, a: R, b: R) -> R {
    ((x - a) / (b - a)).clamp_to(R::ZERO, R::ONE)
}

impl<R: Real> FuzzyTable<R> {
    /// Memberships of `|e|` \[deg\] in Z, S, M, H, VH.
    pub fn memberships(&self, abs_error_deg: R) -> [R; 5] {
        let x = abs_error_deg.abs();
        let [e0, e1, e2, e3, e4] = self.error_deg;
        let tri = |a: R, b: R, c: R| rising(x, a, b).min(R::ONE - rising(x, b, c));
        [
            R::ONE - rising(x, e0, e1),
            tri(e0, e1, e2),
            tri(e1, e2, e3),
            tri(e2, e3, e4),
            rising(x, e3, e4),
        ]
    }

    /// The defuzzified factor `ŵ` for a signed error `e` \[deg\] after a move of sign `move_sign`
    /// (`sign(θ_fin − θ_ini)`).
    pub fn factor(&self, error_deg: R, move_sign: R) -> R {
        let mu = self.memberships(error_deg);
        let over = error_deg * move_sign < R::ZERO;
        let [w1, w2, w3, w4, _] = self.factors;
        let out = [R::ONE, w1, w2, w3, w4];
        let two = R::from_f64(2.0);
        let (mut num, mut den) = (R::ZERO, R::ZERO);
        for (m, o) in mu.iter().zip(out.iter()) {
            let w = if over { two - *o } else { *o };
            num += *m * w;
            den += *m;
        }
        if den > R::ZERO {
            num / den
        } else {
            R::ONE
        }
    }
}

/// The adapted gain of one joint in one rotation sense: nominal `N` and current `g`.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct FuzzyGain<R = f64> {
    /// The current gain `g` applied to the network's output.
    pub gain: R,
}

impl<R: Real> Default for FuzzyGain<R> {
    fn default() -> Self {
        FuzzyGain { gain: R::ONE }
    }
}

impl<R: Real> FuzzyGain<R> {
    /// A gain starting at `N = g = initial`.
    pub fn new(initial: R) -> Self {
        FuzzyGain { gain: initial }
    }

    /// One evaluation after a repetition (algorithm 10 and Eq. 11): `g = N·ŵ(e)`, then `N = g`.
    /// Returns the new gain.
    pub fn update(&mut self, table: &FuzzyTable<R>, error_deg: R, move_sign: R) -> R {
        self.gain = self.gain * table.factor(error_deg, move_sign);
        self.gain
    }
}
