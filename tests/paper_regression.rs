//! The reproduction's committed numbers (`validation/paper/runs.json`,
//! written by `cargo run --release --example paper`) are reproduced by
//! today's code: the first seed of Test 1 and Test 2 without van der Waals
//! (about 15 s together) is re-run with the entry's own overrides and
//! measured again. Counts must match exactly and every other number to a
//! relative 1e-9 (the runs are deterministic, so a difference is a changed
//! model: regenerate the reproduction and say why in the commit).

use perinet::input::scene::Scene;
use perinet::verify::ensemble;
use perinet::verify::reproduce::{measure, Measures};
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn close(what: &str, a: f64, b: f64) {
    let scale = a.abs().max(b.abs()).max(1e-300);
    assert!(
        a == b || (a - b).abs() / scale <= 1e-9,
        "{what}: committed {a}, today {b}"
    );
}

fn same(k: &str, a: &Measures, b: &Measures) {
    assert_eq!(a.nodes, b.nodes, "{k}: nodes");
    assert_eq!(a.bonds, b.bonds, "{k}: bonds");
    assert_eq!(a.broken_bonds, b.broken_bonds, "{k}: broken bonds");
    assert_eq!(a.steps, b.steps, "{k}: steps");
    close(
        &format!("{k}: residual ratio"),
        a.residual_ratio,
        b.residual_ratio,
    );
    assert_eq!(a.at.len(), b.at.len(), "{k}: paper times");
    for (x, y) in a.at.iter().zip(&b.at) {
        let t = x.time_ns;
        assert_eq!(x.fragments, y.fragments, "{k} at {t} ns: fragments");
        close(
            &format!("{k} at {t} ns: damage"),
            x.damage_mean,
            y.damage_mean,
        );
        close(
            &format!("{k} at {t} ns: largest cluster"),
            x.largest_cluster_fraction,
            y.largest_cluster_fraction,
        );
        close(&format!("{k} at {t} ns: strain"), x.strain_aj, y.strain_aj);
        close(&format!("{k} at {t} ns: vdw"), x.vdw_aj, y.vdw_aj);
        close(
            &format!("{k} at {t} ns: kinetic"),
            x.kinetic_aj,
            y.kinetic_aj,
        );
    }
    assert_eq!(a.peaks.len(), b.peaks.len(), "{k}: peaks");
    for (x, y) in a.peaks.iter().zip(&b.peaks) {
        close(
            &format!("{k}: peak force of {}", x.boundary),
            x.peak_nn,
            y.peak_nn,
        );
        close(
            &format!("{k}: filtered peak of {}", x.boundary),
            x.peak_filtered_nn,
            y.peak_filtered_nn,
        );
    }
    assert_eq!(a.broken_series.len(), b.broken_series.len(), "{k}: series");
}

fn rerun(entry: &serde_json::Value, dir: &Path) -> (Measures, Measures) {
    let scene = entry["scene"].as_str().unwrap();
    let committed: Measures = serde_json::from_value(entry["measures"].clone()).unwrap();
    let sets: Vec<String> = serde_json::from_value(entry["sets"].clone()).unwrap();
    let path = root().join("scenes").join(format!("{scene}.toml"));
    let base = Scene::from_file(&path, &[]).unwrap();
    let mut sc = Scene::from_file(&path, &sets).unwrap();
    sc.seed = base.seed + entry["seed"].as_u64().unwrap();
    let opts = perinet::io::run::RunOptions {
        out: dir.to_path_buf(),
        force: true,
        ..Default::default()
    };
    perinet::io::run::run_scene(&sc, &opts).unwrap();
    let times: Vec<f64> = committed.at.iter().map(|a| a.time_ns).collect();
    let today = measure(dir, &sc, &times).unwrap();
    (committed, today)
}

#[test]
fn committed_reproduction_is_reproduced() {
    let text = std::fs::read_to_string(root().join("validation/paper/runs.json"))
        .expect("validation/paper/runs.json is committed");
    let runs: Vec<serde_json::Value> = serde_json::from_str(&text).unwrap();
    let mut checked = 0;
    for want in ["test1_stretch", "test2_shear"] {
        let e = runs
            .iter()
            .find(|e| e["scene"] == want && e["seed"] == 0 && e["variant"] == "base")
            .unwrap_or_else(|| panic!("runs.json has no {want}|0|base"));
        let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("paper_{want}"));
        let (committed, today) = rerun(e, &dir);
        same(want, &committed, &today);
        assert!(today.energy_conserved, "{want}: ledger");
        checked += 1;
    }
    assert_eq!(checked, 2);
}

/// Issue 30's rule 4 on CI's subset: every committed base seed of Test 2
/// without van der Waals (5 runs, about 40 s) run again, and each
/// quantity of validation/PAPER.md's tables within 2 combined standard
/// errors of the committed ensemble or bit-identical
/// (`perinet::verify::ensemble`; `cargo run --release --example paper --
/// --check` runs it on every scene).
#[test]
fn test2_ensemble_passes_the_paper_check() {
    let text = std::fs::read_to_string(root().join("validation/paper/runs.json"))
        .expect("validation/paper/runs.json is committed");
    let runs: Vec<serde_json::Value> = serde_json::from_str(&text).unwrap();
    let chosen: Vec<&serde_json::Value> = runs
        .iter()
        .filter(|e| e["scene"] == "test2_shear" && e["variant"] == "base")
        .collect();
    assert!(chosen.len() >= 2, "{} committed seeds", chosen.len());
    let mut pairs = Vec::new();
    for e in &chosen {
        let seed = e["seed"].as_u64().unwrap();
        let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("check_test2_{seed}"));
        let (committed, today) = rerun(e, &dir);
        let _ = std::fs::remove_dir_all(&dir);
        pairs.push((seed, committed, today));
    }
    let a: Vec<(u64, &Measures)> = pairs.iter().map(|p| (p.0, &p.1)).collect();
    let b: Vec<(u64, &Measures)> = pairs.iter().map(|p| (p.0, &p.2)).collect();
    let rows = ensemble::compare(&ensemble::quantities(&[2.35, 3.1]), &a, &b);
    assert_eq!(rows.len(), 16, "{rows:?}");
    let failed: Vec<_> = rows.iter().filter(|r| r.failure.is_some()).collect();
    assert!(failed.is_empty(), "{failed:#?}");
}
