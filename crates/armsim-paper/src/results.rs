//! What the reproduction computes: `results.json`'s schema, the recorded series, the errors.

use armsim_actuator::ParamError;
use armsim_control::{BlowUp, LoopSample, PatternSet, TrainedWeights};
use serde::Serialize;
use thiserror::Error;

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
#[non_exhaustive]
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
