//! # armsim-control
//!
//! The controller side of one harmonic-drive joint: minimum-jerk trajectories, PD on the link angle,
//! the paper's 2-4-1 friction network (tanh hidden layer, linear output, backpropagation with
//! momentum), the training-pattern generator, the fuzzy gain (Tables I-II) and the compensation law
//! `T_m(k+1) = sat(T_c(k) + g·NN(T_in(k), θ̇_r(k)))` (Eq. 12), with the single-joint closed loop.
//! The network's forward pass, Eq. 12 and the fuzzy gain are armsim-compensator's (no_std, what a
//! drive's firmware links), re-exported here; this crate trains the network and runs the loops around the law.
//!
//! It is **not** a multibody simulator and does no file output beyond (de)serialising weights.

mod closed_loop;
mod compensation;
mod network;
mod path;
mod patterns;
mod pd;
mod rng;
mod training;
mod trajectory;
mod weights;

pub use armsim_compensator::{Adaptation, FuzzyRule, GAIN_BOUNDS};
pub use closed_loop::{run_move, BlowUp, LoopConfig, LoopSample, MoveRun};
pub use compensation::{
    command, CompensationMode, Compensator, FrictionEstimator, JointCommand, JointReading,
    NetworkInput, ReferencePhase, RestBound, TorqueBounds,
};
/// The fuzzy gain's table (Table II) in the simulation's f64 (armsim-compensator's).
pub type FuzzyTable = armsim_compensator::FuzzyTable<f64>;
/// One sense's gain, the paper's update alone, in f64 (armsim-compensator's).
pub type FuzzyGain = armsim_compensator::FuzzyGain<f64>;
/// One sense's gain behind its guards, in f64 (armsim-compensator's).
pub type GuardedGain = armsim_compensator::GuardedGain<f64>;
/// How trustworthy a window is, in f64 (armsim-compensator's).
pub type WindowQuality = armsim_compensator::WindowQuality<f64>;
pub use network::{
    accuracy, band_accuracy, torque_gate, train, Accuracy, BandAccuracy, FrictionNet, NetScaling,
    NetShape, Pattern, TrainConfig, HIDDEN, MAX_HIDDEN,
};
pub use path::{CubicSpline, JointPath, SampledPath};
pub use patterns::{
    all_patterns, generate_patterns, generate_patterns_on, OperatingRange, PatternProtocol,
    PatternSet, FAST_MOVE_DURATION, MAX_PATTERN_SAMPLES, SETTLING_OVER_WEIGHT, WIDE_RANGE_HIDDEN,
};
pub use pd::PdGains;
pub use rng::SplitMix64;
pub use training::{train_network, train_network_on};
pub use trajectory::{MinimumJerkMove, Reference};
pub use weights::{TrainedWeights, WeightsError, NETWORK_CODE_VERSION, WEIGHTS_FORMAT};
