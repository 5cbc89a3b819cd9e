//! Input fuzzing: mutated copies of real input files are fed to every
//! reader of outside input, the scene parser (with `--set` overrides, and
//! the model built from small accepted scenes), the LAMMPS data reader, the
//! dump reader (and `compare`), the checkpoint reader, `--resume` (its
//! `energy.csv` and dump) and the LAMMPS deck importer (`import-lammps`,
//! with and without skipping). Mutations:
//! truncation, byte flips, inserted and deleted bytes, numbers replaced by
//! huge, negative, tiny, `nan` and `inf` values or swapped, lines
//! duplicated, deleted or swapped.
//!
//! Property: no reader panics; each returns a value or an error with a
//! message; a mutated checkpoint is refused unless it is byte-identical to
//! the original (with its checksum made right again, it must still not
//! panic); a resume over a mutated `energy.csv` or dump is refused unless
//! the bytes the checkpoint vouches for are unchanged; an accepted scene serializes to a scene.toml that is accepted
//! again as the same scene (what `--resume` reads); a mutated deck is
//! imported or refused within [`DECK_SECONDS`] (its counts are bounded
//! before any work is done), and a scene it imports is one the scene
//! parser accepts.
//!
//! Cases per target: `PERINET_FUZZ_CASES` (default [`DEFAULT_CASES`], which
//! keeps the whole file near a minute in `cargo test --release` on two
//! cores); `PERINET_FUZZ_CASES=100000 cargo test --release --test
//! fuzz_inputs` runs longer. What it found is in `tests/fuzz_regressions/`
//! (one file per case, by reader: `scene/`, `set/`, `data/`, `dump/`,
//! `checkpoint/`, `deck/`), run by [`fuzz_regressions_stay_fixed`], and in
//! `tests/fuzz_inputs.proptest-regressions`.

use perinet::input::scene::Scene;
use perinet::interop::lammps::{compare, parse_dump, parse_peri_data};
use perinet::io::checkpoint;
use perinet::sim::Simulation;
use proptest::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

mod common;
use common::manifest;

/// Longest an import of one mutated deck may take, s: every count a deck
/// implies is estimated and refused above its limit before any work.
const DECK_SECONDS: f64 = 5.0;

/// Cases per target unless `PERINET_FUZZ_CASES` says otherwise.
const DEFAULT_CASES: u32 = 30_000;

fn cases(share: f64) -> u32 {
    let n = std::env::var("PERINET_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse::<u32>().ok())
        .unwrap_or(DEFAULT_CASES);
    ((n as f64 * share).ceil() as u32).max(1)
}

fn config(share: f64) -> ProptestConfig {
    ProptestConfig {
        cases: cases(share),
        // Mutated inputs are cheap: shrink far.
        max_shrink_iters: 4096,
        ..ProptestConfig::default()
    }
}

fn tmp() -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("fuzz_inputs");
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Files of `dir` ending in `ext`, sorted.
fn files(dir: &Path, ext: &str) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .map(|r| {
            r.map(|e| e.unwrap().path())
                .filter(|p| p.to_string_lossy().ends_with(ext))
                .collect()
        })
        .unwrap_or_default();
    v.sort();
    v
}

// ------------------------------------------------------------- mutation

/// Values a number is replaced with.
const NUMBERS: &[&str] = &[
    "nan",
    "inf",
    "-inf",
    "-1",
    "0",
    "-0.0",
    "1",
    "2",
    "1e308",
    "-1e308",
    "1e-300",
    "5e-324",
    "1e9",
    "1e12",
    "4294967296",
    "715827883",
    "9223372036854775807",
    "-9223372036854775808",
    "18446744073709551615",
    "99999999999999999999999",
    "0.5",
    "3.0e+400",
    "1_000",
    "0x10",
];

/// One mutation: a kind, a position and an argument (both reduced modulo
/// what they index).
type Edit = (u8, u64, u64);

/// Edits, most of them to numbers (which keep a text's syntax, so that
/// the values reach the checks behind the parser).
fn edits() -> impl Strategy<Value = Vec<Edit>> {
    let kind = prop_oneof![
        3 => Just(4u8),
        2 => Just(9u8),
        1 => Just(5u8),
        1 => 6u8..9,
        2 => 0u8..4,
    ];
    proptest::collection::vec((kind, any::<u64>(), any::<u64>()), 1..5)
}

/// Byte ranges of the number-like tokens of `b` (a digit, or a sign or dot
/// before one, after a non-word byte; then word bytes, dots and signs).
fn numbers(b: &[u8]) -> Vec<(usize, usize)> {
    let word = |c: u8| c.is_ascii_alphanumeric() || c == b'_';
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let starts = (b[i].is_ascii_digit()
            || (matches!(b[i], b'-' | b'+' | b'.')
                && b.get(i + 1).is_some_and(|c| c.is_ascii_digit())))
            && (i == 0 || !word(b[i - 1]));
        if starts {
            let s = i;
            i += 1;
            while i < b.len() && (word(b[i]) || matches!(b[i], b'.' | b'-' | b'+')) {
                i += 1;
            }
            out.push((s, i));
        } else {
            i += 1;
        }
    }
    out
}

/// Line ranges of `b` (each with its newline).
fn lines(b: &[u8]) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut s = 0;
    for (i, &c) in b.iter().enumerate() {
        if c == b'\n' {
            out.push((s, i + 1));
            s = i + 1;
        }
    }
    if s < b.len() {
        out.push((s, b.len()));
    }
    out
}

fn splice(b: &mut Vec<u8>, (s, e): (usize, usize), with: &[u8]) {
    b.splice(s..e, with.iter().copied());
}

/// Swaps two disjoint ranges of `b` (nothing if they are the same).
fn swap(b: &mut Vec<u8>, x: (usize, usize), y: (usize, usize)) {
    let (lo, hi) = if x.0 < y.0 { (x, y) } else { (y, x) };
    if lo != hi {
        let (a, c) = (b[lo.0..lo.1].to_vec(), b[hi.0..hi.1].to_vec());
        splice(b, hi, &a);
        splice(b, lo, &c);
    }
}

/// Applies `edits` to a copy of `seed`.
fn mutate(seed: &[u8], edits: &[Edit]) -> Vec<u8> {
    let mut b = seed.to_vec();
    for &(kind, pos, arg) in edits {
        let n = b.len();
        let at = |m: usize| (pos % (m.max(1) as u64)) as usize;
        match kind {
            0 => b.truncate(at(n + 1)),
            1 if n > 0 => b[at(n)] ^= (arg % 255) as u8 + 1,
            2 if n > 0 => {
                let s = at(n);
                let e = (s + 1 + (arg % 32) as usize).min(n);
                b.drain(s..e);
            }
            3 => {
                // Insert a byte, or a chunk of the file itself.
                let s = at(n + 1);
                if arg % 2 == 0 || n == 0 {
                    b.insert(s, (arg >> 8) as u8);
                } else {
                    let from = ((arg >> 8) % n as u64) as usize;
                    let chunk = b[from..(from + 40).min(n)].to_vec();
                    splice(&mut b, (s, s), &chunk);
                }
            }
            4 | 9 => {
                let t = numbers(&b);
                if t.is_empty() {
                    continue;
                }
                let r = t[at(t.len())];
                let v = if kind == 4 {
                    NUMBERS[(arg % NUMBERS.len() as u64) as usize].to_string()
                } else {
                    // Any number: the bits of an f64, or an integer.
                    match arg % 3 {
                        0 => format!("{:?}", f64::from_bits(arg)),
                        1 => format!("{}", arg >> 2),
                        _ => format!("-{}", (arg >> 2) % 100_000),
                    }
                };
                splice(&mut b, r, v.as_bytes());
            }
            5 => {
                let t = numbers(&b);
                if t.len() < 2 {
                    continue;
                }
                swap(&mut b, t[at(t.len())], t[(arg % t.len() as u64) as usize]);
            }
            6..=8 => {
                let l = lines(&b);
                if l.is_empty() {
                    continue;
                }
                let x = l[at(l.len())];
                match kind {
                    6 => {
                        let line = b[x.0..x.1].to_vec();
                        splice(&mut b, (x.0, x.0), &line);
                    }
                    7 => {
                        b.drain(x.0..x.1);
                    }
                    _ => {
                        swap(&mut b, x, l[(arg % l.len() as u64) as usize]);
                    }
                }
            }
            _ => {}
        }
    }
    b
}

// ------------------------------------------------------------- seeds

struct Seed {
    path: PathBuf,
    bytes: Vec<u8>,
}

fn seeds(paths: Vec<PathBuf>) -> Vec<Seed> {
    paths
        .into_iter()
        .map(|path| Seed {
            bytes: std::fs::read(&path).unwrap(),
            path,
        })
        .collect()
}

/// Every scene of the repository: tests/scenes/{good,bad}, scenes/ and
/// the validation cases' scenes.
fn scene_seeds() -> &'static [Seed] {
    static S: OnceLock<Vec<Seed>> = OnceLock::new();
    S.get_or_init(|| {
        let mut p = Vec::new();
        for d in ["tests/scenes/good", "tests/scenes/bad", "scenes"] {
            p.extend(files(&manifest(d), ".toml"));
        }
        for case in files(&manifest("lammps_inputs"), "") {
            p.extend(files(&case, "scene.toml"));
        }
        p.extend(files(&manifest("tests/fuzz_regressions/scene"), ".toml"));
        assert!(p.len() > 20, "scene seeds: {p:?}");
        seeds(p)
    })
}

fn data_seeds() -> &'static [Seed] {
    static S: OnceLock<Vec<Seed>> = OnceLock::new();
    S.get_or_init(|| {
        let mut p = vec![
            manifest("lammps_inputs/chain_energy/data.peri"),
            manifest("lammps_inputs/bar_fracture/data.peri"),
            manifest("tests/scenes/bad/zero_atoms.data"),
        ];
        p.extend(files(&manifest("tests/fuzz_regressions/data"), ".data"));
        seeds(p)
    })
}

/// Every deck of the repository: the validation cases' and the golden bad
/// decks.
fn deck_seeds() -> &'static [Seed] {
    static S: OnceLock<Vec<Seed>> = OnceLock::new();
    S.get_or_init(|| {
        let mut p = Vec::new();
        for case in files(&manifest("lammps_inputs"), "") {
            p.extend(files(&case, ".lammps"));
        }
        p.extend(files(&manifest("tests/decks/bad"), ".lammps"));
        p.extend(files(&manifest("tests/fuzz_regressions/deck"), ".lammps"));
        assert!(p.len() > 20, "deck seeds: {p:?}");
        seeds(p)
    })
}

/// A small real run of the solver tests' pulled block: its checkpoint, and
/// its dump as a seed of the dump reader.
struct Run {
    scene: Scene,
    checkpoint: Vec<u8>,
    dump: PathBuf,
}

fn small_run() -> &'static Run {
    static R: OnceLock<Run> = OnceLock::new();
    R.get_or_init(|| {
        let d = tmp().join("run");
        let _ = std::fs::remove_dir_all(&d);
        let scene = Scene::from_toml_str(
            common::PULLED_BLOCK,
            "block.toml",
            &common::sets(&["run.steps=20", "run.frames_ns=[0.0, 0.005]"]),
        )
        .unwrap();
        perinet::io::run::run_scene(
            &scene,
            &perinet::io::run::RunOptions {
                out: d.clone(),
                ..Default::default()
            },
        )
        .unwrap();
        Run {
            scene,
            checkpoint: std::fs::read(d.join("checkpoint.bin")).unwrap(),
            dump: d.join("dump.lammpstrj"),
        }
    })
}

fn dump_seeds() -> &'static [Seed] {
    static S: OnceLock<Vec<Seed>> = OnceLock::new();
    S.get_or_init(|| {
        let mut p = vec![
            small_run().dump.clone(),
            manifest("validation/reference/two_nodes_break/dump.lammpstrj"),
        ];
        p.extend(files(
            &manifest("tests/fuzz_regressions/dump"),
            ".lammpstrj",
        ));
        seeds(p)
    })
}

// ------------------------------------------------------------- properties

/// Runs `f`, turning a panic into a failure naming `what`.
fn no_panic<T>(what: &str, f: impl FnOnce() -> T) -> Result<T, TestCaseError> {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)).map_err(|p| {
        let msg = p
            .downcast_ref::<String>()
            .cloned()
            .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
            .unwrap_or_default();
        TestCaseError::fail(format!("{what} panicked: {msg}"))
    })
}

/// An error must say something.
fn has_message(e: &perinet::Error) -> Result<(), TestCaseError> {
    prop_assert!(!e.to_string().trim().is_empty(), "an empty error: {:?}", e);
    Ok(())
}

/// Nodes a scene asks for, roughly (fibers, blocks, CNT rings), to keep
/// the model builds of the fuzz small.
fn rough_nodes(s: &Scene) -> f64 {
    let f: f64 = s
        .families
        .iter()
        .map(|f| f.count as f64 * f.nodes_per_fiber as f64)
        .sum();
    let b: f64 = s
        .blocks
        .iter()
        .map(|b| b.counts.iter().map(|&c| c as f64).product::<f64>())
        .sum();
    let c: f64 = s
        .cnts
        .iter()
        .map(|c| (c.length_nm / c.ring_spacing_nm + 1.0) * c.nodes_per_ring as f64)
        .sum();
    f + b + c + 1000.0 * s.lammps_data.len() as f64
}

/// A copy of tests/scenes/{good,bad} (their scenes extend each other and
/// read data files beside them), where a mutated scene of theirs is
/// written to be read as a file (`extends` resolved).
fn mirror() -> &'static Path {
    static M: OnceLock<PathBuf> = OnceLock::new();
    M.get_or_init(|| {
        let m = tmp().join("mirror");
        std::fs::create_dir_all(&m).unwrap();
        for d in ["tests/scenes/good", "tests/scenes/bad"] {
            for p in files(&manifest(d), "") {
                std::fs::copy(&p, m.join(p.file_name().unwrap())).unwrap();
            }
        }
        m
    })
}

/// Reads the scene text `text` of seed `seed`: as a file of the mirror for
/// the test scenes (so that `extends` resolves), else as text with paths
/// resolving against the seed's directory.
fn parse_scene(text: &str, seed: &Path, sets: &[String]) -> perinet::Result<Scene> {
    let dir = seed.parent().unwrap();
    if dir.starts_with(manifest("tests/scenes")) {
        let p = mirror().join(format!("fuzz_{:?}.toml", std::thread::current().id()));
        std::fs::write(&p, text).unwrap();
        return Scene::from_file(&p, sets);
    }
    let mut s = Scene::from_toml_str(text, "fuzz.toml", sets)?;
    s.base_dir = dir.to_path_buf();
    Ok(s)
}

/// A scene text (of seed file `seed`) with
/// overrides: parsing and validation return a scene or an error; an
/// accepted scene round-trips through its scene.toml, and a small one
/// builds its model and simulation and takes a few steps, or refuses,
/// without a panic.
fn check_scene(text: &str, seed: &Path, sets: &[String]) -> Result<(), TestCaseError> {
    let parsed = no_panic("reading a scene", || parse_scene(text, seed, sets))?;
    let scene = match parsed {
        Ok(s) => s,
        Err(e) => return has_message(&e),
    };
    let stored = toml::to_string(&scene);
    prop_assert!(
        stored.is_ok(),
        "an accepted scene does not serialize: {:?}",
        stored
    );
    let stored = stored.unwrap();
    let back = no_panic("re-reading scene.toml", || {
        Scene::from_toml_str(&stored, "scene.toml", &[])
    })?;
    match back {
        Ok(b) => prop_assert_eq!(
            toml::to_string(&b).ok(),
            Some(stored.clone()),
            "scene.toml reads back as another scene"
        ),
        Err(e) => prop_assert!(false, "its scene.toml is refused: {}\n{}", e, stored),
    }
    let small = rough_nodes(&scene) <= 3000.0
        && scene.families.iter().all(|f| f.max_attempts <= 10_000)
        // A fiber's partners are its own nodes whatever the horizon (the
        // bound that failed at 1e9 and 1e300): only solids need a small one.
        && (scene.bonds.horizon_factor <= 20.0
            || (scene.blocks.is_empty() && scene.cnts.is_empty() && scene.lammps_data.is_empty()));
    if small {
        match no_panic("Simulation::from_scene", || Simulation::from_scene(&scene))? {
            // A few steps on whatever values were accepted.
            Ok(mut sim) => {
                for _ in 0..3 {
                    if let Err(e) = no_panic("Simulation::step", || sim.step(true))? {
                        has_message(&e)?;
                        break;
                    }
                }
            }
            Err(e) => has_message(&e)?,
        }
    }
    Ok(())
}

fn check_data(text: &str) -> Result<(), TestCaseError> {
    if let Err(e) = no_panic("parse_peri_data", || parse_peri_data(text, "fuzz.data"))? {
        has_message(&e)?;
    }
    Ok(())
}

/// A dump reads or is refused; one that reads compares with itself and
/// with the seed it came from without a panic.
fn check_dump(text: &str, seed: &str) -> Result<(), TestCaseError> {
    match no_panic("parse_dump", || parse_dump(text, "fuzz.lammpstrj"))? {
        Ok(frames) => {
            let original = parse_dump(seed, "seed").unwrap();
            no_panic("compare", || {
                compare(&frames, &frames);
                compare(&frames, &original);
                compare(&original, &frames);
            })?;
        }
        Err(e) => has_message(&e)?,
    }
    Ok(())
}

/// A checkpoint's bytes: read (header alone and whole) without a panic, and
/// accepted only if they are the original's. With `resummed`, the checksum
/// is made right first, so that the mutation reaches the fields: then only
/// no panic is required (a changed value of the header may be accepted).
fn check_checkpoint(bytes: &[u8], resummed: bool) -> Result<(), TestCaseError> {
    let run = small_run();
    let mut b = bytes.to_vec();
    if resummed && b.len() >= 8 {
        common::resum_checkpoint(&mut b);
    }
    let p = tmp().join(format!("ck_{:?}.bin", std::thread::current().id()));
    std::fs::write(&p, &b).unwrap();
    let meta = no_panic("checkpoint::read_meta", || checkpoint::read_meta(&p))?;
    let mut sim = Simulation::from_scene(&run.scene).unwrap();
    let full = no_panic("checkpoint::read", || checkpoint::read(&p, &mut sim))?;
    for r in [meta.map(|_| ()), full.map(|_| ())] {
        match r {
            Ok(()) if !resummed => prop_assert!(
                b == run.checkpoint,
                "a changed checkpoint was accepted ({} bytes)",
                b.len()
            ),
            Ok(()) => {}
            Err(e) => has_message(&e)?,
        }
    }
    Ok(())
}

/// A deck imports or is refused, without a panic and within
/// [`DECK_SECONDS`]; a refusal says why, and a scene it maps is accepted by
/// the scene parser (the importer maps only what a run accepts).
fn check_deck(text: &str, seed: &Path, skip: bool) -> Result<(), TestCaseError> {
    let dir = seed.parent().unwrap();
    let start = std::time::Instant::now();
    let imp = no_panic("import_text", || {
        perinet::interop::lammps::import::import_text(text, dir, "fuzz", "fuzz.data", skip)
    })?;
    let took = start.elapsed().as_secs_f64();
    prop_assert!(took < DECK_SECONDS, "an import took {took:.1} s");
    match &imp.mapped {
        Some(m) => {
            let parsed = no_panic("Scene::from_toml_str", || {
                Scene::from_toml_str(&m.scene, "fuzz.toml", &[])
            })?;
            prop_assert!(
                parsed.is_ok(),
                "an imported scene is refused: {:?}\n{}",
                parsed.err().map(|e| e.to_string()),
                m.scene
            );
        }
        None => prop_assert!(
            imp.refused
                .iter()
                .chain(&imp.unsupported)
                .any(|m| !m.trim().is_empty()),
            "a deck was neither imported nor refused with a reason"
        ),
    }
    Ok(())
}

/// A resume of the small run with its `file` (`energy.csv` or
/// `dump.lammpstrj`) replaced by `bytes`: accepted exactly when the bytes
/// the checkpoint vouches for (its recorded length) are the original's,
/// refused with a message otherwise, and never a panic.
fn check_resume(file: &str, bytes: &[u8]) -> Result<(), TestCaseError> {
    let run = small_run();
    let from = run.dump.parent().unwrap();
    let d = tmp().join(format!("resume_{file}"));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        std::fs::copy(e.path(), d.join(e.file_name())).unwrap();
    }
    std::fs::write(d.join(file), bytes).unwrap();
    let meta = checkpoint::read_meta(&from.join("checkpoint.bin")).unwrap();
    let len = if file == "energy.csv" {
        meta.energy_csv_len
    } else {
        meta.dump_len
    } as usize;
    let original = std::fs::read(from.join(file)).unwrap();
    let intact = bytes.len() >= len && bytes[..len] == original[..len];
    let opts = perinet::io::run::RunOptions {
        out: d.clone(),
        ..Default::default()
    };
    match no_panic("run::resume", || perinet::io::run::resume(&d, &opts))? {
        Ok(_) => prop_assert!(intact, "a resume over a changed {file} was accepted"),
        Err(e) => {
            prop_assert!(!intact, "a resume over an intact {file} was refused: {e}");
            has_message(&e)?;
        }
    }
    Ok(())
}

/// `--set` specs from a key vocabulary, indices, brackets and junk.
fn set_spec() -> impl Strategy<Value = String> {
    let key = prop::sample::select(vec![
        "families",
        "materials",
        "blocks",
        "cnts",
        "boundary",
        "run",
        "bonds",
        "contact",
        "vdw",
        "initial_velocity",
        "domain",
        "name",
        "seed",
        "preset",
        "extends",
        "steps",
        "dt_ns",
        "count",
        "sigma",
        "spacing_nm",
        "nodes_per_fiber",
        "velocity_nm_per_ns",
        "min_nm",
        "horizon_factor",
        "enabled",
        "0",
        "1",
        "7",
        "[0]",
        "[1]",
        "[",
        "]",
        "[x]",
        "",
        ".",
        "=",
        "pairs",
        "axis",
    ]);
    let value = prop::sample::select(
        NUMBERS
            .iter()
            .copied()
            .chain([
                "abc",
                "\"x\"",
                "[1, 0, 0]",
                "[]",
                "{}",
                "{ a = 1 }",
                "true",
                "=",
                "[[",
                "007",
                "\"",
                "",
            ])
            .collect::<Vec<_>>(),
    );
    (proptest::collection::vec(key, 1..5), value, any::<bool>()).prop_map(|(k, v, bracket)| {
        let path = if bracket { k.concat() } else { k.join(".") };
        format!("{path}={v}")
    })
}

// ------------------------------------------------------------- targets

proptest! {
    #![proptest_config(config(1.0))]

    #[test]
    fn mutated_scenes_never_panic(seed in any::<prop::sample::Index>(), e in edits()) {
        let s = &scene_seeds()[seed.index(scene_seeds().len())];
        let text = String::from_utf8_lossy(&mutate(&s.bytes, &e)).into_owned();
        check_scene(&text, &s.path, &[])?;
    }

    #[test]
    fn mutated_data_files_never_panic(seed in any::<prop::sample::Index>(), e in edits()) {
        let s = &data_seeds()[seed.index(data_seeds().len())];
        check_data(&String::from_utf8_lossy(&mutate(&s.bytes, &e)))?;
    }
}

proptest! {
    #![proptest_config(config(0.5))]

    #[test]
    fn overrides_never_panic(
        seed in any::<prop::sample::Index>(),
        sets in proptest::collection::vec(set_spec(), 1..4),
    ) {
        let s = &scene_seeds()[seed.index(scene_seeds().len())];
        check_scene(&String::from_utf8_lossy(&s.bytes), &s.path, &sets)?;
    }

    #[test]
    fn mutated_dumps_never_panic(seed in any::<prop::sample::Index>(), e in edits()) {
        let s = &dump_seeds()[seed.index(dump_seeds().len())];
        let text = String::from_utf8_lossy(&mutate(&s.bytes, &e)).into_owned();
        check_dump(&text, &String::from_utf8_lossy(&s.bytes))?;
    }

    #[test]
    fn mutated_checkpoints_are_refused_or_identical(e in edits(), resummed in any::<bool>()) {
        check_checkpoint(&mutate(&small_run().checkpoint, &e), resummed)?;
    }
}

// Whole imports and resumes cost milliseconds a case: fewer cases.
proptest! {
    #![proptest_config(config(0.05))]

    #[test]
    fn mutated_decks_import_or_are_refused_in_bounded_time(
        seed in any::<prop::sample::Index>(),
        e in edits(),
        skip in any::<bool>(),
    ) {
        let s = &deck_seeds()[seed.index(deck_seeds().len())];
        let text = String::from_utf8_lossy(&mutate(&s.bytes, &e)).into_owned();
        check_deck(&text, &s.path, skip)?;
    }
}

proptest! {
    #![proptest_config(config(0.02))]

    #[test]
    fn resumes_over_mutated_outputs_are_refused_unless_intact(
        dump in any::<bool>(),
        e in edits(),
    ) {
        let file = if dump { "dump.lammpstrj" } else { "energy.csv" };
        let original = std::fs::read(small_run().dump.parent().unwrap().join(file)).unwrap();
        check_resume(file, &mutate(&original, &e))?;
    }
}

/// The inputs the fuzz found, one file each, stay handled.
#[test]
fn fuzz_regressions_stay_fixed() {
    let root = manifest("tests/fuzz_regressions");
    let mut seen = 0;
    for p in files(&root.join("scene"), ".toml") {
        let text = std::fs::read_to_string(&p).unwrap();
        check_scene(&text, &p, &[]).unwrap_or_else(|e| panic!("{p:?}: {e}"));
        seen += 1;
    }
    for p in files(&root.join("set"), ".txt") {
        // The first line names a scene of the repository, the rest are
        // `--set` specs.
        let text = std::fs::read_to_string(&p).unwrap();
        let mut l = text.lines();
        let scene = manifest(l.next().unwrap());
        let sets: Vec<String> = l.map(str::to_string).collect();
        let base = std::fs::read_to_string(&scene).unwrap();
        check_scene(&base, &scene, &sets).unwrap_or_else(|e| panic!("{p:?}: {e}"));
        seen += 1;
    }
    for p in files(&root.join("data"), ".data") {
        check_data(&std::fs::read_to_string(&p).unwrap()).unwrap_or_else(|e| panic!("{p:?}: {e}"));
        seen += 1;
    }
    for p in files(&root.join("dump"), ".lammpstrj") {
        let t = std::fs::read_to_string(&p).unwrap();
        check_dump(&t, &t).unwrap_or_else(|e| panic!("{p:?}: {e}"));
        seen += 1;
    }
    for p in files(&root.join("checkpoint"), ".bin") {
        let b = std::fs::read(&p).unwrap();
        for resummed in [false, true] {
            check_checkpoint(&b, resummed).unwrap_or_else(|e| panic!("{p:?}: {e}"));
        }
        seen += 1;
    }
    for p in files(&root.join("deck"), ".lammps") {
        let t = std::fs::read_to_string(&p).unwrap();
        for skip in [false, true] {
            check_deck(&t, &p, skip).unwrap_or_else(|e| panic!("{p:?}: {e}"));
        }
        seen += 1;
    }
    assert!(seen > 0, "no regression case in {}", root.display());
}

/// The mutator does what the fuzz relies on.
#[test]
fn mutations_change_what_they_say() {
    let s = b"a = 1.5\nb = [2, -3]\n";
    assert_eq!(numbers(s), vec![(4, 7), (13, 14), (16, 18)]);
    assert_eq!(mutate(s, &[(0, 3, 0)]), b"a =".to_vec());
    assert_eq!(mutate(s, &[(4, 0, 0)]), b"a = nan\nb = [2, -3]\n".to_vec());
    assert_eq!(mutate(s, &[(5, 1, 2)]), b"a = 1.5\nb = [-3, 2]\n".to_vec());
    assert_eq!(mutate(s, &[(7, 0, 0)]), b"b = [2, -3]\n".to_vec());
    assert_eq!(mutate(s, &[(8, 0, 1)]), b"b = [2, -3]\na = 1.5\n".to_vec());
}
