//! perinet against committed LAMMPS outputs (validation/reference/), so
//! that the comparison runs without LAMMPS installed. Each case's deck and
//! scene are in lammps_inputs/<case>/.
use perinet::{run, scene::Scene};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

type Frames = BTreeMap<u64, Vec<BTreeMap<String, f64>>>;

/// Parses a LAMMPS `dump custom` text file: step → atoms sorted by id →
/// column → value.
fn read_dump(path: &Path) -> Frames {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut out = Frames::new();
    for frame in text.split("ITEM: TIMESTEP\n").skip(1) {
        let lines: Vec<&str> = frame.lines().collect();
        let step: u64 = lines[0].trim().parse().expect("step");
        let n: usize = lines[2].trim().parse().expect("atom count");
        let cols: Vec<String> = lines[7]
            .split_whitespace()
            .skip(2)
            .map(String::from)
            .collect();
        let mut atoms: Vec<BTreeMap<String, f64>> = lines[8..8 + n]
            .iter()
            .map(|l| {
                cols.iter()
                    .cloned()
                    .zip(
                        l.split_whitespace()
                            .map(|v| v.parse::<f64>().expect("number")),
                    )
                    .collect()
            })
            .collect();
        atoms.sort_by(|a, b| a["id"].total_cmp(&b["id"]));
        out.insert(step, atoms);
    }
    out
}

fn case_dir(case: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("lammps_inputs")
        .join(case)
}

#[test]
fn two_nodes_break_in_the_same_step_as_lammps() {
    let scene =
        Scene::from_file(&case_dir("two_nodes_break").join("scene.toml"), &[]).expect("scene");
    let out = std::env::temp_dir().join(format!("perinet_lammps_ref_{}", std::process::id()));
    let opts = run::RunOptions {
        out: out.clone(),
        quiet: true,
        ..Default::default()
    };
    run::run(&scene, &opts).expect("runs");
    let ours = read_dump(&out.join("dump.lammpstrj"));
    let theirs = read_dump(
        &Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("validation/reference/two_nodes_break/dump.lammpstrj"),
    );
    let mut compared = 0;
    let mut worst: f64 = 0.0;
    for (step, atoms) in &theirs {
        if *step == 0 {
            continue; // perinet writes no frame at step 0 for this scene
        }
        let mine = ours
            .get(step)
            .unwrap_or_else(|| panic!("perinet has no frame at step {step}"));
        for (a, b) in atoms.iter().zip(mine) {
            for (lc, pc) in [("x", "x"), ("vx", "vx"), ("fx", "fx")] {
                let (l, p) = (a[lc], b[pc]);
                let rel = (l - p).abs() / l.abs().max(1e-300);
                worst = worst.max(if l == 0.0 { p.abs() } else { rel });
            }
            assert_eq!(a["c_d"], b["c_damage"], "damage differs at step {step}");
        }
        compared += 1;
    }
    assert_eq!(compared, 40, "all 40 steps compared");
    // The same arithmetic as LAMMPS up to the stretch dr·(1/r0) vs dr/r0
    // (one rounding): positions, velocities and forces agree to 1e-12.
    assert!(worst <= 1e-12, "largest relative difference {worst:e}");
    // The bond breaks at step 31 (s = 0.30017 > 0.3), still acts in that
    // step, and is gone from step 32 on.
    assert!(theirs[&31][1]["fx"] != 0.0 && theirs[&32][1]["fx"] == 0.0);
    assert!(ours[&31][1]["fx"] != 0.0 && ours[&32][1]["fx"] == 0.0);
    let _ = std::fs::remove_dir_all(&out);
}
