//! `perinet import-lammps` (src/interop/lammps/import/): golden bad decks
//! (tests/decks/bad/NAME.lammps must be refused with every line of
//! NAME.expected in the message), the committed import cases are what the
//! importer writes today, every committed deck of lammps_inputs/ that the
//! import covers agrees with its committed LAMMPS reference once imported,
//! and the mapping of the parts the three import cases do not use.
use perinet::input::scene::Scene;
use perinet::interop::lammps::import::{import_file, import_text, ImportOptions, IMPORT_MARK};
use perinet::interop::lammps::{compare_fields, read_dump};
use std::path::{Path, PathBuf};

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn temp(tag: &str) -> PathBuf {
    static N: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let k = N.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let d = std::env::temp_dir().join(format!("perinet_import_{tag}_{}_{k}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The scene text of a deck's import (nothing skipped), or the list of
/// problems.
fn import(text: &str) -> Result<String, String> {
    let imp = import_text(
        text,
        &root().join("tests/decks/bad"),
        "t",
        "scene.data",
        false,
    );
    match imp.mapped {
        Some(m) if imp.unsupported.is_empty() && imp.refused.is_empty() => Ok(m.scene),
        _ => Err([imp.refused, imp.unsupported].concat().join("\n")),
    }
}

#[test]
fn bad_decks_are_refused_with_their_expected_messages() {
    let dir = root().join("tests/decks/bad");
    let mut cases: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "lammps"))
        .collect();
    cases.sort();
    assert!(cases.len() >= 10, "{cases:?}");
    let mut failures = Vec::new();
    for deck in &cases {
        let expected =
            std::fs::read_to_string(deck.with_extension("expected")).unwrap_or_else(|e| {
                panic!(
                    "{}: {e} (every bad deck needs NAME.expected)",
                    deck.display()
                )
            });
        match import(&std::fs::read_to_string(deck).unwrap()) {
            Ok(_) => failures.push(format!(
                "{}: imported, but it is a bad deck",
                deck.display()
            )),
            Err(msg) => {
                for want in expected.lines().filter(|l| !l.trim().is_empty()) {
                    if !msg.contains(want) {
                        failures.push(format!(
                            "{}: the message does not contain {want:?}:\n{msg}\n",
                            deck.display()
                        ));
                    }
                }
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

const CASES: [&str; 3] = [
    "import_alpha",
    "import_indent_sphere",
    "import_cylinder_types",
];

/// The committed scene.toml and scene.data of the import cases are the
/// importer's output today (`perinet validate --update-references`
/// rewrites them).
#[test]
fn committed_import_cases_are_current() {
    for case in CASES {
        let dir = root().join("lammps_inputs").join(case);
        let out = temp(case);
        import_file(
            &dir.join("in.lammps"),
            &out.join("scene.toml"),
            ImportOptions::default(),
        )
        .expect("imports");
        for f in ["scene.toml", "scene.data"] {
            assert_eq!(
                std::fs::read_to_string(out.join(f)).unwrap(),
                std::fs::read_to_string(dir.join(f)).unwrap(),
                "{case}/{f} is stale: run the import again"
            );
        }
        let _ = std::fs::remove_dir_all(out);
    }
}

/// Every committed deck the import covers (the hand-written ones and the
/// exporter's without van der Waals) runs in perinet once imported and
/// agrees with its committed LAMMPS dump at the validation tolerance.
#[test]
fn committed_decks_agree_with_lammps_once_imported() {
    let decks = [
        ("two_nodes_break", &["x", "vx", "fx"][..]),
        ("bar_fracture", &[][..]),
        ("impact", &[][..]),
        ("chain_energy", &[][..]),
        ("fibers_novdw", &[][..]),
        ("block_wave", &[][..]),
    ];
    for (case, fields) in decks
        .iter()
        .copied()
        .chain(CASES.iter().map(|c| (*c, &[][..])))
    {
        let out = temp(case);
        import_file(
            &root().join("lammps_inputs").join(case).join("in.lammps"),
            &out.join("scene.toml"),
            ImportOptions::default(),
        )
        .unwrap_or_else(|e| panic!("{case}: {e}"));
        let scene = Scene::from_file(&out.join("scene.toml"), &[]).expect("the import loads");
        let opts = perinet::io::run::RunOptions {
            out: out.join("run"),
            ..Default::default()
        };
        perinet::io::run::run_scene(&scene, &opts).expect("runs");
        let theirs = read_dump(
            &root()
                .join("validation/reference")
                .join(case)
                .join("dump.lammpstrj"),
        )
        .unwrap();
        let ours = read_dump(&out.join("run/dump.lammpstrj")).unwrap();
        let f = (!fields.is_empty()).then_some(fields);
        let c = compare_fields(&theirs, &ours, f, ["LAMMPS", "perinet"]);
        assert!(
            c.errors.is_empty() && c.steps.len() > 3,
            "{case}: {:?} ({} steps)",
            c.errors,
            c.steps.len()
        );
        assert!(
            c.worst <= perinet::verify::validate::TOLERANCE,
            "{case}: {:e}",
            c.worst
        );
        assert!(
            c.damage_mismatch.iter().all(|(_, ids)| ids.is_empty()),
            "{case}: damage differs"
        );
        let _ = std::fs::remove_dir_all(out);
    }
}

/// A deck around `body` (a box, type 1 of two, fix nve, a run).
fn deck(body: &str) -> String {
    format!(
        "units nano\natom_style peri\nlattice sc 1.0\nregion box block -4 8 -4 8 -4 8 units box\ncreate_box 2 box\nregion cube block 0 3 0 3 0 3 units box\ncreate_atoms 1 region cube\nset group all density 1.2e-3\npair_style peri/pmb\npair_coeff * * 69.33832823659661 3.015 0.02 0.0\ntimestep 4e-4\nfix nve all nve\n{body}\nrun 10\n"
    )
}

/// `velocity ramp` becomes perinet's initial velocity ramp; a cylinder
/// and a plane indenter their tables, a moving plane from its variable.
#[test]
fn ramps_cylinders_and_planes_map_to_their_tables() {
    let s = import(&deck("velocity all ramp vx -2 2 z 0 3 units box\nvariable p equal 3.5-2*elapsed*dt\nfix a all indent 500.0 cylinder y 1.5 v_p 1.0 units box\nfix b all indent 500.0 plane x -0.5 lo units box")).unwrap();
    assert!(s.contains("[initial_velocity]\naxis = 2\nfrom_nm = 0.0\nto_nm = 3.0\nvelocity_from = [-2.0, 0.0, 0.0]\nvelocity_to = [2.0, 0.0, 0.0]"), "{s}");
    assert!(s.contains("shape = \"cylinder\", k_nn_per_nm5 = 0.5, axis = \"y\", radius_nm = 1.0, centre_nm = [1.5, 0.0, 3.5], velocity_nm_per_ns = [0.0, 0.0, -2.0], side = \"out\""), "{s}");
    assert!(s.contains("shape = \"plane\", k_nn_per_nm5 = 0.5, axis = \"x\", position_nm = -0.5, velocity_nm_per_ns = [0.0, 0.0, 0.0], side = \"lo\""), "{s}");
    Scene::from_toml_str(&s, "t", &[]).expect("the scene is valid");
}

/// `units lattice` (the default) scales regions, atoms and indenters by
/// the lattice spacing; a group no box can hold alone becomes a union of
/// one small box per atom.
#[test]
fn lattice_units_scale_and_odd_groups_become_unions() {
    let s = import(
        &deck("group odd id 1 3 5\nfix hold odd setforce 0.0 0.0 0.0")
            .replace("lattice sc 1.0", "lattice sc 0.5")
            .replace(" units box", ""),
    )
    .unwrap();
    assert!(s.contains("spacing_nm = 0.5"), "{s}");
    assert!(s.contains("horizon_factor = 6.03"), "{s}");
    assert!(s.contains("kind = \"fixed\"\nregion = { shape = \"union\", of = [{ shape = \"box\", min_nm = [-0.0005"), "{s}");
    let scene = Scene::from_toml_str(&s.replace("scene.data", "/nonexistent.data"), "t", &[])
        .expect("valid");
    assert_eq!(scene.boundary.len(), 1);
}

/// `--skip-unsupported` maps what it can and lists the rest as skipped;
/// the scene opens with the mark and the deck's opening comment.
#[test]
fn skip_unsupported_imports_the_rest() {
    let text = format!(
        "# Checks: nothing\n{}",
        deck("fix t all langevin 300 300 1 48279")
    );
    let unforced = import_text(&text, Path::new("."), "t", "scene.data", false);
    assert!(unforced.mapped.is_none() && unforced.unsupported.len() == 1);
    assert!(unforced.refused.is_empty(), "{:?}", unforced.refused);
    let forced = import_text(&text, Path::new("."), "t", "scene.data", true);
    let m = forced.mapped.expect("mapped");
    assert!(
        m.scene
            .starts_with(&format!("{IMPORT_MARK}\n# Checks: nothing\n")),
        "{}",
        m.scene
    );
    assert!(
        forced.unsupported[0].contains("line 14: `fix t all langevin"),
        "{:?}",
        forced.unsupported
    );
}

/// The command line: an unsupported deck exits with 1 and lists it; a
/// good one writes the scene and its data file.
#[test]
fn the_command_exits_nonzero_on_an_unsupported_deck() {
    let dir = temp("cli");
    std::fs::write(dir.join("in.bad"), deck("kspace_style ewald 1e-4")).unwrap();
    std::fs::write(dir.join("in.good"), deck("")).unwrap();
    let bin = env!("CARGO_BIN_EXE_perinet");
    let bad = std::process::Command::new(bin)
        .args(["import-lammps", "in.bad", "--out", "bad.toml"])
        .current_dir(&dir)
        .output()
        .unwrap();
    assert_eq!(bad.status.code(), Some(2), "a refused deck is bad input");
    assert!(String::from_utf8_lossy(&bad.stderr).contains("line 13: `kspace_style ewald 1e-4`"));
    assert!(!dir.join("bad.toml").exists());
    let good = std::process::Command::new(bin)
        .args(["import-lammps", "in.good", "--out", "out/good.toml"])
        .current_dir(&dir)
        .output()
        .unwrap();
    assert!(
        good.status.success(),
        "{}",
        String::from_utf8_lossy(&good.stderr)
    );
    let scene = Scene::from_file(&dir.join("out/good.toml"), &[]).expect("loads");
    assert_eq!(scene.name, "good");
    assert!(dir.join("out/good.data").exists());
    let _ = std::fs::remove_dir_all(dir);
}

/// `perinet import-lammps ARGS` run in `dir`, killed and failed after
/// `limit` (a hang is a failure, not a stuck test).
fn import_cli(dir: &Path, args: &[&str], limit: std::time::Duration) -> std::process::Output {
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_perinet"))
        .arg("import-lammps")
        .args(args)
        .current_dir(dir)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let start = std::time::Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            panic!("import-lammps {args:?} still running after {limit:?}");
        }
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    child.wait_with_output().unwrap()
}

fn stderr(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

const SHORT: std::time::Duration = std::time::Duration::from_secs(20);

/// The deck, and a data file it reads, are never written over: not as
/// `--out`, not as `--out`'s data file, not through a symlink or a `..`,
/// not with `--force` (issue 26 H6).
#[test]
fn import_never_writes_over_its_deck_or_data_files() {
    let dir = temp("inputs");
    let text = deck("");
    std::fs::write(dir.join("deck.lammps"), &text).unwrap();
    for force in [&[][..], &["--force"][..]] {
        for out in ["deck.lammps", "link.toml"] {
            let _ = std::os::unix::fs::symlink("deck.lammps", dir.join("link.toml"));
            let o = import_cli(
                &dir,
                &[&["deck.lammps", "--out", out][..], force].concat(),
                SHORT,
            );
            let e = stderr(&o);
            assert_eq!(o.status.code(), Some(2), "{out} {force:?}: {e}");
            assert!(
                e.contains(out) && e.contains("is the deck") && e.contains("nothing was written"),
                "{e}"
            );
            assert_eq!(
                std::fs::read_to_string(dir.join("deck.lammps")).unwrap(),
                text
            );
        }
    }
    // A deck reading atoms.data: `--out atoms.toml` would write atoms.data.
    import_cli(&dir, &["deck.lammps", "--out", "made.toml"], SHORT);
    std::fs::rename(dir.join("made.data"), dir.join("atoms.data")).unwrap();
    let data = std::fs::read(dir.join("atoms.data")).unwrap();
    let reader = "units nano\natom_style peri\nread_data atoms.data\npair_style peri/pmb\npair_coeff * * 69.33832823659661 3.015 0.02 0.0\ntimestep 4e-4\nfix nve all nve\nrun 10\n";
    std::fs::write(dir.join("reader.lammps"), reader).unwrap();
    for out in ["atoms.toml", "new/../atoms.toml"] {
        for force in [&[][..], &["--force"][..]] {
            let o = import_cli(
                &dir,
                &[&["reader.lammps", "--out", out][..], force].concat(),
                SHORT,
            );
            let e = stderr(&o);
            assert_eq!(o.status.code(), Some(2), "{out} {force:?}: {e}");
            assert!(
                e.contains("atoms.data is a data file the deck reads (read_data)"),
                "{e}"
            );
            assert_eq!(
                std::fs::read(dir.join("atoms.data")).unwrap(),
                data,
                "{out}"
            );
            assert!(!dir.join("atoms.toml").exists());
        }
    }
    // Elsewhere it imports.
    let o = import_cli(&dir, &["reader.lammps", "--out", "other.toml"], SHORT);
    assert!(o.status.success(), "{}", stderr(&o));
    let _ = std::fs::remove_dir_all(dir);
}

/// An existing output is replaced only with `--force` and only if it is
/// an earlier import (scene and data file); a user's file never, and
/// nothing is written when one output is in the way (issue 26 H6).
#[test]
fn import_replaces_only_its_own_outputs_and_only_with_force() {
    let dir = temp("replace");
    std::fs::write(dir.join("in.good"), deck("")).unwrap();
    let first = import_cli(&dir, &["in.good", "--out", "s.toml"], SHORT);
    assert!(first.status.success(), "{}", stderr(&first));
    let again = import_cli(&dir, &["in.good", "--out", "s.toml"], SHORT);
    let e = stderr(&again);
    assert_eq!(again.status.code(), Some(2), "{e}");
    assert!(
        e.contains("s.toml holds perinet's earlier output")
            && e.contains("s.data holds")
            && e.contains("pass --force"),
        "{e}"
    );
    let forced = import_cli(&dir, &["in.good", "--out", "s.toml", "--force"], SHORT);
    assert!(forced.status.success(), "{}", stderr(&forced));
    // A user's file at the scene or at its data file: kept, with or without --force.
    for (user, other) in [("u.toml", "u.data"), ("v.data", "v.toml")] {
        std::fs::write(dir.join(user), "my notes\n").unwrap();
        let out = if user.ends_with("toml") { user } else { other };
        for force in [&[][..], &["--force"][..]] {
            let o = import_cli(
                &dir,
                &[&["in.good", "--out", out][..], force].concat(),
                SHORT,
            );
            let e = stderr(&o);
            assert_eq!(o.status.code(), Some(2), "{e}");
            assert!(
                e.contains(&format!("{user} exists and is not perinet's output"))
                    && !e.contains("pass --force"),
                "{e}"
            );
            assert_eq!(
                std::fs::read_to_string(dir.join(user)).unwrap(),
                "my notes\n"
            );
            assert!(!dir.join(other).exists(), "{other} was written");
        }
    }
    let _ = std::fs::remove_dir_all(dir);
}

/// `--force` only replaces outputs: an unsupported deck needs
/// `--skip-unsupported`, which the refusal names.
#[test]
fn force_does_not_skip_unsupported_commands() {
    let dir = temp("split");
    std::fs::write(
        dir.join("in.bad"),
        deck("fix t all langevin 300 300 1 48279"),
    )
    .unwrap();
    let o = import_cli(&dir, &["in.bad", "--out", "bad.toml", "--force"], SHORT);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(
        e.contains("line 13: `fix t all langevin") && e.contains("pass --skip-unsupported"),
        "{e}"
    );
    assert!(!dir.join("bad.toml").exists());
    let o = import_cli(
        &dir,
        &["in.bad", "--out", "bad.toml", "--skip-unsupported"],
        SHORT,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("skipped: line 13"), "{}", stderr(&o));
    let _ = std::fs::remove_dir_all(dir);
}

/// A deck no skipping imports (units lj, a negative time step) names
/// the problem without suggesting a flag that would not help, and is not
/// blamed on an output (issue 26 L2, M12).
#[test]
fn hard_refusals_suggest_no_flag() {
    let dir = temp("hard");
    let lj = deck("").replace("units nano", "units lj");
    let negative = deck("").replace("timestep 4e-4", "timestep -1");
    for (name, text, want) in [
        (
            "in.lj",
            lj,
            "units lj: reduced units have no length, time or mass scale",
        ),
        (
            "in.dt",
            negative,
            "line 11: `timestep -1`: the time step -1 ns must be positive",
        ),
    ] {
        std::fs::write(dir.join(name), text).unwrap();
        for extra in [&[][..], &["--skip-unsupported"][..], &["--force"][..]] {
            let o = import_cli(
                &dir,
                &[&[name, "--out", "x.toml"][..], extra].concat(),
                SHORT,
            );
            let e = stderr(&o);
            assert_eq!(o.status.code(), Some(2), "{e}");
            assert!(e.contains(want) && e.contains(name), "{e}");
            assert!(
                !e.contains("--force")
                    && !e.contains("--skip-unsupported")
                    && !e.contains("output:"),
                "{e}"
            );
            assert!(!dir.join("x.toml").exists() && !dir.join("x.data").exists());
        }
    }
    let _ = std::fs::remove_dir_all(dir);
}

/// Lattices, boxes and type counts that would take hours are refused at
/// once, naming the command, its line and the estimate (issue 26 H8a).
#[test]
fn huge_counts_are_refused_at_once() {
    let dir = temp("huge");
    let cases = [
        (
            deck("").replace("lattice sc 1.0", "lattice sc 0.01").replace("create_atoms 1 region cube", "create_atoms 1 box"),
            "line 7: `create_atoms 1 box`: about 1.745e9 lattice points",
        ),
        (
            deck("").replace("lattice sc 1.0", "lattice sc 0.01"),
            "lattice points to try (spacing 0.01 over [0, 3] x [0, 3] x [0, 3])",
        ),
        (
            deck("").replace("lattice sc 1.0", "lattice sc 1e-6"),
            "line 7: `create_atoms 1 region cube`: about 2.7",
        ),
        (
            deck("").replace("-4 8 -4 8 -4 8", "-2e7 2e7 -2e7 2e7 -2e7 2e7").replace("create_atoms 1 region cube", "create_atoms 1 box"),
            "line 7: `create_atoms 1 box`: about 6.400e22 lattice points",
        ),
        (
            deck("").replace("create_box 2 box", "create_box 1000000000 box"),
            "line 5: `create_box 1000000000 box`: 1000000000 atom types: the import takes 1 to 1000",
        ),
    ];
    for (k, (text, want)) in cases.iter().enumerate() {
        let name = format!("in.huge{k}");
        std::fs::write(dir.join(&name), text).unwrap();
        let start = std::time::Instant::now();
        let o = import_cli(
            &dir,
            &[&name, "--out", "h.toml"],
            std::time::Duration::from_secs(10),
        );
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{e}");
        assert!(e.contains(want), "{want:?} not in {e}");
        assert!(
            start.elapsed() < std::time::Duration::from_secs(5),
            "{name}: {:?}",
            start.elapsed()
        );
        assert!(!dir.join("h.toml").exists());
    }
    let _ = std::fs::remove_dir_all(dir);
}

/// Many atoms visited by many commands: refused once the work passes the
/// limit, not run for hours (beyond issue 26).
#[test]
fn many_commands_over_many_atoms_are_bounded() {
    let sets = "set group all density 1.2e-3\n".repeat(2500);
    let text = deck(&sets)
        .replace("-4 8 -4 8 -4 8", "-1 100 -1 100 -1 100")
        .replace(
            "region cube block 0 3 0 3 0 3",
            "region cube block 0 99 0 99 0 99",
        );
    let start = std::time::Instant::now();
    let e = import(&text).unwrap_err();
    assert!(
        e.contains("atom visits") && e.contains("above the import's limit of 268435456"),
        "{e}"
    );
    assert!(
        start.elapsed() < std::time::Duration::from_secs(30),
        "{:?}",
        start.elapsed()
    );
}

/// Hostile numbers in every numeric word of a deck (one or two at a time,
/// drawn by a fixed xorshift): the import never panics, and each deck is
/// imported or refused within seconds.
#[test]
fn hostile_numbers_never_panic_or_hang() {
    let base = deck("velocity all ramp vx -2 2 z 0 3 units box\nfix a all indent 500.0 sphere 1.5 1.5 5 1.0 units box\nthermo 5\ndump d all custom 5 dump.x id x");
    // Words and the whitespace between them, in order.
    let mut words: Vec<String> = Vec::new();
    for c in base.chars() {
        let space = c.is_whitespace();
        match words.last_mut() {
            Some(w) if w.chars().all(char::is_whitespace) == space => w.push(c),
            _ => words.push(c.to_string()),
        }
    }
    let numeric: Vec<usize> = (0..words.len())
        .filter(|&k| words[k].parse::<f64>().is_ok())
        .collect();
    assert!(numeric.len() > 30, "{}", numeric.len());
    let hostile = [
        "0",
        "-1",
        "nan",
        "inf",
        "-inf",
        "1e300",
        "-1e300",
        "1e-300",
        "5e-324",
        "18446744073709551616",
        "9223372036854775808",
        "1000000000",
        "*",
        "1e9",
        "0.01",
    ];
    let mut x: u64 = 0x9e37_79b9_7f4a_7c15;
    let mut next = || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        x
    };
    let start = std::time::Instant::now();
    let (mut imported, mut refused) = (0, 0);
    for _ in 0..400 {
        let mut w = words.clone();
        for _ in 0..(1 + next() % 2) {
            let k = numeric[(next() % numeric.len() as u64) as usize];
            w[k] = hostile[(next() % hostile.len() as u64) as usize].to_string();
        }
        let text = w.concat();
        let t = std::time::Instant::now();
        match import(&text) {
            Ok(_) => imported += 1,
            Err(_) => refused += 1,
        }
        assert!(
            t.elapsed() < std::time::Duration::from_secs(10),
            "took {:?}:\n{text}",
            t.elapsed()
        );
    }
    assert!(start.elapsed() < std::time::Duration::from_secs(120));
    // Neither side is empty: the mutations reach both outcomes.
    assert!(
        imported > 20 && refused > 100,
        "{imported} imported, {refused} refused"
    );
}

/// LAMMPS's `examples/peri/in.peri.pmb`, unedited (`lammps_inputs/peri_pmb`,
/// units si, a cylinder box, a moving sphere indenter): its import is
/// current, and its perinet run agrees with the committed LAMMPS dump as
/// the case's `validate.toml` states: x and v within 1e-9 to step 500,
/// the same damaged nodes at every frame, the mean damage at step 1000
/// within 1e-3.
#[test]
fn lammps_peri_pmb_example_agrees_with_lammps() {
    use perinet::interop::lammps::compare::{compare_with, CompareOptions, Damage};
    use perinet::verify::validate::deck::{frames_in_nano, mean_damage, CaseSettings};
    let dir = root().join("lammps_inputs/peri_pmb");
    let out = temp("peri_pmb");
    import_file(
        &dir.join("in.lammps"),
        &out.join("scene.toml"),
        ImportOptions::default(),
    )
    .expect("in.peri.pmb imports unedited");
    for f in ["scene.toml", "scene.data"] {
        assert_eq!(
            std::fs::read_to_string(out.join(f)).unwrap(),
            std::fs::read_to_string(dir.join(f)).unwrap(),
            "peri_pmb/{f} is stale: run the import again"
        );
    }
    let settings = CaseSettings::of(&dir).unwrap();
    let mut scene = Scene::from_file(&out.join("scene.toml"), &[]).unwrap();
    assert_eq!(scene.lammps.units, perinet::base::units::LammpsUnits::Si);
    settings.apply(&mut scene);
    let opts = perinet::io::run::RunOptions {
        out: out.join("run"),
        ..Default::default()
    };
    perinet::io::run::run_scene(&scene, &opts).expect("runs");
    let reference = root().join("validation/reference/peri_pmb/dump.lammpstrj");
    let theirs = frames_in_nano(
        read_dump(&reference).unwrap(),
        perinet::base::units::LammpsUnits::Si,
    );
    // perinet's dump is in the deck's units (si), as LAMMPS's.
    let ours = perinet::verify::validate::deck::perinet_frames(
        &out.join("run/dump.lammpstrj"),
        perinet::base::units::LammpsUnits::Si,
    )
    .unwrap();
    let until = settings.compare_until.unwrap();
    let upto = |d: &std::collections::BTreeMap<u64, perinet::formats::dump::DumpFrame>| {
        d.range(..=until)
            .map(|(k, v)| (*k, v.clone()))
            .collect::<std::collections::BTreeMap<_, _>>()
    };
    let damage = CompareOptions {
        fields: Some(&["x", "y", "z", "vx", "vy", "vz"]),
        damage: Damage::Column("c_1".into()),
        ..Default::default()
    };
    let early = compare_with(&upto(&theirs), &upto(&ours), &damage, ["LAMMPS", "perinet"]);
    assert!(
        early.errors.is_empty() && early.steps == [0, 250, 500],
        "{:?}",
        early.errors
    );
    assert!(
        early.worst <= 1e-9,
        "x, v to step {until}: {:e}",
        early.worst
    );
    let all = compare_with(&theirs, &ours, &damage, ["LAMMPS", "perinet"]);
    assert_eq!(all.steps, [0, 250, 500, 750, 1000]);
    assert!(all.damage_mismatch.iter().all(|(_, ids)| ids.is_empty()));
    let (a, b) = (
        mean_damage(&theirs[&1000], "c_1").unwrap(),
        mean_damage(&ours[&1000], "c_damage").unwrap(),
    );
    assert!(
        a > 0.3 && (a - b).abs() <= settings.mean_damage_tolerance.unwrap(),
        "{a} {b}"
    );
    let _ = std::fs::remove_dir_all(out);
}

/// The deck's dump (file, columns, a damage compute under any id),
/// `include`, `velocity ... sum yes` and an si deck's `[lammps]` table
/// reach the scene; a damage column without its compute, an unknown
/// `dump_modify` keyword and a non-custom dump are refused by name.
#[test]
fn dumps_includes_sums_and_units_reach_the_scene() {
    let dir = temp("dumps");
    std::fs::write(dir.join("part.lmp"), "thermo 5 # from the include\n").unwrap();
    let body = "compute 7 all damage/atom\ninclude part.lmp\nvelocity all set 1.5 0 0 units box\nvelocity all set 1.5 0 NULL sum yes units box\ndump d all custom 5 out.peri id type x y z c_7\ndump_modify d sort id time yes units yes format float %20.15g";
    std::fs::write(dir.join("in.lammps"), deck(body)).unwrap();
    import_file(
        &dir.join("in.lammps"),
        &dir.join("scene.toml"),
        ImportOptions::default(),
    )
    .unwrap();
    let scene = Scene::from_file(&dir.join("scene.toml"), &[]).unwrap();
    assert_eq!(scene.run.dump_file, "out.peri");
    assert!(scene.run.dump_units_header, "dump_modify units yes");
    assert_eq!(
        scene.run.dump_columns.as_deref().unwrap(),
        ["id", "type", "x", "y", "z", "c_7"]
    );
    assert_eq!(scene.run.damage_column, "c_7");
    assert_eq!((scene.run.energy_every, scene.run.dump_every), (5, 5));
    let v = scene.initial_velocity.as_ref().expect("a uniform velocity");
    assert_eq!(format!("{v:?}").matches("3.0").count(), 2, "{v:?}");
    // A nano deck's scene names its system: its rows are in the deck's units.
    assert_eq!(
        scene.lammps.deck_units(),
        Some(perinet::base::units::LammpsUnits::Nano),
        "a nano deck's scene has [lammps] units = \"nano\""
    );
    assert!(!scene.lammps.is_default());
    for (edit, want) in [
        (
            "dump d all custom 5 out.peri id c_9",
            "column `c_9` is not a `compute 9 all damage/atom`",
        ),
        (
            "dump d all custom 5 out.peri id\ndump_modify d pad 4",
            "dump_modify `pad 4`",
        ),
        ("dump d all image 5 i.*.jpg type type", "dump style `image`"),
        ("dump d all custom 5 out.*.peri id", "a plain file name"),
    ] {
        let e = import(&deck(edit)).unwrap_err();
        assert!(e.contains(want), "{edit}: {e}");
    }
    let si = deck("").replace("units nano", "units si");
    let scene = import(&si).unwrap();
    assert!(scene.contains("[lammps]\nunits = \"si\""), "{scene}");
    let _ = std::fs::remove_dir_all(dir);
}
