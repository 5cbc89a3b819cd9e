//! The per-node critical stretch of LAMMPS's α rule (pair_style peri/pmb,
//! pair_peri_pmb.cpp): s0_i of the previous force evaluation, which the
//! next one compares bonds against (threshold min(s0_i, s0_j)). Kept by
//! the α rule's term ([`crate::physics::forces::AlphaBondForce`]) when
//! `bonds.critical_stretch_alpha` ≠ 0.

/// s0_i per node, empty before the α rule's first evaluation. LAMMPS
/// starts every atom at DBL_MAX (atom_vec_peri.cpp), so nothing breaks in
/// the set-up evaluation; a node without intact bonds goes back to
/// DBL_MAX.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct StretchLimits {
    values: Vec<f64>,
}

impl StretchLimits {
    /// LAMMPS's DBL_MAX: the limit of a node before the first evaluation
    /// and of a node without intact bonds.
    pub const UNSET: f64 = f64::MAX;

    /// Limits of `n` nodes, all [`StretchLimits::UNSET`].
    pub fn unset(n: usize) -> StretchLimits {
        StretchLimits::from_values(vec![Self::UNSET; n])
    }

    /// Limits with the given values.
    pub fn from_values(values: Vec<f64>) -> StretchLimits {
        StretchLimits { values }
    }

    /// Whether no limits are kept.
    pub fn is_empty(&self) -> bool {
        self.values.is_empty()
    }

    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.values.len()
    }

    /// s0_i of node i.
    #[inline]
    pub fn get(&self, i: usize) -> f64 {
        self.values[i]
    }

    /// Every node's s0_i.
    pub fn values(&self) -> &[f64] {
        &self.values
    }
}
