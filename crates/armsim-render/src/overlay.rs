//! What is burnt into video frames: a caption (time, mode, repetition), glyphs of the bundled DejaVu
//! Sans rasterised once each by ab_glyph, blended over a dark band in the frame's top-left corner;
//! and [`ErrorChart`], a strip chart of each joint's tracking error over the last seconds with the
//! fuzzy dead band marked, in the bottom-left corner.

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

    /// Draws `text` in `color` (sRGB) with its top-left corner at (`x`, `y`), no band.
    pub fn draw_at(&mut self, img: &mut Image, text: &str, x: i32, y: i32, color: [u8; 3]) {
        let ascent = self.font.as_scaled(self.scale).ascent();
        let (iw, ih) = (img.width as i32, img.height as i32);
        let baseline = y + ascent.round() as i32;
        let mut pen = x as f32;
        for c in text.chars() {
            let g = self.glyph(c);
            let x0 = pen.round() as i32 + g.dx;
            let y0 = baseline + g.dy;
            for gy in 0..g.h {
                for gx in 0..g.w {
                    let (px, py) = (x0 + gx, y0 + gy);
                    if px < 0 || py < 0 || px >= iw || py >= ih {
                        continue;
                    }
                    let a = g.coverage[(gy * g.w + gx) as usize].clamp(0.0, 1.0);
                    let i = ((py * iw + px) * 4) as usize;
                    for (px, &c) in img.rgba[i..i + 3].iter_mut().zip(&color) {
                        let v = *px as f32;
                        *px = (v + (c as f32 - v) * a) as u8;
                    }
                }
            }
            pen += g.advance;
        }
    }

    /// The text's width \[px\].
    pub fn width(&mut self, text: &str) -> f32 {
        text.chars().map(|c| self.glyph(c).advance).sum()
    }

    /// The text's height (ascent to descent) \[px\].
    pub fn line_height(&self) -> f32 {
        let s = self.font.as_scaled(self.scale);
        s.ascent() - s.descent()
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
        self.draw_at(img, text, margin + pad, margin + pad, [255, 255, 255]);
    }
}

/// Colours of the joints' lines (sRGB), in joint order, repeating.
pub const CHART_COLORS: [[u8; 3]; 7] = [
    [255, 120, 80],
    [90, 200, 255],
    [140, 230, 110],
    [255, 210, 70],
    [220, 130, 255],
    [255, 150, 190],
    [170, 240, 230],
];
/// The dead-band marks' colour (sRGB).
pub const DEAD_BAND_COLOR: [u8; 3] = [255, 255, 255];

/// A sweep chart of tracking errors, `window` seconds across, one line per joint, on a
/// symmetric logarithmic axis (`sign(e)·ln(1 + |e|/e₀)`, e₀ = a fifth of the dead band) so that
/// degrees of PD alone and hundredths of the compensated joints both show; the dead band ±`dead_band`
/// is marked by two dotted lines, zero by a faint one. Like an oscilloscope it sweeps: a cursor moves
/// left to right over each `window`, with the current sweep behind it and the previous one ahead, so
/// that from frame to frame only the columns the cursor passed change (a scrolling chart changed
/// every pixel of it and made the H.264 video four times larger).
#[derive(Debug, Clone)]
pub struct ErrorChart {
    /// Seconds shown \[s\].
    pub window: f64,
    /// Half-width of the dead band \[deg\].
    pub dead_band: f64,
    /// The largest |e| the axis holds \[deg\] (the recording's largest, at least twice the dead band).
    pub full_scale: f64,
    /// Joint names, for the legend.
    pub joints: Vec<String>,
    /// The time the sweeps count from \[s\] (the recording's start).
    pub origin: f64,
}

/// An error chart's legend, as [`ErrorChart::legend`] lays it out.
#[derive(Debug, Clone, PartialEq)]
pub struct Legend {
    /// (joint, x offset \[px\], row under the title) of each name shown.
    pub names: Vec<(usize, i32, i32)>,
    /// "+N more" for the names that did not fit: (text, x offset, row).
    pub more: Option<(String, i32, i32)>,
    /// The legend's height, title included \[px\].
    pub height: i32,
}

/// Where the chart sits in a frame `width × height`: (x, y, w, h) \[px\].
pub fn chart_rect(width: u32, height: u32) -> (i32, i32, i32, i32) {
    let (w, h) = (width as i32, height as i32);
    let margin = (h / 60).max(4);
    let cw = (w * 2 / 5).max(40);
    let ch = (h / 4).max(30);
    (margin, h - ch - margin, cw, ch)
}

impl ErrorChart {
    /// The axis position of an error: −1 (bottom) … 1 (top).
    pub fn axis(&self, e_deg: f64) -> f64 {
        let e0 = self.dead_band / 5.0;
        let f = |x: f64| (1.0 + x.abs() / e0).ln();
        (e_deg.signum() * f(e_deg) / f(self.full_scale)).clamp(-1.0, 1.0)
    }

    /// The pixel row of an error inside a chart at `y0` of height `h` (plot area: below the legend).
    pub fn row(&self, e_deg: f64, y0: i32, h: i32, legend: i32) -> i32 {
        let top = y0 + legend;
        let half = (h - legend) as f64 / 2.0 - 2.0;
        let mid = top as f64 + (h - legend) as f64 / 2.0;
        (mid - self.axis(e_deg) * half).round() as i32
    }

    /// The chart's title for a chart `w` px wide: the first of its forms that fits (the sweep length
    /// dropped, then the words shortened, then the log axis's reach dropped, where they overflow).
    pub fn title(&self, caption: &mut Caption, w: i32) -> String {
        let forms = [
            format!(
                "e [deg], {:.0} s sweeps, dead band ±{}° (log axis to ±{:.2}°)",
                self.window, self.dead_band, self.full_scale
            ),
            format!(
                "e [deg], dead band ±{}° (log axis to ±{:.2}°)",
                self.dead_band, self.full_scale
            ),
            format!(
                "e [deg], band ±{}°, log to ±{:.2}°",
                self.dead_band, self.full_scale
            ),
            format!("e [deg], dead band ±{}°", self.dead_band),
        ];
        let last = forms[forms.len() - 1].clone();
        forms
            .into_iter()
            .find(|f| caption.width(f).ceil() as i32 <= w - 6)
            .unwrap_or(last)
    }

    /// The legend of a chart `w × h` \[px\]: each joint's name as (joint, x offset, row), wrapped
    /// onto as many rows under the title as it takes, at most as many as leave half the chart to the
    /// plot; the names that do not fit are counted in a last "+N more" (its text, x offset, row); and
    /// the legend's height, title included \[px\].
    pub fn legend(&self, caption: &mut Caption, w: i32, h: i32) -> Legend {
        let line = caption.line_height().ceil() as i32 + 1;
        let room = w - 6;
        let max_rows = ((h / 2) / line - 1).max(1);
        let mut names = Vec::new();
        let (mut dx, mut row) = (0, 0);
        for (j, name) in self.joints.iter().enumerate() {
            let width = caption.width(name).ceil() as i32;
            if dx > 0 && dx + width > room {
                dx = 0;
                row += 1;
            }
            if row >= max_rows {
                break;
            }
            names.push((j, dx, row));
            dx += width + 8;
        }
        let mut more = None;
        let left = self.joints.len() - names.len();
        if left > 0 {
            // Make room for the count on the last row by dropping names from its end.
            let mut text = format!("+{left} more");
            while let Some(&(j, x, r)) = names.last() {
                // The last name is its row's rightmost: the row ends after it.
                let end = x + caption.width(&self.joints[j]).ceil() as i32 + 8;
                if end + caption.width(&text).ceil() as i32 <= room || x == 0 {
                    more = Some((text.clone(), end, r));
                    break;
                }
                names.pop();
                text = format!("+{} more", self.joints.len() - names.len());
            }
        }
        let rows = names.iter().map(|n| n.2 + 1).max().unwrap_or(1);
        Legend {
            names,
            more,
            height: (1 + rows) * line + 1,
        }
    }

    /// Draws the chart into `img` at time `t` \[s\]: `errors(t, out)` fills each joint's e \[rad\]
    /// at `t` (empty where unknown); `caption` draws the legend.
    pub fn draw(
        &self,
        img: &mut Image,
        caption: &mut Caption,
        t: f64,
        errors: &mut dyn FnMut(f64, &mut Vec<f64>),
    ) {
        let (x0, y0, w, h) = chart_rect(img.width, img.height);
        let (iw, ih) = (img.width as i32, img.height as i32);
        for y in y0.max(0)..(y0 + h).min(ih) {
            for x in x0.max(0)..(x0 + w).min(iw) {
                let i = ((y * iw + x) * 4) as usize;
                for k in 0..3 {
                    img.rgba[i + k] = (img.rgba[i + k] as f32 * 0.4) as u8;
                }
            }
        }
        let line = caption.line_height().ceil() as i32 + 1;
        let Legend {
            names,
            more,
            height: legend,
        } = self.legend(caption, w, h);
        for &(j, dx, row) in &names {
            let c = CHART_COLORS[j % CHART_COLORS.len()];
            caption.draw_at(
                img,
                &self.joints[j],
                x0 + 3 + dx,
                y0 + 1 + (1 + row) * line,
                c,
            );
        }
        if let Some((text, dx, row)) = more {
            caption.draw_at(
                img,
                &text,
                x0 + 3 + dx,
                y0 + 1 + (1 + row) * line,
                [235, 235, 235],
            );
        }
        let title = self.title(caption, w);
        caption.draw_at(img, &title, x0 + 3, y0 + 1, [235, 235, 235]);
        let put = |img: &mut Image, x: i32, y: i32, c: [u8; 3]| {
            if x >= x0
                && x < x0 + w
                && y >= y0 + legend
                && y < y0 + h
                && x < iw
                && y < ih
                && x >= 0
                && y >= 0
            {
                let i = ((y * iw + x) * 4) as usize;
                img.rgba[i..i + 3].copy_from_slice(&c);
            }
        };
        let zero = self.row(0.0, y0, h, legend);
        for x in (x0..x0 + w).step_by(2) {
            put(img, x, zero, [110, 110, 110]);
        }
        for e in [self.dead_band, -self.dead_band] {
            let r = self.row(e, y0, h, legend);
            for x in (x0..x0 + w).filter(|x| (x - x0) % 6 < 3) {
                put(img, x, r, DEAD_BAND_COLOR);
            }
        }
        let mut values = Vec::new();
        let mut last: Vec<Option<i32>> = vec![None; self.joints.len()];
        let sweep = self.origin + ((t - self.origin) / self.window).floor() * self.window;
        let cursor = x0 + (((t - sweep) / self.window) * w as f64).round() as i32;
        for px in 0..w {
            let mut tx = sweep + self.window * (px as f64 + 0.5) / w as f64;
            if tx > t {
                tx -= self.window;
            }
            errors(tx, &mut values);
            for (j, e) in values.iter().enumerate().take(self.joints.len()) {
                if !e.is_finite() {
                    last[j] = None;
                    continue;
                }
                let y = self.row(e.to_degrees(), y0, h, legend);
                let c = CHART_COLORS[j % CHART_COLORS.len()];
                let from = last[j].unwrap_or(y);
                for yy in from.min(y)..=from.max(y) {
                    put(img, x0 + px, yy, c);
                }
                last[j] = Some(y);
            }
            if x0 + px == cursor {
                last.fill(None);
            }
        }
        for y in y0 + legend..y0 + h {
            put(img, cursor.min(x0 + w - 1), y, [170, 170, 170]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An error falling linearly from 0.2° to −0.2° over a 5 s sweep (drawn at its end): its line
    /// crosses the +0.05° dead-band mark's row at the column of t = 1.875 s and the −0.05° mark at
    /// t = 3.125 s (within 2 px: each column samples its centre, and rows are rounded, half a pixel
    /// each, so the first column at or past the mark's row is at most one column late, plus rounding),
    /// and the marks are drawn on their rows.
    #[test]
    fn the_chart_line_crosses_the_dead_band_marks_where_the_error_does() {
        let (width, height) = (800u32, 640u32);
        let mut img = Image {
            width,
            height,
            rgba: vec![128; (width * height * 4) as usize],
        };
        let chart = ErrorChart {
            window: 5.0,
            dead_band: 0.05,
            full_scale: 0.5,
            joints: vec!["j".into()],
            origin: 0.0,
        };
        let mut caption = Caption::new(12.0);
        let e = |t: f64| (0.2 - 0.08 * t).to_radians();
        chart.draw(&mut img, &mut caption, 5.0, &mut |t, out: &mut Vec<f64>| {
            out.clear();
            out.push(e(t));
        });
        let (x0, y0, w, h) = chart_rect(width, height);
        let legend = chart.legend(&mut caption, w, h).height;
        let color = CHART_COLORS[0];
        let curve_row = |x: i32| {
            (y0..y0 + h).find(|&y| {
                let i = ((y * width as i32 + x) * 4) as usize;
                img.rgba[i..i + 3] == color
            })
        };
        for (mark, t_cross) in [(0.05, 1.875), (-0.05, 3.125)] {
            let r = chart.row(mark, y0, h, legend);
            // Column x0 + 1: the cursor of a sweep that just began sits on x0.
            let i = ((r * width as i32 + x0 + 1) * 4) as usize;
            assert_eq!(
                img.rgba[i..i + 3],
                DEAD_BAND_COLOR,
                "mark {mark} on row {r}"
            );
            let x_cross = (x0..x0 + w)
                .find(|&x| curve_row(x).is_some_and(|y| y >= r))
                .expect("the line reaches the mark");
            let expected = x0 as f64 + w as f64 * t_cross / 5.0;
            assert!(
                (x_cross as f64 - expected).abs() <= 2.0,
                "mark {mark}: crossed at x = {x_cross}, the error at x = {expected:.1}"
            );
        }
    }

    /// The legend wraps instead of dropping names: pybullet's xArm6 (seven joints) in the chart of a
    /// 640×720 side (256 px wide) shows every name, each inside the chart; with more names than half
    /// the chart's height holds, the rest are counted in "+N more", N the names left out; the title
    /// is shortened to fit.
    #[test]
    fn the_legend_wraps_and_counts_what_does_not_fit() {
        let mut caption = Caption::new(12.0);
        let chart = |joints: Vec<String>| ErrorChart {
            window: 5.0,
            dead_band: 0.05,
            full_scale: 0.5,
            joints,
            origin: 0.0,
        };
        let (_, _, w, h) = chart_rect(640, 720);
        let xarm: Vec<String> = (1..=6)
            .map(|i| format!("joint{i}"))
            .chain(["drive_joint".to_string()])
            .collect();
        let c = chart(xarm.clone());
        let Legend {
            names,
            more,
            height: legend,
        } = c.legend(&mut caption, w, h);
        assert_eq!(names.len(), 7, "{names:?}");
        assert!(more.is_none());
        assert!(
            names.iter().any(|n| n.2 > 0),
            "one row would not hold them: {names:?}"
        );
        for &(j, dx, _) in &names {
            assert!(dx + caption.width(&xarm[j]).ceil() as i32 <= w - 6, "{j}");
        }
        assert!(legend < h / 2 + caption.line_height().ceil() as i32 + 2);
        let many: Vec<String> = (0..60).map(|i| format!("a_long_joint_name_{i}")).collect();
        let Legend { names, more, .. } = chart(many.clone()).legend(&mut caption, w, h);
        let (text, _, _) = more.expect("a count of the names left out");
        assert_eq!(text, format!("+{} more", many.len() - names.len()));
        // The title fits too, shortened where it must; on a wide chart it is whole.
        let title = c.title(&mut caption, w);
        assert!(caption.width(&title).ceil() as i32 <= w - 6, "{title}");
        assert!(c.title(&mut caption, 2000).contains("s sweeps"));
    }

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
