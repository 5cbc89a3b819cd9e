//! Nodes generated per second for the shipped membrane and composite scenes.
use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use perinet::{input::scene::Scene, model::network};
use std::path::Path;

fn scene(name: &str) -> Scene {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenes")
        .join(name);
    Scene::from_file(&p, &[]).expect("shipped scene")
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("generate");
    for name in ["membrane.toml", "composite.toml"] {
        let s = scene(name);
        let n = network::generate(&s).expect("generates").nodes.len();
        g.throughput(Throughput::Elements(n as u64));
        g.bench_function(name, |b| {
            b.iter(|| network::generate(&s).expect("generates"))
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
