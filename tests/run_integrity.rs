//! `--resume` trusts only what it can verify, and nothing is written
//! through a symlink (issue 26): a spliced or edited `energy.csv` or dump,
//! an edited `[[lammps_data]]` file, a forged checkpoint header or another
//! version's checkpoint is refused, naming the file, and the refused
//! resume modifies no file; planted temporaries and symlinked outputs are
//! never written through; two processes never share a run directory.

use std::collections::BTreeMap;
use std::ffi::OsString;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

mod common;

/// `perinet ARGS --quiet --accept-untrusted`: these tests are about what
/// a resume trusts, not the ledger (tiny's 200 steps hold its residual at
/// 1.44 % of the largest kinetic energy so far, which exits 1).
fn perinet(args: &[OsString]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_perinet"))
        .args(args)
        .arg("--quiet")
        .arg("--accept-untrusted")
        .output()
        .unwrap()
}

fn os(s: &[&str]) -> Vec<OsString> {
    s.iter().map(OsString::from).collect()
}

fn run(scene: &Path, out: &Path, extra: &[&str]) -> Output {
    let mut a = vec!["run".into(), scene.into(), "--out".into(), out.into()];
    a.extend(os(extra));
    perinet(&a)
}

fn resume(dir: &Path, extra: &[&str]) -> Output {
    let mut a = vec!["run".into(), "--resume".into(), dir.into()];
    a.extend(os(extra));
    perinet(&a)
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// The run succeeded (else panics with its stderr).
fn ok(o: &Output, what: &str) {
    assert!(o.status.success(), "{what}: {}", stderr(o));
}

/// The command was refused: a non-zero exit that is no panic; returns its
/// stderr.
fn refused(o: &Output, what: &str) -> String {
    let e = stderr(o);
    assert!(!o.status.success(), "{what}: accepted\n{e}");
    assert_ne!(o.status.code(), Some(101), "{what}: panicked\n{e}");
    assert!(!e.contains("panicked"), "{what}: {e}");
    e
}

/// Every file of `dir` (but the lock file) and its bytes; symlinks as
/// their target's name.
fn snapshot(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    let mut m = BTreeMap::new();
    for e in std::fs::read_dir(dir).unwrap() {
        let e = e.unwrap();
        let name = e.file_name().to_string_lossy().into_owned();
        if name == ".perinet.lock" {
            continue;
        }
        let p = e.path();
        let meta = std::fs::symlink_metadata(&p).unwrap();
        let bytes = if meta.file_type().is_symlink() {
            format!("-> {}", std::fs::read_link(&p).unwrap().display()).into_bytes()
        } else {
            std::fs::read(&p).unwrap()
        };
        m.insert(name, bytes);
    }
    m
}

/// `o` is refused naming every one of `names`, and `dir` is as `before`.
fn refused_untouched(o: &Output, names: &[&str], dir: &Path, before: &BTreeMap<String, Vec<u8>>) {
    let e = refused(o, &format!("{names:?}"));
    for n in names {
        assert!(e.contains(n), "the refusal names {n}: {e}");
    }
    assert!(
        snapshot(dir) == *before,
        "the refused resume modified the directory ({names:?}): {e}"
    );
}

fn copy_dir(from: &Path, to: &Path) {
    let _ = std::fs::remove_dir_all(to);
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        std::fs::copy(e.path(), to.join(e.file_name())).unwrap();
    }
}

/// A scratch directory holding `tiny.toml`.
fn tiny(tag: &str) -> (PathBuf, PathBuf) {
    let d = common::tmp_dir(tag);
    let scene = d.join("tiny.toml");
    std::fs::write(&scene, common::TINY).unwrap();
    (d, scene)
}

/// A run of tiny for 200 steps (checkpoint at 200) into `d/name`.
fn run_200(d: &Path, scene: &Path, name: &str, extra: &[&str]) -> PathBuf {
    let out = d.join(name);
    let mut a = vec!["--steps", "200"];
    a.extend_from_slice(extra);
    ok(&run(scene, &out, &a), name);
    out
}

#[test]
fn h1_an_honest_split_run_is_byte_identical_to_one_run() {
    let (d, scene) = tiny("split");
    let one = d.join("one");
    ok(&run(&scene, &one, &["--steps", "400"]), "one");
    let split = run_200(&d, &scene, "split", &[]);
    ok(&resume(&split, &["--steps", "400"]), "resume");
    for f in ["energy.csv", "dump.lammpstrj"] {
        let (a, b) = (
            std::fs::read(one.join(f)).unwrap(),
            std::fs::read(split.join(f)).unwrap(),
        );
        assert!(a == b, "{f} differs between one run and a split run");
    }
}

#[test]
fn h1_outputs_spliced_from_another_seeds_run_are_refused() {
    let (d, scene) = tiny("splice");
    let a = run_200(&d, &scene, "a", &[]);
    let b = d.join("b");
    ok(&run(&scene, &b, &["--seed", "2", "--steps", "400"]), "b");
    // The probe's splice: both files of the other seed's run.
    let x = d.join("x");
    copy_dir(&a, &x);
    for f in ["energy.csv", "dump.lammpstrj"] {
        std::fs::copy(b.join(f), x.join(f)).unwrap();
    }
    let before = snapshot(&x);
    refused_untouched(
        &resume(&x, &["--steps", "400"]),
        &["energy.csv", "bytes (the length the checkpoint recorded)"],
        &x,
        &before,
    );
    // The dump alone spliced.
    copy_dir(&a, &x);
    std::fs::copy(b.join("dump.lammpstrj"), x.join("dump.lammpstrj")).unwrap();
    let before = snapshot(&x);
    refused_untouched(
        &resume(&x, &["--steps", "400"]),
        &["dump.lammpstrj", "not the bytes the run wrote"],
        &x,
        &before,
    );
    // The untouched run resumes (the refusals are of the splices).
    ok(&resume(&a, &["--steps", "400"]), "a");
}

/// `text` with one digit of its `line`-th line (0-based) changed, at the
/// same length.
fn edit_digit(text: &[u8], line: usize) -> Vec<u8> {
    let mut t = text.to_vec();
    let start: usize = text
        .split(|&b| b == b'\n')
        .take(line)
        .map(|l| l.len() + 1)
        .sum();
    let k = (start..t.len())
        .find(|&k| t[k].is_ascii_digit() && t[k] != b'0')
        .unwrap();
    t[k] = if t[k] == b'9' { b'8' } else { t[k] + 1 };
    assert_eq!(t.len(), text.len());
    t
}

#[test]
fn h1_a_same_length_edit_of_a_value_is_refused() {
    let (d, scene) = tiny("edit");
    let a = run_200(&d, &scene, "a", &[]);
    let x = d.join("x");
    for (f, line) in [("energy.csv", 3), ("dump.lammpstrj", 100)] {
        copy_dir(&a, &x);
        let text = std::fs::read(x.join(f)).unwrap();
        std::fs::write(x.join(f), edit_digit(&text, line)).unwrap();
        let before = snapshot(&x);
        refused_untouched(
            &resume(&x, &["--steps", "400"]),
            &[f, "not the bytes the run wrote"],
            &x,
            &before,
        );
    }
}

/// Two cubes of 27 atoms (`Atoms # peri`: id type volume density x y z),
/// every volume 1.0.
fn data_text() -> String {
    let mut t = String::from("LAMMPS data file (perinet test)\n\n54 atoms\n1 atom types\n\n-2 9 xlo xhi\n-2 5 ylo yhi\n-2 5 zlo zhi\n\nAtoms # peri\n\n");
    let mut id = 1;
    for x0 in [0, 3] {
        for k in 0..3 {
            for j in 0..3 {
                for i in 0..3 {
                    t.push_str(&format!("{id} 1 1.0 1.2e-3 {} {j} {k}\n", x0 + i));
                    id += 1;
                }
            }
        }
    }
    t
}

const DATA_SCENE: &str = "name = \"d\"\n[[materials]]\nname = \"m\"\nyoungs_modulus_gpa = 1.5\ndensity_kg_per_m3 = 1200\n[bonds]\nhorizon_factor = 2.0\n[run]\nsteps = 20\ncheckpoint_every = 10\nenergy_every = 5\n[initial_velocity]\naxis = 0\nfrom_nm = 0\nto_nm = 5\nvelocity_from = [1, 0, 0]\nvelocity_to = [-1, 0, 0]\n[[lammps_data]]\nname = \"cubes\"\npath = \"two.data\"\nmaterials = [\"m\"]\nspacing_nm = 1.0\n";

#[test]
fn h2_an_edited_lammps_data_file_is_refused() {
    let d = common::tmp_dir("data");
    let data = d.join("two.data");
    std::fs::write(&data, data_text()).unwrap();
    let scene = d.join("scene_d.toml");
    std::fs::write(&scene, DATA_SCENE).unwrap();
    let a = d.join("a");
    ok(&run(&scene, &a, &[]), "run");
    // Unchanged, a copy resumes.
    let x = d.join("x");
    copy_dir(&a, &x);
    ok(&resume(&x, &["--steps", "40"]), "unchanged");
    // One volume 1.0 -> 1.3, same length, under an unchanged scene.toml.
    let text = data_text();
    let edited = text.replacen("5 1 1.0 ", "5 1 1.3 ", 1);
    assert_ne!(edited, text);
    std::fs::write(&data, &edited).unwrap();
    let before = snapshot(&a);
    refused_untouched(
        &resume(&a, &["--steps", "40"]),
        &[
            "two.data",
            "lammps_data[0].path",
            "changed since the run read it",
        ],
        &a,
        &before,
    );
    // A FIFO in its place is refused at once, not waited on.
    std::fs::remove_file(&data).unwrap();
    if Command::new("mkfifo")
        .arg(&data)
        .status()
        .is_ok_and(|s| s.success())
    {
        let mut child = Command::new(env!("CARGO_BIN_EXE_perinet"))
            .args(["run", "--quiet", "--steps", "40", "--resume"])
            .arg(&a)
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let done = wait_until(Duration::from_secs(20), || {
            child.try_wait().unwrap().is_some()
        });
        if !done {
            child.kill().unwrap();
        }
        let o = child.wait_with_output().unwrap();
        assert!(done, "a resume with a FIFO as its data file hangs");
        let e = refused(&o, "fifo");
        assert!(
            e.contains("two.data") && e.contains("not a regular file"),
            "{e}"
        );
        std::fs::remove_file(&data).unwrap();
    }
    // Restored, it resumes.
    std::fs::write(&data, &text).unwrap();
    ok(&resume(&a, &["--steps", "40"]), "restored");
}

/// The stored scene.toml is self-contained: an `extends` base is merged
/// into it, so a resume reads no base (and an edited or removed base does
/// not change the resumed run).
#[test]
fn h2_the_stored_scene_does_not_depend_on_its_extends_base() {
    let (d, _) = tiny("extends");
    std::fs::write(d.join("base.toml"), common::TINY).unwrap();
    let child = d.join("child.toml");
    std::fs::write(&child, "extends = \"base.toml\"\nseed = 3\n").unwrap();
    let a = d.join("a");
    ok(&run(&child, &a, &["--steps", "200"]), "run");
    let stored = std::fs::read_to_string(a.join("scene.toml")).unwrap();
    assert!(!stored.contains("extends"), "{stored}");
    assert!(stored.contains("seed = 3") && stored.contains("[[families]]"));
    std::fs::remove_file(d.join("base.toml")).unwrap();
    ok(&resume(&a, &["--steps", "400"]), "resume without the base");
}

#[test]
fn h3_planted_temporaries_are_never_written_through() {
    let (d, scene) = tiny("planted");
    let victim = d.join("victim");
    std::fs::write(&victim, "the user's file").unwrap();
    let out = d.join("out");
    std::fs::create_dir_all(&out).unwrap();
    let mut planted = Vec::new();
    for f in [
        "checkpoint.bin",
        "summary.json",
        "scene.toml",
        "frame_0000.vtk",
    ] {
        planted.push(format!("{f}.tmp"));
        for pid in [1, 2, std::process::id() + 1, std::process::id() + 2] {
            for n in 0..3 {
                planted.push(format!(".{f}.{pid}-{n}.tmp"));
            }
        }
    }
    for p in &planted {
        std::os::unix::fs::symlink(&victim, out.join(p)).unwrap();
    }
    ok(&run(&scene, &out, &["--steps", "200"]), "run");
    assert_eq!(std::fs::read_to_string(&victim).unwrap(), "the user's file");
    for f in [
        "checkpoint.bin",
        "summary.json",
        "scene.toml",
        "energy.csv",
        "dump.lammpstrj",
        "frame_0000.vtk",
    ] {
        let m = std::fs::symlink_metadata(out.join(f)).unwrap();
        assert!(m.is_file(), "{f} is a regular file");
    }
    // A resume too (checkpoints, frames and the summary written again).
    ok(&resume(&out, &["--steps", "400"]), "resume");
    assert_eq!(std::fs::read_to_string(&victim).unwrap(), "the user's file");
    for f in ["checkpoint.bin", "summary.json", "frame_0001.vtk"] {
        assert!(std::fs::symlink_metadata(out.join(f)).unwrap().is_file());
    }
    // Planted outputs themselves: refused without --force; --force
    // removes the symlinks, not their targets.
    let fresh = d.join("fresh");
    std::fs::create_dir_all(&fresh).unwrap();
    for f in [
        "energy.csv",
        "dump.lammpstrj",
        "checkpoint.bin",
        "summary.json",
    ] {
        std::os::unix::fs::symlink(&victim, fresh.join(f)).unwrap();
    }
    refused(&run(&scene, &fresh, &["--steps", "200"]), "planted outputs");
    ok(
        &run(&scene, &fresh, &["--steps", "200", "--force"]),
        "--force",
    );
    assert_eq!(std::fs::read_to_string(&victim).unwrap(), "the user's file");
    for f in [
        "energy.csv",
        "dump.lammpstrj",
        "checkpoint.bin",
        "summary.json",
    ] {
        assert!(std::fs::symlink_metadata(fresh.join(f)).unwrap().is_file());
    }
}

#[test]
fn h4_resume_never_writes_through_a_symlinked_or_linked_output() {
    let (d, scene) = tiny("symlinked");
    let a = run_200(&d, &scene, "a", &[]);
    let x = d.join("x");
    for f in ["energy.csv", "dump.lammpstrj"] {
        // The file moved outside and symlinked back: the same bytes, and
        // still refused (the outside file is not the run's to truncate).
        copy_dir(&a, &x);
        let outside = d.join(format!("outside_{f}"));
        std::fs::rename(x.join(f), &outside).unwrap();
        let mut long = std::fs::read(&outside).unwrap();
        long.extend_from_slice(b"the user's own lines\n");
        std::fs::write(&outside, &long).unwrap();
        std::os::unix::fs::symlink(&outside, x.join(f)).unwrap();
        let before = snapshot(&x);
        refused_untouched(
            &resume(&x, &["--steps", "400"]),
            &[f, "is a symlink"],
            &x,
            &before,
        );
        assert!(
            std::fs::read(&outside).unwrap() == long,
            "{f}: outside file changed"
        );
        // A hard link to an outside file.
        copy_dir(&a, &x);
        let linked = d.join(format!("linked_{f}"));
        let _ = std::fs::remove_file(&linked);
        std::fs::hard_link(x.join(f), &linked).unwrap();
        let keep = std::fs::read(&linked).unwrap();
        let before = snapshot(&x);
        refused_untouched(
            &resume(&x, &["--steps", "400"]),
            &[f, "hard links"],
            &x,
            &before,
        );
        assert!(std::fs::read(&linked).unwrap() == keep);
    }
    // A FIFO as energy.csv is refused at once (not opened to block).
    copy_dir(&a, &x);
    std::fs::remove_file(x.join("energy.csv")).unwrap();
    let ok_fifo = Command::new("mkfifo")
        .arg(x.join("energy.csv"))
        .status()
        .is_ok_and(|s| s.success());
    if ok_fifo {
        let e = refused(&resume(&x, &["--steps", "400"]), "fifo");
        assert!(
            e.contains("energy.csv") && e.contains("not a regular file"),
            "{e}"
        );
    }
}

fn spawn_run(scene: &Path, out: &Path, extra: &[&str]) -> Child {
    Command::new(env!("CARGO_BIN_EXE_perinet"))
        .arg("run")
        .arg(scene)
        .arg("--out")
        .arg(out)
        .arg("--quiet")
        .arg("--accept-untrusted")
        .args(extra)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

fn wait_until(deadline: Duration, mut cond: impl FnMut() -> bool) -> bool {
    let t = Instant::now();
    while t.elapsed() < deadline {
        if cond() {
            return true;
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    false
}

/// The seed the run in `dir` ran with (its scene.toml).
fn stored_seed(dir: &Path) -> u64 {
    let text = std::fs::read_to_string(dir.join("scene.toml")).unwrap();
    let line = text.lines().find(|l| l.starts_with("seed = ")).unwrap();
    line["seed = ".len()..].parse().unwrap()
}

/// `dir` holds one run of `seed` throughout: its energy.csv and dump
/// begin with those of the reference run of that seed (`refs`, 100
/// steps), and its summary and checkpoint are of that run's model.
fn wholly_one_run(dir: &Path, refs: &BTreeMap<u64, PathBuf>) {
    let seed = stored_seed(dir);
    let r = &refs[&seed];
    for f in ["energy.csv", "dump.lammpstrj"] {
        let (mine, theirs) = (
            std::fs::read(dir.join(f)).unwrap(),
            std::fs::read(r.join(f)).unwrap(),
        );
        assert!(mine.starts_with(&theirs), "{f} is not seed {seed}'s");
    }
    let bonds = |d: &Path| {
        let s = std::fs::read_to_string(d.join("summary.json")).unwrap();
        let v: serde_json::Value = serde_json::from_str(&s).unwrap();
        v["bonds"].as_u64().unwrap()
    };
    assert_eq!(bonds(dir), bonds(r), "summary.json is not seed {seed}'s");
    // It resumes: the checkpoint is the scene's and fits the files.
    ok(&resume(dir, &["--steps", "4100"]), "resume of the winner");
}

#[test]
fn h5_two_processes_never_share_a_run_directory() {
    let (d, scene) = tiny("concurrent");
    let mut refs = BTreeMap::new();
    for seed in [1u64, 7] {
        let r = d.join(format!("ref{seed}"));
        ok(
            &run(&scene, &r, &["--seed", &seed.to_string(), "--steps", "100"]),
            "reference",
        );
        refs.insert(seed, r);
    }
    let long = ["--steps", "4000"];
    // A holds the directory (its scene.toml is written under the lock):
    // a second run and a resume are refused, naming A's pid.
    let out = d.join("held");
    let mut a = spawn_run(&scene, &out, &[&long[..], &["--seed", "1"]].concat());
    assert!(wait_until(Duration::from_secs(60), || out
        .join("scene.toml")
        .exists()));
    let pid = format!("pid {}", a.id());
    let b = run(&scene, &out, &["--seed", "7", "--steps", "4000"]);
    let r = resume(&out, &["--steps", "4000"]);
    let running = a.try_wait().unwrap().is_none();
    let ea = a.wait_with_output().unwrap();
    ok(&ea, "the first run");
    if running {
        for (o, what) in [(&b, "second run"), (&r, "resume")] {
            let e = refused(o, what);
            assert!(
                e.contains("is in use by") && e.contains(&pid) && e.contains(".perinet.lock"),
                "{what}: {e}"
            );
        }
    } else {
        panic!("the first run ended before the second started: make it longer");
    }
    wholly_one_run(&out, &refs);
    // Started together, three times: one runs, the other is refused (by
    // the lock, or by the outputs the first left), and the directory is
    // wholly one run's.
    for k in 0..3 {
        let out = d.join(format!("race{k}"));
        let a = spawn_run(&scene, &out, &[&long[..], &["--seed", "1"]].concat());
        let b = spawn_run(&scene, &out, &[&long[..], &["--seed", "7"]].concat());
        let (oa, ob) = (a.wait_with_output().unwrap(), b.wait_with_output().unwrap());
        let wins = [&oa, &ob].iter().filter(|o| o.status.success()).count();
        assert_eq!(wins, 1, "{}\n{}", stderr(&oa), stderr(&ob));
        let loser = if oa.status.success() { &ob } else { &oa };
        let e = refused(loser, "the second of two runs");
        assert!(
            e.contains("is in use by pid") || e.contains("holds the outputs of another run"),
            "{e}"
        );
        wholly_one_run(&out, &refs);
    }
}

/// The checkpoint `bytes` with its JSON header's `"key":value` pairs
/// replaced by `edits` and the checksum made right: a forgery the checksum
/// cannot catch (src/io/checkpoint.rs: magic, u32 version, u64 header length,
/// header, ..., u64 FNV-1a 64).
fn forge(bytes: &[u8], edits: &[(&str, String)]) -> Vec<u8> {
    let hl = u64::from_le_bytes(bytes[16..24].try_into().unwrap()) as usize;
    let mut header = String::from_utf8(bytes[24..24 + hl].to_vec()).unwrap();
    let value: serde_json::Value = serde_json::from_str(&header).unwrap();
    for (key, new) in edits {
        let old = format!("\"{key}\":{}", value[key]);
        assert_eq!(header.matches(&old).count(), 1, "{old} in {header}");
        header = header.replace(&old, &format!("\"{key}\":{new}"));
    }
    let mut out = bytes[..16].to_vec();
    out.extend_from_slice(&(header.len() as u64).to_le_bytes());
    out.extend_from_slice(header.as_bytes());
    out.extend_from_slice(&bytes[24 + hl..]);
    common::resum_checkpoint(&mut out);
    out
}

/// A forged header: what it is, its edits ([`forge`]), and what its
/// refusal must name.
type Forgery<'a> = (&'a str, Vec<(&'a str, String)>, &'a [&'a str]);

fn header(bytes: &[u8]) -> serde_json::Value {
    let hl = u64::from_le_bytes(bytes[16..24].try_into().unwrap()) as usize;
    serde_json::from_slice(&bytes[24..24 + hl]).unwrap()
}

#[test]
fn m10_a_forged_checkpoint_header_is_refused() {
    let (d, scene) = tiny("forged");
    let a = run_200(&d, &scene, "a", &[]);
    let ck = std::fs::read(a.join("checkpoint.bin")).unwrap();
    let h = header(&ck);
    assert_eq!(h["step"], 200);
    let csv = std::fs::read(a.join("energy.csv")).unwrap();
    let dump = std::fs::read(a.join("dump.lammpstrj")).unwrap();
    let fnv = |b: &[u8]| perinet::io::checkpoint::fnv1a64(b).to_string();
    let csv_len = csv.len();
    // The row before the last, and a cut inside the last row.
    let prev_row = csv[..csv_len - 1]
        .iter()
        .rposition(|&b| b == b'\n')
        .unwrap()
        + 1;
    let mid_row = csv_len - 5;
    // A frame starts with its time (ITEM: TIME, then ITEM: TIMESTEP).
    let prev_frame = {
        let t = String::from_utf8_lossy(&dump);
        t.rmatch_indices("ITEM: TIME\n").next().unwrap().0
    };
    let old = "\"0.0.1-old\"".to_string();
    let cases: Vec<Forgery> = vec![
        (
            "energy_csv_len 0",
            vec![("energy_csv_len", "0".into()), ("energy_csv_fnv", fnv(b""))],
            &["energy.csv", "row of step 0"],
        ),
        (
            "energy_csv_len a row short",
            vec![
                ("energy_csv_len", prev_row.to_string()),
                ("energy_csv_fnv", fnv(&csv[..prev_row])),
            ],
            &["energy_csv_len", "row of step 180", "step 200"],
        ),
        (
            "energy_csv_len inside a row",
            vec![
                ("energy_csv_len", mid_row.to_string()),
                ("energy_csv_fnv", fnv(&csv[..mid_row])),
            ],
            &["energy.csv", "inside a line"],
        ),
        (
            "dump_len 0",
            vec![("dump_len", "0".into()), ("dump_fnv", fnv(b""))],
            &["dump_len", "step 200"],
        ),
        (
            "dump_len a frame short",
            vec![
                ("dump_len", prev_frame.to_string()),
                ("dump_fnv", fnv(&dump[..prev_frame])),
            ],
            &["dump_len", "frame of step 150"],
        ),
        (
            "dump_len inside a frame",
            vec![
                ("dump_len", (prev_frame + 200).to_string()),
                ("dump_fnv", fnv(&dump[..prev_frame + 200])),
            ],
            &["dump.lammpstrj", "inside"],
        ),
        (
            "step u64::MAX",
            vec![("step", u64::MAX.to_string())],
            &["step 18446744073709551615", "total_steps 200"],
        ),
        (
            "step and total_steps u64::MAX",
            vec![
                ("step", u64::MAX.to_string()),
                ("total_steps", u64::MAX.to_string()),
            ],
            &["energy_csv_len", "step 18446744073709551615"],
        ),
        (
            "frames_written 2^63",
            vec![("frames_written", (1u64 << 63).to_string())],
            &["frames_written 9223372036854775808"],
        ),
        (
            "frames_written past the frames there",
            vec![("frames_written", "3".into())],
            &["frames_written is 3", "frame_0002.vtk is missing"],
        ),
        (
            "max_abs_residual 0 (a failed ledger passed)",
            vec![("max_abs_residual", "0.0".into())],
            &["max_abs_residual", "energy.csv rows"],
        ),
        (
            "max_kinetic 1e300",
            vec![("max_kinetic", "1e300".into())],
            &["max_kinetic", "energy.csv rows"],
        ),
        (
            "perinet_version old",
            vec![("perinet_version", old)],
            &[
                "perinet 0.0.1-old",
                concat!("perinet ", env!("CARGO_PKG_VERSION")),
            ],
        ),
    ];
    let x = d.join("x");
    // The forger's tool itself: an unchanged re-assembly resumes.
    copy_dir(&a, &x);
    std::fs::write(x.join("checkpoint.bin"), forge(&ck, &[])).unwrap();
    ok(&resume(&x, &["--steps", "400"]), "re-assembled, unchanged");
    for (what, edits, names) in cases {
        copy_dir(&a, &x);
        std::fs::write(x.join("checkpoint.bin"), forge(&ck, &edits)).unwrap();
        let before = snapshot(&x);
        let o = resume(&x, &["--steps", "400"]);
        let e = refused(&o, what);
        for n in names {
            assert!(e.contains(n), "{what}: the refusal names {n}: {e}");
        }
        assert!(
            snapshot(&x) == before,
            "{what}: the refused resume modified the directory"
        );
    }
}

#[test]
fn l5_a_non_utf8_lammps_data_path_is_refused_at_run_start() {
    use std::os::unix::ffi::OsStrExt;
    let d = common::tmp_dir("non_utf8");
    let odd = d.join(std::ffi::OsStr::from_bytes(b"data\xff\xfe"));
    std::fs::create_dir_all(&odd).unwrap();
    std::fs::write(odd.join("two.data"), data_text()).unwrap();
    let scene = odd.join("scene_d.toml");
    std::fs::write(&scene, DATA_SCENE).unwrap();
    let out = d.join("out");
    let e = refused(&run(&scene, &out, &[]), "non-UTF-8 path");
    assert!(
        e.contains("lammps_data[0].path") && e.contains("two.data") && e.contains("UTF-8"),
        "{e}"
    );
    assert!(!out.exists(), "nothing is written");
    // The same scene from a UTF-8 directory runs (the refusal is of the
    // path alone).
    let fine = d.join("fine");
    std::fs::create_dir_all(&fine).unwrap();
    std::fs::write(fine.join("two.data"), data_text()).unwrap();
    std::fs::write(fine.join("scene_d.toml"), DATA_SCENE).unwrap();
    ok(&run(&fine.join("scene_d.toml"), &out, &[]), "UTF-8 path");
}

#[test]
fn l7_resume_without_a_checkpoint_says_so() {
    let (d, scene) = tiny("no_checkpoint");
    let a = run_200(&d, &scene, "a", &[]);
    // As a run killed before its first checkpoint leaves it.
    std::fs::remove_file(a.join("checkpoint.bin")).unwrap();
    std::fs::remove_file(a.join("summary.json")).unwrap();
    let before = snapshot(&a);
    let e = refused(&resume(&a, &[]), "no checkpoint");
    assert!(
        e.contains("has no checkpoint.bin yet")
            && e.contains("step 100")
            && e.contains("--force")
            && e.contains(&a.display().to_string()),
        "{e}"
    );
    assert!(snapshot(&a) == before);
    // A directory that holds no run: said so, and no lock file is made.
    let empty = d.join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    let e = refused(&resume(&empty, &[]), "empty");
    assert!(e.contains("is not a run directory"), "{e}");
    assert_eq!(std::fs::read_dir(&empty).unwrap().count(), 0);
    // A file given as the directory.
    let e = refused(&resume(&scene, &[]), "a file");
    assert!(e.contains("is not a directory"), "{e}");
}

/// `--resume --steps N` with N before the checkpoint's step is refused
/// (it would write a checkpoint past its own total_steps, which the next
/// resume refuses as forged), and modifies nothing.
#[test]
fn resume_to_a_step_before_the_checkpoint_is_refused() {
    let (d, scene) = tiny("steps_before");
    let a = run_200(&d, &scene, "a", &[]);
    let before = snapshot(&a);
    let e = refused(&resume(&a, &["--steps", "100"]), "--steps 100");
    assert!(e.contains("--steps") && e.contains("step 200"), "{e}");
    assert!(snapshot(&a) == before);
    ok(&resume(&a, &["--steps", "200"]), "--steps 200");
    ok(&resume(&a, &["--steps", "400"]), "--steps 400");
}
