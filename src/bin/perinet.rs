//! The `perinet` command line.

use anyhow::Context;
use clap::{Parser, Subcommand};
use perinet::{network, output, run, scene::Scene};
use std::path::PathBuf;

/// `println!` that outlives a closed stdout ([`Stdout::line`]): `perinet
/// run … | head -c 10` ends printing, not the command.
macro_rules! outln {
    ($($t:tt)*) => {
        Stdout::new().line(format!($($t)*))?
    };
}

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
        #[arg(long, value_name = "SECONDS", default_value_t = perinet::validate::DEFAULT_TIMEOUT_S)]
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

/// The arguments of `perinet compare`.
#[derive(clap::Args)]
struct CompareArgs {
    /// perinet output directory (its dump.lammpstrj) or a dump file.
    perinet: PathBuf,
    /// LAMMPS `dump custom` file (id x y z vx vy vz fx fy fz, optionally damage).
    lammps: PathBuf,
    /// Largest allowed max-norm relative difference (max_i |a_i − b_i| / max_i |a_i|).
    #[arg(long, default_value_t = 1e-9)]
    tolerance: f64,
    /// Also write the comparison as JSON to this file: never one of the two
    /// dumps; an existing file only if it is an earlier comparison report
    /// (or with --force).
    #[arg(long)]
    json: Option<PathBuf>,
    /// Replace an existing --json file that is not a comparison report.
    #[arg(long)]
    force: bool,
    /// Compare only these fields (comma-separated, of x,y,z,vx,vy,vz,fx,fy,fz);
    /// default: all of them, each of which both dumps must have.
    #[arg(long, value_name = "LIST")]
    fields: Option<String>,
    /// The damage column, in each dump that has it (default: the one of
    /// c_damage, c_dmg, c_d, damage a dump has, matched exactly; two of them
    /// in one dump are refused). A damage column one dump lacks fails.
    #[arg(long, value_name = "NAME")]
    damage_column: Option<String>,
    /// Do not compare damage.
    #[arg(long, conflicts_with = "damage_column")]
    no_damage: bool,
    /// Compare the steps both dumps have, listing the others, instead of
    /// failing on steps one dump lacks.
    #[arg(long)]
    allow_partial: bool,
}

#[derive(clap::Args)]
struct RenderArgs {
    /// Run directory (holds scene.toml, energy.csv and frame_NNNN.vtk), or
    /// the directory of a `--bonds bpm --dump-bonds` export after LAMMPS
    /// ran in it (data.bpm, dump.lammpstrj, bonds.local).
    run_dir: PathBuf,
    /// For a LAMMPS run: the exported scene, for bodies, materials and the
    /// CNT defaults (default: RUN_DIR/scene.toml if present).
    #[arg(long)]
    scene: Option<PathBuf>,
    /// Output directory (default: RUN_DIR/render).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Frames: all, last, or frame numbers such as 0,2.
    #[arg(long, default_value = "all")]
    frames: String,
    /// View: top, side or iso (default: side for scenes with CNTs, else top).
    #[arg(long)]
    view: Option<String>,
    /// Colour: log-strain-energy, damage or body.
    #[arg(long, default_value = "log-strain-energy")]
    color: String,
    /// Half-system cut: half or none (default: half for scenes with CNTs,
    /// which stay whole).
    #[arg(long)]
    cut: Option<String>,
    /// Only the frames, not the time-series plots.
    #[arg(long)]
    no_plots: bool,
    /// Picture size in pixels, WxH.
    #[arg(long, default_value = "1000x760")]
    size: String,
}

fn render_request(a: &RenderArgs, out: PathBuf) -> anyhow::Result<perinet::viz::RenderRequest> {
    let size = a
        .size
        .split_once('x')
        .and_then(|(w, h)| Some((w.parse::<u32>().ok()?, h.parse::<u32>().ok()?)))
        .filter(|(w, h)| (320..=8000).contains(w) && (240..=8000).contains(h))
        .ok_or_else(|| {
            anyhow::anyhow!(
                "invalid value for `--size` = {}: expected WxH with 320 ≤ W ≤ 8000 and 240 ≤ H ≤ 8000",
                a.size
            )
        })?;
    let cut = match a.cut.as_deref() {
        None => None,
        Some("half") => Some(true),
        Some("none") => Some(false),
        Some(o) => anyhow::bail!("invalid value for `--cut` = {o}: expected half or none"),
    };
    Ok(perinet::viz::RenderRequest {
        out,
        frames: a.frames.parse()?,
        view: a.view.as_deref().map(str::parse).transpose()?,
        color: a.color.parse()?,
        cut,
        plots: !a.no_plots,
        size,
    })
}

fn render_cmd(a: RenderArgs) -> anyhow::Result<()> {
    let out = a.out.clone().unwrap_or_else(|| a.run_dir.join("render"));
    let req = render_request(&a, out)?;
    let files = if perinet::lammps::frames::is_lammps_run(&a.run_dir) {
        let path = a.scene.clone().or_else(|| {
            let p = a.run_dir.join("scene.toml");
            p.is_file().then_some(p)
        });
        let scene = path.map(|p| load_scene(&p, None, &[])).transpose()?;
        perinet::lammps::frames::render_run(&a.run_dir, scene.as_ref(), &req)
    } else if a.scene.is_some() {
        anyhow::bail!(
            "invalid value for `--scene`: {} is not a LAMMPS run (data.bpm and dump.lammpstrj, no frame_*.vtk); a perinet run uses its own scene.toml",
            a.run_dir.display()
        )
    } else {
        perinet::viz::render_run(&a.run_dir, &req)
    }
    .with_context(|| format!("rendering {}", a.run_dir.display()))?;
    for f in &files {
        outln!("{}", f.display());
    }
    Ok(())
}

/// `--threads` (and `RAYON_NUM_THREADS`) may be at most this many times
/// the machine's cores (`std::thread::available_parallelism`).
const MAX_THREADS_PER_CORE: usize = 4;

/// Exit status of a `perinet run` that ran to its end and whose energy
/// ledger failed (`summary.json` status `energy_not_conserved`): its
/// numbers are not to be trusted (0 with `--accept-untrusted`).
const EXIT_UNTRUSTED: i32 = 1;
/// Exit status of an error on input or output (the default of every
/// command).
const EXIT_ERROR: i32 = 2;
/// Exit status of a `perinet run` that went unstable (`summary.json`
/// status `unstable`): a non-finite value, a runaway node, or the energy
/// ledger's blow-up detector.
const EXIT_UNSTABLE: i32 = 3;

/// The most threads this machine allows ([`MAX_THREADS_PER_CORE`] × its
/// cores), and its cores.
fn thread_bound() -> (usize, usize) {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    (MAX_THREADS_PER_CORE * cores, cores)
}

/// Refuses a thread count from the environment (`RAYON_NUM_THREADS`, and
/// the `RAYON_RS_NUM_CPUS` rayon also reads) above [`thread_bound`], or
/// that is not a number, before any thread is spawned: every command
/// that uses rayon obeys the bound of `--threads`. Empty and 0 (rayon's
/// default: all cores) pass.
fn check_thread_env() -> anyhow::Result<()> {
    for var in ["RAYON_NUM_THREADS", "RAYON_RS_NUM_CPUS"] {
        let Some(raw) = std::env::var_os(var) else {
            continue;
        };
        let text = raw.to_string_lossy();
        if text.is_empty() {
            continue;
        }
        let shown: String = text.chars().take(40).collect();
        let Ok(n) = text.parse::<usize>() else {
            anyhow::bail!(
                "invalid value for the environment variable `{var}` = {shown:?}: not a number of threads (unset it, or give --threads N)"
            );
        };
        let (most, cores) = thread_bound();
        if n > most {
            anyhow::bail!(
                "invalid value for the environment variable `{var}` = {n}: at most {most} ({MAX_THREADS_PER_CORE} × the {cores} cores of this machine); unset it or lower it"
            );
        }
    }
    Ok(())
}

/// A `perinet run` that ran and is not to be trusted: its exit status
/// ([`EXIT_UNTRUSTED`]: its ledger failed; [`EXIT_UNSTABLE`]) and its
/// one-line reason.
#[derive(Debug)]
struct Verdict {
    /// The exit status.
    code: i32,
    /// Why, one line.
    reason: String,
}

impl std::fmt::Display for Verdict {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.reason)
    }
}

impl std::error::Error for Verdict {}

/// `perinet run`'s error `e` as a [`Verdict`] of [`EXIT_UNSTABLE`] when
/// the run went unstable ([`perinet::Error::Unstable`]); any other error
/// as it is. Only `run` exits 3: an unstable run inside `validate` is
/// one of its errors (exit 2).
fn unstable_verdict(e: anyhow::Error) -> anyhow::Error {
    match e.downcast_ref::<perinet::Error>() {
        Some(perinet::Error::Unstable { .. }) => Verdict {
            code: EXIT_UNSTABLE,
            reason: format!("{e:#}"),
        }
        .into(),
        _ => e,
    }
}

/// The identity of a file (its modification time and length), `None`
/// when it does not exist: tells a checkpoint a run wrote from one that
/// was there before it.
fn file_id(path: &std::path::Path) -> Option<(std::time::SystemTime, u64)> {
    let m = std::fs::symlink_metadata(path).ok()?;
    Some((m.modified().ok()?, m.len()))
}

#[derive(clap::Args)]
#[command(
    after_help = "Exit status: 0 the run completed and its energy ledger holds (or --steps 0); 1 it ran to its end and the energy ledger failed (summary.json status energy_not_conserved; 0 with --accept-untrusted); 2 an error on input or output (nothing run, or the outputs up to the last row are valid); 3 the run went unstable (a non-finite value, a runaway node, or the ledger's blow-up detector; status unstable). The reason is printed on stderr, also with --quiet."
)]
struct RunArgs {
    /// Scene file (TOML); omit with --resume.
    scene: Option<PathBuf>,
    /// Output directory.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Number of steps (overrides the scene's duration).
    #[arg(long)]
    steps: Option<u64>,
    /// Worker threads (default: all cores; at most 4 × the cores). Results
    /// do not depend on it.
    #[arg(long)]
    threads: Option<usize>,
    /// Seed (overrides the scene's `seed`).
    #[arg(long)]
    seed: Option<u64>,
    /// Override a scene value by dotted path (repeatable).
    #[arg(long = "set", value_name = "KEY.PATH=VALUE")]
    set: Vec<String>,
    /// No progress output.
    #[arg(long)]
    quiet: bool,
    /// Continue the run in DIR from its last checkpoint.
    #[arg(long, value_name = "DIR", conflicts_with_all = ["scene", "out", "seed", "set", "force"])]
    resume: Option<PathBuf>,
    /// Run into a directory holding another run's outputs, removing those
    /// files first (scene.toml, energy.csv, dump.lammpstrj, checkpoint.bin,
    /// summary.json, frame_NNNN.vtk; no other file).
    #[arg(long)]
    force: bool,
    /// After the run, render its frames and plots into DIR/render (as
    /// `perinet render DIR`).
    #[arg(long)]
    render: bool,
    /// Exit 0 for a run whose energy ledger failed, and run through the
    /// ledger's blow-up detector to the end (a warning is still printed,
    /// and summary.json says energy_not_conserved); a non-finite value or
    /// a runaway node still stops the run (exit 3).
    #[arg(long)]
    accept_untrusted: bool,
}

/// `perinet run`: a run or a resume, its summary line, the render, and the
/// verdict: a [`Verdict`] of [`EXIT_UNTRUSTED`] for a run whose ledger
/// failed (unless `--accept-untrusted`), the library's
/// [`perinet::Error::Unstable`] for an unstable one (made a [`Verdict`] by
/// [`unstable_verdict`]).
fn run_cmd(a: RunArgs) -> anyhow::Result<()> {
    if let Some(t) = a.threads {
        if t == 0 {
            anyhow::bail!("invalid value for `--threads` = 0: must be at least 1");
        }
        let (most, cores) = thread_bound();
        if t > most {
            anyhow::bail!(
                "invalid value for `--threads` = {t}: at most {most} ({MAX_THREADS_PER_CORE} × the {cores} cores of this machine)"
            );
        }
        rayon::ThreadPoolBuilder::new()
            .num_threads(t)
            .build_global()?;
    }
    let dir_out = a.resume.clone().or_else(|| a.out.clone());
    let render = a.render;
    let summary = if let Some(dir) = a.resume {
        let opts = run::RunOptions {
            out: dir.clone(),
            steps: a.steps,
            quiet: a.quiet,
            accept_untrusted: a.accept_untrusted,
            ..Default::default()
        };
        run::resume(&dir, &opts).with_context(|| format!("resuming {}", dir.display()))?
    } else {
        let scene_path = a
            .scene
            .ok_or_else(|| anyhow::anyhow!("a scene file is needed (or --resume DIR)"))?;
        let out = a
            .out
            .ok_or_else(|| anyhow::anyhow!("--out DIR is needed"))?;
        let sc = load_scene(&scene_path, a.seed, &a.set)?;
        let opts = run::RunOptions {
            out: out.clone(),
            steps: a.steps,
            quiet: a.quiet,
            force: a.force,
            scene_file: Some(scene_path.clone()),
            accept_untrusted: a.accept_untrusted,
            ..Default::default()
        };
        // The outputs are spoken of only when this run wrote them: a
        // checkpoint to resume from that was not there before it (an error
        // before anything is written, or a refusal, leaves none).
        let checkpoint = out.join("checkpoint.bin");
        let before = file_id(&checkpoint);
        match run::run(&sc, &opts) {
            Ok(s) => s,
            Err(e) => {
                let wrote = file_id(&checkpoint).is_some_and(|id| Some(id) != before);
                let about = match (&e, wrote) {
                    (perinet::Error::Unstable { .. }, _) => format!(
                        " (outputs in {} hold the run up to its last row; summary.json status unstable)",
                        out.display()
                    ),
                    (_, true) => format!(
                        " (outputs in {} are valid up to the last row; resume from the last checkpoint: perinet run --resume {})",
                        out.display(),
                        out.display()
                    ),
                    (_, false) => String::new(),
                };
                return Err(anyhow::Error::from(e)
                    .context(format!("running {}{about}", scene_path.display())));
            }
        }
    };
    // Four decimals, in exponent form where that would print a hundred
    // digits (a forced dt of 1e115 ns).
    let t = summary.time_ns;
    let time = if t.abs() < 1e6 {
        format!("{t:.4}")
    } else {
        format!("{t:.4e}")
    };
    outln!(
        "{}: {} nodes, {} bonds, {} steps of {:.4e} ns ({time} ns) in {:.2} s; {:.3e} bond updates/s; {} bonds broken",
        summary.scene,
        summary.nodes,
        summary.bonds,
        summary.steps,
        summary.dt,
        summary.wall_seconds,
        summary.bond_updates_per_second,
        summary.broken_bonds
    );
    if let (true, Some(dir)) = (render, dir_out) {
        render_cmd(RenderArgs {
            run_dir: dir,
            scene: None,
            out: None,
            frames: "all".into(),
            view: None,
            color: "log-strain-energy".into(),
            cut: None,
            no_plots: false,
            size: "1000x760".into(),
        })?;
    }
    if !summary.energy_conserved {
        let why = summary
            .error
            .as_deref()
            .unwrap_or("the energy ledger failed");
        if !a.accept_untrusted {
            return Err(Verdict {
                code: EXIT_UNTRUSTED,
                reason: format!(
                    "untrusted run (summary.json status {}): {why} (exit {EXIT_UNTRUSTED}; --accept-untrusted exits 0)",
                    summary.status
                ),
            }
            .into());
        }
        eprintln!(
            "warning: untrusted run (summary.json status {}), exit 0 by --accept-untrusted: {why}",
            summary.status
        );
    }
    Ok(())
}

fn load_scene(path: &std::path::Path, seed: Option<u64>, set: &[String]) -> anyhow::Result<Scene> {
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
    perinet::validate::clear_report(&out)?;
    let mut stdout = Stdout::new();
    if update_references {
        let l = lmp.as_deref().ok_or_else(|| {
            anyhow::anyhow!("--update-references needs LAMMPS: --lmp PATH or $PERINET_LMP")
        })?;
        let cases =
            perinet::validate::update_references(&root, &out.join("references"), l, timeout)?;
        stdout.line(format_args!(
            "references regenerated: {} (review with git diff)",
            cases.join(", ")
        ))?;
    }
    let r = perinet::validate::validate_with(&root, &out, lmp.as_deref(), timeout)?;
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
struct ExportArgs {
    /// Scene file (TOML).
    scene: PathBuf,
    /// Output directory.
    #[arg(long)]
    out: PathBuf,
    /// Override a scene value by dotted path (repeatable).
    #[arg(long = "set", value_name = "KEY.PATH=VALUE")]
    set: Vec<String>,
    /// Export even if the scene uses features LAMMPS cannot express
    /// (they are listed as warnings).
    #[arg(long)]
    skip_unsupported: bool,
    /// Replace the files of an earlier export in DIR (never a file
    /// perinet did not write, nor one the scene reads).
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
        let Ok(text) = perinet::scene::read_scene_text(&at) else {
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
fn export_cmd(a: ExportArgs) -> anyhow::Result<()> {
    let ExportArgs {
        scene,
        out,
        set,
        skip_unsupported,
        force,
        bonds,
        dump_bonds,
    } = a;
    if dump_bonds && bonds != BondsStyle::Bpm {
        anyhow::bail!("invalid value for `--dump-bonds`: needs `--bonds bpm` (peri/pmb keeps no bond list to dump)");
    }
    let sc = load_scene(&scene, None, &set)?;
    let sim = perinet::sim::Simulation::from_scene(&sc)?;
    // A deck runs one fixed step: warn when it is above the pairs' bound.
    if let Some(w) = perinet::run::pair_limit_warning(&sim) {
        eprintln!("warning: the deck's timestep: {w}");
    }
    // What the export writes must not replace the scene, its data files or
    // a user's file; the directory is locked while it is checked and written.
    let mut inputs = vec![perinet::lammps::replace::Input {
        path: scene.clone(),
        what: "the scene".into(),
    }];
    inputs.extend(
        extends_chain(&scene)
            .into_iter()
            .map(|path| perinet::lammps::replace::Input {
                path,
                what: "an `extends` base of the scene".into(),
            }),
    );
    inputs.extend(
        sc.lammps_data
            .iter()
            .map(|d| perinet::lammps::replace::Input {
                path: sc.base_dir.join(&d.path),
                what: "a [[lammps_data]] file of the scene".into(),
            }),
    );
    let prepare =
        |files: Vec<perinet::lammps::replace::Output>| -> anyhow::Result<output::lock::DirLock> {
            output::create_out_dir(&out)?;
            let lock = output::lock::DirLock::acquire(&out, "perinet export-lammps")?;
            perinet::lammps::replace::check(&files, &inputs, force, ("--out", &out))?;
            Ok(lock)
        };
    if bonds == BondsStyle::Bpm {
        let opt = perinet::lammps::BpmOptions {
            skip_unsupported,
            dump_bonds,
        };
        let ex = perinet::lammps::export_bpm_with(&sc, &sim, opt)?;
        let _lock = prepare(ex.outputs(&out))?;
        ex.write(&out)?;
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
            perinet::lammps::bpm::BPM_DATA
        );
        return Ok(());
    }
    let ex = perinet::lammps::export(&sc, &sim, skip_unsupported)?;
    let _lock = prepare(ex.outputs(&out))?;
    ex.write(&out)?;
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

/// Lines to stdout that outlive a closed pipe (`perinet compare a b |
/// head -1`): once stdout is a broken pipe nothing more is printed, and the
/// command goes on to its files and exit status; any other write error is
/// an error.
struct Stdout {
    /// Stdout was closed by its reader.
    closed: bool,
}

impl Stdout {
    /// A stdout that is open.
    fn new() -> Stdout {
        Stdout { closed: false }
    }

    /// Prints `line` and a newline.
    fn line(&mut self, line: impl std::fmt::Display) -> anyhow::Result<()> {
        use std::io::Write;
        if self.closed {
            return Ok(());
        }
        let mut out = std::io::stdout().lock();
        match writeln!(out, "{line}").and_then(|()| out.flush()) {
            Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => {
                self.closed = true;
                Ok(())
            }
            r => r.context("writing to stdout"),
        }
    }
}

/// Refuses a `compare --json` path that is one of the dumps (the same
/// file by path or inode: a symlink or a hard link), or an existing file
/// that is not a comparison report (a JSON object with the keys of
/// [`perinet::lammps::Comparison`]) unless `force`.
fn check_json_out(
    json: &std::path::Path,
    inputs: [&std::path::Path; 2],
    force: bool,
) -> anyhow::Result<()> {
    use std::os::unix::fs::MetadataExt;
    let meta = match std::fs::metadata(json) {
        Ok(m) => m,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
        Err(e) => anyhow::bail!("invalid value for `--json` = {}: {e}", json.display()),
    };
    for input in inputs {
        let same =
            std::fs::metadata(input).is_ok_and(|m| m.dev() == meta.dev() && m.ino() == meta.ino());
        if same {
            anyhow::bail!(
                "invalid value for `--json` = {}: it is the input dump {} (the report would overwrite it)",
                json.display(),
                input.display()
            );
        }
    }
    if force {
        return Ok(());
    }
    // A report is small: a larger file is not one (and is not read whole).
    const MAX_REPORT_BYTES: u64 = 256 << 20;
    let is_report = meta.is_file()
        && meta.len() <= MAX_REPORT_BYTES
        && std::fs::read(json)
            .ok()
            .and_then(|b| serde_json::from_slice::<serde_json::Value>(&b).ok())
            .and_then(|v| {
                let o = v.as_object()?;
                Some(
                    ["steps", "fields", "damage_mismatch", "worst", "errors"]
                        .iter()
                        .all(|k| o.contains_key(*k)),
                )
            })
            .unwrap_or(false);
    if !is_report {
        anyhow::bail!(
            "invalid value for `--json` = {}: the file exists and is not a comparison report (pass --force to replace it)",
            json.display()
        );
    }
    Ok(())
}

/// `perinet compare`: two dumps node by node, the table, the exit status.
fn compare_cmd(a: CompareArgs) -> anyhow::Result<()> {
    use perinet::lammps::{one_sided, CompareOptions, Damage, Partial};
    let tolerance = a.tolerance;
    if tolerance.is_nan() || tolerance < 0.0 {
        anyhow::bail!("invalid value for `--tolerance` = {tolerance}: must be zero or positive");
    }
    let fields = match &a.fields {
        None => None,
        Some(list) => Some(
            perinet::lammps::parse_fields(list)
                .map_err(|e| anyhow::anyhow!("invalid value for `--fields` = {list:?}: {e}"))?,
        ),
    };
    let damage = match (&a.damage_column, a.no_damage) {
        (_, true) => Damage::Skip,
        (Some(n), _) if n.is_empty() || n.chars().any(char::is_whitespace) => {
            anyhow::bail!("invalid value for `--damage-column` = {n:?}: a column name is one word")
        }
        (Some(n), _) => Damage::Column(n.clone()),
        (None, _) => Damage::Known,
    };
    let ours = if a.perinet.is_dir() {
        a.perinet.join("dump.lammpstrj")
    } else {
        a.perinet.clone()
    };
    let lammps = a.lammps;
    if let Some(j) = &a.json {
        check_json_out(j, [&ours, &lammps], a.force)?;
    }
    let da = perinet::lammps::read_dump(&ours)?;
    let db = perinet::lammps::read_dump(&lammps)?;
    let names = [
        format!("LAMMPS dump {}", lammps.display()),
        format!("perinet dump {}", ours.display()),
    ];
    let opts = CompareOptions {
        fields: fields.as_deref(),
        damage: damage.clone(),
        partial: if a.allow_partial {
            Partial::Allow
        } else {
            Partial::Refuse
        },
    };
    let c = perinet::lammps::compare_with(&db, &da, &opts, [&names[0], &names[1]]);
    let mut out = Stdout::new();
    out.line(format_args!(
        "{:>8} {:>6} {:>12} {:>12} {:>12}",
        "step", "field", "max_abs", "rms", "max_rel"
    ))?;
    for f in &c.fields {
        out.line(format_args!(
            "{:>8} {:>6} {:>12.4e} {:>12.4e} {:>12.4e}",
            f.step, f.field, f.max_abs, f.rms, f.max_rel
        ))?;
    }
    match (&c.damage_columns, &damage) {
        (Some([x, y]), _) => out.line(format_args!(
            "damage: `{x}` of the {} against `{y}` of the {}",
            names[0], names[1]
        ))?,
        (None, Damage::Skip) => out.line("damage: not compared (--no-damage)")?,
        (None, _) => out.line("damage: not compared (neither dump has a damage column)")?,
    }
    for (step, ids) in &c.damage_mismatch {
        out.line(format_args!(
            "step {step}: {} nodes damaged in one dump only (ids {:?}{})",
            ids.len(),
            &ids[..ids.len().min(10)],
            if ids.len() > 10 { ", ..." } else { "" }
        ))?;
    }
    if a.allow_partial {
        for (steps, name) in [(&c.only_first, &names[0]), (&c.only_second, &names[1])] {
            if !steps.is_empty() {
                out.line(format_args!(
                    "note: {} (not compared: --allow-partial)",
                    one_sided(steps, name)
                ))?;
            }
        }
    }
    for e in &c.errors {
        out.line(format_args!("error: {e}"))?;
    }
    if let Some(j) = &a.json {
        let text = serde_json::to_string_pretty(&c)?;
        output::write_atomic(j, |w| std::io::Write::write_all(w, text.as_bytes()))?;
    }
    let ok = c.errors.is_empty() && c.damage_mismatch.is_empty() && c.worst <= tolerance;
    out.line(format_args!(
        "{} steps compared; largest max-norm relative difference {:.3e} (tolerance {:.1e}): {}",
        c.steps.len(),
        c.worst,
        tolerance,
        if ok { "PASS" } else { "FAIL" }
    ))?;
    if !ok {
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

/// The arguments of `perinet import-lammps`.
#[derive(clap::Args)]
struct ImportArgs {
    /// The LAMMPS input deck.
    deck: PathBuf,
    /// The scene file to write (TOML).
    #[arg(long)]
    out: PathBuf,
    /// Import what can be imported, listing the rest as skipped.
    #[arg(long)]
    skip_unsupported: bool,
    /// Replace the scene and data file of an earlier import at OUT
    /// (never a file perinet did not write).
    #[arg(long)]
    force: bool,
}

/// `perinet import-lammps`: the scene and data file of a deck; exit 1 when
/// it is refused (nothing is then written).
fn import_cmd(a: ImportArgs) -> anyhow::Result<()> {
    let (deck, out) = (a.deck, a.out);
    let opts = perinet::lammps::import::ImportOptions {
        skip_unsupported: a.skip_unsupported,
        force: a.force,
    };
    match perinet::lammps::import::import_file(&deck, &out, opts) {
        Ok(notes) => {
            for n in notes {
                eprintln!("note: {n}");
            }
            outln!("{}", out.display());
            Ok(())
        }
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(1);
        }
    }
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
