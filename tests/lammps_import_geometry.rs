//! Geometry as LAMMPS builds it (regions, lattices, create_box,
//! create_atoms, boundary), atom for atom against LAMMPS run live: each
//! `lammps_inputs/import_region_<style>` and `import_lattice_<style>` deck
//! is run by LAMMPS (its `write_data`) and by the import's deck layer,
//! and every atom's id, type and position must agree (positions to 1e-12
//! of the box's size; the deck's own units on both sides). Plus the
//! regions' insides against hand-worked points and a property test of
//! union and intersect against the boolean combination of their members.
//!
//! LAMMPS is `$PERINET_LMP`, else the pinned wheel that
//! `validation/lammps.sh` installs into `.venv-lammps/`. Without either the
//! live test says so and passes, except under CI (`CI=true`), where a
//! missing LAMMPS fails it.

mod common;

use perinet::interop::lammps::import::deck::{run_deck, Deck, Region};
use perinet::interop::lammps::import::parse::commands;
use proptest::prelude::*;
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The geometry decks, sorted: every region and lattice style.
fn decks() -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(root().join("lammps_inputs"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| {
            let n = p.file_name().unwrap().to_string_lossy().into_owned();
            n.starts_with("import_region_") || n.starts_with("import_lattice_")
        })
        .collect();
    v.sort();
    v
}

/// A deck's text run by the import's deck layer; only `write_data`
/// (LAMMPS's output of the check) may be outside the subset.
fn imported(text: &str, dir: &Path) -> Deck {
    let d = run_deck(&commands(text).unwrap(), dir);
    assert!(d.invalid.is_empty(), "{}: {:?}", dir.display(), d.invalid);
    let other: Vec<&String> = d
        .unsupported
        .iter()
        .filter(|u| !u.contains("write_data"))
        .collect();
    assert!(other.is_empty(), "{}: {other:?}", dir.display());
    d
}

/// One atom of a peri data file: (id, type, x, y, z).
type Row = (u64, usize, [f64; 3]);

/// The `Atoms # peri` rows of a LAMMPS data file (`id type volume
/// density x y z [ix iy iz]`), sorted by id.
fn data_atoms(text: &str) -> Vec<Row> {
    let mut rows = Vec::new();
    let mut inside = false;
    for l in text.lines() {
        let t = l.trim();
        if t.starts_with("Atoms") {
            inside = true;
            continue;
        }
        if t.is_empty() {
            continue;
        }
        if t.chars().next().unwrap().is_ascii_alphabetic() {
            inside = false;
            continue;
        }
        if inside {
            let w: Vec<&str> = t.split_whitespace().collect();
            let f = |k: usize| w[k].parse::<f64>().unwrap();
            rows.push((
                w[0].parse().unwrap(),
                w[1].parse().unwrap(),
                [f(4), f(5), f(6)],
            ));
        }
    }
    rows.sort_by_key(|r| r.0);
    rows
}

/// LAMMPS's write_data of `deck`, run in a scratch directory.
fn lammps_atoms(lmp: &Path, deck: &Path) -> Vec<Row> {
    let name = deck.file_name().unwrap().to_string_lossy().into_owned();
    let work = std::env::temp_dir().join(format!("perinet_geom_{name}_{}", std::process::id()));
    std::fs::create_dir_all(&work).unwrap();
    let out = std::process::Command::new(lmp)
        .args(["-in", &deck.join("in.lammps").display().to_string()])
        .args(["-log", "none", "-screen", "none"])
        .current_dir(&work)
        .output()
        .expect("LAMMPS runs");
    assert!(out.status.success(), "{name}: LAMMPS failed: {out:?}");
    let text = std::fs::read_to_string(work.join("data.lammps")).unwrap();
    std::fs::remove_dir_all(&work).ok();
    data_atoms(&text)
}

/// The first disagreement of perinet's atoms with LAMMPS's, if any.
fn mismatch(d: &Deck, want: &[Row]) -> Option<String> {
    if d.atoms.len() != want.len() {
        return Some(format!("{} atoms, LAMMPS {}", d.atoms.len(), want.len()));
    }
    let (lo, hi) = d.sim_box.expect("a box");
    let size = (0..3).map(|k| hi[k] - lo[k]).fold(0.0, f64::max);
    let tol = 1e-12 * size;
    let mut ours: Vec<_> = d.atoms.iter().collect();
    ours.sort_by_key(|a| a.id);
    for (a, (id, t, x)) in ours.iter().zip(want) {
        // NaN is far: only a difference within tol is near.
        let near = (0..3).all(|k| (a.pos[k] - x[k]).abs() <= tol);
        if a.id != *id || a.atom_type != *t || !near {
            return Some(format!(
                "id {} type {} at {:?}; LAMMPS id {id} type {t} at {x:?}",
                a.id, a.atom_type, a.pos
            ));
        }
    }
    None
}

#[test]
fn every_region_and_lattice_style_has_a_deck() {
    let names: Vec<String> = decks()
        .iter()
        .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    for style in [
        "region_block",
        "region_cylinder",
        "region_sphere",
        "region_cone",
        "region_prism",
        "region_plane",
        "region_union",
        "region_intersect",
        "lattice_sc",
        "lattice_bcc",
        "lattice_fcc",
    ] {
        assert!(
            names.contains(&format!("import_{style}")),
            "{style}: {names:?}"
        );
    }
}

#[test]
fn imported_geometry_equals_lammps_atom_for_atom() {
    let Some(lmp) = common::lmp() else { return };
    let mut failures = Vec::new();
    for deck in decks() {
        let text = std::fs::read_to_string(deck.join("in.lammps")).unwrap();
        let d = imported(&text, &deck);
        let want = lammps_atoms(&lmp, &deck);
        assert!(
            want.len() >= 100,
            "{}: {} atoms",
            deck.display(),
            want.len()
        );
        if let Some(m) = mismatch(&d, &want) {
            failures.push(format!("{}: {m}", deck.display()));
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}

#[test]
fn the_comparison_fails_on_a_moved_retyped_or_missing_atom() {
    let deck = root().join("lammps_inputs/import_lattice_fcc");
    let d = imported(
        &std::fs::read_to_string(deck.join("in.lammps")).unwrap(),
        &deck,
    );
    let rows: Vec<Row> = d.atoms.iter().map(|a| (a.id, a.atom_type, a.pos)).collect();
    assert!(rows.len() > 100);
    assert_eq!(mismatch(&d, &rows), None);
    let mut moved = rows.clone();
    moved[7].2[1] += 1e-9;
    assert!(mismatch(&d, &moved).is_some());
    let mut nan = rows.clone();
    nan[3].2[0] = f64::NAN;
    assert!(mismatch(&d, &nan).is_some());
    let mut swapped = rows.clone();
    let (a, b) = (swapped[0].2, swapped[1].2);
    (swapped[0].2, swapped[1].2) = (b, a);
    assert!(mismatch(&d, &swapped).is_some());
    let mut retyped = rows.clone();
    retyped[5].1 = 2;
    assert!(mismatch(&d, &retyped).is_some());
    assert!(mismatch(&d, &rows[1..]).is_some());
}

/// A deck of regions over a box 0..10 (units box), for the checks below.
fn with_regions(lines: &str) -> Deck {
    let text = format!(
        "units nano\natom_style peri\nregion box block 0 10 0 10 0 10 units box\ncreate_box 1 box\n{lines}"
    );
    imported(&text, Path::new("."))
}

fn region<'a>(d: &'a Deck, id: &str) -> &'a Region {
    d.regions.get(id).unwrap()
}

#[test]
fn region_insides_match_hand_worked_points() {
    let d = with_regions(
        "region c cylinder z 1 2 3 0 4 units box\n\
         region k cone x 0 0 1 3 0 4 units box\n\
         region p prism 0 2 0 2 0 2 1 0 0 units box\n\
         region q plane 1 0 0 1 1 0 units box\n\
         region s sphere 1 1 1 2 units box side out\n",
    );
    let c = region(&d, "c");
    assert!(c.inside([4.0, 2.0, 4.0])); // on the curved surface, at hi
    assert!(!c.inside([4.0, 2.0, 4.000001]));
    assert!(!c.inside([3.2, 4.2, 2.0])); // r = sqrt(9.68) > 3
    let k = region(&d, "k");
    // Radius 1 + x/2 at x: 2 at x = 2.
    assert!(k.inside([2.0, 2.0, 0.0]));
    assert!(!k.inside([2.0, 2.01, 0.0]));
    assert!(!k.inside([-0.1, 0.0, 0.0]));
    let p = region(&d, "p");
    // The xy tilt 1 shears x by y/2: at y = 2 the x range is [1, 3].
    assert!(p.inside([3.0, 2.0, 1.0]));
    assert!(!p.inside([0.5, 2.0, 1.0]));
    assert!(p.inside([0.5, 0.0, 1.0]));
    let q = region(&d, "q");
    assert!(q.inside([0.5, 0.5, 7.0])); // on the plane x + y = 1
    assert!(!q.inside([0.5, 0.4, 7.0]));
    let s = region(&d, "s");
    assert!(!s.inside([3.0, 1.0, 1.0])); // on the sphere: not strictly outside
    assert!(s.inside([3.01, 1.0, 1.0]));
    assert_eq!(s.extent(), None);
    assert_eq!(p.extent(), Some(([0.0, 0.0, 0.0], [3.0, 2.0, 2.0])));
    assert_eq!(k.extent(), Some(([0.0, -3.0, -3.0], [4.0, 3.0, 3.0])));
}

#[test]
fn boxes_are_the_extent_lammps_gives_and_unbounded_ones_are_refused() {
    let box_of = |lines: &str| {
        let text = format!("units nano\natom_style peri\n{lines}");
        let d = run_deck(&commands(&text).unwrap(), Path::new("."));
        (d.sim_box, d.invalid, d.unsupported)
    };
    let (b, _, _) =
        box_of("boundary s f m\nregion c cylinder z 1 2 3 0 4 units box\ncreate_box 1 c\n");
    // s widens by 1e-4 of the length (x only), m and f do not.
    let small = 1e-4 * 6.0;
    assert_eq!(
        b,
        Some(([-2.0 - small, -1.0, 0.0], [4.0 + small, 5.0, 4.0]))
    );
    for (lines, why) in [
        (
            "region b block 0 1 0 1 0 1 side out\ncreate_box 1 b\n",
            "no bounding box",
        ),
        (
            "region q plane 0 0 0 1 0 0\ncreate_box 1 q\n",
            "no bounding box",
        ),
        ("region b block INF 1 0 1 0 1\n", "INF before the box"),
    ] {
        let (b, invalid, _) = box_of(lines);
        assert_eq!(b, None, "{lines}");
        assert!(
            invalid.iter().any(|m| m.contains(why)),
            "{lines}: {invalid:?}"
        );
    }
    let (b, _, outside) = box_of("region p prism 0 1 0 1 0 1 0.5 0 0\ncreate_box 1 p\n");
    assert_eq!(b, None);
    assert!(
        outside.iter().any(|m| m.contains("triclinic")),
        "{outside:?}"
    );
    let (_, _, outside) = box_of("boundary p f f\n");
    assert!(
        outside.iter().any(|m| m.contains("periodic")),
        "{outside:?}"
    );
    let (_, _, outside) = box_of("region b block 0 1 0 1 0 1 move v_x NULL NULL\n");
    assert!(outside.iter().any(|m| m.contains("`move`")), "{outside:?}");
}

#[test]
fn hostile_lattice_and_region_words_are_refused_not_panics() {
    for lines in [
        "lattice sc 1 orient x 2147483647 2147483647 0 orient y 2147483647 -2147483646 0 orient z 0 0 1\n",
        "lattice sc 1 orient x 99999999999 0 0\n",
        "lattice sc 1 orient x 1 1 0\n",
        "lattice bcc 1 a1 1 0 0\n",
        "lattice custom 1 a1 1 0 0 a2 2 0 0\n",
        "lattice fcc 1 origin 0.5 1.0 0\n",
        "lattice sc -1\n",
        "region u union 18446744073709551615 a b\n",
        "region u union 1 a\n",
        "region c cone z 0 0 0 0 0 1\n",
        "region p prism 0 1 0 0 0 1 0 0 0\n",
        "region q plane 0 0 0 0 0 0\n",
    ] {
        let text = format!("units nano\natom_style peri\n{lines}");
        let d = run_deck(&commands(&text).unwrap(), Path::new("."));
        assert_eq!(d.invalid.len() + d.unsupported.len(), 1, "{lines}: {:?} {:?}", d.invalid, d.unsupported);
    }
    // A huge but orthogonal, right-handed orientation is LAMMPS's too.
    let text = "units nano\natom_style peri\nlattice sc 1 orient x 2147483647 0 0 orient y 0 2147483647 0 orient z 0 0 2147483647\n";
    let d = run_deck(&commands(text).unwrap(), Path::new("."));
    assert!(
        d.invalid.is_empty() && d.unsupported.is_empty(),
        "{:?}",
        d.invalid
    );
    assert_eq!(d.lattice_spec.spacing, [1.0; 3]);
}

/// A random block or sphere inside 0..10, as a region line.
fn shape() -> impl Strategy<Value = String> {
    let block = (
        0.0..8.0f64,
        0.5..5.0f64,
        0.0..8.0f64,
        0.5..5.0f64,
        0.0..8.0f64,
        0.5..5.0f64,
    )
        .prop_map(|(x, a, y, b, z, c)| format!("block {x} {} {y} {} {z} {}", x + a, y + b, z + c));
    let sphere = (1.0..9.0f64, 1.0..9.0f64, 1.0..9.0f64, 0.5..4.0f64)
        .prop_map(|(x, y, z, r)| format!("sphere {x} {y} {z} {r}"));
    prop_oneof![block, sphere]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    #[test]
    fn union_and_intersect_are_the_boolean_combination(
        shapes in prop::collection::vec((shape(), any::<bool>()), 2..5),
        points in prop::collection::vec((0.0..10.0f64, 0.0..10.0f64, 0.0..10.0f64), 50),
    ) {
        let mut lines = String::new();
        for (k, (s, out)) in shapes.iter().enumerate() {
            let side = if *out { "side out" } else { "side in" };
            lines += &format!("region r{k} {s} units box {side}\n");
        }
        let ids: Vec<String> = (0..shapes.len()).map(|k| format!("r{k}")).collect();
        let n = ids.len();
        lines += &format!("region u union {n} {} units box\n", ids.join(" "));
        lines += &format!("region i intersect {n} {} units box\n", ids.join(" "));
        let d = with_regions(&lines);
        let members: Vec<&Region> = ids.iter().map(|id| region(&d, id)).collect();
        for (x, y, z) in points {
            let p = [x, y, z];
            prop_assert_eq!(region(&d, "u").inside(p), members.iter().any(|r| r.inside(p)));
            prop_assert_eq!(region(&d, "i").inside(p), members.iter().all(|r| r.inside(p)));
        }
    }
}
