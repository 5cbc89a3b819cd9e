//! A single fiber as a cantilever, quasi-statically (`run.solver =
//! "relaxation"`): its first three nodes held (a clamp: two would leave a
//! wavy fiber free to turn about the line through them, which no angle
//! changes), a transverse load P on its tip node (a body force on that
//! node alone), and its bending stiffness from the tip deflection δ
//! against Euler–Bernoulli, δ = P L³/(3 E I), I = π d⁴/64 (Timoshenko &
//! Gere, Mechanics of Materials, cantilever with an end load). L is
//! measured from the middle of the last two held nodes, where the
//! discrete chain's clamp sits (below).
//!
//! With the bending term on ([`crate::physics::forces::BendingForce`],
//! K = E I/(2ℓ)), the straight chain of n = N − 3 free triples has the
//! exact small-deflection answer [`discrete_tip_deflection`]: the triple
//! at node k turns by φ_k = M_k/(2K) under the moment M_k = P (x_tip −
//! x_k), and δ = Σ_k φ_k (x_tip − x_k) = (P ℓ³/(E I)) n(n+1)(2n+1)/6,
//! which over P L³/(3EI) with L = (n + ½)ℓ is
//! (n³ + 1.5n² + 0.5n)/(n + ½)³ = 1 − 1/(4n²) + O(n⁻³): second-order
//! convergence in the node count.

use crate::base::error::{Error, Result};
use crate::base::geometry::Vec3;
use crate::input::scene::{
    relaxation_settings, BendingSpec, BondsSpec, BoundarySpec, Crossover, FamilySpec, MaterialSpec,
    RegionSpec, RunSpec, Scene, Solver,
};
use crate::model::Model;
use crate::sim::relax::Relaxer;
use crate::sim::Simulation;

/// A cantilever fiber along +x, loaded along +y at its tip.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cantilever {
    /// Nodes, at least 5.
    pub nodes: usize,
    /// Node spacing ℓ, nm.
    pub spacing_nm: f64,
    /// Diameter d, nm.
    pub diameter_nm: f64,
    /// Young's modulus E, GPa.
    pub e_gpa: f64,
    /// Waviness σ of Eq. 1 (0: straight).
    pub sigma: f64,
    /// Seed of the fiber's draws (σ > 0).
    pub seed: u64,
    /// A planar wave instead: node k of the straight fiber moved to
    /// y = a sin(2π x/λ), (a, λ) in nm; the load stays in its plane.
    pub sine_nm: Option<(f64, f64)>,
    /// `bonds.horizon_factor`.
    pub horizon_factor: f64,
    /// Tip load P, nN.
    pub load_nn: f64,
    /// Whether `[bending]` is on.
    pub bending: bool,
    /// `run.tolerance`.
    pub tolerance: f64,
    /// `run.max_iterations`.
    pub max_iterations: u64,
}

impl Cantilever {
    /// A straight fiber of `nodes` nodes 1 nm apart, d = 1 nm, E = 2 GPa,
    /// horizon factor 3, tip load 1e-7 nN (δ/L ≈ 8e-4: the geometric
    /// nonlinearity is below 1e-6 of δ), the bending term on, tolerance
    /// 1e-8 (the round-off of the bonds' forces against so small a load
    /// sets a floor near 1e-9), at most 2,000,000 iterations.
    pub fn straight(nodes: usize) -> Cantilever {
        Cantilever {
            nodes,
            spacing_nm: 1.0,
            diameter_nm: 1.0,
            e_gpa: 2.0,
            sigma: 0.0,
            seed: 1,
            sine_nm: None,
            horizon_factor: 3.0,
            load_nn: 1e-7,
            bending: true,
            tolerance: 1e-8,
            max_iterations: 2_000_000,
        }
    }

    /// E I of Euler–Bernoulli, nN·nm²: E π d⁴/64.
    pub fn ei_beam(&self) -> f64 {
        self.e_gpa * std::f64::consts::PI * self.diameter_nm.powi(4) / 64.0
    }

    /// The scene without its boundaries.
    fn base(&self) -> crate::input::scene::SceneBuilder {
        let len = self.spacing_nm * self.nodes as f64;
        let fiber = FamilySpec {
            sigma: self.sigma,
            ..FamilySpec::straight("fiber")
        }
        .material("m")
        .nodes_per_fiber(self.nodes)
        .spacing_nm(self.spacing_nm)
        .diameter_nm(self.diameter_nm)
        .direction([1.0, 0.0, 0.0])
        .seed_region(RegionSpec::box_nm([0.0; 3], [1e-9; 3]));
        let mut b = Scene::builder("cantilever")
            .seed(self.seed)
            .domain(RegionSpec::box_nm([-len; 3], [2.0 * len, len, len]))
            .material(MaterialSpec {
                critical_stretch: f64::INFINITY,
                ..MaterialSpec::new("m", self.e_gpa, 1000.0)
            })
            .family(fiber)
            .bonds(BondsSpec {
                horizon_factor: self.horizon_factor,
                crossover: Crossover::Decoupled,
                ..BondsSpec::default()
            })
            .with_run(RunSpec {
                solver: Solver::Relaxation,
                load_steps: Some(1),
                load_step_ns: Some(1.0),
                tolerance: Some(self.tolerance),
                max_iterations: Some(self.max_iterations),
                ..RunSpec::default()
            });
        if self.bending {
            b = b.bending(BendingSpec::default());
        }
        b
    }

    /// The model: the scene's fiber, or its planar wave
    /// ([`Cantilever::sine_nm`]).
    fn model(&self, scene: &Scene) -> Result<Model> {
        let mut net = crate::model::network::generate(scene)?;
        if let Some((a, lambda)) = self.sine_nm {
            for p in &mut net.nodes.position {
                p.y = a * (2.0 * std::f64::consts::PI * p.x / lambda).sin();
            }
        }
        Model::from_network(net, scene.materials.clone(), &scene.bonds)
    }

    /// The scene and its model: nodes 0, 1 and 2 held ("clamp"), the tip
    /// node loaded by P/V along +y ("tip"), each picked by a box of ℓ/4
    /// around it.
    pub fn scene(&self) -> Result<(Scene, Model)> {
        if self.nodes < 5 {
            return Err(Error::invalid(
                "nodes",
                self.nodes,
                "a cantilever needs at least 5 nodes",
            ));
        }
        let model = self.model(&self.base().build()?)?;
        let x = &model.nodes.position;
        if x.len() != self.nodes {
            return Err(Error::invalid(
                "nodes",
                self.nodes,
                format!("the fiber was cut short at {} nodes", x.len()),
            ));
        }
        let h = 0.25 * self.spacing_nm;
        let around =
            |p: Vec3| RegionSpec::box_nm((p.add_scalar(-h)).into(), (p.add_scalar(h)).into());
        let tip = self.nodes - 1;
        let density = self.load_nn / model.nodes.volume[tip];
        let scene = self
            .base()
            .boundary(BoundarySpec::fixed("clamp0", around(x[0])))
            .boundary(BoundarySpec::fixed("clamp1", around(x[1])))
            .boundary(BoundarySpec::fixed("clamp2", around(x[2])))
            .boundary(BoundarySpec::body_force(
                "tip",
                around(x[tip]),
                [0.0, density, 0.0],
            ))
            .build()?;
        Ok((scene, model))
    }
}

/// What a cantilever relaxed to.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Deflection {
    /// The tip node's displacement, nm.
    pub tip_nm: Vec3,
    /// L: the distance from the middle of the last two held nodes to the tip
    /// node in the reference, nm.
    pub length_nm: f64,
    /// Whether the relaxation reached its tolerance.
    pub converged: bool,
    /// Its residual at the end.
    pub residual: f64,
    /// Its iterations.
    pub iterations: u64,
    /// P L³/(3 δ_y), nN·nm²: the bending stiffness the deflection along
    /// the load gives.
    pub ei_measured: f64,
}

/// Relaxes the cantilever `c` under its tip load (one load step).
pub fn measure_cantilever(c: &Cantilever) -> Result<Deflection> {
    let (scene, model) = c.scene()?;
    let settings = relaxation_settings(&scene.run)?;
    let mut sim = Simulation::new(&scene, model)?;
    let mut r = Relaxer::new(&scene, &mut sim, settings)?;
    let (converged, residual, iterations) = match r.load_step(&mut sim) {
        Ok(rec) => (true, rec.residual, rec.iterations),
        Err(Error::NotConverged {
            iterations,
            residual,
            ..
        }) => (false, residual, iterations),
        Err(e) => return Err(e),
    };
    let x0 = &sim.model().nodes.position;
    let tip = x0.len() - 1;
    let tip_nm = sim.state().pos[tip] - x0[tip];
    let length_nm = (x0[tip] - (x0[1] + x0[2]) * 0.5).norm();
    Ok(Deflection {
        tip_nm,
        length_nm,
        converged,
        residual,
        iterations,
        ei_measured: c.load_nn * length_nm.powi(3) / (3.0 * tip_nm.y),
    })
}

/// The exact small-deflection tip deflection of the straight discrete
/// chain with the bending term (module docs), nm: (P ℓ³/(E I))
/// n(n+1)(2n+1)/6 with n = nodes − 3.
pub fn discrete_tip_deflection(c: &Cantilever) -> f64 {
    let n = (c.nodes - 3) as f64;
    c.load_nn * c.spacing_nm.powi(3) / c.ei_beam() * n * (n + 1.0) * (2.0 * n + 1.0) / 6.0
}
