//! The PMB bond loop of [`super::bond`] written with AVX2 intrinsics: four
//! bonds at a time, partner positions and bond parameters loaded as rows of
//! four doubles and transposed (no gathers, which are slow on AMD Zen), the
//! same IEEE operations in the same order as the portable loop (no fused
//! multiply-add), so both give the same bits.

use super::bond_kernel::{add_lane, copy_for_flags, finish_node, one, Flags, Lanes, NEAR_ZERO};
use crate::geometry::Vec3;
use crate::model::{BondFamily, BondParams};
use std::arch::x86_64::*;
use std::sync::atomic::Ordering::Relaxed;

/// The bonds of a row (node i in one family), added into the lanes: four
/// entries at a time, loaded and transposed ([`load_four`]) and computed
/// with the operations of the portable loop in its order ([`four`]); the
/// row's last n mod 4 as four lanes with the missing ones masked; four of
/// which one breaks one by one ([`plain`]). The energy lane is summed only
/// when energies are wanted.
///
/// # Safety
/// The CPU must support AVX2; every partner index of the family must be
/// below `pos.len()`, with `pos.len() × 3 < 2³¹`, and every parameter index
/// below `fam.table().len()` (a [`BondFamily`] guarantees its partners are
/// below its node count and its parameter indices inside its table; the
/// caller asserts the node count equals `pos.len()`).
#[target_feature(enable = "avx2")]
unsafe fn row<const BPM: bool, const ENERGY: bool, const BREAKING: bool>(
    ctx: &RowCtx<'_>,
    pos: &[Vec3],
    lanes: &mut [__m256d; 4],
) {
    let (fam, start) = (ctx.fam, ctx.start);
    let end = fam.offsets()[ctx.i + 1];
    let n = end - start;
    // Whether the four-double loads need no check per four (row_loads);
    // the two cases are two copies of the loop, so that the check is not
    // a branch per four entries.
    if row_loads(fam, start, end, pos.len()) {
        // SAFETY: the caller's contract, and row_loads's answer.
        unsafe { row_body::<BPM, ENERGY, BREAKING, true>(ctx, pos, n, lanes) }
    } else {
        // SAFETY: the caller's contract.
        unsafe { row_body::<BPM, ENERGY, BREAKING, false>(ctx, pos, n, lanes) }
    }
}

/// [`row`]'s loop over the row's `n` entries; `LOADS` is
/// [`row_loads`]'s answer for the row.
///
/// # Safety
/// As for [`row`]; with `LOADS`, every partner of the row below
/// `pos.len() − 1`.
#[target_feature(enable = "avx2")]
#[inline]
unsafe fn row_body<const BPM: bool, const ENERGY: bool, const BREAKING: bool, const LOADS: bool>(
    ctx: &RowCtx<'_>,
    pos: &[Vec3],
    n: usize,
    lanes: &mut [__m256d; 4],
) {
    let (fam, xi, start) = (ctx.fam, ctx.xi, ctx.start);
    let end = start + n;
    // Checked slices: the row's entries exist; the raw pointers below read
    // at most n of them (u32 and AtomicU32 have the layout of i32).
    let partner_ptr = fam.partners()[start..end].as_ptr() as *const i32;
    let param_ptr = fam.current_params()[start..end].as_ptr() as *const i32;
    let c = Consts {
        xi: [
            _mm256_set1_pd(xi.x),
            _mm256_set1_pd(xi.y),
            _mm256_set1_pd(xi.z),
        ],
        near: _mm256_set1_pd(NEAR_ZERO),
        quarter: _mm256_set1_pd(0.25),
        abs_mask: _mm256_castsi256_pd(_mm256_set1_epi64x(0x7fff_ffff_ffff_ffff)),
    };
    let mut k = 0;
    while k + 4 <= n {
        // SAFETY: k + 4 <= n, so the four partners and parameter indices
        // at k read entries of this row; the partners are below pos.len()
        // (3 × pos.len() < 2³¹) and the parameter indices inside the table
        // — the caller's contract, see `# Safety`.
        let loaded = unsafe {
            load_four(
                pos,
                fam.table(),
                (partner_ptr.add(k), LOADS),
                param_ptr.add(k),
            )
        };
        if let Some(d) = four::<false, BPM, ENERGY, BREAKING>(&c, loaded, 4, lanes) {
            // Rare: these four one by one (same arithmetic, same lanes).
            let [ax, ay, az] = spill(&d);
            plain(ctx, k..k + 4, |k| [ax[k % 4], ay[k % 4], az[k % 4]], lanes);
        }
        k += 4;
    }
    if k < n {
        // The last one to three: four lanes, the missing ones a copy of
        // the row's last entry whose terms are masked to ±0 (adding ±0
        // leaves a lane's bits: a lane starts at +0 and a sum is −0 only
        // when both terms are).
        let valid = n - k;
        let (js, qs) = tail_four(fam, start + k, valid);
        // SAFETY: js and qs are four entries of this row, in bounds by the
        // caller's contract.
        let loaded = unsafe { load_four(pos, fam.table(), (js.as_ptr(), LOADS), qs.as_ptr()) };
        if let Some(d) = four::<true, BPM, ENERGY, BREAKING>(&c, loaded, valid, lanes) {
            let [ax, ay, az] = spill(&d);
            plain(ctx, k..n, |e| [ax[e - k], ay[e - k], az[e - k]], lanes);
        }
    }
}

/// The partners and parameter indices of the `valid` (1 to 3) entries of
/// a family from `first` on, as four: the missing ones copies of the last
/// (their terms are masked by the caller). Used by this loop and the f32
/// one for a row's last entries.
#[inline]
pub(super) fn tail_four(fam: &BondFamily, first: usize, valid: usize) -> ([i32; 4], [i32; 4]) {
    let entry = |l: usize| first + l.min(valid - 1);
    let params = fam.current_params();
    (
        std::array::from_fn(|l| fam.partner(entry(l)) as i32),
        std::array::from_fn(|l| params[entry(l)].load(Relaxed) as i32),
    )
}

/// A row's constants: node i's position, NEAR_ZERO, ¼ and the mask of |x|.
struct Consts {
    xi: [__m256d; 3],
    near: __m256d,
    quarter: __m256d,
    abs_mask: __m256d,
}

/// Four entries of a row, from their partners' positions and parameters
/// (r0, 1/L, c·ν·V_j, s0) as [`load_four`] gives them: the portable loop's
/// operations in its order, lane l into accumulator lane l. With `MASKED`
/// only the first `valid` lanes are summed, the others add ±0. Returns the
/// four bond vectors, unsummed, when one of the summed entries breaks (for
/// [`plain`]), else `None`.
#[target_feature(enable = "avx2")]
#[inline]
fn four<const MASKED: bool, const BPM: bool, const ENERGY: bool, const BREAKING: bool>(
    c: &Consts,
    ([px, py, pz], [r0, inv, coef, s0]): ([__m256d; 3], [__m256d; 4]),
    valid: usize,
    lanes: &mut [__m256d; 4],
) -> Option<[__m256d; 3]> {
    let zero = _mm256_setzero_pd();
    let dx = _mm256_sub_pd(px, c.xi[0]);
    let dy = _mm256_sub_pd(py, c.xi[1]);
    let dz = _mm256_sub_pd(pz, c.xi[2]);
    let r2 = _mm256_add_pd(
        _mm256_add_pd(_mm256_mul_pd(dx, dx), _mm256_mul_pd(dy, dy)),
        _mm256_mul_pd(dz, dz),
    );
    let r = _mm256_sqrt_pd(r2);
    let x = _mm256_sub_pd(r, r0);
    let tiny = _mm256_cmp_pd::<_CMP_LT_OQ>(_mm256_and_pd(x, c.abs_mask), c.near);
    let dr = _mm256_blendv_pd(x, zero, tiny);
    let s = _mm256_mul_pd(dr, inv);
    // The bpm rule tests |s| (bond_kernel::over); the force uses s.
    let s_test = if BPM { _mm256_and_pd(s, c.abs_mask) } else { s };
    let summed = if MASKED { (1 << valid) - 1 } else { 0xf };
    let over = _mm256_movemask_pd(_mm256_cmp_pd::<_CMP_GT_OQ>(s_test, s0)) & summed;
    if BREAKING && over != 0 {
        return Some([dx, dy, dz]);
    }
    let mut rk = _mm256_mul_pd(coef, s);
    let mut pos_r = _mm256_cmp_pd::<_CMP_GT_OQ>(r, zero);
    let mut dr = dr;
    if MASKED {
        let keep = _mm256_castsi256_pd(_mm256_cmpgt_epi64(
            _mm256_set1_epi64x(valid as i64),
            _mm256_setr_epi64x(0, 1, 2, 3),
        ));
        rk = _mm256_and_pd(rk, keep);
        dr = _mm256_and_pd(dr, keep);
        pos_r = _mm256_and_pd(pos_r, keep);
    }
    let fac = _mm256_and_pd(_mm256_div_pd(rk, r), pos_r);
    lanes[0] = _mm256_add_pd(lanes[0], _mm256_mul_pd(dx, fac));
    lanes[1] = _mm256_add_pd(lanes[1], _mm256_mul_pd(dy, fac));
    lanes[2] = _mm256_add_pd(lanes[2], _mm256_mul_pd(dz, fac));
    if ENERGY {
        // The energy lane is read only when energies are wanted
        // (finish_node), so it is summed only then.
        lanes[3] = _mm256_add_pd(lanes[3], _mm256_mul_pd(_mm256_mul_pd(c.quarter, rk), dr));
    }
    None
}

/// The positions (x, y, z) of the four partners whose indices are at
/// `partners`.
///
/// # Safety
/// AVX2 present; `partners` points at four readable i32, each below
/// `pos.len()`, and `pos.len() × 3 < 2³¹`.
#[target_feature(enable = "avx2")]
#[inline]
unsafe fn gather_positions(pos: &[Vec3], partners: *const i32) -> [__m256d; 3] {
    let pbase = pos.as_ptr() as *const f64;
    // SAFETY: the four indices are readable (the caller's contract); each
    // j < pos.len(), so the gathers at 3j (+1, +2) read inside `pos` (Vec3
    // is three packed f64, 3j < 2³¹).
    unsafe {
        let j = _mm_loadu_si128(partners as *const __m128i);
        let j3 = _mm_mullo_epi32(j, _mm_set1_epi32(3));
        [
            _mm256_i32gather_pd::<8>(pbase, j3),
            _mm256_i32gather_pd::<8>(pbase.add(1), j3),
            _mm256_i32gather_pd::<8>(pbase.add(2), j3),
        ]
    }
}

/// The positions (x, y, z) and parameters (r0, 1/L, c·ν·V_j, s0) of the
/// four entries whose partners are at `partners` and parameter indices at
/// `params` ([`positions_four`], [`load_params`]).
///
/// # Safety
/// AVX2 present; `partners` and `params` point at four readable i32 each,
/// the partners below `pos.len()` with `pos.len() × 3 < 2³¹`, the
/// parameter indices below `table.len()`.
#[target_feature(enable = "avx2")]
#[inline]
unsafe fn load_four(
    pos: &[Vec3],
    table: &[BondParams],
    (partners, loads): (*const i32, bool),
    params: *const i32,
) -> ([__m256d; 3], [__m256d; 4]) {
    // SAFETY: the caller's contract is that of both loads.
    unsafe {
        (
            positions_four(pos, partners, loads),
            load_params(table, params),
        )
    }
}

/// Whether every partner of the row `start..end` is below `len − 1`, so
/// that [`load_positions`] may load each as four doubles without a check
/// per four: the row's last partner is its largest, since every row is
/// sorted by partner (`FamilyBuilder::push_row`, through which every
/// family is built, sorts it, and rows never change after).
#[inline]
pub(super) fn row_loads(fam: &BondFamily, start: usize, end: usize, len: usize) -> bool {
    debug_assert!(fam.partners()[start..end].windows(2).all(|w| w[0] <= w[1]));
    end > start && (fam.partner(end - 1) as usize) + 1 < len
}

/// The positions (x, y, z) of the four partners whose indices are at
/// `partners`: loaded and transposed ([`load_positions`]), gathered
/// instead when a partner is the last node; `loads` (from [`row_loads`]:
/// no partner of the row is the last node) skips the check.
///
/// # Safety
/// AVX2 present; `partners` points at four readable i32, each below
/// `pos.len()`, and `pos.len() × 3 < 2³¹`; with `loads`, each below
/// `pos.len() − 1`.
#[target_feature(enable = "avx2")]
#[inline]
pub(super) unsafe fn positions_four(
    pos: &[Vec3],
    partners: *const i32,
    loads: bool,
) -> [__m256d; 3] {
    // Partners below `below` can be loaded as four doubles (x, y, z and
    // the next node's x): every node but the last.
    let below = pos.len().saturating_sub(1);
    // SAFETY: the caller's contract; load_positions gets only partners
    // below pos.len() − 1, as it requires.
    unsafe {
        let js = partners as *const u32;
        let js = [*js, *js.add(1), *js.add(2), *js.add(3)];
        if loads || js.iter().all(|&j| (j as usize) < below) {
            load_positions(pos, js)
        } else {
            gather_positions(pos, partners)
        }
    }
}

/// The positions (x, y, z) of the partners `js`, each loaded as four
/// doubles (its x, y, z and the next node's x) and transposed: the same
/// values as [`gather_positions`] with plain loads.
///
/// # Safety
/// AVX2 present; every j in `js` below `pos.len() − 1`, so that the
/// double after its z (the next node's x) is inside `pos`.
#[target_feature(enable = "avx2")]
#[inline]
unsafe fn load_positions(pos: &[Vec3], js: [u32; 4]) -> [__m256d; 3] {
    let pbase = pos.as_ptr() as *const f64;
    // SAFETY: j + 1 < pos.len(), so the doubles 3j..3j + 4 lie inside
    // `pos` (Vec3 is three packed f64).
    let row = |j: u32| unsafe { _mm256_loadu_pd(pbase.add(3 * j as usize)) };
    let (a, b, c, d) = (row(js[0]), row(js[1]), row(js[2]), row(js[3]));
    // [x0 x1 z0 z1], [y0 y1 _ _], [x2 x3 z2 z3], [y2 y3 _ _]
    let (ab_lo, ab_hi) = (_mm256_unpacklo_pd(a, b), _mm256_unpackhi_pd(a, b));
    let (cd_lo, cd_hi) = (_mm256_unpacklo_pd(c, d), _mm256_unpackhi_pd(c, d));
    [
        _mm256_permute2f128_pd::<0x20>(ab_lo, cd_lo),
        _mm256_permute2f128_pd::<0x20>(ab_hi, cd_hi),
        _mm256_permute2f128_pd::<0x31>(ab_lo, cd_lo),
    ]
}

/// The parameters (r0, 1/L, c·ν·V_j, s0) of the four entries whose
/// parameter indices are at `params`: each table row (32 bytes) loaded
/// whole and the four transposed (what four gathers would give).
///
/// # Safety
/// AVX2 present; `params` points at four readable i32, each below
/// `table.len()`.
#[target_feature(enable = "avx2")]
#[inline]
unsafe fn load_params(table: &[BondParams], params: *const i32) -> [__m256d; 4] {
    let tbase = table.as_ptr() as *const f64;
    // SAFETY: the four indices are readable and each q < table.len() (the
    // caller's contract), so the four doubles at 4q are row q of the table
    // (BondParams is repr(C), four f64).
    let row = |l: usize| unsafe { _mm256_loadu_pd(tbase.add(4 * *params.add(l) as usize)) };
    let (a, b, c, d) = (row(0), row(1), row(2), row(3));
    // [r0 r0 coef coef] and [inv inv s0 s0] of entries 0, 1 and of 2, 3.
    let (ab_lo, ab_hi) = (_mm256_unpacklo_pd(a, b), _mm256_unpackhi_pd(a, b));
    let (cd_lo, cd_hi) = (_mm256_unpacklo_pd(c, d), _mm256_unpackhi_pd(c, d));
    [
        _mm256_permute2f128_pd::<0x20>(ab_lo, cd_lo),
        _mm256_permute2f128_pd::<0x20>(ab_hi, cd_hi),
        _mm256_permute2f128_pd::<0x31>(ab_lo, cd_lo),
        _mm256_permute2f128_pd::<0x31>(ab_hi, cd_hi),
    ]
}

/// The row being summed: node i (at `xi`, of volume `vol_i`) in one
/// family, whose entries begin at `start`.
struct RowCtx<'a> {
    fam: &'a BondFamily,
    i: usize,
    start: usize,
    xi: Vec3,
    fl: Flags,
    vol_i: f64,
}

/// Entries `start + k`, k in `ks`, of a row one by one with the plain
/// arithmetic of [`one`] (breaking included), entry k into lane k mod 4 as
/// in the portable loop; `d(k)` is the entry's y_j − y_i.
#[target_feature(enable = "avx2")]
#[inline]
fn plain(
    ctx: &RowCtx<'_>,
    ks: std::ops::Range<usize>,
    d: impl Fn(usize) -> [f64; 3],
    lanes: &mut [__m256d; 4],
) {
    let mut l4: Lanes = spill(lanes);
    for k in ks {
        let dk = d(k);
        let (fac, w) = one(ctx.fam, ctx.i, ctx.start + k, dk, ctx.fl, ctx.vol_i);
        add_lane(&mut l4, k % 4, dk, fac, w);
    }
    for (c, lane) in l4.iter().enumerate() {
        // SAFETY: loading a local array of 4 f64.
        lanes[c] = unsafe { _mm256_loadu_pd(lane.as_ptr()) };
    }
}

/// Registers stored into arrays of 4 f64, lane by lane.
#[target_feature(enable = "avx2")]
#[inline]
pub(super) fn spill<const N: usize>(regs: &[__m256d; N]) -> [[f64; 4]; N] {
    let mut out = [[0.0; 4]; N];
    for (c, lane) in out.iter_mut().enumerate() {
        // SAFETY: storing a register into a local array of 4 f64.
        unsafe { _mm256_storeu_pd(lane.as_mut_ptr(), regs[c]) };
    }
    out
}

/// A bond loop over the nodes `first..first + f.len()`: [`chunk`] with
/// its flags fixed.
pub(super) type ChunkFn =
    unsafe fn(&[BondFamily], &[f64], &[Vec3], usize, &mut [Vec3], &mut [f64], Flags);

/// The copy of [`chunk`] for the flags `bpm`, `want_energy` and
/// `allow_breaking` of `fl`: one copy per combination, so that the loop
/// tests none of them per four entries.
pub(super) fn chunk_for(fl: Flags) -> ChunkFn {
    copy_for_flags!(chunk, fl)
}

/// The bond forces of the nodes `first..first + f.len()`, with the flags
/// `bpm`, `want_energy` and `allow_breaking` of `fl` as the constants
/// `BPM`, `ENERGY` and `BREAKING` (take it from [`chunk_for`]).
///
/// # Safety
/// As for [`row`]: AVX2 present; every family's partners below
/// `pos.len()` (its node count equals `pos.len()`), `pos.len() × 3 < 2³¹`.
#[target_feature(enable = "avx2")]
unsafe fn chunk<const BPM: bool, const ENERGY: bool, const BREAKING: bool>(
    fams: &[BondFamily],
    vol: &[f64],
    pos: &[Vec3],
    first: usize,
    f: &mut [Vec3],
    e: &mut [f64],
    fl: Flags,
) {
    debug_assert_eq!(
        (fl.bpm, fl.want_energy, fl.allow_breaking),
        (BPM, ENERGY, BREAKING)
    );
    for (k, (fi, ei)) in f.iter_mut().zip(e.iter_mut()).enumerate() {
        let i = first + k;
        let xi = pos[i];
        let mut lanes = [_mm256_setzero_pd(); 4];
        for fam in fams {
            let ctx = RowCtx {
                fam,
                i,
                start: fam.offsets()[i],
                xi,
                fl,
                vol_i: vol[i],
            };
            // SAFETY: the caller's contract (AVX2, the family's indices
            // in bounds for `pos`) is row's.
            unsafe { row::<BPM, ENERGY, BREAKING>(&ctx, pos, &mut lanes) };
        }
        let l4: Lanes = spill(&lanes);
        finish_node(&l4, fi, ei, vol[i], ENERGY);
    }
}
