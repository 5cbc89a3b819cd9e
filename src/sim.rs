//! The step pipeline, top to bottom: half kick and drift (velocity Verlet),
//! force terms, body forces, reactions and constraints, half kick,
//! instability check. See [`Simulation::step`].

use crate::bc::{initial_velocity, Boundaries};
use crate::error::{Error, Result};
use crate::forces::{BondForce, ContactForce, EvalCtx, ForceTerm, VdwForce};
use crate::geometry::Vec3;
use crate::model::Model;
use crate::scene::{BreakRule, Scene};

/// The dynamic state.
#[derive(Clone, Debug, PartialEq)]
pub struct State {
    /// Current positions, nm.
    pub pos: Vec<Vec3>,
    /// Velocities, nm/ns.
    pub vel: Vec<Vec3>,
    /// Force densities of the last evaluation (after constraints),
    /// ag/(nm²·ns²).
    pub force: Vec<Vec3>,
    /// Steps taken.
    pub step: u64,
    /// Work done on the model by constraints and body forces, aJ.
    pub external_work: f64,
    /// External power at the last step, aJ/ns (trapezoidal work).
    pub power: f64,
}

/// Energies and counters at one step (a row of `energy.csv`).
#[derive(Clone, Debug, PartialEq)]
pub struct Energies {
    /// Step.
    pub step: u64,
    /// Time, ns.
    pub time: f64,
    /// Kinetic energy Σ ½ ρ V |v|², aJ.
    pub kinetic: f64,
    /// Bond strain energy, aJ.
    pub strain: f64,
    /// Energies of the other force terms (name, aJ), in term order.
    pub terms: Vec<(&'static str, f64)>,
    /// kinetic + strain + other terms, aJ.
    pub total: f64,
    /// External work, aJ (total − external_work is conserved).
    pub external_work: f64,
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

/// A running simulation.
pub struct Simulation {
    /// The model (bonds carry their broken flags).
    pub model: Model,
    /// The state.
    pub state: State,
    /// Boundary conditions.
    pub bcs: Boundaries,
    /// Force terms, evaluated in order.
    pub terms: Vec<Box<dyn ForceTerm>>,
    /// Time step, ns.
    pub dt: f64,
    /// Stable time step of the model, ns.
    pub stable_dt: f64,
    /// Bond-breaking rule.
    pub rule: BreakRule,
    /// Per-node energy of the last energy evaluation (aJ), per term.
    pub node_energy: Vec<Vec<f64>>,
    reactions: Vec<Vec3>,
    speed_limit: f64,
    inv_mass_density: Vec<f64>,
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
    pub fn new(scene: &Scene, model: Model) -> Result<Simulation> {
        let (stable, _) = model.stable_dt();
        let run = &scene.run;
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
            let (_, node) = model.stable_dt();
            return Err(Error::invalid(
                "run.dt_ns",
                dt,
                format!(
                    "the time step must be positive and finite; the stable time step is {stable:e} ns (set by node {})",
                    node.map_or("none".into(), |n| n.to_string())
                ),
            ));
        }
        let bcs = Boundaries::from_scene(scene, &model)?;
        let mut vel = initial_velocity(scene.initial_velocity.as_ref(), &model.nodes.position);
        bcs.impose_velocities(&mut vel);
        let n = model.len();
        let wave = model
            .materials
            .iter()
            .map(|m| (m.youngs_modulus_gpa / m.density_fg_per_nm3()).sqrt())
            .fold(0.0, f64::max);
        let v0max = vel.iter().map(|v| v.norm()).fold(0.0, f64::max);
        let inv_mass_density = model.nodes.density.iter().map(|r| 1.0 / r).collect();
        // Only the terms the scene asks for are built: a term that is off
        // costs nothing (no list, no pass over the nodes).
        let mut terms: Vec<Box<dyn ForceTerm>> = vec![Box::new(BondForce)];
        let mut contact = scene
            .contact
            .as_ref()
            .filter(|c| c.enabled)
            .map(|c| ContactForce::new(c, &model));
        let mut vdw = scene
            .vdw
            .as_ref()
            .filter(|v| v.enabled)
            .map(|v| VdwForce::new(v, &model));
        if let (Some(c), Some(v)) = (contact.as_mut(), vdw.as_mut()) {
            // One list build serves both pair terms.
            let shared = crate::neighbors::merge_shared(&c.list_handle(), &v.list_handle());
            c.use_list(shared.clone());
            v.use_list(shared);
        }
        if let Some(c) = contact {
            terms.push(Box::new(c));
        }
        if let Some(v) = vdw {
            terms.push(Box::new(v));
        }
        let mut sim = Simulation {
            state: State {
                pos: model.nodes.position.clone(),
                vel,
                force: vec![Vec3::zeros(); n],
                step: 0,
                external_work: 0.0,
                power: 0.0,
            },
            node_energy: vec![vec![0.0; n]; terms.len()],
            terms,
            reactions: vec![Vec3::zeros(); bcs.constraints.len()],
            speed_limit: 100.0 * (wave + bcs.max_speed() + v0max),
            bcs,
            dt,
            stable_dt: stable,
            rule: run.break_rule,
            inv_mass_density,
            model,
        };
        sim.evaluate_forces(false, false);
        sim.state.power = sim.external_power();
        Ok(sim)
    }

    /// Simulated time, ns.
    pub fn time(&self) -> f64 {
        self.state.step as f64 * self.dt
    }

    fn evaluate_forces(&mut self, allow_breaking: bool, want_energy: bool) {
        let ctx = EvalCtx {
            allow_breaking,
            rule: self.rule,
            want_energy,
        };
        for f in self.state.force.iter_mut() {
            *f = Vec3::zeros();
        }
        for (t, e) in self.terms.iter_mut().zip(self.node_energy.iter_mut()) {
            if want_energy {
                e.iter_mut().for_each(|x| *x = 0.0);
            }
            t.add_forces(&self.model, &self.state.pos, &mut self.state.force, e, &ctx);
        }
        for bf in &self.bcs.body_forces {
            for &i in &bf.nodes {
                self.state.force[i as usize] += bf.density;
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
    }

    /// External power: reactions times prescribed velocities plus body
    /// forces times node velocities, aJ/ns.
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
        p
    }

    /// One velocity-Verlet step (as LAMMPS fix nve, with a = f/ρ):
    /// v += ½Δt a; x += Δt v; forces; constraints; v += ½Δt a.
    /// Returns the energies when `want_energy`.
    pub fn step(&mut self, want_energy: bool) -> Result<Option<Energies>> {
        let dt = self.dt;
        let half = 0.5 * dt;
        {
            let st = &mut self.state;
            for i in 0..st.pos.len() {
                let a = st.force[i] * self.inv_mass_density[i];
                st.vel[i] += a * half;
                st.pos[i] += st.vel[i] * dt;
            }
        }
        self.evaluate_forces(true, want_energy);
        {
            let st = &mut self.state;
            for i in 0..st.pos.len() {
                let a = st.force[i] * self.inv_mass_density[i];
                st.vel[i] += a * half;
            }
        }
        // Prescribed velocities stay exact (their forces are zero anyway).
        self.bcs.impose_velocities(&mut self.state.vel);
        let p = self.external_power();
        self.state.external_work += 0.5 * dt * (self.state.power + p);
        self.state.power = p;
        self.state.step += 1;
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

    fn unstable(&self, detail: String) -> Error {
        Error::Unstable {
            step: self.state.step,
            time_ns: self.time(),
            detail,
            dt_ns: self.dt,
            stable_dt_ns: self.stable_dt,
        }
    }

    /// Energies of the current state. Term energies are those of the last
    /// force evaluation made with energies on (the set-up evaluation has
    /// none: call [`Simulation::refresh_energies`] first when needed).
    pub fn energies(&self) -> Energies {
        let m = &self.model;
        let st = &self.state;
        let kinetic: f64 = (0..m.len())
            .map(|i| 0.5 * m.nodes.density[i] * m.nodes.volume[i] * st.vel[i].norm_squared())
            .sum();
        let terms: Vec<(&'static str, f64)> = self
            .terms
            .iter()
            .zip(&self.node_energy)
            .map(|(t, e)| (t.name(), e.iter().sum()))
            .collect();
        let strain = terms
            .iter()
            .find(|t| t.0 == "strain")
            .map(|t| t.1)
            .unwrap_or(0.0);
        let other: f64 = terms.iter().filter(|t| t.0 != "strain").map(|t| t.1).sum();
        let damage = m.damage();
        let dmax = damage.iter().copied().fold(0.0, f64::max);
        let dmean = if damage.is_empty() {
            0.0
        } else {
            damage.iter().sum::<f64>() / damage.len() as f64
        };
        Energies {
            step: st.step,
            time: self.time(),
            kinetic,
            strain,
            total: kinetic + strain + other,
            terms: terms.into_iter().filter(|t| t.0 != "strain").collect(),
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
        self.evaluate_forces(false, true);
        self.state.force = force;
        self.reactions = reactions;
        self.energies()
    }

    /// Re-evaluates forces, reactions and energies at the current positions
    /// (no bond breaks), e.g. after positions were set by hand; the next step
    /// then starts from these forces.
    pub fn recompute_forces(&mut self) -> Energies {
        self.evaluate_forces(false, true);
        self.energies()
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
