//! `perinet render` of a LAMMPS run (`src/interop/lammps/frames.rs`): Test 1 with
//! van der Waals exported with `--bonds bpm --dump-bonds`, run by LAMMPS
//! for 120 steps (33 bonds break), read back as frames. Each frame's intact
//! bonds are LAMMPS's own count (thermo `c_nbsum` / 2) and its summed
//! strain energy is LAMMPS's `ebond` (to 1e-9), so the per-node colours
//! are LAMMPS's bond energies; then the CLI draws the frames, and refuses
//! what it cannot draw.

mod common;

use common::lmp;
use perinet::input::scene::Scene;
use perinet::interop::lammps::frames::{read_bond_dump, read_run, BpmData};
use perinet::interop::lammps::{export_bpm_with, BpmOptions};
use perinet::sim::Simulation;
use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn perinet() -> Command {
    Command::new(env!("CARGO_BIN_EXE_perinet"))
}

/// The exported deck of bpm_test1_vdw with the bond dump, run by LAMMPS in
/// a fresh directory.
fn lammps_run(lmp: &Path, name: &str) -> (PathBuf, Scene) {
    let scene_path = root().join("lammps_inputs/bpm_test1_vdw/scene.toml");
    let sc = Scene::from_file(&scene_path, &[]).unwrap();
    let sim = Simulation::from_scene(&sc).unwrap();
    let opt = BpmOptions {
        skip_unsupported: false,
        dump_bonds: true,
    };
    let ex = export_bpm_with(&sc, &sim, opt).unwrap();
    assert!(ex.deck.contains("dump bonds all local"));
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    ex.write(&dir).unwrap();
    let st = Command::new(lmp)
        .args(["-in", "in.lammps", "-log", "log.lammps", "-screen", "none"])
        .current_dir(&dir)
        .status()
        .unwrap();
    assert!(st.success(), "LAMMPS failed in {}", dir.display());
    (dir, sc)
}

#[test]
fn lammps_frames_carry_lammps_bond_counts_and_energies() {
    let Some(lmp) = lmp() else { return };
    let (dir, sc) = lammps_run(&lmp, "render_bpm_vdw");
    let frames = read_run(&dir, Some(&sc)).unwrap();
    let thermo = perinet::verify::validate::read_thermo(&dir.join("log.lammps")).unwrap();
    let data = BpmData::read(&dir.join("data.bpm")).unwrap();
    assert_eq!(frames.len(), 7, "dump every 20 steps, 0..120");
    let mut checked = 0;
    for f in &frames {
        let Some(row) = thermo.get(&f.step) else {
            continue;
        };
        let col = |n: &str| row.iter().find(|(k, _)| k == n).unwrap().1;
        assert_eq!(
            f.lines.len() as f64,
            col("c_nbsum") / 2.0,
            "step {}",
            f.step
        );
        // Σ_i W_i V_i in GPa·nm³ = aJ; LAMMPS's ebond is in zJ.
        let e: f64 = f
            .log_sed
            .iter()
            .zip(&data.volume)
            .map(|(l, v)| if *l <= -30.0 { 0.0 } else { 10f64.powf(*l) * v })
            .sum::<f64>()
            * 1e3;
        let eb = col("E_bond");
        if eb > 0.0 {
            assert!(
                (e - eb).abs() <= 1e-9 * eb,
                "step {}: {e} vs ebond {eb}",
                f.step
            );
        } else {
            assert_eq!(e, 0.0);
        }
        checked += 1;
    }
    assert!(checked >= 4, "only {checked} frames had a thermo row");
    let last = frames.last().unwrap();
    assert!(
        last.lines.len() < data.bonds.len(),
        "bonds broke by step 120"
    );
    assert!(last.damage.iter().any(|&d| d > 0.0));
    assert!(last.damage.iter().all(|&d| (0.0..=1.0).contains(&d)));
    assert_eq!(last.material, frames[0].material);

    // The CLI draws them (the scene from --scene) and names the files.
    let out = dir.join("png");
    let o = perinet()
        .arg("render")
        .arg(&dir)
        .arg("--scene")
        .arg(root().join("lammps_inputs/bpm_test1_vdw/scene.toml"))
        .arg("--out")
        .arg(&out)
        .args(["--frames", "0,6"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for k in [0, 6] {
        let p = out.join(format!("frame_{k:04}.png"));
        assert!(
            std::fs::metadata(&p).unwrap().len() > 10_000,
            "{}",
            p.display()
        );
    }
    // A frame the run does not have is refused naming the flag.
    let o = perinet()
        .arg("render")
        .arg(&dir)
        .args(["--frames", "7", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--frames"));
}

#[test]
fn a_lammps_run_without_the_bond_dump_or_with_a_bad_one_is_refused() {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("render_bpm_nodump");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let sc = Scene::from_file(&root().join("lammps_inputs/bpm_test1/scene.toml"), &[]).unwrap();
    let sim = Simulation::from_scene(&sc).unwrap();
    perinet::interop::lammps::export_bpm(&sc, &sim, false)
        .unwrap()
        .write(&dir)
        .unwrap();
    // A one-frame dump of the initial positions stands in for the run.
    let data = BpmData::read(&dir.join("data.bpm")).unwrap();
    let mut dump = format!(
        "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n{}\nITEM: BOX BOUNDS mm mm mm\n0 1\n0 1\n0 1\nITEM: ATOMS id x y z\n",
        data.pos0.len()
    );
    for (i, p) in data.pos0.iter().enumerate() {
        dump.push_str(&format!("{} {} {} {}\n", i + 1, p[0], p[1], p[2]));
    }
    std::fs::write(dir.join("dump.lammpstrj"), dump).unwrap();
    let render = |extra: &[&str]| {
        perinet()
            .arg("render")
            .arg(&dir)
            .args(extra)
            .output()
            .unwrap()
    };
    let o = render(&[]);
    assert_eq!(o.status.code(), Some(2));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains("bonds.local") && e.contains("--dump-bonds"),
        "{e}"
    );
    assert!(!dir.join("render").exists(), "nothing written");

    // A bond the data file does not have.
    let bad = "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ENTRIES\n1\nITEM: BOX BOUNDS mm mm mm\n0 1\n0 1\n0 1\nITEM: ENTRIES index c_bonds[1] c_bonds[2]\n1 1 8000\n";
    std::fs::write(dir.join("bonds.local"), bad).unwrap();
    let o = render(&[]);
    assert_eq!(o.status.code(), Some(2));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("bond 1–8000 is not in data.bpm"), "{e}");
    // An atom id out of range, named with its line.
    std::fs::write(dir.join("bonds.local"), bad.replace("1 1 8000", "1 1 9000")).unwrap();
    let e = read_bond_dump(&dir.join("bonds.local"), 8000)
        .unwrap_err()
        .to_string();
    assert!(e.contains("line 10") && e.contains("9000"), "{e}");
    // A frame shorter than its count, named with the count's line.
    std::fs::write(
        dir.join("bonds.local"),
        bad.replace("ENTRIES\n1\n", "ENTRIES\n5\n"),
    )
    .unwrap();
    let e = read_bond_dump(&dir.join("bonds.local"), 8000)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("bonds.local") && e.contains("line 4") && e.contains("NUMBER OF ENTRIES = 5"),
        "{e}"
    );

    // The initial frame with every bond intact: no damage, and a picture.
    let mut all = String::from("ITEM: TIMESTEP\n0\nITEM: NUMBER OF ENTRIES\n");
    all.push_str(&format!(
        "{}\nITEM: BOX BOUNDS mm mm mm\n0 1\n0 1\n0 1\nITEM: ENTRIES index a b\n",
        data.bonds.len()
    ));
    for (k, (i, j, _)) in data.bonds.iter().enumerate() {
        all.push_str(&format!("{} {} {}\n", k + 1, j + 1, i + 1));
    }
    std::fs::write(dir.join("bonds.local"), all).unwrap();
    let frames = read_run(&dir, None).unwrap();
    assert_eq!(frames[0].lines.len(), data.bonds.len());
    assert!(frames[0].damage.iter().all(|&d| d == 0.0));
    assert!(
        frames[0].log_sed.iter().all(|&l| l == -30.0),
        "no strain at r0"
    );
    let o = render(&["--no-plots"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(dir.join("render/frame_0000.png").is_file());

    // --scene on a perinet run directory is refused.
    let o = perinet()
        .arg("render")
        .arg(root().join("scenes"))
        .arg("--scene")
        .arg(root().join("scenes/test1_stretch.toml"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--scene"));
}

#[test]
fn dump_bonds_needs_the_bpm_style() {
    let o = perinet()
        .arg("export-lammps")
        .arg(root().join("scenes/test1_stretch.toml"))
        .args(["--out", "/nonexistent/never", "--dump-bonds"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--dump-bonds"));
}
