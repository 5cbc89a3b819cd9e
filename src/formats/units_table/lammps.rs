//! The columns of the LAMMPS files perinet writes, `dump.lammpstrj` and
//! `network.data`, in a LAMMPS unit system, and the names of its units.

use super::{col, Column, Row, ONE};
use crate::base::units::{LammpsUnits, Quantity};

/// The name of `q`'s unit in the LAMMPS system `u` (LAMMPS manual,
/// `units`; a force density is a force over a volume, peri's `f`).
/// Only the quantities perinet writes back in a deck's units have one:
/// length, time, velocity and force density (the LAMMPS files), energy
/// (`perinet run`'s rows and `--log`).
pub fn lammps_unit_name(u: LammpsUnits, q: Quantity) -> Option<&'static str> {
    use LammpsUnits::*;
    use Quantity::*;
    Some(match (u, q) {
        (Si, Length) => "m",
        (Si, Time) => "s",
        (Si, Velocity) => "m/s",
        (Si, ForceDensity) => "N/m^3",
        (Si, Energy) => "J",
        (Cgs, Length) => "cm",
        (Cgs, Time) => "s",
        (Cgs, Velocity) => "cm/s",
        (Cgs, ForceDensity) => "dyn/cm^3",
        (Cgs, Energy) => "erg",
        // micro: picogram-micrometer/microsecond^2 = 1e-9 N; energy
        // picogram-micrometer^2/microsecond^2 = 1e-15 J.
        (Micro, Length) => "um",
        (Micro, Time) => "us",
        (Micro, Velocity) => "um/us",
        (Micro, ForceDensity) => "nN/um^3",
        (Micro, Energy) => "fJ",
        // nano: attogram-nanometer/nanosecond^2 = 1e-12 N; energy
        // attogram-nanometer^2/nanosecond^2 = 1e-21 J (not perinet's aJ).
        (Nano, Length) => "nm",
        (Nano, Time) => "ns",
        (Nano, Velocity) => "nm/ns",
        (Nano, ForceDensity) => "pN/nm^3",
        (Nano, Energy) => "zJ",
        (Metal, Length) => "angstrom",
        (Metal, Time) => "ps",
        (Metal, Velocity) => "angstrom/ps",
        (Metal, ForceDensity) => "eV/angstrom^4",
        (Metal, Energy) => "eV",
        (Real, Length) => "angstrom",
        (Real, Time) => "fs",
        (Real, Velocity) => "angstrom/fs",
        (Real, ForceDensity) => "kcal/mol/angstrom^4",
        (Real, Energy) => "kcal/mol",
        _ => return None,
    })
}

/// The unit of `q` in `u`, for the tables (every quantity asked for has
/// a name in [`lammps_unit_name`]).
fn lu(u: LammpsUnits, q: Quantity) -> Option<&'static str> {
    Some(lammps_unit_name(u, q).unwrap_or("?"))
}

/// Optional columns of `dump.lammpstrj` ([`dump_columns`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct DumpExtras {
    /// A `mol` column (fiber + 1).
    pub mol: bool,
    /// A `c_nbond` column (the bpm rule).
    pub nbond: bool,
}

/// The columns of `dump.lammpstrj` in the LAMMPS system `u`, in the
/// order of its `ITEM: ATOMS` line ([`crate::formats::dump::write_frame`]).
pub fn dump_columns(u: LammpsUnits, extra: DumpExtras) -> Vec<Column> {
    use Quantity::*;
    let (l, v, f) = (lu(u, Length), lu(u, Velocity), lu(u, ForceDensity));
    let mut rows: Vec<Row> = vec![
        ("id", ONE, Some(1), "node id (nodes.csv's id)"),
        ("type", ONE, Some(1), "material + 1"),
    ];
    if extra.mol {
        rows.push(("mol", ONE, Some(1), "fiber + 1"));
    }
    for (n, un, w) in [
        ("x", l, "position"),
        ("y", l, "position"),
        ("z", l, "position"),
        ("vx", v, "velocity"),
        ("vy", v, "velocity"),
        ("vz", v, "velocity"),
        ("fx", f, "force density (LAMMPS peri's f)"),
        ("fy", f, "force density (LAMMPS peri's f)"),
        ("fz", f, "force density (LAMMPS peri's f)"),
        ("c_damage", ONE, "damage: broken over initial bonds"),
    ] {
        rows.push((n, un, None, w));
    }
    if extra.nbond {
        rows.push(("c_nbond", ONE, None, "intact bonds (bpm rule)"));
    }
    rows.iter().map(col).collect()
}

/// The columns of a dump of `layout` (a scene's `run.dump_columns` and
/// `run.damage_column`), in its order and under its names, in its LAMMPS
/// units: each described as in [`dump_columns`].
pub fn dump_layout_columns(layout: &crate::formats::dump::DumpLayout) -> Vec<Column> {
    use crate::formats::dump::Column as D;
    let all = dump_columns(
        layout.units,
        DumpExtras {
            mol: true,
            nbond: true,
        },
    );
    layout
        .names()
        .zip(layout.columns())
        .filter_map(|(name, c)| {
            let key = if *c == D::Damage { "c_damage" } else { name };
            let mut col = all.iter().find(|a| a.name == key)?.clone();
            col.name = name.to_string();
            Some(col)
        })
        .collect()
}

/// The columns of `network.data`'s `Atoms # bond` and `Bonds` sections
/// in the LAMMPS system `u` ([`crate::formats::lammps_data::write_bond_data`]).
pub fn network_data_columns(u: LammpsUnits) -> Vec<Column> {
    let l = lu(u, Quantity::Length);
    let rows: [Row; 10] = [
        (
            "atom-ID",
            ONE,
            Some(1),
            "node id (nodes.csv's id, the dump's id)",
        ),
        ("molecule-ID", ONE, Some(1), "fiber + 1"),
        ("atom-type", ONE, Some(1), "material + 1 (the dump's type)"),
        ("x", l, None, "initial position"),
        ("y", l, None, "initial position"),
        ("z", l, None, "initial position"),
        ("bond-ID", ONE, Some(1), "bond number"),
        (
            "bond-type",
            ONE,
            Some(1),
            "bond family: 1 fiber, 2 cnt, 3 solid, 4 crossover, 5 interface",
        ),
        ("atom1", ONE, Some(1), "a bonded node's id"),
        ("atom2", ONE, Some(1), "the other bonded node's id"),
    ];
    rows.iter().map(col).collect()
}
