//! `units.json` and `network.data` of real runs: every column of
//! `energy.csv`, `summary.json`, the dump and `nodes.csv` has a unit and
//! no entry names a column that is not there; the README's and
//! docs/cli.md's tables are the generated ones; `network.data` holds the
//! network (molecule = fiber + 1, type = material + 1, every bond once),
//! is written once and is the same after `--resume`; LAMMPS reads it.

mod common;

use common::{manifest, tmp_path, TINY};
use perinet::formats::lammps_data::parse_bond_data;
use perinet::formats::units_table;
use perinet::io::run::{resume, run_scene, RunOptions};
use perinet::io::run_dir::RunDir;
use perinet::Scene;
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

fn tiny(sets: &[&str]) -> Scene {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    Scene::from_toml_str(TINY, "tiny.toml", &sets).expect("the tiny scene")
}

fn run(name: &str, scene: &Scene, stop_after: Option<u64>) -> PathBuf {
    let out = tmp_path(name);
    let opts = RunOptions {
        out: out.clone(),
        stop_after,
        ..RunOptions::default()
    };
    run_scene(scene, &opts).expect("the run");
    out
}

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// The keys of `units.json`'s object for `file`.
fn keys(units: &serde_json::Value, file: &str) -> BTreeSet<String> {
    let obj = units[file].as_object();
    let obj = obj.unwrap_or_else(|| panic!("units.json has no object for {file}"));
    obj.keys().cloned().collect()
}

fn set(v: &[String]) -> BTreeSet<String> {
    v.iter().cloned().collect()
}

/// The text between `<!-- NAME -->` and `<!-- /NAME -->` in `path`.
fn between_markers(path: &Path, name: &str) -> String {
    let text = read(path);
    let (open, close) = (format!("<!-- {name} -->\n"), format!("<!-- /{name} -->"));
    let a = text
        .find(&open)
        .unwrap_or_else(|| panic!("{}: no {open}", path.display()));
    let b = text
        .find(&close)
        .unwrap_or_else(|| panic!("{}: no {close}", path.display()));
    text[a + open.len()..b].to_string()
}

#[test]
fn readme_and_cli_docs_hold_the_generated_tables() {
    let readme = between_markers(&manifest("README.md"), "units-table");
    assert_eq!(
        readme,
        units_table::readme_table(),
        "README.md's units table is not the generated one: paste units_table::readme_table()"
    );
    let cli = between_markers(&manifest("docs/cli.md"), "units-table-full");
    assert_eq!(
        cli,
        units_table::full_table(),
        "docs/cli.md's units table is not the generated one: paste units_table::full_table()"
    );
    assert!(readme.contains("`fiber` (from 0)") && readme.contains("`type` (from 1)"));
}

#[test]
fn every_column_of_a_real_run_has_a_unit_and_no_entry_is_extra() {
    let out = run("columns", &tiny(&[]), None);
    let units: serde_json::Value = serde_json::from_str(&read(&out.join("units.json"))).unwrap();
    // energy.csv: the header's columns, in order.
    let energy = read(&out.join("energy.csv"));
    let header: Vec<String> = energy
        .lines()
        .next()
        .unwrap()
        .split(',')
        .map(String::from)
        .collect();
    assert!(header.len() > 16, "{header:?}");
    assert_eq!(keys(&units, "energy.csv"), set(&header));
    for c in &header {
        assert!(
            units["energy.csv"][c].is_string(),
            "energy.csv {c} has no unit"
        );
    }
    assert_eq!(units["energy.csv"]["left_fx"], "nN");
    assert_eq!(units["energy.csv"]["contact"], "aJ");
    // summary.json: its fields.
    let summary: serde_json::Value =
        serde_json::from_str(&read(&out.join("summary.json"))).unwrap();
    let fields: Vec<String> = summary.as_object().unwrap().keys().cloned().collect();
    assert!(fields.len() > 30, "{fields:?}");
    assert_eq!(keys(&units, "summary.json"), set(&fields));
    assert_eq!(units["summary.json"]["time_ns"], "ns");
    // The dump: the columns of its ITEM: ATOMS line.
    let dump = read(&out.join("dump.lammpstrj"));
    let atoms = dump.lines().find(|l| l.starts_with("ITEM: ATOMS")).unwrap();
    let cols: Vec<String> = atoms.split_whitespace().skip(2).map(String::from).collect();
    assert_eq!(keys(&units, "dump.lammpstrj"), set(&cols));
    assert_eq!(units["dump.lammpstrj"]["fx"], "pN/nm^3");
    assert_eq!(units["index_base"]["dump.lammpstrj"]["type"], 1);
    assert_eq!(units["lammps_units"], "nano");
    // Nothing else: each file object is a file of the directory.
    for (file, _) in units.as_object().unwrap() {
        if file != "index_base" && file != "lammps_units" {
            assert!(
                out.join(file).is_file(),
                "units.json names {file}, not in the run"
            );
        }
    }
}

#[test]
fn nodes_csv_of_generate_has_a_unit_for_every_column() {
    let out = tmp_path("generate");
    let scene = tiny(&[]);
    let net = perinet::model::network::generate(&scene).expect("the network");
    perinet::io::output::write_network(&out, &net).unwrap();
    let units: serde_json::Value = serde_json::from_str(&read(&out.join("units.json"))).unwrap();
    let csv = read(&out.join("nodes.csv"));
    let header: Vec<String> = csv
        .lines()
        .next()
        .unwrap()
        .split(',')
        .map(String::from)
        .collect();
    assert_eq!(keys(&units, "nodes.csv"), set(&header));
    let base = &units["index_base"]["nodes.csv"];
    assert_eq!(
        (base["id"].as_u64(), base["fiber"].as_u64()),
        (Some(1), Some(0))
    );
    assert_eq!(
        (base["family"].as_u64(), base["material"].as_u64()),
        (Some(0), Some(0))
    );
    // The bases are the file's: the first row has id 1, fiber 0.
    let first: Vec<&str> = csv.lines().nth(1).unwrap().split(',').collect();
    assert_eq!((first[0], first[1]), ("1", "0"));
}

#[test]
fn network_data_holds_the_network_with_its_bonds() {
    let scene = tiny(&[]);
    let out = run("network", &scene, None);
    let text = read(&out.join("network.data"));
    let d = parse_bond_data(&text, "network.data").expect("network.data parses");
    let sim = perinet::Simulation::from_scene(&scene).unwrap();
    let m = sim.model();
    assert_eq!(d.atoms.len(), m.len());
    assert_eq!(d.bonds.len(), m.bond_count());
    let summary = RunDir::open(&out).unwrap().summary().unwrap();
    assert_eq!(summary.num("bonds").unwrap() as usize, d.bonds.len());
    for (k, a) in d.atoms.iter().enumerate() {
        assert_eq!(a.0, k as u64 + 1);
        assert_eq!(a.1, u64::from(m.nodes.body[k]) + 1, "molecule of node {k}");
        assert_eq!(a.2, u64::from(m.nodes.material[k]) + 1, "type of node {k}");
        assert_eq!(a.3, m.nodes.position[k], "position of node {k}");
    }
    // Every bond once, between bonded nodes, of a family's type.
    let mut seen = BTreeSet::new();
    for b in &d.bonds {
        assert!(
            b.2 < b.3 && seen.insert((b.2, b.3)),
            "bond {b:?} twice or reversed"
        );
        assert!(
            m.bond_entry(b.2 as usize - 1, b.3 as usize - 1).is_some(),
            "{b:?}"
        );
        assert!((1..=5).contains(&b.1), "bond type {}", b.1);
    }
    assert!(text
        .contains("bond types (bond family): 1 fiber, 2 cnt, 3 solid, 4 crossover, 5 interface"));
    // The same molecule ids as the dump's `id`s refer to: 8 fibers.
    let mols: BTreeSet<u64> = d.atoms.iter().map(|a| a.1).collect();
    assert_eq!(mols.len(), 8);
}

#[test]
fn network_data_and_units_json_are_the_same_after_resume() {
    let scene = tiny(&[]);
    let whole = run("whole", &scene, None);
    let part = run("part", &scene, Some(200));
    // A resume writes a missing network.data again, the same bytes.
    std::fs::remove_file(part.join("network.data")).unwrap();
    let opts = RunOptions {
        out: part.clone(),
        ..RunOptions::default()
    };
    resume(&part, &opts).expect("the resume");
    for f in ["network.data", "units.json", "energy.csv", "dump.lammpstrj"] {
        assert_eq!(read(&whole.join(f)), read(&part.join(f)), "{f}");
    }
}

#[test]
fn run_network_data_false_writes_none() {
    let out = run("no_data", &tiny(&["run.network_data=false"]), None);
    assert!(!out.join("network.data").exists());
    let units: serde_json::Value = serde_json::from_str(&read(&out.join("units.json"))).unwrap();
    assert!(units.get("network.data").is_none());
    // The scene as run keeps the choice, so a resume keeps it too.
    assert!(read(&out.join("scene.toml")).contains("network_data = false"));
}

#[test]
fn a_bad_network_data_file_is_refused_naming_the_line() {
    let good =
        "t\n\n2 atoms\n1 bonds\n\nAtoms # bond\n\n1 1 1 0 0 0\n2 1 1 1 0 0\n\nBonds\n\n1 1 1 2\n";
    assert_eq!(
        parse_bond_data(good, "g").unwrap().bonds,
        vec![(1, 1, 1, 2)]
    );
    let e = parse_bond_data(&good.replace("1 1 1 2\n", "1 1 1 3\n"), "g").unwrap_err();
    assert!(e.to_string().contains("bond 1"), "{e}");
    let e = parse_bond_data(&good.replace("2 1 1 1 0 0", "2 1 1 x 0 0"), "g").unwrap_err();
    assert!(
        e.to_string().contains("line 9") && e.to_string().contains("`x`"),
        "{e}"
    );
    let e = parse_bond_data(&good.replace("1 bonds", "2 bonds"), "g").unwrap_err();
    assert!(
        e.to_string().contains("2 bonds") || e.to_string().contains("Some(2)"),
        "{e}"
    );
}

#[test]
fn lammps_reads_network_data() {
    let Some(lmp) = common::lmp() else { return };
    let out = run("lammps", &tiny(&[]), None);
    let deck = format!(
        "units nano\natom_style bond\nread_data {}\nprint \"COUNTS $(atoms) $(bonds)\"\n",
        out.join("network.data").display()
    );
    std::fs::write(out.join("in.read"), deck).unwrap();
    let o = std::process::Command::new(lmp)
        .args(["-in", "in.read", "-log", "none"])
        .current_dir(&out)
        .output()
        .expect("LAMMPS runs");
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let d = parse_bond_data(&read(&out.join("network.data")), "n").unwrap();
    let want = format!("COUNTS {} {}", d.atoms.len(), d.bonds.len());
    assert!(stdout.contains(&want), "{want} not in {stdout}");
}
