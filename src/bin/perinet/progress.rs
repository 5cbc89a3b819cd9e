//! What `perinet run` shows on stderr while a run goes: a progress bar on
//! a terminal with the energies of the last `energy.csv` row, as LAMMPS's
//! thermo prints them, else (unless `--quiet`) a line every 5 s; the rows
//! to a `--log` file; and the run's warnings
//! ([`perinet::io::run::Reporter`]).

use perinet::io::run::{Reporter, Stop, Warning};
use perinet::sim::{Energies, Simulation};
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The first bytes of a `--log` file: `--force` replaces only a file that
/// opens with them (perinet's own earlier log).
pub(crate) const LOG_MARK: &str = "# perinet run log";

/// The column line of a `--log` file (units in the names: ns, aJ).
const LOG_COLUMNS: &str = "step time_ns dt_ns kinetic_aJ potential_aJ residual_aJ broken_bonds";

/// One row as the bar and the log show it: step, time (ns), dt (ns),
/// kinetic, potential (strain and pair terms: `total − kinetic`) and
/// ledger residual energies (aJ), broken bonds.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Row {
    step: u64,
    time_ns: f64,
    dt_ns: f64,
    kinetic_aj: f64,
    potential_aj: f64,
    residual_aj: f64,
    broken: usize,
}

impl Row {
    /// The row of an `energy.csv` row's energies (`total` = kinetic +
    /// strain + pair terms, src/sim/ledger.rs, so potential = total −
    /// kinetic).
    fn of(e: &Energies) -> Row {
        Row {
            step: e.step,
            time_ns: e.time,
            dt_ns: e.dt,
            kinetic_aj: e.kinetic,
            potential_aj: e.total - e.kinetic,
            residual_aj: e.residual,
            broken: e.broken_bonds,
        }
    }

    /// The bar's and the 5-s line's text.
    fn thermo(&self) -> String {
        format!(
            "step {} t = {:.4} ns KE {:.4e} PE {:.4e} resid {:.2e} aJ, broken {}",
            self.step,
            self.time_ns,
            self.kinetic_aj,
            self.potential_aj,
            self.residual_aj,
            self.broken
        )
    }

    /// The log's line: shortest round-trip numbers, space separated.
    fn log_line(&self) -> String {
        format!(
            "{} {:e} {:e} {:e} {:e} {:e} {}\n",
            self.step,
            self.time_ns,
            self.dt_ns,
            self.kinetic_aj,
            self.potential_aj,
            self.residual_aj,
            self.broken
        )
    }
}

/// The reporter of `perinet run`.
pub struct CliReporter {
    /// `--quiet`: no progress, and only the warnings a quiet run shows.
    quiet: bool,
    bar: Option<indicatif::ProgressBar>,
    start: Instant,
    last_line: Instant,
    /// The last row written.
    last: Option<Row>,
    /// The `--log` file and its path.
    log: Option<(std::fs::File, PathBuf)>,
    /// The first error writing the log (the run goes on; the command then
    /// fails with it).
    log_error: Option<String>,
}

impl CliReporter {
    /// A reporter, quiet (`--quiet`) or not, writing rows to `log` (a
    /// file [`create_log`] opened).
    pub fn new(quiet: bool, log: Option<(std::fs::File, PathBuf)>) -> CliReporter {
        CliReporter {
            quiet,
            bar: None,
            start: Instant::now(),
            last_line: Instant::now(),
            last: None,
            log,
            log_error: None,
        }
    }

    /// The error writing the log, if one happened.
    pub fn log_error(&self) -> Option<&str> {
        self.log_error.as_deref()
    }

    fn write_log(&mut self, text: &str) {
        if self.log_error.is_some() {
            return;
        }
        if let Some((f, path)) = &mut self.log {
            if let Err(e) = f.write_all(text.as_bytes()).and_then(|()| f.flush()) {
                self.log_error = Some(format!("writing the log {}: {e}", path.display()));
            }
        }
    }
}

impl Reporter for CliReporter {
    fn start(&mut self, stop: Stop, sim: &Simulation) {
        self.bar = progress_bar(self.quiet, stop, sim);
        if let (Some(b), Some(r)) = (&self.bar, &self.last) {
            b.set_message(r.thermo());
        }
        self.start = Instant::now();
        self.last_line = Instant::now();
    }

    /// The state after a step: the bar every 16 steps and at the end, or
    /// a line when 5 s have passed since the last.
    fn step(&mut self, stop: Stop, sim: &Simulation) {
        if let Some(b) = &self.bar {
            if sim.state().step.is_multiple_of(16) || stop.reached(sim) {
                b.set_position(bar_position(stop, sim));
            }
        } else if !self.quiet && self.last_line.elapsed().as_secs_f64() > 5.0 {
            self.last_line = Instant::now();
            let row = self
                .last
                .map_or(String::new(), |r| format!(" (last row: {})", r.thermo()));
            eprintln!(
                "step {} t = {:.4} ns dt = {:.3e} ns{row} elapsed {:.1} s",
                sim.state().step,
                sim.time(),
                sim.dt(),
                self.start.elapsed().as_secs_f64()
            );
        }
    }

    fn row(&mut self, e: &Energies) {
        let r = Row::of(e);
        self.last = Some(r);
        if let Some(b) = &self.bar {
            b.set_message(r.thermo());
        }
        self.write_log(&r.log_line());
    }

    fn finish(&mut self) {
        if let Some(b) = self.bar.take() {
            b.finish_and_clear();
        }
    }

    /// Warnings about the result (a fixed step above the pairs' bound, a
    /// blow-up run through) are shown under `--quiet` too: `--quiet` hides
    /// progress only. An untrusted run's reason goes to the log only: the
    /// verdict (`run_cmd`) prints it once, as the error or, with
    /// `--accept-untrusted`, as a warning.
    fn warning(&mut self, warning: &Warning) {
        let text = match warning {
            Warning::FixedStepAbovePairs(w) => format!("warning: {w}"),
            Warning::BlowUpAccepted(e) => {
                format!("warning: {e} (going on: --accept-untrusted)")
            }
            Warning::Untrusted(why) => {
                self.write_log(&format!("# untrusted: {why}\n"));
                return;
            }
            other => format!("warning: {other:?}"),
        };
        match &self.bar {
            Some(b) => b.println(&text),
            None => eprintln!("{text}"),
        }
        self.write_log(&format!("# {text}\n"));
    }
}

/// Creates the `--log` file `path` for a run writing into `out` and
/// reading `inputs`, with its two header lines: refused when it would be
/// one of the run's outputs (a file of [`perinet::io::run::RUN_FILES`], a
/// frame, the lock) or one of its inputs, or when it exists and is not an
/// earlier log of perinet's ([`LOG_MARK`]) replaced by `force`. Created
/// with `create_new`: no other writer's file is truncated.
pub(crate) fn create_log(
    path: &Path,
    out: &Path,
    inputs: &[&Path],
    force: bool,
    title: &str,
) -> anyhow::Result<(std::fs::File, PathBuf)> {
    let bad =
        |why: String| anyhow::anyhow!("invalid value for `--log` = {}: {why}", path.display());
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned());
    let Some(name) = name else {
        return Err(bad("names no file".into()));
    };
    let parent = path.parent().filter(|p| !p.as_os_str().is_empty());
    let parent = parent.unwrap_or(Path::new("."));
    let same_dir = match (std::fs::canonicalize(parent), std::fs::canonicalize(out)) {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    };
    let run_file = perinet::io::run::RUN_FILES.contains(&name.as_str())
        || name == ".perinet.lock"
        || (name.starts_with("frame_") && name.contains(".vt"));
    if same_dir && run_file {
        return Err(bad(format!(
            "is {name}, an output of the run in {}: give another file",
            out.display()
        )));
    }
    if let Ok(target) = std::fs::canonicalize(path) {
        for i in inputs {
            if std::fs::canonicalize(i).is_ok_and(|c| c == target) {
                return Err(bad(format!("is an input of the run ({})", i.display())));
            }
        }
    }
    replace_earlier_log(path, force).map_err(bad)?;
    let mut f = std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(path)
        .map_err(|e| bad(e.to_string()))?;
    let head = format!("{LOG_MARK}: {title}\n{LOG_COLUMNS}\n");
    f.write_all(head.as_bytes())
        .map_err(|e| bad(e.to_string()))?;
    Ok((f, path.to_path_buf()))
}

/// Removes an existing `--log` file `path` that is perinet's own earlier
/// log when `force`; refuses any other existing file.
fn replace_earlier_log(path: &Path, force: bool) -> Result<(), String> {
    let Ok(meta) = std::fs::symlink_metadata(path) else {
        return Ok(());
    };
    let ours = meta.is_file() && {
        let mut head = vec![0u8; LOG_MARK.len()];
        std::fs::File::open(path)
            .and_then(|mut f| std::io::Read::read_exact(&mut f, &mut head))
            .is_ok()
            && head == LOG_MARK.as_bytes()
    };
    match (ours, force) {
        (true, true) => std::fs::remove_file(path).map_err(|e| e.to_string()),
        (true, false) => Err("exists (an earlier log): --force replaces it".into()),
        (false, _) => Err(
            "exists and is not a log perinet wrote: not replacing it (give another file)".into(),
        ),
    }
}

/// Position of the progress bar: the step, or per mille of the duration.
fn bar_position(stop: Stop, sim: &Simulation) -> u64 {
    match stop.duration_ns {
        Some(d) => ((sim.time() / d) * 1000.0).clamp(0.0, 1000.0) as u64,
        None => sim.state().step,
    }
}

/// The bar of a run to `stop`, on a terminal and not quiet.
fn progress_bar(quiet: bool, stop: Stop, sim: &Simulation) -> Option<indicatif::ProgressBar> {
    if quiet || !std::io::stderr().is_terminal() {
        return None;
    }
    let (len, template) = match stop.duration_ns {
        Some(_) => (1000, "{bar:30} {pos}‰ of the duration, ETA {eta}\n{msg}"),
        None => (stop.steps, "{bar:30} step {pos}/{len}, ETA {eta}\n{msg}"),
    };
    let b = indicatif::ProgressBar::new(len);
    b.set_style(
        indicatif::ProgressStyle::with_template(template)
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    b.set_position(bar_position(stop, sim));
    Some(b)
}
