//! The dynamic method (Eq. 2 on any excitation): `T_at = T_m − I_eq θ̈_r`, with θ̈_r from a smoothing
//! differentiator, and Eq. 3 fitted to it per sense outside the stick-slip band.

use std::path::Path;

use armsim_actuator::{DriveParams, Sense};
use serde::Serialize;

use crate::fit::quadratic_fit;
use crate::log::BenchLog;
use crate::IdentifyError;

/// The differentiator: the slope of a least-squares line over a centred window of this length
/// \[s\]. Its gain relative to a true derivative is 3(sin x − x cos x)/x³ with x = ωT/2, within 3 dB
/// up to x = 1.81, i.e. 0.58/T Hz: 11.5 Hz for the default 0.05 s.
pub const DEFAULT_WINDOW_S: f64 = 0.05;

/// One sense fitted by the dynamic method.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct DynamicSense {
    /// `f`, `f_v`, `c` of Eq. 3.
    pub coefficients: [f64; 3],
    /// Their standard errors (samples taken as independent: a lower bound).
    pub se: [f64; 3],
    /// RMS residual \[N·m\].
    pub rms: f64,
    /// Samples fitted.
    pub samples: usize,
}

/// Both senses, and the residuals.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DynamicFit {
    /// "+".
    pub pos: DynamicSense,
    /// "−".
    pub neg: DynamicSense,
    /// The differentiator's window \[s\].
    pub window_s: f64,
    /// The speed below which samples were not fitted (1.5 θ̇_lim of the drive) \[rad/s\].
    pub min_speed: f64,
    /// (velocity, residual) of every fitted sample, for the residual plot.
    pub residuals: Vec<(f64, f64)>,
}

/// Centred least-squares slope of `x` over `2h + 1` samples spaced `dt` (shrunk at the ends).
pub fn smooth_derivative(x: &[f64], dt: f64, h: usize) -> Vec<f64> {
    let n = x.len();
    (0..n)
        .map(|i| {
            let a = i.saturating_sub(h);
            let b = (i + h).min(n - 1);
            let m = (b - a + 1) as f64;
            let tm = (a + b) as f64 / 2.0;
            let xm = x[a..=b].iter().sum::<f64>() / m;
            let (mut sxy, mut sxx) = (0.0, 0.0);
            for (k, xk) in x.iter().enumerate().take(b + 1).skip(a) {
                let d = k as f64 - tm;
                sxy += d * (xk - xm);
                sxx += d * d;
            }
            if sxx > 0.0 {
                sxy / sxx / dt
            } else {
                0.0
            }
        })
        .collect()
}

/// The most differentiator steps (rows × window samples) one dynamic fit may take: 10⁹, about
/// 5 s on one core.
pub const MAX_DIFFERENTIATOR_STEPS: f64 = 1e9;

/// Fits the law from any excitation of `drive` (its I_eq and θ̇_lim) logged in `log`.
pub fn fit_dynamic(
    log: &BenchLog,
    drive: &DriveParams,
    window_s: f64,
    path: &Path,
) -> Result<DynamicFit, IdentifyError> {
    let n = log.len();
    let dt = (log.time[n - 1] - log.time[0]) / (n - 1) as f64;
    // The differentiator costs rows × window samples: bounded before it starts.
    let span = log.time[n - 1] - log.time[0];
    if window_s > span {
        return Err(IdentifyError::Insufficient {
            path: path.to_path_buf(),
            message: format!(
                "--window {window_s} s is longer than the log ({span} s): expected a differentiator window of at most {span} s"
            ),
        });
    }
    let h = ((window_s / dt / 2.0).round() as usize).max(1);
    armsim_output::limits::Ceiling::check(
        &format!("--window {window_s}: differentiator steps"),
        n as f64 * (2 * h + 1) as f64,
        MAX_DIFFERENTIATOR_STEPS,
        &format!(
            "{n} rows × {} samples a window; a window of at most {:.3} s fits",
            2 * h + 1,
            MAX_DIFFERENTIATOR_STEPS / n as f64 * dt
        ),
    )?;
    // The velocity from the angle where the log has it (an encoder's differenced velocity is
    // quantised), then the acceleration from the velocity, both by the same differentiator.
    let velocity = match &log.rotor_angle {
        Some(angle) => smooth_derivative(angle, dt, h),
        None => log.rotor_velocity.clone(),
    };
    let acceleration = smooth_derivative(&velocity, dt, h);
    let inertia = drive.equivalent_inertia();
    let min_speed = 1.5 * drive.friction.velocity_limit;
    let mut residuals = Vec::new();
    let mut fit = |sense: Sense| -> Result<DynamicSense, IdentifyError> {
        let s = sense.signum();
        let (mut x, mut y) = (Vec::new(), Vec::new());
        for k in h..n.saturating_sub(h) {
            let v = velocity[k];
            if v * s >= min_speed {
                x.push(v);
                y.push(log.motor_torque[k] - inertia * acceleration[k]);
            }
        }
        let q = quadratic_fit(&x, &y).ok_or_else(|| IdentifyError::Insufficient {
            path: path.to_path_buf(),
            message: format!(
                "{} samples faster than 1.5 θ̇_lim = {min_speed} rad/s in the {} sense: the excitation must drive the rotor both ways, beyond the stick-slip band",
                x.len(),
                sense.name()
            ),
        })?;
        let (b, se, rms) = (q.beta, q.se, q.rms);
        for (xi, yi) in x.iter().zip(&y) {
            residuals.push((*xi, yi - b[0] - b[1] * xi - b[2] * xi * xi));
        }
        Ok(DynamicSense {
            coefficients: b,
            se,
            rms,
            samples: x.len(),
        })
    };
    let pos = fit(Sense::Pos)?;
    let neg = fit(Sense::Neg)?;
    Ok(DynamicFit {
        pos,
        neg,
        window_s: (2 * h + 1) as f64 * dt,
        min_speed,
        residuals,
    })
}
