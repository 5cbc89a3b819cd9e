//! Short-range forces on the Test 1 membrane: the neighbor build (pairs per
//! second) and one step with bonds only, with contact, and with contact and
//! van der Waals (the simulation is rebuilt, untimed, every 500 steps so the
//! membrane stays in its early phase). A term that is off is not built, so
//! "bonds only" is also the cost of the vdW scene with both terms off.
use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use perinet::{base::neighbors, input::scene::Scene, sim::Simulation};
use std::path::Path;
use std::time::{Duration, Instant};

fn scene(name: &str, sets: &[&str]) -> Scene {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenes")
        .join(name);
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    Scene::from_file(&p, &sets).expect("shipped scene")
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("short_range");
    g.sample_size(20).measurement_time(Duration::from_secs(4));
    let sim = Simulation::from_scene(&scene("test1_stretch_vdw.toml", &[])).expect("builds");
    let pos = sim.state().pos.clone();
    for cut in [2.0, 3.2] {
        let pairs = neighbors::within(&pos, cut, |_, _| true).partner.len();
        g.throughput(Throughput::Elements(pairs as u64));
        g.bench_function(format!("neighbor_build_cutoff_{cut}nm"), |b| {
            b.iter(|| neighbors::within(&pos, cut, |_, _| true))
        });
    }
    g.throughput(Throughput::Elements(1));
    for (label, sets) in [
        (
            "step_bonds_only",
            &["contact.enabled=false", "vdw.enabled=false"][..],
        ),
        ("step_contact", &["vdw.enabled=false"][..]),
        ("step_contact_vdw", &[][..]),
    ] {
        let sc = scene("test1_stretch_vdw.toml", sets);
        let make = || Simulation::from_scene(&sc).expect("builds");
        g.bench_function(label, |b| {
            b.iter_custom(|iters| {
                let mut s = make();
                let mut total = Duration::ZERO;
                for _ in 0..iters {
                    if s.state().step >= 500 {
                        s = make();
                    }
                    let t = Instant::now();
                    s.step(false).expect("stable");
                    total += t.elapsed();
                }
                total
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
