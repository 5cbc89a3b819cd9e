//! A PNG preview of a network in the style of the paper's figures 1 and 2:
//! fibers as lines, in two orthographic views (top, looking down z, and an
//! oblique view), coloured by family; CNTs in blue.

use super::network_files::cnt_polylines;
use crate::base::error::Result;
use crate::io::viz::render::{draw_scale_bar, scale_length, View};
use crate::io::viz::{Area, DrawResult};
use crate::model::network::{BodyKind, Network};
use plotters::prelude::*;
use std::path::Path;

/// The colours of the fiber families, in family order (cycled).
const PALETTE: [RGBColor; 6] = [
    RGBColor(20, 20, 20),
    RGBColor(200, 40, 40),
    RGBColor(30, 90, 200),
    RGBColor(30, 150, 60),
    RGBColor(170, 90, 10),
    RGBColor(120, 40, 160),
];

/// The colour of the CNTs.
const CNT_COLOR: RGBColor = RGBColor(0, 110, 200);

/// Writes the preview to `path` (rendered to a temporary `*.tmp.png`, then renamed).
pub fn write_preview_png(path: &Path, net: &Network) -> Result<()> {
    crate::io::viz::write_png_atomic(path, |tmp| render(tmp, net))
}

fn render(tmp: &Path, net: &Network) -> DrawResult {
    let (w, h) = (1600u32, 800u32);
    let root = BitMapBackend::new(tmp, (w, h)).into_drawing_area();
    root.fill(&WHITE)?;
    let (left, right) = root.split_horizontally(w / 2);
    for (area, view, name) in [
        (left, View::Top, "top view (x right, y up)"),
        (right, View::Iso, "oblique view"),
    ] {
        draw_view(&area, net, view, name)?;
    }
    root.present()?;
    Ok(())
}

/// The map from projected nm to a panel's pixels: the points centred, their
/// larger span filling the panel less a margin.
struct Fit {
    /// Panel size, pixels.
    pw: u32,
    ph: u32,
    /// The larger of the points' two spans, nm.
    span: f64,
    /// Pixels a nm.
    scale: f64,
    /// Centre of the points' extent, nm.
    cx: f64,
    cy: f64,
}

impl Fit {
    /// The fit of `pts` (at least one, finite) into a panel of `pw` × `ph`
    /// pixels.
    fn new(pts: &[(f64, f64)], (pw, ph): (u32, u32)) -> Fit {
        let ((x0, x1), (y0, y1)) = crate::io::viz::bounds(pts.iter().copied());
        let margin = 60.0;
        let span = (x1 - x0).max(y1 - y0).max(1e-9);
        Fit {
            pw,
            ph,
            span,
            scale: ((pw as f64 - 2.0 * margin).min(ph as f64 - 2.0 * margin)) / span,
            cx: (x0 + x1) / 2.0,
            cy: (y0 + y1) / 2.0,
        }
    }

    /// The pixel of a projected point.
    fn px(&self, (x, y): (f64, f64)) -> (i32, i32) {
        (
            (self.pw as f64 / 2.0 + (x - self.cx) * self.scale).round() as i32,
            (self.ph as f64 / 2.0 - (y - self.cy) * self.scale).round() as i32,
        )
    }
}

/// Draws one view of the network into `area`: a frame, the fibers, the
/// CNTs on top, the title with the legend of the families, and a length
/// scale.
fn draw_view(area: &Area, net: &Network, view: View, name: &str) -> DrawResult {
    crate::io::viz::font::register();
    let pts: Vec<(f64, f64)> = net
        .nodes
        .position
        .iter()
        .map(|p| view.project(&[p.x, p.y, p.z]))
        .collect();
    if pts.is_empty() {
        return Ok(());
    }
    let fit = Fit::new(&pts, area.dim_in_pixel());
    area.draw(&Rectangle::new(
        [(1, 1), (fit.pw as i32 - 2, fit.ph as i32 - 2)],
        RGBColor(200, 200, 200),
    ))?;
    draw_bodies(area, net, &pts, &fit)?;
    draw_legend(area, net, name, pts.len())?;
    let len = scale_length(fit.span);
    draw_scale_bar(area, len, fit.scale, (14, fit.ph as i32 - 16), 14)?;
    Ok(())
}

/// Draws the fibers (one polyline each, a dot for a one-node fiber), then
/// the CNTs on top: their rings, thicker, and the lines along their axes.
fn draw_bodies(area: &Area, net: &Network, pts: &[(f64, f64)], fit: &Fit) -> DrawResult {
    for b in net.bodies.iter().filter(|b| b.kind == BodyKind::Fiber) {
        let pixels: Vec<(i32, i32)> = b.range().map(|i| fit.px(pts[i])).collect();
        let color = PALETTE[b.group as usize % PALETTE.len()];
        if pixels.len() >= 2 {
            area.draw(&PathElement::new(pixels, color.stroke_width(1)))?;
        } else if let Some(&p) = pixels.first() {
            area.draw(&Circle::new(p, 1, color.filled()))?;
        }
    }
    let pixels = |l: &[usize]| -> Vec<(i32, i32)> { l.iter().map(|&i| fit.px(pts[i])).collect() };
    for b in net.bodies.iter().filter(|b| b.kind == BodyKind::Cnt) {
        let (rings, axes) = cnt_polylines(net, b);
        for l in &rings {
            area.draw(&PathElement::new(pixels(l), CNT_COLOR.stroke_width(2)))?;
        }
        for l in &axes {
            area.draw(&PathElement::new(pixels(l), CNT_COLOR.stroke_width(1)))?;
        }
    }
    Ok(())
}

/// Draws the view's title (with the counts of `nodes` and bodies) and the
/// legend of the families.
fn draw_legend(area: &Area, net: &Network, name: &str, nodes: usize) -> DrawResult {
    let font = crate::io::viz::font::FAMILY;
    area.draw(&Text::new(
        format!("{name}: {nodes} nodes, {} bodies", net.bodies.len()),
        (12, 10),
        (font, 18).into_font().color(&BLACK),
    ))?;
    for (g, grp) in net.groups.iter().enumerate() {
        let (color, kind) = if grp.kind == BodyKind::Cnt {
            (CNT_COLOR, "CNT")
        } else {
            (PALETTE[g % PALETTE.len()], "fibers")
        };
        let y = 36 + 18 * g as i32;
        area.draw(&PathElement::new(
            vec![(14, y + 7), (34, y + 7)],
            color.stroke_width(3),
        ))?;
        area.draw(&Text::new(
            format!("{} ({kind})", grp.name),
            (40, y),
            (font, 14).into_font().color(&BLACK),
        ))?;
    }
    Ok(())
}
