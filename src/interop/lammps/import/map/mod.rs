//! A [`Deck`] as a perinet scene and its data file. The deck's numbers
//! are first made `units nano` numbers ([`units::in_nano`]; a nano deck
//! as it is), so that what follows reads nano.
//!
//! - Atoms: all of them in one `[[lammps_data]]` body (one per molecule
//!   with molecule ids), written to the data file the scene reads, in id
//!   order (ids must be 1..N: perinet's dump numbers nodes so).
//! - Types: material `typeT` per atom type, from `pair_coeff T T c δ s00 α`:
//!   E = c π δ⁴/12 (the inverse of perinet's 12E/(πδ⁴),
//!   [`crate::model::calibrate::micromodulus_3d`], c converted from
//!   pN/nm⁶ to nN/nm⁶), the type's density (uniform over its atoms), its
//!   critical stretch s00. Mixed pairs must be what perinet forms between
//!   two materials: c_IJ the mean of c_II and c_JJ (relative 1e-12), s00_IJ
//!   the smaller of s00_II and s00_JJ; one δ and one α for every pair
//!   (α ≠ 0 is `bonds.critical_stretch_alpha`).
//! - Lattice spacing lc: the data's spacing, with LAMMPS's partial volumes
//!   and its contact force (`[contact] form = "lammps"`), as peri/pmb ties
//!   both to the lattice; a spacing below 1e-6 δ (`lattice none 1e-12`)
//!   turns both off.
//! - `fix setforce 0 0 0` on a group: a `velocity` boundary (`fixed` at
//!   rest) at the group's velocity; `fix indent`: an `indenter` boundary;
//!   both on a region that selects exactly the group's atoms.
//! - Velocities of the other atoms: perinet's `[initial_velocity]`, a ramp
//!   along one axis, when it gives every atom's velocity (to 1e-14).
//! - `timestep` (default LAMMPS's of the deck's system), `run`,
//!   `thermo` (energy rows), the first dump's interval (dump frames), the
//!   LAMMPS break rule; the deck's dump file and columns when they are
//!   not perinet's, and `[lammps] units` (nano too: the scene is a
//!   deck's, and `perinet run` shows its rows in the deck's units).

mod boundaries;
pub mod units;

use super::deck::{Atom, Deck, FixKind, PairCoeff};
use crate::base::units::{from_nano, LammpsUnits, Quantity};
use std::collections::BTreeSet;
use std::fmt::Write as _;

/// A deck mapped: the scene text, its data file's text, and notes.
#[derive(Clone, Debug, PartialEq)]
pub struct Mapped {
    /// The scene (TOML).
    pub scene: String,
    /// The data file the scene reads (`Atoms # peri`).
    pub data: String,
    /// What was read but not mapped, and why.
    pub notes: Vec<String>,
}

/// LAMMPS's default time step for units nano, ns.
pub const NANO_DEFAULT_DT: f64 = 0.00045;

/// Below this fraction of δ the lattice spacing turns partial volumes and
/// the contact force off (LAMMPS's d = min(0.9 r0, 1.35 lc) never engages).
const TINY_LATTICE: f64 = 1e-6;

type Why = std::result::Result<(), String>;

/// The scene of `deck` (named `name`, reading the data file `data_file`),
/// or everything that stands in its way.
pub fn map(deck: &Deck, name: &str, data_file: &str) -> (Option<Mapped>, Vec<String>) {
    let Some(u) = deck.unit_system else {
        let mut problems = deck.unsupported.clone();
        problems.push("no `units` command: LAMMPS's default is lj, reduced units perinet cannot map (write `units si|cgs|micro|nano|metal|real`)".into());
        return (None, problems);
    };
    let nano_deck = units::in_nano(deck, u);
    let mut m = Mapper {
        deck: &nano_deck,
        units: u,
        deck_dt: deck.dt.unwrap_or(units::default_dt(u)),
        problems: deck.unsupported.clone(),
        notes: deck.notes.clone(),
        toml: String::new(),
    };
    if let Err(e) = m.preconditions() {
        m.problems.push(e);
        return (None, m.problems);
    }
    let pairs = match m.pair_coeffs() {
        Ok(p) => p,
        Err(e) => {
            m.problems.push(e);
            return (None, m.problems);
        }
    };
    let dt = nano_deck.dt.unwrap_or(NANO_DEFAULT_DT);
    if deck.dt.is_none() {
        m.notes.push(format!(
            "no timestep: LAMMPS's default for units {u}, {} {}",
            units::default_dt(u),
            units::unit_names(u)[1]
        ));
    }
    let _ = writeln!(m.toml, "{IMPORT_MARK}\nname = {name:?}");
    let result = m
        .materials(&pairs)
        .and_then(|_| m.body_and_bonds(&pairs, data_file))
        .and_then(|_| m.run_table(dt))
        .and_then(|_| m.boundaries())
        .and_then(|_| m.initial_velocity())
        .and_then(|_| m.lammps_table());
    if let Err(e) = result {
        m.problems.push(e);
    }
    if !m.problems.is_empty() {
        return (None, m.problems);
    }
    let mapped = Mapped {
        scene: m.toml,
        data: data_text(&nano_deck, name),
        notes: m.notes,
    };
    (Some(mapped), Vec::new())
}

/// The first line of an imported scene.
pub const IMPORT_MARK: &str = "# perinet import-lammps of";

/// The start of the first line of an imported scene's data file.
pub const DATA_MARK: &str = "LAMMPS data file written by perinet import-lammps";

struct Mapper<'a> {
    /// The deck in `units nano` numbers ([`units::in_nano`]).
    deck: &'a Deck,
    /// The deck's own unit system.
    units: LammpsUnits,
    /// The deck's time step in its own unit (its variables are of it).
    deck_dt: f64,
    problems: Vec<String>,
    notes: Vec<String>,
    toml: String,
}

/// `[a, b, c]` with round-trip floats.
fn arr(v: &[f64]) -> String {
    let items: Vec<String> = v.iter().map(|x| format!("{x:?}")).collect();
    format!("[{}]", items.join(", "))
}

/// The pair coefficients perinet needs: (types present, one δ, one α).
struct Pairs {
    types: BTreeSet<usize>,
    delta: f64,
    alpha: f64,
}

impl Mapper<'_> {
    /// What every import needs: atom_style peri, peri/pmb, atoms with
    /// ids 1..N, fix nve, a run.
    fn preconditions(&self) -> Why {
        let d = self.deck;
        if !d.atom_style_peri {
            return Err("no `atom_style peri`".into());
        }
        if !d.pair_pmb {
            return Err("no `pair_style peri/pmb`".into());
        }
        if d.atoms.is_empty() {
            return Err("the deck creates no atoms".into());
        }
        let mut ids: Vec<u64> = d.atoms.iter().map(|a| a.id).collect();
        ids.sort_unstable();
        if ids.iter().enumerate().any(|(k, &id)| id != k as u64 + 1) {
            return Err("atom ids must be 1..N (perinet numbers its nodes so)".into());
        }
        if !d.fixes.iter().any(|f| f.kind == FixKind::Nve) {
            return Err("no `fix ID all nve`: nothing integrates the atoms".into());
        }
        if d.run.is_none() {
            return Err("no `run N` with N > 0".into());
        }
        // perinet's run refuses a step-0 state whose energy overflows.
        let ke: f64 = d
            .atoms
            .iter()
            .map(|a| {
                let v2 = a.vel.iter().map(|v| v * v).sum::<f64>();
                0.5 * from_nano(Quantity::Density, a.density) * a.volume * v2
            })
            .sum();
        if !ke.is_finite() {
            return Err(format!(
                "the atoms' kinetic energy at step 0 is {ke}: a velocity or density is too large for it to be a finite number (perinet's run refuses it)"
            ));
        }
        Ok(())
    }

    /// One δ and α over the present types' pairs; mixed pairs as perinet
    /// mixes them.
    fn pair_coeffs(&self) -> std::result::Result<Pairs, String> {
        let types: BTreeSet<usize> = self.deck.atoms.iter().map(|a| a.atom_type).collect();
        let get = |i: usize, j: usize| {
            self.deck
                .coeffs
                .get(&(i.min(j), i.max(j)))
                .copied()
                .ok_or(format!("no pair_coeff for types {i} {j}"))
        };
        let first = get(
            *types.first().expect("atoms"),
            *types.first().expect("atoms"),
        )?;
        for &i in &types {
            for &j in types.range(i..) {
                let p = get(i, j)?;
                same(p, first, |x| x.delta, "delta")?;
                same(p, first, |x| x.alpha, "alpha")?;
                if i != j {
                    mixed(p, get(i, i)?, get(j, j)?, (i, j))?;
                }
            }
        }
        Ok(Pairs {
            types,
            delta: first.delta,
            alpha: first.alpha,
        })
    }

    /// `[[materials]]`, one per atom type.
    fn materials(&mut self, pairs: &Pairs) -> Why {
        // Each type's density, in one pass over the atoms.
        let mut density: Vec<Option<f64>> = vec![None; self.deck.ntypes + 1];
        for a in &self.deck.atoms {
            let t = a.atom_type;
            match density.get(t).copied().flatten() {
                Some(r) if r != a.density => {
                    return Err(format!(
                        "atoms of type {t} have different densities: perinet's materials have one"
                    ))
                }
                _ => {
                    if let Some(d) = density.get_mut(t) {
                        *d = Some(a.density);
                    }
                }
            }
        }
        for (t, rho) in density.iter().enumerate().skip(1) {
            let rho = rho.unwrap_or(1.0);
            let Some(pc) = self
                .deck
                .coeffs
                .get(&(t, t))
                .copied()
                .filter(|_| pairs.types.contains(&t))
            else {
                // A type without atoms still names a material (the data
                // body's list is by type).
                let _ = writeln!(self.toml, "\n# type {t} has no atoms\n[[materials]]\nname = \"type{t}\"\nyoungs_modulus_gpa = 1.0\ndensity_kg_per_m3 = 1000.0");
                continue;
            };
            let c = from_nano(Quantity::Micromodulus, pc.c);
            let e = c * std::f64::consts::PI * pc.delta.powi(4) / 12.0;
            let kg =
                from_nano(Quantity::Density, rho) * crate::base::units::KG_PER_M3_PER_FG_PER_NM3;
            let _ = writeln!(
                self.toml,
                "\n# type {t}: pair_coeff {t} {t} (line {}): c = {:?} pN/nm^6, s00 = {:?}; density {:?} ag/nm^3\n[[materials]]\nname = \"type{t}\"\nyoungs_modulus_gpa = {e:?}\ndensity_kg_per_m3 = {kg:?}\ncritical_stretch = {:?}",
                pc.line, pc.c, pc.s00, rho, pc.s00
            );
        }
        Ok(())
    }

    /// `[[lammps_data]]`, `[bonds]` and `[contact]`.
    fn body_and_bonds(&mut self, pairs: &Pairs, data_file: &str) -> Why {
        let d = self.deck;
        let lc = d.lattice;
        let on = lc > TINY_LATTICE * pairs.delta;
        let spacing = if on { lc } else { pairs.delta };
        if pairs.delta < spacing {
            return Err(format!(
                "delta {} is below the lattice spacing {lc}: no bonds",
                pairs.delta
            ));
        }
        self.molecules(on)?;
        let mats: Vec<String> = (1..=d.ntypes).map(|t| format!("\"type{t}\"")).collect();
        let _ = writeln!(
            self.toml,
            "\n[[lammps_data]]\nname = \"atoms\"\npath = {data_file:?}\nmaterials = [{}]\nspacing_nm = {spacing:?}",
            mats.join(", ")
        );
        let _ = writeln!(
            self.toml,
            "\n# delta = {:?} nm\n[bonds]\nhorizon_factor = {:?}\npartial_volume = {on}",
            pairs.delta,
            pairs.delta / spacing
        );
        if pairs.alpha != 0.0 {
            let _ = writeln!(self.toml, "critical_stretch_alpha = {:?}", pairs.alpha);
        }
        if on {
            let _ = writeln!(self.toml, "\n# peri/pmb's short-range force, d = min(0.9 r0, 1.35 lc)\n[contact]\nform = \"lammps\"");
        } else {
            self.notes.push(format!(
                "lattice spacing {lc} nm: LAMMPS's contact force and partial volumes are off"
            ));
        }
        Ok(())
    }

    /// Molecule ids as bodies: LAMMPS formed bonds within molecules only
    /// when pairs of different molecules were excluded at the first run;
    /// an exclusion during the run changes LAMMPS's contact force (when it
    /// is on), which perinet's acts on every pair.
    fn molecules(&mut self, contact: bool) -> Why {
        let d = self.deck;
        let mols: BTreeSet<Option<u64>> = d.atoms.iter().map(|a| a.molecule).collect();
        if mols.len() <= 1 {
            return Ok(());
        }
        if d.bonds_within_molecules != Some(true) {
            return Err("the data file has several molecules but LAMMPS bonds across them (no `neigh_modify exclude molecule/inter all` at the first run); perinet bonds within a molecule".into());
        }
        if contact && d.exclude_inter {
            return Err("`neigh_modify exclude molecule/inter all` during the run: LAMMPS then has no contact between molecules, perinet's contact acts on every pair".into());
        }
        if contact && d.exclude_intra {
            return Err("`neigh_modify exclude molecule/intra all`: LAMMPS's contact acts only between molecules, perinet's LAMMPS-form contact on every pair".into());
        }
        Ok(())
    }

    fn run_table(&mut self, dt: f64) -> Why {
        let d = self.deck;
        let (steps, line) = d.run.expect("checked");
        let every = d.thermo.filter(|&n| n > 0).unwrap_or(steps);
        let _ = writeln!(
            self.toml,
            "\n# run {steps} (line {line}); LAMMPS runs the deck's step whatever its stability\n[run]\nsteps = {steps}\ndt_ns = {dt:?}\nforce_dt = true\nenergy_every = {every}\nbreak_rule = \"lammps\""
        );
        if let Some(n) = d.dump_every.filter(|&n| n > 0) {
            let _ = writeln!(self.toml, "dump_every = {n}");
        }
        self.dump_fields()
    }

    /// The deck's dump as `run.dump_file`, `run.dump_columns` and
    /// `run.damage_column`, when it is not the dump perinet writes
    /// without them ([`PERINET_DUMP_FILE`], [`PERINET_DUMP_COLUMNS`] with
    /// the damage column under any compute id). A `c_ID` column must be a
    /// `compute ID all damage/atom`.
    fn dump_fields(&mut self) -> Why {
        let Some(dump) = &self.deck.dump else {
            return Ok(());
        };
        let mut damage = None;
        for c in dump.columns.iter().filter(|c| c.starts_with("c_")) {
            if !self.deck.damage_computes.iter().any(|id| c[2..] == **id) {
                return Err(format!(
                    "dump {} (line {}): column `{c}` is not a `compute {} all damage/atom`",
                    dump.id,
                    dump.line,
                    &c[2..]
                ));
            }
            if damage.replace(c.clone()).is_some() {
                return Err(format!(
                    "dump {} (line {}): two damage columns",
                    dump.id, dump.line
                ));
            }
        }
        let plain: Vec<&str> = dump
            .columns
            .iter()
            .map(|c| {
                if Some(c) == damage.as_ref() {
                    "c_damage"
                } else {
                    c.as_str()
                }
            })
            .collect();
        if dump.units_header {
            let _ = writeln!(self.toml, "dump_units_header = true");
        }
        if dump.file == PERINET_DUMP_FILE && plain == PERINET_DUMP_COLUMNS {
            return Ok(());
        }
        let cols: Vec<String> = dump.columns.iter().map(|c| format!("{c:?}")).collect();
        let _ = writeln!(
            self.toml,
            "dump_file = {:?}\ndump_columns = [{}]",
            dump.file,
            cols.join(", ")
        );
        if let Some(c) = damage {
            let _ = writeln!(self.toml, "damage_column = {c:?}");
        }
        Ok(())
    }

    /// `[lammps]`: the deck's unit system, nano too (a scene that names
    /// it is a deck's: `perinet run` shows its rows in it; a scene without
    /// the table is perinet's own, in nano for LAMMPS's files).
    fn lammps_table(&mut self) -> Why {
        let _ = writeln!(
            self.toml,
            "\n# the deck's units: {}\n[lammps]\nunits = {:?}",
            units::unit_names(self.units).join(", "),
            self.units.name()
        );
        Ok(())
    }
}

/// The file of perinet's dump when the scene names none.
pub const PERINET_DUMP_FILE: &str = "dump.lammpstrj";

/// The columns of perinet's dump when the scene names none
/// (src/formats/dump.rs).
pub const PERINET_DUMP_COLUMNS: [&str; 12] = [
    "id", "type", "x", "y", "z", "vx", "vy", "vz", "fx", "fy", "fz", "c_damage",
];

fn same(p: PairCoeff, first: PairCoeff, f: impl Fn(&PairCoeff) -> f64, what: &str) -> Why {
    if f(&p) != f(&first) {
        return Err(format!(
            "pair_coeff (line {}) has {what} = {:?}, line {} {:?}: perinet has one {what} per body",
            p.line,
            f(&p),
            first.line,
            f(&first)
        ));
    }
    Ok(())
}

/// A mixed pair's coefficients must be perinet's mix of its types'.
fn mixed(p: PairCoeff, a: PairCoeff, b: PairCoeff, (i, j): (usize, usize)) -> Why {
    let mean = 0.5 * (a.c + b.c);
    if (p.c - mean).abs() > 1e-12 * mean.abs() {
        return Err(format!(
            "pair_coeff {i} {j} (line {}): c = {:?}, but perinet bonds two materials with the mean of theirs, {mean:?}",
            p.line, p.c
        ));
    }
    if p.s00 != a.s00.min(b.s00) {
        return Err(format!(
            "pair_coeff {i} {j} (line {}): s00 = {:?}, but perinet gives a bond between two materials the smaller of theirs, {:?}",
            p.line,
            p.s00,
            a.s00.min(b.s00)
        ));
    }
    Ok(())
}

/// The data file of the deck's atoms (id order), units nano.
fn data_text(d: &Deck, name: &str) -> String {
    let mut atoms: Vec<&Atom> = d.atoms.iter().collect();
    atoms.sort_by_key(|a| a.id);
    let (lo, hi) = d.sim_box.unwrap_or(([-1.0; 3], [1.0; 3]));
    let mut t = format!(
        "{DATA_MARK} for {name}\n\n{} atoms\n{} atom types\n\n",
        atoms.len(),
        d.ntypes
    );
    for (k, ax) in ["x", "y", "z"].iter().enumerate() {
        let _ = writeln!(t, "{:?} {:?} {ax}lo {ax}hi", lo[k], hi[k]);
    }
    t.push_str("\nAtoms # peri\n\n");
    for a in &atoms {
        // A file a run would refuse is not finished (the import refuses
        // it by its length).
        if t.len() as u64 > crate::base::bounded::MAX_LAMMPS_BYTES {
            return t;
        }
        let _ = writeln!(
            t,
            "{} {} {:?} {:?} {:?} {:?} {:?}",
            a.id, a.atom_type, a.volume, a.density, a.pos[0], a.pos[1], a.pos[2]
        );
    }
    if atoms.iter().any(|a| a.molecule.is_some()) {
        t.push_str("\nMolecules\n\n");
        for a in &atoms {
            let _ = writeln!(t, "{} {}", a.id, a.molecule.unwrap_or(0));
        }
    }
    t
}
