//! perinet against committed LAMMPS outputs (validation/reference/), so
//! that the comparison runs without LAMMPS installed. Each case's deck and
//! scene are in lammps_inputs/<case>/.
use perinet::input::scene::{
    BlockSpec, BondsSpec, InitialVelocitySpec, LammpsDataSpec, MaterialSpec, Scene,
};
use perinet::io::run;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

type Frames = BTreeMap<u64, Vec<BTreeMap<String, f64>>>;

/// Parses a LAMMPS `dump custom` text file: step → atoms sorted by id →
/// column → value.
fn read_dump(path: &Path) -> Frames {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut out = Frames::new();
    for frame in text.split("ITEM: TIMESTEP\n").skip(1) {
        let lines: Vec<&str> = frame.lines().collect();
        let step: u64 = lines[0].trim().parse().expect("step");
        let n: usize = lines[2].trim().parse().expect("atom count");
        let cols: Vec<String> = lines[7]
            .split_whitespace()
            .skip(2)
            .map(String::from)
            .collect();
        let mut atoms: Vec<BTreeMap<String, f64>> = lines[8..8 + n]
            .iter()
            .map(|l| {
                cols.iter()
                    .cloned()
                    .zip(
                        l.split_whitespace()
                            .map(|v| v.parse::<f64>().expect("number")),
                    )
                    .collect()
            })
            .collect();
        atoms.sort_by(|a, b| a["id"].total_cmp(&b["id"]));
        out.insert(step, atoms);
    }
    out
}

/// Runs `scene` with perinet into a fresh temporary directory (unique per
/// call, as tests run in parallel); returns it and the run's summary.
fn run_in_temp(scene: &Scene) -> (PathBuf, run::Summary) {
    static N: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let k = N.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let out = std::env::temp_dir().join(format!(
        "perinet_ref_{}_{}_{k}",
        scene.name,
        std::process::id()
    ));
    let opts = run::RunOptions {
        out: out.clone(),
        ..Default::default()
    };
    let summary = run::run_scene(scene, &opts).expect("runs");
    (out, summary)
}

/// Exports `scene` and checks the committed `dir/in.lammps` is what
/// `export-lammps` writes today; returns the simulation and the export.
fn export_is_current(
    dir: &Path,
    scene: &Scene,
) -> (perinet::sim::Simulation, perinet::interop::lammps::Export) {
    let sim = perinet::sim::Simulation::from_scene(scene).expect("builds");
    let ex = perinet::interop::lammps::export(scene, &sim, false).expect("expressible");
    assert_eq!(
        ex.deck,
        std::fs::read_to_string(dir.join("in.lammps")).unwrap(),
        "in.lammps is stale: re-export"
    );
    (sim, ex)
}

fn case_dir(case: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("lammps_inputs")
        .join(case)
}

#[test]
fn two_nodes_break_in_the_same_step_as_lammps() {
    let scene =
        Scene::from_file(&case_dir("two_nodes_break").join("scene.toml"), &[]).expect("scene");
    let (out, _) = run_in_temp(&scene);
    let ours = read_dump(&out.join("dump.lammpstrj"));
    let theirs = read_dump(
        &Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("validation/reference/two_nodes_break/dump.lammpstrj"),
    );
    let mut compared = 0;
    let mut worst: f64 = 0.0;
    for (step, atoms) in &theirs {
        if *step == 0 {
            continue; // perinet writes no frame at step 0 for this scene
        }
        let mine = ours
            .get(step)
            .unwrap_or_else(|| panic!("perinet has no frame at step {step}"));
        for (a, b) in atoms.iter().zip(mine) {
            for (lc, pc) in [("x", "x"), ("vx", "vx"), ("fx", "fx")] {
                let (l, p) = (a[lc], b[pc]);
                let rel = (l - p).abs() / l.abs().max(1e-300);
                worst = worst.max(if l == 0.0 { p.abs() } else { rel });
            }
            assert_eq!(a["c_d"], b["c_damage"], "damage differs at step {step}");
        }
        compared += 1;
    }
    assert_eq!(compared, 40, "all 40 steps compared");
    // The same arithmetic as LAMMPS up to the stretch dr·(1/r0) vs dr/r0
    // (one rounding): positions, velocities and forces agree to 1e-12.
    assert!(worst <= 1e-12, "largest relative difference {worst:e}");
    // The bond breaks at step 31 (s = 0.30017 > 0.3), still acts in that
    // step, and is gone from step 32 on.
    assert!(theirs[&31][1]["fx"] != 0.0 && theirs[&32][1]["fx"] == 0.0);
    assert!(ours[&31][1]["fx"] != 0.0 && ours[&32][1]["fx"] == 0.0);
    let _ = std::fs::remove_dir_all(&out);
}

/// A LAMMPS `Atoms # peri` data file read through `[[lammps_data]]` gives
/// the same model as the equivalent `[[blocks]]` lattice: same nodes,
/// volumes, densities and bonds, and the same forces after a step. The
/// file is LAMMPS units nano: 1.2e-3 ag/nm³ is the block's 1200 kg/m³.
#[test]
fn lammps_data_file_reads_like_the_equivalent_block() {
    let dir = std::env::temp_dir().join(format!("perinet_data_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut data = String::from("LAMMPS data file (perinet test)\n\n64 atoms\n1 atom types\n\n-1 5 xlo xhi\n-1 5 ylo yhi\n-1 5 zlo zhi\n\nAtoms # peri\n\n");
    let mut id = 1;
    for k in 0..4 {
        for j in 0..4 {
            for i in 0..4 {
                data.push_str(&format!("{id} 1 1.0 1.2e-3 {i} {j} {k}\n"));
                id += 1;
            }
        }
    }
    std::fs::write(dir.join("block.data"), data).unwrap();
    let scene = |name: &str| {
        Scene::builder(name)
            .material(MaterialSpec::new("m", 1.5, 1200.0))
            .bonds(BondsSpec {
                horizon_factor: 2.0,
                ..BondsSpec::default()
            })
            .initial_velocity(InitialVelocitySpec::ramp(
                0,
                0.0,
                3.0,
                [1.0, 0.0, 0.0],
                [0.0; 3],
            ))
    };
    let a = scene("d")
        .lammps_data(LammpsDataSpec::new("b", "block.data", &["m"], 1.0))
        .base_dir(&dir)
        .build()
        .expect("data scene");
    let b = scene("b")
        .block(BlockSpec::new("b", "m", [0.0; 3], [4, 4, 4], 1.0))
        .build()
        .expect("block scene");
    let mut sa = perinet::sim::Simulation::from_scene(&a).expect("builds");
    let mut sb = perinet::sim::Simulation::from_scene(&b).expect("builds");
    assert_eq!(sa.model().nodes.position, sb.model().nodes.position);
    assert_eq!(sa.model().nodes.volume, sb.model().nodes.volume);
    assert_eq!(sa.model().nodes.density, sb.model().nodes.density);
    assert_eq!(sb.model().nodes.density[0], 1.2e-6);
    assert_eq!(sa.model().bond_count(), sb.model().bond_count());
    assert!(sa.model().bond_count() > 0);
    for _ in 0..10 {
        sa.step(false).unwrap();
        sb.step(false).unwrap();
    }
    assert_eq!(sa.state().pos, sb.state().pos);
    // A bad data file names the line and the field.
    std::fs::write(
        dir.join("block.data"),
        "x\n\n1 atoms\n\nAtoms # peri\n\n1 1 -1.0 1.2e-3 0 0 0\n",
    )
    .unwrap();
    let e = perinet::sim::Simulation::from_scene(&a)
        .err()
        .expect("a negative volume is an error")
        .to_string();
    assert!(e.contains("line 7") && e.contains("volume"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Largest difference over nodes divided by the largest norm over nodes of
/// the field's vector (x,y,z / vx,vy,vz / fx,fy,fz) in the first dump: the
/// max-norm relative difference `perinet compare` reports.
fn max_norm_rel(l: &[BTreeMap<String, f64>], p: &[BTreeMap<String, f64>], k: &str) -> f64 {
    let vec: [&str; 3] = match k.chars().next() {
        Some('v') => ["vx", "vy", "vz"],
        Some('f') => ["fx", "fy", "fz"],
        _ => ["x", "y", "z"],
    };
    let scale = l
        .iter()
        .map(|a| vec.iter().map(|c| a[*c] * a[*c]).sum::<f64>().sqrt())
        .fold(0.0, f64::max);
    let diff = l
        .iter()
        .zip(p)
        .map(|(a, b)| (a[k] - b[k]).abs())
        .fold(0.0, f64::max);
    if scale > 0.0 {
        diff / scale
    } else {
        diff
    }
}

#[test]
fn block_wave_matches_lammps_over_500_steps() {
    // An 8³ PMB block with partial volumes and LAMMPS's contact form, a
    // velocity pulse on its first two layers: positions, velocities and
    // force densities against LAMMPS every 100 steps to step 500.
    let scene = Scene::from_file(&case_dir("block_wave").join("scene.toml"), &[]).expect("scene");
    let (out, _) = run_in_temp(&scene);
    let ours = read_dump(&out.join("dump.lammpstrj"));
    let theirs = read_dump(
        &Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("validation/reference/block_wave/dump.lammpstrj"),
    );
    let mut worst: f64 = 0.0;
    for step in [100u64, 200, 300, 400, 500] {
        let (l, p) = (&theirs[&step], &ours[&step]);
        assert_eq!(l.len(), 512);
        assert_eq!(p.len(), 512);
        for k in ["x", "y", "z", "vx", "vy", "vz", "fx", "fy", "fz"] {
            let d = max_norm_rel(l, p, k);
            worst = worst.max(d);
            assert!(d <= 1e-9, "step {step} field {k}: {d:e}");
        }
    }
    // Measured 3.4e-12 (velocities; positions 3e-15): the two codes differ
    // only in summation order and in s = dr·(1/r0) against dr/r0.
    println!("block_wave: largest max-norm relative difference {worst:e}");
    let _ = std::fs::remove_dir_all(&out);
}

/// The library's dump reader and comparison (what `perinet compare` runs)
/// agree with this file's independent parser, and the CLI exits 1 beyond
/// its tolerance and names the line of a malformed dump.
#[test]
fn compare_command_reports_the_block_wave_differences() {
    let scene = Scene::from_file(&case_dir("block_wave").join("scene.toml"), &[]).expect("scene");
    let (out, _) = run_in_temp(&scene);
    let reference = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("validation/reference/block_wave/dump.lammpstrj");
    let lib = perinet::interop::lammps::compare(
        &perinet::interop::lammps::read_dump(&reference).unwrap(),
        &perinet::interop::lammps::read_dump(&out.join("dump.lammpstrj")).unwrap(),
    );
    assert_eq!(lib.steps, vec![0, 100, 200, 300, 400, 500]);
    assert!(lib.errors.is_empty() && lib.damage_mismatch.is_empty());
    let (theirs, ours) = (
        read_dump(&reference),
        read_dump(&out.join("dump.lammpstrj")),
    );
    for f in &lib.fields {
        let own = max_norm_rel(&theirs[&f.step], &ours[&f.step], &f.field);
        assert_eq!(own, f.max_rel, "step {} field {}", f.step, f.field);
    }
    let exe = env!("CARGO_BIN_EXE_perinet");
    // Both dumps hold every step, 0 among them.
    let ok = std::process::Command::new(exe)
        .args(["compare"])
        .arg(&out)
        .arg(&reference)
        .output()
        .unwrap();
    let ok_out = String::from_utf8_lossy(&ok.stdout);
    assert!(ok.status.success(), "{ok_out}");
    assert!(
        ok_out.contains("6 steps compared") && !ok_out.contains("only in"),
        "{ok_out}"
    );
    let strict = std::process::Command::new(exe)
        .args(["compare", "--allow-partial", "--tolerance", "1e-15"])
        .arg(&out)
        .arg(&reference)
        .output()
        .unwrap();
    assert_eq!(strict.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&strict.stdout).contains("FAIL"));
    let bad = out.join("bad.dump");
    std::fs::write(&bad, "ITEM: TIMESTEP\n5\nITEM: NUMBER OF ATOMS\n1\nITEM: BOX BOUNDS ff ff ff\n0 1\n0 1\n0 1\nITEM: ATOMS id x\n1 zz\n").unwrap();
    let e = std::process::Command::new(exe)
        .arg("compare")
        .arg(&out)
        .arg(&bad)
        .output()
        .unwrap();
    assert_eq!(e.status.code(), Some(2));
    let msg = String::from_utf8_lossy(&e.stderr);
    assert!(
        msg.contains("line 10") && msg.contains("value `zz` is not a number"),
        "{msg}"
    );
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn fibers_with_van_der_waals_match_lammps_and_the_export_is_current() {
    // Four straight fibers, bonds within fibers only, Lennard-Jones between
    // them: perinet against LAMMPS running perinet's own export of the
    // scene; and the committed deck is what export-lammps writes today.
    let dir = case_dir("fibers_vdw");
    let scene = Scene::from_file(&dir.join("scene.toml"), &[]).expect("scene");
    let (_, ex) = export_is_current(&dir, &scene);
    assert_eq!(
        ex.data,
        std::fs::read_to_string(dir.join("data.peri")).unwrap(),
        "data.peri is stale: re-export"
    );
    assert!(ex.deck.contains("lj/cut") && ex.deck.contains("exclude molecule/intra"));
    let (out, _) = run_in_temp(&scene);
    let c = perinet::interop::lammps::compare(
        &perinet::interop::lammps::read_dump(
            &Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("validation/reference/fibers_vdw/dump.lammpstrj"),
        )
        .unwrap(),
        &without_setup_frame(
            perinet::interop::lammps::read_dump(&out.join("dump.lammpstrj")).unwrap(),
        ),
    );
    assert_eq!(c.steps, vec![100, 200, 300, 400, 500]);
    assert!(c.errors.is_empty() && c.damage_mismatch.is_empty());
    // Measured 5.4e-11.
    assert!(
        c.worst <= 1e-9,
        "largest max-norm relative difference {:e}",
        c.worst
    );
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn capped_van_der_waals_exports_as_a_table_that_matches_lammps() {
    // The default core cap (force zero below the minimum) has no LAMMPS
    // pair style: the export tabulates perinet's own lj() for
    // `pair_style table`. The cap lies on a grid point (the force's slope
    // jumps there), the last point is the limit from inside the cutoff,
    // and LAMMPS running the table agrees with perinet to the table's
    // interpolation error.
    let dir = case_dir("fibers_vdw_table");
    let scene = Scene::from_file(&dir.join("scene.toml"), &[]).expect("scene");
    let (sim, ex) = export_is_current(&dir, &scene);
    assert!(ex
        .deck
        .contains("pair_style hybrid/overlay peri/pmb table linear "));
    let table = ex.table.expect("a table");
    let v = scene.vdw.as_ref().unwrap();
    let term = perinet::physics::forces::VdwForce::new(v, sim.model());
    let (eps, sigma, rc) = term.pair_params(0, 20, sim.model());
    let r_cap = v.cap_factor * sigma;
    let (points, inner) = perinet::interop::lammps::export::table_grid(&[(r_cap, rc)]);
    let (inner, cut2) = (inner[0], rc * rc);
    assert!(ex.deck.contains(&format!("table linear {points}")));
    let delta = (cut2 - inner) / (points - 1) as f64;
    let k = (r_cap * r_cap - inner) / delta;
    assert!((k - k.round()).abs() < 1e-6, "cap at grid index {k}");
    assert!(
        inner > 0.0 && inner.sqrt() < 0.01,
        "inner cutoff {} nm",
        inner.sqrt()
    );
    let vol = sim.model().nodes.volume[0];
    // The table is units nano: energy and force densities in zJ/nm³ and
    // pN/nm³, perinet's aJ/nm³ and nN/nm³ times 1000.
    use perinet::base::units::{to_nano, Quantity};
    let energy = |x: f64| to_nano(Quantity::EnergyDensity, x);
    let force = |x: f64| to_nano(Quantity::ForceDensity, x);
    let rows: Vec<Vec<f64>> = table
        .lines()
        .filter(|l| l.split_whitespace().count() == 4)
        .map(|l| l.split_whitespace().map(|x| x.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), points);
    for row in rows.iter().step_by(997) {
        let (u, f) = perinet::physics::forces::vdw::lj(eps, sigma, rc, r_cap, v.shift, row[1]);
        assert!(
            (row[2] - energy(u / vol)).abs() <= 1e-12 * energy(eps / vol),
            "{row:?}"
        );
        assert!(
            (row[3] - force(f / vol)).abs() <= 1e-12 * energy(eps / vol),
            "{row:?}"
        );
    }
    let last = rows.last().unwrap();
    let (_, f_in) =
        perinet::physics::forces::vdw::lj(eps, sigma, rc, r_cap, v.shift, rc * (1.0 - 1e-12));
    assert!(f_in != 0.0 && (last[3] - force(f_in / vol)).abs() <= 1e-9 * force(f_in.abs() / vol));
    let (out, _) = run_in_temp(&scene);
    let c = perinet::interop::lammps::compare(
        &perinet::interop::lammps::read_dump(
            &Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("validation/reference/fibers_vdw_table/dump.lammpstrj"),
        )
        .unwrap(),
        &without_setup_frame(
            perinet::interop::lammps::read_dump(&out.join("dump.lammpstrj")).unwrap(),
        ),
    );
    assert_eq!(c.steps, vec![100, 200, 300, 400, 500]);
    assert!(c.errors.is_empty() && c.damage_mismatch.is_empty());
    // Measured 2.0e-8: linear interpolation in r² over 119,696 points.
    assert!(
        c.worst <= 1e-6,
        "largest max-norm relative difference {:e}",
        c.worst
    );
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn export_refuses_what_lammps_cannot_express() {
    // The shipped Test 1 scene: crossover bonds, the fiber contact form and
    // the perinet breaking rule; each is named, and --force turns them into
    // warnings.
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/test1_stretch.toml");
    let scene = Scene::from_file(&p, &[]).expect("scene");
    let sim = perinet::sim::Simulation::from_scene(&scene).expect("builds");
    let e = perinet::interop::lammps::export(&scene, &sim, false)
        .unwrap_err()
        .to_string();
    for what in ["break_rule", "crossover", "contact form \"fiber\""] {
        assert!(e.contains(what), "{what} missing from: {e}");
    }
    let forced = perinet::interop::lammps::export(&scene, &sim, true).expect("forced");
    assert!(forced.warnings.len() >= 3 && forced.deck.contains("read_data data.peri"));
    // Grip velocities are in box units: LAMMPS's default (lattice units)
    // would scale them by the 1e-12 lattice constant the export uses to
    // switch off partial volumes, and the grips would stand still.
    let grips: Vec<&str> = forced
        .deck
        .lines()
        .filter(|l| l.starts_with("velocity bc"))
        .collect();
    assert_eq!(grips.len(), 2);
    assert!(grips.iter().all(|l| l.ends_with("units box")), "{grips:?}");
}

#[test]
fn bar_fracture_breaks_the_same_bonds_as_lammps() {
    // A 20×3×3 bar pulled at 20 nm/ns from both ends with s0 = 0.02, the
    // LAMMPS break rule: every 50 steps the damage of every node is the
    // same as LAMMPS's (so the same bonds broke by then: damage sums the
    // volumes of broken partners), and positions and velocities agree.
    let dir = case_dir("bar_fracture");
    let scene = Scene::from_file(&dir.join("scene.toml"), &[]).expect("scene");
    export_is_current(&dir, &scene);
    let (out, summary) = run_in_temp(&scene);
    assert!(
        summary.broken_bonds > 100,
        "the bar fractures: {} bonds broken",
        summary.broken_bonds
    );
    let reference = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("validation/reference/bar_fracture/dump.lammpstrj");
    let (theirs, ours) = (
        read_dump(&reference),
        read_dump(&out.join("dump.lammpstrj")),
    );
    let mut compared = 0;
    let mut damaged_frames = 0;
    for (step, l) in &theirs {
        let Some(p) = ours.get(step) else { continue };
        for (a, b) in l.iter().zip(p) {
            assert_eq!(a["c_dmg"], b["c_damage"], "step {step} node {}", a["id"]);
        }
        damaged_frames += l.iter().any(|a| a["c_dmg"] > 0.0) as usize;
        for k in ["x", "y", "z", "vx", "vy", "vz"] {
            let d = max_norm_rel(l, p, k);
            assert!(d <= 1e-9, "step {step} field {k}: {d:e}");
        }
        compared += 1;
    }
    assert_eq!(compared, 13);
    assert!(damaged_frames >= 3, "fracture is seen in several frames");
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn impact_of_two_blocks_matches_lammps() {
    // Two blocks fired at each other: they interact only through LAMMPS's
    // contact force between bodies (d = 1.35 lc), collide around step 200
    // and bounce; the committed deck is the exporter's.
    let dir = case_dir("impact");
    let scene = Scene::from_file(&dir.join("scene.toml"), &[]).expect("scene");
    export_is_current(&dir, &scene);
    let (out, _) = run_in_temp(&scene);
    let c = perinet::interop::lammps::compare(
        &perinet::interop::lammps::read_dump(
            &Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("validation/reference/impact/dump.lammpstrj"),
        )
        .unwrap(),
        &perinet::interop::lammps::read_dump(&out.join("dump.lammpstrj")).unwrap(),
    );
    assert_eq!(c.steps.len(), 9);
    assert!(c.errors.is_empty() && c.damage_mismatch.is_empty());
    // Measured 8.8e-13.
    assert!(
        c.worst <= 1e-9,
        "largest max-norm relative difference {:e}",
        c.worst
    );
    // The contact acted: some row of energy.csv has contact energy.
    let csv = std::fs::read_to_string(out.join("energy.csv")).unwrap();
    let contact: Vec<f64> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(4).unwrap().parse().unwrap())
        .collect();
    assert!(contact.iter().any(|&e| e > 0.0), "the blocks touched");
    let _ = std::fs::remove_dir_all(&out);
}

/// Thermo rows (step, pe, ke) of a LAMMPS log, from the last run (read by
/// the same parser as `perinet validate`).
fn thermo(path: &Path) -> BTreeMap<u64, (f64, f64)> {
    perinet::verify::validate::read_thermo(path)
        .unwrap()
        .into_iter()
        .map(|(step, cols)| {
            let col = |n: &str| cols.iter().find(|c| c.0 == n).map(|c| c.1).unwrap();
            (step, (col("PotEng"), col("KinEng")))
        })
        .collect()
}

#[test]
fn chain_energies_match_lammps_at_every_step() {
    // A straight 10-node fiber set vibrating: LAMMPS's pe and ke are sums
    // of energy densities (pe = Σ_i Σ_j ¼ c V_j s² r0, ke = Σ_i ½ ρ_i v_i²:
    // rmass holds the density) in zJ/nm³ (units nano), perinet's are
    // energies (× V_i) in aJ. With one node volume V = π/4 nm³:
    // strain = pe·V/1000 and kinetic = ke·V/1000, at all 500 steps.
    let dir = case_dir("chain_energy");
    let scene = Scene::from_file(&dir.join("scene.toml"), &[]).expect("scene");
    let (sim, _) = export_is_current(&dir, &scene);
    let v = sim.model().nodes.volume[0];
    assert!(sim.model().nodes.volume.iter().all(|&x| x == v));
    let (out, _) = run_in_temp(&scene);
    let lmp = thermo(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("validation/reference/chain_energy/log.lammps"),
    );
    assert_eq!(lmp.len(), 501);
    let csv = std::fs::read_to_string(out.join("energy.csv")).unwrap();
    let mut worst: f64 = 0.0;
    let mut scale: f64 = 0.0;
    let mut n = 0;
    for l in csv.lines().skip(1) {
        let f: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
        let (step, kinetic, strain) = (f[0] as u64, f[2], f[3]);
        let (pe, ke) = lmp[&step];
        let aj = |x: f64| {
            perinet::base::units::from_nano(perinet::base::units::Quantity::EnergyDensity, x)
        };
        let (pe, ke) = (aj(pe), aj(ke));
        scale = scale.max(kinetic + strain);
        worst = worst
            .max((pe * v - strain).abs())
            .max((ke * v - kinetic).abs());
        n += 1;
    }
    assert_eq!(n, 501);
    // Measured 3.3e-13 of the largest total energy.
    assert!(
        worst <= 1e-9 * scale,
        "largest energy difference {:e} of {scale:e}",
        worst
    );
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn every_committed_case_passes_validation() {
    // `perinet validate` without live LAMMPS: every case of lammps_inputs/
    // with a committed reference (fibers_novdw included) within tolerance,
    // and the report files written.
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let out = std::env::temp_dir().join(format!("perinet_validate_{}", std::process::id()));
    let r = perinet::verify::validate::validate(root, &out, None).expect("validates");
    let names: Vec<&str> = r.cases.iter().map(|c| c.name.as_str()).collect();
    for case in [
        "two_nodes_break",
        "block_wave",
        "bar_fracture",
        "impact",
        "chain_energy",
        "fibers_vdw",
        "fibers_novdw",
        "fibers_vdw_table",
        "bar_fracture: damage per step",
        "import_alpha",
        "import_alpha: damage per step",
        "import_indent_sphere",
        "import_cylinder_types",
        "import_cylinder_types: damage per step",
        "fibers_vdw: perinet energy ledger",
        "import_indent_sphere: perinet energy ledger",
    ] {
        assert!(names.contains(&case), "{case} missing from {names:?}");
    }
    for c in &r.cases {
        assert!(
            c.passed,
            "{}: {} = {:e} > {:e}",
            c.name, c.metric, c.value, c.tolerance
        );
    }
    assert!(
        r.lammps_version.starts_with("LAMMPS ("),
        "{}",
        r.lammps_version
    );
    for f in ["report.json", "REPORT.md", "plot_block_wave.png"] {
        assert!(out.join(f).exists(), "{f}");
    }
    let _ = std::fs::remove_dir_all(&out);
}

/// perinet's dump without its frame of step 0. The exporter's van der
/// Waals decks form their bonds in a `run 0` under `neigh_modify exclude
/// molecule/inter all`: LAMMPS writes its step-0 frame there, with the
/// pair forces between fibers left out, and the run's own state at step 0
/// (which perinet's frame holds) is never dumped by LAMMPS.
fn without_setup_frame(
    mut d: std::collections::BTreeMap<u64, perinet::formats::dump::DumpFrame>,
) -> std::collections::BTreeMap<u64, perinet::formats::dump::DumpFrame> {
    assert!(d.remove(&0).is_some(), "perinet dumps step 0");
    d
}
