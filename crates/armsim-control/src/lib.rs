//! # armsim-control
//!
//! The controller side of one harmonic-drive joint: minimum-jerk trajectories, PD on the link angle,
//! the paper's 2-4-1 friction network (tanh hidden layer, linear output, backpropagation with
//! momentum), the training-pattern generator, the fuzzy gain (Tables I-II) and the compensation law
//! `T_m(k+1) = sat(T_c(k) + g·NN(T_in(k), θ̇_r(k)))` (Eq. 12), with the single-joint closed loop.
//! The network's forward pass and Eq. 12 are armsim-compensator's (no_std, what a drive's firmware
//! links), re-exported here; this crate trains the network and runs the loops around the law.
//!
//! It is **not** a multibody simulator and does no file output beyond (de)serialising weights.

mod closed_loop;
mod compensation;
mod fuzzy;
mod fuzzy_guard;
mod network;
mod path;
mod patterns;
mod pd;
mod rng;
mod training;
mod trajectory;
mod weights;

pub use closed_loop::{run_move, BlowUp, LoopConfig, LoopSample, MoveRun};
pub use compensation::{
    command, CompensationMode, Compensator, FrictionEstimator, JointCommand, JointReading,
    NetworkInput, ReferencePhase, RestBound, TorqueBounds,
};
pub use fuzzy::{FuzzyGain, FuzzyTable};
pub use fuzzy_guard::{Adaptation, FuzzyRule, GuardedGain, WindowQuality, GAIN_BOUNDS};
pub use network::{
    accuracy, band_accuracy, torque_gate, train, Accuracy, BandAccuracy, FrictionNet, NetScaling,
    NetShape, Pattern, TrainConfig, HIDDEN, MAX_HIDDEN,
};
pub use path::{CubicSpline, JointPath, SampledPath};
pub use patterns::{
    all_patterns, generate_patterns, OperatingRange, PatternProtocol, PatternSet,
    FAST_MOVE_DURATION, MAX_PATTERN_SAMPLES, SETTLING_OVER_WEIGHT, WIDE_RANGE_HIDDEN,
};
pub use pd::PdGains;
pub use rng::SplitMix64;
pub use training::train_network;
pub use trajectory::{MinimumJerkMove, Reference};
pub use weights::{TrainedWeights, WeightsError, NETWORK_CODE_VERSION, WEIGHTS_FORMAT};
