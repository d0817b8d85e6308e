//! One repetition of the trajectory in one compensation mode: [`step`] from rest at home to the
//! end, with the metrics and the recorder observing each period.

use armsim_actuator::FrictionBranch;
use armsim_control::{BlowUp, CompensationMode};

use crate::engine::LinkEngine;
use crate::hold::{HoldMotion, HoldTrace};
use crate::model::ArmModel;
use crate::state::ArmState;
pub use crate::state::JointSample;
use crate::step::{sense_index, step, Gains};

/// What one repetition produced.
#[derive(Debug, Clone, PartialEq)]
pub struct Repetition {
    /// e_ss per joint per sense \[rad\] (`None` where the joint made no move in that sense).
    pub steady_state_error: Vec<[Option<f64>; 2]>,
    /// RMS of e over the repetition per joint \[rad\].
    pub rms_error: Vec<f64>,
    /// Max |e| per joint \[rad\].
    pub max_abs_error: Vec<f64>,
    /// Physics steps with the rotor beyond the friction fit's junction (the continued law), per joint.
    pub beyond_fit_steps: Vec<usize>,
    /// Recorded samples: (t, per joint), every `record_every` control instants.
    pub samples: Vec<(f64, Vec<JointSample>)>,
    /// Physics steps taken.
    pub physics_steps: usize,
    /// Per joint and sense, whether the joint was at rest over its e_ss window (see
    /// [`SETTLED_DRIFT_DEG`]); `None` where it made no move in that sense.
    pub settled: Vec<[Option<bool>; 2]>,
    /// Per joint and sense, the error's change over the window, last minus first sample \[rad\].
    pub window_drift: Vec<[Option<f64>; 2]>,
    /// Per joint and sense, whether the motor torque command was clamped in the window.
    pub window_saturated: Vec<[Option<bool>; 2]>,
    /// Per joint and sense: no window settled and one hunted (a limit cycle).
    pub window_hunting: Vec<[Option<bool>; 2]>,
    /// Per joint and sense: the widest swing of e among the hunting windows \[rad\] (0 where none
    /// hunted).
    pub window_swing: Vec<[Option<f64>; 2]>,
    /// Per joint and sense: the landing error \[rad\], e where the joint first came to rest after
    /// the motion (mean over the holds used for e_ss that have one; `None` where none came to rest).
    pub landing_error: Vec<[Option<f64>; 2]>,
    /// Per joint and sense: e where the reference stopped \[rad\] (mean over the holds used).
    pub motion_end_error: Vec<[Option<f64>; 2]>,
    /// Per joint and sense: the mean of e over the motions that led to the holds used \[rad\]:
    /// positive a lag behind the reference in a "+" move, negative a lead.
    pub motion_mean_error: Vec<[Option<f64>; 2]>,
    /// Per segment, the tracking during its motion (from its start to the start of its hold).
    pub segments: Vec<MotionMetrics>,
    /// Per segment and joint, the e_ss window at the end of its hold (`None` where the joint did
    /// not move in that segment).
    pub holds: Vec<Vec<Option<HoldWindow>>>,
    /// Per segment, how long its hold lasted \[s\] (its `hold`, more where it went on to settle).
    pub hold_time: Vec<f64>,
    /// Per segment, what ended its hold.
    pub hold_end: Vec<HoldEnd>,
    /// Simulated time of the repetition \[s\].
    pub duration: f64,
}

/// What ended a hold.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum HoldEnd {
    /// A fixed hold (no `hold_max`): it lasted `hold`.
    Fixed,
    /// Every joint that moved had settled over its window.
    Settled,
    /// Every joint that moved had settled or was hunting (a limit cycle, which waiting does not
    /// end), at least one hunting.
    Hunting,
    /// `hold_max` was reached with a joint still approaching.
    Ceiling,
}

/// The e_ss window at the end of one hold, for one joint.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HoldWindow {
    /// The sense in which the joint last moved before the hold.
    pub sense: armsim_actuator::Sense,
    /// Mean e over the window \[rad\].
    pub steady_state_error: f64,
    /// At rest over the window ([`SETTLED_DRIFT_DEG`]).
    pub settled: bool,
    /// e's change over the window, last minus first sample \[rad\].
    pub drift: f64,
    /// The motor torque command was clamped in the window.
    pub saturated: bool,
    /// What the joint did through the second half of the hold (the window's context).
    pub motion: Option<HoldMotion>,
    /// e at the first control instant after the motion's end with the rotor stuck (a stick branch
    /// below θ̇_st): where the move left the joint, before the hold closed what was left \[rad\].
    /// `None` where the rotor never stuck in the hold.
    pub landing_error: Option<f64>,
    /// e at the first control instant of the hold, where the reference stopped \[rad\].
    pub motion_end_error: Option<f64>,
    /// The mean of e over the segment's motion, before the hold \[rad\].
    pub motion_mean_error: Option<f64>,
}

impl HoldWindow {
    /// Not settled, and the sliding rotor kept reversing through the hold's second half: a limit
    /// cycle that a longer hold would not end ([`HoldMotion::hunting`]).
    pub fn hunting(&self) -> bool {
        !self.settled && self.motion.is_some_and(|m| m.hunting())
    }
}

/// The tracking of one segment's motion.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct MotionMetrics {
    /// Per joint RMS of e = q_ref − q during the motion \[rad\].
    pub rms_error: Vec<f64>,
    /// Per joint max |e| during the motion \[rad\].
    pub max_abs_error: Vec<f64>,
    /// RMS of the end effector's position error |FK(q_ref) − FK(q)| during the motion \[m\].
    pub end_effector_rms_error: f64,
    /// Max of the end effector's position error during the motion \[m\].
    pub end_effector_max_error: f64,
    /// Control instants in the motion.
    pub samples: usize,
}

/// A window counts as settled when the rotor stayed in a stick branch below the stick velocity
/// θ̇_st over the whole window, or the error drifted by less than this over the window \[deg\]:
/// 1e-3°, a fiftieth of the fuzzy dead band (0.05°).
pub const SETTLED_DRIFT_DEG: f64 = 1e-3;

/// One e_ss window of one joint in one sense.
#[derive(Debug, Clone, Copy, Default)]
struct Window {
    sum: f64,
    n: usize,
    first: f64,
    last: f64,
    all_stuck: bool,
    saturated: bool,
}

/// The tracking metrics of a repetition, accumulated period by period.
struct Metrics {
    /// `[segment][joint]`.
    windows: Vec<Vec<Window>>,
    /// `[segment][joint]`: the second half of each hold.
    traces: Vec<Vec<HoldTrace>>,
    /// `[segment][joint]`: e where the rotor first stuck after the motion's end.
    landing: Vec<Vec<Option<f64>>>,
    /// `[segment][joint]`: e at the motion's end.
    motion_end: Vec<Vec<Option<f64>>>,
    /// `[segment][joint]`: the sum of e over the segment's motion (the count is `motion[s].samples`).
    motion_sum: Vec<Vec<f64>>,
    sum_sq: Vec<f64>,
    max_abs: Vec<f64>,
    /// Per segment: sums of e² and the max |e| per joint, the end effector's, and the count.
    motion: Vec<MotionMetrics>,
    workspace: armsim_dynamics::Workspace,
    q: Vec<f64>,
    q_ref: Vec<f64>,
}

impl Metrics {
    fn new(model: &ArmModel) -> Self {
        let n = model.joints.len();
        Metrics {
            windows: vec![vec![Window::default(); n]; model.trajectory.segments.len()],
            traces: vec![vec![HoldTrace::default(); n]; model.trajectory.segments.len()],
            landing: vec![vec![None; n]; model.trajectory.segments.len()],
            motion_end: vec![vec![None; n]; model.trajectory.segments.len()],
            motion_sum: vec![vec![0.0; n]; model.trajectory.segments.len()],
            sum_sq: vec![0.0; n],
            max_abs: vec![0.0; n],
            motion: vec![
                MotionMetrics {
                    rms_error: vec![0.0; n],
                    max_abs_error: vec![0.0; n],
                    ..MotionMetrics::default()
                };
                model.trajectory.segments.len()
            ],
            workspace: model.multibody.workspace(),
            q: vec![0.0; n],
            q_ref: vec![0.0; n],
        }
    }

    /// During a segment's motion: the joints' errors and the end effector's.
    fn observe_motion(&mut self, model: &ArmModel, state: &ArmState) {
        let m = &mut self.motion[state.segment];
        for (j, x) in state.sample.iter().enumerate() {
            self.motion_sum[state.segment][j] += x.e;
            m.rms_error[j] += x.e * x.e;
            m.max_abs_error[j] = m.max_abs_error[j].max(x.e.abs());
            self.q[j] = x.q;
            self.q_ref[j] = x.q_ref;
        }
        let mb = &model.multibody;
        armsim_dynamics::forward_kinematics(mb, &mut self.workspace, &self.q);
        let p = armsim_dynamics::link_pose(mb, &self.workspace, model.end_effector).pos;
        armsim_dynamics::forward_kinematics(mb, &mut self.workspace, &self.q_ref);
        let p_ref = armsim_dynamics::link_pose(mb, &self.workspace, model.end_effector).pos;
        let d = (p_ref - p).norm();
        m.end_effector_rms_error += d * d;
        m.end_effector_max_error = m.end_effector_max_error.max(d);
        m.samples += 1;
    }

    /// The motion metrics with the sums turned into RMS values.
    fn motion_metrics(&self) -> Vec<MotionMetrics> {
        self.motion
            .iter()
            .map(|m| {
                let k = m.samples.max(1) as f64;
                MotionMetrics {
                    rms_error: m.rms_error.iter().map(|s| (s / k).sqrt()).collect(),
                    max_abs_error: m.max_abs_error.clone(),
                    end_effector_rms_error: (m.end_effector_rms_error / k).sqrt(),
                    end_effector_max_error: m.end_effector_max_error,
                    samples: m.samples,
                }
            })
            .collect()
    }

    /// Observes the period that started at trajectory time `t`: e_ss sums over the last
    /// `steady_state_window` of each segment's hold, in the sense of that segment's move; the hold's
    /// second half (and all of its extension, `extended`) for the hunting test.
    fn observe(&mut self, model: &ArmModel, state: &ArmState, t: f64, extended: bool) {
        let seg = &model.trajectory.segments[state.segment];
        if t >= seg.start && t < seg.motion_end {
            self.observe_motion(model, state);
        }
        let in_window = t >= seg.end - model.settings.steady_state_window - 1e-12;
        let in_late_hold = extended || t >= 0.5 * (seg.motion_end + seg.end) - 1e-12;
        for (j, x) in state.sample.iter().enumerate() {
            let e = x.e;
            let jt = &model.joints[j];
            let stuck = jt.is_drive()
                && matches!(
                    state.friction[j].branch,
                    FrictionBranch::Stick | FrictionBranch::FinalStick
                )
                && state.rotors[j].velocity.abs() < jt.friction.stick_velocity();
            if t >= seg.motion_end && seg.senses[j].is_some() {
                let end = &mut self.motion_end[state.segment][j];
                if end.is_none() {
                    *end = Some(e);
                }
                let landing = &mut self.landing[state.segment][j];
                if landing.is_none() && stuck {
                    *landing = Some(e);
                }
            }
            if in_late_hold && seg.senses[j].is_some() {
                self.traces[state.segment][j].observe(
                    e,
                    x.rotor_velocity,
                    model.joints[j].friction.stick_velocity(),
                    x.gain * x.estimated_friction,
                    x.friction,
                );
            }
            if in_window && seg.senses[j].is_some() {
                let w = &mut self.windows[state.segment][j];
                if w.n == 0 {
                    w.first = e;
                    w.all_stuck = true;
                }
                w.sum += e;
                w.n += 1;
                w.last = e;
                w.all_stuck &= stuck;
                w.saturated |= state.saturated[j];
            }
            self.sum_sq[j] += e * e;
            self.max_abs[j] = self.max_abs[j].max(e.abs());
        }
    }

    /// Whether segment `s`'s hold can end: every joint that moved has settled over its window or
    /// hunts (`Some(Settled)`, `Some(Hunting)`), or not yet (`None`).
    fn hold_status(&self, model: &ArmModel, s: usize) -> Option<HoldEnd> {
        let mut hunting = false;
        for ((w, trace), sense) in self.windows[s]
            .iter()
            .zip(&self.traces[s])
            .zip(&model.trajectory.segments[s].senses)
        {
            if sense.is_none() || w.n == 0 {
                continue;
            }
            if window_settled(w) {
                continue;
            }
            if trace.motion().is_some_and(|m| m.hunting()) {
                hunting = true;
                continue;
            }
            return None;
        }
        Some(if hunting {
            HoldEnd::Hunting
        } else {
            HoldEnd::Settled
        })
    }

    /// Segment `s`'s hold goes on: its windows start again.
    fn restart_windows(&mut self, s: usize) {
        self.windows[s].fill(Window::default());
    }

    /// Per segment and joint, the window at the end of its hold.
    fn holds(&self, model: &ArmModel) -> Vec<Vec<Option<HoldWindow>>> {
        self.windows
            .iter()
            .zip(&self.traces)
            .zip(&self.landing)
            .zip(&self.motion_end)
            .zip(self.motion_sum.iter().zip(&self.motion))
            .zip(&model.trajectory.segments)
            .map(
                |(((((row, traces), landing), motion_end), (sums, m)), seg)| {
                    row.iter()
                        .zip(traces)
                        .zip(landing)
                        .zip(motion_end)
                        .zip(sums)
                        .zip(&seg.senses)
                        .map(|(((((w, trace), landing), motion_end), sum), sense)| {
                            let sense = (*sense)?;
                            (w.n > 0).then(|| HoldWindow {
                                sense,
                                steady_state_error: w.sum / w.n as f64,
                                settled: window_settled(w),
                                drift: w.last - w.first,
                                saturated: w.saturated,
                                motion: trace.motion(),
                                landing_error: *landing,
                                motion_end_error: *motion_end,
                                motion_mean_error: (m.samples > 0).then(|| sum / m.samples as f64),
                            })
                        })
                        .collect()
                },
            )
            .collect()
    }
}

/// At rest over the window: stuck throughout, or drifting less than [`SETTLED_DRIFT_DEG`].
fn window_settled(w: &Window) -> bool {
    w.all_stuck || (w.last - w.first).abs().to_degrees() < SETTLED_DRIFT_DEG
}

/// Per joint and sense, the holds in that sense taken together: e_ss the mean over the settled
/// windows (over all of them, marked unsettled, where none settled); saturated if any window used
/// was; the drift of the last window used; the widest swing of the hunting windows. With one hold per sense (as in the small-move
/// experiment) it is that hold's window.
fn per_sense(holds: &[Vec<Option<HoldWindow>>], n: usize) -> SenseTables {
    let mean = |v: Vec<f64>| (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64);
    let mut motion_end = vec![[None; 2]; n];
    let mut motion_mean = vec![[None; 2]; n];
    let mut landing = vec![[None; 2]; n];
    let mut swing = vec![[None; 2]; n];
    let mut e = vec![[None; 2]; n];
    let mut settled = vec![[None; 2]; n];
    let mut drift = vec![[None; 2]; n];
    let mut saturated = vec![[None; 2]; n];
    let mut hunting = vec![[None; 2]; n];
    for j in 0..n {
        for si in 0..2 {
            let all: Vec<&HoldWindow> = holds
                .iter()
                .filter_map(|row| row[j].as_ref())
                .filter(|w| sense_index(w.sense) == si)
                .collect();
            if all.is_empty() {
                continue;
            }
            let good: Vec<&HoldWindow> = all.iter().copied().filter(|w| w.settled).collect();
            let used = if good.is_empty() { &all } else { &good };
            e[j][si] =
                Some(used.iter().map(|w| w.steady_state_error).sum::<f64>() / used.len() as f64);
            settled[j][si] = Some(!good.is_empty());
            drift[j][si] = used.last().map(|w| w.drift);
            saturated[j][si] = Some(used.iter().any(|w| w.saturated));
            hunting[j][si] = Some(good.is_empty() && all.iter().any(|w| w.hunting()));
            swing[j][si] = Some(
                all.iter()
                    .filter(|w| w.hunting())
                    .filter_map(|w| w.motion.map(|m| m.swing))
                    .fold(0.0, f64::max),
            );
            landing[j][si] = mean(used.iter().filter_map(|w| w.landing_error).collect());
            motion_end[j][si] = mean(used.iter().filter_map(|w| w.motion_end_error).collect());
            motion_mean[j][si] = mean(used.iter().filter_map(|w| w.motion_mean_error).collect());
        }
    }
    SenseTables {
        steady_state_error: e,
        settled,
        window_drift: drift,
        window_saturated: saturated,
        window_hunting: hunting,
        window_swing: swing,
        landing_error: landing,
        motion_end_error: motion_end,
        motion_mean_error: motion_mean,
    }
}

/// [`per_sense`]'s tables, per joint and sense, named as the [`Repetition`] fields they fill.
struct SenseTables {
    steady_state_error: Vec<[Option<f64>; 2]>,
    settled: Vec<[Option<bool>; 2]>,
    window_drift: Vec<[Option<f64>; 2]>,
    window_saturated: Vec<[Option<bool>; 2]>,
    window_hunting: Vec<[Option<bool>; 2]>,
    window_swing: Vec<[Option<f64>; 2]>,
    landing_error: Vec<[Option<f64>; 2]>,
    motion_end_error: Vec<[Option<f64>; 2]>,
    motion_mean_error: Vec<[Option<f64>; 2]>,
}

/// Where recorded samples go as a repetition runs: kept in memory, streamed to a file, or both.
pub trait SampleSink {
    /// One recorded control instant: its time \[s\] and every joint's values.
    fn record(&mut self, t: f64, row: &[JointSample]);

    /// Every control period `k` (starting at time `t` \[s\]), once its step is done, with the
    /// state after it, before [`SampleSink::record`] of that instant where it is recorded. A sink
    /// that traces a drive's loop ([`crate::trace::TraceSink`]) reads it; by default nothing.
    fn control_instant(&mut self, _k: usize, _t: f64, _model: &ArmModel, _state: &ArmState) {}
}

impl SampleSink for Vec<(f64, Vec<JointSample>)> {
    fn record(&mut self, t: f64, row: &[JointSample]) {
        self.push((t, row.to_vec()));
    }
}

/// Runs one repetition from rest at home. `gains[j][sense]` multiplies joint j's network output
/// during moves in that sense (nn_fuzzy); `record_every` > 0 keeps every that many samples in
/// [`Repetition::samples`].
pub fn run_repetition(
    model: &ArmModel,
    engine: &mut dyn LinkEngine,
    mode: CompensationMode,
    gains: &Gains,
    record_every: usize,
) -> Result<Repetition, BlowUp> {
    let mut samples = Vec::new();
    let mut rep = run_repetition_into(model, engine, mode, gains, record_every, &mut samples)?;
    rep.samples = samples;
    Ok(rep)
}

/// As [`run_repetition`], with every `record_every`-th sample handed to `sink` as it is made
/// (nothing is kept in [`Repetition::samples`]): memory stays flat in the repetition's length.
pub fn run_repetition_into(
    model: &ArmModel,
    engine: &mut dyn LinkEngine,
    mode: CompensationMode,
    gains: &Gains,
    record_every: usize,
    sink: &mut dyn SampleSink,
) -> Result<Repetition, BlowUp> {
    let mut state = ArmState::at_home(model, engine);
    let mut metrics = Metrics::new(model);
    let steps = model.control_steps();
    let period = model.settings.control_period;
    let segments = &model.trajectory.segments;
    let window = ((model.settings.steady_state_window / period).round() as usize).max(1);
    let end_period: Vec<usize> = segments
        .iter()
        .map(|s| (s.end / period).round() as usize)
        .collect();
    let mut hold_end = vec![HoldEnd::Fixed; segments.len()];
    let mut extension = vec![0usize; segments.len()];
    while state.period - state.hold_shift < steps {
        let k = state.period;
        let t = state.time(model);
        let tau = state.trajectory_time(model);
        step(model, &mut state, engine, mode, gains)?;
        sink.control_instant(k, t, model, &state);
        let s = state.segment;
        metrics.observe(model, &state, tau, extension[s] > 0);
        if record_every > 0 && k.is_multiple_of(record_every) {
            sink.record(t, &state.sample);
        }
        let seg = &segments[s];
        if seg.hold_extension > 0.0 && state.period - state.hold_shift == end_period[s] {
            match metrics.hold_status(model, s) {
                Some(end) => hold_end[s] = end,
                None if ((extension[s] + window) as f64 * period)
                    <= seg.hold_extension + 0.5 * period =>
                {
                    extension[s] += window;
                    state.hold_shift += window;
                    metrics.restart_windows(s);
                }
                None => hold_end[s] = HoldEnd::Ceiling,
            }
        }
    }
    let holds = metrics.holds(model);
    let SenseTables {
        steady_state_error,
        settled,
        window_drift,
        window_saturated,
        window_hunting,
        window_swing,
        landing_error,
        motion_end_error,
        motion_mean_error,
    } = per_sense(&holds, model.joints.len());
    let periods = state.period;
    Ok(Repetition {
        steady_state_error,
        settled,
        window_drift,
        window_saturated,
        window_hunting,
        window_swing,
        landing_error,
        motion_end_error,
        motion_mean_error,
        holds,
        hold_time: segments
            .iter()
            .zip(&extension)
            .map(|(seg, &x)| seg.end - seg.motion_end + x as f64 * period)
            .collect(),
        hold_end,
        duration: model.trajectory.total_time + state.hold_shift as f64 * period,
        segments: metrics.motion_metrics(),
        rms_error: metrics
            .sum_sq
            .iter()
            .map(|s| (s / periods as f64).sqrt())
            .collect(),
        max_abs_error: metrics.max_abs,
        beyond_fit_steps: state.beyond_fit_steps,
        samples: Vec::new(),
        physics_steps: periods * model.substeps(),
    })
}
