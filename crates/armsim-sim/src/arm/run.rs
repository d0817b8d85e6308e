//! One repetition of the trajectory in one compensation mode: [`step`] from rest at home to the
//! end, with the metrics and the recorder observing each period.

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
}

/// The tracking metrics of a repetition, accumulated period by period.
struct Metrics {
    window_sum: Vec<[f64; 2]>,
    window_n: Vec<[usize; 2]>,
    sum_sq: Vec<f64>,
    max_abs: Vec<f64>,
}

impl Metrics {
    fn new(n: usize) -> Self {
        Metrics {
            window_sum: vec![[0.0; 2]; n],
            window_n: vec![[0; 2]; n],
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
                    self.window_sum[j][sense_index(s)] += e;
                    self.window_n[j][sense_index(s)] += 1;
                }
            }
            self.sum_sq[j] += e * e;
            self.max_abs[j] = self.max_abs[j].max(e.abs());
        }
    }

    fn steady_state_error(&self) -> Vec<[Option<f64>; 2]> {
        self.window_sum
            .iter()
            .zip(&self.window_n)
            .map(|(sum, n)| {
                let f = |s: usize| (n[s] > 0).then(|| sum[s] / n[s] as f64);
                [f(0), f(1)]
            })
            .collect()
    }
}

/// Runs one repetition from rest at home. `gains[j][sense]` multiplies joint j's network output
/// during moves in that sense (nn_fuzzy); `record_every` > 0 keeps every that many samples.
pub fn run_repetition(
    model: &ArmModel,
    engine: &mut dyn LinkEngine,
    mode: CompensationMode,
    gains: &Gains,
    record_every: usize,
) -> Result<Repetition, BlowUp> {
    let n = model.joints.len();
    let mut state = ArmState::at_home(model, engine);
    let mut metrics = Metrics::new(n);
    let mut samples = Vec::new();
    let steps = model.control_steps();
    for k in 0..steps {
        let t = state.time(model);
        step(model, &mut state, engine, mode, gains)?;
        metrics.observe(model, &state, t);
        if record_every > 0 && k % record_every == 0 {
            samples.push((t, state.sample.clone()));
        }
    }
    Ok(Repetition {
        steady_state_error: metrics.steady_state_error(),
        rms_error: metrics
            .sum_sq
            .iter()
            .map(|s| (s / steps as f64).sqrt())
            .collect(),
        max_abs_error: metrics.max_abs,
        envelope_violations: state.beyond_fit_steps,
        samples,
        physics_steps: steps * model.substeps(),
    })
}
