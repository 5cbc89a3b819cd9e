//! The AVX2 backend of the bond loop (`bond_kernel.rs`, `bond_lanes.rs`): four lanes in one
//! `__m256d`, partner positions and bond parameters loaded as rows of four
//! doubles and transposed (no gathers, which are slow on AMD Zen), each
//! lane operation the IEEE operation of the portable backend (no fused
//! multiply-add), so both give the same bits.
//!
//! A [`L4`] exists only inside [`chunk`], which runs only on a CPU with
//! AVX2 (its caller checks [`super::simd_enabled`]): the type is private
//! to this module, so its lane operations, which call AVX intrinsics,
//! run only there.

use super::bond::ChunkFn;
use super::bond_kernel::{copy_for_flags, nodes, Flags, Rule};
use super::bond_lanes::{Backend, Lanes, Num};
use crate::base::geometry::Vec3;
use crate::model::{BondFamily, BondParams, ChunkMut};
use std::arch::x86_64::*;

/// Four f64 lanes in an AVX register.
#[derive(Clone, Copy)]
struct L4(__m256d);

/// The mask of |x|: every bit but the sign.
#[inline(always)]
fn abs_mask() -> __m256d {
    // SAFETY: AVX2 present (module docs: only the AVX2 loop has an L4).
    unsafe { _mm256_castsi256_pd(_mm256_set1_epi64x(0x7fff_ffff_ffff_ffff)) }
}

// SAFETY (every method): AVX2 present, since an L4 exists only inside
// the AVX2 loop (module docs).
impl Num for L4 {
    #[inline(always)]
    fn splat(x: f64) -> L4 {
        L4(unsafe { _mm256_set1_pd(x) })
    }
    #[inline(always)]
    fn add(self, o: L4) -> L4 {
        L4(unsafe { _mm256_add_pd(self.0, o.0) })
    }
    #[inline(always)]
    fn sub(self, o: L4) -> L4 {
        L4(unsafe { _mm256_sub_pd(self.0, o.0) })
    }
    #[inline(always)]
    fn mul(self, o: L4) -> L4 {
        L4(unsafe { _mm256_mul_pd(self.0, o.0) })
    }
    #[inline(always)]
    fn sqrt(self) -> L4 {
        L4(unsafe { _mm256_sqrt_pd(self.0) })
    }
    #[inline(always)]
    fn abs(self) -> L4 {
        L4(unsafe { _mm256_and_pd(self.0, abs_mask()) })
    }
    #[inline(always)]
    fn dead_zone(self, near: f64) -> L4 {
        unsafe {
            let tiny = _mm256_cmp_pd::<_CMP_LT_OQ>(self.abs().0, _mm256_set1_pd(near));
            L4(_mm256_blendv_pd(self.0, _mm256_setzero_pd(), tiny))
        }
    }
    #[inline(always)]
    fn div_where_positive(self, r: L4) -> L4 {
        unsafe {
            let positive = _mm256_cmp_pd::<_CMP_GT_OQ>(r.0, _mm256_setzero_pd());
            L4(_mm256_and_pd(_mm256_div_pd(self.0, r.0), positive))
        }
    }
}

// SAFETY (every method): as for Num.
impl Lanes for L4 {
    #[inline(always)]
    fn from_array(a: [f64; 4]) -> L4 {
        L4(unsafe { _mm256_loadu_pd(a.as_ptr()) })
    }
    #[inline(always)]
    fn to_array(self) -> [f64; 4] {
        let mut a = [0.0; 4];
        unsafe { _mm256_storeu_pd(a.as_mut_ptr(), self.0) };
        a
    }
    #[inline(always)]
    fn keep(self, valid: usize) -> L4 {
        unsafe {
            let keep = _mm256_cmpgt_epi64(
                _mm256_set1_epi64x(valid as i64),
                _mm256_setr_epi64x(0, 1, 2, 3),
            );
            L4(_mm256_and_pd(self.0, _mm256_castsi256_pd(keep)))
        }
    }
    #[inline(always)]
    fn gt_mask(self, o: L4) -> u32 {
        unsafe { _mm256_movemask_pd(_mm256_cmp_pd::<_CMP_GT_OQ>(self.0, o.0)) as u32 }
    }
}

/// The AVX2 backend.
struct Avx2;

impl Backend for Avx2 {
    type V = L4;
    /// The row's last partner is its largest, since every row is sorted
    /// by partner (`FamilyBuilder::push_row`, through which every family
    /// is built, sorts it, and rows never change after).
    #[inline(always)]
    fn row_loads(partners: &[u32], len: usize) -> bool {
        debug_assert!(partners.windows(2).all(|w| w[0] <= w[1]));
        partners.last().is_some_and(|&j| (j as usize) + 1 < len)
    }
    #[inline(always)]
    unsafe fn load<const LOADS: bool>(
        pos: &[Vec3],
        table: &[BondParams],
        js: [u32; 4],
        cur: [u32; 4],
    ) -> ([L4; 3], [L4; 4]) {
        // SAFETY: the caller's contract is that of both loads.
        unsafe { (positions_four(pos, js, LOADS), load_params(table, cur)) }
    }
}

/// The positions (x, y, z) of the partners `js`: loaded and transposed
/// ([`load_positions`]), gathered instead when a partner is the last node;
/// `loads` (no partner of the row is the last node) skips the check.
///
/// # Safety
/// AVX2 present; each j below `pos.len()`, and `pos.len() × 3 < 2³¹`;
/// with `loads`, each below `pos.len() − 1`.
#[inline(always)]
unsafe fn positions_four(pos: &[Vec3], js: [u32; 4], loads: bool) -> [L4; 3] {
    // Partners below `below` can be loaded as four doubles (x, y, z and
    // the next node's x): every node but the last.
    let below = pos.len().saturating_sub(1);
    // SAFETY: the caller's contract; load_positions gets only partners
    // below pos.len() − 1, as it requires.
    unsafe {
        if loads || js.iter().all(|&j| (j as usize) < below) {
            load_positions(pos, js)
        } else {
            gather_positions(pos, js)
        }
    }
}

/// The positions (x, y, z) of the partners `js`, gathered.
///
/// # Safety
/// AVX2 present; each j below `pos.len()`, and `pos.len() × 3 < 2³¹`.
#[inline(always)]
unsafe fn gather_positions(pos: &[Vec3], js: [u32; 4]) -> [L4; 3] {
    let pbase = pos.as_ptr() as *const f64;
    // SAFETY: each j < pos.len(), so the gathers at 3j (+1, +2) read inside
    // `pos` (Vec3 is three packed f64, 3j < 2³¹).
    unsafe {
        let j = _mm_loadu_si128(js.as_ptr() as *const __m128i);
        let j3 = _mm_mullo_epi32(j, _mm_set1_epi32(3));
        [
            L4(_mm256_i32gather_pd::<8>(pbase, j3)),
            L4(_mm256_i32gather_pd::<8>(pbase.add(1), j3)),
            L4(_mm256_i32gather_pd::<8>(pbase.add(2), j3)),
        ]
    }
}

/// The positions (x, y, z) of the partners `js`, each loaded as four
/// doubles (its x, y, z and the next node's x) and transposed: the same
/// values as [`gather_positions`] with plain loads.
///
/// # Safety
/// AVX2 present; every j in `js` below `pos.len() − 1`, so that the
/// double after its z (the next node's x) is inside `pos`.
#[inline(always)]
unsafe fn load_positions(pos: &[Vec3], js: [u32; 4]) -> [L4; 3] {
    let pbase = pos.as_ptr() as *const f64;
    // SAFETY: j + 1 < pos.len(), so the doubles 3j..3j + 4 lie inside
    // `pos` (Vec3 is three packed f64).
    let row = |j: u32| unsafe { _mm256_loadu_pd(pbase.add(3 * j as usize)) };
    let [x, y, z, _] = transpose(js.map(row));
    [x, y, z]
}

/// The parameters (r0, 1/L, c·ν·V_j, s0) of the table rows `cur`: each
/// row (32 bytes) loaded whole and the four transposed (what four gathers
/// would give).
///
/// # Safety
/// AVX2 present; each q in `cur` below `table.len()`.
#[inline(always)]
unsafe fn load_params(table: &[BondParams], cur: [u32; 4]) -> [L4; 4] {
    let tbase = table.as_ptr() as *const f64;
    // SAFETY: q < table.len(), so the four doubles at 4q are row q of the
    // table (BondParams is repr(C), four f64).
    let row = |q: u32| unsafe { _mm256_loadu_pd(tbase.add(4 * q as usize)) };
    transpose(cur.map(row))
}

/// Four rows of four doubles transposed into four columns.
#[inline(always)]
fn transpose([a, b, c, d]: [__m256d; 4]) -> [L4; 4] {
    // SAFETY: AVX2 present (module docs).
    unsafe {
        // [a0 b0 a2 b2], [a1 b1 a3 b3] and the same of c, d.
        let (ab_lo, ab_hi) = (_mm256_unpacklo_pd(a, b), _mm256_unpackhi_pd(a, b));
        let (cd_lo, cd_hi) = (_mm256_unpacklo_pd(c, d), _mm256_unpackhi_pd(c, d));
        [
            L4(_mm256_permute2f128_pd::<0x20>(ab_lo, cd_lo)),
            L4(_mm256_permute2f128_pd::<0x20>(ab_hi, cd_hi)),
            L4(_mm256_permute2f128_pd::<0x31>(ab_lo, cd_lo)),
            L4(_mm256_permute2f128_pd::<0x31>(ab_hi, cd_hi)),
        ]
    }
}

/// The copy of [`chunk`] for the rule `R` and the flags `bpm`,
/// `want_energy` and `allow_breaking` of `fl`.
pub(super) fn chunk_for<R: Rule>(fl: Flags) -> ChunkFn<R> {
    copy_for_flags!(chunk, R, fl)
}

/// The bond loop on AVX2 lanes over the nodes `first..first + f.len()`,
/// logging their breaks in their chunk's state `st`.
///
/// # Safety
/// AVX2 present; every family's node count `pos.len()` (so its partners
/// below it), every current parameter index of `st` inside its family's
/// table, and `pos.len() × 3 < 2³¹`.
#[target_feature(enable = "avx2")]
#[allow(clippy::too_many_arguments)]
unsafe fn chunk<R: Rule, const BPM: bool, const ENERGY: bool, const BREAKING: bool>(
    model: (&[BondFamily], &[f64], &[Vec3]),
    rule: &R,
    fl: Flags,
    first: usize,
    f: &mut [Vec3],
    e: &mut [f64],
    nd: &mut [R::Node],
    st: &mut ChunkMut<'_>,
) {
    debug_assert_eq!(
        (fl.bpm, fl.want_energy, fl.allow_breaking),
        (BPM, ENERGY, BREAKING)
    );
    // SAFETY: the caller's contract is the loop's.
    unsafe { nodes::<Avx2, R, BPM, ENERGY, BREAKING>(model, rule, fl, first, (f, e, nd), st) }
}
