//! Short-range forces on the Test 1 membrane: the neighbor build (pairs per
//! second) and one step with bonds only, with contact, and with contact and
//! van der Waals; the cost of a term that is off is the bonds-only figure.
use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use perinet::{neighbors, scene::Scene, sim::Simulation};
use std::path::Path;
use std::time::Duration;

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
    let pos = sim.state.pos.clone();
    for cut in [1.3, 2.5] {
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
        let mut s = Simulation::from_scene(&scene("test1_stretch_vdw.toml", sets)).expect("builds");
        g.bench_function(label, |b| b.iter(|| s.step(false).expect("stable")));
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
