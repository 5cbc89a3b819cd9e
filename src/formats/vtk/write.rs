//! The writers of a frame in legacy VTK, ASCII and BINARY: current
//! positions, intact bonds as lines, and point data displacement,
//! velocity, damage, strain-energy density (aJ/nm³ = GPa), its log10
//! (floored at 1e-30), fiber (body) and material. Both encodings hold the
//! same values (binary: big-endian f64 and i32 blocks, each followed by a
//! newline, as VTK's own writer).

use crate::base::geometry::Vec3;
use std::io::Write;

/// What a frame holds, as the writers read it: one value a node of each
/// point field, computed as it is written (a frame's peak memory is the
/// file's buffer, not a copy of its fields).
pub trait FrameSource {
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
    /// The intact bonds (i, j), i < j, in the order they are written.
    fn lines(&self) -> Box<dyn Iterator<Item = (u32, u32)> + '_>;
    /// Body (fiber or CNT) index per node.
    fn bodies(&self) -> &[u32];
    /// Material index per node.
    fn materials(&self) -> &[u32];
}

/// The f64 point scalars, by name, in file order: damage, the
/// strain-energy density and its log10 (floored at 1e-30).
fn scalars(f: &dyn FrameSource) -> [(&'static str, Box<dyn Iterator<Item = f64> + '_>); 3] {
    let n = f.positions().len();
    [
        ("damage", Box::new(f.damage().iter().copied())),
        (
            "strain_energy_density",
            Box::new((0..n).map(|i| f.strain_energy_density(i))),
        ),
        (
            "log10_strain_energy_density",
            Box::new((0..n).map(|i| f.strain_energy_density(i).max(1e-30).log10())),
        ),
    ]
}

/// The integer point scalars, by name, in file order.
fn integers(f: &dyn FrameSource) -> [(&'static str, &[u32]); 2] {
    [("fiber", f.bodies()), ("material", f.materials())]
}

/// The header lines up to the points' section (`encoding`: ASCII or
/// BINARY); the title is "perinet frame step N t = T ns".
fn head(w: &mut dyn Write, f: &dyn FrameSource, encoding: &str) -> std::io::Result<()> {
    writeln!(w, "# vtk DataFile Version 3.0")?;
    writeln!(w, "perinet frame step {} t = {} ns", f.step(), f.time_ns())?;
    writeln!(w, "{encoding}\nDATASET POLYDATA")?;
    writeln!(w, "POINTS {} double", f.positions().len())
}

/// Writes `f` as legacy VTK ASCII, shortest round-trip numbers.
pub fn write_ascii(w: &mut dyn Write, f: &dyn FrameSource) -> std::io::Result<()> {
    let n = f.positions().len();
    let lines = f.lines().count();
    head(w, f, "ASCII")?;
    for p in f.positions() {
        writeln!(w, "{} {} {}", p.x, p.y, p.z)?;
    }
    writeln!(w, "LINES {} {}", lines, lines * 3)?;
    for (a, b) in f.lines() {
        writeln!(w, "2 {a} {b}")?;
    }
    writeln!(w, "POINT_DATA {n}")?;
    writeln!(w, "VECTORS displacement double")?;
    for i in 0..n {
        let u = f.displacement(i);
        writeln!(w, "{} {} {}", u.x, u.y, u.z)?;
    }
    writeln!(w, "VECTORS velocity double")?;
    for v in f.velocities() {
        writeln!(w, "{} {} {}", v.x, v.y, v.z)?;
    }
    for (name, data) in scalars(f) {
        writeln!(w, "SCALARS {name} double 1\nLOOKUP_TABLE default")?;
        for v in data {
            writeln!(w, "{v}")?;
        }
    }
    for (name, data) in integers(f) {
        writeln!(w, "SCALARS {name} int 1\nLOOKUP_TABLE default")?;
        for v in data {
            writeln!(w, "{v}")?;
        }
    }
    Ok(())
}

/// Writes `f` as legacy VTK BINARY: the ASCII file's sections with each
/// block of numbers as big-endian f64 (i32 for the lines and the integer
/// scalars), a newline after each block.
pub fn write_binary(w: &mut dyn Write, f: &dyn FrameSource) -> std::io::Result<()> {
    let n = f.positions().len();
    let lines = f.lines().count();
    head(w, f, "BINARY")?;
    vec3s(w, &mut f.positions().iter().copied())?;
    writeln!(w, "LINES {} {}", lines, lines * 3)?;
    for (a, b) in f.lines() {
        for v in [2, a as i32, b as i32] {
            w.write_all(&v.to_be_bytes())?;
        }
    }
    writeln!(w, "\nPOINT_DATA {n}\nVECTORS displacement double")?;
    vec3s(w, &mut (0..n).map(|i| f.displacement(i)))?;
    writeln!(w, "VECTORS velocity double")?;
    vec3s(w, &mut f.velocities().iter().copied())?;
    for (name, mut data) in scalars(f) {
        writeln!(w, "SCALARS {name} double 1\nLOOKUP_TABLE default")?;
        f64s(w, &mut data)?;
    }
    for (name, data) in integers(f) {
        writeln!(w, "SCALARS {name} int 1\nLOOKUP_TABLE default")?;
        for &v in data {
            w.write_all(&(v as i32).to_be_bytes())?;
        }
        w.write_all(b"\n")?;
    }
    Ok(())
}

/// Writes `values` as big-endian f64, then a newline (a VTK binary block).
fn f64s(w: &mut dyn Write, values: &mut dyn Iterator<Item = f64>) -> std::io::Result<()> {
    for v in values {
        w.write_all(&v.to_be_bytes())?;
    }
    w.write_all(b"\n")
}

/// Writes vectors as a VTK binary block of big-endian f64 triples.
fn vec3s(w: &mut dyn Write, values: &mut dyn Iterator<Item = Vec3>) -> std::io::Result<()> {
    f64s(w, &mut values.flat_map(|v| [v.x, v.y, v.z]))
}
