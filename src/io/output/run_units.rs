//! `units.json`: the unit of every column of a directory's files and the
//! base of its index columns, written from
//! [`crate::formats::units_table`].

use super::write_atomic;
use crate::base::error::Result;
use crate::base::units::LammpsUnits;
use crate::formats::dump::DumpLayout;
use crate::formats::units_table::{self, Column};
use crate::sim::Simulation;
use std::path::Path;

/// The files of a run directory that `units.json` describes, with their
/// columns: `energy.csv` (the simulation's pair terms and boundaries),
/// `summary.json`, the dump when `dump` gives its file name and layout
/// (its columns, in its units) and `network.data` when `network_data`,
/// in `units`.
pub fn run_files_columns<'a>(
    sim: &Simulation,
    units: LammpsUnits,
    dump: Option<(&'a str, &DumpLayout)>,
    network_data: bool,
) -> Vec<(&'a str, Vec<Column>)> {
    let energy = units_table::energy_columns(
        sim.pair_terms().map(|t| t.name()),
        sim.bcs().constraints.iter().map(|c| c.name.as_str()),
    );
    let mut files = vec![
        ("energy.csv", energy),
        ("summary.json", units_table::summary_fields()),
    ];
    if let Some((file, layout)) = dump {
        files.push((file, units_table::dump_layout_columns(layout)));
    }
    if network_data {
        files.push(("network.data", units_table::network_data_columns(units)));
    }
    files
}

/// Writes `units.json` of a run into `dir` ([`run_files_columns`]).
pub fn write_run_units_json(
    dir: &Path,
    sim: &Simulation,
    units: LammpsUnits,
    dump: Option<(&str, &DumpLayout)>,
    network_data: bool,
) -> Result<()> {
    let files = run_files_columns(sim, units, dump, network_data);
    let text = units_table::units_json(&files, units);
    write_atomic(&dir.join("units.json"), |w| w.write_all(text.as_bytes()))
}

/// Writes `units.json` of `perinet generate`'s directory: `nodes.csv`.
pub fn write_network_units_json(dir: &Path) -> Result<()> {
    let files = [("nodes.csv", units_table::nodes_columns())];
    let text = units_table::units_json(&files, LammpsUnits::Nano);
    write_atomic(&dir.join("units.json"), |w| w.write_all(text.as_bytes()))
}

/// Writes what describes a run's directory: `network.data` (the initial
/// network, unless `run.network_data = false`;
/// [`super::write_network_data`]) and `units.json`
/// ([`write_run_units_json`]). With `missing_only` (a resume) a file that
/// is there is kept: both depend only on the scene, so a resumed run's
/// files are the fresh run's.
pub fn write_run_descriptions(
    dir: &Path,
    scene: &crate::input::scene::Scene,
    sim: &Simulation,
    missing_only: bool,
) -> Result<()> {
    // The LAMMPS system of the dump and network.data: the scene's.
    let units = scene.lammps.units;
    let absent = |name: &str| !missing_only || std::fs::symlink_metadata(dir.join(name)).is_err();
    if scene.run.network_data && absent("network.data") {
        super::write_network_data(&dir.join("network.data"), sim.model(), &scene.name, units)?;
    }
    if absent("units.json") {
        let layout = super::run_files::dump_layout(scene)?;
        let dump = scene
            .run
            .dump
            .then_some((scene.run.dump_file.as_str(), &layout));
        write_run_units_json(dir, sim, units, dump, scene.run.network_data)?;
    }
    Ok(())
}
