//! Pictures of a run's frames in the style of the paper's figures 3–5:
//! the intact bonds as lines at the nodes' current positions, coloured by
//! log10 of the strain-energy density (or damage, or body), with a colour
//! bar, a length scale and a time stamp. Broken bonds are not drawn, so
//! cracks and fragments show as gaps.
//!
//! The input is the run's own legacy `frame_NNNN.vtk` files, read by
//! [`crate::formats::vtk`]: points, intact bonds as lines, and point data
//! `damage`, `log10_strain_energy_density`, `fiber` and `material`.

use crate::base::error::{Error, Result};
use plotters::prelude::*;
use std::path::{Path, PathBuf};

pub use super::style::{color_range, extent, ColorBy, Style, View, SED_DECADES};
pub use crate::formats::vtk::{check_node_counts, Frame};

use super::style::{kept, value, viridis};

/// A round length for the scale bar: 1, 2 or 5 × 10^k nm, about a fifth of
/// `span`.
pub(crate) fn scale_length(span: f64) -> f64 {
    let target = span / 5.0;
    let p = 10f64.powf(target.log10().floor());
    [5.0, 2.0, 1.0]
        .into_iter()
        .map(|m| m * p)
        .find(|l| *l <= target)
        .unwrap_or(p)
}

/// Draws a length scale: a bar of `len` nm (`scale` pixels a nm) from
/// `(bx, by)` rightwards, labelled above in `font_size`; returns the bar's
/// length in pixels.
pub(crate) fn draw_scale_bar(
    area: &super::Area,
    len: f64,
    scale: f64,
    (bx, by): (i32, i32),
    font_size: u32,
) -> std::result::Result<i32, Box<dyn std::error::Error>> {
    let lp = (len * scale).round() as i32;
    area.draw(&PathElement::new(
        vec![(bx, by), (bx + lp, by)],
        BLACK.stroke_width(3),
    ))?;
    area.draw(&Text::new(
        format!("{} nm", super::chart::short(len)),
        (bx, by - 22),
        (super::font::FAMILY, font_size).into_font().color(&BLACK),
    ))?;
    Ok(lp)
}

/// The layout of a frame picture (title band on top, colour bar on the
/// right) and the map from projected nm to its pixels.
struct Canvas {
    /// Picture size, pixels.
    w: i32,
    h: i32,
    /// Title band height, colour-bar band width, margin, pixels.
    top: i32,
    right: i32,
    margin: i32,
    /// Plot box size, pixels.
    pw: i32,
    ph: i32,
    /// Pixels a nm.
    scale: f64,
    /// Centre of the extent, nm, and its pixel.
    cx: f64,
    cy: f64,
    ox: i32,
    oy: i32,
}

impl Canvas {
    fn new((w, h): (u32, u32), ((x0, x1), (y0, y1)): ((f64, f64), (f64, f64))) -> Canvas {
        let (top, right, margin) = (56i32, 130i32, 20i32);
        let (pw, ph) = (w as i32 - right - 2 * margin, h as i32 - top - 2 * margin);
        Canvas {
            w: w as i32,
            h: h as i32,
            top,
            right,
            margin,
            pw,
            ph,
            scale: (pw as f64 / (x1 - x0)).min(ph as f64 / (y1 - y0)),
            cx: 0.5 * (x0 + x1),
            cy: 0.5 * (y0 + y1),
            ox: margin + pw / 2,
            oy: top + margin + ph / 2,
        }
    }

    /// The pixel of a projected point.
    fn px(&self, (x, y): (f64, f64)) -> (i32, i32) {
        (
            self.ox + ((x - self.cx) * self.scale).round() as i32,
            self.oy - ((y - self.cy) * self.scale).round() as i32,
        )
    }

    /// Whether a pixel lies in the plot box.
    fn inside(&self, (x, y): (i32, i32)) -> bool {
        let (m, t) = (self.margin, self.top);
        (m..=m + self.pw).contains(&x) && (t + m..=t + m + self.ph).contains(&y)
    }
}

/// One frame being drawn: the picture, its layout, the frame and style,
/// the nodes the cut keeps and the colour range.
struct Painter<'a, 'b> {
    root: &'a super::Area<'b>,
    c: Canvas,
    f: &'a Frame,
    s: &'a Style,
    keep: Vec<bool>,
    range: (f64, f64),
}

impl Painter<'_, '_> {
    /// The colour of value `v` (or, coloured by body, of body `body`).
    fn colour(&self, v: f64, body: i64) -> RGBColor {
        let (lo, hi) = self.range;
        match self.s.color {
            ColorBy::Body => super::chart::PALETTE[(body.rem_euclid(8)) as usize],
            _ => viridis((v - lo) / (hi - lo)),
        }
    }

    /// Draws the intact bonds between kept nodes: with a cut (a volume
    /// seen through its cut face), far to near (painter's order), so that
    /// what lies in the cut plane is on top; otherwise by value, so the hot
    /// ones show.
    fn bonds(&self) -> super::DrawResult {
        let (f, s, c, keep) = (self.f, self.s, &self.c, &self.keep);
        let mut segs: Vec<(f64, f64, u32, u32)> = f
            .lines
            .iter()
            .filter(|(i, j)| keep[*i as usize] && keep[*j as usize])
            .map(|&(i, j)| {
                let (a, b) = (i as usize, j as usize);
                let v = 0.5 * (value(f, s.color, a) + value(f, s.color, b));
                let d = 0.5 * (s.view.depth(&f.pos[a]) + s.view.depth(&f.pos[b]));
                (v, d, i, j)
            })
            .collect();
        if s.cut {
            segs.sort_by(|a, b| a.1.total_cmp(&b.1).then(a.0.total_cmp(&b.0)));
        } else {
            segs.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
        }
        for (v, _, i, j) in &segs {
            let col = self.colour(*v, f.body[*i as usize]);
            let (a, b) = (
                c.px(s.view.project(&f.pos[*i as usize])),
                c.px(s.view.project(&f.pos[*j as usize])),
            );
            if c.inside(a) && c.inside(b) {
                self.root
                    .draw(&PathElement::new(vec![a, b], col.stroke_width(1)))?;
            }
        }
        Ok(())
    }

    /// Draws the kept nodes left with no intact bond (free fragments of
    /// one node) as dots.
    fn lone_nodes(&self) -> super::DrawResult {
        let f = self.f;
        let mut has = vec![false; f.pos.len()];
        for (i, j) in &f.lines {
            has[*i as usize] = true;
            has[*j as usize] = true;
        }
        for i in (0..f.pos.len()).filter(|&i| self.keep[i] && !has[i]) {
            let col = self.colour(value(f, self.s.color, i), f.body[i]);
            let p = self.c.px(self.s.view.project(&f.pos[i]));
            if self.c.inside(p) {
                self.root.draw(&Circle::new(p, 1, col.filled()))?;
            }
        }
        Ok(())
    }

    /// Draws the title, the time stamp line, the length scale (bottom
    /// left, about a fifth of `x_span` nm) and the view's name.
    fn captions(&self, x_span: f64) -> super::DrawResult {
        let (root, c, f, s) = (self.root, &self.c, self.f, self.s);
        let font = super::font::FAMILY;
        let broken: usize = f.damage.iter().filter(|d| **d > 0.0).count();
        root.draw(&Text::new(
            s.title.clone(),
            (c.margin, 10),
            (font, 22).into_font().color(&BLACK),
        ))?;
        root.draw(&Text::new(
            format!(
                "t = {:.3} ns   step {}   {} nodes, {} intact bonds, {} damaged nodes",
                f.time_ns,
                f.step,
                f.pos.len(),
                f.lines.len(),
                broken
            ),
            (c.margin, 36),
            (font, 15).into_font().color(&RGBColor(60, 60, 60)),
        ))?;
        let (bx, by) = (c.margin + 10, c.h - c.margin - 6);
        let lp = draw_scale_bar(root, scale_length(x_span), c.scale, (bx, by), 15)?;
        let view = match s.view {
            View::Top => "view: top (x right, y up)",
            View::Side => "view: side (x right, z up)",
            View::Iso => "view: oblique",
        };
        root.draw(&Text::new(
            format!("{view}{}", if s.cut { ", half cut" } else { "" }),
            (bx + lp + 16, by - 8),
            (font, 13).into_font().color(&RGBColor(90, 90, 90)),
        ))?;
        Ok(())
    }

    /// Draws the colour bar on the right, with its ticks and name (or,
    /// coloured by body, the legend's heading).
    fn colour_bar(&self) -> super::DrawResult {
        let (root, c, s, (lo, hi)) = (self.root, &self.c, self.s, self.range);
        let font = super::font::FAMILY;
        let (bx0, bx1) = (c.w - c.right + 10, c.w - c.right + 34);
        let (bt, bb) = (c.top + c.margin + 20, c.h - c.margin - 40);
        if s.color == ColorBy::Body {
            root.draw(&Text::new(
                "colour: body".to_string(),
                (bx0, c.top + c.margin),
                (font, 14).into_font().color(&BLACK),
            ))?;
            return Ok(());
        }
        for y in bt..=bb {
            let t = (bb - y) as f64 / (bb - bt) as f64;
            root.draw(&PathElement::new(vec![(bx0, y), (bx1, y)], viridis(t)))?;
        }
        root.draw(&Rectangle::new(
            [(bx0, bt), (bx1, bb)],
            BLACK.stroke_width(1),
        ))?;
        // One tick a decade when the range is whole decades, else 5.
        let span = hi - lo;
        let ticks = if (span - span.round()).abs() < 1e-9 && (2.0..=10.0).contains(&span) {
            span.round() as i32
        } else {
            5
        };
        for k in 0..=ticks {
            let v = lo + (hi - lo) * k as f64 / ticks as f64;
            let y = bb - (bb - bt) * k / ticks;
            root.draw(&PathElement::new(vec![(bx1, y), (bx1 + 5, y)], BLACK))?;
            let label = match s.color {
                ColorBy::LogStrainEnergy if ticks as f64 == span => format!("{v:.0}"),
                ColorBy::LogStrainEnergy => format!("{v:.1}"),
                _ => format!("{v:.2}"),
            };
            root.draw(&Text::new(
                label,
                (bx1 + 8, y - 7),
                (font, 13).into_font().color(&BLACK),
            ))?;
        }
        let name = match s.color {
            ColorBy::LogStrainEnergy => "log10 strain energy\ndensity (GPa)",
            _ => "damage",
        };
        for (k, l) in name.lines().enumerate() {
            root.draw(&Text::new(
                l.to_string(),
                (bx0 - 12, c.top + c.margin - 22 + 16 * k as i32),
                (font, 13).into_font().color(&BLACK),
            ))?;
        }
        Ok(())
    }
}

/// Draws one frame to `path` (atomically), with colour range `range` and
/// projected extent `ext` (shared by frames that are to be compared).
pub fn draw_frame(
    path: &Path,
    f: &Frame,
    s: &Style,
    range: (f64, f64),
    ext: ((f64, f64), (f64, f64)),
) -> Result<()> {
    super::font::register();
    super::write_png_atomic(path, |tmp| {
        let root = BitMapBackend::new(tmp, s.size).into_drawing_area();
        root.fill(&WHITE)?;
        let p = Painter {
            root: &root,
            c: Canvas::new(s.size, ext),
            f,
            s,
            keep: kept(f, s),
            range,
        };
        p.bonds()?;
        p.lone_nodes()?;
        let ((x0, x1), _) = ext;
        p.captions(x1 - x0)?;
        p.colour_bar()?;
        root.present()?;
        Ok(())
    })
}

/// The frames of a run directory (`frame_NNNN.vtk`, legacy VTK with or
/// without field data `TIME`), in order. A directory of XML frames alone
/// (`run.frame_format = "vtp"` or `"vtu"`) is refused, naming the format:
/// pictures are drawn from legacy frames.
pub fn frame_files(run_dir: &Path) -> Result<Vec<PathBuf>> {
    let rd = std::fs::read_dir(run_dir).map_err(|e| Error::io(run_dir, e))?;
    let mut v: Vec<PathBuf> = Vec::new();
    let mut xml = None;
    for e in rd {
        let e = e.map_err(|e| Error::io(run_dir, e))?;
        let name = e.file_name().to_string_lossy().to_string();
        if name.starts_with("frame_") && name.ends_with(".vtk") {
            v.push(e.path());
        } else if name.starts_with("frame_") && (name.ends_with(".vtp") || name.ends_with(".vtu")) {
            xml = Some(name);
        }
    }
    if let (true, Some(name)) = (v.is_empty(), xml) {
        return Err(Error::invalid(
            "RUN_DIR",
            run_dir.display(),
            format!(
                "holds VTK XML frames ({name}, run.frame_format = \"{}\"), and `render` draws legacy VTK frames: run the scene again with run.frame_format = \"binary\" (ParaView, PyVista and meshio read the XML frames)",
                &name[name.len() - 3..]
            ),
        ));
    }
    v.sort();
    Ok(v)
}

/// Renders `frames` of a run with one colour range and extent (so that
/// they compare), each to `out/<frame stem>.png`; returns the files.
pub fn render_frames(frames: &[Frame], s: &Style, out: &Path) -> Result<Vec<PathBuf>> {
    let refs: Vec<&Frame> = frames.iter().collect();
    let range = color_range(&refs, s);
    let ext = extent(&refs, s);
    let mut written = Vec::new();
    for f in frames {
        let stem = f
            .path
            .file_stem()
            .map(|s| s.to_string_lossy().to_string())
            .unwrap_or_else(|| format!("frame_step{}", f.step));
        let p = out.join(format!("{stem}.png"));
        draw_frame(&p, f, s, range, ext)?;
        written.push(p);
    }
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn colour_range_and_scale() {
        let f = Frame::parse(Path::new("t.vtk"), crate::formats::vtk::TINY).unwrap();
        let s = Style::default();
        assert_eq!(color_range(&[&f], &s), (-3.0, -2.0));
        assert_eq!(scale_length(100.0), 20.0);
        assert_eq!(scale_length(9.0), 1.0);
        assert_eq!(viridis(0.0), RGBColor(68, 1, 84));
        assert_eq!(viridis(1.0), RGBColor(253, 231, 37));
    }
}
