//! `run.precision = "f32"` (src/forces/bond_f32.rs): the reduced-precision
//! bond term against a hand derivation and against the f64 term, its
//! refusals, its energy ledger, and its determinism (threads, resume).
//! The AVX2 and portable f32 loops are compared byte for byte in
//! tests/simd_twin.rs.

mod common;

use common::{block, chain, model, steps, tmp_path, unbreakable};
use perinet::forces::{BondForce, BondForceF32};
use perinet::geometry::Vec3;
use perinet::scene::{Precision, RunSpec, Scene};
use perinet::sim::Simulation;

/// Relative difference.
fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

#[test]
fn two_node_f32_force_and_energy_match_hand_values() {
    // Two nodes 1 nm apart on a chain (m = 1 partner): c·V = 2 nN/nm³ per
    // unit stretch (tests/solver_physics.rs derives it). Node 1 moved by
    // 0.01 nm along x: s = 0.01, f_0 = c·V·s x̂ = 0.02 x̂, f_1 = −f_0; the
    // energy of each node V·¼·c·V·s²·r0 = (π/4)(1/4)(2)(1e-4).
    let m = model(chain(2));
    let mut pos = m.nodes.position.clone();
    pos[1].x += 0.01;
    let (f, e) = common::eval_term(&mut BondForceF32::new(&m).unwrap(), &m, &pos);
    // f32 has a 24-bit mantissa: r is within 6e-8 of 1.01 nm, and dr = r −
    // r0 = 0.01 nm carries that error, 6e-6 of it, into s.
    assert!(rel(f[0].x, 0.02) < 1e-5, "f0 = {:?}", f[0]);
    assert!(f[0].y == 0.0 && f[0].z == 0.0, "f0 = {:?}", f[0]);
    assert_eq!(f[1], -f[0], "both directions see the same bits");
    let e_hand = std::f64::consts::PI / 4.0 * 0.25 * 2.0 * 1e-4;
    assert!(
        rel(e[0], e_hand) < 2e-5 && e[0] == e[1],
        "{e:?} vs {e_hand}"
    );
    // And it is not the f64 term: f64 is exact to 1e-12 here.
    let (f64f, _) = common::eval_term(&mut BondForce, &m, &pos);
    assert!(rel(f64f[0].x, 0.02) < 1e-12);
    assert!(f[0].x != f64f[0].x, "the f32 term gave the f64 bits");
}

/// The positions of `m` moved by a smooth field of amplitude `a` nm.
fn deformed(m: &perinet::model::Model, a: f64) -> Vec<Vec3> {
    m.nodes
        .position
        .iter()
        .map(|x| {
            x + a * Vec3::new(
                (0.7 * x.y + 0.3 * x.z).sin(),
                (0.5 * x.x - 0.2 * x.z).cos(),
                (0.4 * x.x + 0.6 * x.y).sin(),
            )
        })
        .collect()
}

#[test]
fn f32_forces_are_within_single_precision_of_f64_on_a_block() {
    // A 9³ block, horizon 3 (long rows: the eight-wide path and its
    // four-wide and one-by-one tails), deformed by 2 % of the spacing.
    let m = model(block([9, 9, 9]));
    let pos = deformed(&m, 0.02);
    let (f64f, e64) = common::eval_term(&mut BondForce, &m, &pos);
    let (f32f, e32) = common::eval_term(&mut BondForceF32::new(&m).unwrap(), &m, &pos);
    let fmax = f64f.iter().map(|f| f.norm()).fold(0.0, f64::max);
    let worst = f64f
        .iter()
        .zip(&f32f)
        .map(|(a, b)| (a - b).norm())
        .fold(0.0, f64::max);
    // Each bond's factor carries the f32 error of dr over dr: about
    // 6e-8 · r0 / (s · r0) with s ≈ 1e-2, so 1e-5 of a bond's force; a
    // node's sum of ~100 bonds of either sign stays below 1e-4 of the
    // largest net force. It must also differ: f32 was used.
    eprintln!("block 9³: worst |f32 − f64| {worst:e} of max |f| {fmax:e}");
    assert!(worst < 1e-4 * fmax, "worst {worst:e} of {fmax:e}");
    assert!(worst > 0.0, "f32 gave the f64 forces");
    let (s64, s32): (f64, f64) = (e64.iter().sum(), e32.iter().sum());
    assert!(rel(s32, s64) < 1e-5, "energy {s32} vs {s64}");
}

#[test]
fn f32_with_the_alpha_rule_is_refused_naming_the_field() {
    let err = block([3, 3, 3])
        .with(|s| {
            s.bonds.critical_stretch_alpha = 0.25;
            s.run.precision = Precision::F32;
        })
        .build()
        .unwrap_err()
        .to_string();
    assert!(err.contains("run.precision"), "{err}");
    assert!(err.contains("critical_stretch_alpha = 0.25"), "{err}");
}

#[test]
fn f32_parameters_out_of_range_are_refused() {
    // E = 1e-40 GPa: c·ν·V_j is far below f32's smallest normal number.
    let sc = block([3, 3, 3])
        .with(|s| {
            s.materials[0] = unbreakable("m", 1e-40, 1000.0);
            s.run.precision = Precision::F32;
        })
        .build()
        .unwrap();
    let err = Simulation::from_scene(&sc)
        .err()
        .expect("refused")
        .to_string();
    assert!(err.contains("run.precision"), "{err}");
    assert!(err.contains("does not fit f32"), "{err}");
    assert!(err.contains("c*nu*V_j"), "{err}");
}

/// [`common::pulled_block`] for `n` steps in `precision`.
fn pulled_block(precision: Precision, n: u64) -> Scene {
    common::pulled_block()
        .with(|s| {
            s.run = RunSpec {
                precision,
                energy_every: 10,
                ..steps(n)
            };
        })
        .build()
        .unwrap()
}

/// Runs `scene` with `threads` threads into a fresh directory: the
/// directory and the summary.
fn run(scene: &Scene, name: &str, threads: usize) -> (std::path::PathBuf, serde_json::Value) {
    let out = tmp_path(name);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        perinet::run::run_scene(
            scene,
            &perinet::run::RunOptions {
                out: out.clone(),
                ..Default::default()
            },
        )
    })
    .unwrap();
    let summary = std::fs::read_to_string(out.join("summary.json")).unwrap();
    (out, serde_json::from_str(&summary).unwrap())
}

#[test]
fn f32_run_breaks_bonds_conserves_energy_and_is_deterministic() {
    let sc = pulled_block(Precision::F32, 400);
    let (a, sa) = run(&sc, "f32_t1", 1);
    let (b, _) = run(&sc, "f32_t2", 2);
    let broken = sa["broken_bonds"].as_u64().unwrap();
    assert!(broken > 100, "only {broken} bonds broke");
    assert_eq!(sa["energy_conserved"], true, "{sa}");
    for f in ["energy.csv", "dump.lammpstrj"] {
        let (x, y) = (
            std::fs::read(a.join(f)).unwrap(),
            std::fs::read(b.join(f)).unwrap(),
        );
        assert!(!x.is_empty() && x == y, "{f}: 1 and 2 threads differ");
    }
    // The same scene in f64: the same physics within f32's error, but not
    // the same bits.
    let (_, s64) = run(&pulled_block(Precision::F64, 400), "f64_t2", 2);
    let b64 = s64["broken_bonds"].as_u64().unwrap();
    let diff = (broken as f64 - b64 as f64).abs() / b64 as f64;
    eprintln!("pulled block: broken f32 {broken}, f64 {b64}; {sa}");
    assert!(diff < 0.05, "broken bonds f32 {broken}, f64 {b64}");
}
