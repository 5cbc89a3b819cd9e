//! The capped Lennard-Jones core as LAMMPS `pair_style table` (`vdw.table`),
//! written from perinet's own [`crate::physics::forces::vdw::lj`].

use crate::base::units::{to_nano, Quantity};
use crate::physics::forces::VdwParams;
use std::fmt::Write as _;

/// Fewest points of the exported `pair_style table`, uniform in r²
/// (LAMMPS `RSQ`) up to the cutoff; LAMMPS's `linear` style interpolates
/// linearly in r² between them, and its internal grid (pair_table.cpp
/// compute_table: innersq + i·delta) is this one. See [`table_grid`].
pub const TABLE_POINTS_MIN: usize = 100_000;

/// Most points of the exported table.
pub const TABLE_POINTS_MAX: usize = 131_072;

/// Caps up to this factor of σ export as plain `lj/cut`: below 0.5σ the
/// uncapped force is ~4e5 ε/σ, a range no pair of a stable run reaches.
/// Larger caps (the default 2^(1/6)) export as a table made by
/// [`crate::physics::forces::vdw::lj`] itself.
pub const LJ_CUT_MAX_CAP: f64 = 0.5;

/// The Lennard-Jones parameters of one type pair.
#[derive(Clone, Copy, Debug)]
pub(super) struct LjPair {
    /// First atom type, from 1.
    pub a: usize,
    /// Second atom type, from 1.
    pub b: usize,
    /// ε, aJ (not yet per volume).
    pub eps: f64,
    /// σ, nm.
    pub sigma: f64,
    /// Cutoff, nm.
    pub rc: f64,
}

/// r²_inner (nm²) of a table of `points` points up to `cutoff_nm` with
/// r_cap² exactly on a grid point: with n1 = points − 1 and k the grid
/// index of the cap, innersq + k(rc² − innersq)/n1 = r_cap² gives
/// innersq = (r_cap² n1 − k rc²)/(n1 − k), k = floor(n1 r_cap²/rc²).
/// None when that is not positive.
fn table_inner(points: usize, r_cap_nm: f64, cutoff_nm: f64) -> Option<f64> {
    let (c2, rc2) = (r_cap_nm * r_cap_nm, cutoff_nm * cutoff_nm);
    let n1 = (points - 1) as f64;
    let k = (n1 * c2 / rc2).floor();
    let inner = (c2 * n1 - k * rc2) / (n1 - k);
    (inner > 0.0 && c2 < rc2).then_some(inner)
}

/// The grid of the exported table for (r_cap, cutoff) pairs, nm: the
/// number of points (one for all tables: LAMMPS's `table linear N` is
/// global) and each table's r²_inner. The force's slope jumps at the cap,
/// so r_cap² is put exactly on a grid point (linear interpolation across
/// the kink erred by 1e-3 of the force on the membrane); of the point
/// counts in [TABLE_POINTS_MIN, TABLE_POINTS_MAX] the one with the
/// smallest largest r²_inner is taken, because LAMMPS stops with "Pair
/// distance < table inner cutoff" below √r²_inner: 2.4e-5 nm for the
/// membrane's σ = 0.891 nm (without contact in the deck, crossing fibers
/// pass within 0.0014 nm of each other in Test 1 with van der Waals).
pub fn table_grid(caps: &[(f64, f64)]) -> (usize, Vec<f64>) {
    let worst = |n: usize| -> Option<f64> {
        caps.iter()
            .map(|&(c, rc)| table_inner(n, c, rc))
            .try_fold(0.0f64, |w, x| Some(w.max(x?)))
    };
    let best = (TABLE_POINTS_MIN..=TABLE_POINTS_MAX)
        .filter_map(|n| Some((worst(n)?, n)))
        .min_by(|a, b| a.0.total_cmp(&b.0));
    match best {
        Some((_, n)) => (
            n,
            caps.iter()
                .map(|&(c, rc)| table_inner(n, c, rc).unwrap_or(0.0))
                .collect(),
        ),
        // Caps outside (0, cutoff): no kink inside the table.
        None => (
            TABLE_POINTS_MIN,
            caps.iter().map(|&(_, rc)| rc * rc * 1e-12).collect(),
        ),
    }
}

/// The table file (`vdw.table`) of the pairs `lj`, one section `VDW_a_b`
/// each, energies and forces from perinet's own lj() divided by the node
/// volume `vol` like ε; and its number of points (the deck's `table
/// linear N`).
pub(super) fn vdw_table(v: &VdwParams, lj: &[LjPair], vol: f64) -> (usize, String) {
    vdw_table_per(
        v,
        lj,
        vol,
        "divided by the node volume; units nano (zJ/nm^3, pN/nm^3)",
    )
}

/// [`vdw_table`] with the divisor `per` (1 for the bpm export, whose
/// forces are forces) and the header's note on it. Energies and energy
/// densities, forces and force densities are all ×1000 in `units nano`.
pub(super) fn vdw_table_per(v: &VdwParams, lj: &[LjPair], vol: f64, note: &str) -> (usize, String) {
    let caps: Vec<(f64, f64)> = lj.iter().map(|p| (v.cap_factor * p.sigma, p.rc)).collect();
    let (points, inner) = table_grid(&caps);
    // The header is part of the committed tables (lammps_inputs/) and of
    // the LAMMPS references run from them, so it is kept byte for byte;
    // the law is `physics::forces::lj::lj` (src/physics/forces/lj.rs).
    let mut file = format!(
        "# perinet {}: capped Lennard-Jones 12-6 (src/forces/vdw.rs lj()), cap {} sigma, {note}\n",
        env!("CARGO_PKG_VERSION"),
        v.cap_factor
    );
    for (p, r2lo) in lj.iter().zip(inner) {
        let (a, b, rc) = (p.a, p.b, p.rc);
        let r2hi = rc * rc;
        let _ = writeln!(
            file,
            "\nVDW_{a}_{b}\nN {points} RSQ {:.17e} {rc:.17e}\n",
            r2lo.sqrt()
        );
        for k in 0..points {
            // RSQ spacing, as LAMMPS pair_table.cpp computes it.
            let r2 = r2lo + (r2hi - r2lo) * k as f64 / (points - 1) as f64;
            let r = r2.sqrt();
            // lj() is zero at r ≥ rc; the last point takes the
            // limit from inside (LAMMPS interpolates up to it and
            // cuts at rsq < rc² itself).
            let (u, f) = crate::physics::forces::vdw::lj(
                p.eps,
                p.sigma,
                rc,
                v.cap_factor * p.sigma,
                v.shift,
                r.min(rc * (1.0 - 1e-15)),
            );
            let _ = writeln!(
                file,
                "{} {r:.17e} {:.17e} {:.17e}",
                k + 1,
                to_nano(Quantity::EnergyDensity, u / vol),
                to_nano(Quantity::ForceDensity, f / vol)
            );
        }
    }
    (points, file)
}
