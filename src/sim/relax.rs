//! Quasi-static loading by adaptive dynamic relaxation (ADR; Kilic &
//! Madenci 2010, "An adaptive dynamic relaxation method for quasi-static
//! simulations using the peridynamic theory", Theor. Appl. Fract. Mech.
//! 53:194–204), a solver beside the explicit one that reuses the model
//! and the force evaluation and leaves the explicit step untouched.
//!
//! Each load step moves the prescribed boundaries to velocity × k ×
//! `load_step_ns`, relaxes the free nodes to the tolerance with no bond
//! breaking, then breaks the bonds over their critical stretch and relaxes
//! again until no new bond breaks ([`Relaxer::load_step`]). The real
//! velocities stay zero; the ledger's external work is the boundaries'
//! work by the trapezoidal rule over load steps (docs/physics.md).

use super::Simulation;
use crate::base::error::{Error, Result};
use crate::base::geometry::Vec3;
use crate::input::scene::{Relaxation, Scene};
use crate::model::Model;

/// Safety factor on the stable fictitious density: the Gershgorin bound
/// is that of the reference stiffness; a bond stretched by s adds the
/// geometric stiffness s·k across it, which the factor covers for s up
/// to 0.5.
pub const DENSITY_SAFETY: f64 = 1.5;

/// The relaxation solver's own state: the fictitious density, the
/// fictitious velocities and the previous iteration's forces.
pub struct Relaxer {
    settings: Relaxation,
    /// Fictitious density λ_i per node, nN/nm⁴ (Δt = 1).
    lambda: Vec<f64>,
    /// Fictitious velocities u̇^{n−1/2}, nm per iteration.
    vel: Vec<Vec3>,
    /// Force densities of the previous iteration, nN/nm³.
    prev: Vec<Vec3>,
    /// Reference positions, nm.
    x0: Vec<Vec3>,
    /// Positions at the last equilibrium, nm (the work of body forces).
    last_pos: Vec<Vec3>,
    /// Reactions at the last equilibrium, nN, per constraint.
    last_reactions: Vec<Vec3>,
    /// Load steps done.
    step: u64,
    /// The largest external force norm of an equilibrium so far, nN: the
    /// residual's scale does not fall below it (a body that breaks free
    /// of its load relaxes to the load it carried, not to zero).
    peak_ext: f64,
}

/// One relaxation's outcome.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Relaxed {
    /// Iterations taken.
    pub iterations: u64,
    /// Out-of-balance force norm over external force norm at its end.
    pub residual: f64,
    /// Whether the residual reached the tolerance.
    pub converged: bool,
}

/// The record of one converged load step.
#[derive(Clone, Debug, PartialEq)]
pub struct LoadStep {
    /// Load step (0: the initial state).
    pub step: u64,
    /// Prescribed displacement per constraint, nm.
    pub displacements: Vec<Vec3>,
    /// Reaction per constraint, nN ([`Simulation::reactions`]).
    pub reactions: Vec<Vec3>,
    /// Residual of the final state.
    pub residual: f64,
    /// Iterations of every relaxation of the step.
    pub iterations: u64,
    /// Broken bonds so far.
    pub broken_bonds: usize,
    /// Strain energy, aJ.
    pub strain: f64,
    /// Work done by the boundaries so far, aJ.
    pub external_work: f64,
    /// Energy the broken bonds carried off so far, aJ.
    pub broken_energy: f64,
}

/// Refuses what this solver does not handle yet, naming the field: pair
/// terms (`[contact]`, `[vdw]`), indenters and `[initial_velocity]`.
pub fn check_supported(scene: &Scene) -> Result<()> {
    let why = "is not supported by run.solver = \"relaxation\" yet (bonds, fixed and velocity boundaries and body forces are)";
    if scene.contact.is_some() {
        return Err(Error::invalid("contact", "(present)", why));
    }
    if scene.vdw.is_some() {
        return Err(Error::invalid("vdw", "(present)", why));
    }
    if scene.initial_velocity.is_some() {
        return Err(Error::invalid("initial_velocity", "(present)", why));
    }
    for (k, b) in scene.boundary.iter().enumerate() {
        if b.kind == crate::input::scene::BoundaryKind::Indenter {
            return Err(Error::invalid(
                format!("boundary[{k}].kind"),
                "\"indenter\"",
                why,
            ));
        }
    }
    Ok(())
}

/// The stable fictitious density of every node (Kilic & Madenci 2010:
/// λ_ii ≥ ¼ Δt² Σ_j |K_ij|, Δt = 1), from the PMB bond's tangent
/// stiffness K_ij = −k e eᵀ, k = c ν V_j / L (the bond's coef × 1/L): row
/// a of node i sums 2 Σ_j k |e_a| ‖e‖₁ (its diagonal block and its
/// partners'), the largest row taken for all three, times
/// [`DENSITY_SAFETY`]. `extra[i]` (empty: none) is a term's fixed
/// stiffness in the Silling & Askari units
/// ([`crate::physics::forces::ForceTerm::add_node_stiffness`], half its
/// block row bound): 2 `extra[i]` is added to the row. A node without
/// bonds gets ∞ (it never moves).
pub fn fictitious_density(model: &Model, extra: &[f64]) -> Vec<f64> {
    let x = &model.nodes.position;
    (0..model.len())
        .map(|i| {
            let mut row = [0.0f64; 3];
            for f in &model.bonds {
                for b in f.row_range(i) {
                    let p = f.params(b);
                    let k = p.coef * p.inv_len;
                    let d = x[f.partner(b) as usize] - x[i];
                    let r = d.norm();
                    // The largest |e_a| ‖e‖₁ of a unit e is (1 + √3)/2.
                    let e = if r > 0.0 { d / r } else { Vec3::repeat(0.683) };
                    let l1 = e.abs().sum();
                    for (a, v) in row.iter_mut().enumerate() {
                        *v += 2.0 * k * e[a].abs() * l1;
                    }
                }
            }
            let mut m = row.iter().copied().fold(0.0, f64::max);
            if let Some(e) = extra.get(i) {
                m += 2.0 * e;
            }
            if m > 0.0 {
                0.25 * DENSITY_SAFETY * m
            } else {
                f64::INFINITY
            }
        })
        .collect()
}

/// The terms' fixed stiffness per node
/// ([`crate::physics::forces::ForceTerm::add_node_stiffness`]), empty
/// when no term has any (fiber bending is off).
fn term_stiffness(sim: &Simulation) -> Vec<f64> {
    let mut k = vec![0.0; sim.model.len()];
    for t in &sim.terms {
        t.add_node_stiffness(&sim.model, &mut k);
    }
    if k.iter().all(|&v| v == 0.0) {
        k.clear();
    }
    k
}

impl Relaxer {
    /// The solver of `sim` (built from `scene`, whose support it checks)
    /// with `settings`; sets the real velocities to zero.
    pub fn new(scene: &Scene, sim: &mut Simulation, settings: Relaxation) -> Result<Relaxer> {
        check_supported(scene)?;
        let n = sim.model.len();
        sim.run
            .state
            .vel
            .iter_mut()
            .for_each(|v| *v = Vec3::zeros());
        sim.run.state.power = 0.0;
        // The ledger counts from this state at rest (no kinetic energy).
        sim.run.ledger0 = 0.0;
        sim.run.ledger0 = sim.energies().residual;
        Ok(Relaxer {
            settings,
            lambda: fictitious_density(&sim.model, &term_stiffness(sim)),
            vel: vec![Vec3::zeros(); n],
            prev: vec![Vec3::zeros(); n],
            x0: sim.model.nodes.position.clone(),
            last_pos: sim.run.state.pos.clone(),
            last_reactions: sim.run.reactions.clone(),
            step: 0,
            peak_ext: 0.0,
        })
    }

    /// The settings.
    pub fn settings(&self) -> &Relaxation {
        &self.settings
    }

    /// The fictitious density per node, nN/nm⁴.
    pub fn lambda(&self) -> &[f64] {
        &self.lambda
    }

    /// Load steps done.
    pub fn step(&self) -> u64 {
        self.step
    }

    /// The record of the current state as load step `self.step`, with
    /// `iterations`: evaluates the forces and energies (no breaking).
    pub fn record(&self, sim: &mut Simulation, iterations: u64) -> LoadStep {
        let (ext, _, _) = sim.evaluate_static(false, true);
        let e = sim.energies();
        LoadStep {
            step: self.step,
            displacements: self.displacements(sim, self.step),
            reactions: sim.run.reactions.clone(),
            residual: residual(sim, ext.max(self.peak_ext)),
            iterations,
            broken_bonds: sim.broken_count(),
            strain: e.strain,
            external_work: e.external_work,
            broken_energy: e.broken_energy,
        }
    }

    /// The prescribed displacement of each constraint at load step `k`:
    /// velocity × k × `load_step_ns`, nm.
    pub fn displacements(&self, sim: &Simulation, k: u64) -> Vec<Vec3> {
        let t = k as f64 * self.settings.load_step_ns;
        sim.bcs.constraints.iter().map(|c| c.velocity * t).collect()
    }
}

/// Out-of-balance force norm over external force norm: sqrt(Σ |V_i f_i|²)
/// over the free nodes (the constrained ones' forces are zeroed) over
/// `ext`, the larger of the current external force norm
/// ([`Simulation::evaluate_static`]) and the largest of an equilibrium so
/// far; 0/0 is 0, x/0 is ∞.
fn residual(sim: &Simulation, ext: f64) -> f64 {
    let vol = &sim.model.nodes.volume;
    let free: f64 = sim
        .run
        .state
        .force
        .iter()
        .zip(vol)
        .map(|(f, v)| (f * *v).norm_squared())
        .sum::<f64>()
        .sqrt();
    if free == 0.0 {
        0.0
    } else if ext > 0.0 {
        free / ext
    } else {
        f64::INFINITY
    }
}

mod iterate;
