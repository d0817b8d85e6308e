//! The end effector's recent path drawn over a frame: a fading polyline in screen space.

use crate::image::Image;

/// The end-effector trail's colour (sRGB): an orange that neither the arm's greys nor the ghost's
/// cyan use.
pub const TRAIL_COLOR: [u8; 3] = [255, 140, 0];

/// Draws the polyline through `points` \[px\] in [`TRAIL_COLOR`], `width` pixels wide, its opacity
/// rising from a fifth at the first point to full at the last (the trail fades with age). Points off
/// the frame are clipped per pixel.
pub fn draw_trail(img: &mut Image, points: &[(f32, f32)], width: f32) {
    let (iw, ih) = (img.width as i32, img.height as i32);
    let r = (width / 2.0).max(0.5);
    let n = points.len();
    for (i, w) in points.windows(2).enumerate() {
        let ((x0, y0), (x1, y1)) = (w[0], w[1]);
        let alpha = 0.2 + 0.8 * (i + 1) as f32 / (n - 1).max(1) as f32;
        let (dx, dy) = (x1 - x0, y1 - y0);
        let len2 = dx * dx + dy * dy;
        let (lo_x, hi_x) = (x0.min(x1) - r, x0.max(x1) + r);
        let (lo_y, hi_y) = (y0.min(y1) - r, y0.max(y1) + r);
        if hi_x < 0.0 || hi_y < 0.0 || lo_x >= iw as f32 || lo_y >= ih as f32 {
            continue;
        }
        for py in (lo_y.floor().max(0.0) as i32)..=(hi_y.ceil().min(ih as f32 - 1.0) as i32) {
            for px in (lo_x.floor().max(0.0) as i32)..=(hi_x.ceil().min(iw as f32 - 1.0) as i32) {
                let (cx, cy) = (px as f32 + 0.5, py as f32 + 0.5);
                let t = if len2 > 0.0 {
                    (((cx - x0) * dx + (cy - y0) * dy) / len2).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                let (ex, ey) = (x0 + t * dx - cx, y0 + t * dy - cy);
                let d = (ex * ex + ey * ey).sqrt();
                // One pixel of anti-aliased edge.
                let a = alpha * (r + 0.5 - d).clamp(0.0, 1.0);
                if a <= 0.0 {
                    continue;
                }
                let k = ((py * iw + px) * 4) as usize;
                for (c, &t) in img.rgba[k..k + 3].iter_mut().zip(&TRAIL_COLOR) {
                    let v = *c as f32;
                    *c = (v + (t as f32 - v) * a).round() as u8;
                }
            }
        }
    }
}
