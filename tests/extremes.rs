//! Stability at the extremes (issue 6, item 6): every run here ends either
//! in a physical result checked against a derived value or in a clear
//! error, never in NaN output or a panic.
//!
//! Most tests use the straight chain of `tests/solver_physics.rs`: spacing
//! Δx = 1 nm, diameter 1 nm (V = π/4 nm³), E = 2 GPa, ρ = 1000 kg/m³ (1e-6 fg/nm³),
//! m = 3 partners each side, so c·V = 2E/(Δx·m(m+1)) = 1/3 GPa/nm
//! (src/model/calibrate.rs) and the wave speed is sqrt(E/ρ) ≈ 1414 nm/ns.
//!
//! Energy bounds come from the velocity-Verlet integrator on the linear
//! system M ü = −K u (a straight chain moving along its axis is exactly
//! linear): each mode of angular frequency ω keeps the quadratic invariant
//! H̃ = ½v² + ½ω²(1 − ω²Δt²/4)x² (Hairer, Lubich & Wanner, *Geometric
//! Numerical Integration*, the Störmer–Verlet method on the harmonic
//! oscillator), i.e. over all modes
//! H̃ = E − (Δt²/8)·Σ_i V_i|f_i|²/ρ_i with E = kinetic + strain and f the
//! force density. Hence H̃ ≤ E ≤ H̃/(1 − a) with a = (ω_max Δt/2)², and
//! E(t)/E(0) stays in [1 − a, 1/(1 − a)]; the method is stable while
//! ω_max Δt < 2.

use nalgebra::DMatrix;
use perinet::base::geometry::Vec3;
use perinet::input::scene::{
    BondsSpec, BoundarySpec, CntSpec, ContactSpec, Crossover, FamilySpec, InitialVelocitySpec,
    LammpsDataSpec, MaterialSpec, RegionSpec, RunSpec, Scene, SceneBuilder, SeedDistribution,
};
use perinet::io::run::{self, RunOptions, Summary};
use perinet::model::Model;
use perinet::sim::Simulation;
use perinet::Error;
use std::path::PathBuf;
use std::time::Instant;

mod common;
use common::{block, chain, E_GPA, RHO};

/// An initial velocity growing linearly along x from −v/2 at x = 0 to
/// +v/2 at x = `to` nm (nm/ns): for a chain from 0 to `to`, a pure
/// stretching motion with zero momentum (no drift, so positions stay near
/// the origin and round-off stays small over 10⁶ steps).
fn stretch_velocity(v: f64, to: f64) -> InitialVelocitySpec {
    let h = 0.5 * v;
    InitialVelocitySpec::ramp(0, 0.0, to, [-h, 0.0, 0.0], [h, 0.0, 0.0])
}

/// The chain of `n` nodes stretching (1 nm/ns over its first 4 nm) at the
/// time step `dt`, forced (`run.force_dt`).
fn forced_chain(n: usize, dt: f64) -> SceneBuilder {
    chain(n)
        .initial_velocity(stretch_velocity(1.0, 4.0))
        .with(|s| {
            s.run.dt_ns = Some(dt);
            s.run.force_dt = true;
        })
}

fn built(scene: SceneBuilder) -> Scene {
    scene.build().expect("a valid scene")
}

/// The Silling–Askari stable time step of the chain (ns).
fn chain_stable_dt(n: usize) -> f64 {
    common::model(chain(n)).stable_dt().0
}

/// Every position, velocity and force density of the state is finite.
fn assert_finite_state(sim: &Simulation, what: &str) {
    let st = sim.state();
    for (i, ((x, v), f)) in st.pos.iter().zip(&st.vel).zip(&st.force).enumerate() {
        assert!(
            x.iter()
                .chain(v.iter())
                .chain(f.iter())
                .all(|c| c.is_finite()),
            "{what}: node {i} has a non-finite state: x {x:?} v {v:?} f {f:?}"
        );
    }
}

/// Runs `scene` through `run::run` into a fresh directory; checks that
/// every field of every `energy.csv` row is a finite number and returns
/// (the result, the rows, the header, the directory).
fn run_checked(
    scene: &Scene,
    name: &str,
) -> (
    perinet::Result<Summary>,
    Vec<Vec<f64>>,
    Vec<String>,
    PathBuf,
) {
    let out = common::tmp_path(name);
    let res = run::run_scene(
        scene,
        &RunOptions {
            out: out.clone(),
            ..Default::default()
        },
    );
    let text = std::fs::read_to_string(out.join("energy.csv")).expect("energy.csv written");
    let mut lines = text.lines();
    let header: Vec<String> = lines
        .next()
        .expect("header")
        .split(',')
        .map(str::to_string)
        .collect();
    let rows: Vec<Vec<f64>> = lines
        .map(|l| {
            l.split(',')
                .map(|x| {
                    let v: f64 = x
                        .parse()
                        .unwrap_or_else(|_| panic!("{name}: bad field {x:?} in {l}"));
                    assert!(
                        v.is_finite(),
                        "{name}: non-finite {x:?} in energy.csv row {l}"
                    );
                    v
                })
                .collect()
        })
        .collect();
    for r in &rows {
        assert_eq!(r.len(), header.len(), "{name}: row length");
    }
    assert!(!rows.is_empty(), "{name}: energy.csv has rows");
    (res, rows, header, out)
}

/// Largest angular frequency (rad/ns) of the model linearised about its
/// reference configuration: K has 3×3 blocks k_ij e_ij e_ijᵀ with
/// k_ij = V_i · (c ν V_j) / L_ij (force per displacement, nN/nm, from
/// src/physics/forces/bond.rs f_ij = c ν V_j s e_ij with s = (r − r0)/L), and the
/// frequencies are the square roots of the eigenvalues of
/// M^(−1/2) K M^(−1/2), M = diag(ρ_i V_i).
fn omega_max(model: &Model) -> f64 {
    let n = model.len();
    let x0 = &model.nodes.position;
    let mut k = DMatrix::<f64>::zeros(3 * n, 3 * n);
    for f in &model.bonds {
        for i in 0..n {
            for b in f.row_range(i) {
                let j = f.partner(b) as usize;
                let p = f.params(b);
                let e = (x0[j] - x0[i]).normalize();
                let kij = model.nodes.volume[i] * p.coef * p.inv_len;
                for a in 0..3 {
                    for c in 0..3 {
                        let v = kij * e[a] * e[c];
                        k[(3 * i + a, 3 * i + c)] += v;
                        k[(3 * i + a, 3 * j + c)] -= v;
                    }
                }
            }
        }
    }
    let s: Vec<f64> = (0..3 * n)
        .map(|r| 1.0 / (model.nodes.density[r / 3] * model.nodes.volume[r / 3]).sqrt())
        .collect();
    for r in 0..3 * n {
        for c in 0..3 * n {
            k[(r, c)] *= s[r] * s[c];
        }
    }
    let asym = (&k - k.transpose()).abs().max();
    assert!(asym <= 1e-12 * k.abs().max(), "stiffness is symmetric");
    k.symmetric_eigen()
        .eigenvalues
        .iter()
        .copied()
        .fold(0.0, f64::max)
        .sqrt()
}

/// (E, H̃) of the current state, aJ: E = kinetic + strain from an energy
/// step, H̃ = E − (Δt²/8) Σ V_i |f_i|²/ρ_i (the Verlet invariant, see the
/// module docs).
fn energy_and_shadow(sim: &Simulation, e: &perinet::sim::Energies) -> (f64, f64) {
    let m = sim.model();
    let corr: f64 = (0..m.len())
        .map(|i| m.nodes.volume[i] * sim.state().force[i].norm_squared() / m.nodes.density[i])
        .sum();
    let total = e.total - e.external_work;
    (total, total - sim.dt() * sim.dt() / 8.0 * corr)
}

/// Steps `sim` `steps` times, taking energies every `every` steps; checks
/// the derived bounds: H̃ constant to `shadow_tol` (relative) and
/// E(t)/E(0) in [1 − a, 1/(1 − a)]. Returns the largest |E/E(0) − 1|.
fn check_verlet_bounds(sim: &mut Simulation, steps: u64, every: u64, shadow_tol: f64) -> f64 {
    let a = (omega_max(sim.model()) * sim.dt() / 2.0).powi(2);
    assert!(a < 1.0, "ω_max Δt < 2 for a stable run (a = {a})");
    let e0 = sim.refresh_energies();
    let (t0, h0) = energy_and_shadow(sim, &e0);
    assert!(
        t0 > 0.0 && h0 > 0.0,
        "the chain carries energy: E0 = {t0}, H0 = {h0}"
    );
    let mut worst = 0.0f64;
    for k in 1..=steps {
        let want = k % every == 0 || k == steps;
        let e = sim.step(want).expect("stable");
        if let Some(e) = e {
            let (t, h) = energy_and_shadow(sim, &e);
            let ratio = t / t0;
            assert!(
                ratio >= (1.0 - a) * (1.0 - 1e-9) && ratio <= (1.0 + 1e-9) / (1.0 - a),
                "step {k}: E/E0 = {ratio} outside the Verlet bound [{}, {}] (a = {a})",
                1.0 - a,
                1.0 / (1.0 - a)
            );
            assert!(
                ((h - h0) / h0).abs() < shadow_tol,
                "step {k}: Verlet invariant drifted: H/H0 − 1 = {:e}",
                h / h0 - 1.0
            );
            worst = worst.max((ratio - 1.0).abs());
        }
    }
    assert_finite_state(sim, "after the run");
    worst
}

/// A 5-node chain at 0.99 × the Silling–Askari dt runs 100,000 steps with
/// E(t)/E(0) inside the derived Verlet bound and the Verlet invariant kept
/// to 1e-9; at 1.15 × (above the Silling–Askari dt, below the Verlet limit
/// 2/ω_max, which for this chain is 1.2 × it) it is still stable.
#[test]
fn dt_just_below_the_stable_limit_runs_100k_steps_with_bounded_energy() {
    let n = 5;
    let stable = chain_stable_dt(n);
    let w = omega_max(&common::model(chain(n)));
    let crit_ratio = 2.0 / (w * stable);
    eprintln!(
        "5-node chain: stable dt {stable:e} ns, Verlet limit 2/ω_max = {crit_ratio} × stable"
    );
    // Silling–Askari is a Gershgorin bound on ω_max: ω_max · dt_SA ≤ 2.
    assert!(crit_ratio >= 1.0 - 1e-12, "Silling–Askari dt is sufficient");
    for (ratio, steps) in [(0.99, 100_000u64), (1.15, 20_000)] {
        assert!(ratio < crit_ratio);
        let dt = ratio * stable;
        let sc = built(forced_chain(n, dt));
        let mut sim = Simulation::from_scene(&sc).unwrap();
        assert_eq!(sim.dt(), dt);
        let t = Instant::now();
        let worst = check_verlet_bounds(&mut sim, steps, 1000, 1e-9);
        eprintln!(
            "dt = {ratio} × stable: {steps} steps in {:.3} s, max |E/E0 − 1| = {worst:.4e}",
            t.elapsed().as_secs_f64()
        );
        assert_eq!(sim.state().external_work, 0.0, "a free chain gets no work");
    }
}

/// Above the Verlet limit (1.5 × and 2 × the Silling–Askari dt, both
/// above 2/ω_max = 1.2 × it for a 5-node chain) the blow-up is detected:
/// `Error::Unstable`, whose message gives dt and the stable dt; without
/// `force_dt` such a dt is refused up front, naming `run.dt_ns`.
#[test]
fn dt_above_the_verlet_limit_is_reported_unstable() {
    let n = 5;
    let stable = chain_stable_dt(n);
    let w = omega_max(&common::model(chain(n)));
    for ratio in [1.5, 2.0] {
        let dt = ratio * stable;
        assert!(w * dt > 2.0, "the case is above the Verlet limit");
        let refused = Simulation::from_scene(&built(
            chain(n)
                .initial_velocity(stretch_velocity(1.0, 4.0))
                .with(|s| s.run.dt_ns = Some(dt)),
        ));
        match refused {
            Err(Error::Invalid {
                field,
                value,
                reason,
            }) => {
                assert_eq!(field, "run.dt_ns");
                assert_eq!(value.parse::<f64>().unwrap(), dt);
                assert!(reason.contains(&format!("{stable:.6e}")), "{reason}");
            }
            other => panic!("expected run.dt_ns to be refused, got {:?}", other.err()),
        }
        let sc = built(forced_chain(n, dt).with(|s| s.run.steps = Some(100_000)));
        let mut sim = Simulation::from_scene(&sc).unwrap();
        let err = (0..100_000)
            .find_map(|_| sim.step(false).err())
            .expect("the instability is detected");
        let msg = err.to_string();
        match err {
            Error::Unstable {
                step,
                dt_ns,
                stable_dt_ns,
                ..
            } => {
                assert_eq!(stable_dt_ns, stable);
                assert_eq!(dt_ns, dt);
                assert!(step <= 1000, "detected within 1000 steps (at {step})");
                eprintln!("dt = {ratio} × stable: unstable at step {step}");
            }
            e => panic!("expected Error::Unstable, got {e}"),
        }
        assert!(
            msg.contains(&format!("stable dt = {stable:.6e} ns")),
            "{msg}"
        );
        assert!(msg.contains(&format!("dt = {dt:.6e} ns")), "{msg}");
        // Through the driver: rows written before the blow-up are finite
        // and summary.json records the failure.
        let (res, _, _, out) = run_checked(&sc, &format!("unstable_{ratio}"));
        assert!(matches!(res, Err(Error::Unstable { .. })));
        let summary = std::fs::read_to_string(out.join("summary.json")).unwrap();
        assert!(summary.contains("\"status\": \"unstable\""), "{summary}");
    }
}

/// A polymer chain and a CNT whose material is 27× stiffer (the paper's
/// 40.5 vs 1.5 GPa) in one model: the stable dt is the CNT's own (bit for
/// bit, set at a CNT node) when they are apart, and at most each body's
/// own when interface bonds join them; the joined model runs stably at the
/// default dt with E(t)/E(0) inside the Verlet bound.
#[test]
fn cnt_27x_stiffer_than_the_polymer_sets_the_stable_dt() {
    // A chain along z beside a tube, or 1 nm from its wall (radius 1 nm).
    let scene = |fiber_x: f64| {
        let seed = common::seed_box([fiber_x, 0.0, 0.0], [1e-6; 3]);
        Scene::builder("cnt_and_chain")
            .domain(RegionSpec::box_nm([-20.0, -20.0, -1.0], [20.0, 20.0, 20.0]))
            .material(common::unbreakable("polymer", 1.5, 1200.0))
            .material(common::unbreakable("cnt", 40.5, 1300.0))
            .family(
                FamilySpec::straight("chain")
                    .material("polymer")
                    .nodes_per_fiber(8)
                    .spacing_nm(1.0)
                    .diameter_nm(1.0)
                    .direction([0.0, 0.0, 1.0])
                    .seed_region(seed),
            )
            .cnt(CntSpec::new("tube", "cnt", [0.0; 3], 6.0, 2.0, 1.0, 8))
            .bonds(BondsSpec {
                horizon_factor: 3.0,
                interface_distance_nm: 1.5,
                ..BondsSpec::default()
            })
            .with_run(common::steps(10))
    };
    let dt_of = |scene: SceneBuilder| {
        let m = common::model(scene);
        (m.stable_dt(), m)
    };
    let ((dt_cnt, _), _) = dt_of(scene(10.0).with(|s| s.families.clear()));
    let ((dt_poly, _), _) = dt_of(scene(10.0).with(|s| s.cnts.clear()));
    let ((dt_both, node), m) = dt_of(scene(10.0));
    eprintln!("stable dt: CNT alone {dt_cnt:e}, polymer alone {dt_poly:e}, both {dt_both:e} ns");
    assert!(dt_cnt < dt_poly, "the stiffer CNT has the smaller dt");
    assert_eq!(dt_both, dt_cnt, "apart, the CNT's dt is the model's");
    let node = node.unwrap();
    let body = &m.bodies[m.nodes.body[node] as usize];
    assert_eq!(
        body.kind,
        perinet::model::network::BodyKind::Cnt,
        "a CNT node sets it"
    );
    assert!(
        !m.bonds
            .iter()
            .any(|f| f.kind == perinet::model::BondKind::Interface),
        "no interface bonds 10 nm away"
    );
    // The chain 1 nm from the tube wall (radius 1 nm): interface bonds.
    let ((dt_joined, _), mj) = dt_of(scene(2.0));
    assert!(mj
        .bonds
        .iter()
        .any(|f| f.kind == perinet::model::BondKind::Interface));
    assert!(dt_joined <= dt_cnt && dt_joined <= dt_poly);
    let sc = built(scene(2.0).initial_velocity(InitialVelocitySpec::ramp(
        2,
        0.0,
        6.0,
        [0.0; 3],
        [0.5, 0.2, 1.0],
    )));
    let mut sim = Simulation::from_scene(&sc).unwrap();
    assert_eq!(sim.dt(), 0.7 * dt_joined);
    let worst = check_verlet_bounds(&mut sim, 20_000, 500, 1e-3);
    eprintln!("CNT + chain, 20,000 steps at 0.7 × stable: max |E/E0 − 1| = {worst:.4e}");
}

/// A family with waviness `sigma`: 5 fibers of 40 nodes along +x in a
/// 30 × 30 × 30 nm box, spacing 1 nm.
fn wavy(sigma: f64) -> Scene {
    let seed = RegionSpec::box_nm([1.0, -3.0, -3.0], [2.0, 3.0, 3.0]);
    Scene::builder("wavy")
        .domain(RegionSpec::box_nm([0.0, -15.0, -15.0], [30.0, 15.0, 15.0]))
        .material(MaterialSpec::new("m", 1.5, 1200.0))
        .family(FamilySpec {
            count: 5,
            sigma,
            ..FamilySpec::straight("f")
                .material("m")
                .nodes_per_fiber(40)
                .spacing_nm(1.0)
                .diameter_nm(0.5)
                .direction([1.0, 0.0, 0.0])
                .seed_region(seed)
        })
        .with_run(RunSpec {
            steps: Some(300),
            energy_every: 50,
            ..RunSpec::default()
        })
        .initial_velocity(InitialVelocitySpec::ramp(
            0,
            0.0,
            30.0,
            [0.0; 3],
            [20.0, 0.0, 0.0],
        ))
        .build()
        .unwrap()
}

/// σ = 0 gives straight fibers along d; σ = 2 and 5 (far beyond the
/// paper's 0.15–0.4) still terminate, every segment has the spacing, every
/// node is in the domain, the fibers are wavy, and 300 steps run with a
/// finite state and a finite energy.csv.
#[test]
fn sigma_zero_and_large_sigma_generate_valid_fibers_that_run() {
    for sigma in [0.0, 2.0, 5.0] {
        let sc = wavy(sigma);
        let t = Instant::now();
        let net = perinet::model::network::generate(&sc).unwrap();
        let gen_s = t.elapsed().as_secs_f64();
        assert_eq!(net.bodies.len(), 5);
        let pos = &net.nodes.position;
        let (mut cos_sum, mut segs) = (0.0, 0usize);
        for b in &net.bodies {
            assert!(b.len >= 1);
            for k in b.start..b.start + b.len {
                let p = pos[k];
                assert!(p.x >= 0.0 && p.x <= 30.0 && p.y.abs() <= 15.0 && p.z.abs() <= 15.0);
                if k + 1 < b.start + b.len {
                    let s = pos[k + 1] - p;
                    assert!(
                        (s.norm() - 1.0).abs() < 1e-12,
                        "σ = {sigma}: segment length {}",
                        s.norm()
                    );
                    if sigma == 0.0 {
                        assert!((s - Vec3::x()).norm() < 1e-12, "σ = 0: straight along x");
                    }
                    cos_sum += s.x / s.norm();
                    segs += 1;
                }
            }
        }
        let mean_cos = cos_sum / segs as f64;
        eprintln!(
            "σ = {sigma}: {} nodes, mean cos to d = {mean_cos:.3}, generated in {gen_s:.3} s",
            net.nodes.len()
        );
        if sigma == 0.0 {
            assert!((mean_cos - 1.0).abs() < 1e-12);
        } else {
            assert!(mean_cos < 0.9, "σ = {sigma} gives wavy fibers");
        }
        let (res, rows, _, _) = run_checked(&sc, &format!("sigma_{sigma}"));
        let s = res.unwrap();
        assert_eq!(s.status, "completed");
        assert_eq!(s.steps, 300);
        assert!(s.dt > 0.0 && s.stable_dt.is_finite());
        assert_eq!(rows.last().unwrap()[0], 300.0);
        let mut sim = Simulation::from_scene(&sc).unwrap();
        for _ in 0..300 {
            sim.step(false).unwrap();
        }
        assert_finite_state(&sim, &format!("σ = {sigma}"));
    }
}

/// A fiber of two nodes (one bond) oscillates at the Verlet frequency of
/// its one mode: ω = sqrt(2 c V / (ρ L)) (reduced mass ρV/2, bond force
/// V·cV·u/L), sampled by velocity Verlet as ω̃ = (2/Δt)·asin(ωΔt/2); its
/// extension stays within the invariant's bound u_max = v/(ω sqrt(1 − a)).
#[test]
fn two_node_fiber_oscillates_at_the_derived_frequency() {
    let model = common::model(chain(2));
    assert_eq!(model.bond_count(), 1);
    let f = &model.bonds[0];
    let p = f.params(0);
    // c V = 2E/(Δx m(m+1)) with m = min(3, nodes − 1) = 1, the partners
    // that exist (src/model/calibrate.rs): the bond has modulus E.
    let cv_hand = 2.0 * E_GPA / (1.0 * 2.0);
    assert!(
        (p.coef - cv_hand).abs() < 1e-12 * cv_hand,
        "coef {}",
        p.coef
    );
    let omega = (2.0 * p.coef * p.inv_len / RHO).sqrt();
    let stable = model.stable_dt().0;
    for ratio in [0.7, 0.1] {
        let mut scene = chain(2).initial_velocity(stretch_velocity(0.5, 1.0));
        if ratio != 0.7 {
            scene = scene.with(|s| s.run.dt_ns = Some(ratio * stable));
        }
        let mut sim = Simulation::from_scene(&built(scene)).unwrap();
        assert!((sim.dt() / stable - ratio).abs() < 1e-12);
        let dt = sim.dt();
        let v_rel = (sim.state().vel[1] - sim.state().vel[0]).x;
        assert!(v_rel > 0.4);
        let omega_num = 2.0 / dt * (omega * dt / 2.0).asin();
        let period = 2.0 * std::f64::consts::PI / omega_num;
        let steps = (2000.0 * period / dt) as u64;
        let a = (omega * dt / 2.0).powi(2);
        let u_bound = v_rel / (omega * (1.0 - a).sqrt());
        let ext = |s: &Simulation| (s.state().pos[1] - s.state().pos[0]).norm() - p.r0;
        let mut prev = ext(&sim);
        let mut crossings = Vec::new();
        let mut umax = 0.0f64;
        for k in 1..=steps {
            sim.step(false).unwrap();
            let u = ext(&sim);
            umax = umax.max(u.abs());
            if prev < 0.0 && u >= 0.0 {
                // upward zero crossing, linearly interpolated (ns)
                crossings.push((k as f64 - 1.0 + prev / (prev - u)) * dt);
            }
            prev = u;
        }
        assert_finite_state(&sim, "two-node fiber");
        let measured = (crossings.last().unwrap() - crossings[0]) / (crossings.len() - 1) as f64;
        let err = (measured / period - 1.0).abs();
        eprintln!(
            "dt = {ratio} × stable: period {measured:e} ns, Verlet {period:e} ns (rel. err. {err:.2e}), continuum {:e} ns, |u| max {umax:e} ≤ {u_bound:e} nm",
            2.0 * std::f64::consts::PI / omega
        );
        assert!(err < 1e-4, "period off by {err:e}");
        assert!(
            umax <= u_bound * (1.0 + 1e-9),
            "amplitude {umax} above {u_bound}"
        );
        assert!(umax >= 0.5 * v_rel / omega, "it oscillates");
    }
}

/// Two fibers (along x and along y) whose seeds are the same point (a
/// normal seed distribution of zero spread): with contact on and
/// crossovers decoupled, the contact force (whose direction falls back to a
/// fixed oblique one at zero distance) pushes them apart with no NaN; with
/// bonded crossovers the zero-length crossover bond holds them together,
/// again with no NaN.
#[test]
fn coincident_nodes_separate_under_contact_without_nan() {
    let fam = |name: &str, dir: [f64; 3]| FamilySpec {
        seed_distribution: SeedDistribution::Normal,
        seed_mean_nm: Some([0.0; 3]),
        seed_std_nm: Some([0.0; 3]),
        ..FamilySpec::straight(name)
            .material("m")
            .nodes_per_fiber(10)
            .spacing_nm(1.0)
            .diameter_nm(1.0)
            .direction(dir)
            .seed_region(RegionSpec::box_nm([-0.5; 3], [0.5; 3]))
    };
    for (kind, crossover) in [
        (Crossover::Decoupled, "decoupled"),
        (Crossover::Bonded, "bonded"),
    ] {
        let sc = Scene::builder("coincident")
            .domain(RegionSpec::box_nm([-2.0, -2.0, -2.0], [12.0, 12.0, 2.0]))
            .material(MaterialSpec::new("m", 1.5, 1200.0))
            .family(fam("x", [1.0, 0.0, 0.0]))
            .family(fam("y", [0.0, 1.0, 0.0]))
            .bonds(BondsSpec {
                crossover: kind,
                ..BondsSpec::default()
            })
            .contact(ContactSpec::default())
            .with_run(RunSpec {
                steps: Some(2000),
                energy_every: 100,
                ..RunSpec::default()
            })
            .build()
            .unwrap();
        let mut sim = Simulation::from_scene(&sc).unwrap();
        let (a, b) = (sim.model().bodies[0].start, sim.model().bodies[1].start);
        assert_eq!(
            sim.model().nodes.position[a],
            sim.model().nodes.position[b],
            "the seeds coincide exactly"
        );
        assert_eq!(sim.intact_bond(a, b), crossover == "bonded");
        for _ in 0..2000 {
            sim.step(false).unwrap();
        }
        assert_finite_state(&sim, crossover);
        let gap = (sim.state().pos[b] - sim.state().pos[a]).norm();
        eprintln!("crossover = {crossover}: seed nodes {gap:e} nm apart after 2000 steps");
        if crossover == "decoupled" {
            assert!(gap > 0.1, "contact separates them: gap {gap}");
        } else {
            assert!(gap < 0.1, "the crossover bond holds them: gap {gap}");
        }
        let (res, rows, header, _) = run_checked(&sc, &format!("coincident_{crossover}"));
        let s = res.unwrap();
        // It runs to its end; its ledger may fail (a status of its own).
        assert!(
            matches!(s.status.as_str(), "completed" | "energy_not_conserved"),
            "{}",
            s.status
        );
        let col = header.iter().position(|h| h == "total").unwrap();
        let (e0, e1) = (rows[0][col], rows.last().unwrap()[col]);
        let emax = rows.iter().map(|r| r[col]).fold(f64::MIN, f64::max);
        eprintln!(
            "crossover = {crossover}: {} broken bonds, total energy {e0:e} -> {e1:e} aJ (max {emax:e})",
            s.broken_bonds
        );
        // No energy is created: the overlap's contact energy turns into
        // motion, and breaking bonds only removes energy.
        assert!(emax <= e0 * 1.01 + 1e-12, "energy grew: {e0} -> {emax}");
        if crossover == "decoupled" {
            assert!(e0 > 0.0, "the overlap stores contact energy");
        }
    }
}

/// Two atoms of a LAMMPS data body at the same position would form a bond
/// of zero length (infinite stiffness, stable dt 0): a clear error naming
/// the data file and the atoms.
#[test]
fn duplicate_atoms_in_lammps_data_are_an_error() {
    let dir = common::tmp_path("duplicate_atoms");
    std::fs::create_dir_all(&dir).unwrap();
    let data = "LAMMPS data (perinet test)\n\n3 atoms\n1 atom types\n\n-1 5 xlo xhi\n-1 5 ylo yhi\n-1 5 zlo zhi\n\nAtoms # peri\n\n1 1 1.0 1.2e-3 0 0 0\n2 1 1.0 1.2e-3 1 0 0\n3 1 1.0 1.2e-3 1 0 0\n";
    std::fs::write(dir.join("dup.data"), data).unwrap();
    let sc = Scene::builder("dup")
        .material(MaterialSpec::new("m", 1.5, 1200.0))
        .with_run(RunSpec {
            duration_ns: Some(0.01),
            ..RunSpec::default()
        })
        .lammps_data(LammpsDataSpec::new("b", "dup.data", &["m"], 1.0))
        .base_dir(&dir)
        .build()
        .unwrap();
    match Simulation::from_scene(&sc) {
        Err(Error::Invalid {
            field,
            value,
            reason,
        }) => {
            assert_eq!(field, "lammps_data[0].path");
            assert!(value.contains("dup.data"), "{value}");
            assert!(reason.contains("atoms 2 and 3"), "{reason}");
        }
        Err(e) => panic!("wrong error: {e}"),
        Ok(s) => panic!("accepted, with stable dt {:e}", s.stable_dt()),
    }
}

/// A grip pulled at 3 × the wave speed sqrt(E/ρ): every bond from the grip
/// into the chain breaks in the first step (the grip moves ~3.8 nm per
/// step), no other bond breaks, the rest of the chain stays at rest, and
/// the run completes with a finite energy.csv.
#[test]
fn grip_faster_than_the_wave_speed_breaks_the_bonds_at_the_grip() {
    let wave = (E_GPA / RHO).sqrt(); // nm/ns
    let v = 3.0 * wave;
    let n = 20;
    let sc = built(
        chain(n)
            .with(|s| {
                s.materials[0].critical_stretch = 0.3;
                s.run.steps = Some(200);
                s.run.energy_every = 20;
            })
            .boundary(BoundarySpec::fixed(
                "left",
                RegionSpec::box_nm([-0.5; 3], [1.5, 0.5, 0.5]),
            ))
            .boundary(BoundarySpec::velocity(
                "grip",
                RegionSpec::box_nm([17.5, -0.5, -0.5], [19.5, 0.5, 0.5]),
                [v, 0.0, 0.0],
            )),
    );
    let mut sim = Simulation::from_scene(&sc).unwrap();
    let grip: Vec<usize> = sim.bcs().constraints[1]
        .nodes
        .iter()
        .map(|&i| i as usize)
        .collect();
    assert_eq!(grip, vec![18, 19]);
    assert!(
        v * sim.dt() > 3.0,
        "the grip moves {} nm per step",
        v * sim.dt()
    );
    for _ in 0..200 {
        sim.step(false).unwrap();
    }
    assert_finite_state(&sim, "fast grip");
    let m = sim.model();
    let mut crossing = 0;
    for i in 0..n {
        for j in i + 1..n {
            if let Some((f, b)) = m.bond_entry(i, j) {
                let across = grip.contains(&j) && !grip.contains(&i);
                assert_eq!(sim.bonds().is_broken(f, b), across, "bond {i}-{j}");
                crossing += across as usize;
            }
        }
    }
    assert!(crossing > 0);
    assert_eq!(sim.broken_count(), crossing);
    for i in 0..18 {
        assert_eq!(
            sim.state().vel[i],
            Vec3::zeros(),
            "node {i} never felt the grip"
        );
    }
    let (res, rows, header, _) = run_checked(&sc, "fast_grip");
    // It runs to its end; its ledger may fail (a status of its own).
    let status = res.unwrap().status;
    assert!(
        matches!(status.as_str(), "completed" | "energy_not_conserved"),
        "{status}"
    );
    let col = header.iter().position(|h| h == "broken_bonds").unwrap();
    assert_eq!(rows.last().unwrap()[col], crossing as f64);
}

/// s0 = 1e-12: every bond of a stretching chain breaks in the first step,
/// every node's damage is 1, the nodes then fly apart freely
/// (x = x0 + v t), and energy.csv stays finite.
#[test]
fn critical_stretch_near_zero_breaks_everything_at_once() {
    let sc = built(
        chain(10)
            .initial_velocity(stretch_velocity(10.0, 9.0))
            .with(|s| {
                s.materials[0].critical_stretch = 1e-12;
                s.run.steps = Some(100);
            }),
    );
    let mut sim = Simulation::from_scene(&sc).unwrap();
    let bonds = sim.model().bond_count();
    assert_eq!(bonds, 9 + 8 + 7);
    let v0 = sim.state().vel.clone();
    sim.step(false).unwrap();
    assert_eq!(sim.broken_count(), bonds, "all break in step 1");
    assert!(sim.damage().iter().all(|&d| d == 1.0));
    for _ in 1..100 {
        sim.step(false).unwrap();
    }
    assert_finite_state(&sim, "s0 = 1e-12");
    let t = sim.time();
    for (i, v) in v0.iter().enumerate() {
        let want = sim.model().nodes.position[i] + v * t;
        assert!(
            (sim.state().pos[i] - want).norm() < 1e-12,
            "node {i} flies freely"
        );
    }
    let (res, rows, header, _) = run_checked(&sc, "s0_tiny");
    assert_eq!(res.unwrap().broken_bonds, bonds);
    let col = header.iter().position(|h| h == "damage_mean").unwrap();
    assert_eq!(rows.last().unwrap()[col], 1.0);
}

/// s0 = inf (TOML `inf`): a chain pulled to twice its length keeps every
/// bond, and energy.csv stays finite.
#[test]
fn critical_stretch_inf_never_breaks_under_a_large_stretch() {
    let n = 10;
    let stable = chain_stable_dt(n);
    let steps = 5000u64;
    let dt = 0.7 * stable;
    let v = 9.0 / (steps as f64 * dt); // the grip moves one chain length
    let sc = built(
        chain(n)
            .with(|s| {
                s.run.steps = Some(steps);
                s.run.energy_every = 500;
            })
            .boundary(BoundarySpec::fixed(
                "left",
                RegionSpec::box_nm([-0.5; 3], [0.5; 3]),
            ))
            .boundary(BoundarySpec::velocity(
                "grip",
                RegionSpec::box_nm([8.5, -0.5, -0.5], [9.5, 0.5, 0.5]),
                [v, 0.0, 0.0],
            )),
    );
    assert_eq!(sc.materials[0].critical_stretch, f64::INFINITY);
    let mut sim = Simulation::from_scene(&sc).unwrap();
    for _ in 0..steps {
        sim.step(false).unwrap();
    }
    assert_finite_state(&sim, "s0 = inf");
    assert_eq!(sim.broken_count(), 0);
    let stretch = (sim.state().pos[9] - sim.state().pos[0]).norm() / 9.0 - 1.0;
    assert!(stretch > 0.9, "overall stretch {stretch}");
    let (res, _, _, _) = run_checked(&sc, "s0_inf");
    assert_eq!(res.unwrap().broken_bonds, 0);
}

/// A family of zero fibers is rejected, naming `families[i].count`: as
/// `nodes_per_fiber = 0`, block counts of 0 and CNT rings of < 3 nodes are;
/// an empty family is a mistake (remove the family to have none), and an
/// empty scene would otherwise run "completed" on zero nodes.
#[test]
fn empty_family_is_an_error_naming_the_count() {
    match chain(5).with(|s| s.families[0].count = 0).build() {
        Err(Error::Invalid { field, value, .. }) => {
            assert_eq!(field, "families[0].count");
            assert_eq!(value, "0");
        }
        other => panic!("expected families[0].count to be refused, got {other:?}"),
    }
}

/// A horizon below the node spacing (`horizon_factor` < 1) forms no bond
/// inside any fiber, tube or block (and the crossover bonds that would still
/// form have zero stiffness): rejected, naming `bonds.horizon_factor`.
/// horizon_factor = 1 is the smallest accepted (nearest neighbours only).
#[test]
fn horizon_below_the_spacing_is_an_error_naming_the_field() {
    for scene in [chain(5), block([3, 3, 3])] {
        for hf in ["0.5", "0.999"] {
            let h: f64 = hf.parse().unwrap();
            match scene.clone().with(|s| s.bonds.horizon_factor = h).build() {
                Err(Error::Invalid { field, value, .. }) => {
                    assert_eq!(field, "bonds.horizon_factor");
                    assert_eq!(value, hf);
                }
                other => panic!("horizon_factor {hf} accepted: {:?}", other.map(|s| s.bonds)),
            }
        }
    }
    let m = common::model(chain(5).with(|s| s.bonds.horizon_factor = 1.0));
    assert_eq!(m.bond_count(), 4, "fiber: nearest neighbours");
    let m = common::model(block([3, 3, 3]).with(|s| s.bonds.horizon_factor = 1.0));
    assert_eq!(
        m.bond_count(),
        3 * 2 * 3 * 3,
        "block: the 54 nearest-neighbour pairs"
    );
}

/// One million steps of a 3-node chain at the default dt: E(t)/E(0) inside
/// the Verlet bound and the invariant kept to 1e-9 (wall time printed).
#[test]
fn million_steps_on_a_small_chain_keep_energy_bounded() {
    let mut sim = Simulation::from_scene(&built(
        chain(3).initial_velocity(stretch_velocity(1.0, 2.0)),
    ))
    .unwrap();
    let t = Instant::now();
    let worst = check_verlet_bounds(&mut sim, 1_000_000, 10_000, 1e-9);
    let wall = t.elapsed().as_secs_f64();
    eprintln!(
        "3-node chain: 1e6 steps in {wall:.3} s ({:.0} ns/step), max |E/E0 − 1| = {worst:.4e}",
        wall * 1e9 / 1e6
    );
    assert_eq!(sim.state().step, 1_000_000);
}

/// A horizon beyond a fiber's length adds no partners: horizons 19 and 20
/// on a 20-node fiber give the same bonds and the same time step (the
/// chain is calibrated on min(m, nodes − 1) partners).
#[test]
fn horizon_beyond_the_fiber_changes_neither_bonds_nor_dt() {
    let scene = |h: f64| built(common::chain_with(20, E_GPA, common::RHO_KG_PER_M3, h));
    let (a, b) = (scene(19.0), scene(20.0));
    let (ma, mb) = (
        Model::from_scene(&a).unwrap(),
        Model::from_scene(&b).unwrap(),
    );
    assert_eq!(ma.bond_count(), 20 * 19 / 2);
    assert_eq!(ma.bond_count(), mb.bond_count());
    assert_eq!(ma.stable_dt().0, mb.stable_dt().0, "stable dt at 19 and 20");
    let (sa, sb) = (
        Simulation::from_scene(&a).unwrap(),
        Simulation::from_scene(&b).unwrap(),
    );
    assert_eq!(sa.dt(), sb.dt(), "run dt at 19 and 20");
}
