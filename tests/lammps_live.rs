//! perinet against LAMMPS run live (not a committed reference): the unit
//! conversion of the export checked against LAMMPS's own definition of
//! temperature.
//!
//! LAMMPS is `$PERINET_LMP`, else the pinned wheel that
//! `validation/lammps.sh` installs into `.venv-lammps/`. Without either the
//! test says so and passes, except under CI (`CI=true`), where a missing
//! LAMMPS fails it.

use perinet::input::scene::{
    BlockSpec, BondsSpec, BoundarySpec, BreakRule, InitialVelocitySpec, MaterialSpec, RegionSpec,
    RunSpec, Scene,
};
mod common;

use common::lmp;
use perinet::base::units::{from_nano, lammps_temperature_k, to_nano, Quantity};

/// A free 5×4×3 PMB block at 1 nm spacing (node volume 1 nm³), 1200 kg/m³,
/// with a velocity field that varies along x (so it vibrates and its
/// kinetic energy changes), a net momentum, and a body force density on
/// its last layer (`fix addforce`: its work is part of the kinetic energy,
/// so its conversion is checked too).
fn scene() -> Scene {
    Scene::builder("temp_check")
        .material(MaterialSpec {
            critical_stretch: f64::INFINITY,
            ..MaterialSpec::new("m", 1.5, 1200.0)
        })
        .block(BlockSpec::new("b", "m", [0.0; 3], [5, 4, 3], 1.0))
        .bonds(BondsSpec {
            horizon_factor: 3.015,
            ..BondsSpec::default()
        })
        .with_run(RunSpec {
            steps: Some(200),
            dt_ns: Some(2.0e-4),
            energy_every: 10,
            break_rule: BreakRule::Lammps,
            ..RunSpec::default()
        })
        .initial_velocity(InitialVelocitySpec::ramp(
            0,
            0.0,
            4.0,
            [20.0, 5.0, -3.0],
            [-10.0, 0.0, 8.0],
        ))
        .boundary(BoundarySpec::body_force(
            "push",
            RegionSpec::box_nm([3.5, -0.5, -0.5], [4.5, 3.5, 2.5]),
            [0.0, 1.0e-4, 0.0],
        ))
        .build()
        .expect("scene")
}

/// Attojoule in joule (the SI prefix atto = 1e-18): perinet's energy unit.
const J_PER_AJ: f64 = 1e-18;

/// Boltzmann's constant, J/K: CODATA 2006, the value LAMMPS's units nano
/// `force->boltz` = 0.013806504 zJ/K is made from (src/update.cpp).
const K_B_J_PER_K: f64 = 1.3806504e-23;

/// LAMMPS's `temp` of the exported deck against perinet's kinetic energy.
/// LAMMPS's compute temp gives T = Σ m_i v_i² / (dof k_B)
/// (src/compute_temp.cpp), dof = 3N − 3 (its default `extra_dof` removes
/// the 3 of the centre of mass; the deck has no fix that removes more).
/// Its m_i is the node's density (atom_style peri's rmass), the mass of
/// 1 nm³ of the node's material, so with perinet's KE = Σ ½ ρ_i V_i v_i²
/// (aJ) and one node volume V: T = 2 (KE/V) / (dof k_B), here in SI (KE
/// in J by the prefix alone, k_B in J/K), independent of
/// `perinet::base::units`. An export whose densities are not true ag/nm³ (the
/// old fg numbers) misses by 1000; `units::lammps_temperature_k` of the
/// energy `to_nano` gives is checked to be the same T.
#[test]
fn lammps_temperature_of_the_export_is_perinets_kinetic_energy() {
    let Some(lmp) = lmp() else { return };
    let dir = std::env::temp_dir().join(format!("perinet_temp_check_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let scene = scene();
    let sim = perinet::sim::Simulation::from_scene(&scene).expect("builds");
    let n = sim.model().len();
    let vol = sim.model().nodes.volume[0];
    assert!(sim.model().nodes.volume.iter().all(|&v| v == vol) && vol == 1.0);
    let ex = perinet::interop::lammps::export(&scene, &sim, false).expect("expressible");
    std::fs::write(dir.join("in.lammps"), &ex.deck).unwrap();
    std::fs::write(dir.join("data.peri"), &ex.data).unwrap();
    let status = std::process::Command::new(&lmp)
        .args(["-in", "in.lammps", "-log", "log.lammps", "-screen", "none"])
        .current_dir(&dir)
        .status()
        .unwrap_or_else(|e| panic!("cannot start {}: {e}", lmp.display()));
    assert!(
        status.success(),
        "LAMMPS failed: {}",
        dir.join("log.lammps").display()
    );
    let thermo = perinet::verify::validate::read_thermo(&dir.join("log.lammps")).unwrap();
    let out = dir.join("perinet");
    perinet::io::run::run_scene(
        &scene,
        &perinet::io::run::RunOptions {
            out: out.clone(),
            ..Default::default()
        },
    )
    .expect("runs");
    let csv = std::fs::read_to_string(out.join("energy.csv")).unwrap();
    let dof = (3 * n - 3) as f64;
    let (mut compared, mut worst, mut units_worst) = (0, 0.0f64, 0.0f64);
    let (mut ke_worst, mut t_range) = (0.0f64, (f64::INFINITY, 0.0f64));
    for l in csv.lines().skip(1) {
        let f: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
        let (step, kinetic_aj) = (f[0] as u64, f[2]);
        let row = &thermo[&step];
        let col = |name: &str| row.iter().find(|c| c.0 == name).unwrap().1;
        // LAMMPS's "mass" is the density: its KE is perinet's over V.
        let t_si = 2.0 * (kinetic_aj * J_PER_AJ / vol) / (dof * K_B_J_PER_K);
        let t_lammps = col("Temp");
        worst = worst.max((t_si - t_lammps).abs() / t_lammps);
        let t_units = lammps_temperature_k(to_nano(Quantity::Energy, kinetic_aj) / vol, dof);
        units_worst = units_worst.max((t_units - t_si).abs() / t_si);
        // LAMMPS's own ke (½ dof k_B T) back in aJ is perinet's kinetic.
        let ke_back = from_nano(Quantity::Energy, col("KinEng")) * vol;
        ke_worst = ke_worst.max((ke_back - kinetic_aj).abs() / kinetic_aj);
        t_range = (t_range.0.min(t_lammps), t_range.1.max(t_lammps));
        compared += 1;
    }
    assert_eq!(compared, 21, "thermo rows at steps 0, 10, ..., 200");
    println!(
        "{n} nodes, dof {dof}: LAMMPS temp {:.6e}..{:.6e} K, largest relative difference from 2KE/(dof k_B) {worst:.3e}",
        t_range.0, t_range.1
    );
    // The two codes integrate the same equations: measured 1.5e-14.
    assert!(
        worst <= 1e-9,
        "LAMMPS's temperature differs from 2KE/(dof k_B) by {worst:e} of itself"
    );
    assert!(
        units_worst <= 1e-12,
        "units::lammps_temperature_k: {units_worst:e}"
    );
    assert!(
        ke_worst <= 1e-9,
        "LAMMPS's ke in aJ differs by {ke_worst:e}"
    );
    // The block vibrates: the temperature is not constant.
    assert!(t_range.1 > t_range.0 * 1.01, "{t_range:?}");
    let _ = std::fs::remove_dir_all(&dir);
}
