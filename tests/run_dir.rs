//! A run directory is one run: a fresh run refuses a directory holding
//! another run's outputs unless `--force` (which removes those files and
//! no other), never overwrites the user's scene file, and `--resume`
//! refuses a scene.toml edited since the run or a checkpoint of another run.

use std::ffi::OsString;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

mod common;

fn perinet(args: Vec<OsString>) -> Output {
    Command::new(env!("CARGO_BIN_EXE_perinet"))
        .args(args)
        .arg("--quiet")
        .output()
        .unwrap()
}

fn os(s: &[&str]) -> Vec<OsString> {
    s.iter().map(OsString::from).collect()
}

fn run(scene: &Path, out: &Path, extra: &[&str]) -> Output {
    let mut a = vec!["run".into(), scene.into(), "--out".into(), out.into()];
    a.extend(os(extra));
    perinet(a)
}

fn resume(dir: &Path, extra: &[&str]) -> Output {
    let mut a = vec!["run".into(), "--resume".into(), dir.into()];
    a.extend(os(extra));
    perinet(a)
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn scene_file(d: &Path, name: &str) -> PathBuf {
    let p = d.join(name);
    std::fs::write(&p, common::PULLED_BLOCK).unwrap();
    p
}

#[test]
fn a_second_fresh_run_refuses_unless_forced_and_force_removes_only_run_files() {
    let d = common::tmp_dir("fresh");
    let scene = scene_file(&d, "block.toml");
    let out = d.join("out");
    let o = run(&scene, &out, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let energy = std::fs::read(out.join("energy.csv")).unwrap();
    let o = run(&scene, &out, &["--steps", "3"]);
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(
        e.contains("`--out`") && e.contains("energy.csv") && e.contains("--force"),
        "{e}"
    );
    // Refused before anything is written: no word of outputs to resume.
    assert!(!e.contains("valid up to the last row"), "{e}");
    assert_eq!(std::fs::read(out.join("energy.csv")).unwrap(), energy);
    // --force: the run's files (a stale frame included) go, others stay.
    std::fs::write(out.join("notes.txt"), "mine").unwrap();
    std::fs::write(out.join("frame_0099.vtk"), "stale").unwrap();
    std::fs::write(out.join("frame_notes.vtk"), "mine too").unwrap();
    let o = run(&scene, &out, &["--steps", "3", "--force"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!out.join("frame_0099.vtk").exists());
    assert_eq!(
        std::fs::read_to_string(out.join("notes.txt")).unwrap(),
        "mine"
    );
    assert!(out.join("frame_notes.vtk").exists());
    assert_ne!(std::fs::read(out.join("energy.csv")).unwrap(), energy);
    // A scene.toml of the user's (not perinet's serialization) is never
    // removed: --force refuses, naming it, and removes nothing.
    std::fs::write(out.join("scene.toml"), common::PULLED_BLOCK).unwrap();
    let o = run(&scene, &out, &["--force"]);
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(e.contains("--force") && e.contains("scene.toml"), "{e}");
    assert_eq!(
        std::fs::read_to_string(out.join("scene.toml")).unwrap(),
        common::PULLED_BLOCK
    );
    assert!(out.join("energy.csv").exists());
    // A directory with other files only is no run: it runs.
    let other = d.join("other");
    std::fs::create_dir_all(&other).unwrap();
    std::fs::write(other.join("notes.txt"), "mine").unwrap();
    let o = run(&scene, &other, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(other.join("notes.txt").exists());
}

#[test]
fn the_scene_directory_is_refused_as_out() {
    let d = common::tmp_dir("scene_dir");
    for name in ["scene.toml", "block.toml"] {
        let scene = scene_file(&d, name);
        for extra in [&[][..], &["--force"][..]] {
            let o = run(&scene, &d, extra);
            assert_eq!(o.status.code(), Some(2), "{name} {extra:?}");
            let e = stderr(&o);
            assert!(
                e.contains("`--out`") && e.contains(&scene.display().to_string()),
                "{e}"
            );
            assert_eq!(
                std::fs::read_to_string(&scene).unwrap(),
                common::PULLED_BLOCK
            );
            assert!(!d.join("energy.csv").exists());
        }
        std::fs::remove_file(&scene).unwrap();
    }
    // Given as `.` from inside the directory, too.
    let scene = scene_file(&d, "scene.toml");
    let o = Command::new(env!("CARGO_BIN_EXE_perinet"))
        .current_dir(&d)
        .args(["run", "scene.toml", "--out", ".", "--quiet"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert_eq!(
        std::fs::read_to_string(&scene).unwrap(),
        common::PULLED_BLOCK
    );
}

#[test]
fn resume_refuses_an_edited_scene_and_a_checkpoint_of_another_run() {
    let d = common::tmp_dir("resume");
    let scene = scene_file(&d, "block.toml");
    let (a, b) = (d.join("a"), d.join("b"));
    for (out, seed) in [(&a, "1"), (&b, "2")] {
        let o = run(&scene, out, &["--seed", seed]);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    let text = std::fs::read_to_string(a.join("scene.toml")).unwrap();
    assert!(text.contains("seed = 1"), "{text}");
    // Edited: another seed.
    std::fs::write(a.join("scene.toml"), text.replace("seed = 1", "seed = 3")).unwrap();
    let o = resume(&a, &["--steps", "8"]);
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(
        e.contains("the scene changed") && e.contains("scene.toml"),
        "{e}"
    );
    // Restored: it resumes.
    std::fs::write(a.join("scene.toml"), &text).unwrap();
    let ck = std::fs::read(a.join("checkpoint.bin")).unwrap();
    let o = resume(&a, &["--steps", "8"]);
    assert!(o.status.success(), "{}", stderr(&o));
    // b's checkpoint (seed 2, same node count) in a: another run.
    std::fs::copy(b.join("checkpoint.bin"), a.join("checkpoint.bin")).unwrap();
    let o = resume(&a, &["--steps", "12"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("another run"), "{}", stderr(&o));
    // And a's own (older) checkpoint resumes again.
    std::fs::write(a.join("checkpoint.bin"), ck).unwrap();
    let o = resume(&a, &["--steps", "8"]);
    assert!(o.status.success(), "{}", stderr(&o));
}

/// `--force` recognises a run's scene.toml as perinet's serialization of a
/// scene (text = serialization of its own parse): that holds for every
/// shipped scene, so --force never refuses a run directory of theirs.
#[test]
fn shipped_scenes_serialize_to_a_fixed_point() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let mut files: Vec<PathBuf> = std::fs::read_dir(root.join("scenes"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    // The validation cases (validate reruns into its own directories with
    // force), some with LAMMPS data files.
    for e in std::fs::read_dir(root.join("lammps_inputs")).unwrap() {
        let p = e.unwrap().path().join("scene.toml");
        if p.exists() {
            files.push(p);
        }
    }
    let mut n = 0;
    for p in files {
        let mut s = perinet::input::scene::Scene::from_file(&p, &[]).unwrap();
        // As a run stores it: data files by absolute path.
        for d in &mut s.lammps_data {
            let abs = s.base_dir.join(&d.path);
            d.path = std::fs::canonicalize(&abs).unwrap().display().to_string();
        }
        let text = toml::to_string(&s).unwrap();
        let back = perinet::input::scene::Scene::from_toml_str(&text, "scene.toml", &[])
            .unwrap_or_else(|e| panic!("{}: {e}", p.display()));
        assert_eq!(toml::to_string(&back).unwrap(), text, "{}", p.display());
        n += 1;
    }
    assert!(n > 10, "{n} scenes");
}

/// An initial velocity (or a velocity boundary) so large that the step-0
/// kinetic energy is not a finite number is refused before anything is
/// written, naming the velocity and its value: no `inf` in energy.csv.
#[test]
fn a_non_finite_step_zero_energy_is_refused_before_writing() {
    let d = common::tmp_dir("inf_energy");
    let scene = scene_file(&d, "block.toml");
    let out = d.join("out");
    for (set, field) in [
        (
            "initial_velocity.velocity_to=[1e300, 0, 0]",
            "`initial_velocity.velocity_to` = [1e300, 0.0, 0.0]",
        ),
        (
            "boundary.1.velocity_nm_per_ns=[0, 1e300, 0]",
            "`boundary[1].velocity_nm_per_ns` = [0.0, 1e300, 0.0]",
        ),
    ] {
        let o = run(&scene, &out, &["--set", set]);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{e}");
        assert!(
            e.contains(field) && e.contains("kinetic energy at step 0 is inf"),
            "{e}"
        );
        assert!(!e.contains("valid up to the last row"), "{e}");
        assert!(!out.exists(), "{set}: wrote {}", out.display());
    }
}

/// A resumed run removes what is newer than its checkpoint before it goes
/// on: the earlier invocation's summary.json (killed, the resumed run must
/// not leave a "completed" behind) and frames numbered past the
/// checkpoint's count.
#[test]
fn a_killed_resume_leaves_no_stale_summary_or_frames() {
    let d = common::tmp_dir("stale_summary");
    let scene = scene_file(&d, "block.toml");
    let out = d.join("out");
    let o = run(&scene, &out, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(out.join("summary.json").exists());
    let done = std::fs::metadata(out.join("energy.csv")).unwrap().len();
    // frame_0000 is the run's own (at the end); frame_0007 is stale.
    assert!(out.join("frame_0000.vtk").exists());
    std::fs::write(out.join("frame_0007.vtk"), "stale").unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_perinet"))
        .args(["run", "--quiet", "--steps", "100000000", "--resume"])
        .arg(&out)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let t = std::time::Instant::now();
    while std::fs::metadata(out.join("energy.csv")).unwrap().len() <= done {
        assert!(t.elapsed().as_secs() < 60, "the resumed run wrote no row");
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    assert!(child.try_wait().unwrap().is_none(), "ended before the kill");
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(!out.join("summary.json").exists(), "a stale summary.json");
    assert!(!out.join("frame_0007.vtk").exists(), "a stale frame");
    assert!(out.join("frame_0000.vtk").exists());
}

/// A write that fails part-way (here the file-size limit, `EFBIG`, as a
/// full disk gives `ENOSPC`) leaves energy.csv whole up to its last row:
/// the partial row is cut off again, and the run exits non-zero naming the
/// file.
#[cfg(unix)]
#[test]
fn a_failed_write_leaves_energy_csv_whole_to_its_last_row() {
    let d = common::tmp_dir("efbig");
    let scene = d.join("block.toml");
    std::fs::write(
        &scene,
        common::PULLED_BLOCK.replace("steps = 5", "steps = 400"),
    )
    .unwrap();
    let out = d.join("out");
    // 32 blocks of 512 bytes: the rows (about 300 bytes each) cross it
    // mid-row; SIGXFSZ ignored, so the write fails with EFBIG instead.
    let o = Command::new("sh")
        .arg("-c")
        .arg("trap '' XFSZ; ulimit -f 32; exec \"$0\" run \"$1\" --out \"$2\" --quiet")
        .arg(env!("CARGO_BIN_EXE_perinet"))
        .arg(&scene)
        .arg(&out)
        .output()
        .unwrap();
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(e.contains("energy.csv"), "{e}");
    let text = std::fs::read_to_string(out.join("energy.csv")).unwrap();
    assert!(
        text.len() > 1000 && text.len() < 16384,
        "{} bytes",
        text.len()
    );
    assert!(text.ends_with('\n'), "energy.csv ends mid-row");
    let cols = text.lines().next().unwrap().split(',').count();
    for (k, line) in text.lines().enumerate() {
        assert_eq!(line.split(',').count(), cols, "row {k} is not whole");
    }
}

#[test]
fn frame_format_none_writes_the_frames_dump_alone() {
    // The same run with ASCII frames and with run.frame_format = "none":
    // the second writes no frame_NNNN.vtk, and its dump (the frames'
    // steps and the extra dump steps) and energy rows are byte-identical.
    let d = common::tmp_dir("run_dir_frame_none");
    let scene = scene_file(&d, "pulled.toml");
    let sets = |fmt: &str| {
        vec![
            "--steps".to_string(),
            "40".into(),
            "--set".into(),
            format!("run.frame_format=\"{fmt}\""),
            "--set".into(),
            "run.dump_every=15".into(),
            "--set".into(),
            "run.energy_every=5".into(),
        ]
    };
    let mut outs = Vec::new();
    for fmt in ["ascii", "none"] {
        let out = d.join(fmt);
        let extra = sets(fmt);
        let extra: Vec<&str> = extra.iter().map(String::as_str).collect();
        let o = run(&scene, &out, &extra);
        assert!(o.status.success(), "{fmt}: {}", stderr(&o));
        outs.push(out);
    }
    let vtk = |dir: &Path| {
        std::fs::read_dir(dir)
            .unwrap()
            .filter(|e| {
                e.as_ref()
                    .unwrap()
                    .file_name()
                    .to_string_lossy()
                    .ends_with(".vtk")
            })
            .count()
    };
    assert!(vtk(&outs[0]) >= 1, "the ASCII run writes its final frame");
    assert_eq!(vtk(&outs[1]), 0, "frame_format = none writes no VTK file");
    for f in ["dump.lammpstrj", "energy.csv"] {
        let a = std::fs::read(outs[0].join(f)).unwrap();
        let b = std::fs::read(outs[1].join(f)).unwrap();
        assert!(!a.is_empty(), "{f} is empty");
        assert!(a == b, "{f} differs between ascii and none");
    }
    let dump = std::fs::read_to_string(outs[1].join("dump.lammpstrj")).unwrap();
    // The frame at step 0, steps 15 and 30 (dump_every) and the final
    // frame at 40.
    let steps: Vec<&str> = dump
        .split("ITEM: TIMESTEP\n")
        .skip(1)
        .filter_map(|f| f.lines().next())
        .collect();
    assert_eq!(steps, ["0", "15", "30", "40"], "dump frames");
}
