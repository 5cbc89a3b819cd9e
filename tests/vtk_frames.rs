//! perinet's VTK frames (`perinet::formats::vtk`): the time as field data
//! `TIME` in both legacy encodings, read back; the XML frames (`.vtp`,
//! `.vtu`) decoded array by array against the values written; and every
//! writer's bytes the same on 1 and 3 threads, over several blocks.

use perinet::base::geometry::Vec3;
use perinet::formats::vtk::{write_ascii, write_binary, write_xml, Frame, FrameSource, XmlKind};
use std::collections::BTreeMap;
use std::path::Path;

/// A frame of `n` nodes in a chain, its values from the node index.
struct Chain {
    pos: Vec<Vec3>,
    vel: Vec<Vec3>,
    damage: Vec<f64>,
    body: Vec<u32>,
    material: Vec<u32>,
    lines: Vec<(u32, u32)>,
    time_ns: f64,
}

fn chain(n: usize) -> Chain {
    let f = |i: usize, k: f64| Vec3::new(i as f64 / 3.0, k * 0.1, -(i as f64) * 1e-7);
    Chain {
        pos: (0..n).map(|i| f(i, 1.0)).collect(),
        vel: (0..n).map(|i| f(i, -2.0)).collect(),
        damage: (0..n).map(|i| (i % 5) as f64 / 4.0).collect(),
        body: (0..n as u32).map(|i| i / 10).collect(),
        material: (0..n as u32).map(|i| i % 2).collect(),
        // Every third bond broken: lines are not one a node.
        lines: (1..n as u32)
            .filter(|j| j % 3 != 0)
            .map(|j| (j - 1, j))
            .collect(),
        time_ns: 0.1 + 0.2,
    }
}

impl FrameSource for Chain {
    fn step(&self) -> u64 {
        77
    }
    fn time_ns(&self) -> f64 {
        self.time_ns
    }
    fn positions(&self) -> &[Vec3] {
        &self.pos
    }
    fn displacement(&self, i: usize) -> Vec3 {
        self.pos[i] * 0.5
    }
    fn velocities(&self) -> &[Vec3] {
        &self.vel
    }
    fn damage(&self) -> &[f64] {
        &self.damage
    }
    fn strain_energy_density(&self, i: usize) -> f64 {
        i as f64 * 1e-4
    }
    /// Blocks of 1000 lines.
    fn line_blocks(&self) -> usize {
        self.lines.len().div_ceil(1000)
    }
    fn lines_in(&self, k: usize, out: &mut dyn FnMut(u32, u32)) {
        for &(i, j) in self.lines.iter().skip(1000 * k).take(1000) {
            out(i, j);
        }
    }
    fn bodies(&self) -> &[u32] {
        &self.body
    }
    fn materials(&self) -> &[u32] {
        &self.material
    }
}

type Writer = fn(&mut dyn std::io::Write, &dyn FrameSource) -> std::io::Result<()>;

const WRITERS: [(&str, Writer); 4] = [
    ("ascii", |w, f| write_ascii(w, f)),
    ("binary", |w, f| write_binary(w, f)),
    ("vtp", |w, f| write_xml(w, f, XmlKind::PolyData)),
    ("vtu", |w, f| write_xml(w, f, XmlKind::UnstructuredGrid)),
];

fn write_on(threads: usize, c: &Chain, w: Writer) -> Vec<u8> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        let mut out = Vec::new();
        w(&mut out, c).unwrap();
        out
    })
}

/// Past several blocks of nodes (8192) and of lines (1000), every writer
/// writes the same bytes on 1 and 3 threads.
#[test]
fn every_writer_writes_the_same_bytes_on_any_thread_count() {
    let c = chain(20_000);
    for (name, w) in WRITERS {
        let one = write_on(1, &c, w);
        assert!(one.len() > 20_000 * 50, "{name}: {} bytes", one.len());
        assert!(one == write_on(3, &c, w), "{name}: 3 threads differ");
    }
}

/// Both legacy encodings hold the time as field data `TIME` (one double)
/// before the points, as ParaView writes it, and read back whole.
#[test]
fn legacy_frames_hold_their_time_and_read_back() {
    let c = chain(25);
    for (name, w) in &WRITERS[..2] {
        let bytes = write_on(2, &c, *w);
        let head = b"DATASET POLYDATA\nFIELD FieldData 1\nTIME 1 1 double\n";
        let at = find(&bytes, head).unwrap_or_else(|| panic!("{name}: no TIME"));
        let value = &bytes[at + head.len()..];
        if *name == "ascii" {
            assert!(value.starts_with(b"0.30000000000000004\nPOINTS 25 double\n"));
        } else {
            assert_eq!(value[..8], c.time_ns.to_be_bytes());
            assert!(value[8..].starts_with(b"\nPOINTS 25 double\n"));
        }
        let f = Frame::from_bytes(Path::new("f.vtk"), bytes.clone()).unwrap();
        assert_eq!((f.step, f.time_ns.to_bits()), (77, c.time_ns.to_bits()));
        assert_eq!(f.lines, c.lines);
        assert_eq!(f.damage, c.damage);
        // A TIME that is not the title's is refused.
        let other = if *name == "ascii" {
            replace(&bytes, b"\n0.30000000000000004\nPOINTS", b"\n0.5\nPOINTS")
        } else {
            let mut b = bytes.clone();
            b[at + head.len()..at + head.len() + 8].copy_from_slice(&0.5f64.to_be_bytes());
            b
        };
        let e = Frame::from_bytes(Path::new("f.vtk"), other)
            .unwrap_err()
            .to_string();
        assert!(e.contains("TIME") && e.contains("title"), "{name}: {e}");
    }
}

fn find(hay: &[u8], needle: &[u8]) -> Option<usize> {
    hay.windows(needle.len()).position(|w| w == needle)
}

fn replace(hay: &[u8], from: &[u8], to: &[u8]) -> Vec<u8> {
    let at = find(hay, from).expect("the bytes to replace");
    [&hay[..at], to, &hay[at + from.len()..]].concat()
}

/// An XML frame's arrays, decoded from its appended raw data by the
/// offsets its `DataArray` elements give: name → (type, bytes).
fn xml_arrays(bytes: &[u8]) -> (String, BTreeMap<String, (String, Vec<u8>)>) {
    let mark = b"<AppendedData encoding=\"raw\">";
    let at = find(bytes, mark).expect("appended data");
    let head = std::str::from_utf8(&bytes[..at]).unwrap().to_string();
    let under = at + find(&bytes[at..], b"_").unwrap() + 1;
    let mut out = BTreeMap::new();
    for el in head.split("<DataArray ").skip(1) {
        let attr = |k: &str| {
            let s = el.split(&format!("{k}=\"")).nth(1)?;
            Some(s[..s.find('"')?].to_string())
        };
        let Some(offset) = attr("offset") else {
            continue;
        };
        let o = under + offset.parse::<usize>().unwrap();
        let len = u64::from_le_bytes(bytes[o..o + 8].try_into().unwrap()) as usize;
        let data = bytes[o + 8..o + 8 + len].to_vec();
        out.insert(attr("Name").unwrap(), (attr("type").unwrap(), data));
    }
    (head, out)
}

fn f64s(b: &[u8]) -> Vec<f64> {
    b.chunks_exact(8)
        .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
        .collect()
}

fn i32s(b: &[u8]) -> Vec<i32> {
    b.chunks_exact(4)
        .map(|c| i32::from_le_bytes(c.try_into().unwrap()))
        .collect()
}

/// The XML frames hold TIME, the points, the lines as connectivity and
/// offsets (and, as cells, VTK_LINE types), and the point data, each
/// array the values written.
#[test]
fn xml_frames_hold_every_array_and_the_time() {
    let c = chain(40);
    let l = c.lines.len();
    for kind in [XmlKind::PolyData, XmlKind::UnstructuredGrid] {
        let mut bytes = Vec::new();
        write_xml(&mut bytes, &c, kind).unwrap();
        assert!(bytes.ends_with(b"\n  </AppendedData>\n</VTKFile>\n"));
        let (head, a) = xml_arrays(&bytes);
        let (tag, piece) = match kind {
            XmlKind::PolyData => ("PolyData", format!("NumberOfLines=\"{l}\"")),
            XmlKind::UnstructuredGrid => ("UnstructuredGrid", format!("NumberOfCells=\"{l}\"")),
        };
        assert!(head.contains(&format!("<VTKFile type=\"{tag}\"")), "{head}");
        assert!(head.contains(&piece) && head.contains("NumberOfPoints=\"40\""));
        assert!(head
            .contains("Name=\"TIME\" NumberOfTuples=\"1\" format=\"ascii\">0.30000000000000004<"));
        let pos: Vec<f64> = c.pos.iter().flat_map(|p| [p.x, p.y, p.z]).collect();
        assert_eq!(f64s(&a["Points"].1), pos);
        let conn: Vec<i32> = c
            .lines
            .iter()
            .flat_map(|&(i, j)| [i as i32, j as i32])
            .collect();
        assert_eq!(i32s(&a["connectivity"].1), conn);
        let offs: Vec<i32> = (1..=l as i32).map(|k| 2 * k).collect();
        assert_eq!(i32s(&a["offsets"].1), offs);
        assert_eq!(f64s(&a["damage"].1), c.damage);
        let vel: Vec<f64> = c.vel.iter().flat_map(|p| [p.x, p.y, p.z]).collect();
        assert_eq!(f64s(&a["velocity"].1), vel);
        let log: Vec<f64> = (0..40)
            .map(|i| (i as f64 * 1e-4).max(1e-30).log10())
            .collect();
        assert_eq!(f64s(&a["log10_strain_energy_density"].1), log);
        let body: Vec<i32> = c.body.iter().map(|&b| b as i32).collect();
        assert_eq!(
            (a["fiber"].0.as_str(), i32s(&a["fiber"].1)),
            ("Int32", body)
        );
        assert_eq!(a.contains_key("types"), kind == XmlKind::UnstructuredGrid);
        if let Some((t, types)) = a.get("types") {
            assert_eq!((t.as_str(), types.clone()), ("UInt8", vec![3u8; l]));
        }
        assert_eq!(a.len(), if kind == XmlKind::PolyData { 10 } else { 11 });
    }
}
