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
    (e.iter().sum(), f.iter().zip(v).map(|(f, v)| f * *v).collect())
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
        eprintln!("seed {seed}: energy {e0:e} aJ, largest force {scale:e} nN, worst FD error {worst:e}");
        assert!(worst < 1e-7, "force vs -dE/dx: {worst:e}");
    }
}

#[test]
#[ignore]
fn debug_wavy() {
    use perinet::verify::analytic::bending::{measure_cantilever, Cantilever};
    for (n, sine, bending) in [(50, Some((2.0, 20.0)), true), (50, Some((2.0,20.0)), false)] {
        for it in [200_000u64, 2_000_000] {
            let c = Cantilever { nodes: n, sine_nm: sine, bending, max_iterations: it, ..Cantilever::straight(n) };
            let d = measure_cantilever(&c).unwrap();
            eprintln!("n {n} sine {sine:?} bending {bending} it {it}: {:?} conv {} res {:e} ratio {:e}", d.tip_nm, d.converged, d.residual, d.ei_measured / c.ei_beam());
        }
    }
}
