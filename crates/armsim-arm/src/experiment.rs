//! A whole experiment: every mode (in parallel), every repetition, the fuzzy adaptation between
//! repetitions, and the summary.

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use armsim_actuator::Sense;
use armsim_control::{Adaptation, BlowUp, CompensationMode, GuardedGain, WindowQuality};
use rayon::prelude::*;
use serde::Serialize;

use crate::engine::LinkEngine;
use crate::report::CsvSink;
use crate::run::{run_repetition, run_repetition_into, Repetition};
use crate::setup::ArmModel;
use crate::trace::TraceSink;

/// e_ss per repetition in each sense \[deg\] (`null` where the joint did not move that way).
#[derive(Debug, Clone, PartialEq, Serialize, Default)]
pub struct SenseSeries {
    /// Moves toward larger angles.
    pub pos: Vec<Option<f64>>,
    /// Moves toward smaller angles.
    pub neg: Vec<Option<f64>>,
}

/// Gains per sense: before each repetition and after the last.
#[derive(Debug, Clone, PartialEq, Serialize, Default)]
pub struct GainSeries {
    /// "+" sense.
    pub pos: Vec<f64>,
    /// "−" sense.
    pub neg: Vec<f64>,
}

/// Per repetition and sense, whether the e_ss window was settled (`null`: no move that way).
#[derive(Debug, Clone, PartialEq, Serialize, Default)]
pub struct SettledSeries {
    /// "+" sense.
    pub pos: Vec<Option<bool>>,
    /// "−" sense.
    pub neg: Vec<Option<bool>>,
}

/// Per repetition and sense, what the nn_fuzzy gain's update after it did.
#[derive(Debug, Clone, PartialEq, Serialize, Default)]
pub struct AdaptationSeries {
    /// "+" sense.
    pub pos: Vec<Adaptation>,
    /// "−" sense.
    pub neg: Vec<Adaptation>,
}

/// What a joint's reference asks of its drive, against its limits (rotor side).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct DriveDemand {
    /// Peak rotor speed n|q̇_ref| \[rad/s\].
    pub peak_rotor_speed: f64,
    /// The drive's rotor speed limit \[rad/s\].
    pub rotor_speed_limit: f64,
    /// Peak motor torque the reference needs (inertia, link dynamics, plant friction) \[N·m\].
    pub peak_motor_torque: f64,
    /// The drive's torque limit \[N·m\].
    pub torque_limit: f64,
    /// The bound on |T_m − g_j/n| (the network's torque range) \[N·m\].
    pub friction_envelope: f64,
}

/// One joint in `summary.json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct JointSummary {
    /// Joint name.
    pub name: String,
    /// An ideal joint (a position servo without a drive model): no drive, network or fuzzy gain;
    /// its errors are the servo's, outside the modes' comparison.
    pub ideal: bool,
    /// The experiment's friction variation on this joint (1 = nominal, 1.2 = +20%), on top of the
    /// actuator's friction.
    pub friction_variation: f64,
    /// The actuator's friction size factor (`friction_scale` in actuators.toml).
    pub friction_scale: f64,
    /// What the reference asks of the drive (peak rotor speed, peak motor torque) and its bounds
    /// (`null` for an ideal joint).
    pub drive: Option<DriveDemand>,
    /// How well the joint's network fits its training patterns (`null` if it was not trained).
    pub network: Option<crate::model::NetworkQuality>,
    /// e_ss per mode.
    pub e_ss_deg: BTreeMap<String, SenseSeries>,
    /// The nn_fuzzy gains per sense.
    pub gain: GainSeries,
    /// The model_fuzzy gains per sense (the ablation's "gain alone"; absent unless that mode ran).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub model_gain: Option<GainSeries>,
    /// Whether each e_ss window was settled, per mode.
    pub settled: BTreeMap<String, SettledSeries>,
    /// What each nn_fuzzy update did (guards: saturation, no improvement, bounds).
    pub adaptation: AdaptationSeries,
    /// RMS tracking error over the last repetition, per mode \[deg\].
    pub rms_error_deg: BTreeMap<String, f64>,
    /// RMS tracking error during the motions (every segment's, holds excluded) of the last
    /// repetition, per mode \[deg\].
    pub motion_rms_error_deg: BTreeMap<String, f64>,
    /// Max |e| over the last repetition, per mode \[deg\].
    pub max_abs_error_deg: BTreeMap<String, f64>,
    /// Per mode, the fraction of physics steps (all its repetitions) with the rotor beyond the
    /// friction fit's junction, where the continued law gives the friction.
    pub beyond_fit_fraction: BTreeMap<String, f64>,
}

/// One joint's tracking during one segment's motion, last repetition per mode \[deg\].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SegmentJoint {
    /// Joint name.
    pub name: String,
    /// RMS of e during the motion, per mode.
    pub rms_deg: BTreeMap<String, f64>,
    /// Max |e| during the motion, per mode.
    pub max_deg: BTreeMap<String, f64>,
    /// e_ss at the end of the segment's hold, per mode (absent where the joint did not move).
    pub e_ss_deg: BTreeMap<String, f64>,
    /// Whether that window had settled, per mode.
    pub settled: BTreeMap<String, bool>,
    /// Per mode, whether the unsettled window was a limit cycle: the sliding rotor reversed at
    /// least twice in the hold's second half ([`crate::hold::HUNTING_REVERSALS`]).
    pub hunting: BTreeMap<String, bool>,
    /// Per mode, half the peak-to-peak of e over the hold's second half.
    pub hold_swing_deg: BTreeMap<String, f64>,
    /// Per mode, the mean over the hold's second half, while the rotor slid, of
    /// sign(θ̇_r)·(g·T̂_at − T_at) \[N·m\]: positive where the compensation exceeded the friction
    /// (absent where the rotor never slid).
    pub compensation_surplus_nm: BTreeMap<String, f64>,
}

/// One segment in `summary.json`: its timing and the tracking during its motion (last repetition
/// of each mode).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SegmentSummary {
    /// `targets`, `waypoints`, `cartesian` or `file`.
    pub kind: crate::spec::SegmentKind,
    /// Start of the motion \[s\] into the repetition (on the trajectory's clock, which a hold that
    /// goes on to settle delays).
    pub start_s: f64,
    /// Start of the hold \[s\].
    pub motion_end_s: f64,
    /// Nominal end of the hold \[s\].
    pub end_s: f64,
    /// Per mode, the hold's length at the last repetition \[s\] (more than `end_s − motion_end_s`
    /// where it went on to settle, up to `hold_max`).
    pub hold_s: BTreeMap<String, f64>,
    /// Per mode, what ended the hold at the last repetition: `fixed`, `settled`, `hunting` or
    /// `ceiling`.
    pub hold_end: BTreeMap<String, crate::run::HoldEnd>,
    /// RMS of the end effector's position error |FK(q_ref) − FK(q)| during the motion, per mode \[mm\].
    pub end_effector_rms_mm: BTreeMap<String, f64>,
    /// Max of it, per mode \[mm\].
    pub end_effector_max_mm: BTreeMap<String, f64>,
    /// Per joint.
    pub joints: Vec<SegmentJoint>,
}

/// `summary.json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// Robot name.
    pub robot: String,
    /// Engine.
    pub engine: crate::engine::EngineKind,
    /// Physics step \[s\].
    pub dt: f64,
    /// Control period \[s\].
    pub control_period: f64,
    /// Modes run.
    pub modes: Vec<CompensationMode>,
    /// Per joint.
    pub joints: Vec<JointSummary>,
    /// The end effector of the tracking metrics (a link name).
    pub end_effector: String,
    /// Per segment, the tracking during its motion.
    pub segments: Vec<SegmentSummary>,
    /// Simulated time, all modes and repetitions \[s\].
    pub sim_time_s: f64,
    /// Wall time of the whole run \[s\]: setup, training, the repetitions and the side studies
    /// (not part of the determinism guarantee).
    pub wall_time_s: f64,
    /// Wall time of the repetitions alone \[s\] (not part of the determinism guarantee).
    pub loop_wall_time_s: f64,
    /// sim_time / loop_wall_time: the simulation's own speed.
    pub real_time_factor: f64,
    /// False when interrupted before every repetition finished.
    pub complete: bool,
    /// What preparing the run warned of (the URDF loader's warnings first, then a torsion mode the
    /// step does not resolve, an undersized drive allowed, an override), each as printed; absent
    /// where there was none.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub warnings: Vec<String>,
}

/// Builds a fresh engine at the arm's home pose.
pub type EngineFactory = dyn Fn(&ArmModel) -> Box<dyn LinkEngine> + Sync;

/// The runs of one mode.
#[derive(Debug, Clone)]
pub struct ModeRuns {
    /// The mode.
    pub mode: CompensationMode,
    /// Finished repetitions.
    pub repetitions: Vec<Repetition>,
    /// nn_fuzzy gains [joint][sense] before each repetition and after the last.
    pub gains: Vec<Vec<[f64; 2]>>,
    /// nn_fuzzy: what each update did [repetition][joint][sense].
    pub adaptation: Vec<Vec<[Adaptation; 2]>>,
    /// The CSVs were streamed to files during the run ([`run_experiment_to`]); only the last
    /// repetition keeps samples, for the plots.
    pub csv_streamed: bool,
}

/// Runs every mode of `arm.spec`, keeping every repetition's samples in memory. `make_engine`
/// builds a fresh engine at home for each repetition; `progress()` is called after each
/// repetition; `cancel` stops between repetitions.
pub fn run_experiment(
    arm: &ArmModel,
    make_engine: &EngineFactory,
    cancel: &AtomicBool,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Vec<ModeRuns>, BlowUp> {
    run_experiment_to(arm, make_engine, cancel, progress, None).map_err(|e| match e {
        ExperimentError::BlowUp(b) => b,
        ExperimentError::Output(_) => unreachable!("nothing is written without a csv folder"),
    })
}

/// Why a streamed experiment stopped.
#[derive(Debug, thiserror::Error)]
// Not `#[non_exhaustive]`: a run ends in one of these two ways, and callers (a sweep point) tell
// them apart exhaustively: a blow-up is a result, an output error is not.
pub enum ExperimentError {
    /// The simulation blew up.
    #[error(transparent)]
    BlowUp(#[from] BlowUp),
    /// A CSV could not be written.
    #[error(transparent)]
    Output(#[from] armsim_output::OutputError),
}

/// As [`run_experiment`]; with `csv_dir`, each repetition's samples are streamed to
/// `csv_dir/<mode>/repNN.csv` as they are made and only the last repetition keeps samples (at
/// most [`crate::report::PLOT_SAMPLES`], for the plots), so memory stays flat in the run's
/// length. Without csv or plots nothing is recorded at all.
pub fn run_experiment_to(
    arm: &ArmModel,
    make_engine: &EngineFactory,
    cancel: &AtomicBool,
    progress: &(dyn Fn(usize, usize) + Sync),
    csv_dir: Option<&std::path::Path>,
) -> Result<Vec<ModeRuns>, ExperimentError> {
    let spec = &arm.spec;
    let n = arm.joints.len();
    let total = spec.modes.len() * spec.repetitions;
    let done = AtomicUsize::new(0);
    let table = spec.fuzzy_table();
    // The joint whose compensator is traced (nn_fuzzy, with the CSVs).
    let traced = spec
        .outputs
        .compensator_trace
        .as_ref()
        .and_then(|name| arm.joints.iter().position(|jt| jt.name == *name))
        .filter(|_| csv_dir.is_some());
    spec.modes
        .par_iter()
        .map(|&mode| {
            let guard = GuardedGain::with_rule(1.0, spec.fuzzy_rule, spec.fuzzy_hunting_step);
            let mut guards = vec![[guard; 2]; n];
            let mut gains = vec![vec![[1.0f64; 2]; n]];
            let mut adaptation = Vec::new();
            let mut reps: Vec<Repetition> = Vec::new();
            let mut updates: Vec<String> = Vec::new();
            let traced = traced.filter(|_| mode == CompensationMode::NnFuzzy);
            for _ in 0..spec.repetitions {
                if cancel.load(Ordering::Relaxed) {
                    break;
                }
                let current = gains.last().expect("initial gains").clone();
                let mut engine = make_engine(arm);
                // Nothing is recorded when no output reads the samples.
                let every = if spec.outputs.csv || spec.outputs.plots {
                    spec.outputs.csv_every.max(1)
                } else {
                    0
                };
                let rep = match csv_dir.filter(|_| every > 0) {
                    None => run_repetition(arm, engine.as_mut(), mode, &current, every)?,
                    Some(dir) => {
                        let rep = run_streamed(
                            arm,
                            engine.as_mut(),
                            mode,
                            &current,
                            every,
                            dir,
                            reps.len() + 1,
                            traced,
                        )?;
                        // Only the last repetition's samples are plotted.
                        if let Some(previous) = reps.last_mut() {
                            previous.samples = Vec::new();
                        }
                        rep
                    }
                };
                let mut next = current.clone();
                if mode.adapts_gain() {
                    let mut status = vec![[Adaptation::Initial; 2]; n];
                    // An ideal joint has no network: its gains stay at 1.
                    for j in (0..n).filter(|&j| arm.joints[j].is_drive()) {
                        for (si, sense) in [Sense::Pos, Sense::Neg].into_iter().enumerate() {
                            if let Some(e_ss) = rep.steady_state_error[j][si] {
                                let (e, window) = evidence(arm, &rep, j, si, sense, e_ss);
                                next[j][si] = guards[j][si].update(
                                    &table,
                                    e.to_degrees(),
                                    sense.signum(),
                                    window,
                                );
                                status[j][si] = guards[j][si].status;
                                if traced == Some(j) {
                                    updates.push(update_row(
                                        reps.len() + 1,
                                        sense.signum(),
                                        e.to_degrees(),
                                        &window,
                                        next[j][si],
                                        status[j][si],
                                    ));
                                }
                            }
                        }
                    }
                    adaptation.push(status);
                }
                gains.push(next);
                reps.push(rep);
                progress(done.fetch_add(1, Ordering::Relaxed) + 1, total);
            }
            if let (Some(dir), Some(_)) = (csv_dir, traced) {
                crate::trace::write_updates(dir, updates)?;
            }
            Ok(ModeRuns {
                mode,
                repetitions: reps,
                gains,
                adaptation,
                csv_streamed: csv_dir.is_some(),
            })
        })
        .collect()
}

/// What the fuzzy gain of joint `j` in sense `si` learns from after `rep`: the error \[rad\] and
/// the window's quality.
///
/// Under a hold floor the hold closes whatever the move left, so e_ss says little of the
/// compensation in motion: where the moves reach past the fit's junction (real speed) the gain
/// learns from the mean lag or lead over the move; anywhere from an overshoot (where the
/// reference stopped, or the rotor first stuck after). Inside the fit the moves end in the
/// stick-slip band, where the rest bound, not the gain, sets the compensation.
fn evidence(
    arm: &ArmModel,
    rep: &Repetition,
    j: usize,
    si: usize,
    sense: Sense,
    e_ss: f64,
) -> (f64, WindowQuality) {
    let floored = arm.joints[j].bounds.rest.is_some_and(|r| r.floor > 0.0);
    let band = arm.spec.fuzzy_dead_band_deg;
    let signed = |x: f64| x.to_degrees() * sense.signum();
    let lead = [rep.landing_error[j][si], rep.motion_end_error[j][si]]
        .into_iter()
        .flatten()
        .min_by(|a, b| signed(*a).total_cmp(&signed(*b)));
    let motion = rep.motion_mean_error[j][si]
        .filter(|_| arm.joints[j].operating_range.velocity_knee.is_some());
    let e = match (motion, lead) {
        (Some(x), _) if floored && signed(x).abs() > band => x,
        (_, Some(x)) if floored && signed(x) < -band => x,
        _ => e_ss,
    };
    let window = WindowQuality {
        saturated: rep.window_saturated[j][si].unwrap_or(false),
        settled: rep.settled[j][si].unwrap_or(true),
        hunting: rep.window_hunting[j][si].unwrap_or(false),
        swing_deg: rep.window_swing[j][si].unwrap_or(0.0).to_degrees(),
    };
    (e, window)
}

/// One repetition streamed to `dir/<mode>/repNN.csv` (and, for the `traced` joint, its
/// compensator to `dir/trace/repNN.csv`); its samples are those kept for the plots.
#[allow(clippy::too_many_arguments)] // the repetition's inputs, as run_repetition_into takes them
fn run_streamed(
    arm: &ArmModel,
    engine: &mut dyn LinkEngine,
    mode: CompensationMode,
    gains: &crate::step::Gains,
    every: usize,
    dir: &std::path::Path,
    number: usize,
    traced: Option<usize>,
) -> Result<Repetition, ExperimentError> {
    let name = format!("rep{number:02}.csv");
    let path = dir.join(mode.name()).join(&name);
    let expected = arm.max_control_steps().div_ceil(every);
    let mut sink = CsvSink::create(arm, &path, expected, arm.spec.outputs.plots)?;
    let mut rep = match traced {
        None => run_repetition_into(arm, engine, mode, gains, every, &mut sink)?,
        Some(j) => {
            let mut trace = TraceSink::create(&dir.join("trace").join(&name), j, &mut sink)?;
            let rep = run_repetition_into(arm, engine, mode, gains, every, &mut trace)?;
            trace.finish()?;
            rep
        }
    };
    rep.samples = sink.finish()?;
    Ok(rep)
}

/// One row of `csv/trace/updates.csv` ([`crate::trace`]).
fn update_row(
    rep: usize,
    sense: f64,
    error_deg: f64,
    window: &WindowQuality,
    gain: f64,
    status: Adaptation,
) -> String {
    let status = serde_json::to_value(status)
        .ok()
        .and_then(|v| v.as_str().map(str::to_string))
        .unwrap_or_default();
    format!(
        "{rep},{sense},{error_deg:e},{sense:e},{},{},{},{:e},{gain:e},{status}",
        u8::from(window.saturated),
        u8::from(window.settled),
        u8::from(window.hunting),
        window.swing_deg,
    )
}

/// The summary of finished runs; `loop_wall_time_s` is the wall time of the repetitions, which
/// also fills `wall_time_s` (the caller sets that to the whole run's time where it differs).
pub fn summarize(arm: &ArmModel, runs: &[ModeRuns], loop_wall_time_s: f64) -> Summary {
    let wall_time_s = loop_wall_time_s;
    let spec = &arm.spec;
    let complete = runs.iter().all(|r| r.repetitions.len() == spec.repetitions);
    let mut joints = Vec::new();
    for (j, jt) in arm.joints.iter().enumerate() {
        let mut e_ss = BTreeMap::new();
        let mut rms = BTreeMap::new();
        let mut motion_rms = BTreeMap::new();
        let mut max = BTreeMap::new();
        let mut gain = GainSeries::default();
        let mut model_gain = None;
        let mut settled = BTreeMap::new();
        let mut adaptation = AdaptationSeries::default();
        let mut beyond = BTreeMap::new();
        for r in runs {
            let name = r.mode.name().to_string();
            let series = SenseSeries {
                pos: r
                    .repetitions
                    .iter()
                    .map(|x| x.steady_state_error[j][0].map(f64::to_degrees))
                    .collect(),
                neg: r
                    .repetitions
                    .iter()
                    .map(|x| x.steady_state_error[j][1].map(f64::to_degrees))
                    .collect(),
            };
            e_ss.insert(name.clone(), series);
            settled.insert(
                name.clone(),
                SettledSeries {
                    pos: r.repetitions.iter().map(|x| x.settled[j][0]).collect(),
                    neg: r.repetitions.iter().map(|x| x.settled[j][1]).collect(),
                },
            );
            if let Some(last) = r.repetitions.last() {
                let (sum, count) = last.segments.iter().fold((0.0, 0usize), |(s, c), m| {
                    (s + m.rms_error[j].powi(2) * m.samples as f64, c + m.samples)
                });
                if count > 0 {
                    motion_rms.insert(name.clone(), (sum / count as f64).sqrt().to_degrees());
                }
                rms.insert(name.clone(), last.rms_error[j].to_degrees());
                max.insert(name.clone(), last.max_abs_error[j].to_degrees());
            }
            let steps: usize = r.repetitions.iter().map(|x| x.physics_steps).sum();
            let out: usize = r.repetitions.iter().map(|x| x.beyond_fit_steps[j]).sum();
            if steps > 0 {
                beyond.insert(name.clone(), out as f64 / steps as f64);
            }
            if r.mode == CompensationMode::ModelFuzzy {
                let kept = r.repetitions.len() + 1;
                model_gain = Some(GainSeries {
                    pos: r.gains.iter().take(kept).map(|g| g[j][0]).collect(),
                    neg: r.gains.iter().take(kept).map(|g| g[j][1]).collect(),
                });
            }
            if r.mode == CompensationMode::NnFuzzy {
                let kept = r.repetitions.len() + 1;
                gain.pos = r.gains.iter().take(kept).map(|g| g[j][0]).collect();
                gain.neg = r.gains.iter().take(kept).map(|g| g[j][1]).collect();
                adaptation.pos = r.adaptation.iter().map(|a| a[j][0]).collect();
                adaptation.neg = r.adaptation.iter().map(|a| a[j][1]).collect();
            }
        }
        joints.push(JointSummary {
            name: jt.name.clone(),
            ideal: jt.is_ideal(),
            friction_variation: jt.friction_variation,
            friction_scale: jt.friction_scale,
            drive: jt.is_drive().then(|| DriveDemand {
                peak_rotor_speed: arm.needs.peak_rotor_speed[j],
                rotor_speed_limit: jt.rotor_speed_limit(),
                peak_motor_torque: arm.needs.motor_torque[j].0,
                torque_limit: jt.bounds.torque_limit,
                friction_envelope: jt.bounds.friction_envelope,
            }),
            network: jt.network_quality.clone(),
            e_ss_deg: e_ss,
            gain,
            model_gain,
            settled,
            adaptation,
            rms_error_deg: rms,
            motion_rms_error_deg: motion_rms,
            max_abs_error_deg: max,
            beyond_fit_fraction: beyond,
        });
    }
    // Nominal repetitions, plus what holds that went on to settle added.
    let reps = runs.iter().map(|r| r.repetitions.len()).sum::<usize>();
    let sim_time = reps as f64 * arm.total_time()
        + runs
            .iter()
            .flat_map(|r| &r.repetitions)
            .map(|x| x.duration - arm.total_time())
            .sum::<f64>();
    Summary {
        robot: arm.model.name.clone(),
        engine: spec.engine,
        dt: spec.physics_dt,
        control_period: spec.control_period,
        modes: spec.modes.clone(),
        joints,
        end_effector: arm.model.links[arm.end_effector].name.clone(),
        segments: segment_summaries(arm, runs),
        sim_time_s: sim_time,
        wall_time_s,
        loop_wall_time_s,
        real_time_factor: if loop_wall_time_s > 0.0 {
            sim_time / loop_wall_time_s
        } else {
            0.0
        },
        complete,
        warnings: arm.warnings.clone(),
    }
}

/// Per segment, the last repetition's tracking during the motion in each mode.
fn segment_summaries(arm: &ArmModel, runs: &[ModeRuns]) -> Vec<SegmentSummary> {
    arm.trajectory
        .segments
        .iter()
        .enumerate()
        .map(|(k, seg)| {
            let mut ee_rms = BTreeMap::new();
            let (mut hold_s, mut hold_end) = (BTreeMap::new(), BTreeMap::new());
            let mut ee_max = BTreeMap::new();
            let mut joints: Vec<SegmentJoint> = arm
                .joints
                .iter()
                .map(|jt| SegmentJoint {
                    name: jt.name.clone(),
                    rms_deg: BTreeMap::new(),
                    max_deg: BTreeMap::new(),
                    e_ss_deg: BTreeMap::new(),
                    settled: BTreeMap::new(),
                    hunting: BTreeMap::new(),
                    hold_swing_deg: BTreeMap::new(),
                    compensation_surplus_nm: BTreeMap::new(),
                })
                .collect();
            for r in runs {
                let Some(last) = r.repetitions.last() else {
                    continue;
                };
                if let (Some(&h), Some(&end)) = (last.hold_time.get(k), last.hold_end.get(k)) {
                    hold_s.insert(r.mode.name().to_string(), h);
                    hold_end.insert(r.mode.name().to_string(), end);
                }
                if let Some(row) = last.holds.get(k) {
                    for (sj, w) in joints.iter_mut().zip(row) {
                        if let Some(w) = w {
                            let name = r.mode.name().to_string();
                            sj.e_ss_deg
                                .insert(name.clone(), w.steady_state_error.to_degrees());
                            sj.settled.insert(name.clone(), w.settled);
                            sj.hunting.insert(name.clone(), w.hunting());
                            if let Some(m) = w.motion {
                                sj.hold_swing_deg.insert(name.clone(), m.swing.to_degrees());
                                if let Some(x) = m.compensation_surplus {
                                    sj.compensation_surplus_nm.insert(name, x);
                                }
                            }
                        }
                    }
                }
                let Some(m) = last.segments.get(k) else {
                    continue;
                };
                if m.samples == 0 {
                    continue;
                }
                let name = r.mode.name().to_string();
                ee_rms.insert(name.clone(), 1e3 * m.end_effector_rms_error);
                ee_max.insert(name.clone(), 1e3 * m.end_effector_max_error);
                for (j, sj) in joints.iter_mut().enumerate() {
                    sj.rms_deg.insert(name.clone(), m.rms_error[j].to_degrees());
                    sj.max_deg
                        .insert(name.clone(), m.max_abs_error[j].to_degrees());
                }
            }
            SegmentSummary {
                kind: seg.kind,
                start_s: seg.start,
                motion_end_s: seg.motion_end,
                end_s: seg.end,
                hold_s,
                hold_end,
                end_effector_rms_mm: ee_rms,
                end_effector_max_mm: ee_max,
                joints,
            }
        })
        .collect()
}
