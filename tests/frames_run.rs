//! A run's VTK frames as files: a frame at t = 0, the series file listing
//! every frame with its step and time, the same bytes after an interrupted
//! run is resumed, in every `run.frame_format`; and the frames read by
//! third-party readers (`validation/readers/check_frames.py`: vtk,
//! PyVista, meshio).
//!
//! The readers' Python is `$PERINET_READERS_PY`, else `.venv-readers/` at
//! the repository root (`validation/readers.sh` installs it). Without
//! either that test says so and passes, except under CI (`CI=true`),
//! where a missing Python fails it.

use perinet::input::scene::{BoundarySpec, FrameFormat, RegionSpec, RunSpec, Scene, SceneBuilder};
use perinet::io::run::{resume, run_scene, RunOptions};
use std::path::{Path, PathBuf};

mod common;

const FORMATS: [(&str, FrameFormat); 4] = [
    ("ascii", FrameFormat::Ascii),
    ("binary", FrameFormat::Binary),
    ("vtp", FrameFormat::Vtp),
    ("vtu", FrameFormat::Vtu),
];

/// A small membrane pulled apart (bonds break), frames at 0.05 and 0.2 ns
/// and at the end of its 300 steps, in `format`.
fn scene(format: FrameFormat) -> Scene {
    let base =
        Scene::from_file(&common::manifest("tests/scenes/good/box_fixed.toml"), &[]).unwrap();
    SceneBuilder::from(base)
        .with_run(RunSpec {
            steps: Some(300),
            energy_every: 20,
            frames_ns: vec![0.05, 0.2],
            frame_format: format,
            ..RunSpec::default()
        })
        .boundary(BoundarySpec::fixed(
            "left",
            RegionSpec::box_nm([-1.0; 3], [4.0, 21.0, 6.0]),
        ))
        .boundary(BoundarySpec::velocity(
            "right",
            RegionSpec::box_nm([30.0, -1.0, -1.0], [45.0, 21.0, 6.0]),
            [200.0, 0.0, 0.0],
        ))
        .build()
        .unwrap()
}

fn opts(out: &Path) -> RunOptions {
    RunOptions {
        out: out.to_path_buf(),
        accept_untrusted: true,
        ..RunOptions::default()
    }
}

/// The frame files and the series of a run directory, sorted by name.
fn frame_files(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with("frame"))
        .collect();
    v.sort();
    v
}

/// Each format writes frame_0000 at step 0 (t = 0), then the frames due,
/// listed in order with their steps and times in `frames.EXT.series`.
#[test]
fn every_format_writes_a_frame_at_zero_and_a_series() {
    let d = common::tmp_dir("series");
    for (name, format) in FORMATS {
        let out = d.join(name);
        run_scene(&scene(format), &opts(&out)).unwrap();
        let ext = format.extension().unwrap();
        let want: Vec<String> = (0..4)
            .map(|k| format!("frame_{k:04}.{ext}"))
            .chain([format!("frames.{ext}.series")])
            .collect();
        assert_eq!(frame_files(&out), want, "{name}");
        let text = std::fs::read_to_string(out.join(format!("frames.{ext}.series"))).unwrap();
        let s: serde_json::Value = serde_json::from_str(&text).unwrap();
        assert_eq!(s["file-series-version"], "1.0");
        let files = s["files"].as_array().unwrap();
        let steps: Vec<u64> = files.iter().map(|f| f["step"].as_u64().unwrap()).collect();
        let times: Vec<f64> = files.iter().map(|f| f["time"].as_f64().unwrap()).collect();
        assert_eq!((steps[0], times[0]), (0, 0.0), "{name}");
        assert_eq!(steps[3], 300, "{name}");
        assert!(steps.windows(2).all(|w| w[0] < w[1]), "{name}: {steps:?}");
        assert!(
            (times[1] - 0.05).abs() < 2e-3 && (times[2] - 0.2).abs() < 2e-3,
            "{times:?}"
        );
        for (k, f) in files.iter().enumerate() {
            assert_eq!(f["name"], want[k].as_str());
            let (step, time) = perinet::formats::vtk::read_title(&out.join(&want[k])).unwrap();
            assert_eq!((step, time.to_bits()), (steps[k], times[k].to_bits()));
        }
    }
}

/// An interrupted run (stopped after 100 steps, with a stale frame and
/// series entry past its checkpoint as a kill leaves them) resumed to
/// the end has the frames and series of an uninterrupted run, byte for
/// byte.
#[test]
fn a_resumed_run_writes_the_frames_and_series_of_one_run() {
    let d = common::tmp_dir("resume");
    for (name, format) in [("binary", FrameFormat::Binary), ("vtp", FrameFormat::Vtp)] {
        let ext = format.extension().unwrap();
        let one = d.join(format!("{name}_one"));
        run_scene(&scene(format), &opts(&one)).unwrap();
        let split = d.join(format!("{name}_split"));
        let first = RunOptions {
            stop_after: Some(100),
            ..opts(&split)
        };
        run_scene(&scene(format), &first).unwrap();
        let series = split.join(format!("frames.{ext}.series"));
        let before = std::fs::read_to_string(&series).unwrap();
        assert_eq!(before.matches("\"name\"").count(), 2, "{before}");
        std::fs::write(split.join(format!("frame_0002.{ext}")), "stale").unwrap();
        std::fs::write(&series, before.replace("]\n}", "  {\"name\": \"x\"}\n]\n}")).unwrap();
        resume(&split, &opts(&split)).unwrap();
        let files = frame_files(&one);
        assert_eq!(files, frame_files(&split), "{name}");
        for f in &files {
            let (a, b) = (std::fs::read(one.join(f)), std::fs::read(split.join(f)));
            assert!(a.unwrap() == b.unwrap(), "{name}: {f} differs");
        }
    }
}

/// The readers' Python, or why there is none.
fn readers_python() -> Result<PathBuf, String> {
    if let Ok(p) = std::env::var("PERINET_READERS_PY") {
        return Ok(PathBuf::from(p));
    }
    let p = common::manifest(".venv-readers/bin/python");
    if p.is_file() {
        Ok(p)
    } else {
        Err(format!(
            "no PERINET_READERS_PY and no {} (bash validation/readers.sh installs it)",
            p.display()
        ))
    }
}

/// vtk, PyVista and meshio read the frames of every format: the checks
/// of `validation/readers/check_frames.py`, and the four runs equal.
#[test]
fn third_party_readers_read_every_format() {
    let py = match readers_python() {
        Ok(p) => p,
        Err(why) if std::env::var("CI").is_ok_and(|v| v == "true") => {
            panic!("under CI the readers must be installed: {why}")
        }
        Err(why) => {
            eprintln!("skipped: {why}");
            return;
        }
    };
    let d = common::tmp_dir("readers");
    let mut dirs = Vec::new();
    for (name, format) in FORMATS {
        let out = d.join(name);
        run_scene(&scene(format), &opts(&out)).unwrap();
        dirs.push(out);
    }
    let o = std::process::Command::new(&py)
        .arg(common::manifest("validation/readers/check_frames.py"))
        .args(&dirs)
        .output()
        .expect("the readers' Python runs");
    let (out, err) = (
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr),
    );
    assert!(o.status.success(), "check_frames.py failed:\n{out}\n{err}");
    assert_eq!(out.matches("ok: ").count(), 5, "{out}");
    assert!(out.contains("read by meshio, pyvista, vtk"), "{out}");
    assert!(
        out.contains("the 4 runs hold the same frames bit for bit"),
        "{out}"
    );
}

/// The readers' Python, `None` (with a note) outside CI when there is
/// none; under CI a missing reader fails.
fn readers_or_skip() -> Option<PathBuf> {
    match readers_python() {
        Ok(p) => Some(p),
        Err(why) if std::env::var("CI").is_ok_and(|v| v == "true") => {
            panic!("under CI the readers must be installed: {why}")
        }
        Err(why) => {
            eprintln!("skipped: {why}");
            None
        }
    }
}

/// Runs `script` (under validation/readers/) on `dir`; its stdout, and a
/// failure with both streams when it exits non-zero.
fn check_script(py: &Path, script: &str, dir: &Path) -> String {
    let o = std::process::Command::new(py)
        .arg(common::manifest(&format!("validation/readers/{script}")))
        .arg(dir)
        .output()
        .expect("the readers' Python runs");
    let (out, err) = (
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr),
    );
    assert!(o.status.success(), "{script} failed:\n{out}\n{err}");
    out
}

/// OVITO reads `network.data` with its bonds and the dump as its
/// trajectory with each frame's time (`check_ovito.py`); pandas reads
/// `energy.csv` and `summary.json` against `units.json`, and MDAnalysis
/// the dump of a run with `run.dump_time = false` (`check_tables.py`:
/// MDAnalysis 2.11 refuses `ITEM: TIME`, which the default dump has, and
/// that refusal is checked too).
#[test]
fn ovito_pandas_and_mdanalysis_read_a_run() {
    let Some(py) = readers_or_skip() else { return };
    let d = common::tmp_dir("readers_tables");
    let (timed, plain) = (d.join("timed"), d.join("plain"));
    run_scene(&scene(FrameFormat::Binary), &opts(&timed)).unwrap();
    let mut s = scene(FrameFormat::Binary);
    s.run.dump_time = false;
    run_scene(&s, &opts(&plain)).unwrap();
    let out = check_script(&py, "check_ovito.py", &timed);
    assert_eq!(out.matches(": ok: ").count(), 3, "{out}");
    assert!(
        out.contains("ok: time: every frame's Time is its ITEM: TIME"),
        "{out}"
    );
    let out = check_script(&py, "check_tables.py", &plain);
    assert_eq!(out.matches(": ok: ").count(), 3, "{out}");
    assert!(out.contains("(MDAnalysis"), "{out}");
    let o = std::process::Command::new(&py)
        .arg(common::manifest("validation/readers/check_tables.py"))
        .arg(&timed)
        .output()
        .unwrap();
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        !o.status.success() && out.contains("run.dump_time=false"),
        "MDAnalysis 2.11 reads ITEM: TIME now: drop the switch's note\n{out}"
    );
}
