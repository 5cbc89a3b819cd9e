//! `perinet export-lammps --bonds bpm`: the whole model for LAMMPS, every
//! perinet bond an explicit LAMMPS bond (`atom_style bond`, `bond_style
//! bpm/spring normalize yes smooth no`), so that crossovers (with the
//! short-crossover rule), CNT and interface bonds and per-material critical
//! stretch run in LAMMPS, on any number of MPI ranks.
//!
//! Over 600 lines because it is one exporter whose parts (bond and atom
//! types, data file, pair coefficients, deck) each write one section of
//! the same two files from the same type tables, and are read together
//! against the mapping below.
//!
//! Mapping (checked against LAMMPS 22 Jul 2025 by the `bpm_*` cases of
//! `perinet validate`):
//! - bonds: bpm/spring with γ = 0 and `smooth no` gives the force
//!   F = k (r − r0)/r0 along the bond, r0 stored from the data file's
//!   positions at the first run, and breaks a bond when |r − r0|/r0 >
//!   ecrit (LAMMPS bond_bpm_spring.cpp compute()). perinet's force on node
//!   i is V_i c ν V_j (r − r0)/L (src/physics/forces/bond.rs; the entry's
//!   coef = c ν V_j, inv_len = 1/L), so k = V_i coef r0/L (k = V_i coef
//!   when L = r0) and ecrit = s0 L/r0, which makes |r − r0|/r0 > ecrit the
//!   test |s| > s0 of perinet's `run.break_rule = "bpm"`. One bond type per
//!   distinct (k, ecrit): a few for fiber, CNT and solid bonds, one per
//!   crossover (L = d differs from r0 on each).
//! - masses: per atom, ρ V (`fix property/atom rmass d_vol`, read from
//!   the data file's `Volumes` section; fix nve divides by rmass); d_vol
//!   also makes the dump's forces densities, f/V, as perinet dumps them.
//! - atom types: one per class of node (group, material, volume, body
//!   micromodulus and horizon), the inputs of the pair terms.
//! - fiber contact: `pair_style harmonic/cut`, E = k (d − r)² with
//!   k = 7.5 c_ij V_i V_j/δ_ij and d = `contact.range_nm` (src/physics/forces/
//!   contact.rs: force 15 c_ij V_i V_j (d − r)/δ_ij), between every pair
//!   not joined by an intact bond, in one body or not, as perinet's.
//! - capped van der Waals: `pair_style table` of perinet's own lj()
//!   (`lammps::export::table`, not divided by a volume: forces here
//!   are forces).
//! - bonded pairs: `special_bonds lj 0 1 1` (pair forces off between the
//!   atoms of a bond); BPM's fix update/special/bonds switches them on
//!   from the evaluation after the bond breaks, which is the order of
//!   `run.break_rule = "bpm"` (pair terms before bonds), with no
//!   separation history (a broken pair feels the plain potentials).
//! - `newton on off` (bpm with breaking needs newton bond off),
//!   `comm_modify vel yes` and a ghost cutoff covering the longest bond
//!   before it breaks, so that the deck runs under MPI.
//! - boundaries as the peri export (`lammps::export::deck`);
//!   body forces `fix addforce` with the force V f per atom.

use super::data::box_lines;
use super::deck::{constraints, dump_interval, group_ids};
use super::features::{adaptive_dt, rule_name};
use super::table::{vdw_table_per, LjPair};
use crate::base::error::{Error, Result};
use crate::base::units::{to_nano, Quantity};
use crate::input::scene::{BreakRule, ContactForm, SameBody, Scene};
use crate::interop::lammps::replace::Output;
use crate::io::output::write_atomic;
use crate::model::Model;
use crate::physics::forces::{VdwForce, VdwParams};
use crate::sim::Simulation;
use std::collections::HashMap;
use std::fmt::Write as _;
use std::path::Path;

/// The start of the first line of every bpm deck.
pub const BPM_MARK: &str = "# perinet bpm export of scene";

/// The comment line of every bpm deck that states its units.
// The text is part of every committed deck (lammps_inputs/) and of the
// LAMMPS references run from them, so it is kept byte for byte; the unit
// conversions are in `src/base/units.rs`.
pub const BPM_UNITS_COMMENT: &str = "# units nano: nm, ns, ag (1e-21 kg); mass ag, force and bond k pN, contact k pN/nm, energy zJ, temp K (perinet's fg-based numbers x1000 where mass enters; src/units.rs); the dump's fx fy fz are force densities f/V in pN/nm^3, as perinet's dump";

/// The data file the deck reads.
pub const BPM_DATA: &str = "data.bpm";

/// The file of `bond_coeff` lines the deck includes.
pub const BPM_COEFFS: &str = "bonds.lammps";

/// Neighbour skin of the deck, nm.
const SKIN_NM: f64 = 0.3;

/// A bond type: bpm/spring's k (perinet units, nN) and ecrit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BondType {
    /// Stiffness k of F = k (r − r0)/r0, nN (the data file has it in pN).
    pub k: f64,
    /// Critical strain: the bond breaks when |r − r0|/r0 > ecrit.
    pub ecrit: f64,
}

/// A bpm export.
#[derive(Clone, Debug)]
pub struct BpmExport {
    /// The data file ([`BPM_DATA`]).
    pub data: String,
    /// The bond coefficients ([`BPM_COEFFS`]).
    pub coeffs: String,
    /// The input deck (`in.lammps`).
    pub deck: String,
    /// The capped van der Waals table (`vdw.table`), with van der Waals.
    pub table: Option<String>,
    /// The bond types, in type order (type = index + 1).
    pub bond_types: Vec<BondType>,
    /// Per bond (i < j, 0-based nodes), its type index into `bond_types`.
    pub bonds: Vec<(u32, u32, usize)>,
    /// The atom type of every node (1-based).
    pub atom_types: Vec<usize>,
    /// Features not expressed (empty unless skipped).
    pub warnings: Vec<String>,
}

impl BpmExport {
    /// Writes [`BPM_DATA`], [`BPM_COEFFS`], `in.lammps` and (with van der
    /// Waals) `vdw.table` into `dir` (which must exist), each whole or not
    /// at all.
    pub fn write(&self, dir: &Path) -> Result<()> {
        self.write_data(dir)?;
        write_atomic(&dir.join("in.lammps"), |w| {
            w.write_all(self.deck.as_bytes())
        })
    }

    /// Writes what the deck reads, the large files: [`BPM_DATA`],
    /// [`BPM_COEFFS`] and (with van der Waals) `vdw.table`.
    pub fn write_data(&self, dir: &Path) -> Result<()> {
        write_atomic(&dir.join(BPM_DATA), |w| w.write_all(self.data.as_bytes()))?;
        write_atomic(&dir.join(BPM_COEFFS), |w| {
            w.write_all(self.coeffs.as_bytes())
        })?;
        self.write_table(dir)
    }

    /// Writes `vdw.table` into `dir` when the export has one.
    pub fn write_table(&self, dir: &Path) -> Result<()> {
        super::write_table_file(dir, self.table.as_deref())
    }

    /// The files [`BpmExport::write`] writes into `dir`, with the marks of
    /// an earlier export's (for [`crate::interop::lammps::replace::check`]).
    pub fn outputs(&self, dir: &Path) -> Vec<Output> {
        let mut v = vec![
            Output {
                path: dir.join(BPM_DATA),
                marks: vec![BPM_DATA_MARK],
            },
            Output {
                path: dir.join(BPM_COEFFS),
                marks: vec![BPM_COEFFS_MARK],
            },
            Output {
                path: dir.join("in.lammps"),
                marks: vec![BPM_MARK, super::EXPORT_MARK],
            },
        ];
        v.extend(super::table_output(dir, self.table.is_some()));
        v
    }
}

/// The start of the first line of [`BPM_DATA`].
pub const BPM_DATA_MARK: &str =
    "LAMMPS data file (atom_style bond, bond_style bpm/spring) written by perinet";

/// The first line of [`BPM_COEFFS`].
pub const BPM_COEFFS_MARK: &str = "# bond_style bpm/spring coefficients:";

/// Every bond once (i < j) with its bpm/spring type: k = V_i coef r0/L
/// and ecrit = s0 L/r0 (exactly V_i coef and s0 when L = r0, so that the
/// bonds of a fiber share a type); an unbreakable bond (s0 = ∞) gets
/// ecrit 1e300, as LAMMPS reads no `inf`.
pub fn bond_types(m: &Model) -> (Vec<BondType>, Vec<(u32, u32, usize)>) {
    let mut types: Vec<BondType> = Vec::new();
    let mut index: HashMap<(u64, u64), usize> = HashMap::new();
    let mut bonds = Vec::new();
    for f in &m.bonds {
        for i in 0..m.len() {
            for b in f.row_range(i) {
                let j = f.partner(b);
                if (j as usize) <= i {
                    continue;
                }
                let p = f.params(b);
                let vi = m.nodes.volume[i];
                let t = if p.inv_len == 1.0 / p.r0 {
                    BondType {
                        k: vi * p.coef,
                        ecrit: p.s0.min(1e300),
                    }
                } else {
                    // L ≠ r0 (a short crossover): r0/L = r0·inv_len.
                    let ratio = p.r0 * p.inv_len;
                    BondType {
                        k: vi * p.coef * ratio,
                        ecrit: (p.s0 / ratio).min(1e300),
                    }
                };
                let key = (t.k.to_bits(), t.ecrit.to_bits());
                let ty = *index.entry(key).or_insert_with(|| {
                    types.push(t);
                    types.len() - 1
                });
                bonds.push((i as u32, j, ty));
            }
        }
    }
    (types, bonds)
}

/// One atom type per class of node: (group, material, volume, body
/// micromodulus, body horizon), the inputs of contact and van der Waals;
/// numbered from 1 in node order. Returns (type of every node, a node of
/// every type).
pub fn atom_types(m: &Model) -> (Vec<usize>, Vec<usize>) {
    let mut seen: HashMap<(u32, u32, u64, u64, u64), usize> = HashMap::new();
    let mut first = Vec::new();
    let types = (0..m.len())
        .map(|i| {
            let b = m.nodes.body[i] as usize;
            let key = (
                m.nodes.group[i],
                m.nodes.material[i],
                m.nodes.volume[i].to_bits(),
                m.body_micromodulus[b].to_bits(),
                m.body_horizon[b].to_bits(),
            );
            *seen.entry(key).or_insert_with(|| {
                first.push(i);
                first.len()
            })
        })
        .collect();
    (types, first)
}

/// What the bpm deck cannot express for this scene.
fn unsupported(scene: &Scene, sim: &Simulation) -> Vec<String> {
    let mut out = Vec::new();
    if scene.run.break_rule != BreakRule::Bpm {
        out.push(format!("run.break_rule = \"{}\": bpm/spring breaks a bond when |strain| > ecrit, in compression too, gone in that evaluation, with pair forces from the next (set run.break_rule = \"bpm\")", rule_name(scene.run.break_rule)));
    }
    adaptive_dt(sim, &mut out);
    let pp = crate::sim::pair_params(scene);
    if let Some(c) = &pp.contact {
        if c.form == ContactForm::Lammps {
            out.push("contact form \"lammps\" (its distance depends on each pair's reference distance; the bpm export writes the \"fiber\" form)".into());
        }
    }
    if let Some(v) = &pp.vdw {
        if v.same_body == SameBody::Exclude {
            let n = same_body_unbonded_within(sim.model(), vdw_cutoff(sim.model(), v));
            if n > 0 {
                out.push(format!("vdw.same_body = \"exclude\" with {n} unbonded node pairs of one body within the van der Waals cutoff (LAMMPS applies van der Waals to every unbonded pair: set vdw.same_body = \"include_unbonded\")"));
            }
        }
    }
    out
}

/// The largest van der Waals cutoff of any node pair, nm.
fn vdw_cutoff(m: &Model, v: &VdwParams) -> f64 {
    let term = VdwForce::new(v.clone(), m);
    let (_, first) = atom_types(m);
    let mut rc: f64 = 0.0;
    for &a in &first {
        for &b in &first {
            rc = rc.max(term.pair_params(a, b, m).2);
        }
    }
    rc
}

/// Node pairs of one body, within `cut` of each other in the reference
/// configuration, not joined by a bond.
fn same_body_unbonded_within(m: &Model, cut: f64) -> usize {
    let body = &m.nodes.body;
    let csr = crate::base::neighbors::within(&m.nodes.position, cut, |a, b| body[a] == body[b]);
    (0..m.len())
        .map(|i| {
            csr.row(i)
                .iter()
                .filter(|&&j| (j as usize) > i && m.bond_entry(i, j as usize).is_none())
                .count()
        })
        .sum()
}

/// The intact bonds' dump a deck writes with [`BpmOptions::dump_bonds`]:
/// a `dump local` of `compute property/local batom1 batom2` (LAMMPS lists
/// only the bonds of type > 0, so a broken bond drops out of it), at the
/// atom dump's interval; `perinet render` draws a LAMMPS run from it.
pub const BOND_DUMP: &str = "bonds.local";

/// The choices of a bpm export.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct BpmOptions {
    /// Export even what the deck cannot express (listed as warnings;
    /// `--skip-unsupported`).
    pub skip_unsupported: bool,
    /// Also dump the intact bonds ([`BOND_DUMP`]) with every atom frame.
    pub dump_bonds: bool,
}

/// Exports `sim` (built from `scene`) as a bpm deck. With
/// `skip_unsupported = false` any feature the deck cannot express is an
/// error listing all of them.
pub fn export_bpm(scene: &Scene, sim: &Simulation, skip_unsupported: bool) -> Result<BpmExport> {
    export_bpm_with(
        scene,
        sim,
        BpmOptions {
            skip_unsupported,
            ..BpmOptions::default()
        },
    )
}

/// [`export_bpm`] with every option.
pub fn export_bpm_with(scene: &Scene, sim: &Simulation, opt: BpmOptions) -> Result<BpmExport> {
    if scene.lammps.units != crate::base::units::LammpsUnits::Nano {
        return Err(Error::Unsupported(format!(
            "the bpm deck is written in LAMMPS units nano only, and the scene has [lammps] units = \"{}\" (export the peri/pmb deck, or set units = \"nano\")",
            scene.lammps.units
        )));
    }
    let unsupported = unsupported(scene, sim);
    if !unsupported.is_empty() && !opt.skip_unsupported {
        return Err(Error::Unsupported(format!(
            "the scene uses features the LAMMPS bpm deck cannot express:\n  - {}\n(pass --skip-unsupported to export anyway, without them)",
            unsupported.join("\n  - ")
        )));
    }
    let m = sim.model();
    let (bond_types, bonds) = bond_types(m);
    let (atom_types, first) = atom_types(m);
    let data = data_file(scene, sim, &bond_types, &bonds, &atom_types, first.len());
    let pairs = pair_section(scene, m, &first);
    let deck = deck(scene, sim, &bond_types, &bonds, &pairs, opt.dump_bonds);
    Ok(BpmExport {
        data,
        coeffs: coeff_file(&bond_types),
        deck,
        table: pairs.table,
        bond_types,
        bonds,
        atom_types,
        warnings: unsupported,
    })
}

/// The `bond_coeff` lines ([`BPM_COEFFS`]): per type k in pN, ecrit and
/// γ = 0. Not in the data file: bpm/spring must be defined before a data
/// file's `Bond Coeffs` and cannot be before the box exists.
fn coeff_file(types: &[BondType]) -> String {
    let mut d = format!("{BPM_COEFFS_MARK} type k (pN) ecrit gamma\n");
    for (t, b) in types.iter().enumerate() {
        let _ = writeln!(
            d,
            "bond_coeff {} {:e} {:e} 0.0",
            t + 1,
            to_nano(Quantity::Force, b.k),
            b.ecrit
        );
    }
    if types.is_empty() {
        let _ = writeln!(d, "bond_coeff 1 0.0 1e300 0.0");
    }
    d
}

/// The data file: box, `Atoms #
/// bond` (id, molecule = body + 1, type, position), `Velocities`, `Bonds`
/// and `Volumes` (id, rmass = ρV in ag, V in nm³) for `fix property/atom`.
fn data_file(
    scene: &Scene,
    sim: &Simulation,
    types: &[BondType],
    bonds: &[(u32, u32, usize)],
    atom_types: &[usize],
    ntypes: usize,
) -> String {
    let m = sim.model();
    let n = m.len();
    let mut d = String::with_capacity(n * 160 + bonds.len() * 32);
    let _ = writeln!(
        d,
        "{BPM_DATA_MARK} {} for scene {}\n",
        env!("CARGO_PKG_VERSION"),
        scene.name
    );
    let _ = writeln!(
        d,
        "{n} atoms\n{} bonds\n{ntypes} atom types\n{} bond types\n",
        bonds.len(),
        types.len().max(1)
    );
    d.push_str(&box_lines(m));
    // Per-type masses are required by atom_style bond; fix nve uses the
    // per-atom rmass of the Volumes section instead.
    let _ = writeln!(d, "\nMasses\n");
    for t in 1..=ntypes {
        let _ = writeln!(d, "{t} 1.0");
    }
    let _ = writeln!(d, "\nAtoms # bond\n");
    for (i, ty) in atom_types.iter().enumerate() {
        let p = m.nodes.position[i];
        let mol = m.nodes.body[i] + 1;
        let _ = writeln!(d, "{} {mol} {ty} {:e} {:e} {:e}", i + 1, p.x, p.y, p.z);
    }
    let _ = writeln!(d, "\nVelocities\n");
    for (i, v) in sim.state().vel.iter().enumerate() {
        let _ = writeln!(d, "{} {:e} {:e} {:e}", i + 1, v.x, v.y, v.z);
    }
    if !bonds.is_empty() {
        let _ = writeln!(d, "\nBonds\n");
        for (k, (i, j, t)) in bonds.iter().enumerate() {
            let _ = writeln!(d, "{} {} {} {}", k + 1, t + 1, i + 1, j + 1);
        }
    }
    let _ = writeln!(d, "\nVolumes\n");
    for i in 0..n {
        let vol = m.nodes.volume[i];
        let mass = to_nano(Quantity::Mass, m.nodes.density[i] * vol);
        let _ = writeln!(d, "{} {mass:e} {vol:e}", i + 1);
    }
    d
}

/// The deck's pair lines and table.
struct Pairs {
    /// `pair_style` and `pair_coeff` lines.
    lines: String,
    /// `vdw.table`, with van der Waals.
    table: Option<String>,
    /// The largest pair cutoff, nm.
    cutoff: f64,
}

/// harmonic/cut's `pair_coeff` arguments (type a, type b, "k rc") for the
/// fiber contact of every atom-type pair: src/physics/forces/contact.rs takes
/// c_ij and δ_ij as the bodies' means, and its energy 7.5 c_ij V_i V_j
/// (d − r)²/δ_ij is harmonic/cut's k (rc − r)² with rc = d.
fn contact_coeffs(
    range: f64,
    m: &Model,
    first: &[usize],
    type_pairs: &[(usize, usize)],
) -> Vec<(usize, usize, String)> {
    let cb = |n: usize| m.body_micromodulus[m.nodes.body[n] as usize];
    let hb = |n: usize| m.body_horizon[m.nodes.body[n] as usize];
    type_pairs
        .iter()
        .map(|&(a, b)| {
            let (i, j) = (first[a - 1], first[b - 1]);
            let (cij, dlt) = (0.5 * (cb(i) + cb(j)), 0.5 * (hb(i) + hb(j)));
            let k = if cij == 0.0 || dlt == 0.0 {
                0.0
            } else {
                7.5 * cij * m.nodes.volume[i] * m.nodes.volume[j] / dlt
            };
            // k is a force per length: mass to the first power (×1000).
            let k = to_nano(Quantity::Force, k);
            (a, b, format!("{k:e} {range:e}"))
        })
        .collect()
}

/// The capped van der Waals of every atom-type pair as `pair_style
/// table`: (points, the table file, `pair_coeff` arguments, the largest
/// cutoff).
fn lj_coeffs(
    v: &VdwParams,
    m: &Model,
    first: &[usize],
    type_pairs: &[(usize, usize)],
) -> (usize, String, Vec<(usize, usize, String)>, f64) {
    let term = VdwForce::new(v.clone(), m);
    let lj: Vec<LjPair> = type_pairs
        .iter()
        .map(|&(a, b)| {
            let (eps, sigma, rc) = term.pair_params(first[a - 1], first[b - 1], m);
            LjPair {
                a,
                b,
                eps,
                sigma,
                rc,
            }
        })
        .collect();
    let (points, file) = vdw_table_per(v, &lj, 1.0, "per node pair; units nano (zJ, pN)");
    let coeffs = lj
        .iter()
        .map(|p| {
            (
                p.a,
                p.b,
                format!("vdw.table VDW_{}_{} {:e}", p.a, p.b, p.rc),
            )
        })
        .collect();
    let cut = lj.iter().map(|p| p.rc).fold(0.0, f64::max);
    (points, file, coeffs, cut)
}

/// Contact (`harmonic/cut`) and van der Waals (`table`) per atom-type
/// pair, `hybrid/overlay` when both are on, `zero` when neither is.
fn pair_section(scene: &Scene, m: &Model, first: &[usize]) -> Pairs {
    let nt = first.len();
    let type_pairs: Vec<(usize, usize)> = (1..=nt)
        .flat_map(|a| (a..=nt).map(move |b| (a, b)))
        .collect();
    let mut cutoff: f64 = 0.0;
    let pp = crate::sim::pair_params(scene);
    let contact = match &pp.contact {
        Some(c) => {
            cutoff = c.range_nm;
            contact_coeffs(c.range_nm, m, first, &type_pairs)
        }
        None => Vec::new(),
    };
    let (mut table, mut lj, mut points) = (None, Vec::new(), 0);
    if let Some(v) = &pp.vdw {
        let (n, file, coeffs, cut) = lj_coeffs(v, m, first, &type_pairs);
        (points, table, lj) = (n, Some(file), coeffs);
        cutoff = cutoff.max(cut);
    }
    let mut lines = String::new();
    let style = match (contact.is_empty(), lj.is_empty()) {
        (true, true) => format!("zero {SKIN_NM:e}\npair_coeff * *"),
        (false, true) => "harmonic/cut".to_string(),
        (true, false) => format!("table linear {points}"),
        (false, false) => format!("hybrid/overlay harmonic/cut table linear {points}"),
    };
    let _ = writeln!(lines, "pair_style {style}");
    let hybrid = !contact.is_empty() && !lj.is_empty();
    for (k, (a, b, args)) in contact.iter().enumerate() {
        let sub = if hybrid { "harmonic/cut " } else { "" };
        let _ = writeln!(lines, "pair_coeff {a} {b} {sub}{args}");
        if let Some((a, b, args)) = lj.get(k).filter(|_| hybrid) {
            let _ = writeln!(lines, "pair_coeff {a} {b} table {args}");
        }
    }
    if contact.is_empty() {
        for (a, b, args) in &lj {
            let _ = writeln!(lines, "pair_coeff {a} {b} {args}");
        }
    }
    Pairs {
        lines,
        table,
        cutoff,
    }
}

/// Largest strain the ghost cutoff allows for (bonds that break later, or
/// never, can outgrow it: LAMMPS then stops with "Bond atoms missing").
const MAX_GHOST_STRAIN: f64 = 3.0;

/// The ghost cutoff: the longest a bond gets before it breaks, r0 (1 +
/// ecrit) (ecrit at most [`MAX_GHOST_STRAIN`]), or the pair cutoff, plus
/// twice the skin.
fn comm_cutoff(m: &Model, types: &[BondType], bonds: &[(u32, u32, usize)], pair_cut: f64) -> f64 {
    let mut longest: f64 = 0.0;
    for &(i, j, t) in bonds {
        let r0 = (m.nodes.position[j as usize] - m.nodes.position[i as usize]).norm();
        longest = longest.max(r0 * (1.0 + types[t].ecrit.min(MAX_GHOST_STRAIN)));
    }
    longest.max(pair_cut) + 2.0 * SKIN_NM
}

/// The input deck.
fn deck(
    scene: &Scene,
    sim: &Simulation,
    types: &[BondType],
    bonds: &[(u32, u32, usize)],
    pairs: &Pairs,
    dump_bonds: bool,
) -> String {
    let m = sim.model();
    let mut d = String::new();
    let _ = writeln!(
        d,
        "{BPM_MARK} `{}` ({} nodes, {} bonds); run: lmp -in in.lammps, or mpirun -np N lmp -in in.lammps",
        scene.name,
        m.len(),
        bonds.len()
    );
    let _ = writeln!(d, "{BPM_UNITS_COMMENT}");
    let _ = writeln!(
        d,
        "units nano\ndimension 3\nboundary m m m\natom_style bond\natom_modify map array\nnewton on off"
    );
    let _ = writeln!(d, "special_bonds lj 0 1 1 coul 1 1 1");
    let _ = writeln!(
        d,
        "comm_modify vel yes cutoff {:e}",
        comm_cutoff(m, types, bonds, pairs.cutoff)
    );
    let _ = writeln!(d, "fix prop all property/atom rmass d_vol");
    let _ = writeln!(d, "read_data {BPM_DATA} fix prop NULL Volumes");
    let _ = writeln!(d, "bond_style bpm/spring normalize yes smooth no");
    // Not echoed into the log: one line per bond type.
    let _ = writeln!(d, "echo none\ninclude {BPM_COEFFS}\necho log");
    d.push_str(&pairs.lines);
    let _ = writeln!(
        d,
        "neighbor {SKIN_NM:e} bin\nneigh_modify every 1 delay 0 check yes"
    );
    constraints(&mut d, sim, crate::base::units::LammpsUnits::Nano);
    for (k, bf) in sim.bcs().body_forces.iter().enumerate() {
        // A force density times each atom's volume: the force.
        group_ids(&mut d, &format!("bf{k}"), &bf.nodes);
        let b = bf.density.map(|x| to_nano(Quantity::ForceDensity, x));
        for (ax, v) in ["x", "y", "z"].iter().zip(b.iter()) {
            let _ = writeln!(d, "variable bf{k}{ax} atom {v:e}*d_vol");
        }
        let _ = writeln!(d, "fix push{k} bf{k} addforce v_bf{k}x v_bf{k}y v_bf{k}z");
    }
    output_section(&mut d, scene, sim, dump_bonds);
    d
}

/// Time step, integrator, thermo (with the intact bonds summed over atoms,
/// twice the intact bond count), the dump in perinet's columns and, with
/// `dump_bonds`, the intact bonds ([`BOND_DUMP`]) at the same interval.
fn output_section(d: &mut String, scene: &Scene, sim: &Simulation, dump_bonds: bool) {
    let _ = writeln!(d, "compute nbond all nbond/atom");
    let _ = writeln!(d, "compute nbsum all reduce sum c_nbond");
    for ax in ["x", "y", "z"] {
        let _ = writeln!(d, "variable fd{ax} atom f{ax}/d_vol");
    }
    let _ = writeln!(d, "timestep {:e}", sim.dt());
    let _ = writeln!(d, "fix nve all nve");
    let _ = writeln!(
        d,
        "thermo {}\nthermo_style custom step temp ke pe ebond c_nbsum\nthermo_modify norm no format float %.17g",
        scene.run.energy_every
    );
    let steps = crate::sim::schedule::total_steps(scene, sim.dt(), None).unwrap_or(0);
    let dump_every = dump_interval(scene, sim.dt(), steps);
    let _ = writeln!(
        d,
        "dump out all custom {dump_every} dump.lammpstrj id type x y z vx vy vz v_fdx v_fdy v_fdz c_nbond"
    );
    let _ = writeln!(
        d,
        "dump_modify out format float %.17g sort id colname v_fdx fx colname v_fdy fy colname v_fdz fz"
    );
    if dump_bonds {
        let _ = writeln!(
            d,
            "compute bonds all property/local batom1 batom2\ndump bonds all local {dump_every} {BOND_DUMP} index c_bonds[1] c_bonds[2]"
        );
    }
    let _ = writeln!(d, "run {steps}");
}
