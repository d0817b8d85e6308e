//! The hardware-in-the-loop rehearsal (`[rehearsal]` in a spec): one joint's compensator behind a
//! drive's fixed-rate boundary. On a drive the loop does not see the simulator's exact rotor
//! velocity: it differentiates a rotor encoder of so many counts a turn, one control period
//! apart, and may see the result one or two periods late. Here that joint's compensator is given
//! that measured velocity (everything else, the PD on the link and the gravity load, stays as in
//! the run), and one nn_fuzzy repetition with the run's last gains is simulated for each case:
//! exact, the encoder alone, each delay alone and the encoder with each delay. report.md
//! compares the joint's tracking error across them (rehearsal.json has the numbers).

use std::f64::consts::TAU;

use armsim_actuator::RotorState;
use armsim_control::CompensationMode;
use serde::{Deserialize, Serialize};

use crate::experiment::EngineFactory;
use crate::run::run_repetition;
use crate::setup::ArmModel;

/// The longest delay a rehearsal takes \[control periods\].
pub const MAX_DELAY: usize = 16;
/// The longest window the encoder's counts are differenced over \[control periods\].
pub const MAX_WINDOW: usize = 64;

/// What a spec asks for.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RehearsalSpec {
    /// The joint whose compensator sees the measurement (a drive's joint).
    pub joint: String,
    /// Rotor encoder counts per turn, 16 to 2²⁴. Default 4096.
    #[serde(default = "default_counts")]
    pub encoder_counts: u32,
    /// Delays to try \[control periods\], each 0 to [`MAX_DELAY`], at most 8. Default [0, 1, 2].
    #[serde(default = "default_delays")]
    pub delays: Vec<usize>,
    /// Velocity windows to try besides one period \[control periods\], each 2 to [`MAX_WINDOW`],
    /// at most 8: the encoder's count difference over that many periods, divided by their time
    /// (a drive's simplest velocity estimator), each a case of its own without a delay. Default:
    /// none.
    #[serde(default)]
    pub velocity_windows: Vec<usize>,
}

fn default_counts() -> u32 {
    4096
}

fn default_delays() -> Vec<usize> {
    vec![0, 1, 2]
}

/// One joint's compensator on measurements, as the step applies it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Measurement {
    /// The joint.
    pub joint: usize,
    /// Encoder counts per rotor turn; `None`: the exact velocity.
    pub encoder_counts: Option<u32>,
    /// The measurement's age when the compensator reads it \[control periods\].
    pub delay: usize,
    /// Control periods the encoder's counts are differenced over (1: the last period).
    pub window: usize,
}

/// What the measurement keeps between control periods.
#[derive(Debug, Clone, PartialEq)]
pub struct MeasuredVelocity {
    counts: [f64; MAX_WINDOW + 1],
    count_head: usize,
    history: [f64; MAX_DELAY + 1],
    head: usize,
}

impl MeasuredVelocity {
    /// At rest at `rotor`'s angle.
    pub fn at_rest(m: &Measurement, rotor: RotorState) -> Self {
        let rest = m
            .encoder_counts
            .map_or(0.0, |c| (rotor.angle / (TAU / f64::from(c))).round());
        MeasuredVelocity {
            counts: [rest; MAX_WINDOW + 1],
            count_head: 0,
            history: [0.0; MAX_DELAY + 1],
            head: 0,
        }
    }

    /// This period's rotor velocity as the compensator reads it \[rad/s\]: the encoder's count
    /// difference over the last `window` periods divided by their time (or the exact velocity),
    /// `delay` periods ago (0 before the first measurement reaches it: the drive starts at rest,
    /// its counts before the start those of rest).
    pub fn next(&mut self, m: &Measurement, rotor: RotorState, period: f64) -> f64 {
        let now = match m.encoder_counts {
            None => rotor.velocity,
            Some(c) => {
                let step = TAU / f64::from(c);
                let count = (rotor.angle / step).round();
                let len = self.counts.len();
                let w = m.window.clamp(1, MAX_WINDOW);
                let then = self.counts[(self.count_head + len - w) % len];
                self.counts[self.count_head] = count;
                self.count_head = (self.count_head + 1) % len;
                (count - then) * step / (w as f64 * period)
            }
        };
        let len = self.history.len();
        self.history[self.head] = now;
        let read = self.history[(self.head + len - m.delay.min(MAX_DELAY)) % len];
        self.head = (self.head + 1) % len;
        read
    }
}

/// One case's figures for the joint.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RehearsalCase {
    /// What the compensator saw.
    pub label: String,
    /// Encoder counts per turn (`None`: exact).
    pub encoder_counts: Option<u32>,
    /// Delay \[control periods\].
    pub delay: usize,
    /// The velocity window \[control periods\].
    pub window: usize,
    /// RMS tracking error over the repetition \[deg\].
    pub rms_error_deg: Option<f64>,
    /// Largest |e| \[deg\].
    pub max_abs_error_deg: Option<f64>,
    /// e_ss per sense \[deg\] (where the joint moved in that sense).
    pub e_ss_deg: [Option<f64>; 2],
    /// Whether each sense's hold settled.
    pub settled: [Option<bool>; 2],
    /// Where the run blew up, if it did.
    pub blow_up: Option<String>,
}

/// The rehearsal of one joint.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Rehearsal {
    /// The joint.
    pub joint: String,
    /// The gains used, `[+, −]` (the run's last nn_fuzzy gains).
    pub gains: [f64; 2],
    /// Encoder counts per turn.
    pub encoder_counts: u32,
    /// The velocity one count per period stands for \[rad/s\]: `2π/counts/period`.
    pub velocity_resolution: f64,
    /// Each case, the exact one first.
    pub cases: Vec<RehearsalCase>,
}

/// Runs the rehearsal of `arm.spec.rehearsal` with nn_fuzzy at `gains` (per joint and sense, the
/// run's last), each case on a fresh engine from `make_engine`. `None` where the spec has none
/// or after Ctrl-C.
pub fn run_rehearsal(
    arm: &ArmModel,
    make_engine: &EngineFactory,
    gains: &[[f64; 2]],
    cancel: &std::sync::atomic::AtomicBool,
) -> Option<Rehearsal> {
    let r = arm.spec.rehearsal.as_ref()?;
    if cancel.load(std::sync::atomic::Ordering::SeqCst) {
        return None;
    }
    let j = arm.joints.iter().position(|jt| jt.name == r.joint)?;
    let c = r.encoder_counts;
    let mut cases = vec![
        ("exact".to_string(), None, 0usize, 1usize),
        (format!("encoder {c} counts"), Some(c), 0, 1),
    ];
    for &d in r.delays.iter().filter(|d| **d > 0) {
        cases.push((format!("exact, {d} period(s) late"), None, d, 1));
        cases.push((
            format!("encoder {c} counts, {d} period(s) late"),
            Some(c),
            d,
            1,
        ));
    }
    for &w in &r.velocity_windows {
        cases.push((
            format!("encoder {c} counts over {w} periods"),
            Some(c),
            0,
            w,
        ));
    }
    // The run's arm with one setting changed: the measurement (none in the exact case, the run's
    // own law).
    let models: Vec<ArmModel> = cases
        .iter()
        .map(|(_, counts, delay, window)| {
            let mut a = arm.clone();
            a.settings.measurement = (counts.is_some() || *delay > 0).then_some(Measurement {
                joint: j,
                encoder_counts: *counts,
                delay: *delay,
                window: *window,
            });
            a
        })
        .collect();
    use rayon::prelude::*;
    let results: Vec<RehearsalCase> = cases
        .par_iter()
        .zip(models.par_iter())
        .map(|((label, counts, delay, window), a)| {
            let mut engine = make_engine(a);
            let run = run_repetition(a, engine.as_mut(), CompensationMode::NnFuzzy, gains, 0);
            let mut case = RehearsalCase {
                label: label.clone(),
                encoder_counts: *counts,
                delay: *delay,
                window: *window,
                rms_error_deg: None,
                max_abs_error_deg: None,
                e_ss_deg: [None; 2],
                settled: [None; 2],
                blow_up: None,
            };
            match run {
                Ok(rep) => {
                    case.rms_error_deg = Some(rep.rms_error[j].to_degrees());
                    case.max_abs_error_deg = Some(rep.max_abs_error[j].to_degrees());
                    case.e_ss_deg = rep.steady_state_error[j].map(|e| e.map(f64::to_degrees));
                    case.settled = rep.settled[j];
                }
                Err(b) => case.blow_up = Some(b.to_string()),
            }
            case
        })
        .collect();
    Some(Rehearsal {
        joint: r.joint.clone(),
        gains: gains.get(j).copied().unwrap_or([1.0; 2]),
        encoder_counts: r.encoder_counts,
        velocity_resolution: TAU / f64::from(r.encoder_counts) / arm.settings.control_period,
        cases: results,
    })
}

/// The rehearsal after a run: with the last gains of its nn_fuzzy runs (`None` where it has none,
/// or the spec no rehearsal).
pub fn after_run(
    arm: &ArmModel,
    make_engine: &EngineFactory,
    runs: &[crate::experiment::ModeRuns],
    cancel: &std::sync::atomic::AtomicBool,
) -> Option<Rehearsal> {
    let gains = runs
        .iter()
        .find(|r| r.mode == CompensationMode::NnFuzzy)?
        .gains
        .last()?;
    run_rehearsal(arm, make_engine, gains, cancel)
}

fn cell(x: Option<f64>) -> String {
    x.map_or("–".into(), |v| format!("{v:.4}"))
}

/// report.md's section: the table and what it says, computed from the cases.
pub fn markdown(r: &Rehearsal) -> String {
    let mut md = format!(
        "\n## Hardware-in-the-loop rehearsal: `{}`'s compensator on measurements\n\n\
         One nn_fuzzy repetition each, with the run's last gains (+ {:.4}, − {:.4}); only this joint's \
         compensator sees the measured rotor velocity: a rotor encoder of {} counts a turn \
         differentiated over one control period (one count a period is {:.3} rad/s) or over the \
         window a row names, and/or read late by whole periods. PD, the gravity load and every \
         other joint are as in the run.\n\n\
         | compensator's velocity | RMS e [deg] | max abs e [deg] | e_ss + [deg] | e_ss − [deg] | settled + / − | vs exact (RMS) |\n\
         |---|---|---|---|---|---|---|\n",
        r.joint, r.gains[0], r.gains[1], r.encoder_counts, r.velocity_resolution
    );
    let exact = r.cases.first().and_then(|c| c.rms_error_deg);
    for c in &r.cases {
        let settled = |s: Option<bool>| match s {
            Some(true) => "yes",
            Some(false) => "**no**",
            None => "–",
        };
        let ratio = match (c.rms_error_deg, exact) {
            (Some(a), Some(b)) if b > 0.0 => format!("{:.2}×", a / b),
            _ => "–".into(),
        };
        match &c.blow_up {
            Some(b) => md.push_str(&format!("| {} | blew up: {b} | | | | | |\n", c.label)),
            None => md.push_str(&format!(
                "| {} | {} | {} | {} | {} | {} / {} | {} |\n",
                c.label,
                cell(c.rms_error_deg),
                cell(c.max_abs_error_deg),
                cell(c.e_ss_deg[0]),
                cell(c.e_ss_deg[1]),
                settled(c.settled[0]),
                settled(c.settled[1]),
                ratio
            )),
        }
    }
    let worst = r
        .cases
        .iter()
        .skip(1)
        .filter_map(|c| Some((c, c.rms_error_deg? / exact?)))
        .max_by(|a, b| a.1.total_cmp(&b.1));
    if let (Some(e), Some((c, ratio))) = (exact, worst) {
        md.push_str(&format!(
            "\nExact, the joint's RMS error is {e:.4}°; the largest change is {} ({ratio:.2}× the exact RMS).\n",
            c.label
        ));
    }
    let unsettled: Vec<&str> = r
        .cases
        .iter()
        .filter(|c| c.settled.contains(&Some(false)))
        .map(|c| c.label.as_str())
        .collect();
    if !unsettled.is_empty() {
        md.push_str(&format!(
            "Not settled at a hold (its e_ss is not a steady state): {}.\n",
            unsettled.join("; ")
        ));
    }
    md
}

#[cfg(test)]
mod tests {
    use super::*;

    fn m(counts: Option<u32>, delay: usize) -> Measurement {
        Measurement {
            joint: 0,
            encoder_counts: counts,
            delay,
            window: 1,
        }
    }

    fn rotor(angle: f64, velocity: f64) -> RotorState {
        RotorState { angle, velocity }
    }

    #[test]
    fn the_exact_measurement_is_the_velocity_and_a_delay_shifts_it() {
        let mut now = MeasuredVelocity::at_rest(&m(None, 0), rotor(0.3, 0.0));
        let mut late = MeasuredVelocity::at_rest(&m(None, 2), rotor(0.3, 0.0));
        let vs = [0.5, -1.25, 3.0, 0.125, 7.0];
        let got: Vec<(f64, f64)> = vs
            .iter()
            .map(|&v| {
                (
                    now.next(&m(None, 0), rotor(0.0, v), 1e-3),
                    late.next(&m(None, 2), rotor(0.0, v), 1e-3),
                )
            })
            .collect();
        // Delay 0 is the velocity itself, bit for bit; delay 2 is it two calls later, 0 before.
        for (k, (a, b)) in got.iter().enumerate() {
            assert_eq!(a.to_bits(), vs[k].to_bits());
            let expected = if k >= 2 { vs[k - 2] } else { 0.0 };
            assert_eq!(b.to_bits(), expected.to_bits());
        }
    }

    /// A rotor at constant speed ω seen by an encoder of c counts: each period's velocity is a whole
    /// number of counts over the period, and over N periods the counts add up to the angle
    /// travelled, so their mean is ω within one count over N periods: |mean − ω| ≤ Δ/(N·T) with
    /// Δ = 2π/c (rounding at both ends: ±Δ/2 each).
    #[test]
    fn encoder_velocities_are_whole_counts_that_add_up_to_the_angle() {
        let (c, t, omega, start) = (4096u32, 1e-3, 0.37, 1.234);
        let step = TAU / f64::from(c);
        let me = m(Some(c), 0);
        let mut mv = MeasuredVelocity::at_rest(&me, rotor(start, 0.0));
        let n = 5000;
        let mut sum = 0.0;
        for k in 1..=n {
            let angle = start + omega * t * f64::from(k);
            let v = mv.next(&me, rotor(angle, omega), t);
            let counts = v * t / step;
            assert!(
                (counts - counts.round()).abs() < 1e-6,
                "{counts} is not whole"
            );
            sum += v;
        }
        let mean = sum / f64::from(n);
        assert!(
            (mean - omega).abs() <= step / (f64::from(n) * t) + 1e-12,
            "{mean}"
        );
        // Over a window of w periods every estimate (once the window is full) is within one count
        // over w periods of the speed: Δ/(w·T).
        for w in [4usize, 16] {
            let mw = Measurement { window: w, ..me };
            let mut mv = MeasuredVelocity::at_rest(&mw, rotor(start, 0.0));
            for k in 1..=200 {
                let angle = start + omega * t * f64::from(k);
                let v = mv.next(&mw, rotor(angle, omega), t);
                if k as usize >= w {
                    assert!(
                        (v - omega).abs() <= step / (w as f64 * t) + 1e-12,
                        "w {w}: {v}"
                    );
                }
            }
        }
        // One count a period: 1.534 rad/s at 4096 counts and 1 ms, far above a stick-slip speed.
        assert!((step / t - 1.5339807878856412).abs() < 1e-12);
    }
}
