#![allow(clippy::unwrap_used, clippy::indexing_slicing)] // a bench indexes and unwraps its own data

//! Criterion bench of one compensator call, `DriveCompensator::step` (the network's forward pass,
//! Eq. 12 with its bounds, the hold's law), in f64 and f32, with the paper's linear speed input and
//! with the arm's compressive speed map and torque gate. docs/guide/firmware.md has the figures
//! and the Cortex-M4 estimate.

use armsim_compensator::{
    CompensatorParams, DriveCompensator, FuzzyRule, FuzzyTable, NetScaling, NetworkInput,
    NeuronQuad, Real, ReferencePhase, RestBound, Sense, TorqueBounds, Weights, MAX_HIDDEN,
};
use criterion::{black_box, criterion_group, criterion_main, Criterion};

fn params<R: Real>(knee: bool) -> CompensatorParams<R> {
    let r = R::from_f64;
    let mut w = Weights {
        hidden: 4,
        hidden_weights: [[R::ZERO; 2]; MAX_HIDDEN],
        hidden_bias: [R::ZERO; MAX_HIDDEN],
        output_weights: [R::ZERO; MAX_HIDDEN],
        output_bias: r(-0.008),
        scaling: NetScaling {
            torque: r(0.44),
            velocity: r(1.74),
            friction: r(0.44),
            velocity_knee: knee.then(|| r(0.07)),
            torque_gate: knee.then(|| r(0.14)),
        },
    };
    let trained = [
        ([-1.22, -0.997], 1.27, -0.406),
        ([-0.0055, -1.01], 0.086, 0.073),
        ([-1.17, -0.926], -1.21, -0.420),
        ([-2.09, -6.31], 0.0148, -0.343),
    ];
    for (j, (hw, b, o)) in trained.into_iter().enumerate() {
        w.hidden_weights[j] = [r(hw[0]), r(hw[1])];
        w.hidden_bias[j] = r(b);
        w.output_weights[j] = r(o);
    }
    CompensatorParams {
        weights: w,
        bounds: TorqueBounds {
            torque_limit: r(1.2),
            friction_envelope: r(0.44),
            rest: Some(RestBound {
                loop_gain: r(0.95),
                speed: r(0.14),
                floor: r(0.5),
            }),
        },
        input: NetworkInput::Resulting,
        table: FuzzyTable::default(),
        rule: FuzzyRule::Evidence,
        hunting_step: None,
        initial_gain: [R::ONE, R::ONE],
    }
}

/// 256 control instants across rest, the stick-slip band and real speed, both senses, moving and
/// holding.
fn inputs<R: Real>() -> Vec<(R, R, R, ReferencePhase, Sense)> {
    (0..256)
        .map(|i| {
            let x = f64::from(i) / 256.0;
            let v = 2.0 * (x * 12.0).sin() * x * x;
            let phase = if i % 3 == 0 {
                ReferencePhase::Holding
            } else {
                ReferencePhase::Moving
            };
            let sense = if v >= 0.0 {
                Sense::Positive
            } else {
                Sense::Negative
            };
            let r = R::from_f64;
            (
                r(0.6 * (x * 7.0).cos()),
                r(v),
                r(0.2 - 0.1 * x),
                phase,
                sense,
            )
        })
        .collect()
}

/// The same network with two more neurons (`hidden = 6`, the default cycle's networks' width): a
/// quad and a rest of two.
fn six_neurons<R: Real>(mut p: CompensatorParams<R>) -> CompensatorParams<R> {
    let r = R::from_f64;
    let w = &mut p.weights;
    w.hidden = 6;
    w.hidden_weights[4] = [r(0.81), r(-2.4)];
    w.hidden_bias[4] = r(-0.35);
    w.output_weights[4] = r(0.12);
    w.hidden_weights[5] = [r(-0.27), r(3.1)];
    w.hidden_bias[5] = r(0.6);
    w.output_weights[5] = r(-0.09);
    p
}

fn bench_one<R: Real>(c: &mut Criterion, name: &str, knee: bool) {
    bench_params(c, name, params::<R>(knee));
}

fn bench_params<R: Real>(c: &mut Criterion, name: &str, params: CompensatorParams<R>) {
    let mut comp = DriveCompensator::new(params).unwrap();
    let data = inputs::<R>();
    let mut k = 0usize;
    c.bench_function(name, |b| {
        b.iter(|| {
            let (tc, v, load, phase, sense) = data[k & 255];
            k = k.wrapping_add(1);
            comp.step(black_box(tc), black_box(v), black_box(load), phase, sense)
        })
    });
}

/// What the step spends its time on: the C library's tanh, four a step (in the hidden layer's four
/// neurons), and asinh, one a step with the speed map (std's f64::tanh is the C library's on this
/// platform).
fn bench_math(c: &mut Criterion) {
    let xs: Vec<f64> = (0..256).map(|i| (f64::from(i) - 128.0) / 40.0).collect();
    let mut k = 0usize;
    c.bench_function("tanh_f64_x4", |b| {
        b.iter(|| {
            let x = xs[k & 255];
            k = k.wrapping_add(1);
            black_box(x).tanh()
                + black_box(x + 0.1).tanh()
                + black_box(x + 0.2).tanh()
                + black_box(x + 0.3).tanh()
        })
    });
    // Four neurons (pre-activation, tanh, output sum) one by one, and through
    // `Real::four_neurons` (one AVX2 pass where it is the C library's tanh: the forward pass's way).
    let w = [
        [-1.22, -0.997],
        [-0.0055, -1.01],
        [-1.17, -0.926],
        [-2.09, -6.31],
    ];
    let (bias, out) = (
        [1.27, 0.086, -1.21, 0.0148],
        [-0.406, 0.073, -0.420, -0.343],
    );
    let quad = NeuronQuad {
        weights: &w,
        bias: &bias,
        output: &out,
    };
    c.bench_function("four_neurons_f64_one_by_one", |b| {
        b.iter(|| {
            let x = [black_box(xs[k & 255]), black_box(0.3)];
            k = k.wrapping_add(1);
            quad.add_one_by_one(black_box(-0.008), x)
        })
    });
    c.bench_function("four_neurons_f64_lanes", |b| {
        b.iter(|| {
            let x = [black_box(xs[k & 255]), black_box(0.3)];
            k = k.wrapping_add(1);
            <f64 as Real>::four_neurons(black_box(-0.008), x, quad)
        })
    });
    // The same four neurons in f32 (`Real::four_neurons`: one SSE4.1 pass where it is the C
    // library's tanhf).
    let w32 = w.map(|r| r.map(|v| v as f32));
    let (bias32, out32) = (bias.map(|v| v as f32), out.map(|v| v as f32));
    let quad32 = NeuronQuad {
        weights: &w32,
        bias: &bias32,
        output: &out32,
    };
    let xs32: Vec<f32> = xs.iter().map(|&v| v as f32).collect();
    c.bench_function("four_neurons_f32_one_by_one", |b| {
        b.iter(|| {
            let x = [black_box(xs32[k & 255]), black_box(0.3)];
            k = k.wrapping_add(1);
            quad32.add_one_by_one(black_box(-0.008), x)
        })
    });
    c.bench_function("four_neurons_f32_lanes", |b| {
        b.iter(|| {
            let x = [black_box(xs32[k & 255]), black_box(0.3)];
            k = k.wrapping_add(1);
            <f32 as Real>::four_neurons(black_box(-0.008), x, quad32)
        })
    });
    c.bench_function("asinh_f64", |b| {
        b.iter(|| {
            let x = xs[k & 255];
            k = k.wrapping_add(1);
            black_box(x).asinh()
        })
    });
}

fn bench(c: &mut Criterion) {
    bench_math(c);
    bench_one::<f64>(c, "step_f64_linear_speed", false);
    bench_one::<f32>(c, "step_f32_linear_speed", false);
    bench_one::<f64>(c, "step_f64_speed_map_and_gate", true);
    bench_one::<f32>(c, "step_f32_speed_map_and_gate", true);
    bench_params(
        c,
        "step_f64_six_neurons_speed_map",
        six_neurons(params::<f64>(true)),
    );
}

criterion_group!(benches, bench);
criterion_main!(benches);
