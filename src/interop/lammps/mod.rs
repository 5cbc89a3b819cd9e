//! LAMMPS interoperability: reading `atom_style peri` data files and
//! `dump custom` files, comparing dumps node by node, exporting scenes as
//! decks and importing peri/pmb decks as scenes, never over their inputs
//! or a user's file ([`replace`]).

pub mod compare;
pub mod export;
#[cfg(feature = "plot")]
pub mod frames;
pub mod import;
pub mod replace;

pub use crate::formats::dump;
pub use crate::formats::dump::{parse_dump, read_dump, DumpFrame};
pub use crate::formats::lammps_data::{parse_peri_data, read_peri_data, PeriAtom};
pub use compare::{
    compare, compare_fields, compare_with, one_sided, parse_fields, CompareOptions, Comparison,
    Damage, Partial, TIME_REL_TOL,
};
pub use export::bpm;
pub use export::bpm::{export_bpm, export_bpm_with, BpmExport, BpmOptions};
pub use export::{export, Export};
