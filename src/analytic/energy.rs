//! Energy drift of long runs and its order in dt (velocity Verlet: 2), for
//! an elastic wavy fiber, a fiber pulled by a grip (external work), and
//! two fibers fired at each other with contact and van der Waals on.

use super::wave::toml_f;
use super::{fit_slope, E_GPA, RHO_KG_PER_M3};
use crate::error::Result;
use crate::scene::Scene;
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

fn scene_text(which: EnergyScene, dt: f64) -> String {
    let material = format!(
        "[[materials]]\nname = \"m\"\nyoungs_modulus_gpa = {E_GPA:?}\ndensity_kg_per_m3 = {RHO_KG_PER_M3:?}\ncritical_stretch = inf\n"
    );
    let fiber = |name: &str, n: usize, sigma: f64, at: [f64; 3]| {
        format!(
            "\n[[families]]\nname = \"{name}\"\nmaterial = \"m\"\ncount = 1\nnodes_per_fiber = {n}\nspacing_nm = 1.0\ndiameter_nm = 1.0\nsigma = {sigma:?}\ndirection = [1.0, 0.0, 0.0]\nseed_region = {{ shape = \"box\", min_nm = [{:?}, {:?}, {:?}], max_nm = [{:?}, {:?}, {:?}] }}\n",
            at[0], at[1], at[2], at[0] + 1e-6, at[1] + 1e-6, at[2] + 1e-6
        )
    };
    let head = "name = \"analytic_energy\"\nseed = 7\ndomain = { shape = \"box\", min_nm = [-100.0, -100.0, -100.0], max_nm = [100.0, 100.0, 100.0] }\n";
    let run = format!("\n[run]\ndt_ns = {}\n", toml_f(dt));
    match which {
        EnergyScene::ElasticFiber => format!(
            "{head}{material}{}\n[bonds]\nhorizon_factor = 3.0\ncrossover = \"decoupled\"\n{run}\n[initial_velocity]\naxis = 0\nfrom_nm = 0.0\nto_nm = 40.0\nvelocity_from = [-20.0, 30.0, 0.0]\nvelocity_to = [20.0, -30.0, 10.0]\n",
            fiber("f", 40, 0.3, [0.0, 0.0, 0.0])
        ),
        EnergyScene::PulledFiber => format!(
            "{head}{material}{}\n[bonds]\nhorizon_factor = 3.0\ncrossover = \"decoupled\"\n{run}\n[initial_velocity]\naxis = 0\nfrom_nm = 0.0\nto_nm = 39.0\nvelocity_from = [0.0, 0.0, 0.0]\nvelocity_to = [30.0, 40.0, 0.0]\n\n[[boundary]]\nname = \"left\"\nkind = \"fixed\"\nregion = {{ shape = \"box\", min_nm = [-0.5, -0.5, -0.5], max_nm = [2.5, 0.5, 0.5] }}\n\n[[boundary]]\nname = \"right\"\nkind = \"velocity\"\nvelocity_nm_per_ns = [30.0, 0.0, 0.0]\nregion = {{ shape = \"box\", min_nm = [36.5, -0.5, -0.5], max_nm = [39.5, 0.5, 0.5] }}\n",
            fiber("f", 40, 0.0, [0.0, 0.0, 0.0])
        ),
        EnergyScene::ContactVdw => format!(
            "{head}{material}{}{}\n[bonds]\nhorizon_factor = 3.0\ncrossover = \"decoupled\"\n{run}\n[initial_velocity]\naxis = 1\nfrom_nm = -0.5\nto_nm = 0.5\nvelocity_from = [0.0, 100.0, 0.0]\nvelocity_to = [0.0, -100.0, 0.0]\n\n[contact]\nform = \"fiber\"\nrange_nm = 1.0\nskin_nm = 0.3\n\n[vdw]\nshift = true\nskin_nm = 0.3\n",
            fiber("lo", 12, 0.0, [0.0, -1.5, 0.0]),
            fiber("hi", 12, 0.0, [0.5, 1.5, 0.0])
        ),
    }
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
    let sc = Scene::from_toml_str(&scene_text(which, 1e-9), "analytic energy", &[])?;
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
    let sc = Scene::from_toml_str(&scene_text(which, dt), "analytic energy", &[])?;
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
