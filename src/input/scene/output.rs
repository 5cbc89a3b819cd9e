//! The scene's LAMMPS side: the `[lammps]` table (the unit system of the
//! deck the scene stands for) and the checks of the dump's file name and
//! columns (`run.dump_file`, `run.dump_columns`, `run.damage_column`).

use super::{BreakRule, RunSpec};
use crate::base::error::{Error, Result};
use crate::base::units::LammpsUnits;
use crate::formats::dump::{Column, DumpLayout, NBOND_COLUMN};
use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// The LAMMPS side of a scene (the `[lammps]` table).
#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, PartialEq, Eq)]
#[serde(from = "LammpsTable", into = "LammpsTable")]
pub struct LammpsSpec {
    /// The LAMMPS unit system of the scene's deck (`units` command): one
    /// of si, cgs, micro, nano, metal, real (`lj` is refused with its
    /// reason); default nano. The run's dump is written in it, `perinet
    /// compare` expects it, and `perinet export-lammps` writes the deck
    /// and data file in it.
    pub units: LammpsUnits,
    /// Whether the scene names its system (`[lammps] units`, which the
    /// scene of every imported deck does, nano included): `perinet run`'s
    /// progress rows and `--log` are then in it ([`LammpsSpec::deck_units`]).
    pub units_named: bool,
}

impl LammpsSpec {
    /// Whether it is the default (nano, not named), so that a scene
    /// without the table serializes without it.
    pub fn is_default(&self) -> bool {
        self.deck_units().is_none()
    }

    /// The deck's unit system when the scene has one: named in the table
    /// ([`LammpsSpec::units_named`]) or other than nano; `None` for a
    /// scene of perinet's own (nm, ns, aJ).
    pub fn deck_units(&self) -> Option<LammpsUnits> {
        (self.units_named || self.units != LammpsUnits::Nano).then_some(self.units)
    }
}

/// The `[lammps]` table as written: `units` or nothing.
#[derive(Clone, Copy, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
struct LammpsTable {
    #[serde(default, with = "units_name", skip_serializing_if = "Option::is_none")]
    units: Option<LammpsUnits>,
}

impl From<LammpsTable> for LammpsSpec {
    fn from(t: LammpsTable) -> LammpsSpec {
        LammpsSpec {
            units: t.units.unwrap_or_default(),
            units_named: t.units.is_some(),
        }
    }
}

impl From<LammpsSpec> for LammpsTable {
    fn from(s: LammpsSpec) -> LammpsTable {
        LammpsTable {
            units: s.deck_units(),
        }
    }
}

/// A named [`LammpsUnits`] as its `units` command name in TOML.
mod units_name {
    use super::*;

    pub fn serialize<S: Serializer>(
        u: &Option<LammpsUnits>,
        s: S,
    ) -> std::result::Result<S::Ok, S::Error> {
        match u {
            Some(u) => s.serialize_str(u.name()),
            None => s.serialize_none(),
        }
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(
        d: D,
    ) -> std::result::Result<Option<LammpsUnits>, D::Error> {
        let name = String::deserialize(d)?;
        LammpsUnits::parse(&name)
            .map(Some)
            .map_err(serde::de::Error::custom)
    }
}

/// The dump's file name of a scene that names none.
pub const DEFAULT_DUMP_FILE: &str = "dump.lammpstrj";

/// The names of a run directory's other files, which `run.dump_file` may
/// not take (besides `frame_NNNN.*` and names starting with a dot: the
/// frames, the lock and the temporaries).
pub const OTHER_RUN_FILES: [&str; 11] = [
    "scene.toml",
    "energy.csv",
    "checkpoint.bin",
    "summary.json",
    "units.json",
    "network.data",
    "frames.vtk.series",
    "frames.vtp.series",
    "frames.vtu.series",
    "nodes.csv",
    "stats.json",
];

impl RunSpec {
    /// The dump's columns: `run.dump_columns`, or perinet's default (`id
    /// type x y z vx vy vz fx fy fz`, the damage column, and `c_nbond`
    /// with the bpm rule).
    pub fn dump_column_names(&self) -> Vec<String> {
        match &self.dump_columns {
            Some(c) => c.clone(),
            None => {
                DumpLayout::default_columns(&self.damage_column, self.break_rule == BreakRule::Bpm)
            }
        }
    }
}

/// `run.dump_file`, `run.damage_column` and `run.dump_columns`: a plain
/// file name that is no other run file's; a damage column `c_<name>`; and
/// columns perinet writes ([`Column`]), `c_nbond` only with the bpm rule.
pub(super) fn check_dump(r: &RunSpec) -> Result<()> {
    let f = &r.dump_file;
    let why = if f.is_empty() {
        Some("is empty".to_string())
    } else if f.contains('/') || f.contains('\0') {
        Some("is not a plain file name: the dump is written in the run directory".into())
    } else if f.starts_with('.') {
        Some("starts with a dot (the run directory's lock and temporary files do)".into())
    } else if OTHER_RUN_FILES.contains(&f.as_str()) || f.starts_with("frame_") {
        Some("is the name of another file of the run directory".into())
    } else {
        None
    };
    if let Some(why) = why {
        return Err(Error::invalid("run.dump_file", format!("{f:?}"), why));
    }
    let d = &r.damage_column;
    if d.len() < 3 || !d.starts_with("c_") || d == NBOND_COLUMN || d.contains(char::is_whitespace) {
        return Err(Error::invalid(
            "run.damage_column",
            format!("{d:?}"),
            "must be a compute column `c_<id>` (LAMMPS compute damage/atom), not c_nbond",
        ));
    }
    let names = r.dump_column_names();
    let layout =
        DumpLayout::new(&names, d, LammpsUnits::Nano, false).map_err(|(k, why)| match k {
            Some(k) => Error::invalid(
                format!("run.dump_columns[{k}]"),
                format!("{:?}", names[k]),
                why,
            ),
            None => Error::invalid("run.dump_columns", format!("{names:?}"), why),
        })?;
    if layout.has(Column::Nbond) && r.break_rule != BreakRule::Bpm {
        return Err(Error::invalid(
            "run.dump_columns",
            format!("{names:?}"),
            "has c_nbond, which only run.break_rule = \"bpm\" writes",
        ));
    }
    Ok(())
}
