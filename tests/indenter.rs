//! The `indenter` boundary kind (LAMMPS `fix indent`, src/fix_indent.cpp):
//! its force law on single nodes for every shape and side, and the energy
//! ledger of a block pressed by a moving sphere (the indenter's work is
//! external work).
mod common;

use perinet::base::geometry::Vec3;
use perinet::input::scene::{
    BlockSpec, BondsSpec, BoundarySpec, IndenterSpec, RegionSpec, RunSpec, Scene,
};
use perinet::physics::bc::{Indenter, IndenterShape, IndenterSide};
use perinet::sim::Simulation;

fn indenter(shape: IndenterShape, side: IndenterSide) -> Indenter {
    Indenter {
        name: "tip".into(),
        shape,
        k: 2.0,
        radius: 1.5,
        centre: Vec3::new(1.0, 2.0, 3.0),
        velocity: Vec3::new(0.0, 0.0, -4.0),
        axis: 2,
        side,
        nodes: vec![0],
    }
}

fn close(a: Vec3, b: Vec3) -> bool {
    (a - b).norm() <= 1e-12 * b.norm().max(1.0)
}

/// A sphere pushes a node inside it out by K (R − r)² along the radius and
/// holds V K/3 (R − r)³; side `in` pulls a node outside back by K (r − R)²;
/// nothing acts on the other side. The centre moves with its velocity.
#[test]
fn a_sphere_pushes_out_by_k_times_the_depth_squared() {
    let out = indenter(IndenterShape::Sphere, IndenterSide::Out);
    // At t = 0.25 ns the centre is at (1, 2, 2); a node 0.5 nm above it.
    let (f, e) = out
        .force_at(Vec3::new(1.0, 2.0, 2.5), 0.25)
        .expect("inside");
    assert!(close(f, Vec3::new(0.0, 0.0, 2.0 * 1.0 * 1.0)), "{f:?}");
    assert!((e - 2.0 / 3.0).abs() < 1e-15, "{e}");
    assert!(out.force_at(Vec3::new(1.0, 2.0, 4.0), 0.25).is_none());
    let inn = indenter(IndenterShape::Sphere, IndenterSide::In);
    let (f, _) = inn
        .force_at(Vec3::new(1.0, 2.0, 4.5), 0.25)
        .expect("outside");
    assert!(close(f, Vec3::new(0.0, 0.0, -2.0)), "{f:?}");
    assert!(inn.force_at(Vec3::new(1.0, 2.0, 2.5), 0.25).is_none());
}

/// A cylinder measures the distance from its axis only.
#[test]
fn a_cylinder_ignores_the_coordinate_along_its_axis() {
    let c = indenter(IndenterShape::Cylinder, IndenterSide::Out);
    let (f, _) = c.force_at(Vec3::new(1.5, 2.0, 100.0), 7.0).expect("inside");
    assert!(close(f, Vec3::new(2.0, 0.0, 0.0)), "{f:?}");
    assert!(c.force_at(Vec3::new(3.0, 2.0, 3.0), 0.0).is_none());
}

/// A plane on its `lo` side pushes the nodes below it up by K d²; on its
/// `hi` side the nodes above it down.
#[test]
fn a_plane_pushes_the_nodes_on_its_side_along_its_axis() {
    let lo = indenter(IndenterShape::Plane, IndenterSide::Lo);
    // Plane z = 3 − 4t: at t = 0.25 at z = 2; a node at z = 1.5 is 0.5 deep.
    let (f, e) = lo.force_at(Vec3::new(9.0, 9.0, 1.5), 0.25).expect("below");
    assert!(close(f, Vec3::new(0.0, 0.0, 0.5)), "{f:?}");
    assert!((e - 2.0 / 3.0 * 0.125).abs() < 1e-15);
    assert!(lo.force_at(Vec3::new(9.0, 9.0, 2.5), 0.25).is_none());
    let hi = indenter(IndenterShape::Plane, IndenterSide::Hi);
    let (f, _) = hi.force_at(Vec3::new(0.0, 0.0, 2.5), 0.25).expect("above");
    assert!(close(f, Vec3::new(0.0, 0.0, -0.5)), "{f:?}");
}

/// An 8×8×5 block (s0 = inf) held at its floor, pressed from above by a
/// sphere of R = 2.5 nm moving down at 8 nm/ns, energies every 10 steps.
fn pressed_block(dt: f64, steps: u64) -> Scene {
    Scene::builder("pressed")
        .material(common::unbreakable("m", 1.5, 1200.0))
        .block(BlockSpec::new("b", "m", [0.0; 3], [8, 8, 5], 1.0))
        .bonds(BondsSpec {
            horizon_factor: 3.015,
            ..BondsSpec::default()
        })
        .with_run(RunSpec {
            steps: Some(steps),
            dt_ns: Some(dt),
            energy_every: 10,
            ..RunSpec::default()
        })
        .boundary(BoundarySpec::fixed(
            "floor",
            RegionSpec::box_nm([-1.0, -1.0, -0.5], [9.0, 9.0, 0.5]),
        ))
        .boundary(BoundarySpec::indenter(
            "tip",
            RegionSpec::box_nm([-1.0, -1.0, -1.0], [9.0, 9.0, 6.0]),
            IndenterSpec {
                velocity_nm_per_ns: [0.0, 0.0, -8.0],
                ..IndenterSpec::sphere(1.0, 2.5, [3.5, 3.5, 6.6])
            },
        ))
        .build()
        .expect("scene")
}

/// (largest |residual|, largest |external work|) over a run, aJ.
fn ledger(dt: f64, steps: u64) -> (f64, f64) {
    let mut sim = Simulation::from_scene(&pressed_block(dt, steps)).expect("sim");
    let (mut res, mut work) = (0.0f64, 0.0f64);
    for k in 0..steps {
        let e = sim.step((k + 1) % 10 == 0).expect("step");
        if let Some(e) = e {
            res = res.max(e.residual.abs());
            work = work.max(e.external_work.abs());
        }
    }
    (res, work)
}

/// The sphere moves 1.6 nm into the block: its work on the nodes enters
/// the ledger as external work, and the ledger stays flat (measured: a
/// residual of 2e-6 of the work) and converges with the time step
/// (halving it takes the residual to 0.37 of itself: between first and
/// second order, as K (R − r)² has a jump in its second derivative where a
/// node enters the indenter).
#[test]
fn the_ledger_stays_flat_under_a_moving_indenter() {
    let (res, work) = ledger(4e-4, 500);
    assert!(work > 1e-3, "the indenter does work: {work:e} aJ");
    assert!(res < 1e-5 * work, "residual {res:e} aJ of work {work:e} aJ");
    let (res2, _) = ledger(2e-4, 1000);
    assert!(
        res2 < 0.45 * res,
        "halving dt: residual {res:e} -> {res2:e} aJ"
    );
}
