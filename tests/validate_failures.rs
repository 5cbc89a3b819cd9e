//! `perinet validate` fails closed: a LAMMPS that writes nothing does not
//! pass on an earlier validation's files, a LAMMPS that never ends is
//! killed after `--timeout-s`, `--update-references` with a LAMMPS that
//! writes junk leaves every committed reference as it was, a missing
//! `mpirun` is named, and a second validate into the same `--out` is
//! refused. Each runs in a temporary copy of the repository's cases
//! (`--root`), with fake LAMMPS scripts (no LAMMPS is needed).

use std::os::unix::fs::PermissionsExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

fn repo() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("perinet_valfail_{}_{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A root under `dir` holding the repository's LAMMPS cases `cases`: their
/// `lammps_inputs/<case>/` and `validation/reference/<case>/`.
fn root_with(dir: &Path, cases: &[&str]) -> PathBuf {
    let root = dir.join("root");
    for case in cases {
        for sub in ["lammps_inputs", "validation/reference"] {
            let (from, to) = (repo().join(sub).join(case), root.join(sub).join(case));
            std::fs::create_dir_all(&to).unwrap();
            for e in std::fs::read_dir(&from).unwrap() {
                let e = e.unwrap();
                std::fs::copy(e.path(), to.join(e.file_name())).unwrap();
            }
        }
    }
    root
}

/// An executable shell script `name` in `dir` with this body.
fn script(dir: &Path, name: &str, body: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, format!("#!/bin/sh\n{body}\n")).unwrap();
    std::fs::set_permissions(&p, std::fs::Permissions::from_mode(0o755)).unwrap();
    p
}

fn validate(root: &Path, out: &Path, lmp: &Path, extra: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_perinet"))
        .arg("validate")
        .arg("--root")
        .arg(root)
        .arg("--out")
        .arg(out)
        .arg("--lmp")
        .arg(lmp)
        .args(extra)
        .output()
        .unwrap()
}

fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

#[test]
fn a_lammps_that_writes_nothing_fails_on_an_earlier_validations_files() {
    let d = temp("stale");
    let root = root_with(&d, &["two_nodes_break"]);
    let out = d.join("out");
    // An earlier validation's files: the case's live LAMMPS outputs (the
    // committed ones, as validate lays them out) and its report.
    let live = out.join("two_nodes_break/lammps");
    std::fs::create_dir_all(&live).unwrap();
    for f in ["dump.lammpstrj", "log.lammps"] {
        std::fs::copy(
            root.join("validation/reference/two_nodes_break").join(f),
            live.join(f),
        )
        .unwrap();
    }
    std::fs::write(out.join("REPORT.md"), "16 cases, 0 failed").unwrap();
    let nothing = script(&d, "lmp_nothing.sh", "exit 0");
    let o = validate(&root, &out, &nothing, &[]);
    let t = text(&o);
    assert_eq!(o.status.code(), Some(2), "{t}");
    assert!(
        t.contains("lmp_nothing.sh` exited successfully but did not write")
            && t.contains("two_nodes_break/lammps/dump.lammpstrj"),
        "{t}"
    );
    assert!(!t.contains("0 failed"), "{t}");
    assert!(!live.join("dump.lammpstrj").exists());
    assert!(
        !out.join("REPORT.md").exists(),
        "the earlier report is left"
    );
    let _ = std::fs::remove_dir_all(&d);
}

/// Whether process `pid` is gone (or a zombie nobody has reaped yet).
fn gone(pid: &str) -> bool {
    match std::fs::read_to_string(format!("/proc/{pid}/stat")) {
        Err(_) => true,
        Ok(s) => s
            .rsplit_once(')')
            .is_some_and(|(_, rest)| rest.trim_start().starts_with('Z')),
    }
}

#[test]
fn a_lammps_that_never_ends_is_killed_after_the_timeout() {
    let d = temp("sleep");
    let root = root_with(&d, &["two_nodes_break"]);
    let out = d.join("out");
    // The shell waits for a child that sleeps: both must be killed.
    let pids = d.join("sleep.pid");
    let sleep = script(
        &d,
        "lmp_sleep.sh",
        &format!("sleep 100000 &\necho $! > {}\nwait", pids.display()),
    );
    let start = Instant::now();
    let o = validate(&root, &out, &sleep, &["--timeout-s", "2"]);
    let t = text(&o);
    assert_eq!(o.status.code(), Some(2), "{t}");
    assert!(start.elapsed() < Duration::from_secs(60), "{t}");
    assert!(
        t.contains("LAMMPS: `")
            && t.contains("lmp_sleep.sh` did not finish within the timeout of 2 s"),
        "{t}"
    );
    let pid = std::fs::read_to_string(&pids).unwrap();
    let pid = pid.trim();
    let deadline = Instant::now() + Duration::from_secs(5);
    while !gone(pid) && Instant::now() < deadline {
        std::thread::sleep(Duration::from_millis(50));
    }
    assert!(
        gone(pid),
        "the sleep the fake LAMMPS started (pid {pid}) still runs"
    );
    // The timeout is validated.
    let o = validate(&root, &out, &sleep, &["--timeout-s", "0"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).contains("`--timeout-s` = 0"), "{}", text(&o));
    let _ = std::fs::remove_dir_all(&d);
}

/// The bytes of every file under `dir`, by path.
fn snapshot(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    let mut all = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(p) = stack.pop() {
        for e in std::fs::read_dir(&p).unwrap() {
            let path = e.unwrap().path();
            if path.is_dir() {
                stack.push(path);
            } else {
                let bytes = std::fs::read(&path).unwrap();
                all.push((path, bytes));
            }
        }
    }
    all.sort();
    all
}

#[test]
fn update_references_with_a_junk_lammps_changes_no_committed_file() {
    let d = temp("junk");
    // block_wave (first) gets a valid new dump, two_nodes_break junk: the
    // first must not be replaced either.
    let root = root_with(&d, &["block_wave", "two_nodes_break"]);
    let before = snapshot(&root);
    let reference = root.join("validation/reference");
    let lmp = script(
        &d,
        "lmp_junk.sh",
        &format!(
            "case \"$(pwd)\" in\n*/block_wave) cat {r}/block_wave/dump.lammpstrj {r}/block_wave/dump.lammpstrj > dump.lammpstrj; cp {r}/block_wave/log.lammps log.lammps;;\n*) echo 'LAMMPS (junk)'; echo garbage > dump.lammpstrj; echo junk > log.lammps;;\nesac\nexit 0",
            r = reference.display()
        ),
    );
    let out = d.join("out");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("report.json"), "{}").unwrap();
    let o = validate(&root, &out, &lmp, &["--update-references"]);
    let t = text(&o);
    assert_eq!(o.status.code(), Some(2), "{t}");
    assert!(
        t.contains("two_nodes_break/dump.lammpstrj") && t.contains("garbage"),
        "{t}"
    );
    assert!(
        !out.join("report.json").exists(),
        "the earlier report is left"
    );
    assert!(!t.contains("references regenerated"), "{t}");
    assert!(before == snapshot(&root), "a committed file changed");
    // Junk that parses: a dump of the wrong atoms, a log without thermo.
    let lmp = script(
        &d,
        "lmp_wrong.sh",
        "printf 'ITEM: TIMESTEP\\n0\\nITEM: NUMBER OF ATOMS\\n1\\nITEM: BOX BOUNDS ff ff ff\\n0 1\\n0 1\\n0 1\\nITEM: ATOMS id x\\n1 0\\n' > dump.lammpstrj\necho 'LAMMPS (fake)' > log.lammps",
    );
    let o = validate(&root, &out, &lmp, &["--update-references"]);
    let t = text(&o);
    assert_eq!(o.status.code(), Some(2), "{t}");
    assert!(
        t.contains("block_wave/dump.lammpstrj: not a reference dump: step 0 holds 1 atoms, not the scene's 512 nodes"),
        "{t}"
    );
    assert!(before == snapshot(&root), "a committed file changed");
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn the_committed_references_pass_the_checks_of_a_new_one() {
    // The checks `--update-references` makes before replacing a reference
    // accept the committed ones (LAMMPS's own output).
    for case in [
        "block_wave",
        "two_nodes_break",
        "bar_fracture",
        "import_alpha",
    ] {
        let dir = repo().join("lammps_inputs").join(case);
        let out = temp(&format!("check_{case}"));
        let scene = perinet::interop::lammps::import::case_scene(&dir, &out).unwrap();
        let sim = perinet::sim::Simulation::from_scene(&scene).unwrap();
        let reference = repo().join("validation/reference").join(case);
        perinet::verify::validate::check_reference(&reference.join("dump.lammpstrj"), &sim, &scene)
            .unwrap_or_else(|e| panic!("{case}: {e}"));
        perinet::verify::validate::check_log(&reference.join("log.lammps"))
            .unwrap_or_else(|e| panic!("{case}: {e}"));
        let _ = std::fs::remove_dir_all(&out);
    }
}

#[test]
fn a_missing_mpirun_is_named() {
    let d = temp("mpirun");
    // A bpm case of two nodes that asks for 2 MPI ranks.
    let root = d.join("root");
    let case = root.join("lammps_inputs/bpm_two");
    std::fs::create_dir_all(&case).unwrap();
    let scene = std::fs::read_to_string(repo().join("lammps_inputs/two_nodes_break/scene.toml"))
        .unwrap()
        .replace(
            "break_rule = \"lammps\"",
            "break_rule = \"bpm\"\nadaptive_dt = false",
        )
        .replace("frames_ns = [", "dump_every = 10\nframes_ns = [0.0, ")
        .replace("name = \"two\"", "# MPI: 2\nname = \"bpm_two\"");
    std::fs::write(case.join("scene.toml"), scene).unwrap();
    let export = Command::new(env!("CARGO_BIN_EXE_perinet"))
        .arg("export-lammps")
        .arg(case.join("scene.toml"))
        .arg("--out")
        .arg(d.join("export"))
        .args(["--bonds", "bpm", "--force"])
        .output()
        .unwrap();
    assert!(export.status.success(), "{}", text(&export));
    std::fs::copy(d.join("export/in.lammps"), case.join("in.lammps")).unwrap();
    std::fs::create_dir_all(root.join("validation/reference/bpm_two")).unwrap();
    // The one-rank "LAMMPS" returns perinet's own dump; no mpirun beside it
    // or on PATH.
    let lmp = script(
        &d,
        "lmp_copy.sh",
        "PATH=/usr/bin:/bin\ncp ../perinet/dump.lammpstrj dump.lammpstrj\necho 'LAMMPS (fake)' > log.lammps",
    );
    let empty = d.join("empty_path");
    std::fs::create_dir_all(&empty).unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_perinet"))
        .arg("validate")
        .arg("--root")
        .arg(&root)
        .arg("--out")
        .arg(d.join("out"))
        .arg("--lmp")
        .arg(&lmp)
        .env("PATH", &empty)
        .env_remove("PERINET_MPIRUN")
        .output()
        .unwrap();
    let t = text(&o);
    assert_eq!(o.status.code(), Some(2), "{t}");
    assert!(
        t.contains("mpirun: cannot start `mpirun`") && t.contains("on 2 ranks"),
        "{t}"
    );
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_second_validate_into_the_same_out_is_refused() {
    let d = temp("lock");
    let root = root_with(&d, &["two_nodes_break"]);
    let out = d.join("out");
    let started = d.join("started");
    let sleep = script(
        &d,
        "lmp_slow.sh",
        &format!("touch {}\nsleep 30", started.display()),
    );
    let mut first = Command::new(env!("CARGO_BIN_EXE_perinet"))
        .arg("validate")
        .arg("--root")
        .arg(&root)
        .arg("--out")
        .arg(&out)
        .arg("--lmp")
        .arg(&sleep)
        .args(["--timeout-s", "30"])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let deadline = Instant::now() + Duration::from_secs(120);
    while !started.exists() && Instant::now() < deadline {
        std::thread::sleep(Duration::from_millis(50));
    }
    assert!(started.exists(), "the first validate did not reach LAMMPS");
    let o = validate(&root, &out, &sleep, &[]);
    let t = text(&o);
    let _ = first.kill();
    let _ = first.wait();
    assert_eq!(o.status.code(), Some(2), "{t}");
    assert!(t.contains("perinet validate"), "{t}");
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn update_references_replaces_them_once_every_new_one_is_checked() {
    // The control of the junk test: a "LAMMPS" whose output is valid (the
    // committed dump twice over, its frames alike) replaces the reference.
    let d = temp("update_ok");
    let root = root_with(&d, &["two_nodes_break"]);
    let reference = root.join("validation/reference/two_nodes_break");
    let orig = d.join("orig");
    std::fs::create_dir_all(&orig).unwrap();
    for f in ["dump.lammpstrj", "log.lammps"] {
        std::fs::copy(reference.join(f), orig.join(f)).unwrap();
    }
    let lmp = script(
        &d,
        "lmp_twice.sh",
        &format!(
            "cat {o}/dump.lammpstrj {o}/dump.lammpstrj > dump.lammpstrj\ncp {o}/log.lammps log.lammps",
            o = orig.display()
        ),
    );
    let o = validate(&root, &d.join("out"), &lmp, &["--update-references"]);
    let t = text(&o);
    assert_eq!(o.status.code(), Some(0), "{t}");
    assert!(t.contains("references regenerated: two_nodes_break"), "{t}");
    let dump = std::fs::read(orig.join("dump.lammpstrj")).unwrap();
    assert_eq!(
        std::fs::read(reference.join("dump.lammpstrj")).unwrap(),
        [dump.clone(), dump].concat()
    );
    let leftover: Vec<_> = std::fs::read_dir(&reference)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .filter(|n| n.to_string_lossy().ends_with(".tmp"))
        .collect();
    assert!(leftover.is_empty(), "{leftover:?}");
    let _ = std::fs::remove_dir_all(&d);
}
