//! # armsim-compensator
//!
//! The neuro-fuzzy friction compensator of the paper, alone: what a drive's control loop runs
//! every period, and nothing else.
//!
//! - [`real`]: the number type, `f64` (the simulation's) or `f32` (a Cortex-M4's FPU).
//! - [`scaling`]: the network's input and output scaling, with the compressive speed map and the
//!   torque gate.
//! - [`network`]: the 2-4-1 network's forward pass (up to [`network::MAX_HIDDEN`] tanh neurons).
//! - [`law`]: Eq. 12, `T_m(k+1) = sat(T_c(k) + g·T̂_at(k))`, with the torque limit, the friction
//!   envelope, the rest bound and the hold's one-sided compensation, and the state a loop keeps.
//! - [`fuzzy`]: the fuzzy gain of Tables I-II (memberships, height defuzzification, Eqs. 9-11).
//! - [`guard`]: the gain per sense behind its guards ([`GuardedGain`]), updated at the end of a
//!   repetition or a hold.
//! - [`params`]: everything one joint's compensator needs ([`CompensatorParams`]), with its ranges;
//!   [`blob`]: the same as a versioned, checksummed blob for a drive's flash, and its loader;
//!   [`drive_loop`]: the compensator a drive's loop steps ([`DriveCompensator`]), what the C ABI
//!   (examples/c) wraps.
//! - `tanh4` (x86-64 with std): the hidden layer's four neurons (pre-activations, tanh, products)
//!   in one AVX2 pass, each tanh bit for bit the C library's, used only where a check at first use
//!   shows it equal; `tanhf4` the same for the f32 build (SSE4.1, the C library's tanhf).
//! - [`rounding`]: how far the f32 build can be from f64, the bound the tests hold it to.
//!
//! It is `#![no_std]` without the `std` feature, allocates nothing, does no I/O, and cannot panic
//! (`clippy::panic`, `unwrap_used`, `expect_used` and `indexing_slicing` are denied). With `std`
//! (the default) the simulation links it and every result is what it was before the law moved
//! here; without, tanh and asinh come from the C math library the firmware links.
//!
//! It is **not** the trainer (armsim-control), the judge of a window (whether a hold settled,
//! hunted or saturated: the arm's metrics), or a drive model.

#![cfg_attr(not(feature = "std"), no_std)]

pub mod blob;
#[cfg(all(feature = "std", target_arch = "x86_64"))]
mod checked_once;
pub mod drive_loop;
pub mod fuzzy;
pub mod guard;
pub mod law;
#[cfg(any(not(feature = "std"), test))]
mod math;
pub mod network;
pub mod params;
pub mod real;
pub mod rounding;
pub mod scaling;
#[cfg(all(feature = "std", target_arch = "x86_64"))]
pub mod tanh4;
#[cfg(all(feature = "std", target_arch = "x86_64"))]
pub mod tanhf4;

pub use blob::{decode, encode, BlobError, BLOB_LEN};
pub use drive_loop::{DriveCompensator, Sense, StepFault};
pub use fuzzy::{FuzzyGain, FuzzyTable};
pub use guard::{Adaptation, FuzzyRule, GuardedGain, WindowQuality, GAIN_BOUNDS};
pub use law::{
    Compensator, FrictionEstimate, NetworkInput, ReferencePhase, RestBound, TorqueBounds,
};
pub use network::{predict, NeuronQuad, PreparedNet, Weights, MAX_HIDDEN};
pub use params::{CompensatorParams, ParamFault};
pub use real::Real;
pub use scaling::{torque_gate, NetScaling};

#[cfg(test)]
mod tests {
    use crate::math::Math;

    /// The C library's tanh and std's written-out asinh give std's bits: a firmware build (no
    /// std) computes what the simulation does. Over 20,001 points from -50 to 50 and the
    /// special values.
    #[test]
    fn the_no_std_math_is_stds_bit_for_bit() {
        let mut xs: Vec<f64> = (-10_000..=10_000).map(|i| i as f64 * 5e-3).collect();
        xs.extend([
            0.0,
            -0.0,
            1e-300,
            -1e-300,
            1e300,
            f64::MIN_POSITIVE,
            0.5,
            -0.5,
        ]);
        for x in xs {
            assert_eq!(Math::tanh(x).to_bits(), x.tanh().to_bits(), "tanh({x})");
            assert_eq!(Math::asinh(x).to_bits(), x.asinh().to_bits(), "asinh({x})");
            let y = x as f32;
            assert_eq!(Math::tanh(y).to_bits(), y.tanh().to_bits(), "tanhf({y})");
            assert_eq!(Math::asinh(y).to_bits(), y.asinh().to_bits(), "asinhf({y})");
        }
    }
}
