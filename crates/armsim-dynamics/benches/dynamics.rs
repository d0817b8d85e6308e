//! Criterion benches of FK, RNEA, gravity, CRBA and ABA on the default robot (UR5), and of the
//! joint transforms' sines and cosines that each of them starts with.

use armsim_dynamics::*;
use armsim_model::{load_urdf, LoadOptions};
use criterion::{black_box, criterion_group, criterion_main, Criterion};
use nalgebra::{DMatrix, Vector3};

fn bench(c: &mut Criterion) {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../robots/ur5/robot.urdf");
    let model = load_urdf(path.as_ref(), &LoadOptions::default()).unwrap();
    let mb = Multibody::new(&model, Vector3::from(DEFAULT_GRAVITY));
    let mut ws = mb.workspace();
    let q = [0.3, -1.1, 0.9, -0.4, 0.6, 0.2];
    let qd = [0.5, -0.3, 0.4, 1.0, -0.8, 0.6];
    let qdd = [1.0, 2.0, -1.5, 0.5, 0.3, -0.2];
    let mut out = [0.0; 6];
    let mut m = DMatrix::zeros(6, 6);
    c.bench_function("fk", |b| {
        b.iter(|| forward_kinematics(&mb, &mut ws, black_box(&q)))
    });
    c.bench_function("rnea", |b| {
        b.iter(|| rnea(&mb, &mut ws, black_box(&q), &qd, &qdd, &mut out))
    });
    c.bench_function("gravity", |b| {
        b.iter(|| gravity(&mb, &mut ws, black_box(&q), &mut out))
    });
    c.bench_function("crba", |b| {
        b.iter(|| crba(&mb, &mut ws, black_box(&q), &mut m))
    });
    // What every algorithm above pays before its first product: one sine and cosine per joint
    // (FK, RNEA, gravity and CRBA all start from the joint transforms).
    c.bench_function("sincos_per_joint", |b| {
        b.iter(|| {
            let mut acc = 0.0;
            for &x in black_box(&q) {
                let (s, c) = libm::sincos(x);
                acc += s + c;
            }
            acc
        })
    });
    c.bench_function("aba", |b| {
        b.iter(|| aba(&mb, &mut ws, black_box(&q), &qd, &qdd, &mut out))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
