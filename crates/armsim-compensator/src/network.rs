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
    PreparedNet::with_divisor(
        hidden_weights,
        hidden_bias,
        output_weights,
        output_bias,
        scaling,
        scaling.velocity_divisor(),
    )
    .predict(torque, rotor_velocity)
}

/// A network's layers with its velocity divisor computed once ([`NetScaling::velocity_divisor`]):
/// [`predict`] bit for bit, without recomputing the constant asinh of the speed map at every call.
/// A loop makes the divisor once and a `PreparedNet` per call ([`PreparedNet::with_divisor`]).
#[derive(Debug, Clone, Copy)]
pub struct PreparedNet<'a, R = f64> {
    hidden_weights: &'a [[R; 2]],
    hidden_bias: &'a [R],
    output_weights: &'a [R],
    output_bias: R,
    scaling: &'a NetScaling<R>,
    divisor: R,
}

impl<'a, R: Real> PreparedNet<'a, R> {
    /// The network with a divisor computed before: `scaling.velocity_divisor()` of this same
    /// scaling (another number gives another network).
    pub fn with_divisor(
        hidden_weights: &'a [[R; 2]],
        hidden_bias: &'a [R],
        output_weights: &'a [R],
        output_bias: R,
        scaling: &'a NetScaling<R>,
        divisor: R,
    ) -> Self {
        PreparedNet {
            hidden_weights,
            hidden_bias,
            output_weights,
            output_bias,
            scaling,
            divisor,
        }
    }

    /// `T̂_at` \[N·m\], as [`predict`].
    #[inline]
    pub fn predict(&self, torque: R, rotor_velocity: R) -> R {
        let scaling = self.scaling;
        let x = [
            scaling.torque_input(torque, rotor_velocity),
            scaling.velocity_input_over(rotor_velocity, self.divisor),
        ];
        // The layers zipped: a neuron missing from one is left out of all.
        let n = self
            .hidden_weights
            .len()
            .min(self.hidden_bias.len())
            .min(self.output_weights.len());
        let w = self.hidden_weights.get(..n).unwrap_or(&[]);
        let b = self.hidden_bias.get(..n).unwrap_or(&[]);
        let o = self.output_weights.get(..n).unwrap_or(&[]);
        // Four neurons at a time ([`Real::four_neurons`]: bit for bit one at a time, in one pass
        // of four lanes where it has one), then the rest one by one: the output sum in neuron
        // order throughout.
        let mut y = self.output_bias;
        let quads = w
            .chunks_exact(4)
            .zip(b.chunks_exact(4))
            .zip(o.chunks_exact(4));
        for ((w4, b4), o4) in quads {
            if let (Ok(weights), Ok(bias), Ok(output)) =
                (w4.try_into(), b4.try_into(), o4.try_into())
            {
                let quad = NeuronQuad {
                    weights,
                    bias,
                    output,
                };
                y = R::four_neurons(y, x, quad);
            }
        }
        for ((wj, bj), oj) in w.iter().zip(b).zip(o).skip(n - n % 4) {
            y += neuron_term(wj, *bj, *oj, x);
        }
        y * scaling.friction
    }
}

impl<R: Real> crate::law::FrictionEstimate<R> for PreparedNet<'_, R> {
    fn estimate(&self, torque: R, rotor_velocity: R) -> R {
        self.predict(torque, rotor_velocity)
    }
}

/// Four hidden neurons of a network, what [`Real::four_neurons`] adds to the output at once.
#[derive(Debug, Clone, Copy)]
pub struct NeuronQuad<'a, R = f64> {
    /// Hidden-layer weights, `[neuron][input]`.
    pub weights: &'a [[R; 2]; 4],
    /// Hidden-layer biases.
    pub bias: &'a [R; 4],
    /// Output weights.
    pub output: &'a [R; 4],
}

impl<R: Real> NeuronQuad<'_, R> {
    /// `y + Σ_j o_j·tanh(w_j0·x_0 + w_j1·x_1 + b_j)`, one neuron at a time in neuron order with
    /// [`Real::tanh`]: what every [`Real::four_neurons`] equals bit for bit.
    pub fn add_one_by_one(&self, y: R, x: [R; 2]) -> R {
        let mut y = y;
        for ((w, b), o) in self.weights.iter().zip(self.bias).zip(self.output) {
            y += neuron_term(w, *b, *o, x);
        }
        y
    }
}

/// One hidden neuron's share of the output, `o·tanh(w_0·x_0 + w_1·x_1 + b)` with [`Real::tanh`].
#[inline]
fn neuron_term<R: Real>(w: &[R; 2], b: R, o: R, x: [R; 2]) -> R {
    o * (w[0] * x[0] + w[1] * x[1] + b).tanh()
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
        self.prepared(self.scaling.velocity_divisor())
            .predict(torque, rotor_velocity)
    }

    /// These weights as a [`PreparedNet`] with the divisor `divisor`
    /// (`self.scaling.velocity_divisor()`, computed once by the caller).
    #[inline]
    pub fn prepared(&self, divisor: R) -> PreparedNet<'_, R> {
        let h = self.hidden.min(MAX_HIDDEN);
        PreparedNet::with_divisor(
            self.hidden_weights.get(..h).unwrap_or(&[]),
            self.hidden_bias.get(..h).unwrap_or(&[]),
            self.output_weights.get(..h).unwrap_or(&[]),
            self.output_bias,
            &self.scaling,
            divisor,
        )
    }
}

impl<R: Real> crate::law::FrictionEstimate<R> for Weights<R> {
    fn estimate(&self, torque: R, rotor_velocity: R) -> R {
        self.predict(torque, rotor_velocity)
    }
}
