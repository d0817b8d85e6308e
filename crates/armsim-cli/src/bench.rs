//! `armsim bench dynamics [URDF] [--json]`: nanoseconds per call of FK, RNEA, gravity, CRBA, ABA.

use std::time::Instant;

use armsim_dynamics::*;
use armsim_model::RobotModel;
use nalgebra::{DMatrix, Vector3};
use serde_json::json;

fn states(n: usize, count: usize) -> Vec<(Vec<f64>, Vec<f64>, Vec<f64>)> {
    let mut rng = armsim_control::SplitMix64::new(11);
    (0..count)
        .map(|_| {
            let mut v = |s: f64| (0..n).map(|_| rng.range(-s, s)).collect::<Vec<f64>>();
            (v(3.0), v(2.0), v(5.0))
        })
        .collect()
}

/// Median over 15 batches of the time per call \[ns\].
fn time_ns(mut f: impl FnMut(usize)) -> f64 {
    let per_batch = 20_000;
    for i in 0..per_batch {
        f(i);
    }
    let mut samples: Vec<f64> = (0..15)
        .map(|_| {
            let t = Instant::now();
            for i in 0..per_batch {
                f(i);
            }
            t.elapsed().as_nanos() as f64 / per_batch as f64
        })
        .collect();
    samples.sort_by(|a, b| a.total_cmp(b));
    samples[samples.len() / 2]
}

/// Runs the benchmark.
pub fn bench_dynamics(model: &RobotModel) -> serde_json::Value {
    let mb = Multibody::new(model, Vector3::from(DEFAULT_GRAVITY));
    let mut ws = mb.workspace();
    let n = mb.n;
    let st = states(n, 64);
    let mut out = vec![0.0; n];
    let mut m = DMatrix::zeros(n, n);
    // 64 states: the index is a mask, as the C++ side of the comparison does.
    let pick = |i: usize| &st[i & 63];
    let fk = time_ns(|i| {
        forward_kinematics(&mb, &mut ws, &pick(i).0);
        std::hint::black_box(&ws.world);
    });
    let rnea_ns = time_ns(|i| {
        let (q, qd, qdd) = pick(i);
        rnea(&mb, &mut ws, q, qd, qdd, &mut out);
        std::hint::black_box(&out);
    });
    let gravity_ns = time_ns(|i| {
        gravity(&mb, &mut ws, &pick(i).0, &mut out);
        std::hint::black_box(&out);
    });
    let crba_ns = time_ns(|i| {
        crba(&mb, &mut ws, &pick(i).0, &mut m);
        std::hint::black_box(&m);
    });
    let tau = vec![1.0; n];
    let aba_ns = time_ns(|i| {
        let (q, qd, _) = pick(i);
        aba(&mb, &mut ws, q, qd, &tau, &mut out);
        std::hint::black_box(&out);
    });
    json!({"fk_ns": fk, "rnea_ns": rnea_ns, "gravity_ns": gravity_ns, "crba_ns": crba_ns, "aba_ns": aba_ns})
}
