//! An untrustworthy run does not exit 0 (issue 26: H7, M6, L8, L1, H8c).
//! `perinet run` exits 0 for a run whose energy ledger holds, 3 for one
//! that ran to its end with a failed ledger (`summary.json` status
//! `energy_not_conserved`; 0 with `--accept-untrusted`), 2 for an error on
//! input or output, 3 for an unstable run (status `unstable`), and says
//! why on stderr under `--quiet` too. The ledger's blow-up detector stops
//! the probe's blown-up block early. `--steps 0` writes its end frame.
//! Errors raised before anything is written do not speak of outputs to
//! resume. `RAYON_NUM_THREADS` obeys the bound of `--threads`.
mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// A fresh directory holding `blk.toml` and `tiny.toml`.
fn scenes(name: &str) -> PathBuf {
    let d = common::tmp_dir(name);
    std::fs::write(d.join("blk.toml"), common::PROBE_BLOCK).unwrap();
    std::fs::write(d.join("tiny.toml"), common::TINY).unwrap();
    d
}

fn perinet(dir: &Path, args: &[&str]) -> Output {
    common::perinet(args, dir)
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn summary(dir: &Path) -> serde_json::Value {
    let t = std::fs::read_to_string(dir.join("summary.json")).expect("summary.json");
    serde_json::from_str(&t).unwrap()
}

/// H7: the block at 4.2 × its stable step (forced) blew up in its first
/// 10 steps (kinetic energy 6e-5 -> 6e4 aJ, nearly every bond broken) and
/// exited 0 with nothing on stderr under --quiet. It stops as unstable at
/// the first row, exits 3 and says so in one line; summary.json says
/// `unstable`, `energy_conserved` false.
#[test]
fn a_blown_up_block_stops_as_unstable_and_exits_3_under_quiet() {
    let d = scenes("blown_block");
    let o = perinet(
        &d,
        &[
            "run",
            "blk.toml",
            "--out",
            "us",
            "--quiet",
            "--set",
            "run.dt_ns=0.0033",
            "--set",
            "run.force_dt=true",
        ],
    );
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(3), "{err}");
    assert_eq!(err.lines().count(), 1, "one line: {err}");
    assert!(
        err.starts_with("error: ") && err.contains("unstable at step 10"),
        "{err}"
    );
    assert!(err.contains("times the"), "names the rule: {err}");
    assert!(
        !err.contains("resume"),
        "resuming repeats the blow-up: {err}"
    );
    let s = summary(&d.join("us"));
    assert_eq!(s["status"], "unstable", "{s}");
    assert_eq!(s["energy_conserved"], false, "{s}");
    assert_eq!(s["steps"], 10, "stopped early: {s}");
    assert!(
        s["error"].as_str().unwrap().contains("unstable at step 10"),
        "{s}"
    );
    // The rows before the blow-up are written (the header and step 0),
    // not the row that shows it.
    let csv = std::fs::read_to_string(d.join("us/energy.csv")).unwrap();
    assert_eq!(csv.lines().count(), 2, "{csv}");
    assert!(csv.lines().last().unwrap().starts_with("0,"), "{csv}");
    let _ = std::fs::remove_dir_all(&d);
}

/// H7 with `--accept-untrusted`: the block runs to its end as today's
/// main ran it (energy.csv the stopped run's rows and then more, the same
/// bytes), exits 0, and still warns under --quiet; summary.json says
/// `energy_not_conserved`.
#[test]
fn accept_untrusted_runs_through_the_blow_up_with_a_warning() {
    let d = scenes("accept_blown");
    let args = |out: &'static str, extra: &[&'static str]| {
        let mut v = vec![
            "run",
            "blk.toml",
            "--out",
            out,
            "--quiet",
            "--set",
            "run.dt_ns=0.0033",
            "--set",
            "run.force_dt=true",
        ];
        v.extend_from_slice(extra);
        v
    };
    let stopped = perinet(&d, &args("stopped", &[]));
    assert_eq!(stopped.status.code(), Some(3), "{}", stderr(&stopped));
    let o = perinet(&d, &args("through", &["--accept-untrusted"]));
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(0), "{err}");
    assert_eq!(err.lines().count(), 1, "one line: {err}");
    assert!(
        err.starts_with("warning: untrusted run") && err.contains("energy_not_conserved"),
        "{err}"
    );
    let s = summary(&d.join("through"));
    assert_eq!(s["status"], "energy_not_conserved", "{s}");
    assert_eq!(s["energy_conserved"], false, "{s}");
    assert_eq!(s["steps"], 300, "{s}");
    assert!(s["residual_ratio"].as_f64().unwrap() > 10.0, "{s}");
    let a = std::fs::read_to_string(d.join("stopped/energy.csv")).unwrap();
    let b = std::fs::read_to_string(d.join("through/energy.csv")).unwrap();
    assert!(b.len() > a.len() && b.starts_with(&a), "the same rows");
    let _ = std::fs::remove_dir_all(&d);
}

/// H7: the fiber scene at dt = 1 ns (forced, 400 × its stable step) had a
/// residual ratio of 1.3e10 and exited 0: it stops as unstable, exit 3.
#[test]
fn the_fiber_scene_at_one_nanosecond_exits_3() {
    let d = scenes("tiny_1ns");
    let o = perinet(
        &d,
        &[
            "run",
            "tiny.toml",
            "--out",
            "t",
            "--quiet",
            "--set",
            "run.dt_ns=1.0",
            "--set",
            "run.force_dt=true",
        ],
    );
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(3), "{err}");
    assert!(err.contains("unstable at step"), "{err}");
    let s = summary(&d.join("t"));
    assert_eq!(s["status"], "unstable", "{s}");
    assert_eq!(s["energy_conserved"], false, "{s}");
    let _ = std::fs::remove_dir_all(&d);
}

/// H7: the block at 1.6 × its stable step (forced) runs to its end
/// without blowing up, and its ledger fails (residual 11 % of the largest
/// kinetic energy): exit 3 (an untrustworthy run), one line on stderr
/// under --quiet naming the
/// status and the ledger, summary.json `energy_not_conserved` with the
/// same reason; `--accept-untrusted` exits 0 and still warns.
#[test]
fn a_failed_ledger_exits_3_with_its_reason_under_quiet() {
    let d = scenes("failed_ledger");
    let run = |out: &str, extra: &[&str]| {
        let mut v = vec![
            "run",
            "blk.toml",
            "--out",
            out,
            "--quiet",
            "--set",
            "run.dt_ns=0.00125",
            "--set",
            "run.force_dt=true",
        ];
        v.extend_from_slice(extra);
        perinet(&d, &v)
    };
    let o = run("f", &[]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(3), "{err}");
    assert_eq!(err.lines().count(), 1, "one line: {err}");
    assert!(
        err.starts_with("error: untrusted run (summary.json status energy_not_conserved)")
            && err.contains("energy ledger drifted")
            && err.contains("--accept-untrusted"),
        "{err}"
    );
    let s = summary(&d.join("f"));
    assert_eq!(s["status"], "energy_not_conserved", "{s}");
    assert_eq!(s["energy_conserved"], false, "{s}");
    assert_eq!(s["steps"], 300, "ran to its end: {s}");
    let why = s["error"].as_str().expect("a reason");
    assert!(
        err.contains(why),
        "stderr says what summary.json says: {err} / {why}"
    );
    let o = run("g", &["--accept-untrusted"]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(0), "{err}");
    assert!(
        err.starts_with("warning: untrusted run") && err.contains(why),
        "{err}"
    );
    // The outputs do not depend on the flag.
    for f in ["energy.csv", "dump.lammpstrj", "summary.json"] {
        let a = std::fs::read(d.join("f").join(f)).unwrap();
        let b = std::fs::read(d.join("g").join(f)).unwrap();
        if f == "summary.json" {
            assert_eq!(summary(&d.join("g"))["status"], "energy_not_conserved");
        } else {
            assert_eq!(a, b, "{f}");
        }
    }
    let _ = std::fs::remove_dir_all(&d);
}

/// A run whose ledger holds exits 0, with nothing on stderr under --quiet,
/// and summary.json `completed`, no error.
#[test]
fn a_trusted_run_exits_0_silently() {
    let d = scenes("trusted");
    let o = perinet(&d, &["run", "tiny.toml", "--out", "t", "--quiet"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_eq!(stderr(&o), "");
    let s = summary(&d.join("t"));
    assert_eq!(s["status"], "completed", "{s}");
    assert_eq!(s["energy_conserved"], true, "{s}");
    assert!(s["error"].is_null(), "{s}");
    let _ = std::fs::remove_dir_all(&d);
}

/// M6: a run at dt = 1e300 (forced) or density 1e-300 wrote only row 0
/// and said `energy_conserved: true`, residual_ratio 0. It is unstable:
/// exit 3, `energy_conserved` false.
#[test]
fn an_unstable_run_of_one_row_is_not_energy_conserving() {
    let d = scenes("one_row");
    for (k, set) in [
        ["run.dt_ns=1e300", "run.force_dt=true"],
        ["materials.0.density_kg_per_m3=1e-300", "run.steps=400"],
    ]
    .iter()
    .enumerate()
    {
        let out = format!("o{k}");
        let o = perinet(
            &d,
            &[
                "run",
                "tiny.toml",
                "--out",
                &out,
                "--quiet",
                "--set",
                set[0],
                "--set",
                set[1],
            ],
        );
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(3), "{set:?}: {err}");
        assert!(err.contains("unstable at step"), "{set:?}: {err}");
        let s = summary(&d.join(&out));
        assert_eq!(s["status"], "unstable", "{set:?}: {s}");
        assert_eq!(s["energy_conserved"], false, "{set:?}: {s}");
        assert!(s["energy_violation_step"].is_null(), "{set:?}: {s}");
    }
    let _ = std::fs::remove_dir_all(&d);
}

/// L8: `--steps 0` of a scene with an adaptive step wrote no frame, so
/// `perinet render` had nothing to draw. It writes the end frame (the
/// state of step 0) and its dump frame, exits 0, and renders.
#[test]
fn zero_steps_write_the_end_frame() {
    let d = scenes("zero_steps");
    for scene in ["tiny.toml", "blk.toml"] {
        let out = format!("z_{scene}");
        let o = perinet(
            &d,
            &["run", scene, "--out", &out, "--steps", "0", "--quiet"],
        );
        assert_eq!(o.status.code(), Some(0), "{scene}: {}", stderr(&o));
        let dir = d.join(&out);
        assert!(
            dir.join("frame_0000.vtk").is_file(),
            "{scene}: no end frame"
        );
        assert!(
            !dir.join("frame_0001.vtk").exists(),
            "{scene}: one frame only"
        );
        let dump = std::fs::read_to_string(dir.join("dump.lammpstrj")).unwrap();
        assert_eq!(dump.matches("ITEM: TIMESTEP\n0\n").count(), 1, "{scene}");
        let s = summary(&dir);
        assert_eq!(s["steps"], 0);
        assert_eq!(s["status"], "completed");
    }
    let o = perinet(
        &d,
        &["render", "z_tiny.toml", "--no-plots", "--size", "320x240"],
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(d.join("z_tiny.toml/render/frame_0000.png").is_file());
    let _ = std::fs::remove_dir_all(&d);
}

/// L1: errors raised before anything is written (an --out that is a
/// regular file, a dangling --out symlink, a name too long, an error in a
/// data file) said "(outputs in DIR are valid up to the last row; resume
/// from the last checkpoint)". They do not speak of outputs, exit 2, and
/// are not prefixed "output:".
#[test]
fn errors_before_any_output_do_not_speak_of_resuming() {
    let d = scenes("before_output");
    std::fs::write(d.join("afile"), "x").unwrap();
    std::os::unix::fs::symlink(d.join("nowhere"), d.join("dangling")).unwrap();
    std::fs::write(d.join("bad.data"), "LAMMPS data file\n\nmany atoms\n").unwrap();
    std::fs::write(
        d.join("data.toml"),
        "name = \"d\"\n[[materials]]\nname = \"m\"\nyoungs_modulus_gpa = 1.5\ndensity_kg_per_m3 = 1200\n[run]\nsteps = 5\n[[lammps_data]]\nname = \"b\"\npath = \"bad.data\"\nmaterials = [\"m\"]\nspacing_nm = 1.0\n",
    )
    .unwrap();
    let long = "x".repeat(300);
    for (scene, out) in [
        ("tiny.toml", "afile"),
        ("tiny.toml", "dangling"),
        ("tiny.toml", long.as_str()),
        ("data.toml", "fresh"),
    ] {
        let o = perinet(&d, &["run", scene, "--out", out, "--quiet"]);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{out}: {err}");
        assert!(err.starts_with("error: "), "{out}: {err}");
        for bad in ["valid up to", "resume", "error: output:", "File exists"] {
            assert!(!err.contains(bad), "{out}: says {bad:?}: {err}");
        }
    }
    for (out, what) in [
        ("afile", "is not a directory"),
        ("dangling", "is a dangling symlink"),
    ] {
        let err = stderr(&perinet(&d, &["run", "tiny.toml", "--out", out, "--quiet"]));
        assert!(
            err.contains("`--out`") && err.contains(what),
            "{out}: {err}"
        );
    }
    assert!(!d.join("fresh").join("checkpoint.bin").exists());
    let _ = std::fs::remove_dir_all(&d);
}

/// H8c: `RAYON_NUM_THREADS=100000` bypassed the bound of `--threads` (4 ×
/// the cores) and spent > 30 s spawning threads; 50 ran with 50 threads
/// on a 2-core machine. Above the bound, every command that uses rayon
/// refuses it at once (exit 2, naming the variable and the value) and
/// writes nothing; at the bound it runs with that many threads.
#[test]
fn rayon_num_threads_obeys_the_bound_of_threads() {
    let d = scenes("rayon_env");
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let most = 4 * cores;
    let with = |value: &str, args: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_perinet"))
            .current_dir(&d)
            .env("RAYON_NUM_THREADS", value)
            .args(args)
            .output()
            .unwrap()
    };
    let over = (most + 1).to_string();
    for value in ["100000", "50", over.as_str(), "lots"] {
        if value == "50" && 50 <= most {
            continue;
        }
        for args in [
            &["run", "tiny.toml", "--out", "r", "--quiet"][..],
            &["run", "tiny.toml", "--out", "r", "--threads", "1"][..],
            &["generate", "tiny.toml", "--out", "g"][..],
            &["render", "nowhere"][..],
            &["validate", "--out", "v"][..],
        ] {
            let t = std::time::Instant::now();
            let o = with(value, args);
            let err = stderr(&o);
            assert!(t.elapsed().as_secs_f64() < 10.0, "{value} {args:?}: slow");
            assert_eq!(o.status.code(), Some(2), "{value} {args:?}: {err}");
            assert!(
                err.contains("`RAYON_NUM_THREADS`") && err.contains(value),
                "{value} {args:?}: {err}"
            );
            for out in ["r", "g", "v"] {
                assert!(!d.join(out).exists(), "{value} {args:?}: wrote {out}");
            }
        }
    }
    let at = most.to_string();
    let o = with(
        &at,
        &[
            "run",
            "tiny.toml",
            "--out",
            "r",
            "--quiet",
            "--steps",
            "400",
        ],
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_eq!(summary(&d.join("r"))["threads"], most);
    let _ = std::fs::remove_dir_all(&d);
}

/// The exit statuses are documented in `perinet run --help`.
#[test]
fn run_help_documents_the_exit_statuses() {
    let o = Command::new(env!("CARGO_BIN_EXE_perinet"))
        .args(["run", "--help"])
        .output()
        .unwrap();
    let out = String::from_utf8_lossy(&o.stdout);
    for s in [
        "Exit status: 0",
        "3 an untrustworthy run: it ran to its end and the energy ledger failed",
        "or it went unstable",
        "130 interrupted by SIGINT",
        "--accept-untrusted",
    ] {
        assert!(out.contains(s), "{s:?} missing: {out}");
    }
}

/// An unstable run that wrote a checkpoint before it blew up: `--resume`
/// goes unstable again at the same step (exit 3 too), and neither
/// invocation leaves a checkpoint past the blow-up.
#[test]
fn a_resumed_unstable_run_exits_3_again() {
    let d = scenes("resume_unstable");
    let o = perinet(
        &d,
        &[
            "run",
            "tiny.toml",
            "--out",
            "t",
            "--quiet",
            "--set",
            "run.dt_ns=1.0",
            "--set",
            "run.force_dt=true",
            "--set",
            "run.checkpoint_every=10",
        ],
    );
    let first = stderr(&o);
    assert_eq!(o.status.code(), Some(3), "{first}");
    let step = summary(&d.join("t"))["steps"].as_u64().unwrap();
    assert!(step > 10, "a checkpoint before the blow-up: {first}");
    let o = perinet(&d, &["run", "--resume", "t", "--quiet"]);
    let again = stderr(&o);
    assert_eq!(o.status.code(), Some(3), "{again}");
    assert!(
        again.contains(&format!("unstable at step {step}")),
        "{again}"
    );
    let s = summary(&d.join("t"));
    assert_eq!(s["status"], "unstable", "{s}");
    assert_eq!(s["steps"], step, "{s}");
    let _ = std::fs::remove_dir_all(&d);
}
