//! `perinet compare` and `lammps::compare` fail when they should: a NaN or
//! infinite value, a field one dump lacks, nothing compared; an empty or
//! unreadable dump is an input error (exit 2) naming the file.

use perinet::lammps::dump::parse_dump;
use perinet::lammps::{compare, compare_fields};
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
    // The dump of all NaN against itself used to pass (f64::max drops NaN).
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
