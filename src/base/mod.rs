//! The base layer: errors, units, geometry, bounded file reading, atomic files, the neighbour search, the physics choices. Imports nothing above it.

pub mod bounded;
pub mod choices;
pub mod error;
pub mod files;
pub mod geometry;
pub mod neighbors;
pub mod units;
