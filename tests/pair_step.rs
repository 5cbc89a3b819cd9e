//! The stable step with the pair terms (`Simulation::stable_dt_pairs`,
//! `summary.json` `stable_dt_pairs` and `dt_above_pair_limit`): the bound
//! the adaptive step starts from, and the warning flag of a fixed step
//! above it (a run at the bonds' step of Test 1 with van der Waals loses
//! its energy).

mod common;

use perinet::input::scene::Scene;
use perinet::io::run::{run_scene, RunOptions};
use perinet::sim::{Simulation, StepLimit};

/// Test 1 with van der Waals, 8 + 8 fibers, as LAMMPS expresses it
/// (decoupled crossovers, no contact), with `extra` overrides.
fn membrane(extra: &[&str]) -> Scene {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let base = [
        "families.0.count=8",
        "families.1.count=8",
        "bonds.crossover=\"decoupled\"",
        "contact.enabled=false",
    ];
    let sets: Vec<String> = base.iter().chain(extra).map(|s| s.to_string()).collect();
    Scene::from_file(&root.join("scenes/test1_stretch_vdw.toml"), &sets).unwrap()
}

#[test]
fn the_adaptive_step_starts_at_the_safety_factor_times_the_pair_bound() {
    let sc = membrane(&[]);
    let sim = Simulation::from_scene(&sc).unwrap();
    let bound = sim
        .stable_dt_pairs()
        .expect("van der Waals has a pair list");
    assert!(sim.adaptive());
    // The pairs, not the bonds, bound this membrane's step.
    assert!(
        bound < 0.5 * sim.stable_dt(),
        "{bound} against {}",
        sim.stable_dt()
    );
    if sim.dt_limit() == StepLimit::Pairs {
        assert_eq!(sim.dt(), sc.run.safety_factor * bound);
    } else {
        assert!(sim.dt() <= sc.run.safety_factor * bound);
    }
}

#[test]
fn no_pair_terms_no_pair_bound() {
    let sc = membrane(&["vdw.enabled=false"]);
    let sim = Simulation::from_scene(&sc).unwrap();
    assert_eq!(sim.stable_dt_pairs(), None);
}

/// A fixed step at the bonds' bound is flagged in the summary, and its
/// run loses energy; a fixed step under the pair bound is not flagged and
/// keeps it.
#[test]
fn a_fixed_step_above_the_pair_bound_is_flagged_and_loses_energy() {
    let sc = membrane(&["run.adaptive_dt=false", "run.duration_ns=0.4"]);
    let sim = Simulation::from_scene(&sc).unwrap();
    let bound = sim.stable_dt_pairs().unwrap();
    assert!(sim.dt() > 1.4 * bound, "dt {} bound {bound}", sim.dt());
    let opts = |name: &str| RunOptions {
        out: common::tmp_path(name),
        ..RunOptions::default()
    };
    let above = run_scene(&sc, &opts("above")).unwrap();
    assert!(above.dt_above_pair_limit);
    assert_eq!(above.stable_dt_pairs, Some(bound));
    assert!(!above.energy_conserved, "ratio {}", above.residual_ratio);

    let dt = 0.35 * bound;
    let below_sc = membrane(&[
        "run.adaptive_dt=false",
        "run.duration_ns=0.4",
        &format!("run.dt_ns={dt}"),
    ]);
    let below = run_scene(&below_sc, &opts("below")).unwrap();
    assert!(!below.dt_above_pair_limit);
    assert!(below.energy_conserved, "ratio {}", below.residual_ratio);
}

/// `perinet run` and `perinet export-lammps` warn on stderr of a fixed
/// step above the pair bound (the run even when quiet), and not below it.
#[test]
fn run_and_export_warn_of_a_fixed_step_above_the_pair_bound() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let scene = root.join("scenes/test1_stretch_vdw.toml");
    let sets = [
        "families.0.count=8",
        "families.1.count=8",
        "bonds.crossover=\"decoupled\"",
        "contact.enabled=false",
        "run.adaptive_dt=false",
        "run.break_rule=\"lammps\"",
    ];
    let perinet = |cmd: &str, out: &std::path::Path, extra: &[&str]| {
        let mut c = std::process::Command::new(env!("CARGO_BIN_EXE_perinet"));
        c.arg(cmd).arg(&scene).arg("--out").arg(out);
        if cmd == "run" {
            c.args(["--steps", "2", "--quiet"]);
        }
        for s in sets.iter().chain(extra) {
            c.arg("--set").arg(s);
        }
        let o = c.output().expect("perinet runs");
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8_lossy(&o.stderr).into_owned()
    };
    let warned = "times the stable step with the pair terms at step 0";
    let err = perinet("run", &common::tmp_path("warn_run"), &[]);
    assert!(err.contains(warned), "{err}");
    let err = perinet("export-lammps", &common::tmp_path("warn_export"), &[]);
    assert!(
        err.contains("the deck's timestep") && err.contains(warned),
        "{err}"
    );
    let err = perinet("run", &common::tmp_path("nowarn_run"), &["run.dt_ns=3e-4"]);
    assert!(!err.contains(warned), "{err}");
    let err = perinet(
        "export-lammps",
        &common::tmp_path("nowarn_export"),
        &["run.dt_ns=3e-4"],
    );
    assert!(!err.contains(warned), "{err}");
}
