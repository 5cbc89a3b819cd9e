//! Round trips of the formats perinet writes and reads back
//! (`perinet::formats`): what a writer writes, its reader reads, equal
//! bit for bit where the format holds shortest round-trip (or binary)
//! floats; with the edge cases of no rows, one node, and values a reader
//! refuses.

use perinet::base::geometry::Vec3;
use perinet::base::units::{to_nano, LammpsUnits, Quantity};
use perinet::formats::dump::{parse_dump, write_frame, DumpAtoms, DumpLayout};
use perinet::formats::energy_csv::{self, EnergyRow, EnergyTable};
use perinet::formats::lammps_data::{parse_peri_data, write_peri_data, PeriAtom, PeriData};
use perinet::formats::summary::{self, SummaryJson};
use perinet::formats::vtk::{write_ascii, write_binary, Frame, FrameSource};
use std::path::Path;

/// Awkward doubles: thirds, tiny and huge magnitudes, negative zero, a
/// subnormal.
const VALUES: [f64; 8] = [
    1.0 / 3.0,
    -2.5e-12,
    6.02214076e23,
    -0.0,
    5e-324,
    123.456789012345,
    -7.0,
    0.1 + 0.2,
];

fn v(k: usize) -> f64 {
    VALUES[k % VALUES.len()]
}

fn vec3(k: usize) -> Vec3 {
    Vec3::new(v(k), v(k + 1), v(k + 2))
}

/// A frame of `n` nodes held in plain vectors.
struct Plain {
    pos: Vec<Vec3>,
    vel: Vec<Vec3>,
    disp: Vec<Vec3>,
    damage: Vec<f64>,
    sed: Vec<f64>,
    lines: Vec<(u32, u32)>,
    body: Vec<u32>,
    material: Vec<u32>,
}

impl Plain {
    fn of(n: usize) -> Plain {
        Plain {
            pos: (0..n).map(vec3).collect(),
            vel: (0..n).map(|i| vec3(i + 3)).collect(),
            disp: (0..n).map(|i| vec3(i + 5)).collect(),
            damage: (0..n).map(|i| i as f64 / (n as f64 + 2.0)).collect(),
            sed: (0..n).map(|i| v(i).abs() * 1e-3).collect(),
            lines: (1..n as u32).map(|j| (j - 1, j)).collect(),
            body: (0..n as u32).map(|i| i / 2).collect(),
            material: (0..n as u32).map(|i| i % 3).collect(),
        }
    }
}

impl FrameSource for Plain {
    fn step(&self) -> u64 {
        42
    }
    fn time_ns(&self) -> f64 {
        1.0 / 3.0
    }
    fn positions(&self) -> &[Vec3] {
        &self.pos
    }
    fn displacement(&self, i: usize) -> Vec3 {
        self.disp[i]
    }
    fn velocities(&self) -> &[Vec3] {
        &self.vel
    }
    fn damage(&self) -> &[f64] {
        &self.damage
    }
    fn strain_energy_density(&self, i: usize) -> f64 {
        self.sed[i]
    }
    /// Blocks of three lines (the last one shorter).
    fn line_blocks(&self) -> usize {
        self.lines.len().div_ceil(3)
    }
    fn lines_in(&self, k: usize, out: &mut dyn FnMut(u32, u32)) {
        for &(i, j) in self.lines.iter().skip(3 * k).take(3) {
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

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

/// Both encodings of `p`, read back.
fn vtk_round_trips(p: &Plain) -> [perinet::Result<Frame>; 2] {
    let mut ascii = Vec::new();
    write_ascii(&mut ascii, p).unwrap();
    let mut binary = Vec::new();
    write_binary(&mut binary, p).unwrap();
    [
        Frame::from_bytes(Path::new("a.vtk"), ascii),
        Frame::from_bytes(Path::new("b.vtk"), binary),
    ]
}

#[test]
fn vtk_frames_read_back_bit_for_bit() {
    for n in [1, 2, 9] {
        let p = Plain::of(n);
        for f in vtk_round_trips(&p) {
            let f = f.unwrap();
            assert_eq!(
                (f.step, f.time_ns.to_bits()),
                (42, (1.0f64 / 3.0).to_bits())
            );
            let pos: Vec<f64> = p.pos.iter().flat_map(|q| [q.x, q.y, q.z]).collect();
            let got: Vec<f64> = f.pos.iter().flatten().copied().collect();
            assert_eq!(bits(&got), bits(&pos), "{n} nodes");
            assert_eq!(f.lines, p.lines);
            assert_eq!(bits(&f.damage), bits(&p.damage));
            let log: Vec<f64> = p.sed.iter().map(|s| s.max(1e-30).log10()).collect();
            assert_eq!(bits(&f.log_sed), bits(&log));
            let wide = |v: &[u32]| v.iter().map(|&x| i64::from(x)).collect::<Vec<_>>();
            assert_eq!(f.body, wide(&p.body));
            assert_eq!(f.material, wide(&p.material));
        }
    }
}

#[test]
fn vtk_frames_of_no_nodes_or_non_finite_values_are_refused() {
    for f in vtk_round_trips(&Plain::of(0)) {
        let e = f.unwrap_err().to_string();
        assert!(e.contains("no nodes"), "{e}");
    }
    let mut p = Plain::of(3);
    p.pos[1].y = f64::NAN;
    for f in vtk_round_trips(&p) {
        let e = f.unwrap_err().to_string();
        assert!(e.contains("finite"), "{e}");
    }
    let mut p = Plain::of(3);
    p.damage[2] = f64::NAN;
    for f in vtk_round_trips(&p) {
        assert!(f.is_err());
    }
}

fn atoms<'a>(p: &'a Plain, force: &'a [Vec3], nbond: Option<&'a [u32]>) -> DumpAtoms<'a> {
    DumpAtoms {
        step: 7,
        time_ns: 0.1 + 0.2,
        pos: &p.pos,
        vel: &p.vel,
        force,
        material: &p.material,
        body: &p.material,
        damage: &p.damage,
        nbond,
    }
}

#[test]
fn dump_frames_read_back_bit_for_bit() {
    for n in [0, 1, 5] {
        let p = Plain::of(n);
        let force: Vec<Vec3> = (0..n).map(|i| vec3(i + 1)).collect();
        let nbond: Vec<u32> = (0..n as u32).map(|i| 2 * i).collect();
        for nb in [None, Some(&nbond[..])] {
            let names = DumpLayout::default_columns("c_damage", nb.is_some());
            let layout = DumpLayout::new(&names, "c_damage", LammpsUnits::Nano, true).unwrap();
            let mut text = Vec::new();
            write_frame(&mut text, &atoms(&p, &force, nb), &layout, true).unwrap();
            let text = String::from_utf8(text).unwrap();
            let frames = parse_dump(&text, "dump").unwrap();
            let f = &frames[&7];
            // The time as LAMMPS writes it (%.16g) and the units item.
            assert_eq!(f.time, Some(0.3));
            assert_eq!(f.units.as_deref(), Some("nano"));
            let mut cols = "id type x y z vx vy vz fx fy fz c_damage".to_string();
            if nb.is_some() {
                cols.push_str(" c_nbond");
            }
            assert_eq!(f.columns.join(" "), cols);
            assert_eq!(f.rows.len(), n);
            for (i, r) in f.rows.iter().enumerate() {
                let nano = force[i].map(|x| to_nano(Quantity::ForceDensity, x));
                let (q, u) = (p.pos[i], p.vel[i]);
                let mut want = vec![(i + 1) as f64, f64::from(p.material[i] + 1)];
                want.extend([q.x, q.y, q.z, u.x, u.y, u.z, nano.x, nano.y, nano.z]);
                want.push(p.damage[i]);
                want.extend(nb.map(|b| f64::from(b[i])));
                assert_eq!(bits(r), bits(&want), "{n} atoms, row {i}");
            }
        }
    }
}

fn energy_row<'a>(k: usize, terms: &'a [(&'a str, f64)], reactions: &'a [Vec3]) -> EnergyRow<'a> {
    EnergyRow {
        step: 10 * k as u64,
        time: v(k),
        kinetic: v(k + 1).abs(),
        strain: v(k + 2),
        terms,
        total: v(k + 3),
        external_work: v(k + 4),
        broken_energy: v(k + 5),
        critical_energy: v(k + 6),
        switched_energy: v(k + 7),
        residual: v(k + 8),
        dt: 1e-3,
        broken_bonds: k,
        damage_max: 0.5,
        damage_mean: 1.0 / 7.0,
        damaged_nodes: 2 * k,
        reactions,
    }
}

#[test]
fn energy_csv_reads_back_bit_for_bit() {
    let terms = [("contact", 1.0 / 3.0), ("vdw", -2.5e-12)];
    let reactions = [vec3(1), vec3(4)];
    let mut text = energy_csv::header(terms.iter().map(|t| t.0), ["grip", "base"]);
    let rows: Vec<EnergyRow> = (0..4).map(|k| energy_row(k, &terms, &reactions)).collect();
    for r in &rows {
        text.push_str(&energy_csv::row(r));
    }
    let t = EnergyTable::parse(Path::new("energy.csv"), &text).unwrap();
    assert_eq!(
        t.names[..5],
        ["step", "time", "kinetic", "strain", "contact"]
    );
    assert_eq!(t.boundaries(), ["grip", "base"]);
    assert_eq!(t.rows.len(), rows.len());
    let residual = t.column("residual").unwrap();
    assert_eq!(
        bits(&residual),
        bits(&rows.iter().map(|r| r.residual).collect::<Vec<_>>())
    );
    assert_eq!(
        t.column("base_fz").unwrap()[3].to_bits(),
        reactions[1].z.to_bits()
    );
    assert_eq!(
        t.column("vdw").unwrap()[0].to_bits(),
        (-2.5e-12f64).to_bits()
    );

    let path = std::env::temp_dir().join(format!("perinet-formats-{}.csv", std::process::id()));
    std::fs::write(&path, &text).unwrap();
    let mut seen = Vec::new();
    energy_csv::ledger_rows(&path, text.len() as u64, |s, k, r| seen.push((s, k, r))).unwrap();
    let want: Vec<(u64, f64, f64)> = rows
        .iter()
        .map(|r| (r.step, r.kinetic, r.residual))
        .collect();
    std::fs::remove_file(&path).unwrap();
    assert_eq!(format!("{seen:?}"), format!("{want:?}"));
}

#[test]
fn energy_csv_of_no_rows_or_non_finite_values_is_refused() {
    let head = energy_csv::header([], []);
    assert!(EnergyTable::parse(Path::new("e.csv"), &head).is_err());
    let mut one = head.clone();
    one.push_str(&energy_csv::row(&energy_row(0, &[], &[])));
    assert_eq!(
        EnergyTable::parse(Path::new("e.csv"), &one)
            .unwrap()
            .rows
            .len(),
        1
    );
    let mut r = energy_row(1, &[], &[]);
    r.kinetic = f64::INFINITY;
    let bad = format!("{head}{}", energy_csv::row(&r));
    let e = EnergyTable::parse(Path::new("e.csv"), &bad)
        .unwrap_err()
        .to_string();
    assert!(e.contains("finite"), "{e}");
}

#[derive(serde::Serialize)]
struct Small {
    nodes: usize,
    dt: f64,
    ratio: f64,
    nothing: f64,
}

#[test]
fn summary_json_reads_back_bit_for_bit_and_refuses_non_finite() {
    let s = Small {
        nodes: 1,
        dt: 1.0 / 3.0,
        ratio: 5e-324,
        nothing: f64::NAN,
    };
    let text = summary::to_text(&s).unwrap();
    assert!(text.ends_with("}\n"));
    let j = SummaryJson::parse(Path::new("summary.json"), &text).unwrap();
    assert_eq!(j.num("nodes").unwrap(), 1.0);
    assert_eq!(j.num("dt").unwrap().to_bits(), s.dt.to_bits());
    assert_eq!(j.num("ratio").unwrap().to_bits(), s.ratio.to_bits());
    // JSON has no NaN: it is written null, and read as no number.
    let e = j.num("nothing").unwrap_err().to_string();
    assert!(e.contains("summary.json") && e.contains("nothing"), "{e}");
    assert!(SummaryJson::parse(Path::new("s.json"), "").is_err());
}

fn peri_atoms(n: usize, molecules: bool) -> Vec<PeriAtom> {
    (0..n)
        .map(|i| PeriAtom {
            id: i as u64 + 1,
            atom_type: i % 2 + 1,
            volume: v(i).abs() + 1e-3,
            density: 1.0 / 3.0 + i as f64,
            position: vec3(i),
            molecule: molecules.then_some(i as u64 / 2 + 1),
        })
        .collect()
}

fn peri_text(atoms: &[PeriAtom], velocities: &[Vec3]) -> String {
    write_peri_data(&PeriData {
        title: "LAMMPS data file of a round trip",
        atom_types: 2,
        lo: [-1.0, -2.0, -3.0],
        hi: [1.0, 2.0, 1.0 / 3.0],
        atoms,
        velocities,
    })
}

#[test]
fn peri_data_reads_back_bit_for_bit() {
    for (n, molecules) in [(1, false), (1, true), (7, false), (7, true)] {
        let atoms = peri_atoms(n, molecules);
        let vel: Vec<Vec3> = (0..n).map(|i| vec3(i + 2)).collect();
        let text = peri_text(&atoms, &vel);
        assert_eq!(text.contains("\nMolecules\n"), molecules);
        let back = parse_peri_data(&text, "data.peri").unwrap();
        assert_eq!(format!("{back:?}"), format!("{atoms:?}"), "{n} atoms");
    }
}

#[test]
fn peri_data_of_no_atoms_reads_empty_and_non_finite_is_refused() {
    let empty = parse_peri_data(&peri_text(&[], &[]), "data.peri").unwrap();
    assert!(empty.is_empty());
    let mut atoms = peri_atoms(2, false);
    atoms[1].volume = f64::NAN;
    let e = parse_peri_data(&peri_text(&atoms, &[]), "data.peri").unwrap_err();
    assert!(e.to_string().contains("volume"), "{e}");
}
