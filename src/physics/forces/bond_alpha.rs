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
//! Forces, energies and the breaking orders are those of
//! [`super::BondForce`]: the same loop (`bond_kernel.rs`) with this
//! [`Rule`]. α = 0 itself never comes here: the simulation's terms take
//! [`super::BondForce`], whose fixed threshold s00 is what the rule gives
//! then. A break's `critical` energy (the energy at the critical stretch)
//! is logged with the bond's s00, not the moving limit.

use super::bond::evaluate;
use super::bond_kernel::Rule;
use super::bond_lanes::Lanes;
use super::{EvalCtx, ForceTerm};
use crate::base::geometry::Vec3;
use crate::model::{BondStates, Model, StretchLimits, BROKEN};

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

/// The α rule over the limits of the previous evaluation.
struct Alpha {
    limits: StretchLimits,
    alpha: f64,
}

impl Rule for Alpha {
    /// The node's new limit so far: max of s00 − α s over its intact bonds.
    type Node = Option<f64>;

    #[inline(always)]
    fn limits<V: Lanes>(&self, i: usize, js: [u32; 4], cur: [u32; 4], _: V) -> V {
        // pair_peri_pmb: break if stretch > MIN(s0[i], s0[j]); a broken
        // bond is not tested.
        let s0_i = self.limits.get(i);
        V::from_array(std::array::from_fn(|l| {
            if cur[l] == BROKEN {
                f64::INFINITY
            } else {
                s0_i.min(self.limits.get(js[l] as usize))
            }
        }))
    }

    #[inline(always)]
    fn observe<V: Lanes>(&self, cur: [u32; 4], s0: V, s: V, valid: usize, node: &mut Option<f64>) {
        let (s0, s) = (s0.to_array(), s.to_array());
        for l in 0..valid {
            if cur[l] != BROKEN {
                // pair_peri_pmb: s0_new[i] = MAX(s0_new[i], s00 − α·stretch).
                let cand = s0[l] - self.alpha * s[l];
                *node = Some(node.map_or(cand, |v| v.max(cand)));
            }
        }
    }

    fn finish(&mut self, nodes: &[Option<f64>]) {
        // pair_peri_pmb: "store new s0" once every bond has been tested.
        let s_new: Vec<f64> = nodes
            .iter()
            .map(|b| b.unwrap_or(StretchLimits::UNSET))
            .collect();
        self.limits = StretchLimits::from_values(s_new);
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
        (model, states): (&Model, &mut BondStates),
        pos: &[Vec3],
        force: &mut [Vec3],
        node_energy: &mut [f64],
        ctx: &EvalCtx,
    ) -> f64 {
        if self.limits.len() != pos.len() {
            self.limits = StretchLimits::unset(pos.len());
        }
        let mut rule = Alpha {
            limits: std::mem::take(&mut self.limits),
            alpha: self.alpha,
        };
        let carried = evaluate((model, states), pos, (force, node_energy), ctx, &mut rule);
        self.limits = rule.limits;
        carried
    }

    fn node_state(&self) -> &[f64] {
        self.limits.values()
    }

    fn set_node_state(&mut self, values: Vec<f64>) {
        self.limits = StretchLimits::from_values(values);
    }
}
