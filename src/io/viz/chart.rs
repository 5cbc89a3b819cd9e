//! Line and point charts with a title, labelled axes, tick values and a
//! legend, drawn with plotters in the bundled font ([`super::font`]). One
//! [`Chart`] is one panel; [`write_png`] lays panels out in a grid and
//! writes the PNG atomically (a temporary `*.tmp.png`, then renamed).
//!
//! Log axes are drawn as log10 of the values on a linear axis, with ticks
//! labelled `1e{k}`; values ≤ 0 and non-finite values are left out of a
//! log axis (and non-finite values out of a linear one).

use super::{Area, DrawResult};
use crate::base::error::Result;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use std::path::Path;

/// The colours series take in order, when they name none.
pub const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(90, 90, 90),
];

/// How a series is drawn.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Mark {
    /// A polyline through the points.
    Line,
    /// Filled circles.
    Points,
    /// A polyline with a filled circle at each point.
    LinePoints,
    /// Hollow circles (for example exact zeros drawn on the bottom edge).
    Hollow,
    /// Hollow squares (highlighted points, such as presets).
    Squares,
}

/// One named series of (x, y) points.
#[derive(Clone, Debug)]
pub struct Series {
    /// The legend's label.
    pub name: String,
    /// The points, in drawing order.
    pub points: Vec<(f64, f64)>,
    /// How it is drawn.
    pub mark: Mark,
    /// Its colour (`None`: the next colour of [`PALETTE`]).
    pub color: Option<RGBColor>,
}

impl Series {
    /// A polyline series.
    pub fn line(name: impl Into<String>, points: Vec<(f64, f64)>) -> Series {
        Series {
            name: name.into(),
            points,
            mark: Mark::Line,
            color: None,
        }
    }

    /// The same series drawn with `mark`.
    pub fn mark(mut self, mark: Mark) -> Series {
        self.mark = mark;
        self
    }

    /// The same series in `color`.
    pub fn color(mut self, color: RGBColor) -> Series {
        self.color = Some(color);
        self
    }
}

/// One panel: a title, two labelled axes and its series.
#[derive(Clone, Debug)]
pub struct Chart {
    /// The panel's title.
    pub title: String,
    /// The horizontal axis label, with its unit.
    pub x_label: String,
    /// The vertical axis label, with its unit.
    pub y_label: String,
    /// Horizontal axis in decades.
    pub x_log: bool,
    /// Vertical axis in decades.
    pub y_log: bool,
    /// Fixed vertical range (in the axis' own scale: decades for a log
    /// axis); `None` fits the data.
    pub y_range: Option<(f64, f64)>,
    /// The series.
    pub series: Vec<Series>,
    /// Horizontal reference lines: (legend label, y value, colour), drawn
    /// dashed across the panel.
    pub hlines: Vec<(String, f64, RGBColor)>,
}

impl Chart {
    /// An empty linear chart.
    pub fn new(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
    ) -> Chart {
        Chart {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            x_log: false,
            y_log: false,
            y_range: None,
            series: Vec::new(),
            hlines: Vec::new(),
        }
    }

    /// Log10 horizontal axis.
    pub fn log_x(mut self) -> Chart {
        self.x_log = true;
        self
    }

    /// Log10 vertical axis.
    pub fn log_y(mut self) -> Chart {
        self.y_log = true;
        self
    }

    /// Fixed vertical range (decades for a log axis).
    pub fn y_range(mut self, lo: f64, hi: f64) -> Chart {
        self.y_range = Some((lo, hi));
        self
    }

    /// Adds a series.
    pub fn with(mut self, s: Series) -> Chart {
        self.series.push(s);
        self
    }

    /// Adds a horizontal reference line.
    pub fn hline(mut self, name: impl Into<String>, y: f64, color: RGBColor) -> Chart {
        self.hlines.push((name.into(), y, color));
        self
    }

    /// The points of series `s` mapped to axis coordinates (log10 on log
    /// axes), dropping those a log axis cannot show.
    fn mapped(&self, s: &Series) -> Vec<(f64, f64)> {
        s.points
            .iter()
            .filter_map(|&(x, y)| Some((axis(x, self.x_log)?, axis(y, self.y_log)?)))
            .collect()
    }

    /// The data's extent in axis coordinates, padded; a degenerate span
    /// is widened by one unit.
    fn extent(&self) -> ((f64, f64), (f64, f64)) {
        let ((x0, x1), (mut y0, mut y1)) =
            super::bounds(self.series.iter().flat_map(|s| self.mapped(s)));
        for (_, y, _) in &self.hlines {
            if let Some(y) = axis(*y, self.y_log) {
                y0 = y0.min(y);
                y1 = y1.max(y);
            }
        }
        let fix = |a: f64, b: f64, log: bool| -> (f64, f64) {
            if !a.is_finite() {
                return (0.0, 1.0);
            }
            if log {
                let (a, b) = (a.floor(), b.ceil());
                return if b > a { (a, b) } else { (a - 1.0, b + 1.0) };
            }
            if b > a {
                let pad = 0.04 * (b - a);
                (a - pad, b + pad)
            } else {
                let w = if a == 0.0 { 1.0 } else { 0.1 * a.abs() };
                (a - w, b + w)
            }
        };
        let xr = fix(x0, x1, self.x_log);
        let yr = self.y_range.unwrap_or_else(|| fix(y0, y1, self.y_log));
        (xr, yr)
    }
}

/// A value on an axis: log10 on a log axis (positive finite values only).
fn axis(v: f64, log: bool) -> Option<f64> {
    if !v.is_finite() {
        None
    } else if log {
        (v > 0.0).then(|| v.log10())
    } else {
        Some(v)
    }
}

/// A tick label: `1e{k}` on a log axis, otherwise a short decimal.
fn tick(v: f64, log: bool) -> String {
    if log {
        if (v - v.round()).abs() < 1e-9 {
            format!("1e{}", v.round() as i64)
        } else {
            String::new()
        }
    } else {
        short(v)
    }
}

/// A number in at most about 6 characters.
pub fn short(v: f64) -> String {
    let a = v.abs();
    if v == 0.0 {
        "0".into()
    } else if !(1e-3..1e5).contains(&a) {
        format!("{v:.1e}")
    } else if a >= 100.0 {
        format!("{v:.0}")
    } else if a >= 1.0 {
        let s = format!("{v:.2}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        let s = format!("{v:.3}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    }
}

/// A panel's plotting context (axis coordinates: decades on a log axis).
type Plot<'a, 'b> =
    ChartContext<'a, BitMapBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// Draws one chart into `area`.
fn draw(area: &Area, c: &Chart) -> DrawResult {
    super::font::register();
    let ((x0, x1), (y0, y1)) = c.extent();
    let mut ch = ChartBuilder::on(area)
        .caption(&c.title, (super::font::FAMILY, 20))
        .margin(12)
        .x_label_area_size(44)
        .y_label_area_size(70)
        .build_cartesian_2d(x0..x1, y0..y1)?;
    draw_mesh(&mut ch, c, (x0, x1), (y0, y1))?;
    let mut legend = draw_series(&mut ch, c)?;
    legend |= draw_hlines(&mut ch, c, (x0, x1))?;
    if legend {
        ch.configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(160, 160, 160))
            .label_font((super::font::FAMILY, 13))
            .position(SeriesLabelPosition::UpperRight)
            .draw()?;
    }
    Ok(())
}

/// Draws the grid, the axes with their labels and the tick values (one a
/// decade on a log axis) over the extent `(x0, x1)`, `(y0, y1)`.
fn draw_mesh(ch: &mut Plot, c: &Chart, (x0, x1): (f64, f64), (y0, y1): (f64, f64)) -> DrawResult {
    let (xl, yl) = (c.x_log, c.y_log);
    // Ticks within 1e-9 of the span from zero are zero (not 3.5e-18).
    let (xs, ys) = (1e-9 * (x1 - x0), 1e-9 * (y1 - y0));
    let xf = move |v: &f64| tick(if v.abs() < xs { 0.0 } else { *v }, xl);
    let yf = move |v: &f64| tick(if v.abs() < ys { 0.0 } else { *v }, yl);
    let mut mesh = ch.configure_mesh();
    mesh.x_desc(c.x_label.as_str())
        .y_desc(c.y_label.as_str())
        .x_label_formatter(&xf)
        .y_label_formatter(&yf)
        .label_style((super::font::FAMILY, 14))
        .axis_desc_style((super::font::FAMILY, 15))
        .light_line_style(RGBColor(238, 238, 238));
    if xl {
        mesh.x_labels(((x1 - x0).round() as usize + 1).min(12));
    }
    if yl {
        mesh.y_labels(((y1 - y0).round() as usize + 1).min(12));
    }
    mesh.draw()?;
    Ok(())
}

/// Draws the chart's series, each with its legend entry when it is named;
/// returns whether any is.
fn draw_series<'a, 'b: 'a>(
    ch: &mut Plot<'a, 'b>,
    c: &Chart,
) -> std::result::Result<bool, Box<dyn std::error::Error>> {
    let mut legend = false;
    for (k, s) in c.series.iter().enumerate() {
        let col = s.color.unwrap_or(PALETTE[k % PALETTE.len()]);
        let pts = c.mapped(s);
        let label = s.name.clone();
        legend |= !label.is_empty();
        let anno = match s.mark {
            Mark::Line => ch.draw_series(LineSeries::new(pts.clone(), col.stroke_width(2)))?,
            Mark::LinePoints => {
                ch.draw_series(pts.iter().map(|&p| Circle::new(p, 3, col.filled())))?;
                ch.draw_series(LineSeries::new(pts.clone(), col.stroke_width(2)))?
            }
            Mark::Points => ch.draw_series(pts.iter().map(|&p| Circle::new(p, 3, col.filled())))?,
            Mark::Hollow => {
                ch.draw_series(pts.iter().map(|&p| Circle::new(p, 4, col.stroke_width(1))))?
            }
            Mark::Squares => ch.draw_series(pts.iter().map(|&p| {
                EmptyElement::at(p) + Rectangle::new([(-6, -6), (6, 6)], col.stroke_width(2))
            }))?,
        };
        if !label.is_empty() {
            let mark = s.mark;
            anno.label(label).legend(move |(x, y)| match mark {
                Mark::Line | Mark::LinePoints => {
                    PathElement::new(vec![(x, y), (x + 18, y)], col.stroke_width(2)).into_dyn()
                }
                Mark::Hollow => Circle::new((x + 9, y), 4, col.stroke_width(2)).into_dyn(),
                Mark::Squares => {
                    Rectangle::new([(x + 4, y - 5), (x + 14, y + 5)], col.stroke_width(2))
                        .into_dyn()
                }
                Mark::Points => Circle::new((x + 9, y), 3, col.filled()).into_dyn(),
            });
        }
    }
    Ok(legend)
}

/// Draws the chart's horizontal reference lines dashed across `(x0, x1)`,
/// each with its legend entry when it is named; returns whether any is.
fn draw_hlines<'a, 'b: 'a>(
    ch: &mut Plot<'a, 'b>,
    c: &Chart,
    (x0, x1): (f64, f64),
) -> std::result::Result<bool, Box<dyn std::error::Error>> {
    let mut legend = false;
    for (name, y, col) in &c.hlines {
        if let Some(y) = axis(*y, c.y_log) {
            let col = *col;
            let step = (x1 - x0) / 40.0;
            let s = ch.draw_series((0..40).map(|i| {
                let a = x0 + step * i as f64;
                PathElement::new(vec![(a, y), (a + 0.6 * step, y)], col.stroke_width(2))
            }))?;
            if !name.is_empty() {
                s.label(name.clone()).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 18, y)], col.stroke_width(2))
                });
                legend = true;
            }
        }
    }
    Ok(legend)
}

/// Writes `charts` as one PNG, `cols` panels a row, each `panel` pixels
/// (width, height), to `path` (atomically: a temporary `*.tmp.png`, then renamed).
pub fn write_png(path: &Path, charts: &[Chart], cols: usize, panel: (u32, u32)) -> Result<()> {
    let cols = cols.max(1);
    let rows = charts.len().div_ceil(cols).max(1);
    super::write_png_atomic(path, |tmp| {
        let root = BitMapBackend::new(tmp, (panel.0 * cols as u32, panel.1 * rows as u32))
            .into_drawing_area();
        root.fill(&WHITE)?;
        let areas = root.split_evenly((rows, cols));
        for (c, a) in charts.iter().zip(areas.iter()) {
            draw(a, c)?;
        }
        root.present()?;
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn short_numbers() {
        assert_eq!(short(0.0), "0");
        assert_eq!(short(1.5), "1.5");
        assert_eq!(short(250.0), "250");
        assert_eq!(short(0.25), "0.25");
        assert_eq!(short(1.0e-6), "1.0e-6");
    }

    #[test]
    fn log_axis_drops_what_it_cannot_show() {
        let c = Chart::new("t", "x", "y").log_y().with(Series::line(
            "a",
            vec![(0.0, 0.0), (1.0, 1e-3), (2.0, f64::NAN), (3.0, 10.0)],
        ));
        assert_eq!(c.mapped(&c.series[0]), vec![(1.0, -3.0), (3.0, 1.0)]);
        assert_eq!(c.extent().1, (-3.0, 1.0));
    }

    #[test]
    fn writes_a_png_with_text() {
        let dir = std::env::temp_dir().join(format!("perinet_chart_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("c.png");
        let c = Chart::new("A title", "time (ns)", "energy (aJ)")
            .with(Series::line("kinetic", vec![(0.0, 0.0), (1.0, 2.0)]))
            .hline("limit", 1.0, RED);
        write_png(&p, &[c], 1, (400, 300)).unwrap();
        let bytes = std::fs::read(&p).unwrap();
        assert_eq!(&bytes[1..4], b"PNG");
        let left: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(left, vec![std::ffi::OsString::from("c.png")]);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
