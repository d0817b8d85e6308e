//! RGBA8 frames to I420 (the encoder's input): whole, or frame after frame converting only what
//! changed.

use crate::image::Image;

/// RGBA8 (sRGB-encoded, full range) to I420, BT.709 limited range (Y 16-235, UV 16-240), each
/// chroma sample the mean of its 2×2 block. `width` and `height` are even (as
/// [`crate::video::VideoConfig`] requires).
pub fn rgba_to_i420(rgba: &[u8], width: usize, height: usize, out: &mut Vec<u8>) {
    rgba_parts_to_i420(&[(rgba, width)], height, out);
}

/// As [`rgba_to_i420`], of a frame given as `parts` side by side, left to right: (RGBA8 bytes,
/// width), each `height` rows and of even width. The parts are read where they are: the frame is
/// never composed.
pub fn rgba_parts_to_i420(parts: &[(&[u8], usize)], height: usize, out: &mut Vec<u8>) {
    let width: usize = parts.iter().map(|p| p.1).sum();
    debug_assert!(
        height.is_multiple_of(2)
            && parts
                .iter()
                .all(|(rgba, w)| w.is_multiple_of(2) && rgba.len() == w * height * 4)
    );
    let (cw, ch) = (width / 2, height / 2);
    out.clear();
    out.resize(width * height + 2 * cw * ch, 0);
    let (y_plane, uv) = out.split_at_mut(width * height);
    let (u_plane, v_plane) = uv.split_at_mut(cw * ch);
    // One pass over each pair of rows: the four lumas and the chroma of every 2×2 block, reading the
    // frame once (it arrives cold from the rendering thread; two passes took twice as long).
    for (cy, ((ys, ur), vr)) in y_plane
        .chunks_exact_mut(2 * width)
        .zip(u_plane.chunks_exact_mut(cw))
        .zip(v_plane.chunks_exact_mut(cw))
        .enumerate()
    {
        let (y0, y1) = ys.split_at_mut(width);
        let mut x0 = 0;
        for &(rgba, w) in parts {
            let row = w * 4;
            convert_block(
                &rgba[2 * cy * row..(2 * cy + 1) * row],
                &rgba[(2 * cy + 1) * row..(2 * cy + 2) * row],
                &mut y0[x0..x0 + w],
                &mut y1[x0..x0 + w],
                &mut ur[x0 / 2..(x0 + w) / 2],
                &mut vr[x0 / 2..(x0 + w) / 2],
            );
            x0 += w;
        }
    }
}

/// Two rows of RGBA8 pixels (`r0`, `r1`, an even count) to their lumas (`y0`, `y1`) and the
/// chroma of their 2×2 blocks (`u`, `v`).
#[inline]
fn convert_block(r0: &[u8], r1: &[u8], y0: &mut [u8], y1: &mut [u8], u: &mut [u8], v: &mut [u8]) {
    // BT.709: Y = 0.2126 R + 0.7152 G + 0.0722 B; scaled to 219/255 (Y) and 224/255 (C), in
    // 16.16 fixed point.
    const YR: i32 = (0.2126 * 219.0 / 255.0 * 65536.0) as i32;
    const YG: i32 = (0.7152 * 219.0 / 255.0 * 65536.0) as i32;
    const YB: i32 = (0.0722 * 219.0 / 255.0 * 65536.0) as i32;
    const UR: i32 = (-0.2126 / 1.8556 * 224.0 / 255.0 * 65536.0) as i32;
    const UG: i32 = (-0.7152 / 1.8556 * 224.0 / 255.0 * 65536.0) as i32;
    const UB: i32 = (0.5 * 224.0 / 255.0 * 65536.0) as i32;
    const VR: i32 = (0.5 * 224.0 / 255.0 * 65536.0) as i32;
    const VG: i32 = (-0.7152 / 1.5748 * 224.0 / 255.0 * 65536.0) as i32;
    const VB: i32 = (-0.0722 / 1.5748 * 224.0 / 255.0 * 65536.0) as i32;
    let luma = |p: &[u8]| {
        (((YR * p[0] as i32 + YG * p[1] as i32 + YB * p[2] as i32 + 32768) >> 16) + 16) as u8
    };
    for (((((a, b), ya), yb), u), v) in r0
        .chunks_exact(8)
        .zip(r1.chunks_exact(8))
        .zip(y0.chunks_exact_mut(2))
        .zip(y1.chunks_exact_mut(2))
        .zip(u.iter_mut())
        .zip(v.iter_mut())
    {
        ya[0] = luma(&a[..4]);
        ya[1] = luma(&a[4..]);
        yb[0] = luma(&b[..4]);
        yb[1] = luma(&b[4..]);
        let sum = |k: usize| a[k] as i32 + a[4 + k] as i32 + b[k] as i32 + b[4 + k] as i32;
        let (r, g, b) = (sum(0), sum(1), sum(2));
        // The sums are 4× the mean: shift by 18 instead of 16.
        let cu = ((UR * r + UG * g + UB * b + (1 << 17)) >> 18) + 128;
        let cv = ((VR * r + VG * g + VB * b + (1 << 17)) >> 18) + 128;
        *u = cu.clamp(16, 240) as u8;
        *v = cv.clamp(16, 240) as u8;
    }
}

/// Columns of a tile that [`I420Converter`] compares and converts as one \[px\] (even).
const TILE: usize = 32;

/// Converts a video's frames one after the other ([`rgba_parts_to_i420`]), converting again only
/// the tiles (two rows by [`TILE`] columns of a part) whose pixels differ from the frame before:
/// a video of a robot on a still stage changes in a small part of each frame. The output is the
/// same as converting every frame whole.
#[derive(Debug, Default)]
pub struct I420Converter {
    previous: Vec<Image>,
    yuv: Vec<u8>,
    tiles: u64,
    converted: u64,
}

impl I420Converter {
    /// The next frame, given as `parts` side by side (as [`rgba_parts_to_i420`]), into `out`.
    pub fn convert(&mut self, parts: Vec<Image>, out: &mut Vec<u8>) {
        let height = parts.first().map_or(0, |p| p.height as usize);
        let shape = |f: &[Image]| f.iter().map(|p| (p.width, p.height)).collect::<Vec<_>>();
        let width: usize = parts.iter().map(|p| p.width as usize).sum();
        let (cw, ch) = (width / 2, height / 2);
        let tiles_per_rows: usize = parts
            .iter()
            .map(|p| (p.width as usize).div_ceil(TILE))
            .sum();
        self.tiles += (tiles_per_rows * ch) as u64;
        if shape(&parts) != shape(&self.previous) {
            let views: Vec<(&[u8], usize)> = parts
                .iter()
                .map(|p| (p.rgba.as_slice(), p.width as usize))
                .collect();
            rgba_parts_to_i420(&views, height, &mut self.yuv);
            self.converted += (tiles_per_rows * ch) as u64;
        } else {
            let (y_plane, uv) = self.yuv.split_at_mut(width * height);
            let (u_plane, v_plane) = uv.split_at_mut(cw * ch);
            let mut x0 = 0;
            for (part, before) in parts.iter().zip(&self.previous) {
                let w = part.width as usize;
                let row = w * 4;
                for cy in 0..ch {
                    let (r0, r1) = (2 * cy * row, (2 * cy + 1) * row);
                    for tx in (0..w).step_by(TILE) {
                        let tw = TILE.min(w - tx);
                        let (a, b) = (
                            r0 + tx * 4..r0 + (tx + tw) * 4,
                            r1 + tx * 4..r1 + (tx + tw) * 4,
                        );
                        if part.rgba[a.clone()] == before.rgba[a.clone()]
                            && part.rgba[b.clone()] == before.rgba[b.clone()]
                        {
                            continue;
                        }
                        self.converted += 1;
                        let (ya, yb) =
                            y_plane[2 * cy * width..(2 * cy + 2) * width].split_at_mut(width);
                        let c = cy * cw + (x0 + tx) / 2;
                        convert_block(
                            &part.rgba[a],
                            &part.rgba[b],
                            &mut ya[x0 + tx..x0 + tx + tw],
                            &mut yb[x0 + tx..x0 + tx + tw],
                            &mut u_plane[c..c + tw / 2],
                            &mut v_plane[c..c + tw / 2],
                        );
                    }
                }
                x0 += w;
            }
        }
        out.clear();
        out.extend_from_slice(&self.yuv);
        self.previous = parts;
    }

    /// Of the tiles of every frame so far, the share converted (1 when every frame changed
    /// everywhere).
    pub fn converted_share(&self) -> f64 {
        self.converted as f64 / self.tiles.max(1) as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A `w`×`h` frame of varied bytes.
    fn patterned(w: u32, h: u32, seed: usize) -> Image {
        Image {
            width: w,
            height: h,
            rgba: (0..(w * h * 4) as usize)
                .map(|i| ((i * 31 + seed * 17) % 253) as u8)
                .collect(),
        }
    }

    /// A frame given as parts side by side converts exactly as the composed frame does.
    #[test]
    fn parts_side_by_side_convert_as_the_whole_frame() {
        let parts = [patterned(6, 4, 1), patterned(4, 4, 2), patterned(8, 4, 3)];
        let whole = Image::side_by_side(&parts);
        assert_eq!((whole.width, whole.height), (18, 4));
        let mut a = Vec::new();
        rgba_to_i420(&whole.rgba, 18, 4, &mut a);
        let views: Vec<(&[u8], usize)> = parts
            .iter()
            .map(|p| (p.rgba.as_slice(), p.width as usize))
            .collect();
        let mut b = Vec::new();
        rgba_parts_to_i420(&views, 4, &mut b);
        assert_eq!(a, b);
    }

    /// Frame after frame, converting only the tiles that changed gives what converting each frame
    /// whole gives: changes inside a tile, across a tile's edge, in one part only, in the last
    /// (narrower) tile of a row; a change of shape converts whole; and unchanged tiles are skipped.
    #[test]
    fn converting_what_changed_matches_converting_whole_frames() {
        let poke = |img: &mut Image, x: usize, y: usize, v: u8| {
            let i = (y * img.width as usize + x) * 4;
            img.rgba[i..i + 3].copy_from_slice(&[v, 255 - v, v / 2]);
        };
        let mut frames = vec![vec![patterned(70, 6, 1), patterned(40, 6, 2)]];
        let mut f = frames[0].clone();
        poke(&mut f[0], 3, 1, 200);
        poke(&mut f[0], 31, 4, 10);
        poke(&mut f[0], 32, 4, 90);
        frames.push(f.clone());
        poke(&mut f[1], 39, 5, 77);
        poke(&mut f[0], 69, 0, 1);
        frames.push(f.clone());
        frames.push(f.clone());
        frames.push(vec![patterned(40, 6, 3), patterned(70, 6, 4)]);
        let mut converter = I420Converter::default();
        for (k, frame) in frames.into_iter().enumerate() {
            let views: Vec<(&[u8], usize)> = frame
                .iter()
                .map(|p| (p.rgba.as_slice(), p.width as usize))
                .collect();
            let mut whole = Vec::new();
            rgba_parts_to_i420(&views, 6, &mut whole);
            let mut incremental = Vec::new();
            converter.convert(frame, &mut incremental);
            assert_eq!(incremental, whole, "frame {k}");
        }
        // Tiles per frame: 3 + 2 per pair of rows, 3 pairs: 15. Converted: 15, then 3 (the first
        // part's tile 0 of rows 0-1, tiles 0 and 1 of rows 4-5), then 2, 0 and 15.
        let share = converter.converted_share();
        assert!((share - 35.0 / 75.0).abs() < 1e-12, "{share}");
    }
}
