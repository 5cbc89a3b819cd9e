//! The reduced-precision bond loop of [`super::bond_f32`] with AVX2
//! intrinsics: eight entries at a time. The partners' positions are
//! loaded four at a time in f64 ([`positions_four`]), the bond vectors
//! taken in f64 and rounded to f32; the eight parameter rows (16 bytes
//! each) are loaded and transposed; length, stretch and factor are computed
//! in f32 on eight lanes; the factor is widened back to f64 and the forces
//! summed in the f64 loop's four lanes, entries k..k+4 then k+4..k+8. The
//! same IEEE operations in the same order as the portable loop (no fused
//! multiply-add), so both give the same bits.

use super::bond_avx2::{positions_four, row_loads, spill, tail_four};
use super::bond_f32::{one32, Table32, NEAR_ZERO_F32};
use super::bond_kernel::{add_lane, copy_for_flags, finish_node, Flags, Lanes};
use crate::geometry::Vec3;
use crate::model::BondFamily;
use std::arch::x86_64::*;

/// The row being summed: node i (at `xi`, of volume `vol_i`) in one
/// family, whose entries begin at `start`.
struct RowCtx<'a> {
    fam: &'a BondFamily,
    table: &'a Table32,
    i: usize,
    start: usize,
    xi: Vec3,
    fl: Flags,
    vol_i: f64,
}

/// Eight bond vectors, in f64 (components, entries k..k+4 and k+4..k+8)
/// and rounded to f32 (components, eight lanes).
struct Eight {
    lo: [__m256d; 3],
    hi: [__m256d; 3],
    d32: [__m256; 3],
}

/// The bond vectors of the entries whose partners are at `lo` (four, the
/// first half) and `hi` (four, the second half).
///
/// # Safety
/// AVX2 present; `lo` and `hi` point at four readable i32 each, each below
/// `pos.len()`, and `pos.len() × 3 < 2³¹`; with `loads`, each below
/// `pos.len() − 1` ([`positions_four`]).
#[target_feature(enable = "avx2")]
#[inline]
unsafe fn eight(
    pos: &[Vec3],
    xi: [__m256d; 3],
    (lo, hi): (*const i32, *const i32),
    loads: bool,
) -> Eight {
    // SAFETY: the caller's contract, for both halves.
    let (a, b) = unsafe {
        (
            positions_four(pos, lo, loads),
            positions_four(pos, hi, loads),
        )
    };
    let lo = [
        _mm256_sub_pd(a[0], xi[0]),
        _mm256_sub_pd(a[1], xi[1]),
        _mm256_sub_pd(a[2], xi[2]),
    ];
    let hi = [
        _mm256_sub_pd(b[0], xi[0]),
        _mm256_sub_pd(b[1], xi[1]),
        _mm256_sub_pd(b[2], xi[2]),
    ];
    let f32x8 = |l: __m256d, h: __m256d| _mm256_set_m128(_mm256_cvtpd_ps(h), _mm256_cvtpd_ps(l));
    let d32 = [
        f32x8(lo[0], hi[0]),
        f32x8(lo[1], hi[1]),
        f32x8(lo[2], hi[2]),
    ];
    Eight { lo, hi, d32 }
}

/// The f32 parameters (r0, 1/L, c·ν·V_j, s0) of the entries whose
/// parameter indices are at `lo` (four, first half) and `hi` (four,
/// second half): each 16-byte row loaded whole, rows l of `lo` and of `hi`
/// paired in one register, and the pairs transposed 4×4 within each
/// 128-bit half.
///
/// # Safety
/// AVX2 present; `lo` and `hi` point at four readable i32 each, each below
/// `table.len()`.
#[target_feature(enable = "avx2")]
#[inline]
unsafe fn params_eight(table: &Table32, (lo, hi): (*const i32, *const i32)) -> [__m256; 4] {
    let base = table.as_ptr() as *const f32;
    // SAFETY: each index q < table.len() (the caller's contract), so the
    // four floats at 4q are row q ([f32; 4] rows, packed).
    let row = |p: *const i32, l: usize| unsafe { _mm_loadu_ps(base.add(4 * *p.add(l) as usize)) };
    let pair = |l: usize| _mm256_set_m128(row(hi, l), row(lo, l));
    let (a, b, c, d) = (pair(0), pair(1), pair(2), pair(3));
    // [a0 b0 a1 b1], [a2 b2 a3 b3], [c0 d0 c1 d1], [c2 d2 c3 d3] per half.
    let (t0, t1) = (_mm256_unpacklo_ps(a, b), _mm256_unpackhi_ps(a, b));
    let (t2, t3) = (_mm256_unpacklo_ps(c, d), _mm256_unpackhi_ps(c, d));
    [
        _mm256_shuffle_ps::<0x44>(t0, t2),
        _mm256_shuffle_ps::<0xEE>(t0, t2),
        _mm256_shuffle_ps::<0x44>(t1, t3),
        _mm256_shuffle_ps::<0xEE>(t1, t3),
    ]
}

/// f32 lanes 0..4 and 4..8 of `v`, widened to f64 (exact).
#[target_feature(enable = "avx2")]
#[inline]
fn widen(v: __m256) -> (__m256d, __m256d) {
    (
        _mm256_cvtps_pd(_mm256_castps256_ps128(v)),
        _mm256_cvtps_pd(_mm256_extractf128_ps::<1>(v)),
    )
}

/// The bonds of a row added into the lanes: eight entries at a time as
/// the module doc says, then four ([`block4`]) if four are left; eight or
/// four of which one breaks, and the row's last n mod 4, one by one with
/// [`one32`].
///
/// # Safety
/// AVX2 present; every partner index of the family below `pos.len()`,
/// with `pos.len() × 3 < 2³¹`, and every parameter index below
/// `ctx.table.len()`.
#[target_feature(enable = "avx2")]
unsafe fn row<const BPM: bool, const ENERGY: bool, const BREAKING: bool>(
    ctx: &RowCtx<'_>,
    pos: &[Vec3],
    mut acc: [__m256d; 4],
) -> [__m256d; 4] {
    let (fam, start) = (ctx.fam, ctx.start);
    let end = fam.offsets()[ctx.i + 1];
    let n = end - start;
    // Checked slices: the row's entries exist; the raw pointers below read
    // at most n of them (u32 and AtomicU32 have the layout of i32).
    let partner_ptr = fam.partners()[start..end].as_ptr() as *const i32;
    let param_ptr = fam.current_params()[start..end].as_ptr() as *const i32;
    let c = Consts {
        loads: row_loads(fam, start, end, pos.len()),
        xi: [
            _mm256_set1_pd(ctx.xi.x),
            _mm256_set1_pd(ctx.xi.y),
            _mm256_set1_pd(ctx.xi.z),
        ],
        near: _mm256_set1_ps(NEAR_ZERO_F32),
        quarter: _mm256_set1_pd(0.25),
        abs_mask: _mm256_castsi256_ps(_mm256_set1_epi32(0x7fff_ffff)),
    };
    let mut k = 0;
    while k + 8 <= n {
        // SAFETY: k + 8 <= n, so the eight partners and parameter indices
        // at k are entries of this row, in bounds by the caller's contract.
        let (p, q) = unsafe { (partner_ptr.add(k), param_ptr.add(k)) };
        // SAFETY: as just said, for both halves.
        if !unsafe {
            block::<BPM, ENERGY, BREAKING>(ctx, pos, &c, ((p, p.add(4)), (q, q.add(4))), &mut acc)
        } {
            acc = plain(ctx, k..k + 8, pos, acc);
        }
        k += 8;
    }
    if k + 4 <= n {
        // The row's last four to seven: four on 128-bit lanes.
        // SAFETY: k + 4 <= n: four entries of this row at k.
        let (p, q) = unsafe { (partner_ptr.add(k), param_ptr.add(k)) };
        // SAFETY: as just said.
        if !unsafe { block4::<BPM, ENERGY, BREAKING>(ctx, pos, &c, (p, q), 4, &mut acc) } {
            acc = plain(ctx, k..k + 4, pos, acc);
        }
        k += 4;
    }
    if k < n {
        // The last one to three: four lanes, the missing ones a copy of
        // the row's last entry whose terms are masked to +0 (adding +0
        // leaves a lane's bits: a lane starts at +0 and a sum is −0 only
        // when both terms are).
        let valid = n - k;
        let (js, qs) = tail_four(fam, start + k, valid);
        // SAFETY: js and qs are four entries of this row.
        if !unsafe {
            block4::<BPM, ENERGY, BREAKING>(
                ctx,
                pos,
                &c,
                (js.as_ptr(), qs.as_ptr()),
                valid,
                &mut acc,
            )
        } {
            acc = plain(ctx, k..n, pos, acc);
        }
    }
    acc
}

/// A row's constants: node i's position, NEAR_ZERO, ¼, the mask of |x|,
/// and whether its partners' positions load without a check
/// ([`row_loads`]).
struct Consts {
    loads: bool,
    xi: [__m256d; 3],
    near: __m256,
    quarter: __m256d,
    abs_mask: __m256,
}

/// The eight entries at `partners` and `params` (first and second halves
/// of four, as [`eight`] and [`params_eight`] take them) added into the
/// lanes. Returns false, adding nothing, when breaking is allowed and one
/// of them would break: the caller then takes them one by one.
///
/// # Safety
/// AVX2 present; the pointers as [`eight`] and [`params_eight`] require,
/// for `pos` and `ctx.table`.
#[target_feature(enable = "avx2")]
#[inline]
unsafe fn block<const BPM: bool, const ENERGY: bool, const BREAKING: bool>(
    ctx: &RowCtx<'_>,
    pos: &[Vec3],
    c: &Consts,
    (partners, params): ((*const i32, *const i32), (*const i32, *const i32)),
    lanes: &mut [__m256d; 4],
) -> bool {
    // SAFETY: the caller's contract.
    let (d, [r0, inv, coef, s0]) = unsafe {
        (
            eight(pos, c.xi, partners, c.loads),
            params_eight(ctx.table, params),
        )
    };
    let [dx, dy, dz] = d.d32;
    let r2 = _mm256_add_ps(
        _mm256_add_ps(_mm256_mul_ps(dx, dx), _mm256_mul_ps(dy, dy)),
        _mm256_mul_ps(dz, dz),
    );
    let r = _mm256_sqrt_ps(r2);
    let x = _mm256_sub_ps(r, r0);
    let tiny = _mm256_cmp_ps::<_CMP_LT_OQ>(_mm256_and_ps(x, c.abs_mask), c.near);
    let zero = _mm256_setzero_ps();
    let dr = _mm256_blendv_ps(x, zero, tiny);
    let s = _mm256_mul_ps(dr, inv);
    // The bpm rule tests |s| (bond_kernel::over); the force uses s.
    let s_test = if BPM { _mm256_and_ps(s, c.abs_mask) } else { s };
    let over = _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_GT_OQ>(s_test, s0));
    if BREAKING && over != 0 {
        return false;
    }
    let rk = _mm256_mul_ps(coef, s);
    let pos_r = _mm256_cmp_ps::<_CMP_GT_OQ>(r, zero);
    let (fac_lo, fac_hi) = widen(_mm256_and_ps(_mm256_div_ps(rk, r), pos_r));
    let ((rk_lo, rk_hi), (dr_lo, dr_hi)) = (widen(rk), widen(dr));
    let mut add = |d: &[__m256d; 3], fac: __m256d, rk: __m256d, dr: __m256d| {
        for (lane, dc) in lanes.iter_mut().zip(d) {
            *lane = _mm256_add_pd(*lane, _mm256_mul_pd(*dc, fac));
        }
        if ENERGY {
            // ¼ c ν V_j s dr in f64 from the f32 values, as one32 does.
            let w = _mm256_mul_pd(_mm256_mul_pd(c.quarter, rk), dr);
            lanes[3] = _mm256_add_pd(lanes[3], w);
        }
    };
    add(&d.lo, fac_lo, rk_lo, dr_lo);
    add(&d.hi, fac_hi, rk_hi, dr_hi);
    true
}

/// [`block`] for four entries, on 128-bit f32 lanes: the bond vectors
/// of the four partners at `partners` (f64, rounded), the four parameter
/// rows at `params` transposed 4×4, the same operations per entry; only
/// the first `valid` (1 to 4) are summed and tested for breaking, the
/// others' terms masked to +0.
///
/// # Safety
/// AVX2 present; `partners` and `params` point at four readable i32 each,
/// the partners below `pos.len()` with `pos.len() × 3 < 2³¹`, the
/// parameter indices below `ctx.table.len()`.
#[target_feature(enable = "avx2")]
#[inline]
unsafe fn block4<const BPM: bool, const ENERGY: bool, const BREAKING: bool>(
    ctx: &RowCtx<'_>,
    pos: &[Vec3],
    c: &Consts,
    (partners, params): (*const i32, *const i32),
    valid: usize,
    lanes: &mut [__m256d; 4],
) -> bool {
    // SAFETY: the caller's contract.
    let a = unsafe { positions_four(pos, partners, c.loads) };
    let d = [
        _mm256_sub_pd(a[0], c.xi[0]),
        _mm256_sub_pd(a[1], c.xi[1]),
        _mm256_sub_pd(a[2], c.xi[2]),
    ];
    let (dx, dy, dz) = (
        _mm256_cvtpd_ps(d[0]),
        _mm256_cvtpd_ps(d[1]),
        _mm256_cvtpd_ps(d[2]),
    );
    let base = ctx.table.as_ptr() as *const f32;
    // SAFETY: each index q < table.len() (the caller's contract): row q.
    let row = |l: usize| unsafe { _mm_loadu_ps(base.add(4 * *params.add(l) as usize)) };
    let (t0, t1) = (
        _mm_unpacklo_ps(row(0), row(1)),
        _mm_unpackhi_ps(row(0), row(1)),
    );
    let (t2, t3) = (
        _mm_unpacklo_ps(row(2), row(3)),
        _mm_unpackhi_ps(row(2), row(3)),
    );
    let (r0, inv) = (_mm_movelh_ps(t0, t2), _mm_movehl_ps(t2, t0));
    let (coef, s0) = (_mm_movelh_ps(t1, t3), _mm_movehl_ps(t3, t1));
    let r2 = _mm_add_ps(
        _mm_add_ps(_mm_mul_ps(dx, dx), _mm_mul_ps(dy, dy)),
        _mm_mul_ps(dz, dz),
    );
    let r = _mm_sqrt_ps(r2);
    let x = _mm_sub_ps(r, r0);
    let abs_mask = _mm256_castps256_ps128(c.abs_mask);
    let near = _mm256_castps256_ps128(c.near);
    let tiny = _mm_cmplt_ps(_mm_and_ps(x, abs_mask), near);
    let zero = _mm_setzero_ps();
    let dr = _mm_blendv_ps(x, zero, tiny);
    let s = _mm_mul_ps(dr, inv);
    let s_test = if BPM { _mm_and_ps(s, abs_mask) } else { s };
    let summed = (1 << valid) - 1;
    if BREAKING && _mm_movemask_ps(_mm_cmpgt_ps(s_test, s0)) & summed != 0 {
        return false;
    }
    let keep = _mm_castsi128_ps(_mm_cmplt_epi32(
        _mm_setr_epi32(0, 1, 2, 3),
        _mm_set1_epi32(valid as i32),
    ));
    let rk = _mm_and_ps(_mm_mul_ps(coef, s), keep);
    let dr = _mm_and_ps(dr, keep);
    let pos_r = _mm_and_ps(_mm_cmpgt_ps(r, zero), keep);
    let fac = _mm256_cvtps_pd(_mm_and_ps(_mm_div_ps(rk, r), pos_r));
    for (lane, dc) in lanes.iter_mut().zip(&d) {
        *lane = _mm256_add_pd(*lane, _mm256_mul_pd(*dc, fac));
    }
    if ENERGY {
        // ¼ c ν V_j s dr in f64 from the f32 values, as one32 does.
        let w = _mm256_mul_pd(
            _mm256_mul_pd(c.quarter, _mm256_cvtps_pd(rk)),
            _mm256_cvtps_pd(dr),
        );
        lanes[3] = _mm256_add_pd(lanes[3], w);
    }
    true
}

/// Entries `start + k`, k in `ks`, of a row one by one with [`one32`]
/// (breaking included), entry k into lane k mod 4 as in the portable loop:
/// the accumulators go through memory here only, off the fast path.
#[target_feature(enable = "avx2")]
#[inline]
fn plain(
    ctx: &RowCtx<'_>,
    ks: std::ops::Range<usize>,
    pos: &[Vec3],
    lanes: [__m256d; 4],
) -> [__m256d; 4] {
    let mut l4 = spill(&lanes);
    plain_scalar(ctx, ks, pos, &mut l4);
    let mut out = lanes;
    for (c, lane) in l4.iter().enumerate() {
        // SAFETY: loading a local array of 4 f64.
        out[c] = unsafe { _mm256_loadu_pd(lane.as_ptr()) };
    }
    out
}

/// [`plain`]'s scalar loop, out of line (the rare path).
#[inline(never)]
fn plain_scalar(ctx: &RowCtx<'_>, ks: std::ops::Range<usize>, pos: &[Vec3], l4: &mut Lanes) {
    let xi = ctx.xi;
    for k in ks {
        let b = ctx.start + k;
        let pj = pos[ctx.fam.partner(b) as usize];
        let d = [pj.x - xi.x, pj.y - xi.y, pj.z - xi.z];
        let q = ctx.fam.current_params()[b].load(std::sync::atomic::Ordering::Relaxed);
        let (fac, w) = one32(
            ctx.fam,
            ctx.table[q as usize],
            (ctx.i, b),
            d,
            ctx.fl,
            ctx.vol_i,
        );
        add_lane(l4, k % 4, d, fac, w);
    }
}

/// A reduced-precision bond loop over the nodes `first..first + f.len()`:
/// [`chunk`] with its flags fixed.
pub(super) type ChunkFn = unsafe fn(
    (&[BondFamily], &[Table32]),
    &[f64],
    &[Vec3],
    usize,
    (&mut [Vec3], &mut [f64]),
    Flags,
);

/// The copy of [`chunk`] for the flags `bpm`, `want_energy` and
/// `allow_breaking` of `fl` (as the f64 loop's `chunk_for`).
pub(super) fn chunk_for(fl: Flags) -> ChunkFn {
    copy_for_flags!(chunk, fl)
}

/// The bond forces of the nodes `first..first + f.len()`, with the flags
/// `bpm`, `want_energy` and `allow_breaking` of `fl` as the constants
/// `BPM`, `ENERGY` and `BREAKING` (take it from [`chunk_for`]).
///
/// # Safety
/// As for [`row`], for every family with its table: AVX2 present; every
/// family's partners below `pos.len()`, `pos.len() × 3 < 2³¹`; each f32
/// table as long as its family's table.
#[target_feature(enable = "avx2")]
unsafe fn chunk<const BPM: bool, const ENERGY: bool, const BREAKING: bool>(
    (fams, tables): (&[BondFamily], &[Table32]),
    vol: &[f64],
    pos: &[Vec3],
    first: usize,
    (f, e): (&mut [Vec3], &mut [f64]),
    fl: Flags,
) {
    debug_assert_eq!(
        (fl.bpm, fl.want_energy, fl.allow_breaking),
        (BPM, ENERGY, BREAKING)
    );
    for (k, (fi, ei)) in f.iter_mut().zip(e.iter_mut()).enumerate() {
        let i = first + k;
        let mut lanes = [_mm256_setzero_pd(); 4];
        for (fam, table) in fams.iter().zip(tables) {
            let ctx = RowCtx {
                fam,
                table,
                i,
                start: fam.offsets()[i],
                xi: pos[i],
                fl,
                vol_i: vol[i],
            };
            // SAFETY: the caller's contract is row's.
            lanes = unsafe { row::<BPM, ENERGY, BREAKING>(&ctx, pos, lanes) };
        }
        finish_node(&spill(&lanes), fi, ei, vol[i], ENERGY);
    }
}
