//! `perinet::io::run_dir::RunDir` on a real short run: the scene, the
//! energy rows with their units, the frames and the dump frames with
//! their steps and times (checked against the files and the summary),
//! a series file and a dump with `ITEM: TIME` preferred when present, and
//! refusals that name what is wrong.

mod common;

use common::{tmp_path, TINY};
use perinet::formats::dump::read_dump;
use perinet::formats::energy_csv::EnergyTable;
use perinet::io::run::{run_scene, RunOptions};
use perinet::io::run_dir::RunDir;
use perinet::Scene;
use std::path::{Path, PathBuf};

/// The tiny scene (rows every 20 steps, dump every 50) with VTK frames at
/// 0.004 and 0.009 ns, run for its 400 steps into `name`.
fn tiny_run(name: &str) -> PathBuf {
    let sets = vec!["run.frames_ns=[0.004, 0.009]".to_string()];
    let scene = Scene::from_toml_str(TINY, "tiny.toml", &sets).expect("the tiny scene");
    let out = tmp_path(name);
    let opts = RunOptions {
        out: out.clone(),
        ..RunOptions::default()
    };
    run_scene(&scene, &opts).expect("the run");
    out
}

fn copy_dir(from: &Path, to: &Path) {
    let _ = std::fs::remove_dir_all(to);
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        if e.file_type().unwrap().is_file() {
            std::fs::copy(e.path(), to.join(e.file_name())).unwrap();
        }
    }
}

#[test]
fn reads_a_real_run() {
    let out = tiny_run("real");
    let run = RunDir::open(&out).expect("a run directory");
    assert_eq!(run.scene().unwrap().name, "tiny");
    // Energy rows with their units, the file's values.
    let e = run.energy().unwrap();
    let direct = EnergyTable::read(&out.join("energy.csv")).unwrap();
    assert_eq!(e.table.names, direct.names);
    assert_eq!(e.table.rows, direct.rows);
    assert_eq!(e.table.rows.len(), 21);
    for (n, u) in [
        ("time", "ns"),
        ("kinetic", "aJ"),
        ("right_fx", "nN"),
        ("step", "1"),
    ] {
        assert_eq!(e.unit(n), Some(u), "{n}");
    }
    // VTK frames: t = 0, the two asked for and the end.
    let frames = run.frames().unwrap();
    assert_eq!(frames.len(), 4, "{frames:?}");
    assert!(frames
        .windows(2)
        .all(|w| w[0].step < w[1].step && w[0].time_ns < w[1].time_ns));
    let s = run.summary().unwrap();
    let last = frames.last().unwrap();
    assert_eq!(last.step as f64, s.num("steps").unwrap());
    assert_eq!(last.time_ns, s.num("time_ns").unwrap());
    // Frames are written at the step nearest the time asked for.
    let dt = s.num("dt_max").unwrap();
    assert_eq!((frames[0].step, frames[0].time_ns), (0, 0.0));
    assert!((frames[1].time_ns - 0.004).abs() <= dt, "{frames:?}");
    assert!((frames[2].time_ns - 0.009).abs() <= dt, "{frames:?}");
    // Each frame's time is the energy row's at its step, where one is.
    let rows: Vec<(u64, f64)> = e
        .column("step")
        .unwrap()
        .iter()
        .map(|&s| s as u64)
        .zip(e.column("time").unwrap())
        .collect();
    let at = |step: u64| rows.iter().find(|r| r.0 == step).map(|r| r.1);
    assert_eq!(at(last.step), Some(last.time_ns));
    // Dump frames: the steps of the dump, its atom count, times where known.
    let dump = run.dump_frames().unwrap();
    let steps: Vec<u64> = read_dump(&out.join("dump.lammpstrj"))
        .unwrap()
        .into_keys()
        .collect();
    assert_eq!(dump.iter().map(|d| d.step).collect::<Vec<_>>(), steps);
    assert!(dump.len() >= 8, "{dump:?}");
    assert!(dump
        .iter()
        .all(|d| d.atoms as f64 == s.num("nodes").unwrap()));
    let mut compared = 0;
    for d in &dump {
        let known = at(d.step).or(frames.iter().find(|f| f.step == d.step).map(|f| f.time_ns));
        if let Some(t) = known {
            // The dump writes its time with 16 significant digits
            // (LAMMPS's %.16g), energy.csv the shortest round trip.
            let dt = d.time_ns.expect("a time") - t;
            assert!(dt.abs() <= 1e-15 * t.abs(), "dump step {}: {dt:e}", d.step);
            compared += 1;
        }
    }
    assert!(
        compared >= 4,
        "only {compared} dump frames had a known time"
    );
    assert_eq!(run.units().unwrap().base("nodes.csv", "id"), None);
    assert_eq!(run.units().unwrap().base("dump.lammpstrj", "type"), Some(1));
}

#[test]
fn prefers_a_series_file_and_the_dump_time() {
    let out = tiny_run("series_src");
    let dir = tmp_path("series");
    copy_dir(&out, &dir);
    // A series file: its times (and steps) are the frames'.
    let frames = RunDir::open(&dir).unwrap().frames().unwrap();
    let entries: Vec<String> = frames
        .iter()
        .enumerate()
        .map(|(k, f)| {
            let name = f.file.file_name().unwrap().to_string_lossy().into_owned();
            // The first entry gives no step: it comes from the title.
            let step = if k == 0 {
                String::new()
            } else {
                format!(", \"step\": {}", f.step)
            };
            format!(
                "{{\"name\": \"{name}\", \"time\": {}{step}}}",
                f.time_ns + 1.0
            )
        })
        .collect();
    let series = format!(
        "{{\"file-series-version\": \"1.0\", \"files\": [{}]}}",
        entries.join(", ")
    );
    std::fs::write(dir.join("frames.vtk.series"), series).unwrap();
    let run = RunDir::open(&dir).unwrap();
    let got = run.frames().unwrap();
    assert_eq!(got.len(), frames.len());
    for (g, f) in got.iter().zip(&frames) {
        assert_eq!((g.step, g.time_ns), (f.step, f.time_ns + 1.0));
    }
    // A dump with ITEM: TIME (LAMMPS's layout: before ITEM: TIMESTEP).
    let text = std::fs::read_to_string(dir.join("dump.lammpstrj")).unwrap();
    let mut timed = String::new();
    let mut k = 0;
    for l in text.lines() {
        if l == "ITEM: TIMESTEP" {
            timed.push_str(&format!("ITEM: TIME\n{}\n", 0.5 + k as f64));
            k += 1;
        }
        timed.push_str(l);
        timed.push('\n');
    }
    std::fs::write(dir.join("dump.lammpstrj"), timed).unwrap();
    let d = run.dump_frames().unwrap();
    assert_eq!(d.len(), k);
    for (j, f) in d.iter().enumerate() {
        assert_eq!(f.time_ns, Some(0.5 + j as f64));
    }
}

#[test]
fn refusals_name_what_is_wrong() {
    let empty = tmp_path("empty");
    std::fs::create_dir_all(&empty).unwrap();
    let e = RunDir::open(&empty).unwrap_err().to_string();
    assert!(e.contains("scene.toml"), "{e}");
    let out = tiny_run("refuse_src");
    let dir = tmp_path("refuse");
    copy_dir(&out, &dir);
    // units.json without a column of energy.csv.
    let units = std::fs::read_to_string(dir.join("units.json")).unwrap();
    std::fs::write(
        dir.join("units.json"),
        units.replace("\"kinetic\": \"aJ\",\n", ""),
    )
    .unwrap();
    let e = RunDir::open(&dir)
        .unwrap()
        .energy()
        .unwrap_err()
        .to_string();
    assert!(e.contains("kinetic") && e.contains("no unit"), "{e}");
    // A dump cut inside a frame, and a frame whose title is not perinet's.
    let dump = std::fs::read_to_string(dir.join("dump.lammpstrj")).unwrap();
    std::fs::write(dir.join("dump.lammpstrj"), &dump[..dump.len() / 3]).unwrap();
    let e = RunDir::open(&dir)
        .unwrap()
        .dump_frames()
        .unwrap_err()
        .to_string();
    assert!(e.contains("ends inside a frame"), "{e}");
    let f = RunDir::open(&dir).unwrap().frames().unwrap()[0]
        .file
        .clone();
    std::fs::write(&f, "# vtk DataFile Version 3.0\nsomething else\nASCII\n").unwrap();
    // Without the series, the frames' times come from their titles.
    std::fs::remove_file(dir.join("frames.vtk.series")).unwrap();
    let e = RunDir::open(&dir)
        .unwrap()
        .frames()
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("not a perinet frame title") && e.contains("line 2"),
        "{e}"
    );
}
