//! Fiber bending against LAMMPS, node by node: a wavy fiber (Eq. 1,
//! σ = 0.3, 20 nodes, m = 3) with `[bending]`, its first three nodes
//! held, a transverse force on its tip and a transverse velocity ramp,
//! run explicitly in perinet and in LAMMPS (`units nano`, atom_style
//! molecular: each PMB bond a `bond_style harmonic` bond with
//! K_b = c V_i V_j/(2|ξ|) and r0 = |ξ|, each triple an
//! `angle_style harmonic` angle with perinet's K and θ0, the tip force a
//! `fix addforce`, the held nodes left out of `fix nve`). The deck and
//! data file the test writes are lammps_inputs/bending_fiber/ (the test
//! fails when they differ from it). Positions agree to round-off at every
//! dump step.

mod common;

use perinet::base::geometry::Vec3;
use perinet::input::scene::{
    BendingSpec, BoundarySpec, FamilySpec, InitialVelocitySpec, RegionSpec, RunSpec, Scene,
};
use perinet::model::Model;
use perinet::physics::forces::{BendingForce, BendingParams};
use perinet::sim::Simulation;
use std::fmt::Write as _;

const NODES: usize = 20;
/// Tip force, nN (transverse, +y).
const TIP_NN: f64 = 0.05;
/// Transverse velocity at the tip end of the ramp, nm/ns.
const RAMP_NM_PER_NS: f64 = 5.0;
const DT_NS: f64 = 2e-4;
const STEPS: u64 = 400;
const EVERY: u64 = 50;

/// The fiber's scene without its boundaries and velocities.
fn base() -> perinet::input::scene::SceneBuilder {
    common::chain_with(NODES, common::E_GPA, 1000.0, 3.0)
        .with(|s| {
            s.families[0] = FamilySpec {
                sigma: 0.3,
                ..s.families[0].clone()
            };
            s.domain = Some(RegionSpec::box_nm([-100.0; 3], [100.0; 3]));
        })
        .seed(11)
        .bending(BendingSpec::default())
}

/// The scene and its model: nodes 0–2 held, the tip pushed along +y, a
/// velocity ramp along y from 0 at the fiber's smallest x to
/// [`RAMP_NM_PER_NS`] at its largest.
fn scene() -> (Scene, Model) {
    let x = Model::from_scene(&base().build().unwrap())
        .unwrap()
        .nodes
        .position;
    let around = |p: Vec3| RegionSpec::around([p.x, p.y, p.z], 0.25);
    let (lo, hi) = x_range(&x);
    let vol = std::f64::consts::PI / 4.0;
    let mut b = base();
    for (k, p) in x.iter().take(3).enumerate() {
        b = b.boundary(BoundarySpec::fixed(&format!("held{k}"), around(*p)));
    }
    let scene = b
        .boundary(BoundarySpec::body_force(
            "tip",
            around(x[NODES - 1]),
            [0.0, TIP_NN / vol, 0.0],
        ))
        .initial_velocity(InitialVelocitySpec::ramp(
            0,
            lo,
            hi,
            [0.0; 3],
            [0.0, RAMP_NM_PER_NS, 0.0],
        ))
        .with_run(RunSpec {
            steps: Some(STEPS),
            dt_ns: Some(DT_NS),
            ..RunSpec::default()
        })
        .build()
        .unwrap();
    let model = Model::from_scene(&scene).unwrap();
    (scene, model)
}

fn x_range(x: &[Vec3]) -> (f64, f64) {
    let lo = x.iter().map(|p| p.x).fold(f64::INFINITY, f64::min);
    let hi = x.iter().map(|p| p.x).fold(f64::NEG_INFINITY, f64::max);
    (lo, hi)
}

/// The LAMMPS data file (units nano: ×1000 on every energy and mass) of
/// `model`: one atom type of mass ρV, one bond type per bond (K_b, r0),
/// one angle type per triple (K, θ0 in degrees).
fn data_file(model: &Model, bend: &BendingForce) -> String {
    let x = &model.nodes.position;
    let n = x.len();
    let mut bonds = Vec::new();
    let f = &model.bonds[0];
    for i in 0..n {
        for b in f.row_range(i) {
            let j = f.partner(b) as usize;
            if i < j {
                let p = f.params(b);
                // F = V_i coef s = 2 K_b (r − r0): K_b = V_i coef/(2|ξ|).
                let kb = model.nodes.volume[i] * p.coef * p.inv_len / 2.0;
                bonds.push((i, j, kb * 1000.0, (x[j] - x[i]).norm()));
            }
        }
    }
    let triples: Vec<(usize, f64, f64)> = (1..n - 1)
        .map(|b| {
            let (u, v) = (x[b - 1] - x[b], x[b + 1] - x[b]);
            let theta0 = u.cross(&v).norm().atan2(u.dot(&v));
            (
                b,
                bend.stiffness_at(b).unwrap() * 1000.0,
                theta0.to_degrees(),
            )
        })
        .collect();
    let (lo, hi) = x_range(x);
    let mut s = String::from("perinet bending_fiber (tests/lammps_bending.rs)\n\n");
    let _ = writeln!(
        s,
        "{n} atoms\n{} bonds\n{} angles\n",
        bonds.len(),
        triples.len()
    );
    let _ = writeln!(
        s,
        "1 atom types\n{} bond types\n{} angle types\n",
        bonds.len(),
        triples.len()
    );
    let _ = writeln!(
        s,
        "{} {} xlo xhi\n-100 100 ylo yhi\n-100 100 zlo zhi\n",
        lo - 100.0,
        hi + 100.0
    );
    let mass = model.nodes.density[0] * model.nodes.volume[0] * 1000.0;
    let _ = writeln!(s, "Masses\n\n1 {mass:.17e}\n\nBond Coeffs\n");
    for (k, b) in bonds.iter().enumerate() {
        let _ = writeln!(s, "{} {:.17e} {:.17e}", k + 1, b.2, b.3);
    }
    s.push_str("\nAngle Coeffs\n\n");
    for (k, t) in triples.iter().enumerate() {
        let _ = writeln!(s, "{} {:.17e} {:.17e}", k + 1, t.1, t.2);
    }
    s.push_str("\nAtoms # molecular\n\n");
    for (i, p) in x.iter().enumerate() {
        let _ = writeln!(s, "{} 1 1 {:.17e} {:.17e} {:.17e}", i + 1, p.x, p.y, p.z);
    }
    s.push_str("\nBonds\n\n");
    for (k, b) in bonds.iter().enumerate() {
        let _ = writeln!(s, "{} {} {} {}", k + 1, k + 1, b.0 + 1, b.1 + 1);
    }
    s.push_str("\nAngles\n\n");
    for (k, t) in triples.iter().enumerate() {
        let _ = writeln!(s, "{} {} {} {} {}", k + 1, k + 1, t.0, t.0 + 1, t.0 + 2);
    }
    s
}

/// The deck: the ramp and the tip force of [`scene`] in units nano (pN).
fn deck(model: &Model) -> String {
    let (lo, hi) = x_range(&model.nodes.position);
    format!(
        "# perinet bending_fiber (tests/lammps_bending.rs): a wavy fiber, PMB bonds as\n\
         # bond_style harmonic, perinet's [bending] as angle_style harmonic.\n\
         units nano\natom_style molecular\nboundary f f f\n\
         bond_style harmonic\nangle_style harmonic\nread_data fiber.data\n\
         comm_modify cutoff 10.0\n\
         group held id 1 2 3\ngroup tip id {NODES}\ngroup mobile subtract all held\n\
         velocity mobile ramp vy 0.0 {RAMP_NM_PER_NS:.17e} x {lo:.17e} {hi:.17e} sum no units box\n\
         fix 1 mobile nve\nfix 2 tip addforce 0.0 {:.17e} 0.0\ntimestep {DT_NS:.17e}\n\
         dump 1 all custom {EVERY} dump.bend id x y z\ndump_modify 1 format float %.17g sort id\n\
         thermo {EVERY}\nrun {STEPS}\n",
        TIP_NN * 1000.0
    )
}

/// Positions by step from a LAMMPS dump of `id x y z` sorted by id.
fn read_dump(text: &str) -> Vec<(u64, Vec<Vec3>)> {
    let mut frames = Vec::new();
    let mut lines = text.lines();
    while let Some(l) = lines.next() {
        if l.starts_with("ITEM: TIMESTEP") {
            let step = lines.next().unwrap().trim().parse().unwrap();
            frames.push((step, Vec::new()));
        } else if l.starts_with("ITEM: ATOMS") {
            let frame = &mut frames.last_mut().unwrap().1;
            for _ in 0..NODES {
                let v: Vec<f64> = lines
                    .next()
                    .unwrap()
                    .split_whitespace()
                    .map(|w| w.parse().unwrap())
                    .collect();
                frame.push(Vec3::new(v[1], v[2], v[3]));
            }
        }
    }
    frames
}

#[test]
fn a_bending_fiber_runs_as_in_lammps() {
    let (scene, model) = scene();
    let bend = BendingForce::new(&BendingParams { modulus_gpa: None }, &model);
    let (data, deck) = (data_file(&model, &bend), deck(&model));
    let committed = common::manifest("lammps_inputs/bending_fiber");
    let dir = common::tmp_dir("bending_fiber");
    for (name, text) in [("fiber.data", &data), ("in.lammps", &deck)] {
        std::fs::write(dir.join(name), text).unwrap();
        let path = committed.join(name);
        let old = std::fs::read_to_string(&path).unwrap_or_default();
        assert!(
            old == *text,
            "{} differs from what the test writes",
            path.display()
        );
    }
    // Every turn stays well away from straight, where LAMMPS clamps
    // sin θ at 0.001 (angle_harmonic.cpp) and perinet does not.
    let mut sim = Simulation::from_scene(&scene).unwrap();
    let mut ours = vec![(0u64, sim.state().pos.clone())];
    for n in 1..=STEPS {
        sim.step(false).unwrap();
        if n % EVERY == 0 {
            ours.push((n, sim.state().pos.clone()));
        }
    }
    let min_sin = ours
        .iter()
        .flat_map(|(_, p)| {
            (1..NODES - 1).map(move |b| {
                (p[b - 1] - p[b])
                    .normalize()
                    .cross(&(p[b + 1] - p[b]).normalize())
                    .norm()
            })
        })
        .fold(f64::INFINITY, f64::min);
    assert!(min_sin > 0.01, "a triple came within {min_sin} of straight");
    let x0 = &model.nodes.position;
    let moved = ours
        .last()
        .unwrap()
        .1
        .iter()
        .zip(x0)
        .map(|(p, q)| (p - q).norm())
        .fold(0.0, f64::max);
    assert!(moved > 0.01, "the fiber moved only {moved} nm");
    let Some(lmp) = common::lmp() else { return };
    let out = std::process::Command::new(lmp)
        .current_dir(&dir)
        .args(["-in", "in.lammps", "-log", "log.lammps", "-screen", "none"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "LAMMPS failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let theirs = read_dump(&std::fs::read_to_string(dir.join("dump.bend")).unwrap());
    assert_eq!(theirs.len(), ours.len(), "frames");
    let mut worst = 0.0f64;
    for ((s1, p1), (s2, p2)) in ours.iter().zip(&theirs) {
        assert_eq!(s1, s2);
        let du = p1
            .iter()
            .zip(x0)
            .map(|(p, q)| (p - q).norm())
            .fold(0.0, f64::max);
        let diff = p1
            .iter()
            .zip(p2)
            .map(|(a, b)| (a - b).norm())
            .fold(0.0, f64::max);
        if *s1 > 0 {
            worst = worst.max(diff / du);
        }
        eprintln!("step {s1}: largest displacement {du:e} nm, largest difference {diff:e} nm");
    }
    eprintln!(
        "largest difference over the largest displacement: {worst:e} (min sin θ {min_sin:.3})"
    );
    assert!(
        worst <= 1e-9,
        "perinet and LAMMPS differ by {worst:e} of the displacement"
    );
}
