//! The bond loop on AVX2 lanes and on portable lanes (forces/bond_avx2.rs,
//! forces/bond_kernel.rs) promise the same bits. Each process picks its
//! backend once (`PERINET_PORTABLE` set: portable), so each check runs the
//! CLI twice on a scene whose bonds break (the break path of both) and
//! compares the outputs byte for byte: Test 1 with contact and van der
//! Waals on (short rows) under every break rule and under LAMMPS's α rule,
//! and a pulled block (long rows) under the fixed threshold and the α rule.

mod common;

use std::path::Path;
use std::process::Command;

fn run(scene: &Path, out: &Path, portable: bool, sets: &[&str]) {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_perinet"));
    cmd.arg("run")
        .arg(scene)
        .arg("--out")
        .arg(out)
        .args(["--quiet", "--threads", "2", "--steps", "200"])
        .args([
            "--set",
            "run.energy_every=10",
            "--set",
            "run.dump_every=100",
        ]);
    for s in sets {
        cmd.args(["--set", s]);
    }
    if portable {
        cmd.env("PERINET_PORTABLE", "1");
    } else {
        cmd.env_remove("PERINET_PORTABLE");
    }
    let st = cmd.status().unwrap();
    assert!(st.success(), "run failed: {st}");
}

/// Runs `scene` with the AVX2 and the portable loops and compares.
fn twins(name: &str, scene: &Path, sets: &[&str]) {
    let base = common::tmp_path(name);
    let (a, b) = (base.join("default"), base.join("portable"));
    run(scene, &a, false, sets);
    run(scene, &b, true, sets);
    for f in ["energy.csv", "dump.lammpstrj"] {
        let (x, y) = (
            std::fs::read(a.join(f)).unwrap(),
            std::fs::read(b.join(f)).unwrap(),
        );
        assert!(!x.is_empty(), "{f} is empty");
        assert!(
            x == y,
            "{name}: {f} differs between the AVX2 and the portable loop"
        );
    }
    // Bonds broke, so the break path of both loops ran.
    let summary = std::fs::read_to_string(a.join("summary.json")).unwrap();
    let v: serde_json::Value = serde_json::from_str(&summary).unwrap();
    let broken = v["broken_bonds"].as_u64();
    assert!(
        broken.is_some_and(|n| n > 0),
        "{name}: no bond broke: {summary}"
    );
    let _ = std::fs::remove_dir_all(&base);
}

#[test]
fn portable_and_avx2_bond_loops_give_the_same_bits() {
    let scene = common::manifest("scenes/test1_stretch_vdw.toml");
    twins("f64", &scene, &[]);
    // The loop is compiled once per (break rule bpm, energies, breaking)
    // combination and rule: the other rules too.
    twins("f64_bpm", &scene, &["run.break_rule=\"bpm\""]);
    twins("f64_lammps", &scene, &["run.break_rule=\"lammps\""]);
    twins("alpha", &scene, &ALPHA);
}

/// LAMMPS's α rule, in LAMMPS's breaking order.
const ALPHA: [&str; 2] = [
    "bonds.critical_stretch_alpha=5",
    "run.break_rule=\"lammps\"",
];

#[test]
fn portable_and_avx2_bond_loops_give_the_same_bits_on_long_rows() {
    // Up to 122 partners a node, bonds breaking (common::pulled_block).
    let scene = common::pulled_block();
    let dir = common::tmp_dir("block_scene");
    let path = dir.join("block.toml");
    std::fs::write(&path, scene.build().unwrap().to_toml().unwrap()).unwrap();
    twins("block_f64", &path, &[]);
    twins("block_alpha", &path, &ALPHA);
}
