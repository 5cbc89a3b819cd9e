//! A new user's program: a membrane built in code, run to a time, its
//! energies printed.
use perinet::input::scene::{BoundarySpec, FamilySpec, MaterialSpec, RegionSpec, Scene};
use perinet::sim::{EveryEnergies, Simulation, Stop};

fn family(name: &str, direction: [f64; 3], seeds: RegionSpec) -> FamilySpec {
    FamilySpec {
        sigma: 0.15,
        ..FamilySpec::straight(name)
            .material("polymer")
            .count(8)
            .nodes_per_fiber(30)
            .spacing_nm(2.0)
            .diameter_nm(1.0)
            .direction(direction)
            .seed_region(seeds)
    }
}

fn main() -> perinet::Result<()> {
    let h = 30.0;
    let scene = Scene::builder("probe")
        .domain(RegionSpec::box_nm([-h, -h, -2.5], [h, h, 2.5]))
        .material(MaterialSpec::new("polymer", 1.5, 1200.0))
        .family(family("x", [1.0, 0.0, 0.0], RegionSpec::box_nm([-h, -h, -2.5], [-h + 5.0, h, 2.5])))
        .family(family("y", [0.0, 1.0, 0.0], RegionSpec::box_nm([-h, -h, -2.5], [h, -h + 5.0, 2.5])))
        .boundary(BoundarySpec::fixed("bottom", RegionSpec::box_nm([-h, -h, -2.5], [h, -h + 3.0, 2.5])))
        .boundary(BoundarySpec::velocity(
            "top",
            RegionSpec::box_nm([-h, h - 3.0, -2.5], [h, h, 2.5]),
            [0.0, 20.0, 0.0],
        ))
        .build()?;
    let mut sim = Simulation::from_scene(&scene)?;
    let mut obs = EveryEnergies {
        every: 20,
        call: |_: &Simulation, e: &perinet::sim::Energies| {
            for (k, v) in e.by_kind() {
                print!("{} {v:.3e}  ", k.name());
            }
            println!("(step {})", e.step);
        },
    };
    sim.run_until(Stop::at_time(&sim, 0.05)?, &mut obs)?;
    println!("top reaction {:?}", sim.reaction("top"));
    Ok(())
}
