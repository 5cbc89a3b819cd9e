//! The energy ledger (src/sim.rs): H = kinetic + strain + contact + vdW −
//! external work + energy carried off by broken bonds − energy pair terms
//! switched on, conserved up to integration error, through bond breaks.
//!
//! - Two nodes flying apart: the bond's carried-off energy is exactly the
//!   kinetic energy the pair lost (a hand balance: nothing else holds
//!   energy after the break), under both break rules, and converges to the
//!   critical energy ½ c s0² L V² as Δt → 0.
//! - Two crossing fibers joined by a crossover bond, pulled apart through
//!   the break with contact and van der Waals on: the ledger stays flat
//!   through the break step, and the contact energy stays zero (before the
//!   separation history, contact switched on at the break with
//!   7.5 c V_i V_j (range − r)²/δ, which the test computes and compares).
//! - A run at 1.3 × the stable step with `force_dt`: the ledger reports the
//!   violation in `summary.json` (the check can fail), and `perinet
//!   validate`'s ledger result fails it.
//! - Two nodes flying together under the bpm rule with fiber contact: the
//!   contact that switches on the evaluation after the compressive break
//!   (no separation history under bpm) is booked as switched on.

mod common;

use perinet::input::scene::{
    BoundarySpec, BreakRule, ContactSpec, FamilySpec, InitialVelocitySpec, MaterialSpec,
    RegionSpec, RunSpec, Scene, SceneBuilder, VdwSpec,
};
use perinet::io::run::{run_scene, RunOptions};
use perinet::sim::{Energies, Simulation};

/// Two nodes 1 nm apart, c = 12E/(πδ⁴) with δ = 1.5 nm, flying apart at
/// ±1.5 nm/ns; the bond (s0 = 0.3) breaks after about 0.1 ns.
fn two() -> SceneBuilder {
    common::pulled_row("two", 2, 1.325359400733194, 1.5, 400)
        .with(|s| s.run.energy_every = 1)
        .initial_velocity(InitialVelocitySpec::ramp(
            0,
            0.0,
            1.0,
            [-1.5, 0.0, 0.0],
            [1.5, 0.0, 0.0],
        ))
}

fn run_rows(sim: &mut Simulation, steps: u64) -> Vec<Energies> {
    let mut rows = vec![sim.refresh_energies()];
    for _ in 0..steps {
        rows.push(sim.step(true).expect("stable").expect("energies"));
    }
    rows
}

#[test]
fn two_nodes_carry_off_exactly_the_kinetic_energy_they_lose() {
    for (kind, rule) in [
        (BreakRule::Perinet, "perinet"),
        (BreakRule::Lammps, "lammps"),
    ] {
        let mut errors = Vec::new();
        let mut misses = Vec::new();
        for dt in [0.02, 0.01, 0.005] {
            let sc = two()
                .with(|s| {
                    s.run.break_rule = kind;
                    s.run.dt_ns = Some(dt);
                })
                .build()
                .unwrap();
            let mut sim = Simulation::from_scene(&sc).unwrap();
            let steps = (2.0 / dt) as u64;
            let rows = run_rows(&mut sim, steps);
            let (first, last) = (&rows[0], rows.last().unwrap());
            assert_eq!(last.broken_bonds, 1, "{rule} dt {dt}: the bond broke");
            assert_eq!(last.strain, 0.0);
            // Hand balance: after the break only kinetic energy is left.
            let lost = first.kinetic - last.kinetic;
            let worst = rows.iter().map(|r| r.residual.abs()).fold(0.0, f64::max);
            println!(
                "{rule} dt {dt}: K lost {lost:.6e} aJ, carried {:.6e}, critical {:.6e}, largest |residual| {worst:.3e}",
                last.broken_energy, last.critical_energy
            );
            // The ledger's carried-off energy is the kinetic energy lost,
            // up to velocity Verlet's own error (which the largest residual
            // measures).
            let miss = (last.broken_energy - lost).abs();
            assert!(
                miss < 3e-3 * lost,
                "{rule} dt {dt}: carried {} vs K lost {lost}",
                last.broken_energy
            );
            misses.push(miss);
            // Critical energy ½ c s0² L V_i V_j, c = 12E/(πδ⁴) = 1, L = 1,
            // V = 1 (by hand): 0.045 aJ.
            assert!((last.critical_energy - 0.045).abs() < 1e-12);
            errors.push((last.broken_energy - last.critical_energy).abs());
        }
        // That error is of second order for the perinet rule (its half
        // kicks are booked exactly) and at least first for LAMMPS's.
        let order = if rule == "perinet" { 0.3 } else { 0.6 };
        assert!(
            misses[2] < order * misses[1] && misses[1] < order * misses[0],
            "{rule}: carried − K lost {misses:?} shrinks with dt"
        );
        // The discrete break converges to the exact one, first order.
        assert!(
            errors[2] < 0.7 * errors[1] && errors[1] < 0.7 * errors[0],
            "{rule}: carried − critical {errors:?} shrinks with dt"
        );
    }
}

/// An x fiber at z = 0 and a y fiber at z = 0.2 nm crossing at the origin
/// (one crossover bond of 0.2 nm, stretch measured against the 1 nm
/// crossover distance, so it breaks at 0.5 nm); the x fiber's end nodes
/// are held, the y fiber's are pulled up in z at 60 nm/ns.
fn cross() -> Scene {
    let union = |a: RegionSpec, b: RegionSpec| RegionSpec::Union { of: vec![a, b] };
    let fiber = |name: &str, direction: [f64; 3], min: [f64; 3], max: [f64; 3]| {
        FamilySpec::straight(name)
            .material("p")
            .nodes_per_fiber(11)
            .spacing_nm(2.0)
            .diameter_nm(1.0)
            .direction(direction)
            .seed_region(RegionSpec::box_nm(min, max))
    };
    Scene::builder("cross")
        .domain(RegionSpec::box_nm(
            [-20.0, -20.0, -10.0],
            [20.0, 20.0, 10.0],
        ))
        .material(MaterialSpec::new("p", 1.5, 1200.0))
        .family(fiber(
            "x",
            [1.0, 0.0, 0.0],
            [-10.0, 0.0, 0.0],
            [-9.999999, 0.000001, 0.000001],
        ))
        .family(fiber(
            "y",
            [0.0, 1.0, 0.0],
            [0.0, -10.0, 0.2],
            [0.000001, -9.999999, 0.200001],
        ))
        .contact(ContactSpec::default())
        .vdw(VdwSpec::default())
        .with_run(RunSpec {
            duration_ns: Some(0.4),
            energy_every: 1,
            ..RunSpec::default()
        })
        .boundary(BoundarySpec::fixed(
            "x_ends",
            union(
                RegionSpec::box_nm([-10.5, -0.5, -0.5], [-9.5, 0.5, 0.5]),
                RegionSpec::box_nm([9.5, -0.5, -0.5], [10.5, 0.5, 0.5]),
            ),
        ))
        .boundary(BoundarySpec::velocity(
            "y_ends",
            union(
                RegionSpec::box_nm([-0.5, -10.5, -0.3], [0.5, -9.5, 0.7]),
                RegionSpec::box_nm([-0.5, 9.5, -0.3], [0.5, 10.5, 0.7]),
            ),
            [0.0, 0.0, 60.0],
        ))
        .build()
        .unwrap()
}

#[test]
fn crossing_fibers_pulled_apart_keep_the_ledger_flat_through_the_break() {
    let a = crossing_break(0.7);
    let b = crossing_break(0.35);
    for (sf, c) in [(0.7, &a), (0.35, &b)] {
        println!(
            "safety {sf}: first break at t = {:.4} ns, ledger jump there {:.3e} aJ, largest |residual| {:.3e} aJ, peak kinetic {:.3e} aJ, crossover critical energy {:.3e} aJ, a fixed 1 nm range would inject {:.3e} aJ",
            c.t_break, c.jump, c.worst, c.k_max, c.crit, c.injected
        );
        assert!(c.injected > c.crit, "the old rule's injection is not small");
        assert!(
            c.jump < 1e-3 * c.crit,
            "ledger jump {} at the break vs {}",
            c.jump,
            c.crit
        );
        assert!(
            c.worst < 0.01 * c.k_max,
            "largest residual {} vs peak kinetic {}",
            c.worst,
            c.k_max
        );
        assert!(
            c.worst < 0.05 * c.injected,
            "largest residual {} vs the injection {}",
            c.worst,
            c.injected
        );
    }
    // Integration error: every halving of the step shrinks it, and three
    // halvings by more than a first-order scheme's 8× (velocity Verlet is
    // second order; the adaptive step's updates and the contact's switching
    // on make single halvings uneven: measured 2.3×, 1.5× and 5.3×, 18×
    // over the three).
    let worst: Vec<f64> = [a.worst, b.worst]
        .into_iter()
        .chain([0.175, 0.0875].map(|sf| crossing_break(sf).worst))
        .collect();
    for w in worst.windows(2) {
        assert!(
            w[1] < w[0],
            "residuals {worst:?} at safety 0.7, 0.35, 0.175, 0.0875"
        );
    }
    assert!(
        worst[3] < worst[0] / 8.0,
        "residuals {worst:?} at safety 0.7, 0.35, 0.175, 0.0875"
    );
}

struct Crossing {
    t_break: f64,
    jump: f64,
    worst: f64,
    k_max: f64,
    crit: f64,
    injected: f64,
}

fn crossing_break(safety: f64) -> Crossing {
    let sc = SceneBuilder::from(cross())
        .with(|s| s.run.safety_factor = safety)
        .build()
        .unwrap();
    let mut sim = Simulation::from_scene(&sc).unwrap();
    assert!(
        sim.adaptive(),
        "contact and vdW on, no dt_ns: the step follows the pairs"
    );
    let m = sim.model();
    let (i, j) = (0..m.len())
        .flat_map(|i| (0..m.len()).map(move |j| (i, j)))
        .find(|&(i, j)| m.nodes.body[i] != m.nodes.body[j] && m.bond_entry(i, j).is_some())
        .expect("one crossover bond");
    let mut rows = vec![sim.refresh_energies()];
    while sim.time() < 0.4 {
        rows.push(sim.step(true).unwrap().unwrap());
    }
    let m = sim.model();
    let k = rows
        .iter()
        .position(|r| !m.intact_bond(sim.bonds(), i, j) && r.broken_bonds > 0)
        .expect("a bond breaks");
    assert!(
        !m.intact_bond(sim.bonds(), i, j),
        "the crossover bond breaks"
    );
    let term = |r: &Energies, name: &str| r.terms.iter().find(|t| t.0 == name).unwrap().1;
    // Nothing switches on: the contact energy stays zero from the break on
    // (the pair only separates).
    let contact_after: f64 = rows[k..]
        .iter()
        .map(|r| term(r, "contact").abs())
        .fold(0.0, f64::max);
    assert_eq!(contact_after, 0.0, "no contact energy appears at the break");
    // The energy a fixed 1 nm contact range would inject at the break:
    // 7.5 c V_i V_j (1 − r)²/δ, r = r0 + s0 L = 0.2 + 0.3 × 1 nm.
    let c = m.body_micromodulus[m.nodes.body[i] as usize];
    let delta = m.body_horizon[m.nodes.body[i] as usize];
    let r_break: f64 = 0.5;
    let injected =
        7.5 * c * m.nodes.volume[i] * m.nodes.volume[j] * (1.0 - r_break).powi(2) / delta;
    // The crossover bond's critical energy ½ c_x s0² L V_i V_j (its own
    // micromodulus; the first break is the crossover's or a fiber bond's).
    let (f, b) = m.bond_entry(i, j).unwrap();
    let p = m.bonds[f].params(b);
    let crit = 0.5 * p.coef * p.s0 * p.s0 / p.inv_len * m.nodes.volume[i];
    Crossing {
        t_break: rows[k].time,
        jump: (rows[k].residual - rows[k - 1].residual).abs(),
        worst: rows.iter().map(|r| r.residual.abs()).fold(0.0, f64::max),
        k_max: rows.iter().map(|r| r.kinetic).fold(0.0, f64::max),
        crit,
        injected,
    }
}

/// The crossing fibers at the adaptive step, and at 3 and 10 × the
/// bonds' stable step forced: all three complete (nothing blows up), and
/// only the ledger tells the forced runs from the right one; so does
/// `perinet validate`'s ledger result (`validate::ledger_case`), which a
/// NaN ratio fails as well.
#[test]
fn the_ledger_reports_a_run_whose_step_is_too_large() {
    let dir = std::env::temp_dir().join(format!("perinet_ledger_{}", std::process::id()));
    let stable = Simulation::from_scene(&cross()).unwrap().stable_dt();
    let mut got = Vec::new();
    for factor in [None, Some(3.0), Some(10.0)] {
        let mut scene = cross();
        scene.run.duration_ns = Some(0.3);
        if let Some(f) = factor {
            scene.run.dt_ns = Some(f * stable);
            scene.run.force_dt = true;
        }
        let out = dir.join(format!("{factor:?}"));
        let s = run_scene(
            &SceneBuilder::from(scene).build().unwrap(),
            &RunOptions {
                out,
                ..Default::default()
            },
        )
        .unwrap_or_else(|e| panic!("{factor:?}: {e}"));
        println!(
            "dt {factor:?} × stable: residual ratio {:.3e}, energy_conserved {}, broken {}",
            s.residual_ratio, s.energy_conserved, s.broken_bonds
        );
        // `perinet validate`'s ledger result of the run.
        let v = perinet::verify::validate::ledger_case("cross", &s);
        assert_eq!(v.name, "cross: perinet energy ledger");
        assert_eq!(v.tolerance, perinet::io::run::LEDGER_WARN);
        assert_eq!(v.passed, factor.is_none(), "{factor:?}: {v:?}");
        assert_eq!(v.value, s.residual_ratio);
        // A ledger that came out NaN fails too.
        let mut nan = s.clone();
        nan.residual_ratio = f64::NAN;
        assert!(!perinet::verify::validate::ledger_case("cross", &nan).passed);
        got.push((s.residual_ratio, s.energy_conserved));
    }
    let _ = std::fs::remove_dir_all(&dir);
    assert!(
        got[0].1 && got[0].0 < perinet::io::run::LEDGER_WARN,
        "adaptive: {got:?}"
    );
    assert!(!got[1].1 && !got[2].1, "forced steps are flagged: {got:?}");
    assert!(
        got[2].0 > got[1].0,
        "and the larger the step, the larger the residual: {got:?}"
    );
}

/// A run at 10 × the stable step (forced) names, in `summary.json` and in
/// its warning, the step of the first `energy.csv` row whose |residual|
/// exceeded `LEDGER_WARN` × the largest kinetic energy so far; the
/// adaptive run has none.
#[test]
fn a_failed_ledger_names_the_first_step_over_the_bound() {
    let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("ledger_violation");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("cross.toml"), cross().to_toml().unwrap()).unwrap();
    let stable = Simulation::from_scene(&cross()).unwrap().stable_dt();
    let summary = |out: &str| -> serde_json::Value {
        let t = std::fs::read_to_string(dir.join(out).join("summary.json")).unwrap();
        serde_json::from_str(&t).unwrap()
    };
    let first_over = |out: &str| -> Option<u64> {
        let t = std::fs::read_to_string(dir.join(out).join("energy.csv")).unwrap();
        let mut lines = t.lines();
        let h: Vec<&str> = lines.next().unwrap().split(',').collect();
        let col = |n: &str| h.iter().position(|c| *c == n).unwrap();
        let (ks, kk, kr) = (col("step"), col("kinetic"), col("residual"));
        let mut max_k = 0.0f64;
        for l in lines {
            let f: Vec<&str> = l.split(',').collect();
            max_k = max_k.max(f[kk].parse().unwrap());
            let r: f64 = f[kr].parse().unwrap();
            if r.abs() > perinet::io::run::LEDGER_WARN * max_k {
                return Some(f[ks].parse().unwrap());
            }
        }
        None
    };
    let perinet = |args: &[&str]| {
        std::process::Command::new(env!("CARGO_BIN_EXE_perinet"))
            .current_dir(&dir)
            .args(args)
            .output()
            .unwrap()
    };
    let dt = format!("run.dt_ns={}", 10.0 * stable);
    let o = perinet(&[
        "run",
        "cross.toml",
        "--out",
        "forced",
        "--set",
        "run.duration_ns=0.3",
        "--set",
        &dt,
        "--set",
        "run.force_dt=true",
    ]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    let s = summary("forced");
    assert_eq!(s["energy_conserved"], false, "{s}");
    let step = s["energy_violation_step"].as_u64().expect("a step");
    assert_eq!(Some(step), first_over("forced"));
    assert!(
        stderr.contains(&format!("first exceeded at step {step}")),
        "{stderr}"
    );
    let o = perinet(&[
        "run",
        "cross.toml",
        "--out",
        "adaptive",
        "--quiet",
        "--set",
        "run.duration_ns=0.3",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let s = summary("adaptive");
    assert_eq!(s["energy_conserved"], true, "{s}");
    assert!(s["energy_violation_step"].is_null(), "{s}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Two nodes 1 nm apart flying together at ±1.5 nm/ns under the bpm rule
/// (|s| > s0 breaks, in compression too) with the fiber form of contact
/// (range 1 nm): the bond breaks at r = 1 − s0 = 0.7 nm, and from the next
/// evaluation on the pair feels the plain contact (no separation history
/// under bpm), which switches on with 7.5 c V_i V_j (1 − r)²/δ, by hand
/// 7.5 × 1 × 1 × 1 × (1 − r)²/1.5 aJ ≈ 0.4 aJ at r ≈ 0.7 nm (c = 1, V = 1,
/// δ = 1.5 nm): the ledger books it as switched on, with the half kick
/// its force adds to that step, and stays flat.
#[test]
fn contact_switching_on_at_a_bpm_break_is_booked() {
    let sc = two()
        .with(|s| {
            s.run.break_rule = BreakRule::Bpm;
            s.run.adaptive_dt = false;
            s.run.dt_ns = Some(0.002);
            s.run.steps = Some(300);
        })
        .contact(ContactSpec {
            form: perinet::input::scene::ContactForm::Fiber,
            range_nm: 1.0,
            ..ContactSpec::default()
        })
        .initial_velocity(InitialVelocitySpec::ramp(
            0,
            0.0,
            1.0,
            [1.5, 0.0, 0.0],
            [-1.5, 0.0, 0.0],
        ))
        .build()
        .unwrap();
    let mut sim = Simulation::from_scene(&sc).unwrap();
    let rows = run_rows(&mut sim, 300);
    let contact = |r: &Energies| r.terms.iter().find(|t| t.0 == "contact").unwrap().1;
    // The first row with contact energy: the evaluation after the break.
    let k = rows
        .iter()
        .position(|r| contact(r) > 0.0)
        .expect("contact switches on");
    assert_eq!(
        rows[k - 1].broken_bonds,
        1,
        "the bond broke the step before"
    );
    let on = contact(&rows[k]);
    println!(
        "contact switched on at step {}: {on:.4e} aJ, booked {:.4e} aJ; residual before {:.3e}, after {:.3e}",
        rows[k].step, rows[k].switched_energy, rows[k - 1].residual, rows[k].residual
    );
    assert!(on > 0.1 && on < 0.5, "about 7.5 (1 − 0.7)²/1.5 aJ: {on}");
    // Booked: that energy and the new force's half kick in the closing
    // kick of the step, ½Δt F·v + ⅛Δt² …, a few % of it here.
    let booked = rows[k].switched_energy - rows[k - 1].switched_energy;
    assert!(
        (booked - on).abs() < 0.05 * on,
        "booked {booked:.4e} aJ vs {on:.4e} aJ"
    );
    // Unbooked, the residual jumped by all of it (0.48 aJ); with the
    // energy alone, by the half kick (9.2e-3 aJ); with both it is flat.
    let jump = (rows[k].residual - rows[k - 1].residual).abs();
    assert!(
        jump < 1e-6 * on,
        "residual jump {jump:.3e} aJ vs {on:.3e} aJ"
    );
    let worst = rows.iter().map(|r| r.residual.abs()).fold(0.0, f64::max);
    let k_max = rows.iter().map(|r| r.kinetic).fold(0.0, f64::max);
    assert!(
        worst < 1e-4 * k_max,
        "largest |residual| {worst:.3e} aJ vs peak kinetic {k_max:.3e} aJ"
    );
}
