//! The physics layer: force terms and boundary conditions, on the model's own types.

pub mod bc;
pub mod forces;
