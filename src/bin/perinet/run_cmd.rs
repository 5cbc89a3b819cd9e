//! `perinet run`: its arguments, the thread bound, the run or resume, its
//! summary line and its verdict.

use crate::deck_run::{import_deck, is_deck};
use crate::log::RunLog;
use crate::progress::{CliReporter, RowUnits};
use crate::render::{render_cmd, RenderArgs};
use crate::{load_scene, SceneOverrides, Verdict, EXIT_SIGINT, EXIT_SIGTERM};
use crate::{EXIT_UNSTABLE, EXIT_UNTRUSTED};
use anyhow::Context;
use perinet::io::run::{self, Summary};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Arc;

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
    after_help = "Exit status: 0 the run completed and its energy ledger holds (or --steps 0); 2 bad input or an error on input or output (nothing run, or the outputs up to the last row are valid); 3 an untrustworthy run: it ran to its end and the energy ledger failed (summary.json status energy_not_conserved; 0 with --accept-untrusted), or it went unstable (a non-finite value, a runaway node, or the ledger's blow-up detector; status unstable); 130 interrupted by SIGINT (Ctrl-C), 143 by SIGTERM: the step in progress finished, a checkpoint was written, and `perinet run --resume DIR` goes on bit for bit. The reason is printed on stderr, also with --quiet.\n\nSCENE is a scene file (TOML) or a LAMMPS input deck: a name ending .toml is a scene; in.*, *.in, *.lmp and *.lammps are decks; any other file is a deck when its first command (not blank, not a # comment) is a LAMMPS command such as units, dimension, boundary, atom_style, lattice, region, variable or read_data. A deck is imported in memory as `perinet import-lammps` imports it (its refusals exit 2) and DIR receives its data file, scene.data."
)]
pub(crate) struct RunArgs {
    /// Scene file (TOML) or LAMMPS input deck; omit with --resume.
    scene: Option<PathBuf>,
    /// Output directory.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Number of steps (overrides the scene's duration and steps; with
    /// --resume, where the resumed run stops).
    #[arg(long, conflicts_with = "duration")]
    steps: Option<u64>,
    /// Simulated time to run, ns (overrides the scene's run.duration_ns
    /// and run.steps).
    #[arg(long, value_name = "NS")]
    duration: Option<f64>,
    /// Worker threads (default: all cores; at most 4 × the cores). Results
    /// do not depend on it.
    #[arg(long)]
    threads: Option<usize>,
    #[command(flatten)]
    scene_flags: SceneOverrides,
    /// No progress output (warnings about the result and errors are still
    /// printed).
    #[arg(long)]
    quiet: bool,
    /// Also write the energy rows (step, time, dt, kinetic, potential and
    /// residual energies, broken bonds) to FILE as the run goes, in ns and
    /// aJ, or in the deck's units for a deck (a scene with [lammps]
    /// units); FILE is
    /// created new (an earlier log only with --force), never one of the
    /// run's outputs or inputs.
    #[arg(long, value_name = "FILE")]
    log: Option<PathBuf>,
    /// Continue the run in DIR from its last checkpoint.
    #[arg(long, value_name = "DIR", conflicts_with_all = ["scene", "out", "seed", "set", "force", "duration"])]
    resume: Option<PathBuf>,
    /// Replace perinet's own earlier outputs: a run's files in DIR
    /// (scene.toml, energy.csv, dump.lammpstrj, checkpoint.bin,
    /// summary.json, network.data, units.json, frame_NNNN.vtk and
    /// frames.vtk.series; for a deck, its scene.data) and an
    /// earlier --log; never a file perinet did not write.
    #[arg(long)]
    force: bool,
    /// With a LAMMPS deck: import what can be imported, skipping (and
    /// listing) the commands outside the subset.
    #[arg(long)]
    skip_unsupported: bool,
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

/// SIGINT and SIGTERM as a request to stop at the end of the current
/// step: the flag holds the signal's number (0: none). A second signal
/// while the first is handled ends the process at once (128 + its
/// number), for a run that does not reach the end of its step.
fn interrupt_flag() -> anyhow::Result<Arc<AtomicUsize>> {
    use signal_hook::consts::{SIGINT, SIGTERM};
    let which = Arc::new(AtomicUsize::new(0));
    let asked = Arc::new(AtomicBool::new(false));
    for sig in [SIGINT, SIGTERM] {
        // In the order they run: exit if a signal came before, then note.
        signal_hook::flag::register_conditional_shutdown(sig, 128 + sig, asked.clone())
            .context("installing the signal handlers")?;
        signal_hook::flag::register_usize(sig, which.clone(), sig as usize)?;
        signal_hook::flag::register(sig, asked.clone())?;
    }
    Ok(which)
}

/// `perinet run`: a run or a resume, its summary line, the render, and the
/// verdict: a [`Verdict`] of [`EXIT_UNTRUSTED`] for a run whose ledger
/// failed (unless `--accept-untrusted`), the library's
/// [`perinet::Error::Unstable`] for an unstable one (made a [`Verdict`] by
/// [`unstable_verdict`]), one of [`EXIT_SIGINT`] and [`EXIT_SIGTERM`] for
/// an interrupted one.
pub(crate) fn run_cmd(a: RunArgs) -> anyhow::Result<()> {
    if let Some(t) = a.threads {
        set_threads(t)?;
    }
    let flag = interrupt_flag()?;
    let dir_out = a.resume.clone().or_else(|| a.out.clone());
    let (render, accept_untrusted) = (a.render, a.accept_untrusted);
    let summary = match a.resume.clone() {
        Some(dir) => resume_dir(&dir, &a, flag.clone())?,
        None => fresh_run(a, flag.clone())?,
    };
    summary_line(&summary)?;
    if summary.status == "interrupted" {
        return Err(interrupted(&summary, flag.load(Ordering::SeqCst), dir_out));
    }
    if let (true, Some(dir)) = (render, dir_out) {
        render_cmd(RenderArgs::of_run(dir)?)?;
    }
    verdict(&summary, accept_untrusted)
}

/// The [`Verdict`] of a run stopped by the signal `sig` into `dir`.
fn interrupted(summary: &Summary, sig: usize, dir: Option<PathBuf>) -> anyhow::Error {
    let (code, name) = match sig as i32 {
        signal_hook::consts::SIGTERM => (EXIT_SIGTERM, "SIGTERM"),
        _ => (EXIT_SIGINT, "SIGINT"),
    };
    let dir = dir.map_or("DIR".into(), |d| d.display().to_string());
    Verdict {
        code,
        reason: format!(
            "interrupted by {name} at step {} (t = {} ns): the step finished, {dir}/checkpoint.bin was written and energy.csv and the dump end at whole rows and frames (summary.json status interrupted); continue with: perinet run --resume {dir}",
            summary.steps,
            time_text(summary.time_ns)
        ),
    }
    .into()
}

/// `--threads t`: the global pool of `t` threads, at most
/// [`thread_bound`].
pub(crate) fn set_threads(t: usize) -> anyhow::Result<()> {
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

/// The `--log` file of a run into `out` reading `inputs`, if asked for,
/// checked ([`RunLog::check`]).
fn open_log(
    a: &RunArgs,
    out: &Path,
    inputs: &[&Path],
    title: &str,
) -> anyhow::Result<Option<RunLog>> {
    a.log
        .as_deref()
        .map(|l| RunLog::check(l, out, inputs, a.force, title))
        .transpose()
}

/// `--resume dir`: the run continued from its last checkpoint.
fn resume_dir(dir: &Path, a: &RunArgs, flag: Arc<AtomicUsize>) -> anyhow::Result<Summary> {
    let opts = run::RunOptions {
        out: dir.to_path_buf(),
        steps: a.steps,
        accept_untrusted: a.accept_untrusted,
        interrupt: Some(flag),
        ..Default::default()
    };
    let scene = dir.join("scene.toml");
    let log = open_log(a, dir, &[&scene], &format!("resume of {}", dir.display()))?;
    // The rows in the units of the fresh run (a scene that does not read
    // is refused by the resume itself, naming why).
    let units = perinet::input::scene::Scene::from_file(&scene, &[])
        .ok()
        .and_then(|s| s.lammps.deck_units());
    let mut reporter = CliReporter::new(a.quiet, log, RowUnits(units));
    let r = run::resume_with(dir, &opts, &mut reporter)
        .with_context(|| format!("resuming {}", dir.display()));
    log_result(r, &reporter)
}

/// A run's result `r`, or the error writing its log.
fn log_result(r: anyhow::Result<Summary>, reporter: &CliReporter) -> anyhow::Result<Summary> {
    let s = r?;
    if let Some(e) = reporter.log_error() {
        anyhow::bail!("{e} (the run's own files are complete)");
    }
    Ok(s)
}

/// The scene of a fresh run of `scene_path` (a scene file or a deck,
/// imported into `out`) with the flags' overrides, and its checked
/// `--log`: the log is checked before a deck's data file is written.
fn fresh_scene(
    a: &RunArgs,
    scene_path: &Path,
    out: &Path,
) -> anyhow::Result<(perinet::input::scene::Scene, Option<RunLog>)> {
    let overrides = SceneOverrides {
        duration_ns: a.duration,
        ..a.scene_flags.clone()
    };
    let title = format!("{} -> {}", scene_path.display(), out.display());
    if is_deck(scene_path) {
        let log = open_log(a, out, &[scene_path], &title)?;
        let sc = import_deck(scene_path, out, a.skip_unsupported, a.force, &overrides)?;
        return Ok((sc, log));
    }
    let sc = load_scene(scene_path, &overrides)?;
    let data: Vec<PathBuf> = sc
        .lammps_data
        .iter()
        .map(|d| sc.base_dir.join(&d.path))
        .collect();
    let mut inputs: Vec<&Path> = data.iter().map(PathBuf::as_path).collect();
    inputs.push(scene_path);
    let log = open_log(a, out, &inputs, &title)?;
    Ok((sc, log))
}

/// A run of the scene file or deck into `--out`; its error says what the
/// outputs hold when this run wrote them.
fn fresh_run(a: RunArgs, flag: Arc<AtomicUsize>) -> anyhow::Result<Summary> {
    let scene_path = a
        .scene
        .clone()
        .ok_or_else(|| anyhow::anyhow!("a scene file is needed (or --resume DIR)"))?;
    let out = a
        .out
        .clone()
        .ok_or_else(|| anyhow::anyhow!("--out DIR is needed"))?;
    let (sc, log) = fresh_scene(&a, &scene_path, &out)?;
    let opts = run::RunOptions {
        out: out.clone(),
        steps: a.steps,
        force: a.force,
        scene_file: Some(scene_path.clone()),
        accept_untrusted: a.accept_untrusted,
        interrupt: Some(flag),
        ..Default::default()
    };
    // The outputs are spoken of only when this run wrote them: a
    // checkpoint to resume from that was not there before it (an error
    // before anything is written, or a refusal, leaves none).
    let checkpoint = out.join("checkpoint.bin");
    let before = file_id(&checkpoint);
    let mut reporter = CliReporter::new(a.quiet, log, RowUnits(sc.lammps.deck_units()));
    let r = run::run_scene_with(&sc, &opts, &mut reporter).map_err(|e| {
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
    });
    log_result(r, &reporter)
}

/// The run's time as the summary line prints it: four decimals, in
/// exponent form where that would print a hundred digits (a forced dt of
/// 1e115 ns).
fn time_text(t: f64) -> String {
    if t.abs() < 1e6 {
        format!("{t:.4}")
    } else {
        format!("{t:.4e}")
    }
}

/// The steps, time step and simulated time of a run as the summary line
/// says them: "N steps of DT ns, T ns simulated" for a fixed step (N × DT
/// = T), "N steps, mean dt DT ns (from A to B ns), T ns simulated" for an
/// adaptive one, the mean being T / N; "N load steps, I relaxation
/// iterations, T ns of loading" for a quasi-static run.
fn steps_text(s: &Summary) -> String {
    let time = time_text(s.time_ns);
    if let Some(it) = s.relaxation_iterations {
        return format!(
            "{} load steps, {it} relaxation iterations, {time} ns of loading",
            s.steps
        );
    }
    if !s.adaptive_dt || s.steps == 0 {
        return format!("{} steps of {:.4e} ns, {time} ns simulated", s.steps, s.dt);
    }
    let mean = s.time_ns / s.steps as f64;
    format!(
        "{} steps, mean dt {mean:.4e} ns (from {:.4e} to {:.4e} ns), {time} ns simulated",
        s.steps, s.dt_min, s.dt_max
    )
}

/// The one line a run prints on stdout.
fn summary_line(summary: &Summary) -> anyhow::Result<()> {
    outln!(
        "{}: {} nodes, {} bonds, {} in {:.2} s; {:.3e} bond updates/s; {} bonds broken",
        summary.scene,
        summary.nodes,
        summary.bonds,
        steps_text(summary),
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
