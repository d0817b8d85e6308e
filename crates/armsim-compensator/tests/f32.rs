#![allow(clippy::indexing_slicing)] // a test indexes its own fixed arrays

//! The compensator in f32 (a Cortex-M4's FPU) against f64, within a bound derived from f32's unit
//! roundoff u = 2⁻²⁴.
//!
//! Forward pass: the first-order bound of armsim-compensator's `rounding` module,
//! `|y₃₂ − y₆₄| ≤ s_f · (Σ_j |o_j| (7u A_j + 2u) + (H + 3) u (|b| + Σ_j |o_j h_j|))`, derived there.
//!
//! The test allows twice that for the second-order terms. Eq. 12 adds a product by the gain and a
//! sum with T_c (2u of |T_c| + |g T̂|), and its clamps are exact.

use armsim_compensator::network::Weights;
use armsim_compensator::{
    Compensator, NetScaling, NetworkInput, ReferencePhase, TorqueBounds, MAX_HIDDEN,
};

const U: f64 = 1.0 / 16_777_216.0; // 2⁻²⁴

struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
}

fn network(rng: &mut Lcg, knee: bool) -> Weights<f64> {
    let mut w = Weights {
        hidden: 4,
        hidden_weights: [[0.0; 2]; MAX_HIDDEN],
        hidden_bias: [0.0; MAX_HIDDEN],
        output_weights: [0.0; MAX_HIDDEN],
        output_bias: rng.range(-1.0, 1.0),
        scaling: NetScaling {
            torque: rng.range(0.2, 2.0),
            velocity: rng.range(0.5, 50.0),
            friction: rng.range(0.1, 1.0),
            velocity_knee: knee.then(|| rng.range(0.01, 1.0)),
            torque_gate: knee.then(|| rng.range(0.05, 0.5)),
        },
    };
    for j in 0..4 {
        w.hidden_weights[j] = [rng.range(-3.0, 3.0), rng.range(-3.0, 3.0)];
        w.hidden_bias[j] = rng.range(-1.0, 1.0);
        w.output_weights[j] = rng.range(-2.0, 2.0);
    }
    w
}

fn to_f32(w: &Weights<f64>) -> Weights<f32> {
    let s = w.scaling;
    Weights {
        hidden: w.hidden,
        hidden_weights: w.hidden_weights.map(|p| p.map(|x| x as f32)),
        hidden_bias: w.hidden_bias.map(|x| x as f32),
        output_weights: w.output_weights.map(|x| x as f32),
        output_bias: w.output_bias as f32,
        scaling: NetScaling {
            torque: s.torque as f32,
            velocity: s.velocity as f32,
            friction: s.friction as f32,
            velocity_knee: s.velocity_knee.map(|x| x as f32),
            torque_gate: s.torque_gate.map(|x| x as f32),
        },
    }
}

/// The bound of the module docs (armsim-compensator's `rounding`), at these inputs.
fn bound(w: &Weights<f64>, torque: f64, velocity: f64) -> f64 {
    armsim_compensator::rounding::forward_pass_bound(w, torque, velocity)
}

#[test]
fn the_f32_forward_pass_is_within_the_derived_bound_of_f64() {
    let mut rng = Lcg(7);
    let mut worst: f64 = 0.0;
    for n in 0..200 {
        let w = network(&mut rng, n % 2 == 1);
        let w32 = to_f32(&w);
        for _ in 0..50 {
            let (t, v) = (rng.range(-2.0, 2.0), rng.range(-30.0, 30.0));
            let (t, v) = (t as f32 as f64, v as f32 as f64); // the same inputs on both sides
            let y64 = w.predict(t, v);
            let y32 = f64::from(w32.predict(t as f32, v as f32));
            let b = bound(&w, t, v);
            worst = worst.max((y32 - y64).abs() / b);
            assert!(
                (y32 - y64).abs() <= 2.0 * b,
                "network {n} at ({t}, {v}): {y32} against {y64}, bound {b}"
            );
        }
    }
    // The bound is not vacuous: the observed error reaches a visible part of it.
    assert!(worst > 0.01, "worst error / bound {worst}");
}

#[test]
fn eq_12_in_f32_follows_f64_within_the_bound() {
    let mut rng = Lcg(11);
    for n in 0..200 {
        let w = network(&mut rng, false);
        let w32 = to_f32(&w);
        let bounds = TorqueBounds {
            torque_limit: 10.0,
            friction_envelope: f64::INFINITY,
            rest: None,
        };
        let bounds32 = TorqueBounds {
            torque_limit: 10.0f32,
            friction_envelope: f32::INFINITY,
            rest: None,
        };
        let (tc, v, load, g) = (
            rng.range(-1.0, 1.0),
            rng.range(-5.0, 5.0),
            rng.range(-0.5, 0.5),
            rng.range(0.5, 2.0),
        );
        let (tc, v, load, g) = (
            tc as f32 as f64,
            v as f32 as f64,
            load as f32 as f64,
            g as f32 as f64,
        );
        let mut c64 = Compensator::<f64> {
            motor_torque: rng.range(-1.0, 1.0) as f32 as f64,
            ..Default::default()
        };
        let mut c32 = Compensator::<f32> {
            motor_torque: c64.motor_torque as f32,
            ..Default::default()
        };
        let next64 = c64.next_motor_torque(
            Some(&w),
            g,
            tc,
            v,
            load,
            NetworkInput::Resulting,
            &bounds,
            ReferencePhase::Moving,
        );
        let next32 = c32.next_motor_torque(
            Some(&w32),
            g as f32,
            tc as f32,
            v as f32,
            load as f32,
            NetworkInput::Resulting,
            &bounds32,
            ReferencePhase::Moving,
        );
        let input = c64.motor_torque - load;
        // The network's input T_m − load carries u of |T_m| + |load| into the estimate through
        // |∂NN/∂T| ≤ s_f Σ|o_j W_j0| / s_T.
        let slope: f64 = (0..4)
            .map(|j| (w.output_weights[j] * w.hidden_weights[j][0]).abs())
            .sum::<f64>()
            * w.scaling.friction
            / w.scaling.torque;
        let est = bound(&w, input, v) + slope * U * (c64.motor_torque.abs() + load.abs());
        let b = g * est
            + 2.0 * U * (tc.abs() + (g * c64.estimated_friction).abs())
            + U * g * c64.estimated_friction.abs();
        assert!(
            (f64::from(next32) - next64).abs() <= 2.0 * b,
            "case {n}: {next32} against {next64}, bound {b}"
        );
    }
}

/// The fuzzy factor in f32 against f64, on the paper's table, for |e| up to 3° of both signs.
///
/// Rounding the breakpoints and `x` moves `x − a` by at most `u(|x| + |a|) ≤ 6u` (|x|, |a| ≤ 3°),
/// and a membership `(x − a)/(b − a)` by at most that over the narrowest interval b − a = 0.2°
/// plus 3u of its own arithmetic (two differences and a quotient, values ≤ 1): δμ ≤ 33u. The
/// height defuzzification `ŵ = Σμ_k w_k / Σμ_k` moves by at most `Σ|δμ_k|·max|w_k − ŵ| / Σμ_k`
/// with at most two non-zero memberships summing to 1 and `|w_k − ŵ| ≤ 0.25`, so ≤ 2·33u·0.25 =
/// 16.5u, plus the rounded factors (u) and the sums and the quotient (4u): about 22u in all. The
/// test allows 44u.
#[test]
fn the_fuzzy_factor_in_f32_is_within_its_bound() {
    use armsim_compensator::{FuzzyTable, GuardedGain, WindowQuality};
    let t64 = FuzzyTable::<f64>::default();
    let t32 = FuzzyTable::<f32>::default();
    for i in -3000..=3000 {
        let e = f64::from(i) * 1e-3;
        for sense in [1.0, -1.0] {
            let f64_ = t64.factor(e, sense);
            let f32_ = f64::from(t32.factor(e as f32, sense as f32));
            assert!(
                (f32_ - f64_).abs() <= 44.0 * U,
                "e = {e}: {f32_} against {f64_}"
            );
        }
    }
    // A guarded gain over ten settled windows: the same statuses, and gains within the compounded
    // bound (each update multiplies by a factor within 44u, and rounds the product: 45u a step).
    let settled = WindowQuality {
        saturated: false,
        settled: true,
        hunting: false,
        swing_deg: 0.0,
    };
    let (mut g64, mut g32) = (GuardedGain::<f64>::new(1.0), GuardedGain::<f32>::new(1.0));
    for (k, e) in [0.9, 0.6, 0.45, 0.35, 0.2, -0.4, 0.12, 0.08, 0.3, 0.02]
        .into_iter()
        .enumerate()
    {
        let a = g64.update(&t64, e, 1.0, settled);
        let b = f64::from(g32.update(
            &t32,
            e as f32,
            1.0,
            WindowQuality {
                saturated: false,
                settled: true,
                hunting: false,
                swing_deg: 0.0,
            },
        ));
        assert_eq!(g64.status, g32.status, "window {k}");
        let steps = (k + 1) as f64;
        assert!(
            (a - b).abs() <= 45.0 * U * steps * a.abs(),
            "window {k}: {b} against {a}"
        );
    }
}

/// The prepared network (its velocity divisor computed once) is the forward pass computed whole,
/// to the bit, in both precisions, with and without the speed map: the divisor is the same number
/// either way, and nothing else changes.
#[test]
fn the_prepared_network_is_the_forward_pass_to_the_bit() {
    let mut rng = Lcg(17);
    for knee in [false, true] {
        for _ in 0..50 {
            let w = network(&mut rng, knee);
            let w32 = to_f32(&w);
            let (p, p32) = (
                w.prepared(w.scaling.velocity_divisor()),
                w32.prepared(w32.scaling.velocity_divisor()),
            );
            for _ in 0..20 {
                let (t, v) = (rng.range(-3.0, 3.0), rng.range(-200.0, 200.0));
                let whole = armsim_compensator::predict(
                    &w.hidden_weights[..4],
                    &w.hidden_bias[..4],
                    &w.output_weights[..4],
                    w.output_bias,
                    &w.scaling,
                    t,
                    v,
                );
                assert_eq!(p.predict(t, v).to_bits(), whole.to_bits());
                assert_eq!(p.predict(t, v).to_bits(), w.predict(t, v).to_bits());
                let (t32, v32) = (t as f32, v as f32);
                assert_eq!(
                    p32.predict(t32, v32).to_bits(),
                    w32.predict(t32, v32).to_bits()
                );
                assert_eq!(
                    w.scaling.velocity_input(v).to_bits(),
                    w.scaling
                        .velocity_input_over(v, w.scaling.velocity_divisor())
                        .to_bits()
                );
            }
        }
    }
}
