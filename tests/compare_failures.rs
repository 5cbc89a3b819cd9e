//! `perinet compare` and `lammps::compare` fail when they should: a NaN or
//! infinite value, a field one dump lacks, nothing compared; an empty or
//! unreadable dump is an input error (exit 2) naming the file.

use perinet::interop::lammps::dump::parse_dump;
use perinet::interop::lammps::{compare, compare_fields};
use std::path::{Path, PathBuf};
use std::process::Command;

const FULL: &str = "id type x y z vx vy vz fx fy fz";

/// A dump of one frame at `step` with the given columns: `rows[i]` are the
/// values after `id` (atom ids 1, 2, ...).
fn dump(step: u64, cols: &str, rows: &[&str]) -> String {
    let mut s = format!(
        "ITEM: TIMESTEP\n{step}\nITEM: NUMBER OF ATOMS\n{}\nITEM: BOX BOUNDS ff ff ff\n0 1\n0 1\n0 1\nITEM: ATOMS {cols}\n",
        rows.len()
    );
    for (i, r) in rows.iter().enumerate() {
        s.push_str(&format!("{} {r}\n", i + 1));
    }
    s
}

fn good() -> String {
    dump(
        10,
        FULL,
        &["1 0.5 0 0 1 0 0 2 0 0", "1 1.5 0 0 -1 0 0 -2 0 0"],
    )
}

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("perinet_cmpfail_{}_{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Runs `perinet compare a b extra...` on the two texts; (exit code, stdout + stderr).
fn cli(d: &Path, a: &str, b: &str, extra: &[&str]) -> (Option<i32>, String) {
    let (pa, pb) = (d.join("a.dump"), d.join("b.dump"));
    std::fs::write(&pa, a).unwrap();
    std::fs::write(&pb, b).unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_perinet"))
        .arg("compare")
        .arg(&pa)
        .arg(&pb)
        .args(extra)
        .output()
        .unwrap();
    (
        o.status.code(),
        format!(
            "{}{}",
            String::from_utf8_lossy(&o.stdout),
            String::from_utf8_lossy(&o.stderr)
        ),
    )
}

#[test]
fn identical_full_dumps_pass() {
    let d = dir("pass");
    let (code, out) = cli(&d, &good(), &good(), &[]);
    assert_eq!(code, Some(0), "{out}");
    assert!(out.contains("PASS"), "{out}");
}

#[test]
fn nan_and_inf_fail_naming_field_step_and_atom() {
    let d = dir("nan");
    let nan = dump(10, FULL, &["nan nan nan nan nan nan nan nan nan nan"; 2]);
    // The dump of all NaN against itself must fail: a max that drops NaN
    // (f64::max) would pass it.
    let (code, out) = cli(&d, &nan, &nan, &[]);
    assert_eq!(code, Some(1), "{out}");
    assert!(
        out.contains("step 10: field `x` of atom id 1 is NaN"),
        "{out}"
    );
    let inf = dump(
        10,
        FULL,
        &["1 0.5 0 0 1 0 0 2 0 0", "1 1.5 0 0 -1 0 0 -2 0 inf"],
    );
    let (code, out) = cli(&d, &good(), &inf, &[]);
    assert_eq!(code, Some(1), "{out}");
    assert!(out.contains("field `fz` of atom id 2 is inf"), "{out}");
    // The library's comparison (what validate runs) says the same.
    let c = compare(
        &parse_dump(&good(), "a").unwrap(),
        &parse_dump(&inf, "b").unwrap(),
    );
    assert!(
        c.errors
            .iter()
            .any(|e| e.contains("`fz`") && e.contains("second dump")),
        "{:?}",
        c.errors
    );
    // A NaN damage fails too.
    let cols = "id type x y z vx vy vz fx fy fz c_damage";
    let dmg = |v: &str| dump(10, cols, &[&format!("1 0 0 0 0 0 0 0 0 0 {v}")]);
    let (code, out) = cli(&d, &dmg("0"), &dmg("nan"), &[]);
    assert_eq!(code, Some(1), "{out}");
    assert!(
        out.contains("damage `c_damage` of atom id 1 is NaN"),
        "{out}"
    );
}

#[test]
fn a_field_one_side_lacks_fails_unless_the_fields_are_named() {
    let d = dir("missing");
    let only_ids = dump(10, "id type", &["1", "1"]);
    let (code, out) = cli(&d, &only_ids, &good(), &[]);
    assert_eq!(code, Some(1), "{out}");
    assert!(out.contains("has no field `x`"), "{out}");
    let (code, out) = cli(&d, &only_ids, &only_ids, &[]);
    assert_eq!(code, Some(1), "{out}");
    let no_fz = dump(
        10,
        "id type x y z vx vy vz fx fy",
        &["1 0.5 0 0 1 0 0 2 0", "1 1.5 0 0 -1 0 0 -2 0"],
    );
    let (code, out) = cli(&d, &good(), &no_fz, &[]);
    assert_eq!(code, Some(1), "{out}");
    assert!(out.contains("has no field `fz`"), "{out}");
    assert!(!out.contains("has no field `fy`"), "{out}");
    let scaled = dump(10, "id type xs ys zs", &["1 0.5 0 0", "1 0.75 0 0"]);
    let (code, out) = cli(&d, &scaled, &scaled, &[]);
    assert_eq!(code, Some(1), "{out}");
    assert!(out.contains("has no field `x`"), "{out}");
    // Named fields: a 1-D dump compares x, vx, fx only.
    let one_d = dump(10, "id x vx fx", &["0.5 1 2", "1.5 -1 -2"]);
    let (code, out) = cli(&d, &one_d, &one_d, &["--fields", "x,vx,fx"]);
    assert_eq!(code, Some(0), "{out}");
    let (code, out) = cli(&d, &one_d, &one_d, &[]);
    assert_eq!(code, Some(1), "{out}");
    assert!(out.contains("has no field `y`"), "{out}");
    // A named field must still be in both.
    let (code, out) = cli(&d, &one_d, &one_d, &["--fields", "x,fy"]);
    assert_eq!(code, Some(1), "{out}");
    assert!(out.contains("has no field `fy`"), "{out}");
    // An unknown field name is an input error naming the flag and value.
    let (code, out) = cli(&d, &one_d, &one_d, &["--fields", "x,xs"]);
    assert_eq!(code, Some(2), "{out}");
    assert!(out.contains("`--fields`") && out.contains("`xs`"), "{out}");
    // Comparing no field is a failure.
    let c = compare_fields(
        &parse_dump(&one_d, "a").unwrap(),
        &parse_dump(&one_d, "b").unwrap(),
        Some(&[]),
        ["a", "b"],
    );
    assert!(!c.errors.is_empty());
}

#[test]
fn comparing_nothing_fails() {
    let d = dir("nothing");
    let other_step = good().replacen("\n10\n", "\n20\n", 1);
    let (code, out) = cli(&d, &good(), &other_step, &[]);
    assert_eq!(code, Some(1), "{out}");
    assert!(out.contains("share no timestep"), "{out}");
    let no_atoms = dump(10, FULL, &[]);
    let (code, out) = cli(&d, &no_atoms, &no_atoms, &[]);
    assert_eq!(code, Some(1), "{out}");
    assert!(out.contains("no atoms"), "{out}");
}

#[test]
fn empty_or_unreadable_dumps_exit_2_naming_the_file() {
    let d = dir("empty");
    for empty in ["", "\n\n  \n"] {
        let (code, out) = cli(&d, &good(), empty, &[]);
        assert_eq!(code, Some(2), "{out}");
        assert!(out.contains("b.dump") && out.contains("empty"), "{out}");
    }
    let o = Command::new(env!("CARGO_BIN_EXE_perinet"))
        .arg("compare")
        .arg(d.join("a.dump"))
        .arg(d.join("absent.dump"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("absent.dump"));
}

/// `perinet compare ARGS...` on files already written; (exit code, stdout
/// + stderr).
fn cli_files(args: &[&std::ffi::OsStr]) -> (Option<i32>, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_perinet"))
        .arg("compare")
        .args(args)
        .output()
        .unwrap();
    (
        o.status.code(),
        format!(
            "{}{}",
            String::from_utf8_lossy(&o.stdout),
            String::from_utf8_lossy(&o.stderr)
        ),
    )
}

/// Two atoms at `step` with full fields and the `extra` columns' values.
fn with_damage(step: u64, extra_cols: &str, extra: [&str; 2]) -> String {
    dump(
        step,
        &format!("{FULL} {extra_cols}"),
        &[
            &format!("1 0.5 0 0 1 0 0 2 0 0 {}", extra[0]),
            &format!("1 1.5 0 0 -1 0 0 -2 0 0 {}", extra[1]),
        ],
    )
}

#[test]
fn damage_is_the_column_of_its_exact_name_not_the_first_starting_with_c_d() {
    let d = dir("damage_name");
    // perinet's dump: every atom damaged.
    let ours = with_damage(10, "c_damage", ["1", "1"]);
    // A LAMMPS dump whose damage `c_dmg` is 0, after a `c_dummy` of 1 (the
    // first column starting with `c_d`, which compare took as damage).
    let theirs = with_damage(10, "c_dummy c_dmg", ["1 0", "1 0"]);
    let (code, out) = cli(&d, &ours, &theirs, &[]);
    assert_eq!(code, Some(1), "{out}");
    assert!(
        out.contains("2 nodes damaged in one dump only") && out.contains("`c_dmg`"),
        "{out}"
    );
    // Named: `--damage-column c_dummy` compares c_dummy (1) with perinet's
    // c_damage (1), which agree.
    let (code, out) = cli(&d, &ours, &theirs, &["--damage-column", "c_dummy"]);
    assert_eq!(code, Some(0), "{out}");
    assert!(out.contains("`c_dummy`") && out.contains("PASS"), "{out}");
    // A name neither dump has is a failure, naming it.
    let (code, out) = cli(&d, &ours, &theirs, &["--damage-column", "c_nope"]);
    assert_eq!(code, Some(1), "{out}");
    assert!(out.contains("`c_nope`") && out.contains("FAIL"), "{out}");
    // Two damage columns of the known names: refused, naming both.
    let two = with_damage(10, "c_dmg c_d", ["1 1", "1 1"]);
    let (code, out) = cli(&d, &ours, &two, &[]);
    assert_eq!(code, Some(1), "{out}");
    assert!(
        out.contains("two damage columns, `c_dmg` and `c_d`") && out.contains("b.dump"),
        "{out}"
    );
}

#[test]
fn a_damage_column_one_dump_lacks_fails_unless_damage_is_excluded() {
    let d = dir("damage_missing");
    let damaged = with_damage(10, "c_damage", ["1", "1"]);
    let (code, out) = cli(&d, &good(), &damaged, &[]);
    assert_eq!(code, Some(1), "{out}");
    assert!(
        out.contains("has no damage column") && out.contains("has `c_damage`"),
        "{out}"
    );
    let (code, out) = cli(&d, &damaged, &good(), &[]);
    assert_eq!(code, Some(1), "{out}");
    assert!(out.contains("has no damage column"), "{out}");
    let (code, out) = cli(&d, &good(), &damaged, &["--no-damage"]);
    assert_eq!(code, Some(0), "{out}");
    assert!(out.contains("damage: not compared (--no-damage)"), "{out}");
    // Neither dump has damage: compared without, and said so.
    let (code, out) = cli(&d, &good(), &good(), &[]);
    assert_eq!(code, Some(0), "{out}");
    assert!(out.contains("neither dump has a damage column"), "{out}");
}

#[test]
fn a_column_named_twice_is_refused_naming_it_and_the_file() {
    let d = dir("dup_column");
    let twice = dump(
        10,
        "id type x y z vx vy vz fx fy fz x",
        &["1 0.5 0 0 1 0 0 2 0 0 99", "1 1.5 0 0 -1 0 0 -2 0 0 99"],
    );
    for (a, b) in [(good(), twice.clone()), (twice.clone(), good())] {
        let (code, out) = cli(&d, &a, &b, &[]);
        assert_eq!(code, Some(2), "{out}");
        assert!(
            out.contains("column `x` appears twice") && out.contains(".dump: line 9"),
            "{out}"
        );
    }
    let e = parse_dump(&twice, "twice.dump").unwrap_err().to_string();
    assert!(
        e.contains("twice.dump") && e.contains("(columns 3 and 12)"),
        "{e}"
    );
}

/// `n` frames at steps 0, 10, ... of the good dump.
fn frames(n: u64) -> String {
    (0..n)
        .map(|k| good().replacen("\n10\n", &format!("\n{}\n", 10 * k), 1))
        .collect()
}

#[test]
fn steps_of_one_dump_only_are_listed_and_fail_unless_allowed() {
    let d = dir("partial");
    let (hundred, one) = (frames(100), frames(1));
    let (code, out) = cli(&d, &hundred, &one, &[]);
    assert_eq!(code, Some(1), "{out}");
    assert!(
        out.contains("99 steps only in the perinet dump")
            && out.contains(": 10, 20, 30, 40, 50, ...")
            && out.contains("FAIL"),
        "{out}"
    );
    let (code, out) = cli(&d, &one, &hundred, &[]);
    assert_eq!(code, Some(1), "{out}");
    assert!(out.contains("99 steps only in the LAMMPS dump"), "{out}");
    let (code, out) = cli(&d, &hundred, &one, &["--allow-partial"]);
    assert_eq!(code, Some(0), "{out}");
    assert!(
        out.contains("note: 99 steps only in the perinet dump")
            && out.contains("1 steps compared")
            && out.contains("PASS"),
        "{out}"
    );
    // The library's default (what validate runs, LAMMPS first): the
    // first dump may hold more steps, the second not.
    let (h, o) = (
        parse_dump(&hundred, "h").unwrap(),
        parse_dump(&one, "o").unwrap(),
    );
    assert!(compare(&h, &o).errors.is_empty());
    let c = compare(&o, &h);
    assert_eq!(c.only_second.len(), 99);
    assert!(
        c.errors
            .iter()
            .any(|e| e.contains("99 steps only in the second dump")),
        "{:?}",
        c.errors
    );
}

#[test]
fn the_json_report_never_replaces_an_input_or_a_foreign_file() {
    let d = dir("json");
    let (pa, pb) = (d.join("a.dump"), d.join("b.dump"));
    std::fs::write(&pa, good()).unwrap();
    std::fs::write(&pb, good()).unwrap();
    let os = |p: &Path| p.as_os_str().to_owned();
    // The input itself, through a symlink, through a hard link.
    let link = d.join("link.json");
    std::os::unix::fs::symlink(&pa, &link).unwrap();
    let hard = d.join("hard.json");
    std::fs::hard_link(&pb, &hard).unwrap();
    for (target, input) in [
        (&pa, "a.dump"),
        (&pb, "b.dump"),
        (&link, "a.dump"),
        (&hard, "b.dump"),
    ] {
        let (code, out) = cli_files(&[
            &os(&pa),
            &os(&pb),
            "--json".as_ref(),
            &os(target),
            "--force".as_ref(),
        ]);
        assert_eq!(code, Some(2), "{out}");
        assert!(out.contains("`--json`") && out.contains(input), "{out}");
    }
    assert_eq!(std::fs::read_to_string(&pa).unwrap(), good());
    assert_eq!(std::fs::read_to_string(&pb).unwrap(), good());
    // Another existing file: refused, with --force too (--force replaces
    // only perinet's own earlier output).
    let notes = d.join("notes.json");
    std::fs::write(&notes, "my notes").unwrap();
    for force in [false, true] {
        let mut args = vec![os(&pa), os(&pb), "--json".into(), os(&notes)];
        if force {
            args.push("--force".into());
        }
        let args: Vec<&std::ffi::OsStr> = args.iter().map(|a| a.as_os_str()).collect();
        let (code, out) = cli_files(&args);
        assert_eq!(code, Some(2), "{out}");
        assert!(
            out.contains("notes.json") && out.contains("not a comparison report"),
            "{out}"
        );
        assert_eq!(std::fs::read_to_string(&notes).unwrap(), "my notes");
    }
    // A report it wrote: refused without --force, replaced with it.
    let report = d.join("report.json");
    let (code, out) = cli_files(&[&os(&pa), &os(&pb), "--json".as_ref(), &os(&report)]);
    assert_eq!(code, Some(0), "{out}");
    let (code, out) = cli_files(&[&os(&pa), &os(&pb), "--json".as_ref(), &os(&report)]);
    assert_eq!(code, Some(2), "{out}");
    assert!(out.contains("--force"), "{out}");
    let (code, out) = cli_files(&[
        &os(&pa),
        &os(&pb),
        "--json".as_ref(),
        &os(&report),
        "--force".as_ref(),
    ]);
    assert_eq!(code, Some(0), "{out}");
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
    assert_eq!(v["steps"], serde_json::json!([10]));
}

#[test]
fn a_closed_stdout_does_not_panic() {
    use std::io::BufRead;
    let d = dir("pipe");
    // 400 frames: more output than a pipe holds, so that writes continue
    // after the reader has gone.
    let many = frames(400);
    let (pa, pb) = (d.join("a.dump"), d.join("b.dump"));
    std::fs::write(&pa, &many).unwrap();
    std::fs::write(&pb, &many).unwrap();
    let json = d.join("report.json");
    let mut child = Command::new(env!("CARGO_BIN_EXE_perinet"))
        .arg("compare")
        .arg(&pa)
        .arg(&pb)
        .arg("--json")
        .arg(&json)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // `| head -1`: one line read, then the pipe closed.
    let mut first = String::new();
    std::io::BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut first)
        .unwrap();
    assert!(first.contains("max_abs"), "{first}");
    let o = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!err.contains("panicked"), "{err}");
    // The comparison passes: the exit status and the report say so.
    assert_eq!(o.status.code(), Some(0), "{err}");
    assert!(json.is_file());
}

/// `dump` with `ITEM: UNITS` (when given) and `ITEM: TIME` before the
/// frame, as LAMMPS `dump_modify units yes time yes` writes them.
fn timed(units: Option<&str>, time: &str, step: u64, rows: &[&str]) -> String {
    let mut s = String::new();
    if let Some(u) = units {
        s.push_str(&format!("ITEM: UNITS\n{u}\n"));
    }
    s.push_str(&format!("ITEM: TIME\n{time}\n"));
    s + &dump(step, &format!("{FULL} c_1"), rows)
}

const ROWS: [&str; 2] = ["1 0.5 0 0 1 0 0 2 0 0 0", "1 1.5 0 0 -1 0 0 -2 0 0 0.5"];

/// A step whose two frames give different times fails, naming the step,
/// both times and the tolerance; times equal to round-off pass.
#[test]
fn a_time_mismatch_fails_naming_the_step_and_both_times() {
    let d = dir("time");
    let a = timed(None, "4e-12", 10, &ROWS);
    let same = timed(None, "4.000000000000001e-12", 10, &ROWS);
    let (code, out) = cli(&d, &a, &same, &["--damage-column", "c_1"]);
    assert_eq!(code, Some(0), "{out}");
    let late = timed(None, "4.1e-12", 10, &ROWS);
    let (code, out) = cli(&d, &a, &late, &["--damage-column", "c_1"]);
    assert_eq!(code, Some(1), "{out}");
    assert!(
        out.contains("step 10: time 4.1e-12") && out.contains("against 4e-12"),
        "{out}"
    );
    assert!(out.contains("relative tolerance 1e-9"), "{out}");
}

/// Two dumps whose `ITEM: UNITS` differ are refused, naming both systems
/// (and nothing is compared).
#[test]
fn dumps_in_different_units_are_refused() {
    let d = dir("units");
    let si = timed(Some("si"), "4e-12", 10, &ROWS);
    let nano = timed(Some("nano"), "4e-12", 10, &ROWS);
    let (code, out) = cli(&d, &si, &nano, &["--damage-column", "c_1"]);
    assert_eq!(code, Some(1), "{out}");
    assert!(
        out.contains("is in units nano") && out.contains("in units si"),
        "{out}"
    );
    assert!(out.contains("0 steps compared"), "{out}");
    // The same system compares.
    let (code, out) = cli(&d, &si, &si, &["--damage-column", "c_1"]);
    assert_eq!(code, Some(0), "{out}");
}

/// The reader takes `ITEM: UNITS` of the first frame for every frame and
/// refuses a later frame that names another system, by line.
#[test]
fn the_units_item_is_read_once_and_held_to() {
    let two = timed(Some("si"), "0", 0, &ROWS) + &timed(None, "4e-12", 10, &ROWS);
    let f = parse_dump(&two, "two.dump").unwrap();
    assert_eq!(f[&10].units.as_deref(), Some("si"));
    assert_eq!(f[&10].time, Some(4e-12));
    assert_eq!(f[&0].time, Some(0.0));
    let bad = timed(Some("si"), "0", 0, &ROWS) + &timed(Some("nano"), "4e-12", 10, &ROWS);
    let e = parse_dump(&bad, "bad.dump").unwrap_err().to_string();
    assert!(
        e.contains("bad.dump") && e.contains("line 17") && e.contains("`nano` after `si`"),
        "{e}"
    );
    let nan = timed(None, "nan", 0, &ROWS);
    let e = parse_dump(&nan, "nan.dump").unwrap_err().to_string();
    assert!(e.contains("line 2") && e.contains("`nan`"), "{e}");
}

/// The damage column is taken by its whole name: `--damage-column c_1`
/// does not take `c_10`, and a dump without it fails naming it.
#[test]
fn the_damage_column_is_never_matched_by_a_prefix() {
    let d = dir("prefix");
    let a = timed(None, "0", 0, &ROWS);
    let b = a.replace("c_1\n", "c_10\n");
    let (code, out) = cli(&d, &a, &b, &["--damage-column", "c_1"]);
    assert_eq!(code, Some(1), "{out}");
    assert!(
        out.contains("has no damage column") && out.contains("`c_1`"),
        "{out}"
    );
}

/// `--until STEP` compares the frames up to STEP in both dumps: a later
/// frame that differs (the runs part) no longer fails, an earlier one
/// still does, and a STEP before every frame compares nothing and fails.
#[test]
fn until_compares_the_frames_up_to_its_step() {
    let d = dir("until");
    let a = frames(3); // steps 0, 10, 20
    let b = format!(
        "{}{}",
        frames(2),
        good()
            .replacen("\n10\n", "\n20\n", 1)
            .replace("0.5 0 0", "0.75 0 0")
    );
    let (code, out) = cli(&d, &a, &b, &[]);
    assert_eq!(code, Some(1), "the frames part at step 20: {out}");
    let (code, out) = cli(&d, &a, &b, &["--until", "10"]);
    assert_eq!(code, Some(0), "{out}");
    assert!(
        out.contains("2 steps compared") && out.contains("PASS"),
        "{out}"
    );
    let (code, out) = cli(&d, &a, &b, &["--until", "20"]);
    assert_eq!(code, Some(1), "{out}");
    let early = b.replacen("0.5 0 0", "0.25 0 0", 1);
    let (code, out) = cli(&d, &a, &early, &["--until", "10"]);
    assert_eq!(code, Some(1), "step 0 differs: {out}");
    let none = a.replace("\n0\nITEM: NUMBER", "\n5\nITEM: NUMBER");
    let (code, out) = cli(&d, &none, &none, &["--until", "3"]);
    assert_eq!(code, Some(1), "nothing compared: {out}");
}
