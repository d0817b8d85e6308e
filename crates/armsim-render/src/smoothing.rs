//! Edge smoothing of a read-back frame on the CPU, after the idea of FXAA: where a pixel's
//! neighbourhood has contrast, estimate the edge's direction from the luma of its four diagonal
//! neighbours and blend samples taken along that direction; keep the narrower blend when the wider
//! one leaves the neighbourhood's luma range (it crossed another edge).
//!
//! It runs on the CPU because the renderers it is for are CPUs: a software rasteriser (lavapipe,
//! llvmpipe) runs a fragment shader over SIMD lanes and pays for both sides of a branch, so a
//! full-screen pass costs every pixel the edge case (`armsim bench render`, lavapipe, 640×480 at
//! one sample: 175 fps bare, 74 with the former shader pass), where this loop skips the flat
//! pixels, most of a frame. Blending is on the sRGB-encoded bytes, as FXAA does.

/// Luma of an sRGB-encoded pixel ×256 (Rec. 601 weights, as FXAA): 0 to 65280.
fn luma(p: &[u8]) -> u16 {
    77 * p[0] as u16 + 150 * p[1] as u16 + 29 * p[2] as u16
}

/// Luma units per 1 (full white).
const LUMA_ONE: f32 = 65280.0;

/// Smooths the edges of the `width`×`height` RGBA8 frame `rgba` in place (`scratch` is reused
/// between frames). Alpha is left as it is. Returns how many pixels were on an edge.
pub fn smooth_edges(rgba: &mut [u8], width: usize, height: usize, scratch: &mut Scratch) -> usize {
    if width < 3 || height < 3 {
        return 0;
    }
    debug_assert_eq!(rgba.len(), width * height * 4);
    scratch.lumas.clear();
    scratch.lumas.extend(rgba.chunks_exact(4).map(luma));
    scratch.writes.clear();
    let lumas = &scratch.lumas[..];
    let src = &*rgba;
    // Bilinear sample at pixel coordinates (x, y), pixel centres at integers, clamped to the frame.
    let sample = |x: f32, y: f32| -> [f32; 3] {
        let x = x.clamp(0.0, (width - 1) as f32);
        let y = y.clamp(0.0, (height - 1) as f32);
        let (x0, y0) = (x as usize, y as usize);
        let (x1, y1) = ((x0 + 1).min(width - 1), (y0 + 1).min(height - 1));
        let (fx, fy) = (x - x0 as f32, y - y0 as f32);
        let (a, b) = ((y0 * width + x0) * 4, (y0 * width + x1) * 4);
        let (c, d) = ((y1 * width + x0) * 4, (y1 * width + x1) * 4);
        [0, 1, 2].map(|k| {
            let top = src[a + k] as f32 * (1.0 - fx) + src[b + k] as f32 * fx;
            let bottom = src[c + k] as f32 * (1.0 - fx) + src[d + k] as f32 * fx;
            top * (1.0 - fy) + bottom * fy
        })
    };
    let luma3 = |c: &[f32; 3]| (77.0 * c[0] + 150.0 * c[1] + 29.0 * c[2]) / LUMA_ONE;
    // The contrast under which a neighbourhood is flat: 1/32 of full scale, or 1/8 of its
    // brightest luma.
    let floor = (0.0312 * LUMA_ONE) as u32;
    let contrast = |m: u16, nw: u16, ne: u16, sw: u16, se: u16| {
        let hi = m.max(nw).max(ne).max(sw).max(se) as u32;
        let lo = m.min(nw).min(ne).min(sw).min(se) as u32;
        hi - lo >= floor.max(hi / 8)
    };
    let mut row_flags = vec![false; width];
    for y in 0..height {
        let (north, here, south) = (
            &lumas[y.saturating_sub(1) * width..][..width],
            &lumas[y * width..][..width],
            &lumas[(y + 1).min(height - 1) * width..][..width],
        );
        // The neighbourhood's contrast for every pixel of the row, in a loop over slices the
        // compiler vectorises; the blend below runs on the pixels with contrast only.
        row_flags[0] = contrast(here[0], north[0], north[1], south[0], south[1]);
        row_flags[width - 1] = contrast(
            here[width - 1],
            north[width - 2],
            north[width - 1],
            south[width - 2],
            south[width - 1],
        );
        for (((flag, &m), n), s) in row_flags[1..width - 1]
            .iter_mut()
            .zip(&here[1..width - 1])
            .zip(north.windows(3))
            .zip(south.windows(3))
        {
            *flag = contrast(m, n[0], n[2], s[0], s[2]);
        }
        for x in (0..width).filter(|&x| row_flags[x]) {
            let (xw, xe) = (x.saturating_sub(1), (x + 1).min(width - 1));
            let (nw, ne, sw, se) = (north[xw], north[xe], south[xw], south[xe]);
            let hi = here[x].max(nw).max(ne).max(sw).max(se) as u32;
            let lo = here[x].min(nw).min(ne).min(sw).min(se) as u32;
            let f = |l: u16| l as f32 / LUMA_ONE;
            let (l_nw, l_ne, l_sw, l_se) = (f(nw), f(ne), f(sw), f(se));
            let (l_min, l_max) = (lo as f32 / LUMA_ONE, hi as f32 / LUMA_ONE);
            let dir = (
                -((l_nw + l_ne) - (l_sw + l_se)),
                (l_nw + l_sw) - (l_ne + l_se),
            );
            let reduce = ((l_nw + l_ne + l_sw + l_se) * 0.25 * 0.125).max(1.0 / 128.0);
            let scale = 1.0 / (dir.0.abs().min(dir.1.abs()) + reduce);
            let dir = (
                (dir.0 * scale).clamp(-8.0, 8.0),
                (dir.1 * scale).clamp(-8.0, 8.0),
            );
            let (cx, cy) = (x as f32, y as f32);
            let along = |f: f32| sample(cx + dir.0 * f, cy + dir.1 * f);
            let (a, b) = (along(1.0 / 3.0 - 0.5), along(2.0 / 3.0 - 0.5));
            let narrow = [0, 1, 2].map(|k| 0.5 * (a[k] + b[k]));
            let (c, d) = (along(-0.5), along(0.5));
            let wide = [0, 1, 2].map(|k| 0.5 * narrow[k] + 0.25 * (c[k] + d[k]));
            let l_wide = luma3(&wide);
            let chosen = if l_wide < l_min || l_wide > l_max {
                narrow
            } else {
                wide
            };
            scratch.writes.push((
                y * width + x,
                chosen.map(|v| v.round().clamp(0.0, 255.0) as u8),
            ));
        }
    }
    // Written after every sample was taken, so that samples read the frame as rendered.
    for &(i, rgb) in &scratch.writes {
        rgba[i * 4..i * 4 + 3].copy_from_slice(&rgb);
    }
    scratch.writes.len()
}

/// Buffers [`smooth_edges`] reuses between frames.
#[derive(Debug, Default)]
pub struct Scratch {
    lumas: Vec<u16>,
    writes: Vec<(usize, [u8; 3])>,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(width: usize, height: usize, f: impl Fn(usize, usize) -> u8) -> Vec<u8> {
        let mut v = Vec::with_capacity(width * height * 4);
        for y in 0..height {
            for x in 0..width {
                let g = f(x, y);
                v.extend_from_slice(&[g, g, g, 255]);
            }
        }
        v
    }

    /// A flat frame and a smooth ramp (contrast under the threshold everywhere) are unchanged.
    #[test]
    fn flat_and_gentle_frames_are_unchanged() {
        let mut s = Scratch::default();
        for f in [
            frame(32, 24, |_, _| 128),
            frame(32, 24, |x, _| 100 + x as u8),
        ] {
            let mut g = f.clone();
            smooth_edges(&mut g, 32, 24, &mut s);
            assert_eq!(g, f);
        }
    }

    /// A hard diagonal edge (black below y = x/2, white above) gets intermediate values along it,
    /// only within a pixel or two of it, and stays within the two colours; away from it nothing
    /// changes.
    #[test]
    fn a_staircase_edge_gets_intermediate_values_near_it_only() {
        let (w, h) = (64, 48);
        let edge = |x: usize, y: usize| if 2 * y > x { 0 } else { 255 };
        let f = frame(w, h, edge);
        let mut g = f.clone();
        smooth_edges(&mut g, w, h, &mut Scratch::default());
        let mut blended = 0;
        for y in 0..h {
            for x in 0..w {
                let (a, b) = (f[(y * w + x) * 4], g[(y * w + x) * 4]);
                if a != b {
                    // Distance to the line 2y = x, in pixels.
                    let d = (2.0 * y as f64 - x as f64).abs() / 5f64.sqrt();
                    assert!(
                        d <= 2.0,
                        "pixel ({x}, {y}) changed {a} -> {b} {d:.2} px from the edge"
                    );
                    blended += 1;
                }
                assert_eq!(g[(y * w + x) * 4 + 3], 255);
            }
        }
        assert!(
            blended >= w / 2,
            "{blended} pixels blended along a {w}-pixel edge"
        );
    }
}
