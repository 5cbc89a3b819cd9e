//! The PMB bond term under LAMMPS's critical-stretch rule with α ≠ 0
//! (`pair_coeff I J c δ s00 α`, pair_peri_pmb.cpp `compute`):
//!
//! - a bond breaks when its stretch exceeds min(s0_i, s0_j), the two
//!   nodes' limits from the previous force evaluation;
//! - after the bond loop, s0_i = max over node i's intact bonds (those
//!   breaking in this evaluation included, as LAMMPS tests before it
//!   updates) of s00 − α s, with s00 the bond's own critical stretch and s
//!   its stretch in this evaluation; DBL_MAX for a node without intact
//!   bonds, and for every node before the first evaluation
//!   ([`crate::model::StretchLimits`], kept by the term), so nothing
//!   breaks in the set-up one.
//!
//! Forces, energies and the breaking rules (perinet's and LAMMPS's order)
//! are those of [`super::BondForce`], in the same four lanes, so that with
//! α = 0 on a single-material model this term gives its bits. α = 0 itself
//! never comes here: the simulation's terms take the vectorised [`super::BondForce`],
//! whose fixed threshold s00 is what the rule gives then. The loop is the
//! plain one, entry by entry (no AVX2 twin), so it is the same code on every
//! CPU. A break's `critical` energy (the energy at the critical stretch) is
//! logged with the bond's s00, not the moving limit.

use super::bond_kernel::{
    add_lane, break_at, carried_energy, finish_node, over, Flags, Lanes, NEAR_ZERO,
};
use super::{EvalCtx, ForceTerm, CHUNK};
use crate::geometry::Vec3;
use crate::model::{BondFamily, Model, StretchLimits, BROKEN};
use rayon::prelude::*;
use std::sync::atomic::Ordering::Relaxed;

/// The PMB bond term with LAMMPS's α rule (module docs).
#[derive(Debug)]
pub struct AlphaBondForce {
    alpha: f64,
    /// s0_i of the last evaluation (unset before the first).
    limits: StretchLimits,
}

impl AlphaBondForce {
    /// The term for α, every node's limit [`StretchLimits::UNSET`] until
    /// its first evaluation.
    pub fn new(alpha: f64) -> AlphaBondForce {
        AlphaBondForce {
            alpha,
            limits: StretchLimits::default(),
        }
    }
}

/// Node i's bonds in one family, added into `lanes` (bond k of the row in
/// lane k mod 4, as the plain loop); raises `s_new` to s00 − α s over the
/// intact ones.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn row(
    fam: &BondFamily,
    i: usize,
    pos: &[Vec3],
    fl: Flags,
    vol_i: f64,
    (limits, alpha): (&StretchLimits, f64),
    lanes: &mut Lanes,
    s_new: &mut Option<f64>,
) {
    let xi = pos[i];
    for (k, b) in fam.row_range(i).enumerate() {
        let j = fam.partner(b) as usize;
        let pj = pos[j];
        let d = [pj.x - xi.x, pj.y - xi.y, pj.z - xi.z];
        let cur = fam.current_params()[b].load(Relaxed);
        let p = fam.table()[cur as usize];
        // Silling 2000 / pair_peri_pmb: s = dr/|ξ| (dr below NEAR_ZERO is 0).
        let r = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        let x = r - p.r0;
        let dr = if x.abs() < NEAR_ZERO { 0.0 } else { x };
        let s = dr * p.inv_len;
        let rk = p.coef * s;
        let mut fac = if r > 0.0 { rk / r } else { 0.0 };
        let mut w = 0.25 * rk * dr;
        if cur != BROKEN {
            // pair_peri_pmb: s0_new[i] = MAX(s0_new[i], s00 − α·stretch).
            let cand = p.s0 - alpha * s;
            *s_new = Some(s_new.map_or(cand, |v| v.max(cand)));
            // pair_peri_pmb: break if stretch > MIN(s0[i], s0[j]) (|s| with
            // the bpm rule, as the plain loop).
            if fl.allow_breaking && over(s, limits.get(i).min(limits.get(j)), fl.bpm) {
                break_at(fam, (i, b), r, rk, dr, fac, d, vol_i);
                if !fl.lammps {
                    (fac, w) = (0.0, 0.0);
                }
            }
        }
        add_lane(lanes, k % 4, d, fac, w);
    }
}

impl ForceTerm for AlphaBondForce {
    fn name(&self) -> &'static str {
        "strain"
    }

    fn slot(&self) -> super::EnergySlot {
        super::EnergySlot::Strain
    }

    fn add_forces(
        &mut self,
        model: &Model,
        pos: &[Vec3],
        force: &mut [Vec3],
        node_energy: &mut [f64],
        ctx: &EvalCtx,
    ) -> f64 {
        let fl = Flags::of(ctx);
        if self.limits.len() != pos.len() {
            self.limits = StretchLimits::unset(pos.len());
        }
        let limits = &self.limits;
        let fams = &model.bonds[..];
        let vol = &model.nodes.volume[..];
        let alpha = self.alpha;
        for f in fams {
            f.clear_breaks();
        }
        let mut s_new = vec![StretchLimits::UNSET; pos.len()];
        force
            .par_chunks_mut(CHUNK)
            .zip(node_energy.par_chunks_mut(CHUNK))
            .zip(s_new.par_chunks_mut(CHUNK))
            .enumerate()
            .for_each(|(ci, ((fch, ech), sch))| {
                for (k, ((fi, ei), si)) in fch.iter_mut().zip(ech).zip(sch).enumerate() {
                    let i = ci * CHUNK + k;
                    let mut lanes: Lanes = [[0.0; 4]; 4];
                    let mut best = None;
                    for fam in fams {
                        row(
                            fam,
                            i,
                            pos,
                            fl,
                            vol[i],
                            (limits, alpha),
                            &mut lanes,
                            &mut best,
                        );
                    }
                    finish_node(&lanes, fi, ei, vol[i], fl.want_energy);
                    *si = best.unwrap_or(StretchLimits::UNSET);
                }
            });
        // pair_peri_pmb: "store new s0" once every bond has been tested.
        self.limits = StretchLimits::from_values(s_new);
        carried_energy(fams)
    }

    fn node_state(&self) -> &[f64] {
        self.limits.values()
    }

    fn set_node_state(&mut self, values: Vec<f64>) {
        self.limits = StretchLimits::from_values(values);
    }
}
