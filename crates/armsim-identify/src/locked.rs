//! The drive's compliance from a locked-output test (issue 29): the link locked, the twist driven
//! slowly up and down through its range, the transmitted torque measured. The fit gives the three
//! segments K1/K2/K3 with their limit torques T1/T2, the hysteresis loss and the lost motion, with
//! standard errors; [`synthesize_locked`] rehearses it on a known drive.
//!
//! The model is the simulator's (`armsim_actuator::Compliance`) away from zero torque and from the
//! reversals: with `s = sign(δ)`, `v = |δ| − w/2` the engaged twist and `d` the sense the twist moves
//! in, `τ = s·f(v) + d·H`, `f` the three segments. For given `w` and twist breakpoints `φ1 < φ2` the
//! torque is linear in `(K1, K2, K3, H)`: ordinary least squares, and a grid over `(w, φ1, φ2)`
//! keeps the least residual. Excluded: samples near zero torque (the gap and its rounded corners)
//! and within a twist travel of a reversal, or of leaving zero torque, where the hysteresis is
//! still changing sides (three times the loss, found from a first fit). The hysteresis loss is `2H/K1` (its standard error by
//! the delta method); `T1 = K1 φ1`, `T2 = T1 + K2 (φ2 − φ1)`.

use armsim_actuator::Compliance;
use armsim_control::SplitMix64;
use nalgebra::{Matrix4, Vector4};

use serde::Serialize;

/// A locked-output test: the twist `θ_r/n − θ_s` \[rad\] and the transmitted torque \[N·m\], link
/// side, one sample per row in time order.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct LockedLog {
    /// Twist per sample \[rad\].
    pub twist: Vec<f64>,
    /// Torque per sample \[N·m\].
    pub torque: Vec<f64>,
}

/// How a locked test is rehearsed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LockedBench {
    /// The twist's amplitude \[rad\].
    pub amplitude: f64,
    /// Periods of the slow sinusoid (the first only settles the hysteresis).
    pub cycles: usize,
    /// Samples a period.
    pub samples_per_cycle: usize,
    /// Gaussian noise on the torque \[N·m\], standard deviation.
    pub torque_noise: f64,
    /// Counts a turn of the twist's encoder (its quantisation).
    pub encoder_counts: f64,
    /// The noise's seed.
    pub seed: u64,
}

/// The locked test of `compliance` (its kinematic error does not enter: the rotor barely turns).
pub fn synthesize_locked(compliance: &Compliance, bench: &LockedBench) -> LockedLog {
    let mut rng = SplitMix64::new(bench.seed);
    let quantum = std::f64::consts::TAU / bench.encoder_counts;
    let (mut h, mut last) = (0.0, 0.0);
    let mut log = LockedLog::default();
    let n = bench.samples_per_cycle;
    for k in 0..=bench.cycles * n {
        let twist = bench.amplitude * (std::f64::consts::TAU * k as f64 / n as f64).sin();
        (h, last) = compliance.advance_hysteresis(h, last, twist);
        if k < n {
            continue;
        }
        let torque = compliance.static_torque(h, twist)
            + bench.torque_noise * crate::synthesize::gaussian(&mut rng);
        log.twist.push((twist / quantum).round() * quantum);
        log.torque.push(torque);
    }
    log
}

/// What the locked test gives, with standard errors (from all seven parameters' covariance).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LockedFit {
    /// `[K1, K2, K3]` \[N·m/rad\].
    pub stiffness: [f64; 3],
    /// Their standard errors.
    pub stiffness_se: [f64; 3],
    /// `[T1, T2]` \[N·m\].
    pub limit_torques: [f64; 2],
    /// The hysteresis loss `2H/K1` \[rad\].
    pub hysteresis: f64,
    /// Its standard error.
    pub hysteresis_se: f64,
    /// The lost motion `w` \[rad\].
    pub lost_motion: f64,
    /// Its standard error.
    pub lost_motion_se: f64,
    /// RMS of the residuals \[N·m\].
    pub rms: f64,
    /// Samples fitted.
    pub points: usize,
}

/// One sample as the regression sees it.
#[derive(Clone, Copy)]
struct Sample {
    twist: f64,
    torque: f64,
    sense: f64,
}

/// Which samples are near zero torque (the gap, the contact letting go, the hysteresis starting
/// again): the first pass knows only the torque, the second the fitted twist.
#[derive(Clone, Copy)]
enum NearZero {
    /// |τ| below this \[N·m\].
    Torque(f64),
    /// The engaged twist `|δ| − w/2` below `.1` \[rad\] while loading (`|δ|` growing) or `.2`
    /// while unloading, with `w = .0`. Selecting on the twist, not on the noisy torque, keeps the
    /// kept samples' noise unbiased.
    Twist(f64, f64, f64),
}

/// The samples fitted: away from zero torque and past a travel of `settle` \[rad\] since the last
/// reversal or the last time near zero torque.
fn usable(log: &LockedLog, near: NearZero, settle: f64) -> Vec<Sample> {
    let mut out = Vec::new();
    let (mut sense, mut travel) = (0.0f64, 0.0f64);
    for k in 1..log.twist.len() {
        let step = log.twist[k] - log.twist[k - 1];
        if step != 0.0 {
            if step.signum() != sense {
                sense = step.signum();
                travel = 0.0;
            }
            travel += step.abs();
        }
        let zero = match near {
            NearZero::Torque(floor) => log.torque[k].abs() < floor,
            NearZero::Twist(w, loading, unloading) => {
                let v = log.twist[k].abs() - 0.5 * w;
                v < if sense * log.twist[k] >= 0.0 {
                    loading
                } else {
                    unloading
                }
            }
        };
        // Near zero torque the teeth may part (the gap) and the hysteresis starts again from 0: the
        // travel counts again from there, as after a reversal.
        if zero {
            travel = 0.0;
            continue;
        }
        if sense != 0.0 && travel >= settle {
            out.push(Sample {
                twist: log.twist[k],
                torque: log.torque[k],
                sense,
            });
        }
    }
    out
}

/// The regressors of one sample for `(w, φ1, φ2)`: `s·[a1, a2, a3]` and `d`; `None` in the gap.
fn row(x: &Sample, half_gap: f64, p1: f64, p2: f64) -> Option<Vector4<f64>> {
    let v = x.twist.abs() - half_gap;
    if v <= 0.0 {
        return None;
    }
    let s = x.twist.signum();
    Some(Vector4::new(
        s * v.min(p1),
        s * (v - p1).clamp(0.0, p2 - p1),
        s * (v - p2).max(0.0),
        x.sense,
    ))
}

/// Least squares at one grid point: `(coefficients, (XᵀX)⁻¹, RSS, n)`.
fn solve(
    samples: &[Sample],
    w: f64,
    p1: f64,
    p2: f64,
) -> Option<(Vector4<f64>, Matrix4<f64>, f64, usize)> {
    let mut xtx = Matrix4::zeros();
    let mut xty = Vector4::zeros();
    let mut n = 0;
    for x in samples {
        if let Some(r) = row(x, 0.5 * w, p1, p2) {
            xtx += r * r.transpose();
            xty += r * x.torque;
            n += 1;
        }
    }
    if n < 8 {
        return None;
    }
    let inv = xtx.try_inverse()?;
    let beta = inv * xty;
    let rss: f64 = samples
        .iter()
        .filter_map(|x| row(x, 0.5 * w, p1, p2).map(|r| (x.torque - r.dot(&beta)).powi(2)))
        .sum();
    Some((beta, inv, rss, n))
}

/// The best `(w, φ1, φ2)` over `samples`, the twist reaching `reach`: a coarse grid, then three
/// finer grids about the best point, each a quarter of the last's step.
fn grid(samples: &[Sample], reach: f64) -> Option<(f64, f64, f64, f64)> {
    let mut best = coarse(samples, reach)?;
    let mut step = [0.2 * reach / 23.0, reach / 24.0, reach / 24.0];
    for _ in 0..3 {
        let (_, w0, a0, b0) = best;
        for i in -4..=4 {
            for j in -4..=4 {
                for k in -4..=4 {
                    let w = (w0 + step[0] * i as f64 / 4.0).max(0.0);
                    let p1 = a0 + step[1] * j as f64 / 4.0;
                    let p2 = b0 + step[2] * k as f64 / 4.0;
                    if !(p1 > 0.0 && p2 > p1) {
                        continue;
                    }
                    if let Some((_, _, rss, n)) = solve(samples, w, p1, p2) {
                        let mean = rss / n as f64;
                        if mean < best.0 {
                            best = (mean, w, p1, p2);
                        }
                    }
                }
            }
        }
        step = step.map(|s| s / 4.0);
    }
    Some(best)
}

/// The coarse grid of [`grid`].
fn coarse(samples: &[Sample], reach: f64) -> Option<(f64, f64, f64, f64)> {
    const W: usize = 24;
    const P: usize = 24;
    let w_max = 0.2 * reach;
    let mut best: Option<(f64, f64, f64, f64)> = None;
    for i in 0..W {
        let w = w_max * i as f64 / (W - 1) as f64;
        let span = reach - 0.5 * w;
        for a in 1..P {
            let p1 = span * a as f64 / P as f64;
            for b in (a + 1)..=P {
                let p2 = span * b as f64 / P as f64;
                if let Some((_, _, rss, n)) = solve(samples, w, p1, p2) {
                    let mean = rss / n as f64;
                    if best.is_none_or(|x| mean < x.0) {
                        best = Some((mean, w, p1, p2));
                    }
                }
            }
        }
    }
    best
}

/// `(JᵀJ)⁻¹` of all seven parameters `(K1, K2, K3, H, w, φ1, φ2)` at the optimum, so that the
/// standard errors of the stiffnesses and the loss carry the breakpoints' and the gap's uncertainty:
/// `∂τ/∂φ1 = s(K1 − K2)[v > φ1]`, `∂τ/∂φ2 = s(K2 − K3)[v > φ2]`, `∂τ/∂w = −s f'(v)/2`.
fn covariance(
    samples: &[Sample],
    beta: &Vector4<f64>,
    w: f64,
    p1: f64,
    p2: f64,
) -> Option<nalgebra::DMatrix<f64>> {
    let mut jtj = nalgebra::DMatrix::<f64>::zeros(7, 7);
    for x in samples {
        let Some(r) = row(x, 0.5 * w, p1, p2) else {
            continue;
        };
        let v = x.twist.abs() - 0.5 * w;
        let s = x.twist.signum();
        let slope = if v <= p1 {
            beta[0]
        } else if v <= p2 {
            beta[1]
        } else {
            beta[2]
        };
        let g = nalgebra::DVector::from_column_slice(&[
            r[0],
            r[1],
            r[2],
            r[3],
            -0.5 * s * slope,
            if v > p1 { s * (beta[0] - beta[1]) } else { 0.0 },
            if v > p2 { s * (beta[1] - beta[2]) } else { 0.0 },
        ]);
        jtj += &g * g.transpose();
    }
    jtj.try_inverse()
}

/// Fits a locked test. `None` where the log cannot give the model (too few samples off zero torque
/// and away from the reversals, or a degenerate design).
pub fn fit_locked(log: &LockedLog) -> Option<LockedFit> {
    let reach = log.twist.iter().fold(0.0f64, |m, t| m.max(t.abs()));
    let peak = log.torque.iter().fold(0.0f64, |m, t| m.max(t.abs()));
    if !(reach > 0.0 && peak > 0.0) {
        return None;
    }
    let floor = 0.02 * peak;
    // First pass: the transitions excluded generously (a tenth of the range after each reversal).
    let first = usable(log, NearZero::Torque(floor), 0.1 * reach);
    let (_, w, p1, p2) = grid(&first, reach)?;
    let (beta, _, _, _) = solve(&first, w, p1, p2)?;
    let loss = (2.0 * beta[3] / beta[0]).abs();
    // Second pass: three losses after each reversal (the state is e⁻¹² from its side by then), and
    // near zero torque by the twist: floor/K1 of engaged twist loading, (floor + 2|H|)/K1
    // unloading, where the hysteresis pulls the torque down by H until the contact lets go at
    // H/K1 (with H/K1 only, samples of that let-go zero torque slipped in and pulled K1 2σ low
    // over 20 seeds; with 3|H| too little of the first segment was left to fit).
    let (k1, h) = (beta[0].abs(), beta[3].abs());
    let near = NearZero::Twist(w, floor / k1, (floor + 2.0 * h) / k1);
    let samples = usable(log, near, (3.0 * loss).max(1e-3 * reach));
    let (_, w, p1, p2) = grid(&samples, reach)?;
    let (beta, _, rss, n) = solve(&samples, w, p1, p2)?;
    let sigma2 = rss / (n as f64 - 7.0);
    let cov = covariance(&samples, &beta, w, p1, p2)? * sigma2;
    let (k1, h) = (beta[0], beta[3]);
    let hysteresis = 2.0 * h / k1;
    let rel = (cov[(3, 3)] / (h * h) + cov[(0, 0)] / (k1 * k1) - 2.0 * cov[(0, 3)] / (h * k1))
        .max(0.0)
        .sqrt();
    let t1 = k1 * p1;
    if !(beta[0] > 0.0 && beta[1] > 0.0 && beta[2] > 0.0 && t1 > 0.0) {
        return None;
    }
    Some(LockedFit {
        stiffness: [beta[0], beta[1], beta[2]],
        stiffness_se: [cov[(0, 0)].sqrt(), cov[(1, 1)].sqrt(), cov[(2, 2)].sqrt()],
        limit_torques: [t1, t1 + beta[1] * (p2 - p1)],
        hysteresis,
        hysteresis_se: hysteresis.abs() * rel,
        lost_motion: w,
        lost_motion_se: cov[(4, 4)].sqrt(),
        rms: (rss / n as f64).sqrt(),
        points: n,
    })
}

/// The most rows a locked log may have (docs/reference/limits.md): 10⁷.
pub const MAX_LOCKED_ROWS: usize = 10_000_000;

impl LockedLog {
    /// The log as CSV: `twist_rad,torque_Nm`.
    pub fn to_csv(&self) -> String {
        let mut s = String::from("twist_rad,torque_Nm\n");
        for (t, q) in self.twist.iter().zip(&self.torque) {
            s.push_str(&format!("{t:e},{q:e}\n"));
        }
        s
    }

    /// Reads a locked test's CSV (`twist_rad` and `torque_Nm` columns, any others ignored, in time
    /// order); errors name the file and the line.
    pub fn read(path: &std::path::Path) -> Result<Self, crate::IdentifyError> {
        let bad = |line: usize, message: String| crate::IdentifyError::Log {
            path: path.to_path_buf(),
            line,
            message,
        };
        let text = armsim_output::limits::read_text(path, armsim_output::limits::MAX_TEXT_BYTES)
            .map_err(|e| bad(0, e))?;
        let mut lines = text.lines();
        let header: Vec<&str> = lines
            .next()
            .ok_or_else(|| {
                bad(
                    1,
                    "empty: expected a header with twist_rad,torque_Nm".into(),
                )
            })?
            .split(',')
            .map(str::trim)
            .collect();
        let column = |name: &str| {
            header.iter().position(|h| *h == name).ok_or_else(|| {
                bad(
                    1,
                    format!(
                        "no `{name}` column (a locked test's columns: twist_rad, torque_Nm){}",
                        armsim_output::csv_input::separator_note(header.iter().copied())
                    ),
                )
            })
        };
        let (ti, qi) = (column("twist_rad")?, column("torque_Nm")?);
        let mut log = LockedLog::default();
        for (k, line) in lines.enumerate() {
            if line.trim().is_empty() {
                continue;
            }
            if log.twist.len() >= MAX_LOCKED_ROWS {
                return Err(bad(k + 2, format!("more than {MAX_LOCKED_ROWS} rows")));
            }
            let cells: Vec<&str> = line.split(',').map(str::trim).collect();
            let get = |i: usize, name: &str| -> Result<f64, crate::IdentifyError> {
                cells
                    .get(i)
                    .and_then(|c| c.parse::<f64>().ok())
                    .filter(|x| x.is_finite() && x.abs() <= 1e9)
                    .ok_or_else(|| bad(k + 2, format!("`{name}`: expected a finite number")))
            };
            log.twist.push(get(ti, "twist_rad")?);
            log.torque.push(get(qi, "torque_Nm")?);
        }
        if log.twist.len() < 100 {
            return Err(crate::IdentifyError::Insufficient {
                path: path.to_path_buf(),
                message: format!(
                    "{} rows: a locked test needs at least 100 samples over a slow cycle",
                    log.twist.len()
                ),
            });
        }
        Ok(log)
    }
}

/// The fit as a `[joints.NAME.compliance]` table (the table's keys at top level, standard errors in
/// comments), from the log at `source`.
pub fn compliance_toml(fit: &LockedFit, source: &std::path::Path) -> String {
    format!(
        "# The compliance identified from the locked test {} by `armsim identify --method locked`\n# ({} samples, residual RMS {:.3} N·m); paste under [joints.NAME.compliance] in actuators.toml.\nstiffness = [{:e}, {:e}, {:e}]   # K1, K2, K3 [N m/rad], ± {:.2e}, {:.2e}, {:.2e}\nlimit_torques = [{:e}, {:e}]   # T1, T2 [N m]\nhysteresis = {:e}   # [rad], ± {:.2e}\nlost_motion = {:e}   # [rad], ± {:.2e}\n",
        source.display(),
        fit.points,
        fit.rms,
        fit.stiffness[0],
        fit.stiffness[1],
        fit.stiffness[2],
        fit.stiffness_se[0],
        fit.stiffness_se[1],
        fit.stiffness_se[2],
        fit.limit_torques[0],
        fit.limit_torques[1],
        fit.hysteresis.max(0.0),
        fit.hysteresis_se,
        fit.lost_motion,
        fit.lost_motion_se
    )
}
