//! One force evaluation: the pair list brought up to date, the force
//! terms in order, the body forces and indenters, the reactions and
//! constraints, and (in a step) the ledger's booking of what broke or
//! switched on.

use super::Simulation;
use crate::base::geometry::Vec3;
use crate::physics::forces::{EnergySlot, EvalCtx, CHUNK};
use rayon::prelude::*;

/// What the force terms' jumps in one evaluation add up to.
#[derive(Default)]
struct Jumps {
    /// Energy the bonds that broke carried off, aJ.
    carried: f64,
    /// Energy pair terms gained switching on, aJ.
    switched: f64,
    /// The switched-on pairs' forces on their nodes, nN.
    on_forces: Vec<(u32, Vec3)>,
}

impl Simulation {
    /// Evaluates the forces at the current positions (breaking bonds when
    /// `allow_breaking`, the evaluation of a step; energies when
    /// `want_energy`), then body forces, indenters and constraints.
    pub(super) fn evaluate_forces(&mut self, allow_breaking: bool, want_energy: bool) {
        self.run.pairs.update(&self.terms, &self.run.state.pos);
        self.run
            .state
            .force
            .par_chunks_mut(CHUNK)
            .for_each(|c| c.iter_mut().for_each(|f| *f = Vec3::zeros()));
        let jumps = self.run_terms(allow_breaking, want_energy);
        self.add_body_forces();
        self.apply_indenters(allow_breaking);
        self.hold_constraints();
        if allow_breaking {
            self.book_breaks(jumps.carried, jumps.switched, &jumps.on_forces);
        }
    }

    /// The relaxation solver's evaluation ([`super::relax`]): the terms
    /// (breaking bonds when `allow_breaking`), body forces and
    /// constraints, as [`Simulation::evaluate_forces`] but with no
    /// ledger booking (no indenters: the solver refuses them). Returns
    /// the external force norm, sqrt(Σ |V_i f_i|²) over the constrained
    /// nodes' forces before they are zeroed and the body forces' nodes
    /// (nN), the energy the bonds that broke carried off and the terms'
    /// switched energy (aJ: fiber bending's triples that switched off
    /// give it negative; no half kick, this is no dynamic step).
    pub(super) fn evaluate_static(
        &mut self,
        allow_breaking: bool,
        want_energy: bool,
    ) -> (f64, f64, f64) {
        self.run.pairs.update(&self.terms, &self.run.state.pos);
        self.run
            .state
            .force
            .iter_mut()
            .for_each(|f| *f = Vec3::zeros());
        let jumps = self.run_terms(allow_breaking, want_energy);
        self.add_body_forces();
        let vol = &self.model.nodes.volume;
        let mut ext = 0.0;
        for c in &self.bcs.constraints {
            for &i in &c.nodes {
                ext += (self.run.state.force[i as usize] * vol[i as usize]).norm_squared();
            }
        }
        for bf in &self.bcs.body_forces {
            for &i in &bf.nodes {
                ext += (bf.density * vol[i as usize]).norm_squared();
            }
        }
        self.hold_constraints();
        (ext.sqrt(), jumps.carried, jumps.switched)
    }

    /// Runs the force terms in order, adding their force densities (and
    /// energies) into the state; returns their jumps.
    fn run_terms(&mut self, allow_breaking: bool, want_energy: bool) -> Jumps {
        let mut jumps = Jumps::default();
        let strain = self.strain_term();
        let run = &mut self.run;
        let en = &mut run.energy;
        for (k, t) in self.terms.iter_mut().enumerate() {
            let e = if strain == Some(k) {
                &mut en.strain
            } else {
                &mut en.scratch
            };
            let ctx = EvalCtx {
                allow_breaking,
                rule: self.rule,
                want_energy,
                pairs: run.pairs.of(t.as_ref()),
            };
            if want_energy {
                e.iter_mut().for_each(|x| *x = 0.0);
            }
            let st = &mut run.state;
            let on = (&self.model, &mut run.bonds);
            let jump = t.add_forces(on, &st.pos, &mut st.force, e, &ctx);
            if want_energy {
                en.totals[k] = e.iter().sum();
            }
            if allow_breaking {
                jumps.on_forces.extend_from_slice(t.switched_forces());
            }
            match t.slot() {
                // The bond term's jumps are bonds breaking.
                EnergySlot::Strain => jumps.carried -= jump,
                EnergySlot::Pair => jumps.switched += jump,
            }
        }
        jumps
    }

    /// Adds each body force's density onto its nodes.
    fn add_body_forces(&mut self) {
        for bf in &self.bcs.body_forces {
            for &i in &bf.nodes {
                self.run.state.force[i as usize] += bf.density;
            }
        }
    }

    /// The indenters' forces at the time of these positions: the step's
    /// end in a step (the evaluation that breaks bonds), else the current
    /// time.
    fn apply_indenters(&mut self, in_step: bool) {
        if self.bcs.indenters.is_empty() {
            return;
        }
        let run = &mut self.run;
        let t = run.clock.time_at(run.state.step + u64::from(in_step));
        let vol = &self.model.nodes.volume;
        for (d, last) in self.bcs.indenters.iter().zip(&mut run.indenter_forces) {
            d.apply(t, &run.state.pos, vol, &mut run.state.force, last);
        }
    }

    /// Reactions: the force that holds each constrained group,
    /// R = −Σ V_i f_i (nN); then the constrained nodes' forces are zeroed
    /// (LAMMPS fix setforce 0 0 0).
    fn hold_constraints(&mut self) {
        let vol = &self.model.nodes.volume;
        let run = &mut self.run;
        for (c, r) in self.bcs.constraints.iter().zip(run.reactions.iter_mut()) {
            let mut sum = Vec3::zeros();
            for &i in &c.nodes {
                sum -= run.state.force[i as usize] * vol[i as usize];
                run.state.force[i as usize] = Vec3::zeros();
            }
            *r = sum;
        }
    }
}
