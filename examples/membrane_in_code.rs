//! A membrane built in code, with no scene file: two orthogonal families
//! of wavy fibers (the shape of `scenes/membrane.toml`, smaller), held
//! along one edge and pulled along the other. It runs to a time with an
//! observer that prints the energies by name every 50 steps, then prints
//! the reactions by boundary name.
//!
//! `cargo run --release --example membrane_in_code`
use perinet::input::scene::{BoundarySpec, FamilySpec, MaterialSpec, RegionSpec, Scene};
use perinet::sim::{EnergyKind, EveryEnergies, Simulation, Stop};

/// The membrane's half width, nm.
const HALF: f64 = 40.0;

/// A family of `count` fibers along `direction`, seeded in `seeds`.
fn family(name: &str, direction: [f64; 3], seeds: RegionSpec) -> FamilySpec {
    FamilySpec {
        sigma: 0.15,
        ..FamilySpec::straight(name)
            .material("polymer")
            .count(16)
            .nodes_per_fiber(40)
            .spacing_nm(2.0)
            .diameter_nm(1.0)
            .direction(direction)
            .seed_region(seeds)
    }
}

fn main() -> perinet::Result<()> {
    let scene = Scene::builder("membrane in code")
        .seed(2007)
        .domain(RegionSpec::box_nm([-HALF, -HALF, -2.5], [HALF, HALF, 2.5]))
        .material(MaterialSpec::new("polymer", 1.5, 1200.0))
        .family(family(
            "x",
            [1.0, 0.0, 0.0],
            RegionSpec::box_nm([-HALF, -HALF, -2.5], [-HALF + 5.0, HALF, 2.5]),
        ))
        .family(family(
            "y",
            [0.0, 1.0, 0.0],
            RegionSpec::box_nm([-HALF, -HALF, -2.5], [HALF, -HALF + 5.0, 2.5]),
        ))
        .boundary(BoundarySpec::fixed(
            "bottom",
            RegionSpec::box_nm([-HALF, -HALF, -2.5], [HALF, -HALF + 3.0, 2.5]),
        ))
        .boundary(BoundarySpec::velocity(
            "top",
            RegionSpec::box_nm([-HALF, HALF - 3.0, -2.5], [HALF, HALF, 2.5]),
            [0.0, 20.0, 0.0],
        ))
        .build()?;
    let mut sim = Simulation::from_scene(&scene)?;
    println!(
        "{} nodes, {} bonds, dt = {:.3e} ns",
        sim.model().len(),
        sim.model().bond_count(),
        sim.dt()
    );
    let mut observer = EveryEnergies {
        every: 50,
        call: |_: &Simulation, e: &perinet::sim::Energies| {
            let named: Vec<String> = e
                .by_kind()
                .filter(|(k, _)| matches!(k, EnergyKind::Kinetic | EnergyKind::Strain))
                .map(|(k, v)| format!("{} {v:.4e} aJ", k.name()))
                .collect();
            println!(
                "step {:4} t = {:.4} ns: {}",
                e.step,
                e.time,
                named.join(", ")
            );
        },
    };
    let stop = Stop::at_time(&sim, 0.1)?;
    sim.run_until(stop, &mut observer)?;
    let e = sim.refresh_energies();
    println!("at t = {:.4} ns (step {}):", e.time, e.step);
    for (kind, value) in e.by_kind() {
        println!("  {:<16} {value:.6e} aJ", kind.name());
    }
    let names: Vec<String> = sim.constraint_names().map(String::from).collect();
    for name in names {
        if let Some(f) = sim.reaction(&name) {
            println!(
                "  reaction on {name:<7} ({:.4e}, {:.4e}, {:.4e}) nN",
                f.x, f.y, f.z
            );
        }
    }
    Ok(())
}
