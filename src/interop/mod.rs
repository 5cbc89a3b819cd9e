//! The interop layer: LAMMPS decks in and out, dumps, comparison.

pub mod lammps;
