//! `nodes.csv`, `fibers.vtk` (legacy VTK polydata), `stats.json` and
//! `network.data` (the network with its bonds, for OVITO and LAMMPS).

use super::write_atomic;
use crate::base::error::Result;
use crate::base::units::LammpsUnits;
use crate::formats::lammps_data::{write_bond_data, BondData};
use crate::model::family::BondKind;
use crate::model::network::{Body, BodyKind, Network};
use crate::model::Model;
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

/// The bond type of a family of `kind` in `network.data` (from 1, the
/// same for every scene): 1 fiber, 2 cnt, 3 solid, 4 crossover, 5
/// interface.
pub fn bond_type(kind: BondKind) -> u32 {
    match kind {
        BondKind::Fiber => 1,
        BondKind::Cnt => 2,
        BondKind::Solid => 3,
        BondKind::Crossover => 4,
        BondKind::Interface => 5,
    }
}

/// The names of the bond types, in type order ([`bond_type`]).
pub const BOND_TYPE_NAMES: [&str; 5] = ["fiber", "cnt", "solid", "crossover", "interface"];

/// Every bond of `m` once (node, node, bond type): node indices from 0,
/// the lower first, family by family and row by row; broken bonds too, as
/// the initial network has them (so the file is the same whatever state
/// the model's bonds are in).
fn all_bonds(m: &Model) -> impl Iterator<Item = (u32, u32, u32)> + '_ {
    let n = m.len();
    m.bonds.iter().flat_map(move |f| {
        let t = bond_type(f.kind);
        (0..n).flat_map(move |i| {
            f.row_range(i).filter_map(move |b| {
                let j = f.partner(b);
                ((i as u32) < j).then_some((i as u32, j, t))
            })
        })
    })
}

/// Writes `network.data`: the initial network of `m` as a LAMMPS data file
/// of `atom_style bond` in the LAMMPS system `units`
/// ([`crate::formats::lammps_data::write_bond_data`]): node id as atom id,
/// body (fiber) + 1 as molecule id, material + 1 as atom type, a bond
/// type per bond family ([`bond_type`]). OVITO loads it, then the run's
/// `dump.lammpstrj` as its trajectory, and shows the fibers as bonded
/// chains. Written atomically.
pub fn write_network_data(path: &Path, m: &Model, scene: &str, units: LammpsUnits) -> Result<()> {
    let types: Vec<String> = m
        .materials
        .iter()
        .enumerate()
        .map(|(k, mat)| format!("{} {}", k + 1, mat.name))
        .collect();
    let bond_names: Vec<String> = BOND_TYPE_NAMES
        .iter()
        .enumerate()
        .map(|(k, b)| format!("{} {b}", k + 1))
        .collect();
    let comments = [
        format!("LAMMPS units {units}; read with atom_style bond (OVITO: load this file, then dump.lammpstrj as its trajectory)"),
        "atom-ID = node id (nodes.csv id, dump id); molecule-ID = fiber + 1 (nodes.csv fiber from 0); atom-type = material + 1 (dump type)".into(),
        format!("atom types: {}", types.join(", ")),
        format!("bond types (bond family): {}", bond_names.join(", ")),
        "positions are the initial (reference) ones; no Masses section (per-node masses are density x volume)".into(),
    ];
    let title = format!(
        "LAMMPS data file written by perinet {}: network of scene {scene}",
        env!("CARGO_PKG_VERSION")
    );
    let nbonds = all_bonds(m).count();
    let d = BondData {
        title: &title,
        comments: &comments,
        units,
        positions: &m.nodes.position,
        molecule: &m.nodes.body,
        atom_type: &m.nodes.material,
        atom_types: m.materials.len().max(1),
        bond_types: BOND_TYPE_NAMES.len(),
        pad_nm: 1.0,
    };
    write_atomic(path, |w| write_bond_data(w, &d, nbonds, all_bonds(m)))
}
