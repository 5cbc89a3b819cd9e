//! The PMB bond loop that evaluates each bond once (issue 15), for the
//! families whose two entries of every bond have the same parameter bits
//! ([`BondFamily::once`]; a lattice block of equal volumes, a fiber).
//!
//! Pass 1 ([`bond_factors`]): each bond, from its upper entry (partner j
//! above the row's node i), gets the force factor fac = c ν V_j s / r and
//! energy ¼ c ν V_j s dr of [`super::bond_kernel::one`], into a
//! bond-ordered array (chunks of nodes own contiguous bonds: no atomics).
//! Breaking breaks and logs both entries, as the two rows would.
//! Pass 2 ([`gathered_row`], and its AVX2 twin): each node sums
//! d · fac over its row in today's order and lanes, with d = y_j − y_i.
//!
//! Why the bits are the two-sided loop's: the entry of row j has the same
//! parameters and d_ji = −d_ij exactly (fl(a − b) = −fl(b − a)), so the
//! same r, stretch, factor and energy; d_ji · fac is what row j computed,
//! added into the same lane in the same order.

use super::bond_kernel::{add_lane, four, load4, one_bond, Flags, Lanes};
use super::CHUNK;
use crate::geometry::Vec3;
use crate::model::BondFamily;
use rayon::prelude::*;
use std::ops::Range;

/// Whether paired families are evaluated once per bond: unless the
/// environment variable `PERINET_TWO_SIDED` is set (set it to compare with
/// the two-sided loop, which gives the same bits).
pub fn once_enabled() -> bool {
    static ON: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *ON.get_or_init(|| std::env::var_os("PERINET_TWO_SIDED").is_none())
}

/// Pass 1 for one paired family: fills `fac` (and `w`, the energies, when
/// wanted; else empties it) with one value per bond.
pub(super) fn bond_factors(
    fam: &BondFamily,
    vol: &[f64],
    pos: &[Vec3],
    (fac, w): &mut (Vec<f64>, Vec<f64>),
    fl: Flags,
) {
    let n = fam.node_count();
    let bs = fam.bond_start();
    fac.resize(bs[n], 0.0);
    w.resize(if fl.want_energy { bs[n] } else { 0 }, 0.0);
    let mut pieces = Vec::with_capacity(n.div_ceil(CHUNK));
    let (mut rest_f, mut rest_w) = (&mut fac[..], &mut w[..]);
    for a in (0..n).step_by(CHUNK) {
        let b = (a + CHUNK).min(n);
        let (pf, tf) = std::mem::take(&mut rest_f).split_at_mut(bs[b] - bs[a]);
        let wl = if fl.want_energy { bs[b] - bs[a] } else { 0 };
        let (pw, tw) = std::mem::take(&mut rest_w).split_at_mut(wl);
        (rest_f, rest_w) = (tf, tw);
        pieces.push((a..b, pf, pw));
    }
    pieces.into_par_iter().for_each(|(nodes, pf, pw)| {
        #[cfg(target_arch = "x86_64")]
        {
            if super::simd_enabled() {
                // SAFETY: the CPU supports AVX2 (simd_enabled checked it).
                unsafe { factors_avx2(fam, vol, pos, nodes, pf, pw, fl) };
                return;
            }
        }
        factors(fam, vol, pos, nodes, pf, pw, fl);
    });
}

/// [`factors`] compiled for AVX2 (the same operations, so the same bits).
///
/// # Safety
/// The CPU must support AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn factors_avx2(
    fam: &BondFamily,
    vol: &[f64],
    pos: &[Vec3],
    nodes: Range<usize>,
    fac: &mut [f64],
    w: &mut [f64],
    fl: Flags,
) {
    factors(fam, vol, pos, nodes, fac, w, fl);
}

/// Pass 1 over the rows `nodes`: their bonds' factors into `fac` and
/// energies into `w` (empty when not wanted), the first bond of the
/// first row at index 0; four at a time, lane by lane as
/// [`super::bond_kernel::four`], four of which one breaks one by one.
#[inline(always)]
fn factors(
    fam: &BondFamily,
    vol: &[f64],
    pos: &[Vec3],
    nodes: Range<usize>,
    fac: &mut [f64],
    w: &mut [f64],
    fl: Flags,
) {
    let bs = fam.bond_start();
    let base = bs[nodes.start];
    let mut put = |q: usize, f: f64, e: f64| {
        fac[q] = f;
        if let Some(wq) = w.get_mut(q) {
            *wq = e;
        }
    };
    for i in nodes {
        let xi = pos[i];
        let nb = bs[i + 1] - bs[i];
        let (up, q0) = (fam.offsets()[i + 1] - nb, bs[i] - base);
        let mut k = 0;
        while k + 4 <= nb {
            let v = load4(fam, up + k, xi, pos);
            let ([_, dr, _, rk, f], over) = four(&v, fl.bpm);
            if fl.allow_breaking && (over[0] | over[1] | over[2] | over[3]) {
                for l in 0..4 {
                    let d = [v.d[0][l], v.d[1][l], v.d[2][l]];
                    let (f, e) = one_bond(fam, i, up + k + l, d, fl, vol);
                    put(q0 + k + l, f, e);
                }
            } else {
                for l in 0..4 {
                    put(q0 + k + l, f[l], 0.25 * rk[l] * dr[l]);
                }
            }
            k += 4;
        }
        for k in k..nb {
            let pj = pos[fam.partner(up + k) as usize];
            let d = [pj.x - xi.x, pj.y - xi.y, pj.z - xi.z];
            let (f, e) = one_bond(fam, i, up + k, d, fl, vol);
            put(q0 + k, f, e);
        }
    }
}

/// Pass 2, portable: node i's row of a paired family (node at `xi`), each
/// entry's d · fac of its bond and its energy into lane k mod 4.
#[inline(always)]
pub(super) fn gathered_row(
    fam: &BondFamily,
    (i, xi): (usize, Vec3),
    pos: &[Vec3],
    (fac, w): (&[f64], &[f64]),
    mut lanes: Lanes,
) -> Lanes {
    let r = fam.row_range(i);
    let (partners, bonds) = (&fam.partners()[r.clone()], &fam.bond_of()[r]);
    for (k, (&j, &q)) in partners.iter().zip(bonds).enumerate() {
        let pj = pos[j as usize];
        let d = [pj.x - xi.x, pj.y - xi.y, pj.z - xi.z];
        let e = w.get(q as usize).copied().unwrap_or(0.0);
        add_lane(&mut lanes, k % 4, d, fac[q as usize], e);
    }
    lanes
}
