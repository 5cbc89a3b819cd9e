//! A LAMMPS deck run command by command into what it sets up, as LAMMPS
//! would (regions, lattice, atoms with their types, volumes, densities,
//! velocities and molecules, groups, pair coefficients, fixes, the run),
//! for the common peri/pmb subset. A command outside the subset is listed
//! ([`Deck::unsupported`]) with its line and text, and so is a command
//! with a value LAMMPS or perinet's run refuses or a count above the
//! import's limits ([`Deck::invalid`]: [`MAX_ATOMS`], [`MAX_ATOM_TYPES`],
//! [`MAX_WORK`], each counted before the work); a command that changes
//! nothing perinet models (thermo output, computes, neighbour settings) is
//! noted ([`Deck::notes`]). Mapping the result to a scene is
//! [`super::map`]'s job.

mod atoms;
mod groups;
mod lattice;
mod output;
mod regions;
mod settings;

pub use lattice::Lattice;
pub use output::{DumpSpec, DUMP_COLUMNS};
pub use regions::{other_axes, CylinderRegion, Region, Shape};

use super::parse::{substitute, Command};
use crate::base::units::LammpsUnits;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// One atom as the deck leaves it before the run, in the deck's units
/// (named here for `units nano`; [`super::map`] converts).
#[derive(Clone, Debug, PartialEq)]
pub struct Atom {
    /// Atom id.
    pub id: u64,
    /// Atom type (from 1).
    pub atom_type: usize,
    /// Position, nm.
    pub pos: [f64; 3],
    /// `vfrac`, nm³ (LAMMPS's default 1).
    pub volume: f64,
    /// `rmass`: the density, ag/nm³ (LAMMPS's default 1).
    pub density: f64,
    /// Velocity, nm/ns.
    pub vel: [f64; 3],
    /// Molecule id, if the data file gave one.
    pub molecule: Option<u64>,
}

/// `pair_coeff I J c δ s00 α` of one type pair.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PairCoeff {
    /// c, pN/nm⁶ (units nano).
    pub c: f64,
    /// δ, nm.
    pub delta: f64,
    /// s00.
    pub s00: f64,
    /// α.
    pub alpha: f64,
    /// Line of the pair_coeff.
    pub line: usize,
}

/// A `fix indent` as written (its geometry unscaled words kept for the
/// mapping, which evaluates variables once the time step is known).
#[derive(Clone, Debug, PartialEq)]
pub struct IndentFix {
    /// K, pN/nm⁵ (units nano).
    pub k: f64,
    /// `sphere`, `cylinder` or `plane`.
    pub style: String,
    /// The style's arguments (`x y z R`, `dim c1 c2 R`, `dim pos lo|hi`).
    pub args: Vec<String>,
    /// `side in` (sphere, cylinder).
    pub inside: bool,
    /// Scale of numbers (the lattice spacing with `units lattice`, the
    /// default; 1 with `units box`); variables are not scaled.
    pub scale: f64,
}

/// What a fix does, for the fixes the import reads.
#[derive(Clone, Debug, PartialEq)]
pub enum FixKind {
    /// `fix ID all nve`.
    Nve,
    /// `fix ID G setforce 0 0 0`.
    SetForce,
    /// `fix ID G indent ...`.
    Indent(IndentFix),
    /// `fix ID all property/atom mol`.
    MoleculeIds,
}

/// A fix of the deck.
#[derive(Clone, Debug, PartialEq)]
pub struct Fix {
    /// Its line.
    pub line: usize,
    /// Fix id.
    pub id: String,
    /// Group name.
    pub group: String,
    /// What it does.
    pub kind: FixKind,
}

/// What the deck sets up.
#[derive(Clone, Debug, Default)]
pub struct Deck {
    /// Directory of the deck (read_data files are relative to it).
    pub dir: PathBuf,
    /// `units`, as written.
    pub units: Option<String>,
    /// The unit system `units` names: every number of the deck is in it
    /// (the map converts them into perinet's units).
    pub unit_system: Option<LammpsUnits>,
    /// Whether `atom_style peri` was given.
    pub atom_style_peri: bool,
    /// The lattice spacing (xlattice; LAMMPS's default lattice is `none 1`).
    pub lattice: f64,
    /// The lattice (style, basis, orientation, spacings) create_atoms fills.
    pub lattice_spec: Lattice,
    /// `boundary`: which faces (lo, hi per axis) are `s`, widened at
    /// create_box as LAMMPS does.
    pub shrink: [[bool; 2]; 3],
    /// Regions by id.
    pub regions: BTreeMap<String, Region>,
    /// The simulation box (create_box or read_data).
    pub sim_box: Option<([f64; 3], [f64; 3])>,
    /// Atom types.
    pub ntypes: usize,
    /// Atoms in id order of creation.
    pub atoms: Vec<Atom>,
    /// Groups: atom indices (into `atoms`), ascending.
    pub groups: BTreeMap<String, Vec<usize>>,
    /// Whether `pair_style peri/pmb` was given.
    pub pair_pmb: bool,
    /// pair_coeff per type pair (i ≤ j).
    pub coeffs: BTreeMap<(usize, usize), PairCoeff>,
    /// Fixes, in deck order.
    pub fixes: Vec<Fix>,
    /// `timestep`, ns.
    pub dt: Option<f64>,
    /// Steps of the run, and its line.
    pub run: Option<(u64, usize)>,
    /// `thermo N`.
    pub thermo: Option<u64>,
    /// The first dump's N.
    pub dump_every: Option<u64>,
    /// The first `dump ... custom` (file, columns).
    pub dump: Option<DumpSpec>,
    /// Ids of the `compute ID all damage/atom` of the deck.
    pub damage_computes: Vec<String>,
    /// Equal-style variables: name → formula.
    pub equal_vars: BTreeMap<String, String>,
    /// Index and string variables: name → value (substitution).
    pub text_vars: BTreeMap<String, String>,
    /// `neigh_modify exclude molecule/inter all` in force.
    pub exclude_inter: bool,
    /// `neigh_modify exclude molecule/intra all` in force.
    pub exclude_intra: bool,
    /// Whether bonds were formed (at the first `run`) with pairs of
    /// different molecules excluded.
    pub bonds_within_molecules: Option<bool>,
    /// Commands outside the subset: "line N: `text`: why".
    pub unsupported: Vec<String>,
    /// Commands refused whatever is skipped (invalid values, counts above
    /// the limits): "line N: `text`: why".
    pub invalid: Vec<String>,
    /// Commands read but ignored, with why.
    pub notes: Vec<String>,
    /// Files the deck reads (`read_data`), as resolved against its
    /// directory.
    pub inputs: Vec<PathBuf>,
    /// The largest atom id so far (a new atom gets the next).
    pub max_id: u64,
    /// Work done so far, atom visits ([`MAX_WORK`]).
    pub work: u64,
}

/// Most atoms an import creates, 2^24 = 16,777,216: far below the scene's
/// node limit (i32::MAX / 3), it is a body of about 9 GB in a run (about
/// 550 B per node, `scenes/membrane_1m.toml`) and a data file of about 1 GB,
/// within the 2 GiB a run reads ([`crate::base::bounded::MAX_LAMMPS_BYTES`]). A
/// lattice fill is counted against it before any atom is made.
pub const MAX_ATOMS: u64 = 1 << 24;

/// Most atom types a box may have (`create_box N`, a data file's `N atom
/// types`): the pair coefficients are kept per type pair, N² of them, and
/// each type is a material of the scene.
pub const MAX_ATOM_TYPES: usize = 1000;

/// Most work a deck may ask for in all, in atom visits (an atom looked at
/// by a command, a lattice point tried, a type pair set): 16 per atom of
/// [`MAX_ATOMS`], 2^28. A deck of many commands over many atoms is refused,
/// naming the command that goes over, instead of running for hours.
pub const MAX_WORK: u64 = 16 * MAX_ATOMS;

/// Why a command is not imported.
#[derive(Clone, Debug, PartialEq)]
pub enum Refusal {
    /// Outside the imported subset: `--skip-unsupported` skips it.
    Outside(String),
    /// A value LAMMPS or perinet's run refuses, or a count above the
    /// import's limits ([`MAX_ATOMS`], [`MAX_ATOM_TYPES`], [`MAX_WORK`]):
    /// never skipped.
    Invalid(String),
}

impl From<String> for Refusal {
    fn from(s: String) -> Refusal {
        Refusal::Outside(s)
    }
}

impl From<&str> for Refusal {
    fn from(s: &str) -> Refusal {
        Refusal::Outside(s.to_string())
    }
}

/// The result of one command: Ok, or why it is not imported.
type Step = std::result::Result<(), Refusal>;

/// A number word that must be valid (finite): an [`Refusal::Invalid`]
/// otherwise.
fn value(w: &[String], k: usize, what: &str) -> std::result::Result<f64, Refusal> {
    num(w, k, what).map_err(Refusal::Invalid)
}

/// A number for a message: as written for 1e-4 ≤ |x| < 1e15 (and 0),
/// else in e-notation (never hundreds of digits).
pub fn show(x: f64) -> String {
    if x == 0.0 || (1e-4..1e15).contains(&x.abs()) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

/// `[xlo, xhi] x [ylo, yhi] x [zlo, zhi]` (deck length units) for a message.
fn extent(lo: [f64; 3], hi: [f64; 3]) -> String {
    let r: Vec<String> = (0..3)
        .map(|k| format!("[{}, {}]", show(lo[k]), show(hi[k])))
        .collect();
    r.join(" x ")
}

/// [`Refusal::Invalid`] of a message.
fn invalid<T>(why: String) -> std::result::Result<T, Refusal> {
    Err(Refusal::Invalid(why))
}

/// Runs the deck's commands; `dir` is the deck's directory.
pub fn run_deck(commands: &[Command], dir: &Path) -> Deck {
    let mut d = Deck {
        dir: dir.to_path_buf(),
        lattice: 1.0,
        ..Default::default()
    };
    for c in commands {
        let words: std::result::Result<Vec<String>, String> = c
            .words
            .iter()
            .enumerate()
            // The formula of an equal-style variable is substituted when
            // it is evaluated; the import keeps it as written.
            .map(|(k, w)| {
                if k >= 3 && c.words[0] == "variable" {
                    Ok(w.clone())
                } else {
                    substitute(w, &d.text_vars)
                }
            })
            .collect();
        let r = words.map_err(Refusal::from).and_then(|w| {
            if d.run.is_some() {
                return d.after_run(&w);
            }
            d.command(&w, c.line)
        });
        match r {
            Ok(()) => {}
            Err(Refusal::Outside(why)) => d
                .unsupported
                .push(format!("line {}: `{}`: {why}", c.line, c.text)),
            Err(Refusal::Invalid(why)) => d
                .invalid
                .push(format!("line {}: `{}`: {why}", c.line, c.text)),
        }
    }
    d
}

/// Parses word `k` of `w` as a number, naming it.
pub fn num(w: &[String], k: usize, what: &str) -> std::result::Result<f64, String> {
    let s = w.get(k).ok_or(format!("{what} is missing"))?;
    s.parse::<f64>()
        .ok()
        .filter(|v| v.is_finite())
        .ok_or(format!("{what} = `{s}` is not a finite number"))
}

fn int(w: &[String], k: usize, what: &str) -> std::result::Result<u64, String> {
    let s = w.get(k).ok_or(format!("{what} is missing"))?;
    s.parse::<u64>()
        .map_err(|_| format!("{what} = `{s}` is not a non-negative integer"))
}

/// An axis letter `x`, `y` or `z` as 0, 1, 2.
pub fn axis_of(s: &str) -> std::result::Result<usize, String> {
    match s {
        "x" => Ok(0),
        "y" => Ok(1),
        "z" => Ok(2),
        _ => Err(format!("`{s}` is not an axis (x, y or z)")),
    }
}

/// `units box|lattice` among trailing keyword pairs: the scale factor
/// (the lattice spacing by default, as LAMMPS); any other keyword is
/// refused, and so is `units lattice` of a lattice whose x, y and z
/// spacings differ (one factor cannot stand for three).
fn units_scale(d: &Deck, kw: &[String], allowed: &[&str]) -> std::result::Result<f64, String> {
    let mut scale = d.lattice;
    for pair in kw.chunks(2) {
        match (pair[0].as_str(), pair.get(1).map(String::as_str)) {
            ("units", Some("box")) => scale = 1.0,
            ("units", Some("lattice")) => scale = d.lattice,
            (k, Some(_)) if allowed.contains(&k) => {}
            (k, v) => return Err(format!("keyword `{k} {}` is not imported", v.unwrap_or(""))),
        }
    }
    if scale != 1.0 && !d.lattice_spec.isotropic() {
        let s = d.lattice_spec.spacing.map(show).join(" ");
        return Err(format!(
            "units lattice with unequal lattice spacings ({s}): give units box"
        ));
    }
    Ok(scale)
}

impl Deck {
    /// One command before the run.
    fn command(&mut self, w: &[String], line: usize) -> Step {
        match w[0].as_str() {
            "units" => self.units_cmd(w),
            "dimension" => match w.get(1).map(String::as_str) {
                Some("3") => Ok(()),
                _ => Err("perinet is 3-D".into()),
            },
            "boundary" => self.boundary(w),
            "atom_style" => self.atom_style(w),
            "lattice" => self.lattice_cmd(w),
            "region" => self.region(w),
            "create_box" => self.create_box(w),
            "create_atoms" => self.create_atoms(w),
            "read_data" => self.read_data(w),
            "pair_style" => self.pair_style(w),
            "pair_coeff" => self.pair_coeff(w, line),
            "set" => self.set(w),
            "group" => self.group(w),
            "velocity" => self.velocity(w),
            "fix" => self.fix(w, line),
            "variable" => self.variable(w),
            "timestep" => self.timestep(w),
            "thermo" => {
                self.thermo = Some(int(w, 1, "the thermo interval")?);
                Ok(())
            }
            "dump" => self.dump(w, line),
            "dump_modify" => self.dump_modify(w),
            "compute" => self.compute(w),
            "neigh_modify" => self.neigh_modify(w),
            "run" => self.run_cmd(w, line),
            _ => self.harmless(w),
        }
    }

    /// `units STYLE`: the deck's unit system.
    fn units_cmd(&mut self, w: &[String]) -> Step {
        let name = w.get(1).ok_or("the unit system is missing")?;
        let u = LammpsUnits::parse(name).map_err(Refusal::Invalid)?;
        if w.len() != 2 {
            return Err("`units STYLE` takes one word".into());
        }
        (self.units, self.unit_system) = (Some(name.clone()), Some(u));
        Ok(())
    }

    /// `atom_style peri`, the only style imported.
    fn atom_style(&mut self, w: &[String]) -> Step {
        match w.get(1).map(String::as_str) {
            Some("peri") if w.len() == 2 => {
                self.atom_style_peri = true;
                Ok(())
            }
            _ => Err("only atom_style peri is imported".into()),
        }
    }

    /// `pair_style peri/pmb`; the state-based styles are refused by name.
    fn pair_style(&mut self, w: &[String]) -> Step {
        match (w.get(1).map(String::as_str), w.len()) {
            (Some("peri/pmb"), 2) => {
                self.pair_pmb = true;
                Ok(())
            }
            (Some(s @ ("peri/lps" | "peri/ves" | "peri/eps")), _) => Err(format!(
                "pair_style {s}: perinet is bond-based (PMB); {s} is state-based (LAMMPS src/PERI)"
            )
            .into()),
            _ => Err("only pair_style peri/pmb is imported".into()),
        }
    }

    /// `timestep DT`, positive, in the deck's time unit.
    fn timestep(&mut self, w: &[String]) -> Step {
        let dt = value(w, 1, "the time step")?;
        if dt <= 0.0 {
            return invalid(format!(
                "the time step {} {} must be positive",
                show(dt),
                self.unit_name(1)
            ));
        }
        self.dt = Some(dt);
        Ok(())
    }

    /// The name of the deck's unit `k` for a message (0 length, 1 time,
    /// 2 density, 3 micromodulus; `nano`'s before a `units`).
    pub(super) fn unit_name(&self, k: usize) -> &'static str {
        let u = self.unit_system.unwrap_or(LammpsUnits::Nano);
        super::map::units::unit_names(u)[k]
    }

    /// Commands that change nothing perinet models: noted.
    fn harmless(&mut self, w: &[String]) -> Step {
        let why = match w[0].as_str() {
            "atom_modify" | "comm_modify" | "newton" | "processors" => {
                "a LAMMPS setting of no effect on the physics perinet runs"
            }
            "neighbor" => "perinet's neighbour lists are exact (no skin)",
            "thermo_style" | "thermo_modify" | "echo" | "log" | "print" => "output formatting",
            _ => return Err("not in the imported subset of LAMMPS commands".into()),
        };
        self.notes.push(format!("`{}` ignored: {why}", w.join(" ")));
        Ok(())
    }

    /// After the run: only output commands.
    fn after_run(&mut self, w: &[String]) -> Step {
        match w[0].as_str() {
            "print" | "echo" | "log" => Ok(()),
            _ => Err("after the run (perinet imports one run)".into()),
        }
    }
}
