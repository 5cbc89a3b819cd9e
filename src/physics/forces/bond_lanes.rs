//! The lanes of the bond loop (`bond_kernel.rs`): the operations of the
//! force law ([`Num`]) on one f64, on four lanes ([`Lanes`]) as
//! `[f64; 4]`, and the [`Backend`]s that load four entries' operands into
//! lanes (the portable one here, AVX2 in `bond_avx2.rs`). Each operation
//! is one IEEE operation per lane, the same in every implementation.

use crate::base::geometry::Vec3;
use crate::model::BondParams;

/// The operations of the force law, on one f64 or on four lanes.
pub(super) trait Num: Copy {
    /// Every lane `x`.
    fn splat(x: f64) -> Self;
    /// self + o.
    fn add(self, o: Self) -> Self;
    /// self − o.
    fn sub(self, o: Self) -> Self;
    /// self × o.
    fn mul(self, o: Self) -> Self;
    /// √self.
    fn sqrt(self) -> Self;
    /// |self|.
    fn abs(self) -> Self;
    /// +0 where |self| < `near`, else self.
    fn dead_zone(self, near: f64) -> Self;
    /// self / r where r > 0, else +0.
    fn div_where_positive(self, r: Self) -> Self;
}

impl Num for f64 {
    #[inline(always)]
    fn splat(x: f64) -> f64 {
        x
    }
    #[inline(always)]
    fn add(self, o: f64) -> f64 {
        self + o
    }
    #[inline(always)]
    fn sub(self, o: f64) -> f64 {
        self - o
    }
    #[inline(always)]
    fn mul(self, o: f64) -> f64 {
        self * o
    }
    #[inline(always)]
    fn sqrt(self) -> f64 {
        f64::sqrt(self)
    }
    #[inline(always)]
    fn abs(self) -> f64 {
        f64::abs(self)
    }
    #[inline(always)]
    fn dead_zone(self, near: f64) -> f64 {
        if self.abs() < near {
            0.0
        } else {
            self
        }
    }
    #[inline(always)]
    fn div_where_positive(self, r: f64) -> f64 {
        if r > 0.0 {
            self / r
        } else {
            0.0
        }
    }
}

/// Four lanes of f64.
pub(super) trait Lanes: Num {
    /// The lanes from an array.
    fn from_array(a: [f64; 4]) -> Self;
    /// The lanes as an array.
    fn to_array(self) -> [f64; 4];
    /// The lanes from `valid` on set to +0.
    fn keep(self, valid: usize) -> Self;
    /// Bit l set where lane l of self > lane l of o (false for NaN).
    fn gt_mask(self, o: Self) -> u32;
}

/// Lane-wise `f` on two arrays.
#[inline(always)]
fn zip4(a: [f64; 4], b: [f64; 4], f: impl Fn(f64, f64) -> f64) -> [f64; 4] {
    [f(a[0], b[0]), f(a[1], b[1]), f(a[2], b[2]), f(a[3], b[3])]
}

impl Num for [f64; 4] {
    #[inline(always)]
    fn splat(x: f64) -> Self {
        [x; 4]
    }
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        zip4(self, o, |a, b| a + b)
    }
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        zip4(self, o, |a, b| a - b)
    }
    #[inline(always)]
    fn mul(self, o: Self) -> Self {
        zip4(self, o, |a, b| a * b)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        self.map(f64::sqrt)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        self.map(f64::abs)
    }
    #[inline(always)]
    fn dead_zone(self, near: f64) -> Self {
        self.map(|x| x.dead_zone(near))
    }
    #[inline(always)]
    fn div_where_positive(self, r: Self) -> Self {
        zip4(self, r, |a, b| a.div_where_positive(b))
    }
}

impl Lanes for [f64; 4] {
    #[inline(always)]
    fn from_array(a: [f64; 4]) -> Self {
        a
    }
    #[inline(always)]
    fn to_array(self) -> [f64; 4] {
        self
    }
    #[inline(always)]
    fn keep(self, valid: usize) -> Self {
        std::array::from_fn(|l| if l < valid { self[l] } else { 0.0 })
    }
    #[inline(always)]
    fn gt_mask(self, o: Self) -> u32 {
        (0..4).fold(0, |m, l| m | (u32::from(self[l] > o[l]) << l))
    }
}

/// Where four entries' operands come from: the positions of their
/// partners and their parameters, as [`Lanes`].
pub(super) trait Backend {
    /// The lanes.
    type V: Lanes;
    /// Whether every partner of the row is below `len − 1` (what a
    /// backend's `LOADS` copy of [`Backend::load`] may then assume).
    fn row_loads(partners: &[u32], len: usize) -> bool;
    /// The positions (x, y, z) of partners `js` and the parameters
    /// (r0, 1/L, c·ν·V_j, s0) at table indices `cur`.
    ///
    /// # Safety
    /// Every `js` below `pos.len()`, with `pos.len() × 3 < 2³¹`; with
    /// `LOADS`, below `pos.len() − 1`; every `cur` below `table.len()`.
    unsafe fn load<const LOADS: bool>(
        pos: &[Vec3],
        table: &[BondParams],
        js: [u32; 4],
        cur: [u32; 4],
    ) -> ([Self::V; 3], [Self::V; 4]);
}

/// The portable backend: plain indexing, lanes as `[f64; 4]`.
pub(super) struct Portable;

impl Backend for Portable {
    type V = [f64; 4];
    #[inline(always)]
    fn row_loads(_: &[u32], _: usize) -> bool {
        false
    }
    #[inline(always)]
    unsafe fn load<const LOADS: bool>(
        pos: &[Vec3],
        table: &[BondParams],
        js: [u32; 4],
        cur: [u32; 4],
    ) -> ([[f64; 4]; 3], [[f64; 4]; 4]) {
        let p = js.map(|j| pos[j as usize]);
        let q = cur.map(|c| table[c as usize]);
        (
            [p.map(|p| p.x), p.map(|p| p.y), p.map(|p| p.z)],
            [
                q.map(|q| q.r0),
                q.map(|q| q.inv_len),
                q.map(|q| q.coef),
                q.map(|q| q.s0),
            ],
        )
    }
}
