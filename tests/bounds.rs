//! Work is bounded before it is done, and echoed input is cut: a horizon
//! far beyond a fiber forms the fiber's bonds (no allocation sized by the
//! horizon), a data file's atom count is bounded by its size, a frame
//! without the run's nodes is refused, an error echoes a few hundred
//! characters of a 10 MB line, and an override's errors name the
//! override.

mod common;
use common::perinet;
use std::path::Path;

/// The shipped fiber membrane (8 fibers of 30 nodes), written into `d`.
fn membrane(d: &Path) {
    let text = std::fs::read_to_string(common::manifest("tests/scenes/good/box_fixed.toml"))
        .expect("the good scene");
    std::fs::write(d.join("s.toml"), text).unwrap();
}

fn stderr(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// The `bonds` count of a run's summary.json.
fn bonds_of(dir: &Path) -> u64 {
    let text = std::fs::read_to_string(dir.join("summary.json")).unwrap();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["bonds"].as_u64().expect("a bond count")
}

#[test]
fn a_horizon_far_beyond_a_fiber_forms_the_fibers_bonds() {
    let d = common::tmp_dir("fiber_horizon");
    membrane(&d);
    let run = |out: &str, hf: &str| {
        let o = perinet(
            &[
                "run",
                "s.toml",
                "--out",
                out,
                "--quiet",
                "--steps",
                "1",
                "--set",
                &format!("bonds.horizon_factor={hf}"),
            ],
            &d,
        );
        assert!(o.status.success(), "horizon_factor = {hf}: {}", stderr(&o));
        bonds_of(&d.join(out))
    };
    // At most 30 nodes a fiber: a horizon of 29 nodes already bonds every
    // pair of a fiber, more than the default 3.
    let all = run("o29", "29");
    let three = run("o3", "3");
    assert!(all > 2 * three, "{all} bonds at 29, {three} at 3");
    // 1e9 asked for an 80 GB row, 1e300 overflowed its capacity.
    assert_eq!(run("o1e9", "1e9"), all);
    assert_eq!(run("o1e300", "1e300"), all);
}

#[test]
fn an_override_is_blamed_for_its_own_errors() {
    let d = common::tmp_dir("override_blame");
    membrane(&d);
    for (set, needle) in [
        ("nope=1", "override `nope=1`: unknown field `nope`"),
        ("run.nope=1", "override `run.nope=1`: unknown field `nope`"),
        (
            "run.steps=\"x\"",
            "override `run.steps=\"x\"`: invalid type",
        ),
    ] {
        let o = perinet(&["run", "s.toml", "--out", "out", "--set", set], &d);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{set}: {e}");
        assert!(e.contains(needle), "{set}: {e}");
        assert!(!e.contains("s.toml: unknown field"), "{set}: {e}");
        assert!(!d.join("out").exists());
    }
    // The file's own misspelt key is still the file's.
    std::fs::write(d.join("t.toml"), "nope2 = 1\n").unwrap();
    let text = std::fs::read_to_string(d.join("s.toml")).unwrap();
    std::fs::write(d.join("t.toml"), format!("nope2 = 1\n{text}")).unwrap();
    let o = perinet(
        &["run", "t.toml", "--out", "out", "--set", "run.steps=2"],
        &d,
    );
    let e = stderr(&o);
    assert!(
        e.contains("t.toml: unknown field `nope2`") && !e.contains("override"),
        "{e}"
    );
}

#[test]
fn an_override_of_more_than_one_value_is_refused() {
    let d = common::tmp_dir("override_lines");
    membrane(&d);
    for set in [
        "name=\"a\"\nseed=99",
        "name=a\r\nseed=99",
        "seed=1\n[run]\nsteps=3",
    ] {
        let o = perinet(&["run", "s.toml", "--out", "out", "--set", set], &d);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{set:?}: {e}");
        assert!(e.contains("override `") && e.contains("line break"), "{e}");
        assert!(!d.join("out").exists(), "{set:?}: a run was made");
    }
}

/// `perinet run FILE` in `d` fails with exit 2, and its stderr is short
/// and names `needle`.
fn short_refusal(d: &Path, args: &[&str], needle: &str) {
    let o = perinet(args, d);
    let e = stderr(&o);
    assert_eq!(
        o.status.code(),
        Some(2),
        "{args:?}: {}",
        &e[..e.len().min(500)]
    );
    assert!(
        o.stderr.len() < 2048,
        "{args:?}: {} bytes of stderr: {}",
        o.stderr.len(),
        &e[..e.len().min(3000)]
    );
    assert!(e.contains(needle), "{args:?}: no `{needle}` in {e}");
}

#[test]
fn errors_echo_a_few_hundred_characters_of_a_long_line() {
    let d = common::tmp_dir("long_lines");
    let ten_mb = 10 << 20;
    // A scene of one 10 MB line: NULs, an unquoted word, a quoted string.
    std::fs::write(d.join("nul.toml"), vec![0u8; ten_mb]).unwrap();
    short_refusal(&d, &["run", "nul.toml", "--out", "out"], "nul.toml");
    let word = format!("name = {}", "a".repeat(ten_mb));
    std::fs::write(d.join("word.toml"), word).unwrap();
    short_refusal(&d, &["run", "word.toml", "--out", "out"], "line 1");
    let quoted = format!("name = \"{}\"\nseed = \"x\"\n", "a".repeat(ten_mb));
    std::fs::write(d.join("quoted.toml"), quoted).unwrap();
    short_refusal(&d, &["run", "quoted.toml", "--out", "out"], "seed");
    // A schema error whose message quotes a 10 MB value.
    let value = format!("name = \"n\"\nseed = \"{}\"\n", "b".repeat(ten_mb));
    std::fs::write(d.join("value.toml"), value).unwrap();
    short_refusal(&d, &["run", "value.toml", "--out", "out"], "seed");
    // The same line in an `extends` base.
    std::fs::write(d.join("child.toml"), "extends = \"word.toml\"\n").unwrap();
    short_refusal(&d, &["run", "child.toml", "--out", "out"], "word.toml");
    // An override of 100 kB (the longest one argument may be is 128 kB).
    membrane(&d);
    let set = format!("run.steps={}", "c".repeat(100_000));
    short_refusal(
        &d,
        &["run", "s.toml", "--out", "out", "--set", &set],
        "run.steps",
    );
    let set = format!("run.steps={}", "\u{1b}[2J".repeat(10_000));
    let o = perinet(&["run", "s.toml", "--out", "out", "--set", &set], &d);
    let e = stderr(&o);
    assert!(o.stderr.len() < 2048 && !e.contains('\u{1b}'), "{e}");
    assert!(!d.join("out").exists());
}

#[test]
fn a_data_file_line_is_echoed_cut() {
    let d = common::tmp_dir("long_data_line");
    let atoms = format!(
        "title\n\n1 atoms\n\nAtoms # bond\n\n1 1 1 0 0 {}\n",
        "9".repeat(10 << 20)
    );
    std::fs::write(d.join("data.bpm"), &atoms).unwrap();
    let e = perinet::interop::lammps::frames::BpmData::read(&d.join("data.bpm"))
        .unwrap_err()
        .to_string();
    assert!(
        e.len() < 2048 && e.contains("line 7"),
        "{}",
        &e[..e.len().min(3000)]
    );
}

/// A LAMMPS bpm run directory (data.bpm and dump.lammpstrj, no frames)
/// whose data file declares `atoms`.
fn bpm_dir(name: &str, atoms: &str) -> std::path::PathBuf {
    let d = common::tmp_dir(name);
    std::fs::write(
        d.join("data.bpm"),
        format!("LAMMPS data file for scene x\n\n{atoms} atoms\n1 atom types\n"),
    )
    .unwrap();
    std::fs::write(d.join("dump.lammpstrj"), "").unwrap();
    d
}

#[test]
fn a_data_file_declaring_more_atoms_than_it_holds_is_refused() {
    for (k, atoms) in ["100000000000", "18446744073709551615", "1000000000", "100"]
        .into_iter()
        .enumerate()
    {
        let d = bpm_dir(&format!("bpm_atoms_{k}"), atoms);
        let t = std::time::Instant::now();
        let o = perinet(&["render", ".", "--out", "png"], &d);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{atoms}: {e}");
        assert!(
            e.contains("data.bpm") && e.contains(&format!("{atoms} atoms")),
            "{atoms}: {e}"
        );
        assert!(e.contains("hold at most"), "{atoms}: {e}");
        assert!(t.elapsed().as_secs() < 10, "{atoms}: {:?}", t.elapsed());
        assert!(!d.join("png").exists());
    }
    // Beyond u64, and not a count: named as given.
    for atoms in ["99999999999999999999999", "1e9", "-1"] {
        let d = bpm_dir("bpm_atoms_word", atoms);
        let e = stderr(&perinet(&["render", "."], &d));
        assert!(
            e.contains(&format!("`{atoms}` is not an atom count")),
            "{e}"
        );
    }
}

#[test]
fn a_bond_type_beyond_the_coefficient_lines_is_refused() {
    let d = common::tmp_dir("bond_types");
    let p = d.join("coeffs");
    std::fs::write(
        &p,
        "bond_coeff 1 1.0 0.1 0\nbond_coeff 1000000000000 1.0 0.1 0\n",
    )
    .unwrap();
    let e = perinet::interop::lammps::frames::read_bond_k(&p)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("line 2") && e.contains("bond type 1000000000000") && e.contains("1..2"),
        "{e}"
    );
    std::fs::write(&p, "bond_coeff 2 1.0 0.1 0\nbond_coeff 1 3.0 0.1 0\n").unwrap();
    assert_eq!(
        perinet::interop::lammps::frames::read_bond_k(&p).unwrap(),
        vec![3.0, 1.0]
    );
}

#[test]
fn a_frame_without_the_runs_nodes_is_refused() {
    let d = common::tmp_dir("frame_nodes");
    membrane(&d);
    let o = perinet(
        &["run", "s.toml", "--out", "out", "--quiet", "--steps", "5"],
        &d,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let frame = d.join("out/frame_0000.vtk");
    let text = std::fs::read_to_string(&frame).unwrap();
    let nodes = text
        .lines()
        .find_map(|l| l.strip_prefix("POINTS "))
        .and_then(|l| l.split_whitespace().next())
        .expect("a POINTS line")
        .to_string();
    let render = || {
        let o = perinet(&["render", "out", "--out", "png"], &d);
        let _ = std::fs::remove_dir_all(d.join("png"));
        o
    };
    // The run's frames render.
    assert!(render().status.success());
    // Its 4 header lines alone, and POINTS 0.
    let head: String = text.lines().take(4).map(|l| format!("{l}\n")).collect();
    let binary = head.replace("ASCII", "BINARY");
    assert_ne!(binary, head);
    for cut in [
        head.clone(),
        format!("{head}POINTS 0 double\n"),
        binary.clone(),
        format!("{binary}POINTS 0 double\n\n"),
    ] {
        std::fs::write(&frame, &cut).unwrap();
        let o = render();
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{e}");
        assert!(
            e.contains("frame_0000.vtk") && e.contains("no nodes"),
            "{e}"
        );
    }
    // A whole frame of 3 nodes, not the run's.
    let three = format!(
        "{head}POINTS 3 double\n0 0 0\n1 0 0\n2 0 0\nLINES 1 3\n2 0 1\nPOINT_DATA 3\n\
         SCALARS damage double 1\nLOOKUP_TABLE default\n0\n0\n0\n\
         SCALARS log10_strain_energy_density double 1\nLOOKUP_TABLE default\n-3\n-3\n-3\n\
         SCALARS fiber int 1\nLOOKUP_TABLE default\n0\n0\n0\n\
         SCALARS material int 1\nLOOKUP_TABLE default\n0\n0\n0\n"
    );
    std::fs::write(&frame, three).unwrap();
    let o = render();
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(
        e.contains("frame_0000.vtk")
            && e.contains("3 nodes")
            && e.contains(&format!("has {nodes}")),
        "{e}"
    );
    assert!(!d.join("png/frame_0000.png").exists());
}

/// A 30³ block (27,000 nodes) with a pair term added by `set`.
fn block_with(d: &Path, set: &str) -> std::process::Output {
    let scene = common::PULLED_BLOCK.replace("counts = [4, 3, 3]", "counts = [30, 30, 30]");
    std::fs::write(d.join("block.toml"), scene).unwrap();
    perinet(
        &[
            "run",
            "block.toml",
            "--out",
            "out",
            "--quiet",
            "--steps",
            "1",
            "--set",
            set,
        ],
        d,
    )
}

#[test]
fn a_pair_list_too_large_to_allocate_is_refused_before_it_is() {
    let d = common::tmp_dir("pair_lists");
    for (set, field) in [
        ("contact.range_nm=1000", "`contact.range_nm` = 1000"),
        (
            "contact.skin_nm=1e300",
            "`contact.range_nm` = 1 (skin_nm = 1e300)",
        ),
        (
            "vdw.cutoff_factor=1e6",
            "`vdw.cutoff_factor (or a pair's cutoff_nm)` = 1000000",
        ),
    ] {
        let t = std::time::Instant::now();
        let o = block_with(&d, set);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{set}: {e}");
        assert!(e.contains(field) && e.contains("pair list"), "{set}: {e}");
        assert!(t.elapsed().as_secs() < 60, "{set}: {:?}", t.elapsed());
    }
    // A range of the block's spacing runs.
    let o = block_with(&d, "contact.range_nm=1.0");
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn nodes_beyond_the_machines_memory_are_refused_before_generation() {
    let d = common::tmp_dir("node_memory");
    // 800³ = 5.12e8 nodes: within the 32-bit bound (7.2e8), about 95 GiB
    // at 200 bytes a node.
    let mem: u64 = std::fs::read_to_string("/proc/meminfo")
        .ok()
        .and_then(|t| {
            let l = t.lines().find_map(|l| l.strip_prefix("MemTotal:"))?;
            l.trim().strip_suffix("kB")?.trim().parse::<u64>().ok()
        })
        .map_or(0, |kb| kb * 1024);
    if mem == 0 || mem / 2 / 200 >= 512_000_000 {
        eprintln!("skipped: this machine's memory ({mem} bytes) is unknown or holds the block");
        return;
    }
    let scene = common::PULLED_BLOCK.replace("counts = [4, 3, 3]", "counts = [800, 800, 800]");
    std::fs::write(d.join("block.toml"), scene).unwrap();
    let t = std::time::Instant::now();
    let o = perinet(&["run", "block.toml", "--out", "out", "--quiet"], &d);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(
        e.contains("`blocks[0].counts` = [800, 800, 800]")
            && e.contains("512000000 nodes")
            && e.contains("GiB"),
        "{e}"
    );
    assert!(t.elapsed().as_secs() < 10, "{:?}", t.elapsed());
    assert!(!d.join("out").exists());
}
