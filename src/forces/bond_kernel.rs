//! What the portable bond loop ([`super::bond`]) and its AVX2 twin
//! (`bond_avx2.rs`) share: the flags of an evaluation, the four-lane
//! accumulators, one bond entry's arithmetic (with breaking) and the
//! fixed-order combination of a node's lanes. A leaf: both loops use it,
//! neither uses the other's internals.

use crate::geometry::Vec3;
use crate::model::{BondFamily, BondParams};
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

/// One entry's distance r, dr (|dr| below NEAR_ZERO is 0), stretch s,
/// rk = c ν V_j s and force factor fac = rk/r (Silling 2000; LAMMPS
/// pair_peri_pmb), from its parameters and d = y_j − y_i.
#[inline(always)]
fn terms(p: &BondParams, d: [f64; 3]) -> [f64; 5] {
    let r = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
    let x = r - p.r0;
    let dr = if x.abs() < NEAR_ZERO { 0.0 } else { x };
    let s = dr * p.inv_len;
    let rk = p.coef * s;
    let fac = if r > 0.0 { rk / r } else { 0.0 };
    [r, dr, s, rk, fac]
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
    let [r, dr, s, rk, fac] = terms(&p, d);
    if fl.allow_breaking && over(s, p.s0, fl.bpm) {
        break_at(fam, (i, b), r, rk, dr, fac, d, vol_i);
        if !fl.lammps {
            return (0.0, 0.0);
        }
    }
    (fac, 0.25 * rk * dr)
}

/// One bond of a paired family ([`BondFamily::once`]) from its upper entry
/// b of row i, plain: [`one`]'s factor and energy, which its other entry
/// shares bit for bit; when it breaks, both entries are broken and logged
/// (the other with d_ji = −d_ij and node j's volume, as row j would).
#[inline(always)]
pub(super) fn one_bond(
    fam: &BondFamily,
    i: usize,
    b: usize,
    d: [f64; 3],
    fl: Flags,
    vol: &[f64],
) -> (f64, f64) {
    let p = fam.table()[fam.current_params()[b].load(Relaxed) as usize];
    let [r, dr, s, rk, fac] = terms(&p, d);
    if fl.allow_breaking && over(s, p.s0, fl.bpm) {
        let j = fam.partner(b) as usize;
        break_at(fam, (i, b), r, rk, dr, fac, d, vol[i]);
        let back = [-d[0], -d[1], -d[2]];
        break_at(fam, (j, fam.mate(b)), r, rk, dr, fac, back, vol[j]);
        if !fl.lammps {
            return (0.0, 0.0);
        }
    }
    (fac, 0.25 * rk * dr)
}

/// Four entries' bond vectors (x, y, z rows) and parameters (r0, 1/L,
/// c·ν·V_j, s0 rows), as the four-wide loops hold them.
pub(super) struct Four {
    pub(super) d: [[f64; 4]; 3],
    pub(super) p: [[f64; 4]; 4],
}

/// The arithmetic of [`terms`] on four entries, lane by lane (so that it
/// vectorises): r, dr, s, rk, fac and whether each breaks ([`over`]).
#[inline(always)]
pub(super) fn four(v: &Four, bpm: bool) -> ([[f64; 4]; 5], [bool; 4]) {
    let (d, [r0, inv, coef, s0]) = (&v.d, &v.p);
    let mut t = [[0.0; 4]; 5];
    let mut brk = [false; 4];
    for l in 0..4 {
        let r = (d[0][l] * d[0][l] + d[1][l] * d[1][l] + d[2][l] * d[2][l]).sqrt();
        let x = r - r0[l];
        let dr = if x.abs() < NEAR_ZERO { 0.0 } else { x };
        let s = dr * inv[l];
        brk[l] = over(s, s0[l], bpm);
        let rk = coef[l] * s;
        let fac = if r > 0.0 { rk / r } else { 0.0 };
        (t[0][l], t[1][l], t[2][l], t[3][l], t[4][l]) = (r, dr, s, rk, fac);
    }
    (t, brk)
}

/// Entries `bs` of a family (all of one row, node i at `xi`): their bond
/// vectors and current parameters.
#[inline(always)]
pub(super) fn load4(fam: &BondFamily, bs: usize, xi: Vec3, pos: &[Vec3]) -> Four {
    let mut v = Four {
        d: [[0.0; 4]; 3],
        p: [[0.0; 4]; 4],
    };
    for l in 0..4 {
        let pj = pos[fam.partners()[bs + l] as usize];
        v.d[0][l] = pj.x - xi.x;
        v.d[1][l] = pj.y - xi.y;
        v.d[2][l] = pj.z - xi.z;
        let p = &fam.table()[fam.current_params()[bs + l].load(Relaxed) as usize];
        (v.p[0][l], v.p[1][l], v.p[2][l], v.p[3][l]) = (p.r0, p.inv_len, p.coef, p.s0);
    }
    v
}

/// Per family, its per-entry factors and energies when it is evaluated
/// once per bond (pass 1 of `bond_once.rs` done), else `None`.
pub(super) type Once<'a> = [Option<(&'a [f64], &'a [f64])>];

/// Pass 1's per-entry outputs, written from several threads: each entry
/// by exactly one, the owner of the row of its bond's upper entry (an
/// entry is the upper entry of its bond or its mate's mate, never both),
/// and read only after the pass.
#[derive(Clone, Copy)]
pub(super) struct Out {
    fac: *mut f64,
    w: *mut f64,
    len: usize,
    energy: bool,
}

// SAFETY: the pointers are to two slices the pass holds borrowed
// mutably (bond_once::bond_factors); the writes are to disjoint entries (see
// `Out`), so sharing them between threads is no data race.
unsafe impl Send for Out {}
unsafe impl Sync for Out {}

impl Out {
    /// The outputs into `fac` and `w` (energies; empty when not wanted).
    pub(super) fn new(fac: &mut [f64], w: &mut [f64]) -> Out {
        Out {
            fac: fac.as_mut_ptr(),
            w: w.as_mut_ptr(),
            len: fac.len(),
            energy: !w.is_empty() && w.len() == fac.len(),
        }
    }
    /// Stores bond value (f, e) into entries b and m (its mate).
    #[inline(always)]
    pub(super) fn put(&self, b: usize, m: usize, f: f64, e: f64) {
        assert!(b < self.len && m < self.len);
        // SAFETY: b, m < len, the vectors' length; only this thread writes
        // these entries in this pass (see `Out`); `w` has len entries
        // when `energy`.
        unsafe {
            *self.fac.add(b) = f;
            *self.fac.add(m) = f;
            if self.energy {
                *self.w.add(b) = e;
                *self.w.add(m) = e;
            }
        }
    }
}

/// Pass 1 of `bond_once.rs`, one by one: the bonds of upper entries `bs`
/// of row i (node at `xi`) with [`one_bond`], into both entries (`out`).
#[inline(always)]
pub(super) fn bond_tail(
    fam: &BondFamily,
    (i, xi): (usize, Vec3),
    bs: std::ops::Range<usize>,
    pos: &[Vec3],
    vol: &[f64],
    out: &Out,
    fl: Flags,
) {
    for b in bs {
        let pj = pos[fam.partner(b) as usize];
        let d = [pj.x - xi.x, pj.y - xi.y, pj.z - xi.z];
        let (f, e) = one_bond(fam, i, b, d, fl, vol);
        out.put(b, fam.mate(b), f, e);
    }
}
