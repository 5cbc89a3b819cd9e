//! The scene's dump fields (`[lammps] units`, `run.dump_file`,
//! `run.dump_columns`, `run.damage_column`, `run.dump_units_header`): bad
//! values refused naming the field and the value, defaults that leave a
//! scene's stored text as it was, and a run in si with its own dump file
//! and columns that resumes byte for byte and threads do not change.

use perinet::input::scene::Scene;
use std::ffi::OsString;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

mod common;

fn parse(text: &str) -> Result<Scene, String> {
    Scene::from_toml_str(text, "s.toml", &[]).map_err(|e| e.to_string())
}

/// tiny's scene with `extra` lines added to its `[run]` table and the
/// table `top` after its last.
fn tiny_with(top: &str, run: &str) -> String {
    let t = common::TINY.replacen("[run]\n", &format!("[run]\n{run}\n"), 1);
    assert_ne!(t, common::TINY, "tiny has a [run] table");
    format!("{t}\n{top}\n")
}

#[test]
fn bad_dump_fields_are_refused_naming_the_field_and_value() {
    for (top, run, field, value, why) in [
        (
            "[lammps]\nunits = \"lj\"",
            "",
            "units",
            "lj",
            "reduced units",
        ),
        (
            "[lammps]\nunits = \"electron\"",
            "",
            "units",
            "electron",
            "not a LAMMPS unit system",
        ),
        (
            "",
            "dump_file = \"a/b.dump\"",
            "run.dump_file",
            "a/b.dump",
            "plain file name",
        ),
        (
            "",
            "dump_file = \"energy.csv\"",
            "run.dump_file",
            "energy.csv",
            "another file",
        ),
        (
            "",
            "dump_file = \"frame_0001.vtk\"",
            "run.dump_file",
            "frame_0001.vtk",
            "another file",
        ),
        (
            "",
            "dump_file = \".hidden\"",
            "run.dump_file",
            ".hidden",
            "dot",
        ),
        ("", "dump_file = \"\"", "run.dump_file", "\"\"", "empty"),
        (
            "",
            "damage_column = \"damage\"",
            "run.damage_column",
            "damage",
            "c_<id>",
        ),
        (
            "",
            "damage_column = \"c_nbond\"",
            "run.damage_column",
            "c_nbond",
            "c_<id>",
        ),
        (
            "",
            "dump_columns = [\"id\", \"x\", \"c_2\"]\ndamage_column = \"c_1\"",
            "run.dump_columns[2]",
            "c_2",
            "the damage column `c_1`",
        ),
        (
            "",
            "dump_columns = [\"id\", \"x\", \"x\"]",
            "run.dump_columns[2]",
            "x",
            "repeats",
        ),
        (
            "",
            "dump_columns = [\"x\", \"y\"]",
            "run.dump_columns",
            "x",
            "no `id`",
        ),
        ("", "dump_columns = []", "run.dump_columns", "[]", "empty"),
        (
            "",
            "dump_columns = [\"id\", \"c_nbond\"]",
            "run.dump_columns",
            "c_nbond",
            "bpm",
        ),
    ] {
        let e = parse(&tiny_with(top, run)).expect_err(run);
        assert!(
            e.contains(field) && e.contains(value) && e.contains(why),
            "{top} {run}: {e}"
        );
    }
    // The lj refusal names its line.
    let text = tiny_with("[lammps]\nunits = \"lj\"", "");
    let line = 1 + text.lines().position(|l| l == "units = \"lj\"").unwrap();
    let e = parse(&text).unwrap_err();
    assert!(e.contains(&format!("line {line}")), "{e}");
}

#[test]
fn defaults_leave_the_stored_scene_as_it_was() {
    let plain = parse(common::TINY).unwrap();
    let text = plain.to_toml().unwrap();
    for key in [
        "[lammps]",
        "dump_file",
        "dump_columns",
        "damage_column",
        "dump_units_header",
    ] {
        assert!(
            !text.contains(key),
            "{key} in a default scene's text:\n{text}"
        );
    }
    let si = parse(&tiny_with(
        "[lammps]\nunits = \"si\"",
        "dump_file = \"dump.peri\"\ndamage_column = \"c_1\"\ndump_columns = [\"id\", \"mol\", \"x\", \"c_1\"]",
    ))
    .unwrap();
    let back = parse(&si.to_toml().unwrap()).unwrap();
    assert_eq!(back, si);
    assert_eq!(si.lammps.units, perinet::base::units::LammpsUnits::Si);
}

/// A scene that names its system, nano too, is a deck's: it keeps the
/// table through its stored text and has deck units (the run's rows and
/// log are in them); a scene without `units` has none.
#[test]
fn a_named_nano_is_kept_and_is_a_decks() {
    use perinet::base::units::LammpsUnits::Nano;
    let plain = parse(common::TINY).unwrap();
    assert_eq!(plain.lammps.deck_units(), None);
    let empty = parse(&tiny_with("[lammps]", "")).unwrap();
    assert_eq!(empty.lammps.deck_units(), None, "a table without units");
    assert!(!empty.to_toml().unwrap().contains("[lammps]"));
    let nano = parse(&tiny_with("[lammps]\nunits = \"nano\"", "")).unwrap();
    assert_eq!(nano.lammps.deck_units(), Some(Nano));
    let text = nano.to_toml().unwrap();
    assert!(text.contains("[lammps]\nunits = \"nano\""), "{text}");
    assert_eq!(parse(&text).unwrap(), nano);
    assert_ne!(nano, plain, "a named nano is not perinet's own scene");
    let e = parse(&tiny_with("[lammps]\nunit = \"si\"", "")).unwrap_err();
    assert!(e.contains("unit"), "an unknown key is refused: {e}");
}

fn perinet(args: &[OsString], threads: &str) -> Output {
    Command::new(env!("CARGO_BIN_EXE_perinet"))
        .args(args)
        .args(["--quiet", "--accept-untrusted"])
        .env("RAYON_NUM_THREADS", threads)
        .output()
        .unwrap()
}

fn run(scene: &Path, out: &Path, steps: &str, threads: &str) -> Output {
    let a: Vec<OsString> = vec![
        "run".into(),
        scene.into(),
        "--out".into(),
        out.into(),
        "--steps".into(),
        steps.into(),
    ];
    perinet(&a, threads)
}

fn ok(o: &Output, what: &str) {
    assert!(
        o.status.success(),
        "{what}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
}

/// tiny in si with `dump.peri` of its own columns (mol among them) and the
/// units header: one run of 400 steps, the same on 1 thread, and a run of
/// 200 resumed to 400 write the same dump byte for byte; its frames carry
/// their time in s, and the first its units.
#[test]
fn an_si_dump_of_its_own_name_resumes_byte_for_byte() {
    let d: PathBuf = common::tmp_dir("dump_scene_si");
    let scene = d.join("si.toml");
    std::fs::write(
        &scene,
        tiny_with(
            "[lammps]\nunits = \"si\"",
            "dump_file = \"dump.peri\"\ndamage_column = \"c_1\"\ndump_units_header = true\ndump_columns = [\"id\", \"type\", \"mol\", \"x\", \"y\", \"z\", \"vx\", \"fx\", \"c_1\"]",
        ),
    )
    .unwrap();
    let one = d.join("one");
    ok(&run(&scene, &one, "400", "2"), "one");
    assert!(!one.join("dump.lammpstrj").exists());
    let bytes = std::fs::read(one.join("dump.peri")).unwrap();
    let single = d.join("single");
    ok(&run(&scene, &single, "400", "1"), "single");
    assert!(
        std::fs::read(single.join("dump.peri")).unwrap() == bytes,
        "threads changed the dump"
    );
    let split = d.join("split");
    ok(&run(&scene, &split, "200", "2"), "split");
    let a: Vec<OsString> = vec![
        "run".into(),
        "--resume".into(),
        split.clone().into(),
        "--steps".into(),
        "400".into(),
    ];
    ok(&perinet(&a, "2"), "resume");
    assert!(
        std::fs::read(split.join("dump.peri")).unwrap() == bytes,
        "resume changed the dump"
    );
    let text = String::from_utf8(bytes).unwrap();
    assert!(
        text.starts_with("ITEM: UNITS\nsi\nITEM: TIME\n"),
        "{}",
        &text[..80]
    );
    assert_eq!(text.matches("ITEM: UNITS").count(), 1);
    let frames = perinet::formats::dump::parse_dump(&text, "dump.peri").unwrap();
    let last = frames.values().last().unwrap();
    assert_eq!(last.columns.join(" "), "id type mol x y z vx fx c_1");
    let t = last.time.expect("a time");
    let csv = std::fs::read_to_string(one.join("energy.csv")).unwrap();
    let row = csv.lines().last().unwrap();
    let t_ns: f64 = row.split(',').nth(1).unwrap().parse().unwrap();
    assert!(
        (t / (t_ns * 1e-9) - 1.0).abs() < 1e-12,
        "time {t} s, energy.csv {t_ns} ns"
    );
    // Positions in m: tiny's domain is 40 nm long.
    let x = last.column("x").unwrap();
    assert!(
        last.rows.iter().all(|r| r[x].abs() < 1e-7),
        "positions are not in m"
    );
    // mol is the fiber + 1: tiny has 8 fibers.
    let mol = last.column("mol").unwrap();
    let mols: std::collections::BTreeSet<u64> = last.rows.iter().map(|r| r[mol] as u64).collect();
    assert_eq!(mols.first(), Some(&1));
    assert_eq!(mols.len(), 8, "{mols:?}");
    // A fresh run into the directory is refused, naming the dump among
    // its outputs (which --force would remove).
    let again = run(&scene, &one, "10", "2");
    assert!(!again.status.success());
    assert!(String::from_utf8_lossy(&again.stderr).contains("dump.peri"));
    let _ = std::fs::remove_dir_all(&d);
}

/// `run.dump_time = false` writes the frames without `ITEM: TIME` (for
/// readers that cannot skip it) and resumes byte for byte; by default
/// every frame has it.
#[test]
fn dump_time_false_leaves_the_time_item_out() {
    let d: PathBuf = common::tmp_dir("dump_scene_notime");
    let scene = d.join("notime.toml");
    std::fs::write(&scene, tiny_with("", "dump_time = false")).unwrap();
    let with = d.join("with.toml");
    std::fs::write(&with, tiny_with("", "")).unwrap();
    let (one, split, timed) = (d.join("one"), d.join("split"), d.join("timed"));
    ok(&run(&scene, &one, "200", "2"), "one");
    ok(&run(&with, &timed, "200", "2"), "timed");
    ok(&run(&scene, &split, "100", "2"), "split");
    let a: Vec<OsString> = vec![
        "run".into(),
        "--resume".into(),
        split.clone().into(),
        "--steps".into(),
        "200".into(),
    ];
    ok(&perinet(&a, "2"), "resume");
    let text = std::fs::read_to_string(one.join("dump.lammpstrj")).unwrap();
    assert_eq!(
        std::fs::read_to_string(split.join("dump.lammpstrj")).unwrap(),
        text,
        "resume changed the dump"
    );
    let frames = perinet::formats::dump::parse_dump(&text, "dump").unwrap();
    assert!(frames.len() >= 2, "{} frames", frames.len());
    assert!(!text.contains("ITEM: TIME\n"));
    assert!(frames.values().all(|f| f.time.is_none()));
    let timed = std::fs::read_to_string(timed.join("dump.lammpstrj")).unwrap();
    assert_eq!(
        timed.matches("ITEM: TIME\n").count(),
        timed.matches("ITEM: TIMESTEP\n").count()
    );
    // The rest of each frame is the same bytes.
    let strip = |t: &str| -> String {
        let mut out = String::new();
        let mut lines = t.lines();
        while let Some(l) = lines.next() {
            if l == "ITEM: TIME" {
                lines.next();
            } else {
                out.push_str(l);
                out.push('\n');
            }
        }
        out
    };
    assert_eq!(strip(&timed), text);
}
