//! The paper's single-joint reproduction (DESIGN §8): friction constants, the network, tracking
//! without and with compensation, +20% friction at g = 1, the fuzzy adaptation over repetitions, a
//! fixed-gain sweep with the zero-error gain, the elastic drive (K = 1e5) and the integrator check.
//!
//! [`run_paper`] computes everything in memory (independent cases in parallel with rayon, collected
//! in a fixed order, so the results do not depend on the thread count); [`crate::paper_report`]
//! writes it out.

use std::sync::atomic::{AtomicBool, Ordering};

use armsim_actuator::{
    DriveParams, ElasticJoint, FrictionIntegrator, FrictionModel, JointPlant, ParamError,
    RigidJoint, Sense,
};
use armsim_control::{
    run_move, train_network, BlowUp, FrictionNet, FuzzyGain, FuzzyTable, LoopConfig, LoopSample,
    MinimumJerkMove, PatternProtocol, PatternSet, PdGains, TrainConfig, TrainedWeights,
};
use rayon::prelude::*;
use serde::Serialize;
use thiserror::Error;

/// The scenario's parameters. Defaults are DESIGN §8.
#[derive(Debug, Clone, PartialEq)]
pub struct PaperScenario {
    /// The drive (n = 100, I_r = 1e-3, I_s = 50, K = 1e5, ζ = 0, limit 0.44 N·m, paper friction).
    pub drive: DriveParams,
    /// Kp \[rotor N·m per link rad\]. Default 5.
    pub kp: f64,
    /// Kd \[rotor N·m per link rad/s\]. Default `None`: critically damped for the rigid joint,
    /// `2 √(Kp · I_eq · n)` ≈ 3.46.
    pub kd: Option<f64>,
    /// Control period \[s\]. Default 1e-3.
    pub control_period: f64,
    /// Physics sub-steps per control period for the elastic drive. Default 10 (0.1 ms).
    pub elastic_substeps: usize,
    /// Structural damping ratio ζ of the elastic drive (DESIGN §2). Default 0.05: undamped, the link
    /// rings on the drive's spring against a stuck rotor (√(K/I_s) ≈ 45 rad/s, no friction damps it
    /// while the rotor sticks) and the e_ss window averages part of that ringing.
    pub elastic_damping_ratio: f64,
    /// Size of the move \[deg\]. Default 2.
    pub move_deg: f64,
    /// Rest before the move \[s\]. Default 0.2.
    pub rest: f64,
    /// Duration of the minimum-jerk move \[s\]. Default 6.
    pub duration: f64,
    /// Hold after the move \[s\]. Default 6.
    pub hold: f64,
    /// Window at the end of the hold over which e_ss is averaged \[s\]. Default 0.2.
    pub window: f64,
    /// Repetitions of the fuzzy adaptation. Default 10.
    pub repetitions: usize,
    /// The friction variation of the fuzzy test (1.2 = +20%). Default 1.2.
    pub friction_variation: f64,
    /// Fixed gains of the sweep (under the varied friction). Default 0.9 to 1.25 by 0.05, then
    /// 1.3, 1.4, 1.5 to show what happens beyond.
    pub sweep_gains: Vec<f64>,
    /// Network training settings.
    pub training: TrainConfig,
    /// Pattern protocol.
    pub patterns: PatternProtocol,
    /// Fuzzy table (Table II).
    pub fuzzy: FuzzyTable,
}

impl Default for PaperScenario {
    fn default() -> Self {
        PaperScenario {
            drive: DriveParams::paper(),
            kp: 5.0,
            kd: None,
            control_period: 1e-3,
            elastic_substeps: 10,
            elastic_damping_ratio: 0.05,
            move_deg: 2.0,
            rest: 0.2,
            duration: 6.0,
            hold: 6.0,
            window: 0.2,
            repetitions: 10,
            friction_variation: 1.2,
            sweep_gains: vec![0.9, 0.95, 1.0, 1.05, 1.1, 1.15, 1.2, 1.25, 1.3, 1.4, 1.5],
            training: TrainConfig::default(),
            patterns: PatternProtocol::default(),
            fuzzy: FuzzyTable::default(),
        }
    }
}

impl PaperScenario {
    /// The PD gains.
    pub fn pd(&self) -> PdGains {
        PdGains::for_drive(self.kp, self.kd, &self.drive)
    }

    /// The scenario on another joint: drive, gains, training and patterns from an actuator file. The
    /// elastic case uses the file's `drive.damping_ratio` (its default is 0, the paper's undamped
    /// Eq. 1), not the scenario's 0.05.
    pub fn with_actuator(mut self, file: &armsim_control::ActuatorFile) -> Self {
        self.drive = file.drive;
        self.elastic_damping_ratio = file.drive.damping_ratio;
        self.kp = file.pd.kp;
        self.kd = file.pd.kd;
        self.training = file.training;
        self.patterns = file.patterns;
        self
    }

    /// The move in `sense`: "+" is 0 -> move_deg, "−" is move_deg -> 0.
    pub fn trajectory(&self, sense: Sense) -> MinimumJerkMove {
        let a = self.move_deg.to_radians();
        let (start, end) = match sense {
            Sense::Pos => (0.0, a),
            Sense::Neg => (a, 0.0),
        };
        MinimumJerkMove {
            start,
            end,
            rest: self.rest,
            duration: self.duration,
            hold: self.hold,
        }
    }

    fn loop_config(&self, model: Model) -> LoopConfig {
        LoopConfig {
            control_period: self.control_period,
            substeps: match model {
                Model::Rigid => 1,
                Model::Elastic => self.elastic_substeps,
            },
            pd: self.pd(),
            steady_state_window: self.window,
            runaway_rotor_velocity: 50.0,
        }
    }
}

/// `pos` and `neg` values.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
pub struct PosNeg {
    /// The "+" sense (0 -> 2°).
    pub pos: f64,
    /// The "−" sense (2° -> 0).
    pub neg: f64,
}

/// Derived friction constants.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FrictionConstants {
    /// f_s* \[N·m\].
    pub fs_star: f64,
    /// f_lim, + sense \[N·m/(rad/s)\].
    pub flim_pos: f64,
    /// f_lim, − sense.
    pub flim_neg: f64,
    /// Slip slope, + sense \[N·m/(rad/s)\].
    pub slip_slope_pos: f64,
    /// Slip slope, − sense.
    pub slip_slope_neg: f64,
}

/// The network's accuracy.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct NnSummary {
    /// 1 − RMS/range.
    pub accuracy: f64,
    /// R².
    pub r2: f64,
    /// RMS error \[N·m\].
    pub rmse_nm: f64,
    /// Number of training patterns.
    pub patterns: usize,
    /// ∂NN/∂T at T = 0, θ̇_r = 0.
    pub dnn_dtorque_at_rest: f64,
}

/// e_ss \[deg\] of the four cases.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
pub struct Cases {
    /// PD alone, nominal friction.
    pub no_compensation: PosNeg,
    /// Network, nominal friction, g = 1.
    pub nn_nominal: PosNeg,
    /// Network, friction × variation, g = 1.
    pub nn_friction_plus20_g1: PosNeg,
    /// Network with the fuzzy gain after the last repetition, friction × variation.
    pub fuzzy_final: PosNeg,
}

/// The fuzzy adaptation in one sense.
#[derive(Debug, Clone, PartialEq, Serialize, Default)]
pub struct FuzzyTrace {
    /// g before each repetition and after the last (one more entry than `error_deg`).
    pub gain: Vec<f64>,
    /// e_ss of each repetition \[deg\].
    pub error_deg: Vec<f64>,
}

/// Both senses.
#[derive(Debug, Clone, PartialEq, Serialize, Default)]
pub struct FuzzyBoth {
    /// "+" sense.
    pub pos: FuzzyTrace,
    /// "−" sense.
    pub neg: FuzzyTrace,
}

/// One point of the fixed-gain sweep.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SweepPoint {
    /// The fixed gain.
    pub g: f64,
    /// e_ss, + sense \[deg\].
    pub pos: f64,
    /// e_ss, − sense \[deg\].
    pub neg: f64,
}

/// The elastic drive's results.
#[derive(Debug, Clone, PartialEq, Serialize, Default)]
pub struct ElasticResults {
    /// e_ss of the four cases \[deg\].
    pub steady_state_error_deg: Cases,
    /// The fuzzy adaptation.
    pub fuzzy: FuzzyBoth,
}

/// The integrator check.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Numerics {
    /// The largest dt at which explicit Euler still sticks (rigid joint, T = 0.1 N·m) \[s\].
    pub explicit_euler_max_sticking_dt: f64,
    /// The step of the semi-implicit integrator used by the rigid runs (sticks there) \[s\].
    pub semi_implicit_dt: f64,
}

/// `results.json`, exactly the schema of the issue.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PaperResults {
    /// Physics steps of the recorded cases (every case and fuzzy repetition, both models) in which
    /// the rotor ran beyond the friction fit's range (0 in the paper scenario: it stays inside).
    pub beyond_fit_samples: usize,
    /// Derived friction constants.
    pub friction: FrictionConstants,
    /// The network.
    pub nn: NnSummary,
    /// e_ss of the four cases (rigid) \[deg\].
    pub steady_state_error_deg: Cases,
    /// The fuzzy adaptation (rigid).
    pub fuzzy: FuzzyBoth,
    /// Fixed-gain sweep under the varied friction (rigid).
    pub gain_sweep: Vec<SweepPoint>,
    /// The gain that zeroes e_ss (bisection, rigid).
    pub zero_error_gain: PosNeg,
    /// The elastic drive, K = 1e5.
    pub elastic_k1e5: ElasticResults,
    /// The integrator check.
    pub numerics: Numerics,
}

/// A recorded time series of one case.
#[derive(Debug, Clone, PartialEq)]
pub struct CaseSeries {
    /// File stem, e.g. `rigid/nn_nominal_pos`.
    pub name: String,
    /// Repetition index for fuzzy series, else 0.
    pub repetition: usize,
    /// The samples.
    pub samples: Vec<LoopSample>,
    /// Physics steps in which the rotor ran beyond the friction fit's range.
    pub beyond_fit_samples: usize,
}

/// Everything the reproduction computed.
#[derive(Debug, Clone)]
pub struct PaperOutput {
    /// The numbers.
    pub results: PaperResults,
    /// The trained network with its provenance.
    pub weights: TrainedWeights,
    /// The training patterns by experiment.
    pub pattern_sets: Vec<PatternSet>,
    /// Recorded series of every case.
    pub series: Vec<CaseSeries>,
}

/// Why the reproduction stopped.
#[derive(Debug, Error)]
pub enum PaperError {
    /// A parameter is not physical.
    #[error(transparent)]
    Param(#[from] ParamError),
    /// A run blew up.
    #[error(transparent)]
    BlowUp(#[from] BlowUp),
    /// Ctrl-C.
    #[error("interrupted")]
    Interrupted,
    /// The scenario's move needs a rotor speed beyond the friction fit.
    #[error("the move needs a rotor speed of {speed:.3} rad/s, beyond the friction fit's range ({limit:.3} rad/s): use a slower or smaller move, or a smaller gear_ratio")]
    RotorSpeed {
        /// Peak rotor speed of the move \[rad/s\].
        speed: f64,
        /// The fit's peak \[rad/s\].
        limit: f64,
    },
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Model {
    Rigid,
    Elastic,
}

impl Model {
    fn dir(self) -> &'static str {
        match self {
            Model::Rigid => "rigid",
            Model::Elastic => "elastic_k1e5",
        }
    }
}

struct Plants {
    rigid_nominal: RigidJoint,
    rigid_varied: RigidJoint,
    elastic_nominal: ElasticJoint,
    elastic_varied: ElasticJoint,
}

impl Plants {
    fn get(&self, model: Model, varied: bool) -> &dyn JointPlant {
        match (model, varied) {
            (Model::Rigid, false) => &self.rigid_nominal,
            (Model::Rigid, true) => &self.rigid_varied,
            (Model::Elastic, false) => &self.elastic_nominal,
            (Model::Elastic, true) => &self.elastic_varied,
        }
    }
}

#[derive(Debug, Clone, Copy)]
enum Job {
    /// One move: (model, case name, varied friction, network on, gain, sense).
    Case(Model, &'static str, bool, bool, f64, Sense),
    Fuzzy(Model, Sense),
    Sweep(f64, Sense),
    ZeroGain(Sense),
    Numerics,
}

/// One recorded run's samples and its count of physics steps beyond the friction fit.
type RecordedRun = (Vec<LoopSample>, usize);

#[derive(Debug, Clone)]
enum JobOut {
    Case(f64, CaseSeries),
    Fuzzy(FuzzyTrace, Vec<CaseSeries>),
    Value(f64),
}

/// Runs the whole reproduction. `progress(done, total, what)` is called after each finished job;
/// `cancel` stops it between jobs.
pub fn run_paper(
    scenario: &PaperScenario,
    seed: u64,
    cancel: &AtomicBool,
    progress: &(dyn Fn(usize, usize, &str) + Sync),
) -> Result<PaperOutput, PaperError> {
    scenario.drive.validate("drive.")?;
    scenario.training.validate("training.")?;
    scenario.patterns.validate("patterns.")?;
    let friction = FrictionModel::new(scenario.drive.friction)?;
    // The move must stay inside the friction fit, with the varied friction too (as `armsim run`
    // checks every move).
    let varied_friction =
        FrictionModel::new(scenario.drive.friction.scaled(scenario.friction_variation))?;
    for sense in [Sense::Pos, Sense::Neg] {
        let speed = scenario.drive.gear_ratio * scenario.trajectory(sense).peak_velocity().abs();
        let limit = friction
            .peak_velocity(sense)
            .abs()
            .min(varied_friction.peak_velocity(sense).abs());
        if speed >= limit {
            return Err(PaperError::RotorSpeed { speed, limit });
        }
    }
    let pd = scenario.pd();
    let mut varied_drive = scenario.drive;
    varied_drive.friction = varied_drive.friction.scaled(scenario.friction_variation);
    let damped = |mut d: DriveParams| {
        d.damping_ratio = scenario.elastic_damping_ratio;
        d
    };
    let plants = Plants {
        rigid_nominal: RigidJoint::new(scenario.drive)?,
        rigid_varied: RigidJoint::new(varied_drive)?,
        elastic_nominal: ElasticJoint::new(damped(scenario.drive))?,
        elastic_varied: ElasticJoint::new(damped(varied_drive))?,
    };
    let epochs = scenario.training.epochs;
    let (weights, pattern_sets) = train_network(
        &scenario.drive,
        &pd,
        &scenario.training,
        &scenario.patterns,
        seed,
        |e| {
            if (e + 1) % 10 == 0 {
                progress(0, 0, &format!("training epoch {}/{epochs}", e + 1));
            }
            !cancel.load(Ordering::Relaxed)
        },
    )?;
    if cancel.load(Ordering::Relaxed) {
        return Err(PaperError::Interrupted);
    }
    let net = &weights.network;

    let mut jobs = Vec::new();
    for model in [Model::Rigid, Model::Elastic] {
        for sense in [Sense::Pos, Sense::Neg] {
            jobs.push(Job::Case(
                model,
                "no_compensation",
                false,
                false,
                1.0,
                sense,
            ));
            jobs.push(Job::Case(model, "nn_nominal", false, true, 1.0, sense));
            jobs.push(Job::Case(
                model,
                "nn_friction_plus20_g1",
                true,
                true,
                1.0,
                sense,
            ));
            jobs.push(Job::Fuzzy(model, sense));
        }
    }
    for &g in &scenario.sweep_gains {
        for sense in [Sense::Pos, Sense::Neg] {
            jobs.push(Job::Sweep(g, sense));
        }
    }
    for sense in [Sense::Pos, Sense::Neg] {
        jobs.push(Job::ZeroGain(sense));
    }
    jobs.push(Job::Numerics);

    let total = jobs.len();
    let done = std::sync::atomic::AtomicUsize::new(0);
    let outs: Vec<Result<JobOut, PaperError>> = jobs
        .par_iter()
        .map(|job| {
            if cancel.load(Ordering::Relaxed) {
                return Err(PaperError::Interrupted);
            }
            let out = run_job(scenario, &plants, net, &friction, *job)?;
            let n = done.fetch_add(1, Ordering::Relaxed) + 1;
            progress(n, total, &format!("{job:?}"));
            Ok(out)
        })
        .collect();
    let mut outs = outs.into_iter().collect::<Result<Vec<_>, _>>()?.into_iter();

    let mut cases = [Cases::default(), Cases::default()];
    let mut fuzzy = [FuzzyBoth::default(), FuzzyBoth::default()];
    let mut series = Vec::new();
    for (mi, _model) in [Model::Rigid, Model::Elastic].iter().enumerate() {
        for sense in [Sense::Pos, Sense::Neg] {
            let set = |pn: &mut PosNeg, v: f64| match sense {
                Sense::Pos => pn.pos = v,
                Sense::Neg => pn.neg = v,
            };
            for slot in 0..3 {
                let Some(JobOut::Case(e, s)) = outs.next() else {
                    unreachable!("jobs and outputs are in the same order")
                };
                let target = match slot {
                    0 => &mut cases[mi].no_compensation,
                    1 => &mut cases[mi].nn_nominal,
                    _ => &mut cases[mi].nn_friction_plus20_g1,
                };
                set(target, e);
                series.push(s);
            }
            let Some(JobOut::Fuzzy(trace, s)) = outs.next() else {
                unreachable!("jobs and outputs are in the same order")
            };
            set(
                &mut cases[mi].fuzzy_final,
                *trace.error_deg.last().unwrap_or(&f64::NAN),
            );
            match sense {
                Sense::Pos => fuzzy[mi].pos = trace,
                Sense::Neg => fuzzy[mi].neg = trace,
            }
            series.extend(s);
        }
    }
    let mut gain_sweep = Vec::new();
    for &g in &scenario.sweep_gains {
        let mut next = || match outs.next() {
            Some(JobOut::Value(v)) => v,
            _ => unreachable!("jobs and outputs are in the same order"),
        };
        let pos = next();
        let neg = next();
        gain_sweep.push(SweepPoint { g, pos, neg });
    }
    let mut value = || match outs.next() {
        Some(JobOut::Value(v)) => v,
        _ => unreachable!("jobs and outputs are in the same order"),
    };
    let zero_error_gain = PosNeg {
        pos: value(),
        neg: value(),
    };
    let explicit_euler_max_sticking_dt = value();

    let [rigid_cases, elastic_cases] = cases;
    let [rigid_fuzzy, elastic_fuzzy] = fuzzy;
    let results = PaperResults {
        friction: FrictionConstants {
            fs_star: friction.stiction_torque(),
            flim_pos: friction.limit_coefficient(Sense::Pos),
            flim_neg: friction.limit_coefficient(Sense::Neg),
            slip_slope_pos: friction.slip_coefficient(Sense::Pos),
            slip_slope_neg: friction.slip_coefficient(Sense::Neg),
        },
        nn: NnSummary {
            accuracy: weights.accuracy.accuracy,
            r2: weights.accuracy.r2,
            rmse_nm: weights.accuracy.rmse_nm,
            patterns: weights.accuracy.patterns,
            dnn_dtorque_at_rest: weights.dnn_dtorque_at_rest,
        },
        steady_state_error_deg: rigid_cases,
        fuzzy: rigid_fuzzy,
        gain_sweep,
        zero_error_gain,
        elastic_k1e5: ElasticResults {
            steady_state_error_deg: elastic_cases,
            fuzzy: elastic_fuzzy,
        },
        numerics: Numerics {
            explicit_euler_max_sticking_dt,
            semi_implicit_dt: scenario.control_period,
        },
        beyond_fit_samples: series.iter().map(|c| c.beyond_fit_samples).sum(),
    };
    Ok(PaperOutput {
        results,
        weights,
        pattern_sets,
        series,
    })
}

fn run_job(
    sc: &PaperScenario,
    plants: &Plants,
    net: &FrictionNet,
    friction: &FrictionModel,
    job: Job,
) -> Result<JobOut, PaperError> {
    Ok(match job {
        Job::Case(model, name, varied, with_net, gain, sense) => {
            let run = run_move(
                plants.get(model, varied),
                &sc.trajectory(sense),
                &sc.loop_config(model),
                with_net.then_some(net),
                gain,
                true,
            )?;
            JobOut::Case(
                run.steady_state_error.to_degrees(),
                CaseSeries {
                    name: format!("{}/{name}_{}", model.dir(), sense.name()),
                    repetition: 0,
                    samples: run.samples,
                    beyond_fit_samples: run.beyond_fit_samples,
                },
            )
        }
        Job::Fuzzy(model, sense) => {
            let (trace, series) = fuzzy_adaptation(sc, plants.get(model, true), model, net, sense)?;
            JobOut::Fuzzy(
                trace,
                series
                    .into_iter()
                    .enumerate()
                    .map(|(i, (samples, beyond))| CaseSeries {
                        name: format!("{}/fuzzy_{}", model.dir(), sense.name()),
                        repetition: i + 1,
                        samples,
                        beyond_fit_samples: beyond,
                    })
                    .collect(),
            )
        }
        Job::Sweep(g, sense) => JobOut::Value(steady_error_deg(sc, plants, net, g, sense)?),
        Job::ZeroGain(sense) => JobOut::Value(zero_error_gain(sc, plants, net, sense)?),
        Job::Numerics => JobOut::Value(explicit_euler_max_sticking_dt(&sc.drive, friction)?),
    })
}

/// The fuzzy adaptation over `sc.repetitions` repetitions of the move in `sense` on `plant`.
fn fuzzy_adaptation(
    sc: &PaperScenario,
    plant: &dyn JointPlant,
    model: Model,
    net: &FrictionNet,
    sense: Sense,
) -> Result<(FuzzyTrace, Vec<RecordedRun>), PaperError> {
    let traj = sc.trajectory(sense);
    let move_sign = (traj.end - traj.start).signum();
    let mut gain = FuzzyGain::new(1.0);
    let mut trace = FuzzyTrace {
        gain: vec![gain.gain],
        error_deg: Vec::new(),
    };
    let mut series = Vec::new();
    for _ in 0..sc.repetitions {
        let run = run_move(
            plant,
            &traj,
            &sc.loop_config(model),
            Some(net),
            gain.gain,
            true,
        )?;
        let e = run.steady_state_error.to_degrees();
        trace.error_deg.push(e);
        trace.gain.push(gain.update(&sc.fuzzy, e, move_sign));
        series.push((run.samples, run.beyond_fit_samples));
    }
    Ok((trace, series))
}

fn steady_error_deg(
    sc: &PaperScenario,
    plants: &Plants,
    net: &FrictionNet,
    gain: f64,
    sense: Sense,
) -> Result<f64, PaperError> {
    let run = run_move(
        plants.get(Model::Rigid, true),
        &sc.trajectory(sense),
        &sc.loop_config(Model::Rigid),
        Some(net),
        gain,
        false,
    )?;
    Ok(run.steady_state_error.to_degrees())
}

/// Bisection for the fixed gain at which e_ss changes sign in `sense` (rigid, varied friction),
/// bracketed by the first sign change along the sweep. NaN when the sweep never crosses zero.
fn zero_error_gain(
    sc: &PaperScenario,
    plants: &Plants,
    net: &FrictionNet,
    sense: Sense,
) -> Result<f64, PaperError> {
    let mut prev: Option<(f64, f64)> = None;
    for &g in &sc.sweep_gains {
        let e = steady_error_deg(sc, plants, net, g, sense)?;
        if let Some((g0, e0)) = prev {
            if e0 == 0.0 {
                return Ok(g0);
            }
            if e0.signum() != e.signum() {
                let (mut lo, mut hi, mut elo) = (g0, g, e0);
                for _ in 0..30 {
                    let mid = 0.5 * (lo + hi);
                    let em = steady_error_deg(sc, plants, net, mid, sense)?;
                    if em.signum() == elo.signum() {
                        lo = mid;
                        elo = em;
                    } else {
                        hi = mid;
                    }
                    if hi - lo < 1e-5 {
                        break;
                    }
                }
                return Ok(0.5 * (lo + hi));
            }
        }
        prev = Some((g, e));
    }
    Ok(f64::NAN)
}

/// Whether the rigid joint under a constant 0.1 N·m (below f_s*) sticks with explicit Euler at `dt`:
/// the last 20 steps of 1 s all below θ̇_st.
pub fn explicit_euler_sticks(drive: &DriveParams, dt: f64) -> Result<bool, ParamError> {
    let mut plant = RigidJoint::new(*drive)?;
    plant.integrator = FrictionIntegrator::ExplicitEuler;
    let stick = plant.friction().stick_velocity();
    let mut s = plant.rest(0.0);
    let steps = (1.0 / dt).round() as usize;
    let mut ok = 0usize;
    for k in 0..steps {
        plant.step(&mut s, 0.1, 0.0, dt);
        if !s.rotor_velocity.is_finite() {
            return Ok(false);
        }
        if k + 20 >= steps && s.rotor_velocity.abs() < stick {
            ok += 1;
        }
    }
    Ok(ok == 20)
}

fn explicit_euler_max_sticking_dt(
    drive: &DriveParams,
    friction: &FrictionModel,
) -> Result<f64, PaperError> {
    let bound = 2.0 * drive.equivalent_inertia() / friction.limit_coefficient(Sense::Pos);
    let (mut lo, mut hi) = (bound / 20.0, bound * 20.0);
    if !explicit_euler_sticks(drive, lo)? {
        return Ok(f64::NAN);
    }
    for _ in 0..40 {
        let mid = (lo * hi).sqrt();
        if explicit_euler_sticks(drive, mid)? {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Ok(lo)
}
