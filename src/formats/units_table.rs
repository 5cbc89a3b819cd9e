//! The unit and index base of every column and field of a run's files,
//! in one table: `units.json` is written from it ([`units_json`]), and
//! the units tables of `README.md` ([`readme_table`]) and `docs/cli.md`
//! ([`full_table`]) are generated from it (tests/units_json.rs fails when
//! either file's table differs).
//!
//! Units are plain strings a program can parse (pint reads them all):
//! `"nm"`, `"ns"`, `"aJ"`, `"nm/ns"`, `"pN/nm^3"`, `"1"` for a
//! dimensionless number or a count; a field that is not a quantity (text,
//! a boolean) has no unit (`null` in `units.json`). perinet's own files
//! are in nm, ns and fg, so energies in aJ and forces in nN (see
//! [`crate::base::units`]); `dump.lammpstrj` and `network.data` are in a
//! LAMMPS unit system ([`LammpsUnits`], `nano` unless the scene says
//! otherwise).
//!
//! An index column names its base: `nodes.csv` counts `id` from 1 and
//! `fiber`, `family` and `material` from 0; the LAMMPS files count
//! everything from 1 (`type` is the material + 1, `mol` the fiber + 1).

use crate::base::units::LammpsUnits;

mod lammps;
pub use lammps::{
    dump_columns, dump_layout_columns, lammps_unit_name, network_data_columns, DumpExtras,
};

/// One column of a file (or field of `summary.json`).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Column {
    /// Its name as the file has it; a name with `<...>` stands for a
    /// family of columns ([`ENERGY_TERM`], [`ENERGY_REACTION`]).
    pub name: String,
    /// Its unit, `None` for a field that is not a quantity.
    pub unit: Option<&'static str>,
    /// The first value of an index column (0 or 1).
    pub base: Option<u8>,
    /// What it holds (one short phrase).
    pub what: &'static str,
}

/// A table row: (name, unit, base, meaning).
type Row = (&'static str, Option<&'static str>, Option<u8>, &'static str);

fn col(r: &Row) -> Column {
    Column {
        name: r.0.to_string(),
        unit: r.1,
        base: r.2,
        what: r.3,
    }
}

const ONE: Option<&str> = Some("1");
const AJ: Option<&str> = Some("aJ");
const NS: Option<&str> = Some("ns");

/// `energy.csv` up to the pair terms' columns
/// ([`crate::formats::energy_csv::header`]).
const ENERGY_HEAD: [Row; 4] = [
    ("step", ONE, None, "step number"),
    ("time", NS, None, "simulated time"),
    ("kinetic", AJ, None, "kinetic energy"),
    ("strain", AJ, None, "bond strain energy"),
];

/// The column of each pair term of `energy.csv` (its name, as `contact`
/// or `vdw`).
pub const ENERGY_TERM: (&str, &str, &str) = ("<term>", "aJ", "a pair term's energy");

/// `energy.csv` after the pair terms' columns.
const ENERGY_TAIL: [Row; 11] = [
    ("total", AJ, None, "kinetic + strain + pair energies"),
    ("external_work", AJ, None, "work done by the boundaries"),
    (
        "broken_energy",
        AJ,
        None,
        "energy carried off by broken bonds",
    ),
    (
        "critical_energy",
        AJ,
        None,
        "broken_energy had each bond broken at s0",
    ),
    (
        "switched_energy",
        AJ,
        None,
        "energy pair terms gained switching on",
    ),
    (
        "residual",
        AJ,
        None,
        "energy ledger drift (0 up to integration error)",
    ),
    ("dt", NS, None, "time step"),
    ("broken_bonds", ONE, None, "bonds broken so far"),
    ("damage_max", ONE, None, "largest node damage"),
    ("damage_mean", ONE, None, "mean node damage"),
    ("damaged_nodes", ONE, None, "nodes with damage above 0"),
];

/// The three columns of each boundary of `energy.csv`: its reaction force.
pub const ENERGY_REACTION: (&str, &str, &str) = (
    "<boundary>_fx, _fy, _fz",
    "nN",
    "reaction force on a boundary",
);

/// The columns of an `energy.csv` whose pair terms are `terms` and whose
/// boundaries are `boundaries`, in the file's order.
pub fn energy_columns<'a>(
    terms: impl IntoIterator<Item = &'a str>,
    boundaries: impl IntoIterator<Item = &'a str>,
) -> Vec<Column> {
    let mut out: Vec<Column> = ENERGY_HEAD.iter().map(col).collect();
    for t in terms {
        out.push(Column {
            name: t.to_string(),
            unit: Some(ENERGY_TERM.1),
            base: None,
            what: ENERGY_TERM.2,
        });
    }
    out.extend(ENERGY_TAIL.iter().map(col));
    for b in boundaries {
        for ax in ["x", "y", "z"] {
            out.push(Column {
                name: format!("{b}_f{ax}"),
                unit: Some(ENERGY_REACTION.1),
                base: None,
                what: ENERGY_REACTION.2,
            });
        }
    }
    out
}

/// The fields of `summary.json`, in its order (`crate::io::run::Summary`).
const SUMMARY: [Row; 34] = [
    ("scene", None, None, "scene name"),
    (
        "status",
        None,
        None,
        "completed, stopped, unstable or energy_not_conserved",
    ),
    (
        "error",
        None,
        None,
        "why the run is not to be trusted (null if it is)",
    ),
    ("nodes", ONE, None, "nodes"),
    ("bonds", ONE, None, "bonds (each counted once)"),
    (
        "bytes_per_bond_entry",
        Some("B"),
        None,
        "memory per bond entry",
    ),
    ("peak_rss_bytes", Some("B"), None, "peak resident memory"),
    (
        "peak_rss_bytes_per_node",
        Some("B"),
        None,
        "peak_rss_bytes per node",
    ),
    (
        "peak_rss_bytes_per_bond_entry",
        Some("B"),
        None,
        "peak_rss_bytes per bond entry",
    ),
    ("steps", ONE, None, "steps reached"),
    ("dt", NS, None, "time step at step 0"),
    (
        "adaptive_dt",
        None,
        None,
        "whether the time step followed the pairs",
    ),
    ("dt_min", NS, None, "smallest time step"),
    ("dt_max", NS, None, "largest time step"),
    ("dt_updates", ONE, None, "times the adaptive step changed"),
    ("dt_limit", None, None, "what set the time step last"),
    ("stable_dt", NS, None, "stable time step of the bonds"),
    (
        "stable_dt_pairs",
        NS,
        None,
        "stable time step with the pair terms",
    ),
    (
        "dt_above_pair_limit",
        None,
        None,
        "whether a fixed step exceeded stable_dt_pairs",
    ),
    ("time_ns", NS, None, "simulated time"),
    (
        "wall_seconds",
        Some("s"),
        None,
        "wall time of this invocation",
    ),
    (
        "node_steps_per_second",
        Some("1/s"),
        None,
        "node updates per second",
    ),
    (
        "bond_updates_per_second",
        Some("1/s"),
        None,
        "bond entries evaluated per second",
    ),
    ("broken_bonds", ONE, None, "bonds broken"),
    (
        "broken_energy",
        AJ,
        None,
        "energy carried off by broken bonds",
    ),
    (
        "max_abs_residual",
        AJ,
        None,
        "largest |residual| of energy.csv",
    ),
    (
        "max_kinetic",
        AJ,
        None,
        "largest kinetic energy of energy.csv",
    ),
    (
        "residual_ratio",
        ONE,
        None,
        "max_abs_residual / max_kinetic",
    ),
    (
        "energy_conserved",
        None,
        None,
        "whether residual_ratio stayed within 1 %",
    ),
    (
        "energy_violation_step",
        ONE,
        None,
        "step the ledger first failed (null if never)",
    ),
    (
        "neighbor_builds",
        ONE,
        None,
        "[term, neighbor-list builds] pairs",
    ),
    ("threads", ONE, None, "worker threads"),
    ("perinet_version", None, None, "perinet version"),
    (
        "relaxation_iterations",
        ONE,
        None,
        "relaxation iterations of a quasi-static run (null for an explicit run)",
    ),
];

/// The fields of `summary.json`, in its order.
pub fn summary_fields() -> Vec<Column> {
    SUMMARY.iter().map(col).collect()
}

/// The columns of `nodes.csv` (`perinet generate`), in its order.
const NODES: [Row; 8] = [
    (
        "id",
        ONE,
        Some(1),
        "node id (the dump's and network.data's id)",
    ),
    (
        "fiber",
        ONE,
        Some(0),
        "body: fiber, CNT or block (network.data's molecule - 1)",
    ),
    ("family", ONE, Some(0), "group: fiber family, CNT or block"),
    ("material", ONE, Some(0), "material (the dump's type - 1)"),
    ("x", Some("nm"), None, "position"),
    ("y", Some("nm"), None, "position"),
    ("z", Some("nm"), None, "position"),
    ("volume", Some("nm^3"), None, "node volume"),
];

/// The columns of `nodes.csv`, in its order.
pub fn nodes_columns() -> Vec<Column> {
    NODES.iter().map(col).collect()
}

/// `units.json`: for each file (name, columns) an object mapping each
/// column to its unit (`null` for none), then `index_base`, mapping each
/// file's index columns to their first value, and `lammps_units`, the
/// LAMMPS system of the LAMMPS files. Pretty JSON in the files' order,
/// with a newline.
pub fn units_json(files: &[(&str, Vec<Column>)], lammps: LammpsUnits) -> String {
    let q = |s: &str| serde_json::Value::from(s).to_string();
    let mut s = String::from("{\n");
    for (file, cols) in files {
        s.push_str(&format!("  {}: {{\n", q(file)));
        let body: Vec<String> = cols
            .iter()
            .map(|c| {
                let unit = c.unit.map_or("null".to_string(), q);
                format!("    {}: {unit}", q(&c.name))
            })
            .collect();
        s.push_str(&body.join(",\n"));
        s.push_str("\n  },\n");
    }
    s.push_str("  \"index_base\": {\n");
    let mut bases = Vec::new();
    for (file, cols) in files {
        let idx: Vec<String> = cols
            .iter()
            .filter_map(|c| c.base.map(|b| format!("{}: {b}", q(&c.name))))
            .collect();
        if !idx.is_empty() {
            bases.push(format!("    {}: {{{}}}", q(file), idx.join(", ")));
        }
    }
    s.push_str(&bases.join(",\n"));
    s.push_str(&format!(
        "\n  }},\n  \"lammps_units\": {}\n}}\n",
        q(lammps.name())
    ));
    s
}

/// Every file of the tables with its documented columns (pair terms and
/// boundaries as [`ENERGY_TERM`] and [`ENERGY_REACTION`]; the dump with
/// its optional columns), the LAMMPS files in `units nano`.
fn documented() -> Vec<(&'static str, Vec<Column>)> {
    let nano = LammpsUnits::Nano;
    let mut energy = energy_columns([ENERGY_TERM.0], []);
    energy.push(Column {
        name: ENERGY_REACTION.0.into(),
        unit: Some(ENERGY_REACTION.1),
        base: None,
        what: ENERGY_REACTION.2,
    });
    let all = DumpExtras {
        mol: true,
        nbond: true,
    };
    vec![
        ("energy.csv", energy),
        ("summary.json", summary_fields()),
        ("nodes.csv", nodes_columns()),
        ("dump.lammpstrj", dump_columns(nano, all)),
        ("network.data", network_data_columns(nano)),
    ]
}

/// A column's name with its base, for the tables: `` `id` (from 1)``.
fn named(c: &Column) -> String {
    match c.base {
        Some(b) => format!("`{}` (from {b})", c.name),
        None => format!("`{}`", c.name),
    }
}

/// The README's units table (markdown, a line a row, ending in a
/// newline): per file, one row per unit listing the columns in it.
pub fn readme_table() -> String {
    let mut s = String::from("| file | unit | columns |\n| --- | --- | --- |\n");
    for (file, cols) in documented() {
        let mut units: Vec<Option<&str>> = Vec::new();
        for c in &cols {
            if !units.contains(&c.unit) {
                units.push(c.unit);
            }
        }
        for u in units {
            let names: Vec<String> = cols.iter().filter(|c| c.unit == u).map(named).collect();
            s.push_str(&format!(
                "| `{file}` | {} | {} |\n",
                u.unwrap_or("none"),
                names.join(", ")
            ));
        }
    }
    s
}

/// The full table of docs/cli.md (markdown): every column of every file,
/// its unit, its base and what it holds.
pub fn full_table() -> String {
    let mut s = String::from("| file | column | unit | holds |\n| --- | --- | --- | --- |\n");
    for (file, cols) in documented() {
        for c in &cols {
            s.push_str(&format!(
                "| `{file}` | {} | {} | {} |\n",
                named(c),
                c.unit.unwrap_or("none"),
                c.what
            ));
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn energy_columns_are_the_header() {
        let h = crate::formats::energy_csv::header(["contact", "vdw"], ["left", "right"]);
        let names: Vec<String> = energy_columns(["contact", "vdw"], ["left", "right"])
            .into_iter()
            .map(|c| c.name)
            .collect();
        assert_eq!(names.join(","), h.trim_end());
    }

    #[test]
    fn every_lammps_system_names_the_dump_units() {
        for u in LammpsUnits::ALL {
            for c in dump_columns(u, DumpExtras::default()) {
                assert_ne!(c.unit, Some("?"), "{u} {}", c.name);
            }
        }
    }

    /// Every system names its time and energy units (the rows of
    /// `perinet run` in a deck's units), and each name is the unit the
    /// conversion uses: perinet's ns and aJ in that unit, from the name's
    /// SI value, are `per_perinet` (to 1e-6: LAMMPS's eV and kcal/mol
    /// constants against CODATA 2018's).
    #[test]
    fn every_lammps_system_names_its_time_and_energy_units() {
        use crate::base::units::Quantity::{Energy, Time};
        let seconds = |n: &str| match n {
            "s" => 1.0,
            "us" => 1e-6,
            "ns" => 1e-9,
            "ps" => 1e-12,
            "fs" => 1e-15,
            _ => panic!("time unit {n}"),
        };
        // The eV is e·1 V; the kcal/mol is 4184 J over Avogadro's number.
        let joules = |n: &str| match n {
            "J" => 1.0,
            "erg" => 1e-7,
            "fJ" => 1e-15,
            "zJ" => 1e-21,
            "eV" => 1.602176634e-19,
            "kcal/mol" => 4184.0 / 6.02214076e23,
            _ => panic!("energy unit {n}"),
        };
        for u in LammpsUnits::ALL {
            let t = lammps_unit_name(u, Time).expect("a time unit");
            let e = lammps_unit_name(u, Energy).expect("an energy unit");
            let t_ratio = 1e-9 / seconds(t) / u.per_perinet(Time);
            let e_ratio = 1e-18 / joules(e) / u.per_perinet(Energy);
            assert!((t_ratio - 1.0).abs() < 1e-12, "{u} {t}: {t_ratio}");
            assert!((e_ratio - 1.0).abs() < 1e-6, "{u} {e}: {e_ratio}");
        }
        // LAMMPS nano's energy (ag·nm²/ns²) is a zJ, 1000 per perinet aJ.
        assert_eq!(LammpsUnits::Nano.per_perinet(Energy), 1000.0);
    }

    /// A scene's own dump layout is described column for column, in its
    /// order and names and in its units; every column perinet writes has
    /// a description.
    #[test]
    fn a_layout_is_described_in_its_units_and_names() {
        use crate::formats::dump::DumpLayout;
        let names: Vec<String> = [
            "id", "mol", "type", "z", "y", "x", "fz", "fy", "fx", "vz", "vy", "vx", "c_1",
            "c_nbond",
        ]
        .map(String::from)
        .to_vec();
        let layout = DumpLayout::new(&names, "c_1", LammpsUnits::Si, false).unwrap();
        let cols = dump_layout_columns(&layout);
        let got: Vec<&str> = cols.iter().map(|c| c.name.as_str()).collect();
        assert_eq!(got, names);
        let unit = |n: &str| cols.iter().find(|c| c.name == n).unwrap().unit;
        assert_eq!(unit("x"), Some("m"));
        assert_eq!(unit("vy"), Some("m/s"));
        assert_eq!(unit("fz"), Some("N/m^3"));
        assert_eq!(unit("c_1"), Some("1"));
        let base = |n: &str| cols.iter().find(|c| c.name == n).unwrap().base;
        assert_eq!(
            (base("id"), base("mol"), base("c_1")),
            (Some(1), Some(1), None)
        );
    }

    #[test]
    fn units_json_parses_and_gives_bases() {
        let t = units_json(
            &[
                ("nodes.csv", nodes_columns()),
                ("summary.json", summary_fields()),
            ],
            LammpsUnits::Nano,
        );
        let v: serde_json::Value = serde_json::from_str(&t).unwrap();
        assert_eq!(v["nodes.csv"]["x"], "nm");
        assert_eq!(v["index_base"]["nodes.csv"]["id"], 1);
        assert_eq!(v["index_base"]["nodes.csv"]["fiber"], 0);
        assert!(v["summary.json"]["status"].is_null());
        assert!(v["index_base"].get("summary.json").is_none());
        assert_eq!(v["lammps_units"], "nano");
    }
}
