//! perinet's quasi-static solver (`run.solver = "relaxation"`, adaptive
//! dynamic relaxation) against LAMMPS `minimize` on the exported deck:
//! lammps_inputs/minimize_bar, a 20 × 3 × 3 PMB bar (δ = 3.015, no
//! partial volumes, unbreakable) held at one end and pulled by 0.02 nm at
//! the other. perinet relaxes it in one load step; the deck the exporter writes for the
//! scene becomes a minimization (its `run` replaced by `run 0`, which
//! forms the bonds at the reference, `displace_atoms` of the pulled group
//! and `minimize`), run with `min_style cg` and `fire`. Every node's
//! displacement, the reaction of each boundary and the strain energy
//! agree (docs/physics.md, Quasi-static loading, states the figures).
//!
//! LAMMPS is `$PERINET_LMP`, else the pinned wheel that
//! `validation/lammps.sh` installs into `.venv-lammps/`. Without either
//! the LAMMPS half says so and passes, except under CI (`CI=true`), where
//! a missing LAMMPS fails it.

mod common;

use perinet::base::geometry::Vec3;
use perinet::input::scene::{relaxation_settings, Scene};
use perinet::sim::relax::Relaxer;
use perinet::sim::Simulation;
use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

const CASE: &str = "lammps_inputs/minimize_bar";

/// Agreement asked of every compared quantity, relative (displacements
/// to the largest prescribed one). Both solvers stop at an out-of-balance
/// force norm of [`TOL`] of the external force norm (perinet's
/// `run.tolerance`; LAMMPS's `ftol`, the same norm in its units, see
/// [`lammps_ftol`]). The error of such a state is that residual times
/// the amplification of the bar's stiffness, which
/// [`perinets_error_grows_with_its_tolerance`] measures (1.8–2.0) and
/// bounds by [`GAIN`]: each solver is within GAIN × TOL = 1e-9 of the
/// equilibrium, so the two within 2e-9.
const AGREE: f64 = 2.0 * GAIN * TOL;

/// The bound on the error per unit tolerance (measured 1.8–2.0).
const GAIN: f64 = 10.0;

/// perinet's relaxation tolerance in the scene (`run.tolerance`).
const TOL: f64 = 1e-10;

/// An equilibrium: every node's displacement (nm), the reaction of each
/// boundary (nN, the force it exerts on the bar), the strain energy (aJ)
/// and the solver's iterations.
#[derive(Debug)]
struct Equilibrium {
    disp: Vec<Vec3>,
    reactions: Vec<Vec3>,
    energy_aj: f64,
    iterations: u64,
}

fn scene(sets: &[&str]) -> Scene {
    let path = common::manifest(CASE).join("scene.toml");
    Scene::from_file(&path, &common::sets(sets)).expect("the scene")
}

/// perinet's relaxation of `scene` (one load step), its simulation (at
/// the equilibrium), the displacement of each constraint (nm) and the
/// wall time (s).
fn relax(scene: &Scene) -> (Equilibrium, Simulation, Vec<Vec3>, f64) {
    let settings = relaxation_settings(&scene.run).expect("settings");
    assert_eq!(settings.load_steps, 1);
    let mut sim = Simulation::from_scene(scene).expect("simulation");
    let t = Instant::now();
    let mut r = Relaxer::new(scene, &mut sim, settings).expect("relaxer");
    let row = r.load_step(&mut sim).expect("the load step converges");
    let secs = t.elapsed().as_secs_f64();
    assert_eq!(row.broken_bonds, 0);
    let x0 = &sim.model().nodes.position;
    let disp = sim.state().pos.iter().zip(x0).map(|(p, q)| p - q).collect();
    let eq = Equilibrium {
        disp,
        reactions: row.reactions.clone(),
        energy_aj: row.strain,
        iterations: row.iterations,
    };
    (eq, sim, row.displacements, secs)
}

/// The node volume, nm³: one for every node (LAMMPS's force and energy
/// are densities, so a single volume converts them).
fn volume(sim: &Simulation) -> f64 {
    let v = &sim.model().nodes.volume;
    assert!(v.iter().all(|x| *x == v[0]), "node volumes differ");
    v[0]
}

/// LAMMPS's `ftol` for perinet's stopping rule at the equilibrium of
/// `sim`: `TOL` times the external force norm sqrt(Σ |V_i f_i|²) over the
/// constrained nodes (docs/physics.md, Convergence), in LAMMPS's force
/// density (pN/nm³ = nN/nm³ × 1000 over V; LAMMPS's fnorm is the same sum
/// over every atom, the constrained ones zeroed by `fix setforce`).
fn lammps_ftol(sim: &Simulation) -> f64 {
    let f = common::bond_forces(sim.model(), &sim.state().pos);
    let v = volume(sim);
    let bcs = sim.bcs();
    let ext: f64 = (0..f.len())
        .filter(|&i| bcs.constrained[i] != 0)
        .map(|i| (f[i] * v).norm_squared())
        .sum::<f64>()
        .sqrt();
    TOL * ext * 1000.0 / v
}

/// The minimization deck from the exporter's `explicit` deck: its lines
/// without `thermo`, `dump` and `run`, then `run 0` (the bonds form at
/// the reference), `displace_atoms` of every boundary group `bcK` by
/// `moves[K]` (nm) and `minimize` with `min_style ${style}` and
/// `${ftol}`, and the positions written to `dump.min`.
fn minimize_deck(explicit: &str, moves: &[Vec3]) -> String {
    let drop = ["thermo", "dump", "run "];
    let mut d: String = explicit
        .lines()
        .filter(|l| !drop.iter().any(|p| l.starts_with(p)))
        .map(|l| format!("{l}\n"))
        .collect();
    d.push_str(
        "# quasi-static (tests/lammps_minimize.rs): the bonds at the reference, the\n\
         # boundaries displaced, then minimize (lmp -in in.minimize -var style cg|fire -var ftol F)\n\
         variable style index cg\nvariable ftol index 1e-9\nrun 0\n",
    );
    for (k, m) in moves.iter().enumerate() {
        assert!(d.contains(&format!("group bc{k} id ")), "no group bc{k}");
        if m.norm() > 0.0 {
            let _ = writeln!(
                d,
                "displace_atoms bc{k} move {:e} {:e} {:e} units box",
                m.x, m.y, m.z
            );
        }
    }
    let holds: String = (0..moves.len())
        .map(|k| format!(" f_hold{k}[1] f_hold{k}[2] f_hold{k}[3]"))
        .collect();
    let _ = writeln!(
        d,
        "thermo_style custom step pe fnorm c_dsum{holds}\nthermo_modify format float %.17g\n\
         thermo 1000\nmin_style ${{style}}\nminimize 0.0 ${{ftol}} 100000 1000000\n\
         write_dump all custom dump.min id x y z modify format float %.17g sort id"
    );
    d
}

/// Positions by atom id from `dump.min` (`id x y z`, sorted by id).
fn read_positions(path: &Path) -> Vec<Vec3> {
    let text = std::fs::read_to_string(path).expect("dump.min");
    let mut rows = text.lines().skip_while(|l| !l.starts_with("ITEM: ATOMS"));
    rows.next();
    rows.map(|l| {
        let v: Vec<f64> = l.split_whitespace().map(|w| w.parse().unwrap()).collect();
        Vec3::new(v[1], v[2], v[3])
    })
    .collect()
}

/// `Iterations, force evaluations = I E` and the loop time (s) of the
/// minimization in a LAMMPS log; panics unless it stopped on the force
/// tolerance.
fn min_stats(log: &str) -> (u64, u64, f64) {
    assert!(
        log.contains("Stopping criterion = force tolerance"),
        "LAMMPS did not stop on ftol:\n{log}"
    );
    let line = log
        .lines()
        .find(|l| l.trim_start().starts_with("Iterations, force evaluations"))
        .expect("minimization stats");
    let n: Vec<u64> = line
        .split('=')
        .nth(1)
        .unwrap()
        .split_whitespace()
        .map(|w| w.parse().unwrap())
        .collect();
    let time = log
        .lines()
        .rfind(|l| l.starts_with("Loop time of"))
        .and_then(|l| l.split_whitespace().nth(3)?.parse().ok())
        .expect("loop time");
    (n[0], n[1], time)
}

/// Runs `in.minimize` in `dir` with `style` and `ftol` (pN/nm³) and reads
/// its equilibrium: displacements from the data's positions `x0`, the
/// reactions −V Σ f of each `fix setforce` group (LAMMPS's forces before
/// zeroing, pN/nm³ → nN), the energy V pe/1000 (aJ). Also returns the
/// force evaluations and the loop time (s).
fn run_lammps(
    lmp: &Path,
    dir: &Path,
    style: &str,
    ftol: f64,
    (x0, v, groups): (&[Vec3], f64, usize),
) -> (Equilibrium, u64, f64) {
    let log = format!("log.{style}");
    let out = std::process::Command::new(lmp)
        .current_dir(dir)
        .args(["-in", "in.minimize", "-log", &log, "-screen", "none"])
        .args(["-var", "style", style, "-var", "ftol", &format!("{ftol:e}")])
        .output()
        .unwrap_or_else(|e| panic!("cannot start {}: {e}", lmp.display()));
    let text = std::fs::read_to_string(dir.join(&log)).unwrap_or_default();
    assert!(
        out.status.success(),
        "LAMMPS failed: {}\n{text}",
        String::from_utf8_lossy(&out.stderr)
    );
    let (iterations, evaluations, secs) = min_stats(&text);
    let thermo = perinet::verify::validate::read_thermo(&dir.join(&log)).unwrap();
    let (_, row) = thermo.last_key_value().expect("thermo rows");
    let col = |name: &str| row.iter().find(|c| c.0 == name).expect(name).1;
    assert_eq!(col("c_dsum"), 0.0, "LAMMPS broke bonds");
    let reactions = (0..groups)
        .map(|k| {
            let f = |a| col(&format!("f_hold{k}[{a}]"));
            -Vec3::new(f(1), f(2), f(3)) * v / 1000.0
        })
        .collect();
    let pos = read_positions(&dir.join("dump.min"));
    assert_eq!(pos.len(), x0.len(), "atoms in dump.min");
    let eq = Equilibrium {
        disp: pos.iter().zip(x0).map(|(p, q)| p - q).collect(),
        reactions,
        energy_aj: col("PotEng") * v / 1000.0,
        iterations,
    };
    (eq, evaluations, secs)
}

/// The largest relative differences of `a` from `b`: displacements over
/// the largest prescribed displacement `d`, each reaction over its norm
/// in `b`, the energy. NaN compares as a failure (∞).
fn differences(a: &Equilibrium, b: &Equilibrium, d: f64) -> [f64; 3] {
    assert_eq!(a.disp.len(), b.disp.len());
    let fail_nan = |x: f64| if x.is_nan() { f64::INFINITY } else { x };
    let disp = a
        .disp
        .iter()
        .zip(&b.disp)
        .map(|(p, q)| fail_nan((p - q).norm() / d))
        .fold(0.0, f64::max);
    let reaction = a
        .reactions
        .iter()
        .zip(&b.reactions)
        .map(|(p, q)| fail_nan((p - q).norm() / q.norm()))
        .fold(0.0, f64::max);
    let energy = fail_nan((a.energy_aj - b.energy_aj).abs() / b.energy_aj);
    [disp, reaction, energy]
}

/// Displacement, reaction and energy differences, for a message.
fn show(d: &[f64; 3]) -> String {
    format!(
        "displacement {:.3e}, reaction {:.3e}, energy {:.3e}",
        d[0], d[1], d[2]
    )
}

/// The deck and data the exporter writes for the scene, and the
/// minimization deck made from it, are the committed ones.
fn check_committed(files: &[(&str, &String)]) {
    let committed = common::manifest(CASE);
    for (name, text) in files {
        let path = committed.join(name);
        let old = std::fs::read_to_string(&path).unwrap_or_default();
        assert!(
            old == **text,
            "{} differs from what the test writes",
            path.display()
        );
    }
}

#[test]
fn the_relaxed_bar_is_lammps_minimize() {
    let sc = scene(&[]);
    let (ours, sim, moves, secs) = relax(&sc);
    let d = moves.iter().map(|m| m.norm()).fold(0.0, f64::max);
    assert!(d > 0.0, "nothing is displaced");
    // The export of the scene as `perinet export-lammps` writes it (from
    // the initial state: the boundaries' velocities in the data file).
    let fresh = Simulation::from_scene(&sc).expect("simulation");
    let ex = perinet::interop::lammps::export(&sc, &fresh, false).expect("expressible");
    let deck = minimize_deck(&ex.deck, &moves);
    let dir = common::tmp_dir("bar");
    let files = [
        ("in.lammps", &ex.deck),
        ("data.peri", &ex.data),
        ("in.minimize", &deck),
    ];
    for (name, text) in files {
        std::fs::write(dir.join(name), text).unwrap();
    }
    check_committed(&files);
    eprintln!(
        "perinet: {} iterations, {secs:.3} s, reaction {:?} nN, energy {:e} aJ",
        ours.iterations, ours.reactions[1], ours.energy_aj
    );
    let Some(lmp) = common::lmp() else { return };
    let ftol = lammps_ftol(&sim);
    eprintln!(
        "LAMMPS ftol {ftol:e} pN/nm³ (perinet's tolerance {TOL:e} of the external force norm)"
    );
    let x0 = sim.model().nodes.position.clone();
    let geo = (&x0[..], volume(&sim), moves.len());
    for style in ["cg", "fire"] {
        let (theirs, evals, secs) = run_lammps(&lmp, &dir, style, ftol, geo);
        let [du, dr, de] = differences(&theirs, &ours, d);
        eprintln!(
            "LAMMPS {style}: {} iterations, {evals} force evaluations, loop {secs:.3} s; \
             differences: displacement {du:.3e} of d, reaction {dr:.3e}, energy {de:.3e}",
            theirs.iterations
        );
        for (what, x) in [("displacement", du), ("reaction", dr), ("energy", de)] {
            assert!(x <= AGREE, "{style}: {what} differs by {x:e}");
        }
        // The negative control: the pull 1e-8 larger (5 × AGREE) differs
        // in every quantity by more than the agreement asked.
        if style == "cg" {
            let off: Vec<Vec3> = moves.iter().map(|m| m * (1.0 + 1e-8)).collect();
            let bad = dir.join("perturbed");
            std::fs::create_dir_all(&bad).unwrap();
            std::fs::write(bad.join("data.peri"), &ex.data).unwrap();
            std::fs::write(bad.join("in.minimize"), minimize_deck(&ex.deck, &off)).unwrap();
            let (wrong, _, _) = run_lammps(&lmp, &bad, style, ftol, geo);
            let diffs = differences(&wrong, &ours, d);
            eprintln!("perturbed pull (1 + 1e-8): differences {}", show(&diffs));
            assert!(diffs.iter().all(|x| *x > AGREE), "{diffs:?}");
        }
    }
}

/// The amplification of a residual into an error: perinet's relaxation
/// at tolerance 1e-6 and 1e-8 against its own at 1e-10 (the scene's),
/// the largest difference per unit tolerance below [`GAIN`]; and a loose
/// tolerance is a wrong answer at [`AGREE`] (a negative control of the
/// comparison).
#[test]
fn perinets_error_grows_with_its_tolerance() {
    let (tight, _, moves, _) = relax(&scene(&[]));
    let d = moves.iter().map(|m| m.norm()).fold(0.0, f64::max);
    for tol in [1e-6, 1e-8] {
        let (loose, ..) = relax(&scene(&[&format!("run.tolerance={tol:e}")]));
        let diffs = differences(&loose, &tight, d);
        let gain = diffs.iter().fold(0.0f64, |a, x| a.max(*x)) / tol;
        eprintln!(
            "tolerance {tol:e}: differences {} from 1e-10, {} iterations ({} at 1e-10), {gain:.2} per unit tolerance",
            show(&diffs),
            loose.iterations, tight.iterations
        );
        assert!(gain < GAIN, "error {gain} per unit tolerance");
        if tol == 1e-6 {
            assert!(diffs[0] > AGREE, "a loose relaxation passes: {diffs:?}");
        }
    }
}
