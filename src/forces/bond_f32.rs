//! The PMB bond term in reduced precision (`run.precision = "f32"`,
//! opt-in): the same force law as [`super::bond`] (Silling 2000; LAMMPS
//! pair_peri_pmb), f_ij = c ν V_j s (y_j − y_i)/|y_j − y_i| with
//! s = (|y_j − y_i| − |ξ|)/L, with the length, stretch and force factor in
//! single precision.
//!
//! Per entry: the bond vector d = y_j − y_i is taken in f64 from the f64
//! positions (so that a large coordinate costs no precision) and rounded to
//! f32; r = |d|, dr = r − r0, s = dr·(1/L), c ν V_j s and the factor
//! c ν V_j s / r are computed in f32 from the parameters rounded to f32
//! (the table [`BondForceF32`] keeps, 16 bytes a row); the force d·factor
//! and the energy ¼ c ν V_j s dr are formed and summed in f64, in the four
//! lanes and fixed order of the f64 loop. Breaking tests the f32 stretch
//! against the f32 critical stretch; both directions of a bond still see
//! the same bits (rounding is odd-symmetric), so both break together.
//!
//! Each entry's arithmetic is elementwise IEEE single precision (no fused
//! multiply-add), so the AVX2 loop (`bond_f32_avx2.rs`, eight entries at a
//! time) and the portable one here (one at a time) give the same bits, on
//! any number of threads.

use super::bond::{assert_contract, simd_enabled};
use super::bond_kernel::{add_lane, break_at, evaluate, finish_node, over, Flags, Lanes};
use super::{EvalCtx, ForceTerm};
use crate::error::{Error, Result};
use crate::geometry::Vec3;
use crate::model::{BondFamily, BondParams, Model};
use std::sync::atomic::Ordering::Relaxed;

/// LAMMPS's NEAR_ZERO (pair_peri.h), rounded to f32.
pub(super) const NEAR_ZERO_F32: f32 = super::bond_kernel::NEAR_ZERO as f32;

/// One family's parameter table in f32: (r0, 1/L, c·ν·V_j, s0) per row,
/// row q the f64 table's row q rounded.
pub(super) type Table32 = Vec<[f32; 4]>;

/// The PMB bond term in reduced precision, over every bond family.
#[derive(Debug)]
pub struct BondForceF32 {
    tables: Vec<Table32>,
}

impl BondForceF32 {
    /// The term for `model`: each family's parameters rounded to f32.
    /// Refuses parameters that f32 cannot hold (a finite value that
    /// overflows, or a nonzero one below f32's smallest normal number),
    /// naming the family, row and value.
    pub fn new(model: &Model) -> Result<BondForceF32> {
        let tables = model
            .bonds
            .iter()
            .enumerate()
            .map(|(k, fam)| table32(k, fam.table()))
            .collect::<Result<Vec<_>>>()?;
        Ok(BondForceF32 { tables })
    }
}

/// The f32 rows of one family's table, checked.
fn table32(family: usize, table: &[BondParams]) -> Result<Table32> {
    let names = ["r0", "1/L", "c*nu*V_j", "s0"];
    let mut out = Vec::with_capacity(table.len());
    for (q, p) in table.iter().enumerate() {
        let row = [p.r0, p.inv_len, p.coef, p.s0];
        let row32 = row.map(|v| v as f32);
        for (c, (&v, &w)) in row.iter().zip(&row32).enumerate() {
            let overflow = v.is_finite() && !w.is_finite();
            let underflow = v != 0.0 && w.abs() < f32::MIN_POSITIVE;
            if overflow || underflow {
                return Err(Error::invalid(
                    "run.precision",
                    "\"f32\"",
                    format!(
                        "bond family {family}, parameter row {q}: {} = {v:e} does not fit f32 (normal range {:e}..{:e}); use precision \"f64\"",
                        names[c],
                        f32::MIN_POSITIVE,
                        f32::MAX
                    ),
                ));
            }
        }
        out.push(row32);
    }
    Ok(out)
}

/// One bond entry in f32 (see the module doc): its force factor and
/// energy in f64, after breaking it if it breaks (as
/// [`super::bond_kernel::one`] does in f64). `p` is the entry's f32
/// parameters, `d` its bond vector in f64.
#[inline(always)]
pub(super) fn one32(
    fam: &BondFamily,
    p: [f32; 4],
    (i, b): (usize, usize),
    d: [f64; 3],
    fl: Flags,
    vol_i: f64,
) -> (f64, f64) {
    let (x, y, z) = (d[0] as f32, d[1] as f32, d[2] as f32);
    let r = (x * x + y * y + z * z).sqrt();
    let e = r - p[0];
    let dr = if e.abs() < NEAR_ZERO_F32 { 0.0 } else { e };
    let s = dr * p[1];
    let rk = p[2] * s;
    let fac = if r > 0.0 { rk / r } else { 0.0 };
    if fl.allow_breaking && over(f64::from(s), f64::from(p[3]), fl.bpm) {
        let (r, rk, dr, fac) = (r.into(), rk.into(), dr.into(), fac.into());
        break_at(fam, (i, b), r, rk, dr, fac, d, vol_i);
        if !fl.lammps {
            return (0.0, 0.0);
        }
    }
    (f64::from(fac), 0.25 * f64::from(rk) * f64::from(dr))
}

/// The bonds of one row (node i in one family), one by one, entry k of
/// the row into lane k mod 4.
fn row(
    (fam, table): (&BondFamily, &Table32),
    i: usize,
    pos: &[Vec3],
    fl: Flags,
    vol_i: f64,
    lanes: &mut Lanes,
) {
    let xi = pos[i];
    let start = fam.offsets()[i];
    let end = fam.offsets()[i + 1];
    for (k, b) in (start..end).enumerate() {
        let pj = pos[fam.partner(b) as usize];
        let d = [pj.x - xi.x, pj.y - xi.y, pj.z - xi.z];
        let p = table[fam.current_params()[b].load(Relaxed) as usize];
        let (fac, w) = one32(fam, p, (i, b), d, fl, vol_i);
        add_lane(lanes, k % 4, d, fac, w);
    }
}

/// The bond forces of the nodes `first..first + f.len()`: the AVX2 loop
/// when [`simd_enabled`], else the portable one (the same bits).
fn chunk(
    (fams, tables): (&[BondFamily], &[Table32]),
    vol: &[f64],
    pos: &[Vec3],
    first: usize,
    (f, e): (&mut [Vec3], &mut [f64]),
    fl: Flags,
) {
    assert_contract(fams, pos, first, f, e);
    assert!(fams.len() == tables.len());
    assert!(fams
        .iter()
        .zip(tables)
        .all(|(fam, t)| fam.table().len() == t.len()));
    #[cfg(target_arch = "x86_64")]
    {
        if simd_enabled() {
            // SAFETY: the CPU supports AVX2 (simd_enabled checked it);
            // partner indices are below pos.len() (assert_contract);
            // parameter indices are inside each family's table (as for
            // the f64 loop), and each f32 table has its family's length
            // (asserted just above).
            unsafe {
                super::bond_f32_avx2::chunk_for(fl)((fams, tables), vol, pos, first, (f, e), fl)
            };
            return;
        }
    }
    for (k, (fi, ei)) in f.iter_mut().zip(e.iter_mut()).enumerate() {
        let i = first + k;
        let mut lanes: Lanes = [[0.0; 4]; 4];
        for (fam, table) in fams.iter().zip(tables) {
            row((fam, table), i, pos, fl, vol[i], &mut lanes);
        }
        finish_node(&lanes, fi, ei, vol[i], fl.want_energy);
    }
}

impl ForceTerm for BondForceF32 {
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
        let tables = &self.tables[..];
        let vol = &model.nodes.volume[..];
        evaluate(fams, force, node_energy, |first, f, e| {
            chunk((fams, tables), vol, pos, first, (f, e), fl)
        })
    }
}
