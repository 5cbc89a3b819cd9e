//! Fiber bending (`[bending]`, src/physics/forces/bending.rs): the angle
//! term against a hand calculation and its own energy, a cantilever
//! against Euler–Bernoulli, the energy ledger and determinism.

mod common;

use common::{chain_with, eval_term, E_GPA};
use perinet::base::geometry::Vec3;
use perinet::input::scene::{BendingSpec, FamilySpec, RegionSpec, Scene, SceneBuilder};
use perinet::model::Model;
use perinet::physics::forces::{BendingForce, BendingParams};

/// A wavy fiber of `n` nodes (Eq. 1, σ = `sigma`, spacing 1 nm, d = 1
/// nm) with the bending term on.
fn wavy(n: usize, sigma: f64, seed: u64) -> SceneBuilder {
    chain_with(n, E_GPA, 1000.0, 3.0)
        .with(|s| {
            s.families[0] = FamilySpec {
                sigma,
                ..s.families[0].clone()
            };
            s.domain = Some(RegionSpec::box_nm([-100.0; 3], [100.0; 3]));
        })
        .seed(seed)
        .bending(BendingSpec::default())
}

fn model_of(b: SceneBuilder) -> (Scene, Model) {
    let scene = b.build().expect("scene");
    let model = Model::from_scene(&scene).expect("model");
    (scene, model)
}

/// The term's total energy (aJ) and node forces V_i f_i (nN) at `pos`.
fn energy_and_forces(model: &Model, pos: &[Vec3]) -> (f64, Vec<Vec3>) {
    let mut t = BendingForce::new(&BendingParams { modulus_gpa: None }, model);
    let (f, e) = eval_term(&mut t, model, pos);
    let v = &model.nodes.volume;
    (
        e.iter().sum(),
        f.iter().zip(v).map(|(f, v)| f * *v).collect(),
    )
}

#[test]
fn the_force_is_minus_the_gradient_of_the_energy() {
    for seed in [1, 2] {
        let (_, model) = model_of(wavy(12, 0.3, seed));
        let x0 = &model.nodes.position;
        // A deformed state: every node moved by up to 0.1 nm.
        let pos: Vec<Vec3> = x0
            .iter()
            .enumerate()
            .map(|(i, p)| {
                let a = i as f64;
                p + Vec3::new((1.3 * a).sin(), (2.1 * a).cos(), (0.7 * a + 1.0).sin()) * 0.1
            })
            .collect();
        let (e0, f) = energy_and_forces(&model, &pos);
        assert!(e0 > 0.0, "deformed energy {e0}");
        let h = 1e-6;
        let mut worst = 0.0f64;
        let scale = f.iter().map(|v| v.norm()).fold(0.0, f64::max);
        for i in 0..pos.len() {
            for a in 0..3 {
                let mut p = pos.clone();
                p[i][a] += h;
                let (ep, _) = energy_and_forces(&model, &p);
                p[i][a] -= 2.0 * h;
                let (em, _) = energy_and_forces(&model, &p);
                let fd = -(ep - em) / (2.0 * h);
                worst = worst.max((fd - f[i][a]).abs() / scale);
            }
        }
        eprintln!(
            "seed {seed}: energy {e0:e} aJ, largest force {scale:e} nN, worst FD error {worst:e}"
        );
        assert!(worst < 1e-7, "force vs -dE/dx: {worst:e}");
    }
}

/// K = E I/(2ℓ) of a fiber of diameter 1 nm, spacing 1 nm, [`E_GPA`].
fn k_of_chain() -> f64 {
    E_GPA * std::f64::consts::PI / 64.0 / 2.0
}

#[test]
fn three_nodes_by_hand() {
    // A straight 3-node fiber (θ0 = π), its middle node moved by y: the
    // turn φ = 2 atan(y/ℓ), E = K φ², and the middle node's force
    // −dE/dy = −4Kφ/(ℓ(1 + y²/ℓ²)) along y; each end's force is
    // perpendicular to its segment, of size 2Kφ/|segment|.
    let (_, model) = model_of(chain_with(3, E_GPA, 1000.0, 1.0).bending(BendingSpec::default()));
    let k = k_of_chain();
    let t = BendingForce::new(&BendingParams { modulus_gpa: None }, &model);
    assert_eq!(t.len(), 1);
    assert!((t.stiffness_at(1).unwrap() - k).abs() <= 1e-15 * k);
    for y in [1e-7, 1e-3, 0.1, 0.5] {
        let mut pos = model.nodes.position.clone();
        pos[1].y += y;
        let (e, f) = energy_and_forces(&model, &pos);
        let phi = 2.0 * (y / 1.0f64).atan();
        let close = |got: f64, want: f64, what: &str| {
            assert!(
                (got - want).abs() <= 1e-12 * want.abs(),
                "y = {y}: {what} {got:e} vs {want:e}"
            )
        };
        close(e, k * phi * phi, "energy");
        close(f[1].y, -4.0 * k * phi / (1.0 + y * y), "middle force");
        assert!(
            f[1].x.abs() <= 1e-12 * f[1].y.abs() && f[1].z == 0.0,
            "{:?}",
            f[1]
        );
        for end in [0, 2] {
            let seg = pos[end] - pos[1];
            close(f[end].norm(), 2.0 * k * phi / seg.norm(), "end force");
            assert!(f[end].dot(&seg).abs() <= 1e-12 * f[end].norm() * seg.norm());
        }
        let sum = f[0] + f[1] + f[2];
        assert!(sum.norm() <= 1e-12 * f[1].norm(), "{sum:?}");
    }
}

#[test]
fn a_bent_triple_matches_lammps_angle_harmonic() {
    // A 3-node wavy fiber (θ0 ≠ π) moved off its reference: the forces of
    // LAMMPS's angle_harmonic.cpp (acos, c and s = sqrt(1 − c²)), written
    // out here, to 1e-12.
    for seed in 1..=5 {
        let (_, model) = model_of(wavy(3, 0.4, seed));
        let x0 = &model.nodes.position;
        let u0 = x0[0] - x0[1];
        let v0 = x0[2] - x0[1];
        let theta0 = (u0.dot(&v0) / (u0.norm() * v0.norm())).acos();
        assert!(
            (std::f64::consts::PI - theta0) > 0.05,
            "seed {seed}: θ0 = {theta0}"
        );
        let mut pos = x0.clone();
        pos[0] += Vec3::new(0.05, -0.1, 0.07);
        pos[2] += Vec3::new(-0.02, 0.08, 0.11);
        let (e, f) = energy_and_forces(&model, &pos);
        let (d1, d2) = (pos[0] - pos[1], pos[2] - pos[1]);
        let (r1, r2) = (d1.norm(), d2.norm());
        let c = d1.dot(&d2) / (r1 * r2);
        let s = 1.0 / (1.0 - c * c).sqrt();
        let k = E_GPA * std::f64::consts::PI / 64.0 / (0.5 * (u0.norm() + v0.norm()) * 2.0);
        let dtheta = c.acos() - theta0;
        let a = -2.0 * k * dtheta * s;
        let (a11, a12, a22) = (a * c / (r1 * r1), -a / (r1 * r2), a * c / (r2 * r2));
        let f1 = d1 * a11 + d2 * a12;
        let f3 = d2 * a22 + d1 * a12;
        let want = [f1, -f1 - f3, f3];
        assert!(
            (e - k * dtheta * dtheta).abs() <= 1e-12 * e,
            "seed {seed}: energy {e}"
        );
        for n in 0..3 {
            common::assert_vec_close(&f[n], &want[n], 1e-10, &format!("seed {seed} node {n}"));
        }
    }
}

#[test]
fn a_straight_cantilever_converges_to_euler_bernoulli() {
    use perinet::verify::analytic::bending::{
        discrete_tip_deflection, measure_cantilever, Cantilever,
    };
    // Fixed L = 47.5 nm from the clamp (the middle of held nodes 1 and 2)
    // to the tip: n = N − 3 free triples of ℓ = L/(n + ½).
    let mut last = f64::INFINITY;
    for n in [6usize, 9, 15] {
        let c = Cantilever {
            spacing_nm: 47.5 / (n as f64 - 2.5),
            ..Cantilever::straight(n)
        };
        let d = measure_cantilever(&c).unwrap();
        assert!(d.converged, "N = {n}: residual {:e}", d.residual);
        assert!((d.length_nm - 47.5).abs() < 1e-9, "L = {}", d.length_nm);
        let exact = discrete_tip_deflection(&c);
        let beam = c.load_nn * 47.5f64.powi(3) / (3.0 * c.ei_beam());
        let err = d.tip_nm.y / beam - 1.0;
        eprintln!(
            "N = {n}: δ = {:e} nm, discrete {exact:e}, beam {beam:e} ({err:+e}), {} iterations",
            d.tip_nm.y, d.iterations
        );
        // The discrete chain's exact answer, up to the relaxation's
        // tolerance and the nonlinearity of δ/L ≈ 8e-4.
        assert!(
            (d.tip_nm.y / exact - 1.0).abs() < 5e-5,
            "N = {n}: {} vs {exact}",
            d.tip_nm.y
        );
        // Second order: the error falls by more than 3 as n doubles (first
        // order would give 2).
        assert!(
            err < 0.0 && err.abs() * 3.0 < last,
            "N = {n}: error {err} after {last}"
        );
        last = err.abs();
    }
    assert!(last < 2e-3, "N = 15: {last}");
}

#[test]
fn a_straight_fiber_without_the_term_has_no_bending_stiffness() {
    use perinet::verify::analytic::bending::{measure_cantilever, Cantilever};
    // The same 50-node cantilever, bonds only: the load swings the
    // collinear chain about its clamp; within 200,000 iterations the tip
    // has moved over 100 times the beam's deflection and has not
    // converged.
    let c = Cantilever {
        bending: false,
        max_iterations: 200_000,
        ..Cantilever::straight(50)
    };
    let d = measure_cantilever(&c).unwrap();
    let with = measure_cantilever(&Cantilever::straight(50)).unwrap();
    eprintln!("bonds only: {d:?}\nwith bending: {with:?}");
    assert!(!d.converged);
    assert!(d.ei_measured / c.ei_beam() < 0.01, "{d:?}");
    assert!(
        with.converged && (with.ei_measured / c.ei_beam() - 1.0).abs() < 2e-4,
        "{with:?}"
    );
}

#[test]
fn a_planar_wave_is_stiff_in_its_plane_with_bonds_alone_and_more_with_the_term() {
    use perinet::verify::analytic::bending::{measure_cantilever, Cantilever};
    let sine = Cantilever {
        sine_nm: Some((2.0, 20.0)),
        ..Cantilever::straight(50)
    };
    let with = measure_cantilever(&sine).unwrap();
    let without = measure_cantilever(&Cantilever {
        bending: false,
        tolerance: 1e-5,
        ..sine
    })
    .unwrap();
    let (rw, ro) = (
        with.ei_measured / sine.ei_beam(),
        without.ei_measured / sine.ei_beam(),
    );
    eprintln!(
        "sine: EI/EI_beam {rw} with the term, {ro} without ({} iterations)",
        without.iterations
    );
    assert!(with.converged && without.converged);
    assert!((0.8..1.0).contains(&rw), "with: {rw}");
    assert!(ro > 1e-3 && ro < 0.02, "without: {ro}");
}

/// A wavy fiber of 40 nodes (σ = 0.3) with the bending term, free,
/// stretched by an initial velocity ramp (−`v` at x = 0 to +`v` at
/// x = 30 nm) with s0 = `s0`: the fiber straightens against the term and,
/// for a small s0, bonds break along it, and with them the triples across
/// them.
fn stretched_wavy(steps: u64, v: f64, s0: f64) -> Scene {
    use perinet::input::scene::{InitialVelocitySpec, RunSpec};
    wavy(40, 0.3, 7)
        .with(|s| s.materials[0].critical_stretch = s0)
        .initial_velocity(InitialVelocitySpec::ramp(
            0,
            0.0,
            30.0,
            [-v, 0.0, 0.0],
            [v, 0.0, 0.0],
        ))
        .with_run(RunSpec {
            steps: Some(steps),
            ..RunSpec::default()
        })
        .build()
        .unwrap()
}

/// Runs `scene` for its steps with energies every 10: the last row, the
/// largest |residual|, the largest bending energy and the largest total.
fn ledger_run(scene: &Scene) -> (perinet::Energies, f64, f64, f64) {
    let mut sim = perinet::sim::Simulation::from_scene(scene).unwrap();
    assert!(sim.terms().iter().any(|t| t.name() == "bending"));
    let (mut worst, mut peak_bend, mut peak_total) = (0.0f64, 0.0f64, 0.0f64);
    let mut last = None;
    for n in 1..=scene.run.steps.unwrap() {
        if let Some(e) = sim.step(n % 10 == 0).unwrap() {
            let bend = e.terms.iter().find(|t| t.0 == "bending").unwrap().1;
            worst = worst.max(e.residual.abs());
            peak_bend = peak_bend.max(bend);
            peak_total = peak_total.max(e.total);
            last = Some(e);
        }
    }
    let e = last.unwrap();
    eprintln!(
        "broken {}, switched {:e} aJ, peak bending {peak_bend:e} aJ, peak total {peak_total:e} aJ, largest |residual| {worst:e} aJ",
        e.broken_bonds, e.switched_energy
    );
    (e, worst, peak_bend, peak_total)
}

/// [`stretched_wavy`] at the safety factor `safety` over the same time
/// (2000 steps at 0.7).
fn at_safety(mut scene: Scene, safety: f64) -> Scene {
    scene.run.safety_factor = safety;
    scene.run.steps = Some((scene.run.steps.unwrap() as f64 * 0.7 / safety).round() as u64);
    scene
}

#[test]
fn the_ledger_closes_with_bending() {
    // Unbreakable: the bending energy is in the total (left out, the
    // residual would be the bending energy itself), and the residual is
    // velocity Verlet's, of second order in the step.
    let scene = stretched_wavy(2000, 20.0, f64::INFINITY);
    let (e, worst, bend, total) = ledger_run(&scene);
    let (_, half, _, _) = ledger_run(&at_safety(scene, 0.35));
    assert_eq!(e.broken_bonds, 0);
    assert!(bend > 0.1 * total, "bending {bend} of total {total}");
    assert!(worst <= 0.1 * bend, "residual {worst} vs bending {bend}");
    assert!(
        half <= 0.3 * worst,
        "residual {half} at half the step vs {worst}"
    );
}

#[test]
fn the_ledger_closes_as_triples_switch_off() {
    let (e, worst, bend, total) = ledger_run(&at_safety(stretched_wavy(2000, 20.0, 0.005), 0.35));
    assert!(e.broken_bonds > 3 && bend > 0.0, "{e:?}");
    // Triples switched off, and their energy is booked: unbooked, the
    // ledger would be off by |switched|.
    assert!(e.switched_energy < 0.0, "{}", e.switched_energy);
    assert!(
        worst * 20.0 < e.switched_energy.abs(),
        "residual {worst} vs switched {}",
        e.switched_energy
    );
    assert!(worst <= 1e-3 * total, "residual {worst} vs total {total}");
}

#[test]
fn bending_runs_give_the_same_bits_on_one_and_two_threads() {
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let scene = stretched_wavy(600, 20.0, 0.005);
            let mut sim = perinet::sim::Simulation::from_scene(&scene).unwrap();
            let mut bits = Vec::new();
            for n in 1..=600u64 {
                if let Some(e) = sim.step(n % 50 == 0).unwrap() {
                    bits.extend([e.total, e.residual, e.switched_energy].map(f64::to_bits));
                    bits.extend(e.terms.iter().map(|t| t.1.to_bits()));
                }
            }
            bits.extend(
                sim.state()
                    .pos
                    .iter()
                    .flat_map(|p| p.iter().map(|c| c.to_bits())),
            );
            (bits, sim.broken_count())
        })
    };
    let (one, two) = (run(1), run(2));
    assert!(one.1 > 0, "no bond broke");
    assert!(one == two, "1 and 2 threads differ");
}

#[test]
fn the_scene_reads_and_checks_the_bending_table() {
    let read =
        |extra: &str| Scene::from_toml_str(&format!("{}{extra}", common::TINY), "b.toml", &[]);
    let on = read("\n[bending]\n").expect("[bending]");
    assert_eq!(on.bending, Some(BendingSpec { modulus_gpa: None }));
    let e = read("\n[bending]\nmodulus_gpa = 3.5\n").unwrap();
    assert_eq!(e.bending.unwrap().modulus_gpa, Some(3.5));
    assert_eq!(
        read("\n[bending]\nenabled = false\n").unwrap().bending,
        None
    );
    // Off, the scene (and its scene.toml) carries no bending key.
    let off = read("").unwrap();
    assert_eq!(off.bending, None);
    assert!(!off.to_toml().unwrap().contains("bending"));
    assert!(on.to_toml().unwrap().contains("[bending]\nenabled = true"));
    let bad = |extra: &str, field: &str, value: &str| {
        let msg = read(extra).expect_err(extra).to_string();
        assert!(msg.contains(field) && msg.contains(value), "{extra}: {msg}");
    };
    bad(
        "\n[bending]\nmodulus_gpa = -1.0\n",
        "bending.modulus_gpa",
        "-1",
    );
    bad(
        "\n[bending]\nmodulus_gpa = 0.0\n",
        "bending.modulus_gpa",
        "0",
    );
    bad(
        "\n[bending]\nmodulus_gpa = nan\n",
        "bending.modulus_gpa",
        "NaN",
    );
    bad("\n[bending]\nstiffness = 1.0\n", "stiffness", "");
    bad("\n[bending]\nenabled = 1\n", "enabled", "");
    let rule = common::TINY.replace("[run]\n", "[run]\nbreak_rule = \"lammps\"\n");
    let msg = Scene::from_toml_str(&format!("{rule}\n[bending]\n"), "b.toml", &[])
        .expect_err("lammps rule")
        .to_string();
    assert!(
        msg.contains("run.break_rule") && msg.contains("lammps"),
        "{msg}"
    );
    let msg = Scene::from_toml_str(
        &format!("{}\n[bending]\n", common::PULLED_BLOCK),
        "b.toml",
        &[],
    )
    .expect_err("no fibers")
    .to_string();
    assert!(msg.contains("bending.enabled"), "{msg}");
    // `--set` turns a scene's table off.
    let text = format!("{}\n[bending]\n", common::TINY);
    let set =
        Scene::from_toml_str(&text, "b.toml", &common::sets(&["bending.enabled=false"])).unwrap();
    assert!(set.bending.is_none());
}

#[test]
fn the_network_relaxation_scenes_read() {
    // validation/NETWORKS.md runs these two; they differ in [bending] alone.
    let read = |f: &str| {
        Scene::from_file(
            &common::manifest(&format!("validation/networks/{f}.toml")),
            &[],
        )
        .unwrap_or_else(|e| panic!("{f}: {e}"))
    };
    let (off, on) = (read("membrane_relax"), read("membrane_relax_bending"));
    assert!(off.bending.is_none() && on.bending.is_some());
    assert_eq!(on.run.solver, perinet::input::scene::Solver::Relaxation);
    assert_eq!(
        Scene {
            bending: None,
            name: off.name.clone(),
            ..on.clone()
        },
        off
    );
    perinet::sim::relax::check_supported(&on).unwrap();
}
