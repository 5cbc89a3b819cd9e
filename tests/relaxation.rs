//! The quasi-static solver (`run.solver = "relaxation"`, adaptive dynamic
//! relaxation, Kilic & Madenci 2010) against exact answers: the discrete
//! equilibrium of a chain and of a block solved by hand (a dense linear
//! solve of the PMB bond's stiffness, K_ij = k e eᵀ with k = c ν V_j / L,
//! docs/physics.md), a fiber's EA/L, a slow explicit run, and the work
//! of the boundaries against the strain energy.

mod common;

use common::{block, chain_with, E_GPA};
use perinet::base::geometry::Vec3;
use perinet::input::scene::{
    relaxation_settings, BoundarySpec, RegionSpec, RunSpec, Scene, SceneBuilder, Solver,
};
use perinet::model::Model;
use perinet::sim::relax::{LoadStep, Relaxer};
use perinet::sim::{Simulation, Stop};

/// Relaxation run control: `load_steps` of `load_step_ns`, tolerance `tol`.
fn relaxation(load_steps: u64, load_step_ns: f64, tol: f64) -> RunSpec {
    RunSpec {
        solver: Solver::Relaxation,
        load_steps: Some(load_steps),
        load_step_ns: Some(load_step_ns),
        tolerance: Some(tol),
        max_iterations: Some(2_000_000),
        ..RunSpec::default()
    }
}

/// Runs every load step of a relaxation scene: the simulation and the
/// records (row 0 the initial state).
fn relax(scene: &Scene) -> (Simulation, Vec<LoadStep>) {
    let settings = relaxation_settings(&scene.run).expect("settings");
    let mut sim = Simulation::from_scene(scene).expect("simulation");
    let mut r = Relaxer::new(scene, &mut sim, settings).expect("relaxer");
    let mut rows = vec![r.record(&mut sim, 0)];
    for _ in 0..settings.load_steps {
        rows.push(r.load_step(&mut sim).expect("load step converges"));
    }
    (sim, rows)
}

/// A chain of `n` nodes along x (1 nm apart, horizon factor `m`), node 0
/// held, node n − 1 pulled at 1 nm/ns.
fn pulled_chain(n: usize, m: f64) -> SceneBuilder {
    let end = (n - 1) as f64;
    chain_with(n, E_GPA, 1000.0, m)
        .boundary(BoundarySpec::fixed(
            "held",
            RegionSpec::box_nm([-0.5; 3], [0.5, 0.5, 0.5]),
        ))
        .boundary(BoundarySpec::velocity(
            "pull",
            RegionSpec::box_nm([end - 0.5, -0.5, -0.5], [end + 0.5, 0.5, 0.5]),
            [1.0, 0.0, 0.0],
        ))
}

/// The PMB bonds' stiffness at the reference, dense: f = K u with
/// f_i = Σ_j k e eᵀ (u_j − u_i), k = coef/L (nN/nm⁴ per dof).
fn stiffness(model: &Model) -> Vec<Vec<f64>> {
    let n = model.len();
    let mut k = vec![vec![0.0; 3 * n]; 3 * n];
    let x = &model.nodes.position;
    for f in &model.bonds {
        for i in 0..n {
            for b in f.row_range(i) {
                let p = f.params(b);
                let j = f.partner(b) as usize;
                let e = (x[j] - x[i]).normalize();
                for a in 0..3 {
                    for c in 0..3 {
                        let v = p.coef * p.inv_len * e[a] * e[c];
                        k[3 * i + a][3 * j + c] += v;
                        k[3 * i + a][3 * i + c] -= v;
                    }
                }
            }
        }
    }
    k
}

/// The free dofs of `held` (dofs without stiffness left out, at 0).
fn free_dofs(k: &[Vec<f64>], held: &[Option<Vec3>]) -> Vec<usize> {
    (0..k.len())
        .filter(|&d| held[d / 3].is_none() && k[d][d] != 0.0)
        .collect()
}

/// Solves K_ff x = rhs over the dofs `free`.
fn solve_free(k: &[Vec<f64>], free: &[usize], rhs: &[f64]) -> Vec<f64> {
    let mut a: Vec<Vec<f64>> = free
        .iter()
        .zip(rhs)
        .map(|(&r, b)| {
            let mut row: Vec<f64> = free.iter().map(|&c| k[r][c]).collect();
            row.push(*b);
            row
        })
        .collect();
    gauss(&mut a)
}

/// The exact linear equilibrium of `model` with the nodes of `held`
/// displaced by `u_held` (the others free): the displacement of every
/// node from K_ff u_f = −K_fc u_c ([`stiffness`]), solved by Gaussian
/// elimination; and the force density of every node at it.
fn exact(model: &Model, held: &[Option<Vec3>]) -> (Vec<Vec3>, Vec<Vec3>) {
    let k = stiffness(model);
    let n = model.len();
    let mut u = vec![0.0; 3 * n];
    for (i, h) in held.iter().enumerate() {
        if let Some(h) = h {
            for a in 0..3 {
                u[3 * i + a] = h[a];
            }
        }
    }
    let free = free_dofs(&k, held);
    let rhs: Vec<f64> = free
        .iter()
        .map(|&r| -(0..3 * n).map(|c| k[r][c] * u[c]).sum::<f64>())
        .collect();
    for (d, v) in free.iter().zip(solve_free(&k, &free, &rhs)) {
        u[*d] = v;
    }
    let disp: Vec<Vec3> = (0..n)
        .map(|i| Vec3::new(u[3 * i], u[3 * i + 1], u[3 * i + 2]))
        .collect();
    let force = (0..n)
        .map(|i| {
            let row = |a: usize| (0..3 * n).map(|c| k[3 * i + a][c] * u[c]).sum::<f64>();
            Vec3::new(row(0), row(1), row(2))
        })
        .collect();
    (disp, force)
}

/// The exact equilibrium of the code's own (nonlinear) forces, by Newton
/// iterations with the reference stiffness from the linear solution
/// ([`exact`]): u_f ← u_f − K_ff⁻¹ f_f(u), f from the simulation's force
/// evaluation, until the free forces are 1e-13 of the reactions. Returns
/// the displacements and the reactions.
fn newton(scene: &Scene, d: &[Vec3]) -> (Vec<Vec3>, Vec<Vec3>) {
    let mut sim = Simulation::from_scene(scene).unwrap();
    let held = held_at(&sim, d);
    let (mut u, _) = exact(sim.model(), &held);
    let k = stiffness(sim.model());
    let free = free_dofs(&k, &held);
    for _ in 0..20 {
        let x0 = sim.model().nodes.position.clone();
        for (p, (x, ui)) in sim.positions_mut().iter_mut().zip(x0.iter().zip(&u)) {
            *p = x + ui;
        }
        sim.recompute_forces();
        let f = &sim.state().force;
        let rhs: Vec<f64> = free.iter().map(|&r| -f[r / 3][r % 3]).collect();
        let big = sim.reactions().iter().map(|r| r.norm()).fold(0.0, f64::max);
        let vol = &sim.model().nodes.volume;
        let worst = free
            .iter()
            .map(|&r| (f[r / 3][r % 3] * vol[r / 3]).abs())
            .fold(0.0, f64::max);
        if worst <= 1e-13 * big {
            break;
        }
        for (&r, du) in free.iter().zip(solve_free(&k, &free, &rhs)) {
            u[r / 3][r % 3] += du;
        }
    }
    (u, sim.reactions().to_vec())
}

/// Solves the augmented system `a` (n rows of n + 1) by Gaussian
/// elimination with partial pivoting.
fn gauss(a: &mut [Vec<f64>]) -> Vec<f64> {
    let n = a.len();
    for c in 0..n {
        let p = (c..n)
            .max_by(|&i, &j| a[i][c].abs().total_cmp(&a[j][c].abs()))
            .unwrap();
        a.swap(c, p);
        let (top, rest) = a.split_at_mut(c + 1);
        let pivot = &top[c];
        for row in rest {
            let q = row[c] / pivot[c];
            for (x, p) in row[c..].iter_mut().zip(&pivot[c..]) {
                *x -= q * p;
            }
        }
    }
    let mut x = vec![0.0; n];
    for r in (0..n).rev() {
        let s: f64 = (r + 1..n).map(|k| a[r][k] * x[k]).sum();
        x[r] = (a[r][n] - s) / a[r][r];
    }
    x
}

/// The held displacements of a scene's constraints at `d` per constraint
/// (by the simulation's constraint order).
fn held_at(sim: &Simulation, d: &[Vec3]) -> Vec<Option<Vec3>> {
    let mut h = vec![None; sim.model().len()];
    for (c, dc) in sim.bcs().constraints.iter().zip(d) {
        for &i in &c.nodes {
            h[i as usize] = Some(*dc);
        }
    }
    h
}

/// The reaction on constraint `k` of the exact solution, −Σ V_i f_i, nN.
fn exact_reaction(sim: &Simulation, force: &[Vec3], k: usize) -> Vec3 {
    let vol = &sim.model().nodes.volume;
    sim.bcs().constraints[k]
        .nodes
        .iter()
        .fold(Vec3::zeros(), |s, &i| {
            s - force[i as usize] * vol[i as usize]
        })
}

/// Compares the relaxed state of `sim` (last record `r`) with the exact
/// linear equilibrium: every displacement to `tol` of the largest
/// prescribed one, every reaction to `tol` relative. Returns the exact
/// reaction of the last constraint.
fn check_exact(sim: &Simulation, r: &LoadStep, tol: f64) -> Vec3 {
    let (u, f) = exact(sim.model(), &held_at(sim, &r.displacements));
    let dmax = r.displacements.iter().map(|d| d.norm()).fold(0.0, f64::max);
    let x0 = &sim.model().nodes.position;
    for (i, ue) in u.iter().enumerate() {
        let got = sim.state().pos[i] - x0[i];
        assert!(
            (got - ue).norm() <= tol * dmax,
            "node {i}: {got:?} vs exact {ue:?}"
        );
    }
    let mut last = Vec3::zeros();
    for k in 0..r.reactions.len() {
        last = exact_reaction(sim, &f, k);
        let err = (r.reactions[k] - last).norm() / last.norm();
        assert!(
            err <= tol,
            "reaction {k}: {:?} vs exact {last:?} ({err:e})",
            r.reactions[k]
        );
    }
    last
}

#[test]
fn a_chain_of_three_nodes_relaxes_to_its_hand_solution() {
    // m = 1: two springs k = c V²/Δx in series; the middle node sits at
    // d/2 and the reaction is k d / 2 = E A d / L, L = 2 nm
    // (c = 2E/(A Δx² m(m+1)) = E/(A Δx²), V = A Δx: k = E A/Δx).
    let scene = pulled_chain(3, 1.0)
        .with_run(relaxation(1, 0.01, 1e-12))
        .build()
        .unwrap();
    let (sim, rows) = relax(&scene);
    let d = 0.01;
    let area = std::f64::consts::PI / 4.0;
    let want = E_GPA * area * d / 2.0;
    let got = rows[1].reactions[1].x;
    assert!(
        (got - want).abs() <= 1e-9 * want,
        "{got} vs EA d/L = {want}"
    );
    let mid = sim.state().pos[1].x - sim.model().nodes.position[1].x;
    assert!((mid - d / 2.0).abs() <= 1e-9 * d, "middle node moved {mid}");
}

#[test]
fn chains_match_the_exact_discrete_equilibrium() {
    for m in [1.0, 2.0, 3.0] {
        let scene = pulled_chain(12, m)
            .with_run(relaxation(2, 0.05, 1e-11))
            .build()
            .unwrap();
        let (sim, rows) = relax(&scene);
        check_exact(&sim, rows.last().unwrap(), 1e-6);
    }
}

#[test]
fn a_pulled_block_matches_the_exact_discrete_equilibrium() {
    // A 6×3×3 block, horizon 2 (bonds along the axes, the face and body
    // diagonals and (2,0,0)), x = 0 face held, x = 5 face pulled by
    // 1e-3 nm (strain 2e-4); the exact answer is the code's own
    // equilibrium by Newton iterations ([`newton`]), its linear part the
    // dense solve of the PMB stiffness.
    let scene = block([6, 3, 3])
        .bonds(perinet::input::scene::BondsSpec {
            horizon_factor: 2.0,
            ..Default::default()
        })
        .boundary(BoundarySpec::fixed(
            "held",
            RegionSpec::box_nm([-0.5; 3], [0.5, 2.5, 2.5]),
        ))
        .boundary(BoundarySpec::velocity(
            "pull",
            RegionSpec::box_nm([4.5, -0.5, -0.5], [5.5, 2.5, 2.5]),
            [1.0, 0.0, 0.0],
        ))
        .with_run(relaxation(2, 5e-4, 1e-10))
        .build()
        .unwrap();
    let (sim, rows) = relax(&scene);
    let r = rows.last().unwrap();
    let (u, reactions) = newton(&scene, &r.displacements);
    let x0 = &sim.model().nodes.position;
    for (i, ue) in u.iter().enumerate() {
        let got = sim.state().pos[i] - x0[i];
        assert!(
            (got - ue).norm() <= 1e-6 * 1e-3,
            "node {i}: {got:?} vs exact {ue:?}"
        );
    }
    for (k, want) in reactions.iter().enumerate() {
        let err = (r.reactions[k] - want).norm() / want.norm();
        assert!(
            err <= 1e-6,
            "reaction {k}: {:?} vs exact {want:?} ({err:e})",
            r.reactions[k]
        );
    }
    // The interior strain: the mean x-displacement gradient between the
    // planes x = 2 and x = 3, against the exact one.
    let plane = |u: &dyn Fn(usize) -> f64, x: f64| {
        let nodes: Vec<usize> = (0..x0.len())
            .filter(|&i| (x0[i].x - x).abs() < 0.1)
            .collect();
        nodes.iter().map(|&i| u(i)).sum::<f64>() / nodes.len() as f64
    };
    let got = |i: usize| sim.state().pos[i].x - x0[i].x;
    let want = |i: usize| u[i].x;
    let strain = plane(&got, 3.0) - plane(&got, 2.0);
    let exact_strain = plane(&want, 3.0) - plane(&want, 2.0);
    let err = (strain / exact_strain - 1.0).abs();
    eprintln!(
        "block: interior strain {strain:e}, exact {exact_strain:e} ({err:e}), mean d/L {:e}",
        1e-3 / 5.0
    );
    assert!(
        err <= 1e-6,
        "interior strain {strain} vs exact {exact_strain}"
    );
    let sum = r.reactions[0] + r.reactions[1];
    assert!(
        sum.norm() <= 1e-8 * r.reactions[1].norm(),
        "reactions do not balance: {sum:?}"
    );
    eprintln!(
        "block: reaction {:?} nN, {} iterations, residual {:e}",
        r.reactions[1], r.iterations, r.residual
    );
}

#[test]
fn the_boundaries_work_equals_the_strain_energy() {
    // Linear chain, five load steps: the trapezoidal work is exact.
    let scene = pulled_chain(20, 3.0)
        .with_run(relaxation(5, 0.02, 1e-11))
        .build()
        .unwrap();
    let (sim, rows) = relax(&scene);
    let r = rows.last().unwrap();
    let err = (r.external_work - r.strain).abs() / r.strain;
    assert!(
        err <= 1e-9,
        "work {} vs strain energy {} ({err:e})",
        r.external_work,
        r.strain
    );
    let e = sim.energies();
    assert!(
        e.residual.abs() <= 1e-9 * r.strain,
        "ledger residual {} of strain {}",
        e.residual,
        r.strain
    );
}

#[test]
fn a_fiber_has_the_axial_stiffness_ea_over_l() {
    // m = 1: exactly EA/L. m = 3: the end nodes lack partners, a
    // compliance at each end that shrinks as 1/L (the calibration is
    // exact for a node with all its partners).
    let area = std::f64::consts::PI / 4.0;
    let mut last_err = f64::INFINITY;
    for (m, n, bound) in [
        (1.0, 50, 1e-9),
        (3.0, 26, 0.2),
        (3.0, 51, 0.1),
        (3.0, 101, 0.05),
    ] {
        let scene = pulled_chain(n, m)
            .with_run(relaxation(1, 0.01, 1e-10))
            .build()
            .unwrap();
        let (_, rows) = relax(&scene);
        eprintln!(
            "{} iterations, residual {:e}",
            rows[1].iterations, rows[1].residual
        );
        let l = (n - 1) as f64;
        let k = rows[1].reactions[1].x / 0.01;
        let err = (k / (E_GPA * area / l) - 1.0).abs();
        eprintln!(
            "fiber m = {m}, {n} nodes: stiffness {k} nN/nm, EA/L {}, error {err:e}",
            E_GPA * area / l
        );
        assert!(err <= bound, "m = {m}, n = {n}: {err}");
        if m == 3.0 {
            // The end compliance: (EA/L)/k − 1 ≈ 2.7–2.9 nm / L, about 1.4
            // node spacings per end.
            let per = (E_GPA * area / l / k - 1.0) * l;
            assert!((2.5..3.1).contains(&per), "end compliance {per} nm");
        }
        if m == 3.0 {
            assert!(err < last_err, "the error must shrink with length");
            last_err = err;
        }
    }
}

#[test]
fn relaxation_equals_a_slow_explicit_run() {
    // 12-node chain (m = 3, wave transit 8e-3 ns), pulled to 0.02 nm:
    // explicitly at 0.02 nm/ns over 1 ns (about 125 transits), and
    // quasi-statically in one load step. The explicit reaction oscillates
    // about the static one by its start-up transient.
    let base =
        pulled_chain(12, 3.0).with(|s| s.boundary[1].velocity_nm_per_ns = Some([0.02, 0.0, 0.0]));
    let scene = base
        .clone()
        .with_run(relaxation(1, 1.0, 1e-11))
        .build()
        .unwrap();
    let (_, rows) = relax(&scene);
    let want = rows[1].reactions[1].x;
    let dynamic = base
        .with_run(RunSpec {
            duration_ns: Some(1.0),
            ..RunSpec::default()
        })
        .build()
        .unwrap();
    let mut sim = Simulation::from_scene(&dynamic).unwrap();
    let stop = Stop::of(&dynamic, &sim, None).unwrap();
    sim.run_until(stop, &mut ()).unwrap();
    let got = sim.reaction("pull").unwrap().x;
    let err = (got - want).abs() / want;
    eprintln!("explicit {got} nN vs relaxation {want} nN: {err:e}");
    assert!(err <= 0.02, "explicit {got} vs relaxation {want} ({err})");
}

#[test]
fn a_relaxation_run_writes_its_load_steps() {
    let scene = pulled_chain(8, 2.0)
        .with_run(relaxation(3, 0.01, 1e-9))
        .build()
        .unwrap();
    let out = common::tmp_dir("relaxation_run");
    let opts = perinet::io::run::RunOptions {
        out: out.clone(),
        force: true,
        ..Default::default()
    };
    let summary = perinet::io::run::run_scene(&scene, &opts).expect("run");
    assert_eq!(summary.steps, 3);
    let text = std::fs::read_to_string(out.join("load_steps.csv")).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert!(
        lines[0].starts_with("step,held_ux,held_uy,held_uz,held_fx,held_fy,held_fz,pull_ux"),
        "{}",
        lines[0]
    );
    assert!(
        lines[0].ends_with(",residual,iterations,broken_bonds,strain,external_work,broken_energy")
    );
    assert_eq!(lines.len(), 5, "header, step 0 and three load steps");
    let last: Vec<f64> = lines[4].split(',').map(|v| v.parse().unwrap()).collect();
    assert_eq!(last[0], 3.0);
    assert!((last[7] - 0.03).abs() < 1e-15, "pull_ux {}", last[7]);
    assert!(out.join("frame_0003.vtk").exists());
    assert!(out.join("summary.json").exists());
    // The summary counts the iterations of every load step's relaxations.
    let col = lines[0].split(',').position(|c| c == "iterations").unwrap();
    let total: f64 = lines[1..]
        .iter()
        .map(|l| l.split(',').nth(col).unwrap().parse::<f64>().unwrap())
        .sum();
    assert!(total > 0.0);
    assert_eq!(summary.relaxation_iterations, Some(total as u64));
    let json = std::fs::read_to_string(out.join("summary.json")).unwrap();
    assert!(json.contains("\"relaxation_iterations\""), "{json}");
    // A second run into the directory is refused without --force.
    let again = perinet::io::run::RunOptions {
        force: false,
        ..opts
    };
    assert!(perinet::io::run::run_scene(&scene, &again).is_err());
}

#[test]
fn a_relaxation_that_does_not_converge_names_its_load_step() {
    let mut run = relaxation(2, 0.01, 1e-9);
    run.max_iterations = Some(3);
    let scene = pulled_chain(30, 3.0).with_run(run).build().unwrap();
    let out = common::tmp_dir("relaxation_stuck");
    let opts = perinet::io::run::RunOptions {
        out: out.clone(),
        force: true,
        ..Default::default()
    };
    let e = perinet::io::run::run_scene(&scene, &opts).expect_err("must not converge");
    let msg = e.to_string();
    assert!(
        matches!(
            e,
            perinet::Error::NotConverged {
                load_step: 1,
                iterations: 3,
                ..
            }
        ),
        "{msg}"
    );
    assert!(
        msg.contains("load step 1") && msg.contains("residual"),
        "{msg}"
    );
    let text = std::fs::read_to_string(out.join("load_steps.csv")).unwrap();
    assert_eq!(text.lines().count(), 2, "header and step 0");
}

/// A change to a scene's run control.
type Edit = Box<dyn Fn(&mut RunSpec)>;

#[test]
fn bad_relaxation_settings_name_their_field() {
    let cases: Vec<(&str, Edit)> = vec![
        ("run.load_steps", Box::new(|r| r.load_steps = Some(0))),
        ("run.load_steps", Box::new(|r| r.load_steps = None)),
        (
            "run.load_step_ns",
            Box::new(|r| r.load_step_ns = Some(-1.0)),
        ),
        ("run.tolerance", Box::new(|r| r.tolerance = Some(2.0))),
        ("run.tolerance", Box::new(|r| r.tolerance = Some(0.0))),
        (
            "run.max_iterations",
            Box::new(|r| r.max_iterations = Some(0)),
        ),
        ("run.steps", Box::new(|r| r.steps = Some(10))),
        ("run.dt_ns", Box::new(|r| r.dt_ns = Some(1e-4))),
        (
            "run.load_steps",
            Box::new(|r| {
                r.solver = Solver::Explicit;
                r.steps = Some(10);
            }),
        ),
    ];
    for (field, edit) in cases {
        let mut run = relaxation(2, 0.01, 1e-9);
        edit(&mut run);
        let e = pulled_chain(5, 1.0)
            .with_run(run)
            .build()
            .expect_err(field)
            .to_string();
        assert!(e.contains(field), "{field}: {e}");
    }
    let e = pulled_chain(5, 1.0)
        .with_run(relaxation(2, 0.01, 1e-9))
        .contact(perinet::input::scene::ContactSpec::default())
        .build()
        .map(|s| perinet::sim::relax::check_supported(&s))
        .unwrap()
        .expect_err("contact refused")
        .to_string();
    assert!(e.contains("contact"), "{e}");
}

#[test]
fn a_scene_file_reads_the_relaxation_keys() {
    let text = common::PULLED_BLOCK
        .replace("steps = 5\n", "solver = \"relaxation\"\nload_steps = 4\nload_step_ns = 0.5\ntolerance = 1e-8\n")
        .replace("[initial_velocity]\naxis = 0\nfrom_nm = 0.0\nto_nm = 3.0\nvelocity_from = [0.0, 0.0, 0.0]\nvelocity_to = [1.0, 0.0, 0.0]\n", "");
    let scene = Scene::from_toml_str(&text, "relaxation.toml", &[]).expect("scene");
    let s = relaxation_settings(&scene.run).unwrap();
    assert_eq!((s.load_steps, s.load_step_ns, s.tolerance), (4, 0.5, 1e-8));
    assert_eq!(
        s.max_iterations,
        perinet::input::scene::DEFAULT_MAX_ITERATIONS
    );
    let back = toml::to_string(&scene).unwrap();
    assert!(
        back.contains("solver = \"relaxation\"") && back.contains("load_steps = 4"),
        "{back}"
    );
}

#[test]
fn a_chain_breaks_between_relaxations_and_unloads() {
    // m = 2, s0 = 0.01, pulled by 0.02 nm per load step over 9 nm (mean
    // strain 0.0022 per step; the end nodes, with fewer partners, stretch
    // their bonds most: the first break comes at load step 3); the chain
    // breaks, relaxes again and carries no load after.
    let scene = pulled_chain(10, 2.0)
        .with(|s| s.materials[0].critical_stretch = 0.01)
        .with_run(relaxation(8, 0.02, 1e-9))
        .build()
        .unwrap();
    let (_, rows) = relax(&scene);
    let peak = rows.iter().map(|r| r.reactions[1].x).fold(0.0, f64::max);
    let first = rows
        .iter()
        .position(|r| r.broken_bonds > 0)
        .expect("a bond breaks");
    eprintln!("first break at load step {first}, peak reaction {peak} nN");
    for r in &rows[..first] {
        // Linear before the break: the reaction grows with the step.
        let k = rows[1].reactions[1].x;
        assert!((r.reactions[1].x - k * r.step as f64).abs() <= 1e-8 * peak);
    }
    let last = rows.last().unwrap();
    assert!(
        last.reactions[1].x.abs() <= 1e-6 * peak,
        "after the break: {:?}",
        last.reactions[1]
    );
    assert!(last.broken_energy > 0.0 && last.strain <= 1e-6 * last.broken_energy);
}
