//! Homogeneous stretch to fracture: a straight fiber, two crossing fibers
//! with weaker crossover bonds, and a thin 3-D bar. Derivations in the
//! module doc of [`crate::verify::analytic`].

use super::wave::chain;
use super::{check_knobs, cost, material, run_at, Knobs, Measurement, E_GPA, RHO};
use crate::base::error::Result;
use crate::base::geometry::Vec3;
use crate::input::scene::{
    BlockSpec, BondsSpec, BoundarySpec, Crossover, FamilySpec, InitialVelocitySpec, RegionSpec,
    Scene,
};
use crate::model::BondKind;
use crate::sim::Simulation;
use std::time::Instant;

/// Critical stretch of the fracture cases.
pub const S0: f64 = 0.02;
/// Relative end velocity v_rel of the fiber cases, nm/ns.
pub const V_REL_FIBER: f64 = 40.0;
/// Reference length of the fiber cases, nm.
pub const FIBER_LENGTH_NM: f64 = 100.0;

/// How the fiber's ends are held.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Grips {
    /// Each of the m end nodes at each end is its own velocity condition
    /// with the velocity of the linear profile at its position, so the
    /// whole chain is in homogeneous stretch (every interior node has its
    /// full, symmetric set of partners and no net force).
    Ideal,
    /// The m end nodes of each end move together at ±v_rel/2 (one
    /// condition per end); the initial profile is linear between the
    /// innermost grip nodes and constant beyond.
    Rigid,
}

/// What a fiber stretch run gives.
#[derive(Clone, Debug)]
pub struct FiberStretch {
    /// t* = s0 L / v_rel, ns (L between the points where the profile
    /// reaches ±v_rel/2).
    pub t_star: f64,
    /// Time step, ns.
    pub dt: f64,
    /// Time of the first break, ns.
    pub t_first: f64,
    /// Time when the last bond broke, ns (None: not all broke in 3 t*).
    pub t_last: Option<f64>,
    /// Bonds broken at the first breaking step / all bonds.
    pub first_count: usize,
    /// All bonds.
    pub bonds: usize,
    /// Reference x-range (nm) of the bonds broken in the first breaking
    /// step.
    pub first_x: (f64, f64),
    /// Axial stress from the right-end reactions just before the first
    /// break, Σ R_x / A, GPa.
    pub stress_before: f64,
    /// E·ε̇·t at that step (the homogeneous-stretch stress), GPa.
    pub stress_expected: f64,
    /// (step, broken bonds) over the run.
    pub series: Vec<(u64, f64)>,
    /// Cost (error = max |t_break − t*| / t* over first and last).
    pub cost: Measurement,
}

/// The scene of a fiber stretch, the names of its right-end conditions
/// and its stretch rate ε̇ = v_rel/(xb − xa), 1/ns.
struct FiberSetup {
    scene: Scene,
    right: Vec<String>,
    rate: f64,
}

/// The chain of a fiber stretch held by `grips`: the initial velocity runs
/// from −v_rel/2 at xa to +v_rel/2 at xb (the end nodes for ideal grips,
/// the innermost grip nodes for rigid ones).
fn fiber_setup(k: &Knobs, grips: Grips) -> Result<FiberSetup> {
    let dx = k.spacing_nm;
    let m = crate::model::bonds::chain_reach(k.horizon_factor);
    let n = (FIBER_LENGTH_NM / dx).round() as usize + 1;
    let xs: Vec<f64> = (0..n).map(|i| i as f64 * dx).collect();
    let g = m.max(1);
    // The profile runs from −v/2 at xa to +v/2 at xb.
    let (xa, xb) = match grips {
        Grips::Ideal => (xs[0], xs[n - 1]),
        Grips::Rigid => (xs[g - 1], xs[n - g]),
    };
    let v = V_REL_FIBER;
    let rate = v / (xb - xa);
    let mid = 0.5 * (xa + xb);
    let mut scene = chain(n, dx, k.horizon_factor, S0)
        .with_run(run_at(k))
        .initial_velocity(InitialVelocitySpec::ramp(
            0,
            xa,
            xb,
            [-0.5 * v, 0.0, 0.0],
            [0.5 * v, 0.0, 0.0],
        ));
    let h = 0.25 * dx;
    let mut right = Vec::new();
    match grips {
        Grips::Ideal => {
            for i in (0..g).chain(n - g..n) {
                let name = format!("grip{i}");
                scene = scene.boundary(BoundarySpec::velocity(
                    &name,
                    RegionSpec::around([xs[i], 0.0, 0.0], h),
                    [rate * (xs[i] - mid), 0.0, 0.0],
                ));
                if i >= n - g {
                    right.push(name);
                }
            }
        }
        Grips::Rigid => {
            let lo = RegionSpec::box_nm([-h, -1.0, -1.0], [xs[g - 1] + h, 1.0, 1.0]);
            let hi = RegionSpec::box_nm([xs[n - g] - h, -1.0, -1.0], [xs[n - 1] + h, 1.0, 1.0]);
            scene = scene
                .boundary(BoundarySpec::velocity("left", lo, [-0.5 * v, 0.0, 0.0]))
                .boundary(BoundarySpec::velocity("right", hi, [0.5 * v, 0.0, 0.0]));
            right.push("right".into());
        }
    }
    Ok(FiberSetup {
        scene: scene.build()?,
        right,
        rate,
    })
}

/// The breaks of a fiber stretch, step by step.
struct FiberBreaks {
    t_first: Option<f64>,
    t_last: Option<f64>,
    first_count: usize,
    first_x: (f64, f64),
    stress_before: f64,
    stress_expected: f64,
    series: Vec<(u64, f64)>,
}

/// Steps `sim` until every one of its `bonds` is broken or `limit` steps
/// have passed; at the first breaking step, the stress of the conditions
/// `right` (Σ R_x over the cross-section `area`) just before it and the
/// homogeneous stress E ε̇ t at that time.
fn step_to_fracture(
    sim: &mut Simulation,
    right: &[usize],
    area: f64,
    rate: f64,
    limit: u64,
) -> Result<FiberBreaks> {
    let bonds = sim.model().bond_count();
    let mut r = FiberBreaks {
        t_first: None,
        t_last: None,
        first_count: 0,
        first_x: (f64::NAN, f64::NAN),
        stress_before: f64::NAN,
        stress_expected: f64::NAN,
        series: Vec::new(),
    };
    while sim.state().step < limit {
        let before_stress = right.iter().map(|&c| sim.reactions()[c].x).sum::<f64>() / area;
        let before_t = sim.time();
        sim.step(false)?;
        let broken = sim.broken_count();
        r.series.push((sim.state().step, broken as f64));
        if broken > 0 && r.t_first.is_none() {
            r.t_first = Some(sim.time());
            r.first_count = broken;
            r.first_x = broken_range(sim);
            r.stress_before = before_stress;
            r.stress_expected = E_GPA * rate * before_t;
        }
        if broken == bonds {
            r.t_last = Some(sim.time());
            break;
        }
    }
    Ok(r)
}

/// Stretches a straight fiber of length [`FIBER_LENGTH_NM`] at
/// v_rel = [`V_REL_FIBER`] (break rule perinet, s0 = [`S0`]) until every
/// bond is broken or 3 t* have passed.
pub fn fiber_stretch(k: &Knobs, grips: Grips) -> Result<FiberStretch> {
    check_knobs(k)?;
    let t0 = Instant::now();
    let setup = fiber_setup(k, grips)?;
    let mut sim = Simulation::from_scene(&setup.scene)?;
    let right_idx: Vec<usize> = sim
        .bcs()
        .constraints
        .iter()
        .enumerate()
        .filter(|(_, c)| setup.right.contains(&c.name))
        .map(|(i, _)| i)
        .collect();
    let area = std::f64::consts::PI / 4.0; // diameter 1 nm
    let t_star = S0 / setup.rate;
    let limit = (3.0 * t_star / sim.dt()).ceil() as u64 + 2;
    let r = step_to_fracture(&mut sim, &right_idx, area, setup.rate, limit)?;
    let t_first = r.t_first.unwrap_or(f64::INFINITY);
    let err = (t_first - t_star)
        .abs()
        .max((r.t_last.unwrap_or(f64::INFINITY) - t_star).abs())
        / t_star;
    Ok(FiberStretch {
        t_star,
        dt: sim.dt(),
        t_first,
        t_last: r.t_last,
        first_count: r.first_count,
        bonds: sim.model().bond_count(),
        first_x: r.first_x,
        stress_before: r.stress_before,
        stress_expected: r.stress_expected,
        series: r.series,
        cost: cost(&sim, t0, err),
    })
}

/// Reference x-range (nm) spanned by the broken bonds.
fn broken_range(sim: &Simulation) -> (f64, f64) {
    let x = &sim.model().nodes.position;
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for (f, fam) in sim.model().bonds.iter().enumerate() {
        for i in 0..sim.model().len() {
            for b in fam.row_range(i) {
                if sim.bonds().is_broken(f, b) {
                    let j = fam.partner(b) as usize;
                    lo = lo.min(x[i].x.min(x[j].x));
                    hi = hi.max(x[i].x.max(x[j].x));
                }
            }
        }
    }
    (lo, hi)
}

/// Error of the first and last break times of a straight fiber in
/// homogeneous stretch (ideal grips) against t* = s0 L/v_rel, relative to
/// t*: max(|t_first − t*|, |t_last − t*|)/t*. The perinet rule breaks a
/// bond in the first evaluation with s > s0, so the ideal result is
/// within (0, dt]: the error is at most dt/t*.
pub fn measure_fracture(k: &Knobs) -> Result<Measurement> {
    Ok(fiber_stretch(k, Grips::Ideal)?.cost)
}

/// What the crossing-fiber run gives.
#[derive(Clone, Debug)]
pub struct CrossStretch {
    /// Time step, ns.
    pub dt: f64,
    /// Fiber-bond t* = s0/ε̇, ns.
    pub t_star_fiber: f64,
    /// Per crossover bond: (r0 nm, own t* ns, break time ns or ∞).
    pub crossover: Vec<(f64, f64, f64)>,
    /// First break of a fiber bond, ns.
    pub t_first_fiber: f64,
    /// (step, broken crossover bonds).
    pub series: Vec<(u64, f64)>,
}

/// Two crossing fibers, A along x at z = −h/2 and B along y at z = +h/2
/// (h = 0.5 nm), crossing over the origin, joined by crossover bonds
/// (distance d = 2 nm, critical stretch factor `stretch_factor`, stiffness
/// factor `stiffness_factor`), in isotropic expansion y = (1 + ε̇t)X about
/// the origin: every node starts at v = ε̇X and the m end nodes of each
/// fiber end are held at it. A fiber bond has s = ε̇t; a crossover bond,
/// whose stretch is measured against L = max(r0, d) = d, has
/// s = ε̇t·r0/d, so it breaks at its own t* = f·s0·d/(r0 ε̇). The crossover
/// forces are not balanced in the expansion (they pull the fibers
/// together), so the homogeneous state is exact only as their stiffness
/// goes to zero.
pub fn crossing_stretch(
    k: &Knobs,
    stretch_factor: f64,
    stiffness_factor: f64,
) -> Result<CrossStretch> {
    check_knobs(k)?;
    let (scene, rate) = crossing_scene(k, stretch_factor, stiffness_factor)?;
    let mut sim = Simulation::from_scene(&scene)?;
    let x_ref = sim.model().nodes.position.clone();
    for (v, x) in sim.velocities_mut().iter_mut().zip(&x_ref) {
        *v = x * rate;
    }
    let t_star_fiber = S0 / rate;
    let mut cross = crossover_bonds(&sim, rate);
    let limit = (1.5 * t_star_fiber / sim.dt()).ceil() as u64;
    let mut t_first_fiber = f64::INFINITY;
    let mut series = Vec::new();
    while sim.state().step < limit {
        sim.step(false)?;
        let t = sim.time();
        let mut nb = 0;
        for c in cross.iter_mut() {
            if sim.bonds().is_broken(c.0, c.1) {
                nb += 1;
                if c.4.is_infinite() {
                    c.4 = t;
                }
            }
        }
        series.push((sim.state().step, nb as f64));
        let fiber_broken = sim
            .model()
            .bonds
            .iter()
            .enumerate()
            .any(|(f, fam)| fam.kind == BondKind::Fiber && sim.bonds().broken_entries(f) > 0);
        if fiber_broken && t_first_fiber.is_infinite() {
            t_first_fiber = t;
        }
    }
    Ok(CrossStretch {
        dt: sim.dt(),
        t_star_fiber,
        crossover: cross.iter().map(|c| (c.2, c.3, c.4)).collect(),
        t_first_fiber,
        series,
    })
}

/// The scene of [`crossing_stretch`] and its expansion rate ε̇, 1/ns:
/// fiber a along x at z = −h/2, b along y at z = +h/2, each with the m
/// end nodes of both ends held at v = ε̇X.
fn crossing_scene(k: &Knobs, stretch_factor: f64, stiffness_factor: f64) -> Result<(Scene, f64)> {
    let dx = k.spacing_nm;
    let m = crate::model::bonds::chain_reach(k.horizon_factor).max(1);
    let half = (FIBER_LENGTH_NM / (2.0 * dx)).round() as usize;
    let n = 2 * half + 1;
    let l = (n - 1) as f64 * dx;
    let hz = 0.25;
    let rate = V_REL_FIBER / l;
    let (a, b) = (-0.5 * l - 1.0, 0.5 * l + 1.0);
    let mut scene = Scene::builder("analytic_crossing")
        .domain(RegionSpec::box_nm([a, a, -2.0], [b, b, 2.0]))
        .material(material(S0));
    for (name, dir, at) in [
        ("a", [1.0, 0.0, 0.0], Vec3::new(-0.5 * l, 0.0, -hz)),
        ("b", [0.0, 1.0, 0.0], Vec3::new(0.0, -0.5 * l, hz)),
    ] {
        let seed = RegionSpec::box_nm(at.into(), (at.add_scalar(1e-9)).into());
        scene = scene.family(
            FamilySpec::straight(name)
                .material("m")
                .nodes_per_fiber(n)
                .spacing_nm(dx)
                .diameter_nm(1.0)
                .direction(dir)
                .seed_region(seed),
        );
    }
    scene = scene
        .bonds(BondsSpec {
            horizon_factor: k.horizon_factor,
            crossover: Crossover::Bonded,
            crossover_distance_nm: Some(2.0),
            crossover_stretch_factor: stretch_factor,
            crossover_stiffness_factor: stiffness_factor,
            ..BondsSpec::default()
        })
        .with_run(run_at(k));
    // Grips: the m end nodes of each end of each fiber, at v = ε̇X.
    for f in 0..2 {
        for i in (0..m).chain(n - m..n) {
            let t = -0.5 * l + i as f64 * dx;
            let p = if f == 0 {
                Vec3::new(t, 0.0, -hz)
            } else {
                Vec3::new(0.0, t, hz)
            };
            let region = RegionSpec::around(p.into(), 0.25 * dx);
            let name = format!("g{f}_{i}");
            scene = scene.boundary(BoundarySpec::velocity(&name, region, (p * rate).into()));
        }
    }
    Ok((scene.build()?, rate))
}

/// A crossover bond of the crossing run: (family, entry, r0 nm, own t* ns,
/// break time ns or ∞).
type CrossoverBond = (usize, usize, f64, f64, f64);

/// The crossover bonds of `sim`, each once (i < j), with the time
/// t = s0_c/(ε̇ r0/L) at which s = ε̇t·r0·(1/L) reaches their s0_c.
fn crossover_bonds(sim: &Simulation, rate: f64) -> Vec<CrossoverBond> {
    let mut cross = Vec::new();
    for (fi, fam) in sim.model().bonds.iter().enumerate() {
        if fam.kind != BondKind::Crossover {
            continue;
        }
        for i in 0..sim.model().len() {
            for b in fam.row_range(i) {
                if (fam.partner(b) as usize) > i {
                    let p = fam.params(b);
                    // s = ε̇t·r0·(1/L) reaches s0_c at t = s0_c/(ε̇ r0/L).
                    cross.push((fi, b, p.r0, p.s0 / (rate * p.r0 * p.inv_len), f64::INFINITY));
                }
            }
        }
    }
    cross
}

/// What the 3-D bar run gives.
#[derive(Clone, Debug)]
pub struct BarStretch {
    /// t* = s0 L/v_rel, ns.
    pub t_star: f64,
    /// Time step, ns.
    pub dt: f64,
    /// First break of any bond, ns, and the x-range (nm) of the bonds
    /// broken in that step.
    pub t_first: f64,
    /// x-range of the bonds broken in the first breaking step, nm.
    pub first_x: (f64, f64),
    /// Distance from the grips beyond which a wave from them cannot have
    /// arrived by t* (c_lattice·t* + δ), nm.
    pub clear_nm: f64,
    /// Axial bonds (ξ ∥ x) with both nodes more than `clear_nm` inside the
    /// grips.
    pub axial_clear: usize,
    /// First break of a clear axial bond, ns, and how many of them broke
    /// in that step.
    pub t_axial: (f64, usize),
    /// Bonds other than the clear axial ones that broke before them, and
    /// how many of those lie entirely in the clear region.
    pub before_axial: (usize, usize),
}

/// A 60 × 3 × 3 bar (Δx, m from the knobs) stretched along x at
/// v_rel = 100 nm/ns: the m end layers at each end are each held at the
/// velocity of the linear profile, which is also the initial velocity.
/// In the x-interior the deformation stays y_x = (1 + ε̇t)X_x (x-forces
/// cancel pairwise between ±ξ_x; lateral motion depends only on the
/// column), so an axial bond has s = ε̇t exactly and breaks first, at t*;
/// oblique bonds have s ≈ ε̇t cos²θ. Near the grips (no lateral motion
/// there) the field differs, and that reaches c·t* inward by t*.
pub fn bar_stretch(k: &Knobs) -> Result<BarStretch> {
    check_knobs(k)?;
    let dx = k.spacing_nm;
    let m = crate::model::bonds::chain_reach(k.horizon_factor).max(1);
    let (scene, rate) = bar_scene(k, m)?;
    let mut sim = Simulation::from_scene(&scene)?;
    let t_star = S0 / rate;
    let c_lat = (super::wave::lattice_modulus(E_GPA, k.horizon_factor) / RHO).sqrt();
    let clear = c_lat * t_star + m as f64 * dx;
    let grips = ((m - 1) as f64 * dx, (BAR_NX - m) as f64 * dx);
    let all = bar_bonds(&sim, grips, clear);
    let axial_clear = all.iter().filter(|e| e.axial_clear).count();
    let limit = (3.0 * t_star / sim.dt()).ceil() as u64;
    let mut t_first = f64::INFINITY;
    let mut first_x = (f64::NAN, f64::NAN);
    let mut t_axial = (f64::INFINITY, 0);
    let mut before_axial = (0, 0);
    while sim.state().step < limit {
        sim.step(false)?;
        let broken: Vec<_> = all
            .iter()
            .filter(|e| sim.bonds().is_broken(e.family, e.entry))
            .collect();
        if broken.is_empty() {
            continue;
        }
        if t_first.is_infinite() {
            t_first = sim.time();
            first_x = (
                broken.iter().map(|e| e.x.0).fold(f64::INFINITY, f64::min),
                broken
                    .iter()
                    .map(|e| e.x.1)
                    .fold(f64::NEG_INFINITY, f64::max),
            );
        }
        let nax = broken.iter().filter(|e| e.axial_clear).count();
        if nax > 0 {
            t_axial = (sim.time(), nax);
            break;
        }
        before_axial = (broken.len(), broken.iter().filter(|e| e.clear).count());
    }
    Ok(BarStretch {
        t_star,
        dt: sim.dt(),
        t_first,
        first_x,
        clear_nm: clear,
        axial_clear,
        t_axial,
        before_axial,
    })
}

/// Nodes of the bar along x.
const BAR_NX: usize = 60;

/// The scene of [`bar_stretch`] (m end layers held at each end) and its
/// stretch rate ε̇ = v_rel/L, 1/ns.
fn bar_scene(k: &Knobs, m: usize) -> Result<(Scene, f64)> {
    let dx = k.spacing_nm;
    let nx = BAR_NX;
    let l = (nx - 1) as f64 * dx;
    let v = 100.0;
    let rate = v / l;
    let mid = 0.5 * l;
    let mut scene = Scene::builder("analytic_bar")
        .material(material(S0))
        .block(BlockSpec::new("bar", "m", [0.0; 3], [nx, 3, 3], dx))
        .bonds(BondsSpec {
            horizon_factor: k.horizon_factor,
            ..BondsSpec::default()
        })
        .with_run(run_at(k))
        .initial_velocity(InitialVelocitySpec::ramp(
            0,
            0.0,
            l,
            [-0.5 * v, 0.0, 0.0],
            [0.5 * v, 0.0, 0.0],
        ));
    for i in (0..m).chain(nx - m..nx) {
        let x = i as f64 * dx;
        let region = RegionSpec::box_nm(
            [x - 0.25 * dx, -1.0, -1.0],
            [x + 0.25 * dx, 2.0 * dx + 1.0, 2.0 * dx + 1.0],
        );
        scene = scene.boundary(BoundarySpec::velocity(
            &format!("layer{i}"),
            region,
            [rate * (x - mid), 0.0, 0.0],
        ));
    }
    Ok((scene.build()?, rate))
}

/// A bond of the bar, once (i < j).
struct BarBond {
    family: usize,
    entry: usize,
    /// Axial (ξ ∥ x) and in the clear region.
    axial_clear: bool,
    /// Both nodes more than the clear distance inside the grips.
    clear: bool,
    /// Reference x-range, nm.
    x: (f64, f64),
}

/// Every bond of `sim` once, classified against the grip planes
/// `grips` (x of the innermost held layers, nm) and the distance `clear`.
fn bar_bonds(sim: &Simulation, grips: (f64, f64), clear: f64) -> Vec<BarBond> {
    let x = &sim.model().nodes.position;
    let mut all = Vec::new();
    for (fi, fam) in sim.model().bonds.iter().enumerate() {
        for i in 0..sim.model().len() {
            for b in fam.row_range(i) {
                let j = fam.partner(b) as usize;
                if j <= i {
                    continue;
                }
                let d = x[j] - x[i];
                let lo = x[i].x.min(x[j].x);
                let hi = x[i].x.max(x[j].x);
                let in_clear = lo - grips.0 > clear && grips.1 - hi > clear;
                let axial = d.y.abs() < 1e-9 && d.z.abs() < 1e-9;
                all.push(BarBond {
                    family: fi,
                    entry: b,
                    axial_clear: axial && in_clear,
                    clear: in_clear,
                    x: (lo, hi),
                });
            }
        }
    }
    all
}
