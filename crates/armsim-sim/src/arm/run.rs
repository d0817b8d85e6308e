//! One repetition of the trajectory in one compensation mode: [`step`] from rest at home to the
//! end, with the metrics and the recorder observing each period.

use armsim_actuator::FrictionBranch;
use armsim_control::{BlowUp, CompensationMode};

use crate::arm::model::ArmModel;
use crate::arm::state::ArmState;
pub use crate::arm::state::JointSample;
use crate::arm::step::{sense_index, step, Gains};
use crate::engine::LinkEngine;

/// What one repetition produced.
#[derive(Debug, Clone, PartialEq)]
pub struct Repetition {
    /// e_ss per joint per sense \[rad\] (`None` where the joint made no move in that sense).
    pub steady_state_error: Vec<[Option<f64>; 2]>,
    /// RMS of e over the repetition per joint \[rad\].
    pub rms_error: Vec<f64>,
    /// Max |e| per joint \[rad\].
    pub max_abs_error: Vec<f64>,
    /// Physics steps with the rotor beyond the friction fit, per joint.
    pub envelope_violations: Vec<usize>,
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
    windows: Vec<[Window; 2]>,
    sum_sq: Vec<f64>,
    max_abs: Vec<f64>,
}

impl Metrics {
    fn new(n: usize) -> Self {
        Metrics {
            windows: vec![[Window::default(); 2]; n],
            sum_sq: vec![0.0; n],
            max_abs: vec![0.0; n],
        }
    }

    /// Observes the period that started at `t`: e_ss sums over the last `steady_state_window` of
    /// each segment's hold, in the sense of that segment's move.
    fn observe(&mut self, model: &ArmModel, state: &ArmState, t: f64) {
        let seg = &model.trajectory.segments[state.segment];
        let in_window = t >= seg.end - model.settings.steady_state_window - 1e-12;
        for (j, x) in state.sample.iter().enumerate() {
            let e = x.e;
            if in_window {
                if let Some(s) = seg.senses[j] {
                    let w = &mut self.windows[j][sense_index(s)];
                    let jt = &model.joints[j];
                    let stuck = matches!(
                        state.friction[j].branch,
                        FrictionBranch::Stick | FrictionBranch::FinalStick
                    ) && state.rotors[j].velocity.abs() < jt.friction.stick_velocity();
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
            }
            self.sum_sq[j] += e * e;
            self.max_abs[j] = self.max_abs[j].max(e.abs());
        }
    }

    /// Per joint and sense, `f` of the window, `None` where there was none.
    fn per_window<T>(&self, f: impl Fn(&Window) -> T) -> Vec<[Option<T>; 2]> {
        self.windows
            .iter()
            .map(|w| {
                [
                    (w[0].n > 0).then(|| f(&w[0])),
                    (w[1].n > 0).then(|| f(&w[1])),
                ]
            })
            .collect()
    }
}

/// Where recorded samples go as a repetition runs: kept in memory, streamed to a file, or both.
pub trait SampleSink {
    /// One recorded control instant: its time \[s\] and every joint's values.
    fn record(&mut self, t: f64, row: &[JointSample]);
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
    let n = model.joints.len();
    let mut state = ArmState::at_home(model, engine);
    let mut metrics = Metrics::new(n);
    let steps = model.control_steps();
    for k in 0..steps {
        let t = state.time(model);
        step(model, &mut state, engine, mode, gains)?;
        metrics.observe(model, &state, t);
        if record_every > 0 && k % record_every == 0 {
            sink.record(t, &state.sample);
        }
    }
    Ok(Repetition {
        steady_state_error: metrics.per_window(|w| w.sum / w.n as f64),
        settled: metrics.per_window(|w| {
            w.all_stuck || (w.last - w.first).abs().to_degrees() < SETTLED_DRIFT_DEG
        }),
        window_drift: metrics.per_window(|w| w.last - w.first),
        window_saturated: metrics.per_window(|w| w.saturated),
        rms_error: metrics
            .sum_sq
            .iter()
            .map(|s| (s / steps as f64).sqrt())
            .collect(),
        max_abs_error: metrics.max_abs,
        envelope_violations: state.beyond_fit_steps,
        samples: Vec::new(),
        physics_steps: steps * model.substeps(),
    })
}
