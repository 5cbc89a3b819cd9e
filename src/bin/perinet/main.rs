//! The `perinet` command line.

use anyhow::Context;
use clap::{CommandFactory, Parser, Subcommand};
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
mod deck_run;
mod export;
mod log;
mod progress;
mod render;
mod run_cmd;
mod stdout;
mod study_cmd;

use compare::{compare_cmd, CompareArgs};
use export::{export_cmd, import_cmd, ExportArgs, ImportArgs};
use render::{render_cmd, RenderArgs};
pub(crate) use run_cmd::set_threads;
use run_cmd::{check_thread_env, run_cmd, unstable_verdict, RunArgs};
use stdout::Stdout;
use study_cmd::{study_cmd, StudyArgs};

/// What `perinet --version` (and every subcommand's `--version`)
/// prints after the name: the crate version, the git commit it was built
/// from (build.rs; "unknown" outside a checkout) and its features.
const VERSION: &str = concat!(
    env!("CARGO_PKG_VERSION"),
    " (commit ",
    env!("PERINET_GIT_COMMIT"),
    "; features: ",
    env!("PERINET_FEATURES"),
    ")"
);

#[derive(Parser)]
#[command(
    name = "perinet",
    version = VERSION,
    propagate_version = true,
    about = "Peridynamic 3-D nanofiber networks and CNT composites",
    after_help = "Exit status: 0 ok; 1 a check failed (compare, validate); 2 bad input or an input/output error; 3 an untrustworthy run (energy ledger failed, or unstable); 130 interrupted by SIGINT, 143 by SIGTERM (a checkpoint was written: perinet run --resume DIR). docs/cli.md has the table."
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
        #[command(flatten)]
        scene_flags: SceneOverrides,
        /// Worker threads (default: all cores; at most 4 × the cores).
        /// Results do not depend on it.
        #[arg(long)]
        threads: Option<usize>,
    },
    /// Run a scene: energy.csv, frames (VTK and LAMMPS dump), checkpoints, summary.json.
    Run(RunArgs),
    /// Write a LAMMPS data file and input deck (peri/pmb or bpm, in the
    /// scene's `[lammps] units`, default nano) that run the scene's physics: DIR/data.peri and DIR/in.lammps. An
    /// existing file of those it writes is replaced only with --force and
    /// only if an earlier export wrote it; nothing is written otherwise.
    ExportLammps(ExportArgs),
    /// Import a LAMMPS peridynamics deck (peri/pmb; units si, cgs, micro,
    /// nano, metal or real; the subset
    /// docs/cli.md's import-lammps section lists) as a scene: writes OUT and
    /// its data file (OUT with extension .data). Commands outside the
    /// subset are listed by line, and the import fails (exit 2) unless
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
        /// Worker threads of perinet's runs (default: all cores; at most
        /// 4 × the cores). Results do not depend on it.
        #[arg(long)]
        threads: Option<usize>,
    },
    /// Run a study: one scene over a grid of --set overrides and seeds,
    /// each run into DIR/runs/ (a finished run of the same scene is
    /// reused), measured (initial stiffness, peak stress, strain at peak,
    /// work to failure, broken fraction) and fitted to power laws against
    /// one parameter: DIR/study.csv, summary.csv, fits.json, fits.csv,
    /// plots/*.png.
    Study(StudyArgs),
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
    /// Print a shell completion script on stdout: `perinet completions
    /// bash > ~/.local/share/bash-completion/completions/perinet`, `zsh`
    /// (a `_perinet` file on $fpath), `fish`
    /// (~/.config/fish/completions/perinet.fish).
    Completions {
        /// The shell.
        shell: clap_complete::Shell,
    },
}

/// `--set` and `--seed`: the same on every command that reads a scene
/// (generate, run, export-lammps).
#[derive(clap::Args, Clone, Debug, Default)]
pub(crate) struct SceneOverrides {
    /// Override a scene value by dotted path, e.g. families.0.sigma=0.3
    /// (repeatable).
    #[arg(long = "set", value_name = "KEY.PATH=VALUE")]
    pub(crate) set: Vec<String>,
    /// Seed (overrides the scene's `seed`).
    #[arg(long)]
    pub(crate) seed: Option<u64>,
    /// The run's length in simulated time, ns (replaces the scene's
    /// `run.duration_ns` and `run.steps`); not a flag of every command.
    #[arg(skip)]
    pub(crate) duration_ns: Option<f64>,
    /// The run's steps (replaces the scene's `run.steps` and
    /// `run.duration_ns`); not a flag of every command.
    #[arg(skip)]
    pub(crate) steps: Option<u64>,
}

impl SceneOverrides {
    /// Applies the seed, duration and steps to `scene` (after `--set`,
    /// which parsing applies), and checks the scene again.
    pub(crate) fn apply(&self, scene: &mut Scene) -> anyhow::Result<()> {
        // Applied after parsing (not as a --set): any u64 is a valid seed,
        // and schema errors keep their line and column.
        if let Some(s) = self.seed {
            scene.seed = s;
        }
        if let Some(d) = self.duration_ns {
            if !d.is_finite() || d < 0.0 {
                anyhow::bail!(
                    "invalid value for `--duration` = {d}: must be a finite time in ns, zero or above"
                );
            }
            scene.run.duration_ns = Some(d);
            scene.run.steps = None;
        }
        if let Some(n) = self.steps {
            scene.run.steps = Some(n);
            scene.run.duration_ns = None;
        }
        scene.validate()?;
        Ok(())
    }
}

/// Exit status of a check that ran and failed: `compare` beyond its
/// tolerance, a `validate` case.
pub(crate) const EXIT_CHECK_FAILED: i32 = 1;
/// Exit status of bad input (a scene, deck, dump or flag refused) or an
/// error on input or output (the default of every command).
pub(crate) const EXIT_ERROR: i32 = 2;
/// Exit status of a `perinet run` whose result is not to be trusted: it
/// ran to its end and its energy ledger failed (`summary.json` status
/// `energy_not_conserved`; 0 with `--accept-untrusted`), or it went
/// unstable (status `unstable`: a non-finite value, a runaway node, or the
/// energy ledger's blow-up detector).
pub(crate) const EXIT_UNTRUSTED: i32 = 3;
/// Exit status of a `perinet run` that went unstable ([`EXIT_UNTRUSTED`]).
pub(crate) const EXIT_UNSTABLE: i32 = EXIT_UNTRUSTED;
/// Exit status of a run interrupted by SIGINT (128 + 2, as a shell
/// reports it), after its checkpoint.
pub(crate) const EXIT_SIGINT: i32 = 130;
/// Exit status of a run interrupted by SIGTERM (128 + 15).
pub(crate) const EXIT_SIGTERM: i32 = 143;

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

/// The scene file `path` with the overrides `o`.
pub(crate) fn load_scene(path: &std::path::Path, o: &SceneOverrides) -> anyhow::Result<Scene> {
    let mut scene = Scene::from_file(path, &o.set)?;
    o.apply(&mut scene)?;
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
        std::process::exit(EXIT_CHECK_FAILED);
    }
    Ok(())
}

/// `perinet generate`: the network files of a scene.
fn generate_cmd(scene: PathBuf, out: PathBuf, o: SceneOverrides) -> anyhow::Result<()> {
    let sc = load_scene(&scene, &o)?;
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
        Command::Study(a) => study_cmd(a)?,
        Command::Validate {
            out,
            lmp,
            root,
            update_references,
            timeout_s,
            threads,
        } => {
            if let Some(t) = threads {
                set_threads(t)?;
            }
            validate_cmd(out, lmp, root, update_references, timeout_s)?
        }
        Command::ExportLammps(a) => export_cmd(a)?,
        Command::ImportLammps(a) => import_cmd(a)?,
        Command::Compare(a) => compare_cmd(a)?,
        Command::Generate {
            scene,
            out,
            scene_flags,
            threads,
        } => {
            if let Some(t) = threads {
                set_threads(t)?;
            }
            generate_cmd(scene, out, scene_flags)?
        }
        Command::Completions { shell } => {
            let mut buf = Vec::new();
            clap_complete::generate(shell, &mut Cli::command(), "perinet", &mut buf);
            Stdout::new().line(String::from_utf8_lossy(&buf).trim_end())?;
        }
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
        let code = exit_code(&e);
        if matches!(code, EXIT_SIGINT | EXIT_SIGTERM) {
            // Not an error: the run stopped where it was asked to.
            eprintln!("{e:#}");
        } else {
            eprintln!("error: {e:#}");
        }
        std::process::exit(code);
    }
}
