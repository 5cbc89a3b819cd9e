//! The PMB bond loop of [`super::bond`] written with AVX2 intrinsics: four
//! bonds at a time, gathers of partner positions and bond parameters, the
//! same IEEE operations in the same order as the portable loop (no fused
//! multiply-add), so both give the same bits.

use super::bond_kernel::{add_lane, finish_node, one, Flags, Lanes, NEAR_ZERO};
use crate::geometry::Vec3;
use crate::model::BondFamily;
use std::arch::x86_64::*;

/// The bonds of node i in one family, added into the lanes.
///
/// # Safety
/// The CPU must support AVX2; every partner index of the family must be
/// below `pos.len()`, with `pos.len() × 3 < 2³¹`, and every parameter index
/// below `fam.table().len()` (a [`BondFamily`] guarantees its partners are
/// below its node count and its parameter indices inside its table; the
/// caller asserts the node count equals `pos.len()`).
#[target_feature(enable = "avx2")]
unsafe fn row(
    fam: &BondFamily,
    i: usize,
    xi: Vec3,
    pos: &[Vec3],
    fl: Flags,
    vol_i: f64,
    lanes: &mut [__m256d; 4],
) {
    let start = fam.offsets()[i];
    let end = fam.offsets()[i + 1];
    let n = end - start;
    // Checked slices: the row's entries exist; the raw pointers below read
    // at most n of them (u32 and AtomicU32 have the layout of i32).
    let partner_ptr = fam.partners()[start..end].as_ptr() as *const i32;
    let param_ptr = fam.current_params()[start..end].as_ptr() as *const i32;
    let pbase = pos.as_ptr() as *const f64;
    let tbase = fam.table().as_ptr() as *const f64;
    let (xx, xy, xz) = (
        _mm256_set1_pd(xi.x),
        _mm256_set1_pd(xi.y),
        _mm256_set1_pd(xi.z),
    );
    let three = _mm_set1_epi32(3);
    let four = _mm_set1_epi32(4);
    let near = _mm256_set1_pd(NEAR_ZERO);
    let zero = _mm256_setzero_pd();
    let quarter = _mm256_set1_pd(0.25);
    let abs_mask = _mm256_castsi256_pd(_mm256_set1_epi64x(0x7fff_ffff_ffff_ffff));
    let mut k = 0;
    while k + 4 <= n {
        // SAFETY: k + 4 <= n, so the four loads of partners and parameter
        // indices read entries of this row; each partner j < pos.len(), so
        // the gathers at 3j (+1, +2) read inside `pos` (Vec3 is three
        // packed f64, 3j < 2³¹); each parameter index q < table.len(), so
        // the gathers at 4q (+1..+3) read inside the table (BondParams is
        // repr(C), four f64) — the caller's contract, see `# Safety`.
        unsafe {
            let j = _mm_loadu_si128(partner_ptr.add(k) as *const __m128i);
            let j3 = _mm_mullo_epi32(j, three);
            let px = _mm256_i32gather_pd::<8>(pbase, j3);
            let py = _mm256_i32gather_pd::<8>(pbase.add(1), j3);
            let pz = _mm256_i32gather_pd::<8>(pbase.add(2), j3);
            let q = _mm_mullo_epi32(_mm_loadu_si128(param_ptr.add(k) as *const __m128i), four);
            let r0 = _mm256_i32gather_pd::<8>(tbase, q);
            let inv = _mm256_i32gather_pd::<8>(tbase.add(1), q);
            let coef = _mm256_i32gather_pd::<8>(tbase.add(2), q);
            let s0 = _mm256_i32gather_pd::<8>(tbase.add(3), q);
            let dx = _mm256_sub_pd(px, xx);
            let dy = _mm256_sub_pd(py, xy);
            let dz = _mm256_sub_pd(pz, xz);
            let r2 = _mm256_add_pd(
                _mm256_add_pd(_mm256_mul_pd(dx, dx), _mm256_mul_pd(dy, dy)),
                _mm256_mul_pd(dz, dz),
            );
            let r = _mm256_sqrt_pd(r2);
            let x = _mm256_sub_pd(r, r0);
            let tiny = _mm256_cmp_pd::<_CMP_LT_OQ>(_mm256_and_pd(x, abs_mask), near);
            let dr = _mm256_blendv_pd(x, zero, tiny);
            let s = _mm256_mul_pd(dr, inv);
            let over = _mm256_movemask_pd(_mm256_cmp_pd::<_CMP_GT_OQ>(s, s0));
            if fl.allow_breaking && over != 0 {
                // Rare: these four one by one (same arithmetic, same lanes).
                let mut l4: Lanes = [[0.0; 4]; 4];
                for (c, lane) in l4.iter_mut().enumerate() {
                    _mm256_storeu_pd(lane.as_mut_ptr(), lanes[c]);
                }
                let (mut ax, mut ay, mut az) = ([0.0; 4], [0.0; 4], [0.0; 4]);
                _mm256_storeu_pd(ax.as_mut_ptr(), dx);
                _mm256_storeu_pd(ay.as_mut_ptr(), dy);
                _mm256_storeu_pd(az.as_mut_ptr(), dz);
                for l in 0..4 {
                    let d = [ax[l], ay[l], az[l]];
                    let (fac, w) = one(fam, i, start + k + l, d, fl, vol_i);
                    add_lane(&mut l4, l, d, fac, w);
                }
                for (c, lane) in l4.iter().enumerate() {
                    lanes[c] = _mm256_loadu_pd(lane.as_ptr());
                }
                k += 4;
                continue;
            }
            let rk = _mm256_mul_pd(coef, s);
            let pos_r = _mm256_cmp_pd::<_CMP_GT_OQ>(r, zero);
            let fac = _mm256_and_pd(_mm256_div_pd(rk, r), pos_r);
            lanes[0] = _mm256_add_pd(lanes[0], _mm256_mul_pd(dx, fac));
            lanes[1] = _mm256_add_pd(lanes[1], _mm256_mul_pd(dy, fac));
            lanes[2] = _mm256_add_pd(lanes[2], _mm256_mul_pd(dz, fac));
            lanes[3] = _mm256_add_pd(lanes[3], _mm256_mul_pd(_mm256_mul_pd(quarter, rk), dr));
        }
        k += 4;
    }
    if k < n {
        let mut l4: Lanes = [[0.0; 4]; 4];
        for (c, lane) in l4.iter_mut().enumerate() {
            // SAFETY: storing a register into a local array of 4 f64.
            unsafe { _mm256_storeu_pd(lane.as_mut_ptr(), lanes[c]) };
        }
        while k < n {
            let pj = pos[fam.partner(start + k) as usize];
            let d = [pj.x - xi.x, pj.y - xi.y, pj.z - xi.z];
            let (fac, w) = one(fam, i, start + k, d, fl, vol_i);
            add_lane(&mut l4, k % 4, d, fac, w);
            k += 1;
        }
        for (c, lane) in l4.iter().enumerate() {
            // SAFETY: loading a local array of 4 f64.
            lanes[c] = unsafe { _mm256_loadu_pd(lane.as_ptr()) };
        }
    }
}

/// The bond forces of the nodes `first..first + f.len()`.
///
/// # Safety
/// As for [`row`]: AVX2 present; every family's partners below
/// `pos.len()` (its node count equals `pos.len()`), `pos.len() × 3 < 2³¹`.
#[target_feature(enable = "avx2")]
pub(super) unsafe fn chunk(
    fams: &[BondFamily],
    vol: &[f64],
    pos: &[Vec3],
    first: usize,
    f: &mut [Vec3],
    e: &mut [f64],
    fl: Flags,
) {
    for (k, (fi, ei)) in f.iter_mut().zip(e.iter_mut()).enumerate() {
        let i = first + k;
        let xi = pos[i];
        let mut lanes = [_mm256_setzero_pd(); 4];
        for fam in fams {
            // SAFETY: the caller's contract (AVX2, the family's indices
            // in bounds for `pos`) is row's.
            unsafe { row(fam, i, xi, pos, fl, vol[i], &mut lanes) };
        }
        let mut l4: Lanes = [[0.0; 4]; 4];
        for (c, lane) in l4.iter_mut().enumerate() {
            // SAFETY: storing a register into a local array of 4 f64.
            unsafe { _mm256_storeu_pd(lane.as_mut_ptr(), lanes[c]) };
        }
        finish_node(&l4, fi, ei, vol[i], fl.want_energy);
    }
}
