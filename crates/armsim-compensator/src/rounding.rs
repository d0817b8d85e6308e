//! How far the f32 compensator can be from the f64 one: the first-order rounding bound of the
//! network's forward pass at the same inputs, for a firmware's own checks and the tests that hold
//! the f32 build to it (tests/f32.rs, crates/armsim-cli/tests/firmware.rs).
//!
//! First order in u = 2⁻²⁴: the scaled inputs carry at most 3u relative error (a product and a
//! quotient, and the weight's own rounding), each pre-activation `a_j = W_j0 x_0 + W_j1 x_1 + b_j`
//! adds 4u of `A_j = |W_j0 x_0| + |W_j1 x_1| + |b_j|` (the rounded weights, two products, two
//! sums), tanh is 1-Lipschitz and tanhf is within 2 ulp, and the output sum of H + 1 terms with
//! rounded weights adds (H + 2)u of `|b| + Σ|o_j h_j|`, all times the friction scale (one more u):
//!
//! `|y₃₂ − y₆₄| ≤ s_f · (Σ_j |o_j| (7u A_j + 2u) + (H + 3) u (|b| + Σ_j |o_j h_j|))`.

use crate::network::{Weights, MAX_HIDDEN};
use crate::real::Real;

/// f32's unit roundoff, 2⁻²⁴.
pub const F32_UNIT_ROUNDOFF: f64 = 1.0 / 16_777_216.0;

/// The bound above at the torque input `torque` \[N·m\] and rotor velocity \[rad/s\] (both as the
/// f32 side sees them), in N·m. Callers allow a factor for the second-order terms (the tests
/// allow 2).
pub fn forward_pass_bound(w: &Weights<f64>, torque: f64, rotor_velocity: f64) -> f64 {
    let u = F32_UNIT_ROUNDOFF;
    let x0 = w.scaling.torque_input(torque, rotor_velocity);
    let x1 = w.scaling.velocity_input(rotor_velocity);
    let (mut inner, mut outer) = (0.0, w.output_bias.abs());
    let h = w.hidden.min(MAX_HIDDEN);
    let neurons = w
        .hidden_weights
        .iter()
        .zip(&w.hidden_bias)
        .zip(&w.output_weights)
        .take(h);
    for ((&[a, b], &bias), &o) in neurons {
        let big_a = (a * x0).abs() + (b * x1).abs() + bias.abs();
        let act = Real::tanh(a * x0 + b * x1 + bias);
        inner += o.abs() * (7.0 * u * big_a + 2.0 * u);
        outer += (o * act).abs();
    }
    w.scaling.friction * (inner + (h as f64 + 3.0) * u * outer)
}
