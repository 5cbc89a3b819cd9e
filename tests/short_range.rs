//! Short-range forces: contact (src/physics/forces/contact.rs, both forms) and van
//! der Waals (src/physics/forces/vdw.rs), against values derived by hand, and in
//! runs (fibers fired at each other, coincident fibers, attraction within
//! the cutoff), plus on/off bit-identity and scene validation, and the pair
//! stiffness the adaptive step reads, against its formulas.
//!
//! Conventions (from the sources): force densities f_i (per unit volume);
//! the force on node i is V_i f_i. Contact: for a pair closer than d_ij,
//! f_i = −15 c̄ V_j (d_ij − r)/δ̄ ê_ij (ê_ij from i towards j), pair energy
//! 7.5 c̄ V_i V_j (d_ij − r)²/δ̄ (half to each node), with c̄ and δ̄ the means
//! of the two bodies' micromoduli and horizons. Van der Waals: the force on
//! i is −F(r) ê_ij with F = −dU/dr, U the (capped, optionally shifted) LJ.
//!
//! Fibers here are straight (σ = 0), along +x unless a test says otherwise,
//! seeded in a 1e-6 nm box (unless stated), of
//! a material with E = 2 GPa, ρ = 1000 kg/m³ (1e-6 fg/nm³), critical stretch ∞, with
//! m = 3 partners each side and no crossover bonds. A chain of diameter d,
//! spacing Δx has A = πd²/4, V = AΔx, c = 2E/(AΔx² m(m+1)) with m =
//! min(3, nodes − 1) (the partners that exist) and δ = 3Δx. The two
//! 2-node fibers used for pair values (m = 1: c = E/(AΔx²)):
//!   A: d = 1, Δx = 1: V_A = π/4, c_A = 2/(π/4) = 8/π, δ_A = 3, lc_A = 1;
//!   B: d = 2, Δx = 2: V_B = 2π, c_B = 2/(π·4) = 1/(2π), δ_B = 6, lc_B = 2.
//! Means: c̄ = (16 + 1)/(4π) = 17/(4π), δ̄ = 4.5, so
//!   15 c̄ V_B/δ̄ = 15·17·2π/(4π·4.5) = 85/3   (on A from B, per nm of gap),
//!   15 c̄ V_A/δ̄ = 15·17·(π/4)/(4π·4.5) = 85/24 (on B from A),
//!   7.5 c̄ V_A V_B/δ̄ = 7.5·17·(π/4)(2π)/(4π·4.5) = 85π/24 (energy / gap²).
//! Check: V_A·85/3 = 85π/12 = V_B·85/24: equal and opposite forces.

use perinet::base::geometry::Vec3;
use perinet::input::scene::{
    BondsSpec, ContactForm, ContactSpec, Crossover, FamilySpec, InitialVelocitySpec, RegionSpec,
    RunSpec, SameBody, Scene, SceneBuilder, VdwPairSpec, VdwSpec,
};
use perinet::model::Model;
use perinet::physics::forces::vdw::{lj, TWO_POW_SIXTH};
use perinet::physics::forces::{ContactForce, VdwForce};
use perinet::sim::Simulation;
use perinet::Error;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::f64::consts::PI;
use std::path::PathBuf;

mod common;
use common::{assert_vec_close, assert_vec_close_abs, eval_term as eval, eval_term_in as eval_in};

const E: f64 = 2.0;
const RHO_KG_PER_M3: f64 = 1000.0;
const RHO: f64 = perinet::base::units::density_from_kg_per_m3(RHO_KG_PER_M3);

// ---------------------------------------------------------------- helpers

/// One straight fiber along `dir` (default +x) from (within the seed box
/// of) `at`.
struct Fib {
    name: &'static str,
    at: [f64; 3],
    dir: [f64; 3],
    nodes: usize,
    spacing: f64,
    diameter: f64,
}

fn fib(name: &'static str, at: [f64; 3], nodes: usize, spacing: f64, diameter: f64) -> Fib {
    Fib {
        name,
        at,
        dir: [1.0, 0.0, 0.0],
        nodes,
        spacing,
        diameter,
    }
}

/// A scene of straight fibers, each seeded in the box of edges `seed_box`
/// from its `at`, no crossover bonds; the caller adds the rest.
fn scene_seeded(fibers: &[Fib], seed_box: [f64; 3]) -> SceneBuilder {
    let mut s = Scene::builder("short_range")
        .domain(RegionSpec::box_nm([-100.0; 3], [100.0; 3]))
        .material(common::unbreakable("m", E, RHO_KG_PER_M3));
    for f in fibers {
        let seed = common::seed_box(f.at, seed_box);
        s = s.family(
            FamilySpec::straight(f.name)
                .material("m")
                .nodes_per_fiber(f.nodes)
                .spacing_nm(f.spacing)
                .diameter_nm(f.diameter)
                .direction(f.dir)
                .seed_region(seed),
        );
    }
    s.bonds(BondsSpec {
        horizon_factor: 3.0,
        crossover: Crossover::Decoupled,
        ..BondsSpec::default()
    })
}

/// [`scene_seeded`] with seed boxes of 1e-6 nm.
fn scene_of(fibers: &[Fib]) -> SceneBuilder {
    scene_seeded(fibers, [1e-6; 3])
}

fn build(scene: SceneBuilder) -> Scene {
    scene
        .build()
        .unwrap_or_else(|e| panic!("scene rejected: {e}"))
}

fn model_of(scene: SceneBuilder) -> Model {
    Model::from_scene(&build(scene)).expect("a model")
}

fn sim_of(scene: SceneBuilder) -> Simulation {
    Simulation::from_scene(&build(scene)).unwrap_or_else(|e| panic!("no simulation: {e}"))
}

fn contact_spec(form: ContactForm, range: f64, lc: Option<f64>) -> ContactSpec {
    ContactSpec {
        form,
        range_nm: range,
        lattice_constant_nm: lc,
        skin_nm: 0.3,
    }
}

/// Explicit Lennard-Jones parameters of the m–m pair (ε aJ, σ nm, cutoff
/// nm).
fn mm_pair(epsilon_aj: f64, sigma_nm: f64, cutoff_nm: Option<f64>) -> VdwPairSpec {
    VdwPairSpec {
        materials: ["m".into(), "m".into()],
        hamaker_aj: None,
        epsilon_aj: Some(epsilon_aj),
        sigma_nm: Some(sigma_nm),
        cutoff_nm,
    }
}

fn close(got: f64, want: f64, tol: f64) -> bool {
    (got - want).abs() <= tol * want.abs().max(f64::MIN_POSITIVE)
}

/// No force density on any node and no energy (`what` names the case).
fn assert_nothing(f: &[Vec3], w: &[f64], what: &str) {
    assert!(f.iter().all(|x| *x == Vec3::zeros()), "{what}: a force");
    assert!(w.iter().all(|x| *x == 0.0), "{what}: an energy");
}

/// Unit directions used for pair placements (exact or nearly).
fn directions() -> Vec<Vec3> {
    vec![
        Vec3::new(1.0, 0.0, 0.0),
        Vec3::new(0.0, 0.6, 0.8),
        Vec3::new(1.0, -2.0, 2.0) / 3.0,
        Vec3::new(-0.48, 0.6, 0.64),
    ]
}

/// The two-fiber pair model (see the module comment): A (nodes 0, 1) at the
/// origin, B (nodes 2, 3) seeded at (0, y_b, 0).
fn pair(y_b: f64) -> SceneBuilder {
    scene_of(&[
        fib("a", [0.0, 0.0, 0.0], 2, 1.0, 1.0),
        fib("b", [0.0, y_b, 0.0], 2, 2.0, 2.0),
    ])
}

/// Positions of the pair model with B0 at r·e from A0 and the other two
/// nodes far away (A1 at x = −30, B1 at x = +30).
fn pair_pos(r: f64, e: &Vec3) -> Vec<Vec3> {
    vec![
        Vec3::zeros(),
        Vec3::new(-30.0, 0.0, 0.0),
        e * r,
        Vec3::new(30.0, 0.0, 0.0),
    ]
}

const V_A: f64 = PI / 4.0;
const V_B: f64 = 2.0 * PI;
/// 15 c̄ V_B/δ̄ and 15 c̄ V_A/δ̄ and 7.5 c̄ V_A V_B/δ̄ (module comment).
const K_ON_A: f64 = 85.0 / 3.0;
const K_ON_B: f64 = 85.0 / 24.0;
const W_PAIR: f64 = 85.0 * PI / 24.0;

// ------------------------------------------------------ contact: pair values

#[test]
fn pair_model_has_the_hand_parameters() {
    let m = model_of(pair(10.0));
    assert_eq!(m.len(), 4);
    assert_eq!(m.nodes.body, vec![0, 0, 1, 1]);
    assert!(close(m.nodes.volume[0], V_A, 1e-15) && close(m.nodes.volume[2], V_B, 1e-15));
    assert!(close(m.body_micromodulus[0], 8.0 / PI, 1e-13));
    assert!(close(m.body_micromodulus[1], 1.0 / (2.0 * PI), 1e-13));
    assert!(close(m.body_horizon[0], 3.0, 1e-15) && close(m.body_horizon[1], 6.0, 1e-15));
}

#[test]
fn contact_fiber_form_pair_force_and_energy_match_hand_values() {
    // Fiber form, range R = 1.25 nm: d_ij = R for every non-bonded pair.
    // On A0: −(85/3)(R − r) ê; on B0: +(85/24)(R − r) ê; energy
    // (85π/24)(R − r)². Nothing at r ≥ R.
    let range = 1.25;
    let model = model_of(pair(10.0));
    let mut term = ContactForce::new(&contact_spec(ContactForm::Fiber, range, None), &model);
    for e in directions() {
        for r in [0.05, 0.3, 0.75, 1.0, 1.2, 1.2499] {
            let (f, w) = eval(&mut term, &model, &pair_pos(r, &e));
            let gap = range - r;
            // The computed r carries a few ulps of rounding (|r·ê| is
            // recomputed from the placed vector), so the gap has an absolute
            // error of ~4ε·R: an absolute floor K·1e-15 next to 1e-12 relative.
            assert_vec_close_abs(
                &f[0],
                &(-e * (K_ON_A * gap)),
                1e-12,
                K_ON_A * 1e-15,
                &format!("f_A0 at r = {r}"),
            );
            assert_vec_close_abs(
                &f[2],
                &(e * (K_ON_B * gap)),
                1e-12,
                K_ON_B * 1e-15,
                &format!("f_B0 at r = {r}"),
            );
            assert_eq!(f[1], Vec3::zeros());
            assert_eq!(f[3], Vec3::zeros());
            let total: f64 = w.iter().sum();
            assert!(
                (total - W_PAIR * gap * gap).abs()
                    <= 1e-12 * W_PAIR * gap * gap + 2.0 * W_PAIR * gap * 1e-15,
                "energy at r = {r}: {total} vs {}",
                W_PAIR * gap * gap
            );
            // Half of the pair energy on each node.
            assert!((w[0] - w[2]).abs() <= 1e-12 * w[0] + 1e-30);
            // Momentum: V_A f_A + V_B f_B = 0.
            let p = f[0] * V_A + f[2] * V_B;
            assert!(p.norm() <= 1e-14 * (f[0] * V_A).norm(), "momentum {p:?}");
        }
        // At and beyond R: nothing. The placed distance is the computed
        // |r·ê|, which for an oblique ê can land an ulp below R = 1.25; the
        // claim is about the computed distance, so r is nudged up until the
        // computed one is ≥ R.
        for r0 in [1.25, 1.2501, 2.0] {
            let mut r = r0;
            while (pair_pos(r, &e)[2] - pair_pos(r, &e)[0]).norm() < range {
                r = f64::from_bits(r.to_bits() + 1);
            }
            assert!(r - r0 < 1e-14);
            let (f, w) = eval(&mut term, &model, &pair_pos(r, &e));
            assert_nothing(&f, &w, &format!("no contact at r = {r} ≥ R"));
        }
    }
}

#[test]
fn contact_lammps_form_pair_force_uses_the_reference_distance() {
    // LAMMPS form: d_ij = min(0.9|x0_i − x0_j|, 1.35 (lc_i + lc_j)/2); the
    // force law is the same as the fiber form's with R replaced by d_ij.
    // With lc_A = 1 and lc_B = 2, 1.35·1.5 = 2.025 nm.
    //  (a) B seeded 1.2 nm from A: 0.9·|ξ| ≈ 1.08 < 2.025 → d = 0.9|ξ|;
    //  (b) B seeded 3 nm away: 0.9·3 = 2.7 > 2.025 → d = 2.025;
    //  (c) as (a) with lattice_constant_nm = 0.5: 1.35·0.5 = 0.675 → d = 0.675.
    // |ξ| is read from the model's reference positions (the seeds sit
    // within 1e-6 nm of the nominal points).
    for (y_b, lc, nominal) in [
        (1.2, None, 1.08),
        (3.0, None, 2.025),
        (1.2, Some(0.5), 0.675),
    ] {
        let model = model_of(pair(y_b));
        let x0 = &model.nodes.position;
        let xi = (x0[2] - x0[0]).norm();
        let lc_mean = lc.map_or(1.5, |l| l);
        let d = (0.9 * xi).min(1.35 * lc_mean);
        assert!((d - nominal).abs() < 1e-5, "d_ij = {d}, nominal {nominal}");
        let mut term = ContactForce::new(&contact_spec(ContactForm::Lammps, 1.0, lc), &model);
        for e in directions() {
            for frac in [0.02, 0.5, 0.9, 0.999] {
                let r = frac * d;
                let (f, w) = eval(&mut term, &model, &pair_pos(r, &e));
                let gap = d - r;
                assert_vec_close(
                    &f[0],
                    &(-e * (K_ON_A * gap)),
                    1e-12,
                    &format!("f_A0, d = {d}, r = {r}"),
                );
                assert_vec_close(
                    &f[2],
                    &(e * (K_ON_B * gap)),
                    1e-12,
                    &format!("f_B0, d = {d}, r = {r}"),
                );
                let total: f64 = w.iter().sum();
                assert!(close(total, W_PAIR * gap * gap, 1e-12));
            }
            for frac in [1.0, 1.001, 1.2] {
                let (f, _) = eval(&mut term, &model, &pair_pos(frac * d, &e));
                assert!(
                    f.iter().all(|x| *x == Vec3::zeros()),
                    "no contact at r = {frac}·d"
                );
            }
        }
    }
}

#[test]
fn lammps_form_acts_on_bonded_pairs_fiber_form_does_not() {
    // A0 and A1 are bonded, 1 nm apart in the reference. Pushed to 0.5 nm:
    // LAMMPS form d = min(0.9·1, 1.35·1) = 0.9, force on A0
    // −15 c_A V_A (0.9 − 0.5)/δ_A ê = −15·2·0.4/3 ê = −4 ê
    // (c_A V_A = 8/π·π/4 = 2). Fiber form: bonded pairs are skipped.
    let model = model_of(pair(10.0));
    let x0 = &model.nodes.position;
    let xi = (x0[1] - x0[0]).norm();
    assert!((xi - 1.0).abs() < 1e-12);
    let e = Vec3::new(0.0, 0.6, 0.8);
    let pos = vec![
        Vec3::zeros(),
        e * 0.5,
        Vec3::new(-30.0, 0.0, 0.0),
        Vec3::new(30.0, 0.0, 0.0),
    ];
    let mut lmp = ContactForce::new(&contact_spec(ContactForm::Lammps, 1.0, None), &model);
    let (f, _) = eval(&mut lmp, &model, &pos);
    let d = 0.9 * xi;
    let want = -e * (15.0 * 2.0 * (d - 0.5) / 3.0);
    assert_vec_close(&f[0], &want, 1e-12, "LAMMPS form on a bonded pair");
    assert!(close(want.norm(), 4.0, 1e-10));
    let mut fib_form = ContactForce::new(&contact_spec(ContactForm::Fiber, 1.0, None), &model);
    let (f, w) = eval(&mut fib_form, &model, &pos);
    assert_nothing(&f, &w, "the fiber form skips bonded pairs");
}

#[test]
fn contact_force_is_minus_the_energy_derivative_across_its_range() {
    // The pair energy is exactly quadratic in the gap, so a central
    // difference has no truncation error; its rounding error is about
    // 1e-16·W/h ≈ 2e-10 for W ≈ 2 aJ, h = 1e-6 nm, against forces of order
    // 1: a relative tolerance of 1e-7 (plus 1e-9 absolute near the edge,
    // where the force goes to 0). Points within 10h of d_ij are skipped
    // (the force has a kink there, the energy is C¹).
    let model = model_of(pair(1.2));
    let h = 1e-6;
    for (form, d) in [
        (ContactForm::Fiber, 1.0),
        (
            ContactForm::Lammps,
            0.9 * (model.nodes.position[2] - model.nodes.position[0]).norm(),
        ),
    ] {
        let mut term = ContactForce::new(&contact_spec(form, 1.0, None), &model);
        let e = Vec3::new(1.0, -2.0, 2.0) / 3.0;
        let energy = |term: &mut ContactForce, r: f64| -> f64 {
            eval(term, &model, &pair_pos(r, &e)).1.iter().sum()
        };
        let mut checked = 0;
        for k in 1..=130 {
            let r = 0.01 * k as f64 * d;
            if (r - d).abs() < 10.0 * h {
                continue;
            }
            let fd = -(energy(&mut term, r + h) - energy(&mut term, r - h)) / (2.0 * h);
            // Force on B0 along ê (pushes B away from A: positive), times V_B.
            let (f, _) = eval(&mut term, &model, &pair_pos(r, &e));
            let force = f[2].dot(&e) * V_B;
            assert!(
                (fd - force).abs() <= 1e-7 * force.abs() + 1e-9,
                "{form:?}: r = {r}: −dW/dr = {fd}, force {force}"
            );
            // And on A0, the same force the other way.
            assert!(((f[0] * V_A).dot(&e) + force).abs() <= 1e-13 * force.abs() + 1e-300);
            checked += 1;
        }
        assert!(checked > 120);
    }
}

/// `n` points drawn uniformly in the cube [0, edge)³ (x, y, z in turn).
fn random_points(rng: &mut ChaCha8Rng, n: usize, edge: f64) -> Vec<Vec3> {
    (0..n)
        .map(|_| {
            Vec3::new(
                rng.random_range(0.0..edge),
                rng.random_range(0.0..edge),
                rng.random_range(0.0..edge),
            )
        })
        .collect()
}

/// The hand sum of the contact force density on node `i` of the cluster
/// of [`contact_acts_only_in_range_is_repulsive_and_conserves_momentum`]
/// at `pos`: (force density, the sum of the pair magnitudes, the pairs in
/// range).
fn cluster_contact_hand(
    form: ContactForm,
    model: &Model,
    pos: &[Vec3],
    i: usize,
) -> (Vec3, f64, usize) {
    let x0 = &model.nodes.position;
    let vol = &model.nodes.volume;
    let body = &model.nodes.body;
    let c = |i: usize| model.body_micromodulus[body[i] as usize];
    let dl = |i: usize| model.body_horizon[body[i] as usize];
    let lc = |i: usize| if i < 24 { 1.0 } else { 2.0 };
    let (mut want, mut scale, mut active) = (Vec3::zeros(), 0.0, 0);
    for j in 0..pos.len() {
        if j == i {
            continue;
        }
        let d_ij = match form {
            ContactForm::Fiber => {
                if body[i] == body[j] {
                    continue;
                }
                1.0
            }
            ContactForm::Lammps => (0.9 * (x0[i] - x0[j]).norm()).min(1.35 * 0.5 * (lc(i) + lc(j))),
        };
        let d = pos[j] - pos[i];
        let r = d.norm();
        if r >= d_ij {
            continue;
        }
        let mag = 15.0 * 0.5 * (c(i) + c(j)) * vol[j] * (d_ij - r) / (0.5 * (dl(i) + dl(j)));
        want -= d / r * mag;
        scale += mag;
        active += 1;
    }
    (want, scale, active)
}

#[test]
fn contact_acts_only_in_range_is_repulsive_and_conserves_momentum() {
    // A random cluster: 8 fibers of 3 nodes (d = 1, Δx = 1) and 8 of 2
    // nodes (d = 2, Δx = 2), all nodes moved to random points of a 2.5 nm
    // cube, so that most pairs are within range. The term's force on every
    // node equals the hand sum over pairs (fiber form: pairs of different
    // fibers closer than R; LAMMPS form: all pairs closer than d_ij; the
    // fibers are short enough (≤ m + 1 nodes) that every same-fiber pair is
    // bonded); the total force Σ V_i f_i is zero to round-off; and the
    // virial Σ V_i f_i·x_i = Σ_pairs |F| r ≥ 0 (repulsive pairs only).
    let mut fibers = Vec::new();
    let names = [
        "a0", "a1", "a2", "a3", "a4", "a5", "a6", "a7", "b0", "b1", "b2", "b3", "b4", "b5", "b6",
        "b7",
    ];
    for (k, name) in names.iter().enumerate() {
        let (n, s) = if k < 8 { (3, 1.0) } else { (2, 2.0) };
        fibers.push(fib(name, [0.0, 3.0 * k as f64, 0.0], n, s, s));
    }
    let model = model_of(scene_of(&fibers));
    let n = model.len();
    assert_eq!(n, 8 * 3 + 8 * 2);
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let vol = &model.nodes.volume;
    for form in [ContactForm::Fiber, ContactForm::Lammps] {
        let mut term = ContactForce::new(&contact_spec(form, 1.0, None), &model);
        for trial in 0..5 {
            let pos = random_points(&mut rng, n, 2.5);
            let (f, _) = eval(&mut term, &model, &pos);
            let mut active = 0;
            for (i, fi) in f.iter().enumerate() {
                let (want, scale, pairs) = cluster_contact_hand(form, &model, &pos, i);
                active += pairs;
                assert!(
                    (fi - want).norm() <= 1e-12 * scale + 1e-300,
                    "{form:?} trial {trial} node {i}: {fi:?} vs hand {want:?}"
                );
            }
            assert!(
                active > 100,
                "the cluster is dense: {active} active pair entries"
            );
            let mom: Vec3 = (0..n).map(|i| f[i] * vol[i]).sum();
            let abs: f64 = (0..n).map(|i| (f[i] * vol[i]).norm()).sum();
            assert!(
                mom.norm() <= 1e-14 * abs,
                "{form:?}: Σ V f = {mom:?} (Σ|V f| = {abs})"
            );
            let virial: f64 = (0..n).map(|i| (f[i] * vol[i]).dot(&pos[i])).sum();
            assert!(
                virial > 0.0,
                "{form:?}: the virial of repulsive pairs is positive"
            );
        }
    }
}

// ------------------------------------------------------------ Lennard-Jones

/// Textbook LJ 12-6: (U, F = −dU/dr).
fn lj_hand(eps: f64, sigma: f64, r: f64) -> (f64, f64) {
    let s6 = (sigma / r).powi(6);
    let s12 = s6 * s6;
    (4.0 * eps * (s12 - s6), 24.0 * eps / r * (2.0 * s12 - s6))
}

#[test]
fn lj_matches_the_textbook_formula_and_has_its_minimum_at_two_pow_sixth_sigma() {
    let (eps, sigma) = (0.37, 0.8);
    let rc = 2.5 * sigma;
    // cap_factor 0.5: r_cap = 0.4 nm, below every r tested, so `lj` is the
    // plain (shifted) 12-6 there.
    let r_cap = 0.5 * sigma;
    for shift in [false, true] {
        let u_rc = if shift {
            lj_hand(eps, sigma, rc).0
        } else {
            0.0
        };
        for k in 0..60 {
            let r = sigma * (0.6 + 0.03 * k as f64);
            if r >= rc {
                break;
            }
            let (u, f) = lj(eps, sigma, rc, r_cap, shift, r);
            let (uh, fh) = lj_hand(eps, sigma, r);
            assert!(
                (u - (uh - u_rc)).abs() <= 1e-13 * uh.abs().max(eps),
                "U({r})"
            );
            assert!(
                (f - fh).abs() <= 1e-13 * fh.abs().max(eps / sigma),
                "F({r})"
            );
        }
    }
    // Hand values at r = σ: U = 0, F = 24ε/σ; at r = 2^(1/6)σ: U = −ε, F = 0.
    let (u, f) = lj(eps, sigma, rc, r_cap, false, sigma);
    assert!(u.abs() < 1e-15 && close(f, 24.0 * eps / sigma, 1e-14));
    assert!(close(TWO_POW_SIXTH, 2f64.powf(1.0 / 6.0), 1e-15));
    assert!(close(TWO_POW_SIXTH.powi(6), 2.0, 1e-15));
    let rmin = TWO_POW_SIXTH * sigma;
    let (u, f) = lj(eps, sigma, rc, r_cap, false, rmin);
    assert!(close(u, -eps, 1e-14), "U(2^(1/6)σ) = {u}, want −ε");
    assert!(f.abs() < 1e-13 * eps / sigma, "F(2^(1/6)σ) = {f}");
    // The zero of F by bisection (F > 0 below, < 0 above) is 2^(1/6)σ.
    let (mut lo, mut hi) = (sigma, 2.0 * sigma);
    assert!(
        lj(eps, sigma, rc, r_cap, false, lo).1 > 0.0
            && lj(eps, sigma, rc, r_cap, false, hi).1 < 0.0
    );
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if lj(eps, sigma, rc, r_cap, false, mid).1 > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    assert!(
        (lo - rmin).abs() < 1e-12 * sigma,
        "F = 0 at {lo}, 2^(1/6)σ = {rmin}"
    );
    // The energy is lowest there among nearby points.
    for dr in [-1e-3, 1e-3, -0.1, 0.1] {
        assert!(lj(eps, sigma, rc, r_cap, false, rmin + dr).0 > u);
    }
}

#[test]
fn lj_cap_and_cutoff_behave_as_documented() {
    let (eps, sigma) = (0.2, 1.0);
    let rc = 2.5 * sigma;
    let r_cap = 0.9 * sigma;
    let (uc, fc) = lj_hand(eps, sigma, r_cap);
    // Below the cap: the force is F(r_cap) and the energy continues
    // linearly, U(r) = U(r_cap) + F(r_cap)(r_cap − r).
    for r in [0.0, 1e-9, 0.3, 0.6, 0.8999] {
        let (u, f) = lj(eps, sigma, rc, r_cap, false, r);
        assert_eq!(f, fc, "capped force at r = {r}");
        assert!(
            close(u, uc + fc * (r_cap - r), 1e-14),
            "capped energy at r = {r}"
        );
    }
    // At and beyond the cutoff: exactly zero, shifted or not.
    for shift in [false, true] {
        for r in [rc, rc + 1e-12, 3.0, 100.0] {
            assert_eq!(lj(eps, sigma, rc, r_cap, shift, r), (0.0, 0.0));
        }
    }
    // Just inside the cutoff. Unshifted: U → U_raw(r_c) = 4ε[(1/2.5)¹² −
    // (1/2.5)⁶] = −0.0163 ε, so the energy jumps by 0.0163 ε at r_c.
    // Shifted: U → 0 (continuous). The force jumps in both cases, by
    // F_raw(r_c) = (24ε/2.5)[2/2.5¹² − 1/2.5⁶] = −0.0392 ε/σ.
    let below = rc * (1.0 - 1e-12);
    let u_raw_rc = 4.0 * eps * (2.5f64.powi(-12) - 2.5f64.powi(-6));
    assert!(close(u_raw_rc / eps, -0.016_316_891_136, 1e-9));
    let (u, f) = lj(eps, sigma, rc, r_cap, false, below);
    assert!(
        close(u, u_raw_rc, 1e-9),
        "unshifted U(r_c−) = {u}, U_raw(r_c) = {u_raw_rc}"
    );
    let f_raw_rc = 24.0 * eps / rc * (2.0 * 2.5f64.powi(-12) - 2.5f64.powi(-6));
    assert!(close(f, f_raw_rc, 1e-9) && f < 0.0);
    let (u, f) = lj(eps, sigma, rc, r_cap, true, below);
    assert!(u.abs() < 1e-12 * eps, "shifted U(r_c−) = {u}");
    assert!(
        close(f, f_raw_rc, 1e-9),
        "the shift does not change the force"
    );
}

#[test]
fn lj_force_is_minus_the_energy_derivative_across_cap_and_up_to_the_cutoff() {
    // Central differences, h = 1e-6 σ. Truncation error h²|U'''|/6: |U'''|
    // of the 12-6 at r ≥ 0.9σ is below ~5e4 ε/σ³, so < 1e-8 ε/σ; rounding
    // about 1e-16|U|/h < 1e-8 ε/σ (|U| ≤ ~20ε here). Tolerance: 1e-6 of
    // max(|F|, ε/σ). Points within 10h of r_cap (kink of U'') and of r_c
    // (the energy jumps there when unshifted; the force jumps either way)
    // are skipped; below the cap U is linear, so the difference is exact up
    // to rounding.
    let (eps, sigma) = (0.25, 0.9);
    let rc = 2.5 * sigma;
    let h = 1e-6 * sigma;
    let mut checked = [0usize; 2];
    for cap_factor in [0.9, TWO_POW_SIXTH] {
        let r_cap = cap_factor * sigma;
        for shift in [false, true] {
            for k in 1..=300 {
                let r = sigma * 0.01 * k as f64;
                if r >= rc - 10.0 * h || (r - r_cap).abs() < 10.0 * h {
                    continue;
                }
                let u = |r: f64| lj(eps, sigma, rc, r_cap, shift, r).0;
                let fd = -(u(r + h) - u(r - h)) / (2.0 * h);
                let f = lj(eps, sigma, rc, r_cap, shift, r).1;
                assert!(
                    (fd - f).abs() <= 1e-6 * f.abs().max(eps / sigma),
                    "cap {cap_factor}, shift {shift}, r = {r}: −dU/dr = {fd}, F = {f}"
                );
                checked[(r < r_cap) as usize] += 1;
            }
        }
    }
    assert!(
        checked[0] > 200 && checked[1] > 100,
        "points above and below the cap: {checked:?}"
    );
}

#[test]
fn vdw_term_on_a_pair_is_the_lj_of_the_hamaker_defaults() {
    // No [[vdw.pairs]]: σ = (d_A + d_B)/2 / 2^(1/6) = 1.5/2^(1/6) nm (minimum
    // at the touching distance 1.5 nm), ε = A V_A V_B/(4π²σ⁶) with
    // σ⁶ = 1.5⁶/2 and V_A V_B = π²/2: ε = A/(4·1.5⁶) = 0.1/45.5625 aJ for
    // A = 0.1 aJ; r_c = 2.5σ. cap_factor 0.5: no cap for r > 0.67 nm.
    // Unshifted (the default shift is checked in vdw_default_is_shifted).
    let spec = VdwSpec {
        hamaker_aj: 0.1,
        cap_factor: 0.5,
        shift: false,
        ..VdwSpec::default()
    };
    let model = model_of(pair(10.0).vdw(spec.clone()));
    let mut term = VdwForce::new(&spec, &model);
    let sigma = 1.5 / TWO_POW_SIXTH;
    let eps = 0.1 / 45.5625;
    let rc = 2.5 * sigma;
    assert!(close(
        eps,
        0.1 * (PI * PI / 2.0) / (4.0 * PI * PI * sigma.powi(6)),
        1e-13
    ));
    for e in directions() {
        for r in [0.8, 1.2, 1.5, 1.8, 2.5, 3.3] {
            let (f, w) = eval(&mut term, &model, &pair_pos(r, &e));
            let (u, fr) = lj_hand(eps, sigma, r);
            // Force on A0: −F ê (attractive F < 0 pulls A towards B).
            assert_vec_close(
                &(f[0] * V_A),
                &(-e * fr),
                1e-12,
                &format!("V_A f_A0 at r = {r}"),
            );
            assert_vec_close(
                &(f[2] * V_B),
                &(e * fr),
                1e-12,
                &format!("V_B f_B0 at r = {r}"),
            );
            let total: f64 = w.iter().sum();
            assert!(close(total, u, 1e-12), "U({r}) = {total}, hand {u}");
            assert!(close(w[0], w[2], 1e-14), "half of U on each node");
        }
        // Beyond r_c (3.34 nm): nothing.
        let (f, w) = eval(&mut term, &model, &pair_pos(rc + 1e-9, &e));
        assert_nothing(&f, &w, "beyond r_c");
    }
}

/// The default shifts the energy to zero at the cutoff (an unshifted
/// cutoff changes the energy whenever a pair crosses it, with no work
/// done): U(r) = U_LJ(r) − U_LJ(r_c), the forces unchanged.
#[test]
fn vdw_default_is_shifted() {
    let shifted = VdwSpec {
        hamaker_aj: 0.1,
        ..VdwSpec::default()
    };
    let plain = VdwSpec {
        shift: false,
        ..shifted.clone()
    };
    assert!(shifted.shift, "shift is the default");
    let model = model_of(pair(10.0).vdw(shifted.clone()));
    let sigma = 1.5 / TWO_POW_SIXTH;
    let eps = 0.1 / 45.5625;
    let rc = 2.5 * sigma;
    let e = Vec3::new(0.0, 1.0, 0.0);
    let u_rc = 4.0 * eps * ((sigma / rc).powi(12) - (sigma / rc).powi(6));
    for r in [1.2, 1.7, 2.5, rc - 1e-6] {
        let mut a = VdwForce::new(&shifted, &model);
        let mut b = VdwForce::new(&plain, &model);
        let (fa, wa) = eval(&mut a, &model, &pair_pos(r, &e));
        let (fb, wb) = eval(&mut b, &model, &pair_pos(r, &e));
        assert_eq!(fa, fb, "r = {r}: the shift changes no force");
        let (ua, ub): (f64, f64) = (wa.iter().sum(), wb.iter().sum());
        assert!(
            close(ua, ub - u_rc, 1e-12),
            "r = {r}: shifted {ua} = unshifted {ub} − U(r_c) {u_rc}"
        );
    }
    let mut a = VdwForce::new(&shifted, &model);
    let (_, w) = eval(&mut a, &model, &pair_pos(rc - 1e-9, &e));
    assert!(
        w.iter().sum::<f64>().abs() < 1e-9 * eps,
        "continuous at the cutoff"
    );
}

#[test]
fn vdw_default_cap_gives_no_repulsion() {
    // Default cap_factor 2^(1/6): below the minimum the force is
    // F(2^(1/6)σ) = (24ε/r)(2(σ/r)¹² − (σ/r)⁶) = 0 up to the rounding of
    // 2·¼ − ½ (~1e-16 of 24ε/r, i.e. ~2e-15 ε/σ; bound 1e-13 ε/σ) and the
    // energy stays at −ε (unshifted).
    let spec = VdwSpec {
        hamaker_aj: 0.1,
        shift: false,
        ..VdwSpec::default()
    };
    let model = model_of(pair(10.0).vdw(spec.clone()));
    let mut term = VdwForce::new(&spec, &model);
    let eps = 0.1 / 45.5625;
    let sigma = 1.5 / TWO_POW_SIXTH;
    for r in [0.0, 1e-12, 0.3, 1.0, 1.49] {
        let e = Vec3::new(0.0, 0.6, 0.8);
        let (f, w) = eval(&mut term, &model, &pair_pos(r, &e));
        assert!(
            (f[0] * V_A).norm() < 1e-13 * eps / sigma,
            "force at r = {r}: {:?}",
            f[0]
        );
        assert!(f.iter().all(|x| x.iter().all(|c| c.is_finite())));
        let total: f64 = w.iter().sum();
        assert!(
            close(total, -eps, 1e-12),
            "U({r}) = {total}, want −ε = {}",
            -eps
        );
    }
}

#[test]
fn vdw_term_force_is_minus_the_energy_derivative_with_explicit_pair_parameters() {
    // [[vdw.pairs]] m–m: ε = 0.05 aJ, σ = 0.8 nm, r_c = 2σ (cutoff_nm =
    // 1.6); cap_factor 0.9 (r_cap = 0.72). Tolerance as in the `lj` test.
    for shift in [false, true] {
        let spec = VdwSpec {
            cap_factor: 0.9,
            shift,
            pairs: vec![mm_pair(0.05, 0.8, Some(1.6))],
            ..VdwSpec::default()
        };
        let model = model_of(pair(10.0).vdw(spec.clone()));
        let mut term = VdwForce::new(&spec, &model);
        let e = Vec3::new(-0.48, 0.6, 0.64);
        let h = 1e-6;
        let energy = |term: &mut VdwForce, r: f64| -> f64 {
            eval(term, &model, &pair_pos(r, &e)).1.iter().sum()
        };
        for k in 1..=80 {
            let r = 0.02 * k as f64;
            if (r - 0.72).abs() < 10.0 * h || r > 1.6 - 10.0 * h {
                continue;
            }
            let fd = -(energy(&mut term, r + h) - energy(&mut term, r - h)) / (2.0 * h);
            let (f, _) = eval(&mut term, &model, &pair_pos(r, &e));
            let force = (f[2] * V_B).dot(&e);
            assert!(
                (fd - force).abs() <= 1e-6 * force.abs().max(0.05 / 0.8),
                "shift {shift}, r = {r}: −dU/dr = {fd}, force {force}"
            );
            let (_, fr) = lj(0.05, 0.8, 1.6, 0.72, shift, r);
            assert!(close(force, fr, 1e-12) || (force - fr).abs() < 1e-15);
        }
    }
}

#[test]
fn intact_bonds_exclude_contact_and_vdw_broken_bonds_restore_them() {
    // Fiber a along x (nodes at x = 0..4, y = 0), fiber b along z through
    // (2, 0.5, z), z = −2..2: nodes a2 = (2, 0, 0) and b2 = (2, 0.5, 0) are
    // 0.5 nm apart, below the crossover distance (mean diameter 1 nm), so
    // with crossover = "bonded" they share one crossover bond; every other
    // a–b pair is at ≥ √(1 + 0.25) = 1.118 nm (no bond, outside contact's
    // R = 1). While the bond is intact neither contact (fiber form) nor van
    // der Waals acts on that pair; once broken both do:
    //   contact on a2: −15 c V (R − r)/δ ŷ = −15·(1/3)·0.5/3 ŷ = −(5/6) ŷ;
    //   vdW on a2: −F(0.5) ŷ / V (σ = 0.8, ε = 0.05, cap 0.5σ = 0.4 < 0.5).
    let mut b = fib("b", [2.0, 0.5, -2.0], 5, 1.0, 1.0);
    b.dir = [0.0, 0.0, 1.0];
    let spec = VdwSpec {
        cap_factor: 0.5,
        pairs: vec![mm_pair(0.05, 0.8, None)],
        ..VdwSpec::default()
    };
    let model = model_of(
        scene_of(&[fib("a", [0.0, 0.0, 0.0], 5, 1.0, 1.0), b])
            .vdw(spec.clone())
            .with(|s| s.bonds.crossover = Crossover::Bonded),
    );
    let (a2, b2) = (2usize, 7usize);
    assert!(((model.nodes.position[b2] - model.nodes.position[a2]).norm() - 0.5).abs() < 1e-5);
    let cross: Vec<usize> = model
        .bonds
        .iter()
        .enumerate()
        .filter(|(_, f)| f.kind == perinet::model::BondKind::Crossover)
        .map(|(k, _)| k)
        .collect();
    assert_eq!(cross.len(), 1);
    assert_eq!(
        model.bonds[cross[0]].entries(),
        2,
        "one crossover bond, two entries"
    );
    let mut states = perinet::physics::forces::bond_states(&model, false);
    assert!(model.intact_bond(&states, a2, b2));
    let pos = model.nodes.position.clone();
    let mut contact = ContactForce::new(&contact_spec(ContactForm::Fiber, 1.0, None), &model);
    let mut vdw = VdwForce::new(&spec, &model);
    let (fc_on, _) = eval(&mut contact, &model, &pos);
    assert!(
        fc_on.iter().all(|f| *f == Vec3::zeros()),
        "bonded pair: no contact"
    );
    let (fv_on, _) = eval(&mut vdw, &model, &pos);
    // Break the crossover bond (both entries, as the bond term does).
    let fam = &model.bonds[cross[0]];
    (0..fam.entries()).for_each(|e| states.mark_broken(cross[0], e));
    assert!(!model.intact_bond(&states, a2, b2));
    let (fc_off, _) = eval_in(&mut contact, &model, &mut states, &pos);
    let e = (pos[b2] - pos[a2]).normalize();
    let r = (pos[b2] - pos[a2]).norm();
    assert_vec_close(
        &fc_off[a2],
        &(-e * (15.0 / 3.0 * (1.0 - r) / 3.0)),
        1e-12,
        "contact on a2 after the break",
    );
    assert!(close(fc_off[a2].norm(), 5.0 / 6.0, 1e-4));
    assert_vec_close(
        &fc_off[b2],
        &(e * (15.0 / 3.0 * (1.0 - r) / 3.0)),
        1e-12,
        "contact on b2",
    );
    let (fv_off, _) = eval_in(&mut vdw, &model, &mut states, &pos);
    let (_, fr) = lj_hand(0.05, 0.8, r);
    assert!(fr > 0.0, "repulsive at 0.5 nm");
    assert_vec_close(
        &((fv_off[a2] - fv_on[a2]) * V_A),
        &(-e * fr),
        1e-10,
        "vdW of the pair after the break",
    );
}

#[test]
fn vdw_within_one_fiber_only_between_unbonded_nodes_when_asked() {
    // One fiber of 6 nodes (m = 3: node 0 is bonded to 1..3, node 5 to
    // 2..4). Node 5 is moved to (0, 1.2, 0). With ε = 0.05, σ = 0.8,
    // r_c = 2 nm the pairs within r_c are (0,1), (1,2), (2,3), (3,4) and
    // (0,2), ... at 1 and 2 nm (bonded: excluded), and (0,5) at 1.2 nm and
    // (1,5) at √(1 + 1.44) = 1.562 nm (unbonded). same_body = "exclude":
    // no vdW at all; "include_unbonded": on node 0 exactly −F(1.2) ŷ / V.
    for (same_body, on) in [
        (SameBody::Exclude, false),
        (SameBody::IncludeUnbonded, true),
    ] {
        let spec = VdwSpec {
            cap_factor: 0.5,
            shift: false,
            same_body,
            pairs: vec![mm_pair(0.05, 0.8, Some(2.0))],
            ..VdwSpec::default()
        };
        let model = model_of(scene_of(&[fib("a", [0.0, 0.0, 0.0], 6, 1.0, 1.0)]).vdw(spec.clone()));
        let mut pos = model.nodes.position.clone();
        pos[5] = pos[0] + Vec3::new(0.0, 1.2, 0.0);
        let mut term = VdwForce::new(&spec, &model);
        let (f, w) = eval(&mut term, &model, &pos);
        if !on {
            assert_nothing(&f, &w, "exclude");
            continue;
        }
        let (u05, f05) = lj_hand(0.05, 0.8, 1.2);
        let d15 = pos[5] - pos[1];
        let (u15, f15) = lj_hand(0.05, 0.8, d15.norm());
        assert_vec_close(&(f[0] * V_A), &(-Vec3::y() * f05), 1e-12, "node 0");
        assert_vec_close(&(f[1] * V_A), &(-d15.normalize() * f15), 1e-12, "node 1");
        assert_vec_close(
            &(f[5] * V_A),
            &(Vec3::y() * f05 + d15.normalize() * f15),
            1e-12,
            "node 5",
        );
        assert!(f[2] == Vec3::zeros() && f[3] == Vec3::zeros() && f[4] == Vec3::zeros());
        let total: f64 = w.iter().sum();
        assert!(close(total, u05 + u15, 1e-12));
    }
}

#[test]
fn vdw_conserves_momentum_in_a_random_cluster() {
    // 6 fibers of 3 nodes (d = 1, Δx = 1) and 6 of 2 (d = 2, Δx = 2) moved
    // to random points of a 3 nm cube, Hamaker defaults (σ, ε per pair from
    // the node sizes and volumes), cap 0.5, shift on. Σ V_i f_i = Σ −F ê over
    // pairs of opposite sign: zero to round-off.
    let names = [
        "a0", "a1", "a2", "a3", "a4", "a5", "b0", "b1", "b2", "b3", "b4", "b5",
    ];
    let fibers: Vec<Fib> = names
        .iter()
        .enumerate()
        .map(|(k, name)| {
            let (n, s) = if k < 6 { (3, 1.0) } else { (2, 2.0) };
            fib(name, [0.0, 4.0 * k as f64, 0.0], n, s, s)
        })
        .collect();
    let spec = VdwSpec {
        cap_factor: 0.5,
        shift: true,
        ..VdwSpec::default()
    };
    let model = model_of(scene_of(&fibers).vdw(spec.clone()));
    let mut term = VdwForce::new(&spec, &model);
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let vol = &model.nodes.volume;
    for _ in 0..5 {
        let pos = random_points(&mut rng, model.len(), 3.0);
        let (f, _) = eval(&mut term, &model, &pos);
        let mom: Vec3 = (0..model.len()).map(|i| f[i] * vol[i]).sum();
        let abs: f64 = (0..model.len()).map(|i| (f[i] * vol[i]).norm()).sum();
        assert!(abs > 0.0);
        assert!(
            mom.norm() <= 1e-14 * abs,
            "Σ V f = {mom:?} (Σ|V f| = {abs})"
        );
    }
}

// ------------------------------------------------------------------- runs

/// Two parallel fibers of 12 nodes (d = 1, Δx = 1) along x at y = ∓1.5,
/// the upper one shifted by half a spacing in x, fired at each other at
/// ±v along y (the initial velocity field is −v above y = 0.5, +v below
/// y = −0.5); contact fiber form, range 1 nm.
fn bounce(v: f64, dt: f64) -> SceneBuilder {
    scene_of(&[
        fib("lo", [0.0, -1.5, 0.0], 12, 1.0, 1.0),
        fib("hi", [0.5, 1.5, 0.0], 12, 1.0, 1.0),
    ])
    .with_run(dt_run(dt))
    .initial_velocity(InitialVelocitySpec::ramp(
        1,
        -0.5,
        0.5,
        [0.0, v, 0.0],
        [0.0, -v, 0.0],
    ))
}

/// Run control at the time step `dt`.
fn dt_run(dt: f64) -> RunSpec {
    RunSpec {
        dt_ns: Some(dt),
        ..RunSpec::default()
    }
}

/// Contact on: the fiber form of range 1 nm, skin 0.3 nm.
fn contact_on() -> ContactSpec {
    ContactSpec {
        skin_nm: 0.3,
        ..ContactSpec::default()
    }
}

struct Bounce {
    e0: f64,
    e_end: f64,
    min_gap_y: f64,
    steps: u64,
    v_lo: f64,
    v_hi: f64,
    max_contact: f64,
}

/// Runs the bounce until the fibers are back 3 nm apart, checking at
/// every step that no node of the upper fiber is below a node of the
/// lower one it faces (|Δx| < 1).
fn run_bounce(v: f64, dt: f64) -> Bounce {
    let mut sim = sim_of(bounce(v, dt).contact(contact_on()));
    assert_eq!(sim.model().len(), 24);
    assert_eq!(
        sim.model().bonds.len(),
        1,
        "fiber bonds only (crossovers decoupled)"
    );
    let e0 = sim.refresh_energies();
    assert_eq!(e0.terms, vec![("contact", 0.0)], "no contact at the start");
    assert!(e0.strain.abs() < 1e-20);
    let (lo, hi): (Vec<usize>, Vec<usize>) = (0..24).partition(|&i| i < 12);
    let mean_y = |s: &Simulation, idx: &[usize]| {
        idx.iter().map(|&i| s.state().pos[i].y).sum::<f64>() / idx.len() as f64
    };
    let mut min_gap_y = f64::INFINITY;
    let mut max_contact: f64 = 0.0;
    let mut last = None;
    for _ in 0..200_000 {
        let en = sim.step(true).expect("a stable step").expect("energies");
        max_contact = max_contact.max(en.terms[0].1);
        for &a in &lo {
            for &b in &hi {
                let (pa, pb) = (sim.state().pos[a], sim.state().pos[b]);
                if (pa.x - pb.x).abs() < 1.0 {
                    min_gap_y = min_gap_y.min(pb.y - pa.y);
                    assert!(
                        pb.y > pa.y,
                        "step {}: node {b} (y = {}) passed node {a} (y = {})",
                        sim.state().step,
                        pb.y,
                        pa.y
                    );
                }
            }
        }
        let sep = mean_y(&sim, &hi) - mean_y(&sim, &lo);
        let mean_vy = |idx: &[usize]| idx.iter().map(|&i| sim.state().vel[i].y).sum::<f64>();
        let receding = mean_vy(&hi) > 0.0 && mean_vy(&lo) < 0.0;
        if sep >= 3.0 && receding {
            last = Some(en);
            break;
        }
    }
    let en = last.expect("the fibers came apart again");
    let v_of =
        |idx: &[usize]| idx.iter().map(|&i| sim.state().vel[i].y).sum::<f64>() / idx.len() as f64;
    Bounce {
        e0: e0.total,
        e_end: en.total,
        min_gap_y,
        steps: sim.state().step,
        v_lo: v_of(&lo),
        v_hi: v_of(&hi),
        max_contact,
    }
}

#[test]
fn fibers_fired_at_each_other_bounce_and_conserve_energy() {
    // v = 400 nm/ns each. Kinetic energy 24·½ρVv² = 24·½·1e-6·(π/4)·1.6e5
    // = 1.508 aJ. A node pair at r = 0 stores 7.5 c V²/δ = 7.5·(4/(3π))
    // (π/4)²/3 = 0.654 aJ, far above the 2·½ρVv² = 0.126 aJ a facing pair
    // brings, so the fibers must bounce.
    //
    // Energy bound: velocity Verlet conserves a modified energy; for a
    // harmonic mode of frequency ω it differs from the true energy by at
    // most (ωh)²/4 of it (Störmer–Verlet keeps p² + ω²q²(1 − (ωh)²/4)
    // constant). The stiffest mode here: contact, a node facing at most two
    // partners, each of stiffness ≤ 15 c V/δ per node volume, relative
    // coordinate: ω_c² ≤ 2·2·15cV/(δρ) = 4·(5/3)/1e-6 (cV = 1/3, δ = 3),
    // ω_c ≤ 2582 /ns; bonds (Gershgorin): ω_b² ≤ 2 Σ cV/(|ξ|ρ) =
    // 2·(11/9)/1e-6, ω_b ≤ 1563 /ns. The kink of the contact force at the
    // range and the end effects make the estimate loose, so the bound is
    // taken twice the harmonic one: |ΔE| ≤ (ω_c h)²/2 · E0.
    let v = 400.0;
    let omega: f64 = (4.0 * (5.0 / 3.0) / RHO).sqrt();
    let mut errs = Vec::new();
    for dt in [2e-5, 1e-5] {
        let b = run_bounce(v, dt);
        let err = (b.e_end - b.e0).abs() / b.e0;
        let bound = 0.5 * (omega * dt).powi(2);
        println!(
            "bounce dt = {dt:e} ns: {} steps, E0 = {:.6} aJ, E_end = {:.6} aJ, |ΔE|/E0 = {err:.3e} (bound {bound:.3e}), min Δy = {:.4} nm, max contact energy {:.4} aJ, final v_y lo {:.2} hi {:.2}",
            b.steps, b.e0, b.e_end, b.min_gap_y, b.max_contact, b.v_lo, b.v_hi
        );
        assert!(
            close(b.e0, 24.0 * 0.5 * RHO * V_A * v * v, 1e-6),
            "E0 = {}",
            b.e0
        );
        assert!(b.max_contact > 0.05 * b.e0, "the fibers were in contact");
        assert!(
            b.min_gap_y > 0.0 && b.min_gap_y < 0.866,
            "min Δy {}",
            b.min_gap_y
        );
        assert!(
            b.v_lo < -0.5 * v && b.v_hi > 0.5 * v,
            "bounced: {} {}",
            b.v_lo,
            b.v_hi
        );
        assert!(err <= bound, "|ΔE|/E0 = {err:e} above the bound {bound:e}");
        errs.push(err);
    }
    println!("energy error ratio dt/(dt/2): {:.2}", errs[0] / errs[1]);
}

/// What a run of two fibers grown from the same seed box shows.
struct Coincident {
    gap0: f64,
    w0: f64,
    e0: f64,
    e_end: f64,
    min_sep: f64,
    max_strain: f64,
    max_stretch: f64,
    contact_end: f64,
}

impl Coincident {
    /// The total energy kept within velocity Verlet's bound for the
    /// stiffest mode ω (/ns) at dt = 1e-5 ns: |E_end − E0| ≤ ½(ω dt)² E0.
    fn assert_energy_within_verlet_bound(&self, omega: f64) {
        let bound = 0.5 * (omega * 1e-5).powi(2);
        assert!(
            (self.e_end - self.e0).abs() <= bound * self.e0,
            "{} → {}",
            self.e0,
            self.e_end
        );
    }
}

/// Two fibers of 8 nodes (d = 1, Δx = 1) grown from one seed box of edges
/// `seed_box`, contact fiber form R = 1, dt = 1e-5 ns.
fn coincident(seed_box: [f64; 3]) -> SceneBuilder {
    scene_seeded(
        &[
            fib("a", [0.0, 0.0, 0.0], 8, 1.0, 1.0),
            fib("b", [0.0, 0.0, 0.0], 8, 1.0, 1.0),
        ],
        seed_box,
    )
    .with_run(dt_run(1e-5))
    .contact(contact_on())
}

/// [`coincident`] run for `steps` steps.
fn run_coincident(seed_box: [f64; 3], steps: usize) -> Coincident {
    let mut sim = sim_of(coincident(seed_box));
    let n = 8;
    let gap0 = (0..n)
        .map(|k| (sim.state().pos[k] - sim.state().pos[n + k]).norm())
        .fold(0.0, f64::max);
    let e0 = sim.refresh_energies();
    let w0 = e0.terms[0].1;
    let mut max_strain: f64 = 0.0;
    let mut max_stretch: f64 = 0.0;
    let mut last = e0.clone();
    for _ in 0..steps {
        let en = sim.step(true).expect("no instability").unwrap();
        assert!(en.total.is_finite());
        max_strain = max_strain.max(en.strain);
        for f in [0, n] {
            for k in 0..n - 1 {
                let l = (sim.state().pos[f + k + 1] - sim.state().pos[f + k]).norm();
                max_stretch = max_stretch.max((l - 1.0).abs());
            }
        }
        last = en;
    }
    assert!(sim
        .state()
        .pos
        .iter()
        .chain(&sim.state().vel)
        .all(|p| p.iter().all(|c| c.is_finite())));
    let min_sep = (0..n)
        .flat_map(|a| (n..2 * n).map(move |b| (a, b)))
        .map(|(a, b)| (sim.state().pos[a] - sim.state().pos[b]).norm())
        .fold(f64::INFINITY, f64::min);
    Coincident {
        gap0,
        w0,
        e0: e0.total,
        e_end: last.total,
        min_sep,
        max_strain,
        max_stretch,
        contact_end: last.terms[0].1,
    }
}

#[test]
fn coincident_fibers_separate_without_nan_and_with_small_strain() {
    // Two fibers of 8 nodes grown from the same seed box, thin along the
    // fiber (1e-12 nm in x, 1e-6 nm in y and z): facing nodes k, k within
    // ~1e-6 nm, offset (nearly) across the fibers. Contact (fiber form,
    // R = 1) pushes each pair apart along that offset, the same for every
    // pair, with force density 15cV(R − r)/δ = (5/3)(1 − r): the relative
    // coordinate obeys r̈ = 2(5/3)(1 − r)/ρ, ω = √(3.33e6) = 1826 /ns, and
    // reaches R at ωt = π/2, t = 0.86 ps; the stored contact energy
    // 8·7.5 c V²/δ = 8·0.654 aJ becomes kinetic. dt = 1e-5 ns (ωh = 0.018),
    // 200 steps = 2 ps.
    // Strain: the force is the same on every node but for (i) the offset's
    // axial part, |Δx|/|Δ| ≤ 1e-12/1e-7 = 1e-5 (same for every pair, so it
    // moves the fibers rigidly too), and (ii) the k, k ± 1 pairs at
    // 1 ± 1e-12 nm (gap ≤ 1e-12 nm: a relative force of 1e-12). Strain
    // energy is second order in the non-uniformity, ≲ (1e-5)² W0 = 1e-10
    // W0; asserted below 1e-6 W0.
    let c = run_coincident([1e-12, 1e-6, 1e-6], 200);
    println!(
        "coincident fibers (lateral offset): start within {:.2e} nm, W0 = {:.4} aJ, after 200 steps min node distance {:.4} nm, strain max {:.3e} aJ, max |stretch| {:.2e}, total {:.6} → {:.6}",
        c.gap0, c.w0, c.min_sep, c.max_strain, c.max_stretch, c.e0, c.e_end
    );
    assert!(c.gap0 < 2e-6, "nodes start within {:e} nm", c.gap0);
    let hand = 8.0 * 7.5 * (1.0 / 3.0) * V_A / 3.0;
    assert!(
        (c.w0 - hand).abs() < 1e-5 * hand,
        "initial contact energy {} vs ~{hand}",
        c.w0
    );
    assert!(c.min_sep > 1.0, "every node is out of contact range");
    assert_eq!(c.contact_end, 0.0);
    assert!(
        c.max_strain <= 1e-6 * c.w0,
        "strain {:e} vs contact {:e}",
        c.max_strain,
        c.w0
    );
    // Energy: the bound of the bounce test, (ωh)²/2 with ω = 1826 /ns.
    c.assert_energy_within_verlet_bound(1826.0);
}

#[test]
fn coincident_fibers_from_a_cubic_seed_box_separate_without_nan() {
    // As above with a 1e-6 nm cubic seed box: the offset now has an axial
    // part comparable to its lateral one (for this scene's seeds, 4.6e-7 nm
    // along x against 1.5e-7 nm across), so the fibers also slide along
    // each other, the k, k ± 1 pairs come into range and the end nodes,
    // which lack one of those partners, are flung ahead: strain energy is
    // no longer negligible. What is asserted is only what holds for any
    // offset: no NaN, the fibers out of range after 2 ps, the energy kept
    // within the velocity-Verlet bound, and strain below the contact
    // energy it came from.
    let c = run_coincident([1e-6, 1e-6, 1e-6], 200);
    println!(
        "coincident fibers (cubic seed box): start within {:.2e} nm, W0 = {:.4} aJ, after 200 steps min node distance {:.4} nm, strain max {:.3e} aJ ({:.2}% of W0), max |stretch| {:.3}, total {:.6} → {:.6}",
        c.gap0, c.w0, c.min_sep, c.max_strain, 100.0 * c.max_strain / c.w0, c.max_stretch, c.e0, c.e_end
    );
    assert!(c.gap0 < 2e-6);
    assert!(c.min_sep > 1.0, "every node is out of contact range");
    assert!(c.max_strain < c.w0);
    c.assert_energy_within_verlet_bound(2582.0);
}

#[test]
fn exactly_coincident_fibers_separate_along_the_fallback_direction() {
    // Seed box of side 1e-100 nm: the two fibers' nodes coincide to within
    // 1e-100 nm, and so do their reference positions, so
    // `separation_direction` falls back to ±e with e = (1, 2, 3)/√14 by
    // index (+e from the lower index): fiber a (nodes 0..8) is pushed along
    // −e, fiber b along +e, with the force (5/3)·R per node from its
    // coincident partner (the k ± 1 pairs sit at exactly the range, gap 0).
    // e is along no axis, so the fibers (along x) separate sideways: once
    // the lateral distance exceeds the 1 nm range the contact stops.
    // Checked: finite throughout, initial forces by hand, the fibers out of
    // range after the run, strain small against the contact energy, and
    // the energy kept within the second-order velocity-Verlet bound
    // ½(ω_c h)² of the bounce test (no sign flips of the force now).
    let mut sim = sim_of(coincident([1e-100; 3]));
    let n = 8;
    for k in 0..n {
        assert!((sim.state().pos[k] - sim.state().pos[n + k]).norm() < 1e-99);
    }
    let e0 = sim.refresh_energies();
    let e = Vec3::new(1.0, 2.0, 3.0) / 14f64.sqrt();
    for k in 0..n {
        let f = sim.state().force[k];
        assert!(f.iter().all(|c| c.is_finite()));
        let want = -e * (5.0 / 3.0);
        assert!((f - want).norm() < 1e-9, "node {k}: {f:?} vs {want:?}");
        assert!((sim.state().force[n + k] + want).norm() < 1e-9);
    }
    let mut last = e0.clone();
    let mut max_strain: f64 = 0.0;
    for _ in 0..400 {
        let en = sim.step(true).expect("no instability").unwrap();
        max_strain = max_strain.max(en.strain);
        last = en;
    }
    let min_sep = (0..n)
        .flat_map(|k| (0..n).map(move |l| (k, l)))
        .map(|(k, l)| (sim.state().pos[k] - sim.state().pos[n + l]).norm())
        .fold(f64::INFINITY, f64::min);
    let err = (last.total - e0.total).abs() / e0.total;
    println!(
        "exactly coincident fibers: after {} steps closest nodes {min_sep:.4} nm apart, strain max {max_strain:.3e} aJ (initial contact {:.4} aJ), total {:.6} → {:.6} (|ΔE|/E0 = {err:.2e})",
        sim.state().step, e0.terms[0].1, e0.total, last.total
    );
    assert!(sim
        .state()
        .pos
        .iter()
        .chain(&sim.state().vel)
        .all(|p| p.iter().all(|c| c.is_finite())));
    assert!(min_sep > 1.0, "out of contact range: {min_sep}");
    assert!(
        max_strain < 0.01 * e0.terms[0].1,
        "sideways separation strains the fibers little: {max_strain:e}"
    );
    let bound = 0.5 * (2582.0f64 * 1e-5).powi(2);
    assert!(err <= bound, "|ΔE|/E0 = {err:e} > {bound:e}");
}

/// Two parallel fibers of 10 nodes (d = 1, Δx = 1) at y = 0 and y = 1.5,
/// van der Waals on with the polymer Hamaker constant and cap_factor = 0.9
/// (r_cap = 0.80 nm: inactive, all pair distances stay above 1.4 nm), no
/// contact. σ = 1/2^(1/6) = 0.891 nm, minimum at 1 nm, r_c = 2.5σ = 2.227 nm.
fn vdw_pair() -> SceneBuilder {
    scene_of(&[
        fib("a", [0.0, 0.0, 0.0], 10, 1.0, 1.0),
        fib("b", [0.0, 1.5, 0.0], 10, 1.0, 1.0),
    ])
}

/// Van der Waals on: the polymer Hamaker constant, cutoff 2.5σ, cap 0.9,
/// skin 0.3 nm.
fn vdw_on() -> VdwSpec {
    VdwSpec {
        hamaker_aj: 0.065,
        cutoff_factor: 2.5,
        cap_factor: 0.9,
        skin_nm: 0.3,
        ..VdwSpec::default()
    }
}

fn separation(sim: &Simulation) -> f64 {
    (10..20).map(|i| sim.state().pos[i].y).sum::<f64>() / 10.0
        - (0..10).map(|i| sim.state().pos[i].y).sum::<f64>() / 10.0
}

/// Recomputes `state.force` at the current positions (after positions are
/// set by hand; the step's first half kick uses the stored forces, and
/// `Simulation` has no public re-evaluation: `refresh_energies` restores
/// the old forces). These scenes have no boundary conditions, so the
/// forces are the sum of the terms'.
fn reevaluate_forces(sim: &mut Simulation) {
    let n = sim.model().len();
    let mut total = vec![Vec3::zeros(); n];
    let (model, state, terms) = sim.terms_mut_with_state();
    for term in terms.iter_mut() {
        let (f, _) = eval(term.as_mut(), model, &state.pos);
        for (t, x) in total.iter_mut().zip(f) {
            *t += x;
        }
    }
    sim.forces_mut().copy_from_slice(&total);
}

fn vdw_forces(sim: &mut Simulation) -> (Vec<Vec3>, Vec<f64>) {
    let (model, state, terms) = sim.terms_mut_with_state();
    let term = terms
        .iter_mut()
        .find(|t| t.name() == "vdw")
        .expect("a vdw term");
    eval(term.as_mut(), model, &state.pos)
}

/// Puts fiber B (nodes 10..20) at A + gap·ŷ, every node at rest, and
/// re-evaluates the forces.
fn place_b_at(sim: &mut Simulation, gap: f64) {
    for i in 0..10 {
        let p = sim.state().pos[i] + Vec3::new(0.0, gap, 0.0);
        sim.positions_mut()[10 + i] = p;
    }
    sim.velocities_mut()
        .iter_mut()
        .for_each(|v| *v = Vec3::zeros());
    reevaluate_forces(sim);
}

/// Pair-list builds of the vdW term so far.
fn vdw_list_builds(sim: &Simulation) -> u64 {
    sim.list_builds_per_term()[sim.terms().iter().position(|t| t.name() == "vdw").unwrap()]
}

/// The vdW pair of [`vdw_attracts_within_the_cutoff_and_is_exactly_zero_beyond`]
/// pulled apart, at rest, just beyond the cutoff `rc` and far beyond it:
/// the vdW force and energy are exactly zero, and moving the fiber rebuilt
/// the list.
fn nothing_beyond_the_cutoff(sim: &mut Simulation, rc: f64) {
    // Pulled apart, at rest, just beyond the cutoff (r_c + 0.05: still in
    // the Verlet list, whose reach is r_c + skin = r_c + 0.3) and far
    // beyond it: the vdW force and energy are exactly zero.
    let builds_before = vdw_list_builds(sim);
    for gap in [rc + 0.05, rc + 1.0] {
        place_b_at(sim, gap);
        let (f, w) = vdw_forces(sim);
        assert_nothing(&f, &w, &format!("vdW beyond the cutoff (gap {gap})"));
        let s = separation(sim);
        for _ in 0..5 {
            sim.step(false).unwrap();
            let (f, _) = vdw_forces(sim);
            assert!(f.iter().all(|x| *x == Vec3::zeros()));
        }
        // Both fibers have the same shape (B is A moved by gap·ŷ), so the
        // bond forces are the same on both and the separation of their
        // means stays put up to rounding.
        assert!(
            (separation(sim) - s).abs() < 1e-12,
            "no attraction beyond the cutoff: {} → {}",
            s,
            separation(sim)
        );
    }
    let builds_after = vdw_list_builds(sim);
    assert!(
        builds_after >= builds_before + 2,
        "moving the fiber rebuilt the list"
    );
}

#[test]
fn vdw_attracts_within_the_cutoff_and_is_exactly_zero_beyond() {
    // Force on an interior node of B from A (σ = 0.8909 nm, ε = A V²/(4π²σ⁶)
    // = 0.065(π/4)²/(4π²/2) = 2.031e-3 aJ): the facing pair at 1.5 nm,
    // (σ/r)⁶ = 0.04389, F = (24ε/1.5)(2·0.04389² − 0.04389) = −1.301e-3 nN;
    // the two diagonal pairs at √(1.5² + 1) = 1.803 nm, (σ/r)⁶ = 0.01447,
    // F = −3.80e-4 nN, y part ×1.5/1.803; the next at 2.5 nm > r_c. Total
    // −1.93e-3 nN, a = F/(ρV) = 2.46e3 nm/ns². In 5 steps from rest (t =
    // 5 dt) each fiber moves ½at², the separation shrinks by a t²; the
    // force grows as they approach and the end nodes miss a partner, so
    // the shrink is checked within a factor 2 of that.
    let sigma = 1.0 / TWO_POW_SIXTH;
    let rc = 2.5 * sigma;
    let mut sim = sim_of(vdw_pair().vdw(vdw_on()));
    let s0 = separation(&sim);
    assert!((s0 - 1.5).abs() < 1e-5);
    let (f, _) = vdw_forces(&mut sim);
    for i in 0..10 {
        assert!(
            f[i].y > 0.0 && f[10 + i].y < 0.0,
            "node {i}: attracted towards the other fiber"
        );
    }
    let fy = (f[15] * sim.model().nodes.volume[15]).y;
    assert!(
        (fy + 1.93e-3).abs() < 0.01e-3,
        "force on an interior node {fy} nN, hand −1.93e-3"
    );
    let mut prev = s0;
    for _ in 0..5 {
        sim.step(false).unwrap();
        let s = separation(&sim);
        assert!(s < prev, "separation shrinks: {s} after {prev}");
        prev = s;
    }
    let t5 = 5.0 * sim.dt();
    let hand = 1.93e-3 / (RHO * V_A) * t5 * t5;
    println!("vdW: separation {s0:.6} → {prev:.6} nm in 5 steps of {:.3e} ns (hand estimate of the shrink {hand:.4} nm)", sim.dt());
    assert!(
        s0 - prev > 0.5 * hand && s0 - prev < 2.0 * hand,
        "shrink {} vs hand {hand}",
        s0 - prev
    );

    // Pulled apart, at rest, just beyond the cutoff and far beyond it.
    nothing_beyond_the_cutoff(&mut sim, rc);

    // Brought back to 1.5 nm: attraction again.
    place_b_at(&mut sim, 1.5);
    let (f, _) = vdw_forces(&mut sim);
    for i in 0..10 {
        assert!(f[i].y > 0.0 && f[10 + i].y < 0.0, "attracted again");
    }
    let s = separation(&sim);
    for _ in 0..5 {
        sim.step(false).unwrap();
    }
    assert!(separation(&sim) < s, "the separation shrinks again");
}

// ----------------------------------------------------------- on / off

fn positions_bits(sim: &Simulation) -> Vec<[u64; 6]> {
    sim.state()
        .pos
        .iter()
        .zip(&sim.state().vel)
        .map(|(p, v)| [p.x, p.y, p.z, v.x, v.y, v.z].map(f64::to_bits))
        .collect()
}

fn run_steps(scene: &Scene, n: usize) -> (Simulation, Vec<[u64; 6]>) {
    let mut sim = Simulation::from_scene(scene).unwrap();
    for _ in 0..n {
        sim.step(false).unwrap();
    }
    let bits = positions_bits(&sim);
    (sim, bits)
}

/// The scene of `scene` with the TOML `table` appended, read as a file.
fn with_table(scene: SceneBuilder, table: &str) -> Scene {
    let text = format!("{}\n{table}\n", build(scene).to_toml().unwrap());
    Scene::from_toml_str(&text, "test", &[]).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn a_term_turned_off_is_bit_identical_to_a_scene_without_it() {
    // Contact: the bounce (the fibers do touch within 400 steps at
    // dt = 2e-5: contact at ~2.7 ps = 135 steps).
    let none = build(bounce(400.0, 2e-5));
    let off = with_table(bounce(400.0, 2e-5), "[contact]\nenabled = false");
    let on = build(bounce(400.0, 2e-5).contact(contact_on()));
    let (s_none, b_none) = run_steps(&none, 400);
    let (s_off, b_off) = run_steps(&off, 400);
    let (s_on, b_on) = run_steps(&on, 400);
    assert_eq!(b_none, b_off, "[contact] enabled = false vs no [contact]");
    assert_ne!(
        b_none, b_on,
        "with contact on the run differs (the fibers touch)"
    );
    let names = |s: &Simulation| s.terms().iter().map(|t| t.name()).collect::<Vec<_>>();
    assert_eq!(names(&s_none), vec!["strain"]);
    assert_eq!(
        names(&s_off),
        vec!["strain"],
        "a term that is off is not built"
    );
    assert_eq!(names(&s_on), vec!["strain", "contact"]);
    assert_eq!(s_off.list_builds_per_term()[0], 0, "bonds build no list");
    assert!(
        s_on.list_builds_per_term()[1] >= 2,
        "contact rebuilt its list as the fibers moved"
    );

    // Van der Waals.
    let none = build(vdw_pair());
    let off = with_table(vdw_pair(), "[vdw]\nenabled = false\nhamaker_aj = 0.065");
    assert_eq!(off.vdw, None, "`enabled = false` reads as no table");
    let on = build(vdw_pair().vdw(vdw_on()));
    let (s_none, b_none) = run_steps(&none, 50);
    let (s_off, b_off) = run_steps(&off, 50);
    let (s_on, b_on) = run_steps(&on, 50);
    assert_eq!(b_none, b_off, "[vdw] enabled = false vs no [vdw]");
    assert_ne!(b_none, b_on);
    assert_eq!(names(&s_none), vec!["strain"]);
    assert_eq!(names(&s_off), vec!["strain"]);
    assert_eq!(names(&s_on), vec!["strain", "vdw"]);
    assert!(s_on.list_builds_per_term()[1] >= 1);
    // Energies report no column for a term that is off.
    assert!(s_off.energies().terms.is_empty());
}

#[test]
fn shipped_scenes_with_a_term_off_match_the_scene_without_it() {
    // test1_stretch_vdw.toml = test1_stretch.toml + [vdw]; with
    // vdw.enabled = false it must give the bits of test1_stretch.toml. And
    // test1_stretch.toml with contact.enabled = false must give the bits of
    // the same scene with its [contact] table removed. 4 fibers per family
    // (800 nodes), 30 steps.
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenes");
    let small = [
        "families.0.count=4".to_string(),
        "families.1.count=4".to_string(),
    ];
    let with = |extra: &str| {
        let mut s = small.to_vec();
        s.push(extra.to_string());
        s
    };
    let base = Scene::from_file(&dir.join("test1_stretch.toml"), &small).unwrap();
    let vdw_off = Scene::from_file(
        &dir.join("test1_stretch_vdw.toml"),
        &with("vdw.enabled=false"),
    )
    .unwrap();
    assert!(vdw_off.vdw.is_none(), "`enabled = false` reads as no table");
    let (s_base, b_base) = run_steps(&base, 30);
    let (s_vdw_off, b_vdw_off) = run_steps(&vdw_off, 30);
    assert_eq!(
        b_base, b_vdw_off,
        "test1_stretch_vdw with vdw off vs test1_stretch"
    );
    assert!(s_vdw_off.terms().iter().all(|t| t.name() != "vdw"));
    assert!(s_base.terms().iter().any(|t| t.name() == "contact"));

    let contact_off = Scene::from_file(
        &dir.join("test1_stretch.toml"),
        &with("contact.enabled=false"),
    )
    .unwrap();
    let mut no_contact = base.clone();
    no_contact.contact = None;
    let (s_off, b_off) = run_steps(&contact_off, 30);
    let (_, b_none) = run_steps(&no_contact, 30);
    assert_eq!(
        b_off, b_none,
        "test1_stretch with contact off vs without [contact]"
    );
    assert!(s_off.terms().iter().all(|t| t.name() != "contact"));
}

// ------------------------------------------------------------ validation

/// A valid one-fiber scene as text, plus the tables `extra`.
fn base_with(extra: &str) -> String {
    let base = build(scene_of(&[fib("a", [0.0, 0.0, 0.0], 4, 1.0, 1.0)]));
    format!("{}\n{extra}", base.to_toml().unwrap())
}

fn rejected(extra: &str) -> String {
    match Scene::from_toml_str(&base_with(extra), "bad scene", &[]) {
        Ok(_) => panic!("accepted:\n{extra}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn new_scene_fields_reject_nonsense_naming_field_and_value() {
    // (table text, field, value as printed)
    let cases: &[(&str, &str, &str)] = &[
        ("[contact]\nrange_nm = 0.0", "contact.range_nm", "0"),
        ("[contact]\nrange_nm = -1.0", "contact.range_nm", "-1"),
        ("[contact]\nrange_nm = nan", "contact.range_nm", "NaN"),
        ("[contact]\nrange_nm = inf", "contact.range_nm", "inf"),
        ("[contact]\nskin_nm = -0.1", "contact.skin_nm", "-0.1"),
        ("[contact]\nlattice_constant_nm = 0.0", "contact.lattice_constant_nm", "0"),
        ("[contact]\nform = \"lammps\"\nlattice_constant_nm = -2.0", "contact.lattice_constant_nm", "-2"),
        ("[vdw]\nhamaker_aj = -0.065", "vdw.hamaker_aj", "-0.065"),
        ("[vdw]\ncutoff_factor = 0.0", "vdw.cutoff_factor", "0"),
        ("[vdw]\ncap_factor = 2.5", "vdw.cap_factor", "2.5"),
        ("[vdw]\ncutoff_factor = 2.0\ncap_factor = 3.0", "vdw.cap_factor", "3"),
        ("[vdw]\ncap_factor = 0.0", "vdw.cap_factor", "0"),
        ("[vdw]\nskin_nm = -1.0", "vdw.skin_nm", "-1"),
        ("[vdw]\n[[vdw.pairs]]\nmaterials = [\"m\", \"steel\"]", "vdw.pairs[0].materials[1]", "steel"),
        ("[vdw]\n[[vdw.pairs]]\nmaterials = [\"m\", \"m\"]\nsigma_nm = 0.0", "vdw.pairs[0].sigma_nm", "0"),
        ("[vdw]\n[[vdw.pairs]]\nmaterials = [\"m\", \"m\"]\nepsilon_aj = -0.01", "vdw.pairs[0].epsilon_aj", "-0.01"),
        ("[vdw]\n[[vdw.pairs]]\nmaterials = [\"m\", \"m\"]\nhamaker_aj = -1.0", "vdw.pairs[0].hamaker_aj", "-1"),
        ("[vdw]\n[[vdw.pairs]]\nmaterials = [\"m\", \"m\"]\ncutoff_nm = 0.0", "vdw.pairs[0].cutoff_nm", "0"),
        (
            "[vdw]\ncap_factor = 1.0\n[[vdw.pairs]]\nmaterials = [\"m\", \"m\"]\nsigma_nm = 1.0\ncutoff_nm = 0.9",
            "vdw.pairs[0].cutoff_nm",
            "0.9",
        ),
    ];
    for (extra, field, value) in cases {
        let msg = rejected(extra);
        let want = format!("`{field}` = {value}");
        assert!(
            msg.contains(&want),
            "for\n{extra}\nthe error should name {want}; got: {msg}"
        );
        // And it is a value error, not a parse error.
        assert!(msg.starts_with("invalid value for"), "{msg}");
    }
    // Also through --set overrides.
    let e = Scene::from_toml_str(&base_with("[vdw]\n"), "bad", &["vdw.cap_factor=2.5".into()])
        .unwrap_err();
    assert!(
        matches!(&e, Error::Invalid { field, value, .. } if field == "vdw.cap_factor" && value == "2.5"),
        "{e}"
    );
}

#[test]
fn unknown_contact_form_and_misspelt_keys_are_parse_errors_naming_them() {
    let msg = rejected("[contact]\nform = \"lamps\"\n");
    assert!(msg.contains("lamps") && msg.contains("form"), "{msg}");
    assert!(
        msg.contains("lammps") && msg.contains("fiber"),
        "the error lists the forms: {msg}"
    );
    for (extra, key) in [
        ("[vdw]\nhamakr_aj = 0.065\n", "hamakr_aj"),
        ("[vdw]\ncutof_factor = 2.5\n", "cutof_factor"),
        ("[contact]\nrange = 1.0\n", "range"),
        (
            "[vdw]\n[[vdw.pairs]]\nmaterials = [\"m\", \"m\"]\nsigma = 1.0\n",
            "sigma",
        ),
    ] {
        let msg = rejected(extra);
        assert!(
            msg.contains(&format!("unknown field `{key}`")),
            "for {extra:?}: {msg}"
        );
        assert!(
            msg.contains("line"),
            "the parse error gives the line: {msg}"
        );
    }
    let msg = rejected("[vdw]\nsame_body = \"everything\"\n");
    assert!(
        msg.contains("everything") && msg.contains("same_body"),
        "{msg}"
    );
}

#[test]
fn off_tables_are_still_parsed_and_valid_tables_accepted() {
    // `enabled = false` reads as no table: its keys must still parse (a
    // misspelt one is an error), its values take no part in the run.
    let msg = rejected("[contact]\nenabled = false\nrange = 1.0\n");
    assert!(msg.contains("range"), "{msg}");
    let msg = rejected("[vdw]\nenabled = 0\n");
    assert!(msg.contains("enabled"), "{msg}");
    let off = Scene::from_toml_str(
        &base_with("[contact]\nenabled = false\nrange_nm = -1.0\n"),
        "off",
        &[],
    )
    .unwrap();
    assert_eq!(off.contact, None);
    // Valid settings are accepted.
    for extra in [
        "[contact]\n",
        "[contact]\nform = \"lammps\"\nlattice_constant_nm = 1.0\nskin_nm = 0.0\n",
        "[vdw]\n",
        "[vdw]\nshift = true\ncap_factor = 0.5\nsame_body = \"include_unbonded\"\n[[vdw.pairs]]\nmaterials = [\"m\", \"m\"]\nepsilon_aj = 0.0\nsigma_nm = 1.0\ncutoff_nm = 2.0\n",
    ] {
        Scene::from_toml_str(&base_with(extra), "good", &[]).unwrap_or_else(|e| panic!("{extra}: {e}"));
    }
}

/// The pair stiffness the adaptive step reads (`add_pair_stiffness`) on the
/// pair model, against its formulas at distances from below the cap to
/// beyond cutoff + skin, for three skins: contact 15 c̄ V_j/δ̄ while
/// r < d + skin; van der Waals U''(max(r − skin, r_cap)) clamped at 0, over
/// V_i, while r − skin < r_c. Both passes skip a pair surely beyond the
/// cutoff plus the skin before its root; the skip must give the formula's
/// 0 and nothing else.
#[test]
fn pair_stiffness_follows_its_formula_up_to_cutoff_plus_skin() {
    use perinet::base::neighbors::VerletList;
    use perinet::physics::forces::vdw::lj_curvature;
    use perinet::physics::forces::ForceTerm;
    let spec = VdwSpec {
        hamaker_aj: 0.1,
        cap_factor: 0.5,
        ..VdwSpec::default()
    };
    let range = 1.0;
    let model = model_of(pair(10.0).vdw(spec.clone()));
    let vdw = VdwForce::new(&spec, &model);
    let contact = ContactForce::new(&contact_spec(ContactForm::Fiber, range, None), &model);
    let (eps, sigma, rc) = vdw.pair_params(0, 2, &model);
    let r_cap = 0.5 * sigma;
    let cutoff = vdw.pair_list().unwrap().cutoff.max(range);
    let e = Vec3::new(0.48, 0.6, 0.64);
    let mut nonzero = [0; 2];
    // Skins from a fraction of σ to beyond the width of U'' > 0 (so that
    // a skip that forgot the skin would drop pairs the formula counts).
    for skin in [0.3, 1.0, 3.0] {
        let top = rc + 2.0 * skin;
        for step in 0..=400 {
            let r = 0.2 + (top - 0.2) * f64::from(step) / 400.0;
            let pos = pair_pos(r, &e);
            let mut list = VerletList::new(cutoff, skin);
            list.update(&pos);
            // The margin the pairs are counted within: less than the skin.
            let margin = 0.5 * skin;
            let mut k = vec![0.0; 4];
            vdw.add_pair_stiffness(&model, &pos, (&list, margin), &mut k);
            let r_near = (pos[2] - pos[0]).norm() - margin;
            let u2 = if r_near < rc {
                lj_curvature(eps, sigma, r_near.max(r_cap)).max(0.0)
            } else {
                0.0
            };
            let ok = |got: f64, want: f64| (got - want).abs() <= 1e-12 * want.abs();
            assert!(
                ok(k[0], u2 / V_A),
                "vdW on A at r = {r}, skin {skin}: {}",
                k[0]
            );
            assert!(
                ok(k[2], u2 / V_B),
                "vdW on B at r = {r}, skin {skin}: {}",
                k[2]
            );
            nonzero[0] += usize::from(u2 > 0.0);
            let mut k = vec![0.0; 4];
            contact.add_pair_stiffness(&model, &pos, (&list, margin), &mut k);
            let inside = r < range + margin;
            let (want_a, want_b) = if inside { (K_ON_A, K_ON_B) } else { (0.0, 0.0) };
            assert!(
                ok(k[0], want_a),
                "contact on A at r = {r}, skin {skin}: {}",
                k[0]
            );
            assert!(
                ok(k[2], want_b),
                "contact on B at r = {r}, skin {skin}: {}",
                k[2]
            );
            nonzero[1] += usize::from(inside);
        }
    }
    // Both formulas are non-zero over part of the sweep and zero beyond.
    assert!(nonzero[0] > 50 && nonzero[0] < 1000, "{nonzero:?}");
    assert!(nonzero[1] > 50 && nonzero[1] < 1000, "{nonzero:?}");
}
