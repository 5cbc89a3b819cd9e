//! The one bond loop: the PMB force law, the breaking test and the energy
//! booking of [`super::BondForce`] and [`super::AlphaBondForce`], generic
//! over the breaking [`Rule`] and over the [`Backend`] that loads and
//! computes four entries at a time (`bond_lanes.rs`: portable `[f64; 4]`;
//! AVX2 in `bond_avx2.rs`). Every backend performs the same IEEE operations in
//! the same order (no fused multiply-add), so every rule gives the same
//! bits on every backend; tests/simd_twin.rs compares them byte for byte.
//!
//! The loop takes a row's entries four at a time into four lanes (entry k
//! of a row in lane k mod 4), the row's last one to three as four lanes
//! with the missing ones masked to +0, and combines a node's lanes in the
//! fixed order (l0 + l1) + (l2 + l3): the sum order depends only on the
//! bond lists, never on threads or the CPU. Four of which one breaks are
//! redone one by one with the scalar arithmetic ([`one`], the same law on
//! `f64`), which logs the break.

use super::bond_lanes::{Backend, Lanes, Num};
use crate::base::geometry::Vec3;
use crate::model::{BondFamily, BondStates, ChunkFamily, ChunkMut, RowParams};

/// LAMMPS's NEAR_ZERO (pair_peri.h).
pub(super) const NEAR_ZERO: f64 = 2.2204e-16;

/// The flags of an evaluation the loop reads.
#[derive(Clone, Copy)]
pub(super) struct Flags {
    pub(super) allow_breaking: bool,
    /// LAMMPS's order: a bond still acts in the evaluation it breaks in.
    pub(super) lammps: bool,
    /// LAMMPS bpm/spring's test (`run.break_rule = "bpm"`, validation
    /// only): |s| > s0 breaks, in compression too.
    pub(super) bpm: bool,
    pub(super) want_energy: bool,
}

impl Flags {
    /// The flags of an evaluation.
    pub(super) fn of(ctx: &super::EvalCtx) -> Flags {
        use crate::base::choices::BreakRule;
        Flags {
            allow_breaking: ctx.allow_breaking,
            lammps: ctx.rule == BreakRule::Lammps,
            bpm: ctx.rule == BreakRule::Bpm,
            want_energy: ctx.want_energy,
        }
    }
}

/// The copy of a chunk loop generic over `<R, BPM, ENERGY, BREAKING>` for
/// the rule type `R` and the flags `bpm`, `want_energy` and
/// `allow_breaking` of a [`Flags`]: one copy per combination, so that the
/// loop tests none of them per entry.
macro_rules! copy_for_flags {
    ($f:ident, $r:ty, $fl:expr) => {
        match ($fl.bpm, $fl.want_energy, $fl.allow_breaking) {
            (false, false, false) => $f::<$r, false, false, false>,
            (false, false, true) => $f::<$r, false, false, true>,
            (false, true, false) => $f::<$r, false, true, false>,
            (false, true, true) => $f::<$r, false, true, true>,
            (true, false, false) => $f::<$r, true, false, false>,
            (true, false, true) => $f::<$r, true, false, true>,
            (true, true, false) => $f::<$r, true, true, false>,
            (true, true, true) => $f::<$r, true, true, true>,
        }
    };
}
pub(super) use copy_for_flags;

// The seam to the bonds' changing state: the loop reads an entry's
// current parameter index and breaks an entry only through its row's
// [`RowParams`] (its row's own indices and broken bits, inside its
// chunk's entries only); a chunk
// logs its breaks and starts their separation histories in its own
// [`ChunkFamily`].

/// Breaks the row's entry k (stretch reached at distance r, rk = c ν V_j
/// s, fac = rk/r, d the bond vector): marks it broken and logs in the
/// row's chunk the energy it carries off, its half of the pair energy,
/// vol_i · ¼ rk dr, and its force on node i, and starts its separation
/// history at r.
#[inline(always)]
pub(super) fn break_at(
    row: &mut Row<'_>,
    k: usize,
    r: f64,
    rk: f64,
    dr: f64,
    fac: f64,
    d: [f64; 3],
) {
    let (b, vol_i) = (row.start + k, row.vol_i);
    let fv = fac * vol_i;
    let ev = row.fam.break_event(
        (row.i, b),
        r,
        0.25 * rk * dr * vol_i,
        [d[0] * fv, d[1] * fv, d[2] * fv],
        vol_i,
    );
    row.cur.mark_broken(k);
    row.out.set_separation_bits(b, r.to_bits());
    row.out.log_break(ev);
}

/// The energy the bonds that broke in the evaluation carried off, as the
/// term's jump (negative): both halves of each pair, summed in (family, i,
/// j) order whatever the threads did. Each family's log is its chunks'
/// logs in chunk order, each chunk's in row order and each row's in
/// entry order, rows sorted by partner: so sorted by (i, j).
pub(super) fn carried_energy(states: &BondStates) -> f64 {
    let mut carried = 0.0;
    for f in 0..states.families() {
        debug_assert!(states
            .breaks(f)
            .zip(states.breaks(f).skip(1))
            .all(|(a, b)| (a.i, a.j) <= (b.i, b.j)));
        carried += states.breaks(f).map(|e| e.energy).sum::<f64>();
    }
    -carried
}

/// What one bond entry's length gives: r = |y_j − y_i|, dr = r − |ξ|
/// (|dr| < [`NEAR_ZERO`] taken as 0, as LAMMPS does) and the stretch
/// s = dr · (1/L) with 1/L stored (Silling 2000; LAMMPS pair_peri_pmb).
#[derive(Clone, Copy)]
pub(super) struct Stretch<V> {
    pub(super) r: V,
    pub(super) dr: V,
    pub(super) s: V,
}

/// The stretch of bond vector `d` with reference length `r0` and 1/L
/// `inv` (Silling 2000; pair_peri_pmb).
#[inline(always)]
pub(super) fn stretch<V: Num>(d: [V; 3], r0: V, inv: V) -> Stretch<V> {
    let r = d[0]
        .mul(d[0])
        .add(d[1].mul(d[1]))
        .add(d[2].mul(d[2]))
        .sqrt();
    let dr = r.sub(r0).dead_zone(NEAR_ZERO);
    Stretch {
        r,
        dr,
        s: dr.mul(inv),
    }
}

/// The force of a bond of stretch `st` and coefficient c ν V_j `coef`:
/// (rk, fac, w) with rk = c ν V_j s, fac = rk/r the factor applied to the
/// bond vector (f_ij = c ν V_j s ê_ij, Silling 2000) and w = ¼ rk dr the
/// entry's energy per unit volume of node i (half of the pair's
/// micropotential ½ c s² |ξ| V_i V_j, over V_i).
#[inline(always)]
pub(super) fn force<V: Num>(st: &Stretch<V>, coef: V) -> (V, V, V) {
    let rk = coef.mul(st.s);
    let fac = rk.div_where_positive(st.r);
    (rk, fac, V::splat(0.25).mul(rk).mul(st.dr))
}

/// Whether stretch `s` breaks a bond whose critical stretch is `s0`:
/// s > s0, or with the bpm rule |s| > s0 (LAMMPS bond_bpm_spring.cpp
/// compute(): `fabs(e) > ecrit`).
#[inline(always)]
pub(super) fn tested<V: Num>(s: V, bpm: bool) -> V {
    if bpm {
        s.abs()
    } else {
        s
    }
}

/// A breaking rule: the critical stretches the loop tests entries against,
/// and what it keeps per node from their stretches.
pub(super) trait Rule: Sync {
    /// What the rule keeps per node over its bonds (nothing for a fixed
    /// threshold).
    type Node: Copy + Default + Send + Sync;
    /// The critical stretches of four entries of row i: their partners
    /// `js`, current parameter indices `cur`, their parameters' s0 `s0`.
    fn limits<V: Lanes>(&self, i: usize, js: [u32; 4], cur: [u32; 4], s0: V) -> V;
    /// Sees the stretches `s` of the first `valid` of four entries (their
    /// current parameter indices `cur`, parameters' s0 `s0`), in row order.
    fn observe<V: Lanes>(&self, cur: [u32; 4], s0: V, s: V, valid: usize, node: &mut Self::Node);
    /// Takes every node's value at the end of the evaluation.
    fn finish(&mut self, nodes: &[Self::Node]);
}

/// The fixed threshold: an entry breaks when its stretch passes its
/// parameters' s0 (the broken bond's is infinite).
pub(super) struct Fixed;

impl Rule for Fixed {
    type Node = ();
    #[inline(always)]
    fn limits<V: Lanes>(&self, _: usize, _: [u32; 4], _: [u32; 4], s0: V) -> V {
        s0
    }
    #[inline(always)]
    fn observe<V: Lanes>(&self, _: [u32; 4], _: V, _: V, _: usize, _: &mut ()) {}
    #[inline(always)]
    fn finish(&mut self, _: &[()]) {}
}

/// The row being summed: node i (at `xi`, of volume `vol_i`) in one
/// family, its entries `start..start + n` and their current parameter
/// indices `cur`, its chunk's state of the family `out`.
pub(super) struct Row<'a> {
    pub(super) fam: &'a BondFamily,
    pub(super) out: &'a mut ChunkFamily,
    pub(super) cur: RowParams<'a>,
    pub(super) i: usize,
    pub(super) start: usize,
    pub(super) n: usize,
    pub(super) xi: Vec3,
    pub(super) fl: Flags,
    pub(super) vol_i: f64,
}

/// The accumulators of a node: force x, y, z and energy, four lanes each.
pub(super) type Acc<V> = [V; 4];

/// Adds one entry's force factor (applied to d) and energy into lane l.
#[inline(always)]
fn add_lane(lanes: &mut [[f64; 4]; 4], l: usize, d: [f64; 3], fac: f64, w: f64) {
    lanes[0][l] += d[0] * fac;
    lanes[1][l] += d[1] * fac;
    lanes[2][l] += d[2] * fac;
    lanes[3][l] += w;
}

/// The row's entry k, scalar: its force factor and energy, after
/// breaking it if its stretch passes `limit` (logging the energy it
/// carries off). A broken entry has the [`crate::model::BROKEN`]
/// parameters: zero force, zero energy, never breaks again.
#[inline(always)]
fn one(row: &mut Row<'_>, k: usize, cur: u32, d: [f64; 3], limit: f64) -> (f64, f64) {
    let fl = row.fl;
    let p = row.fam.table()[cur as usize];
    let st = stretch(d, p.r0, p.inv_len);
    let (rk, fac, w) = force(&st, p.coef);
    if fl.allow_breaking && tested(st.s, fl.bpm) > limit {
        break_at(row, k, st.r, rk, st.dr, fac, d);
        if !fl.lammps {
            return (0.0, 0.0);
        }
    }
    (fac, w)
}

/// The row's entries k0..k0 + valid one by one ([`one`]), entry k0 + l
/// into lane l (k0 is a multiple of four); `d` their bond vectors and
/// `limit` their critical stretches as lanes.
#[inline(always)]
fn plain<V: Lanes>(
    row: &mut Row<'_>,
    k0: usize,
    cur: [u32; 4],
    (d, limit): ([V; 3], V),
    acc: &mut Acc<V>,
) {
    let [dx, dy, dz] = d.map(V::to_array);
    let limit = limit.to_array();
    let mut l4 = acc.map(V::to_array);
    for l in 0..(row.n - k0).min(4) {
        let dl = [dx[l], dy[l], dz[l]];
        let (fac, w) = one(row, k0 + l, cur[l], dl, limit[l]);
        add_lane(&mut l4, l, dl, fac, w);
    }
    *acc = l4.map(V::from_array);
}

/// Four entries of the row from its entry k0 on (with `MASKED` the first
/// `valid`, the others copies of the row's last entry whose terms are
/// masked to +0: adding +0 leaves a lane's bits, since a lane starts at +0
/// and a sum is −0 only when both terms are), added into `acc`.
///
/// # Safety
/// [`Backend::load`]'s, for the row's partners and parameter indices.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
unsafe fn four<
    B: Backend,
    R: Rule,
    const MASKED: bool,
    const BPM: bool,
    const ENERGY: bool,
    const BREAKING: bool,
    const LOADS: bool,
>(
    row: &mut Row<'_>,
    (rule, node): (&R, &mut R::Node),
    (pos, partners): (&[Vec3], &[u32]),
    xi: &[B::V; 3],
    k0: usize,
    valid: usize,
    acc: &mut Acc<B::V>,
) {
    let entry = |l: usize| k0 + if MASKED { l.min(valid - 1) } else { l };
    let js: [u32; 4] = std::array::from_fn(|l| partners[entry(l)]);
    let cur: [u32; 4] = std::array::from_fn(|l| row.cur.current(entry(l)));
    // SAFETY: the caller's contract for the row's entries.
    let ([px, py, pz], [r0, inv, coef, s0]) =
        unsafe { B::load::<LOADS>(pos, row.fam.table(), js, cur) };
    let d = [px.sub(xi[0]), py.sub(xi[1]), pz.sub(xi[2])];
    let st = stretch(d, r0, inv);
    let limit = rule.limits(row.i, js, cur, s0);
    rule.observe(cur, s0, st.s, valid, node);
    if BREAKING && tested(st.s, BPM).gt_mask(limit) & ((1 << valid) - 1) != 0 {
        // Rare: these four one by one (same arithmetic, same lanes).
        plain(row, k0, cur, (d, limit), acc);
        return;
    }
    let (_, mut fac, mut w) = force(&st, coef);
    if MASKED {
        (fac, w) = (fac.keep(valid), w.keep(valid));
    }
    acc[0] = acc[0].add(d[0].mul(fac));
    acc[1] = acc[1].add(d[1].mul(fac));
    acc[2] = acc[2].add(d[2].mul(fac));
    if ENERGY {
        // The energy lanes are read only when energies are wanted.
        acc[3] = acc[3].add(w);
    }
}

/// The row's entries, added into `acc`: four at a time, the last one to
/// three masked.
///
/// # Safety
/// [`Backend::load`]'s for every entry of the row: its partners below
/// `pos.len()` with `pos.len() × 3 < 2³¹` (a [`BondFamily`] of
/// `pos.len()` nodes) and its parameter indices inside the table.
#[inline(always)]
pub(super) unsafe fn row<
    B: Backend,
    R: Rule,
    const BPM: bool,
    const ENERGY: bool,
    const BREAKING: bool,
>(
    row: &mut Row<'_>,
    rule: (&R, &mut R::Node),
    pos: &[Vec3],
    acc: &mut Acc<B::V>,
) {
    let fam = row.fam;
    let partners = &fam.partners()[row.start..row.start + row.n];
    // Two copies of the loop, so that the loads' check is not a branch
    // per four entries.
    if B::row_loads(partners, pos.len()) {
        // SAFETY: the caller's contract, and row_loads's answer.
        unsafe { row_body::<B, R, BPM, ENERGY, BREAKING, true>(row, rule, pos, acc) }
    } else {
        // SAFETY: the caller's contract.
        unsafe { row_body::<B, R, BPM, ENERGY, BREAKING, false>(row, rule, pos, acc) }
    }
}

/// [`row`]'s loop; `LOADS` is [`Backend::row_loads`]'s answer.
///
/// # Safety
/// As for [`row`]; with `LOADS`, every partner of the row below
/// `pos.len() − 1`.
#[inline(always)]
unsafe fn row_body<
    B: Backend,
    R: Rule,
    const BPM: bool,
    const ENERGY: bool,
    const BREAKING: bool,
    const LOADS: bool,
>(
    row: &mut Row<'_>,
    (rule, node): (&R, &mut R::Node),
    pos: &[Vec3],
    acc: &mut Acc<B::V>,
) {
    let (n, fam) = (row.n, row.fam);
    let partners = &fam.partners()[row.start..row.start + n];
    let src = (pos, partners);
    let xi = [row.xi.x, row.xi.y, row.xi.z].map(B::V::splat);
    let mut k = 0;
    while k + 4 <= n {
        // SAFETY: entries k..k + 4 of the row, the caller's contract.
        unsafe {
            four::<B, R, false, BPM, ENERGY, BREAKING, LOADS>(
                row,
                (rule, node),
                src,
                &xi,
                k,
                4,
                acc,
            )
        };
        k += 4;
    }
    if k < n {
        // SAFETY: entries k..n of the row, the caller's contract.
        unsafe {
            four::<B, R, true, BPM, ENERGY, BREAKING, LOADS>(
                row,
                (rule, node),
                src,
                &xi,
                k,
                n - k,
                acc,
            )
        };
    }
}

/// The forces of the nodes `first..first + f.len()` (and their rule's
/// values `nodes`) with the backend `B`, the rule `R` and the flags as
/// constants, breaking entries and logging their breaks in `st`, their
/// chunk's state.
///
/// # Safety
/// As for [`row`], for every family: its node count `pos.len()`, and
/// `pos.len() × 3 < 2³¹` ([`super::bond::assert_contract`]); every
/// current parameter index of `st` inside its family's table
/// (`assert_indices` in `bond.rs`).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(super) unsafe fn nodes<
    B: Backend,
    R: Rule,
    const BPM: bool,
    const ENERGY: bool,
    const BREAKING: bool,
>(
    (fams, vol, pos): (&[BondFamily], &[f64], &[Vec3]),
    rule: &R,
    fl: Flags,
    first: usize,
    (f, e, nodes): (&mut [Vec3], &mut [f64], &mut [R::Node]),
    st: &mut ChunkMut<'_>,
) {
    let (outs, params) = st.split();
    for (k, ((fi, ei), node)) in f
        .iter_mut()
        .zip(e.iter_mut())
        .zip(nodes.iter_mut())
        .enumerate()
    {
        let i = first + k;
        let mut acc = [B::V::splat(0.0); 4];
        for ((fam, out), cp) in fams.iter().zip(outs.iter_mut()).zip(params.iter_mut()) {
            let start = fam.offsets()[i] as usize;
            let n = fam.offsets()[i + 1] as usize - start;
            let mut r = Row {
                fam,
                out,
                cur: cp.row(fam, start, start + n),
                i,
                start,
                n,
                xi: pos[i],
                fl,
                vol_i: vol[i],
            };
            // SAFETY: the caller's contract.
            unsafe { row::<B, R, BPM, ENERGY, BREAKING>(&mut r, (rule, node), pos, &mut acc) };
        }
        let [x, y, z, w] = acc.map(<B::V as Lanes>::to_array);
        let sum = |a: [f64; 4]| (a[0] + a[1]) + (a[2] + a[3]);
        *fi += Vec3::new(sum(x), sum(y), sum(z));
        if ENERGY {
            *ei += sum(w) * vol[i];
        }
    }
}
