//! The peri/pmb deck: LAMMPS's PERI package (`atom_style peri`,
//! `pair_style peri/pmb`, with `lj/cut` or `table` overlaid for van der
//! Waals), bonds formed by distance at the first run.

use super::deck;
use super::features::PeriParams;
use super::has_fibers;
use super::table::{vdw_table, LjPair, LJ_CUT_MAX_CAP};
use crate::base::units::{LammpsUnits, Quantity};
use crate::input::scene::Scene;
use crate::model::Model;
use crate::physics::forces::{VdwForce, VdwParams};
use crate::sim::Simulation;
use std::fmt::Write as _;

/// The coefficients of one pair of atom types.
struct TypePair {
    /// Atom types, from 1 (a ≤ b).
    a: usize,
    b: usize,
    /// `c δ s0 α` of `pair_coeff ... peri/pmb`.
    peri: String,
    /// (ε, σ, rc) of van der Waals, when on and both types have nodes.
    lj: Option<(f64, f64, f64)>,
}

/// The input deck (`in.lammps`) and, for a capped van der Waals core, the
/// table file (`vdw.table`).
pub(super) fn deck_text(
    scene: &Scene,
    sim: &Simulation,
    params: &PeriParams,
) -> (String, Option<String>) {
    let m = sim.model();
    let fibers = has_fibers(m);
    let mut d = String::new();
    let u = scene.lammps.units;
    deck::preamble(&mut d, scene, m.len(), "peri");
    let _ = writeln!(
        d,
        "lattice none {:e}",
        u.to_deck(Quantity::Length, params.lattice)
    );
    if fibers {
        let _ = writeln!(d, "fix mol all property/atom mol ghost yes");
        let _ = writeln!(d, "read_data data.peri fix mol NULL Molecules");
    } else {
        let _ = writeln!(d, "read_data data.peri");
    }
    let vdw = crate::sim::pair_params(scene).vdw;
    let pairs = type_pairs(m, params, vdw.as_ref(), u);
    let table = pair_styles(&mut d, &pairs, vdw.as_ref(), m.nodes.volume[0], u);
    if u == LammpsUnits::Nano {
        let _ = writeln!(d, "neighbor 0.3 bin");
    } else {
        // The skin of 0.3 nm in the deck's length unit.
        let _ = writeln!(d, "neighbor {:e} bin", u.to_deck(Quantity::Length, 0.3));
    }
    deck::boundary_conditions(&mut d, sim, u);
    // Damage summed and damaged nodes counted in every thermo row, so that
    // breaking can be compared step by step without a dump per step.
    let _ = writeln!(d, "compute dmg all damage/atom");
    let _ = writeln!(d, "compute dsum all reduce sum c_dmg");
    let _ = writeln!(d, "variable hit atom c_dmg>0");
    let _ = writeln!(d, "compute dcount all reduce sum v_hit");
    deck::integration(&mut d, scene, sim, "c_dsum c_dcount");
    let steps = crate::sim::schedule::total_steps(scene, sim.dt(), None).unwrap_or(0);
    deck::dump(&mut d, scene, sim, steps, "c_dmg");
    if fibers {
        let _ = writeln!(d, "neigh_modify exclude molecule/inter all");
        let _ = writeln!(d, "run 0");
        let _ = writeln!(d, "neigh_modify exclude none");
        let _ = writeln!(d, "neigh_modify exclude molecule/intra all");
    }
    let _ = writeln!(d, "run {steps}");
    (d, table)
}

/// Per material pair present: the peri/pmb coefficients (in units `u`)
/// and, with van der Waals, the pair's (ε, σ, rc) in perinet's units.
fn type_pairs(
    m: &Model,
    params: &PeriParams,
    vdw: Option<&VdwParams>,
    u: LammpsUnits,
) -> Vec<TypePair> {
    let nmat = m.materials.len();
    let cut_max = m.body_horizon.iter().copied().fold(0.0, f64::max);
    let lj_term = vdw.map(|v| VdwForce::new(v.clone(), m));
    let mut pairs = Vec::new();
    for a in 0..nmat {
        for b in a..nmat {
            let (c, dl) = params.coeffs[a]
                .or(params.coeffs[b])
                .unwrap_or((0.0, cut_max));
            // c carries mass (force density per volume²); δ, s0 and α do not.
            let c = u.to_deck(Quantity::Micromodulus, c);
            let dl = u.to_deck(Quantity::Length, dl);
            let peri = format!("{c:e} {dl:e} {:e} 0.0", params.critical_stretch[0]);
            let ia = m.nodes.material.iter().position(|x| *x as usize == a);
            let ib = m.nodes.material.iter().position(|x| *x as usize == b);
            let lj = match (&lj_term, ia, ib) {
                (Some(t), Some(ia), Some(ib)) => Some(t.pair_params(ia, ib, m)),
                _ => None,
            };
            pairs.push(TypePair {
                a: a + 1,
                b: b + 1,
                peri,
                lj,
            });
        }
    }
    pairs
}

/// `pair_style` and `pair_coeff` lines: peri/pmb alone, or overlaid with
/// van der Waals as a table (a capped core, returned as the table file)
/// or as `lj/cut` (ε divided by the node volume `vol`), in units `u` (the
/// table in nano only: [`super::export`] refuses it in another system).
fn pair_styles(
    d: &mut String,
    pairs: &[TypePair],
    vdw: Option<&VdwParams>,
    vol: f64,
    u: LammpsUnits,
) -> Option<String> {
    match vdw {
        None => {
            let _ = writeln!(d, "pair_style peri/pmb");
            for p in pairs {
                let _ = writeln!(d, "pair_coeff {} {} {}", p.a, p.b, p.peri);
            }
            None
        }
        Some(v) if v.cap_factor > LJ_CUT_MAX_CAP => Some(table_styles(d, pairs, v, vol)),
        Some(v) => {
            let len = |x: f64| u.to_deck(Quantity::Length, x);
            let lj_cut = pairs
                .iter()
                .filter_map(|p| p.lj.map(|x| x.2))
                .fold(0.0, f64::max);
            let lj_cut = len(lj_cut);
            let _ = writeln!(d, "pair_style hybrid/overlay peri/pmb lj/cut {lj_cut:e}");
            for TypePair { a, b, peri, lj } in pairs {
                let _ = writeln!(d, "pair_coeff {a} {b} peri/pmb {peri}");
                if let Some((eps, sigma, rc)) = lj {
                    let _ = writeln!(
                        d,
                        "pair_coeff {a} {b} lj/cut {:e} {:e} {:e}",
                        u.to_deck(Quantity::EnergyDensity, eps / vol),
                        len(*sigma),
                        len(*rc)
                    );
                }
            }
            if v.shift {
                let _ = writeln!(d, "pair_modify shift yes");
            }
            None
        }
    }
}

/// [`pair_styles`] with a capped van der Waals core: peri/pmb overlaid
/// with `table`; returns the table file.
fn table_styles(d: &mut String, pairs: &[TypePair], v: &VdwParams, vol: f64) -> String {
    let lj: Vec<LjPair> = pairs
        .iter()
        .filter_map(|p| {
            p.lj.map(|(eps, sigma, rc)| LjPair {
                a: p.a,
                b: p.b,
                eps,
                sigma,
                rc,
            })
        })
        .collect();
    let (points, file) = vdw_table(v, &lj, vol);
    let _ = writeln!(
        d,
        "pair_style hybrid/overlay peri/pmb table linear {points}"
    );
    for TypePair { a, b, peri, lj } in pairs {
        let _ = writeln!(d, "pair_coeff {a} {b} peri/pmb {peri}");
        if let Some((_, _, rc)) = lj {
            let _ = writeln!(d, "pair_coeff {a} {b} table vdw.table VDW_{a}_{b} {rc:e}");
        }
    }
    file
}
