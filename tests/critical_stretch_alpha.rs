//! LAMMPS's critical-stretch rule with α (`bonds.critical_stretch_alpha`,
//! pair_peri_pmb.cpp): s0_i = s00 − α s from the previous evaluation,
//! threshold min(s0_i, s0_j). Checked by hand on two nodes, against the
//! fixed threshold where α cannot matter, and through checkpoints and
//! energy refreshes.
mod common;

use perinet::input::scene::{BreakRule, Scene};
use perinet::sim::Simulation;
use std::path::Path;

/// Two nodes 1 nm apart pulled apart at 1 nm/ns (LAMMPS rule, s00 = 0.3).
fn two_nodes(alpha: f64) -> Scene {
    common::pulled_row("two", 2, 1.325359400733194, 1.5, 40)
        .with(|s| {
            s.bonds.critical_stretch_alpha = alpha;
            s.run.break_rule = BreakRule::Lammps;
        })
        .build()
        .expect("scene")
}

/// Steps two nodes until the bond breaks; (the step it broke in, the
/// stretch after every step from step 0).
fn break_step(alpha: f64) -> (u64, Vec<f64>) {
    let mut sim = Simulation::from_scene(&two_nodes(alpha)).expect("sim");
    let mut s = vec![0.0];
    for _ in 0..40 {
        sim.step(false).expect("step");
        let p = &sim.state().pos;
        s.push((p[1] - p[0]).norm() - 1.0);
        if sim.broken_count() == 1 {
            return (sim.state().step, s);
        }
    }
    panic!("the bond never broke");
}

/// The bond breaks in the first step n whose stretch exceeds
/// s00 − α s_(n−1), the limit the step before left (s_0 = 0 from the
/// set-up evaluation): earlier than the fixed threshold's step 31.
#[test]
fn two_nodes_break_when_the_stretch_passes_the_previous_steps_limit() {
    let (fixed, _) = break_step(0.0);
    assert_eq!(
        fixed, 31,
        "the fixed threshold (lammps_inputs/two_nodes_break)"
    );
    let alpha = 0.5;
    let (n, s) = break_step(alpha);
    let predicted = (1..s.len())
        .find(|&k| s[k] > 0.3 - alpha * s[k - 1])
        .expect("a step passes the limit") as u64;
    assert_eq!(n, predicted, "stretches {s:?}");
    assert!(
        n < fixed,
        "α = {alpha} breaks at step {n}, not before {fixed}"
    );
}

/// An α too small to move s00 by one ulp takes the α loop but gives the
/// fixed threshold's bits: positions, velocities, forces and the broken
/// bonds of the fracture case after every step.
#[test]
fn a_negligible_alpha_gives_the_fixed_thresholds_bits() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("lammps_inputs/bar_fracture/scene.toml");
    let a = Scene::from_file(&path, &[]).expect("scene");
    let b =
        Scene::from_file(&path, &["bonds.critical_stretch_alpha=1e-300".into()]).expect("scene");
    let (mut sa, mut sb) = (
        Simulation::from_scene(&a).unwrap(),
        Simulation::from_scene(&b).unwrap(),
    );
    assert!(sb.stretch_limits().len() == sb.model().len());
    assert!(sa.stretch_limits().is_empty());
    for step in 0..400 {
        sa.step(step % 50 == 0).unwrap();
        sb.step(step % 50 == 0).unwrap();
        assert_eq!(sa.state(), sb.state(), "step {step}");
        assert_eq!(sa.broken_count(), sb.broken_count());
    }
    assert!(sa.broken_count() > 0, "the case breaks bonds");
}

/// Refreshing the energies between steps leaves the limits of the last
/// step: the run is the same bits with and without the refreshes.
#[test]
fn an_energy_refresh_does_not_move_the_limits() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("lammps_inputs/bar_fracture/scene.toml");
    let sets = ["bonds.critical_stretch_alpha=0.25".to_string()];
    let s = Scene::from_file(&path, &sets).expect("scene");
    let (mut a, mut b) = (
        Simulation::from_scene(&s).unwrap(),
        Simulation::from_scene(&s).unwrap(),
    );
    for _ in 0..300 {
        a.step(false).unwrap();
        b.step(false).unwrap();
        b.refresh_energies();
        assert_eq!(a.state(), b.state());
        assert_eq!(a.stretch_limits(), b.stretch_limits());
    }
    assert!(a.broken_count() > 0);
}

/// A checkpoint carries the limits: a run resumed from one continues with
/// the same bits as the run that went on.
#[test]
fn a_checkpoint_keeps_the_limits() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("lammps_inputs/bar_fracture/scene.toml");
    let sets = ["bonds.critical_stretch_alpha=0.25".to_string()];
    let s = Scene::from_file(&path, &sets).expect("scene");
    let mut a = Simulation::from_scene(&s).unwrap();
    for _ in 0..150 {
        a.step(false).unwrap();
    }
    let file = std::env::temp_dir().join(format!("perinet_alpha_{}.ckpt", std::process::id()));
    let meta = perinet::io::checkpoint::CheckpointMeta::of(&a);
    perinet::io::checkpoint::write(&file, &a, &meta).unwrap();
    let mut b = Simulation::from_scene(&s).unwrap();
    perinet::io::checkpoint::read(&file, &mut b).unwrap();
    let _ = std::fs::remove_file(&file);
    assert_eq!(a.stretch_limits(), b.stretch_limits());
    for _ in 0..150 {
        a.step(false).unwrap();
        b.step(false).unwrap();
    }
    assert_eq!(a.state(), b.state());
    assert_eq!(a.broken_count(), b.broken_count());
}
