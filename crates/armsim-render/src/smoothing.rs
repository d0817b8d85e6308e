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
//!
//! Only geometry edges are smoothed, as 4× MSAA smooths only where triangles cover a pixel in part:
//! the renderer draws the ground and the background with alpha 0 and the robot (and the ghost)
//! with alpha above 0, and a pixel is smoothed only where it or one of its four diagonal
//! neighbours is covered. The ground's own contrast (grid lines, which its shader anti-aliases,
//! and shadow edges) is left as rasterised, as MSAA leaves it. Afterwards every pixel's alpha is
//! opaque. A frame that is opaque everywhere is smoothed wherever it has contrast.

/// Luma of an sRGB-encoded pixel ×256 (Rec. 601 weights, as FXAA): 0 to 65280.
fn luma(p: &[u8]) -> u16 {
    77 * p[0] as u16 + 150 * p[1] as u16 + 29 * p[2] as u16
}

/// Luma units per 1 (full white).
const LUMA_ONE: f32 = 65280.0;

/// How far from a pixel the pass reads \[px\]: one for the contrast, and the blend's samples
/// along the edge at most 0.5 × 8 px away, bilinear (one more). A pixel's output depends on the
/// frame within this distance only.
pub const REACH_PX: u32 = 6;

/// Smooths the edges of the `width`×`height` RGBA8 frame `rgba` in place (`scratch` is reused
/// between frames), near pixels whose alpha is above 0 (see the module docs), and makes every
/// pixel opaque. Returns how many pixels were on an edge.
pub fn smooth_edges(rgba: &mut [u8], width: usize, height: usize, scratch: &mut Scratch) -> usize {
    if width < 3 || height < 3 {
        opaque(rgba);
        return 0;
    }
    debug_assert_eq!(rgba.len(), width * height * 4);
    let mut writes = std::mem::take(&mut scratch.writes);
    writes.clear();
    smooth_into(
        rgba,
        width,
        height,
        (0, 0, width, height),
        scratch,
        |i, rgb| writes.push((i, rgb)),
    );
    // Written after every sample was taken, so that samples read the frame as rendered.
    for &(i, rgb) in &writes {
        rgba[i * 4..i * 4 + 3].copy_from_slice(&rgb);
    }
    opaque(rgba);
    let n = writes.len();
    scratch.writes = writes;
    n
}

/// The pixels of `src` (a `width`×`height` RGBA8 frame) in columns `x0..x1` and rows `y0..y1`,
/// smoothed as [`smooth_edges`] smooths the whole frame (opaque), written into the same place of
/// `dst` (a frame of the same size); `dst` elsewhere is left as it is. Returns how many pixels of the
/// region were on an edge. With `dst` holding `src` smoothed as it was before a change inside a
/// region R, smoothing R grown by [`REACH_PX`] gives exactly the new frame smoothed.
pub fn smooth_region(
    src: &[u8],
    dst: &mut [u8],
    width: usize,
    height: usize,
    (x0, y0, x1, y1): (usize, usize, usize, usize),
    scratch: &mut Scratch,
) -> usize {
    debug_assert_eq!(src.len(), width * height * 4);
    debug_assert_eq!(dst.len(), src.len());
    let (x1, y1) = (x1.min(width), y1.min(height));
    if x0 >= x1 || y0 >= y1 {
        return 0;
    }
    for y in y0..y1 {
        let row = (y * width + x0) * 4..(y * width + x1) * 4;
        dst[row.clone()].copy_from_slice(&src[row.clone()]);
        opaque(&mut dst[row]);
    }
    if width < 3 || height < 3 {
        return 0;
    }
    let mut n = 0;
    smooth_into(src, width, height, (x0, y0, x1, y1), scratch, |i, rgb| {
        dst[i * 4..i * 4 + 3].copy_from_slice(&rgb);
        n += 1;
    });
    n
}

/// Every pixel of the RGBA8 pixels `rgba` opaque.
fn opaque(rgba: &mut [u8]) {
    for p in rgba.chunks_exact_mut(4) {
        p[3] = 255;
    }
}

/// Bilinear sample of `src` at pixel coordinates (x, y), pixel centres at integers, clamped to
/// the frame: the four channels at once (alpha is not used), each lane computed as a scalar
/// would compute it, so that the compiler can use one SIMD register for a pixel.
#[inline(always)]
fn sample(src: &[u8], width: usize, height: usize, x: f32, y: f32) -> [f32; 4] {
    let x = x.clamp(0.0, (width - 1) as f32);
    let y = y.clamp(0.0, (height - 1) as f32);
    let (x0, y0) = (x as usize, y as usize);
    let (x1, y1) = ((x0 + 1).min(width - 1), (y0 + 1).min(height - 1));
    let (fx, fy) = (x - x0 as f32, y - y0 as f32);
    let pixel = |i: usize| -> [f32; 4] {
        let p: [u8; 4] = src[i * 4..i * 4 + 4].try_into().unwrap_or([0; 4]);
        p.map(f32::from)
    };
    let (a, b) = (pixel(y0 * width + x0), pixel(y0 * width + x1));
    let (c, d) = (pixel(y1 * width + x0), pixel(y1 * width + x1));
    let mut out = [0.0f32; 4];
    for k in 0..4 {
        let top = a[k] * (1.0 - fx) + b[k] * fx;
        let bottom = c[k] * (1.0 - fx) + d[k] * fx;
        out[k] = top * (1.0 - fy) + bottom * fy;
    }
    out
}

/// The smoothing of the region's edge pixels, each handed to `emit` with its index and colour.
fn smooth_into(
    src: &[u8],
    width: usize,
    height: usize,
    (x0, y0, x1, y1): (usize, usize, usize, usize),
    scratch: &mut Scratch,
    mut emit: impl FnMut(usize, [u8; 3]),
) {
    // Lumas of the region and a pixel around it, within the frame.
    let (lx0, ly0) = (x0.saturating_sub(1), y0.saturating_sub(1));
    let (lx1, ly1) = ((x1 + 1).min(width), (y1 + 1).min(height));
    let lw = lx1 - lx0;
    scratch.lumas.clear();
    scratch.lumas.resize(lw * (ly1 - ly0), 0);
    scratch.covered.clear();
    scratch.covered.resize(lw * (ly1 - ly0), false);
    scratch.spans.clear();
    for (cov, y) in scratch.covered.chunks_exact_mut(lw).zip(ly0..ly1) {
        let row = &src[(y * width + lx0) * 4..(y * width + lx1) * 4];
        for (c, p) in cov.iter_mut().zip(row.chunks_exact(4)) {
            *c = p[3] != 0;
        }
        // The row's covered columns, first to last (frame columns; empty: none).
        let first = cov.iter().position(|&c| c).map_or(usize::MAX, |i| lx0 + i);
        let last = cov.iter().rposition(|&c| c).map_or(0, |i| lx0 + i + 1);
        scratch.spans.push((first, last));
    }
    // Lumas where a flag or a blend can read them: within two rows and two columns of a covered
    // pixel (a flag is within one of it and reads one further). The rest are never read.
    let spans = &scratch.spans;
    for (r, out) in scratch.lumas.chunks_exact_mut(lw).enumerate() {
        let (first, last) = union(&spans[r.saturating_sub(2)..(r + 3).min(spans.len())]);
        let (c0, c1) = (
            first.saturating_sub(2).max(lx0),
            last.saturating_add(2).min(lx1),
        );
        if c0 >= c1 {
            continue;
        }
        let y = ly0 + r;
        let row = &src[(y * width + c0) * 4..(y * width + c1) * 4];
        for (o, p) in out[c0 - lx0..c1 - lx0].iter_mut().zip(row.chunks_exact(4)) {
            *o = luma(p);
        }
    }
    let rows = Rows {
        lumas: &scratch.lumas,
        covered: &scratch.covered,
        lx0,
        ly0,
        lw,
    };
    scratch.flags.clear();
    scratch.flags.resize(x1 - x0, false);
    let flags = &mut scratch.flags[..];
    for y in y0..y1 {
        let (yn, ys) = (y.saturating_sub(1), (y + 1).min(height - 1));
        // A pixel can be flagged only within a column of a covered pixel of the three rows.
        let (first, last) = union(&[yn, y, ys].map(|r| scratch.spans[r - ly0]));
        let (sx0, sx1) = (
            first.saturating_sub(1).max(x0),
            last.saturating_add(1).min(x1),
        );
        if sx0 >= sx1 {
            continue;
        }
        row_flags(
            &rows,
            (width, height),
            y,
            (sx0, sx1),
            &mut flags[sx0 - x0..sx1 - x0],
        );
        let (north, here, south) = (rows.lumas(yn), rows.lumas(y), rows.lumas(ys));
        let l = |x: usize| x - lx0;
        // The flagged pixels, found 16 flags at a time (most runs of a frame have none).
        let flagged = flags[sx0 - x0..sx1 - x0]
            .chunks(16)
            .enumerate()
            .flat_map(|(c, chunk)| {
                let any = chunk.iter().fold(false, |a, &f| a | f);
                chunk
                    .iter()
                    .enumerate()
                    .filter(move |&(_, &f)| any && f)
                    .map(move |(i, _)| sx0 + 16 * c + i)
            });
        for x in flagged {
            let (xw, xe) = (x.saturating_sub(1), (x + 1).min(width - 1));
            let around = [north[l(xw)], north[l(xe)], south[l(xw)], south[l(xe)]];
            emit(
                y * width + x,
                blend(src, (width, height), (x, y), here[l(x)], around),
            );
        }
    }
}

/// The columns `(first, end)` that any of `spans` covers, first to last (empty: `(usize::MAX, 0)`).
fn union(spans: &[(usize, usize)]) -> (usize, usize) {
    spans
        .iter()
        .fold((usize::MAX, 0), |(a, b), &(c, d)| (a.min(c), b.max(d)))
}

/// The lumas and coverage of the rows around a region, by frame row and column.
struct Rows<'a> {
    lumas: &'a [u16],
    covered: &'a [bool],
    /// The frame column and row of the first entry.
    lx0: usize,
    ly0: usize,
    /// Entries per row.
    lw: usize,
}

impl Rows<'_> {
    /// Row `y`'s lumas, indexed by the frame's column less `lx0`.
    fn lumas(&self, y: usize) -> &[u16] {
        &self.lumas[(y - self.ly0) * self.lw..][..self.lw]
    }

    /// Row `y`'s coverage, indexed as [`Rows::lumas`].
    fn covered(&self, y: usize) -> &[bool] {
        &self.covered[(y - self.ly0) * self.lw..][..self.lw]
    }
}

/// Whether each pixel of row `y`, columns `sx0..sx1`, is on an edge: its neighbourhood (itself
/// and its four diagonal neighbours) has contrast and a covered pixel. Into `flags` (one per column).
fn row_flags(
    rows: &Rows,
    (width, height): (usize, usize),
    y: usize,
    (sx0, sx1): (usize, usize),
    flags: &mut [bool],
) {
    let (yn, ys) = (y.saturating_sub(1), (y + 1).min(height - 1));
    let (north, here, south) = (rows.lumas(yn), rows.lumas(y), rows.lumas(ys));
    let (c_north, c_here, c_south) = (rows.covered(yn), rows.covered(y), rows.covered(ys));
    let l = |x: usize| x - rows.lx0;
    // The contrast under which a neighbourhood is flat: 1/32 of full scale, or 1/8 of its
    // brightest luma.
    let floor = (0.0312 * LUMA_ONE) as u32;
    let contrast = |m: u16, nw: u16, ne: u16, sw: u16, se: u16| {
        let hi = m.max(nw).max(ne).max(sw).max(se) as u32;
        let lo = m.min(nw).min(ne).min(sw).min(se) as u32;
        hi - lo >= floor.max(hi / 8)
    };
    let clamped = |x: usize| {
        let (xw, xe) = (x.saturating_sub(1), (x + 1).min(width - 1));
        let near = c_here[l(x)] | c_north[l(xw)] | c_north[l(xe)] | c_south[l(xw)] | c_south[l(xe)];
        near && contrast(
            here[l(x)],
            north[l(xw)],
            north[l(xe)],
            south[l(xw)],
            south[l(xe)],
        )
    };
    // Columns whose both neighbours are inside the frame.
    let (mx0, mx1) = (sx0.max(1), sx1.min(width - 1));
    // The neighbourhood's contrast for every pixel of the span, in loops over slices the
    // compiler vectorises; the blend runs on the pixels flagged only.
    if mx0 < mx1 {
        let f = &mut flags[mx0 - sx0..mx1 - sx0];
        for (((flag, &m), n), s) in f
            .iter_mut()
            .zip(&here[l(mx0)..l(mx1)])
            .zip(north[l(mx0) - 1..l(mx1) + 1].windows(3))
            .zip(south[l(mx0) - 1..l(mx1) + 1].windows(3))
        {
            *flag = contrast(m, n[0], n[2], s[0], s[2]);
        }
        // Only near covered pixels (the module docs).
        for (((flag, &c), n), s) in f
            .iter_mut()
            .zip(&c_here[l(mx0)..l(mx1)])
            .zip(c_north[l(mx0) - 1..l(mx1) + 1].windows(3))
            .zip(c_south[l(mx0) - 1..l(mx1) + 1].windows(3))
        {
            *flag &= c | n[0] | n[2] | s[0] | s[2];
        }
    }
    for x in (sx0..sx1).filter(|&x| x < mx0 || x >= mx1) {
        flags[x - sx0] = clamped(x);
    }
}

/// The smoothed colour of the edge pixel (x, y) of `src` (a `width`×`height` RGBA8 frame), from
/// its luma `m` and its diagonal neighbours' `[nw, ne, sw, se]`.
#[inline(always)]
fn blend(
    src: &[u8],
    (width, height): (usize, usize),
    (x, y): (usize, usize),
    m: u16,
    [nw, ne, sw, se]: [u16; 4],
) -> [u8; 3] {
    let hi = m.max(nw).max(ne).max(sw).max(se) as u32;
    let lo = m.min(nw).min(ne).min(sw).min(se) as u32;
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
    let along = |f: f32| sample(src, width, height, cx + dir.0 * f, cy + dir.1 * f);
    let (a, b) = (along(1.0 / 3.0 - 0.5), along(2.0 / 3.0 - 0.5));
    let mut narrow = [0.0f32; 4];
    for k in 0..4 {
        narrow[k] = 0.5 * (a[k] + b[k]);
    }
    let (c, d) = (along(-0.5), along(0.5));
    let mut wide = [0.0f32; 4];
    for k in 0..4 {
        wide[k] = 0.5 * narrow[k] + 0.25 * (c[k] + d[k]);
    }
    let l_wide = (77.0 * wide[0] + 150.0 * wide[1] + 29.0 * wide[2]) / LUMA_ONE;
    let chosen = if l_wide < l_min || l_wide > l_max {
        narrow
    } else {
        wide
    };
    // round() to the nearest byte, halves up: the samples are not negative, so v + 0.5 is
    // exact or rounds within the same integer, and `as` truncates (and saturates) as
    // round().clamp(0, 255) would, without a libm call.
    let byte = |v: f32| (v + 0.5) as u8;
    [byte(chosen[0]), byte(chosen[1]), byte(chosen[2])]
}

/// Buffers [`smooth_edges`] reuses between frames.
#[derive(Debug, Default)]
pub struct Scratch {
    lumas: Vec<u16>,
    /// Per pixel of the lumas' rows: whether geometry covers it (alpha above 0).
    covered: Vec<bool>,
    /// Per row of the lumas: its covered columns, first to last (frame columns, end exclusive).
    spans: Vec<(usize, usize)>,
    flags: Vec<bool>,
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

    /// The staircase edge drawn as ground (alpha 0, as the renderer draws the ground under this
    /// pass) is left as it is, made opaque; with one side covered (alpha 255 above the line, the
    /// robot's side), it is smoothed as the opaque frame is, to the byte.
    #[test]
    fn only_edges_near_covered_pixels_are_smoothed() {
        let (w, h) = (64, 48);
        let edge = |x: usize, y: usize| if 2 * y > x { 0 } else { 255 };
        let opaque_frame = frame(w, h, edge);
        let mut smoothed = opaque_frame.clone();
        smooth_edges(&mut smoothed, w, h, &mut Scratch::default());
        let with_alpha = |covered: &dyn Fn(usize, usize) -> bool| {
            let mut f = opaque_frame.clone();
            for y in 0..h {
                for x in 0..w {
                    f[(y * w + x) * 4 + 3] = if covered(x, y) { 255 } else { 0 };
                }
            }
            f
        };
        let mut ground = with_alpha(&|_, _| false);
        assert_eq!(smooth_edges(&mut ground, w, h, &mut Scratch::default()), 0);
        assert_eq!(
            ground, opaque_frame,
            "the ground is left as rasterised, opaque"
        );
        let mut half = with_alpha(&|x, y| 2 * y <= x);
        smooth_edges(&mut half, w, h, &mut Scratch::default());
        assert_eq!(half, smoothed);
    }

    /// A change inside a rectangle R, smoothed over R grown by [`REACH_PX`] into the smoothing of
    /// the frame before it, gives the new frame smoothed whole, byte for byte; the whole frame as
    /// a region is the whole frame smoothed.
    #[test]
    fn a_region_grown_by_the_reach_smooths_as_the_whole_frame() {
        let (w, h) = (96, 64);
        let before = frame(w, h, |x, y| if 2 * y > x { 20 } else { 230 });
        let mut s = Scratch::default();
        let mut smoothed_before = before.clone();
        smooth_edges(&mut smoothed_before, w, h, &mut s);
        // A rotated dark square drawn into R = columns 30..50, rows 20..40.
        let mut after = before.clone();
        for y in 20..40 {
            for x in 30..50 {
                let (u, v) = (x as f64 - 40.0, y as f64 - 30.0);
                if (u + v).abs() + (u - v).abs() < 18.0 {
                    after[(y * w + x) * 4..][..3].copy_from_slice(&[60, 10, 10]);
                }
            }
        }
        let mut whole = after.clone();
        smooth_edges(&mut whole, w, h, &mut s);
        let r = REACH_PX as usize;
        let mut region = smoothed_before.clone();
        smooth_region(
            &after,
            &mut region,
            w,
            h,
            (30 - r, 20 - r, 50 + r, 40 + r),
            &mut s,
        );
        assert_eq!(region, whole);
        // The reach is needed: one pixel less around the square leaves pixels behind.
        let mut short = smoothed_before.clone();
        smooth_region(&after, &mut short, w, h, (30, 20, 50, 40), &mut s);
        assert_ne!(short, whole);
        let mut all = vec![0u8; w * h * 4];
        smooth_region(&after, &mut all, w, h, (0, 0, w, h), &mut s);
        assert_eq!(all, whole);
    }
}
