//! Segments of constant commanded torque in a bench log, and their stationary parts.
//!
//! The logged torque is noisy, so the segments are found by binary segmentation: a span is split at
//! the sample that maximises the two-sample t statistic of the torque's means, where that statistic
//! exceeds [`SPLIT_T`] and both sides last at least [`MIN_SEGMENT_S`]. The noise σ is the span's own,
//! from the median absolute first difference (robust to the steps themselves).

use crate::log::BenchLog;

/// The t statistic above which a span of the torque is split into two levels: 6 (a constant span
/// of 10⁴ samples reaches about √(2 ln 10⁴) ≈ 4.3 by chance).
pub const SPLIT_T: f64 = 6.0;
/// The shortest segment \[s\].
pub const MIN_SEGMENT_S: f64 = 0.2;
/// The fraction of a segment, at its end, taken as its stationary part: the second half.
pub const STATIONARY_FRACTION: f64 = 0.5;
/// A stationary part may drift by at most this fraction of its mean speed (or twice its spread).
pub const DRIFT_TOLERANCE: f64 = 0.02;

/// What a segment's end shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum PlateauKind {
    /// A stationary rotor velocity.
    Moving,
    /// The rotor at rest (|v̄| below the stuck velocity).
    Stuck,
    /// The velocity still drifted over the stationary part: not used.
    Drifting,
}

/// One segment of constant commanded torque and its stationary part.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Plateau {
    /// Start and end of the segment \[s\].
    pub start_s: f64,
    /// End \[s\].
    pub end_s: f64,
    /// Mean torque over the stationary part \[N·m\].
    pub torque: f64,
    /// Standard error of that mean \[N·m\].
    pub torque_se: f64,
    /// Mean rotor velocity over the stationary part \[rad/s\] (from the angle where the log has it).
    pub velocity: f64,
    /// Spread (standard deviation) of the velocity samples over it \[rad/s\].
    pub velocity_spread: f64,
    /// Velocity drift over it (least-squares slope × duration) \[rad/s\].
    pub drift: f64,
    /// Samples in the stationary part.
    pub samples: usize,
    /// What it shows.
    pub kind: PlateauKind,
}

fn mad_sigma(x: &[f64]) -> f64 {
    if x.len() < 3 {
        return 0.0;
    }
    let mut d: Vec<f64> = x.windows(2).map(|w| (w[1] - w[0]).abs()).collect();
    d.sort_by(f64::total_cmp);
    1.4826 * d[d.len() / 2] / std::f64::consts::SQRT_2
}

/// The segment boundaries (start indices, and the end) of `torque` sampled every `dt`.
pub fn segment(torque: &[f64], dt: f64) -> Vec<usize> {
    let n = torque.len();
    let min_len = ((MIN_SEGMENT_S / dt).ceil() as usize).max(10);
    let mut prefix = vec![0.0; n + 1];
    for (k, t) in torque.iter().enumerate() {
        prefix[k + 1] = prefix[k] + t;
    }
    let mean = |a: usize, b: usize| (prefix[b] - prefix[a]) / (b - a) as f64;
    let mut cuts = vec![0, n];
    let mut stack = vec![(0usize, n)];
    while let Some((a, b)) = stack.pop() {
        if b - a < 2 * min_len {
            continue;
        }
        let sigma = mad_sigma(&torque[a..b]);
        let mut best = (0.0, 0usize);
        for k in a + min_len..=b - min_len {
            let (n1, n2) = ((k - a) as f64, (b - k) as f64);
            let diff = (mean(a, k) - mean(k, b)).abs();
            let t = if sigma > 0.0 {
                diff / (sigma * (1.0 / n1 + 1.0 / n2).sqrt())
            } else if diff > 0.0 {
                f64::INFINITY
            } else {
                0.0
            };
            if t > best.0 {
                best = (t, k);
            }
        }
        if best.0 > SPLIT_T {
            cuts.push(best.1);
            stack.push((a, best.1));
            stack.push((best.1, b));
        }
    }
    cuts.sort_unstable();
    cuts.dedup();
    cuts
}

/// The speed below which a plateau is stuck, where none is given: the widest gap (at least a factor
/// of 5) between consecutive nonzero plateau speeds below their median, cut at its geometric mean (a
/// speed of exactly zero is always stuck). A rotor
/// that "sticks" may creep (the simulator's stick branch creeps below θ̇_st = γ θ̇_lim); a drive that
/// truly stops gives a gap without end. Without such a gap: 1e-3 rad/s.
pub fn stuck_velocity(speeds: &[f64]) -> f64 {
    let mut v: Vec<f64> = speeds
        .iter()
        .map(|x| x.abs())
        .filter(|x| *x > 0.0)
        .collect();
    v.sort_by(f64::total_cmp);
    let median = v.get(v.len() / 2).copied().unwrap_or(0.0);
    let mut best: Option<(f64, f64)> = None;
    for w in v.windows(2) {
        if w[1] > median {
            break;
        }
        let ratio = w[1] / w[0];
        if ratio >= 5.0 && best.is_none_or(|(r, _)| ratio > r) {
            best = Some((ratio, (w[0] * w[1]).sqrt()));
        }
    }
    best.map_or(1e-3, |(_, cut)| cut)
}

/// The plateaus of `log`; a rotor slower than `stuck` \[rad/s\] (default [`stuck_velocity`]) is
/// stuck.
pub fn plateaus(log: &BenchLog, stuck: Option<f64>) -> Vec<Plateau> {
    let n = log.len();
    let dt = (log.time[n - 1] - log.time[0]) / (n - 1) as f64;
    let cuts = segment(&log.motor_torque, dt);
    let mut out = Vec::new();
    for w in cuts.windows(2) {
        let (a, b) = (w[0], w[1]);
        let s = b - ((b - a) as f64 * STATIONARY_FRACTION).round() as usize;
        let m = b - s;
        if m < 3 {
            continue;
        }
        let t = &log.time[s..b];
        let v = &log.rotor_velocity[s..b];
        let tq = &log.motor_torque[s..b];
        let mf = m as f64;
        let torque = tq.iter().sum::<f64>() / mf;
        let torque_sd = (tq.iter().map(|x| (x - torque).powi(2)).sum::<f64>() / (mf - 1.0)).sqrt();
        let v_mean = v.iter().sum::<f64>() / mf;
        let spread = (v.iter().map(|x| (x - v_mean).powi(2)).sum::<f64>() / (mf - 1.0)).sqrt();
        let t_mean = t.iter().sum::<f64>() / mf;
        let sxx: f64 = t.iter().map(|x| (x - t_mean).powi(2)).sum();
        let sxy: f64 = t
            .iter()
            .zip(v)
            .map(|(x, y)| (x - t_mean) * (y - v_mean))
            .sum();
        let duration = t[m - 1] - t[0];
        let drift = if sxx > 0.0 { sxy / sxx * duration } else { 0.0 };
        let velocity = match &log.rotor_angle {
            Some(angle) if duration > 0.0 => (angle[b - 1] - angle[s]) / duration,
            _ => v_mean,
        };
        let kind = if drift.abs() > (DRIFT_TOLERANCE * velocity.abs()).max(2.0 * spread) {
            PlateauKind::Drifting
        } else {
            PlateauKind::Moving
        };
        out.push(Plateau {
            start_s: log.time[a],
            end_s: log.time[b - 1],
            torque,
            torque_se: torque_sd / mf.sqrt(),
            velocity,
            velocity_spread: spread,
            drift,
            samples: m,
            kind,
        });
    }
    let cut = stuck
        .unwrap_or_else(|| stuck_velocity(&out.iter().map(|p| p.velocity).collect::<Vec<_>>()));
    for p in &mut out {
        if p.velocity.abs() < cut {
            p.kind = PlateauKind::Stuck;
        }
    }
    out
}
