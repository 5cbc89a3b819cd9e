//! Force terms. Each term is a type implementing [`ForceTerm`], in a file
//! of its own: adding physics adds a module, not an edit of the step loop.
//!
//! A term reads positions and adds force densities (fg/(nm²·ns²) = nN/nm³, force
//! per unit volume) into each node's own slot: gather, not scatter, so it
//! runs in parallel without locks and gives the same bits on any number of
//! threads.

mod bending;
mod bond;
mod bond_alpha;
#[cfg(target_arch = "x86_64")]
mod bond_avx2;
mod bond_kernel;
mod bond_lanes;
mod contact;
mod lj;
pub mod pair_term;
pub(crate) mod pair_view;
pub mod vdw;

pub use bending::{BendingForce, BendingParams};
pub use bond::{simd_enabled, BondForce};
pub use bond_alpha::AlphaBondForce;
pub use contact::{Contact, ContactForce, ContactParams};
pub use pair_term::{PairPotential, PairTerm};
pub use vdw::{Vdw, VdwForce, VdwPairParams, VdwParams};

use crate::base::choices::BreakRule;
use crate::base::geometry::Vec3;
use crate::base::neighbors::{ListSpec, VerletList};
use crate::model::{BondStates, Model};

/// Nodes per parallel work item (fixed, so results never depend on
/// threads). Every node's sums are its own and the reductions over items
/// are maxima or sorted, so the size changes no bit (tools/bitcheck.sh);
/// 256 rather than 1024 gives an 8,000-node membrane 32 items instead of
/// 8, which two threads share more evenly.
pub const CHUNK: usize = 256;

/// What the step asks of a force evaluation.
#[derive(Clone, Copy, Debug)]
pub struct EvalCtx<'a> {
    /// Whether bonds may break in this evaluation (not in the set-up one).
    pub allow_breaking: bool,
    /// Breaking rule.
    pub rule: BreakRule,
    /// Whether energies are wanted (output steps only).
    pub want_energy: bool,
    /// The neighbour list of a pair term, up to date for the positions
    /// (owned by the simulation, covering [`ForceTerm::pair_list`]); `None`
    /// for terms without one.
    pub pairs: Option<&'a VerletList>,
}

/// The slot of the energy ledger a term's energy and jumps go to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EnergySlot {
    /// The bond strain energy ([`crate::sim::Energies::strain`], the
    /// `strain` column, the frames' strain-energy density); its jumps are
    /// the energy broken bonds carry off.
    Strain,
    /// A pair potential: a column of its own, named by the term, in
    /// [`crate::sim::Energies::terms`]; its jumps are energy switched on.
    Pair,
}

/// A force term.
pub trait ForceTerm: Send + Sync {
    /// Short name (energy column).
    fn name(&self) -> &'static str;
    /// Where the term's energy is booked. A term is a pair potential
    /// unless it says otherwise: only the bond term fills the strain slot.
    fn slot(&self) -> EnergySlot {
        EnergySlot::Pair
    }
    /// Adds this term's force densities into `force` for positions `pos`,
    /// on the model with the run's bond states (`bonds`: the break logs,
    /// which the bond term writes, and the separation histories, which
    /// pair terms read and raise). When `ctx.want_energy`, adds each node's share of the term's energy
    /// (aJ, already multiplied by the node volume) into `node_energy`.
    ///
    /// Returns the jump of the term's energy in this evaluation that no
    /// force did work for (aJ), computed in every evaluation: minus the
    /// energy of the bonds that broke in it, plus the energy a pair
    /// potential had when it switched on for a pair whose bond broke.
    /// The energy ledger H = kinetic + Σ potentials − external work −
    /// Σ jumps is then conserved up to integration error.
    fn add_forces(
        &mut self,
        bonds: (&Model, &mut BondStates),
        pos: &[Vec3],
        force: &mut [Vec3],
        node_energy: &mut [f64],
        ctx: &EvalCtx,
    ) -> f64;
    /// The forces (nN) on their nodes of the pairs whose energy the last
    /// [`ForceTerm::add_forces`] switched on, as (node, force) with both
    /// nodes of each pair: the simulation books the half kick they add to
    /// the step's closing kick, as it does for a bond that breaks. Empty
    /// for terms that switch nothing on.
    fn switched_forces(&self) -> &[(u32, Vec3)] {
        &[]
    }
    /// The neighbour list the term needs (cutoff and skin), if it is a
    /// pair term: the simulation builds and updates it (one list covering
    /// every pair term's request) and passes it in [`EvalCtx::pairs`].
    fn pair_list(&self) -> Option<ListSpec> {
        None
    }
    /// Adds into `k[i]`, for every node, the stiffness its pairs in
    /// `pairs` (the term's current neighbour list) can reach while their
    /// distance changes by less than `margin` (nm; at most the list's
    /// skin, the most a pair's distance changes before the list is
    /// rebuilt): the force density on i per nm of relative displacement,
    /// in the units of c·V/L. Terms without pairs add nothing. The
    /// adaptive time step uses it, updated before any pair can have used
    /// its margin.
    fn add_pair_stiffness(
        &self,
        _model: &Model,
        _pos: &[Vec3],
        _pairs: (&VerletList, f64),
        _k: &mut [f64],
    ) {
    }
    /// Per-node values the term carries from one evaluation to the next
    /// (the α rule's stretch limits), empty for a term that carries none:
    /// the simulation's state, which a checkpoint saves.
    fn node_state(&self) -> &[f64] {
        &[]
    }
    /// Restores [`ForceTerm::node_state`] (checkpoints, and the energy
    /// look that must leave the last step's values).
    fn set_node_state(&mut self, _values: Vec<f64>) {}
    /// Adds into `k[i]`, for every node, a stiffness the term has at the
    /// reference positions and keeps (not from pairs), in the units of
    /// the bonds' Silling & Askari sum Σ_j c ν V_j/L (force density on i
    /// per nm): the stable time step and the relaxation's fictitious
    /// density add it to the bonds'. Terms without one add nothing.
    fn add_node_stiffness(&self, _model: &Model, _k: &mut [f64]) {}
    /// The shortest length over which this term's force changes (nm): the
    /// contact distance, the Lennard-Jones σ; infinite for bonds.
    fn length_scale(&self) -> f64 {
        f64::INFINITY
    }
}

/// The bond states of a run on `model` in the force loops' chunks
/// ([`CHUNK`] rows), with separation histories when `track` (pair terms
/// that act on broken pairs read them).
pub fn bond_states(model: &Model, track: bool) -> BondStates {
    BondStates::new(&model.bonds, model.len(), CHUNK, |_| track)
}

/// Runs `per_node(i)` for every node in fixed chunks in parallel, adding
/// its value into `out[i]` (same bits on any number of threads).
pub fn gather_scalar(out: &mut [f64], per_node: impl Fn(usize) -> f64 + Sync) {
    use rayon::prelude::*;
    out.par_chunks_mut(CHUNK).enumerate().for_each(|(ci, ch)| {
        for (k, o) in ch.iter_mut().enumerate() {
            *o += per_node(ci * CHUNK + k);
        }
    });
}

/// Adds into `k[i]`, for every node i, the sum of `per_pair(i, j)` over
/// its pairs j in `pairs`, in list order and in fixed chunks (the same
/// bits on any number of threads); a pair that contributes nothing
/// returns 0. Adds nothing when the list is not one of `pos` (another
/// node count). The body of the pair terms'
/// [`ForceTerm::add_pair_stiffness`].
pub fn add_over_pairs(
    pairs: &VerletList,
    pos: &[Vec3],
    k: &mut [f64],
    per_pair: impl Fn(usize, usize) -> f64 + Sync,
) {
    let list = &pairs.list;
    if list.rows() != pos.len() {
        return;
    }
    gather_scalar(k, |i| {
        let mut sum = 0.0;
        for &j in list.row(i) {
            sum += per_pair(i, j as usize);
        }
        sum
    });
}

/// Unit vector from node i towards node j for a pair term: d/r, or, when
/// the nodes (nearly) coincide (r < 1e-9 × `scale`), the direction of their
/// reference positions, or, if those coincide too, ±(1, 2, 3)/√14 by node
/// index (+ for i < j): a direction along no coordinate axis, so fibers
/// generated along x, y or z on top of each other separate sideways.
/// Antisymmetric in (i, j), so momentum is conserved.
#[inline]
pub fn separation_direction(i: usize, j: usize, d: &Vec3, r: f64, scale: f64, x0: &[Vec3]) -> Vec3 {
    if r > 1e-9 * scale {
        return d / r;
    }
    let d0 = x0[j] - x0[i];
    let r0 = d0.norm();
    if r0 > 1e-9 * scale {
        return d0 / r0;
    }
    let e = Vec3::new(1.0, 2.0, 3.0) / 14f64.sqrt();
    if i < j {
        e
    } else {
        -e
    }
}

/// Runs `per_node(i)`, which returns node i's force density and energy
/// share, for every node in fixed chunks of [`CHUNK`] nodes in parallel,
/// adding them into `force` and (when `want_energy`) `node_energy`. Each
/// node writes only its own slots, so the result is the same on any number
/// of threads.
pub fn gather_nodes(
    force: &mut [Vec3],
    node_energy: &mut [f64],
    want_energy: bool,
    per_node: impl Fn(usize) -> (Vec3, f64) + Sync,
) {
    use rayon::prelude::*;
    force
        .par_chunks_mut(CHUNK)
        .zip(node_energy.par_chunks_mut(CHUNK))
        .enumerate()
        .for_each(|(ci, (fch, ech))| {
            for (k, (f, e)) in fch.iter_mut().zip(ech.iter_mut()).enumerate() {
                let (df, de) = per_node(ci * CHUNK + k);
                *f += df;
                if want_energy {
                    *e += de;
                }
            }
        });
}
