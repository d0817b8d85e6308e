//! Which friction law fits a plateau log best (issue 29): the Gomes-Rosa law (Eq. 3 per sense),
//! Coulomb + viscous per sense, and the Stribeck curve (symmetric, static and dynamic levels), each
//! fitted by least squares to the moving plateaus, compared by the Akaike and Bayesian information
//! criteria and by the RMSE on held-out plateaus (5-fold, the folds by plateau index). LuGre's steady
//! state is its Stribeck curve, so plateaus cannot tell the two apart: that needs a presliding or
//! frictional-lag test.

use nalgebra::{DMatrix, DVector};
use serde::Serialize;

use crate::plateaus::{Plateau, PlateauKind};

/// One law's fit and scores.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Candidate {
    /// The law.
    pub name: &'static str,
    /// Its free parameters.
    pub parameters: usize,
    /// Residual RMS over every moving plateau \[N·m\].
    pub rms: f64,
    /// `n ln(RSS/n) + 2k`.
    pub aic: f64,
    /// `n ln(RSS/n) + k ln n`.
    pub bic: f64,
    /// RMSE on the held-out plateaus, 5 folds \[N·m\].
    pub holdout_rmse: f64,
}

/// A law as least squares sees it: regressors of one `(velocity, torque)` point, linear in the
/// coefficients, for each value of a grid parameter (the Stribeck speed), or one.
struct Law {
    name: &'static str,
    /// The grid's values (one `NAN` for a law without one).
    grid: Vec<f64>,
    regressors: fn(v: f64, g: f64) -> Vec<f64>,
    /// Free parameters, the grid's included.
    parameters: usize,
}

fn sense(v: f64) -> (f64, f64) {
    if v >= 0.0 {
        (1.0, 0.0)
    } else {
        (0.0, 1.0)
    }
}

fn laws() -> Vec<Law> {
    vec![
        Law {
            name: "gomes_rosa (Eq. 3 per sense)",
            grid: vec![f64::NAN],
            regressors: |v, _| {
                let (p, n) = sense(v);
                vec![p, p * v, p * v * v, n, n * v, n * v * v]
            },
            parameters: 6,
        },
        Law {
            name: "coulomb + viscous per sense",
            grid: vec![f64::NAN],
            regressors: |v, _| {
                let (p, n) = sense(v);
                vec![p, p * v, n, n * v]
            },
            parameters: 4,
        },
        Law {
            name: "stribeck (symmetric; lugre's steady state)",
            grid: (0..48)
                .map(|i| 1e-3 * 10f64.powf(i as f64 / 12.0))
                .collect(),
            regressors: |v, vs| {
                let s = v.signum();
                vec![s, s * (-(v / vs).powi(2)).exp(), v]
            },
            parameters: 4,
        },
    ]
}

/// Least squares of `torque` on the law's regressors over `points` at grid value `g`: the
/// coefficients, or `None` where the design is singular.
fn fit(law: &Law, points: &[(f64, f64)], g: f64) -> Option<DVector<f64>> {
    let cols = (law.regressors)(0.0, g).len();
    let x = DMatrix::from_fn(points.len(), cols, |i, j| {
        (law.regressors)(points[i].0, g)[j]
    });
    let y = DVector::from_iterator(points.len(), points.iter().map(|p| p.1));
    let xtx = x.transpose() * &x;
    let chol = xtx.cholesky()?;
    Some(chol.solve(&(x.transpose() * y)))
}

fn rss(law: &Law, points: &[(f64, f64)], g: f64, beta: &DVector<f64>) -> f64 {
    points
        .iter()
        .map(|&(v, t)| {
            let r = (law.regressors)(v, g);
            let pred: f64 = r.iter().zip(beta.iter()).map(|(a, b)| a * b).sum();
            (t - pred).powi(2)
        })
        .sum()
}

/// The grid value and coefficients with the least residual over `points`.
fn best(law: &Law, points: &[(f64, f64)]) -> Option<(f64, DVector<f64>, f64)> {
    law.grid
        .iter()
        .filter_map(|&g| fit(law, points, g).map(|b| (g, rss(law, points, g, &b), b)))
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(g, r, b)| (g, b, r))
}

/// Every law's fit to the moving plateaus of `plateaus` at least `min_speed` `[+, −]` \[rad/s\]
/// fast (the identified θ̇_lim of each sense: slower ones lie in the stick-slip band, on
/// algorithm (7)'s slip line rather than on any of these curves), best AIC first; empty with fewer
/// than 12 such plateaus (each fold must leave enough to fit the widest law).
pub fn compare(plateaus: &[Plateau], min_speed: [f64; 2]) -> Vec<Candidate> {
    let points: Vec<(f64, f64)> = plateaus
        .iter()
        .filter(|p| p.kind == PlateauKind::Moving)
        .filter(|p| {
            p.velocity.abs()
                >= if p.velocity >= 0.0 {
                    min_speed[0]
                } else {
                    min_speed[1]
                }
        })
        .map(|p| (p.velocity, p.torque))
        .collect();
    let n = points.len();
    if n < 12 {
        return Vec::new();
    }
    let mut out: Vec<Candidate> = laws()
        .iter()
        .filter_map(|law| {
            let (_, _, r) = best(law, &points)?;
            let mut held = 0.0;
            for fold in 0..5 {
                let train: Vec<(f64, f64)> = points
                    .iter()
                    .enumerate()
                    .filter(|(i, _)| i % 5 != fold)
                    .map(|(_, p)| *p)
                    .collect();
                let test: Vec<(f64, f64)> = points
                    .iter()
                    .enumerate()
                    .filter(|(i, _)| i % 5 == fold)
                    .map(|(_, p)| *p)
                    .collect();
                let (g, b, _) = best(law, &train)?;
                held += rss(law, &test, g, &b);
            }
            let k = law.parameters as f64;
            let ln = (r / n as f64).max(1e-300).ln();
            Some(Candidate {
                name: law.name,
                parameters: law.parameters,
                rms: (r / n as f64).sqrt(),
                aic: n as f64 * ln + 2.0 * k,
                bic: n as f64 * ln + k * (n as f64).ln(),
                holdout_rmse: (held / n as f64).sqrt(),
            })
        })
        .collect();
    out.sort_by(|a, b| a.aic.total_cmp(&b.aic));
    out
}

/// The comparison as a Markdown section.
pub fn markdown(candidates: &[Candidate]) -> String {
    let mut md = String::from("## Which law fits best\n\n");
    if candidates.is_empty() {
        md.push_str(
            "Fewer than 12 moving plateaus: too few to compare the laws on held-out plateaus.\n",
        );
        return md;
    }
    md.push_str("Each law fitted by least squares to the moving plateaus at θ̇_lim and faster (slower ones lie in the stick-slip band), best AIC first; the holdout RMSE over 5 folds of the plateaus. LuGre's steady state is the Stribeck curve, so plateaus cannot tell the two apart.\n\n| law | parameters | RMS [N·m] | AIC | BIC | holdout RMSE [N·m] |\n|---|---|---|---|---|---|\n");
    for c in candidates {
        md.push_str(&format!(
            "| {} | {} | {:.4} | {:.1} | {:.1} | {:.4} |\n",
            c.name, c.parameters, c.rms, c.aic, c.bic, c.holdout_rmse
        ));
    }
    md
}
