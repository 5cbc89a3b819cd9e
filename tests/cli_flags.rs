//! A CLI like its neighbours: `--version` (with the commit and the
//! features) on every subcommand, shell completions, `--log`, the summary
//! line's steps, mean dt and time, `--steps`/`--duration` on
//! `export-lammps`, and `perinet run DECK` (a LAMMPS deck run directly,
//! its dump compared with LAMMPS's).

mod common;

use std::path::{Path, PathBuf};
use std::process::Output;

fn perinet(d: &Path, args: &[&str]) -> Output {
    common::perinet(args, d)
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

fn scratch(name: &str) -> PathBuf {
    let d = common::tmp_dir(name);
    std::fs::write(d.join("tiny.toml"), common::TINY).unwrap();
    d
}

fn summary(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

#[test]
fn every_subcommand_prints_the_version_commit_and_features() {
    let d = scratch("version");
    let git = std::process::Command::new("git")
        .args(["rev-parse", "--short", "HEAD"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map_or("unknown".to_string(), |o| {
            text(&o.stdout).trim().to_string()
        });
    let want = format!(
        "perinet {} (commit {git}; features: cli, plot, verify)",
        env!("CARGO_PKG_VERSION")
    );
    let subs = [
        "",
        "generate",
        "run",
        "export-lammps",
        "import-lammps",
        "validate",
        "render",
        "study",
        "compare",
        "completions",
    ];
    for sub in subs {
        let args: Vec<&str> = [sub, "--version"]
            .into_iter()
            .filter(|a| !a.is_empty())
            .collect();
        let o = perinet(&d, &args);
        let out = text(&o.stdout);
        assert_eq!(o.status.code(), Some(0), "{sub}: {}", text(&o.stderr));
        assert!(
            out.trim_end().ends_with(&want[8..]),
            "{sub}: {out} (want {want})"
        );
    }
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn completions_for_bash_zsh_and_fish_name_the_subcommands() {
    let d = scratch("completions");
    for shell in ["bash", "zsh", "fish"] {
        let o = perinet(&d, &["completions", shell]);
        let out = text(&o.stdout);
        assert_eq!(o.status.code(), Some(0), "{shell}: {}", text(&o.stderr));
        for word in ["perinet", "export-lammps", "--resume", "--log"] {
            assert!(out.contains(word), "{shell}: no {word} in the script");
        }
    }
    let o = perinet(&d, &["completions", "tcsh"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o.stderr).contains("tcsh"), "{}", text(&o.stderr));
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn the_log_holds_the_energy_rows_and_is_never_an_output_or_a_foreign_file() {
    let d = scratch("log");
    let o = perinet(
        &d,
        &[
            "run",
            "tiny.toml",
            "--out",
            "o",
            "--steps",
            "100",
            "--quiet",
            "--accept-untrusted",
            "--log",
            "run.log",
        ],
    );
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let log = std::fs::read_to_string(d.join("run.log")).unwrap();
    let mut lines = log.lines();
    assert!(lines
        .next()
        .unwrap()
        .starts_with("# perinet run log: tiny.toml -> o"));
    assert_eq!(
        lines.next().unwrap(),
        "step time_ns dt_ns kinetic_aJ potential_aJ residual_aJ broken_bonds"
    );
    let rows: Vec<Vec<String>> = lines
        .filter(|l| !l.starts_with('#'))
        .map(|l| l.split(' ').map(str::to_string).collect())
        .collect();
    // Every energy.csv row, with its step, time and kinetic energy.
    let mut csv = csv::Reader::from_path(d.join("o/energy.csv")).unwrap();
    let head = csv.headers().unwrap().clone();
    let col = |n: &str| head.iter().position(|h| h == n).unwrap();
    let recs: Vec<csv::StringRecord> = csv.records().map(Result::unwrap).collect();
    assert_eq!(rows.len(), recs.len(), "one log row per energy.csv row");
    assert!(rows.len() >= 6, "{} rows", rows.len());
    for (r, c) in rows.iter().zip(&recs) {
        assert_eq!(r.len(), 7, "{r:?}");
        assert_eq!(r[0], c[col("step")]);
        let num = |s: &str| s.parse::<f64>().unwrap();
        assert_eq!(
            num(&r[1]).to_bits(),
            num(&c[col("time")]).to_bits(),
            "{r:?}"
        );
        assert_eq!(
            num(&r[3]).to_bits(),
            num(&c[col("kinetic")]).to_bits(),
            "{r:?}"
        );
        assert_eq!(
            num(&r[5]).to_bits(),
            num(&c[col("residual")]).to_bits(),
            "{r:?}"
        );
    }
    // Byte for byte, in ns and aJ (a scene without `[lammps] units`; a
    // deck's are tests/thermo_units.rs's): each row is its energy.csv
    // row's numbers in `{:e}`, shortest round trip, potential = total −
    // kinetic.
    let want: Vec<String> = recs
        .iter()
        .map(|c| {
            let n = |k: &str| c[col(k)].parse::<f64>().unwrap();
            let (step, broken) = (&c[col("step")], &c[col("broken_bonds")]);
            let (t, dt, ke, res) = (n("time"), n("dt"), n("kinetic"), n("residual"));
            let pe = n("total") - ke;
            format!("{step} {t:e} {dt:e} {ke:e} {pe:e} {res:e} {broken}")
        })
        .collect();
    let got: Vec<&str> = log
        .lines()
        .skip(2)
        .filter(|l| !l.starts_with('#'))
        .collect();
    assert_eq!(got, want);
    // An earlier log: refused, replaced with --force.
    let again = [
        "run",
        "tiny.toml",
        "--out",
        "p",
        "--steps",
        "20",
        "--quiet",
        "--accept-untrusted",
        "--log",
        "run.log",
    ];
    let o = perinet(&d, &again);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o.stderr).contains("`--log`") && text(&o.stderr).contains("--force"));
    assert!(!d.join("p").exists(), "refused before the run");
    let o = perinet(&d, &[&again[..], &["--force"]].concat());
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    // A foreign file, the scene, an output of the run: refused, untouched.
    std::fs::write(d.join("notes.txt"), "mine").unwrap();
    for (log, why) in [
        ("notes.txt", "not a log perinet wrote"),
        ("tiny.toml", "an input of the run"),
        ("q/energy.csv", "an output of the run"),
    ] {
        std::fs::create_dir_all(d.join("q")).unwrap();
        let o = perinet(
            &d,
            &[
                "run",
                "tiny.toml",
                "--out",
                "q",
                "--steps",
                "20",
                "--force",
                "--log",
                log,
            ],
        );
        let err = text(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{log}: {err}");
        assert!(err.contains("`--log`") && err.contains(why), "{log}: {err}");
    }
    assert_eq!(
        std::fs::read_to_string(d.join("notes.txt")).unwrap(),
        "mine"
    );
    assert_eq!(
        std::fs::read_to_string(d.join("tiny.toml")).unwrap(),
        common::TINY
    );
    assert!(!d.join("q/energy.csv").exists());
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn the_summary_line_gives_steps_mean_dt_and_simulated_time() {
    let d = scratch("summary_line");
    // The tiny scene has contact: an adaptive step.
    let o = perinet(
        &d,
        &[
            "run",
            "tiny.toml",
            "--out",
            "a",
            "--steps",
            "300",
            "--quiet",
            "--accept-untrusted",
        ],
    );
    let out = text(&o.stdout);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let s = summary(&d.join("a"));
    assert_eq!(s["adaptive_dt"], true);
    let (t, n) = (s["time_ns"].as_f64().unwrap(), s["steps"].as_u64().unwrap());
    let mean = t / n as f64;
    let want = format!("300 steps, mean dt {mean:.4e} ns (from ");
    assert!(out.contains(&want), "{out} (want {want})");
    assert!(out.contains(&format!(", {t:.4} ns simulated")), "{out}");
    // A fixed step: N × dt is the time.
    let o = perinet(
        &d,
        &[
            "run",
            "tiny.toml",
            "--out",
            "f",
            "--steps",
            "300",
            "--quiet",
            "--accept-untrusted",
            "--set",
            "run.dt_ns=1e-4",
        ],
    );
    let out = text(&o.stdout);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    assert!(
        out.contains("300 steps of 1.0000e-4 ns, 0.0300 ns simulated"),
        "{out}"
    );
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn export_lammps_takes_steps_and_duration() {
    let d = scratch("export_len");
    let fixed = ["--set", "run.dt_ns=1e-4", "--skip-unsupported"];
    let o = perinet(
        &d,
        &[
            &["export-lammps", "tiny.toml", "--out", "s", "--steps", "123"][..],
            &fixed,
        ]
        .concat(),
    );
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let deck = std::fs::read_to_string(d.join("s/in.lammps")).unwrap();
    assert!(deck.lines().any(|l| l == "run 123"), "{deck}");
    let o = perinet(
        &d,
        &[
            &[
                "export-lammps",
                "tiny.toml",
                "--out",
                "t",
                "--duration",
                "0.05",
            ][..],
            &fixed,
        ]
        .concat(),
    );
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let deck = std::fs::read_to_string(d.join("t/in.lammps")).unwrap();
    assert!(
        deck.lines().any(|l| l == "run 500"),
        "0.05 ns / 1e-4 ns: {deck}"
    );
    let o = perinet(
        &d,
        &[
            "export-lammps",
            "tiny.toml",
            "--out",
            "u",
            "--steps",
            "1",
            "--duration",
            "1",
        ],
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(
        text(&o.stderr).contains("--duration"),
        "{}",
        text(&o.stderr)
    );
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_lammps_deck_runs_directly_resumes_and_compares_with_lammps() {
    let d = common::tmp_dir("deck");
    let deck = common::manifest("lammps_inputs/import_indent_sphere/in.lammps");
    let reference = common::manifest("validation/reference/import_indent_sphere/dump.lammpstrj");
    let deck = deck.to_str().unwrap();
    // Half the run, then a resume to the deck's end.
    let o = perinet(
        &d,
        &["run", deck, "--out", "o", "--quiet", "--steps", "1600"],
    );
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let stored = std::fs::read_to_string(d.join("o/scene.toml")).unwrap();
    assert!(stored.contains("scene.data"), "{stored}");
    assert!(d.join("o/scene.data").is_file());
    let o = perinet(&d, &["run", "--resume", "o", "--quiet", "--steps", "4000"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let reference = reference.to_str().unwrap();
    let o = perinet(&d, &["compare", "o/dump.lammpstrj", reference]);
    let out = text(&o.stdout);
    // Every step of LAMMPS's dump, 0 to 4000 every 800 (a run dumps
    // step 0, as LAMMPS does).
    assert_eq!(o.status.code(), Some(0), "{out}{}", text(&o.stderr));
    assert!(
        out.contains("6 steps compared") && out.contains("PASS"),
        "{out}"
    );
    // An edited data file is refused by the resume (the checkpoint
    // covers it).
    let data = d.join("o/scene.data");
    let mut t = std::fs::read_to_string(&data).unwrap();
    t.push('\n');
    std::fs::write(&data, t).unwrap();
    let o = perinet(&d, &["run", "--resume", "o", "--quiet", "--steps", "4100"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o.stderr));
    assert!(
        text(&o.stderr).contains("scene.data"),
        "{}",
        text(&o.stderr)
    );
    // Into a directory holding a run: refused without --force, nothing
    // written.
    let before = std::fs::read(&data).unwrap();
    let o = perinet(&d, &["run", deck, "--out", "o", "--quiet", "--steps", "10"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o.stderr).contains("--force"), "{}", text(&o.stderr));
    assert_eq!(std::fs::read(&data).unwrap(), before);
    let _ = std::fs::remove_dir_all(&d);
}
