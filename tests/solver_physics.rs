//! Physics of the PMB solver against values derived by hand.
//!
//! Conventions (src/physics/forces/bond.rs, src/model/calibrate.rs): the force
//! density on node i from partner j is f_ij = c·s·V_j·e_ij with
//! s = (|y_j − y_i| − |ξ|)/|ξ| and e_ij = (y_j − y_i)/|y_j − y_i|; node i
//! carries the energy V_i·Σ_j ¼·c·V_j·s²·|ξ|. A straight chain of spacing
//! Δx, cross-section A and m partners each side has c = 2E/(A·Δx²·m(m+1)).
//!
//! Most tests use a straight fiber of spacing Δx = 1 nm and diameter
//! d = 1 nm (A = π/4 nm², V = A·Δx = π/4 nm³) of a material with E = 2 GPa,
//! and m = 3. Then c = 2·2/((π/4)·1·12) = 4/(3π) GPa/nm² and c·V = 1/3
//! GPa/nm exactly, which keeps the hand values short.

use perinet::base::geometry::Vec3;
use perinet::input::scene::{
    BoundarySpec, BreakRule, InitialVelocitySpec, RegionSpec, Scene, SceneBuilder,
};
use perinet::io::run::{self, RunOptions};
use perinet::model::calibrate::{micromodulus_1d, micromodulus_3d};
use perinet::model::{BondKind, Model};
use perinet::sim::Simulation;
use perinet::Error;
use std::f64::consts::PI;

mod common;
use common::{
    assert_vec_close, block, bond_eval as eval, chain, manifest, sets, tmp_path, E_GPA as E, RHO,
};

/// A chain scene ([`chain`], changed by the caller), checked to hold all
/// its nodes.
fn chain_scene(chain: SceneBuilder) -> Scene {
    let sc = chain.build().unwrap();
    let model = Model::from_scene(&sc).unwrap();
    assert_eq!(
        model.len(),
        sc.families[0].nodes_per_fiber,
        "the chain has all its nodes"
    );
    sc
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(f64::MIN_POSITIVE)
}

/// Hand formula of one pair: (force density on i from j, energy of i
/// from this bond), with c·V_j = cv and node volume vi.
fn pair(yi: Vec3, yj: Vec3, xi: Vec3, xj: Vec3, cv: f64, vi: f64) -> (Vec3, f64) {
    let r0 = (xj - xi).norm();
    let d = yj - yi;
    let r = d.norm();
    let s = (r - r0) / r0;
    (d / r * (cv * s), vi * 0.25 * cv * s * s * r0)
}

#[test]
fn chain_micromodulus_is_the_hand_formula_and_calibrates_energy_density() {
    // c = 2E/(A Δx² m(m+1)); for m = 1..4 with E = 2, A = π/4, Δx = 1:
    // m = 1: 8/π; m = 2: 8/(3π); m = 3: 4/(3π); m = 4: 4/(5π).
    let hand = [
        8.0 / PI,
        8.0 / (3.0 * PI),
        4.0 / (3.0 * PI),
        4.0 / (5.0 * PI),
    ];
    for (k, &c_hand) in hand.iter().enumerate() {
        let m = k + 1;
        let sc = chain_scene(chain(12).with(|s| s.bonds.horizon_factor = m as f64));
        let model = Model::from_scene(&sc).unwrap();
        let area = PI / 4.0;
        let formula = 2.0 * E / (area * 1.0 * (m * (m + 1)) as f64);
        assert!(rel(formula, c_hand) < 1e-14);
        let c = model.body_micromodulus[0];
        assert!(rel(c, c_hand) < 1e-12, "m = {m}: c = {c}, hand {c_hand}");
        // Every entry's coefficient is c·V_j = c·π/4 = 2E/(Δx m(m+1)).
        let fam = &model.bonds[0];
        assert_eq!(fam.kind, BondKind::Fiber);
        let cv = 2.0 * E / (m * (m + 1)) as f64;
        for coef in (0..fam.entries()).map(|b| fam.coef(b)) {
            assert!(rel(coef, cv) < 1e-12, "coef {coef} vs {cv}");
        }
        // An interior node has 2m partners.
        assert_eq!(fam.row_range(6).len(), 2 * m);
        // The general 1-D calibration on the interior node's partners
        // gives the same c.
        let x = &model.nodes.position;
        let partners: Vec<(Vec3, f64)> = fam
            .row_range(6)
            .map(|b| {
                let j = fam.partner(b) as usize;
                (x[j] - x[6], model.nodes.volume[j])
            })
            .collect();
        let c1 = micromodulus_1d(E, &partners, &Vec3::x());
        assert!(rel(c1, c_hand) < 1e-12, "micromodulus_1d {c1} vs {c_hand}");
        // Calibration: under uniform strain ε an interior node stores the
        // energy density ½Eε² (W_i/V_i = Σ_j ¼ c V_j ε² |ξ_j|
        // = ¼ c A Δx ε² Δx·2·m(m+1)/2 = ½ E ε²).
        let eps = 1e-3;
        let pos: Vec<Vec3> = x.iter().map(|p| p * (1.0 + eps)).collect();
        let (_, e) = eval(&model, &pos);
        let w = e[6] / model.nodes.volume[6];
        assert!(
            rel(w, 0.5 * E * eps * eps) < 1e-9,
            "m = {m}: energy density {w} vs {}",
            0.5 * E * eps * eps
        );
    }
}

#[test]
fn two_node_force_and_energy_match_hand_values() {
    let sc = chain_scene(chain(2));
    let mut sim = Simulation::from_scene(&sc).unwrap();
    let model = sim.model();
    assert_eq!(model.bonds.len(), 1);
    assert_eq!(model.bond_count(), 1);
    let x = model.nodes.position.clone();
    let v = PI / 4.0;
    assert!(rel(model.nodes.volume[0], v) < 1e-15);
    // One partner exists (m = min(3, nodes − 1) = 1): c = 2E/(A·1·2) = 8/π,
    // c·V = 2.
    let c = model.body_micromodulus[0];
    assert!(rel(c, 8.0 / PI) < 1e-12);

    // (a) Axial stretch of node 1 by 0.01 nm: s = 0.01, e_01 = +x.
    // f_0 = c·s·V_1·e = 2(0.01) x̂ = 0.02 x̂, f_1 = −f_0.
    // Energy of each node: V·¼·c·V·s²·r0 = (π/4)(1/4)(2)(1e-4)(1)
    // = π/8·1e-4; total π/4·1e-4 = 7.85398…e-5 aJ.
    let mut pos = x.clone();
    pos[1].x += 0.01;
    let s = ((pos[1] - pos[0]).norm() - (x[1] - x[0]).norm()) / (x[1] - x[0]).norm();
    assert!(rel(s, 0.01) < 1e-9);
    let (f, e) = eval(model, &pos);
    assert!(rel(f[0].x, 2.0 * s) < 1e-12, "f0 = {:?}", f[0]);
    assert!(rel(f[0].x, 0.02) < 1e-9);
    assert!(f[0].y.abs() < 1e-12 * f[0].x && f[0].z.abs() < 1e-12 * f[0].x);
    assert_vec_close(&f[1], &(-f[0]), 1e-15, "f1 = -f0");
    let e_hand = v * 0.25 * (c * v) * s * s * 1.0;
    assert!(rel(e[0], e_hand) < 1e-12 && rel(e[1], e_hand) < 1e-12);
    assert!(rel(e[0] + e[1], PI / 4.0 * 1e-4) < 1e-9);
    // The same through the simulation's energy evaluation.
    sim.positions_mut().copy_from_slice(&pos);
    let en = sim.refresh_energies();
    assert!(rel(en.strain, e[0] + e[1]) < 1e-14, "{}", en.strain);
    assert_eq!(en.kinetic, 0.0);

    // (b) A general displacement of both nodes.
    let mut pos = x.clone();
    pos[0] += Vec3::new(-0.01, 0.005, 0.0);
    pos[1] += Vec3::new(0.02, -0.03, 0.015);
    let (f, e) = eval(sim.model(), &pos);
    let cv = 2.0;
    let (f0, e0) = pair(pos[0], pos[1], x[0], x[1], cv, v);
    let (f1, e1) = pair(pos[1], pos[0], x[1], x[0], cv, v);
    assert_vec_close(&f[0], &f0, 1e-12, "f0");
    assert_vec_close(&f[1], &f1, 1e-12, "f1");
    assert!(rel(e[0], e0) < 1e-12 && rel(e[1], e1) < 1e-12);
    // Compression: the force pushes apart.
    let mut pos = x.clone();
    pos[1].x -= 0.02;
    let (f, _) = eval(sim.model(), &pos);
    assert!(rel(f[0].x, -0.04) < 1e-9, "{:?}", f[0]);
}

#[test]
fn three_node_force_and_energy_match_hand_values() {
    let sc = chain_scene(chain(3));
    let model = Model::from_scene(&sc).unwrap();
    // m = 3 ≥ 2: all three pairs are bonded (r0 = 1, 2, 1), calibrated on
    // the two partners that exist (min(m, nodes − 1) = 2): every entry
    // with c·V_j = 2E/(Δx·2·3) = 2/3.
    assert_eq!(model.bond_count(), 3);
    let x = model.nodes.position.clone();
    let v = PI / 4.0;
    let u = [
        Vec3::new(0.003, -0.002, 0.001),
        Vec3::new(-0.004, 0.006, -0.002),
        Vec3::new(0.011, 0.001, 0.004),
    ];
    let pos: Vec<Vec3> = x.iter().zip(&u).map(|(a, b)| a + b).collect();
    let (f, e) = eval(&model, &pos);
    for i in 0..3 {
        let mut fh = Vec3::zeros();
        let mut eh = 0.0;
        for j in 0..3 {
            if j != i {
                let (fp, ep) = pair(pos[i], pos[j], x[i], x[j], 2.0 / 3.0, v);
                fh += fp;
                eh += ep;
            }
        }
        assert_vec_close(&f[i], &fh, 1e-12, &format!("f{i}"));
        assert!(rel(e[i], eh) < 1e-12, "e{i}: {} vs {eh}", e[i]);
    }
    // A concrete hand number: pure axial strain ε = 1e-3 on the 3-node
    // chain. Node 0: bonds to 1 (s = ε) and 2 (s = ε), both along +x:
    // f_0 = 2·(2/3)·ε = 1.333e-3; node 1: partners on both sides cancel;
    // energy: node 0: V·¼·(2/3)·ε²·(1 + 2) = (π/4)·½·ε² = π/8·1e-6.
    let pos: Vec<Vec3> = x.iter().map(|p| p * 1.001).collect();
    let (f, e) = eval(&model, &pos);
    assert!(rel(f[0].x, 4.0e-3 / 3.0) < 1e-9, "{:?}", f[0]);
    assert!(f[1].norm() < 1e-12 * f[0].norm(), "{:?}", f[1]);
    assert!(rel(e[0], PI / 8.0 * 1e-6) < 1e-9, "{}", e[0]);
    assert!(rel(e[1], 0.25 * v * (2.0 / 3.0) * 1e-6 * 2.0) < 1e-9);
}

#[test]
fn momentum_is_conserved_without_boundaries() {
    // A small random network (4 + 4 wavy fibers with crossover bonds),
    // a non-uniform initial velocity in all three components, positions
    // perturbed by up to 0.05 nm; no boundary conditions. Pairwise forces
    // are equal and opposite (V_i·c·V_j·s·e_ij = −V_j·c·V_i·s·e_ji), so
    // P = Σ ρ V v changes only by round-off.
    let sc = Scene::from_file(
        &manifest("scenes/membrane.toml"),
        &sets(&[
            "families.0.count=4",
            "families.1.count=4",
            "bonds={ crossover_distance_nm = 4.0 }",
            "initial_velocity={ axis = 0, from_nm = -100.0, to_nm = 100.0, velocity_from = [-30.0, 10.0, 5.0], velocity_to = [20.0, -15.0, 8.0] }",
        ]),
    )
    .unwrap();
    let mut sim = Simulation::from_scene(&sc).unwrap();
    assert!(sim.bcs().constraints.is_empty());
    let n = sim.model().len();
    assert!(n > 400);
    assert!(sim
        .model()
        .bonds
        .iter()
        .any(|f| f.kind == BondKind::Crossover));
    let mut seed = 0x2545_f491_4f6c_dd1du64;
    let mut rnd = || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    for p in sim.positions_mut().iter_mut() {
        *p += Vec3::new(rnd(), rnd(), rnd()) * 0.1;
    }
    let momentum = |sim: &Simulation| {
        let m = &sim.model().nodes;
        let mut p = Vec3::zeros();
        let mut scale = 0.0;
        for i in 0..m.len() {
            let w = m.density[i] * m.volume[i];
            p += sim.state().vel[i] * w;
            scale += w * sim.state().vel[i].norm();
        }
        (p, scale)
    };
    let (p0, s0) = momentum(&sim);
    let mut worst = 0.0f64;
    for k in 0..300 {
        sim.step(false).unwrap();
        if k % 10 == 9 {
            let (p, s) = momentum(&sim);
            worst = worst.max((p - p0).norm() / s.max(s0));
        }
    }
    // The motion is real (velocities changed), so the check is not empty.
    let moved: f64 = (0..n)
        .map(|i| (sim.state().pos[i] - sim.model().nodes.position[i]).norm())
        .fold(0.0, f64::max);
    assert!(moved > 0.1, "nodes moved {moved}");
    eprintln!("momentum: max |P(t) - P(0)| / Σ ρV|v| = {worst:e} over 300 steps");
    assert!(worst < 1e-12, "momentum drift {worst:e}");
}

#[test]
fn rigid_motions_give_no_bond_force() {
    // Under y = R·X + t every |y_j − y_i| = |ξ|, so s = 0 and f = 0; in
    // floating point |y_j − y_i| carries an error of a few ulps of the
    // coordinates (|X| + |t| ≲ 200 nm here: ~1e-13 nm), i.e. a stretch of
    // ≲ 1e-13/r0. The force of a uniform 1e-3 strain, F_i = 1e-3·Σ_j coef,
    // is the reference; round-off stays below 1e-8 of it for bonds longer
    // than ~1e-2 nm (checked below with the shortest bond's margin).
    let cases: Vec<(Scene, &str)> = vec![
        (
            Scene::from_file(
                &manifest("scenes/membrane.toml"),
                &sets(&["families.0.count=4", "families.1.count=4"]),
            )
            .unwrap(),
            "membrane",
        ),
        (block([5, 5, 5]).build().unwrap(), "block"),
    ];
    let axis = nalgebra::Unit::new_normalize(nalgebra::Vector3::new(0.3, -0.5, 0.8));
    let rot = nalgebra::Rotation3::from_axis_angle(&axis, 0.7);
    let t = Vec3::new(30.0, -40.0, 50.0);
    for (sc, name) in cases {
        let model = Model::from_scene(&sc).unwrap();
        let x = model.nodes.position.clone();
        let r0min = model
            .bonds
            .iter()
            .flat_map(|f| (0..f.entries()).map(move |b| f.r0(b)))
            .fold(f64::INFINITY, f64::min);
        let fref: Vec<f64> = (0..model.len())
            .map(|i| {
                model
                    .bonds
                    .iter()
                    .map(|f| f.row_range(i).map(|b| f.coef(b)).sum::<f64>())
                    .sum::<f64>()
                    * 1e-3
            })
            .collect();
        let fref_max = fref.iter().copied().fold(0.0, f64::max);
        assert!(fref_max > 0.0);
        // Round-off bound: stretch ≤ 8 ε_mach·(|X|max + |t|)/r0min.
        let lmax = x.iter().map(|p| p.norm()).fold(0.0, f64::max) + t.norm();
        let s_round = 8.0 * f64::EPSILON * lmax / r0min;
        for (motion, pos) in [
            (
                "translation",
                x.iter().map(|p| p + t).collect::<Vec<Vec3>>(),
            ),
            ("rotation", x.iter().map(|p| rot * p).collect()),
            (
                "rotation+translation",
                x.iter().map(|p| rot * p + t).collect(),
            ),
        ] {
            let (f, e) = eval(&model, &pos);
            let worst = f.iter().map(|v| v.norm()).fold(0.0, f64::max) / fref_max;
            let energy: f64 = e.iter().sum();
            eprintln!(
                "{name} {motion}: max |f| / f(1e-3 strain) = {worst:e} (bound {:e}), energy {energy:e}",
                s_round / 1e-3
            );
            assert!(worst <= s_round / 1e-3, "{name} {motion}: {worst:e}");
            assert!(worst < 1e-8, "{name} {motion}: {worst:e}");
            // The control: a 1e-3 stretch does give forces of that size.
            let stretched: Vec<Vec3> = pos.iter().map(|p| p * 1.001).collect();
            let (fs, _) = eval(&model, &stretched);
            let fs_max = fs.iter().map(|v| v.norm()).fold(0.0, f64::max);
            assert!(fs_max > 0.01 * fref_max, "{name}: control force {fs_max}");
        }
    }
}

/// Max |E(t) − E(0)| (and the max of E(t) − E(0) − q²·strain(t)) over a
/// run of duration `steps0·dt0` of the block with a given dt, energies
/// sampled at the same physical times (every `steps0/1000` steps of dt0).
fn energy_drift(dt: f64, dt0: f64, steps0: u64, stable: f64) -> (f64, f64, f64, f64) {
    let k = (dt0 / dt).round() as u64;
    let sc = block([6, 6, 6])
        .with(|s| s.run.dt_ns = Some(dt))
        .initial_velocity(InitialVelocitySpec::ramp(
            0,
            0.0,
            5.0,
            [-1.0, 0.3, 0.0],
            [1.0, 0.0, -0.2],
        ))
        .build()
        .unwrap();
    let mut sim = Simulation::from_scene(&sc).unwrap();
    assert_eq!(sim.dt(), dt);
    let e0 = sim.refresh_energies();
    assert_eq!(e0.strain, 0.0, "starts at the reference configuration");
    let q2 = (dt / stable).powi(2);
    let mut worst = 0.0f64;
    let mut excess = f64::NEG_INFINITY;
    let mut below = 0.0f64;
    let mut strain_max = 0.0f64;
    let every = (steps0 / 1000) * k;
    for n in 1..=steps0 * k {
        let want = n.is_multiple_of(every);
        if let Some(e) = sim.step(want).unwrap() {
            let d = e.total - e0.total;
            worst = worst.max(d.abs());
            excess = excess.max(d - q2 * e.strain);
            below = below.min(d);
            strain_max = strain_max.max(e.strain);
        }
    }
    assert!(strain_max > 0.1 * e0.total, "energy is exchanged");
    (
        worst / e0.total,
        excess / e0.total,
        below / e0.total,
        e0.total,
    )
}

#[test]
fn energy_is_conserved_and_drift_scales_as_dt_squared() {
    // Bound (velocity Verlet on the linearised system, mode by mode): with
    // q = ω·dt/2 the map conserves exactly I = ½v² + ½ω²(1 − q²)x², so
    // H − I = q²·(½ω²x²) = q²·PE. The run starts at x = 0 (reference
    // configuration, all energy kinetic), so H(0) = I and
    // 0 ≤ H(t) − H(0) = Σ_k q_k²·PE_k(t) ≤ q_max²·strain(t).
    // The stable dt of Silling & Askari is dt_s = sqrt(2ρ/Σ V_j c/|ξ|)
    // = 2/ω_G, with ω_G the Gershgorin bound of the stiffness, so
    // q_max ≤ dt/dt_s: at dt = dt_s/2 the energy error is at most ¼ of the
    // strain energy at that instant (¼·max strain over the run), and it is
    // O(dt²): halving dt divides it by 4 (log2 ratio 2).
    let probe = common::model(block([6, 6, 6]));
    let (stable, _) = probe.stable_dt();
    let dt0 = 0.5 * stable;
    let steps0 = 10_000;
    let mut drifts = Vec::new();
    for div in [1.0, 2.0, 4.0] {
        let dt = dt0 / div;
        let (worst, excess, below, e0) = energy_drift(dt, dt0, steps0, stable);
        eprintln!(
            "dt = dt_s/{}: max |E(t)-E(0)|/E(0) = {worst:e}; max (ΔE − q²·strain)/E(0) = {excess:e}; min ΔE/E(0) = {below:e} (E(0) = {e0:e} aJ)",
            2.0 * div
        );
        // Shadow-Hamiltonian bound, with 1e-9·E(0) for round-off and the
        // geometric nonlinearity (strains ~1e-3).
        assert!(excess <= 1e-9, "ΔE exceeds q²·strain by {excess:e}·E(0)");
        assert!(below >= -1e-9, "ΔE below 0 by {below:e}·E(0)");
        assert!(worst < 0.25, "{worst}");
        drifts.push(worst);
    }
    for w in drifts.windows(2) {
        let order = (w[0] / w[1]).log2();
        eprintln!("log2 drift ratio = {order:.4}");
        assert!((order - 2.0).abs() <= 0.3, "drift ratio log2 = {order}");
    }
}

#[test]
fn static_tension_of_a_straight_fiber_gives_youngs_modulus() {
    // Uniform strain ε of a straight chain, y = (1 + ε)X. The net force on
    // the first k nodes (k ≥ m, k ≤ N − m) is the sum over bonds crossing
    // the cut between node k−1 and k (pairs inside cancel): m(m+1)/2 bonds,
    // each pulling with c·s·V² = c·ε·A²Δx², so
    // F = c ε A² Δx² m(m+1)/2 = E A ε with c = 2E/(A Δx² m(m+1)).
    let eps = 1e-4;
    let n = 30;
    let area = PI / 4.0;
    for m in [1usize, 2, 3, 4] {
        let sc = chain_scene(chain(n).with(|s| s.bonds.horizon_factor = m as f64));
        let model = Model::from_scene(&sc).unwrap();
        let x0 = model.nodes.position[0];
        let pos: Vec<Vec3> = model
            .nodes
            .position
            .iter()
            .map(|p| x0 + (p - x0) * (1.0 + eps))
            .collect();
        let (f, _) = eval(&model, &pos);
        for k in [m, m + 1, n / 2, n - m] {
            let fk: Vec3 = (0..k).map(|i| f[i] * model.nodes.volume[i]).sum();
            let modulus = fk.x / (area * eps);
            assert!(
                rel(modulus, E) < 1e-9,
                "m = {m}, first {k} nodes: F/(Aε) = {modulus}, E = {E}"
            );
            assert!(fk.y.abs() + fk.z.abs() < 1e-12 * fk.x);
        }
        // The whole chain is in equilibrium.
        let total: Vec3 = (0..n).map(|i| f[i] * model.nodes.volume[i]).sum();
        assert!(total.norm() < 1e-12 * E * area * eps, "{total:?}");
    }
}

/// The bond sums of [`block_under_uniaxial_strain_effective_modulus`] over
/// the bonds ξ = Δx(a, b, c), a > 0, |ξ| ≤ 3Δx of an n³ block strained by
/// ε along x: (Σ a cos³θ, the exact weights a·s·(a(1+ε)/r)/ε times the
/// block's share (n − |b|)(n − |c|)/n², the exact weights alone).
fn uniaxial_strain_sums(n: usize, eps: f64) -> (f64, f64, f64) {
    let (mut bulk, mut block, mut bulk_exact) = (0.0, 0.0, 0.0);
    for a in 1i64..=3 {
        for b in -3i64..=3 {
            for cc in -3i64..=3 {
                let r2 = a * a + b * b + cc * cc;
                if r2 > 9 {
                    continue;
                }
                let l0 = (r2 as f64).sqrt();
                let cos = a as f64 / l0;
                // Linearised weight a·cos³θ (bulk, reported) and the exact
                // one of the strained bond, a·s·(a(1+ε)/r)/ε (checked to
                // 1e-9; the two differ by O(ε)).
                bulk += a as f64 * cos.powi(3);
                let ax = a as f64 * (1.0 + eps);
                let r = (ax * ax + (b * b + cc * cc) as f64).sqrt();
                let s = (r - l0) / l0;
                let w = a as f64 * s * (ax / r) / eps;
                block += w * ((n as i64 - b.abs()) * (n as i64 - cc.abs())) as f64 / (n * n) as f64;
                bulk_exact += w;
            }
        }
    }
    (bulk, block, bulk_exact)
}

#[test]
fn block_under_uniaxial_strain_effective_modulus() {
    // A simple-cubic block N³ (Δx = 1, δ = 3Δx, c = 12E/(πδ⁴)) under
    // uniaxial strain y = X + ε X_x e_x. A bond ξ = Δx(a, b, c) has
    // s = ε cos²θ (cos θ = a/|ξ|); its x-force on the left node is
    // c·s·V²·cos θ = c ε V² cos³θ. Across a plane between two lattice
    // planes, each column pair (column, column + (b, c)) has a pairs of
    // nodes crossing it (the plane is more than δ from both x ends), and
    // the block has (N − |b|)(N − |c|) such column pairs. So
    //   F = c ε V² Σ_{a>0, |ξ|≤δ} a cos³θ (N − |b|)(N − |c|),
    // and the infinite lattice (per column, area Δx²) has
    //   M_bulk = F/(Δx² ε) = c Δx⁴ Σ_{a>0} a cos³θ.
    // The continuum PMB (ν = 1/4) has M = λ + 2μ = 1.2E under uniaxial
    // strain; the discrete sum without partial volumes differs from that
    // integral, and the finite block is softer still: columns within δ of
    // a lateral face miss bonds (the surface effect), by the factor
    // (N − |b|)(N − |c|)/N² per bond direction.
    let n = 12usize;
    let eps = 1e-4;
    let sc = block([n, n, n]).build().unwrap();
    let model = Model::from_scene(&sc).unwrap();
    assert_eq!(model.len(), n * n * n);
    let c = model.body_micromodulus[0];
    assert!(rel(c, micromodulus_3d(E, 3.0)) < 1e-15);
    assert!(rel(c, 12.0 * E / (PI * 81.0)) < 1e-12);
    let (bulk, block, bulk_exact) = uniaxial_strain_sums(n, eps);
    let m_bulk = c * bulk;
    let m_block = c * block;
    let x = &model.nodes.position;
    let pos: Vec<Vec3> = x
        .iter()
        .map(|p| p + Vec3::new(eps * p.x, 0.0, 0.0))
        .collect();
    let (f, _) = eval(&model, &pos);
    let v = 1.0;
    let cut = 5.5; // planes x = 0..5 on the left: 6 ≥ δ = 3 from each end
    let left: Vec3 = (0..model.len())
        .filter(|&i| x[i].x < cut)
        .map(|i| f[i] * v)
        .sum();
    let m_measured = left.x / ((n * n) as f64 * eps);
    eprintln!(
        "block {n}³: F/(L²ε) = {m_measured:.6} GPa = {:.4} E; hand block value {:.4} E; infinite lattice {:.4} E; continuum 1.2 E",
        m_measured / E,
        m_block / E,
        m_bulk / E
    );
    assert!(rel(m_measured, m_block) < 1e-9, "{m_measured} vs {m_block}");
    // A central column (6 ≥ δ from the lateral faces) carries the bulk
    // traction exactly: lateral exchanges cancel by symmetry.
    let col: Vec3 = (0..model.len())
        .filter(|&i| x[i].x < cut && x[i].y == 6.0 && x[i].z == 5.0)
        .map(|i| f[i] * v)
        .sum();
    let m_col = col.x / eps;
    assert!(
        rel(m_col, c * bulk_exact) < 1e-9,
        "column {m_col} vs bulk {}",
        c * bulk_exact
    );
    assert!(
        rel(m_col, m_bulk) < 1e-3,
        "column {m_col} vs linearised bulk {m_bulk}"
    );
    // Against E: the lattice sum is within 30% of the continuum 1.2E, and
    // the block (surface layers of δ on a 12-node side) is softer than
    // the bulk but keeps more than half of it.
    assert!((m_bulk / (1.2 * E) - 1.0).abs() < 0.3, "{}", m_bulk / E);
    assert!(m_measured < m_bulk && m_measured > 0.5 * m_bulk);
}

fn two_node_pull(rule: BreakRule) -> Vec<(u64, usize, Vec3, f64, f64)> {
    // Two nodes of a 2×1×1 block (Δx = 1 nm, one bond, r0 = 1): node 0
    // fixed, node 1 pulled at v = 10 nm/ns along +x with dt = 1e-4 ns.
    // Both nodes are prescribed, so after n steps the gap is
    // r0 + n·v·dt = 1 + n·1e-3 exactly up to round-off: s_n = n·1e-3.
    // With s0 = 0.0505 the stretch first exceeds s0 at
    // n* = floor(0.0505/1e-3) + 1 = 51 (s = 0.051).
    let sc = block([2, 1, 1])
        .with(|s| {
            s.materials[0].critical_stretch = 0.0505;
            s.run.dt_ns = Some(1e-4);
            s.run.break_rule = rule;
        })
        .boundary(BoundarySpec::fixed(
            "fixed",
            RegionSpec::box_nm([-0.5; 3], [0.5; 3]),
        ))
        .boundary(BoundarySpec::velocity(
            "pull",
            RegionSpec::box_nm([0.5, -0.5, -0.5], [1.5, 0.5, 0.5]),
            [10.0, 0.0, 0.0],
        ))
        .build()
        .unwrap();
    let mut sim = Simulation::from_scene(&sc).unwrap();
    assert_eq!(sim.model().bond_count(), 1);
    assert!(sim.dt() < sim.stable_dt());
    let mut rows = Vec::new();
    for step in 1..=120u64 {
        if step == 61 {
            // Push the nodes back together: from step 61 on node 1 moves
            // at −10 nm/ns, so the gap returns to 1 nm at step 120 and the
            // stretch is below s0 from step 70 on.
            // (The drift of a step uses the velocity set at the end of the
            // previous one, so the node's velocity is reversed too.)
            sim.set_constraint_velocity(1, Vec3::new(-10.0, 0.0, 0.0))
                .unwrap();
            sim.velocities_mut()[1] = Vec3::new(-10.0, 0.0, 0.0);
        }
        let e = sim.step(true).unwrap().unwrap();
        let s = ((sim.state().pos[1] - sim.state().pos[0]).norm() - 1.0) / 1.0;
        rows.push((step, e.broken_bonds, e.reactions[1], e.strain, s));
    }
    rows
}

fn check_break(rule: BreakRule) -> Vec<(u64, usize, Vec3, f64, f64)> {
    let rows = two_node_pull(rule);
    let n_star = (0.0505f64 / 1e-3).floor() as u64 + 1;
    assert_eq!(n_star, 51);
    let v = 1.0; // node volume Δx³
    let c = 12.0 * E / (PI * 81.0);
    for &(step, broken, reaction, strain, s) in &rows {
        let want = usize::from(step >= n_star);
        assert_eq!(broken, want, "{rule:?}: step {step}, stretch {s}");
        if step < n_star {
            // Intact: the pulled node is held back by c·s·V² (nN); the
            // reaction (the force that holds it) is +x. Energy ½ c V² s² r0.
            assert!(s <= 0.0505);
            assert!(rel(reaction.x, c * s * v * v) < 1e-9, "{rule:?} {step}");
            assert!(rel(strain, 0.5 * c * v * v * s * s) < 1e-9);
        } else if step > n_star {
            assert_eq!(reaction, Vec3::zeros(), "{rule:?}: force after breaking");
            assert_eq!(strain, 0.0);
        }
    }
    // Pushed back together the bond stays broken: stretch back below s0
    // (and at 0 at the end), still one broken bond and no force.
    let last = rows.last().unwrap();
    assert!(last.4.abs() < 1e-9, "gap back to r0: s = {}", last.4);
    assert!(rows.iter().any(|r| r.0 > 61 && r.4 < 0.04 && r.1 == 1));
    rows
}

#[test]
fn bond_breaks_in_the_step_its_stretch_passes_s0_perinet_rule() {
    let rows = check_break(BreakRule::Perinet);
    // Perinet rule: the breaking bond exerts no force in that evaluation.
    let (_, _, r, strain, s) = rows[50];
    assert!(s > 0.0505);
    assert_eq!(r, Vec3::zeros());
    assert_eq!(strain, 0.0);
}

#[test]
fn bond_breaks_in_the_step_its_stretch_passes_s0_lammps_rule() {
    let rows = check_break(BreakRule::Lammps);
    // LAMMPS rule: it still acts in the step it breaks (c·s·V² with
    // s = 0.051), and the perinet rule's force at that step is zero: the
    // difference of the two runs at step 51 is exactly that force.
    let (_, _, r, strain, s) = rows[50];
    let c = 12.0 * E / (PI * 81.0);
    assert!(rel(s, 0.051) < 1e-9);
    assert!(rel(r.x, c * s) < 1e-9, "{r:?}");
    assert!(rel(strain, 0.5 * c * s * s) < 1e-9);
    let p = two_node_pull(BreakRule::Perinet);
    let diff = r - p[50].2;
    assert!(rel(diff.x, c * 0.051) < 1e-9, "{diff:?}");
    // Every other step is identical in both rules.
    for (a, b) in rows.iter().zip(&p) {
        if a.0 != 51 {
            assert_eq!(a.2, b.2, "step {}", a.0);
            assert_eq!(a.1, b.1);
        }
    }
}

#[test]
fn stable_dt_matches_hand_value_and_gates_dt() {
    // Chain, m = 3, c·V_j = 1/3 GPa/nm. An interior node has partners at
    // 1, 2, 3 nm on both sides: Σ V_j c/|ξ| = 2·(1/3)(1 + 1/2 + 1/3)
    // = 11/9; an end node has half. dt = sqrt(2ρ/(11/9)) = sqrt(18ρ/11)
    // = 1.27920…e-3 ns at ρ = 1e-6, set by an interior node.
    let sc = chain_scene(chain(10));
    let model = Model::from_scene(&sc).unwrap();
    let (dt, node) = model.stable_dt();
    let hand = (18.0 * RHO / 11.0).sqrt();
    assert!(rel(dt, hand) < 1e-12, "{dt} vs {hand}");
    assert!((3..=6).contains(&node.unwrap()), "{node:?}");
    // Also directly from the bond arrays.
    let fam = &model.bonds[0];
    let sum: f64 = fam
        .row_range(5)
        .map(|b| {
            let j = fam.partner(b) as usize;
            model.nodes.volume[j] * model.body_micromodulus[0] / fam.r0(b)
        })
        .sum();
    assert!(rel(dt, (2.0 * RHO / sum).sqrt()) < 1e-12);
    // Default: 0.7 of it.
    let sim = Simulation::from_scene(&sc).unwrap();
    assert!(rel(sim.dt(), 0.7 * hand) < 1e-12);
    assert!(rel(sim.stable_dt(), hand) < 1e-12);
    // Above it: refused, naming the field and the stable value.
    let over = 1.01 * hand;
    let sc = chain_scene(chain(10).with(|s| s.run.dt_ns = Some(over)));
    let err = Simulation::from_scene(&sc)
        .err()
        .expect("refused")
        .to_string();
    assert!(err.contains("run.dt_ns"), "{err}");
    assert!(err.contains(&format!("{hand:.6e}")), "{err}");
    // Exactly at it: accepted.
    let sc = chain_scene(chain(10).with(|s| s.run.dt_ns = Some(dt)));
    assert!(Simulation::from_scene(&sc).is_ok());
    // force_dt = true accepts the larger one.
    let sc = chain_scene(chain(10).with(|s| {
        s.run.dt_ns = Some(over);
        s.run.force_dt = true;
    }));
    let sim = Simulation::from_scene(&sc).unwrap();
    assert!(rel(sim.dt(), 1.01 * hand) < 1e-12);
}

/// The time step's setter refuses a step past the stable one, or one
/// that is not positive and finite, and leaves the step as it was; a step
/// it accepts goes on from the current time.
#[test]
fn set_dt_refuses_a_step_past_the_stable_one() {
    let mut sim = Simulation::from_scene(&chain_scene(chain(10))).unwrap();
    let (dt, stable) = (sim.dt(), sim.stable_dt());
    for bad in [1.01 * stable, 0.0, -dt, f64::NAN, f64::INFINITY] {
        let err = sim.set_dt(bad).expect_err("refused").to_string();
        assert!(err.contains("stable time step"), "{err}");
        assert_eq!(sim.dt().to_bits(), dt.to_bits());
    }
    for _ in 0..3 {
        sim.step(false).unwrap();
    }
    let t = sim.time();
    sim.set_dt(stable).unwrap();
    assert_eq!(sim.dt(), stable);
    assert_eq!(sim.time(), t);
    sim.step(false).unwrap();
    assert_eq!(sim.time(), t + stable);
    assert_eq!(sim.dt_range(), (dt, stable));
}

#[test]
fn instability_stops_with_an_error_and_clean_files() {
    // dt = 3 × stable: the chain's highest mode (ω_max = sqrt(8/11)·ω_G,
    // ω_G = 2/dt_s) has ω_max·dt ≈ 5.1 > 2: Verlet's amplification factor
    // λ solves λ² − (2 − ω²dt²)λ + 1 = 0, |λ| ≈ ω²dt² − 2 ≈ 24 per step,
    // seeded by the initial velocity profile. The run must stop at the
    // blow-up check (within a few steps) with Error::Unstable.
    let probe = Model::from_scene(&chain_scene(chain(20))).unwrap();
    let (stable, _) = probe.stable_dt();
    for every in [1u64, 7] {
        let sc = chain_scene(
            chain(20)
                .with(|s| {
                    s.run.dt_ns = Some(3.0 * stable);
                    s.run.force_dt = true;
                    s.run.steps = Some(2000);
                    s.run.energy_every = every;
                })
                .initial_velocity(InitialVelocitySpec::ramp(
                    0,
                    0.0,
                    19.0,
                    [-1.0, 0.0, 0.0],
                    [1.0, 0.5, 0.0],
                )),
        );
        let dir = tmp_path(&format!("unstable_{every}"));
        let opts = RunOptions {
            out: dir.clone(),
            ..Default::default()
        };
        let err = run::run_scene(&sc, &opts).expect_err("must go unstable");
        let msg = err.to_string();
        eprintln!("{msg}");
        let fail_step = match err {
            Error::Unstable {
                step,
                dt_ns,
                stable_dt_ns,
                ..
            } => {
                assert!(step > 0 && step < 2000, "step {step}");
                assert!(rel(stable_dt_ns, stable) < 1e-12);
                assert!(rel(dt_ns, 3.0 * stable) < 1e-12);
                assert!(msg.contains(&format!("unstable at step {step}")), "{msg}");
                assert!(msg.contains(&format!("{stable:.6e}")), "{msg}");
                step
            }
            other => panic!("expected Error::Unstable, got {other:?}"),
        };
        let csv = std::fs::read_to_string(dir.join("energy.csv")).unwrap();
        let mut lines = csv.lines();
        let header = lines.next().unwrap();
        let cols = header.split(',').count();
        let mut rows = 0u64;
        for line in lines {
            assert_eq!(line.split(',').count(), cols, "incomplete row {line:?}");
            for v in line.split(',') {
                let x: f64 = v.parse().unwrap_or_else(|_| panic!("not a number: {v:?}"));
                assert!(x.is_finite(), "non-finite value in {line:?}");
            }
            rows += 1;
        }
        assert!(csv.ends_with('\n'));
        // Rows at step 0 and every `every` steps before the failing one.
        assert_eq!(rows, 1 + (fail_step - 1) / every, "rows of energy.csv");
        assert!(!csv.to_lowercase().contains("nan") && !csv.contains("inf"));
        let summary = std::fs::read_to_string(dir.join("summary.json")).unwrap();
        assert!(summary.contains("\"status\": \"unstable\""), "{summary}");
        let dump = std::fs::read_to_string(dir.join("dump.lammpstrj")).unwrap();
        assert!(!dump.to_lowercase().contains("nan"));
    }
}
