//! The bpm export (`perinet export-lammps --bonds bpm`): its bond types, k
//! and ecrit on hand-derived two- and three-node cases and on the paper's
//! membrane (crossovers with the short-crossover rule), and the deck's
//! fixed parts. The node-by-node runs against LAMMPS are the `bpm_*` cases
//! of `perinet validate`.

mod common;

use perinet::input::scene::{BreakRule, Scene};
use perinet::interop::lammps::bpm::{atom_types, bond_types, BondType};
use perinet::interop::lammps::export_bpm;
use perinet::model::BondKind;
use perinet::sim::Simulation;

/// A block of `n` nodes along x at 1 nm spacing (node volume 1 nm³),
/// c = 12E/(πδ⁴) = 1 nN/nm⁶ at δ = `horizon` (E = π δ⁴/12 GPa), density
/// 1 fg/nm³, s0 = 0.3, the bpm rule.
fn block(n: usize, horizon: f64, partial_volume: bool) -> Scene {
    let e = std::f64::consts::PI * horizon.powi(4) / 12.0;
    common::pulled_row("bpm_block", n, e, horizon, 10)
        .with(|s| {
            s.bonds.partial_volume = partial_volume;
            s.run.energy_every = 1;
            s.run.frames_ns = Vec::new();
            s.run.break_rule = BreakRule::Bpm;
        })
        .build()
        .expect("scene")
}

/// Test 1's membrane with 8 + 8 fibers, the bpm rule and the bonds'
/// fixed step, with `extra` overrides.
fn small_membrane(extra: &[&str]) -> Scene {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let base = [
        "run.break_rule=\"bpm\"",
        "run.adaptive_dt=false",
        "families.0.count=8",
        "families.1.count=8",
    ];
    let sets: Vec<String> = base.iter().chain(extra).map(|s| s.to_string()).collect();
    Scene::from_file(&root.join("scenes/test1_stretch.toml"), &sets).unwrap()
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// Two nodes 1 nm apart, δ = 1.5 with partial volumes (ν = 1 at r0 = δ −
/// lc/2): one bond, F = V_i c ν V_j s = 1 nN per unit strain, so k = 1 nN
/// (1000 pN in the coefficients) and ecrit = s0.
#[test]
fn two_nodes_one_bond_k_is_c_v_v() {
    let sc = block(2, 1.5, true);
    let sim = Simulation::from_scene(&sc).unwrap();
    let ex = export_bpm(&sc, &sim, false).unwrap();
    assert_eq!(ex.bonds, vec![(0, 1, 0)]);
    assert_eq!(ex.bond_types.len(), 1);
    let t = ex.bond_types[0];
    assert!(rel(t.k, 1.0) < 1e-15, "k = {}", t.k);
    assert_eq!(t.ecrit, 0.3);
    let line = format!("bond_coeff 1 {:e} 3e-1 0.0", 1000.0 * t.k);
    assert!(ex.coeffs.lines().any(|l| l == line), "{}", ex.coeffs);
    // rmass = ρV = 1 fg = 1000 ag, V = 1 nm³.
    assert!(
        ex.data.contains("\nVolumes\n\n1 1e3 1e0\n2 1e3 1e0\n"),
        "{}",
        ex.data
    );
    assert!(ex.data.contains("\nBonds\n\n1 1 1 2\n"));
    for line in [
        "atom_style bond",
        "newton on off",
        "special_bonds lj 0 1 1 coul 1 1 1",
        "bond_style bpm/spring normalize yes smooth no",
        "include bonds.lammps",
        "read_data data.bpm fix prop NULL Volumes",
        "pair_style zero 3e-1",
        "run 10",
    ] {
        assert!(
            ex.deck.lines().any(|l| l == line),
            "no `{line}` in\n{}",
            ex.deck
        );
    }
}

/// Three nodes at 1 nm, δ = 2.2 with partial volumes: bonds 1–2 and 2–3
/// (r0 = 1, ν = 1) share k = c V V = 1 nN; bond 1–3 (r0 = 2, within lc/2
/// of δ) has LAMMPS's ν = (δ + lc/2 − r0)/lc = 0.7, so k = 0.7 nN — two
/// types, each with ecrit = s0 (L = r0: the force is k (r − r0)/r0 for
/// any r0).
#[test]
fn three_nodes_partial_volume_gives_two_types() {
    let sc = block(3, 2.2, true);
    let sim = Simulation::from_scene(&sc).unwrap();
    let (types, bonds) = bond_types(sim.model());
    assert_eq!(bonds.len(), 3);
    assert_eq!(types.len(), 2, "{types:?}");
    let k_of = |i: u32, j: u32| types[bonds.iter().find(|b| b.0 == i && b.1 == j).unwrap().2];
    for (i, j, k) in [(0, 1, 1.0), (1, 2, 1.0), (0, 2, 0.7)] {
        let t: BondType = k_of(i, j);
        assert!(rel(t.k, k) < 1e-14, "bond {i}-{j}: k = {} (want {k})", t.k);
        assert_eq!(t.ecrit, 0.3);
    }
    // One class of node: one atom type.
    assert_eq!(atom_types(sim.model()).1.len(), 1);
}

/// A scene with the perinet rule is refused, naming the rule; --force
/// exports it with the reason as a warning.
#[test]
fn other_break_rules_are_listed() {
    let mut sc = block(2, 1.5, true);
    sc.run.break_rule = perinet::input::scene::BreakRule::Perinet;
    let sim = Simulation::from_scene(&sc).unwrap();
    let e = export_bpm(&sc, &sim, false).unwrap_err().to_string();
    assert!(e.contains("run.break_rule = \"perinet\""), "{e}");
    let ex = export_bpm(&sc, &sim, true).unwrap();
    assert_eq!(ex.warnings.len(), 1);
    // The peri/pmb export names the rule the scene has, bpm included.
    sc.run.break_rule = perinet::input::scene::BreakRule::Bpm;
    let sim = Simulation::from_scene(&sc).unwrap();
    let e = perinet::interop::lammps::export(&sc, &sim, false)
        .unwrap_err()
        .to_string();
    assert!(e.contains("run.break_rule = \"bpm\""), "{e}");
}

/// The paper's membrane (Test 1): every fiber bond has k = V_i c V_j and
/// ecrit = s0; every crossover (L = d > r0, the short-crossover rule) has
/// k (r − r0)/r0 = V_i coef (r − r0)/L and ecrit r0 = s0 L; the contact
/// is one harmonic/cut per atom-type pair with k = 7.5 c V V/δ.
#[test]
fn membrane_crossovers_follow_the_short_crossover_rule() {
    let sc = small_membrane(&[]);
    let sim = Simulation::from_scene(&sc).unwrap();
    let m = sim.model();
    let ex = export_bpm(&sc, &sim, false).unwrap();
    let (mut fiber, mut cross) = (0, 0);
    for &(i, j, t) in &ex.bonds {
        let (f, b) = m.bond_entry(i as usize, j as usize).unwrap();
        let fam = &m.bonds[f];
        let p = fam.params(b);
        let ty = ex.bond_types[t];
        let vi = m.nodes.volume[i as usize];
        match fam.kind {
            BondKind::Fiber => {
                fiber += 1;
                assert_eq!(ty.k, vi * p.coef);
                assert_eq!(ty.ecrit, p.s0);
            }
            BondKind::Crossover => {
                cross += 1;
                let l = 1.0 / p.inv_len;
                assert!(l > p.r0, "a crossover shorter than d: L = d");
                assert!(rel(ty.k / p.r0, vi * p.coef / l) < 1e-14);
                assert!(rel(ty.ecrit * p.r0, p.s0 * l) < 1e-14);
            }
            k => panic!("unexpected bond kind {k:?}"),
        }
    }
    assert!(
        fiber > 0 && cross > 0,
        "{fiber} fiber bonds, {cross} crossovers"
    );
    assert_eq!(ex.bonds.len(), m.bond_count());
    // Contact: 7.5 c V V/δ of the fibers (one body class per family).
    let c = m.body_micromodulus[0];
    let (v, d) = (m.nodes.volume[0], m.body_horizon[0]);
    let k = format!("{:e}", 1000.0 * (7.5 * c * v * v / d));
    assert!(
        ex.deck
            .lines()
            .any(|l| l == format!("pair_coeff 1 1 {k} 1e0")),
        "{}",
        ex.deck
    );
}

/// Every committed bpm deck (`lammps_inputs/bpm_*/in.lammps`) is what the
/// exporter writes from its scene today.
#[test]
fn committed_bpm_decks_are_current() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let names = perinet::verify::validate::bpm::case_names(root).unwrap();
    assert!(names.len() >= 4, "{names:?}");
    for name in names {
        let dir = root.join("lammps_inputs").join(&name);
        let sc = Scene::from_file(&dir.join("scene.toml"), &[]).unwrap();
        let sim = Simulation::from_scene(&sc).unwrap();
        let deck = export_bpm(&sc, &sim, false).unwrap().deck;
        let committed = std::fs::read_to_string(dir.join("in.lammps")).unwrap();
        assert!(
            deck == committed,
            "{name}: the committed deck is stale (bash validation/run.sh --update-references)"
        );
    }
}

/// Runs `sc` in perinet and its bpm deck in LAMMPS (after `edit` changes
/// the bond coefficients) under `dir`, and compares the dumps.
fn live(
    lmp: &std::path::Path,
    sc: &Scene,
    dir: &std::path::Path,
    edit: impl Fn(&str) -> String,
) -> perinet::verify::validate::bpm::BpmComparison {
    use perinet::verify::validate::bpm::{compare_dumps, run_lammps};
    let sim = Simulation::from_scene(sc).unwrap();
    let ex = export_bpm(sc, &sim, false).unwrap();
    run_lammps(lmp, &ex.deck, sc, &dir.join("lmp"), 1).unwrap();
    let coeffs = dir
        .join("lmp")
        .join(perinet::interop::lammps::bpm::BPM_COEFFS);
    let text = std::fs::read_to_string(&coeffs).unwrap();
    if edit(&text) != text {
        std::fs::write(&coeffs, edit(&text)).unwrap();
        let status = std::process::Command::new(std::fs::canonicalize(lmp).unwrap())
            .args(["-in", "in.lammps", "-log", "log.lammps", "-screen", "none"])
            .current_dir(dir.join("lmp"))
            .status()
            .unwrap();
        assert!(status.success());
    }
    let opts = perinet::io::run::RunOptions {
        out: dir.join("p"),
        force: true,
        ..Default::default()
    };
    perinet::io::run::run_scene(sc, &opts).unwrap();
    let theirs = perinet::interop::lammps::read_dump(&dir.join("lmp/dump.lammpstrj")).unwrap();
    let ours = perinet::interop::lammps::read_dump(&dir.join("p/dump.lammpstrj")).unwrap();
    compare_dumps(&theirs, &ours, ["LAMMPS", "perinet"])
}

/// Scales the first number after `bond_coeff T ` (k) or the second
/// (ecrit) of type `ty` by `f`.
fn scale_coeff(text: &str, ty: usize, which: usize, f: f64) -> String {
    let head = format!("bond_coeff {ty} ");
    text.lines()
        .map(|l| match l.strip_prefix(&head) {
            Some(rest) => {
                let mut v: Vec<String> = rest.split(' ').map(String::from).collect();
                v[which] = format!("{:e}", v[which].parse::<f64>().unwrap() * f);
                format!("{head}{}", v.join(" "))
            }
            None => l.to_string(),
        })
        .map(|l| l + "\n")
        .collect()
}

/// The comparison of the bpm cases can fail: on a small membrane (8 + 8
/// fibers, 60 steps) perinet and LAMMPS agree to 1e-9, but not once the
/// fibers' bond type has k off by 1e-6; two nodes that break at step ~30
/// agree on every node's intact bonds, but not once ecrit is off by 1e-2.
#[test]
fn a_perturbed_lammps_run_fails_the_comparison() {
    let Some(lmp) = common::lmp() else { return };
    let tmp = std::env::temp_dir().join(format!("perinet_bpm_live_{}", std::process::id()));
    let sc = small_membrane(&[
        "run.dt_ns=1.39e-3",
        "run.duration_ns=0.0834",
        "run.dump_every=10",
        "run.frames_ns=[]",
    ]);
    let same = live(&lmp, &sc, &tmp.join("a"), |t| t.to_string());
    assert!(same.passed(1e-9), "unperturbed: {same:?}");
    let off = live(&lmp, &sc, &tmp.join("b"), |t| {
        scale_coeff(t, 1, 0, 1.0 + 1e-6)
    });
    assert!(
        !off.passed(1e-9) && off.value() > 1e-9,
        "k off by 1e-6: {off:?}"
    );
    let mut two = block(2, 1.5, true);
    two.run.steps = Some(40);
    two.run.dump_every = 1;
    let same = live(&lmp, &two, &tmp.join("c"), |t| t.to_string());
    assert!(same.passed(1e-9), "two nodes: {same:?}");
    let late = live(&lmp, &two, &tmp.join("d"), |t| scale_coeff(t, 1, 1, 1.01));
    assert!(
        late.nbond_mismatch > 0 && !late.passed(1e-9),
        "ecrit off: {late:?}"
    );
    let _ = std::fs::remove_dir_all(&tmp);
}
