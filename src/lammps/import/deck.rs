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

use super::expr;
use super::parse::{substitute, Command};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// A LAMMPS region (inside, including its surface).
#[derive(Clone, Debug, PartialEq)]
pub enum Region {
    /// `region ID block xlo xhi ylo yhi zlo zhi` (box units).
    Block {
        /// Lower corner, nm.
        lo: [f64; 3],
        /// Upper corner, nm.
        hi: [f64; 3],
    },
    /// `region ID cylinder dim c1 c2 radius lo hi`.
    Cylinder(CylinderRegion),
    /// `region ID sphere x y z radius`.
    Sphere {
        /// Centre, nm.
        centre: [f64; 3],
        /// Radius, nm.
        radius: f64,
    },
}

/// A LAMMPS cylinder region.
#[derive(Clone, Debug, PartialEq)]
pub struct CylinderRegion {
    /// Axis (0, 1, 2).
    pub axis: usize,
    /// The two other coordinates of the axis, nm, in axis order.
    pub centre: [f64; 2],
    /// Radius, nm.
    pub radius: f64,
    /// Extent along the axis, nm.
    pub lo: f64,
    /// Extent along the axis, nm.
    pub hi: f64,
}

impl Region {
    /// LAMMPS's `inside` (region_block.cpp, region_cylinder.cpp,
    /// region_sphere.cpp): on the surface counts as inside.
    pub fn inside(&self, x: [f64; 3]) -> bool {
        match self {
            Region::Block { lo, hi } => (0..3).all(|k| x[k] >= lo[k] && x[k] <= hi[k]),
            Region::Cylinder(c) => {
                let (a, b) = other_axes(c.axis);
                let (d1, d2) = (x[a] - c.centre[0], x[b] - c.centre[1]);
                (d1 * d1 + d2 * d2).sqrt() <= c.radius && x[c.axis] >= c.lo && x[c.axis] <= c.hi
            }
            Region::Sphere { centre, radius } => {
                let d: Vec<f64> = (0..3).map(|k| x[k] - centre[k]).collect();
                (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt() <= *radius
            }
        }
    }

    /// Its bounding box (lo, hi), nm (infinite where the region is).
    pub fn bounds(&self) -> ([f64; 3], [f64; 3]) {
        match self {
            Region::Block { lo, hi } => (*lo, *hi),
            Region::Cylinder(c) => {
                let (a, b) = other_axes(c.axis);
                let (mut l, mut h) = ([0.0; 3], [0.0; 3]);
                (l[a], h[a]) = (c.centre[0] - c.radius, c.centre[0] + c.radius);
                (l[b], h[b]) = (c.centre[1] - c.radius, c.centre[1] + c.radius);
                (l[c.axis], h[c.axis]) = (c.lo, c.hi);
                (l, h)
            }
            Region::Sphere { centre, radius } => (
                [centre[0] - radius, centre[1] - radius, centre[2] - radius],
                [centre[0] + radius, centre[1] + radius, centre[2] + radius],
            ),
        }
    }
}

/// The two axes other than `axis`, in order (LAMMPS's c1, c2).
pub fn other_axes(axis: usize) -> (usize, usize) {
    match axis {
        0 => (1, 2),
        1 => (0, 2),
        _ => (0, 1),
    }
}

/// One atom as the deck leaves it before the run.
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
    /// `units`.
    pub units: Option<String>,
    /// Whether `atom_style peri` was given.
    pub atom_style_peri: bool,
    /// The lattice spacing (xlattice; LAMMPS's default lattice is `none 1`).
    pub lattice: f64,
    /// Whether the lattice is `sc` (create_atoms box/region needs one).
    pub lattice_sc: bool,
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
/// within the 2 GiB a run reads ([`crate::input::MAX_LAMMPS_BYTES`]). A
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

/// `[xlo, xhi] x [ylo, yhi] x [zlo, zhi] nm` for a message.
fn extent(lo: [f64; 3], hi: [f64; 3]) -> String {
    let r: Vec<String> = (0..3)
        .map(|k| format!("[{}, {}]", show(lo[k]), show(hi[k])))
        .collect();
    format!("{} nm", r.join(" x "))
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
/// refused.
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
    Ok(scale)
}

impl Deck {
    /// One command before the run.
    fn command(&mut self, w: &[String], line: usize) -> Step {
        match w[0].as_str() {
            "units" => {
                self.units = Some(w.get(1).cloned().unwrap_or_default());
                Ok(())
            }
            "dimension" => match w.get(1).map(String::as_str) {
                Some("3") => Ok(()),
                _ => Err("perinet is 3-D".into()),
            },
            "boundary" => self.boundary(w),
            "atom_style" => match w.get(1).map(String::as_str) {
                Some("peri") if w.len() == 2 => {
                    self.atom_style_peri = true;
                    Ok(())
                }
                _ => Err("only atom_style peri is imported".into()),
            },
            "lattice" => self.lattice_cmd(w),
            "region" => self.region(w),
            "create_box" => self.create_box(w),
            "create_atoms" => self.create_atoms(w),
            "read_data" => self.read_data(w),
            "pair_style" => match (w.get(1).map(String::as_str), w.len()) {
                (Some("peri/pmb"), 2) => {
                    self.pair_pmb = true;
                    Ok(())
                }
                _ => Err("only pair_style peri/pmb is imported".into()),
            },
            "pair_coeff" => self.pair_coeff(w, line),
            "set" => self.set(w),
            "group" => self.group(w),
            "velocity" => self.velocity(w),
            "fix" => self.fix(w, line),
            "variable" => self.variable(w),
            "timestep" => {
                let dt = value(w, 1, "the time step")?;
                if dt <= 0.0 {
                    return invalid(format!("the time step {} ns must be positive", show(dt)));
                }
                self.dt = Some(dt);
                Ok(())
            }
            "thermo" => {
                self.thermo = Some(int(w, 1, "the thermo interval")?);
                Ok(())
            }
            "dump" => self.dump(w),
            "neigh_modify" => self.neigh_modify(w),
            "run" => self.run_cmd(w, line),
            _ => self.harmless(w),
        }
    }

    /// Commands that change nothing perinet models: noted.
    fn harmless(&mut self, w: &[String]) -> Step {
        let why = match w[0].as_str() {
            "atom_modify" | "comm_modify" | "neighbor" | "newton" | "processors" => {
                "a LAMMPS setting of no effect on the physics perinet runs"
            }
            "compute" => "a compute (perinet's outputs give damage and energies)",
            "thermo_style" | "thermo_modify" | "dump_modify" | "echo" | "log" | "print" => {
                "output formatting"
            }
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

    fn boundary(&mut self, w: &[String]) -> Step {
        if w.len() != 4 {
            return Err("expected three boundary styles".into());
        }
        for b in &w[1..] {
            if !matches!(b.as_str(), "f" | "s" | "m") && !b.chars().all(|c| "fsm".contains(c)) {
                return Err(format!(
                    "boundary `{b}`: perinet has no periodic boundaries (f, s and m are imported)"
                )
                .into());
            }
        }
        Ok(())
    }

    fn lattice_cmd(&mut self, w: &[String]) -> Step {
        if w.len() != 3 {
            return Err("only `lattice none|sc SPACING` without keywords is imported".into());
        }
        let a = value(w, 2, "the lattice spacing")?;
        if a <= 0.0 {
            return invalid(format!(
                "the lattice spacing {} nm must be positive",
                show(a)
            ));
        }
        match w[1].as_str() {
            "none" => self.lattice_sc = false,
            "sc" => self.lattice_sc = true,
            s => return Err(format!("lattice {s}: only none and sc are imported").into()),
        }
        self.lattice = a;
        Ok(())
    }

    /// A region bound: a number (scaled), INF/-INF, or EDGE (the box's).
    fn bound(
        &self,
        w: &[String],
        k: usize,
        axis: usize,
        hi: bool,
        scale: f64,
    ) -> std::result::Result<f64, String> {
        match w.get(k).map(String::as_str) {
            // region_block.cpp: INF (or ±INF) is −BIG as a lower bound,
            // +BIG as an upper one.
            Some("INF" | "+INF" | "-INF") => Ok(if hi { f64::INFINITY } else { f64::NEG_INFINITY }),
            Some("EDGE") => {
                let (lo, up) = self.sim_box.ok_or("EDGE before the box exists")?;
                Ok(if hi { up[axis] } else { lo[axis] })
            }
            _ => Ok(num(w, k, "a region bound")? * scale),
        }
    }

    fn region(&mut self, w: &[String]) -> Step {
        let id = w.get(1).ok_or("the region id is missing")?.clone();
        let style = w.get(2).map(String::as_str).unwrap_or("");
        let nargs = match style {
            "block" => 6,
            "cylinder" => 6,
            "sphere" => 4,
            s => {
                return Err(
                    format!("region style `{s}`: block, cylinder and sphere are imported").into(),
                )
            }
        };
        if w.len() < 3 + nargs {
            return Err(format!("region {style} needs {nargs} values").into());
        }
        let scale = units_scale(self, &w[3 + nargs..], &["side"])?;
        if w[3 + nargs..]
            .windows(2)
            .any(|p| p[0] == "side" && p[1] == "out")
        {
            return Err("`side out` regions are not imported".into());
        }
        let r = match style {
            "block" => {
                let mut lo = [0.0; 3];
                let mut hi = [0.0; 3];
                for k in 0..3 {
                    lo[k] = self.bound(w, 3 + 2 * k, k, false, scale)?;
                    hi[k] = self.bound(w, 4 + 2 * k, k, true, scale)?;
                    if lo[k] > hi[k] {
                        let ax = ["x", "y", "z"][k];
                        return invalid(format!(
                            "{ax}lo = {} nm is above {ax}hi = {} nm (LAMMPS refuses it too)",
                            show(lo[k]),
                            show(hi[k])
                        ));
                    }
                }
                Region::Block { lo, hi }
            }
            "cylinder" => {
                let axis = axis_of(&w[3])?;
                Region::Cylinder(CylinderRegion {
                    axis,
                    centre: [num(w, 4, "c1")? * scale, num(w, 5, "c2")? * scale],
                    radius: num(w, 6, "the radius")? * scale,
                    lo: self.bound(w, 7, axis, false, scale)?,
                    hi: self.bound(w, 8, axis, true, scale)?,
                })
            }
            _ => Region::Sphere {
                centre: [
                    num(w, 3, "x")? * scale,
                    num(w, 4, "y")? * scale,
                    num(w, 5, "z")? * scale,
                ],
                radius: num(w, 6, "the radius")? * scale,
            },
        };
        match &r {
            Region::Cylinder(c) if !(c.radius > 0.0 && c.lo <= c.hi && c.radius.is_finite()) => {
                return invalid(format!(
                    "radius {} nm must be positive and finite and lo = {} nm at most hi = {} nm (LAMMPS refuses it too)",
                    show(c.radius),
                    show(c.lo),
                    show(c.hi)
                ))
            }
            Region::Sphere { radius, centre }
                if !(*radius >= 0.0 && radius.is_finite() && centre.iter().all(|x| x.is_finite())) =>
            {
                return invalid(format!(
                    "radius {} nm must be zero or positive and finite, the centre finite (LAMMPS refuses it too)",
                    show(*radius)
                ))
            }
            _ => {}
        }
        self.regions.insert(id, r);
        Ok(())
    }

    fn create_box(&mut self, w: &[String]) -> Step {
        if w.len() != 3 {
            return Err("only `create_box N REGION` is imported".into());
        }
        let n = int(w, 1, "the number of atom types").map_err(Refusal::Invalid)?;
        if n == 0 || n > MAX_ATOM_TYPES as u64 {
            return invalid(format!(
                "{n} atom types: the import takes 1 to {MAX_ATOM_TYPES}"
            ));
        }
        let n = n as usize;
        match self.regions.get(&w[2]) {
            Some(Region::Block { lo, hi }) if lo.iter().chain(hi).all(|v| v.is_finite()) => {
                self.sim_box = Some((*lo, *hi));
                self.ntypes = n;
                Ok(())
            }
            Some(_) => Err("the box region must be a finite block".into()),
            None => Err(format!("no region `{}`", w[2]).into()),
        }
    }

    /// Whether a point is inside the box as create_atoms inserts
    /// (non-periodic: lo ≤ x < hi, create_atoms.cpp).
    fn in_box(&self, x: [f64; 3]) -> bool {
        self.sim_box
            .is_some_and(|(lo, hi)| (0..3).all(|k| x[k] >= lo[k] && x[k] < hi[k]))
    }

    /// Adds an atom with the next id, or refuses above [`MAX_ATOMS`].
    fn add_atom(&mut self, atom_type: usize, pos: [f64; 3]) -> Step {
        if self.atoms.len() as u64 >= MAX_ATOMS {
            return invalid(format!("more than {MAX_ATOMS} atoms, the import's limit"));
        }
        self.max_id += 1;
        let id = self.max_id;
        self.atoms.push(Atom {
            id,
            atom_type,
            pos,
            volume: 1.0,
            density: 1.0,
            vel: [0.0; 3],
            molecule: None,
        });
        Ok(())
    }

    /// Counts `n` atom visits against [`MAX_WORK`], refusing above it.
    fn spend(&mut self, n: u64) -> Step {
        let total = self.work.saturating_add(n);
        if total > MAX_WORK {
            return invalid(format!(
                "{n} atom visits, {total} with the deck's earlier commands: above the import's limit of {MAX_WORK}"
            ));
        }
        self.work = total;
        Ok(())
    }

    /// [`Self::spend`] of one visit per atom.
    fn visit_all(&mut self) -> Step {
        self.spend(self.atoms.len() as u64)
    }

    fn create_atoms(&mut self, w: &[String]) -> Step {
        let t = int(w, 1, "the atom type")? as usize;
        if t == 0 || t > self.ntypes {
            return Err(format!("atom type {t} is not one of the box's 1..{}", self.ntypes).into());
        }
        match w.get(2).map(String::as_str) {
            Some("single") => {
                let scale = units_scale(self, w.get(6..).unwrap_or(&[]), &[])?;
                let x = [
                    num(w, 3, "x")? * scale,
                    num(w, 4, "y")? * scale,
                    num(w, 5, "z")? * scale,
                ];
                if !self.in_box(x) {
                    return Err(format!("{x:?} is outside the box").into());
                }
                self.add_atom(t, x)
            }
            Some(style @ ("box" | "region")) => {
                let (region, rest) = if style == "region" {
                    let id = w.get(3).ok_or("the region id is missing")?;
                    let r = self
                        .regions
                        .get(id)
                        .ok_or(format!("no region `{id}`"))?
                        .clone();
                    (Some(r), 4)
                } else {
                    (None, 3)
                };
                if w.len() > rest {
                    return Err("create_atoms keywords are not imported".into());
                }
                if !self.lattice_sc {
                    return Err(
                        "create_atoms box/region needs `lattice sc` (the only lattice imported)"
                            .into(),
                    );
                }
                self.fill_lattice(t, region.as_ref())
            }
            _ => Err("create_atoms single, box and region are imported".into()),
        }
    }

    /// The sc lattice points (i, j, k)·a inside the box and the region,
    /// k slowest and i fastest, as create_atoms.cpp loops.
    /// The lattice points tried are counted first (the box ∩ region's
    /// bounding box, three more per axis), and refused above
    /// [`MAX_ATOMS`], naming the count.
    fn fill_lattice(&mut self, t: usize, region: Option<&Region>) -> Step {
        let Some((blo, bhi)) = self.sim_box else {
            return invalid("create_atoms before the box exists (create_box or read_data)".into());
        };
        let a = self.lattice;
        let (mut lo, mut hi) = (blo, bhi);
        if let Some(r) = region {
            let (rl, rh) = r.bounds();
            for k in 0..3 {
                lo[k] = lo[k].max(rl[k]);
                hi[k] = hi[k].min(rh[k]);
            }
        }
        // NaN (an infinite index range) is refused with the rest.
        let span = |k: usize| {
            let s = (hi[k] / a).ceil() - (lo[k] / a).floor() + 3.0;
            if s < 0.0 {
                0.0
            } else {
                s
            }
        };
        let points = span(0) * span(1) * span(2);
        // Lattice indices are i64 and positions i·a exact: within ±2^53.
        let indexable = (0..3).all(|k| (lo[k] / a).abs() < 9.0e15 && (hi[k] / a).abs() < 9.0e15);
        if !indexable && points > 0.0 {
            return invalid(format!(
                "lattice indices beyond 9e15 (spacing {} nm over {})",
                show(a),
                extent(lo, hi)
            ));
        }
        if points.is_nan() || points > MAX_ATOMS as f64 {
            return invalid(format!(
                "about {points:.3e} lattice points to try (spacing {} nm over {}): above the import's limit of {MAX_ATOMS} atoms",
                show(a),
                extent(lo, hi)
            ));
        }
        if points == 0.0 {
            return Ok(());
        }
        self.spend(points as u64)?;
        let range = |k: usize| ((lo[k] / a).floor() as i64 - 1)..=((hi[k] / a).ceil() as i64 + 1);
        for k in range(2) {
            for j in range(1) {
                for i in range(0) {
                    let x = [i as f64 * a, j as f64 * a, k as f64 * a];
                    if self.in_box(x) && region.is_none_or(|r| r.inside(x)) {
                        self.add_atom(t, x)?;
                    }
                }
            }
        }
        Ok(())
    }

    fn read_data(&mut self, w: &[String]) -> Step {
        if self.sim_box.is_some() || !self.atoms.is_empty() {
            return Err("read_data after the box exists (add/merge) is not imported".into());
        }
        let file = w.get(1).ok_or("the data file is missing")?;
        let molecules = match &w[2..] {
            [] => false,
            [f, id, n, s] if f == "fix" && n == "NULL" && s == "Molecules" => {
                let known = self
                    .fixes
                    .iter()
                    .any(|x| &x.id == id && x.kind == FixKind::MoleculeIds);
                if !known {
                    return Err(format!("fix `{id}` is not a `property/atom mol` fix").into());
                }
                true
            }
            _ => {
                return Err(
                    "read_data keywords other than `fix ID NULL Molecules` are not imported".into(),
                )
            }
        };
        let path = self.dir.join(file);
        self.inputs.push(path.clone());
        let text =
            crate::input::read_text(&path, "a LAMMPS data file", crate::input::MAX_LAMMPS_BYTES)
                .map_err(|e| e.to_string())?;
        let atoms =
            crate::formats::lammps_data::parse_peri_data(&text, &path.display().to_string())
                .map_err(|e| e.to_string())?;
        let header = data_header(&text)?;
        if atoms.iter().any(|a| a.molecule.is_some()) && !molecules {
            return Err("the data file has a Molecules section but read_data does not read it (fix ID NULL Molecules)".into());
        }
        if header.0 == 0 || header.0 > MAX_ATOM_TYPES {
            return invalid(format!(
                "{}: {} atom types: the import takes 1 to {MAX_ATOM_TYPES}",
                path.display(),
                header.0
            ));
        }
        if atoms.len() as u64 > MAX_ATOMS {
            return invalid(format!(
                "{}: {} atoms: above the import's limit of {MAX_ATOMS}",
                path.display(),
                atoms.len()
            ));
        }
        self.spend(atoms.len() as u64)?;
        self.ntypes = header.0;
        self.sim_box = Some((header.1, header.2));
        self.max_id = atoms.iter().map(|a| a.id).max().unwrap_or(0);
        let vel = velocities(&text)?;
        for a in atoms {
            self.atoms.push(Atom {
                id: a.id,
                atom_type: a.atom_type,
                pos: [a.position.x, a.position.y, a.position.z],
                volume: a.volume,
                density: a.density,
                vel: vel.get(&a.id).copied().unwrap_or([0.0; 3]),
                molecule: a.molecule,
            });
        }
        Ok(())
    }

    fn pair_coeff(&mut self, w: &[String], line: usize) -> Step {
        if !self.pair_pmb {
            return Err("pair_coeff before pair_style peri/pmb".into());
        }
        if w.len() != 7 {
            return Err("peri/pmb takes `pair_coeff I J c delta s00 alpha`".into());
        }
        let pc = PairCoeff {
            c: value(w, 3, "c")?,
            delta: value(w, 4, "delta")?,
            s00: value(w, 5, "s00")?,
            alpha: value(w, 6, "alpha")?,
            line,
        };
        if !(pc.c > 0.0 && pc.delta > 0.0 && pc.s00 >= 0.0) {
            return invalid(format!(
                "c = {} pN/nm^6 and delta = {} nm must be positive, s00 = {} zero or positive",
                show(pc.c),
                show(pc.delta),
                show(pc.s00)
            ));
        }
        let (ilo, ihi) = type_range(&w[1], self.ntypes)?;
        let (jlo, jhi) = type_range(&w[2], self.ntypes)?;
        self.spend(((ihi - ilo + 1) * (jhi - jlo + 1)) as u64)?;
        let mut count = 0;
        for i in ilo..=ihi {
            for j in jlo.max(i)..=jhi {
                self.coeffs.insert((i, j), pc);
                count += 1;
            }
        }
        if count == 0 {
            return Err("sets no type pair".into());
        }
        Ok(())
    }

    /// The atoms a `set`/`velocity`-style selection names: (style, id).
    fn select(&self, style: &str, id: &str) -> std::result::Result<Vec<usize>, String> {
        match style {
            "group" => self.group_atoms(id),
            "type" => {
                let (lo, hi) = type_range(id, self.ntypes)?;
                Ok(self.indices(|a| (lo..=hi).contains(&a.atom_type)))
            }
            "atom" => self.of_ids(&[id.to_string()]),
            "region" => {
                let r = self.regions.get(id).ok_or(format!("no region `{id}`"))?;
                Ok(self.indices(|a| r.inside(a.pos)))
            }
            s => Err(format!(
                "set style `{s}`: atom, type, group and region are imported"
            )),
        }
    }

    /// The atoms of any of the types or type ranges `values`, in one pass.
    fn of_types(&self, values: &[String]) -> std::result::Result<Vec<usize>, String> {
        let mut wanted = vec![false; self.ntypes + 1];
        let mut marks = vec![0i64; self.ntypes + 2];
        for v in values {
            let (lo, hi) = type_range(v, self.ntypes)?;
            marks[lo] += 1;
            marks[hi + 1] -= 1;
        }
        let mut run = 0;
        for (t, w) in wanted.iter_mut().enumerate() {
            run += marks[t];
            *w = run > 0;
        }
        Ok(self.indices(|a| wanted.get(a.atom_type).copied().unwrap_or(false)))
    }

    /// The atoms whose id is any of the ids or ranges `values`: the ranges
    /// merged, each found by bisection (atoms are in ascending id order:
    /// a data file's are sorted, created atoms take the next id).
    fn of_ids(&self, values: &[String]) -> std::result::Result<Vec<usize>, String> {
        let mut ranges: Vec<(u64, u64)> = values
            .iter()
            .map(|v| id_range(v))
            .collect::<std::result::Result<_, _>>()?;
        ranges.sort_unstable();
        let mut out = Vec::new();
        let mut from = 0;
        for (lo, hi) in ranges {
            let a = from.max(self.atoms.partition_point(|x| x.id < lo));
            let b = self.atoms.partition_point(|x| x.id <= hi);
            if b > a {
                out.extend(a..b);
                from = b;
            }
        }
        Ok(out)
    }

    fn indices(&self, keep: impl Fn(&Atom) -> bool) -> Vec<usize> {
        (0..self.atoms.len())
            .filter(|&i| keep(&self.atoms[i]))
            .collect()
    }

    /// The atoms of a group (`all` is every atom).
    pub fn group_atoms(&self, name: &str) -> std::result::Result<Vec<usize>, String> {
        if name == "all" {
            return Ok((0..self.atoms.len()).collect());
        }
        self.groups
            .get(name)
            .cloned()
            .ok_or(format!("no group `{name}`"))
    }

    fn set(&mut self, w: &[String]) -> Step {
        if w.len() < 5 || !(w.len() - 3).is_multiple_of(2) {
            return Err("expected `set STYLE ID keyword value ...`".into());
        }
        self.visit_all()?;
        let sel = self.select(&w[1], &w[2])?;
        for kv in w[3..].chunks(2) {
            let v = value(kv, 1, &kv[0])?;
            if matches!(kv[0].as_str(), "volume" | "density") && v <= 0.0 {
                let unit = if kv[0] == "volume" { "nm^3" } else { "ag/nm^3" };
                return invalid(format!("{} {} {unit} must be positive", kv[0], show(v)));
            }
            self.spend(sel.len() as u64)?;
            for &i in &sel {
                match kv[0].as_str() {
                    "volume" => self.atoms[i].volume = v,
                    "density" => self.atoms[i].density = v,
                    k => {
                        return Err(
                            format!("set keyword `{k}`: volume and density are imported").into(),
                        )
                    }
                }
            }
        }
        Ok(())
    }

    fn group(&mut self, w: &[String]) -> Step {
        let name = w.get(1).ok_or("the group name is missing")?.clone();
        let style = w.get(2).map(String::as_str).unwrap_or("");
        self.visit_all()?;
        let mut sel: Vec<usize> = match style {
            "region" if w.len() == 4 => self.select("region", &w[3])?,
            "type" | "id" if w.len() > 3 => {
                self.spend(w.len() as u64)?;
                let values: Vec<String> = w[3..].iter().map(|v| v.replace(':', "*")).collect();
                if style == "type" {
                    self.of_types(&values)?
                } else {
                    self.of_ids(&values)?
                }
            }
            _ => {
                return Err(
                    "group STYLE: region, type and id (lists, ranges a:b) are imported".into(),
                )
            }
        };
        if let Some(old) = self.groups.get(&name) {
            sel.extend(old);
        }
        sel.sort_unstable();
        sel.dedup();
        self.groups.insert(name, sel);
        Ok(())
    }

    fn velocity(&mut self, w: &[String]) -> Step {
        self.visit_all()?;
        let sel = self.group_atoms(w.get(1).ok_or("the group is missing")?)?;
        match w.get(2).map(String::as_str) {
            Some("set") => {
                let scale = units_scale(self, w.get(6..).unwrap_or(&[]), &["sum"])?;
                if w.get(6..)
                    .unwrap_or(&[])
                    .windows(2)
                    .any(|p| p[0] == "sum" && p[1] == "yes")
                {
                    return Err("`sum yes` is not imported".into());
                }
                for k in 0..3 {
                    if w.get(3 + k).map(String::as_str) == Some("NULL") {
                        continue;
                    }
                    let v = num(w, 3 + k, "a velocity")? * scale;
                    for &i in &sel {
                        self.atoms[i].vel[k] = v;
                    }
                }
                Ok(())
            }
            Some("ramp") => self.ramp(w, &sel),
            _ => Err(
                "velocity set and ramp are imported (create draws LAMMPS's random numbers)".into(),
            ),
        }
    }

    /// `velocity G ramp vdim vlo vhi dim clo chi`: v = vlo + f (vhi − vlo),
    /// f = (x − clo)/(chi − clo) clamped to [0, 1] (velocity.cpp ramp).
    fn ramp(&mut self, w: &[String], sel: &[usize]) -> Step {
        if w.len() < 9 {
            return Err("expected `velocity G ramp vdim vlo vhi dim clo chi`".into());
        }
        let scale = units_scale(self, &w[9..], &["sum"])?;
        let vdim = match w[3].as_str() {
            "vx" => 0,
            "vy" => 1,
            "vz" => 2,
            s => return Err(format!("`{s}` is not vx, vy or vz").into()),
        };
        let (vlo, vhi) = (num(w, 4, "vlo")? * scale, num(w, 5, "vhi")? * scale);
        let dim = axis_of(&w[6])?;
        let (clo, chi) = (num(w, 7, "clo")? * scale, num(w, 8, "chi")? * scale);
        for &i in sel {
            let f = ((self.atoms[i].pos[dim] - clo) / (chi - clo)).clamp(0.0, 1.0);
            self.atoms[i].vel[vdim] = vlo + f * (vhi - vlo);
        }
        self.notes
            .push(format!("velocity ramp on {} atoms", sel.len()));
        Ok(())
    }

    fn fix(&mut self, w: &[String], line: usize) -> Step {
        if w.len() < 4 {
            return Err("expected `fix ID GROUP style ...`".into());
        }
        self.visit_all()?;
        self.group_atoms(&w[2])?;
        let kind = match w[3].as_str() {
            "nve" if w.len() == 4 && w[2] == "all" => FixKind::Nve,
            "nve" => return Err("fix nve on a group other than all is not imported".into()),
            "setforce" => {
                let zero = w.len() == 7 && w[4..7].iter().all(|v| v.parse::<f64>() == Ok(0.0));
                if !zero {
                    return Err("only `setforce 0 0 0` is imported (a held group)".into());
                }
                FixKind::SetForce
            }
            "indent" => FixKind::Indent(self.indent(w)?),
            "property/atom" if w[2] == "all" && w.get(4).map(String::as_str) == Some("mol") => {
                FixKind::MoleculeIds
            }
            s => return Err(format!("fix style `{s}` is not imported (nve, setforce 0 0 0, indent, property/atom mol are)").into()),
        };
        self.fixes.push(Fix {
            line,
            id: w[1].clone(),
            group: w[2].clone(),
            kind,
        });
        Ok(())
    }

    fn indent(&self, w: &[String]) -> std::result::Result<IndentFix, String> {
        let k = num(w, 4, "K")?;
        let style = w.get(5).ok_or("the indenter style is missing")?.clone();
        let n = match style.as_str() {
            "sphere" | "cylinder" => 4,
            "plane" => 3,
            s => {
                return Err(format!(
                    "indenter `{s}`: sphere, cylinder and plane are imported"
                ))
            }
        };
        let args: Vec<String> = w.get(6..6 + n).ok_or("too few indenter values")?.to_vec();
        let kw = &w[6 + n..];
        let scale = units_scale(self, kw, &["side"])?;
        let inside = kw.windows(2).any(|p| p[0] == "side" && p[1] == "in");
        Ok(IndentFix {
            k,
            style,
            args,
            inside,
            scale,
        })
    }

    fn variable(&mut self, w: &[String]) -> Step {
        let name = w.get(1).ok_or("the variable name is missing")?.clone();
        match w.get(2).map(String::as_str) {
            Some("equal") => {
                let f = w[3..].join(" ");
                let constant = expr::eval(&f, expr::At { step: 0.0, dt: 0.0 }, &self.equal_vars);
                if let Ok(v) = expr::eval(&f, expr::At { step: 1.0, dt: 1.0 }, &self.equal_vars) {
                    if constant == Ok(v) {
                        self.text_vars.insert(name.clone(), format!("{v}"));
                    }
                }
                self.equal_vars.insert(name, f);
                Ok(())
            }
            Some("index") | Some("string") if w.len() >= 4 => {
                self.text_vars.entry(name).or_insert_with(|| w[3].clone());
                Ok(())
            }
            Some("atom") => {
                self.notes.push(format!(
                    "atom-style variable `{name}` ignored (used by computes only)"
                ));
                Ok(())
            }
            _ => {
                Err("variable styles equal, index, string (and atom, ignored) are imported".into())
            }
        }
    }

    fn dump(&mut self, w: &[String]) -> Step {
        let n = int(w, 4, "the dump interval")?;
        if self.dump_every.is_none() {
            self.dump_every = Some(n);
        } else {
            self.notes.push(format!(
                "dump `{}`: only the first dump sets perinet's dump_every",
                w[1]
            ));
        }
        Ok(())
    }

    fn neigh_modify(&mut self, w: &[String]) -> Step {
        let mut k = 1;
        while k < w.len() {
            match (w[k].as_str(), w.get(k + 1).map(String::as_str), w.get(k + 2).map(String::as_str)) {
                ("exclude", Some("none"), _) => {
                    (self.exclude_inter, self.exclude_intra) = (false, false);
                    k += 2;
                }
                ("exclude", Some("molecule/inter"), Some("all")) => {
                    self.exclude_inter = true;
                    k += 3;
                }
                ("exclude", Some("molecule/intra"), Some("all")) => {
                    self.exclude_intra = true;
                    k += 3;
                }
                ("exclude", _, _) => return Err("neigh_modify exclude: none, molecule/inter all and molecule/intra all are imported".into()),
                ("every" | "delay" | "check" | "one" | "page" | "binsize", Some(_), _) => k += 2,
                (o, _, _) => return Err(format!("neigh_modify `{o}` is not imported").into()),
            }
        }
        Ok(())
    }

    fn run_cmd(&mut self, w: &[String], line: usize) -> Step {
        if w.len() != 2 {
            return Err("run keywords are not imported".into());
        }
        let n = int(w, 1, "the number of steps").map_err(Refusal::Invalid)?;
        if n > i64::MAX as u64 {
            return invalid(format!(
                "{n} steps: LAMMPS runs at most {} (a 64-bit signed step)",
                i64::MAX
            ));
        }
        if self.bonds_within_molecules.is_none() {
            self.bonds_within_molecules = Some(self.exclude_inter);
        }
        if n > 0 {
            self.run = Some((n, line));
        }
        Ok(())
    }
}

/// `N`, `N*M`, `*`, `N*`, `*M` over 1..=n (LAMMPS's bounds()).
fn type_range(s: &str, n: usize) -> std::result::Result<(usize, usize), String> {
    let bad = || format!("`{s}` is not a type or type range of 1..{n}");
    let p = |t: &str, d: usize| {
        if t.is_empty() {
            Ok(d)
        } else {
            t.parse::<usize>().map_err(|_| bad())
        }
    };
    let (lo, hi) = match s.split_once('*') {
        Some((a, b)) => (p(a, 1)?, p(b, n)?),
        None => {
            let v = p(s, 0)?;
            (v, v)
        }
    };
    if lo == 0 || hi > n || lo > hi {
        return Err(bad());
    }
    Ok((lo, hi))
}

/// An atom id or range `a*b` (group id's `a:b` is passed as `a*b`).
fn id_range(s: &str) -> std::result::Result<(u64, u64), String> {
    let bad = || format!("`{s}` is not an atom id or range");
    match s.split_once('*') {
        Some((a, b)) => Ok((a.parse().map_err(|_| bad())?, b.parse().map_err(|_| bad())?)),
        None => {
            let v = s.parse().map_err(|_| bad())?;
            Ok((v, v))
        }
    }
}

/// The header of a data file: (atom types, box lo, box hi).
fn data_header(text: &str) -> std::result::Result<(usize, [f64; 3], [f64; 3]), String> {
    let (mut types, mut lo, mut hi) = (None, [0.0; 3], [0.0; 3]);
    for l in text.lines().skip(1) {
        let l = l.split('#').next().unwrap_or("").trim();
        let w: Vec<&str> = l.split_whitespace().collect();
        if l == "Atoms" || l == "Molecules" || l == "Velocities" {
            break;
        }
        match w.as_slice() {
            [n, "atom", "types"] => types = n.parse().ok(),
            [a, b, lo_name, _] if lo_name.len() == 3 && lo_name.ends_with("lo") => {
                let k = axis_of(&lo_name[..1])?;
                lo[k] = a.parse().map_err(|_| format!("box bound `{a}`"))?;
                hi[k] = b.parse().map_err(|_| format!("box bound `{b}`"))?;
            }
            _ => {}
        }
    }
    Ok((
        types.ok_or("the data file has no `N atom types` line")?,
        lo,
        hi,
    ))
}

/// The `Velocities` section of a data file (`id vx vy vz`), by atom id.
fn velocities(text: &str) -> std::result::Result<BTreeMap<u64, [f64; 3]>, String> {
    let mut out = BTreeMap::new();
    let mut inside = false;
    for (k, l) in text.lines().enumerate().skip(1) {
        let l = l.split('#').next().unwrap_or("").trim();
        if l.is_empty() {
            continue;
        }
        if l.chars().next().is_some_and(|c| c.is_ascii_uppercase()) {
            inside = l == "Velocities";
            continue;
        }
        if !inside {
            continue;
        }
        let w: Vec<&str> = l.split_whitespace().collect();
        let v: Option<Vec<f64>> = w.iter().skip(1).map(|x| x.parse().ok()).collect();
        match (w.first().and_then(|i| i.parse::<u64>().ok()), v) {
            (Some(id), Some(v)) if v.len() == 3 => {
                out.insert(id, [v[0], v[1], v[2]]);
            }
            _ => {
                return Err(format!(
                    "data file line {}: a Velocities row is `id vx vy vz`",
                    k + 1
                ))
            }
        }
    }
    Ok(out)
}
