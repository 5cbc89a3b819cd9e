//! LAMMPS interoperability: reading `atom_style peri` data files.

mod data;

pub use data::{read_peri_data, PeriAtom};
