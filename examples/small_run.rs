//! A small run through the library: a scene from text, a few hundred steps,
//! and the fields read back.
//!
//! `cargo run --release --example small_run`
use perinet::{scene::Scene, sim::Simulation};

fn main() -> perinet::Result<()> {
    // A straight 50-node fiber (σ = 0) pulled at one end, the other held.
    let scene = Scene::from_toml_str(
        r#"
        name = "pulled fiber"
        domain = { shape = "box", min_nm = [-1, -1, -1], max_nm = [60, 1, 1] }
        [[materials]]
        name = "polymer"
        youngs_modulus_gpa = 1.5
        density_kg_per_m3 = 1200
        [[families]]
        name = "f"
        material = "polymer"
        count = 1
        nodes_per_fiber = 50
        spacing_nm = 1.0
        diameter_nm = 1.0
        sigma = 0.0
        direction = [1, 0, 0]
        seed_region = { shape = "box", min_nm = [0, 0, 0], max_nm = [0.001, 0.001, 0.001] }
        [[boundary]]
        name = "held"
        kind = "fixed"
        region = { shape = "box", min_nm = [-1, -1, -1], max_nm = [2.5, 1, 1] }
        [[boundary]]
        name = "pulled"
        kind = "velocity"
        velocity_nm_per_ns = [10, 0, 0]
        region = { shape = "box", min_nm = [46.5, -1, -1], max_nm = [60, 1, 1] }
        "#,
        "example",
        &[],
    )?;
    let mut sim = Simulation::from_scene(&scene)?;
    println!(
        "{} nodes, {} bonds, dt = {:.3e} ns",
        sim.model().len(),
        sim.model().bond_count(),
        sim.dt
    );
    for _ in 0..500 {
        sim.step(false)?;
    }
    let e = sim.refresh_energies();
    println!(
        "t = {:.4} ns: kinetic {:.4e} aJ, strain {:.4e} aJ, external work {:.4e} aJ, pull force {:.4e} nN",
        e.time, e.kinetic, e.strain, e.external_work, e.reactions[1].x
    );
    let tip = sim.state().pos[sim.model().len() - 1];
    println!("free-end node at x = {:.4} nm", tip.x);
    Ok(())
}
