//! Training patterns for one joint's network, simulated on the rigid approximation (Eq. 2), as the
//! paper identifies friction (Section 5; DESIGN §5).
//!
//! Open loop: torque staircases across the torque envelope in both senses, random torque steps of
//! short holds (transients, so that the network cannot fit the identity `T_at = T_m`), and sines of
//! several amplitudes and frequencies. Closed loop: PD moves of several sizes and gains in both
//! senses. The experiments run in parallel with rayon and are collected in a fixed order, so the
//! patterns are the same whatever the thread count.

use armsim_actuator::{DriveParams, FrictionLaw, JointPlant, ParamError, RigidJoint};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::compensation::{
    command, Compensator, JointReading, NetworkInput, ReferencePhase, TorqueBounds,
};
use crate::network::Pattern;
use crate::pd::PdGains;
use crate::rng::SplitMix64;
use crate::trajectory::MinimumJerkMove;

/// The pattern protocol. Every field has the documented default.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PatternProtocol {
    /// Sampling and control period \[s\]. Default 1e-3.
    pub period: f64,
    /// Levels of each staircase from −limit to +limit. Default 12.
    pub staircase_levels: usize,
    /// Hold of each staircase level \[s\]. Default 0.4.
    pub staircase_hold: f64,
    /// Random-step sequences. Default 8.
    pub random_sequences: usize,
    /// Steps per random sequence. Default 150.
    pub random_steps: usize,
    /// Shortest and longest hold of a random step \[s\]. Default [0.01, 0.12].
    pub random_hold: [f64; 2],
    /// Sine frequencies \[Hz\]. Default [0.25, 1, 4, 12].
    pub sine_frequencies: [f64; 4],
    /// Sine amplitudes as fractions of the torque limit. Default [0.4, 0.7, 1.0].
    pub sine_amplitudes: [f64; 3],
    /// Duration of each sine \[s\]. Default 2.
    pub sine_duration: f64,
    /// Closed-loop move sizes, link side \[deg\]; each is run in both senses. Default [0.5, 2, 5].
    pub move_sizes_deg: [f64; 3],
    /// Closed-loop Kp as multiples of the joint's Kp. Default [0.5, 1, 3].
    pub move_gain_factors: [f64; 3],
    /// Peak rotor speed of a closed-loop move as a fraction of the friction fit's peak. Default 0.6.
    pub move_speed_fraction: f64,
    /// Keep one in this many samples that end in the stick or final-stick branch. They all lie on
    /// the line `T_at = T_m` at rest and, kept whole, make the network the identity there
    /// (`∂NN/∂T ≈ 1`), which turns Eq. 12 into an integrator (g = 1) or an unstable loop (g > 1).
    /// 1 keeps all. Default 10.
    pub stick_keep_every: usize,
}

impl Default for PatternProtocol {
    fn default() -> Self {
        PatternProtocol {
            period: 1e-3,
            staircase_levels: 12,
            staircase_hold: 0.4,
            random_sequences: 8,
            random_steps: 150,
            random_hold: [0.01, 0.12],
            sine_frequencies: [0.25, 1.0, 4.0, 12.0],
            sine_amplitudes: [0.4, 0.7, 1.0],
            sine_duration: 2.0,
            move_sizes_deg: [0.5, 2.0, 5.0],
            move_gain_factors: [0.5, 1.0, 3.0],
            move_speed_fraction: 0.6,
            stick_keep_every: 10,
        }
    }
}

/// The most open-loop pattern samples a protocol may ask for (staircases, random steps and sines
/// together, before thinning): 2 × 10⁷, about 110 times the default (177,600). A protocol beyond it is refused
/// with the figure, so that a typo cannot ask for hours of training.
pub const MAX_PATTERN_SAMPLES: f64 = 2e7;

impl PatternProtocol {
    /// The open-loop samples this protocol simulates (an upper estimate: two staircases, every
    /// random step at its longest hold, every sine).
    pub fn open_loop_samples(&self) -> f64 {
        let staircases = 2.0 * self.staircase_levels as f64 * self.staircase_hold;
        let random = self.random_sequences as f64 * self.random_steps as f64 * self.random_hold[1];
        let sines =
            (self.sine_frequencies.len() * self.sine_amplitudes.len()) as f64 * self.sine_duration;
        (staircases + random + sines) / self.period
    }

    /// Checks every field; errors name the field under `prefix` (e.g. `"patterns."`).
    pub fn validate(&self, prefix: &str) -> Result<(), ParamError> {
        let err = |f: &str, v: f64, e: &str| Err(ParamError::new(format!("{prefix}{f}"), v, e));
        let p = self.period;
        if !(p.is_finite() && p > 0.0 && p <= 0.1) {
            return err("period", p, "a sampling period in (0, 0.1] s");
        }
        let counts = [
            ("staircase_levels", self.staircase_levels, 1, 10_000),
            ("random_sequences", self.random_sequences, 0, 10_000),
            ("random_steps", self.random_steps, 1, 1_000_000),
            ("stick_keep_every", self.stick_keep_every, 1, 1_000_000),
        ];
        for (f, v, lo, hi) in counts {
            if !(lo..=hi).contains(&v) {
                return err(f, v as f64, &format!("a count from {lo} to {hi}"));
            }
        }
        let times = [
            ("staircase_hold", self.staircase_hold),
            ("sine_duration", self.sine_duration),
            ("random_hold[0]", self.random_hold[0]),
            ("random_hold[1]", self.random_hold[1]),
        ];
        for (f, v) in times {
            if !(v.is_finite() && v >= p && v <= 3600.0) {
                return err(f, v, &format!("a time from the period ({p} s) to 3600 s"));
            }
        }
        if self.random_hold[0] > self.random_hold[1] {
            return err(
                "random_hold[0]",
                self.random_hold[0],
                "a shortest hold no longer than random_hold[1]",
            );
        }
        for (i, f) in self.sine_frequencies.iter().enumerate() {
            if !(f.is_finite() && *f > 0.0 && *f < 0.5 / p) {
                return err(
                    &format!("sine_frequencies[{i}]"),
                    *f,
                    &format!(
                        "a frequency in (0, {}) Hz, below Nyquist at the period",
                        0.5 / p
                    ),
                );
            }
        }
        let fractions = self
            .sine_amplitudes
            .iter()
            .enumerate()
            .map(|(i, v)| (format!("sine_amplitudes[{i}]"), *v, 1.0))
            .chain(
                self.move_sizes_deg
                    .iter()
                    .enumerate()
                    .map(|(i, v)| (format!("move_sizes_deg[{i}]"), *v, 180.0)),
            )
            .chain(
                self.move_gain_factors
                    .iter()
                    .enumerate()
                    .map(|(i, v)| (format!("move_gain_factors[{i}]"), *v, 100.0)),
            );
        for (f, v, hi) in fractions {
            if !(v.is_finite() && v > 0.0 && v <= hi) {
                return err(&f, v, &format!("a value in (0, {hi}]"));
            }
        }
        let m = self.move_speed_fraction;
        if !(m.is_finite() && m > 0.0 && m < 1.0) {
            return err(
                "move_speed_fraction",
                m,
                "a fraction of the fit's peak speed in (0, 1)",
            );
        }
        let samples = self.open_loop_samples();
        if samples > MAX_PATTERN_SAMPLES {
            return err(
                "period",
                p,
                &format!(
                    "a protocol of at most {MAX_PATTERN_SAMPLES:e} open-loop samples (this one asks for {samples:.3e})"
                ),
            );
        }
        Ok(())
    }
}

/// The operating range a joint's network is trained for, derived from its experiment and
/// recorded with the weights. The torque range is the drive's `torque_limit` (on an arm joint its
/// friction envelope, which covers what the trajectory asks beyond the load).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OperatingRange {
    /// The fastest rotor speed the experiment's reference asks for \[rad/s\]; where it exceeds the
    /// protocol's own moves, PD moves at 1/4, 1/2 and all of it are added. 0: the protocol alone.
    pub peak_rotor_speed: f64,
    /// Knee of the network's compressive velocity map \[rad/s\] ([`crate::NetScaling`]); `None`:
    /// linear, as the paper.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub velocity_knee: Option<f64>,
    /// Speed of the network's torque gate \[rad/s\] ([`crate::NetScaling::torque_gate`]); `None`:
    /// the torque input at every speed, as the paper.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub torque_gate: Option<f64>,
    /// Hidden neurons of the network. The paper's 4 (and absent from the JSON) for the paper's
    /// range; [`WIDE_RANGE_HIDDEN`] for a range past the fit.
    #[serde(default = "paper_hidden", skip_serializing_if = "is_paper_hidden")]
    pub hidden_neurons: usize,
    /// Below this rotor speed \[rad/s\] the training loss is asymmetric
    /// ([`crate::NetShape::settling_loss`], weight [`SETTLING_OVER_WEIGHT`]); `None`: least squares,
    /// as the paper.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub settling_speed: Option<f64>,
}

/// How much more an over-estimate costs than an under-estimate below the settling speed: 4, an
/// expectile of 0.2. A compensation above the friction at a sliding speed `v` near a hold injects
/// energy unless the PD's own damping `(K_d/n)·|v|` takes it out (docs/model.md, "When a hold
/// settles"), about 1% of the friction at the UR5's hold speeds: tighter than a least-squares fit
/// can promise, so the fit is pushed below the friction there.
pub const SETTLING_OVER_WEIGHT: f64 = 4.0;

/// Hidden neurons of a network whose range goes past the friction fit: with the torque gate its
/// estimate above the stick-slip band is a function of the speed alone, from creep to the rated
/// speed, which the paper's four neurons fit to only 5-6e-2 N·m RMS on the UR5's joints.
pub const WIDE_RANGE_HIDDEN: usize = 6;

fn paper_hidden() -> usize {
    crate::network::HIDDEN
}

fn is_paper_hidden(h: &usize) -> bool {
    *h == crate::network::HIDDEN
}

impl Default for OperatingRange {
    fn default() -> Self {
        OperatingRange {
            peak_rotor_speed: 0.0,
            velocity_knee: None,
            torque_gate: None,
            hidden_neurons: crate::network::HIDDEN,
            settling_speed: None,
        }
    }
}

/// Duration of each added fast PD move \[s\] (a realistic transfer time of a large arm joint).
pub const FAST_MOVE_DURATION: f64 = 1.5;

impl OperatingRange {
    /// The paper's range: the protocol alone, linear velocity input.
    pub fn paper() -> Self {
        OperatingRange::default()
    }

    /// The network's shape and loss for this range.
    pub fn shape(&self) -> crate::network::NetShape {
        crate::network::NetShape {
            velocity_knee: self.velocity_knee,
            torque_gate: self.torque_gate,
            hidden_neurons: self.hidden_neurons,
            settling_loss: self.settling_speed.map(|v| (v, SETTLING_OVER_WEIGHT)),
        }
    }

    /// The range of a drive whose experiment asks for rotor speeds up to `peak_rotor_speed`. Up to
    /// the friction fit's junction it is the paper's (linear input; the protocol's moves already
    /// reach there). Beyond it the linear map would squeeze creep and the stick-slip band into the
    /// bottom thousandth of the input, so the velocity goes through the compressive map with its
    /// knee at the stick velocity θ̇_st, below which friction is a creep linear in θ̇_r.
    pub fn for_speed(friction: &armsim_actuator::FrictionModel, peak_rotor_speed: f64) -> Self {
        let junction = friction.junction_speed();
        if peak_rotor_speed > junction {
            OperatingRange {
                peak_rotor_speed,
                velocity_knee: Some(friction.stick_velocity()),
                torque_gate: Some(friction.velocity_limit()),
                hidden_neurons: WIDE_RANGE_HIDDEN,
                settling_speed: Some(junction),
            }
        } else {
            OperatingRange::paper()
        }
    }
}

/// One simulated pattern experiment.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Experiment {
    Staircase {
        ascending: bool,
    },
    RandomSteps {
        seed: u64,
    },
    Sine {
        amplitude: f64,
        frequency: f64,
    },
    Move {
        size: f64,
        kp_factor: f64,
        duration: Option<f64>,
    },
}

/// A named group of patterns (for plots and reports).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PatternSet {
    /// What was simulated.
    pub name: String,
    /// `open_loop` or `closed_loop`.
    pub kind: &'static str,
    /// The patterns, one per control period.
    pub patterns: Vec<Pattern>,
}

/// Simulates every experiment of `protocol` for the joint `drive` with PD gains `pd` (for the
/// closed-loop moves), seeded by `seed`, plus the fast moves of `range`. The torque envelope is the
/// drive's torque limit. The rotor feels the drive's Gomes-Rosa law: [`generate_patterns_on`] with
/// [`FrictionLaw::default`].
pub fn generate_patterns(
    drive: &DriveParams,
    pd: &PdGains,
    protocol: &PatternProtocol,
    range: &OperatingRange,
    seed: u64,
) -> Result<Vec<PatternSet>, ParamError> {
    generate_patterns_on(drive, &FrictionLaw::default(), pd, protocol, range, seed)
}

/// [`generate_patterns`] with the rotor on the friction law `law` ([`RigidJoint::with_law`]). The
/// experiments' speeds and the torque envelope stay the drive's (its Gomes-Rosa fit's peak speeds,
/// its torque limit), so that networks trained on two laws cover the same operating range. On the
/// Stribeck law a stopped rotor is on the stick branch and thinned as on Gomes-Rosa's; LuGre's
/// rotor creeps on its bristles and never stops exactly, so its presliding samples are all kept.
pub fn generate_patterns_on(
    drive: &DriveParams,
    law: &FrictionLaw,
    pd: &PdGains,
    protocol: &PatternProtocol,
    range: &OperatingRange,
    seed: u64,
) -> Result<Vec<PatternSet>, ParamError> {
    let plant = RigidJoint::with_law(*drive, law)?;
    // A gated network is used behind the rest bound ([`crate::RestBound`]), which keeps Eq. 12 at
    // rest a contraction whatever its slope there: it should learn the stick reaction as it is, so
    // it keeps one in two stick samples instead of the protocol's one in ten (the thinning protects
    // the paper's ungated networks), for the training time: 236k patterns instead of 281k on the
    // default cycle's shoulder_pan.
    let protocol = &PatternProtocol {
        stick_keep_every: if range.torque_gate.is_some() {
            2
        } else {
            protocol.stick_keep_every
        },
        ..*protocol
    };
    let mut experiments = vec![
        Experiment::Staircase { ascending: true },
        Experiment::Staircase { ascending: false },
    ];
    let mut rng = SplitMix64::new(seed);
    for _ in 0..protocol.random_sequences {
        experiments.push(Experiment::RandomSteps {
            seed: rng.next_u64(),
        });
    }
    for &frequency in &protocol.sine_frequencies {
        for &a in &protocol.sine_amplitudes {
            experiments.push(Experiment::Sine {
                amplitude: a * drive.torque_limit,
                frequency,
            });
        }
    }
    for &size in &protocol.move_sizes_deg {
        for &kp_factor in &protocol.move_gain_factors {
            for sign in [1.0, -1.0] {
                experiments.push(Experiment::Move {
                    size: sign * size.to_radians(),
                    kp_factor,
                    duration: None,
                });
            }
        }
    }
    // PD moves up to the experiment's own speed, where that is beyond the protocol's moves.
    let friction = plant.friction();
    let protocol_speed = protocol.move_speed_fraction
        * friction
            .peak_velocity(armsim_actuator::Sense::Pos)
            .abs()
            .min(friction.peak_velocity(armsim_actuator::Sense::Neg).abs())
            .min(10.0);
    if range.peak_rotor_speed > protocol_speed {
        for fraction in [0.25, 0.5, 1.0] {
            let speed = fraction * range.peak_rotor_speed;
            let size = speed * FAST_MOVE_DURATION / (1.875 * drive.gear_ratio);
            for sign in [1.0, -1.0] {
                experiments.push(Experiment::Move {
                    size: sign * size,
                    kp_factor: 1.0,
                    duration: Some(FAST_MOVE_DURATION),
                });
            }
        }
    }
    Ok(experiments
        .par_iter()
        .map(|e| simulate(&plant, pd, protocol, range.torque_gate.is_some(), *e))
        .collect())
}

/// Flattens pattern sets into one list.
pub fn all_patterns(sets: &[PatternSet]) -> Vec<Pattern> {
    sets.iter()
        .flat_map(|s| s.patterns.iter().copied())
        .collect()
}

/// Collects patterns, keeping one in `keep_every` consecutive stick samples; with `velocity_after`
/// each pattern's velocity is the rotor's at the end of its period (the velocity the semi-implicit
/// step evaluated its friction at) instead of at its start.
struct Recorder {
    keep_every: usize,
    velocity_after: bool,
    stick_run: usize,
    out: Vec<Pattern>,
}

impl Recorder {
    fn new(keep_every: usize, velocity_after: bool) -> Self {
        Recorder {
            keep_every: keep_every.max(1),
            velocity_after,
            stick_run: 0,
            out: Vec::new(),
        }
    }

    fn push(&mut self, mut p: Pattern, velocity_after: f64, stuck: bool) {
        if self.velocity_after {
            p.rotor_velocity = velocity_after;
        }
        if stuck {
            self.stick_run += 1;
            if !self.stick_run.is_multiple_of(self.keep_every) {
                return;
            }
        } else {
            self.stick_run = 0;
        }
        self.out.push(p);
    }
}

fn is_stuck(state: &armsim_actuator::JointState) -> bool {
    matches!(
        state.friction.branch,
        armsim_actuator::FrictionBranch::Stick | armsim_actuator::FrictionBranch::FinalStick
    )
}

fn open_loop(
    plant: &RigidJoint,
    protocol: &PatternProtocol,
    gated: bool,
    torques: impl Iterator<Item = f64>,
) -> Vec<Pattern> {
    let mut state = plant.rest(0.0);
    let mut rec = Recorder::new(protocol.stick_keep_every, gated);
    for torque in torques {
        let velocity = state.rotor_velocity;
        plant.step(&mut state, torque, 0.0, protocol.period);
        rec.push(
            Pattern {
                torque,
                rotor_velocity: velocity,
                friction: state.friction.torque,
            },
            state.rotor_velocity,
            is_stuck(&state),
        );
    }
    rec.out
}

// Long: one arm per pattern experiment (staircase, ramps, steps, PD moves), each a short
// simulation loop of its own; the arms share only the plant and the recorder.
fn simulate(
    plant: &RigidJoint,
    pd: &PdGains,
    protocol: &PatternProtocol,
    gated: bool,
    experiment: Experiment,
) -> PatternSet {
    let drive = *plant.drive();
    let limit = drive.torque_limit;
    let period = protocol.period;
    match experiment {
        Experiment::Staircase { ascending } => {
            let levels = protocol.staircase_levels.max(2);
            let per = (protocol.staircase_hold / period).round() as usize;
            let torques = (0..levels).flat_map(move |i| {
                let x = -1.0 + 2.0 * i as f64 / (levels - 1) as f64;
                let x = if ascending { x } else { -x };
                std::iter::repeat_n(x * limit, per)
            });
            PatternSet {
                name: format!(
                    "staircase {}",
                    if ascending { "ascending" } else { "descending" }
                ),
                kind: "open_loop",
                patterns: open_loop(plant, protocol, gated, torques),
            }
        }
        Experiment::RandomSteps { seed } => {
            let mut rng = SplitMix64::new(seed);
            let mut torques = Vec::new();
            for _ in 0..protocol.random_steps {
                let hold = rng.range(protocol.random_hold[0], protocol.random_hold[1]);
                let level = rng.range(-limit, limit);
                let n = (hold / period).round().max(1.0) as usize;
                torques.extend(std::iter::repeat_n(level, n));
            }
            PatternSet {
                name: format!("random steps {seed:016x}"),
                kind: "open_loop",
                patterns: open_loop(plant, protocol, gated, torques.into_iter()),
            }
        }
        Experiment::Sine {
            amplitude,
            frequency,
        } => {
            let n = (protocol.sine_duration / period).round() as usize;
            let torques = (0..n).map(move |k| {
                amplitude * (2.0 * std::f64::consts::PI * frequency * k as f64 * period).sin()
            });
            PatternSet {
                name: format!("sine {amplitude:.3} N·m {frequency} Hz"),
                kind: "open_loop",
                patterns: open_loop(plant, protocol, gated, torques),
            }
        }
        Experiment::Move {
            size,
            kp_factor,
            duration,
        } => {
            let friction = plant.friction();
            let peak = friction
                .peak_velocity(armsim_actuator::Sense::of(size))
                .abs()
                .min(10.0);
            let rotor_peak = protocol.move_speed_fraction * peak;
            let duration = duration
                .unwrap_or_else(|| (1.875 * size.abs() * drive.gear_ratio / rotor_peak).max(0.5));
            let traj = MinimumJerkMove {
                start: 0.0,
                end: size,
                rest: 0.2,
                duration,
                hold: 2.0,
            };
            let gains = PdGains::for_drive(pd.kp * kp_factor, None, &drive);
            let bounds = TorqueBounds {
                torque_limit: limit,
                friction_envelope: f64::INFINITY,
                rest: None,
            };
            let mut state = plant.rest(0.0);
            let mut comp = Compensator::default();
            let steps = (traj.total_time() / period).round() as usize;
            let mut rec = Recorder::new(protocol.stick_keep_every, gated);
            for k in 0..steps {
                let r = traj.sample(k as f64 * period);
                let reading = JointReading {
                    position_error: r.position - state.link_angle,
                    velocity_error: r.velocity - state.link_velocity,
                    rotor_velocity: state.rotor_velocity,
                    rotor_load: 0.0,
                    feedforward: None,
                };
                let command = command(
                    &mut comp,
                    &gains,
                    &reading,
                    None,
                    0.0,
                    NetworkInput::Resulting,
                    &bounds,
                    ReferencePhase::Moving,
                );
                let applied = command.applied;
                comp.motor_torque = command.next;
                let velocity = state.rotor_velocity;
                plant.step(&mut state, applied, 0.0, period);
                rec.push(
                    Pattern {
                        torque: applied,
                        rotor_velocity: velocity,
                        friction: state.friction.torque,
                    },
                    state.rotor_velocity,
                    is_stuck(&state),
                );
            }
            PatternSet {
                name: format!("PD move {:+.2} deg, Kp x{kp_factor}", size.to_degrees()),
                kind: "closed_loop",
                patterns: rec.out,
            }
        }
    }
}
