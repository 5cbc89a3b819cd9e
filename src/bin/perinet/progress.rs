//! What `perinet run` shows on stderr while a run goes: a progress bar on
//! a terminal, else (unless `--quiet`) a line every 5 s, and the run's
//! warnings ([`perinet::io::run::Reporter`]).

use perinet::io::run::{Reporter, Stop, Warning};
use perinet::sim::Simulation;
use std::io::IsTerminal;
use std::time::Instant;

/// The reporter of `perinet run`.
pub struct CliReporter {
    /// `--quiet`: no progress, and only the warnings a quiet run shows.
    quiet: bool,
    bar: Option<indicatif::ProgressBar>,
    start: Instant,
    last_line: Instant,
}

impl CliReporter {
    /// A reporter, quiet (`--quiet`) or not.
    pub fn new(quiet: bool) -> CliReporter {
        CliReporter {
            quiet,
            bar: None,
            start: Instant::now(),
            last_line: Instant::now(),
        }
    }
}

impl Reporter for CliReporter {
    fn start(&mut self, stop: Stop, sim: &Simulation) {
        self.bar = progress_bar(self.quiet, stop, sim);
        self.start = Instant::now();
        self.last_line = Instant::now();
    }

    /// The state after a step: the bar every 16 steps and at the end, or
    /// a line when 5 s have passed since the last.
    fn step(&mut self, stop: Stop, sim: &Simulation) {
        if let Some(b) = &self.bar {
            if sim.state().step.is_multiple_of(16) || stop.reached(sim) {
                b.set_position(bar_position(stop, sim));
                b.set_message(format!(
                    "t = {:.4} ns, broken {}",
                    sim.time(),
                    sim.broken_count()
                ));
            }
        } else if !self.quiet && self.last_line.elapsed().as_secs_f64() > 5.0 {
            self.last_line = Instant::now();
            eprintln!(
                "step {} t = {:.4} ns dt = {:.3e} ns broken bonds {} elapsed {:.1} s",
                sim.state().step,
                sim.time(),
                sim.dt(),
                sim.broken_count(),
                self.start.elapsed().as_secs_f64()
            );
        }
    }

    fn finish(&mut self) {
        if let Some(b) = self.bar.take() {
            b.finish_and_clear();
        }
    }

    /// A fixed step above the pairs' bound is shown under `--quiet` too:
    /// the run is likely to be wrong.
    fn warning(&mut self, warning: &Warning) {
        match warning {
            Warning::FixedStepAbovePairs(w) => eprintln!("warning: {w}"),
            _ if self.quiet => {}
            Warning::BlowUpAccepted(e) => {
                eprintln!("warning: {e} (going on: --accept-untrusted)")
            }
            Warning::Untrusted(why) => eprintln!("warning: {why}"),
            other => eprintln!("warning: {other:?}"),
        }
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
        Some(_) => (
            1000,
            "{bar:40} {pos}/{len} of the duration, {msg} ETA {eta}",
        ),
        None => (stop.steps, "{bar:40} step {pos}/{len} {msg} ETA {eta}"),
    };
    let b = indicatif::ProgressBar::new(len);
    b.set_style(
        indicatif::ProgressStyle::with_template(template)
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    b.set_position(bar_position(stop, sim));
    Some(b)
}
