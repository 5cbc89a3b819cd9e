//! The verification layer: analytic cases, LAMMPS validation, the paper's reproduction.

#[cfg(feature = "verify")]
pub mod analytic;
#[cfg(feature = "verify")]
pub mod case;
#[cfg(feature = "verify")]
pub mod ensemble;
#[cfg(feature = "verify")]
pub mod reproduce;
#[cfg(feature = "verify")]
pub mod validate;
