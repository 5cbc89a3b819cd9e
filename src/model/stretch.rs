//! The per-node critical stretch of LAMMPS's α rule (pair_style peri/pmb,
//! pair_peri_pmb.cpp): s0_i of the previous force evaluation, which the
//! next one compares bonds against (threshold min(s0_i, s0_j)). Kept only
//! when `bonds.critical_stretch_alpha` ≠ 0; see
//! [`crate::forces::AlphaBondForce`].

use std::sync::atomic::{AtomicU64, Ordering::Relaxed};

/// s0_i per node (f64 bits), empty unless the α rule is on. LAMMPS starts
/// every atom at DBL_MAX (atom_vec_peri.cpp), so nothing breaks in the
/// set-up evaluation; a node without intact bonds goes back to DBL_MAX.
#[derive(Debug, Default)]
pub struct StretchLimits {
    bits: Vec<AtomicU64>,
}

impl StretchLimits {
    /// LAMMPS's DBL_MAX: the limit of a node before the first evaluation
    /// and of a node without intact bonds.
    pub const UNSET: f64 = f64::MAX;

    /// Limits of `n` nodes, all [`StretchLimits::UNSET`].
    pub fn unset(n: usize) -> StretchLimits {
        StretchLimits::from_values(&vec![Self::UNSET; n])
    }

    /// Limits with the given values.
    pub fn from_values(v: &[f64]) -> StretchLimits {
        StretchLimits {
            bits: v.iter().map(|x| AtomicU64::new(x.to_bits())).collect(),
        }
    }

    /// Whether the rule is off (no limits kept).
    pub fn is_empty(&self) -> bool {
        self.bits.is_empty()
    }

    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.bits.len()
    }

    /// s0_i of node i.
    #[inline]
    pub fn get(&self, i: usize) -> f64 {
        f64::from_bits(self.bits[i].load(Relaxed))
    }

    /// Every node's s0_i.
    pub fn values(&self) -> Vec<f64> {
        (0..self.len()).map(|i| self.get(i)).collect()
    }

    /// Replaces every s0_i (the end of an evaluation: LAMMPS copies
    /// s0_new into s0 after the bond loop). `v` has one value per node.
    pub fn store(&self, v: &[f64]) {
        assert_eq!(v.len(), self.bits.len(), "one stretch limit per node");
        for (b, x) in self.bits.iter().zip(v) {
            b.store(x.to_bits(), Relaxed);
        }
    }

    /// The f64 bits of every limit, for checkpoints.
    pub fn bits(&self) -> &[AtomicU64] {
        &self.bits
    }
}
