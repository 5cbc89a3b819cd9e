//! Energy drift of long runs and its order in dt (velocity Verlet: 2), for
//! an elastic wavy fiber, a fiber pulled by a grip (external work), and
//! two fibers fired at each other with contact and van der Waals on.

use super::{fit_slope, material};
use crate::base::error::Result;
use crate::input::scene::{
    BondsSpec, BoundarySpec, ContactSpec, Crossover, FamilySpec, InitialVelocitySpec, RegionSpec,
    RunSpec, Scene, VdwSpec,
};
use crate::sim::Simulation;

/// Which scene a drift run uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EnergyScene {
    /// One wavy fiber (σ = 0.3, 40 nodes, m = 3, seed 7), free, with an
    /// initial velocity varying linearly along x from (−20, 30, 0) to
    /// (20, −30, 10) nm/ns: stretching, bending and a rigid rotation. Bonds
    /// only.
    ElasticFiber,
    /// Two parallel straight fibers of 12 nodes at y = ∓1.5 nm (the upper
    /// one shifted by half a spacing), fired at each other at ±100 nm/ns:
    /// `[contact]` fiber form (range 1 nm) and `[vdw]` (default Hamaker
    /// 0.065 aJ, σ from the diameters, cutoff 2.5σ, energy shifted to zero
    /// at the cutoff); they approach, touch and bounce.
    ContactVdw,
    /// A straight fiber of 40 nodes (m = 3) whose first 3 nodes are fixed
    /// and last 3 pulled at (30, 0, 0) nm/ns, with an initial velocity
    /// rising linearly along it to (30, 40, 0) nm/ns: stretching and
    /// transverse waves, and external work done by the grips. Bonds only.
    PulledFiber,
}

/// The scene of `which` at time step `dt` (ns): straight or wavy fibers
/// of 1 nm spacing and diameter seeded at points (1e-6 nm seed boxes) in
/// a 200 nm box, m = 3, no crossover bonds, seed 7.
fn scene(which: EnergyScene, dt: f64) -> Result<Scene> {
    let fiber = |name: &str, n: usize, sigma: f64, at: [f64; 3]| FamilySpec {
        sigma,
        ..FamilySpec::straight(name)
            .material("m")
            .nodes_per_fiber(n)
            .spacing_nm(1.0)
            .diameter_nm(1.0)
            .direction([1.0, 0.0, 0.0])
            .seed_region(RegionSpec::box_nm(at, at.map(|x| x + 1e-6)))
    };
    let scene = Scene::builder("analytic_energy")
        .seed(7)
        .domain(RegionSpec::box_nm([-100.0; 3], [100.0; 3]))
        .material(material(f64::INFINITY))
        .bonds(BondsSpec {
            horizon_factor: 3.0,
            crossover: Crossover::Decoupled,
            ..BondsSpec::default()
        })
        .with_run(RunSpec {
            dt_ns: Some(dt),
            ..RunSpec::default()
        });
    let ramp = InitialVelocitySpec::ramp;
    match which {
        EnergyScene::ElasticFiber => scene
            .family(fiber("f", 40, 0.3, [0.0; 3]))
            .initial_velocity(ramp(0, 0.0, 40.0, [-20.0, 30.0, 0.0], [20.0, -30.0, 10.0])),
        EnergyScene::PulledFiber => scene
            .family(fiber("f", 40, 0.0, [0.0; 3]))
            .initial_velocity(ramp(0, 0.0, 39.0, [0.0; 3], [30.0, 40.0, 0.0]))
            .boundary(BoundarySpec::fixed(
                "left",
                RegionSpec::box_nm([-0.5; 3], [2.5, 0.5, 0.5]),
            ))
            .boundary(BoundarySpec::velocity(
                "right",
                RegionSpec::box_nm([36.5, -0.5, -0.5], [39.5, 0.5, 0.5]),
                [30.0, 0.0, 0.0],
            )),
        EnergyScene::ContactVdw => scene
            .family(fiber("lo", 12, 0.0, [0.0, -1.5, 0.0]))
            .family(fiber("hi", 12, 0.0, [0.5, 1.5, 0.0]))
            .initial_velocity(ramp(1, -0.5, 0.5, [0.0, 100.0, 0.0], [0.0, -100.0, 0.0]))
            .contact(ContactSpec {
                skin_nm: 0.3,
                ..ContactSpec::default()
            })
            .vdw(VdwSpec {
                shift: true,
                skin_nm: 0.3,
                ..VdwSpec::default()
            }),
    }
    .build()
}

/// Physical duration of the drift runs, ns.
pub fn duration_ns(which: EnergyScene) -> f64 {
    match which {
        EnergyScene::ElasticFiber => 0.5,
        EnergyScene::ContactVdw => 0.04,
        EnergyScene::PulledFiber => 0.3,
    }
}

/// The stable time step of a scene, ns.
pub fn stable_dt(which: EnergyScene) -> Result<f64> {
    let sc = scene(which, 1e-9)?;
    Ok(crate::model::Model::from_scene(&sc)?.stable_dt().0)
}

/// One drift run.
#[derive(Clone, Debug)]
pub struct Drift {
    /// Time step, ns.
    pub dt: f64,
    /// max_t |H(t) − H(0)| / max_t KE(t), with H = total energy − external
    /// work (kinetic + strain + contact + vdW; no boundaries here, so the
    /// work is 0 without boundaries), sampled at the same physical times
    /// for every dt.
    pub drift: f64,
    /// Largest pair-term energy (contact + vdW) seen, aJ (0 for bonds only).
    pub max_pair: f64,
    /// Largest |vdW energy| seen, aJ.
    pub max_vdw: f64,
    /// Largest contact energy seen, aJ.
    pub max_contact: f64,
    /// Steps.
    pub steps: u64,
    /// External work at the end of the run, aJ.
    pub work: f64,
}

/// Runs `which` for `samples`·`every` steps of dt = [`duration_ns`] /
/// (samples·every), the energies sampled every `every` steps (so runs
/// with the same `samples` sample the same physical times).
pub fn drift(which: EnergyScene, samples: u64, every: u64) -> Result<Drift> {
    let dt = duration_ns(which) / (samples * every) as f64;
    let sc = scene(which, dt)?;
    let mut sim = Simulation::from_scene(&sc)?;
    let e0 = sim.refresh_energies();
    let h0 = e0.total - e0.external_work;
    let (mut worst, mut kmax, mut pmax, mut vmax, mut cmax) =
        (0.0f64, e0.kinetic, 0.0f64, 0.0f64, 0.0f64);
    for n in 1..=samples * every {
        let want = n.is_multiple_of(every);
        if let Some(e) = sim.step(want)? {
            worst = worst.max((e.total - e.external_work - h0).abs());
            kmax = kmax.max(e.kinetic);
            let pair: f64 = e.terms.iter().map(|t| t.1).sum();
            pmax = pmax.max(pair.abs());
            for t in &e.terms {
                match t.0 {
                    "vdw" => vmax = vmax.max(t.1.abs()),
                    "contact" => cmax = cmax.max(t.1),
                    _ => {}
                }
            }
        }
    }
    Ok(Drift {
        dt,
        drift: worst / kmax,
        max_pair: pmax,
        max_vdw: vmax,
        max_contact: cmax,
        steps: sim.state().step,
        work: sim.state().external_work,
    })
}

/// Drift at dt_k = T/(N·2^k), k = 0..levels, with N = ceil(T/(q·dt_s))
/// (so dt_0 ≤ q·dt_s, dt_s the stable step), sampled at the same N times,
/// and the log-log slope of drift against dt (least squares).
pub fn energy_drift_order(which: EnergyScene, q: f64, levels: usize) -> Result<(Vec<Drift>, f64)> {
    let ds = stable_dt(which)?;
    let samples = (duration_ns(which) / (q * ds)).ceil() as u64;
    let runs: Vec<Drift> = (0..levels)
        .map(|k| drift(which, samples, 1u64 << k))
        .collect::<Result<_>>()?;
    let lx: Vec<f64> = runs.iter().map(|r| r.dt.ln()).collect();
    let ly: Vec<f64> = runs.iter().map(|r| r.drift.ln()).collect();
    Ok((runs.clone(), fit_slope(&lx, &ly)))
}
