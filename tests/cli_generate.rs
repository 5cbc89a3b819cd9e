//! `perinet generate` end to end: the built binary on the shipped scenes
//! (reduced counts via `--set` to keep it fast), into fresh temporary
//! directories under `std::env::temp_dir()` named after the process id.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const PNG_SIGNATURE: [u8; 8] = [0x89, b'P', b'N', b'G', 0x0D, 0x0A, 0x1A, 0x0A];
const OUTPUTS: [&str; 4] = ["nodes.csv", "fibers.vtk", "stats.json", "preview.png"];

fn scene(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenes")
        .join(name)
}

fn bad_scene(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests")
        .join("scenes")
        .join("bad")
        .join(name)
}

/// A temporary directory for one test, removed when dropped. The path does
/// not exist when this returns; `perinet` creates it.
struct TempDir(PathBuf);

impl TempDir {
    fn new(tag: &str) -> TempDir {
        let p = std::env::temp_dir().join(format!("perinet-cli-{}-{tag}", std::process::id()));
        if p.exists() {
            std::fs::remove_dir_all(&p).expect("remove a stale test directory");
        }
        TempDir(p)
    }
    fn join(&self, s: &str) -> PathBuf {
        self.0.join(s)
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn perinet(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_perinet"))
        .args(args)
        .output()
        .expect("the perinet binary runs")
}

/// `perinet generate SCENE --out OUT ARGS...`, which must succeed.
fn generate_ok(scene: &Path, out: &Path, args: &[&str]) {
    let mut all = vec![
        "generate",
        scene.to_str().expect("a UTF-8 path"),
        "--out",
        out.to_str().expect("a UTF-8 path"),
    ];
    all.extend_from_slice(args);
    let o = perinet(&all);
    assert!(
        o.status.success(),
        "perinet {all:?} failed ({}):\n{}",
        o.status,
        String::from_utf8_lossy(&o.stderr)
    );
}

fn stats(dir: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(dir.join("stats.json")).expect("stats.json");
    serde_json::from_str(&text).expect("stats.json is JSON")
}

/// Checks the four output files of `dir` against each other.
fn check_outputs(dir: &Path) -> u64 {
    let st = stats(dir);
    let n = st["nodes"].as_u64().expect("stats.json has \"nodes\"");
    assert!(n > 0);

    let csv = std::fs::read_to_string(dir.join("nodes.csv")).expect("nodes.csv");
    let mut lines = csv.lines();
    let header = lines.next().expect("a header");
    assert!(
        header.starts_with("id,fiber,family,material,x,y,z,volume"),
        "nodes.csv header: {header}"
    );
    let rows: Vec<&str> = lines.filter(|l| !l.is_empty()).collect();
    assert_eq!(rows.len() as u64, n, "nodes.csv rows vs stats.json nodes");
    for (i, r) in rows.iter().enumerate() {
        let id: u64 = r
            .split(',')
            .next()
            .and_then(|s| s.parse().ok())
            .expect("an integer id");
        assert_eq!(id, i as u64 + 1, "ids count from 1");
    }

    let vtk = std::fs::read_to_string(dir.join("fibers.vtk")).expect("fibers.vtk");
    assert!(
        vtk.starts_with("# vtk DataFile Version"),
        "fibers.vtk starts with {:?}",
        &vtk[..vtk.len().min(40)]
    );
    let points: Vec<&str> = vtk.lines().filter(|l| l.starts_with("POINTS ")).collect();
    assert_eq!(points.len(), 1, "one POINTS line");
    let count: u64 = points[0]
        .split_whitespace()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .expect("a point count");
    assert_eq!(count, n, "fibers.vtk POINTS vs stats.json nodes");

    let png = std::fs::read(dir.join("preview.png")).expect("preview.png");
    assert!(
        png.len() > PNG_SIGNATURE.len() && png[..8] == PNG_SIGNATURE,
        "preview.png is not a PNG"
    );

    // Nothing half-written is left behind.
    for e in std::fs::read_dir(dir).expect("the output directory") {
        let name = e
            .expect("an entry")
            .file_name()
            .to_string_lossy()
            .into_owned();
        assert!(
            !name.contains(".tmp"),
            "temporary file {name} left in {}",
            dir.display()
        );
    }
    n
}

const MEMBRANE_SMALL: [&str; 4] = ["--set", "families.0.count=6", "--set", "families.1.count=6"];
const COMPOSITE_SMALL: [&str; 4] = [
    "--set",
    "families.0.count=12",
    "--set",
    "families.0.nodes_per_fiber=60",
];

#[test]
fn membrane_outputs_are_consistent() {
    let t = TempDir::new("membrane");
    let out = t.join("out");
    generate_ok(&scene("membrane.toml"), &out, &MEMBRANE_SMALL);
    let n = check_outputs(&out);
    let st = stats(&out);
    assert_eq!(st["fibers"].as_u64(), Some(12));
    assert!(
        (12..=12 * 100).contains(&n),
        "{n} nodes for 12 fibers of at most 100"
    );
    let per_family: u64 = st["families"]
        .as_array()
        .expect("families")
        .iter()
        .map(|f| f["nodes"].as_u64().expect("nodes"))
        .sum();
    assert_eq!(per_family, n);
}

#[test]
fn composite_outputs_are_consistent() {
    let t = TempDir::new("composite");
    let out = t.join("out");
    generate_ok(&scene("composite.toml"), &out, &COMPOSITE_SMALL);
    let n = check_outputs(&out);
    let st = stats(&out);
    assert_eq!(st["fibers"].as_u64(), Some(12));
    assert_eq!(st["cnts"].as_u64(), Some(2));
    // Chains (at most 12 · 60 nodes) plus two CNTs of 21 rings of 19 nodes.
    assert!(
        (2 * 21 * 19 + 1..=12 * 60 + 2 * 21 * 19).contains(&n),
        "{n} nodes"
    );
}

#[test]
fn same_seed_gives_identical_files() {
    let t = TempDir::new("repro");
    for (name, small) in [
        ("membrane.toml", &MEMBRANE_SMALL),
        ("composite.toml", &COMPOSITE_SMALL),
    ] {
        let (a, b, c) = (
            t.join(&format!("{name}-a")),
            t.join(&format!("{name}-b")),
            t.join(&format!("{name}-c")),
        );
        let mut args = small.to_vec();
        args.extend_from_slice(&["--seed", "12345"]);
        generate_ok(&scene(name), &a, &args);
        generate_ok(&scene(name), &b, &args);
        for f in OUTPUTS {
            let (x, y) = (
                std::fs::read(a.join(f)).expect("output"),
                std::fs::read(b.join(f)).expect("output"),
            );
            assert!(
                x == y,
                "{name}: {f} differs between two runs with the same seed"
            );
        }
        // Another seed gives another network.
        let mut other = small.to_vec();
        other.extend_from_slice(&["--seed", "54321"]);
        generate_ok(&scene(name), &c, &other);
        let (x, y) = (
            std::fs::read(a.join("nodes.csv")).expect("output"),
            std::fs::read(c.join("nodes.csv")).expect("output"),
        );
        assert!(
            x != y,
            "{name}: seeds 12345 and 54321 give the same nodes.csv"
        );
    }
}

/// A bad scene exits non-zero, names the field and value on stderr, and
/// creates no output directory; for an error in the file, in a `--set`
/// and in generation (after the scene has loaded).
#[test]
fn bad_scene_fails_cleanly() {
    let t = TempDir::new("bad");
    let cases: [(PathBuf, Vec<&str>, &str); 4] = [
        (
            bad_scene("negative_sigma.toml"),
            vec![],
            "`families[0].sigma` = -0.2",
        ),
        (
            scene("membrane.toml"),
            vec!["--set", "families.0.sigma=-1"],
            "`families[0].sigma` = -1",
        ),
        (
            bad_scene("seed_region_outside_domain.toml"),
            vec![],
            "`families[0].seed_region`",
        ),
        (
            scene("membrane.toml"),
            vec!["--set", "famlies.0.sigma=1"],
            "famlies.0.sigma=1",
        ),
    ];
    for (i, (path, extra, needle)) in cases.iter().enumerate() {
        let out = t.join(&format!("out{i}"));
        let mut args = vec![
            "generate",
            path.to_str().expect("UTF-8"),
            "--out",
            out.to_str().expect("UTF-8"),
        ];
        args.extend_from_slice(extra);
        let o = perinet(&args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{args:?} succeeded");
        assert!(
            err.contains(needle),
            "{args:?}: stderr does not name {needle:?}:\n{err}"
        );
        assert!(!out.exists(), "{args:?}: created {}", out.display());
    }
}

/// The full composite scene has the paper's ~60 % fiber volume fraction.
#[test]
fn composite_volume_fraction_is_about_sixty_percent() {
    let t = TempDir::new("fraction");
    let out = t.join("out");
    generate_ok(&scene("composite.toml"), &out, &[]);
    check_outputs(&out);
    let vf = stats(&out)["volume_fraction"]
        .as_f64()
        .expect("volume_fraction is a number");
    assert!((0.55..=0.65).contains(&vf), "volume fraction {vf}");
}

/// `--seed` is declared u64, so every u64 should be accepted.
///
/// BUG (src/bin/perinet.rs, `load_scene`): the seed is applied as the
/// override `seed=N`, whose value is parsed as TOML, where integers are
/// i64; for N ≥ 2^63 the parse fails, the value falls back to a string and
/// the scene is rejected with `invalid type: string "9223372036854775808",
/// expected u64 in `seed``. Reproduce with
/// `perinet generate scenes/membrane.toml --out /tmp/x --seed 9223372036854775808`.
#[test]
fn seed_above_i64_max_is_accepted_by_the_cli() {
    let t = TempDir::new("bigseed");
    let out = t.join("out");
    let mut args = MEMBRANE_SMALL.to_vec();
    args.extend_from_slice(&["--seed", "9223372036854775808"]);
    generate_ok(&scene("membrane.toml"), &out, &args);
    check_outputs(&out);
}

/// A reader that closes stdout before the summary line is printed
/// (`perinet generate … | true`) ends the printing, not the command: exit
/// 0, every output written, no panic ("failed printing to stdout").
#[test]
fn a_closed_stdout_ends_printing_not_the_command() {
    let t = TempDir::new("closed_stdout");
    let out = t.join("out");
    let mut child = Command::new(env!("CARGO_BIN_EXE_perinet"))
        .arg("generate")
        .arg(scene("membrane.toml"))
        .arg("--out")
        .arg(&out)
        .args(MEMBRANE_SMALL)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let o = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    check_outputs(&out);
}
