//! "A scene with only bonds runs at the bonds-only cost": one step of the
//! membrane (scenes/membrane.toml, 8,000 nodes), set moving by an initial
//! stretch along x, with
//! - `bonds_only_scene`: the scene as shipped (no contact, no vdW table),
//! - `contact_vdw_disabled_by_keys`: `[contact]` and `[vdw]` present with
//!   `enabled = false`,
//! - `bare_bond_term`: the shipped scene's simulation with its terms
//!   replaced by a fresh `BondForce` alone,
//! - `contact`: contact on (fiber form, 1 nm), vdW off,
//! - `contact_vdw`: contact and van der Waals on (one shared list).
//!
//! The simulation is rebuilt (untimed) every 500 steps so the membrane
//! stays in its early phase.
use criterion::{criterion_group, criterion_main, Criterion};
use perinet::{input::scene::Scene, physics::forces::BondForce, sim::Simulation};
use std::path::Path;
use std::time::Duration;

mod common;
use common::timed_steps;

/// An initial stretch along x (±40 nm/ns at the ends) and a shear along y.
const MOTION: &str = "initial_velocity={axis=0, from_nm=-100.0, to_nm=100.0, velocity_from=[-40.0,5.0,0.0], velocity_to=[40.0,-5.0,0.0]}";

fn membrane(sets: &[&str]) -> Scene {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/membrane.toml");
    let mut all: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    all.push(MOTION.to_string());
    Scene::from_file(&p, &all).expect("shipped scene")
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("model_only_membrane_step");
    g.sample_size(20).measurement_time(Duration::from_secs(5));
    let shipped = membrane(&[]);
    let cases: [(&str, Scene, bool); 5] = [
        ("bonds_only_scene", shipped.clone(), false),
        (
            "contact_vdw_disabled_by_keys",
            membrane(&["contact={enabled=false}", "vdw={enabled=false}"]),
            false,
        ),
        ("bare_bond_term", shipped, true),
        ("contact", membrane(&["contact={}"]), false),
        ("contact_vdw", membrane(&["contact={}", "vdw={}"]), false),
    ];
    for (label, scene, bare) in cases {
        let make = || {
            let mut s = Simulation::from_scene(&scene).expect("builds");
            if bare {
                s.set_terms(vec![Box::new(BondForce)]);
            }
            s
        };
        g.bench_function(label, |b| {
            b.iter_custom(|iters| timed_steps(&make, iters, 500))
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
