//! Bond-based microelastic brittle (PMB) bond forces.
//!
//! Force density on node i from partner j (Silling 2000; LAMMPS
//! pair_peri_pmb): f_ij = c ν V_j s (y_j − y_i)/|y_j − y_i|, with stretch
//! s = (|y_j − y_i| − |ξ|)/|ξ| (|dr| < 2.2204e-16 nm is taken as 0, as
//! LAMMPS does; s is computed as dr·(1/|ξ|) with 1/|ξ| stored, within one
//! rounding of LAMMPS's dr/|ξ|). Energy of node i: V_i Σ_j ¼ c ν V_j s² |ξ| (half of each
//! pair's micropotential ½ c s² |ξ| V_i V_j).
//!
//! Breaking: a bond breaks irreversibly when s > s0. With
//! [`BreakRule::Perinet`] it exerts no force in the evaluation in which it
//! breaks; with [`BreakRule::Lammps`] it still acts in that evaluation and is
//! gone from the next (LAMMPS's order); with [`BreakRule::Bpm`]
//! (validation against LAMMPS bpm/spring only) it breaks when |s| > s0,
//! in compression too, and exerts no force in that evaluation. Both directions of a bond see the
//! same stretch bit for bit (fl(a − b) = −fl(b − a)), so both break in the
//! same evaluation.
//!
//! The loop takes a node's bonds four at a time so that the square roots
//! and divisions vectorise, and sums them in four lanes combined in a fixed
//! order, so the result is the same bits on any CPU and any number of
//! threads. On x86-64 with AVX2 the same code is
//! compiled a second time for AVX2 and chosen at run time.

use super::bond_kernel::{
    add_lane, evaluate, finish_node, one, over as breaks, Flags, Lanes, NEAR_ZERO,
};
use super::{EvalCtx, ForceTerm};
use crate::geometry::Vec3;
use crate::model::{BondFamily, Model};
use std::sync::atomic::Ordering::Relaxed;

/// The PMB bond term over every bond family of the model.
#[derive(Debug, Default)]
pub struct BondForce;

/// The bonds of one row (node i in one family), added into `lanes`.
#[inline(always)]
fn row(
    fam: &BondFamily,
    i: usize,
    xi: Vec3,
    pos: &[Vec3],
    fl: Flags,
    vol_i: f64,
    mut lanes: Lanes,
) -> Lanes {
    let start = fam.offsets()[i];
    let end = fam.offsets()[i + 1];
    let partners = &fam.partners()[start..end];
    let param_idx = &fam.current_params()[start..end];
    let n = partners.len();
    let delta = |j: u32| {
        let pj = pos[j as usize];
        [pj.x - xi.x, pj.y - xi.y, pj.z - xi.z]
    };
    let mut k = 0;
    while k + 4 <= n {
        let (mut dx, mut dy, mut dz) = ([0.0; 4], [0.0; 4], [0.0; 4]);
        let (mut r0, mut inv, mut coef, mut s0) = ([0.0; 4], [0.0; 4], [0.0; 4], [0.0; 4]);
        for l in 0..4 {
            let d = delta(partners[k + l]);
            dx[l] = d[0];
            dy[l] = d[1];
            dz[l] = d[2];
            let p = &fam.table()[param_idx[k + l].load(Relaxed) as usize];
            r0[l] = p.r0;
            inv[l] = p.inv_len;
            coef[l] = p.coef;
            s0[l] = p.s0;
        }
        let mut r = [0.0; 4];
        let mut dr = [0.0; 4];
        let mut s = [0.0; 4];
        let mut over = [false; 4];
        for l in 0..4 {
            r[l] = (dx[l] * dx[l] + dy[l] * dy[l] + dz[l] * dz[l]).sqrt();
            let x = r[l] - r0[l];
            dr[l] = if x.abs() < NEAR_ZERO { 0.0 } else { x };
            s[l] = dr[l] * inv[l];
            over[l] = breaks(s[l], s0[l], fl.bpm);
        }
        if fl.allow_breaking && (over[0] | over[1] | over[2] | over[3]) {
            // Rare: these four one by one (same arithmetic, same lanes).
            for l in 0..4 {
                let d = [dx[l], dy[l], dz[l]];
                let (fac, w) = one(fam, i, start + k + l, d, fl, vol_i);
                add_lane(&mut lanes, l, d, fac, w);
            }
            k += 4;
            continue;
        }
        for l in 0..4 {
            let rk = coef[l] * s[l];
            let fac = if r[l] > 0.0 { rk / r[l] } else { 0.0 };
            lanes[0][l] += dx[l] * fac;
            lanes[1][l] += dy[l] * fac;
            lanes[2][l] += dz[l] * fac;
            lanes[3][l] += 0.25 * rk * dr[l];
        }
        k += 4;
    }
    while k < n {
        let d = delta(partners[k]);
        let (fac, w) = one(fam, i, start + k, d, fl, vol_i);
        add_lane(&mut lanes, k % 4, d, fac, w);
        k += 1;
    }
    lanes
}

/// Whether the AVX2 loop is used: the CPU has AVX2 and the environment
/// variable `PERINET_PORTABLE` is not set (set it to compare the two loops,
/// which give the same bits).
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

/// The contract of the unchecked loads of the AVX2 loops (this one and
/// [`super::bond_f32`]'s): every family's partners are below its node
/// count (BondFamily::new refuses others, and its fields are private), so
/// below pos.len(); pos.len() × 3 fits the gathers' i32 offsets. Asserted
/// for the portable loops too, so that both refuse the same calls.
pub(super) fn assert_contract(
    fams: &[BondFamily],
    pos: &[Vec3],
    first: usize,
    f: &[Vec3],
    e: &[f64],
) {
    assert!(
        fams.iter().all(|fam| fam.node_count() == pos.len()),
        "bond families cover {:?} nodes, positions {}",
        fams.iter().map(|fam| fam.node_count()).collect::<Vec<_>>(),
        pos.len()
    );
    assert!(pos.len() * 3 < i32::MAX as usize);
    assert!(first + f.len() <= pos.len() && f.len() == e.len());
}

/// The bond forces of the nodes `first..first + f.len()`: the AVX2 loop
/// when [`simd_enabled`], else the portable one (the same bits).
fn chunk(
    fams: &[BondFamily],
    vol: &[f64],
    pos: &[Vec3],
    first: usize,
    f: &mut [Vec3],
    e: &mut [f64],
    fl: Flags,
) {
    assert_contract(fams, pos, first, f, e);
    #[cfg(target_arch = "x86_64")]
    {
        if simd_enabled() {
            // SAFETY: the CPU supports AVX2 (simd_enabled checked it);
            // partner indices are below pos.len() (asserted just above
            // from the families' node counts, with BondFamily::new's
            // guarantee); parameter indices are inside each family's
            // table (BondFamily::new built them so and only ever stores
            // an entry's own index or BROKEN = 0, and the table is
            // private and below 2^29 entries).
            unsafe { super::bond_avx2::chunk_for(fl)(fams, vol, pos, first, f, e, fl) };
            return;
        }
    }
    // The portable loop.
    for (k, (fi, ei)) in f.iter_mut().zip(e.iter_mut()).enumerate() {
        let i = first + k;
        let xi = pos[i];
        let mut lanes: Lanes = [[0.0; 4]; 4];
        for fam in fams {
            lanes = row(fam, i, xi, pos, fl, vol[i], lanes);
        }
        finish_node(&lanes, fi, ei, vol[i], fl.want_energy);
    }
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
        model: &Model,
        pos: &[Vec3],
        force: &mut [Vec3],
        node_energy: &mut [f64],
        ctx: &EvalCtx,
    ) -> f64 {
        let fl = Flags::of(ctx);
        let fams = &model.bonds[..];
        let vol = &model.nodes.volume[..];
        evaluate(fams, force, node_energy, |first, f, e| {
            chunk(fams, vol, pos, first, f, e, fl)
        })
    }
}
