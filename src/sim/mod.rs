//! The step pipeline, top to bottom: half kick and drift (velocity Verlet,
//! `integrator`), force terms, body forces, reactions and constraints
//! (`evaluate`), half kick, external work and the energy ledger
//! ([`ledger`]), the time step ([`timestep`]), the stability checks
//! ([`diagnostics`]). See [`Simulation::step`]. What changes during a run
//! is held apart from what does not ([`state`]), and writes itself out and
//! reads itself back ([`persist`]).

use crate::base::error::{Error, Result};
use crate::base::geometry::Vec3;
use crate::input::scene::{BreakRule, Scene};
use crate::model::{BondStates, Model};
use crate::physics::bc::{initial_velocity, Boundaries};
use crate::physics::forces::ForceTerm;

pub mod diagnostics;
mod drive;
mod evaluate;
mod integrator;
pub mod ledger;
mod pairs;
pub mod persist;
pub mod relax;
pub mod state;
mod terms;
pub mod timestep;
pub use drive::{EnergyKind, EveryEnergies, Finish, StepObserver, Stop};
pub use terms::{pair_params, PairParams};
pub mod conditions;
pub mod schedule;
#[cfg(test)]
mod view_positions_tests;

pub use diagnostics::CHECK_EVERY;
pub use ledger::{Energies, BLOW_UP_KINETIC, BLOW_UP_RESIDUAL};
pub use persist::{Persist, Reader};
pub use state::State;
pub use timestep::{StepLimit, MOVE_FRACTION};

use pairs::PairLists;
use state::RunState;
use timestep::{Clock, TimeStep};

/// A running simulation: the model, the boundary conditions, the force
/// terms and the time-step rule, fixed once it is set up, beside the run's
/// state, which every step changes.
pub struct Simulation {
    /// The model, fixed during the run; read through
    /// [`Simulation::model`].
    model: Model,
    /// Boundary conditions.
    bcs: Boundaries,
    /// Force terms, evaluated in order.
    terms: Vec<Box<dyn ForceTerm>>,
    /// What changes during the run; its vectors keep the model's node
    /// count (the bond loop relies on it).
    run: RunState,
    /// The time-step rule.
    steps: TimeStep,
    /// Bond-breaking rule.
    rule: BreakRule,
    /// The speed above which a node counts as running away, nm/ns.
    speed_limit: f64,
    /// 1/ρ per node, ns²·nm/fg.
    inv_mass_density: Vec<f64>,
}

impl Simulation {
    /// Builds the model and the simulation of a scene.
    pub fn from_scene(scene: &Scene) -> Result<Simulation> {
        let model = Model::from_scene(scene)?;
        Simulation::new(scene, model)
    }

    /// A simulation of `model` with the scene's run settings, boundary
    /// conditions and initial velocities. Refuses a `dt_ns` above the
    /// stable one unless `force_dt` is set. Evaluates the initial forces
    /// (no bond breaks in that evaluation).
    pub fn new(scene: &Scene, model: Model) -> Result<Simulation> {
        let bcs = conditions::boundaries(scene, &model)?;
        let ramp = scene
            .initial_velocity
            .as_ref()
            .map(conditions::velocity_ramp);
        let mut vel = initial_velocity(ramp.as_ref(), &model.nodes.position);
        bcs.impose_velocities(&mut vel);
        let n = model.len();
        let speed_limit = diagnostics::speed_limit(&model, &bcs, &vel);
        let (terms, track) = terms::build_terms(scene, &model)?;
        let (stable, stable_node) = diagnostics::checked_stable_dt(&model)?;
        let (stable, stable_node) =
            timestep::with_node_stiffness(&model, &terms, stable, stable_node);
        let run = &scene.run;
        let dt = timestep::initial_dt(run, stable, stable_node)?;
        let pair_terms = terms.iter().any(|t| t.pair_list().is_some());
        let adaptive = run.adaptive_dt && run.dt_ns.is_none() && pair_terms;
        let steps = TimeStep {
            adaptive,
            safety: run.safety_factor,
            bond_k: if adaptive {
                timestep::node_stiffness(&model, &terms)
            } else {
                Vec::new()
            },
            length_scale: terms
                .iter()
                .map(|t| t.length_scale())
                .fold(f64::INFINITY, f64::min),
            stable_dt: stable,
            stable_dt_pairs: None,
        };
        let limit = match run.dt_ns {
            Some(_) => StepLimit::Given,
            None => StepLimit::Bonds,
        };
        let state = RunState {
            state: State::initial(model.nodes.position.clone(), vel),
            clock: Clock::start(dt, limit),
            reactions: vec![Vec3::zeros(); bcs.constraints.len()],
            indenter_forces: vec![Vec::new(); bcs.indenters.len()],
            pairs: PairLists::for_terms(&terms, n),
            energy: state::NodeEnergies::for_terms(&terms, n),
            ledger0: 0.0,
            bonds: crate::physics::forces::bond_states(&model, track),
        };
        let mut sim = Simulation {
            inv_mass_density: model.nodes.density.iter().map(|r| 1.0 / r).collect(),
            model,
            bcs,
            terms,
            run: state,
            steps,
            rule: run.break_rule,
            speed_limit,
        };
        sim.set_up();
        Ok(sim)
    }

    /// The set-up evaluation, with energies: the ledger's origin (the same
    /// bits on resume, which repeats it); then the time step of the
    /// initial pairs ([`Simulation::settle_initial_dt`]).
    fn set_up(&mut self) {
        self.evaluate_forces(false, true);
        self.run.state.power = self.external_power();
        self.run.ledger0 = self.energies().residual;
        self.settle_initial_dt();
    }

    /// One velocity-Verlet step (as LAMMPS fix nve, with a = f/ρ):
    /// v += ½Δt a; x += Δt v; forces; constraints; v += ½Δt a.
    /// Returns the energies when `want_energy`.
    pub fn step(&mut self, want_energy: bool) -> Result<Option<Energies>> {
        let dt = self.dt();
        let (st, inv) = (&mut self.run.state, &self.inv_mass_density);
        let v2max = if self.steps.adaptive {
            integrator::kick_and_drift::<true>(st, inv, dt)
        } else {
            integrator::kick_and_drift::<false>(st, inv, dt)
        };
        self.evaluate_forces(true, want_energy);
        integrator::kick(&mut self.run.state, &self.inv_mass_density, dt);
        // Prescribed velocities stay exact (their forces are zero anyway).
        self.bcs.impose_velocities(&mut self.run.state.vel);
        self.book_external_work(dt);
        self.run.state.step += 1;
        self.follow_pairs(dt * v2max.sqrt());
        if want_energy || self.run.state.step.is_multiple_of(CHECK_EVERY) {
            self.check_stability()?;
        }
        Ok(want_energy.then(|| self.energies()))
    }

    /// The model (fixed during the run; which bonds are broken is
    /// [`Simulation::bonds`]').
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// The bonds' run state: which entries are broken, the last bond
    /// evaluation's break logs, the separation histories.
    pub fn bonds(&self) -> &BondStates {
        &self.run.bonds
    }

    /// The bonds' run state, to change by hand (tests: breaking a bond
    /// without a run); the next evaluation reads it.
    pub fn bonds_mut(&mut self) -> &mut BondStates {
        &mut self.run.bonds
    }

    /// Number of broken bonds (each counted once).
    pub fn broken_count(&self) -> usize {
        self.run.bonds.broken_count()
    }

    /// Whether nodes i and j are joined by an intact bond
    /// ([`Model::intact_bond`] of the run's bonds).
    pub fn intact_bond(&self, i: usize, j: usize) -> bool {
        self.model.intact_bond(&self.run.bonds, i, j)
    }

    /// Damage of every node ([`Model::damage`] of the run's bonds).
    pub fn damage(&self) -> Vec<f64> {
        self.model.damage(&self.run.bonds)
    }

    /// The dynamic state.
    pub fn state(&self) -> &State {
        &self.run.state
    }

    /// The boundary conditions.
    pub fn bcs(&self) -> &Boundaries {
        &self.bcs
    }

    /// Sets the prescribed velocity (nm/ns) of constraint `k` from the
    /// next step on; refuses a constraint that does not exist or a
    /// velocity that is not finite.
    pub fn set_constraint_velocity(&mut self, k: usize, velocity: Vec3) -> Result<()> {
        let n = self.bcs.constraints.len();
        let Some(c) = self.bcs.constraints.get_mut(k) else {
            return Err(Error::invalid(
                "constraint",
                k,
                format!("the simulation has {n} constraints"),
            ));
        };
        if !velocity.iter().all(|v| v.is_finite()) {
            return Err(Error::invalid(
                "constraint velocity",
                format!("{:?}", velocity.as_slice()),
                "a prescribed velocity must be finite",
            ));
        }
        c.velocity = velocity;
        Ok(())
    }

    /// The force terms, in evaluation order.
    pub fn terms(&self) -> &[Box<dyn ForceTerm>] {
        &self.terms
    }

    /// Replaces the force terms (their energies zero until the next
    /// evaluation with energies); the pair list follows them at the next
    /// evaluation.
    pub fn set_terms(&mut self, terms: Vec<Box<dyn ForceTerm>>) {
        self.run.energy = state::NodeEnergies::for_terms(&terms, self.model.len());
        self.terms = terms;
    }

    /// Appends a force term, evaluated after the others (every term's
    /// energies zero until the next evaluation with energies).
    pub fn push_term(&mut self, term: Box<dyn ForceTerm>) {
        self.terms.push(term);
        self.run.energy = state::NodeEnergies::for_terms(&self.terms, self.model.len());
    }

    /// The α rule's per-node critical stretch of the last evaluation
    /// ([`crate::model::StretchLimits`]); empty without the rule.
    pub fn stretch_limits(&self) -> &[f64] {
        self.strain_term()
            .map_or(&[], |k| self.terms[k].node_state())
    }

    /// The strain term's energy of every node in the last evaluation
    /// with energies on, aJ (zeros without a strain term,
    /// [`Simulation::strain_term`]).
    pub fn strain_node_energy(&self) -> &[f64] {
        &self.run.energy.strain
    }

    /// Each term's energy in the last evaluation with energies on, the
    /// sum over its nodes in node order, aJ, in term order.
    pub fn term_energies(&self) -> &[f64] {
        &self.run.energy.totals
    }

    /// The bond-breaking rule.
    pub fn rule(&self) -> BreakRule {
        self.rule
    }

    /// The current positions, nm, to change in place (their number is the
    /// model's node count, and stays so). After changing positions by
    /// hand, [`Simulation::recompute_forces`] makes the forces theirs.
    pub fn positions_mut(&mut self) -> &mut [Vec3] {
        &mut self.run.state.pos
    }

    /// The velocities, nm/ns, to change in place.
    pub fn velocities_mut(&mut self) -> &mut [Vec3] {
        &mut self.run.state.vel
    }

    /// The force densities of the last evaluation, nN/nm³, to change in
    /// place (the next half kick uses them).
    pub fn forces_mut(&mut self) -> &mut [Vec3] {
        &mut self.run.state.force
    }

    /// Sets the external work (aJ) and the external power of the last step
    /// (aJ/ns), the two counters the trapezoidal work rule carries.
    pub fn set_external_work(&mut self, work: f64, power: f64) {
        self.run.state.external_work = work;
        self.run.state.power = power;
    }

    /// The model and the state, read-only, beside the force terms, mutable:
    /// to evaluate terms by hand (tests, benchmarks).
    pub fn terms_mut_with_state(&mut self) -> (&Model, &State, &mut [Box<dyn ForceTerm>]) {
        (&self.model, &self.run.state, &mut self.terms)
    }

    /// The whole state, for the checkpoint reader (which keeps every
    /// vector at the model's node count).
    pub(crate) fn state_mut(&mut self) -> &mut State {
        &mut self.run.state
    }

    /// Reaction forces of the last evaluation, nN, per constraint.
    pub fn reactions(&self) -> &[Vec3] {
        &self.run.reactions
    }
}
