//! The friction network's forward pass (Fig. 3): two scaled inputs, `H` tanh neurons, one linear
//! output scaled back to N·m. The weights are slices (the trainer's vectors) or a fixed
//! [`Weights`] array (a drive's flash).

use crate::real::Real;
use crate::scaling::NetScaling;

/// The most hidden neurons a network may have.
pub const MAX_HIDDEN: usize = 16;

/// `T̂_at` \[N·m\] at the torque input `torque` \[N·m\] and rotor velocity \[rad/s\]:
/// `friction · (b + Σ_j w_j tanh(W_j0 x_0 + W_j1 x_1 + b_j))`, the sum in neuron order. The layers
/// are zipped: a neuron missing from one slice is left out of all (a well-formed network's are
/// the same length).
pub fn predict<R: Real>(
    hidden_weights: &[[R; 2]],
    hidden_bias: &[R],
    output_weights: &[R],
    output_bias: R,
    scaling: &NetScaling<R>,
    torque: R,
    rotor_velocity: R,
) -> R {
    let x = [
        scaling.torque_input(torque, rotor_velocity),
        scaling.velocity_input(rotor_velocity),
    ];
    let mut y = output_bias;
    for ((w, b), o) in hidden_weights.iter().zip(hidden_bias).zip(output_weights) {
        let h = (w[0] * x[0] + w[1] * x[1] + *b).tanh();
        y += *o * h;
    }
    y * scaling.friction
}

/// A network in fixed arrays: the first `hidden` entries of each layer are used.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Weights<R = f64> {
    /// Hidden neurons in use (1 to [`MAX_HIDDEN`]).
    pub hidden: usize,
    /// Hidden-layer weights, `[neuron][input]`, inputs (torque, velocity) scaled.
    pub hidden_weights: [[R; 2]; MAX_HIDDEN],
    /// Hidden-layer biases.
    pub hidden_bias: [R; MAX_HIDDEN],
    /// Output weights.
    pub output_weights: [R; MAX_HIDDEN],
    /// Output bias.
    pub output_bias: R,
    /// Input and output scaling.
    pub scaling: NetScaling<R>,
}

impl<R: Real> Weights<R> {
    /// [`predict`] with these weights.
    pub fn predict(&self, torque: R, rotor_velocity: R) -> R {
        let h = self.hidden.min(MAX_HIDDEN);
        predict(
            self.hidden_weights.get(..h).unwrap_or(&[]),
            self.hidden_bias.get(..h).unwrap_or(&[]),
            self.output_weights.get(..h).unwrap_or(&[]),
            self.output_bias,
            &self.scaling,
            torque,
            rotor_velocity,
        )
    }
}

impl<R: Real> crate::law::FrictionEstimate<R> for Weights<R> {
    fn estimate(&self, torque: R, rotor_velocity: R) -> R {
        self.predict(torque, rotor_velocity)
    }
}
