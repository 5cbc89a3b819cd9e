//! The `perinet` command line.

use anyhow::Context;
use clap::{Parser, Subcommand};
use perinet::{input::scene::Scene, io::output, model::network};
use std::path::PathBuf;

/// `println!` that outlives a closed stdout ([`Stdout::line`]): `perinet
/// run … | head -c 10` ends printing, not the command.
macro_rules! outln {
    ($($t:tt)*) => {
        $crate::stdout::Stdout::new().line(format!($($t)*))?
    };
}

mod compare;
mod export;
mod progress;
mod render;
mod run_cmd;
mod stdout;

use compare::{compare_cmd, CompareArgs};
use export::{export_cmd, import_cmd, ExportArgs, ImportArgs};
use render::{render_cmd, RenderArgs};
use run_cmd::{check_thread_env, run_cmd, unstable_verdict, RunArgs};
use stdout::Stdout;

#[derive(Parser)]
#[command(
    name = "perinet",
    version,
    about = "Peridynamic 3-D nanofiber networks and CNT composites"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Generate a scene's fiber network and write nodes.csv, fibers.vtk,
    /// stats.json and preview.png into DIR.
    Generate {
        /// Scene file (TOML).
        scene: PathBuf,
        /// Output directory.
        #[arg(long)]
        out: PathBuf,
        /// Seed (overrides the scene's `seed`).
        #[arg(long)]
        seed: Option<u64>,
        /// Override a scene value by dotted path, e.g. families.0.sigma=0.3 (repeatable).
        #[arg(long = "set", value_name = "KEY.PATH=VALUE")]
        set: Vec<String>,
    },
    /// Run a scene: energy.csv, frames (VTK and LAMMPS dump), checkpoints, summary.json.
    Run(RunArgs),
    /// Write a LAMMPS data file and input deck (units nano, peri/pmb) that
    /// run the scene's physics: DIR/data.peri and DIR/in.lammps. An
    /// existing file of those it writes is replaced only with --force and
    /// only if an earlier export wrote it; nothing is written otherwise.
    ExportLammps(ExportArgs),
    /// Import a LAMMPS peridynamics deck (peri/pmb, units nano; the subset
    /// docs/cli.md's import-lammps section lists) as a scene: writes OUT and
    /// its data file (OUT with extension .data). Commands outside the
    /// subset are listed by line, and the import fails (exit 1) unless
    /// --skip-unsupported; invalid values and counts above the import's
    /// limits fail it always. Nothing is written over the deck or a file
    /// it reads, nor over an existing file unless --force and an earlier
    /// import wrote it.
    ImportLammps(ImportArgs),
    /// Run every validation case (lammps_inputs/<case> against the committed
    /// or, with --lmp, live LAMMPS) and write DIR/report.json and DIR/REPORT.md
    /// with plots. Exits with 1 if a case fails, 2 on an error (a LAMMPS run
    /// that fails, times out or writes no dump or log; DIR locked by another
    /// process), which leaves no report.
    Validate {
        /// Output directory.
        #[arg(long)]
        out: PathBuf,
        /// LAMMPS executable to run the cases live (default: $PERINET_LMP if set).
        #[arg(long)]
        lmp: Option<PathBuf>,
        /// Repository root holding lammps_inputs/ and validation/.
        #[arg(long, default_value = ".")]
        root: PathBuf,
        /// First regenerate the committed references with LAMMPS (needs
        /// --lmp or $PERINET_LMP): re-export the exporter's decks
        /// (lammps_inputs/<case>/in.lammps, data.peri), run every deck and
        /// copy its dump and log into validation/reference/<case>/. Nothing
        /// committed changes unless every case ran and its new dump and log
        /// were checked (the scene's atoms and dump steps, a LAMMPS log).
        #[arg(long)]
        update_references: bool,
        /// Seconds each external process (a LAMMPS run, mpirun) may run
        /// before it is killed, with the processes it started, and
        /// validation fails naming it.
        #[arg(long, value_name = "SECONDS", default_value_t = perinet::verify::validate::DEFAULT_TIMEOUT_S)]
        timeout_s: u64,
    },
    /// Draw a run's frames (frame_NNNN.vtk) as PNGs in the style of the
    /// paper's figures (intact bonds coloured by log10 strain-energy
    /// density, colour bar, length scale, time stamp), and its time series
    /// (energies.png, damage.png, forces.png).
    Render(RenderArgs),
    /// Compare a perinet run (its directory or dump) with a LAMMPS dump node
    /// by node: max and RMS differences per field and step, nodes damaged in
    /// one and not the other. Exits with 1 when the comparison fails (beyond
    /// the tolerance, a NaN or infinite value, a field or damage column one
    /// dump lacks, a step one dump lacks, nothing compared) and 2 when a dump
    /// is unreadable, malformed (a column named twice) or empty, or --json
    /// would overwrite an input or another file.
    Compare(CompareArgs),
}

/// Exit status of a `perinet run` that ran to its end and whose energy
/// ledger failed (`summary.json` status `energy_not_conserved`): its
/// numbers are not to be trusted (0 with `--accept-untrusted`).
pub(crate) const EXIT_UNTRUSTED: i32 = 1;
/// Exit status of an error on input or output (the default of every
/// command).
const EXIT_ERROR: i32 = 2;
/// Exit status of a `perinet run` that went unstable (`summary.json`
/// status `unstable`): a non-finite value, a runaway node, or the energy
/// ledger's blow-up detector.
pub(crate) const EXIT_UNSTABLE: i32 = 3;

/// A `perinet run` that ran and is not to be trusted: its exit status
/// ([`EXIT_UNTRUSTED`]: its ledger failed; [`EXIT_UNSTABLE`]) and its
/// one-line reason.
#[derive(Debug)]
pub(crate) struct Verdict {
    /// The exit status.
    pub(crate) code: i32,
    /// Why, one line.
    pub(crate) reason: String,
}

impl std::fmt::Display for Verdict {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.reason)
    }
}

impl std::error::Error for Verdict {}

/// The scene file `path` with the overrides `set` and the seed `seed`.
pub(crate) fn load_scene(
    path: &std::path::Path,
    seed: Option<u64>,
    set: &[String],
) -> anyhow::Result<Scene> {
    let mut scene = Scene::from_file(path, set)?;
    // Applied after parsing (not as a --set): any u64 is a valid seed, and
    // schema errors keep their line and column.
    if let Some(s) = seed {
        scene.seed = s;
    }
    Ok(scene)
}

/// `perinet validate`: the LAMMPS and analytic cases, the report, the exit
/// status; `out` locked for the whole command.
fn validate_cmd(
    out: PathBuf,
    lmp: Option<PathBuf>,
    root: PathBuf,
    update_references: bool,
    timeout_s: u64,
) -> anyhow::Result<()> {
    if timeout_s == 0 {
        anyhow::bail!("invalid value for `--timeout-s` = 0: must be at least 1");
    }
    let timeout = std::time::Duration::from_secs(timeout_s);
    let lmp = lmp.or_else(|| std::env::var_os("PERINET_LMP").map(PathBuf::from));
    output::create_out_dir(&out)?;
    let _lock = output::lock::DirLock::acquire(&out, "perinet validate")?;
    perinet::verify::validate::clear_report(&out)?;
    let mut stdout = Stdout::new();
    if update_references {
        let l = lmp.as_deref().ok_or_else(|| {
            anyhow::anyhow!("--update-references needs LAMMPS: --lmp PATH or $PERINET_LMP")
        })?;
        let cases = perinet::verify::validate::update_references(
            &root,
            &out.join("references"),
            l,
            timeout,
        )?;
        stdout.line(format_args!(
            "references regenerated: {} (review with git diff)",
            cases.join(", ")
        ))?;
    }
    let r = perinet::verify::validate::validate_with(&root, &out, lmp.as_deref(), timeout)?;
    let failed: Vec<&str> = r
        .cases
        .iter()
        .filter(|c| !c.passed)
        .map(|c| c.name.as_str())
        .collect();
    for c in &r.cases {
        stdout.line(format_args!(
            "{:<48} {:>11.3e} (tolerance {:.1e}) {}",
            c.name,
            c.value,
            c.tolerance,
            if c.passed { "ok" } else { "FAIL" }
        ))?;
    }
    stdout.line(format_args!(
        "{} cases, {} failed; report in {}",
        r.cases.len(),
        failed.len(),
        out.join("REPORT.md").display()
    ))?;
    if !failed.is_empty() {
        std::process::exit(1);
    }
    Ok(())
}

/// `perinet generate`: the network files of a scene.
fn generate_cmd(
    scene: PathBuf,
    out: PathBuf,
    seed: Option<u64>,
    set: Vec<String>,
) -> anyhow::Result<()> {
    let sc = load_scene(&scene, seed, &set)?;
    let net = network::generate(&sc).with_context(|| format!("generating {}", scene.display()))?;
    output::write_network(&out, &net)?;
    let s = &net.stats;
    outln!(
        "{}: {} nodes, {} fibers ({} cut short), {} CNTs -> {}",
        sc.name,
        s.nodes,
        s.fibers,
        s.fibers_cut_short,
        s.cnts,
        out.display()
    );
    if let Some(v) = s.volume_fraction {
        outln!("fiber volume fraction {:.3}", v);
    }
    Ok(())
}

/// Parses the command line, checks the environment's thread count, and
/// runs the command.
fn run() -> anyhow::Result<()> {
    let cli = Cli::parse();
    check_thread_env()?;
    match cli.command {
        Command::Run(a) => run_cmd(a).map_err(unstable_verdict)?,
        Command::Render(a) => render_cmd(a)?,
        Command::Validate {
            out,
            lmp,
            root,
            update_references,
            timeout_s,
        } => validate_cmd(out, lmp, root, update_references, timeout_s)?,
        Command::ExportLammps(a) => export_cmd(a)?,
        Command::ImportLammps(a) => import_cmd(a)?,
        Command::Compare(a) => compare_cmd(a)?,
        Command::Generate {
            scene,
            out,
            seed,
            set,
        } => generate_cmd(scene, out, seed, set)?,
    }
    Ok(())
}

/// The exit status of a command's error: a [`Verdict`]'s code, else
/// [`EXIT_ERROR`].
fn exit_code(e: &anyhow::Error) -> i32 {
    e.downcast_ref::<Verdict>().map_or(EXIT_ERROR, |v| v.code)
}

fn main() {
    if let Err(e) = run() {
        eprintln!("error: {e:#}");
        std::process::exit(exit_code(&e));
    }
}
