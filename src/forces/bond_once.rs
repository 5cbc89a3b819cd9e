//! The PMB bond loop that evaluates each bond once (issue 15), for the
//! families whose two entries of every bond have the same parameter bits
//! ([`BondFamily::once`]; a lattice block of equal volumes, a fiber).
//!
//! Pass 1 ([`bond_factors`]): each bond, from its upper entry (partner j
//! above the row's node i), gets the force factor fac = c ν V_j s / r and
//! energy ¼ c ν V_j s dr of [`super::bond_kernel::one`], stored into both
//! of its entries (each entry written by one thread, no atomics; a
//! bond-ordered array gathered by entry was tried first and was slower:
//! the lower entries' loads missed the cache).
//! Breaking breaks and logs both entries, as the two rows would.
//! Pass 2 ([`gathered_row`], and its AVX2 twin): each node streams its
//! row's factors and sums d · fac in today's order and lanes, with
//! d = y_j − y_i.
//!
//! Why the bits are the two-sided loop's: the entry of row j has the same
//! parameters and d_ji = −d_ij exactly (fl(a − b) = −fl(b − a)), so the
//! same r, stretch, factor and energy; d_ji · fac is what row j computed,
//! added into the same lane in the same order.

use super::bond_kernel::{add_lane, bond_tail, four, load4, Flags, Lanes, Out};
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
/// wanted; else empties it) with one value per entry, each bond's value
/// in both of its entries.
pub(super) fn bond_factors(
    fam: &BondFamily,
    vol: &[f64],
    pos: &[Vec3],
    (fac, w): &mut (Vec<f64>, Vec<f64>),
    fl: Flags,
) {
    let n = fam.node_count();
    fac.resize(fam.entries(), 0.0);
    w.resize(if fl.want_energy { fam.entries() } else { 0 }, 0.0);
    let out = Out::new(fac, w);
    let chunks = n.div_ceil(CHUNK);
    (0..chunks).into_par_iter().for_each(|c| {
        let nodes = c * CHUNK..((c + 1) * CHUNK).min(n);
        #[cfg(target_arch = "x86_64")]
        {
            if super::simd_enabled() {
                // SAFETY: the CPU supports AVX2 (simd_enabled checked it);
                // the partners are below pos.len() (the caller passes a
                // family of pos.len() nodes; BondFamily::new's guarantee),
                // and pos.len() × 3 < 2³¹ (BondFamily::new refuses more).
                unsafe { super::bond_avx2::factors(fam, vol, pos, nodes, &out, fl) };
                return;
            }
        }
        factors(fam, vol, pos, nodes, &out, fl);
    });
}

/// Pass 1 over the rows `nodes`, portable: their bonds' factors and energies (when
/// wanted) into both entries of each bond; four at a time, lane by lane
/// as [`super::bond_kernel::four`], four of which one breaks one by one.
fn factors(fam: &BondFamily, vol: &[f64], pos: &[Vec3], nodes: Range<usize>, out: &Out, fl: Flags) {
    let bs = fam.bond_start();
    for i in nodes {
        let xi = pos[i];
        let nb = bs[i + 1] - bs[i];
        let up = fam.offsets()[i + 1] - nb;
        let mut k = 0;
        while k + 4 <= nb {
            let b = up + k;
            let v = load4(fam, b, xi, pos);
            let ([_, dr, _, rk, f], over) = four(&v, fl.bpm);
            if fl.allow_breaking && (over[0] | over[1] | over[2] | over[3]) {
                bond_tail(fam, (i, xi), b..b + 4, pos, vol, out, fl);
            } else {
                for l in 0..4 {
                    out.put(b + l, fam.mate(b + l), f[l], 0.25 * rk[l] * dr[l]);
                }
            }
            k += 4;
        }
        bond_tail(fam, (i, xi), up + k..up + nb, pos, vol, out, fl);
    }
}

/// Pass 2, portable: node i's row of a paired family (node at `xi`), each
/// entry's d · fac and its energy (per entry, from pass 1) into lane k mod 4.
#[inline(always)]
pub(super) fn gathered_row(
    fam: &BondFamily,
    (i, xi): (usize, Vec3),
    pos: &[Vec3],
    (fac, w): (&[f64], &[f64]),
    mut lanes: Lanes,
) -> Lanes {
    let r = fam.row_range(i);
    let w = w.get(r.clone()).unwrap_or(&[]);
    let (partners, fac) = (&fam.partners()[r.clone()], &fac[r]);
    for (k, (&j, &f)) in partners.iter().zip(fac).enumerate() {
        let pj = pos[j as usize];
        let d = [pj.x - xi.x, pj.y - xi.y, pj.z - xi.z];
        add_lane(&mut lanes, k % 4, d, f, w.get(k).copied().unwrap_or(0.0));
    }
    lanes
}
