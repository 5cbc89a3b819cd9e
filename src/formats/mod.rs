//! The file formats perinet writes and reads back, one module a format,
//! each holding its writer and its reader: VTK frames ([`vtk`]), the
//! LAMMPS-style dump ([`dump`]), LAMMPS `Atoms # peri` data files
//! ([`lammps_data`]), `energy.csv` ([`energy_csv`]) and `summary.json`
//! ([`summary`]), and the check of the records of the two
//! appended files on resume ([`records`]). A format here knows bytes and numbers,
//! not simulations: its writer takes plain slices (or a source trait),
//! and the files' paths, atomic writes and appends belong to
//! [`crate::io::output`].

pub mod dump;
pub mod energy_csv;
pub mod lammps_data;
pub mod records;
pub mod summary;
pub mod units_table;
pub mod vtk;
