//! Bond-based microelastic brittle (PMB) bond forces.
//!
//! Force density on node i from partner j (Silling 2000; LAMMPS
//! pair_peri_pmb): f_ij = c ν V_j s (y_j − y_i)/|y_j − y_i|, with stretch
//! s = (|y_j − y_i| − |ξ|)/|ξ| (|dr| < 2.2204e-16 nm is taken as 0, as
//! LAMMPS does; s is computed as dr·(1/|ξ|) with 1/|ξ| stored, within one
//! rounding of LAMMPS's dr/|ξ|). Energy of node i: V_i Σ_j ¼ c ν V_j s²
//! |ξ| (half of each pair's micropotential ½ c s² |ξ| V_i V_j).
//!
//! Breaking: a bond breaks irreversibly when s > s0. With
//! [`BreakRule::Perinet`] it exerts no force in the evaluation in which it
//! breaks; with [`BreakRule::Lammps`] it still acts in that evaluation and
//! is gone from the next (LAMMPS's order); with [`BreakRule::Bpm`]
//! (validation against LAMMPS bpm/spring only) it breaks when |s| > s0, in
//! compression too, and exerts no force in that evaluation. Both
//! directions of a bond see the same stretch bit for bit (fl(a − b) =
//! −fl(b − a)), so both break in the same evaluation.
//!
//! The loop is `bond_kernel.rs`'s, one for every rule; on x86-64 with
//! AVX2 it runs on AVX2 lanes (`bond_avx2.rs`), chosen at run time, with
//! the same bits.
//!
//! [`BreakRule::Perinet`]: crate::base::choices::BreakRule::Perinet
//! [`BreakRule::Lammps`]: crate::base::choices::BreakRule::Lammps
//! [`BreakRule::Bpm`]: crate::base::choices::BreakRule::Bpm

use super::bond_kernel::{carried_energy, copy_for_flags, nodes, Fixed, Flags, Rule};
use super::bond_lanes::Portable;
use super::{EvalCtx, ForceTerm, CHUNK};
use crate::base::geometry::Vec3;
use crate::model::{BondFamily, BondStates, ChunkMut, Model};

/// The PMB bond term over every bond family of the model, with the fixed
/// threshold s0.
#[derive(Debug, Default)]
pub struct BondForce;

/// Whether the AVX2 loop is used: the CPU has AVX2 and the environment
/// variable `PERINET_PORTABLE` is not set (set it to compare the two
/// backends, which give the same bits).
pub fn simd_enabled() -> bool {
    static ON: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *ON.get_or_init(|| {
        #[cfg(target_arch = "x86_64")]
        {
            std::is_x86_feature_detected!("avx2") && std::env::var_os("PERINET_PORTABLE").is_none()
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            false
        }
    })
}

/// The contract of the unchecked loads of the AVX2 backend: every
/// family's partners are below its node count (BondFamily::new refuses
/// others, and its fields are private), so below pos.len(); pos.len() × 3
/// fits the gathers' i32 offsets. Asserted for the portable backend too,
/// so that both refuse the same calls.
fn assert_contract(fams: &[BondFamily], pos: &[Vec3], first: usize, f: &[Vec3], e: &[f64]) {
    assert!(
        fams.iter().all(|fam| fam.node_count() == pos.len()),
        "bond families cover {:?} nodes, positions {}",
        fams.iter().map(|fam| fam.node_count()).collect::<Vec<_>>(),
        pos.len()
    );
    assert!(pos.len() * 3 < i32::MAX as usize);
    assert!(first + f.len() <= pos.len() && f.len() == e.len());
}

/// The contract of the AVX2 backend's unchecked parameter loads: the
/// states hold the broken bits of each family's entries, as many as the
/// family has, so that every current index is the family's own or
/// [`crate::model::BROKEN`], each inside its table (module docs of
/// [`crate::model::bond_state`]). Asserted once per evaluation, for both
/// backends.
fn assert_indices(fams: &[BondFamily], states: &BondStates) {
    assert_eq!(fams.len(), states.families(), "bond families and states");
    for (f, fam) in fams.iter().enumerate() {
        assert!(
            states.entries(f) == fam.entries() && states.flags(f) == fam.entries(),
            "bond family {f}: states of {} entries and {} broken bits, the family has {} entries",
            states.entries(f),
            states.flags(f),
            fam.entries()
        );
    }
}

/// The loop over the nodes `first..first + f.len()` for one rule, one
/// backend and one combination of flags.
pub(super) type ChunkFn<R> = unsafe fn(
    (&[BondFamily], &[f64], &[Vec3]),
    &R,
    Flags,
    usize,
    &mut [Vec3],
    &mut [f64],
    &mut [<R as Rule>::Node],
    &mut ChunkMut<'_>,
);

/// The portable backend's loop ([`ChunkFn`]).
#[allow(clippy::too_many_arguments)]
fn portable<R: Rule, const BPM: bool, const ENERGY: bool, const BREAKING: bool>(
    model: (&[BondFamily], &[f64], &[Vec3]),
    rule: &R,
    fl: Flags,
    first: usize,
    f: &mut [Vec3],
    e: &mut [f64],
    nd: &mut [R::Node],
    st: &mut ChunkMut<'_>,
) {
    // SAFETY: the portable backend's loads are checked indexing.
    unsafe { nodes::<Portable, R, BPM, ENERGY, BREAKING>(model, rule, fl, first, (f, e, nd), st) }
}

/// The loop for `fl`: the AVX2 backend's when [`simd_enabled`], else the
/// portable one's (the same bits).
fn chunk_fn<R: Rule>(fl: Flags) -> ChunkFn<R> {
    #[cfg(target_arch = "x86_64")]
    {
        if simd_enabled() {
            return super::bond_avx2::chunk_for::<R>(fl);
        }
    }
    copy_for_flags!(portable, R, fl)
}

/// One evaluation of the bonds of `model` under `rule`: runs the loop on
/// the fixed chunks of [`CHUNK`] nodes in parallel, each chunk with its
/// own part of `states` (its break logs emptied first), hands the rule
/// its per-node values and returns the energy the breaks carried off
/// ([`carried_energy`]).
pub(super) fn evaluate<R: Rule>(
    (model, states): (&Model, &mut BondStates),
    pos: &[Vec3],
    (force, node_energy): (&mut [Vec3], &mut [f64]),
    ctx: &EvalCtx,
    rule: &mut R,
) -> f64 {
    use rayon::prelude::*;
    let fl = Flags::of(ctx);
    let fams = &model.bonds[..];
    let vol = &model.nodes.volume[..];
    let fit = (states.rows_per_chunk(), states.chunks_len(), force.len());
    assert_indices(fams, states);
    let run = chunk_fn::<R>(fl);
    let mut per_node = vec![R::Node::default(); force.len()];
    let shared: &R = rule;
    force
        .par_chunks_mut(CHUNK)
        .zip(node_energy.par_chunks_mut(CHUNK))
        .zip(per_node.par_chunks_mut(CHUNK))
        .zip(states.chunks_mut().into_par_iter())
        .enumerate()
        .for_each(|(ci, (((f, e), nd), mut st))| {
            let first = ci * CHUNK;
            assert_contract(fams, pos, first, f, e);
            assert_states(fit);
            st.clear_breaks();
            // SAFETY: the AVX2 loop runs only when the CPU has AVX2
            // (simd_enabled checked it); partner indices are below
            // pos.len() (asserted just above from the families' node
            // counts, with BondFamily::new's guarantee); parameter indices
            // are inside each family's table: an entry's current index
            // is the family's own index of it (each inside the family's
            // table, which its builder made; the fields are private) or
            // BROKEN = 0, read through the row of this family
            // (ChunkParams::row), the states' bits of the family's entry
            // count (assert_indices, once per evaluation before this
            // loop); the table is below 2^29 entries (FamilyBuilder
            // refuses more).
            unsafe { run((fams, vol, pos), shared, fl, first, f, e, nd, &mut st) }
        });
    rule.finish(&per_node);
    carried_energy(states)
}

/// The bond states (`rows` rows per chunk, `count` chunks) fit the
/// loop's chunks: one chunk of [`CHUNK`] rows per chunk of the `n` nodes.
fn assert_states((rows, count, n): (usize, usize, usize)) {
    assert!(
        rows == CHUNK && count == n.div_ceil(CHUNK),
        "bond states in {count} chunks of {rows} rows, {n} nodes in chunks of {CHUNK}"
    );
}

impl ForceTerm for BondForce {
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
        evaluate((model, states), pos, (force, node_energy), ctx, &mut Fixed)
    }
}
