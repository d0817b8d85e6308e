//! A caption burnt into video frames (time, mode, repetition): glyphs of the bundled DejaVu Sans
//! rasterised once each by ab_glyph, blended over a dark band in the frame's top-left corner.

use std::collections::HashMap;

use ab_glyph::{Font, FontRef, PxScale, ScaleFont};

use crate::image::Image;

static FONT: &[u8] = include_bytes!("../../../assets/fonts/DejaVuSans.ttf");

struct Glyph {
    /// Coverage, row-major, `w × h`.
    coverage: Vec<f32>,
    w: i32,
    h: i32,
    /// Offset of the bitmap from the pen position (x) and the baseline (y) \[px\].
    dx: i32,
    dy: i32,
    advance: f32,
}

/// Draws one line of text; glyphs are cached per character.
pub struct Caption {
    font: FontRef<'static>,
    scale: PxScale,
    cache: HashMap<char, Glyph>,
}

impl Caption {
    /// Text `px` pixels high (ascent to descent).
    pub fn new(px: f32) -> Self {
        Caption {
            font: FontRef::try_from_slice(FONT).expect("the bundled font parses"),
            scale: PxScale::from(px.max(6.0)),
            cache: HashMap::new(),
        }
    }

    /// The caption size for a frame `height` pixels high: 1/30 of it, at least 11 px.
    pub fn for_height(height: u32) -> Self {
        Caption::new((height as f32 / 30.0).max(11.0))
    }

    fn glyph(&mut self, c: char) -> &Glyph {
        let font = &self.font;
        let scale = self.scale;
        self.cache.entry(c).or_insert_with(|| {
            let scaled = font.as_scaled(scale);
            let id = font.glyph_id(c);
            let advance = scaled.h_advance(id);
            let glyph = id.with_scale_and_position(scale, ab_glyph::point(0.0, 0.0));
            match font.outline_glyph(glyph) {
                Some(outline) => {
                    let b = outline.px_bounds();
                    let (w, h) = (b.width().ceil() as i32, b.height().ceil() as i32);
                    let mut coverage = vec![0.0; (w.max(0) * h.max(0)) as usize];
                    outline.draw(|x, y, a| {
                        let i = (y as i32 * w + x as i32) as usize;
                        if i < coverage.len() {
                            coverage[i] = a;
                        }
                    });
                    Glyph {
                        coverage,
                        w,
                        h,
                        dx: b.min.x.floor() as i32,
                        dy: b.min.y.floor() as i32,
                        advance,
                    }
                }
                None => Glyph {
                    coverage: Vec::new(),
                    w: 0,
                    h: 0,
                    dx: 0,
                    dy: 0,
                    advance,
                },
            }
        })
    }

    /// Draws `text` in white on a translucent dark band at the top-left of `img`.
    pub fn draw(&mut self, img: &mut Image, text: &str) {
        let ascent = self.font.as_scaled(self.scale).ascent();
        let descent = self.font.as_scaled(self.scale).descent();
        let pad = (self.scale.y * 0.35).round() as i32;
        let width: f32 = text.chars().map(|c| self.glyph(c).advance).sum();
        let band_w = width.ceil() as i32 + 2 * pad;
        let band_h = (ascent - descent).ceil() as i32 + 2 * pad;
        let (iw, ih) = (img.width as i32, img.height as i32);
        let margin = pad;
        for y in margin..(margin + band_h).min(ih) {
            for x in margin..(margin + band_w).min(iw) {
                let i = ((y * iw + x) * 4) as usize;
                for k in 0..3 {
                    img.rgba[i + k] = (img.rgba[i + k] as f32 * 0.45) as u8;
                }
            }
        }
        let baseline = margin + pad + ascent.round() as i32;
        let mut pen = (margin + pad) as f32;
        for c in text.chars() {
            let g = self.glyph(c);
            let x0 = pen.round() as i32 + g.dx;
            let y0 = baseline + g.dy;
            for gy in 0..g.h {
                for gx in 0..g.w {
                    let (x, y) = (x0 + gx, y0 + gy);
                    if x < 0 || y < 0 || x >= iw || y >= ih {
                        continue;
                    }
                    let a = g.coverage[(gy * g.w + gx) as usize].clamp(0.0, 1.0);
                    let i = ((y * iw + x) * 4) as usize;
                    for k in 0..3 {
                        let v = img.rgba[i + k] as f32;
                        img.rgba[i + k] = (v + (255.0 - v) * a) as u8;
                    }
                }
            }
            pen += g.advance;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn captions_darken_a_band_and_write_light_pixels_in_it() {
        let mut img = Image {
            width: 320,
            height: 120,
            rgba: vec![128; 320 * 120 * 4],
        };
        Caption::new(16.0).draw(&mut img, "t = 1.00 s");
        let bright = img.rgba.chunks(4).filter(|p| p[0] > 200).count();
        let dark = img.rgba.chunks(4).filter(|p| p[0] < 70).count();
        assert!(bright > 30 && dark > 500, "bright {bright}, dark {dark}");
        // Nothing drawn outside the band (bottom-right quarter untouched).
        assert_eq!(img.pixel(300, 110), [128, 128, 128, 128]);
        // Longer text covers more.
        let mut img2 = Image {
            width: 320,
            height: 120,
            rgba: vec![128; 320 * 120 * 4],
        };
        Caption::new(16.0).draw(&mut img2, "t = 1.00 s   nn_fuzzy   repetition 10");
        let bright2 = img2.rgba.chunks(4).filter(|p| p[0] > 200).count();
        assert!(bright2 > 2 * bright);
    }
}
