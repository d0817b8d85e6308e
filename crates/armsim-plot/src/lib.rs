//! # armsim-plot
//!
//! Line charts (PNG) for armsim's reports, drawn with `plotters` on its bitmap backend with the
//! bundled DejaVu Sans font, so no system font or library is needed. A figure is a stack of panels
//! sharing nothing but the image; each panel has its own axes, series and legend.
//!
//! It is **not** a general plotting library: only what the reports draw.

use std::path::Path;
use std::sync::Once;

use plotters::prelude::*;
use thiserror::Error;

static FONT: &[u8] = include_bytes!("../../../assets/fonts/DejaVuSans.ttf");
static REGISTER: Once = Once::new();

fn register_font() {
    REGISTER.call_once(|| {
        // The bundled file is a valid TrueType font; a failure would show as missing text only.
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

/// A plotting failure (the backend's message).
#[derive(Debug, Error)]
#[error("cannot draw {path}: {message}")]
#[non_exhaustive]
pub struct PlotError {
    /// The file being drawn.
    pub path: String,
    /// What went wrong.
    pub message: String,
}

/// Palette used in order for series without an explicit colour.
pub const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(23, 190, 207),
];

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Style {
    /// A polyline.
    Line,
    /// Small dots.
    Points,
    /// A polyline with a dot at every point.
    LinePoints,
    /// Markers (filled circles of radius 4 px) without a line: scatter plots.
    Markers,
    /// Hollow circles of radius 5 px: a second marker kind for the same colour.
    HollowMarkers,
}

/// One named series of (x, y) points.
#[derive(Debug, Clone)]
pub struct Series {
    /// Legend label.
    pub label: String,
    /// The points.
    pub points: Vec<(f64, f64)>,
    /// Palette index.
    pub color: usize,
    /// Drawing style.
    pub style: Style,
}

impl Series {
    /// A line series.
    pub fn line(label: impl Into<String>, points: Vec<(f64, f64)>, color: usize) -> Self {
        Series {
            label: label.into(),
            points,
            color,
            style: Style::Line,
        }
    }

    /// A series with the given style.
    pub fn styled(self, style: Style) -> Self {
        Series { style, ..self }
    }
}

/// One panel: title, axis labels and series.
#[derive(Debug, Clone)]
pub struct Panel {
    /// Caption.
    pub title: String,
    /// X axis label.
    pub x_label: String,
    /// Y axis label.
    pub y_label: String,
    /// Series drawn in order.
    pub series: Vec<Series>,
    /// Horizontal reference lines (y values), drawn dashed-grey.
    pub hlines: Vec<f64>,
}

impl Panel {
    /// A panel without series yet.
    pub fn new(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
    ) -> Self {
        Panel {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            series: Vec::new(),
            hlines: Vec::new(),
        }
    }

    /// Adds a series.
    pub fn with(mut self, series: Series) -> Self {
        self.series.push(series);
        self
    }

    /// Adds a horizontal reference line.
    pub fn hline(mut self, y: f64) -> Self {
        self.hlines.push(y);
        self
    }

    fn bounds(&self) -> (f64, f64, f64, f64) {
        let (mut x0, mut x1, mut y0, mut y1) = (
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        );
        for s in &self.series {
            for &(x, y) in &s.points {
                if x.is_finite() && y.is_finite() {
                    x0 = x0.min(x);
                    x1 = x1.max(x);
                    y0 = y0.min(y);
                    y1 = y1.max(y);
                }
            }
        }
        for &y in &self.hlines {
            y0 = y0.min(y);
            y1 = y1.max(y);
        }
        if !x0.is_finite() {
            return (0.0, 1.0, 0.0, 1.0);
        }
        if x1 - x0 < 1e-12 {
            x0 -= 0.5;
            x1 += 0.5;
        }
        let pad = ((y1 - y0) * 0.06).max(1e-9);
        (x0, x1, y0 - pad, y1 + pad)
    }
}

/// Draws `panels` stacked vertically into a PNG at `path`, `width` × `height_per_panel` each.
pub fn draw_png(
    path: &Path,
    width: u32,
    height_per_panel: u32,
    panels: &[Panel],
) -> Result<(), PlotError> {
    register_font();
    let err = |e: &dyn std::fmt::Display| PlotError {
        path: path.display().to_string(),
        message: e.to_string(),
    };
    let height = height_per_panel * panels.len().max(1) as u32;
    let root = BitMapBackend::new(path, (width, height)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let areas = root.split_evenly((panels.len().max(1), 1));
    for (panel, area) in panels.iter().zip(areas.iter()) {
        let (x0, x1, y0, y1) = panel.bounds();
        let mut chart = ChartBuilder::on(area)
            .caption(&panel.title, ("sans-serif", 18))
            .margin(10)
            .x_label_area_size(36)
            .y_label_area_size(64)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(|e| err(&e))?;
        chart
            .configure_mesh()
            .x_desc(&panel.x_label)
            .y_desc(&panel.y_label)
            .label_style(("sans-serif", 13))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(|e| err(&e))?;
        for &y in &panel.hlines {
            chart
                .draw_series(LineSeries::new(
                    vec![(x0, y), (x1, y)],
                    RGBColor(150, 150, 150),
                ))
                .map_err(|e| err(&e))?;
        }
        for s in &panel.series {
            let color = PALETTE[s.color % PALETTE.len()];
            let pts: Vec<(f64, f64)> = s
                .points
                .iter()
                .copied()
                .filter(|(x, y)| x.is_finite() && y.is_finite())
                .collect();
            let anno =
                match s.style {
                    Style::Line => chart.draw_series(LineSeries::new(pts, color.stroke_width(2))),
                    Style::Points => chart
                        .draw_series(pts.into_iter().map(|p| Circle::new(p, 1, color.filled()))),
                    Style::LinePoints => {
                        chart.draw_series(LineSeries::new(pts, color.stroke_width(2)).point_size(3))
                    }
                    Style::Markers => chart
                        .draw_series(pts.into_iter().map(|p| Circle::new(p, 4, color.filled()))),
                    Style::HollowMarkers => chart.draw_series(
                        pts.into_iter()
                            .map(|p| Circle::new(p, 5, color.stroke_width(2))),
                    ),
                }
                .map_err(|e| err(&e))?;
            if !s.label.is_empty() {
                anno.label(s.label.clone()).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 18, y)], color.stroke_width(3))
                });
            }
        }
        if panel.series.iter().any(|s| !s.label.is_empty()) {
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.85))
                .border_style(RGBColor(180, 180, 180))
                .label_font(("sans-serif", 13))
                .position(SeriesLabelPosition::UpperRight)
                .draw()
                .map_err(|e| err(&e))?;
        }
    }
    root.present().map_err(|e| err(&e))?;
    Ok(())
}
