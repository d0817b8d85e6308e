//! The CPU smoothing pass (`--aa smooth`, the default on a software rasteriser) on a 640×480 frame
//! with a rendered frame's kind of edges: hard-edged shapes over thin grid lines on a flat sky,
//! 11,389 edge pixels (the published UR5's collision meshes over the ground grid at 640×480, as
//! scripts/compare_mujoco.py frames them, have 10,400-10,900). Figures: docs/measurements.md
//! (Rendering).

use armsim_render::smoothing::{smooth_edges, Scratch};
use criterion::{criterion_group, criterion_main, Criterion};

/// The frame: grey-blue sky, darker grid lines along two directions, two filled discs.
fn frame(width: usize, height: usize) -> Vec<u8> {
    let mut rgba = Vec::with_capacity(width * height * 4);
    for y in 0..height {
        for x in 0..width {
            let (fx, fy) = (x as f64, y as f64);
            let disc = |cx: f64, cy: f64, r: f64| (fx - cx).powi(2) + (fy - cy).powi(2) < r * r;
            let line =
                (x + y / 3).is_multiple_of(127) || (x + 2 * width - y / 2).is_multiple_of(163);
            let rgb = if disc(220.0, 260.0, 70.0) {
                [150, 152, 158]
            } else if disc(420.0, 200.0, 45.0) {
                [90, 92, 96]
            } else if y > height / 3 && line {
                [110, 114, 120]
            } else {
                [219, 226, 236]
            };
            rgba.extend_from_slice(&[rgb[0], rgb[1], rgb[2], 255]);
        }
    }
    rgba
}

fn smoothing(c: &mut Criterion) {
    let (w, h) = (640, 480);
    let src = frame(w, h);
    let mut scratch = Scratch::default();
    let mut rgba = src.clone();
    let edges = smooth_edges(&mut rgba, w, h, &mut scratch);
    eprintln!("{edges} edge pixels of {}", w * h);
    c.bench_function("smooth_edges 640x480", |b| {
        b.iter(|| {
            rgba.copy_from_slice(&src);
            smooth_edges(&mut rgba, w, h, &mut scratch)
        })
    });
}

criterion_group!(benches, smoothing);
criterion_main!(benches);
