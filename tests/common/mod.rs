//! Scene text and small helpers shared by the integration tests (each test
//! file that needs them declares `mod common;`).
#![allow(dead_code)]

use std::path::{Path, PathBuf};

/// Young's modulus of the test chains, GPa.
pub const E_GPA: f64 = 2.0;
/// Density of the test chains, kg/m³, as the scenes give it.
pub const RHO_KG_PER_M3: f64 = 1000.0;
/// Density of the test chains, fg/nm³ (1e-6).
pub const RHO: f64 = perinet::units::density_from_kg_per_m3(RHO_KG_PER_M3);

/// Evaluates one force term at `pos` without breaking bonds: (force
/// densities nN/nm³, node energies aJ).
pub fn eval_term(
    term: &mut dyn perinet::forces::ForceTerm,
    model: &perinet::model::Model,
    pos: &[perinet::geometry::Vec3],
) -> (Vec<perinet::geometry::Vec3>, Vec<f64>) {
    let mut f = vec![perinet::geometry::Vec3::zeros(); pos.len()];
    let mut e = vec![0.0; pos.len()];
    // A pair term gets a list built for it at `pos`, as the simulation
    // would pass it.
    let pairs = term.pair_list().map(|spec| {
        let mut l = perinet::neighbors::VerletList::of(spec);
        l.update(pos);
        l
    });
    let ctx = perinet::forces::EvalCtx {
        allow_breaking: false,
        rule: perinet::scene::BreakRule::Perinet,
        want_energy: true,
        pairs: pairs.as_ref(),
    };
    term.add_forces(model, pos, &mut f, &mut e, &ctx);
    (f, e)
}

/// The bond term's force densities at `pos` (nN/nm³), no bond breaking.
pub fn bond_forces(
    model: &perinet::model::Model,
    pos: &[perinet::geometry::Vec3],
) -> Vec<perinet::geometry::Vec3> {
    eval_term(&mut perinet::forces::BondForce, model, pos).0
}

/// `--set` style overrides from string slices.
pub fn sets(s: &[&str]) -> Vec<String> {
    s.iter().map(|x| x.to_string()).collect()
}

/// A straight fiber of `n` nodes along +x from within 1e-6 nm of the
/// origin (σ = 0: every segment is exactly (1, 0, 0)), spacing 1 nm,
/// diameter 1 nm, s0 = inf, [`E_GPA`], [`RHO`], m = 3, no crossovers,
/// 10 steps.
pub fn chain_text(n: usize) -> String {
    chain_text_with(n, E_GPA, RHO_KG_PER_M3, 3.0)
}

/// [`chain_text`] with another modulus (GPa), density (kg/m³) and
/// horizon factor.
pub fn chain_text_with(n: usize, e_gpa: f64, rho_kg_per_m3: f64, horizon_factor: f64) -> String {
    format!(
        r#"
name = "chain"
domain = {{ shape = "box", min_nm = [-1.0, -1.0, -1.0], max_nm = [{len:?}, 1.0, 1.0] }}

[[materials]]
name = "m"
youngs_modulus_gpa = {e_gpa:?}
density_kg_per_m3 = {rho_kg_per_m3:?}
critical_stretch = inf

[[families]]
name = "f"
material = "m"
count = 1
nodes_per_fiber = {n}
spacing_nm = 1.0
diameter_nm = 1.0
sigma = 0.0
direction = [1.0, 0.0, 0.0]
seed_region = {{ shape = "box", min_nm = [0.0, 0.0, 0.0], max_nm = [1.0e-6, 1.0e-6, 1.0e-6] }}

[bonds]
horizon_factor = {horizon_factor:?}
crossover = "decoupled"

[run]
steps = 10
"#,
        len = (n as f64 + 1.0).max(400.0)
    )
}

/// A simple-cubic block of `counts` nodes at 1 nm spacing from the origin,
/// s0 = inf, [`E_GPA`], [`RHO`], horizon factor 3, 10 steps.
pub fn block_text(counts: [usize; 3]) -> String {
    block_text_with(counts, E_GPA, RHO_KG_PER_M3)
}

/// [`block_text`] with another modulus (GPa) and density (kg/m³).
pub fn block_text_with(counts: [usize; 3], e_gpa: f64, rho_kg_per_m3: f64) -> String {
    format!(
        r#"
name = "block"

[[materials]]
name = "m"
youngs_modulus_gpa = {e_gpa:?}
density_kg_per_m3 = {rho_kg_per_m3:?}
critical_stretch = inf

[[blocks]]
name = "b"
material = "m"
origin_nm = [0.0, 0.0, 0.0]
counts = [{}, {}, {}]
spacing_nm = 1.0

[bonds]
horizon_factor = 3.0

[run]
steps = 10
"#,
        counts[0], counts[1], counts[2]
    )
}

/// A valid scene: a 4×3×3 block held at x = 0, pulled at x = 3, with an
/// initial velocity ramp.
pub const PULLED_BLOCK: &str = r#"
name = "input"

[[materials]]
name = "m"
youngs_modulus_gpa = 2.0
density_kg_per_m3 = 1000

[[blocks]]
name = "b"
material = "m"
origin_nm = [0.0, 0.0, 0.0]
counts = [4, 3, 3]
spacing_nm = 1.0

[bonds]
horizon_factor = 2.0

[run]
steps = 5
energy_every = 1

[[boundary]]
name = "left"
kind = "fixed"
region = { shape = "box", min_nm = [-0.5, -0.5, -0.5], max_nm = [0.5, 2.5, 2.5] }

[[boundary]]
name = "right"
kind = "velocity"
velocity_nm_per_ns = [1.0, 0.0, 0.0]
region = { shape = "box", min_nm = [2.5, -0.5, -0.5], max_nm = [3.5, 2.5, 2.5] }

[initial_velocity]
axis = 0
from_nm = 0.0
to_nm = 3.0
velocity_from = [0.0, 0.0, 0.0]
velocity_to = [1.0, 0.0, 0.0]
"#;

/// The LAMMPS executable, or None (then the caller skips) outside CI.
pub fn lmp() -> Option<PathBuf> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let found = match std::env::var_os("PERINET_LMP") {
        Some(p) => {
            let p = PathBuf::from(p);
            assert!(p.is_file(), "PERINET_LMP = {} is not a file", p.display());
            Some(p)
        }
        None => Some(root.join(".venv-lammps/bin/lmp")).filter(|p| p.is_file()),
    };
    if found.is_none() {
        assert!(
            std::env::var("CI").as_deref() != Ok("true"),
            "CI=true but no LAMMPS: set PERINET_LMP (.ci/run does, from validation/lammps.sh)"
        );
        eprintln!("LAMMPS not found (PERINET_LMP unset, no .venv-lammps/bin/lmp): skipped");
    }
    found
}
