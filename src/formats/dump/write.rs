//! The writer of perinet's dump ([`write_frame`]): one LAMMPS `dump
//! custom` frame of the scene's columns in the scene's LAMMPS units,
//! streamed to its writer in chunks of rows formatted in parallel.

use super::number::{write_g16, write_shortest};
use crate::base::geometry::Vec3;
use crate::base::units::{LammpsUnits, Quantity};
use rayon::prelude::*;
use std::io::{self, Write};

/// A column perinet's dump can hold (LAMMPS `dump custom` keywords, and
/// the computes perinet writes as `c_<name>` columns).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Column {
    /// `id`: the node index + 1.
    Id,
    /// `type`: the material index + 1.
    Type,
    /// `mol`: the node's body (fiber) index + 1, the `fiber` column of
    /// `nodes.csv` (from 0) + 1.
    Mol,
    /// `x`, `y`, `z`: position (LAMMPS length unit).
    X,
    /// `y`.
    Y,
    /// `z`.
    Z,
    /// `vx`, `vy`, `vz`: velocity (LAMMPS velocity unit).
    Vx,
    /// `vy`.
    Vy,
    /// `vz`.
    Vz,
    /// `fx`, `fy`, `fz`: force density, as LAMMPS peri's `f` (LAMMPS
    /// force unit per volume unit).
    Fx,
    /// `fy`.
    Fy,
    /// `fz`.
    Fz,
    /// The damage (LAMMPS compute damage/atom), under the scene's name
    /// `c_<id>`.
    Damage,
    /// `c_nbond`: intact bonds per node (LAMMPS compute nbond/atom; the
    /// bpm rule only).
    Nbond,
}

/// The columns of a dump whose scene names none, before the damage
/// column (`c_damage` unless the scene names another).
pub const DEFAULT_COLUMNS: [&str; 11] = [
    "id", "type", "x", "y", "z", "vx", "vy", "vz", "fx", "fy", "fz",
];

/// The damage column of a dump whose scene names none.
pub const DEFAULT_DAMAGE_COLUMN: &str = "c_damage";

/// The name of perinet's intact-bond column (the bpm rule).
pub const NBOND_COLUMN: &str = "c_nbond";

impl Column {
    /// The column `name` is, `damage` being the name of the damage
    /// column; `None`: not a column perinet writes.
    pub fn parse(name: &str, damage: &str) -> Option<Column> {
        use Column::*;
        Some(match name {
            "id" => Id,
            "type" => Type,
            "mol" => Mol,
            "x" => X,
            "y" => Y,
            "z" => Z,
            "vx" => Vx,
            "vy" => Vy,
            "vz" => Vz,
            "fx" => Fx,
            "fy" => Fy,
            "fz" => Fz,
            NBOND_COLUMN => Nbond,
            n if n == damage && n.starts_with("c_") && n.len() > 2 => Damage,
            _ => return None,
        })
    }
}

/// What a dump's frames hold and in which units: the columns (names and
/// meanings, in order), the LAMMPS unit system of every value, and
/// whether the first frame starts with `ITEM: UNITS` (LAMMPS `dump_modify
/// units yes`).
#[derive(Clone, Debug, PartialEq)]
pub struct DumpLayout {
    /// The `ITEM: ATOMS` line's column names, space-separated.
    names: String,
    /// Their meanings, in the same order.
    columns: Vec<Column>,
    /// The unit system of the values.
    pub units: LammpsUnits,
    /// Whether the first frame carries `ITEM: UNITS`.
    pub units_header: bool,
    /// Whether every frame carries `ITEM: TIME` (true unless set false
    /// after [`DumpLayout::new`]).
    pub time_item: bool,
}

impl DumpLayout {
    /// The layout of the columns `names` (each a [`Column`], `damage`
    /// naming the damage column, none twice, `id` among them) in `units`;
    /// an error gives the index of the first column that is not one (none:
    /// the list as a whole) and why.
    pub fn new(
        names: &[String],
        damage: &str,
        units: LammpsUnits,
        units_header: bool,
    ) -> std::result::Result<DumpLayout, (Option<usize>, String)> {
        if names.is_empty() {
            return Err((
                None,
                "is empty: a dump needs at least the `id` column".into(),
            ));
        }
        let mut columns = Vec::with_capacity(names.len());
        for (k, n) in names.iter().enumerate() {
            let Some(c) = Column::parse(n, damage) else {
                return Err((Some(k), format!(
                    "is not a column perinet writes (id, type, mol, x, y, z, vx, vy, vz, fx, fy, fz, the damage column `{damage}` of run.damage_column, c_nbond)"
                )));
            };
            if let Some(j) = columns.iter().position(|&d| d == c) {
                return Err((Some(k), format!("repeats column [{j}]: each column once")));
            }
            columns.push(c);
        }
        if !columns.contains(&Column::Id) {
            return Err((
                None,
                "has no `id` column: a dump's rows are read by id".into(),
            ));
        }
        Ok(DumpLayout {
            names: names.join(" "),
            columns,
            units,
            units_header,
            time_item: true,
        })
    }

    /// The layout of a scene that names no columns: [`DEFAULT_COLUMNS`],
    /// the damage column `damage`, and `c_nbond` last when `nbond`.
    pub fn default_columns(damage: &str, nbond: bool) -> Vec<String> {
        let mut v: Vec<String> = DEFAULT_COLUMNS.iter().map(|s| s.to_string()).collect();
        v.push(damage.to_string());
        if nbond {
            v.push(NBOND_COLUMN.to_string());
        }
        v
    }

    /// The columns' names, in order (the `ITEM: ATOMS` line's words).
    pub fn names(&self) -> impl Iterator<Item = &str> {
        self.names.split(' ')
    }

    /// The columns, in order.
    pub fn columns(&self) -> &[Column] {
        &self.columns
    }

    /// Whether the layout holds column `c`.
    pub fn has(&self, c: Column) -> bool {
        self.columns.contains(&c)
    }
}

/// The atoms of one frame as [`write_frame`] writes them: perinet's
/// values and units (nm, ns, nm/ns, nN/nm³); the writer converts them to
/// the layout's LAMMPS units.
#[derive(Clone, Copy, Debug)]
pub struct DumpAtoms<'a> {
    /// Timestep.
    pub step: u64,
    /// Simulated time, ns.
    pub time_ns: f64,
    /// Positions, nm: one an atom.
    pub pos: &'a [Vec3],
    /// Velocities, nm/ns.
    pub vel: &'a [Vec3],
    /// Force densities, nN/nm³ (perinet's units).
    pub force: &'a [Vec3],
    /// Material index per atom (its type is the index + 1).
    pub material: &'a [u32],
    /// Body (fiber) index per atom (its `mol` is the index + 1).
    pub body: &'a [u32],
    /// Damage per atom.
    pub damage: &'a [f64],
    /// Intact bonds per atom, when the layout has a `c_nbond` column (the
    /// bpm rule: LAMMPS compute nbond/atom).
    pub nbond: Option<&'a [u32]>,
}

/// The box of a frame: the bounds of `pos` in x, y and z (zero when there
/// are no atoms).
fn bounds(pos: &[Vec3]) -> ([f64; 3], [f64; 3]) {
    if pos.is_empty() {
        return ([0.0; 3], [0.0; 3]);
    }
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in pos {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    (lo, hi)
}

/// Rows formatted into one chunk's buffer.
pub const CHUNK_ROWS: usize = 2048;

/// Chunks formatted in parallel before they are written in order (the
/// memory of a frame in flight: about `BATCH_CHUNKS` × [`CHUNK_ROWS`] ×
/// 200 bytes).
const BATCH_CHUNKS: usize = 16;

/// Checks that every per-atom slice the layout reads has one entry per
/// atom.
fn check_lengths(a: &DumpAtoms, layout: &DumpLayout) -> io::Result<()> {
    let n = a.pos.len();
    let need = |c: Column| layout.has(c);
    let bad = [
        (need(Column::Vx) || need(Column::Vy) || need(Column::Vz)) && a.vel.len() != n,
        (need(Column::Fx) || need(Column::Fy) || need(Column::Fz)) && a.force.len() != n,
        need(Column::Type) && a.material.len() != n,
        need(Column::Mol) && a.body.len() != n,
        need(Column::Damage) && a.damage.len() != n,
        need(Column::Nbond) && a.nbond.is_none_or(|b| b.len() != n),
    ];
    if let Some(k) = bad.iter().position(|&b| b) {
        let what = ["velocity", "force", "material", "body", "damage", "nbond"][k];
        return Err(io::Error::new(
            io::ErrorKind::InvalidInput,
            format!("dump frame of {n} atoms: the {what} values are not one per atom"),
        ));
    }
    Ok(())
}

/// Writes one frame of a LAMMPS `dump custom` text file to `w`: `ITEM:
/// UNITS` and the system's name first when `first` and
/// `layout.units_header` (LAMMPS writes it in a dump's first frame only),
/// `ITEM: TIME` (when `layout.time_item`) and the time in the layout's
/// time unit as LAMMPS `fmt`
/// `{:.16}` writes it (`%.16g`; LAMMPS src/dump_custom.cpp, header_item,
/// with `dump_modify time yes`), then `ITEM: TIMESTEP`, the atom count,
/// the box (the bounds of the positions, shortest round-trip numbers),
/// `ITEM: ATOMS` and the layout's columns, one row per atom in id order,
/// each value in the layout's units ([`LammpsUnits::to_deck`]) as the
/// shortest round-trip number (Rust's `{}` of f64).
///
/// The rows are formatted in chunks of [`CHUNK_ROWS`], a batch of chunks
/// in parallel, each into a buffer that is reused, and written in order,
/// the writing of one batch beside the formatting of the next (two sets
/// of buffers): the bytes do not depend on the number of threads, and no
/// buffer holds the whole frame.
pub fn write_frame<W: Write + Send + ?Sized>(
    w: &mut W,
    a: &DumpAtoms,
    layout: &DumpLayout,
    first: bool,
) -> io::Result<()> {
    check_lengths(a, layout)?;
    let mut head = Vec::with_capacity(512);
    write_header(&mut head, a, layout, first)?;
    w.write_all(&head)?;
    let n = a.pos.len();
    let batch = BATCH_CHUNKS * CHUNK_ROWS;
    let new_set = || -> Vec<Vec<u8>> {
        (0..BATCH_CHUNKS)
            .map(|_| Vec::with_capacity(CHUNK_ROWS * 200))
            .collect()
    };
    let (mut ready, mut next) = (new_set(), new_set());
    format_batch(&mut ready, a, layout, 0);
    let mut start = 0;
    while start < n {
        let (ready_ref, out) = (&ready, &mut *w);
        let (done, ()) = rayon::join(
            || ready_ref.iter().try_for_each(|b| out.write_all(b)),
            || {
                if start + batch < n {
                    format_batch(&mut next, a, layout, start + batch)
                }
            },
        );
        done?;
        std::mem::swap(&mut ready, &mut next);
        start += batch;
    }
    Ok(())
}

/// Formats the rows of the batch from row `start` into `bufs`, one chunk
/// of [`CHUNK_ROWS`] a buffer (cleared first; empty past the last row), in
/// parallel.
fn format_batch(bufs: &mut [Vec<u8>], a: &DumpAtoms, layout: &DumpLayout, start: usize) {
    let n = a.pos.len();
    bufs.par_iter_mut().enumerate().for_each(|(k, buf)| {
        buf.clear();
        let lo = (start + k * CHUNK_ROWS).min(n);
        let hi = (lo + CHUNK_ROWS).min(n);
        for i in lo..hi {
            write_row(buf, a, layout, i);
        }
    });
}

/// The lines of a frame before its rows (see [`write_frame`]).
fn write_header(
    s: &mut Vec<u8>,
    a: &DumpAtoms,
    layout: &DumpLayout,
    first: bool,
) -> io::Result<()> {
    let u = layout.units;
    if first && layout.units_header {
        writeln!(s, "ITEM: UNITS\n{}", u.name())?;
    }
    if layout.time_item {
        s.extend_from_slice(b"ITEM: TIME\n");
        write_g16(s, u.to_deck(Quantity::Time, a.time_ns));
        s.push(b'\n');
    }
    let n = a.pos.len();
    write!(
        s,
        "ITEM: TIMESTEP\n{}\nITEM: NUMBER OF ATOMS\n{n}\nITEM: BOX BOUNDS ff ff ff\n",
        a.step
    )?;
    let (lo, hi) = bounds(a.pos);
    for k in 0..3 {
        write_shortest(s, u.to_deck(Quantity::Length, lo[k]));
        s.push(b' ');
        write_shortest(s, u.to_deck(Quantity::Length, hi[k]));
        s.push(b'\n');
    }
    writeln!(s, "ITEM: ATOMS {}", layout.names)
}

/// Appends row `i` (values of atom `i`, its id `i + 1`) to `buf`.
fn write_row(buf: &mut Vec<u8>, a: &DumpAtoms, layout: &DumpLayout, i: usize) {
    let u = layout.units;
    let len = |x: f64| u.to_deck(Quantity::Length, x);
    let vel = |x: f64| u.to_deck(Quantity::Velocity, x);
    let fd = |x: f64| u.to_deck(Quantity::ForceDensity, x);
    for (k, c) in layout.columns.iter().enumerate() {
        if k > 0 {
            buf.push(b' ');
        }
        match c {
            Column::Id => write_int(buf, i as u64 + 1),
            Column::Type => write_int(buf, u64::from(a.material[i]) + 1),
            Column::Mol => write_int(buf, u64::from(a.body[i]) + 1),
            Column::X => write_shortest(buf, len(a.pos[i].x)),
            Column::Y => write_shortest(buf, len(a.pos[i].y)),
            Column::Z => write_shortest(buf, len(a.pos[i].z)),
            Column::Vx => write_shortest(buf, vel(a.vel[i].x)),
            Column::Vy => write_shortest(buf, vel(a.vel[i].y)),
            Column::Vz => write_shortest(buf, vel(a.vel[i].z)),
            Column::Fx => write_shortest(buf, fd(a.force[i].x)),
            Column::Fy => write_shortest(buf, fd(a.force[i].y)),
            Column::Fz => write_shortest(buf, fd(a.force[i].z)),
            Column::Damage => write_shortest(buf, a.damage[i]),
            Column::Nbond => write_int(buf, a.nbond.map_or(0, |b| u64::from(b[i]))),
        }
    }
    buf.push(b'\n');
}

/// Appends the decimal digits of `v` (as `{}` of u64 writes them).
fn write_int(buf: &mut Vec<u8>, mut v: u64) {
    let mut d = [0u8; 20];
    let mut k = d.len();
    loop {
        k -= 1;
        d[k] = b'0' + (v % 10) as u8;
        v /= 10;
        if v == 0 {
            break;
        }
    }
    buf.extend_from_slice(&d[k..]);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::base::units::{to_nano, Quantity};

    /// The writer before frames carried their time (kept as the reference
    /// of the nano bytes): `id type x y z vx vy vz fx fy fz c_damage`.
    fn reference_frame(a: &DumpAtoms) -> String {
        let n = a.pos.len();
        let (lo, hi) = bounds(a.pos);
        let mut s = format!(
            "ITEM: TIMESTEP\n{}\nITEM: NUMBER OF ATOMS\n{n}\nITEM: BOX BOUNDS ff ff ff\n",
            a.step
        );
        for k in 0..3 {
            s.push_str(&format!("{} {}\n", lo[k], hi[k]));
        }
        s.push_str("ITEM: ATOMS id type x y z vx vy vz fx fy fz c_damage\n");
        for i in 0..n {
            let (p, v) = (a.pos[i], a.vel[i]);
            let f = a.force[i].map(|x| to_nano(Quantity::ForceDensity, x));
            s.push_str(&format!(
                "{} {} {} {} {} {} {} {} {} {} {} {}\n",
                i + 1,
                a.material[i] + 1,
                p.x,
                p.y,
                p.z,
                v.x,
                v.y,
                v.z,
                f.x,
                f.y,
                f.z,
                a.damage[i]
            ));
        }
        s
    }

    struct Atoms {
        pos: Vec<Vec3>,
        vel: Vec<Vec3>,
        force: Vec<Vec3>,
        material: Vec<u32>,
        body: Vec<u32>,
        damage: Vec<f64>,
    }

    /// `n` atoms of varied values (a cheap deterministic sequence).
    fn atoms(n: usize) -> Atoms {
        let mut x: u64 = 0x9e37_79b9_7f4a_7c15;
        let mut next = || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            (x >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let mut v3 = |s: f64| Vec3::new(next() * s, next() * s, next() * s);
        Atoms {
            pos: (0..n).map(|_| v3(40.0)).collect(),
            vel: (0..n).map(|_| v3(3.0)).collect(),
            force: (0..n).map(|_| v3(1e-4)).collect(),
            material: (0..n).map(|i| (i % 3) as u32).collect(),
            body: (0..n).map(|i| (i / 7) as u32).collect(),
            damage: (0..n)
                .map(|i| if i % 5 == 0 { 0.25 } else { 0.0 })
                .collect(),
        }
    }

    fn view(a: &Atoms, step: u64, t: f64) -> DumpAtoms<'_> {
        DumpAtoms {
            step,
            time_ns: t,
            pos: &a.pos,
            vel: &a.vel,
            force: &a.force,
            material: &a.material,
            body: &a.body,
            damage: &a.damage,
            nbond: None,
        }
    }

    fn frame(a: &DumpAtoms, layout: &DumpLayout, first: bool) -> String {
        let mut out = Vec::new();
        write_frame(&mut out, a, layout, first).unwrap();
        String::from_utf8(out).unwrap()
    }

    fn default_layout(units: LammpsUnits) -> DumpLayout {
        let names = DumpLayout::default_columns(DEFAULT_DAMAGE_COLUMN, false);
        DumpLayout::new(&names, DEFAULT_DAMAGE_COLUMN, units, false).unwrap()
    }

    #[test]
    fn nano_bytes_are_the_reference_after_the_time_item() {
        let a = atoms(5000);
        let v = view(&a, 700, 0.28);
        let got = frame(&v, &default_layout(LammpsUnits::Nano), true);
        let rest = got
            .strip_prefix("ITEM: TIME\n0.28\n")
            .expect("the frame starts with its time");
        assert_eq!(rest, reference_frame(&v));
    }

    #[test]
    fn bytes_do_not_depend_on_the_thread_count() {
        let a = atoms(BATCH_CHUNKS * CHUNK_ROWS + 3 * CHUNK_ROWS + 17);
        let v = view(&a, 3, 1.5e-3);
        let layout = default_layout(LammpsUnits::Si);
        let on = |t: usize| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(t)
                .build()
                .unwrap()
                .install(|| frame(&v, &layout, false))
        };
        let one = on(1);
        assert_eq!(one.lines().count(), 11 + a.pos.len());
        assert_eq!(on(2), one);
        assert_eq!(on(5), one);
    }

    #[test]
    fn si_frame_converts_every_value_and_carries_units_first() {
        let a = atoms(10);
        let v = view(&a, 10, 4e-3);
        let names: Vec<String> = ["id", "mol", "x", "vx", "fz", "c_1"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        let layout = DumpLayout::new(&names, "c_1", LammpsUnits::Si, true).unwrap();
        let first = frame(&v, &layout, true);
        let lines: Vec<&str> = first.lines().collect();
        assert_eq!(&lines[..4], ["ITEM: UNITS", "si", "ITEM: TIME", "4e-12"]);
        assert_eq!(lines[12], "ITEM: ATOMS id mol x vx fz c_1");
        let row: Vec<f64> = lines[13 + 8]
            .split(' ')
            .map(|x| x.parse().unwrap())
            .collect();
        let u = LammpsUnits::Si;
        assert_eq!(row[0], 9.0);
        assert_eq!(row[1], f64::from(a.body[8]) + 1.0);
        assert_eq!(row[2], u.to_deck(Quantity::Length, a.pos[8].x));
        assert!((row[2] / a.pos[8].x - 1e-9).abs() < 1e-24);
        assert_eq!(row[3], a.vel[8].x);
        assert_eq!(row[4], u.to_deck(Quantity::ForceDensity, a.force[8].z));
        assert!((row[4] / a.force[8].z - 1e18).abs() < 1e3);
        assert_eq!(row[5], a.damage[8]);
        // Later frames: no units item.
        assert!(frame(&v, &layout, false).starts_with("ITEM: TIME\n"));
    }

    #[test]
    fn layouts_refuse_unknown_repeated_and_missing_columns() {
        let l = |c: &[&str], d: &str| {
            let names: Vec<String> = c.iter().map(|s| s.to_string()).collect();
            DumpLayout::new(&names, d, LammpsUnits::Nano, false).map(|_| ())
        };
        assert!(l(&["id", "x", "c_1"], "c_1").is_ok());
        let (k, e) = l(&["id", "x", "c_2"], "c_1").unwrap_err();
        assert_eq!(k, Some(2));
        assert!(e.contains("`c_1`"), "{e}");
        assert_eq!(l(&["id", "x", "x"], "c_damage").unwrap_err().0, Some(2));
        assert_eq!(l(&["id", "xs"], "c_damage").unwrap_err().0, Some(1));
        assert!(l(&["x", "y"], "c_damage").unwrap_err().1.contains("`id`"));
        assert!(l(&[], "c_damage").is_err());
        // The damage column is found by its whole name, not a prefix.
        assert_eq!(l(&["id", "c_dmg"], "c_d").unwrap_err().0, Some(1));
    }

    #[test]
    fn short_per_atom_values_are_an_error_not_a_panic() {
        let mut a = atoms(4);
        a.damage.pop();
        let v = view(&a, 0, 0.0);
        let mut out = Vec::new();
        let e = write_frame(&mut out, &v, &default_layout(LammpsUnits::Nano), true).unwrap_err();
        assert!(e.to_string().contains("damage"), "{e}");
        assert!(out.is_empty());
    }
}
