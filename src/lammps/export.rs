//! `perinet export-lammps`: a LAMMPS data file (`atom_style peri`, molecule
//! ids per body) and an input deck (`units nano`) that run the physics of a
//! scene, for the features LAMMPS's PERI package can express. Anything it
//! cannot express is listed in an error, unless the caller forces the
//! export (the list then comes back as warnings).
//!
//! Units: the files are true LAMMPS `units nano` (nm, ns, ag = 1e-21 kg):
//! every number that carries mass — densities, the micromodulus c, ε/V,
//! the table's energy and force densities, `fix addforce` force densities
//! — is perinet's times 1000 ([`crate::units::to_nano`]); lengths, times
//! and velocities are the same. LAMMPS's thermo pe and ke are then in zJ
//! (sums of energy densities, zJ/nm³, as `rmass` holds the density) and
//! its temp in K.
//!
//! Mapping (checked against LAMMPS 22 Jul 2025 by `lammps_inputs/`):
//! - one atom type per material (type = material index + 1, as perinet's
//!   dump writes it); `pair_coeff I J c δ s0 0` with the bodies' c and δ;
//! - bonds: LAMMPS forms them once, between atoms within δ; with fibers the
//!   first `run 0` excludes pairs of different molecules, so bonds stay
//!   within a fiber; then `neigh_modify exclude molecule/intra all` keeps
//!   contact and Lennard-Jones between fibers only;
//! - partial volumes and LAMMPS's contact force both follow `lattice`: on
//!   with `lattice none <spacing>`, both off with `lattice none 1e-12`;
//! - shrink-wrapped boundaries with the data file's box as minimum
//!   (`boundary m m m`), so fragments that fly off are not lost;
//! - initial velocities: the `Velocities` section of the data file; fixed
//!   and velocity boundaries: `velocity G set` + `fix setforce 0 0 0`;
//!   body forces: `fix addforce` (a force density, as LAMMPS's peri
//!   forces are);
//! - van der Waals: `pair_style hybrid/overlay peri/pmb lj/cut`, ε divided
//!   by the node volume (LAMMPS adds the LJ force as a force density); a
//!   capped core (cap above [`LJ_CUT_MAX_CAP`]·σ, the default) as
//!   `pair_style table` written from perinet's own `lj()` into `vdw.table`.

use crate::error::{Error, Result};
use crate::model::BondKind;
use crate::network::BodyKind;
use crate::output::write_atomic;
use crate::scene::{BreakRule, ContactForm, SameBody, Scene};
use crate::sim::Simulation;
use crate::units::{to_nano, Quantity};
use std::fmt::Write as _;
use std::path::Path;

/// An exported case.
#[derive(Clone, Debug)]
pub struct Export {
    /// The data file (`data.peri`).
    pub data: String,
    /// The input deck (`in.lammps`), reading `data.peri`.
    pub deck: String,
    /// The tabulated van der Waals potential (`vdw.table`), when the scene's
    /// Lennard-Jones core is capped (see [`table_grid`]).
    pub table: Option<String>,
    /// Features not expressed (empty unless forced).
    pub warnings: Vec<String>,
}

impl Export {
    /// Writes `data.peri`, `in.lammps` and (when there is one) `vdw.table`
    /// into `dir` (which must exist), each whole or not at all.
    pub fn write(&self, dir: &Path) -> Result<()> {
        write_atomic(&dir.join("data.peri"), |w| {
            w.write_all(self.data.as_bytes())
        })?;
        write_atomic(&dir.join("in.lammps"), |w| {
            w.write_all(self.deck.as_bytes())
        })?;
        self.write_table(dir)
    }

    /// Writes `vdw.table` into `dir` when the export has one.
    pub fn write_table(&self, dir: &Path) -> Result<()> {
        match &self.table {
            Some(t) => write_atomic(&dir.join("vdw.table"), |w| w.write_all(t.as_bytes())),
            None => Ok(()),
        }
    }
}

/// Fewest points of the exported `pair_style table`, uniform in r²
/// (LAMMPS `RSQ`) up to the cutoff; LAMMPS's `linear` style interpolates
/// linearly in r² between them, and its internal grid (pair_table.cpp
/// compute_table: innersq + i·delta) is this one. See [`table_grid`].
pub const TABLE_POINTS_MIN: usize = 100_000;

/// Most points of the exported table.
pub const TABLE_POINTS_MAX: usize = 131_072;

/// r²_inner (nm²) of a table of `points` points up to `cutoff_nm` with
/// r_cap² exactly on a grid point: with n1 = points − 1 and k the grid
/// index of the cap, innersq + k(rc² − innersq)/n1 = r_cap² gives
/// innersq = (r_cap² n1 − k rc²)/(n1 − k), k = floor(n1 r_cap²/rc²).
/// None when that is not positive.
fn table_inner(points: usize, r_cap_nm: f64, cutoff_nm: f64) -> Option<f64> {
    let (c2, rc2) = (r_cap_nm * r_cap_nm, cutoff_nm * cutoff_nm);
    let n1 = (points - 1) as f64;
    let k = (n1 * c2 / rc2).floor();
    let inner = (c2 * n1 - k * rc2) / (n1 - k);
    (inner > 0.0 && c2 < rc2).then_some(inner)
}

/// The grid of the exported table for (r_cap, cutoff) pairs, nm: the
/// number of points (one for all tables: LAMMPS's `table linear N` is
/// global) and each table's r²_inner. The force's slope jumps at the cap,
/// so r_cap² is put exactly on a grid point (linear interpolation across
/// the kink erred by 1e-3 of the force on the membrane); of the point
/// counts in [TABLE_POINTS_MIN, TABLE_POINTS_MAX] the one with the
/// smallest largest r²_inner is taken, because LAMMPS stops with "Pair
/// distance < table inner cutoff" below √r²_inner: 2.4e-5 nm for the
/// membrane's σ = 0.891 nm (without contact in the deck, crossing fibers
/// pass within 0.0014 nm of each other in Test 1 with van der Waals).
pub fn table_grid(caps: &[(f64, f64)]) -> (usize, Vec<f64>) {
    let worst = |n: usize| -> Option<f64> {
        caps.iter()
            .map(|&(c, rc)| table_inner(n, c, rc))
            .try_fold(0.0f64, |w, x| Some(w.max(x?)))
    };
    let best = (TABLE_POINTS_MIN..=TABLE_POINTS_MAX)
        .filter_map(|n| Some((worst(n)?, n)))
        .min_by(|a, b| a.0.total_cmp(&b.0));
    match best {
        Some((_, n)) => (
            n,
            caps.iter()
                .map(|&(c, rc)| table_inner(n, c, rc).unwrap_or(0.0))
                .collect(),
        ),
        // Caps outside (0, cutoff): no kink inside the table.
        None => (
            TABLE_POINTS_MIN,
            caps.iter().map(|&(_, rc)| rc * rc * 1e-12).collect(),
        ),
    }
}

/// Caps up to this factor of σ export as plain `lj/cut`: below 0.5σ the
/// uncapped force is ~4e5 ε/σ, a range no pair of a stable run reaches.
/// Larger caps (the default 2^(1/6)) export as a table made by
/// [`crate::forces::vdw::lj`] itself.
pub const LJ_CUT_MAX_CAP: f64 = 0.5;

/// The start of the first line of every exported deck (how `perinet
/// validate --update-references` tells exported decks from hand-written
/// ones).
pub const EXPORT_MARK: &str = "# perinet export of scene";

/// The comment line of every exported deck that states its units.
pub const UNITS_COMMENT: &str = "# units nano: nm, ns, ag (1e-21 kg); density ag/nm^3, c pN/nm^6, force density pN/nm^3, energy zJ, temp K (perinet's fg-based numbers x1000 where mass enters; src/units.rs)";

/// The data file (`data.peri`): box, `Atoms # peri` (id, type, volume,
/// density in `units nano`, position), `Velocities` and, with fibers,
/// `Molecules` (one molecule per body, for the fibers' bond exclusions).
fn data_file(scene: &Scene, sim: &Simulation) -> String {
    let m = sim.model();
    let nmat = m.materials.len();
    let n = m.len();
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in &m.nodes.position {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let pad = m.body_horizon.iter().copied().fold(1.0, f64::max) * 4.0;
    let mut data = String::new();
    let _ = writeln!(
        data,
        "LAMMPS data file written by perinet {} for scene {}\n",
        env!("CARGO_PKG_VERSION"),
        scene.name
    );
    let _ = writeln!(data, "{n} atoms\n{nmat} atom types\n");
    for (k, ax) in ["x", "y", "z"].iter().enumerate() {
        let _ = writeln!(data, "{} {} {ax}lo {ax}hi", lo[k] - pad, hi[k] + pad);
    }
    let _ = writeln!(data, "\nAtoms # peri\n");
    for i in 0..n {
        let p = m.nodes.position[i];
        let _ = writeln!(
            data,
            "{} {} {:e} {:e} {:e} {:e} {:e}",
            i + 1,
            m.nodes.material[i] + 1,
            m.nodes.volume[i],
            to_nano(Quantity::Density, m.nodes.density[i]),
            p.x,
            p.y,
            p.z
        );
    }
    let _ = writeln!(data, "\nVelocities\n");
    for (i, v) in sim.state().vel.iter().enumerate() {
        let _ = writeln!(data, "{} {:e} {:e} {:e}", i + 1, v.x, v.y, v.z);
    }
    let fibers = m.bodies.iter().any(|b| b.kind == BodyKind::Fiber);
    if fibers {
        let _ = writeln!(data, "\nMolecules\n");
        for i in 0..n {
            let _ = writeln!(data, "{} {}", i + 1, m.nodes.body[i] + 1);
        }
    }
    data
}

/// Exports `sim` (built from `scene`) for LAMMPS. With `force = false` any
/// feature LAMMPS cannot express is an error listing all of them.
pub fn export(scene: &Scene, sim: &Simulation, force: bool) -> Result<Export> {
    let m = sim.model();
    let mut unsupported: Vec<String> = Vec::new();
    let nmat = m.materials.len();
    if scene.run.break_rule != BreakRule::Lammps {
        unsupported.push("run.break_rule = \"perinet\": LAMMPS keeps a breaking bond acting in its step (set break_rule = \"lammps\")".into());
    }
    if sim.adaptive {
        unsupported.push(format!(
            "the adaptive time step (run.adaptive_dt with pair terms): the deck runs the step-0 step {:e} ns fixed (give run.dt_ns)",
            sim.dt
        ));
    }
    // LAMMPS reads no `inf`: an unbreakable bond gets 1e300.
    let s0: Vec<f64> = m
        .materials
        .iter()
        .map(|x| x.critical_stretch.min(1e300))
        .collect();
    if s0.iter().any(|v| *v != s0[0]) {
        unsupported.push(format!("per-material critical stretch {s0:?}: LAMMPS ignores per-type-pair s00 (LAMMPS issue #984)"));
    }
    for f in &m.bonds {
        match f.kind {
            BondKind::Crossover => unsupported.push("crossover bonds between fibers (LAMMPS forms bonds within a molecule only here; use bonds.crossover = \"decoupled\")".into()),
            BondKind::Interface => unsupported.push("fiber–CNT / CNT–CNT interface bonds".into()),
            BondKind::Cnt => unsupported.push("CNT bonds (tube calibration)".into()),
            _ => {}
        }
    }
    // Per material: one c and one δ (pair_coeff is per type pair).
    // A fiber's bonds reach m nodes; LAMMPS bonds by distance, so its δ is
    // put half a spacing beyond the m-th node (ties at exactly mΔx would
    // otherwise be decided by rounding). Without partial volumes δ enters
    // nothing else in LAMMPS's PMB force.
    let horizon = |bi: usize| {
        let b = &m.bodies[bi];
        if b.kind == BodyKind::Fiber {
            let g = &m.groups[b.group as usize];
            (crate::model::bonds::chain_reach(scene.bonds.horizon_factor) as f64 + 0.5)
                * g.spacing_nm
        } else {
            m.body_horizon[bi]
        }
    };
    let mut c_mat = vec![None::<(f64, f64)>; nmat];
    for (bi, b) in m.bodies.iter().enumerate() {
        let mat = m.nodes.material[b.start] as usize;
        let cd = (m.body_micromodulus[bi], horizon(bi));
        if cd.0 == 0.0 {
            continue;
        }
        match c_mat[mat] {
            None => c_mat[mat] = Some(cd),
            Some(prev) if prev != cd => unsupported.push(format!(
                "material `{}` has bodies with different micromodulus or horizon ({prev:?} and {cd:?})",
                m.materials[mat].name
            )),
            _ => {}
        }
    }
    // Fibers: LAMMPS bonds all pairs within δ of a molecule; perinet bonds
    // index neighbours. They agree when no other pair of a fiber is within δ.
    for (bi, b) in m.bodies.iter().enumerate() {
        if b.kind != BodyKind::Fiber {
            continue;
        }
        let d = horizon(bi);
        let p = &m.nodes.position[b.range()];
        let own: usize = m
            .bonds
            .iter()
            .filter(|f| f.kind == BondKind::Fiber)
            .map(|f| b.range().map(|i| f.row_range(i).len()).sum::<usize>())
            .sum();
        let mut euclid = 0;
        for a in 0..p.len() {
            for c in 0..p.len() {
                if a != c && (p[a] - p[c]).norm() <= d {
                    euclid += 1;
                }
            }
        }
        if euclid != own {
            unsupported.push(format!("fiber {bi}: {euclid} node pairs within the horizon but {own} bond entries along it (a wavy fiber comes back within δ)"));
            break;
        }
    }
    let contact = scene.contact.as_ref().filter(|c| c.enabled);
    let pv = scene.bonds.partial_volume;
    let lc = match (pv, contact.map(|c| c.form)) {
        (true, Some(ContactForm::Lammps)) => {
            let sp: Vec<f64> = m
                .groups
                .iter()
                .map(|g| {
                    contact
                        .and_then(|c| c.lattice_constant_nm)
                        .unwrap_or(g.spacing_nm)
                })
                .collect();
            if sp.iter().any(|v| *v != sp[0]) {
                unsupported
                    .push("groups of different lattice constants (LAMMPS has one lattice)".into());
            }
            sp[0]
        }
        (false, None) => 1e-12,
        (true, None) => {
            unsupported.push("partial volumes without the LAMMPS contact force (LAMMPS ties both to the lattice constant)".into());
            m.groups[0].spacing_nm
        }
        (false, Some(ContactForm::Lammps)) => {
            unsupported.push(
                "the LAMMPS contact form without partial volumes (set bonds.partial_volume = true)"
                    .into(),
            );
            1e-12
        }
        (_, Some(ContactForm::Fiber)) => {
            unsupported.push(
                "contact form \"fiber\" (LAMMPS's built-in contact is the \"lammps\" form)".into(),
            );
            1e-12
        }
    };
    let vdw = scene.vdw.as_ref().filter(|v| v.enabled);
    if let Some(v) = vdw {
        let v0 = m.nodes.volume[0];
        if m.nodes.volume.iter().any(|x| *x != v0) {
            unsupported.push(
                "van der Waals with unequal node volumes (LAMMPS's ε/V needs one volume)".into(),
            );
        }
        if v.same_body == SameBody::IncludeUnbonded {
            unsupported.push("vdw.same_body = \"include_unbonded\"".into());
        }
        if m.bonds.iter().any(|f| f.kind == BondKind::Crossover) {
            unsupported.push("van der Waals exclusion of bonded pairs".into());
        }
    }
    if !unsupported.is_empty() && !force {
        return Err(Error::Output(format!(
            "the scene uses features LAMMPS cannot express:\n  - {}\n(pass --force to export anyway)",
            unsupported.join("\n  - ")
        )));
    }
    let data = data_file(scene, sim);
    let n = m.len();
    let fibers = m.bodies.iter().any(|b| b.kind == BodyKind::Fiber);
    // Deck.
    let mut d = String::new();
    let _ = writeln!(
        d,
        "{EXPORT_MARK} `{}` ({} nodes); run: lmp -in in.lammps",
        scene.name, n
    );
    let _ = writeln!(d, "{UNITS_COMMENT}");
    let _ = writeln!(
        d,
        "units nano\ndimension 3\nboundary m m m\natom_style peri\natom_modify map array"
    );
    let _ = writeln!(d, "lattice none {lc:e}");
    if fibers {
        let _ = writeln!(d, "fix mol all property/atom mol ghost yes");
        let _ = writeln!(d, "read_data data.peri fix mol NULL Molecules");
    } else {
        let _ = writeln!(d, "read_data data.peri");
    }
    let cut_max = m.body_horizon.iter().copied().fold(0.0, f64::max);
    // Per material pair present: the peri/pmb coefficients and, with van
    // der Waals, the pair's (ε, σ, rc).
    let lj_term = vdw.map(|v| crate::forces::VdwForce::new(v, m));
    let mut pairs = Vec::new();
    for a in 0..nmat {
        for b in a..nmat {
            let (c, dl) = c_mat[a].or(c_mat[b]).unwrap_or((0.0, cut_max));
            // c carries mass (force density per volume²); δ, s0 and α do not.
            let c = to_nano(Quantity::Micromodulus, c);
            let peri = format!("{c:e} {dl:e} {:e} 0.0", s0[0]);
            let ia = m.nodes.material.iter().position(|x| *x as usize == a);
            let ib = m.nodes.material.iter().position(|x| *x as usize == b);
            let lj = match (&lj_term, ia, ib) {
                (Some(t), Some(ia), Some(ib)) => Some(t.pair_params(ia, ib, m)),
                _ => None,
            };
            pairs.push((a + 1, b + 1, peri, lj));
        }
    }
    let vol = m.nodes.volume[0];
    let mut table = None;
    match vdw {
        None => {
            let _ = writeln!(d, "pair_style peri/pmb");
            for (a, b, peri, _) in &pairs {
                let _ = writeln!(d, "pair_coeff {a} {b} {peri}");
            }
        }
        Some(v) if v.cap_factor > LJ_CUT_MAX_CAP => {
            // The capped core as `pair_style table`: energies and forces
            // from perinet's own lj(), divided by the node volume like ε.
            let lj: Vec<(usize, usize, f64, f64, f64)> = pairs
                .iter()
                .filter_map(|(a, b, _, lj)| lj.map(|(e, s, rc)| (*a, *b, e, s, rc)))
                .collect();
            let caps: Vec<(f64, f64)> = lj.iter().map(|p| (v.cap_factor * p.3, p.4)).collect();
            let (points, inner) = table_grid(&caps);
            let _ = writeln!(
                d,
                "pair_style hybrid/overlay peri/pmb table linear {points}"
            );
            for (a, b, peri, lj) in &pairs {
                let _ = writeln!(d, "pair_coeff {a} {b} peri/pmb {peri}");
                if let Some((_, _, rc)) = lj {
                    let _ = writeln!(d, "pair_coeff {a} {b} table vdw.table VDW_{a}_{b} {rc:e}");
                }
            }
            let mut file = format!(
                "# perinet {}: capped Lennard-Jones 12-6 (src/forces/vdw.rs lj()), cap {} sigma, divided by the node volume; units nano (zJ/nm^3, pN/nm^3)\n",
                env!("CARGO_PKG_VERSION"),
                v.cap_factor
            );
            for (&(a, b, eps, sigma, rc), r2lo) in lj.iter().zip(inner) {
                let r2hi = rc * rc;
                let _ = writeln!(
                    file,
                    "\nVDW_{a}_{b}\nN {points} RSQ {:.17e} {rc:.17e}\n",
                    r2lo.sqrt()
                );
                for k in 0..points {
                    // RSQ spacing, as LAMMPS pair_table.cpp computes it.
                    let r2 = r2lo + (r2hi - r2lo) * k as f64 / (points - 1) as f64;
                    let r = r2.sqrt();
                    // lj() is zero at r ≥ rc; the last point takes the
                    // limit from inside (LAMMPS interpolates up to it and
                    // cuts at rsq < rc² itself).
                    let (u, f) = crate::forces::vdw::lj(
                        eps,
                        sigma,
                        rc,
                        v.cap_factor * sigma,
                        v.shift,
                        r.min(rc * (1.0 - 1e-15)),
                    );
                    let _ = writeln!(
                        file,
                        "{} {r:.17e} {:.17e} {:.17e}",
                        k + 1,
                        to_nano(Quantity::EnergyDensity, u / vol),
                        to_nano(Quantity::ForceDensity, f / vol)
                    );
                }
            }
            table = Some(file);
        }
        Some(v) => {
            let lj_cut = pairs
                .iter()
                .filter_map(|p| p.3.map(|x| x.2))
                .fold(0.0, f64::max);
            let _ = writeln!(d, "pair_style hybrid/overlay peri/pmb lj/cut {lj_cut:e}");
            for (a, b, peri, lj) in &pairs {
                let _ = writeln!(d, "pair_coeff {a} {b} peri/pmb {peri}");
                if let Some((eps, sigma, rc)) = lj {
                    let _ = writeln!(
                        d,
                        "pair_coeff {a} {b} lj/cut {:e} {sigma:e} {rc:e}",
                        to_nano(Quantity::EnergyDensity, eps / vol)
                    );
                }
            }
            if v.shift {
                let _ = writeln!(d, "pair_modify shift yes");
            }
        }
    }
    let _ = writeln!(d, "neighbor 0.3 bin");
    for (k, c) in sim.bcs.constraints.iter().enumerate() {
        for ch in c.nodes.chunks(500) {
            let ids: Vec<String> = ch.iter().map(|i| (i + 1).to_string()).collect();
            let _ = writeln!(d, "group bc{k} id {}", ids.join(" "));
        }
        let v = c.velocity;
        let _ = writeln!(
            d,
            "velocity bc{k} set {:e} {:e} {:e} units box",
            v.x, v.y, v.z
        );
        let _ = writeln!(d, "fix hold{k} bc{k} setforce 0.0 0.0 0.0");
    }
    for (k, bf) in sim.bcs.body_forces.iter().enumerate() {
        for ch in bf.nodes.chunks(500) {
            let ids: Vec<String> = ch.iter().map(|i| (i + 1).to_string()).collect();
            let _ = writeln!(d, "group bf{k} id {}", ids.join(" "));
        }
        let b = bf.density.map(|x| to_nano(Quantity::ForceDensity, x));
        let _ = writeln!(
            d,
            "fix push{k} bf{k} addforce {:e} {:e} {:e}",
            b.x, b.y, b.z
        );
    }
    // Damage summed and damaged nodes counted in every thermo row, so that
    // breaking can be compared step by step without a dump per step.
    let _ = writeln!(d, "compute dmg all damage/atom");
    let _ = writeln!(d, "compute dsum all reduce sum c_dmg");
    let _ = writeln!(d, "variable hit atom c_dmg>0");
    let _ = writeln!(d, "compute dcount all reduce sum v_hit");
    let _ = writeln!(d, "timestep {:e}", sim.dt);
    let _ = writeln!(d, "fix nve all nve");
    let _ = writeln!(
        d,
        "thermo {}\nthermo_style custom step temp pe ke c_dsum c_dcount\nthermo_modify format float %.17g",
        scene.run.energy_every
    );
    let steps = crate::schedule::total_steps(scene, sim.dt, None).unwrap_or(0);
    // perinet dumps at its frames (and the last step) and every
    // `run.dump_every` steps: LAMMPS dumps at their greatest common
    // divisor, or with the thermo when neither is set.
    let dump_every = if scene.run.dump_every == 0 && scene.run.frames_ns.is_empty() {
        scene.run.energy_every
    } else {
        crate::schedule::frame_steps(scene, sim.dt, steps)
            .into_iter()
            .fold(scene.run.dump_every, gcd)
            .max(1)
    };
    let _ = writeln!(
        d,
        "dump out all custom {dump_every} dump.lammpstrj id type x y z vx vy vz fx fy fz c_dmg"
    );
    let _ = writeln!(d, "dump_modify out format float %.17g sort id");
    if fibers {
        let _ = writeln!(d, "neigh_modify exclude molecule/inter all");
        let _ = writeln!(d, "run 0");
        let _ = writeln!(d, "neigh_modify exclude none");
        let _ = writeln!(d, "neigh_modify exclude molecule/intra all");
    }
    let _ = writeln!(d, "run {steps}");
    let warnings = unsupported;
    Ok(Export {
        data,
        deck: d,
        table,
        warnings,
    })
}

fn gcd(a: u64, b: u64) -> u64 {
    if b == 0 {
        a
    } else {
        gcd(b, a % b)
    }
}
