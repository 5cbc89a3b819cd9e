//! What of a scene LAMMPS's PERI package cannot express, and the peri/pmb
//! coefficients found while checking it.

use crate::input::scene::{BreakRule, ContactForm, SameBody, Scene};
use crate::model::network::BodyKind;
use crate::model::{BondKind, Model};
use crate::sim::Simulation;

/// The peri/pmb parameters of an export.
pub(super) struct PeriParams {
    /// Critical stretch per material; unbreakable bonds get 1e300 (LAMMPS
    /// reads no `inf`). The deck writes the first for every type pair.
    pub critical_stretch: Vec<f64>,
    /// Per material: (c, δ) of its bonded bodies, None without any.
    pub coeffs: Vec<Option<(f64, f64)>>,
    /// The constant of `lattice none`, nm: the partial volumes' and
    /// LAMMPS contact's spacing, or 1e-12 to turn both off.
    pub lattice: f64,
}

/// The features of `scene` LAMMPS cannot express, one message each, in a
/// fixed order (run control, critical stretch, bond kinds, coefficients,
/// fiber bonds, lattice, van der Waals), and the parameters of the deck.
pub(super) fn unsupported_features(scene: &Scene, sim: &Simulation) -> (PeriParams, Vec<String>) {
    let m = sim.model();
    let mut out = Vec::new();
    run_control(scene, sim, &mut out);
    let critical_stretch = critical_stretch(m, &mut out);
    bond_kinds(m, &mut out);
    let coeffs = material_coeffs(scene, m, &mut out);
    fiber_bonds_by_distance(scene, m, &mut out);
    let lattice = lattice_constant(scene, m, &mut out);
    vdw_features(scene, m, &mut out);
    let params = PeriParams {
        critical_stretch,
        coeffs,
        lattice,
    };
    (params, out)
}

/// The break rule, fiber bending and the adaptive time step.
fn run_control(scene: &Scene, sim: &Simulation, out: &mut Vec<String>) {
    if scene.run.break_rule != BreakRule::Lammps {
        out.push(format!("run.break_rule = \"{}\": LAMMPS keeps a breaking bond acting in its step (set break_rule = \"lammps\")", rule_name(scene.run.break_rule)));
    }
    if scene.bending.is_some() {
        out.push("[bending]: the deck has no angle term (LAMMPS angle_style harmonic needs atom_style molecular and bonds, not peri; tests/lammps_bending.rs maps one fiber by hand)".into());
    }
    adaptive_dt(sim, out);
}

/// The adaptive time step, which a deck runs fixed.
pub(super) fn adaptive_dt(sim: &Simulation, out: &mut Vec<String>) {
    if sim.adaptive() {
        out.push(format!(
            "the adaptive time step (run.adaptive_dt with pair terms): the deck runs the step-0 step {:e} ns fixed (give run.dt_ns)",
            sim.dt()
        ));
    }
}

/// Each material's critical stretch (1e300 for `inf`); LAMMPS has one.
fn critical_stretch(m: &Model, out: &mut Vec<String>) -> Vec<f64> {
    // LAMMPS reads no `inf`: an unbreakable bond gets 1e300.
    let s0: Vec<f64> = m
        .materials
        .iter()
        .map(|x| x.critical_stretch.min(1e300))
        .collect();
    if s0.iter().any(|v| *v != s0[0]) {
        out.push(format!("per-material critical stretch {s0:?}: LAMMPS ignores per-type-pair s00 (LAMMPS issue #984)"));
    }
    s0
}

/// Bond families LAMMPS does not form.
fn bond_kinds(m: &Model, out: &mut Vec<String>) {
    for f in &m.bonds {
        match f.kind {
            BondKind::Crossover => out.push("crossover bonds between fibers (LAMMPS forms bonds within a molecule only here; use bonds.crossover = \"decoupled\")".into()),
            BondKind::Interface => out.push("fiber–CNT / CNT–CNT interface bonds".into()),
            BondKind::Cnt => out.push("CNT bonds (tube calibration)".into()),
            _ => {}
        }
    }
}

/// The horizon δ LAMMPS is given for body `bi`. A fiber's bonds reach m
/// nodes; LAMMPS bonds by distance, so its δ is put half a spacing beyond
/// the m-th node (ties at exactly mΔx would otherwise be decided by
/// rounding). Without partial volumes δ enters nothing else in LAMMPS's
/// PMB force.
fn lammps_horizon(scene: &Scene, m: &Model, bi: usize) -> f64 {
    let b = &m.bodies[bi];
    if b.kind == BodyKind::Fiber {
        let g = &m.groups[b.group as usize];
        (crate::model::bonds::chain_reach(scene.bonds.horizon_factor) as f64 + 0.5) * g.spacing_nm
    } else {
        m.body_horizon[bi]
    }
}

/// Per material: one c and one δ (pair_coeff is per type pair), from its
/// bodies with bonds; bodies of one material that differ are unsupported.
fn material_coeffs(scene: &Scene, m: &Model, out: &mut Vec<String>) -> Vec<Option<(f64, f64)>> {
    let mut c_mat = vec![None::<(f64, f64)>; m.materials.len()];
    for (bi, b) in m.bodies.iter().enumerate() {
        let mat = m.nodes.material[b.start] as usize;
        let cd = (m.body_micromodulus[bi], lammps_horizon(scene, m, bi));
        if cd.0 == 0.0 {
            continue;
        }
        match c_mat[mat] {
            None => c_mat[mat] = Some(cd),
            Some(prev) if prev != cd => out.push(format!(
                "material `{}` has bodies with different micromodulus or horizon ({prev:?} and {cd:?})",
                m.materials[mat].name
            )),
            _ => {}
        }
    }
    c_mat
}

/// Fibers: LAMMPS bonds all pairs within δ of a molecule; perinet bonds
/// index neighbours. They agree when no other pair of a fiber is within δ
/// (the first fiber where they do not is reported).
fn fiber_bonds_by_distance(scene: &Scene, m: &Model, out: &mut Vec<String>) {
    for (bi, b) in m.bodies.iter().enumerate() {
        if b.kind != BodyKind::Fiber {
            continue;
        }
        let d = lammps_horizon(scene, m, bi);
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
            out.push(format!("fiber {bi}: {euclid} node pairs within the horizon but {own} bond entries along it (a wavy fiber comes back within δ)"));
            break;
        }
    }
}

/// The `lattice none` constant: LAMMPS ties partial volumes and its
/// contact force to it, so both are on (the groups' one spacing) or both
/// off (1e-12).
fn lattice_constant(scene: &Scene, m: &Model, out: &mut Vec<String>) -> f64 {
    let contact = crate::sim::pair_params(scene).contact;
    let contact = contact.as_ref();
    match (scene.bonds.partial_volume, contact.map(|c| c.form)) {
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
                out.push("groups of different lattice constants (LAMMPS has one lattice)".into());
            }
            sp[0]
        }
        (false, None) => 1e-12,
        (true, None) => {
            out.push("partial volumes without the LAMMPS contact force (LAMMPS ties both to the lattice constant)".into());
            m.groups[0].spacing_nm
        }
        (false, Some(ContactForm::Lammps)) => {
            out.push(
                "the LAMMPS contact form without partial volumes (set bonds.partial_volume = true)"
                    .into(),
            );
            1e-12
        }
        (_, Some(ContactForm::Fiber)) => {
            out.push(
                "contact form \"fiber\" (LAMMPS's built-in contact is the \"lammps\" form)".into(),
            );
            1e-12
        }
    }
}

/// Van der Waals as LAMMPS's `lj/cut` or table can take it: one node
/// volume (ε/V), pairs of other bodies only, no bonded-pair exclusion.
fn vdw_features(scene: &Scene, m: &Model, out: &mut Vec<String>) {
    let Some(v) = crate::sim::pair_params(scene).vdw else {
        return;
    };
    let v0 = m.nodes.volume[0];
    if m.nodes.volume.iter().any(|x| *x != v0) {
        out.push("van der Waals with unequal node volumes (LAMMPS's ε/V needs one volume)".into());
    }
    if v.same_body == SameBody::IncludeUnbonded {
        out.push("vdw.same_body = \"include_unbonded\"".into());
    }
    if m.bonds.iter().any(|f| f.kind == BondKind::Crossover) {
        out.push("van der Waals exclusion of bonded pairs".into());
    }
}

/// A break rule as the scene file spells it.
pub(super) fn rule_name(r: BreakRule) -> &'static str {
    match r {
        BreakRule::Perinet => "perinet",
        BreakRule::Lammps => "lammps",
        BreakRule::Bpm => "bpm",
    }
}
