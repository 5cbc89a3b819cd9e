//! The writers of a frame in legacy VTK, ASCII and BINARY: the frame's
//! time as field data `TIME` (as ParaView writes it), current positions,
//! intact bonds as lines, and point data displacement, velocity, damage,
//! strain-energy density (aJ/nm³ = GPa), its log10 (floored at 1e-30),
//! fiber (body) and material. Both encodings hold the same values
//! (binary: big-endian f64 and i32 blocks, each followed by a newline, as
//! VTK's own writer). Every section is streamed ([`super::stream`]).

use super::stream::{push_f64, Stream};
use crate::base::geometry::Vec3;
use rayon::prelude::*;
use std::io::Write;

/// What a frame holds, as the writers read it: one value a node of each
/// point field, computed as it is written (a frame's peak memory is a
/// batch of formatted blocks, not a copy of its fields). `Sync`: the
/// writers read it from several threads.
pub trait FrameSource: Sync {
    /// Step of the frame.
    fn step(&self) -> u64;
    /// Simulated time, ns.
    fn time_ns(&self) -> f64;
    /// Current positions, nm: one a node.
    fn positions(&self) -> &[Vec3];
    /// Displacement of node `i` from its reference position, nm.
    fn displacement(&self, i: usize) -> Vec3;
    /// Velocities, nm/ns.
    fn velocities(&self) -> &[Vec3];
    /// Damage per node.
    fn damage(&self) -> &[f64];
    /// Strain-energy density of node `i`, aJ/nm³.
    fn strain_energy_density(&self, i: usize) -> f64;
    /// How many blocks the intact bonds are cut into: the lines in file
    /// order are those of block 0, then block 1, and so on.
    fn line_blocks(&self) -> usize;
    /// Passes the intact bonds (i, j), i < j, of block `k` to `out`, in
    /// the order they are written.
    fn lines_in(&self, k: usize, out: &mut dyn FnMut(u32, u32));
    /// Body (fiber or CNT) index per node.
    fn bodies(&self) -> &[u32];
    /// Material index per node.
    fn materials(&self) -> &[u32];
}

/// The values of a point-data field, node by node.
#[derive(Clone, Copy)]
pub(super) enum Values {
    /// Three doubles a node.
    Vector(fn(&dyn FrameSource, usize) -> Vec3),
    /// One double a node.
    Double(fn(&dyn FrameSource, usize) -> f64),
    /// One integer a node (written as i32).
    Int(fn(&dyn FrameSource, usize) -> u32),
}

/// The point-data fields, by name, in file order.
pub(super) const POINT_DATA: [(&str, Values); 7] = [
    ("displacement", Values::Vector(|f, i| f.displacement(i))),
    ("velocity", Values::Vector(|f, i| f.velocities()[i])),
    ("damage", Values::Double(|f, i| f.damage()[i])),
    (
        "strain_energy_density",
        Values::Double(|f, i| f.strain_energy_density(i)),
    ),
    (
        "log10_strain_energy_density",
        Values::Double(|f, i| f.strain_energy_density(i).max(1e-30).log10()),
    ),
    ("fiber", Values::Int(|f, i| f.bodies()[i])),
    ("material", Values::Int(|f, i| f.materials()[i])),
];

/// The lines of each of the frame's line blocks, counted in parallel.
pub(super) fn line_counts(f: &dyn FrameSource) -> Vec<usize> {
    (0..f.line_blocks())
        .into_par_iter()
        .map(|k| {
            let mut c = 0;
            f.lines_in(k, &mut |_, _| c += 1);
            c
        })
        .collect()
}

/// The node index `i` as the i32 a VTK file holds, or an error (a frame of
/// more than 2³¹ − 1 nodes has no i32 index).
pub(super) fn index_i32(n: usize) -> std::io::Result<()> {
    if n > i32::MAX as usize {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            format!("{n} nodes: VTK's 32-bit indices hold at most {}", i32::MAX),
        ));
    }
    Ok(())
}

/// The header lines up to the points' section (`encoding`: ASCII or
/// BINARY): the title "perinet frame step N t = T ns" and the frame's
/// time as field data `TIME` (ns), one double, as ParaView's writer
/// writes it (VTK's legacy format, "Field Data"; binary: big-endian).
fn head(w: &mut dyn Write, f: &dyn FrameSource, binary: bool) -> std::io::Result<()> {
    writeln!(w, "# vtk DataFile Version 3.0")?;
    writeln!(w, "perinet frame step {} t = {} ns", f.step(), f.time_ns())?;
    let encoding = if binary { "BINARY" } else { "ASCII" };
    writeln!(w, "{encoding}\nDATASET POLYDATA")?;
    writeln!(w, "FIELD FieldData 1\nTIME 1 1 double")?;
    if binary {
        w.write_all(&f.time_ns().to_be_bytes())?;
        w.write_all(b"\n")?;
    } else {
        writeln!(w, "{}", f.time_ns())?;
    }
    writeln!(w, "POINTS {} double", f.positions().len())
}

/// Appends a vector as an ASCII row "x y z\n".
fn push_vec3(b: &mut Vec<u8>, v: Vec3) {
    push_f64(b, v.x);
    b.push(b' ');
    push_f64(b, v.y);
    b.push(b' ');
    push_f64(b, v.z);
    b.push(b'\n');
}

/// Writes `f` as legacy VTK ASCII, shortest round-trip numbers.
pub fn write_ascii(w: &mut dyn Write, f: &dyn FrameSource) -> std::io::Result<()> {
    let n = f.positions().len();
    index_i32(n)?;
    let counts = line_counts(f);
    let lines: usize = counts.iter().sum();
    let mut s = Stream::new();
    head(w, f, false)?;
    s.nodes(w, n, |r, b| r.for_each(|i| push_vec3(b, f.positions()[i])))?;
    writeln!(w, "LINES {} {}", lines, lines * 3)?;
    s.blocks(w, counts.len(), |k, b| {
        f.lines_in(k, &mut |i, j| {
            let _ = writeln!(b, "2 {i} {j}");
        })
    })?;
    writeln!(w, "POINT_DATA {n}")?;
    for (name, values) in POINT_DATA {
        match values {
            Values::Vector(g) => {
                writeln!(w, "VECTORS {name} double")?;
                s.nodes(w, n, |r, b| r.for_each(|i| push_vec3(b, g(f, i))))?;
            }
            Values::Double(g) => {
                writeln!(w, "SCALARS {name} double 1\nLOOKUP_TABLE default")?;
                s.nodes(w, n, |r, b| {
                    r.for_each(|i| {
                        push_f64(b, g(f, i));
                        b.push(b'\n');
                    })
                })?;
            }
            Values::Int(g) => {
                writeln!(w, "SCALARS {name} int 1\nLOOKUP_TABLE default")?;
                s.nodes(w, n, |r, b| {
                    r.for_each(|i| {
                        let _ = writeln!(b, "{}", g(f, i) as i32);
                    })
                })?;
            }
        }
    }
    Ok(())
}

/// Writes `f` as legacy VTK BINARY: the ASCII file's sections with each
/// block of numbers as big-endian f64 (i32 for the lines and the integer
/// scalars), a newline after each block.
pub fn write_binary(w: &mut dyn Write, f: &dyn FrameSource) -> std::io::Result<()> {
    let n = f.positions().len();
    index_i32(n)?;
    let counts = line_counts(f);
    let lines: usize = counts.iter().sum();
    let mut s = Stream::new();
    let be3 = |b: &mut Vec<u8>, v: Vec3| {
        for x in [v.x, v.y, v.z] {
            b.extend_from_slice(&x.to_be_bytes());
        }
    };
    head(w, f, true)?;
    s.nodes(w, n, |r, b| r.for_each(|i| be3(b, f.positions()[i])))?;
    writeln!(w, "\nLINES {} {}", lines, lines * 3)?;
    s.blocks(w, counts.len(), |k, b| {
        f.lines_in(k, &mut |i, j| {
            for v in [2, i as i32, j as i32] {
                b.extend_from_slice(&v.to_be_bytes());
            }
        })
    })?;
    writeln!(w, "\nPOINT_DATA {n}")?;
    for (name, values) in POINT_DATA {
        match values {
            Values::Vector(g) => {
                writeln!(w, "VECTORS {name} double")?;
                s.nodes(w, n, |r, b| r.for_each(|i| be3(b, g(f, i))))?;
            }
            Values::Double(g) => {
                writeln!(w, "SCALARS {name} double 1\nLOOKUP_TABLE default")?;
                s.nodes(w, n, |r, b| {
                    r.for_each(|i| b.extend_from_slice(&g(f, i).to_be_bytes()))
                })?;
            }
            Values::Int(g) => {
                writeln!(w, "SCALARS {name} int 1\nLOOKUP_TABLE default")?;
                s.nodes(w, n, |r, b| {
                    r.for_each(|i| b.extend_from_slice(&(g(f, i) as i32).to_be_bytes()))
                })?;
            }
        }
        w.write_all(b"\n")?;
    }
    Ok(())
}
