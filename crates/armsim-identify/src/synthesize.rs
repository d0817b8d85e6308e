//! A plateau log from the simulator: the paper's bench protocol (constant motor torques on a drive
//! with a rigid load, each held until stationary), with an encoder and torque noise, seeded.

use armsim_actuator::{DriveParams, FrictionModel, JointPlant, RigidJoint, Sense};
use armsim_control::SplitMix64;
use serde::{Deserialize, Serialize};

use crate::log::BenchLog;

/// The bench to rehearse.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Bench {
    /// Encoder counts per rotor revolution. Default 4096.
    pub encoder_counts: u32,
    /// The velocity is the encoder angle differenced over this window \[s\]. Default 0.01.
    pub velocity_window: f64,
    /// Torque noise on the logged measurement, standard deviation as a fraction of the commanded
    /// level; the drive receives the commanded torque. Default 0.01. (Noise on the torque the drive
    /// receives blurs the breakaway instead: the rotor breaks away on the noise's peaks, and the mean
    /// speed of levels just below f_s* rises smoothly into the band.)
    pub torque_noise: f64,
    /// Sample period of the log (and the simulation's step) \[s\]. Default 1e-3.
    pub sample_period: f64,
    /// Time each level is held \[s\]; `None`: max(4 s, 20 × the slowest time constant I_eq/(∂T/∂θ̇)
    /// over the levels).
    pub hold: Option<f64>,
    /// Seed of the noise. Default 1.
    pub seed: u64,
    /// The torque levels \[N·m\] (magnitudes, used in both senses); `None`: [`levels`].
    pub levels: Option<Vec<f64>>,
    /// Levels beyond the fit's junction, where the continuation gives the friction (to identify its
    /// high-speed slope): this many per sense, from 1.02 T_j to the continuation's torque at
    /// min(4 u_j, half the rotor speed limit), each held 20 time constants there. Default 0.
    pub high_speed_levels: usize,
}

impl Default for Bench {
    fn default() -> Self {
        Bench {
            encoder_counts: 4096,
            velocity_window: 0.01,
            torque_noise: 0.01,
            sample_period: 1e-3,
            hold: None,
            seed: 1,
            levels: None,
            high_speed_levels: 0,
        }
    }
}

/// The torque levels of one sense (magnitudes, increasing): 13 levels across the breakaway
/// (0.97-1.03 f_s*), 11 across the end of the band (0.985-1.015 |T_at(θ̇_lim)|), and 12 up to 90% of
/// the fit's peak torque or its junction's, whichever is lower. The fine levels are what lets the
/// identification see f_s* and θ̇_lim; a bench protocol needs them too.
pub fn levels(friction: &FrictionModel, sense: Sense) -> Vec<f64> {
    let fs = friction.stiction_torque();
    let at_limit = friction
        .polynomial(sense.signum() * friction.velocity_limit())
        .abs();
    let k = friction.continuation(sense);
    // A fit that never peaks has no junction: up to its torque at 30 θ̇_lim instead.
    let top = if k.junction_speed.is_finite() {
        (0.9 * friction.peak_torque(sense).abs()).min(k.junction_torque)
    } else {
        friction
            .polynomial(sense.signum() * 30.0 * friction.velocity_limit())
            .abs()
    };
    let mut l: Vec<f64> = (0..13).map(|i| fs * (0.97 + 0.005 * i as f64)).collect();
    l.extend((0..11).map(|i| at_limit * (0.985 + 0.003 * i as f64)));
    let start = 1.05 * at_limit;
    l.extend((0..12).map(|i| start + (top - start) * (i + 1) as f64 / 12.0));
    l.sort_by(f64::total_cmp);
    l.dedup_by(|a, b| (*a - *b).abs() < 1e-12);
    l
}

/// A standard normal draw (Box-Muller).
pub(crate) fn gaussian(rng: &mut SplitMix64) -> f64 {
    let u1 = rng.uniform().max(1e-300);
    let u2 = rng.uniform();
    (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
}

/// Runs the protocol on `drive` (rigid load, no gravity): per sense, 1 s at rest, then every level
/// of [`levels`] in increasing order, then back to rest.
pub fn synthesize(drive: &DriveParams, bench: &Bench) -> Result<BenchLog, crate::IdentifyError> {
    let plant = RigidJoint::new(*drive)?;
    let friction = *plant.friction();
    let dt = bench.sample_period;
    let inertia = drive.equivalent_inertia();
    let mut schedule: Vec<(f64, f64)> = Vec::new();
    for sense in [Sense::Pos, Sense::Neg] {
        let lv = bench
            .levels
            .clone()
            .unwrap_or_else(|| levels(&friction, sense));
        let slowest = lv
            .iter()
            .filter(|&&t| {
                t > friction
                    .polynomial(sense.signum() * friction.velocity_limit())
                    .abs()
            })
            .map(|&t| {
                // The law's slope where it gives |T| = t, from the quadratic in |θ̇|.
                let (f, fv, c) = friction.coefficients(sense);
                let a = sense.signum() * c;
                let disc = (fv * fv + 4.0 * a * (t - f.abs())).max(1e-12);
                inertia / disc.sqrt()
            })
            .fold(0.0, f64::max);
        let hold = bench.hold.unwrap_or((20.0 * slowest).max(4.0));
        schedule.push((0.0, 1.0));
        for t in lv {
            schedule.push((sense.signum() * t, hold));
        }
        let k = friction.continuation(sense);
        if bench.high_speed_levels > 0 && k.junction_speed.is_finite() {
            let top_speed = (4.0 * k.junction_speed).min(0.5 * drive.rotor_speed_limit);
            let (lo, hi) = (1.02 * k.junction_torque, k.torque(top_speed));
            let slow = 20.0 * inertia / k.slope(top_speed).max(1e-9);
            let n = bench.high_speed_levels;
            for i in 0..n {
                let t = lo + (hi - lo) * i as f64 / (n.max(2) - 1) as f64;
                schedule.push((sense.signum() * t, slow.max(hold)));
            }
        }
    }
    schedule.push((0.0, 1.0));
    // The log's length is known before a sample is drawn: refuse one that would not fit in memory.
    let samples: f64 = schedule.iter().map(|(_, hold)| (hold / dt).round()).sum();
    armsim_output::limits::Ceiling::check(
        "--synthesize: log samples",
        samples,
        armsim_output::limits::MAX_SYNTH_SAMPLES,
        "fewer --high-speed-levels, or a drive whose levels settle sooner",
    )?;
    let mut rng = SplitMix64::new(bench.seed);
    let resolution = 2.0 * std::f64::consts::PI / bench.encoder_counts.max(1) as f64;
    let window = ((bench.velocity_window / dt).round() as usize).max(1);
    let mut state = plant.rest(0.0);
    let mut log = BenchLog {
        path: "synthesized".into(),
        rotor_angle: Some(Vec::new()),
        ..Default::default()
    };
    let mut angles: Vec<f64> = Vec::new();
    let mut k = 0usize;
    for (level, hold) in schedule {
        let steps = (hold / dt).round() as usize;
        for _ in 0..steps {
            plant.step(&mut state, level, 0.0, dt);
            k += 1;
            let t = k as f64 * dt;
            let measured = level + bench.torque_noise * level.abs() * gaussian(&mut rng);
            let counts = (state.rotor_angle / resolution).floor();
            let angle = counts * resolution;
            angles.push(angle);
            let back = angles.len().saturating_sub(window + 1);
            let span = (angles.len() - 1 - back) as f64 * dt;
            let velocity = if span > 0.0 {
                (angle - angles[back]) / span
            } else {
                0.0
            };
            log.time.push(t);
            log.motor_torque.push(measured);
            log.rotor_velocity.push(velocity);
            if let Some(a) = log.rotor_angle.as_mut() {
                a.push(angle);
            }
        }
    }
    Ok(log)
}
