//! `nodes.csv`, `fibers.vtk` (legacy VTK polydata) and `stats.json`.

use super::write_atomic;
use crate::base::error::Result;
use crate::model::network::{Body, BodyKind, Network};
use std::path::Path;

/// Writes `nodes.csv`: `id,fiber,family,material,x,y,z,volume` (id from 1;
/// positions nm, volume nm³; floats in shortest round-trip form).
pub fn write_nodes_csv(path: &Path, net: &Network) -> Result<()> {
    write_atomic(path, |w| {
        let mut c = csv::Writer::from_writer(w);
        c.write_record(["id", "fiber", "family", "material", "x", "y", "z", "volume"])?;
        let n = &net.nodes;
        for i in 0..n.len() {
            let p = n.position[i];
            c.write_record([
                (i + 1).to_string(),
                n.body[i].to_string(),
                n.group[i].to_string(),
                n.material[i].to_string(),
                p.x.to_string(),
                p.y.to_string(),
                p.z.to_string(),
                n.volume[i].to_string(),
            ])?;
        }
        c.flush()?;
        Ok(())
    })
}

/// The polylines of CNT body `b` (node indices): each ring closed (its
/// first node again at the end), then, with two rings or more, one line
/// along the axis per position on the ring. Rings are stored
/// consecutively, `nodes_per_ring` nodes each (a body without it is one
/// ring).
pub(crate) fn cnt_polylines(net: &Network, b: &Body) -> (Vec<Vec<usize>>, Vec<Vec<usize>>) {
    let ring = net.groups[b.group as usize]
        .nodes_per_ring
        .unwrap_or(b.len)
        .max(1);
    let rings = b.len / ring;
    let closed = (0..rings)
        .map(|k| {
            let s = b.start + k * ring;
            let mut l: Vec<usize> = (s..s + ring).collect();
            l.push(s);
            l
        })
        .collect();
    let axes = if rings >= 2 {
        (0..ring)
            .map(|j| (0..rings).map(|k| b.start + k * ring + j).collect())
            .collect()
    } else {
        Vec::new()
    };
    (closed, axes)
}

/// Writes `fibers.vtk`: legacy ASCII VTK polydata, one polyline per fiber,
/// a closed polyline per CNT ring and one along the axis per ring position,
/// with point data `fiber`, `family`, `material`. ParaView reads it.
pub fn write_fibers_vtk(path: &Path, net: &Network) -> Result<()> {
    let mut lines: Vec<Vec<usize>> = Vec::new();
    for b in &net.bodies {
        match b.kind {
            BodyKind::Fiber => {
                if b.len >= 2 {
                    lines.push(b.range().collect());
                }
            }
            BodyKind::Solid => {} // points only
            BodyKind::Cnt => {
                let (rings, axes) = cnt_polylines(net, b);
                lines.extend(rings);
                lines.extend(axes);
            }
        }
    }
    write_atomic(path, |w| {
        let n = &net.nodes;
        writeln!(w, "# vtk DataFile Version 3.0")?;
        writeln!(w, "perinet network (nm)")?;
        writeln!(w, "ASCII")?;
        writeln!(w, "DATASET POLYDATA")?;
        writeln!(w, "POINTS {} double", n.len())?;
        for p in &n.position {
            writeln!(w, "{} {} {}", p.x, p.y, p.z)?;
        }
        let size: usize = lines.iter().map(|l| l.len() + 1).sum();
        writeln!(w, "LINES {} {}", lines.len(), size)?;
        for l in &lines {
            write!(w, "{}", l.len())?;
            for i in l {
                write!(w, " {i}")?;
            }
            writeln!(w)?;
        }
        writeln!(w, "POINT_DATA {}", n.len())?;
        for (name, data) in [
            ("fiber", &n.body),
            ("family", &n.group),
            ("material", &n.material),
        ] {
            writeln!(w, "SCALARS {name} int 1")?;
            writeln!(w, "LOOKUP_TABLE default")?;
            for v in data.iter() {
                writeln!(w, "{v}")?;
            }
        }
        writeln!(w, "SCALARS volume double 1")?;
        writeln!(w, "LOOKUP_TABLE default")?;
        for v in &n.volume {
            writeln!(w, "{v}")?;
        }
        Ok(())
    })
}

/// Writes `stats.json` (see [`crate::model::network::Stats`]).
pub fn write_stats_json(path: &Path, net: &Network) -> Result<()> {
    write_atomic(path, |w| {
        serde_json::to_writer_pretty(&mut *w, &net.stats)?;
        writeln!(w)
    })
}
