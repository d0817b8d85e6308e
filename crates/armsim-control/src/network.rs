//! The 2-4-1 friction network of the paper (Fig. 3): inputs torque and rotor velocity, four tanh
//! hidden neurons, one linear output (the friction torque), trained by backpropagation with momentum.

#![allow(clippy::needless_range_loop)] // index loops mirror the weight layout

use serde::{Deserialize, Serialize};

use crate::rng::SplitMix64;

/// Number of hidden neurons.
pub const HIDDEN: usize = 4;

/// One training pattern: the network's inputs and the friction it should output.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Pattern {
    /// Torque input \[N·m\] (motor torque, or resulting torque on a loaded joint), rotor side.
    pub torque: f64,
    /// Rotor velocity \[rad/s\].
    pub rotor_velocity: f64,
    /// Friction torque target `T_at` \[N·m\].
    pub friction: f64,
}

/// The network's input and output scaling and the torque gate: armsim-compensator's (the
/// forward pass a drive runs), re-exported.
pub use armsim_compensator::{torque_gate, NetScaling};

/// Scales from the largest magnitude of each column of `patterns` (at least 1e-12).
fn scaling_from_patterns(patterns: &[Pattern]) -> NetScaling {
    let max = |f: &dyn Fn(&Pattern) -> f64| {
        patterns
            .iter()
            .map(|p| f(p).abs())
            .fold(1e-12_f64, f64::max)
    };
    NetScaling {
        torque: max(&|p| p.torque),
        velocity: max(&|p| p.rotor_velocity),
        friction: max(&|p| p.friction),
        velocity_knee: None,
        torque_gate: None,
    }
}

/// The network's weights (`4·H + 1` for `H` hidden neurons: 17 for the paper's 2-4-1) and its
/// scaling.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FrictionNet {
    /// Hidden-layer weights, `[neuron][input]`, inputs (torque, velocity) scaled.
    pub hidden_weights: Vec<[f64; 2]>,
    /// Hidden-layer biases.
    pub hidden_bias: Vec<f64>,
    /// Output weights.
    pub output_weights: Vec<f64>,
    /// Output bias.
    pub output_bias: f64,
    /// Input and output scaling.
    pub scaling: NetScaling,
}

/// The most hidden neurons a network may have (armsim-compensator's: a drive keeps them in fixed
/// arrays).
pub use armsim_compensator::MAX_HIDDEN;

impl FrictionNet {
    /// Random initial weights in ±0.5 from `seed`, with the paper's [`HIDDEN`] neurons.
    pub fn initial(scaling: NetScaling, seed: u64) -> Self {
        Self::initial_with(HIDDEN, scaling, seed)
    }

    /// Random initial weights in ±0.5 from `seed` for `hidden` neurons (1 to [`MAX_HIDDEN`]),
    /// drawn in the order of the flat layout (hidden weights, biases, output weights, output
    /// bias), so that 4 neurons give [`FrictionNet::initial`]'s.
    pub fn initial_with(hidden: usize, scaling: NetScaling, seed: u64) -> Self {
        let hidden = hidden.clamp(1, MAX_HIDDEN);
        let mut rng = SplitMix64::new(seed);
        let mut w = || rng.range(-0.5, 0.5);
        let hidden_weights = (0..hidden).map(|_| [w(), w()]).collect();
        let hidden_bias = (0..hidden).map(|_| w()).collect();
        let output_weights = (0..hidden).map(|_| w()).collect();
        FrictionNet {
            hidden_weights,
            hidden_bias,
            output_weights,
            output_bias: w(),
            scaling,
        }
    }

    /// Hidden neurons.
    pub fn hidden_neurons(&self) -> usize {
        self.output_weights.len()
    }

    /// Whether the layers agree in width, within [`MAX_HIDDEN`], and every weight is finite.
    pub fn is_well_formed(&self) -> bool {
        let h = self.hidden_neurons();
        (1..=MAX_HIDDEN).contains(&h)
            && self.hidden_weights.len() == h
            && self.hidden_bias.len() == h
            && self.flat().iter().all(|w| w.is_finite())
    }

    fn hidden(&self, x: [f64; 2]) -> [f64; MAX_HIDDEN] {
        let mut h = [0.0; MAX_HIDDEN];
        for (j, hj) in h.iter_mut().take(self.hidden_neurons()).enumerate() {
            let w = self.hidden_weights[j];
            *hj = (w[0] * x[0] + w[1] * x[1] + self.hidden_bias[j]).tanh();
        }
        h
    }

    fn scaled_inputs(&self, torque: f64, rotor_velocity: f64) -> [f64; 2] {
        [
            self.scaling.torque_input(torque, rotor_velocity),
            self.scaling.velocity_input(rotor_velocity),
        ]
    }

    /// The estimated friction torque `T̂_at` \[N·m\]: armsim-compensator's forward pass.
    pub fn predict(&self, torque: f64, rotor_velocity: f64) -> f64 {
        armsim_compensator::predict(
            &self.hidden_weights,
            &self.hidden_bias,
            &self.output_weights,
            self.output_bias,
            &self.scaling,
            torque,
            rotor_velocity,
        )
    }

    /// This network with its velocity divisor computed before (`self.scaling.velocity_divisor()`):
    /// [`FrictionNet::predict`] bit for bit, for a loop that computes the divisor once.
    pub fn prepared(&self, divisor: f64) -> armsim_compensator::PreparedNet<'_, f64> {
        armsim_compensator::PreparedNet::with_divisor(
            &self.hidden_weights,
            &self.hidden_bias,
            &self.output_weights,
            self.output_bias,
            &self.scaling,
            divisor,
        )
    }

    /// `∂T̂_at/∂T` at the given inputs (dimensionless). Near 1 at rest means the network has learned
    /// the identity and Eq. 12 turns into an integrator.
    pub fn torque_derivative(&self, torque: f64, rotor_velocity: f64) -> f64 {
        let h = self.hidden(self.scaled_inputs(torque, rotor_velocity));
        let mut d = 0.0;
        for j in 0..self.hidden_neurons() {
            d += self.output_weights[j] * (1.0 - h[j] * h[j]) * self.hidden_weights[j][0];
        }
        d * self.scaling.friction * self.scaling.torque_weight(rotor_velocity) / self.scaling.torque
    }

    /// The weights in one vector: hidden weights (two per neuron), hidden biases, output weights,
    /// output bias.
    fn flat(&self) -> Vec<f64> {
        let h = self.hidden_neurons();
        let mut p = vec![0.0; 4 * h + 1];
        for j in 0..h {
            p[2 * j] = self.hidden_weights[j][0];
            p[2 * j + 1] = self.hidden_weights[j][1];
            p[2 * h + j] = self.hidden_bias[j];
            p[3 * h + j] = self.output_weights[j];
        }
        p[4 * h] = self.output_bias;
        p
    }
}

/// Backpropagation-with-momentum settings. Every field has the documented default.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TrainConfig {
    /// Passes over the patterns. Default 300.
    pub epochs: usize,
    /// Learning rate at the first epoch (scaled units). Default 0.05.
    pub learning_rate: f64,
    /// The learning rate falls linearly to this fraction of its start by the last epoch. Default 0.05.
    pub final_rate_fraction: f64,
    /// Momentum coefficient. Default 0.9.
    pub momentum: f64,
    /// Patterns per weight update. Default 32.
    pub batch_size: usize,
    /// Seed of the initial weights and of the shuffling. Default 1.
    pub seed: u64,
}

impl TrainConfig {
    /// Checks every field; errors name the field under `prefix` (e.g. `"training."`).
    pub fn validate(&self, prefix: &str) -> Result<(), armsim_actuator::ParamError> {
        let err = |f: &str, v: f64, e: &str| {
            Err(armsim_actuator::ParamError::new(
                format!("{prefix}{f}"),
                v,
                e,
            ))
        };
        if !(1..=100_000).contains(&self.epochs) {
            return err("epochs", self.epochs as f64, "from 1 to 100000 epochs");
        }
        if !(1..=1_000_000).contains(&self.batch_size) {
            return err(
                "batch_size",
                self.batch_size as f64,
                "from 1 to 1000000 patterns",
            );
        }
        let r = self.learning_rate;
        if !(r.is_finite() && r > 0.0 && r <= 10.0) {
            return err("learning_rate", r, "a rate in (0, 10]");
        }
        let f = self.final_rate_fraction;
        if !(f.is_finite() && f > 0.0 && f <= 1.0) {
            return err("final_rate_fraction", f, "a fraction in (0, 1]");
        }
        let m = self.momentum;
        if !(m.is_finite() && (0.0..1.0).contains(&m)) {
            return err("momentum", m, "a value in [0, 1)");
        }
        Ok(())
    }
}

impl Default for TrainConfig {
    fn default() -> Self {
        TrainConfig {
            epochs: 300,
            learning_rate: 0.05,
            final_rate_fraction: 0.05,
            momentum: 0.9,
            batch_size: 32,
            seed: 1,
        }
    }
}

/// How well a network reproduces a set of patterns.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Accuracy {
    /// `1 − RMS/range` of the targets (the paper's "98%").
    pub accuracy: f64,
    /// Coefficient of determination.
    pub r2: f64,
    /// Root-mean-square error \[N·m\].
    pub rmse_nm: f64,
    /// Number of patterns.
    pub patterns: usize,
}

/// The network's RMS error on the patterns of one speed band.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BandAccuracy {
    /// `creep` (|θ̇_r| < θ̇_st), `stick_slip` (θ̇_st to θ̇_lim), `fit` (θ̇_lim to the junction) or
    /// `beyond_fit` (past the junction, the continued law).
    pub band: String,
    /// Lower and upper |θ̇_r| of the band \[rad/s\].
    pub speeds: [f64; 2],
    /// Patterns in the band.
    pub patterns: usize,
    /// RMS error \[N·m\] (0 where the band has none).
    pub rmse_nm: f64,
}

/// `net`'s RMS error per speed band of `friction` (the drive's nominal law).
pub fn band_accuracy(
    net: &FrictionNet,
    patterns: &[Pattern],
    friction: &armsim_actuator::FrictionModel,
) -> Vec<BandAccuracy> {
    let junction = friction.junction_speed();
    let fastest = patterns
        .iter()
        .map(|p| p.rotor_velocity.abs())
        .fold(junction, f64::max);
    let bands = [
        ("creep", 0.0, friction.stick_velocity()),
        (
            "stick_slip",
            friction.stick_velocity(),
            friction.velocity_limit(),
        ),
        ("fit", friction.velocity_limit(), junction),
        ("beyond_fit", junction, fastest),
    ];
    bands
        .iter()
        .map(|&(band, lo, hi)| {
            let (mut sse, mut k) = (0.0, 0usize);
            for p in patterns {
                let v = p.rotor_velocity.abs();
                if v >= lo && (v < hi || (band == "beyond_fit" && v > lo)) {
                    let e = net.predict(p.torque, p.rotor_velocity) - p.friction;
                    sse += e * e;
                    k += 1;
                }
            }
            BandAccuracy {
                band: band.into(),
                speeds: [lo, hi],
                patterns: k,
                rmse_nm: if k > 0 { (sse / k as f64).sqrt() } else { 0.0 },
            }
        })
        .collect()
}

/// Measures `net` on `patterns`.
pub fn accuracy(net: &FrictionNet, patterns: &[Pattern]) -> Accuracy {
    let n = patterns.len().max(1) as f64;
    let mean = patterns.iter().map(|p| p.friction).sum::<f64>() / n;
    let (mut sse, mut sst) = (0.0, 0.0);
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for p in patterns {
        let e = net.predict(p.torque, p.rotor_velocity) - p.friction;
        sse += e * e;
        sst += (p.friction - mean) * (p.friction - mean);
        lo = lo.min(p.friction);
        hi = hi.max(p.friction);
    }
    let rmse = (sse / n).sqrt();
    Accuracy {
        accuracy: 1.0 - rmse / (hi - lo).max(1e-300),
        r2: 1.0 - sse / sst.max(1e-300),
        rmse_nm: rmse,
        patterns: patterns.len(),
    }
}

/// The shape of a network and of its training beyond the paper's: the inputs' maps, the hidden
/// width, and the asymmetric loss near breakaway. [`NetShape::paper`] is the paper's 2-4-1 with
/// linear inputs and a symmetric loss.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NetShape {
    /// Knee of the compressive velocity map \[rad/s\] ([`NetScaling::velocity_knee`]).
    pub velocity_knee: Option<f64>,
    /// Speed of the torque gate \[rad/s\] ([`NetScaling::torque_gate`]).
    pub torque_gate: Option<f64>,
    /// Hidden neurons.
    pub hidden_neurons: usize,
    /// Where set, `(speed, weight)`: on the patterns slower than `speed` \[rad/s\] an estimate
    /// beyond the target in the direction of motion costs `weight` times as much as one short of
    /// it (an expectile loss), so that near breakaway the network errs on the side of less
    /// compensation than friction.
    pub settling_loss: Option<(f64, f64)>,
}

impl NetShape {
    /// The paper's network: linear inputs, four hidden neurons, least squares.
    pub fn paper() -> Self {
        NetShape {
            velocity_knee: None,
            torque_gate: None,
            hidden_neurons: HIDDEN,
            settling_loss: None,
        }
    }
}

/// Trains a fresh network of `shape` on `patterns` by mini-batch backpropagation with momentum.
/// Deterministic for a given `config.seed`; `on_epoch(epoch)` is called after each epoch and may
/// return `false` to stop early.
pub fn train(
    patterns: &[Pattern],
    config: &TrainConfig,
    shape: &NetShape,
    mut on_epoch: impl FnMut(usize) -> bool,
) -> FrictionNet {
    let scaling = NetScaling {
        velocity_knee: shape.velocity_knee,
        torque_gate: shape.torque_gate,
        ..scaling_from_patterns(patterns)
    };
    let mut net = FrictionNet::initial_with(shape.hidden_neurons, scaling, config.seed);
    let scaled: Vec<([f64; 2], f64, (f64, f64))> = patterns
        .iter()
        .map(|p| {
            let over = match shape.settling_loss {
                Some((speed, weight)) if p.rotor_velocity.abs() < speed => {
                    (p.rotor_velocity.signum(), weight)
                }
                _ => (0.0, 1.0),
            };
            (
                net.scaled_inputs(p.torque, p.rotor_velocity),
                p.friction / scaling.friction,
                over,
            )
        })
        .collect();
    macro_rules! descend {
        ($($n:literal)*) => {
            match net.hidden_neurons() {
                $($n => descend::<$n>(&mut net, &scaled, config, &mut on_epoch),)*
                _ => unreachable!("initial_with clamps the width to 1..=MAX_HIDDEN"),
            }
        };
    }
    descend!(1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16);
    net
}

/// The weights of a network of `N` hidden neurons in fixed arrays, for the training loop (no bounds
/// checks, unrolled): the same arithmetic, in the same order, as [`FrictionNet`]'s own.
#[derive(Clone, Copy)]
struct Layers<const N: usize> {
    hidden_weights: [[f64; 2]; N],
    hidden_bias: [f64; N],
    output_weights: [f64; N],
    output_bias: f64,
}

impl<const N: usize> Layers<N> {
    fn zero() -> Self {
        Layers {
            hidden_weights: [[0.0; 2]; N],
            hidden_bias: [0.0; N],
            output_weights: [0.0; N],
            output_bias: 0.0,
        }
    }

    fn of(net: &FrictionNet) -> Self {
        let mut l = Self::zero();
        for j in 0..N {
            l.hidden_weights[j] = net.hidden_weights[j];
            l.hidden_bias[j] = net.hidden_bias[j];
            l.output_weights[j] = net.output_weights[j];
        }
        l.output_bias = net.output_bias;
        l
    }

    fn write(&self, net: &mut FrictionNet) {
        net.hidden_weights.copy_from_slice(&self.hidden_weights);
        net.hidden_bias.copy_from_slice(&self.hidden_bias);
        net.output_weights.copy_from_slice(&self.output_weights);
        net.output_bias = self.output_bias;
    }

    /// Adds one pattern's gradient of the loss (the forward pass, then backpropagation) to `grad`.
    fn accumulate(&self, x: [f64; 2], target: f64, over: (f64, f64), grad: &mut Self) {
        let h = self.activations(x);
        let mut y = self.output_bias;
        for j in 0..N {
            y += self.output_weights[j] * h[j];
        }
        let raw = y - target;
        let err = if raw * over.0 > 0.0 {
            over.1 * raw
        } else {
            raw
        };
        for j in 0..N {
            let back = err * self.output_weights[j] * (1.0 - h[j] * h[j]);
            grad.hidden_weights[j][0] += back * x[0];
            grad.hidden_weights[j][1] += back * x[1];
            grad.hidden_bias[j] += back;
            grad.output_weights[j] += err * h[j];
        }
        grad.output_bias += err;
    }

    /// The hidden layer's `tanh(W_j0 x_0 + W_j1 x_1 + b_j)`: four neurons at a time in one pass of
    /// four lanes where the compensator has one (`armsim_compensator::tanh4`, each lane the C
    /// library's tanh bit for bit), the rest one by one: the same numbers either way.
    #[inline]
    fn activations(&self, x: [f64; 2]) -> [f64; N] {
        let mut h = [0.0; N];
        let mut done = 0;
        #[cfg(target_arch = "x86_64")]
        while done + 4 <= N {
            let w: &[[f64; 2]; 4] = self.hidden_weights[done..done + 4].try_into().unwrap();
            let b: &[f64; 4] = self.hidden_bias[done..done + 4].try_into().unwrap();
            match armsim_compensator::tanh4::hidden_activations(w, b, x) {
                Some(four) => h[done..done + 4].copy_from_slice(&four),
                None => break,
            }
            done += 4;
        }
        for j in done..N {
            let w = self.hidden_weights[j];
            h[j] = (w[0] * x[0] + w[1] * x[1] + self.hidden_bias[j]).tanh();
        }
        h
    }

    /// One momentum step of every weight: `v = μ v − rate·grad·inv; w += v`.
    fn step(&mut self, velocity: &mut Self, grad: &Self, momentum: f64, rate: f64, inv: f64) {
        let one = |w: &mut f64, v: &mut f64, g: f64| {
            *v = momentum * *v - rate * g * inv;
            *w += *v;
        };
        for j in 0..N {
            for i in 0..2 {
                one(
                    &mut self.hidden_weights[j][i],
                    &mut velocity.hidden_weights[j][i],
                    grad.hidden_weights[j][i],
                );
            }
        }
        for j in 0..N {
            one(
                &mut self.hidden_bias[j],
                &mut velocity.hidden_bias[j],
                grad.hidden_bias[j],
            );
        }
        for j in 0..N {
            one(
                &mut self.output_weights[j],
                &mut velocity.output_weights[j],
                grad.output_weights[j],
            );
        }
        one(
            &mut self.output_bias,
            &mut velocity.output_bias,
            grad.output_bias,
        );
    }
}

/// The epochs of mini-batch backpropagation with momentum on a network of `N` hidden neurons.
fn descend<const N: usize>(
    net: &mut FrictionNet,
    scaled: &[([f64; 2], f64, (f64, f64))],
    config: &TrainConfig,
    on_epoch: &mut impl FnMut(usize) -> bool,
) {
    let mut order: Vec<usize> = (0..scaled.len()).collect();
    let mut rng = SplitMix64::new(config.seed ^ 0xA5A5_5A5A_DEAD_BEEF);
    let mut weights = Layers::<N>::of(net);
    let mut velocity = Layers::<N>::zero();
    let batch = config.batch_size.max(1);
    for epoch in 0..config.epochs {
        let progress = if config.epochs > 1 {
            epoch as f64 / (config.epochs - 1) as f64
        } else {
            0.0
        };
        let rate = config.learning_rate * (1.0 - progress * (1.0 - config.final_rate_fraction));
        rng.shuffle(&mut order);
        for chunk in order.chunks(batch) {
            let mut grad = Layers::<N>::zero();
            for &i in chunk {
                let (x, y, w) = scaled[i];
                weights.accumulate(x, y, w, &mut grad);
            }
            let inv = 1.0 / chunk.len() as f64;
            weights.step(&mut velocity, &grad, config.momentum, rate, inv);
        }
        weights.write(net);
        if !on_epoch(epoch) {
            break;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The trainer's hidden layer, four lanes at a time where the compensator has them, equals the
    /// scalar expression bit for bit: 4 neurons (one quad), 6 (a quad and two) and 3 (none), on
    /// 100,000 random layers and inputs with pre-activations past tanh's saturation at 22.
    #[test]
    fn the_hidden_layer_in_lanes_is_the_scalar_one_bit_for_bit() {
        fn check<const N: usize>(rng: &mut SplitMix64) {
            let mut l = Layers::<N>::zero();
            for j in 0..N {
                l.hidden_weights[j] = [rng.range(-8.0, 8.0), rng.range(-8.0, 8.0)];
                l.hidden_bias[j] = rng.range(-8.0, 8.0);
            }
            let x = [rng.range(-3.0, 3.0), rng.range(-3.0, 3.0)];
            let h = l.activations(x);
            for j in 0..N {
                let w = l.hidden_weights[j];
                let want = (w[0] * x[0] + w[1] * x[1] + l.hidden_bias[j]).tanh();
                assert_eq!(h[j].to_bits(), want.to_bits(), "{N} neurons, neuron {j}");
            }
        }
        let mut rng = SplitMix64::new(7);
        for _ in 0..100_000 {
            check::<4>(&mut rng);
            check::<6>(&mut rng);
            check::<3>(&mut rng);
        }
    }
}
