//! Dumps and exports in the deck's LAMMPS units, checked against LAMMPS
//! run live: a perinet run of a scene with `[lammps] units = "si"`
//! compares with LAMMPS's `units si` dump of the same case with no factor
//! anywhere (`perinet compare`, node by node), and one scene exported in
//! si and in nano gives one trajectory in LAMMPS to round-off.
//!
//! LAMMPS is `$PERINET_LMP`, else `.venv-lammps/bin/lmp`; without either
//! the tests say so and pass, except under CI (`CI=true`).

mod common;

use common::lmp;
use perinet::base::units::{LammpsUnits, Quantity};
use perinet::input::scene::Scene;
use perinet::interop::lammps::{compare_with, read_dump, CompareOptions, DumpFrame, Partial};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

/// A 5×5×5 simple-cubic PMB block at 1 nm spacing (block_wave's physics:
/// partial volumes, LAMMPS's contact form, unbreakable bonds) with a
/// 10 nm/ns pulse on its first two x layers; 30 steps of 4e-4 ns, a dump
/// frame every 10; the deck's units `units`.
fn scene(units: &str) -> Scene {
    let text = format!(
        r#"name = "si_block"
[lammps]
units = "{units}"
[[materials]]
name = "m"
youngs_modulus_gpa = 1.5
density_kg_per_m3 = 1200
critical_stretch = inf
[[blocks]]
name = "b"
material = "m"
origin_nm = [0, 0, 0]
counts = [5, 5, 5]
spacing_nm = 1.0
[bonds]
horizon_factor = 3.015
partial_volume = true
[contact]
form = "lammps"
[run]
steps = 30
dt_ns = 4.0e-4
energy_every = 10
dump_every = 10
frame_format = "none"
break_rule = "lammps"
dump_file = "dump.peri"
dump_columns = ["id", "type", "x", "y", "z", "vx", "vy", "vz", "fx", "fy", "fz", "c_1"]
damage_column = "c_1"
dump_units_header = true
[initial_velocity]
axis = 0
from_nm = 1.5
to_nm = 1.50000001
velocity_from = [10.0, 0, 0]
velocity_to = [0, 0, 0]
"#
    );
    Scene::from_toml_str(&text, "si_block.toml", &[]).expect("the scene")
}

/// The case of [`scene`] as a LAMMPS deck written by hand in `units si`:
/// every value is the scene's in SI (m, s, kg/m³; c = 12 E / (π δ⁴) in
/// N/m⁶, LAMMPS src/PERI/pair_peri_pmb.cpp's `c`), the dump in the
/// scene's columns with `time yes units yes`.
fn si_deck() -> String {
    let e = 1.5e9; // Pa
    let delta: f64 = 3.015e-9; // m
                               // c = 18 K / (π δ⁴) with K = E / (3 (1 − 2ν)), ν = 1/4 (bond-based
                               // PMB): 12 E / (π δ⁴), N/m⁶ (lammps_inputs/block_wave's deck, in nano).
    let c = 12.0 * e / (std::f64::consts::PI * delta.powi(4));
    format!(
        "units si
dimension 3
boundary f f f
atom_style peri
atom_modify map array
lattice sc 1.0e-9
region box block -1 6 -1 6 -1 6 units lattice
create_box 1 box
region blk block -0.5 4.5 -0.5 4.5 -0.5 4.5 units lattice
create_atoms 1 region blk
set group all volume 1.0e-27
set group all density 1200.0
pair_style peri/pmb
pair_coeff * * {c:.17e} {delta:e} 1.0e30 0.0
region pulse block -0.5 1.5 -0.5 4.5 -0.5 4.5 units lattice
group pulse region pulse
velocity pulse set 10.0 0.0 0.0 units box
neighbor 0.3e-9 bin
timestep 4.0e-13
fix 1 all nve
compute 1 all damage/atom
dump 1 all custom 10 dump.peri id type x y z vx vy vz fx fy fz c_1
dump_modify 1 format float %.17g sort id time yes units yes
thermo 10
run 30
"
    )
}

fn work(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("perinet_lmp_units_{tag}_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Runs `lmp -in in.lammps` in `dir`.
fn run_lammps(lmp: &Path, dir: &Path) {
    let status = Command::new(lmp)
        .args(["-in", "in.lammps", "-log", "log.lammps", "-screen", "none"])
        .current_dir(dir)
        .status()
        .unwrap_or_else(|e| panic!("cannot start {}: {e}", lmp.display()));
    assert!(
        status.success(),
        "LAMMPS failed: {}",
        dir.join("log.lammps").display()
    );
}

/// perinet's si run of the block against LAMMPS's si deck: `perinet
/// compare` passes at 1e-9 with no factor (positions in m, velocities in
/// m/s, force densities in N/m³, times in s), over steps 10, 20 and 30.
#[test]
fn an_si_run_compares_with_lammps_si_dump_with_no_factor() {
    let Some(lmp) = lmp() else { return };
    let d = work("si");
    let lammps = d.join("lammps");
    std::fs::create_dir_all(&lammps).unwrap();
    std::fs::write(lammps.join("in.lammps"), si_deck()).unwrap();
    run_lammps(&lmp, &lammps);
    let out = d.join("perinet");
    perinet::io::run::run_scene(
        &scene("si"),
        &perinet::io::run::RunOptions {
            out: out.clone(),
            ..Default::default()
        },
    )
    .expect("runs");
    let ours = std::fs::read_to_string(out.join("dump.peri")).unwrap();
    assert!(
        ours.starts_with("ITEM: UNITS\nsi\nITEM: TIME\n"),
        "{}",
        &ours[..60]
    );
    let o = Command::new(env!("CARGO_BIN_EXE_perinet"))
        .arg("compare")
        .arg(&out)
        .arg(lammps.join("dump.peri"))
        .args(["--tolerance", "1e-9", "--allow-partial"])
        .output()
        .unwrap();
    let text =
        String::from_utf8_lossy(&o.stdout).into_owned() + &String::from_utf8_lossy(&o.stderr);
    println!("{text}");
    assert!(o.status.success(), "{text}");
    assert!(text.contains("damage: `c_1`"), "{text}");
    let compared: usize = text
        .lines()
        .find_map(|l| {
            l.split(" steps compared")
                .next()
                .filter(|_| l.contains("steps compared"))
        })
        .and_then(|n| n.trim().parse().ok())
        .unwrap_or(0);
    assert!(compared >= 3, "{text}");
    // The same run read as nano is refused by its units, naming both.
    let nano = lammps.join("nano.peri");
    let t = std::fs::read_to_string(lammps.join("dump.peri")).unwrap();
    std::fs::write(
        &nano,
        t.replacen("ITEM: UNITS\nsi\n", "ITEM: UNITS\nnano\n", 1),
    )
    .unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_perinet"))
        .arg("compare")
        .arg(&out)
        .arg(&nano)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(1), "{text}");
    assert!(
        text.contains("units nano") && text.contains("units si"),
        "{text}"
    );
    let _ = std::fs::remove_dir_all(&d);
}

/// Every frame of a LAMMPS dump with x, v and f in perinet's units.
fn in_perinet_units(frames: BTreeMap<u64, DumpFrame>, u: LammpsUnits) -> BTreeMap<u64, DumpFrame> {
    let q = |c: &str| match c {
        "x" | "y" | "z" => Some(Quantity::Length),
        "vx" | "vy" | "vz" => Some(Quantity::Velocity),
        "fx" | "fy" | "fz" => Some(Quantity::ForceDensity),
        _ => None,
    };
    frames
        .into_iter()
        .map(|(s, mut f)| {
            let qs: Vec<Option<Quantity>> = f.columns.iter().map(|c| q(c)).collect();
            for r in &mut f.rows {
                for (v, q) in r.iter_mut().zip(&qs) {
                    if let Some(q) = q {
                        *v = u.from_deck(*q, *v);
                    }
                }
            }
            f.time = f.time.map(|t| u.from_deck(Quantity::Time, t));
            f.units = None;
            (s, f)
        })
        .collect()
}

/// One scene exported in nano and in si: LAMMPS runs both, and the two
/// dumps, each converted back to perinet's units, agree to round-off at
/// every frame.
#[test]
fn si_and_nano_exports_give_one_trajectory() {
    let Some(lmp) = lmp() else { return };
    let d = work("export");
    let mut dumps = Vec::new();
    for u in [LammpsUnits::Nano, LammpsUnits::Si] {
        let scene = scene(u.name());
        let sim = perinet::sim::Simulation::from_scene(&scene).expect("builds");
        let ex = perinet::interop::lammps::export(&scene, &sim, false).expect("expressible");
        assert!(ex.deck.contains(&format!("\nunits {u}\n")), "{}", ex.deck);
        let dir = d.join(u.name());
        std::fs::create_dir_all(&dir).unwrap();
        ex.write(&dir).unwrap();
        run_lammps(&lmp, &dir);
        dumps.push(in_perinet_units(
            read_dump(&dir.join("dump.lammpstrj")).unwrap(),
            u,
        ));
    }
    let opts = CompareOptions {
        partial: Partial::Refuse,
        ..CompareOptions::default()
    };
    let c = compare_with(&dumps[0], &dumps[1], &opts, ["nano export", "si export"]);
    println!("steps {:?}, worst {:e}", c.steps, c.worst);
    assert!(c.errors.is_empty(), "{:?}", c.errors);
    assert!(c.steps.len() >= 3, "{:?}", c.steps);
    assert!(c.damage_mismatch.is_empty(), "{:?}", c.damage_mismatch);
    assert!(
        c.worst <= 1e-12,
        "worst max-norm relative difference {:e}",
        c.worst
    );
    let _ = std::fs::remove_dir_all(&d);
}
