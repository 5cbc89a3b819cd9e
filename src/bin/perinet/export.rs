//! `perinet export-lammps` and `perinet import-lammps`.

use crate::{load_scene, SceneOverrides};
use perinet::input::scene::Scene;
use perinet::interop::lammps::replace::{Input, Output};
use perinet::io::output;
use std::path::{Path, PathBuf};

/// The bond styles of `export-lammps --bonds`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
enum BondsStyle {
    /// atom_style peri, pair_style peri/pmb.
    Peri,
    /// atom_style bond, bond_style bpm/spring.
    Bpm,
}

/// The arguments of `perinet export-lammps`.
#[derive(clap::Args)]
pub(crate) struct ExportArgs {
    /// Scene file (TOML).
    scene: PathBuf,
    /// Output directory.
    #[arg(long)]
    out: PathBuf,
    #[command(flatten)]
    scene_flags: SceneOverrides,
    /// Steps of the deck's `run` (replaces the scene's run.steps and
    /// run.duration_ns).
    #[arg(long, conflicts_with = "duration")]
    steps: Option<u64>,
    /// Simulated time of the deck's `run`, ns: round(NS / dt) steps
    /// (replaces the scene's run.duration_ns and run.steps).
    #[arg(long, value_name = "NS")]
    duration: Option<f64>,
    /// Worker threads of the network's generation (default: all cores; at
    /// most 4 × the cores). The files do not depend on it.
    #[arg(long)]
    threads: Option<usize>,
    /// Export even if the scene uses features LAMMPS cannot express
    /// (they are listed as warnings).
    #[arg(long)]
    skip_unsupported: bool,
    /// Replace perinet's own earlier outputs: the files of an earlier
    /// export in DIR (never a file perinet did not write, nor one the
    /// scene reads).
    #[arg(long)]
    force: bool,
    /// How bonds are written: `peri` (atom_style peri, pair_style
    /// peri/pmb: LAMMPS forms the bonds) or `bpm` (atom_style bond,
    /// every perinet bond an explicit bpm/spring bond; runs on MPI).
    #[arg(long, value_enum, default_value = "peri")]
    bonds: BondsStyle,
    /// With `--bonds bpm`: the deck also dumps the intact bonds
    /// (bonds.local) with every atom frame, so that `perinet render`
    /// can draw the LAMMPS run.
    #[arg(long)]
    dump_bonds: bool,
}

/// The `extends` bases of the scene file `scene`, each resolved against
/// the directory of the file naming it (as the scene loader does; the
/// scene has loaded, so the chain is finite and readable).
fn extends_chain(scene: &std::path::Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut at = scene.to_path_buf();
    for _ in 0..16 {
        let Ok(text) = perinet::input::scene::read_scene_text(&at) else {
            break;
        };
        let Some(base) = toml::from_str::<toml::Table>(&text)
            .ok()
            .and_then(|t| t.get("extends").and_then(|v| v.as_str()).map(PathBuf::from))
        else {
            break;
        };
        at = at.parent().unwrap_or(std::path::Path::new("")).join(base);
        out.push(at.clone());
    }
    out
}

/// `perinet export-lammps`: the deck, data file and table of a scene.
pub(crate) fn export_cmd(a: ExportArgs) -> anyhow::Result<()> {
    let ExportArgs {
        scene,
        out,
        scene_flags,
        steps,
        duration,
        threads,
        skip_unsupported,
        force,
        bonds,
        dump_bonds,
    } = a;
    if dump_bonds && bonds != BondsStyle::Bpm {
        anyhow::bail!("invalid value for `--dump-bonds`: needs `--bonds bpm` (peri/pmb keeps no bond list to dump)");
    }
    if let Some(t) = threads {
        crate::set_threads(t)?;
    }
    let overrides = SceneOverrides {
        steps,
        duration_ns: duration,
        ..scene_flags
    };
    let sc = load_scene(&scene, &overrides)?;
    let sim = perinet::sim::Simulation::from_scene(&sc)?;
    // A deck runs one fixed step: warn when it is above the pairs' bound.
    if let Some(w) = perinet::io::run::pair_limit_warning(&sim) {
        eprintln!("warning: the deck's timestep: {w}");
    }
    let inputs = export_inputs(&scene, &sc);
    let to = ExportTo {
        out: &out,
        inputs: &inputs,
        force,
    };
    if bonds == BondsStyle::Bpm {
        let opt = perinet::interop::lammps::BpmOptions {
            skip_unsupported,
            dump_bonds,
        };
        return export_bpm(&to, &sc, &sim, opt);
    }
    export_peri(&to, &sc, &sim, skip_unsupported)
}

/// Where an export writes: its directory, the inputs it must not write
/// over, and `--force`.
struct ExportTo<'a> {
    out: &'a Path,
    inputs: &'a [Input],
    force: bool,
}

impl ExportTo<'_> {
    /// The output directory made ready for `files`, locked.
    fn prepare(&self, files: Vec<Output>) -> anyhow::Result<output::lock::DirLock> {
        prepare_out(self.out, &files, self.inputs, self.force)
    }
}

/// `export-lammps --bonds bpm`: the bpm/spring deck and data file.
fn export_bpm(
    to: &ExportTo<'_>,
    sc: &Scene,
    sim: &perinet::sim::Simulation,
    opt: perinet::interop::lammps::BpmOptions,
) -> anyhow::Result<()> {
    let out = to.out;
    let ex = perinet::interop::lammps::export_bpm_with(sc, sim, opt)?;
    let _lock = to.prepare(ex.outputs(out))?;
    ex.write(out)?;
    for w in &ex.warnings {
        eprintln!("warning: not expressed in LAMMPS: {w}");
    }
    outln!(
        "{}: {} nodes, {} bonds of {} types -> {}/in.lammps, {}",
        sc.name,
        sim.model().len(),
        ex.bonds.len(),
        ex.bond_types.len(),
        out.display(),
        perinet::interop::lammps::bpm::BPM_DATA
    );
    Ok(())
}

/// `export-lammps --bonds peri`: the peri/pmb deck and data file.
fn export_peri(
    to: &ExportTo<'_>,
    sc: &Scene,
    sim: &perinet::sim::Simulation,
    skip_unsupported: bool,
) -> anyhow::Result<()> {
    let out = to.out;
    let ex = perinet::interop::lammps::export(sc, sim, skip_unsupported)?;
    let _lock = to.prepare(ex.outputs(out))?;
    ex.write(out)?;
    for w in &ex.warnings {
        eprintln!("warning: not expressed in LAMMPS: {w}");
    }
    outln!(
        "{}: {} nodes -> {}/in.lammps, data.peri",
        sc.name,
        sim.model().len(),
        out.display()
    );
    Ok(())
}

/// What an export must not write over: the scene file, its `extends`
/// bases and its `[[lammps_data]]` files.
fn export_inputs(scene: &Path, sc: &Scene) -> Vec<Input> {
    let mut inputs = vec![Input {
        path: scene.to_path_buf(),
        what: "the scene".into(),
    }];
    inputs.extend(extends_chain(scene).into_iter().map(|path| Input {
        path,
        what: "an `extends` base of the scene".into(),
    }));
    inputs.extend(sc.lammps_data.iter().map(|d| Input {
        path: sc.base_dir.join(&d.path),
        what: "a [[lammps_data]] file of the scene".into(),
    }));
    inputs
}

/// Creates and locks `out` and checks that the export's `files` replace
/// neither an input nor a user's file: what the export writes must not
/// replace the scene, its data files or a user's file, and the directory
/// stays locked while it is checked and written.
fn prepare_out(
    out: &Path,
    files: &[Output],
    inputs: &[Input],
    force: bool,
) -> anyhow::Result<output::lock::DirLock> {
    output::create_out_dir(out)?;
    let lock = output::lock::DirLock::acquire(out, "perinet export-lammps")?;
    perinet::interop::lammps::replace::check(files, inputs, force, ("--out", out))?;
    Ok(lock)
}

/// The arguments of `perinet import-lammps`.
#[derive(clap::Args)]
pub(crate) struct ImportArgs {
    /// The LAMMPS input deck.
    deck: PathBuf,
    /// The scene file to write (TOML).
    #[arg(long)]
    out: PathBuf,
    /// Import what can be imported, listing the rest as skipped.
    #[arg(long)]
    skip_unsupported: bool,
    /// Replace perinet's own earlier outputs: the scene and data file of
    /// an earlier import at OUT (never a file perinet did not write).
    #[arg(long)]
    force: bool,
}

/// `perinet import-lammps`: the scene and data file of a deck; exit 2
/// (bad input) when it is refused (nothing is then written).
pub(crate) fn import_cmd(a: ImportArgs) -> anyhow::Result<()> {
    let (deck, out) = (a.deck, a.out);
    let opts = perinet::interop::lammps::import::ImportOptions {
        skip_unsupported: a.skip_unsupported,
        force: a.force,
    };
    match perinet::interop::lammps::import::import_file(&deck, &out, opts) {
        Ok(notes) => {
            for n in notes {
                eprintln!("note: {n}");
            }
            outln!("{}", out.display());
            Ok(())
        }
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(crate::EXIT_ERROR);
        }
    }
}
