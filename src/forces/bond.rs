//! Bond-based microelastic brittle (PMB) bond forces.
//!
//! Force density on node i from partner j (Silling 2000; LAMMPS
//! pair_peri_pmb): f_ij = c ν V_j s (y_j − y_i)/|y_j − y_i|, with stretch
//! s = (|y_j − y_i| − |ξ|)/|ξ| (|dr| < 2.22e-16 nm is taken as 0, as LAMMPS
//! does). Energy of node i: V_i Σ_j ¼ c ν V_j s² |ξ| (half of each pair's
//! micropotential ½ c s² |ξ| V_i V_j).
//!
//! Breaking: a bond breaks irreversibly when s > s0. With
//! [`BreakRule::Perinet`] it exerts no force in the evaluation in which it
//! breaks; with [`BreakRule::Lammps`] it still acts in that evaluation and is
//! gone from the next (LAMMPS's order). Both directions of a bond see the
//! same stretch bit for bit (fl(a − b) = −fl(b − a)), so both break in the
//! same evaluation.

use super::{EvalCtx, ForceTerm, CHUNK};
use crate::geometry::Vec3;
use crate::model::Model;
use crate::scene::BreakRule;
use rayon::prelude::*;

/// LAMMPS's NEAR_ZERO (pair_peri.h).
const NEAR_ZERO: f64 = 2.2204e-16;

/// The PMB bond term over every bond family of the model.
#[derive(Debug, Default)]
pub struct BondForce;

impl ForceTerm for BondForce {
    fn name(&self) -> &'static str {
        "strain"
    }

    fn add_forces(
        &mut self,
        model: &Model,
        pos: &[Vec3],
        force: &mut [Vec3],
        node_energy: &mut [f64],
        ctx: &EvalCtx,
    ) {
        let lammps = ctx.rule == BreakRule::Lammps;
        let fams = &model.bonds;
        let vol = &model.nodes.volume;
        force
            .par_chunks_mut(CHUNK)
            .zip(node_energy.par_chunks_mut(CHUNK))
            .enumerate()
            .for_each(|(ci, (fch, ech))| {
                for (k, (f, e)) in fch.iter_mut().zip(ech.iter_mut()).enumerate() {
                    let i = ci * CHUNK + k;
                    let xi = pos[i];
                    let mut acc = Vec3::zeros();
                    let mut w = 0.0;
                    for fam in fams {
                        for b in fam.row_range(i) {
                            if fam.is_broken(b) {
                                continue;
                            }
                            let j = fam.partner[b] as usize;
                            let d = pos[j] - xi;
                            let r = d.norm();
                            let r0 = fam.r0[b];
                            let mut dr = r - r0;
                            if dr.abs() < NEAR_ZERO {
                                dr = 0.0;
                            }
                            let s = dr / r0;
                            let breaks = ctx.allow_breaking && s > fam.s0[b];
                            if breaks {
                                fam.mark_broken(b);
                                if !lammps {
                                    continue;
                                }
                            }
                            let rk = fam.coef[b] * s;
                            if r > 0.0 {
                                acc += d * (rk / r);
                            }
                            if ctx.want_energy {
                                w += 0.25 * rk * dr;
                            }
                        }
                    }
                    *f += acc;
                    if ctx.want_energy {
                        *e += w * vol[i];
                    }
                }
            });
    }
}
