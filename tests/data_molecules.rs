//! Molecule ids of a LAMMPS data file (`Molecules` section, as
//! `perinet export-lammps` writes it and `read_data ... fix ID NULL
//! Molecules` reads it): each molecule is a body, so bonds form within a
//! molecule only, as LAMMPS's `neigh_modify exclude molecule/inter all`
//! before a first `run 0` makes them.
use perinet::input::scene::Scene;
use perinet::sim::Simulation;
use std::path::PathBuf;

/// Two 3 × 3 × 3 cubes 1 nm apart along x, ids 1..27 and 28..54, with a
/// `Molecules` section when `molecules` gives each atom's molecule.
fn data_text(molecules: Option<&dyn Fn(usize) -> usize>) -> String {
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
    if let Some(m) = molecules {
        t.push_str("\nMolecules\n\n");
        for id in 1..=54 {
            t.push_str(&format!("{id} {}\n", m(id)));
        }
    }
    t
}

const COMMON: &str = "[[materials]]\nname = \"m\"\nyoungs_modulus_gpa = 1.5\ndensity_kg_per_m3 = 1200\n[bonds]\nhorizon_factor = 2.0\n[run]\nsteps = 5\n[initial_velocity]\naxis = 0\nfrom_nm = 0\nto_nm = 5\nvelocity_from = [1, 0, 0]\nvelocity_to = [-1, 0, 0]\n";

/// A scene reading `data` from a fresh directory.
fn data_scene(data: &str, tag: &str) -> (Scene, PathBuf) {
    let dir = std::env::temp_dir().join(format!("perinet_mol_{tag}_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("two.data"), data).unwrap();
    let text = format!("name = \"d\"\n{COMMON}[[lammps_data]]\nname = \"cubes\"\npath = \"two.data\"\nmaterials = [\"m\"]\nspacing_nm = 1.0\n");
    std::fs::write(dir.join("scene.toml"), text).unwrap();
    (
        Scene::from_file(&dir.join("scene.toml"), &[]).expect("scene"),
        dir,
    )
}

fn load_error(data: &str, tag: &str) -> String {
    let (scene, dir) = data_scene(data, tag);
    let e = Simulation::from_scene(&scene)
        .err()
        .expect("refused")
        .to_string();
    let _ = std::fs::remove_dir_all(dir);
    e
}

/// With a molecule per cube the model is that of two `[[blocks]]`: two
/// bodies, no bond between them, the same forces after steps; without
/// molecule ids the file is one body, bonded across the 1 nm gap.
#[test]
fn molecules_are_bodies_bonded_within_themselves() {
    let by_cube = |id: usize| if id <= 27 { 1 } else { 2 };
    let (with, d1) = data_scene(&data_text(Some(&by_cube)), "two");
    let (without, d2) = data_scene(&data_text(None), "one");
    let blocks = Scene::from_toml_str(
        &format!("name = \"b\"\n{COMMON}[[blocks]]\nname = \"a\"\nmaterial = \"m\"\norigin_nm = [0, 0, 0]\ncounts = [3, 3, 3]\nspacing_nm = 1.0\n[[blocks]]\nname = \"b\"\nmaterial = \"m\"\norigin_nm = [3, 0, 0]\ncounts = [3, 3, 3]\nspacing_nm = 1.0\n"),
        "blocks",
        &[],
    )
    .unwrap();
    let mut a = Simulation::from_scene(&with).unwrap();
    let mut b = Simulation::from_scene(&blocks).unwrap();
    let one = Simulation::from_scene(&without).unwrap();
    assert_eq!(a.model().bodies.len(), 2);
    // Each node is in its molecule's body.
    assert_eq!((a.model().nodes.body[26], a.model().nodes.body[27]), (0, 1));
    assert_eq!(one.model().bodies.len(), 1);
    assert_eq!(a.model().bond_count(), b.model().bond_count());
    assert!(one.model().bond_count() > a.model().bond_count());
    // Node 3 (x = 2) and node 28 (x = 3) are 1 nm apart, in two molecules.
    assert!(!a.intact_bond(2, 27) && one.intact_bond(2, 27));
    for _ in 0..5 {
        a.step(false).unwrap();
        b.step(false).unwrap();
    }
    assert_eq!(a.state(), b.state());
    for d in [d1, d2] {
        let _ = std::fs::remove_dir_all(d);
    }
}

/// A molecule whose atoms are not contiguous in id order cannot be one
/// body (a body's nodes are contiguous): refused, naming the molecule and
/// two of its atoms.
#[test]
fn a_split_molecule_is_refused_naming_it() {
    let alternating = |id: usize| 1 + id % 2;
    let e = load_error(&data_text(Some(&alternating)), "split");
    assert!(
        e.contains("lammps_data[0].path") && e.contains("molecule 2 is split: atoms 1 and 3"),
        "{e}"
    );
}

/// Every atom needs one `Molecules` row; the error names the atom.
#[test]
fn molecules_must_list_every_atom_once() {
    let text = data_text(Some(&|_| 1));
    let missing = text.replace("\n17 1\n", "\n");
    let e = load_error(&missing, "missing");
    assert!(
        e.contains("atom 17 has no row in the Molecules section"),
        "{e}"
    );
    let twice = text.replace("\n17 1\n", "\n17 1\n17 2\n");
    let e = perinet::interop::lammps::parse_peri_data(&twice, "t")
        .unwrap_err()
        .to_string();
    assert!(e.contains("atom 17 is listed twice in Molecules"), "{e}");
    let stray = format!("{text}55 1\n");
    let e = perinet::interop::lammps::parse_peri_data(&stray, "t")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("Molecules lists atom 55, which is not in Atoms"),
        "{e}"
    );
}
