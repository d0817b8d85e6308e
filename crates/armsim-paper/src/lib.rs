//! The paper's single-joint reproduction (DESIGN §8): friction constants, the network, tracking
//! without and with compensation, +20% friction at g = 1, the fuzzy adaptation over repetitions, a
//! fixed-gain sweep with the zero-error gain, the elastic drive (K = 1e5) and the integrator check.
//!
//! [`run_paper`] computes everything in memory (independent cases in parallel with rayon, collected
//! in a fixed order, so the results do not depend on the thread count); [`crate::report`]
//! writes it out.

mod jobs;
pub mod report;
mod results;
mod scenario;

use std::sync::atomic::{AtomicBool, Ordering};

use armsim_actuator::{DriveParams, ElasticJoint, FrictionModel, ParamError, RigidJoint, Sense};
use armsim_control::{train_network, TrainedWeights};
use rayon::prelude::*;

pub use jobs::explicit_euler_sticks;
use jobs::*;
pub use results::*;
pub use scenario::PaperScenario;

/// Runs the whole reproduction. `progress(done, total, what)` is called after each finished job;
/// `cancel` stops it between jobs.
pub fn run_paper(
    scenario: &PaperScenario,
    seed: u64,
    cancel: &AtomicBool,
    progress: &(dyn Fn(usize, usize, &str) + Sync),
) -> Result<PaperOutput, PaperError> {
    scenario.drive.validate("drive.")?;
    let need = armsim_actuator::required_torque(0.0, scenario.drive.friction.scale);
    if scenario.drive.torque_limit < need {
        return Err(ParamError::new(
            "drive.torque_limit",
            scenario.drive.torque_limit,
            format!("at least {need:.3} N·m to move against the friction (the sizing rule)"),
        )
        .into());
    }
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
        &armsim_control::OperatingRange::paper(),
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

    let jobs = job_list(scenario);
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
    let outs = outs.into_iter().collect::<Result<Vec<_>, _>>()?.into_iter();

    let (results, series) = assemble(scenario, &friction, &weights, outs);
    Ok(PaperOutput {
        results,
        weights,
        pattern_sets,
        series,
    })
}

/// Every job of the reproduction, in the order their outputs are assembled.
fn job_list(scenario: &PaperScenario) -> Vec<Job> {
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

    jobs
}

/// `results.json` and the recorded series from the jobs' outputs, in [`job_list`]'s order.
fn assemble(
    scenario: &PaperScenario,
    friction: &FrictionModel,
    weights: &TrainedWeights,
    mut outs: impl Iterator<Item = JobOut>,
) -> (PaperResults, Vec<CaseSeries>) {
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
    (results, series)
}
