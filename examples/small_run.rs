//! A small run through the library: a scene built in code
//! ([`Scene::builder`], the same scene a TOML file gives), a few hundred
//! steps, and the fields read back.
//!
//! `cargo run --release --example small_run`
use perinet::input::scene::{BoundarySpec, FamilySpec, MaterialSpec, RegionSpec, Scene};
use perinet::sim::Simulation;

fn main() -> perinet::Result<()> {
    // A straight 50-node fiber (σ = 0) pulled at one end, the other held.
    let scene = Scene::builder("pulled fiber")
        .domain(RegionSpec::box_nm([-1.0; 3], [60.0, 1.0, 1.0]))
        .material(MaterialSpec::new("polymer", 1.5, 1200.0))
        .family(
            FamilySpec::straight("f")
                .material("polymer")
                .nodes_per_fiber(50)
                .spacing_nm(1.0)
                .diameter_nm(1.0)
                .direction([1.0, 0.0, 0.0])
                .seed_region(RegionSpec::box_nm([0.0; 3], [0.001; 3])),
        )
        .boundary(BoundarySpec::fixed(
            "held",
            RegionSpec::box_nm([-1.0; 3], [2.5, 1.0, 1.0]),
        ))
        .boundary(BoundarySpec::velocity(
            "pulled",
            RegionSpec::box_nm([46.5, -1.0, -1.0], [60.0, 1.0, 1.0]),
            [10.0, 0.0, 0.0],
        ))
        .build()?;
    let mut sim = Simulation::from_scene(&scene)?;
    println!(
        "{} nodes, {} bonds, dt = {:.3e} ns",
        sim.model().len(),
        sim.model().bond_count(),
        sim.dt()
    );
    for _ in 0..500 {
        sim.step(false)?;
    }
    let e = sim.refresh_energies();
    let pull = sim.reaction("pulled").unwrap_or_default();
    println!(
        "t = {:.4} ns: kinetic {:.4e} aJ, strain {:.4e} aJ, external work {:.4e} aJ, pull force {:.4e} nN",
        e.time, e.kinetic, e.strain, e.external_work, pull.x
    );
    let tip = sim.state().pos[sim.model().len() - 1];
    println!("free-end node at x = {:.4} nm", tip.x);
    Ok(())
}
