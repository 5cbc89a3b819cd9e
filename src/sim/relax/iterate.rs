//! The ADR iterations (Kilic & Madenci 2010: their central-difference
//! update and adaptive damping) and the load step built on them: move
//! the boundaries, relax, break, relax again, book the boundaries' work.

use super::{residual, LoadStep, Relaxed, Relaxer};
use crate::base::error::{Error, Result};
use crate::base::geometry::Vec3;
use crate::sim::Simulation;

impl Relaxer {
    /// Relaxes the free nodes from the current positions to the tolerance
    /// with no bond breaking, at most `max_iterations` iterations. Start
    /// (Kilic & Madenci's start, Δt = 1): u̇^{1/2} = F⁰/(2λ); then per
    /// iteration u^{n+1} = u^n + u̇^{n+1/2} and (their update)
    /// u̇^{n+1/2} = ((2 − cⁿ) u̇^{n−1/2} + 2 Fⁿ/λ) / (2 + cⁿ).
    pub fn relax(&mut self, sim: &mut Simulation) -> Relaxed {
        let tol = self.settings.tolerance;
        let (ext, _, _) = sim.evaluate_static(false, false);
        let mut res = residual(sim, ext.max(self.peak_ext));
        if res <= tol {
            self.peak_ext = self.peak_ext.max(ext);
            return Relaxed {
                iterations: 0,
                residual: res,
                converged: true,
            };
        }
        let free = |sim: &Simulation, i: usize| sim.bcs.constrained[i] == 0;
        for i in 0..self.vel.len() {
            self.vel[i] = if free(sim, i) {
                sim.run.state.force[i] / (2.0 * self.lambda[i])
            } else {
                Vec3::zeros()
            };
        }
        for n in 1..=self.settings.max_iterations {
            self.prev.copy_from_slice(&sim.run.state.force);
            for (p, v) in sim.run.state.pos.iter_mut().zip(&self.vel) {
                *p += v;
            }
            let (ext, _, _) = sim.evaluate_static(false, false);
            res = residual(sim, ext.max(self.peak_ext));
            if res <= tol {
                self.peak_ext = self.peak_ext.max(ext);
                return Relaxed {
                    iterations: n,
                    residual: res,
                    converged: true,
                };
            }
            let c = self.damping(sim);
            let f = &sim.run.state.force;
            for (i, (v, fi)) in self.vel.iter_mut().zip(f).enumerate() {
                if free(sim, i) {
                    *v = (*v * (2.0 - c) + fi * (2.0 / self.lambda[i])) / (2.0 + c);
                }
            }
        }
        Relaxed {
            iterations: self.settings.max_iterations,
            residual: res,
            converged: false,
        }
    }

    /// The adaptive damping (Kilic & Madenci 2010):
    /// cⁿ = 2 sqrt((Uⁿᵀ ¹Kⁿ Uⁿ)/(Uⁿᵀ Uⁿ)), the local diagonal stiffness
    /// ¹K_ii = −(F_iⁿ − F_iⁿ⁻¹)/(λ_ii Δt u̇_iⁿ⁻¹ᐟ²) (dofs that did not
    /// move are left out), U the displacement from the reference; 0 when
    /// the quotient is not positive, at most 2 (so that 2 − c ≥ 0).
    fn damping(&self, sim: &Simulation) -> f64 {
        let (mut num, mut den) = (0.0, 0.0);
        let st = &sim.run.state;
        for i in 0..self.vel.len() {
            if sim.bcs.constrained[i] != 0 {
                continue;
            }
            let u = st.pos[i] - self.x0[i];
            for a in 0..3 {
                let v = self.vel[i][a];
                if v != 0.0 && self.lambda[i].is_finite() {
                    let k = -(st.force[i][a] - self.prev[i][a]) / (self.lambda[i] * v);
                    num += u[a] * u[a] * k;
                }
                den += u[a] * u[a];
            }
        }
        if num > 0.0 && den > 0.0 {
            (2.0 * (num / den).sqrt()).min(2.0)
        } else {
            0.0
        }
    }

    /// One load step: the constraints' nodes moved to their prescribed
    /// displacement ([`Relaxer::displacements`]), relaxed without
    /// breaking; then bonds over their critical stretch break and the
    /// state relaxes again, until an evaluation breaks none. Books the
    /// boundaries' work and returns the step's record. A relaxation that
    /// does not converge is [`Error::NotConverged`], the state left there.
    pub fn load_step(&mut self, sim: &mut Simulation) -> Result<LoadStep> {
        self.step += 1;
        let d = self.displacements(sim, self.step);
        for (c, dc) in sim.bcs.constraints.iter().zip(&d) {
            for &i in &c.nodes {
                sim.run.state.pos[i as usize] = self.x0[i as usize] + dc;
            }
        }
        let mut iterations = 0;
        loop {
            let r = self.relax(sim);
            iterations += r.iterations;
            if !r.converged {
                return Err(Error::NotConverged {
                    load_step: self.step,
                    iterations: r.iterations,
                    residual: r.residual,
                    tolerance: self.settings.tolerance,
                });
            }
            if !self.break_bonds(sim) {
                break;
            }
        }
        sim.run.state.step = self.step;
        let rec = self.record(sim, iterations);
        self.book_work(sim, &d);
        Ok(LoadStep {
            external_work: sim.run.state.external_work,
            ..rec
        })
    }

    /// One evaluation that breaks every bond over its critical stretch at
    /// the current positions, booking the energy they carry off (their
    /// strain energy there) and the critical energy; whether any broke.
    fn break_bonds(&mut self, sim: &mut Simulation) -> bool {
        let before = sim.broken_count();
        let (_, carried, switched) = sim.evaluate_static(true, false);
        let critical: f64 = sim.run.bonds.all_breaks().map(|e| e.critical).sum();
        let st = &mut sim.run.state;
        st.broken_energy += carried;
        // Fiber bending's triples across the broken bonds switch off.
        st.switched_energy += switched;
        st.critical_energy += critical;
        sim.broken_count() > before
    }

    /// The work of the boundaries from the last equilibrium to this one
    /// by the trapezoidal rule (exact for a linear response): per
    /// constraint ½(R_last + R)·(d − d_last), per body-force node
    /// V b·(x − x_last).
    fn book_work(&mut self, sim: &mut Simulation, d: &[Vec3]) {
        let last = self.displacements(sim, self.step - 1);
        let mut w = 0.0;
        for k in 0..d.len() {
            w += 0.5 * (self.last_reactions[k] + sim.run.reactions[k]).dot(&(d[k] - last[k]));
        }
        let vol = &sim.model.nodes.volume;
        for bf in &sim.bcs.body_forces {
            for &i in &bf.nodes {
                let i = i as usize;
                w += vol[i] * bf.density.dot(&(sim.run.state.pos[i] - self.last_pos[i]));
            }
        }
        sim.run.state.external_work += w;
        self.last_reactions.clone_from(&sim.run.reactions);
        self.last_pos.clone_from(&sim.run.state.pos);
    }
}
