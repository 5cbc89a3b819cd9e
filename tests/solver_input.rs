//! Bad values of the solver's scene sections ([bonds], [run], [[boundary]],
//! [initial_velocity], [[blocks]]) are refused with errors that name the
//! field and the value; the CLI refuses them before it creates anything.

use perinet::input::scene::Scene;
use perinet::sim::Simulation;
use perinet::Error;
use std::path::PathBuf;
use std::process::Command;

mod common;

use common::PULLED_BLOCK as BASE;

/// The error of the scene `text` with overrides `sets`: from reading the
/// scene, or else from building the simulation (boundary selections).
fn error_of(text: &str, sets: &[&str]) -> Error {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    match Scene::from_toml_str(text, "input.toml", &sets) {
        Err(e) => e,
        Ok(sc) => match Simulation::from_scene(&sc) {
            Err(e) => e,
            Ok(_) => panic!("scene with {sets:?} was accepted"),
        },
    }
}

/// Asserts an `Error::Invalid` naming `field` with the value `value`.
fn assert_invalid(sets: &[&str], field: &str, value: &str) {
    let e = error_of(BASE, sets);
    let msg = e.to_string();
    match &e {
        Error::Invalid {
            field: f, value: v, ..
        } => {
            assert_eq!(f, field, "{sets:?}: {msg}");
            assert!(
                v.contains(value),
                "{sets:?}: value {v:?}, want {value:?}: {msg}"
            );
        }
        other => panic!("{sets:?}: expected an invalid-value error, got {other:?}"),
    }
    assert!(msg.contains(&format!("`{field}`")), "{msg}");
    assert!(msg.contains(value), "{msg}");
}

#[test]
fn the_base_scene_is_valid_and_runs() {
    let sc = Scene::from_toml_str(BASE, "input.toml", &[]).unwrap();
    let mut sim = Simulation::from_scene(&sc).unwrap();
    assert_eq!(sim.model().len(), 36);
    assert_eq!(sim.bcs().constraints.len(), 2);
    assert_eq!(sim.bcs().constraints[0].nodes.len(), 9);
    assert_eq!(sim.bcs().constraints[1].nodes.len(), 9);
    for _ in 0..5 {
        sim.step(true).unwrap();
    }
}

#[test]
fn bonds_values() {
    assert_invalid(&["bonds.horizon_factor=0.0"], "bonds.horizon_factor", "0");
    assert_invalid(
        &["bonds.horizon_factor=-1.5"],
        "bonds.horizon_factor",
        "-1.5",
    );
    assert_invalid(&["bonds.horizon_factor=nan"], "bonds.horizon_factor", "NaN");
    assert_invalid(
        &["bonds.crossover_distance_nm=-1.25"],
        "bonds.crossover_distance_nm",
        "-1.25",
    );
}

#[test]
fn run_values() {
    assert_invalid(&["run.dt_ns=0.0"], "run.dt_ns", "0");
    assert_invalid(&["run.dt_ns=-2.5e-4"], "run.dt_ns", "-0.00025");
    assert_invalid(&["run.safety_factor=0.0"], "run.safety_factor", "0");
    assert_invalid(&["run.safety_factor=1.5"], "run.safety_factor", "1.5");
    assert_invalid(&["run.energy_every=0"], "run.energy_every", "0");
    assert_invalid(&["run.frames_ns=[1.0, -0.5]"], "run.frames_ns[1]", "-0.5");
    // A safety factor of exactly 1 is allowed.
    assert!(Scene::from_toml_str(BASE, "input.toml", &["run.safety_factor=1.0".into()]).is_ok());
}

#[test]
fn misspelt_or_unknown_run_keys_are_named() {
    // In the text: the parser names the key, with line and column.
    let text = BASE.replace("energy_every = 1", "energy_evry = 1");
    let msg = error_of(&text, &[]).to_string();
    assert!(msg.contains("energy_evry"), "{msg}");
    assert!(msg.contains("input.toml"), "{msg}");
    assert!(msg.contains("line"), "{msg}");
    // Through an override.
    let msg = error_of(BASE, &["run.dtns=1e-5"]).to_string();
    assert!(msg.contains("dtns"), "{msg}");
    // A break rule that does not exist names the value.
    let msg = error_of(BASE, &["run.break_rule=\"lamps\""]).to_string();
    assert!(msg.contains("lamps"), "{msg}");
}

#[test]
fn boundary_values() {
    // kind = "velocity" without a velocity.
    assert_invalid(
        &["boundary.0.kind=\"velocity\""],
        "boundary[0].velocity_nm_per_ns",
        "(missing)",
    );
    // A velocity on a fixed condition.
    assert_invalid(
        &["boundary.0.velocity_nm_per_ns=[1.0, 0.0, 0.0]"],
        "boundary[0].velocity_nm_per_ns",
        "[1.0, 0.0, 0.0]",
    );
    // Unknown group.
    assert_invalid(
        &["boundary.1.groups=[\"b\", \"fibres\"]"],
        "boundary[1].groups",
        "fibres",
    );
    // A known group is fine.
    assert!(
        Scene::from_toml_str(BASE, "input.toml", &["boundary.1.groups=[\"b\"]".into()]).is_ok()
    );
}

#[test]
fn boundary_selecting_no_node_is_named() {
    let e = error_of(
        BASE,
        &["boundary.1.region={ shape = \"box\", min_nm = [10.0, 10.0, 10.0], max_nm = [11.0, 11.0, 11.0] }"],
    );
    let msg = e.to_string();
    assert!(
        matches!(e, Error::Invalid { ref field, .. } if field == "boundary[1].region"),
        "{msg}"
    );
    assert!(msg.contains("selects no node"), "{msg}");
    assert!(msg.contains("`right`"), "{msg}");
    assert!(msg.contains("10.0"), "the region is shown: {msg}");
}

#[test]
fn overlapping_constraints_are_named() {
    // "right" reaches back over x = 0: the nine nodes of "left" are claimed
    // twice.
    let e = error_of(
        BASE,
        &["boundary.1.region={ shape = \"box\", min_nm = [-0.5, -0.5, -0.5], max_nm = [3.5, 2.5, 2.5] }"],
    );
    let msg = e.to_string();
    assert!(
        matches!(e, Error::Invalid { ref field, .. } if field == "boundary[1].region"),
        "{msg}"
    );
    assert!(msg.contains("overlaps"), "{msg}");
    assert!(msg.contains("`right`") && msg.contains("`left`"), "{msg}");
    // A body force may act on constrained nodes (only velocity
    // constraints are exclusive).
    let text = BASE
        .replace("kind = \"velocity\"", "kind = \"body_force\"")
        .replace(
            "velocity_nm_per_ns = [1.0, 0.0, 0.0]",
            "body_force = [1.0, 0.0, 0.0]",
        )
        .replace("min_nm = [2.5, -0.5, -0.5]", "min_nm = [-0.5, -0.5, -0.5]");
    let sc = Scene::from_toml_str(&text, "input.toml", &[]).unwrap();
    let sim = Simulation::from_scene(&sc).unwrap();
    assert_eq!(sim.bcs().body_forces[0].nodes.len(), 36);
}

#[test]
fn initial_velocity_values() {
    assert_invalid(&["initial_velocity.axis=3"], "initial_velocity.axis", "3");
    assert_invalid(
        &["initial_velocity.to_nm=0.0"],
        "initial_velocity.to_nm",
        "0",
    );
    let msg = error_of(BASE, &["initial_velocity.to_nm=0.0"]).to_string();
    assert!(msg.contains("from_nm = 0"), "{msg}");
    assert_invalid(
        &["initial_velocity.velocity_to=[1.0, inf, 0.0]"],
        "initial_velocity.velocity_to",
        "inf",
    );
}

#[test]
fn block_values() {
    assert_invalid(
        &["blocks.0.counts=[4, 0, 3]"],
        "blocks[0].counts",
        "[4, 0, 3]",
    );
    assert_invalid(&["blocks.0.spacing_nm=0.0"], "blocks[0].spacing_nm", "0");
    assert_invalid(&["blocks.0.spacing_nm=-1.0"], "blocks[0].spacing_nm", "-1");
    assert_invalid(
        &["blocks.0.material=\"steel\""],
        "blocks[0].material",
        "steel",
    );
    let msg = error_of(BASE, &["blocks.0.material=\"steel\""]).to_string();
    assert!(
        msg.contains("\"m\""),
        "the known materials are listed: {msg}"
    );
}

fn perinet_run(scene_text: &str, name: &str, extra: &[&str]) -> (std::process::Output, PathBuf) {
    let dir = common::tmp_path(name);
    std::fs::create_dir_all(&dir).unwrap();
    let scene = dir.join("scene.toml");
    std::fs::write(&scene, scene_text).unwrap();
    let out = dir.join("out");
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_perinet"));
    cmd.arg("run")
        .arg(&scene)
        .arg("--out")
        .arg(&out)
        .arg("--quiet");
    for s in extra {
        cmd.arg("--set").arg(s);
    }
    (cmd.output().unwrap(), out)
}

#[test]
fn cli_refuses_bad_scenes_without_creating_outputs() {
    // The base scene runs (so the failures below are the bad values).
    let (o, out) = perinet_run(BASE, "cli_ok", &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(out.join("energy.csv").exists());

    let cases: Vec<(String, Vec<&str>, &str, &str)> = vec![
        (
            BASE.replace("horizon_factor = 2.0", "horizon_factor = -2.0"),
            vec![],
            "cli_horizon",
            "bonds.horizon_factor",
        ),
        (
            BASE.replace("energy_every = 1", "energy_every = 0"),
            vec![],
            "cli_energy_every",
            "run.energy_every",
        ),
        (
            BASE.replace("steps = 5", "steps = 5\ndt_n = 1e-4"),
            vec![],
            "cli_misspelt",
            "dt_n",
        ),
        (
            BASE.to_string(),
            vec!["run.safety_factor=2.0"],
            "cli_set",
            "run.safety_factor",
        ),
        (
            BASE.replace("max_nm = [3.5, 2.5, 2.5]", "max_nm = [30.5, 2.5, 2.5]")
                .replace("min_nm = [2.5, -0.5, -0.5]", "min_nm = [29.5, -0.5, -0.5]"),
            vec![],
            "cli_no_node",
            "boundary[1].region",
        ),
        (
            BASE.to_string(),
            vec!["run.dt_ns=1.0"],
            "cli_dt_above_stable",
            "run.dt_ns",
        ),
    ];
    for (text, sets, name, field) in cases {
        let (o, out) = perinet_run(&text, name, &sets);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{name}: accepted");
        assert_ne!(o.status.code(), Some(0));
        assert!(
            err.contains(field),
            "{name}: stderr does not name {field}: {err}"
        );
        assert!(!out.exists(), "{name}: the output directory was created");
    }
}
