//! Line plots as PNG files, with a bundled font (DejaVu Sans, see
//! `assets/fonts/LICENSE-DejaVu.txt`) so no system font library is needed.
//!
//! A [`Figure`] is one or more stacked [`Panel`]s sharing the figure's width;
//! each panel has a title, axis labels with units, a legend and any number of
//! [`Series`] (lines or markers).

use std::path::Path;
use std::sync::Once;

use plotters::prelude::*;
use plotters::style::FontStyle;

static FONT: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");
static REGISTER: Once = Once::new();

pub(crate) fn register_font() {
    REGISTER.call_once(|| {
        // The bundled file is a valid TrueType font; a failure here would be a
        // packaging bug and shows up as text-less plots, not a crash.
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

/// How a series is drawn.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SeriesStyle {
    /// A solid line.
    Solid,
    /// A dashed line (drawn as short segments).
    Dashed,
    /// Markers only (circles), with a text label at each point if given.
    Markers,
}

/// One data series.
#[derive(Clone, Debug)]
pub struct Series {
    /// Legend entry.
    pub label: String,
    /// (x, y) points.
    pub points: Vec<(f64, f64)>,
    /// Drawing style.
    pub style: SeriesStyle,
    /// Optional per-point text labels (for markers).
    pub point_labels: Vec<String>,
}

impl Series {
    /// A solid line.
    pub fn line(label: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Series {
            label: label.into(),
            points,
            style: SeriesStyle::Solid,
            point_labels: Vec::new(),
        }
    }
    /// A dashed line.
    pub fn dashed(label: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Series {
            style: SeriesStyle::Dashed,
            ..Series::line(label, points)
        }
    }
    /// Labelled markers.
    pub fn markers(label: impl Into<String>, points: Vec<(f64, f64)>, labels: Vec<String>) -> Self {
        Series {
            style: SeriesStyle::Markers,
            point_labels: labels,
            ..Series::line(label, points)
        }
    }
}

/// One chart.
#[derive(Clone, Debug, Default)]
pub struct Panel {
    /// Chart title.
    pub title: String,
    /// X axis label with unit.
    pub x_label: String,
    /// Y axis label with unit.
    pub y_label: String,
    /// The data.
    pub series: Vec<Series>,
    /// Force equal scales on both axes (for paths in a plane).
    pub equal_aspect: bool,
    /// Smallest y span shown (data units), so near-constant data is not
    /// blown up to round-off noise; 0 = no minimum.
    pub min_y_span: f64,
}

/// A stack of panels written as one PNG.
#[derive(Clone, Debug)]
pub struct Figure {
    /// Width in pixels.
    pub width: u32,
    /// Height of each panel in pixels.
    pub panel_height: u32,
    /// The panels, top to bottom.
    pub panels: Vec<Panel>,
}

/// Why a plot could not be written.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// A series has no finite points.
    #[error("plot '{title}': series '{series}' has no finite points")]
    Empty {
        /// Panel title.
        title: String,
        /// Series label.
        series: String,
    },
    /// The drawing backend failed.
    #[error("cannot draw {path}: {reason}")]
    Backend {
        /// Output file.
        path: String,
        /// Backend message.
        reason: String,
    },
}

const PALETTE: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(90, 90, 90),
];

/// An axis range (low, high).
type Range = (f64, f64);

fn bounds(panel: &Panel) -> Result<(Range, Range), PlotError> {
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for s in &panel.series {
        let mut any = false;
        for &(x, y) in &s.points {
            if x.is_finite() && y.is_finite() {
                any = true;
                x0 = x0.min(x);
                x1 = x1.max(x);
                y0 = y0.min(y);
                y1 = y1.max(y);
            }
        }
        if !any {
            return Err(PlotError::Empty {
                title: panel.title.clone(),
                series: s.label.clone(),
            });
        }
    }
    let pad = |a: f64, b: f64| {
        let span = (b - a).abs().max(1e-9 * a.abs().max(1.0)).max(1e-12);
        (a - 0.05 * span, b + 0.05 * span)
    };
    if y1 - y0 < panel.min_y_span {
        let c = 0.5 * (y0 + y1);
        y0 = c - 0.5 * panel.min_y_span;
        y1 = c + 0.5 * panel.min_y_span;
    }
    let (mut xr, mut yr) = (pad(x0, x1), pad(y0, y1));
    if panel.equal_aspect {
        let (wx, wy) = (xr.1 - xr.0, yr.1 - yr.0);
        if wx > wy {
            let c = 0.5 * (yr.0 + yr.1);
            yr = (c - wx / 2.0, c + wx / 2.0);
        } else {
            let c = 0.5 * (xr.0 + xr.1);
            xr = (c - wy / 2.0, c + wy / 2.0);
        }
    }
    Ok((xr, yr))
}

/// Decimals for axis labels of a range of `span`: about 10 ticks.
fn decimals(span: f64) -> usize {
    if !(span.is_finite() && span > 0.0) {
        return 1;
    }
    (-(span / 10.0).log10()).ceil().clamp(0.0, 8.0) as usize
}

impl Figure {
    /// A figure of one panel.
    pub fn single(width: u32, height: u32, panel: Panel) -> Self {
        Figure {
            width,
            panel_height: height,
            panels: vec![panel],
        }
    }

    /// Total height in pixels.
    pub fn height(&self) -> u32 {
        self.panel_height * self.panels.len().max(1) as u32
    }

    /// Render to a PNG file.
    pub fn save_png(&self, path: &Path) -> Result<(), PlotError> {
        register_font();
        let backend_err = |e: &dyn std::fmt::Display| PlotError::Backend {
            path: path.display().to_string(),
            reason: e.to_string(),
        };
        let root = BitMapBackend::new(path, (self.width, self.height())).into_drawing_area();
        root.fill(&WHITE).map_err(|e| backend_err(&e))?;
        let areas = root.split_evenly((self.panels.len().max(1), 1));
        for (panel, area) in self.panels.iter().zip(areas.iter()) {
            let ((x0, x1), (y0, y1)) = bounds(panel)?;
            let mut chart = ChartBuilder::on(area)
                .caption(&panel.title, ("sans-serif", 22))
                .margin(12)
                .x_label_area_size(44)
                .y_label_area_size(70)
                .build_cartesian_2d(x0..x1, y0..y1)
                .map_err(|e| backend_err(&e))?;
            let (xd, yd) = (decimals(x1 - x0), decimals(y1 - y0));
            chart
                .configure_mesh()
                .x_label_formatter(&|v| format!("{v:.xd$}"))
                .y_label_formatter(&|v| format!("{v:.yd$}"))
                .x_desc(&panel.x_label)
                .y_desc(&panel.y_label)
                .label_style(("sans-serif", 14))
                .axis_desc_style(("sans-serif", 16))
                .light_line_style(RGBColor(235, 235, 235))
                .draw()
                .map_err(|e| backend_err(&e))?;
            for (k, s) in panel.series.iter().enumerate() {
                let color = PALETTE[k % PALETTE.len()];
                let pts: Vec<(f64, f64)> = s
                    .points
                    .iter()
                    .copied()
                    .filter(|(x, y)| x.is_finite() && y.is_finite())
                    .collect();
                let anno = match s.style {
                    SeriesStyle::Solid => chart
                        .draw_series(LineSeries::new(pts, color.stroke_width(2)))
                        .map_err(|e| backend_err(&e))?,
                    SeriesStyle::Dashed => chart
                        .draw_series(DashedLineSeries::new(pts, 8, 5, color.stroke_width(2)))
                        .map_err(|e| backend_err(&e))?,
                    SeriesStyle::Markers => {
                        let labels = s.point_labels.clone();
                        chart
                            .draw_series(pts.iter().enumerate().map(|(i, &(x, y))| {
                                let text = labels.get(i).cloned().unwrap_or_default();
                                EmptyElement::at((x, y))
                                    + Circle::new((0, 0), 5, color.filled())
                                    + Text::new(text, (7, -16), ("sans-serif", 15))
                            }))
                            .map_err(|e| backend_err(&e))?
                    }
                };
                anno.label(s.label.clone()).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(3))
                });
            }
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .label_font(("sans-serif", 14))
                .position(SeriesLabelPosition::UpperRight)
                .draw()
                .map_err(|e| backend_err(&e))?;
        }
        root.present().map_err(|e| backend_err(&e))?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn writes_a_png_of_the_requested_size_with_text() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("p.png");
        let sine: Vec<(f64, f64)> = (0..100)
            .map(|i| (i as f64 * 0.1, (i as f64 * 0.1).sin()))
            .collect();
        let fig = Figure {
            width: 640,
            panel_height: 300,
            panels: vec![
                Panel {
                    title: "sine".into(),
                    x_label: "t [s]".into(),
                    y_label: "y [-]".into(),
                    series: vec![
                        Series::line("sin", sine.clone()),
                        Series::dashed("cos", sine),
                    ],
                    equal_aspect: false,
                    min_y_span: 0.0,
                },
                Panel {
                    title: "nodes".into(),
                    x_label: "y [mm]".into(),
                    y_label: "z [mm]".into(),
                    series: vec![Series::markers(
                        "nodes",
                        vec![(0.0, 1.0), (2.0, 3.0)],
                        vec!["A".into(), "B".into()],
                    )],
                    equal_aspect: true,
                    min_y_span: 0.0,
                },
            ],
        };
        fig.save_png(&path).unwrap();
        if let Ok(keep) = std::env::var("DELTAFMU_KEEP_PLOT") {
            std::fs::copy(&path, keep).unwrap();
        }
        let img = image::open(&path).unwrap().to_rgb8();
        assert_eq!(img.dimensions(), (640, 600));
        // Text was rendered: the title area holds dark pixels.
        let dark = img.pixels().filter(|p| p.0.iter().all(|&c| c < 60)).count();
        assert!(dark > 500, "only {dark} dark pixels");
        let e = Figure::single(
            100,
            100,
            Panel {
                title: "t".into(),
                series: vec![Series::line("nan", vec![(f64::NAN, 1.0)])],
                ..Panel::default()
            },
        )
        .save_png(&dir.path().join("q.png"))
        .unwrap_err();
        assert!(e.to_string().contains("nan"), "{e}");
    }
}
