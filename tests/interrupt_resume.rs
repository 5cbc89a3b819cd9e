//! Interrupt is not loss: a `perinet run` stopped by SIGINT at a random
//! step (then its resume stopped again), and resumed to its end, writes
//! the bytes an uninterrupted run writes: `energy.csv`, the dump, every
//! frame, and `summary.json` but for its timings.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

/// Steps of the runs: long enough (a few seconds in a release build) for
/// a signal to land well before the end.
const STEPS: u64 = 30000;
/// `run.energy_every` of the scene.
const EVERY: u64 = 20;

/// The summary's fields that depend on the machine, not the run.
const TIMINGS: [&str; 7] = [
    "wall_seconds",
    "node_steps_per_second",
    "bond_updates_per_second",
    "peak_rss_bytes",
    "peak_rss_bytes_per_node",
    "peak_rss_bytes_per_bond_entry",
    "threads",
];

fn perinet(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_perinet"))
        .args(args)
        .output()
        .unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// The tiny scene for [`STEPS`] steps with frames at a fifth, two fifths
/// … of `end` ns (none without it), rows every [`EVERY`] steps,
/// checkpoints every 5000 steps.
fn scene(d: &Path, end: Option<f64>) -> PathBuf {
    let frames: Vec<String> = end
        .map(|t| {
            (1..5)
                .map(|k| format!("{:e}", t * k as f64 / 5.0))
                .collect()
        })
        .unwrap_or_default();
    let text = common::TINY
        .replace("steps = 400", &format!("steps = {STEPS}"))
        .replace("checkpoint_every = 100", "checkpoint_every = 5000")
        .replace(
            "energy_every = 20",
            &format!(
                "energy_every = {EVERY}\nframes_ns = [{}]",
                frames.join(", ")
            ),
        );
    let p = d.join("long.toml");
    std::fs::write(&p, text).unwrap();
    p
}

/// The simulated time of the tiny scene's [`STEPS`] steps, ns (its
/// adaptive step changes during the run).
fn end_time(d: &Path) -> f64 {
    let p = scene(d, None);
    let out = d.join("end");
    let o = perinet(&[
        "run",
        p.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    s["time_ns"].as_f64().unwrap()
}

/// Rows in `energy.csv` of `dir` so far (header excluded).
fn rows(dir: &Path) -> usize {
    std::fs::read(dir.join("energy.csv")).map_or(0, |b| {
        b.iter().filter(|c| **c == b'\n').count().saturating_sub(1)
    })
}

/// A number in `lo..hi` from the clock: where the signal lands changes
/// from run to run (it is printed when the test fails).
fn random_in(lo: usize, hi: usize) -> usize {
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .subsec_nanos() as usize;
    lo + nanos % (hi - lo)
}

/// Runs `args`, waits for `rows_wanted` rows in `dir`'s energy.csv beyond
/// `rows_before`, sends SIGINT and returns the output and the row count
/// at the signal.
fn interrupt(args: &[&str], dir: &Path, rows_wanted: usize) -> (Output, usize) {
    let child = Command::new(env!("CARGO_BIN_EXE_perinet"))
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while rows(dir) < rows_wanted && start.elapsed() < Duration::from_secs(120) {
        std::thread::sleep(Duration::from_millis(1));
    }
    let at = rows(dir);
    let kill = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    (child.wait_with_output().unwrap(), at)
}

/// `summary.json` of `dir` without [`TIMINGS`].
fn summary(dir: &Path) -> serde_json::Value {
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    for k in TIMINGS {
        v.as_object_mut().unwrap().remove(k);
    }
    v
}

/// The names of the frames in `dir`, sorted.
fn frames(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with("frame_"))
        .collect();
    v.sort();
    v
}

/// Asserts that an interrupted invocation stopped as SIGINT asks: exit
/// 130, the message naming the signal and the resume, a checkpoint, a
/// summary with status `interrupted`, before the end.
fn assert_interrupted(o: &Output, dir: &Path, what: &str) -> u64 {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(130), "{what}: {err}");
    assert!(
        err.contains("interrupted by SIGINT at step")
            && err.contains(&format!("perinet run --resume {}", dir.display())),
        "{what}: {err}"
    );
    assert!(dir.join("checkpoint.bin").is_file(), "{what}");
    let s = summary(dir);
    assert_eq!(s["status"], "interrupted", "{what}: {s}");
    let step = s["steps"].as_u64().unwrap();
    assert!(
        step < STEPS,
        "{what}: the signal came after the end ({step})"
    );
    step
}

#[test]
fn a_run_interrupted_by_sigint_at_random_steps_then_resumed_is_byte_identical() {
    let d = common::tmp_dir("sigint");
    let scene = scene(&d, Some(end_time(&d)));
    let sc = scene.to_str().unwrap();
    let one = d.join("one");
    let o = perinet(&[
        "run",
        sc,
        "--out",
        one.to_str().unwrap(),
        "--quiet",
        "--accept-untrusted",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let total_rows = (STEPS / EVERY) as usize;
    let cut = d.join("cut");
    let c = cut.to_str().unwrap();
    // The first signal in the first half of the run, the second in the
    // resume, before three quarters.
    let first = random_in(2, total_rows / 2);
    let (o, at) = interrupt(
        &["run", sc, "--out", c, "--quiet", "--accept-untrusted"],
        &cut,
        first,
    );
    let s1 = assert_interrupted(&o, &cut, &format!("run (signal at row {at})"));
    let second = random_in(rows(&cut) + 2, 3 * total_rows / 4);
    let (o, at) = interrupt(
        &["run", "--resume", c, "--quiet", "--accept-untrusted"],
        &cut,
        second,
    );
    let s2 = assert_interrupted(&o, &cut, &format!("resume (signal at row {at})"));
    assert!(s2 > s1, "the resume went on: {s1} -> {s2}");
    let o = perinet(&["run", "--resume", c, "--quiet", "--accept-untrusted"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let why = format!("interrupted at steps {s1} and {s2}");
    for f in ["energy.csv", "dump.lammpstrj"] {
        let (a, b) = (
            std::fs::read(one.join(f)).unwrap(),
            std::fs::read(cut.join(f)).unwrap(),
        );
        assert!(a == b, "{f} differs from the uninterrupted run's ({why})");
    }
    let names = frames(&one);
    assert_eq!(names.len(), 6, "t = 0, four frames and the end: {names:?}");
    assert_eq!(frames(&cut), names, "{why}");
    for f in &names {
        let (a, b) = (
            std::fs::read(one.join(f)).unwrap(),
            std::fs::read(cut.join(f)).unwrap(),
        );
        assert!(a == b, "{f} differs from the uninterrupted run's ({why})");
    }
    assert_eq!(summary(&cut), summary(&one), "{why}");
    assert_eq!(summary(&one)["status"], "completed");
    let _ = std::fs::remove_dir_all(&d);
}
