//! `perinet run`: its arguments, the thread bound, the run or resume, its
//! summary line and its verdict.

use crate::progress::CliReporter;
use crate::render::{render_cmd, RenderArgs};
use crate::{load_scene, Verdict, EXIT_UNSTABLE, EXIT_UNTRUSTED};
use anyhow::Context;
use perinet::io::run::{self, Summary};
use std::path::{Path, PathBuf};

/// `--threads` (and `RAYON_NUM_THREADS`) may be at most this many times
/// the machine's cores (`std::thread::available_parallelism`).
const MAX_THREADS_PER_CORE: usize = 4;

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
pub(crate) fn check_thread_env() -> anyhow::Result<()> {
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

/// `perinet run`'s error `e` as a [`Verdict`] of [`EXIT_UNSTABLE`] when
/// the run went unstable ([`perinet::Error::Unstable`]); any other error
/// as it is. Only `run` exits 3: an unstable run inside `validate` is
/// one of its errors (exit 2).
pub(crate) fn unstable_verdict(e: anyhow::Error) -> anyhow::Error {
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

/// The arguments of `perinet run`.
#[derive(clap::Args)]
#[command(
    after_help = "Exit status: 0 the run completed and its energy ledger holds (or --steps 0); 1 it ran to its end and the energy ledger failed (summary.json status energy_not_conserved; 0 with --accept-untrusted); 2 an error on input or output (nothing run, or the outputs up to the last row are valid); 3 the run went unstable (a non-finite value, a runaway node, or the ledger's blow-up detector; status unstable). The reason is printed on stderr, also with --quiet."
)]
pub(crate) struct RunArgs {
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
    /// summary.json, network.data, units.json, frame_NNNN.vtk; no other file).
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
pub(crate) fn run_cmd(a: RunArgs) -> anyhow::Result<()> {
    if let Some(t) = a.threads {
        set_threads(t)?;
    }
    let dir_out = a.resume.clone().or_else(|| a.out.clone());
    let (render, accept_untrusted) = (a.render, a.accept_untrusted);
    let summary = match a.resume.clone() {
        Some(dir) => resume_dir(&dir, &a)?,
        None => fresh_run(a)?,
    };
    summary_line(&summary)?;
    if let (true, Some(dir)) = (render, dir_out) {
        render_cmd(RenderArgs::of_run(dir)?)?;
    }
    verdict(&summary, accept_untrusted)
}

/// `--threads t`: the global pool of `t` threads, at most
/// [`thread_bound`].
fn set_threads(t: usize) -> anyhow::Result<()> {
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
    Ok(())
}

/// `--resume dir`: the run continued from its last checkpoint.
fn resume_dir(dir: &Path, a: &RunArgs) -> anyhow::Result<Summary> {
    let opts = run::RunOptions {
        out: dir.to_path_buf(),
        steps: a.steps,
        accept_untrusted: a.accept_untrusted,
        ..Default::default()
    };
    let mut reporter = CliReporter::new(a.quiet);
    run::resume_with(dir, &opts, &mut reporter)
        .with_context(|| format!("resuming {}", dir.display()))
}

/// A run of the scene file into `--out`; its error says what the outputs
/// hold when this run wrote them.
fn fresh_run(a: RunArgs) -> anyhow::Result<Summary> {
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
    let mut reporter = CliReporter::new(a.quiet);
    run::run_scene_with(&sc, &opts, &mut reporter).map_err(|e| {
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
        anyhow::Error::from(e).context(format!("running {}{about}", scene_path.display()))
    })
}

/// The one line a run prints on stdout.
fn summary_line(summary: &Summary) -> anyhow::Result<()> {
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
    Ok(())
}

/// The verdict of a run that ran: a [`Verdict`] of [`EXIT_UNTRUSTED`]
/// when its ledger failed, a warning instead with `--accept-untrusted`.
fn verdict(summary: &Summary, accept_untrusted: bool) -> anyhow::Result<()> {
    if summary.energy_conserved {
        return Ok(());
    }
    let why = summary
        .error
        .as_deref()
        .unwrap_or("the energy ledger failed");
    if !accept_untrusted {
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
    Ok(())
}
