//! The exit statuses of docs/cli.md's table, one test each, each
//! asserting the status and the message: 0 ok, 1 a check failed, 2 bad
//! input, 3 an untrustworthy run (its ledger failed, or unstable), 130
//! and 143 interrupted by SIGINT and SIGTERM.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

fn perinet(d: &Path, args: &[&str]) -> Output {
    common::perinet(args, d)
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

/// A scratch directory holding the tiny scene as `tiny.toml`.
fn scratch(name: &str) -> PathBuf {
    let d = common::tmp_dir(name);
    std::fs::write(d.join("tiny.toml"), common::TINY).unwrap();
    d
}

#[test]
fn exit_0_a_run_that_completed_and_whose_ledger_holds() {
    let d = scratch("ok");
    // The whole run (400 steps): its ledger holds.
    let o = perinet(&d, &["run", "tiny.toml", "--out", "o", "--quiet"]);
    let (out, err) = (text(&o.stdout), text(&o.stderr));
    assert_eq!(o.status.code(), Some(0), "{err}");
    assert_eq!(err, "", "nothing on stderr under --quiet");
    assert!(
        out.starts_with("tiny: ") && out.contains(" 400 steps, mean dt"),
        "{out}"
    );
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn exit_1_a_comparison_beyond_its_tolerance() {
    let d = scratch("check");
    for (out, v) in [("a", "50.0"), ("b", "60.0")] {
        let set = format!("boundary.1.velocity_nm_per_ns=[{v}, 0.0, 0.0]");
        let o = perinet(
            &d,
            &[
                "run",
                "tiny.toml",
                "--out",
                out,
                "--steps",
                "100",
                "--quiet",
                "--accept-untrusted",
                "--set",
                &set,
            ],
        );
        assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    }
    let o = perinet(&d, &["compare", "a/dump.lammpstrj", "b/dump.lammpstrj"]);
    let out = text(&o.stdout);
    assert_eq!(o.status.code(), Some(1), "{out}{}", text(&o.stderr));
    assert!(
        out.contains("FAIL") && out.contains("largest max-norm relative difference"),
        "{out}"
    );
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn exit_2_bad_input_names_the_field_and_writes_nothing() {
    let d = scratch("bad");
    let o = perinet(
        &d,
        &[
            "run",
            "tiny.toml",
            "--out",
            "o",
            "--set",
            "run.energy_every=-3",
        ],
    );
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.starts_with("error: ") && err.contains("run.energy_every"),
        "{err}"
    );
    assert!(!d.join("o").exists(), "nothing written");
    // A flag's value.
    let o = perinet(&d, &["run", "tiny.toml", "--out", "o", "--duration=-1"]);
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("`--duration` = -1"), "{err}");
    assert!(!d.join("o").exists(), "nothing written");
    // A deck the importer refuses: its reasons, as import-lammps gives them.
    std::fs::write(d.join("in.lj"), "units lj\natom_style peri\n").unwrap();
    let o = perinet(&d, &["run", "in.lj", "--out", "o"]);
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("in.lj") && err.contains("units"), "{err}");
    assert!(!d.join("o").exists(), "nothing written");
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn exit_3_an_untrustworthy_run_its_ledger_failed_or_unstable() {
    let d = scratch("untrusted");
    std::fs::write(d.join("blk.toml"), common::PROBE_BLOCK).unwrap();
    let forced = |dt: &str, out: &str| {
        let set = format!("run.dt_ns={dt}");
        perinet(
            &d,
            &[
                "run",
                "blk.toml",
                "--out",
                out,
                "--quiet",
                "--set",
                &set,
                "--set",
                "run.force_dt=true",
            ],
        )
    };
    // 1.6 × the stable step: runs to its end, the ledger fails.
    let o = forced("0.00125", "ledger");
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(3), "{err}");
    assert!(
        err.starts_with("error: untrusted run (summary.json status energy_not_conserved)")
            && err.contains("energy ledger drifted"),
        "{err}"
    );
    // 4.2 × the stable step: unstable.
    let o = forced("0.0033", "unstable");
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(3), "{err}");
    assert!(
        err.starts_with("error: ") && err.contains("unstable at step"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&d);
}

/// A long run of the tiny scene, stopped by `signal` once it wrote a few
/// rows: the output.
fn signalled(d: &Path, signal: &str) -> Output {
    let child = Command::new(env!("CARGO_BIN_EXE_perinet"))
        .current_dir(d)
        .args([
            "run",
            "tiny.toml",
            "--out",
            "o",
            "--steps",
            "1000000",
            "--quiet",
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let csv = d.join("o/energy.csv");
    let start = Instant::now();
    while std::fs::read_to_string(&csv).map_or(0, |t| t.lines().count()) < 4 {
        assert!(start.elapsed() < Duration::from_secs(60), "no rows");
        std::thread::sleep(Duration::from_millis(2));
    }
    let kill = Command::new("kill")
        .args([signal, &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    child.wait_with_output().unwrap()
}

#[test]
fn exit_130_sigint_and_143_sigterm_after_a_checkpoint() {
    for (signal, code, name) in [("-INT", 130, "SIGINT"), ("-TERM", 143, "SIGTERM")] {
        let d = scratch(&format!("signal{code}"));
        let o = signalled(&d, signal);
        let err = text(&o.stderr);
        assert_eq!(o.status.code(), Some(code), "{name}: {err}");
        assert!(
            err.starts_with(&format!("interrupted by {name} at step"))
                && err.contains("checkpoint.bin was written")
                && err.contains("perinet run --resume o"),
            "{name}: {err}"
        );
        assert!(d.join("o/checkpoint.bin").is_file());
        let s = std::fs::read_to_string(d.join("o/summary.json")).unwrap();
        assert!(s.contains("\"status\": \"interrupted\""), "{s}");
        let _ = std::fs::remove_dir_all(&d);
    }
}
