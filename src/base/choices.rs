//! The physics choices a scene makes and the force terms read: the
//! bond-breaking rule, the form of the contact force, which same-body
//! pairs van der Waals couples, and the precision of the bond arithmetic.
//! A base module, so that the scene schema
//! (which re-exports them, with their TOML spellings) and the force terms
//! share one definition without the terms importing the scene.

use serde::{Deserialize, Serialize};

/// Which bond-breaking rule the run follows.
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum BreakRule {
    /// perinet: a bond whose stretch exceeds s0 breaks and exerts no force
    /// in that force evaluation.
    Perinet,
    /// LAMMPS peri/pmb: the bond still acts in the evaluation in which its
    /// stretch first exceeds s0 and is gone from the next; no bond breaks in
    /// the set-up evaluation before the first step.
    Lammps,
    /// For validation against LAMMPS `bond_style bpm/spring` only (the
    /// `export-lammps --bonds bpm` deck): a bond breaks when |s| > s0, in
    /// compression too, and exerts no force in that evaluation; the pair
    /// terms run before the bonds (LAMMPS's order: a pair whose bond breaks
    /// feels contact and van der Waals from the next evaluation) and keep
    /// no separation history (a broken pair feels the plain potentials).
    Bpm,
}

/// Form of the short-range contact force.
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum ContactForm {
    /// LAMMPS peri/pmb's built-in force on every pair, bonded or not:
    /// d_ij = min(0.9|ξ_ij|, 1.35 lc), magnitude 15 c V_j (d_ij − r)/δ.
    Lammps,
    /// Between nodes not joined by an intact bond, closer than `range_nm`:
    /// magnitude 15 c V_j (range − r)/δ.
    Fiber,
}

/// Same-body pairs in van der Waals.
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum SameBody {
    /// No van der Waals within a fiber or CNT (the paper: between fibers).
    Exclude,
    /// Also within a body, between nodes not joined by a bond.
    IncludeUnbonded,
}

/// Precision of the bond term's arithmetic (`run.precision`).
#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum Precision {
    /// Double precision throughout (the default and the only one
    /// perinet computes in; LAMMPS's arithmetic).
    #[default]
    F64,
    /// Single precision: parsed so that the scene check refuses it by
    /// name (perinet has no f32 bond loop: one measured 0.95–1.13× the
    /// f64 loop's speed, too little for its errors).
    F32,
}

impl Precision {
    /// Whether it is the default, f64 (so that a scene without the key
    /// serializes as before).
    pub fn is_f64(&self) -> bool {
        *self == Precision::F64
    }
}
