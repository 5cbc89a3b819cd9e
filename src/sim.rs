//! The step pipeline, top to bottom: half kick and drift (velocity Verlet),
//! force terms, body forces, reactions and constraints, half kick,
//! instability check. See [`Simulation::step`].

use crate::bc::{initial_velocity, Boundaries};
use crate::conditions;
use crate::error::{Error, Result};
use crate::forces::{EnergySlot, EvalCtx, ForceTerm, CHUNK};
use crate::geometry::Vec3;
use crate::model::Model;
use crate::neighbors::{ListSpec, VerletList};
use crate::scene::{BreakRule, Scene};
use rayon::prelude::*;

mod terms;
#[cfg(test)]
mod view_positions_tests;

/// The dynamic state.
#[derive(Clone, Debug, PartialEq)]
pub struct State {
    /// Current positions, nm.
    pub pos: Vec<Vec3>,
    /// Velocities, nm/ns.
    pub vel: Vec<Vec3>,
    /// Force densities of the last evaluation (after constraints),
    /// fg/(nm²·ns²) = nN/nm³.
    pub force: Vec<Vec3>,
    /// Steps taken.
    pub step: u64,
    /// Work done on the model by constraints and body forces, aJ.
    pub external_work: f64,
    /// External power at the last step, aJ/ns (trapezoidal work).
    pub power: f64,
    /// Energy carried off by broken bonds so far, aJ (each bond's strain
    /// energy at the evaluation in which it broke).
    pub broken_energy: f64,
    /// Energy carried off by bonds that broke in the last evaluation under
    /// the LAMMPS rule: they still acted in it, so their energy leaves the
    /// strain sum, and enters `broken_energy`, with the next evaluation.
    pub pending_broken_energy: f64,
    /// Energy pair potentials gained when they switched on for pairs whose
    /// bond broke, aJ.
    pub switched_energy: f64,
    /// Energy the broken bonds would have carried off breaking exactly at
    /// their critical stretch, ½ c ν s0² L V_i V_j each, aJ.
    pub critical_energy: f64,
}

impl State {
    /// The state at step 0: at `pos` with velocities `vel`, no force yet,
    /// no work done, no bond broken.
    fn initial(pos: Vec<Vec3>, vel: Vec<Vec3>) -> State {
        State {
            force: vec![Vec3::zeros(); pos.len()],
            pos,
            vel,
            step: 0,
            external_work: 0.0,
            power: 0.0,
            broken_energy: 0.0,
            pending_broken_energy: 0.0,
            switched_energy: 0.0,
            critical_energy: 0.0,
        }
    }
}

/// Energies and counters at one step (a row of `energy.csv`).
#[derive(Clone, Debug, PartialEq)]
pub struct Energies {
    /// Step.
    pub step: u64,
    /// Time, ns.
    pub time: f64,
    /// Time step in force, ns.
    pub dt: f64,
    /// Kinetic energy Σ ½ ρ V |v|², aJ.
    pub kinetic: f64,
    /// Bond strain energy, aJ.
    pub strain: f64,
    /// Energies of the other force terms (name, aJ), in term order.
    pub terms: Vec<(&'static str, f64)>,
    /// kinetic + strain + other terms, aJ.
    pub total: f64,
    /// External work, aJ.
    pub external_work: f64,
    /// Energy carried off by broken bonds, aJ (cumulative).
    pub broken_energy: f64,
    /// Energy pair terms gained when they switched on, aJ (cumulative).
    pub switched_energy: f64,
    /// Energy the broken bonds would carry off breaking exactly at s0, aJ
    /// (cumulative); `broken_energy − critical_energy` is the energy the
    /// discrete breaks added, an error of first order in Δt.
    pub critical_energy: f64,
    /// The ledger's drift: H − H(step 0) with H = total − external_work +
    /// broken_energy − switched_energy, aJ; zero up to integration error.
    pub residual: f64,
    /// Broken bonds (each counted once).
    pub broken_bonds: usize,
    /// Largest node damage.
    pub damage_max: f64,
    /// Mean node damage.
    pub damage_mean: f64,
    /// Nodes with damage above zero.
    pub damaged_nodes: usize,
    /// Reaction force on each constraint (the force that holds it), nN.
    pub reactions: Vec<Vec3>,
}

impl Energies {
    /// The first value of the row that is not finite, as (its
    /// `energy.csv` column, the value): such a row is never written.
    pub fn non_finite(&self) -> Option<(String, f64)> {
        let mut cols: Vec<(String, f64)> = vec![
            ("time".into(), self.time),
            ("kinetic".into(), self.kinetic),
            ("strain".into(), self.strain),
        ];
        cols.extend(self.terms.iter().map(|(n, v)| (n.to_string(), *v)));
        cols.extend([
            ("total".into(), self.total),
            ("external_work".into(), self.external_work),
            ("broken_energy".into(), self.broken_energy),
            ("critical_energy".into(), self.critical_energy),
            ("switched_energy".into(), self.switched_energy),
            ("residual".into(), self.residual),
            ("dt".into(), self.dt),
            ("damage_max".into(), self.damage_max),
            ("damage_mean".into(), self.damage_mean),
        ]);
        for (k, f) in self.reactions.iter().enumerate() {
            for (ax, v) in ["x", "y", "z"].iter().zip(f.iter()) {
                cols.push((format!("reaction {k} f{ax}"), *v));
            }
        }
        cols.into_iter().find(|(_, v)| !v.is_finite())
    }

    /// The most kinetic energy the row can hold if its ledger holds, aJ:
    /// |H(0)| + |external_work| + |switched_energy| + Σ |pair term
    /// energies|. With H = total − external_work + broken_energy −
    /// switched_energy = H(0) (a residual of zero), kinetic = H(0) +
    /// external_work + switched_energy − strain − Σ pair terms −
    /// broken_energy, and strain ≥ 0, broken_energy ≥ 0. H(0) = H −
    /// residual is read off the row itself (it needs no state, and is the
    /// same after a resume).
    pub fn energy_budget(&self) -> f64 {
        let h0 = self.total - self.external_work + self.broken_energy
            - self.switched_energy
            - self.residual;
        let pairs: f64 = self.terms.iter().map(|t| t.1.abs()).sum();
        h0.abs() + self.external_work.abs() + self.switched_energy.abs() + pairs
    }

    /// Why the row shows a run that blew up, or `None`: its kinetic energy
    /// is above [`BLOW_UP_KINETIC`] × [`Energies::energy_budget`] (energy
    /// from nowhere), or its |residual| is above [`BLOW_UP_RESIDUAL`] × the
    /// largest energy in play (the budget, `max_kinetic` — the largest
    /// kinetic energy of the run's rows so far, aJ —, this row's kinetic
    /// and strain energies). `perinet run` stops such a run as unstable
    /// (see [`BLOW_UP_RESIDUAL`] for the bounds' justification).
    pub fn blow_up(&self, max_kinetic: f64) -> Option<String> {
        let budget = self.energy_budget();
        if self.kinetic > BLOW_UP_KINETIC * budget {
            return Some(format!(
                "the kinetic energy {:.3e} aJ is {:.3e} times the {:.3e} aJ a run whose energy ledger holds can have (initial energy, external work, pair terms; above {BLOW_UP_KINETIC:e} times is energy from nowhere); ledger residual {:.3e} aJ",
                self.kinetic,
                self.kinetic / budget,
                budget,
                self.residual
            ));
        }
        let scale = budget.max(max_kinetic).max(self.kinetic).max(self.strain);
        if self.residual.abs() > BLOW_UP_RESIDUAL * scale {
            return Some(format!(
                "the energy ledger residual {:.3e} aJ is {:.3e} times the largest energy in play, {:.3e} aJ (kinetic energy so far, strain, pair terms, external and initial energy; the bound is {BLOW_UP_RESIDUAL:e} times)",
                self.residual,
                self.residual.abs() / scale,
                scale
            ));
        }
        None
    }
}

/// The ledger's blow-up bound on the residual: a row whose |residual| is
/// above this many times the largest energy in play stops the run as
/// unstable ([`Energies::blow_up`]). A run the ledger trusts keeps
/// |residual| within [`crate::run::LEDGER_WARN`] (1 %) of its largest
/// kinetic energy, 10⁶ times below this bound. Measured (residual over
/// the energy in play, the largest of a run's rows): the shipped scenes
/// (400 steps, a row every 10) at most 0.011; the 6³ block of issue 26's
/// probe 0.02 at its own step and 0.19 at 2 × its stable step (forced);
/// the probe's fiber scene at 0.1 and 1 ns (40 and 400 × its stable step)
/// 1.3e6 and 1.3e10, caught. The crossing fibers of
/// tests/energy_ledger.rs, forced to 2–10 × their stable step so that
/// only the ledger fails them, reach 5.5–2.4e3 and run to their end.
pub const BLOW_UP_RESIDUAL: f64 = 1e4;

/// The ledger's blow-up bound on the kinetic energy: a row whose kinetic
/// energy is above this many times [`Energies::energy_budget`] (the most
/// a run whose ledger holds can have: ratio ≤ 1) stops the run as
/// unstable: kinetic energy grown by orders of magnitude with no external
/// work or potential energy to account for it. Measured: the shipped
/// scenes and the probe's block at 0.9–2 × its stable step at most 1; the
/// probe's block at 3 and 4.2 × its stable step (forced: every bond but a
/// few broken in the first 10 steps) 6.6e8 and 1.1e9, caught at its
/// first row; the crossing fibers of tests/energy_ledger.rs at 2–10 ×
/// their stable step 190–3.2e3, run to their end (their ledger fails).
pub const BLOW_UP_KINETIC: f64 = 1e4;

/// A running simulation.
pub struct Simulation {
    /// The model (bonds carry their broken flags); read through
    /// [`Simulation::model`].
    model: Model,
    /// The state; read through [`Simulation::state`], its vectors changed
    /// in place through [`Simulation::positions_mut`] and its siblings, so
    /// that they keep the model's node count (the bond loop relies on it).
    state: State,
    /// Boundary conditions.
    pub bcs: Boundaries,
    /// Force terms, evaluated in order.
    pub terms: Vec<Box<dyn ForceTerm>>,
    /// Time step, ns.
    pub dt: f64,
    /// Stable time step of the model, ns.
    pub stable_dt: f64,
    /// The stable step with the pair terms' stiffness at step 0 (the
    /// adaptive step's bound before its safety factor), ns; `None` without
    /// pair lists. A fixed step above it is warned of by `perinet run`.
    pub stable_dt_pairs: Option<f64>,
    /// What set the time step at its last update.
    pub dt_limit: StepLimit,
    /// Whether the time step follows the pairs (`run.adaptive_dt`).
    pub adaptive: bool,
    safety: f64,
    bond_k: Vec<f64>,
    /// The pair terms' neighbour list.
    pairs: PairLists,
    length_scale: f64,
    builds_seen: u64,
    /// Time and step at which the time step last changed (time =
    /// t_anchor + (step − step_anchor) dt; a fixed step keeps (0, 0), so
    /// its time is step × dt).
    t_anchor: f64,
    step_anchor: u64,
    /// Times the adaptive time step changed.
    pub dt_updates: u64,
    /// The time step at step 0, ns.
    pub dt0: f64,
    /// Smallest and largest time step of the run so far, ns.
    pub dt_range: (f64, f64),
    /// Bond-breaking rule.
    pub rule: BreakRule,
    /// Per-node energy of the last energy evaluation (aJ), per term.
    pub node_energy: Vec<Vec<f64>>,
    reactions: Vec<Vec3>,
    speed_limit: f64,
    inv_mass_density: Vec<f64>,
    /// The ledger H at step 0, aJ.
    ledger0: f64,
    /// Per indenter, the force density on each of its nodes in the last
    /// evaluation (nN/nm³), for the external power.
    indenter_forces: Vec<Vec<Vec3>>,
}

/// The adaptive time step lets the fastest node cover at most
/// `safety_factor × MOVE_FRACTION` of the shortest pair length scale
/// (contact distance, σ) per step: 0.1 of it at the default safety factor
/// 0.7, and half that when the safety factor halves, so that halving the
/// safety factor halves every limit of the step.
pub const MOVE_FRACTION: f64 = 1.0 / 7.0;

/// What set the time step at its last update.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum StepLimit {
    /// `run.dt_ns`.
    Given,
    /// The bonds' stiffness (Silling & Askari).
    Bonds,
    /// Bonds plus the stiffness of the listed pairs.
    Pairs,
    /// The displacement limit ([`MOVE_FRACTION`]).
    Displacement,
}

/// The error for a node whose bonds have no usable stiffness (not finite,
/// or a stable time step of 0): it names the input of the node's body
/// farthest from an ordinary value (log scale, against 1 nm, 1 GPa,
/// 1000 kg/m³ and a horizon factor of 3), which is the one that overflowed,
/// and lists the others.
fn stiffness_error(scene: &Scene, model: &Model, node: usize, what: &str) -> Error {
    let g = model.nodes.group[node] as usize;
    let (nf, nc, nb) = (scene.families.len(), scene.cnts.len(), scene.blocks.len());
    let m = model.nodes.material[node] as usize;
    let mut cands: Vec<(String, f64, f64)> = Vec::new();
    let (body, name) = if g < nf {
        let f = &scene.families[g];
        cands.push((format!("families[{g}].spacing_nm"), f.spacing_nm, 1.0));
        cands.push((format!("families[{g}].diameter_nm"), f.diameter_nm, 1.0));
        ("family", f.name.as_str())
    } else if g < nf + nc {
        let k = g - nf;
        let c = &scene.cnts[k];
        cands.push((format!("cnts[{k}].ring_spacing_nm"), c.ring_spacing_nm, 1.0));
        cands.push((format!("cnts[{k}].diameter_nm"), c.diameter_nm, 1.0));
        cands.push((
            format!("cnts[{k}].wall_thickness_nm"),
            c.wall_thickness_nm,
            1.0,
        ));
        ("CNT", c.name.as_str())
    } else if g < nf + nc + nb {
        let k = g - nf - nc;
        let b = &scene.blocks[k];
        cands.push((format!("blocks[{k}].spacing_nm"), b.spacing_nm, 1.0));
        ("block", b.name.as_str())
    } else {
        let k = g - nf - nc - nb;
        let d = &scene.lammps_data[k];
        cands.push((format!("lammps_data[{k}].spacing_nm"), d.spacing_nm, 1.0));
        ("lammps_data", d.name.as_str())
    };
    if let Some(mat) = scene.materials.get(m) {
        cands.push((
            format!("materials[{m}].youngs_modulus_gpa"),
            mat.youngs_modulus_gpa,
            1.0,
        ));
        cands.push((
            format!("materials[{m}].density_kg_per_m3"),
            mat.density_kg_per_m3,
            1000.0,
        ));
    }
    cands.push((
        "bonds.horizon_factor".into(),
        scene.bonds.horizon_factor,
        3.0,
    ));
    let far = |v: f64, r: f64| (v.abs() / r).log10().abs();
    let (field, value, _) = cands
        .iter()
        .max_by(|a, b| far(a.1, a.2).total_cmp(&far(b.1, b.2)))
        .cloned()
        .unwrap_or_default();
    let inputs: Vec<String> = cands
        .iter()
        .map(|(f, v, _)| format!("{f} = {v:?}"))
        .collect();
    Error::invalid(
        field,
        format!("{value:?}"),
        format!(
            "the bond stiffness of node {} ({body} `{name}`) {what}: an input of the body is out of the range floats can carry ({})",
            node + 1,
            inputs.join(", ")
        ),
    )
}

/// The neighbour list of a simulation's pair terms: one list, covering
/// the largest cutoff and skin any pair term asks for
/// ([`ForceTerm::pair_list`]), shared by every pair term (contact and van
/// der Waals filter its pairs by their own cutoffs, so their forces are
/// those of separate lists), and updated once per force evaluation, before
/// the terms run. Follows the terms: if they are replaced by hand, the
/// next evaluation makes the list theirs.
#[derive(Clone, Debug, Default)]
struct PairLists {
    list: Option<VerletList>,
}

impl PairLists {
    /// The list the terms need, if any.
    fn spec(terms: &[Box<dyn ForceTerm>]) -> Option<ListSpec> {
        terms
            .iter()
            .filter_map(|t| t.pair_list())
            .reduce(ListSpec::cover)
    }

    fn for_terms(terms: &[Box<dyn ForceTerm>]) -> PairLists {
        PairLists {
            list: PairLists::spec(terms).map(VerletList::of),
        }
    }

    /// Makes the list the one `terms` need (a fresh one if they changed)
    /// and brings it up to date for `pos`.
    fn update(&mut self, terms: &[Box<dyn ForceTerm>], pos: &[Vec3]) {
        let spec = PairLists::spec(terms);
        let have = self.list.as_ref().map(|l| ListSpec {
            cutoff: l.cutoff,
            skin: l.skin,
        });
        if spec != have {
            *self = PairLists::for_terms(terms);
        }
        if let Some(l) = &mut self.list {
            l.update(pos);
        }
    }

    /// The list of `term`, if it is a pair term.
    fn of(&self, term: &dyn ForceTerm) -> Option<&VerletList> {
        term.pair_list().and(self.list.as_ref())
    }

    fn builds(&self) -> u64 {
        self.list.as_ref().map_or(0, |l| l.builds)
    }
}

/// The time step at step 0: `run.dt_ns` (refused above the stable step
/// unless `run.force_dt`), else the safety factor times the stable step
/// (refused when the model has no bonds); positive and finite.
fn initial_dt(run: &crate::scene::RunSpec, stable: f64, stable_node: Option<usize>) -> Result<f64> {
    let dt = match run.dt_ns {
        Some(dt) => {
            if dt > stable && !run.force_dt {
                return Err(Error::invalid(
                    "run.dt_ns",
                    dt,
                    format!("exceeds the stable time step {stable:.6e} ns (set run.force_dt = true to run anyway)"),
                ));
            }
            dt
        }
        None => {
            if !stable.is_finite() {
                return Err(Error::invalid(
                    "run.dt_ns",
                    "(missing)",
                    "the model has no bonds, so no stable time step exists: give run.dt_ns",
                ));
            }
            run.safety_factor * stable
        }
    };
    // A zero step (from a zero-length bond, say) would never reach a
    // run's duration.
    if !(dt > 0.0 && dt.is_finite()) {
        return Err(Error::invalid(
            "run.dt_ns",
            dt,
            format!(
                "the time step must be positive and finite; the stable time step is {stable:e} ns (set by node {})",
                stable_node.map_or("none".into(), |n| n.to_string())
            ),
        ));
    }
    Ok(dt)
}

/// The model's stable time step and the node that sets it. A bond whose
/// stiffness overflows (or is 0 × ∞), or that gives a stable step of 0, is
/// refused naming the input that caused it, not run.dt_ns.
fn checked_stable_dt(scene: &Scene, model: &Model) -> Result<(f64, Option<usize>)> {
    if let Some(i) = (0..model.len()).find(|&i| !model.bond_stiffness(i).is_finite()) {
        return Err(stiffness_error(scene, model, i, "is not finite"));
    }
    let (stable, stable_node) = model.stable_dt();
    if let (Some(i), false) = (stable_node, stable > 0.0) {
        return Err(stiffness_error(
            scene,
            model,
            i,
            "gives a stable time step of 0 ns",
        ));
    }
    Ok((stable, stable_node))
}

/// The speed above which a node counts as running away: 100 × (the
/// fastest material wave speed sqrt(E/ρ) + the fastest boundary speed +
/// the fastest initial speed), nm/ns.
fn speed_limit(model: &Model, bcs: &Boundaries, vel: &[Vec3]) -> f64 {
    let wave = model
        .materials
        .iter()
        .map(|m| (m.youngs_modulus_gpa / m.density_fg_per_nm3).sqrt())
        .fold(0.0, f64::max);
    let v0max = vel.iter().map(|v| v.norm()).fold(0.0, f64::max);
    100.0 * (wave + bcs.max_speed() + v0max)
}

/// Steps between two scans for non-finite or runaway velocities.
pub const CHECK_EVERY: u64 = 10;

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
    pub fn new(scene: &Scene, mut model: Model) -> Result<Simulation> {
        let bcs = conditions::boundaries(scene, &model)?;
        let ramp = scene
            .initial_velocity
            .as_ref()
            .map(conditions::velocity_ramp);
        let mut vel = initial_velocity(ramp.as_ref(), &model.nodes.position);
        bcs.impose_velocities(&mut vel);
        let n = model.len();
        let speed_limit = speed_limit(&model, &bcs, &vel);
        let terms = terms::build_terms(scene, &mut model)?;
        let (stable, stable_node) = checked_stable_dt(scene, &model)?;
        let run = &scene.run;
        let dt = initial_dt(run, stable, stable_node)?;
        let adaptive = run.adaptive_dt && run.dt_ns.is_none() && terms.len() > 1;
        let bond_k: Vec<f64> = if adaptive {
            (0..n).map(|i| model.bond_stiffness(i)).collect()
        } else {
            Vec::new()
        };
        let pairs = PairLists::for_terms(&terms);
        let length_scale = terms
            .iter()
            .map(|t| t.length_scale())
            .fold(f64::INFINITY, f64::min);
        let indenter_forces = vec![Vec::new(); bcs.indenters.len()];
        let mut sim = Simulation {
            state: State::initial(model.nodes.position.clone(), vel),
            node_energy: vec![vec![0.0; n]; terms.len()],
            pairs,
            terms,
            reactions: vec![Vec3::zeros(); bcs.constraints.len()],
            speed_limit,
            bcs,
            dt,
            stable_dt: stable,
            stable_dt_pairs: None,
            dt_limit: if run.dt_ns.is_some() {
                StepLimit::Given
            } else {
                StepLimit::Bonds
            },
            adaptive,
            safety: run.safety_factor,
            bond_k,
            length_scale,
            builds_seen: 0,
            t_anchor: 0.0,
            step_anchor: 0,
            dt_updates: 0,
            dt0: dt,
            dt_range: (dt, dt),
            rule: run.break_rule,
            inv_mass_density: model.nodes.density.iter().map(|r| 1.0 / r).collect(),
            ledger0: 0.0,
            indenter_forces,
            model,
        };
        sim.set_up();
        Ok(sim)
    }

    /// The set-up evaluation, with energies: the ledger's origin (the same
    /// bits on resume, which repeats it); then, with an adaptive step, the
    /// step of the initial pairs, which becomes the step at step 0.
    fn set_up(&mut self) {
        self.evaluate_forces(false, true);
        self.state.power = self.external_power();
        self.ledger0 = self.energies().residual;
        self.stable_dt_pairs = self.stable_dt_with_pairs();
        if self.adaptive {
            self.builds_seen = self.total_builds();
            self.update_dt();
            self.dt_range = (self.dt, self.dt);
            self.dt_updates = 0;
            self.dt0 = self.dt;
        }
    }

    /// The model (bonds carry their broken flags).
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// The dynamic state.
    pub fn state(&self) -> &State {
        &self.state
    }

    /// The current positions, nm, to change in place (their number is the
    /// model's node count, and stays so). After changing positions by
    /// hand, [`Simulation::recompute_forces`] makes the forces theirs.
    pub fn positions_mut(&mut self) -> &mut [Vec3] {
        &mut self.state.pos
    }

    /// The velocities, nm/ns, to change in place.
    pub fn velocities_mut(&mut self) -> &mut [Vec3] {
        &mut self.state.vel
    }

    /// The force densities of the last evaluation, nN/nm³, to change in
    /// place (the next half kick uses them).
    pub fn forces_mut(&mut self) -> &mut [Vec3] {
        &mut self.state.force
    }

    /// Sets the external work (aJ) and the external power of the last step
    /// (aJ/ns), the two counters the trapezoidal work rule carries.
    pub fn set_external_work(&mut self, work: f64, power: f64) {
        self.state.external_work = work;
        self.state.power = power;
    }

    /// The model and the state, read-only, beside the force terms, mutable:
    /// to evaluate terms by hand (tests, benchmarks).
    pub fn terms_mut_with_state(&mut self) -> (&Model, &State, &mut [Box<dyn ForceTerm>]) {
        (&self.model, &self.state, &mut self.terms)
    }

    /// The whole state, for the checkpoint reader (which keeps every
    /// vector at the model's node count).
    pub(crate) fn state_mut(&mut self) -> &mut State {
        &mut self.state
    }

    /// Simulated time, ns.
    pub fn time(&self) -> f64 {
        self.t_anchor + (self.state.step - self.step_anchor) as f64 * self.dt
    }

    /// The anchor of the time axis: (time, step) of the last change of the
    /// time step (checkpoints).
    pub fn time_anchor(&self) -> (f64, u64) {
        (self.t_anchor, self.step_anchor)
    }

    /// Restores the time step and its anchor (checkpoints).
    pub fn set_time_step(&mut self, dt: f64, t_anchor: f64, step_anchor: u64) {
        self.dt = dt;
        self.t_anchor = t_anchor;
        self.step_anchor = step_anchor;
        self.builds_seen = self.total_builds();
    }

    fn total_builds(&self) -> u64 {
        self.pairs.builds()
    }

    /// Neighbour-list builds of each term's list so far, in term order (0
    /// for a term without a list; terms sharing a list report its builds
    /// each).
    pub fn list_builds_per_term(&self) -> Vec<u64> {
        self.terms
            .iter()
            .map(|t| self.pairs.of(t.as_ref()).map_or(0, |l| l.builds))
            .collect()
    }

    /// The neighbour lists, in the order the checkpoint stores them.
    pub fn pair_lists(&self) -> &[VerletList] {
        self.pairs.list.as_slice()
    }

    /// Restores the neighbour lists as built at `at` with their build counts
    /// (checkpoints), one (positions, builds) per [`Simulation::pair_lists`].
    pub(crate) fn restore_pair_lists(&mut self, lists: Vec<(Vec<Vec3>, u64)>) {
        for (l, (at, builds)) in self.pairs.list.iter_mut().zip(lists) {
            l.restore(at, builds);
        }
    }

    /// The adaptive time step at the current state: safety × min_i
    /// sqrt(2ρ_i / K_i) with K_i the bonds' stiffness plus that of every
    /// listed pair that can reach its stiff range before the next rebuild
    /// (Silling & Askari 2005, eq. 6.4, with the pairs added), and at most
    /// [`MOVE_FRACTION`] × the shortest pair length scale / the largest
    /// node speed. Called at every rebuild of the pair lists, so the step
    /// changes only there (deterministically: the same state gives the same
    /// step on any number of threads and after a resume).
    pub fn update_dt(&mut self) {
        let k = self.pair_stiffness(self.bond_k.clone());
        let mut best = (f64::INFINITY, StepLimit::Bonds);
        for (i, &ki) in k.iter().enumerate() {
            if ki > 0.0 {
                let dt = self.safety * (2.0 * self.model.nodes.density[i] / ki).sqrt();
                if dt < best.0 {
                    let why = if ki > self.bond_k[i] {
                        StepLimit::Pairs
                    } else {
                        StepLimit::Bonds
                    };
                    best = (dt, why);
                }
            }
        }
        let vmax = self.state.vel.iter().map(|v| v.norm()).fold(0.0, f64::max);
        if vmax > 0.0 && self.length_scale.is_finite() {
            let dm = self.safety * MOVE_FRACTION * self.length_scale / vmax;
            if dm < best.0 {
                best = (dm, StepLimit::Displacement);
            }
        }
        let (dt, why) = best;
        if !(dt.is_finite() && dt > 0.0) {
            return;
        }
        self.dt_limit = why;
        if dt != self.dt {
            self.t_anchor = self.time();
            self.step_anchor = self.state.step;
            self.dt = dt;
            self.dt_updates += 1;
            self.dt_range = (self.dt_range.0.min(dt), self.dt_range.1.max(dt));
        }
    }

    /// Per node, `k` (the bonds' stiffness, nN/nm per nm³) plus that of
    /// every listed pair that can reach its stiff range before the next
    /// rebuild ([`ForceTerm::add_pair_stiffness`]).
    fn pair_stiffness(&self, mut k: Vec<f64>) -> Vec<f64> {
        for t in &self.terms {
            if let Some(l) = self.pairs.of(t.as_ref()) {
                t.add_pair_stiffness(&self.model, &self.state.pos, l, &mut k);
            }
        }
        k
    }

    /// The stable step with the pair terms at the current state, ns:
    /// min_i sqrt(2ρ_i / K_i) over the nodes, K_i the bonds' and the
    /// listed pairs' stiffness (Silling & Askari 2005, eq. 6.4, with the
    /// pairs added, as [`Simulation::update_dt`] uses it, before its
    /// safety factor); `None` without pair lists.
    fn stable_dt_with_pairs(&self) -> Option<f64> {
        if self
            .terms
            .iter()
            .all(|t| self.pairs.of(t.as_ref()).is_none())
        {
            return None;
        }
        let bonds = (0..self.model.len())
            .map(|i| self.model.bond_stiffness(i))
            .collect();
        let k = self.pair_stiffness(bonds);
        let dt = k
            .iter()
            .zip(&self.model.nodes.density)
            .filter(|(&ki, _)| ki > 0.0)
            .map(|(&ki, &rho)| (2.0 * rho / ki).sqrt())
            .fold(f64::INFINITY, f64::min);
        dt.is_finite().then_some(dt)
    }

    fn evaluate_forces(&mut self, allow_breaking: bool, want_energy: bool) {
        self.pairs.update(&self.terms, &self.state.pos);
        self.state
            .force
            .par_chunks_mut(CHUNK)
            .for_each(|c| c.iter_mut().for_each(|f| *f = Vec3::zeros()));
        let mut carried = 0.0;
        let mut switched = 0.0;
        let mut on_forces: Vec<(u32, Vec3)> = Vec::new();
        for (t, e) in self.terms.iter_mut().zip(self.node_energy.iter_mut()) {
            let ctx = EvalCtx {
                allow_breaking,
                rule: self.rule,
                want_energy,
                pairs: self.pairs.of(t.as_ref()),
            };
            if want_energy {
                e.iter_mut().for_each(|x| *x = 0.0);
            }
            let jump = t.add_forces(&self.model, &self.state.pos, &mut self.state.force, e, &ctx);
            if allow_breaking {
                on_forces.extend_from_slice(t.switched_forces());
            }
            match t.slot() {
                // The bond term's jumps are bonds breaking.
                EnergySlot::Strain => carried -= jump,
                EnergySlot::Pair => switched += jump,
            }
        }
        for bf in &self.bcs.body_forces {
            for &i in &bf.nodes {
                self.state.force[i as usize] += bf.density;
            }
        }
        // Indenters at the time of these positions: the step's end in a
        // step (the one that breaks bonds), else the current time.
        if !self.bcs.indenters.is_empty() {
            let steps = self.state.step + u64::from(allow_breaking) - self.step_anchor;
            let t = self.t_anchor + steps as f64 * self.dt;
            for (d, last) in self.bcs.indenters.iter().zip(&mut self.indenter_forces) {
                let vol = &self.model.nodes.volume;
                d.apply(t, &self.state.pos, vol, &mut self.state.force, last);
            }
        }
        // Reactions: the force that holds each constrained group,
        // R = −Σ V_i f_i (nN); then the constrained nodes' forces are zeroed
        // (LAMMPS fix setforce 0 0 0).
        let vol = &self.model.nodes.volume;
        for (c, r) in self.bcs.constraints.iter().zip(self.reactions.iter_mut()) {
            let mut sum = Vec3::zeros();
            for &i in &c.nodes {
                sum -= self.state.force[i as usize] * vol[i as usize];
                self.state.force[i as usize] = Vec3::zeros();
            }
            *r = sum;
        }
        if allow_breaking {
            self.book_breaks(carried, switched, &on_forces);
        }
    }

    /// Books the energy the bonds that broke in the last evaluation carried
    /// off, and the energy pair terms switched on. In velocity Verlet a
    /// bond that is gone from the kick closing a step carries off
    ///
    /// U_b + ½Δt Σ F_b,i·v_i + ⅛Δt² Σ V_i (|f_i + g_i|² − |f_i|²)/ρ_i,
    ///
    /// its energy at the break, the trapezoidal work of the half kick it no
    /// longer gives, and that half kick's own kinetic term (g_i its force
    /// density on node i, f_i the node's force density without it; free
    /// nodes only: a constrained node's share is in the external work).
    /// This is the kinetic energy the step gives with the bond minus the
    /// one it gives without, so the ledger is flat through a break
    /// (checked on two nodes in tests/energy_ledger.rs). Under the LAMMPS rule the bond acts in the
    /// evaluation in which it breaks and is gone from the next: the same
    /// energy, approximated with this step's velocities and forces, is
    /// booked one evaluation later (first order in Δt per break).
    ///
    /// A pair potential that switches on (`on_forces`: its pairs' forces,
    /// nN, [`ForceTerm::switched_forces`]) is the mirror image: it adds
    /// its energy at the switch and the half kick it now gives,
    /// ½Δt Σ F_i·v_i + ⅛Δt² Σ V_i (|f_i|² − |f_i − g_i|²)/ρ_i (f_i the
    /// node's force density with it), the kinetic energy the step gives
    /// with the pair's force minus the one it gives without.
    fn book_breaks(&mut self, carried: f64, switched: f64, on_forces: &[(u32, Vec3)]) {
        let mut critical = 0.0;
        let mut broke: Vec<(u32, Vec3)> = Vec::new();
        for f in &self.model.bonds {
            for e in f.take_breaks_copy() {
                critical += e.critical;
                broke.push((e.i, Vec3::new(e.force[0], e.force[1], e.force[2])));
            }
        }
        let (kick, terms) = self.kick_terms(&broke, false);
        let shadow = terms.iter().fold(0.0, |a, t| a + t);
        // The switched-on pairs' half kick (doc above): its shadow terms
        // summed onto its kick.
        let (on_kick, on_terms) = self.kick_terms(on_forces, true);
        let on_kick = on_terms.iter().fold(on_kick, |a, t| a + t);
        let st = &mut self.state;
        st.switched_energy += switched + on_kick;
        st.critical_energy += critical;
        match self.rule {
            BreakRule::Perinet | BreakRule::Bpm => st.broken_energy += carried + kick + shadow,
            BreakRule::Lammps => {
                st.broken_energy += st.pending_broken_energy;
                st.pending_broken_energy = carried - kick - shadow;
            }
        }
    }

    /// The half kick that forces `fs` (node, nN; several per node summed,
    /// in node order) add to the step's closing kick: ½Δt Σ F·v_i over
    /// `fs` in their order, and per unconstrained node i the shadow term
    /// ⅛Δt² V_i (|f_with|² − |f_without|²)/ρ_i, where the step's force
    /// density f_i holds the forces (`held`: f_with = f_i, f_without =
    /// f_i − g_i) or lacks them (f_with = f_i + g_i, f_without = f_i),
    /// g_i = Σ F / V_i ([`Simulation::book_breaks`]).
    fn kick_terms(&self, fs: &[(u32, Vec3)], held: bool) -> (f64, Vec<f64>) {
        let dt = self.dt;
        let mut kick = 0.0;
        let mut per: std::collections::BTreeMap<u32, Vec3> = std::collections::BTreeMap::new();
        for &(i, f) in fs {
            kick += 0.5 * dt * f.dot(&self.state.vel[i as usize]);
            *per.entry(i).or_insert_with(Vec3::zeros) += f;
        }
        let mut terms = Vec::new();
        for (&i, g) in &per {
            let i = i as usize;
            if self.bcs.constrained[i] != 0 {
                continue;
            }
            let vol = self.model.nodes.volume[i];
            let fi = self.state.force[i];
            let gi = g / vol;
            let (with, without) = if held { (fi, fi - gi) } else { (fi + gi, fi) };
            terms.push(
                0.125
                    * dt
                    * dt
                    * vol
                    * (with.norm_squared() - without.norm_squared())
                    * self.inv_mass_density[i],
            );
        }
        (kick, terms)
    }

    /// External power: reactions times prescribed velocities plus body
    /// forces and indenter forces times node velocities, aJ/ns (an
    /// indenter's work on the nodes is external: its potential and the work
    /// that moves it are outside the model).
    fn external_power(&self) -> f64 {
        let mut p = 0.0;
        for (c, r) in self.bcs.constraints.iter().zip(&self.reactions) {
            p += r.dot(&c.velocity);
        }
        for bf in &self.bcs.body_forces {
            for &i in &bf.nodes {
                p += self.model.nodes.volume[i as usize]
                    * bf.density.dot(&self.state.vel[i as usize]);
            }
        }
        for (d, last) in self.bcs.indenters.iter().zip(&self.indenter_forces) {
            for (&i, f) in d.nodes.iter().zip(last) {
                let i = i as usize;
                p += self.model.nodes.volume[i] * f.dot(&self.state.vel[i]);
            }
        }
        p
    }

    /// One velocity-Verlet step (as LAMMPS fix nve, with a = f/ρ):
    /// v += ½Δt a; x += Δt v; forces; constraints; v += ½Δt a.
    /// Returns the energies when `want_energy`.
    pub fn step(&mut self, want_energy: bool) -> Result<Option<Energies>> {
        let dt = self.dt;
        let half = 0.5 * dt;
        // Velocity Verlet (half kick, drift; forces; half kick), node by
        // node in parallel chunks: each node's update is its own, so the
        // bits do not depend on the threads.
        {
            let st = &mut self.state;
            let inv = &self.inv_mass_density;
            st.pos
                .par_chunks_mut(CHUNK)
                .zip(st.vel.par_chunks_mut(CHUNK))
                .zip(st.force.par_chunks(CHUNK).zip(inv.par_chunks(CHUNK)))
                .for_each(|((p, v), (f, m))| {
                    for k in 0..p.len() {
                        let a = f[k] * m[k];
                        v[k] += a * half;
                        p[k] += v[k] * dt;
                    }
                });
        }
        self.evaluate_forces(true, want_energy);
        {
            let st = &mut self.state;
            let inv = &self.inv_mass_density;
            st.vel
                .par_chunks_mut(CHUNK)
                .zip(st.force.par_chunks(CHUNK).zip(inv.par_chunks(CHUNK)))
                .for_each(|(v, (f, m))| {
                    for k in 0..v.len() {
                        let a = f[k] * m[k];
                        v[k] += a * half;
                    }
                });
        }
        // Prescribed velocities stay exact (their forces are zero anyway).
        self.bcs.impose_velocities(&mut self.state.vel);
        let p = self.external_power();
        self.state.external_work += 0.5 * dt * (self.state.power + p);
        self.state.power = p;
        self.state.step += 1;
        if self.adaptive {
            let builds = self.total_builds();
            if builds != self.builds_seen {
                self.builds_seen = builds;
                self.update_dt();
            }
        }
        if want_energy || self.state.step.is_multiple_of(CHECK_EVERY) {
            self.check_stability()?;
        }
        Ok(if want_energy {
            Some(self.energies())
        } else {
            None
        })
    }

    /// Scans velocities and positions for non-finite values and runaway
    /// speeds (above 100 × (wave speed + prescribed and initial speeds)).
    pub fn check_stability(&self) -> Result<()> {
        let mut worst = (0.0f64, 0usize);
        for (i, (v, x)) in self.state.vel.iter().zip(&self.state.pos).enumerate() {
            let s = v.norm();
            if !s.is_finite() || !x.iter().all(|c| c.is_finite()) {
                return Err(self.unstable(format!(
                    "non-finite velocity or position at node {} (reference position {:?})",
                    i + 1,
                    self.model.nodes.position[i].as_slice()
                )));
            }
            if s > worst.0 {
                worst = (s, i);
            }
        }
        if worst.0 > self.speed_limit {
            let i = worst.1;
            return Err(self.unstable(format!(
                "node {} (reference position {:?}) moves at {:.3e} nm/ns, above the blow-up limit {:.3e} nm/ns",
                i + 1,
                self.model.nodes.position[i].as_slice(),
                worst.0,
                self.speed_limit
            )));
        }
        Ok(())
    }

    /// An [`Error::Unstable`] at the current step, with `detail`.
    pub fn unstable(&self, detail: String) -> Error {
        Error::Unstable {
            step: self.state.step,
            time_ns: self.time(),
            detail,
            dt_ns: self.dt,
            stable_dt_ns: self.stable_dt,
        }
    }

    /// Energies of the current state. Term energies are those of the last
    /// force evaluation made with energies on (the set-up evaluation is
    /// one; after steps without energies call
    /// [`Simulation::refresh_energies`] first).
    pub fn energies(&self) -> Energies {
        let m = &self.model;
        let st = &self.state;
        let kinetic: f64 = (0..m.len())
            .map(|i| 0.5 * m.nodes.density[i] * m.nodes.volume[i] * st.vel[i].norm_squared())
            .sum();
        let sums: Vec<(EnergySlot, &'static str, f64)> = self
            .terms
            .iter()
            .zip(&self.node_energy)
            .map(|(t, e)| (t.slot(), t.name(), e.iter().sum()))
            .collect();
        let strain = self.strain_term().map(|k| sums[k].2).unwrap_or(0.0);
        let terms: Vec<(&'static str, f64)> = sums
            .iter()
            .filter(|t| t.0 == EnergySlot::Pair)
            .map(|t| (t.1, t.2))
            .collect();
        let other: f64 = terms.iter().map(|t| t.1).sum();
        let damage = m.damage();
        let dmax = damage.iter().copied().fold(0.0, f64::max);
        let dmean = if damage.is_empty() {
            0.0
        } else {
            damage.iter().sum::<f64>() / damage.len() as f64
        };
        let total = kinetic + strain + other;
        let ledger = total - st.external_work + st.broken_energy - st.switched_energy;
        Energies {
            step: st.step,
            time: self.time(),
            dt: self.dt,
            kinetic,
            strain,
            total,
            broken_energy: st.broken_energy,
            switched_energy: st.switched_energy,
            critical_energy: st.critical_energy,
            residual: ledger - self.ledger0,
            terms,
            external_work: st.external_work,
            broken_bonds: m.broken_count(),
            damage_max: dmax,
            damage_mean: dmean,
            damaged_nodes: damage.iter().filter(|d| **d > 0.0).count(),
            reactions: self.reactions.clone(),
        }
    }

    /// Evaluates the energies at the current positions without breaking
    /// bonds; the state's forces and reactions are left as they were.
    pub fn refresh_energies(&mut self) -> Energies {
        let force = self.state.force.clone();
        let reactions = self.reactions.clone();
        // The α rule's limits are those of the last step, not this look.
        let limits = self.model.stretch_limits.values();
        self.evaluate_forces(false, true);
        self.state.force = force;
        self.reactions = reactions;
        self.model.stretch_limits.store(&limits);
        self.energies()
    }

    /// Re-evaluates forces, reactions and energies at the current positions
    /// (no bond breaks), e.g. after positions were set or terms replaced
    /// by hand; the next step then starts from these forces, and the
    /// energy ledger counts from this state (its residual is zero here).
    pub fn recompute_forces(&mut self) -> Energies {
        self.evaluate_forces(false, true);
        self.ledger0 = 0.0;
        self.ledger0 = self.energies().residual;
        self.energies()
    }

    /// The index (in [`Simulation::terms`] and [`Simulation::node_energy`])
    /// of the term whose energy is the strain energy, if there is one.
    pub fn strain_term(&self) -> Option<usize> {
        self.terms
            .iter()
            .position(|t| t.slot() == EnergySlot::Strain)
    }

    /// The pair terms, in term order (their energies are the columns after
    /// `strain` in `energy.csv`).
    pub fn pair_terms(&self) -> impl Iterator<Item = &dyn ForceTerm> {
        self.terms
            .iter()
            .filter(|t| t.slot() == EnergySlot::Pair)
            .map(|t| t.as_ref())
    }

    /// Restores the reaction forces (checkpoints).
    pub fn set_reactions(&mut self, r: Vec<Vec3>) {
        self.reactions = r;
    }

    /// Reaction forces of the last evaluation, nN, per constraint.
    pub fn reactions(&self) -> &[Vec3] {
        &self.reactions
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row() -> Energies {
        Energies {
            step: 3,
            time: 0.1,
            dt: 0.01,
            kinetic: 1.0,
            strain: 2.0,
            terms: vec![("contact", 0.5)],
            total: 3.5,
            external_work: 0.0,
            broken_energy: 0.0,
            switched_energy: 0.0,
            critical_energy: 0.0,
            residual: 0.0,
            broken_bonds: 0,
            damage_max: 0.0,
            damage_mean: 0.0,
            damaged_nodes: 0,
            reactions: vec![Vec3::zeros()],
        }
    }

    /// The ledger's blow-up detector: a row whose ledger holds passes; one
    /// with kinetic energy from nowhere (above 1e4 × the budget) or a
    /// residual above 1e4 × the energy in play is caught, and just below
    /// either bound is not; a row of zeros passes.
    #[test]
    fn blow_up_follows_its_two_bounds() {
        let e = row();
        // H(0) = 3.5 (the row's H, residual 0) plus the contact's 0.5.
        assert_eq!(e.energy_budget(), 4.0);
        assert_eq!(e.blow_up(1.0), None);
        // Kinetic energy 1e4 from nowhere: H(0) stays 3.5, the residual
        // is the gain.
        let gained = |k: f64| {
            let mut e = row();
            e.kinetic = k;
            e.total = k + 2.5;
            e.residual = k - 1.0;
            e
        };
        assert_eq!(gained(3000.0).energy_budget(), 4.0);
        let why = gained(4.1e4).blow_up(4.1e4).expect("caught");
        assert!(why.contains("times the 4.000e0 aJ"), "{why}");
        // 39999 aJ is below 1e4 × 4 aJ; its residual, 39998 aJ, is below
        // 1e4 × the 39999 aJ in play.
        assert_eq!(gained(39999.0).blow_up(39999.0), None);
        // A residual from energy carried off by broken bonds that no
        // term held: 1e4 × the largest energy in play (4 aJ) is the bound.
        let broken = |b: f64| {
            let mut e = row();
            e.broken_energy = b;
            e.residual = b;
            e
        };
        assert_eq!(broken(39999.0).blow_up(1.0), None);
        let why = broken(40001.0).blow_up(1.0).expect("caught");
        assert!(why.contains("residual 4.000e4 aJ"), "{why}");
        // The largest kinetic energy so far is energy in play.
        assert_eq!(broken(40001.0).blow_up(5.0), None);
        let mut zero = row();
        zero.kinetic = 0.0;
        zero.strain = 0.0;
        zero.terms[0].1 = 0.0;
        zero.total = 0.0;
        assert_eq!(zero.energy_budget(), 0.0);
        assert_eq!(zero.blow_up(0.0), None);
    }

    /// The guard that keeps non-finite values out of energy.csv names the
    /// first such column.
    #[test]
    fn non_finite_names_the_first_column() {
        assert_eq!(row().non_finite(), None);
        let mut e = row();
        e.terms[0].1 = f64::NAN;
        e.total = f64::INFINITY;
        assert_eq!(e.non_finite().map(|c| c.0), Some("contact".to_string()));
        let mut e = row();
        e.reactions[0].y = f64::NEG_INFINITY;
        assert_eq!(
            e.non_finite(),
            Some(("reaction 0 fy".to_string(), f64::NEG_INFINITY))
        );
    }
}
