//! Scenes (built in code) and small helpers shared by the integration tests (each test
//! file that needs them declares `mod common;`).
#![allow(dead_code)]

use perinet::base::geometry::Vec3;
use perinet::input::scene::{
    BlockSpec, BondsSpec, Crossover, FamilySpec, InitialVelocitySpec, MaterialSpec, RegionSpec,
    RunSpec, Scene, SceneBuilder,
};
use perinet::model::Model;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Young's modulus of the test chains, GPa.
pub const E_GPA: f64 = 2.0;
/// Density of the test chains, kg/m³, as the scenes give it.
pub const RHO_KG_PER_M3: f64 = 1000.0;
/// Density of the test chains, fg/nm³ (1e-6).
pub const RHO: f64 = perinet::base::units::density_from_kg_per_m3(RHO_KG_PER_M3);

/// Evaluates one force term at `pos` without breaking bonds: (force
/// densities nN/nm³, node energies aJ).
pub fn eval_term(
    term: &mut dyn perinet::physics::forces::ForceTerm,
    model: &Model,
    pos: &[Vec3],
) -> (Vec<Vec3>, Vec<f64>) {
    let mut states = perinet::physics::forces::bond_states(model, false);
    eval_term_in(term, model, &mut states, pos)
}

/// [`eval_term`] with the bonds broken as in `states` (the model's).
pub fn eval_term_in(
    term: &mut dyn perinet::physics::forces::ForceTerm,
    model: &Model,
    states: &mut perinet::model::BondStates,
    pos: &[Vec3],
) -> (Vec<Vec3>, Vec<f64>) {
    let mut f = vec![Vec3::zeros(); pos.len()];
    let mut e = vec![0.0; pos.len()];
    // A pair term gets a list built for it at `pos`, as the simulation
    // would pass it.
    let pairs = term.pair_list().map(|spec| {
        let mut l = perinet::base::neighbors::VerletList::of(spec);
        l.update(pos);
        l
    });
    let ctx = perinet::physics::forces::EvalCtx {
        allow_breaking: false,
        rule: perinet::input::scene::BreakRule::Perinet,
        want_energy: true,
        pairs: pairs.as_ref(),
    };
    term.add_forces((model, states), pos, &mut f, &mut e, &ctx);
    (f, e)
}

/// The bond term at `pos`, no bond breaking: (force densities nN/nm³,
/// node energies aJ).
pub fn bond_eval(model: &Model, pos: &[Vec3]) -> (Vec<Vec3>, Vec<f64>) {
    eval_term(&mut perinet::physics::forces::BondForce, model, pos)
}

/// The bond term's force densities at `pos` (nN/nm³), no bond breaking.
pub fn bond_forces(model: &Model, pos: &[Vec3]) -> Vec<Vec3> {
    bond_eval(model, pos).0
}

/// `got` is `want` within `tol` of |want| plus `abs` (panics naming
/// `what`, both vectors and the relative error).
pub fn assert_vec_close_abs(got: &Vec3, want: &Vec3, tol: f64, abs: f64, what: &str) {
    let err = (got - want).norm();
    assert!(
        err <= tol * want.norm() + abs,
        "{what}: got {got:?}, want {want:?} (relative error {:e})",
        err / want.norm()
    );
}

/// `got` is `want` within `tol` of |want|.
pub fn assert_vec_close(got: &Vec3, want: &Vec3, tol: f64, what: &str) {
    assert_vec_close_abs(got, want, tol, 0.0, what)
}

/// A file of the crate, by its path from the crate's root.
pub fn manifest(p: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(p)
}

/// A place for a test's outputs, `CARGO_TARGET_TMPDIR/<test>_<name>`
/// (`<test>` the test file's name), removed if it exists and not created.
pub fn tmp_path(name: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("{}_{name}", env!("CARGO_CRATE_NAME")));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// [`tmp_path`], created empty.
pub fn tmp_dir(name: &str) -> PathBuf {
    let d = tmp_path(name);
    std::fs::create_dir_all(&d).expect("a temporary directory");
    d
}

/// Runs the `perinet` binary with `args` in the directory `dir`.
pub fn perinet(args: &[&str], dir: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_perinet"))
        .current_dir(dir)
        .args(args)
        .output()
        .expect("the perinet binary runs")
}

/// Makes the checksum of checkpoint bytes right again after an edit: the
/// last 8 bytes are the FNV-1a 64 of all before them (src/io/checkpoint.rs).
pub fn resum_checkpoint(bytes: &mut [u8]) {
    let n = bytes.len() - 8;
    let sum = perinet::io::checkpoint::fnv1a64(&bytes[..n]);
    bytes[n..].copy_from_slice(&sum.to_le_bytes());
}

/// `--set` style overrides from string slices.
pub fn sets(s: &[&str]) -> Vec<String> {
    s.iter().map(|x| x.to_string()).collect()
}

/// A material named `name` that never breaks (s0 = inf), of modulus
/// `e_gpa` (GPa) and density `rho_kg_per_m3` (kg/m³).
pub fn unbreakable(name: &str, e_gpa: f64, rho_kg_per_m3: f64) -> MaterialSpec {
    MaterialSpec {
        critical_stretch: f64::INFINITY,
        ..MaterialSpec::new(name, e_gpa, rho_kg_per_m3)
    }
}

/// The box of edges `edges_nm` from the corner `min_nm` (a seed box).
pub fn seed_box(min_nm: [f64; 3], edges_nm: [f64; 3]) -> RegionSpec {
    RegionSpec::box_nm(
        min_nm,
        [
            min_nm[0] + edges_nm[0],
            min_nm[1] + edges_nm[1],
            min_nm[2] + edges_nm[2],
        ],
    )
}

/// A straight fiber of `n` nodes along +x from within 1e-6 nm of the
/// origin (σ = 0: every segment is exactly (1, 0, 0)), spacing 1 nm,
/// diameter 1 nm, s0 = inf, [`E_GPA`], [`RHO`], m = 3, no crossovers,
/// 10 steps.
pub fn chain(n: usize) -> SceneBuilder {
    chain_with(n, E_GPA, RHO_KG_PER_M3, 3.0)
}

/// [`chain`] with another modulus (GPa), density (kg/m³) and horizon
/// factor.
pub fn chain_with(n: usize, e_gpa: f64, rho_kg_per_m3: f64, horizon_factor: f64) -> SceneBuilder {
    let len = (n as f64 + 1.0).max(400.0);
    Scene::builder("chain")
        .domain(RegionSpec::box_nm([-1.0; 3], [len, 1.0, 1.0]))
        .material(unbreakable("m", e_gpa, rho_kg_per_m3))
        .family(
            FamilySpec::straight("f")
                .material("m")
                .nodes_per_fiber(n)
                .spacing_nm(1.0)
                .diameter_nm(1.0)
                .direction([1.0, 0.0, 0.0])
                .seed_region(RegionSpec::box_nm([0.0; 3], [1.0e-6; 3])),
        )
        .bonds(BondsSpec {
            horizon_factor,
            crossover: Crossover::Decoupled,
            ..BondsSpec::default()
        })
        .with_run(steps(10))
}

/// The model of a built scene (panics if the scene or the model is
/// refused).
pub fn model(scene: SceneBuilder) -> Model {
    let scene = scene
        .build()
        .unwrap_or_else(|e| panic!("scene refused: {e}"));
    Model::from_scene(&scene).unwrap_or_else(|e| panic!("no model: {e}"))
}

/// Run control of `n` steps, every other key at its default.
pub fn steps(n: u64) -> RunSpec {
    RunSpec {
        steps: Some(n),
        ..RunSpec::default()
    }
}

/// A simple-cubic block of `counts` nodes at 1 nm spacing from the origin,
/// s0 = inf, [`E_GPA`], [`RHO`], horizon factor 3, 10 steps.
pub fn block(counts: [usize; 3]) -> SceneBuilder {
    block_with(counts, E_GPA, RHO_KG_PER_M3)
}

/// A 10³ [`block`], horizon 3.015 (up to 122 partners a node), s0 = 0.02,
/// the x < 0.5 face held and the x > 8.5 face pulled at 40 nm/ns: bonds
/// break from about step 100 on.
pub fn pulled_block() -> SceneBuilder {
    use perinet::input::scene::BoundarySpec;
    block([10, 10, 10])
        .with(|s| {
            s.materials[0].critical_stretch = 0.02;
            s.bonds.horizon_factor = 3.015;
        })
        .boundary(BoundarySpec::fixed(
            "held",
            RegionSpec::box_nm([-0.5; 3], [0.5, 9.5, 9.5]),
        ))
        .boundary(BoundarySpec::velocity(
            "pull",
            RegionSpec::box_nm([8.5, -0.5, -0.5], [9.5, 9.5, 9.5]),
            [40.0, 0.0, 0.0],
        ))
}

/// [`block`] with another modulus (GPa) and density (kg/m³).
pub fn block_with(counts: [usize; 3], e_gpa: f64, rho_kg_per_m3: f64) -> SceneBuilder {
    Scene::builder("block")
        .material(unbreakable("m", e_gpa, rho_kg_per_m3))
        .block(BlockSpec::new("b", "m", [0.0; 3], counts, 1.0))
        .with_run(steps(10))
}

/// A row of `n` nodes along x at 1 nm spacing from the origin (node
/// volume 1 nm³) whose first two nodes are pulled apart at 1 nm/ns (the
/// initial velocity −0.5 nm/ns at x = 0 to 0.5 at x = 1, 0.5 beyond):
/// modulus `e_gpa`, density 1 fg/nm³, s0 = 0.3, horizon factor
/// `horizon_factor`, `steps` steps of 0.01 ns.
pub fn pulled_row(
    name: &str,
    n: usize,
    e_gpa: f64,
    horizon_factor: f64,
    steps: u64,
) -> SceneBuilder {
    Scene::builder(name)
        .material(MaterialSpec::new("m", e_gpa, 1e9))
        .block(BlockSpec::new("b", "m", [0.0; 3], [n, 1, 1], 1.0))
        .bonds(BondsSpec {
            horizon_factor,
            ..BondsSpec::default()
        })
        .with_run(RunSpec {
            steps: Some(steps),
            dt_ns: Some(0.01),
            ..RunSpec::default()
        })
        .initial_velocity(InitialVelocitySpec::ramp(
            0,
            0.0,
            1.0,
            [-0.5, 0.0, 0.0],
            [0.5, 0.0, 0.0],
        ))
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

/// The hostile probe's `tiny.toml` (215 nodes on 8 fibers, contact, a
/// fixed and a velocity boundary): 400 steps, rows every 20, dump frames
/// every 50, checkpoints every 100; its ledger holds over the 400 steps
/// (residual ratio 0.4 %), not over its first 200 (1.44 %).
pub const TINY: &str = r#"name = "tiny"
seed = 1
domain = { shape = "box", min_nm = [0.0, 0.0, 0.0], max_nm = [40.0, 20.0, 5.0] }

[[materials]]
name = "polymer"
youngs_modulus_gpa = 1.5
density_kg_per_m3 = 1200
critical_stretch = 0.3

[[families]]
name = "x"
material = "polymer"
count = 8
nodes_per_fiber = 30
spacing_nm = 1.5
diameter_nm = 0.5
sigma = 0.15
beta = 0.01
direction_mode = "fixed"
direction = [1.0, 0.0, 0.0]
seed_region = { shape = "box", min_nm = [0.0, 0.0, 0.0], max_nm = [2.0, 20.0, 5.0] }
seed_distribution = "uniform"

[contact]
range_nm = 1.0

[run]
steps = 400
energy_every = 20
checkpoint_every = 100
dump_every = 50

[[boundary]]
name = "left"
kind = "fixed"
region = { shape = "box", min_nm = [-1.0, -1.0, -1.0], max_nm = [4.0, 21.0, 6.0] }

[[boundary]]
name = "right"
kind = "velocity"
velocity_nm_per_ns = [50.0, 0.0, 0.0]
region = { shape = "box", min_nm = [30.0, -1.0, -1.0], max_nm = [41.0, 21.0, 6.0] }
"#;

/// The probe's 6³ PMB block (216 nodes, 6872 bonds, s0 = 10, an initial
/// velocity ramp ±1 nm/ns along x); its stable step is 7.79e-4 ns
/// (tests/run_trust.rs, tests/cli_exit_codes.rs).
pub const PROBE_BLOCK: &str = r#"name = "blk"
seed = 1
[[materials]]
name = "m"
youngs_modulus_gpa = 1.5
density_kg_per_m3 = 1200
critical_stretch = 10.0
[[blocks]]
name = "b"
material = "m"
origin_nm = [0.0, 0.0, 0.0]
counts = [6, 6, 6]
spacing_nm = 1.0
[run]
steps = 300
energy_every = 10
checkpoint_every = 100
dump_every = 100
[initial_velocity]
axis = 0
from_nm = 0.0
to_nm = 5.0
velocity_from = [-1.0, 0.0, 0.0]
velocity_to = [1.0, 0.0, 0.0]
"#;
