//! `validation/perf.sh --quick`, the smoke version of the side-by-side with
//! LAMMPS (issue 15, item 5): it runs every case with LAMMPS on 1 and 2
//! ranks and 2 OpenMP threads and perinet on 1 and 2 threads, and writes a
//! PERF.md whose tables this test reads back: a row per case with a time
//! for each run, the ratios, and answers that agree.
//!
//! Runs only when `PERINET_LMP` names LAMMPS (`.ci/run` sets it); skipped
//! otherwise. Uses the perinet binary cargo built for the tests.

use std::path::{Path, PathBuf};
use std::process::Command;

/// The cases the script runs, in the order of its tables.
const CASES: [&str; 4] = ["block41", "test1", "test1_vdw", "test1_bpm"];

fn lmp() -> Option<PathBuf> {
    let Some(p) = std::env::var_os("PERINET_LMP") else {
        eprintln!("PERINET_LMP unset: validation/perf.sh --quick skipped");
        return None;
    };
    let p = PathBuf::from(p);
    assert!(p.is_file(), "PERINET_LMP = {} is not a file", p.display());
    Some(p)
}

/// The cells of the table rows of `section` (a `## ` heading) whose first
/// cell starts with one of the cases.
fn rows<'a>(text: &'a str, section: &str) -> Vec<Vec<&'a str>> {
    let body = text
        .split("\n## ")
        .find(|s| s.starts_with(section))
        .unwrap_or_else(|| panic!("PERF.md has no section `{section}`:\n{text}"));
    body.lines()
        .filter(|l| l.starts_with("| "))
        .map(|l| l.trim_matches('|').split(" | ").map(str::trim).collect())
        .filter(|cells: &Vec<&str>| CASES.iter().any(|c| cells[0].starts_with(c)))
        .collect()
}

/// Seconds of a cell like `1.23 s`.
fn seconds(cell: &str) -> f64 {
    let v: f64 = cell
        .strip_suffix(" s")
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("`{cell}` is not a time in seconds"));
    assert!(v.is_finite() && v > 0.0, "time `{cell}`");
    v
}

#[test]
fn perf_quick_writes_a_report_whose_tables_parse() {
    let Some(lmp) = lmp() else { return };
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = std::env::temp_dir().join(format!("perinet_perf_{}", std::process::id()));
    let report = dir.join("PERF.md");
    let out = Command::new("bash")
        .arg(root.join("validation/perf.sh"))
        .arg("--quick")
        .arg("--report")
        .arg(&report)
        .arg("--work")
        .arg(dir.join("work"))
        .env("PERINET_LMP", &lmp)
        .env("PERINET_BIN", env!("CARGO_BIN_EXE_perinet"))
        .output()
        .expect("bash runs");
    let text = std::fs::read_to_string(&report).unwrap_or_default();
    assert!(
        out.status.success(),
        "perf.sh --quick failed ({}):\n{}\n{}\n{text}",
        out.status,
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(text.contains("## Machine and versions") && text.contains("load average"));
    assert!(text.contains("<!-- end of perf.sh output -->"));

    let times = rows(&text, "Loop times");
    assert_eq!(times.len(), CASES.len(), "a row per case:\n{text}");
    for (case, r) in CASES.iter().zip(&times) {
        assert!(r[0].starts_with(case), "row order: {r:?}");
        assert_eq!(r.len(), 11, "cells of {r:?}");
        let t: Vec<f64> = r[3..8].iter().map(|c| seconds(c)).collect();
        for (k, cell) in [(8, t[0] / t[3]), (9, t[1].min(t[2]) / t[4])] {
            let ratio: f64 = r[k].trim_end_matches('×').parse().expect("a ratio");
            assert!(
                (ratio - cell).abs() <= 0.05 * cell + 0.05,
                "{r:?}: ratio {k}"
            );
        }
        assert_eq!(r[10], "agree", "answers of {case}");
    }
    let answers = rows(&text, "Answers");
    assert_eq!(answers.len(), CASES.len());
    for r in &answers {
        let tol: f64 = r[2].parse().expect("a tolerance");
        for cell in &r[3..6] {
            let worst: f64 = cell
                .split(' ')
                .next()
                .unwrap()
                .parse()
                .expect("a difference");
            assert!(worst <= tol && !cell.contains("FAIL"), "{r:?}");
        }
        assert_eq!(r[6], "identical", "perinet's 1- and 2-thread dumps: {r:?}");
        let ratio: f64 = r[7]
            .split(',')
            .next()
            .unwrap()
            .parse()
            .expect("a ledger ratio");
        assert!(
            ratio <= 0.01 && r[7].contains(", conserved;"),
            "perinet's energy ledger: {r:?}"
        );
    }
    assert!(text.contains("```sh\n") && text.contains(" compare "));
    let _ = std::fs::remove_dir_all(&dir);
}
