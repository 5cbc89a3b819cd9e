//! Wave-speed cases: the long-wave speed and the group velocity of a
//! straight chain (1-D), and the longitudinal plane-wave speed of the
//! simple-cubic PMB lattice (3-D). The derivations are in the module doc of
//! [`crate::verify::analytic`].

use super::{check_knobs, cost, fit_slope, material, run_at, Knobs, Measurement, E_GPA, RHO};
use crate::base::error::{Error, Result};
use crate::base::geometry::Vec3;
use crate::input::scene::{
    BlockSpec, BondsSpec, Crossover, FamilySpec, RegionSpec, Scene, SceneBuilder,
};
use crate::model::calibrate::micromodulus_3d;
use crate::sim::Simulation;
use std::time::Instant;

/// Gaussian width (standard deviation of the displacement), nm, of the
/// 1-D long-wave pulse.
pub const PULSE_1D_NM: f64 = 40.0;
/// Gaussian width, nm, of the 3-D plane-wave pulse.
pub const PULSE_3D_NM: f64 = 12.0;
/// Envelope width of the 1-D wave packet, in spacings.
pub const PACKET_SPACINGS: f64 = 40.0;

/// c·V_j of a straight chain, GPa/nm = fg/(nm²·ns²) = nN/nm³ per unit stretch:
/// c = 2E/(AΔx²m(m+1)) (src/model/calibrate.rs) times V = AΔx, so
/// cV = 2E/(Δx m(m+1)), independent of the cross-section.
pub fn chain_cv(e_gpa: f64, spacing_nm: f64, m: usize) -> f64 {
    2.0 * e_gpa / (spacing_nm * (m * (m + 1)) as f64)
}

/// Angular frequency Ω(k) (rad/ns) of the linearised chain (continuous
/// time) at wavenumber k (rad/nm): ρΩ² = Σ_{p=1..m} (2cV/(pΔx))(1 − cos kpΔx)
/// (derived in [`crate::verify::analytic`]).
pub fn chain_omega(k: f64, e_gpa: f64, rho: f64, spacing_nm: f64, m: usize) -> f64 {
    let cv = chain_cv(e_gpa, spacing_nm, m);
    let s: f64 = (1..=m)
        .map(|p| {
            let p = p as f64;
            2.0 * cv / (p * spacing_nm) * (1.0 - (k * p * spacing_nm).cos())
        })
        .sum();
    (s / rho).sqrt()
}

/// Group velocity dΩ/dk (nm/ns) of the chain, continuous time:
/// dΩ/dk = (cV/(ρΩ)) Σ_p sin(kpΔx) (derivative of the relation above);
/// sqrt(E/ρ) at k → 0.
pub fn chain_group_velocity(k: f64, e_gpa: f64, rho: f64, spacing_nm: f64, m: usize) -> f64 {
    if k == 0.0 {
        return (e_gpa / rho).sqrt();
    }
    let cv = chain_cv(e_gpa, spacing_nm, m);
    let om = chain_omega(k, e_gpa, rho, spacing_nm, m);
    let s: f64 = (1..=m).map(|p| (k * p as f64 * spacing_nm).sin()).sum();
    cv / (rho * om) * s
}

/// Group velocity (nm/ns) of the chain under velocity Verlet with step
/// dt: the scheme's frequency ω_d obeys sin(ω_d dt/2) = Ω dt/2, so
/// dω_d/dk = (dΩ/dk)/sqrt(1 − (Ω dt/2)²) (the map of a linear mode; see
/// e.g. Hairer, Lubich & Wanner, Geometric Numerical Integration, I.5).
pub fn verlet_group_velocity(
    k: f64,
    dt: f64,
    e_gpa: f64,
    rho: f64,
    spacing_nm: f64,
    m: usize,
) -> f64 {
    let q = 0.5 * dt * chain_omega(k, e_gpa, rho, spacing_nm, m);
    chain_group_velocity(k, e_gpa, rho, spacing_nm, m) / (1.0 - q * q).sqrt()
}

/// Energy-weighted mean group velocity (nm/ns) of the right-going half of
/// the initial displacement u = exp(−x²/(2W²)) cos(k0 x) with zero velocity,
/// for a dispersion relation Ω(k) (`omega`, continuous time) advanced by
/// velocity Verlet with step `dt`: each Fourier mode carries the energy
/// ½ρΩ²|û|² (half to each direction), and the energy centroid of a linear
/// dispersive wave moves at the energy-weighted mean of dω_d/dk, with
/// ω_d = (2/dt)·asin(Ω dt/2) and û(k) ∝ exp(−(k−k0)²W²/2) +
/// exp(−(k+k0)²W²/2). Midpoint sum over (0, π/Δx) with 20,000 points;
/// dω_d/dk by central differences.
pub fn spectral_velocity(
    omega: &dyn Fn(f64) -> f64,
    k0: f64,
    width_nm: f64,
    dt: f64,
    spacing_nm: f64,
) -> f64 {
    let kmax = std::f64::consts::PI / spacing_nm;
    let n = 20_000;
    let h = kmax / n as f64;
    let wd = |k: f64| 2.0 / dt * (0.5 * dt * omega(k)).min(1.0).asin();
    let (mut num, mut den) = (0.0, 0.0);
    for i in 0..n {
        let k = h * (i as f64 + 0.5);
        let g = (-(k - k0).powi(2) * width_nm * width_nm / 2.0).exp()
            + (-(k + k0).powi(2) * width_nm * width_nm / 2.0).exp();
        let om = omega(k);
        let w = om * om * g * g;
        if w == 0.0 {
            continue;
        }
        let dk = 1e-4 * h;
        num += w * (wd(k + dk) - wd(k - dk)) / (2.0 * dk);
        den += w;
    }
    num / den
}

/// [`spectral_velocity`] of the chain ([`chain_omega`]).
pub fn chain_spectral_velocity(k0: f64, width_nm: f64, dt: f64, spacing_nm: f64, m: usize) -> f64 {
    let om = |k: f64| chain_omega(k, E_GPA, RHO, spacing_nm, m);
    spectral_velocity(&om, k0, width_nm, dt, spacing_nm)
}

/// Angular frequency Ω(k) (rad/ns) of the longitudinal plane wave along x
/// of the simple-cubic PMB lattice (spacing Δx, δ = `horizon_factor`·Δx,
/// V = Δx³,
/// c = 12E/(πδ⁴), no partial volumes), continuous time. For u = u_x(x) the
/// linearised stretch of bond ξ is (u_j − u_i)ξ_x/|ξ|² and its x-force
/// cV s ξ_x/|ξ|, so ρü_i = Σ_j cV (ξ_x²/|ξ|³)(u_j − u_i) and
/// ρΩ² = Σ_j cV (ξ_x²/|ξ|³)(1 − cos kξ_x) (lateral parts cancel by the
/// ±y, ±z symmetry of the partners).
pub fn lattice_omega(k: f64, e_gpa: f64, rho: f64, spacing_nm: f64, horizon_factor: f64) -> f64 {
    let delta = horizon_factor * spacing_nm;
    let cv = micromodulus_3d(e_gpa, delta) * spacing_nm.powi(3);
    let r = horizon_factor.floor() as i64;
    let mut s = 0.0;
    for a in -r..=r {
        for b in -r..=r {
            for cc in -r..=r {
                let l2 = (a * a + b * b + cc * cc) as f64;
                // Bonds form for |ξ| ≤ δ (src/model/bonds.rs, neighbors::within).
                if l2 == 0.0 || l2 > horizon_factor * horizon_factor * (1.0 + 1e-12) {
                    continue;
                }
                let xi = l2.sqrt() * spacing_nm;
                let xx = a as f64 * spacing_nm;
                s += cv * xx * xx / xi.powi(3) * (1.0 - (k * xx).cos());
            }
        }
    }
    (s / rho).sqrt()
}

/// Long-wave modulus M (GPa) of the simple-cubic PMB lattice under
/// uniaxial strain along x, no partial volumes: ρΩ² = Σ_j cV(ξ_x²/|ξ|³)(1 −
/// cos kξ_x) → k²·½Σ_j cV ξ_x⁴/|ξ|³, i.e. M = cΔx⁴ Σ_{a>0,|ξ|≤δ} a cos³θ
/// with c = 12E/(πδ⁴), δ = `horizon_factor`·Δx (tests/solver_physics.rs
/// derives the same sum from the static force across a plane); M does not
/// depend on Δx. The continuum value is λ + 2μ = 1.2E.
pub fn lattice_modulus(e_gpa: f64, horizon_factor: f64) -> f64 {
    let spacing = 1.0;
    let delta = horizon_factor * spacing;
    let c = micromodulus_3d(e_gpa, delta);
    let r = horizon_factor.floor() as i64;
    let mut sum = 0.0;
    for a in 1..=r {
        for b in -r..=r {
            for cc in -r..=r {
                let l2 = (a * a + b * b + cc * cc) as f64;
                // Bonds form for |ξ| ≤ δ (src/model/bonds.rs, neighbors::within).
                if l2 > delta * delta * (1.0 + 1e-12) {
                    continue;
                }
                let cos = a as f64 / l2.sqrt();
                sum += a as f64 * cos.powi(3);
            }
        }
    }
    c * spacing.powi(4) * sum
}

/// A straight chain along +x: `n` nodes at `spacing_nm` of diameter 1 nm
/// from the origin, m partners each side, critical stretch `s0`, no
/// crossover bonds; the caller adds run control and the rest.
pub(super) fn chain(n: usize, spacing_nm: f64, m: f64, s0: f64) -> SceneBuilder {
    let len = n as f64 * spacing_nm;
    Scene::builder("analytic_chain")
        .domain(RegionSpec::box_nm([-1.0; 3], [len + 1.0, 1.0, 1.0]))
        .material(material(s0))
        .family(
            FamilySpec::straight("f")
                .material("m")
                .nodes_per_fiber(n)
                .spacing_nm(spacing_nm)
                .diameter_nm(1.0)
                .direction([1.0, 0.0, 0.0])
                .seed_region(RegionSpec::box_nm([0.0; 3], [1.0e-9; 3])),
        )
        .bonds(BondsSpec {
            horizon_factor: m,
            crossover: Crossover::Decoupled,
            ..BondsSpec::default()
        })
}

/// What one pulse run gives.
#[derive(Clone, Debug)]
pub struct PulseRun {
    /// Fitted centroid speed, nm/ns.
    pub speed: f64,
    /// Time step, ns.
    pub dt: f64,
    /// (step, centroid travel in nm) of the samples used in the fit.
    pub series: Vec<(u64, f64)>,
    /// The cost.
    pub cost: Measurement,
}

/// Runs a pulse (initial displacement u_x = A·exp(−(X−x0)²/(2w²))·
/// cos(k0(X−x0)), zero velocity) and fits the speed of the energy centroid
/// of the right-going half (nodes with X > x0, X measured along the line
/// `col`), over the travel window [3w, 7w]. `after_step` is called after
/// every step (the 3-D case slaves its ghost columns there); `col` lists,
/// per sampled node, its index; energies are those of those nodes.
fn pulse_run(
    sim: &mut Simulation,
    col: &[usize],
    x0: f64,
    width: f64,
    k0: f64,
    after_step: &dyn Fn(&mut Simulation),
    speed_guess: f64,
) -> Result<(f64, Vec<(u64, f64)>)> {
    let amp = 1e-5 * width.min(if k0 > 0.0 { 1.0 / k0 } else { f64::INFINITY });
    let x_ref: Vec<f64> = sim.model().nodes.position.iter().map(|p| p.x).collect();
    for (p, &x) in sim.positions_mut().iter_mut().zip(&x_ref) {
        let d = x - x0;
        p.x = x + amp * (-(d * d) / (2.0 * width * width)).exp() * (k0 * d).cos();
    }
    sim.recompute_forces();
    after_step(sim);
    let expected_steps = (7.0 * width / (speed_guess * sim.dt())).ceil() as u64;
    let every = (expected_steps / 400).max(1);
    let limit = 4 * expected_steps + 100;
    let (mut ts, mut xs, mut series) = (Vec::new(), Vec::new(), Vec::new());
    loop {
        let want = (sim.state().step + 1).is_multiple_of(every);
        sim.step(want)?;
        after_step(sim);
        if sim.state().step > limit {
            return Err(Error::Internal(format!(
                "analytic pulse: the centroid did not travel 7 widths in {limit} steps"
            )));
        }
        if !want {
            continue;
        }
        let m = &sim.model().nodes;
        sim.strain_term().expect("a bond term");
        let strain = sim.strain_node_energy();
        let (mut ew, mut e) = (0.0, 0.0);
        for &i in col {
            if x_ref[i] <= x0 {
                continue;
            }
            let ei =
                0.5 * m.density[i] * m.volume[i] * sim.state().vel[i].norm_squared() + strain[i];
            ew += ei * x_ref[i];
            e += ei;
        }
        let travel = ew / e - x0;
        if travel >= 3.0 * width {
            ts.push(sim.time());
            xs.push(travel);
            series.push((sim.state().step, travel));
        }
        if travel >= 7.0 * width {
            break;
        }
    }
    Ok((fit_slope(&ts, &xs), series))
}

/// The 1-D pulse run at the knobs: a chain of 16w, pulse at x0 = 6w
/// (the reflection of the left-going half from the free end stays left of
/// x0 while the right-going half is fitted), width `width_nm`, carrier k0.
pub fn pulse_1d(k: &Knobs, width_nm: f64, k0: f64) -> Result<PulseRun> {
    check_knobs(k)?;
    let t0 = Instant::now();
    let n = (16.0 * width_nm / k.spacing_nm).round() as usize + 1;
    let scene = chain(n, k.spacing_nm, k.horizon_factor, f64::INFINITY)
        .with_run(run_at(k))
        .build()?;
    let mut sim = Simulation::from_scene(&scene)?;
    let col: Vec<usize> = (0..sim.model().len()).collect();
    let guess = (E_GPA / RHO).sqrt();
    let (speed, series) = pulse_run(&mut sim, &col, 6.0 * width_nm, width_nm, k0, &|_| {}, guess)?;
    Ok(PulseRun {
        speed,
        dt: sim.dt(),
        series,
        cost: cost(&sim, t0, 0.0),
    })
}

/// Long-wave speed error of the chain: a Gaussian displacement pulse of
/// width [`PULSE_1D_NM`] (no carrier); error = |v_centroid − sqrt(E/ρ)| /
/// sqrt(E/ρ).
pub fn measure_wave_1d(k: &Knobs) -> Result<Measurement> {
    let r = pulse_1d(k, PULSE_1D_NM, 0.0)?;
    let c0 = (E_GPA / RHO).sqrt();
    Ok(Measurement {
        error: (r.speed - c0).abs() / c0,
        ..r.cost
    })
}

/// A wave-packet measurement of the chain's group velocity.
#[derive(Clone, Debug)]
pub struct Dispersion {
    /// Carrier k0·Δx.
    pub k_dx: f64,
    /// Measured envelope (energy-centroid) speed, nm/ns.
    pub measured: f64,
    /// dΩ/dk at k0, continuous time, nm/ns.
    pub group_space: f64,
    /// dω/dk at k0 with the velocity-Verlet relation, nm/ns.
    pub group_verlet: f64,
    /// Energy-weighted spectral mean of the Verlet group velocity over the
    /// packet, nm/ns.
    pub spectral: f64,
    /// |measured − group_verlet| / group_verlet.
    pub error: f64,
    /// The run.
    pub run: PulseRun,
}

/// Group velocity of a wave packet of carrier k0Δx = `k_dx` and envelope
/// width [`PACKET_SPACINGS`]·Δx, against the discrete dispersion relation.
pub fn measure_wave_1d_dispersion(k: &Knobs, k_dx: f64) -> Result<Dispersion> {
    let dx = k.spacing_nm;
    let m = crate::model::bonds::chain_reach(k.horizon_factor);
    let k0 = k_dx / dx;
    let w = PACKET_SPACINGS * dx;
    let run = pulse_1d(k, w, k0)?;
    let group_space = chain_group_velocity(k0, E_GPA, RHO, dx, m);
    let group_verlet = verlet_group_velocity(k0, run.dt, E_GPA, RHO, dx, m);
    let spectral = chain_spectral_velocity(k0, w, run.dt, dx, m);
    Ok(Dispersion {
        k_dx,
        measured: run.speed,
        group_space,
        group_verlet,
        spectral,
        error: (run.speed - group_verlet).abs() / group_verlet,
        run,
    })
}

/// A 3-D plane-wave measurement.
#[derive(Clone, Debug)]
pub struct Wave3d {
    /// Measured centroid speed, nm/ns.
    pub measured: f64,
    /// Continuum PMB longitudinal speed sqrt(1.2E/ρ), nm/ns.
    pub continuum: f64,
    /// Long-wave speed of the lattice, sqrt(M/ρ) with [`lattice_modulus`].
    pub lattice: f64,
    /// Predicted centroid speed of this pulse on the lattice:
    /// [`spectral_velocity`] of [`lattice_omega`] at the run's dt.
    pub spectral: f64,
    /// The run (its cost's `error` is vs the continuum speed).
    pub run: PulseRun,
}

/// The longitudinal plane wave of the simple-cubic PMB lattice (no
/// partial volumes), made laterally periodic with ghost columns: a bar of
/// nx × (2m+1) × (2m+1) nodes whose central column (iy = iz = m) is the
/// measured one; every other node is a ghost that copies, after every step
/// (and its force before the next), the position offset, the velocity and
/// the force of the central node of its x-layer. The central column then
/// sees every partner within δ moving as in an infinite lattice under a
/// plane wave u_x(x) (no free surface anywhere in its horizon), so it
/// carries the lattice's own plane wave. Pulse width [`PULSE_3D_NM`].
pub fn wave_3d(k: &Knobs) -> Result<Wave3d> {
    check_knobs(k)?;
    let t0 = Instant::now();
    let m = crate::model::bonds::chain_reach(k.horizon_factor);
    let dx = k.spacing_nm;
    let w = PULSE_3D_NM;
    let nx = (16.0 * w / dx).round() as usize + 1;
    let scene = Scene::builder("analytic_wave_3d")
        .material(material(f64::INFINITY))
        .block(BlockSpec::new(
            "bar",
            "m",
            [0.0; 3],
            [nx, 2 * m + 1, 2 * m + 1],
            dx,
        ))
        .bonds(BondsSpec {
            horizon_factor: k.horizon_factor,
            ..BondsSpec::default()
        })
        .with_run(run_at(k))
        .build()?;
    let mut sim = Simulation::from_scene(&scene)?;
    let (centre, ghosts) = ghost_columns(&sim.model().nodes.position, dx, m, nx)?;
    let slave = move |s: &mut Simulation| {
        for &(g, c, off) in &ghosts {
            let p = s.state().pos[c] + off;
            s.positions_mut()[g] = p;
            let v = s.state().vel[c];
            s.velocities_mut()[g] = v;
            let f = s.state().force[c];
            s.forces_mut()[g] = f;
        }
    };
    let continuum = (1.2 * E_GPA / RHO).sqrt();
    let lattice = (lattice_modulus(E_GPA, k.horizon_factor) / RHO).sqrt();
    let (speed, series) = pulse_run(&mut sim, &centre, 6.0 * w, w, 0.0, &slave, lattice)?;
    let err = (speed - continuum).abs() / continuum;
    let om = |kk: f64| lattice_omega(kk, E_GPA, RHO, dx, k.horizon_factor);
    let spectral = spectral_velocity(&om, 0.0, w, sim.dt(), dx);
    Ok(Wave3d {
        measured: speed,
        continuum,
        lattice,
        spectral,
        run: PulseRun {
            speed,
            dt: sim.dt(),
            series,
            cost: cost(&sim, t0, err),
        },
    })
}

/// A ghost node of the 3-D bar: (its node, the central node of its
/// x-layer, its position offset from that node).
type Ghost = (usize, usize, Vec3);

/// Central column and ghosts of a bar of `nx` layers of (2m+1)² nodes at
/// spacing `dx` with reference positions `x`: the central node of each
/// x-layer (iy = iz = m), and every other node as a [`Ghost`].
fn ghost_columns(x: &[Vec3], dx: f64, m: usize, nx: usize) -> Result<(Vec<usize>, Vec<Ghost>)> {
    let idx = |p: f64| (p / dx).round() as usize;
    let mut centre = vec![usize::MAX; nx];
    for (i, p) in x.iter().enumerate() {
        if idx(p.y) == m && idx(p.z) == m {
            centre[idx(p.x)] = i;
        }
    }
    if centre.contains(&usize::MAX) {
        return Err(Error::Internal(
            "analytic wave_3d: central column incomplete".into(),
        ));
    }
    let ghosts = x
        .iter()
        .enumerate()
        .filter(|(_, p)| !(idx(p.y) == m && idx(p.z) == m))
        .map(|(g, p)| {
            let c = centre[idx(p.x)];
            (g, c, p - x[c])
        })
        .collect();
    Ok((centre, ghosts))
}

/// Longitudinal speed error of the 3-D lattice against the continuum PMB
/// value sqrt((λ+2μ)/ρ) = sqrt(1.2E/ρ) (ν = 1/4), measured on the
/// laterally periodic plane wave of [`wave_3d`].
pub fn measure_wave_3d(k: &Knobs) -> Result<Measurement> {
    Ok(wave_3d(k)?.run.cost)
}
