//! LAMMPS data files with an `Atoms # peri` section (columns `id type
//! volume density x y z`, optional image flags), in LAMMPS `units nano`:
//! volumes in nm³, densities in ag/nm³; and a `Molecules` section (`id
//! molecule`), the molecule ids that LAMMPS reads with `fix property/atom
//! mol` and `read_data ... fix ID NULL Molecules` (`atom_style peri` has
//! no molecule column). The writer ([`write_peri_data`]) writes the
//! header, the box, `Atoms # peri`, `Velocities` and `Molecules`; the
//! reader ([`parse_peri_data`]) skips sections other than `Atoms` and
//! `Molecules`. A network with its bonds is written as an `atom_style
//! bond` file ([`write_bond_data`], read back by [`parse_bond_data`]):
//! `network.data` of a run, which OVITO shows as bonded chains.

use crate::base::error::{echo, fmt_num, Error, Result};
use crate::base::geometry::Vec3;
use crate::base::units::{LammpsUnits, Quantity};
use std::fmt::Write as _;
use std::path::Path;

/// One atom of a peri data file.
#[derive(Clone, Debug, PartialEq)]
pub struct PeriAtom {
    /// Atom id (from 1).
    pub id: u64,
    /// Atom type (from 1).
    pub atom_type: usize,
    /// Volume, nm³.
    pub volume: f64,
    /// Density as the file gives it: LAMMPS `units nano`, ag/nm³ (1000
    /// times perinet's fg/nm³; see [`crate::base::units`]).
    pub density: f64,
    /// Position, nm.
    pub position: Vec3,
    /// Molecule id, when the file has a `Molecules` section.
    pub molecule: Option<u64>,
}

/// Reads the `Atoms` section of a LAMMPS peri data file; atoms are returned
/// sorted by id. Errors name the file, the line and the field.
pub fn read_peri_data(path: &Path) -> Result<Vec<PeriAtom>> {
    let text = crate::base::bounded::read_text(
        path,
        "a LAMMPS data file",
        crate::base::bounded::MAX_LAMMPS_BYTES,
    )?;
    parse_peri_data(&text, &path.display().to_string())
}

fn bad(origin: &str, line: usize, what: String) -> Error {
    Error::data_line(origin, line, what)
}

/// The section of a data file a line is in.
#[derive(Clone, Copy, PartialEq)]
enum Section {
    /// The header, or a section this reader skips.
    Other,
    Atoms,
    Molecules,
}

/// Parses the text of a peri data file (see [`read_peri_data`]); a
/// `Molecules` section (`id molecule`, as `read_data ... fix ID NULL
/// Molecules` reads it) gives the atoms their molecule ids, and must then
/// list every atom once.
pub fn parse_peri_data(text: &str, origin: &str) -> Result<Vec<PeriAtom>> {
    let mut natoms: Option<usize> = None;
    let mut atoms = Vec::new();
    let mut molecules: Vec<(u64, u64, usize)> = Vec::new();
    let mut section = Section::Other;
    // Header: the first line is a comment; then counts until a section.
    for (ln, raw) in text.lines().enumerate().skip(1) {
        let line = raw.split('#').next().unwrap_or("").trim();
        let lineno = ln + 1;
        if line.is_empty() {
            continue;
        }
        let cols: Vec<&str> = line.split_whitespace().collect();
        match line {
            "Atoms" if !raw.contains("peri") && raw.contains('#') => {
                return Err(bad(
                    origin,
                    lineno,
                    format!("Atoms section style is not peri: `{}`", echo(raw)),
                ));
            }
            "Atoms" => section = Section::Atoms,
            "Molecules" => section = Section::Molecules,
            // Another section header ends the one before.
            _ if section != Section::Other && other_header(&cols) => section = Section::Other,
            _ => match section {
                Section::Atoms => atoms.push(atom(&cols, origin, lineno)?),
                Section::Molecules => molecules.push(molecule(&cols, origin, lineno)?),
                Section::Other => {
                    if let Some(n) = line.strip_suffix("atoms") {
                        natoms = Some(n.trim().parse().map_err(|_| {
                            bad(origin, lineno, format!("bad atom count `{}`", echo(line)))
                        })?);
                    }
                }
            },
        }
    }
    let mut atoms = checked_atoms(atoms, natoms, origin)?;
    assign_molecules(&mut atoms, molecules, origin)?;
    Ok(atoms)
}

/// Whether a line is a section header (one capitalised word, as
/// `Velocities`).
fn other_header(cols: &[&str]) -> bool {
    cols.len() == 1
        && cols[0]
            .chars()
            .next()
            .is_some_and(|c| c.is_ascii_uppercase())
}

/// One line of the `Molecules` section: (id, molecule, line).
fn molecule(cols: &[&str], origin: &str, lineno: usize) -> Result<(u64, u64, usize)> {
    if cols.len() != 2 {
        return Err(bad(
            origin,
            lineno,
            format!("expected 2 columns `id molecule`, got {}", cols.len()),
        ));
    }
    let id: u64 = integer(cols, 0, "id", origin, lineno)?;
    let mol: u64 = integer(cols, 1, "molecule", origin, lineno)?;
    if id == 0 || mol == 0 {
        return Err(bad(
            origin,
            lineno,
            "id and molecule must be at least 1".into(),
        ));
    }
    Ok((id, mol, lineno))
}

/// Gives each atom (sorted by id) its molecule from the `Molecules` rows
/// (id, molecule, line); none if there are no rows. Every atom must be
/// listed exactly once.
fn assign_molecules(
    atoms: &mut [PeriAtom],
    mut rows: Vec<(u64, u64, usize)>,
    origin: &str,
) -> Result<()> {
    if rows.is_empty() {
        return Ok(());
    }
    rows.sort_by_key(|r| r.0);
    if let Some(w) = rows.windows(2).find(|w| w[0].0 == w[1].0) {
        return Err(bad(
            origin,
            w[1].2,
            format!("atom {} is listed twice in Molecules", w[1].0),
        ));
    }
    for a in atoms.iter_mut() {
        let k = rows.binary_search_by_key(&a.id, |r| r.0).map_err(|_| {
            bad(
                origin,
                1,
                format!("atom {} has no row in the Molecules section", a.id),
            )
        })?;
        a.molecule = Some(rows[k].1);
    }
    if let Some(r) = rows
        .iter()
        .find(|r| atoms.binary_search_by_key(&r.0, |a| a.id).is_err())
    {
        return Err(bad(
            origin,
            r.2,
            format!("Molecules lists atom {}, which is not in Atoms", r.0),
        ));
    }
    Ok(())
}

/// One line of the `Atoms` section, split into its 7 (or 10, with image
/// flags) columns; errors name the line and the field.
fn atom(cols: &[&str], origin: &str, lineno: usize) -> Result<PeriAtom> {
    let num = |k: usize, name: &str| -> Result<f64> {
        let v: f64 = cols[k].parse().map_err(|_| {
            bad(
                origin,
                lineno,
                format!("{name} = `{}` is not a number", echo(cols[k])),
            )
        })?;
        if !v.is_finite() {
            return Err(bad(
                origin,
                lineno,
                format!("{name} = `{}` is not finite", echo(cols[k])),
            ));
        }
        Ok(v)
    };
    if cols.len() != 7 && cols.len() != 10 {
        return Err(bad(
            origin,
            lineno,
            format!(
                "expected 7 columns `id type volume density x y z`, got {}",
                cols.len()
            ),
        ));
    }
    let id: u64 = integer(cols, 0, "id", origin, lineno)?;
    let atom_type: usize = integer(cols, 1, "type", origin, lineno)?;
    if id == 0 || atom_type == 0 {
        return Err(bad(origin, lineno, "id and type must be at least 1".into()));
    }
    let volume = num(2, "volume")?;
    let density = num(3, "density")?;
    if volume <= 0.0 || density <= 0.0 {
        return Err(bad(
            origin,
            lineno,
            format!(
                "volume = {} and density = {} must be positive",
                fmt_num(volume),
                fmt_num(density)
            ),
        ));
    }
    Ok(PeriAtom {
        id,
        atom_type,
        volume,
        density,
        position: Vec3::new(num(4, "x")?, num(5, "y")?, num(6, "z")?),
        molecule: None,
    })
}

/// Column `k` as an integer, or an error naming the field `name`, its
/// value and the line.
fn integer<T: std::str::FromStr>(
    cols: &[&str],
    k: usize,
    name: &str,
    origin: &str,
    lineno: usize,
) -> Result<T> {
    cols[k].parse().map_err(|_| {
        bad(
            origin,
            lineno,
            format!("{name} = `{}` is not a positive integer", echo(cols[k])),
        )
    })
}

/// The atoms read, sorted by id, if they are as many as the header's `N
/// atoms` and no id repeats.
fn checked_atoms(
    mut atoms: Vec<PeriAtom>,
    natoms: Option<usize>,
    origin: &str,
) -> Result<Vec<PeriAtom>> {
    let n = natoms.ok_or_else(|| bad(origin, 1, "no `N atoms` line in the header".into()))?;
    if atoms.len() != n {
        return Err(bad(
            origin,
            1,
            format!(
                "header says {n} atoms, the Atoms section has {}",
                atoms.len()
            ),
        ));
    }
    atoms.sort_by_key(|a| a.id);
    if atoms.windows(2).any(|w| w[0].id == w[1].id) {
        return Err(bad(origin, 1, "duplicate atom ids".into()));
    }
    Ok(atoms)
}

/// A peri data file as [`write_peri_data`] writes it.
#[derive(Clone, Copy, Debug)]
pub struct PeriData<'a> {
    /// The first line (a comment to LAMMPS).
    pub title: &'a str,
    /// Atom types.
    pub atom_types: usize,
    /// The box's lower and upper bounds in x, y and z, nm.
    pub lo: [f64; 3],
    /// Upper bounds, nm.
    pub hi: [f64; 3],
    /// The atoms, in the order written; a `Molecules` section is written
    /// when they have molecule ids.
    pub atoms: &'a [PeriAtom],
    /// A `Velocities` row per atom, nm/ns.
    pub velocities: &'a [Vec3],
}

/// The box lines of a data file (`lo hi xlo xhi` and so on).
pub fn box_lines(lo: [f64; 3], hi: [f64; 3]) -> String {
    let mut data = String::new();
    for (k, ax) in ["x", "y", "z"].iter().enumerate() {
        let _ = writeln!(data, "{} {} {ax}lo {ax}hi", lo[k], hi[k]);
    }
    data
}

/// The text of a peri data file: floats in shortest round-trip
/// exponent form, so that [`parse_peri_data`] reads them bit for bit.
pub fn write_peri_data(d: &PeriData) -> String {
    let mut data = String::new();
    let n = d.atoms.len();
    let _ = writeln!(data, "{}\n", d.title);
    let _ = writeln!(data, "{n} atoms\n{} atom types\n", d.atom_types);
    data.push_str(&box_lines(d.lo, d.hi));
    let _ = writeln!(data, "\nAtoms # peri\n");
    for a in d.atoms {
        let p = a.position;
        let _ = writeln!(
            data,
            "{} {} {:e} {:e} {:e} {:e} {:e}",
            a.id, a.atom_type, a.volume, a.density, p.x, p.y, p.z
        );
    }
    let _ = writeln!(data, "\nVelocities\n");
    for (a, v) in d.atoms.iter().zip(d.velocities) {
        let _ = writeln!(data, "{} {:e} {:e} {:e}", a.id, v.x, v.y, v.z);
    }
    if d.atoms.iter().any(|a| a.molecule.is_some()) {
        let _ = writeln!(data, "\nMolecules\n");
        for a in d.atoms {
            let _ = writeln!(data, "{} {}", a.id, a.molecule.unwrap_or(0));
        }
    }
    data
}

/// A network as a LAMMPS data file of `atom_style bond` (atom columns
/// `atom-ID molecule-ID atom-type x y z`) with a `Bonds` section: what
/// OVITO loads as bonded chains and LAMMPS `read_data` reads
/// ([`write_bond_data`]).
#[derive(Clone, Copy, Debug)]
pub struct BondData<'a> {
    /// The first line (a comment to LAMMPS and OVITO).
    pub title: &'a str,
    /// Comment lines of the header (each written after `# `).
    pub comments: &'a [String],
    /// The LAMMPS system the positions are written in.
    pub units: LammpsUnits,
    /// Positions in perinet's units (nm), one a node.
    pub positions: &'a [Vec3],
    /// Molecule of each node, from 0 (written + 1).
    pub molecule: &'a [u32],
    /// Type of each node, from 0 (written + 1).
    pub atom_type: &'a [u32],
    /// Atom types declared (at least the largest type written).
    pub atom_types: usize,
    /// Bond types declared (at least the largest bond type written).
    pub bond_types: usize,
    /// Padding of the box around the nodes' bounds, nm (LAMMPS
    /// `read_data` drops an atom on the box's upper face).
    pub pad_nm: f64,
}

/// Writes `d` as a bond data file: header (title, comments, counts, box),
/// `Atoms # bond` and `Bonds` (`bond-ID bond-type atom1 atom2`). `bonds`
/// yields `nbonds` triples (node, node, bond type): nodes indexed from 0
/// (written + 1), types from 1. Floats in shortest round-trip exponent
/// form; an iterator that yields another count than `nbonds` is an error
/// (the header would lie).
pub fn write_bond_data(
    w: &mut dyn std::io::Write,
    d: &BondData,
    nbonds: usize,
    bonds: impl Iterator<Item = (u32, u32, u32)>,
) -> std::io::Result<()> {
    let n = d.positions.len();
    if d.molecule.len() != n || d.atom_type.len() != n {
        return Err(std::io::Error::other(
            "bond data: molecule and type must have one entry a node",
        ));
    }
    let len = |x: f64| d.units.to_deck(Quantity::Length, x);
    writeln!(w, "{}\n", d.title)?;
    for c in d.comments {
        writeln!(w, "# {c}")?;
    }
    writeln!(w, "\n{n} atoms\n{nbonds} bonds")?;
    writeln!(
        w,
        "{} atom types\n{} bond types\n",
        d.atom_types, d.bond_types
    )?;
    let (lo, hi) = bounds(d.positions);
    let lo = lo.map(|x| len(x - d.pad_nm));
    let hi = hi.map(|x| len(x + d.pad_nm));
    write!(w, "{}", box_lines(lo, hi))?;
    writeln!(w, "\nAtoms # bond\n")?;
    for i in 0..n {
        let p = d.positions[i];
        let (m, t) = (u64::from(d.molecule[i]) + 1, u64::from(d.atom_type[i]) + 1);
        writeln!(
            w,
            "{} {m} {t} {:e} {:e} {:e}",
            i + 1,
            len(p.x),
            len(p.y),
            len(p.z)
        )?;
    }
    writeln!(w, "\nBonds\n")?;
    let mut k = 0usize;
    for (i, j, t) in bonds {
        k += 1;
        writeln!(w, "{k} {t} {} {}", u64::from(i) + 1, u64::from(j) + 1)?;
    }
    if k != nbonds {
        return Err(std::io::Error::other(format!(
            "bond data: the header says {nbonds} bonds, {k} were given"
        )));
    }
    Ok(())
}

/// The bounds of `pos` in x, y and z, nm (zero for no nodes).
fn bounds(pos: &[Vec3]) -> ([f64; 3], [f64; 3]) {
    if pos.is_empty() {
        return ([0.0; 3], [0.0; 3]);
    }
    let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    for p in pos {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    (lo, hi)
}

/// A bond data file read back ([`parse_bond_data`]).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct BondDataFile {
    /// Atoms (id, molecule, type, position as written), sorted by id.
    pub atoms: Vec<(u64, u64, u64, Vec3)>,
    /// Bonds (id, type, atom1, atom2), in file order.
    pub bonds: Vec<(u64, u64, u64, u64)>,
}

/// Parses a bond data file as [`write_bond_data`] writes it: the header's
/// `N atoms` and `N bonds` must match the sections, every bond must join
/// two listed atoms. Errors name `origin`, the line and the field.
pub fn parse_bond_data(text: &str, origin: &str) -> Result<BondDataFile> {
    let mut out = BondDataFile::default();
    let (mut natoms, mut nbonds) = (None, None);
    let mut section = "";
    for (ln, raw) in text.lines().enumerate().skip(1) {
        let line = raw.split('#').next().unwrap_or("").trim();
        let lineno = ln + 1;
        let cols: Vec<&str> = line.split_whitespace().collect();
        if cols.is_empty() {
            continue;
        }
        if other_header(&cols) {
            section = match cols[0] {
                "Atoms" | "Bonds" => cols[0],
                _ => "skip",
            };
            continue;
        }
        match (section, cols.as_slice()) {
            ("", [_, "atoms"]) => natoms = Some(integer(&cols, 0, "atoms", origin, lineno)?),
            ("", [_, "bonds"]) => nbonds = Some(integer(&cols, 0, "bonds", origin, lineno)?),
            ("Atoms", _) => out.atoms.push(bond_atom(&cols, origin, lineno)?),
            ("Bonds", _) => {
                let v = integers(&cols, 4, "`bond-ID bond-type atom1 atom2`", origin, lineno)?;
                out.bonds.push((v[0], v[1], v[2], v[3]));
            }
            _ => {}
        }
    }
    check_bond_data(&mut out, natoms, nbonds, origin)?;
    Ok(out)
}

/// The first `want` columns as integers, refusing a line of another
/// number of columns (`layout` names them).
fn integers(
    cols: &[&str],
    want: usize,
    layout: &str,
    origin: &str,
    lineno: usize,
) -> Result<Vec<u64>> {
    if cols.len() != want {
        return Err(bad(
            origin,
            lineno,
            format!("expected {want} columns {layout}, got {}", cols.len()),
        ));
    }
    (0..want)
        .map(|k| integer(cols, k, "an id or type", origin, lineno))
        .collect()
}

/// One line of an `Atoms # bond` section: (id, molecule, type, position).
fn bond_atom(cols: &[&str], origin: &str, lineno: usize) -> Result<(u64, u64, u64, Vec3)> {
    let layout = "`atom-ID molecule-ID atom-type x y z`";
    if cols.len() != 6 {
        return Err(bad(
            origin,
            lineno,
            format!("expected 6 columns {layout}, got {}", cols.len()),
        ));
    }
    let v = integers(&cols[..3], 3, layout, origin, lineno)?;
    let f = |k: usize| -> Result<f64> {
        cols[k]
            .parse::<f64>()
            .ok()
            .filter(|x| x.is_finite())
            .ok_or_else(|| {
                bad(
                    origin,
                    lineno,
                    format!("coordinate `{}` is not a finite number", echo(cols[k])),
                )
            })
    };
    Ok((v[0], v[1], v[2], Vec3::new(f(3)?, f(4)?, f(5)?)))
}

/// The counts and references of a parsed bond data file.
fn check_bond_data(
    d: &mut BondDataFile,
    natoms: Option<usize>,
    nbonds: Option<usize>,
    origin: &str,
) -> Result<()> {
    let (na, nb) = (d.atoms.len(), d.bonds.len());
    if natoms != Some(na) || nbonds.unwrap_or(0) != nb {
        return Err(bad(
            origin,
            1,
            format!(
                "the header says {} atoms and {} bonds, the Atoms and Bonds sections have {na} and {nb}",
                natoms.map_or("no".into(), |n| n.to_string()),
                nbonds.unwrap_or(0)
            ),
        ));
    }
    d.atoms.sort_by_key(|a| a.0);
    if d.atoms.windows(2).any(|w| w[0].0 == w[1].0) {
        return Err(bad(origin, 1, "duplicate atom ids".into()));
    }
    let known = |id: u64| d.atoms.binary_search_by_key(&id, |a| a.0).is_ok();
    if let Some(b) = d.bonds.iter().find(|b| !known(b.2) || !known(b.3)) {
        return Err(bad(
            origin,
            1,
            format!("bond {} joins an atom not in Atoms", b.0),
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_a_small_file() {
        let t = "LAMMPS data\n\n2 atoms\n1 atom types\n\n0 2 xlo xhi\n0 1 ylo yhi\n0 1 zlo zhi\n\nAtoms # peri\n\n2 1 1.0 2.0 1 0 0\n1 1 1.0 2.0 0 0 0\n";
        let a = parse_peri_data(t, "t").unwrap();
        assert_eq!(a.len(), 2);
        assert_eq!(a[0].id, 1);
        assert_eq!(a[1].position, Vec3::new(1.0, 0.0, 0.0));
    }

    #[test]
    fn names_the_bad_field() {
        let t = "LAMMPS data\n\n1 atoms\n\nAtoms # peri\n\n1 1 x 2.0 1 0 0\n";
        let e = parse_peri_data(t, "t").unwrap_err().to_string();
        assert!(e.contains("volume") && e.contains("line 7"), "{e}");
        let t = "LAMMPS data\n\n2 atoms\n\nAtoms # peri\n\n1 1 1 2.0 1 0 0\n";
        assert!(parse_peri_data(t, "t")
            .unwrap_err()
            .to_string()
            .contains("header says 2"));
    }
}
