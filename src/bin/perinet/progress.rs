//! What `perinet run` shows on stderr while a run goes: a progress bar on
//! a terminal with the energies of the last `energy.csv` row, as LAMMPS's
//! thermo prints them, else (unless `--quiet`) a line every 5 s; the rows
//! to a `--log` file; and the run's warnings
//! ([`perinet::io::run::Reporter`]).

use crate::log::RunLog;
use perinet::io::run::{Reporter, Stop, Warning};
use perinet::sim::{Energies, Simulation};
use std::io::IsTerminal;
use std::time::Instant;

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
    /// The `--log` file.
    log: Option<RunLog>,
}

impl CliReporter {
    /// A reporter, quiet (`--quiet`) or not, writing rows to `log`.
    pub fn new(quiet: bool, log: Option<RunLog>) -> CliReporter {
        CliReporter {
            quiet,
            bar: None,
            start: Instant::now(),
            last_line: Instant::now(),
            last: None,
            log,
        }
    }

    /// The error writing the log, if one happened.
    pub fn log_error(&self) -> Option<&str> {
        self.log.as_ref().and_then(RunLog::error)
    }

    fn write_log(&mut self, text: &str) {
        if let Some(l) = &mut self.log {
            l.write(text);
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

    /// A warning about the result is printed under `--quiet` too:
    /// `--quiet` hides progress only. A fixed step above the pairs' bound
    /// is printed at once; the blow-up a run goes through
    /// (`--accept-untrusted`) at once unless `--quiet`, and the untrusted
    /// run's reason not here: the verdict (`run_cmd`) prints both once at
    /// the end, as the error or, with `--accept-untrusted`, as a warning
    /// (the summary's `error` names the blow-up). Each goes to the log.
    fn warning(&mut self, warning: &Warning) {
        let text = match warning {
            Warning::FixedStepAbovePairs(w) => format!("warning: {w}"),
            Warning::BlowUpAccepted(e) if self.quiet => {
                self.write_log(&format!("# warning: {e} (going on: --accept-untrusted)\n"));
                return;
            }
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
