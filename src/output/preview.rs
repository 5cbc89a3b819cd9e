//! A PNG preview of a network in the style of the paper's figures 1 and 2:
//! fibers as lines, in two orthographic views (top, looking down z, and an
//! oblique view), coloured by family; CNTs in dark grey.

use crate::error::Result;
use crate::geometry::Vec3;
use crate::network::{BodyKind, Network};
use plotters::prelude::*;
use std::path::Path;

const PALETTE: [RGBColor; 6] = [
    RGBColor(20, 20, 20),
    RGBColor(200, 40, 40),
    RGBColor(30, 90, 200),
    RGBColor(30, 150, 60),
    RGBColor(170, 90, 10),
    RGBColor(120, 40, 160),
];

/// A view: projects a point to 2-D (right, up).
type View = fn(&Vec3) -> (f64, f64);

fn top(p: &Vec3) -> (f64, f64) {
    (p.x, p.y)
}

fn oblique(p: &Vec3) -> (f64, f64) {
    // Rotate 35° about z, then tilt the view 60° from the z axis.
    let (s, c) = 35f64.to_radians().sin_cos();
    let (x, y) = (c * p.x - s * p.y, s * p.x + c * p.y);
    let (ts, tc) = 60f64.to_radians().sin_cos();
    (x, y * tc + p.z * ts)
}

/// Writes the preview to `path` (rendered to `*.tmp.png`, then renamed).
pub fn write_preview_png(path: &Path, net: &Network) -> Result<()> {
    crate::viz::write_png_atomic(path, |tmp| render(tmp, net))
}

fn render(tmp: &Path, net: &Network) -> std::result::Result<(), Box<dyn std::error::Error>> {
    let (w, h) = (1600u32, 800u32);
    let root = BitMapBackend::new(tmp, (w, h)).into_drawing_area();
    root.fill(&WHITE)?;
    let (left, right) = root.split_horizontally(w / 2);
    for (area, view, name) in [
        (left, top as View, "top view (x right, y up)"),
        (right, oblique as View, "oblique view"),
    ] {
        draw_view(&area, net, view, name)?;
    }
    root.present()?;
    Ok(())
}

fn draw_view(
    area: &DrawingArea<BitMapBackend, plotters::coord::Shift>,
    net: &Network,
    view: View,
    name: &str,
) -> std::result::Result<(), Box<dyn std::error::Error>> {
    crate::viz::font::register();
    let font = crate::viz::font::FAMILY;
    let pts: Vec<(f64, f64)> = net.nodes.position.iter().map(view).collect();
    if pts.is_empty() {
        return Ok(());
    }
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for &(x, y) in &pts {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    let (pw, ph) = area.dim_in_pixel();
    let margin = 60.0;
    let span = (x1 - x0).max(y1 - y0).max(1e-9);
    let scale = ((pw as f64 - 2.0 * margin).min(ph as f64 - 2.0 * margin)) / span;
    let (cx, cy) = ((x0 + x1) / 2.0, (y0 + y1) / 2.0);
    let px = |(x, y): (f64, f64)| -> (i32, i32) {
        (
            (pw as f64 / 2.0 + (x - cx) * scale).round() as i32,
            (ph as f64 / 2.0 - (y - cy) * scale).round() as i32,
        )
    };
    area.draw(&Rectangle::new(
        [(1, 1), (pw as i32 - 2, ph as i32 - 2)],
        RGBColor(200, 200, 200),
    ))?;
    // Fibers first, then CNTs on top (rings and axial lines, thicker).
    for b in net.bodies.iter().filter(|b| b.kind == BodyKind::Fiber) {
        let pixels: Vec<(i32, i32)> = b.range().map(|i| px(pts[i])).collect();
        let color = PALETTE[b.group as usize % PALETTE.len()];
        if pixels.len() >= 2 {
            area.draw(&PathElement::new(pixels, color.stroke_width(1)))?;
        } else if let Some(&p) = pixels.first() {
            area.draw(&Circle::new(p, 1, color.filled()))?;
        }
    }
    let cnt_color = RGBColor(0, 110, 200);
    for b in net.bodies.iter().filter(|b| b.kind == BodyKind::Cnt) {
        let ring = net.groups[b.group as usize]
            .nodes_per_ring
            .unwrap_or(b.len)
            .max(1);
        let rings = b.len / ring;
        for k in 0..rings {
            let s = b.start + k * ring;
            let mut l: Vec<(i32, i32)> = (s..s + ring).map(|i| px(pts[i])).collect();
            l.push(px(pts[s]));
            area.draw(&PathElement::new(l, cnt_color.stroke_width(2)))?;
        }
        for j in 0..ring {
            let l: Vec<(i32, i32)> = (0..rings)
                .map(|k| px(pts[b.start + k * ring + j]))
                .collect();
            area.draw(&PathElement::new(l, cnt_color.stroke_width(1)))?;
        }
    }
    // Title, legend of the groups, and a length scale.
    area.draw(&Text::new(
        format!("{name}: {} nodes, {} bodies", pts.len(), net.bodies.len()),
        (12, 10),
        (font, 18).into_font().color(&BLACK),
    ))?;
    for (g, grp) in net.groups.iter().enumerate() {
        let color = if grp.kind == BodyKind::Cnt {
            cnt_color
        } else {
            PALETTE[g % PALETTE.len()]
        };
        let y = 36 + 18 * g as i32;
        area.draw(&PathElement::new(
            vec![(14, y + 7), (34, y + 7)],
            color.stroke_width(3),
        ))?;
        area.draw(&Text::new(
            format!(
                "{} ({})",
                grp.name,
                if grp.kind == BodyKind::Cnt {
                    "CNT"
                } else {
                    "fibers"
                }
            ),
            (40, y),
            (font, 14).into_font().color(&BLACK),
        ))?;
    }
    let len = crate::viz::render::scale_length(span);
    let (bx, by) = (14, ph as i32 - 16);
    let lp = (len * scale).round() as i32;
    area.draw(&PathElement::new(
        vec![(bx, by), (bx + lp, by)],
        BLACK.stroke_width(3),
    ))?;
    area.draw(&Text::new(
        format!("{} nm", crate::viz::chart::short(len)),
        (bx, by - 22),
        (font, 14).into_font().color(&BLACK),
    ))?;
    Ok(())
}
