//! The writer of a frame in VTK XML (VTK's "VTK File Formats", XML file
//! formats): PolyData (`.vtp`, the bonds as `Lines`) or UnstructuredGrid
//! (`.vtu`, the bonds as `VTK_LINE` cells, for meshio, which reads no XML
//! PolyData), with the same point data as the legacy frames and the time
//! as field data `TIME` (ns). The arrays are appended raw binary,
//! little-endian, each after its UInt64 byte count, in the order of
//! their `offset`s; every array is streamed ([`super::stream`]).

use super::stream::Stream;
use super::write::{index_i32, line_counts, Values, POINT_DATA};
use super::FrameSource;
use crate::base::geometry::Vec3;
use std::io::Write;

/// The dataset type of an XML frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum XmlKind {
    /// `PolyData` (`.vtp`): bonds as `Lines`.
    PolyData,
    /// `UnstructuredGrid` (`.vtu`): bonds as cells of type `VTK_LINE` (3).
    UnstructuredGrid,
}

/// VTK's cell type of a line (vtkCellType.h `VTK_LINE`).
const VTK_LINE: u8 = 3;

/// One appended array: its XML attributes and byte length.
struct Array {
    name: &'static str,
    vtk_type: &'static str,
    components: usize,
    bytes: usize,
}

/// The arrays of a frame of `n` nodes and `lines` lines, in file order:
/// point data, points, then the lines' (or cells') connectivity, offsets
/// and (UnstructuredGrid) types.
fn arrays(kind: XmlKind, n: usize, lines: usize) -> Vec<Array> {
    let mut v: Vec<Array> = POINT_DATA
        .iter()
        .map(|(name, values)| {
            let (vtk_type, components, width) = match values {
                Values::Vector(_) => ("Float64", 3, 8),
                Values::Double(_) => ("Float64", 1, 8),
                Values::Int(_) => ("Int32", 1, 4),
            };
            Array {
                name,
                vtk_type,
                components,
                bytes: n * components * width,
            }
        })
        .collect();
    let arr = |name, vtk_type, components, bytes| Array {
        name,
        vtk_type,
        components,
        bytes,
    };
    v.push(arr("Points", "Float64", 3, 24 * n));
    v.push(arr("connectivity", "Int32", 1, 8 * lines));
    v.push(arr("offsets", "Int32", 1, 4 * lines));
    if kind == XmlKind::UnstructuredGrid {
        v.push(arr("types", "UInt8", 1, lines));
    }
    v
}

/// The root element's tag of `kind` and the element of its lines.
fn tags(kind: XmlKind) -> (&'static str, &'static str) {
    match kind {
        XmlKind::PolyData => ("PolyData", "Lines"),
        XmlKind::UnstructuredGrid => ("UnstructuredGrid", "Cells"),
    }
}

/// The XML up to the appended data's `_`: the arrays' elements with
/// their offsets, and the time as inline ASCII field data.
fn header(
    w: &mut dyn Write,
    f: &dyn FrameSource,
    kind: XmlKind,
    arrays: &[Array],
    lines: usize,
) -> std::io::Result<()> {
    let (tag, cells) = tags(kind);
    opening(w, f, kind, lines)?;
    elements(w, cells, arrays)?;
    writeln!(w, "      </{cells}>\n    </Piece>\n  </{tag}>")?;
    write!(w, "  <AppendedData encoding=\"raw\">\n   _")
}

/// The XML declaration, the root element, the time as field data and the
/// opening `<Piece>` of a frame of `lines` lines.
fn opening(
    w: &mut dyn Write,
    f: &dyn FrameSource,
    kind: XmlKind,
    lines: usize,
) -> std::io::Result<()> {
    let n = f.positions().len();
    let (tag, piece) = match kind {
        XmlKind::PolyData => (
            "PolyData",
            format!("NumberOfPoints=\"{n}\" NumberOfVerts=\"0\" NumberOfLines=\"{lines}\" NumberOfStrips=\"0\" NumberOfPolys=\"0\""),
        ),
        XmlKind::UnstructuredGrid => (
            "UnstructuredGrid",
            format!("NumberOfPoints=\"{n}\" NumberOfCells=\"{lines}\""),
        ),
    };
    writeln!(w, "<?xml version=\"1.0\"?>")?;
    writeln!(
        w,
        "<!-- perinet frame step {} t = {} ns -->",
        f.step(),
        f.time_ns()
    )?;
    writeln!(
        w,
        "<VTKFile type=\"{tag}\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">"
    )?;
    writeln!(w, "  <{tag}>\n    <FieldData>")?;
    writeln!(
        w,
        "      <DataArray type=\"Float64\" Name=\"TIME\" NumberOfTuples=\"1\" format=\"ascii\">{}</DataArray>",
        f.time_ns()
    )?;
    writeln!(w, "    </FieldData>\n    <Piece {piece}>")
}

/// The `<PointData>`, `<Points>` and lines' (`cells`) elements, each
/// array's `DataArray` with its offset in the appended data.
fn elements(w: &mut dyn Write, cells: &str, arrays: &[Array]) -> std::io::Result<()> {
    let mut offset = 0;
    let mut element = |w: &mut dyn Write, a: &Array| {
        let comps = match a.components {
            1 => String::new(),
            c => format!(" NumberOfComponents=\"{c}\""),
        };
        let at = offset;
        offset += 8 + a.bytes;
        writeln!(
            w,
            "        <DataArray type=\"{}\" Name=\"{}\"{comps} format=\"appended\" offset=\"{at}\"/>",
            a.vtk_type, a.name
        )
    };
    let points = POINT_DATA.len();
    writeln!(
        w,
        "      <PointData Scalars=\"damage\" Vectors=\"displacement\">"
    )?;
    for a in &arrays[..points] {
        element(w, a)?;
    }
    writeln!(w, "      </PointData>\n      <Points>")?;
    element(w, &arrays[points])?;
    writeln!(w, "      </Points>\n      <{cells}>")?;
    for a in &arrays[points + 1..] {
        element(w, a)?;
    }
    Ok(())
}

/// Appends `v`'s components as little-endian f64s to `b`.
fn le3(b: &mut Vec<u8>, v: Vec3) {
    for x in [v.x, v.y, v.z] {
        b.extend_from_slice(&x.to_le_bytes());
    }
}

/// Writes the UInt64 byte count of the next array of `a`, if any.
fn size(w: &mut dyn Write, a: &mut std::slice::Iter<'_, Array>) -> std::io::Result<()> {
    match a.next() {
        Some(a) => w.write_all(&(a.bytes as u64).to_le_bytes()),
        None => Ok(()),
    }
}

/// Writes `f` as VTK XML of `kind`, arrays appended raw.
pub fn write_xml(w: &mut dyn Write, f: &dyn FrameSource, kind: XmlKind) -> std::io::Result<()> {
    let n = f.positions().len();
    index_i32(n)?;
    let counts = line_counts(f);
    let lines: usize = counts.iter().sum();
    // The offsets array holds 2 × lines in an Int32.
    index_i32(2 * lines)?;
    let arrays = arrays(kind, n, lines);
    header(w, f, kind, &arrays, lines)?;
    let mut s = Stream::new();
    let mut a = arrays.iter();
    point_data(w, &mut s, f, &mut a)?;
    line_data(w, &mut s, f, kind, &counts, &mut a)?;
    writeln!(w, "\n  </AppendedData>\n</VTKFile>")
}

/// The appended point data and points of `f`, each after its size.
fn point_data(
    w: &mut dyn Write,
    s: &mut Stream,
    f: &dyn FrameSource,
    a: &mut std::slice::Iter<'_, Array>,
) -> std::io::Result<()> {
    let n = f.positions().len();
    for (_, values) in POINT_DATA {
        size(w, a)?;
        match values {
            Values::Vector(g) => s.nodes(w, n, |r, b| r.for_each(|i| le3(b, g(f, i))))?,
            Values::Double(g) => s.nodes(w, n, |r, b| {
                r.for_each(|i| b.extend_from_slice(&g(f, i).to_le_bytes()))
            })?,
            Values::Int(g) => s.nodes(w, n, |r, b| {
                r.for_each(|i| b.extend_from_slice(&(g(f, i) as i32).to_le_bytes()))
            })?,
        }
    }
    size(w, a)?;
    s.nodes(w, n, |r, b| r.for_each(|i| le3(b, f.positions()[i])))
}

/// The appended connectivity, offsets and (UnstructuredGrid) types of
/// the lines of `f`, `counts[k]` in block `k`, each after its size.
fn line_data(
    w: &mut dyn Write,
    s: &mut Stream,
    f: &dyn FrameSource,
    kind: XmlKind,
    counts: &[usize],
    a: &mut std::slice::Iter<'_, Array>,
) -> std::io::Result<()> {
    size(w, a)?;
    s.blocks(w, counts.len(), |k, b| {
        f.lines_in(k, &mut |i, j| {
            b.extend_from_slice(&(i as i32).to_le_bytes());
            b.extend_from_slice(&(j as i32).to_le_bytes());
        })
    })?;
    // Line k ends at connectivity entry 2(k + 1) (VTK XML `offsets`).
    let starts: Vec<usize> = counts
        .iter()
        .scan(0, |acc, c| {
            let s = *acc;
            *acc += c;
            Some(s)
        })
        .collect();
    size(w, a)?;
    s.blocks(w, counts.len(), |k, b| {
        for l in starts[k]..starts[k] + counts[k] {
            b.extend_from_slice(&(2 * (l as i32 + 1)).to_le_bytes());
        }
    })?;
    if kind == XmlKind::UnstructuredGrid {
        size(w, a)?;
        s.blocks(w, counts.len(), |k, b| b.resize(counts[k], VTK_LINE))?;
    }
    Ok(())
}
