//! The AVX2 bond loop (forces/bond_avx2.rs) and the portable loop
//! (forces/bond.rs) promise the same bits. Each process picks its loop once
//! (`PERINET_PORTABLE` set: portable), so the check runs the CLI twice on a
//! scene whose bonds break (the break path of both loops), with contact and
//! van der Waals on, and compares the outputs byte for byte.

use std::path::Path;
use std::process::Command;

fn run(out: &Path, portable: bool) {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_perinet"));
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/test1_stretch_vdw.toml");
    cmd.arg("run")
        .arg(&scene)
        .arg("--out")
        .arg(out)
        .args(["--steps", "200", "--quiet", "--threads", "2"])
        .args([
            "--set",
            "run.energy_every=10",
            "--set",
            "run.dump_every=100",
        ]);
    if portable {
        cmd.env("PERINET_PORTABLE", "1");
    } else {
        cmd.env_remove("PERINET_PORTABLE");
    }
    let st = cmd.status().unwrap();
    assert!(st.success(), "run failed: {st}");
}

#[test]
fn portable_and_avx2_bond_loops_give_the_same_bits() {
    let base = std::env::temp_dir().join(format!("perinet_simd_twin_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&base);
    let (a, b) = (base.join("default"), base.join("portable"));
    run(&a, false);
    run(&b, true);
    for f in ["energy.csv", "dump.lammpstrj"] {
        let (x, y) = (
            std::fs::read(a.join(f)).unwrap(),
            std::fs::read(b.join(f)).unwrap(),
        );
        assert!(!x.is_empty(), "{f} is empty");
        assert!(x == y, "{f} differs between the AVX2 and the portable loop");
    }
    // Bonds broke, so the break path of both loops ran.
    let summary = std::fs::read_to_string(a.join("summary.json")).unwrap();
    let v: serde_json::Value = serde_json::from_str(&summary).unwrap();
    let broken = v["broken_bonds"].as_u64();
    assert!(broken.is_some_and(|n| n > 0), "no bond broke: {summary}");
    let _ = std::fs::remove_dir_all(&base);
}
