//! The CPU smoothing pass (`--aa smooth`, the default on a software rasteriser) on a 640×480 frame
//! with a rendered frame's kind of edges: hard-edged shapes over thin grid lines on a flat sky,
//! 11,389 edge pixels (the published UR5's collision meshes over the ground grid at 640×480, as
//! scripts/compare_mujoco.py frames them, have 10,400-10,900). Two cases: the frame as the
//! renderer draws it for this pass (the discs covered, alpha 255; the ground and sky alpha 0, so
//! only the discs' edges are smoothed) and the same frame opaque (every contrast smoothed, as the
//! pass did before it left the ground alone). Figures: docs/measurements.md (Rendering).

use armsim_render::smoothing::{smooth_edges, Scratch};
use criterion::{criterion_group, criterion_main, Criterion};

/// The frame: grey-blue sky, darker grid lines along two directions, two filled discs (alpha
/// 255); everything else has alpha `ground_alpha`.
fn frame(width: usize, height: usize, ground_alpha: u8) -> Vec<u8> {
    let mut rgba = Vec::with_capacity(width * height * 4);
    for y in 0..height {
        for x in 0..width {
            let (fx, fy) = (x as f64, y as f64);
            let disc = |cx: f64, cy: f64, r: f64| (fx - cx).powi(2) + (fy - cy).powi(2) < r * r;
            let line =
                (x + y / 3).is_multiple_of(127) || (x + 2 * width - y / 2).is_multiple_of(163);
            let (rgb, a) = if disc(220.0, 260.0, 70.0) {
                ([150, 152, 158], 255)
            } else if disc(420.0, 200.0, 45.0) {
                ([90, 92, 96], 255)
            } else if y > height / 3 && line {
                ([110, 114, 120], ground_alpha)
            } else {
                ([219, 226, 236], ground_alpha)
            };
            rgba.extend_from_slice(&[rgb[0], rgb[1], rgb[2], a]);
        }
    }
    rgba
}

fn smoothing(c: &mut Criterion) {
    let (w, h) = (640, 480);
    for (name, ground_alpha) in [
        ("smooth_edges 640x480", 0),
        ("smooth_edges 640x480 opaque", 255),
    ] {
        let src = frame(w, h, ground_alpha);
        let mut scratch = Scratch::default();
        let mut rgba = src.clone();
        let edges = smooth_edges(&mut rgba, w, h, &mut scratch);
        eprintln!("{name}: {edges} edge pixels of {}", w * h);
        c.bench_function(name, |b| {
            b.iter(|| {
                rgba.copy_from_slice(&src);
                smooth_edges(&mut rgba, w, h, &mut scratch)
            })
        });
    }
}

criterion_group!(benches, smoothing);
criterion_main!(benches);
