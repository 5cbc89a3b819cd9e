//! Cost of one time step: the Test 1 membrane (8,000 nodes, contact on) and
//! the 41³ PMB block with horizon 3.015 × spacing (68,921 nodes, 7.7 M bond
//! entries), the block LAMMPS peri/pmb is compared on. Throughput is in
//! bond entries (each bond counts twice, as LAMMPS's partner lists do).
//! The membrane is rebuilt every 500 steps (0.7 ns, before it tears), so
//! the figure is that of the scene's early, representative phase rather
//! than of fragments flying apart long after its end.
use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use perinet::{input::scene::Scene, sim::Simulation};
use std::path::Path;
use std::time::Duration;

mod common;
use common::timed_steps;

fn sim(name: &str) -> Simulation {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenes")
        .join(name);
    let scene = Scene::from_file(&p, &[]).expect("shipped scene");
    Simulation::from_scene(&scene).expect("builds")
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("step");
    g.sample_size(10).measurement_time(Duration::from_secs(8));
    for name in ["test1_stretch.toml", "block41.toml"] {
        let entries = sim(name).model().bond_entries();
        g.throughput(Throughput::Elements(entries as u64));
        let make = || sim(name);
        g.bench_function(name, |b| {
            b.iter_custom(|iters| timed_steps(&make, iters, 500))
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
