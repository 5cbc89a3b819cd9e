//! Scene input tests, in the style of lumol's input tests.
//!
//! - `tests/scenes/good/*.toml` must load and generate.
//! - `tests/scenes/bad/NAME.toml` must be rejected (by loading, by
//!   generation or by building the simulation: bonds, time step, initial
//!   state), and the error message must contain every non-empty line
//!   of `tests/scenes/bad/NAME.expected` (the field path or key, and the
//!   value; `line L, column C` for schema errors).
//!
//! Adding a case is adding two files; the tests iterate over the
//! directories. `--set` overrides are tested at the end.

use perinet::input::scene::Scene;
use perinet::model::network::{self, BodyKind, Network};
use std::path::{Path, PathBuf};

fn scenes_dir(sub: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests")
        .join("scenes")
        .join(sub)
}

/// Files of `dir` with extension `ext`, sorted.
fn files(dir: &Path, ext: &str) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.expect("a directory entry").path())
        .filter(|p| p.extension().is_some_and(|x| x == ext))
        .collect();
    v.sort();
    v
}

fn stem(p: &Path) -> String {
    p.file_stem()
        .expect("a file name")
        .to_string_lossy()
        .into_owned()
}

/// Loads a scene file and generates its network; the error as displayed.
fn load_and_generate(path: &Path, sets: &[String]) -> Result<(Scene, Network), String> {
    let scene = Scene::from_file(path, sets).map_err(|e| e.to_string())?;
    let net = network::generate(&scene).map_err(|e| e.to_string())?;
    Ok((scene, net))
}

/// Loads a scene file and builds its simulation (network, bonds, time
/// step, initial state), as `perinet run` does before writing anything;
/// the error as displayed.
fn load_and_build(path: &Path) -> Result<(), String> {
    let scene = Scene::from_file(path, &[]).map_err(|e| e.to_string())?;
    perinet::sim::Simulation::from_scene(&scene).map_err(|e| e.to_string())?;
    Ok(())
}

/// Checks a generated network against its scene: bodies and node counts,
/// and every fiber node inside its family's domain.
fn check_network(name: &str, scene: &Scene, net: &Network) {
    assert!(!net.nodes.is_empty(), "{name}: no nodes");
    assert_eq!(net.stats.nodes, net.nodes.len(), "{name}: stats.nodes");
    let fibers: usize = scene.families.iter().map(|f| f.count).sum();
    assert_eq!(net.stats.fibers, fibers, "{name}: fibers");
    assert_eq!(net.stats.cnts, scene.cnts.len(), "{name}: CNTs");
    let domains: Vec<_> = scene
        .families
        .iter()
        .map(|f| {
            f.domain
                .as_ref()
                .or(scene.domain.as_ref())
                .expect("a valid scene gives every family a domain")
                .build("test")
                .expect("a valid domain builds")
        })
        .collect();
    for b in &net.bodies {
        match b.kind {
            BodyKind::Fiber => {
                let fam = &scene.families[b.group as usize];
                assert!(
                    b.len >= 1 && b.len <= fam.nodes_per_fiber,
                    "{name}: fiber of {} nodes",
                    b.len
                );
                for i in b.range() {
                    let p = net.nodes.position[i];
                    assert!(
                        domains[b.group as usize].contains(&p),
                        "{name}: node {i} of family `{}` at {p:?} is outside its domain",
                        fam.name
                    );
                }
            }
            BodyKind::Cnt => {
                let c = &scene.cnts[b.group as usize - scene.families.len()];
                let rings = (c.length_nm / c.ring_spacing_nm + 1e-9).floor() as usize + 1;
                assert_eq!(
                    b.len,
                    rings * c.nodes_per_ring,
                    "{name}: CNT `{}` nodes",
                    c.name
                );
            }
            BodyKind::Solid => {} // lattice blocks and LAMMPS data: not this file's subject
        }
    }
}

#[test]
fn good_scenes_load_and_generate() {
    let cases = files(&scenes_dir("good"), "toml");
    assert!(cases.len() >= 5, "too few good scenes: {cases:?}");
    for path in &cases {
        let name = stem(path);
        let (scene, net) = load_and_generate(path, &[])
            .unwrap_or_else(|e| panic!("good scene {name} rejected: {e}"));
        check_network(&name, &scene, &net);
    }
}

#[test]
fn shipped_scenes_load_and_generate() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    let cases = files(&dir, "toml");
    for want in ["membrane", "composite"] {
        assert!(
            cases.iter().any(|p| stem(p) == want),
            "scenes/{want}.toml is missing"
        );
    }
    for path in &cases {
        let name = stem(path);
        let (scene, net) = load_and_generate(path, &[])
            .unwrap_or_else(|e| panic!("shipped scene {name} rejected: {e}"));
        check_network(&name, &scene, &net);
    }
}

/// The cases the bad directory must hold (more may be there).
const REQUIRED_BAD: &[&str] = &[
    "misspelt_top_level_key",
    "misspelt_family_key",
    "misspelt_region_key",
    "unknown_region_shape",
    "negative_sigma",
    "zero_spacing",
    "negative_diameter",
    "empty_box",
    "cylinder_radius_zero",
    "seed_region_outside_domain",
    "too_many_fibers",
    "unknown_material",
    "fixed_without_direction",
    "zero_direction",
    "unknown_direction_option",
    "plane_normal_without_in_plane",
    "normal_without_std",
    "cnt_nodes_per_ring_2",
    "duplicate_family_name",
    "nan_sigma",
    "inf_spacing",
    "inf_box_corner",
    "removed_density_ag_per_nm3",
    "steps_and_duration",
    "tiny_spacing",
    "family_nodes_per_fiber_too_many",
    "nan_initial_velocity_from",
    "zero_atoms_lammps_data",
    "steps_out_of_range",
    "block_named_like_family",
    "two_blocks_one_name",
    "huge_horizon_block",
];

/// Runs every `NAME.toml` of `dir` and checks its message against
/// `NAME.expected`; returns the problems found.
fn check_bad_dir(dir: &Path) -> Vec<String> {
    let cases = files(dir, "toml");
    // Every NAME.expected has its NAME.toml (a renamed scene is not lost).
    for e in files(dir, "expected") {
        assert!(
            e.with_extension("toml").is_file(),
            "{} has no scene",
            e.display()
        );
    }
    let mut failures = Vec::new();
    for path in &cases {
        let name = stem(path);
        let expected_path = path.with_extension("expected");
        let expected = std::fs::read_to_string(&expected_path).unwrap_or_else(|e| {
            panic!(
                "{}: {e} (every bad scene needs NAME.expected)",
                expected_path.display()
            )
        });
        let needles: Vec<&str> = expected
            .lines()
            .map(str::trim_end)
            .filter(|l| !l.is_empty())
            .collect();
        assert!(!needles.is_empty(), "{} is empty", expected_path.display());
        match load_and_build(path) {
            Ok(()) => failures.push(format!("{name}: accepted, but it is a bad scene")),
            Err(msg) => {
                for n in &needles {
                    if !msg.contains(n) {
                        failures.push(format!(
                            "{name}: the message does not contain {n:?}:\n{msg}\n"
                        ));
                    }
                }
            }
        }
    }
    failures
}

#[test]
fn bad_scenes_fail_with_expected_messages() {
    let dir = scenes_dir("bad");
    let cases = files(&dir, "toml");
    for want in REQUIRED_BAD {
        assert!(
            cases.iter().any(|p| stem(p) == *want),
            "tests/scenes/bad/{want}.toml is missing"
        );
    }
    let failures = check_bad_dir(&dir);
    assert!(
        failures.is_empty(),
        "{} problem(s):\n{}",
        failures.len(),
        failures.join("\n")
    );
}

#[test]
fn extends_merges_over_the_base() {
    let s = Scene::from_file(&scenes_dir("good").join("extends_box_fixed.toml"), &[])
        .expect("a good scene");
    let base =
        Scene::from_file(&scenes_dir("good").join("box_fixed.toml"), &[]).expect("a good scene");
    assert_eq!(s.name, "extends_box_fixed");
    assert_eq!(s.seed, 2);
    // Arrays replace: only the extending file's family is there.
    assert_eq!(s.families.len(), 1);
    assert_eq!(s.families[0].name, "y");
    // What the file does not give comes from the base.
    assert_eq!(s.domain, base.domain);
    assert_eq!(s.materials, base.materials);
}

/// A misspelt key in a file names the line and the column (checked on its
/// own, so that the requirement does not hide in an .expected file).
#[test]
fn misspelt_family_key_reports_line_and_column() {
    let path = scenes_dir("bad").join("misspelt_family_key.toml");
    let text = std::fs::read_to_string(&path).expect("the scene");
    let line = text
        .lines()
        .position(|l| l.starts_with("sigmaa"))
        .expect("the misspelt key")
        + 1;
    let msg = load_and_generate(&path, &[]).expect_err("rejected");
    assert!(msg.contains("sigmaa"), "{msg}");
    assert!(msg.contains(&format!("line {line}, column 1")), "{msg}");
}

// --------------------------------------------------------------- --set

fn membrane() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenes")
        .join("membrane.toml")
}

fn set_error(sets: &[&str]) -> String {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    match Scene::from_file(&membrane(), &sets) {
        Ok(_) => panic!("{sets:?} accepted"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn set_with_a_bad_path_names_it() {
    for (spec, needle) in [
        ("famlies.0.sigma=0.3", "no key `famlies`"),
        ("families.7.sigma=0.3", "index 7 out of range"),
        ("families.x.sigma=0.3", "`x` is not an index"),
        ("families.0.sigma.x=1", "is a value"),
        ("domain.min_nm.9=1", "index 9 out of range"),
        ("families.0.sigma", "expected key.path=value"),
        ("families..sigma=1", "bad key path"),
    ] {
        let e = set_error(&[spec]);
        assert!(
            e.contains(spec),
            "the error for {spec:?} does not name it: {e}"
        );
        assert!(
            e.contains(needle),
            "the error for {spec:?} does not say {needle:?}: {e}"
        );
    }
}

#[test]
fn set_of_extends_is_refused_naming_it() {
    for spec in ["extends=membrane.toml", "extends=x"] {
        let e = set_error(&[spec]);
        assert!(
            e.contains(spec) && e.contains("`extends` cannot be overridden"),
            "{e}"
        );
    }
}

#[test]
fn set_into_an_absent_optional_table_creates_it_with_defaults() {
    let set = |specs: &[&str]| {
        let sets: Vec<String> = specs.iter().map(|s| s.to_string()).collect();
        Scene::from_file(&membrane(), &sets).unwrap_or_else(|e| panic!("{specs:?}: {e}"))
    };
    let plain = set(&[]);
    assert!(plain.contact.is_none() && plain.vdw.is_none());
    let s = set(&["contact.enabled=true"]);
    s.contact.as_ref().expect("contact created");
    let s = set(&["run.steps=7", "bonds.horizon_factor=2.0"]);
    assert_eq!(s.run.steps, Some(7));
    assert_eq!(s.bonds.horizon_factor, 2.0);
    // A table with required keys is created, and the schema names what is
    // still missing.
    let e = set_error(&["initial_velocity.axis=0"]);
    assert!(e.contains("missing field"), "{e}");
}

#[test]
fn set_with_a_misspelt_last_key_is_rejected_by_the_schema() {
    let e = set_error(&["families.0.sigmaa=0.3"]);
    assert!(e.contains("unknown field `sigmaa`"), "{e}");
    // Blamed on the override, not on the file.
    assert!(e.contains("override `families.0.sigmaa=0.3`"), "{e}");
    assert!(!e.contains("membrane.toml"), "{e}");
}

#[test]
fn set_negative_sigma_gives_the_sigma_error() {
    let e = set_error(&["families.0.sigma=-1"]);
    assert!(e.contains("`families[0].sigma` = -1"), "{e}");
    let e = set_error(&["families.1.sigma=nan"]);
    assert!(e.contains("`families[1].sigma` = NaN"), "{e}");
    let e = set_error(&["families.0.spacing_nm=0"]);
    assert!(e.contains("`families[0].spacing_nm` = 0"), "{e}");
    // A later --set of the same key wins.
    let e = set_error(&["families.0.sigma=0.3", "families.0.sigma=-2.5"]);
    assert!(e.contains("`families[0].sigma` = -2.5"), "{e}");
}

#[test]
fn set_overrides_values() {
    let sets: Vec<String> = [
        "families.0.sigma=0.3",
        "families.1.direction=[0, 1, 1]",
        "families.1.count=3",
        "domain.max_nm.2=4",
        "name=renamed",
        "seed=42",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let s = Scene::from_file(&membrane(), &sets).expect("valid overrides");
    assert_eq!(s.families[0].sigma, 0.3);
    assert_eq!(s.families[1].direction, Some([0.0, 1.0, 1.0].into()));
    assert_eq!(s.families[1].count, 3);
    assert_eq!(s.name, "renamed");
    assert_eq!(s.seed, 42);
    match &s.domain {
        Some(perinet::input::scene::RegionSpec::Box { max_nm, .. }) => assert_eq!(max_nm[2], 4.0),
        other => panic!("domain {other:?}"),
    }
    // Untouched values stay.
    assert_eq!(s.families[1].sigma, 0.15);
    // A bad scene file and an override both reach generation as expected.
    let e = load_and_generate(&membrane(), &["families.0.count=1000000".to_string()])
        .expect_err("too many fibers");
    assert!(e.contains("`families[0].count` = 1000000"), "{e}");
}

/// A base scene's `lammps_data` path names the file next to the base, not
/// a file of the same name next to the scene that extends it.
#[test]
fn lammps_data_of_a_base_resolves_against_the_base_directory() {
    let root = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("extends_lammps_data");
    let _ = std::fs::remove_dir_all(&root);
    let (a, b) = (root.join("a"), root.join("b"));
    std::fs::create_dir_all(&a).unwrap();
    std::fs::create_dir_all(&b).unwrap();
    let data = |n: usize| {
        let mut t = format!(
            "LAMMPS data (perinet test)\n\n{n} atoms\n1 atom types\n\n-1 9 xlo xhi\n-1 9 ylo yhi\n-1 9 zlo zhi\n\nAtoms # peri\n\n"
        );
        for i in 0..n {
            t.push_str(&format!("{} 1 1.0 1.2e-3 {i} 0 0\n", i + 1));
        }
        t
    };
    std::fs::write(a.join("nodes.data"), data(2)).unwrap();
    std::fs::write(b.join("nodes.data"), data(3)).unwrap();
    std::fs::write(
        a.join("base.toml"),
        "name = \"base\"\n[[materials]]\nname = \"m\"\nyoungs_modulus_gpa = 1.5\ndensity_kg_per_m3 = 1200\n[run]\nduration_ns = 0.01\n[[lammps_data]]\nname = \"d\"\npath = \"nodes.data\"\nmaterials = [\"m\"]\nspacing_nm = 1.0\n",
    )
    .unwrap();
    std::fs::write(
        b.join("child.toml"),
        "extends = \"../a/base.toml\"\nname = \"child\"\n",
    )
    .unwrap();
    let (_, net) = load_and_generate(&b.join("child.toml"), &[]).expect("child");
    assert_eq!(
        net.nodes.len(),
        2,
        "the base's nodes.data (2 atoms), not the child's (3)"
    );
    // The child's own lammps_data still resolves against the child.
    std::fs::write(
        b.join("own.toml"),
        "extends = \"../a/base.toml\"\nname = \"own\"\n[[lammps_data]]\nname = \"d\"\npath = \"nodes.data\"\nmaterials = [\"m\"]\nspacing_nm = 1.0\n",
    )
    .unwrap();
    let (_, net) = load_and_generate(&b.join("own.toml"), &[]).expect("own");
    assert_eq!(net.nodes.len(), 3);
    let _ = std::fs::remove_dir_all(&root);
}

/// A LAMMPS data file whose per-atom density is not its material's is an
/// error naming the file, the atom and both densities.
#[test]
fn lammps_data_density_other_than_the_material_is_an_error() {
    let root = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("lammps_data_density");
    let _ = std::fs::remove_dir_all(&root);
    std::fs::create_dir_all(&root).unwrap();
    let data = "LAMMPS data (perinet test)\n\n2 atoms\n1 atom types\n\n-1 9 xlo xhi\n-1 9 ylo yhi\n-1 9 zlo zhi\n\nAtoms # peri\n\n1 1 1.0 1.2e-3 0 0 0\n2 1 1.0 1.3e-3 1 0 0\n";
    std::fs::write(root.join("nodes.data"), data).unwrap();
    let scene = |rho: &str| {
        format!("name = \"d\"\n[[materials]]\nname = \"m\"\nyoungs_modulus_gpa = 1.5\ndensity_kg_per_m3 = {rho}\n[run]\nduration_ns = 0.01\n[[lammps_data]]\nname = \"d\"\npath = \"nodes.data\"\nmaterials = [\"m\"]\nspacing_nm = 1.0\n")
    };
    std::fs::write(root.join("s.toml"), scene("1200")).unwrap();
    let e = load_and_generate(&root.join("s.toml"), &[]).expect_err("atom 2 is 1300 kg/m³");
    for needle in [
        "lammps_data[0].path",
        "nodes.data",
        "atom 2",
        "0.0013",
        "1300",
        "1200",
    ] {
        assert!(e.contains(needle), "{needle:?} missing: {e}");
    }
    // Both atoms at the material's density: accepted.
    let fixed = data.replace("1.3e-3", "1.2e-3");
    std::fs::write(root.join("nodes.data"), fixed).unwrap();
    load_and_generate(&root.join("s.toml"), &[]).expect("matching densities");
    let _ = std::fs::remove_dir_all(&root);
}

/// A `--set` type error names the element's path with its index, whether
/// the override wrote `families.1.count` or `families[1].count`; both
/// forms address the same value.
#[test]
fn set_type_errors_name_the_indexed_path() {
    for spec in ["families[1].count=abc", "families.1.count=abc"] {
        let e = set_error(&[spec]);
        assert!(e.contains("in `families[1].count`"), "{spec}: {e}");
        assert!(e.contains("\"abc\""), "{spec}: {e}");
    }
    let e = set_error(&["families[0].direction[1]=x"]);
    assert!(e.contains("in `families[0].direction[1]`"), "{e}");
    let sets = vec!["families[1].count=3".to_string()];
    let s = Scene::from_file(&membrane(), &sets).expect("a bracket index is an index");
    assert_eq!(s.families[1].count, 3);
    for bad in ["families[x].count=1", "families[0]].count=1", "[0].count=1"] {
        let e = set_error(&[bad]);
        assert!(e.contains("bad key path"), "{bad}: {e}");
    }
}

/// An integer beyond TOML's 64 bits, given by `--set` or in a file, is
/// out of range for its field (not "invalid type: string"), naming it.
#[test]
fn integers_beyond_64_bits_are_out_of_range_naming_the_field() {
    for v in [
        "18446744073709551615",
        "9223372036854775808",
        "-9223372036854775809",
    ] {
        let e = set_error(&[&format!("run.steps={v}")]);
        assert!(
            e.contains(&format!("`run.steps` = {v}")) && e.contains("out of range"),
            "{v}: {e}"
        );
        assert!(!e.contains("invalid type"), "{e}");
    }
    // A word of digits that is no TOML integer stays a string.
    let s = Scene::from_file(&membrane(), &["name=007".to_string()]).expect("a name");
    assert_eq!(s.name, "007");
}

/// A drawn direction reads from the file and from `--set`, and `scene.toml`
/// (`Scene::to_toml`) writes it back as the string, `plane_normal` only
/// where given; a vector is written back as the same array.
#[test]
fn drawn_directions_read_and_round_trip() {
    use perinet::input::scene::FamilyDirection;
    let path = scenes_dir("good").join("isotropic_directions.toml");
    let s = Scene::from_file(&path, &[]).expect("a good scene");
    assert_eq!(
        s.families[0].direction,
        Some(FamilyDirection::IsotropicInPlane)
    );
    assert_eq!(s.families[0].plane_normal, Some([0.0, 1.0, 1.0]));
    assert_eq!(s.families[1].direction, Some(FamilyDirection::Isotropic));
    let text = s.to_toml().expect("as TOML");
    assert!(
        text.contains("direction = \"isotropic_in_plane\""),
        "{text}"
    );
    assert!(text.contains("direction = \"isotropic\""), "{text}");
    assert_eq!(text.matches("plane_normal").count(), 1, "{text}");
    let back = Scene::from_toml_str(&text, "scene.toml", &[]).expect("reads back");
    assert_eq!(back.families, s.families);
    let sets = ["families[1].direction=\"isotropic\"".to_string()];
    let m = Scene::from_file(&membrane(), &sets).expect("valid override");
    assert_eq!(m.families[0].direction, Some([1.0, 0.0, 0.0].into()));
    assert_eq!(m.families[1].direction, Some(FamilyDirection::Isotropic));
    let text = m.to_toml().expect("as TOML");
    assert!(
        text.contains("direction = [1.0, 0.0, 0.0]") && !text.contains("plane_normal"),
        "{text}"
    );
    let e = set_error(&["families[0].direction=\"sideways\""]);
    assert!(
        e.contains("direction = \"sideways\" is not a direction"),
        "{e}"
    );
    assert!(e.contains("in `families[0].direction`"), "{e}");
}
