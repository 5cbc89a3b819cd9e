//! Driving a simulation: where a run stops ([`Stop`]), the loop that gets
//! there ([`Simulation::run_until`]) with a per-step [`StepObserver`], and
//! the user-facing reads and checked setters: energies by [`EnergyKind`],
//! reactions by boundary name, the time step. `perinet run`
//! ([`crate::io::run`]) steps through the same loop.

use super::{Energies, Simulation};
use crate::base::error::{Error, Result};
use crate::base::geometry::Vec3;
use crate::input::scene::Scene;
use crate::sim::schedule::total_steps;
use std::ops::ControlFlow;

/// Where a run stops: after a number of steps, or (an adaptive time step
/// with a duration) once the simulated time reaches the duration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stop {
    /// Last step (u64::MAX when the run is bounded by time).
    pub steps: u64,
    /// Duration, ns, when the run is bounded by time.
    pub duration_ns: Option<f64>,
}

impl Stop {
    /// The stop of a scene's run: `over` (`--steps`) or `run.steps` as
    /// steps; with an adaptive step, `run.duration_ns` as time; otherwise
    /// round(duration / dt) steps.
    pub fn of(scene: &Scene, sim: &Simulation, over: Option<u64>) -> Result<Stop> {
        if sim.adaptive() && over.or(scene.run.steps).is_none() {
            if let Some(d) = scene.run.duration_ns {
                return Ok(Stop::time_bound(d));
            }
        }
        Ok(Stop::after_steps(total_steps(scene, sim.dt(), over)?))
    }

    /// A stop at step `steps`.
    pub fn after_steps(steps: u64) -> Stop {
        Stop {
            steps,
            duration_ns: None,
        }
    }

    /// A stop at the simulated time `ns` as a scene's `run.duration_ns`
    /// gives it: by time for an adaptive step, else at step round(ns /
    /// dt). A time that is not finite or below zero is refused.
    pub fn at_time(sim: &Simulation, ns: f64) -> Result<Stop> {
        if !ns.is_finite() || ns < 0.0 {
            return Err(Error::invalid(
                "duration_ns",
                ns,
                "must be a finite time of zero or more, ns",
            ));
        }
        if sim.adaptive() {
            return Ok(Stop::time_bound(ns));
        }
        // The step count of schedule::total_steps: round(duration / dt).
        Ok(Stop::after_steps((ns / sim.dt()).round() as u64))
    }

    fn time_bound(ns: f64) -> Stop {
        Stop {
            steps: u64::MAX,
            duration_ns: Some(ns),
        }
    }

    /// Whether the step after the current one is the last: its step is
    /// `steps`, or its time is within half a step of the duration.
    pub fn next_is_last(&self, sim: &Simulation) -> bool {
        let next = sim.state().step + 1;
        next >= self.steps
            || self
                .duration_ns
                .is_some_and(|d| sim.time() + 1.5 * sim.dt() >= d)
    }

    /// Whether the run has reached its end: its step, or a time within
    /// half a step of the duration.
    pub fn reached(&self, sim: &Simulation) -> bool {
        sim.state().step >= self.steps
            || self
                .duration_ns
                .is_some_and(|d| sim.time() + 0.5 * sim.dt() >= d)
    }
}

/// What follows a run step by step ([`Simulation::run_until`]). Every
/// method has a default: an observer that overrides none of them has the
/// energies of the last step computed and sees nothing.
pub trait StepObserver {
    /// Before each step; [`ControlFlow::Break`] ends the run there.
    fn before_step(&mut self, _sim: &Simulation) -> ControlFlow<()> {
        ControlFlow::Continue(())
    }

    /// Whether the coming step computes its energies (which costs an
    /// energy evaluation); `last` tells the run's last step. Default: the
    /// last step only.
    fn wants_energies(&mut self, _sim: &Simulation, last: bool) -> bool {
        last
    }

    /// After each step, with its energies when it computed them;
    /// [`ControlFlow::Break`] ends the run there.
    fn after_step(&mut self, _sim: &Simulation, _energies: Option<&Energies>) -> ControlFlow<()> {
        ControlFlow::Continue(())
    }
}

/// The observer that sees nothing (energies at the last step only).
impl StepObserver for () {}

/// Energies every `every` steps and at the last, each handed to a closure
/// (`every` = 0: the last step only).
pub struct EveryEnergies<F> {
    /// Steps between two calls.
    pub every: u64,
    /// Called with the simulation and the step's energies.
    pub call: F,
}

impl<F: FnMut(&Simulation, &Energies)> StepObserver for EveryEnergies<F> {
    fn wants_energies(&mut self, sim: &Simulation, last: bool) -> bool {
        last || (self.every > 0 && (sim.state().step + 1).is_multiple_of(self.every))
    }

    fn after_step(&mut self, sim: &Simulation, energies: Option<&Energies>) -> ControlFlow<()> {
        if let Some(e) = energies {
            (self.call)(sim, e);
        }
        ControlFlow::Continue(())
    }
}

/// How [`Simulation::run_until`] ended without an error.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Finish {
    /// At the stop.
    Reached,
    /// The observer ended it ([`ControlFlow::Break`]).
    Observer,
}

impl Simulation {
    /// Steps until `stop` is reached (nothing when it already is), the
    /// observer asked before each step whether it computes energies and
    /// shown each step's. An unstable step is the error
    /// ([`Error::Unstable`]), the state left at that step.
    pub fn run_until<O: StepObserver + ?Sized>(
        &mut self,
        stop: Stop,
        observer: &mut O,
    ) -> Result<Finish> {
        while !stop.reached(self) {
            if observer.before_step(self).is_break() {
                return Ok(Finish::Observer);
            }
            let last = stop.next_is_last(self);
            let want = observer.wants_energies(self, last);
            let e = self.step(want)?;
            if observer.after_step(self, e.as_ref()).is_break() {
                return Ok(Finish::Observer);
            }
        }
        Ok(Finish::Reached)
    }

    /// The reaction force of the last evaluation on the boundary named
    /// `name` (a velocity or fixed boundary: a constraint), nN; `None`
    /// when no constraint has that name.
    pub fn reaction(&self, name: &str) -> Option<Vec3> {
        let k = self.bcs().constraints.iter().position(|c| c.name == name)?;
        self.reactions().get(k).copied()
    }

    /// The names of the boundaries that hold nodes (the constraints), in
    /// the order of [`Energies::reactions`].
    pub fn constraint_names(&self) -> impl Iterator<Item = &str> {
        self.bcs().constraints.iter().map(|c| c.name.as_str())
    }
}

/// The kinds of energy a step's [`Energies`] hold, for reading them by
/// kind instead of by column name ([`Energies::of`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum EnergyKind {
    /// Kinetic energy.
    Kinetic,
    /// Bond strain energy.
    Strain,
    /// Fiber bending energy (`[bending]`), a term of its own.
    Bending,
    /// Contact (repulsion) energy, a pair term.
    Contact,
    /// Lennard-Jones (van der Waals) energy, a pair term.
    Vdw,
    /// kinetic + strain + pair terms.
    Total,
    /// External work.
    ExternalWork,
    /// Energy carried off by broken bonds (cumulative).
    Broken,
    /// Energy the broken bonds would carry off breaking exactly at their
    /// critical stretch (cumulative).
    Critical,
    /// Energy the pair terms gained when they switched on (cumulative).
    Switched,
    /// The ledger's drift ([`Energies::residual`]).
    Residual,
}

impl EnergyKind {
    /// Every kind, in the order of `energy.csv`'s columns.
    pub const ALL: [EnergyKind; 11] = [
        EnergyKind::Kinetic,
        EnergyKind::Strain,
        EnergyKind::Bending,
        EnergyKind::Contact,
        EnergyKind::Vdw,
        EnergyKind::Total,
        EnergyKind::ExternalWork,
        EnergyKind::Broken,
        EnergyKind::Critical,
        EnergyKind::Switched,
        EnergyKind::Residual,
    ];

    /// The kind's name: its `energy.csv` column.
    pub fn name(self) -> &'static str {
        match self {
            EnergyKind::Kinetic => "kinetic",
            EnergyKind::Strain => "strain",
            EnergyKind::Bending => "bending",
            EnergyKind::Contact => "contact",
            EnergyKind::Vdw => "vdw",
            EnergyKind::Total => "total",
            EnergyKind::ExternalWork => "external_work",
            EnergyKind::Broken => "broken_energy",
            EnergyKind::Critical => "critical_energy",
            EnergyKind::Switched => "switched_energy",
            EnergyKind::Residual => "residual",
        }
    }
}

impl Energies {
    /// The energy of `kind`, aJ; `None` for a term (bending, contact, van
    /// der Waals) the simulation does not have.
    pub fn of(&self, kind: EnergyKind) -> Option<f64> {
        let term = |name: &str| self.terms.iter().find(|t| t.0 == name).map(|t| t.1);
        Some(match kind {
            EnergyKind::Kinetic => self.kinetic,
            EnergyKind::Strain => self.strain,
            EnergyKind::Bending | EnergyKind::Contact | EnergyKind::Vdw => {
                return term(kind.name())
            }
            EnergyKind::Total => self.total,
            EnergyKind::ExternalWork => self.external_work,
            EnergyKind::Broken => self.broken_energy,
            EnergyKind::Critical => self.critical_energy,
            EnergyKind::Switched => self.switched_energy,
            EnergyKind::Residual => self.residual,
        })
    }

    /// The energies this step holds, by kind (terms the simulation lacks
    /// left out), in [`EnergyKind::ALL`]'s order.
    pub fn by_kind(&self) -> impl Iterator<Item = (EnergyKind, f64)> + '_ {
        EnergyKind::ALL
            .into_iter()
            .filter_map(|k| self.of(k).map(|v| (k, v)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn energy_kinds_are_named_as_the_csv_columns() {
        let names: Vec<&str> = EnergyKind::ALL.iter().map(|k| k.name()).collect();
        assert_eq!(names[0], "kinetic");
        assert_eq!(names.len(), 11);
        let mut sorted = names.clone();
        sorted.sort_unstable();
        sorted.dedup();
        assert_eq!(sorted.len(), names.len());
    }
}
