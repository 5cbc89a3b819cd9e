//! What the portable bond loop ([`super::bond`]) and its AVX2 twin
//! (`bond_avx2.rs`) share: the flags of an evaluation, the four-lane
//! accumulators, one bond entry's arithmetic (with breaking) and the
//! fixed-order combination of a node's lanes. A leaf: both loops use it,
//! neither uses the other's internals.

use crate::geometry::Vec3;
use crate::model::BondFamily;
use std::sync::atomic::Ordering::Relaxed;

/// LAMMPS's NEAR_ZERO (pair_peri.h).
pub(super) const NEAR_ZERO: f64 = 2.2204e-16;

#[derive(Clone, Copy)]
pub(super) struct Flags {
    pub(super) allow_breaking: bool,
    pub(super) lammps: bool,
    /// LAMMPS bpm/spring's test (`run.break_rule = "bpm"`, validation
    /// only): |s| > s0 breaks, in compression too.
    pub(super) bpm: bool,
    pub(super) want_energy: bool,
}

impl Flags {
    /// The flags of an evaluation.
    pub(super) fn of(ctx: &super::EvalCtx) -> Flags {
        use crate::choices::BreakRule;
        Flags {
            allow_breaking: ctx.allow_breaking,
            lammps: ctx.rule == BreakRule::Lammps,
            bpm: ctx.rule == BreakRule::Bpm,
            want_energy: ctx.want_energy,
        }
    }
}

/// The copy of a bond loop generic over `<BPM, ENERGY, BREAKING>` for the
/// flags `bpm`, `want_energy` and `allow_breaking` of a [`Flags`]: one copy
/// per combination, so that the loop tests none of them per entry.
macro_rules! copy_for_flags {
    ($f:ident, $fl:expr) => {
        match ($fl.bpm, $fl.want_energy, $fl.allow_breaking) {
            (false, false, false) => $f::<false, false, false>,
            (false, false, true) => $f::<false, false, true>,
            (false, true, false) => $f::<false, true, false>,
            (false, true, true) => $f::<false, true, true>,
            (true, false, false) => $f::<true, false, false>,
            (true, false, true) => $f::<true, false, true>,
            (true, true, false) => $f::<true, true, false>,
            (true, true, true) => $f::<true, true, true>,
        }
    };
}
pub(super) use copy_for_flags;

/// Breaks entry b of row i (stretch reached at distance r, rk = c ν V_j s,
/// fac = rk/r, d the bond vector): logs the energy it carries off, its
/// half of the pair energy, vol_i · ¼ rk dr, and its force on node i.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(super) fn break_at(
    fam: &BondFamily,
    (i, b): (usize, usize),
    r: f64,
    rk: f64,
    dr: f64,
    fac: f64,
    d: [f64; 3],
    vol_i: f64,
) {
    let fv = fac * vol_i;
    fam.break_entry(
        i,
        b,
        r,
        0.25 * rk * dr * vol_i,
        [d[0] * fv, d[1] * fv, d[2] * fv],
        vol_i,
    );
}

/// One evaluation of a plain bond term: clears the families' break logs,
/// runs `chunk(first, f, e)` on the fixed chunks of [`super::CHUNK`] nodes
/// in parallel (`first` the chunk's first node, `f` and `e` its force
/// densities and energies), and returns the energy the breaks carried off
/// ([`carried_energy`]).
pub(super) fn evaluate(
    fams: &[BondFamily],
    force: &mut [Vec3],
    node_energy: &mut [f64],
    chunk: impl Fn(usize, &mut [Vec3], &mut [f64]) + Sync,
) -> f64 {
    use super::CHUNK;
    use rayon::prelude::*;
    for f in fams {
        f.clear_breaks();
    }
    force
        .par_chunks_mut(CHUNK)
        .zip(node_energy.par_chunks_mut(CHUNK))
        .enumerate()
        .for_each(|(ci, (f, e))| chunk(ci * CHUNK, f, e));
    carried_energy(fams)
}

/// The energy the bonds that broke in the evaluation carried off, as the
/// term's jump (negative): both halves of each pair, summed in (family, i,
/// j) order whatever the threads did.
pub(super) fn carried_energy(fams: &[BondFamily]) -> f64 {
    let mut carried = 0.0;
    for f in fams {
        f.sort_breaks();
        carried += f.take_breaks_copy().iter().map(|e| e.energy).sum::<f64>();
    }
    -carried
}

/// Whether stretch `s` breaks a bond of critical stretch `s0`: s > s0, or
/// with the bpm rule |s| > s0 (LAMMPS bond_bpm_spring.cpp compute():
/// `fabs(e) > ecrit`). The force arithmetic does not depend on it.
#[inline(always)]
pub(super) fn over(s: f64, s0: f64, bpm: bool) -> bool {
    (if bpm { s.abs() } else { s }) > s0
}

/// Per-node accumulators in four lanes (x, y, z, energy × lane): bond k of
/// a row goes to lane k mod 4, so the four add chains run in parallel; the
/// lanes are combined in a fixed order at the end of the node. The sum
/// order depends only on the bond lists, never on threads or the CPU.
pub(super) type Lanes = [[f64; 4]; 4];

/// Adds one bond's force factor (applied to d) and energy into lane l.
#[inline(always)]
pub(super) fn add_lane(lanes: &mut Lanes, l: usize, d: [f64; 3], fac: f64, w: f64) {
    lanes[0][l] += d[0] * fac;
    lanes[1][l] += d[1] * fac;
    lanes[2][l] += d[2] * fac;
    lanes[3][l] += w;
}

/// Combines a node's lanes in the fixed order (l0 + l1) + (l2 + l3) and
/// adds them into its force density and (when wanted) energy.
#[inline(always)]
pub(super) fn finish_node(
    lanes: &Lanes,
    fi: &mut Vec3,
    ei: &mut f64,
    vol_i: f64,
    want_energy: bool,
) {
    let sum = |a: [f64; 4]| (a[0] + a[1]) + (a[2] + a[3]);
    *fi += Vec3::new(sum(lanes[0]), sum(lanes[1]), sum(lanes[2]));
    if want_energy {
        *ei += sum(lanes[3]) * vol_i;
    }
}

/// One bond entry, plain: its force factor and energy, after breaking it
/// if it breaks (logging the energy it carries off, its half of the pair
/// energy at the break, `vol_i` · ¼ c ν V_j s L s). Returns (fac, energy)
/// with fac applied to d. A broken entry has the [`crate::model::BROKEN`]
/// parameters: zero force, zero energy, never breaks again.
#[inline(always)]
pub(super) fn one(
    fam: &BondFamily,
    i: usize,
    b: usize,
    d: [f64; 3],
    fl: Flags,
    vol_i: f64,
) -> (f64, f64) {
    let p = fam.table()[fam.current_params()[b].load(Relaxed) as usize];
    let r = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
    let x = r - p.r0;
    let dr = if x.abs() < NEAR_ZERO { 0.0 } else { x };
    let s = dr * p.inv_len;
    let rk = p.coef * s;
    let fac = if r > 0.0 { rk / r } else { 0.0 };
    if fl.allow_breaking && over(s, p.s0, fl.bpm) {
        break_at(fam, (i, b), r, rk, dr, fac, d, vol_i);
        if !fl.lammps {
            return (0.0, 0.0);
        }
    }
    (fac, 0.25 * rk * dr)
}
