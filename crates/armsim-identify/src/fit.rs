//! Eq. 3 fitted per sense by least squares, with standard errors; θ̇_lim, the stick-slip band and the
//! breakaway from the plateaus.

use std::path::Path;

use armsim_actuator::{FrictionParams, Sense};
use nalgebra::{Matrix3, Vector3};
use serde::Serialize;

use crate::plateaus::{Plateau, PlateauKind};
use crate::IdentifyError;

/// The fewest stationary points on the law a sense needs (three coefficients and one degree of
/// freedom for the residual).
pub const MIN_LAW_POINTS: usize = 4;
/// The widest gap between the largest torque that left the rotor stuck and the smallest that moved
/// it, as a fraction of the latter, for the breakaway to count as observed: 30%.
pub const MAX_BREAKAWAY_GAP: f64 = 0.3;

/// `T = f + f_v θ̇ + c θ̇²` fitted over one sense, with standard errors.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SenseFit {
    /// `f` \[N·m\] (signed as the sense).
    pub dry: f64,
    /// `f_v` \[N·m/(rad/s)\].
    pub viscous: f64,
    /// `c` \[N·m/(rad/s)²\].
    pub quadratic: f64,
    /// Standard errors of `dry`, `viscous`, `quadratic`.
    pub se: [f64; 3],
    /// RMS of the residuals \[N·m\].
    pub rms: f64,
    /// Points fitted.
    pub points: usize,
    /// The smallest stationary |velocity| on the law \[rad/s\]: θ̇_lim in this sense.
    pub velocity_limit: f64,
    /// The largest stationary |velocity| below it (inside the band) or stuck, 0 if none \[rad/s\]:
    /// θ̇_lim lies between the two.
    pub below_limit: f64,
    /// Stationary points inside the band (below the law), not fitted.
    pub band_points: usize,
    /// The largest |torque| that left the rotor stuck \[N·m\].
    pub stuck_torque: f64,
    /// The smallest |torque| that moved it \[N·m\].
    pub moving_torque: f64,
    /// The law's slope d|T|/d|θ̇| at θ̇_lim (must be positive) \[N·m/(rad/s)\].
    pub slope_at_limit: f64,
    /// Stationary points beyond the junction (fitted by the continuation, not Eq. 3).
    pub high_speed_points: usize,
}

impl SenseFit {
    /// The law at `v` (signed).
    pub fn torque(&self, v: f64) -> f64 {
        self.dry + self.viscous * v + self.quadratic * v * v
    }
}

/// An ordinary least-squares fit of `y` on `[1, x, x²]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QuadraticFit {
    /// Coefficients.
    pub beta: [f64; 3],
    /// Their standard errors.
    pub se: [f64; 3],
    /// RMS residual.
    pub rms: f64,
    /// Residual variance RSS/(n − 3).
    pub s2: f64,
    /// (XᵀX)⁻¹.
    pub inv: Matrix3<f64>,
}

impl QuadraticFit {
    /// The fit at `x`.
    pub fn at(&self, x: f64) -> f64 {
        self.beta[0] + self.beta[1] * x + self.beta[2] * x * x
    }

    /// The standard error of a new observation at `x`: √(s²(1 + xᵀ(XᵀX)⁻¹x)).
    pub fn prediction_se(&self, x: f64) -> f64 {
        let r = Vector3::new(1.0, x, x * x);
        (self.s2 * (1.0 + (r.transpose() * self.inv * r)[(0, 0)])).sqrt()
    }
}

/// Ordinary least squares of `y` on `[1, x, x²]`, with standard errors `√(s² (XᵀX)⁻¹_kk)`. `None`
/// with fewer than 4 points or a singular design.
pub fn quadratic_fit(x: &[f64], y: &[f64]) -> Option<QuadraticFit> {
    let n = x.len();
    if n < 4 {
        return None;
    }
    let mut xtx = Matrix3::zeros();
    let mut xty = Vector3::zeros();
    for (&xi, &yi) in x.iter().zip(y) {
        let row = Vector3::new(1.0, xi, xi * xi);
        xtx += row * row.transpose();
        xty += row * yi;
    }
    let inv = xtx.try_inverse()?;
    let b = inv * xty;
    let beta = [b[0], b[1], b[2]];
    let rss: f64 = x
        .iter()
        .zip(y)
        .map(|(&xi, &yi)| (yi - beta[0] - beta[1] * xi - beta[2] * xi * xi).powi(2))
        .sum();
    let s2 = rss / (n - 3) as f64;
    let se = [
        (s2 * inv[(0, 0)]).sqrt(),
        (s2 * inv[(1, 1)]).sqrt(),
        (s2 * inv[(2, 2)]).sqrt(),
    ];
    Some(QuadraticFit {
        beta,
        se,
        rms: (rss / n as f64).sqrt(),
        s2,
        inv,
    })
}

/// Fits one sense from the plateaus: the stationary points split into the law (the faster ones) and
/// the stick-slip band (the slowest, on a slip line through the origin), where that split explains
/// them better by the Bayesian information criterion than the law alone.
// Long: the two candidate fits (the law alone; the law with the stick-slip band) and the BIC
// choice between them share the plateau set and its weights; each step is commented in place.
pub fn fit_sense(
    path: &Path,
    plateaus: &[Plateau],
    sense: Sense,
    junction_fraction: f64,
) -> Result<(SenseFit, Vec<(f64, f64)>), IdentifyError> {
    let s = sense.signum();
    let name = sense.name();
    let insufficient = |message: String| IdentifyError::Insufficient {
        path: path.to_path_buf(),
        message,
    };
    let mut moving: Vec<&Plateau> = plateaus
        .iter()
        .filter(|p| p.kind == PlateauKind::Moving && p.velocity * s > 0.0 && p.torque * s > 0.0)
        .collect();
    // Fastest first.
    moving.sort_by(|a, b| b.velocity.abs().total_cmp(&a.velocity.abs()));
    // Points beyond the junction (junction_fraction × the fit's peak speed) follow the continuation,
    // not Eq. 3: set apart, with the junction from the fit of the rest (twice, as it moves).
    let mut high: Vec<(f64, f64)> = Vec::new();
    for _ in 0..3 {
        let (x, y): (Vec<f64>, Vec<f64>) = moving.iter().map(|p| (p.velocity, p.torque)).unzip();
        let Some(q) = quadratic_fit(&x, &y) else {
            break;
        };
        let a = s * q.beta[2];
        if a >= 0.0 {
            break;
        }
        let junction = junction_fraction * q.beta[1] / (2.0 * a.abs());
        let (fast, rest): (Vec<&Plateau>, Vec<&Plateau>) =
            moving.iter().partition(|p| p.velocity.abs() > junction);
        if fast.is_empty() {
            break;
        }
        high.extend(fast.iter().map(|p| (p.velocity, p.torque)));
        moving = rest;
    }
    let stuck: Vec<&Plateau> = plateaus
        .iter()
        .filter(|p| p.kind == PlateauKind::Stuck && p.torque * s > 0.0)
        .collect();
    if moving.is_empty() {
        return Err(insufficient(format!(
            "no stationary plateau moving the rotor in the {name} sense: the protocol must drive it both ways (one sense only?)"
        )));
    }
    let coarse = |n: usize| {
        insufficient(format!(
            "torque levels too coarse: {n} stationary plateaus in the {name} sense, at least {} needed to fit Eq. 3 and test the next slower one: add levels between the breakaway and the fit's peak",
            MIN_LAW_POINTS + 1
        ))
    };
    if moving.len() < MIN_LAW_POINTS + 1 {
        return Err(coarse(moving.len()));
    }
    let xy = |pts: &[&Plateau]| -> (Vec<f64>, Vec<f64>) {
        (
            pts.iter().map(|p| p.velocity).collect(),
            pts.iter().map(|p| p.torque).collect(),
        )
    };
    let singular = || {
        insufficient(format!(
            "the {name} sense's plateaus give a singular fit: they need at least 3 distinct speeds"
        ))
    };
    // The split between the law (the fastest `kept`) and the band: the model with the lower Bayesian
    // information criterion, n ln(RSS/n) + p ln n, among "all on the law" (p = 3) and "the slowest
    // m ≥ 2 on a slip line through the origin, the rest on the law" (p = 5: the slope and the split
    // besides the law), where the line meets the law between the two groups (as the model's slip
    // trajectory T_at(θ̇_lim)/θ̇_lim·θ̇ does at θ̇_lim).
    let n = moving.len();
    let bic = |rss: f64, p: f64| n as f64 * (rss.max(1e-300) / n as f64).ln() + p * (n as f64).ln();
    let (x, y) = xy(&moving);
    let all = quadratic_fit(&x, &y).ok_or_else(singular)?;
    let mut best = (bic(all.rms * all.rms * n as f64, 3.0), n, all);
    for m in 2..=n.saturating_sub(MIN_LAW_POINTS + 1) {
        let (law_pts, band_pts) = moving.split_at(n - m);
        let (lx, ly) = xy(law_pts);
        let Some(law) = quadratic_fit(&lx, &ly) else {
            continue;
        };
        let (bx, by) = xy(band_pts);
        let slope = bx.iter().zip(&by).map(|(a, b)| a * b).sum::<f64>()
            / bx.iter().map(|a| a * a).sum::<f64>();
        let band_rss: f64 = bx
            .iter()
            .zip(&by)
            .map(|(a, b)| (b - slope * a).powi(2))
            .sum();
        // The line must meet the law between the fastest band point and the slowest law point (or
        // within 3 prediction standard errors of the law at one of them).
        let (lo, hi) = (bx[0].abs(), lx[lx.len() - 1].abs());
        let gap = |u: f64| (law.at(s * u) - slope * s * u) * s;
        let near = |u: f64| gap(u).abs() <= 3.0 * law.prediction_se(s * u);
        if gap(lo) * gap(hi) > 0.0 && !near(lo) && !near(hi) {
            continue;
        }
        let rss = law.rms * law.rms * lx.len() as f64 + band_rss;
        let score = bic(rss, 5.0);
        if score < best.0 {
            best = (score, n - m, law);
        }
    }
    let (_, kept, fit) = best;
    let law = &moving[..kept];
    let band = &moving[kept..];
    let b = fit.beta;
    let velocity_limit = law[kept - 1].velocity.abs();
    let below_limit = band.iter().map(|p| p.velocity.abs()).fold(0.0, f64::max);
    let stuck_torque = stuck.iter().map(|p| p.torque.abs()).fold(0.0, f64::max);
    let moving_torque = moving
        .iter()
        .map(|p| p.torque.abs())
        .fold(f64::INFINITY, f64::min);
    if stuck.is_empty() || moving_torque - stuck_torque > MAX_BREAKAWAY_GAP * moving_torque {
        return Err(insufficient(format!(
            "no plateau near breakaway in the {name} sense: the largest torque that left the rotor stuck is {} and the smallest that moved it {moving_torque:.6} N·m; add levels between them (within {:.0}%) so that the stick-slip band is observed",
            if stuck.is_empty() { "none".to_string() } else { format!("{stuck_torque:.6} N·m") },
            100.0 * MAX_BREAKAWAY_GAP
        )));
    }
    let slope_at_limit = b[1] + 2.0 * s * b[2] * velocity_limit;
    if slope_at_limit <= 0.0 {
        return Err(insufficient(format!(
            "the fitted law in the {name} sense falls at θ̇_lim = {velocity_limit:.5} rad/s (slope {slope_at_limit:.4} N·m/(rad/s)): no stick-slip band can be built on it; check the plateaus near breakaway"
        )));
    }
    Ok((
        SenseFit {
            dry: b[0],
            viscous: b[1],
            quadratic: b[2],
            se: fit.se,
            rms: fit.rms,
            points: kept,
            velocity_limit,
            below_limit,
            band_points: band.len(),
            stuck_torque,
            moving_torque,
            slope_at_limit,
            high_speed_points: high.len(),
        },
        high,
    ))
}

/// The identified law: both senses and the parameters the simulator builds f_s*, f_lim and the slip
/// slopes from (as [`armsim_actuator::FrictionModel::new`] does).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Identified {
    /// "+" sense.
    pub pos: SenseFit,
    /// "−" sense.
    pub neg: SenseFit,
    /// The friction table: coefficients at scale 1, θ̇_lim the mean of the senses', f_s*'s ratio from
    /// the breakaway brackets; γ and the other settings from the base.
    pub params: FrictionParams,
    /// f_s* from the breakaway brackets \[N·m\] (mean of the senses' midpoints), and half the wider
    /// bracket.
    pub stiction: (f64, f64),
    /// The continuation's high-speed slope fitted to the plateaus beyond the junction (both senses):
    /// slope, standard error \[N·m/(rad/s)\], points. `None` with fewer than 2 such plateaus (the
    /// base's slope is kept).
    pub high_speed: Option<(f64, f64, usize)>,
}

/// The high-speed slope `high_speed_viscous` (at scale 1) that fits `points` (signed velocity,
/// torque) beyond the junction best, by golden-section search of the squared residuals over
/// log(slope) in [1e-6, 10]; its standard error from the curvature, √(2 s² / RSS''). `None` with
/// fewer than 2 points.
pub fn fit_high_speed(params: &FrictionParams, points: &[(f64, f64)]) -> Option<(f64, f64)> {
    if points.len() < 2 {
        return None;
    }
    let rss = |slope: f64| -> f64 {
        let p = FrictionParams {
            high_speed_viscous: Some(slope),
            ..*params
        };
        match armsim_actuator::FrictionModel::new(p) {
            Ok(m) => points
                .iter()
                .map(|(v, t)| (t - m.sliding(*v)).powi(2))
                .sum(),
            Err(_) => f64::INFINITY,
        }
    };
    let (mut a, mut b) = ((1e-6f64).ln(), (10.0f64).ln());
    let g = (5f64.sqrt() - 1.0) / 2.0;
    let mut c = b - g * (b - a);
    let mut d = a + g * (b - a);
    for _ in 0..200 {
        if rss(c.exp()) < rss(d.exp()) {
            b = d;
        } else {
            a = c;
        }
        c = b - g * (b - a);
        d = a + g * (b - a);
    }
    let x = ((a + b) / 2.0).exp();
    let h = 1e-4 * x;
    let curvature = (rss(x + h) - 2.0 * rss(x) + rss(x - h)) / (h * h);
    let s2 = rss(x) / (points.len() - 1) as f64;
    let se = if curvature > 0.0 {
        (2.0 * s2 / curvature).sqrt()
    } else {
        f64::INFINITY
    };
    Some((x, se))
}

/// Both senses, and the friction table built on `base` (γ, ε, the junction and the high-speed slope
/// are kept from it).
pub fn identify_law(
    path: &Path,
    plateaus: &[Plateau],
    base: &FrictionParams,
) -> Result<Identified, IdentifyError> {
    let (pos, high_pos) = fit_sense(path, plateaus, Sense::Pos, base.junction_fraction)?;
    let (neg, high_neg) = fit_sense(path, plateaus, Sense::Neg, base.junction_fraction)?;
    let stiction =
        (pos.stuck_torque + pos.moving_torque + neg.stuck_torque + neg.moving_torque) / 4.0;
    let half =
        ((pos.moving_torque - pos.stuck_torque).max(neg.moving_torque - neg.stuck_torque)) / 2.0;
    let params = FrictionParams {
        dry_pos: pos.dry,
        dry_neg: neg.dry,
        viscous_pos: pos.viscous,
        viscous_neg: neg.viscous,
        quadratic_pos: pos.quadratic,
        quadratic_neg: neg.quadratic,
        velocity_limit: (pos.velocity_limit + neg.velocity_limit) / 2.0,
        stiction_ratio: stiction / ((pos.dry - neg.dry) / 2.0),
        scale: 1.0,
        ..*base
    };
    params
        .validate("drive.friction.")
        .map_err(|e| IdentifyError::Invalid {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
    let mut params = params;
    let points: Vec<(f64, f64)> = high_pos.into_iter().chain(high_neg).collect();
    let high_speed = fit_high_speed(&params, &points);
    if let Some((slope, _)) = high_speed {
        params.high_speed_viscous = Some(slope);
    }
    Ok(Identified {
        pos,
        neg,
        params,
        stiction: (stiction, half),
        high_speed: high_speed.map(|(slope, se)| (slope, se, points.len())),
    })
}
