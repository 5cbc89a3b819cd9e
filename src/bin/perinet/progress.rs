//! What `perinet run` shows on stderr while a run goes: a progress bar on
//! a terminal with the energies of the last `energy.csv` row, as LAMMPS's
//! thermo prints them, else (unless `--quiet`) a line every 5 s; the rows
//! to a `--log` file; and the run's warnings
//! ([`perinet::io::run::Reporter`]). Rows are in perinet's units (ns,
//! aJ), or in a deck's when the scene names its LAMMPS system
//! ([`RowUnits`]); `energy.csv` stays in perinet's.

use crate::log::RunLog;
use perinet::base::units::{LammpsUnits, Quantity};
use perinet::formats::units_table::lammps_unit_name;
use perinet::io::run::{Reporter, Stop, Warning};
use perinet::sim::{Energies, Simulation};
use std::io::IsTerminal;
use std::time::Instant;

/// The units the rows are shown in: perinet's own (ns, aJ) for `None`,
/// else a LAMMPS deck's (the scene's `[lammps] units`,
/// [`perinet::input::scene::LammpsSpec::deck_units`]): its time unit
/// (s in si, ps in metal, fs in real) and energy unit (J, erg, fJ, zJ,
/// eV, kcal/mol), converted with [`LammpsUnits::to_deck`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RowUnits(pub Option<LammpsUnits>);

impl RowUnits {
    /// A time or time step, ns, in the rows' time unit.
    fn time(self, ns: f64) -> f64 {
        self.0.map_or(ns, |u| u.to_deck(Quantity::Time, ns))
    }

    /// An energy, aJ, in the rows' energy unit.
    fn energy(self, aj: f64) -> f64 {
        self.0.map_or(aj, |u| u.to_deck(Quantity::Energy, aj))
    }

    /// The name of quantity `q` (time or energy) in the rows' units;
    /// perinet's own are ns and aJ. Every LAMMPS system names both
    /// (src/formats/units_table.rs tests it).
    fn name(self, q: Quantity) -> &'static str {
        match (self.0, q) {
            (None, Quantity::Time) => "ns",
            (None, _) => "aJ",
            (Some(u), q) => lammps_unit_name(u, q).unwrap_or("?"),
        }
    }

    /// A simulated time `t` in the rows' time unit as they show it, with
    /// the unit: four decimals in ns, five significant digits in a
    /// deck's unit (`1.2500e-11 s` in si).
    fn time_text(self, t: f64) -> String {
        match self.0 {
            None => format!("{t:.4} ns"),
            Some(_) => format!("{t:.4e} {}", self.name(Quantity::Time)),
        }
    }

    /// The `--log` file's column line, the units in the names:
    /// `step time_ns dt_ns kinetic_aJ potential_aJ residual_aJ
    /// broken_bonds` in perinet's units, `time_s ... kinetic_J ...` in
    /// si.
    pub fn log_columns(self) -> String {
        let (t, e) = (self.name(Quantity::Time), self.name(Quantity::Energy));
        format!("step time_{t} dt_{t} kinetic_{e} potential_{e} residual_{e} broken_bonds")
    }
}

/// One row as the bar and the log show it, in `units`: step, time, dt
/// (its time unit), kinetic, potential (strain and pair terms: `total −
/// kinetic`) and ledger residual energies (its energy unit), broken
/// bonds.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Row {
    step: u64,
    time: f64,
    dt: f64,
    kinetic: f64,
    potential: f64,
    residual: f64,
    broken: usize,
    units: RowUnits,
}

impl Row {
    /// The row of an `energy.csv` row's energies (`total` = kinetic +
    /// strain + pair terms, src/sim/ledger.rs, so potential = total −
    /// kinetic), in `units`.
    fn of(e: &Energies, units: RowUnits) -> Row {
        Row {
            step: e.step,
            time: units.time(e.time),
            dt: units.time(e.dt),
            kinetic: units.energy(e.kinetic),
            potential: units.energy(e.total - e.kinetic),
            residual: units.energy(e.residual),
            broken: e.broken_bonds,
            units,
        }
    }

    /// The bar's and the 5-s line's text.
    fn thermo(&self) -> String {
        format!(
            "step {} t = {} KE {:.4e} PE {:.4e} resid {:.2e} {}, broken {}",
            self.step,
            self.units.time_text(self.time),
            self.kinetic,
            self.potential,
            self.residual,
            self.units.name(Quantity::Energy),
            self.broken
        )
    }

    /// The log's line: shortest round-trip numbers, space separated.
    fn log_line(&self) -> String {
        format!(
            "{} {:e} {:e} {:e} {:e} {:e} {}\n",
            self.step, self.time, self.dt, self.kinetic, self.potential, self.residual, self.broken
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
    /// The units of the rows and the log.
    units: RowUnits,
}

impl CliReporter {
    /// A reporter, quiet (`--quiet`) or not, writing rows to `log`, both
    /// in `units`.
    pub fn new(quiet: bool, mut log: Option<RunLog>, units: RowUnits) -> CliReporter {
        if let Some(l) = &mut log {
            l.set_columns(units.log_columns());
        }
        CliReporter {
            quiet,
            bar: None,
            start: Instant::now(),
            last_line: Instant::now(),
            last: None,
            log,
            units,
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
                "step {} t = {} dt = {:.3e} {}{row} elapsed {:.1} s",
                sim.state().step,
                self.units.time_text(self.units.time(sim.time())),
                self.units.time(sim.dt()),
                self.units.name(Quantity::Time),
                self.start.elapsed().as_secs_f64()
            );
        }
    }

    fn row(&mut self, e: &Energies) {
        let r = Row::of(e, self.units);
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

#[cfg(test)]
mod tests {
    use super::*;

    /// A row's energies: 2.5 aJ kinetic, 1.25 aJ strain, 0.5 aJ contact.
    fn energies() -> Energies {
        Energies {
            step: 1200,
            time: 0.0625,
            dt: 5e-5,
            kinetic: 2.5,
            strain: 1.25,
            terms: vec![("contact", 0.5)],
            total: 4.25,
            external_work: 0.0,
            broken_energy: 0.0,
            switched_energy: 0.0,
            critical_energy: 0.0,
            residual: -3e-9,
            broken_bonds: 7,
            damage_max: 0.0,
            damage_mean: 0.0,
            damaged_nodes: 0,
            reactions: Vec::new(),
        }
    }

    /// perinet's own units: the bar's text and the log's line and column
    /// line as they were before deck units, byte for byte.
    #[test]
    fn perinet_units_rows_are_as_before() {
        let r = Row::of(&energies(), RowUnits(None));
        assert_eq!(
            r.thermo(),
            "step 1200 t = 0.0625 ns KE 2.5000e0 PE 1.7500e0 resid -3.00e-9 aJ, broken 7"
        );
        assert_eq!(r.log_line(), "1200 6.25e-2 5e-5 2.5e0 1.75e0 -3e-9 7\n");
        assert_eq!(
            RowUnits(None).log_columns(),
            "step time_ns dt_ns kinetic_aJ potential_aJ residual_aJ broken_bonds"
        );
    }

    /// A deck's units: si in s and J (perinet's ns × 1e-9, aJ × 1e-18),
    /// nano in ns and zJ (aJ × 1000), real in fs and kcal/mol.
    #[test]
    fn deck_rows_are_in_the_decks_units() {
        let si = Row::of(&energies(), RowUnits(Some(LammpsUnits::Si)));
        assert_eq!(
            si.thermo(),
            "step 1200 t = 6.2500e-11 s KE 2.5000e-18 PE 1.7500e-18 resid -3.00e-27 J, broken 7"
        );
        assert_eq!(
            si.log_line(),
            "1200 6.25e-11 5e-14 2.5e-18 1.75e-18 -3e-27 7\n"
        );
        assert_eq!(
            RowUnits(Some(LammpsUnits::Si)).log_columns(),
            "step time_s dt_s kinetic_J potential_J residual_J broken_bonds"
        );
        let nano = Row::of(&energies(), RowUnits(Some(LammpsUnits::Nano)));
        assert_eq!(nano.log_line(), "1200 6.25e-2 5e-5 2.5e3 1.75e3 -3e-6 7\n");
        assert!(nano.thermo().ends_with("resid -3.00e-6 zJ, broken 7"));
        assert_eq!(
            RowUnits(Some(LammpsUnits::Real)).log_columns(),
            "step time_fs dt_fs kinetic_kcal/mol potential_kcal/mol residual_kcal/mol broken_bonds"
        );
    }
}
