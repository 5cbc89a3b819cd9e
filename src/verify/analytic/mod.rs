//! Analytical verification cases: wave speeds (1-D and 3-D), homogeneous
//! stretch to fracture, and the order of the energy drift. Each case runs
//! the solver ([`crate::sim::Simulation`] on a scene built in code with
//! [`crate::input::scene::Scene::builder`]) and compares with a value derived
//! here; [`cases`] gathers them for `perinet validate` and
//! `tests/analytic.rs` asserts them. Material of every case:
//! E = [`E_GPA`], ρ = [`RHO`] (sqrt(E/ρ) = 1118.03 nm/ns).
//!
//! # 1-D chain: dispersion relation
//!
//! A straight fiber of spacing Δx, cross-section A and m partners each
//! side has c = 2E/(AΔx²m(m+1)) (src/model/calibrate.rs) and V = AΔx, so
//! cV = 2E/(Δx m(m+1)). For axial displacements u_i the bond to i + p has
//! e = +x and s = (u_{i+p} − u_i)/(pΔx) exactly (the chain stays on its
//! axis, so this is linear with no approximation while bonds stay
//! positive); the bond to i − p has e = −x and s = (u_i − u_{i−p})/(pΔx).
//! The force density f_i = Σ_j c s V_j e_ij gives
//!
//! ρ ü_i = Σ_{p=1..m} (cV/(pΔx)) (u_{i+p} − 2u_i + u_{i−p}),
//!
//! and u = e^{i(kx−Ωt)} gives ρΩ² = Σ_p (2cV/(pΔx))(1 − cos kpΔx)
//! ([`wave::chain_omega`]). For kΔx → 0, 1 − cos ≈ ½k²p²Δx², so ρΩ² ≈
//! cVΔx k² Σp = cVΔx k² m(m+1)/2 = E k²: the long-wave speed is sqrt(E/ρ).
//! The next term, −cVΔx³k⁴Σp³/12 with Σp³ = (Σp)², gives
//! v_g ≈ sqrt(E/ρ)(1 − m(m+1)k²Δx²/16): for a Gaussian pulse of width w the
//! energy-weighted mean of k² is 3/(2w²), so the long-wave centroid is
//! slow by about (3/32)m(m+1)(Δx/w)² (0.07 % at m = 3, w = 40Δx).
//! The group velocity is dΩ/dk = (cV/(ρΩ)) Σ_p sin(kpΔx)
//! ([`wave::chain_group_velocity`]).
//!
//! Time discretisation: velocity Verlet maps a linear mode of frequency Ω
//! so that sin(ω dt/2) = Ω dt/2, hence dω/dk = (dΩ/dk)/sqrt(1 − (Ωdt/2)²)
//! ([`wave::verlet_group_velocity`]). It matters at the 1 % level: at the
//! default safety factor 0.7 and kΔx = 0.6 it raises the group velocity by
//! 6.6 % (m = 3) and 10.9 % (m = 5); for the long-wave pulse it is below
//! 0.1 %. The measured packet speeds agree with the Verlet value to 0.1–0.2 %
//! and with the space-only one only to 6–11 %.
//!
//! Measurement: a Gaussian initial displacement (zero velocity) splits into
//! two halves; the energy centroid (½ρV|v|² + bond energy, per node, of the
//! nodes right of the start x0) is fitted by least squares against time over
//! a travel of 3 to 7 widths, on a chain of 16 widths with x0 = 6 widths (so
//! neither the far end nor the reflection of the left half reaches the
//! fitted half). The energy centroid of a linear dispersive wave moves at
//! the energy-weighted mean group velocity of its spectrum
//! ([`wave::spectral_velocity`]); for the packets used (envelope 40Δx)
//! that mean lies 0.1–0.2 % below dω/dk at the carrier, and the measured
//! speeds match it to 2·10⁻⁴.
//!
//! # 3-D lattice: longitudinal plane wave
//!
//! For u = u_x(x) e_x the linearised stretch of bond ξ is
//! (u_j − u_i)ξ_x/|ξ|² and its x-force cV s ξ_x/|ξ|, so
//! ρΩ² = Σ_j cV (ξ_x²/|ξ|³)(1 − cos kξ_x) ([`wave::lattice_omega`]) and the
//! long-wave modulus is M = ½Σ_j cV ξ_x⁴/|ξ|³ = cΔx⁴ Σ_{a>0} a cos³θ
//! ([`wave::lattice_modulus`]; the same sum as the static cut force in
//! tests/solver_physics.rs). With c = 12E/(πδ⁴) the continuum PMB value is
//! λ + 2μ = 1.2E (ν = 1/4); the lattice sum without partial volumes gives
//! 1.2376E (m = 2), 1.2677E (m = 3), 1.1211E (m = 4), 1.2101E (m = 6),
//! 1.1866E (m = 10): it converges to 1.2E as m grows at fixed δ, slowly and
//! not monotonically, and at fixed m it does not depend on Δx at all (the
//! sum is scale-free), so δ-convergence at fixed m converges to the
//! lattice's own M_m, not to 1.2E.
//!
//! Measurement ([`wave::wave_3d`]): a `[[blocks]]` bar of
//! nx × (2m+1) × (2m+1) nodes; the central column (iy = iz = m) is
//! measured, every other node is a ghost that copies the central node of
//! its x-layer (position offset, velocity and force, after every step), so
//! every partner within δ of the central column moves as in an infinite
//! lattice under a plane wave: the column sees no free surface (a free
//! 12³ block under uniaxial strain gives 1.115E, an interior column
//! 1.268E). The pulse is a Gaussian of width [`wave::PULSE_3D_NM`].
//!
//! # Homogeneous stretch to fracture
//!
//! With velocities v(X) = ε̇(X − X_mid) on every node (ε̇ = v_rel/L) and
//! every node within m of an end held at that velocity, each interior node
//! has a symmetric set of partners, so its net bond force vanishes and the
//! stretch stays homogeneous: every fiber bond has s = ε̇t exactly and
//! reaches s0 at t* = s0/ε̇ = s0 L/v_rel. The perinet rule breaks it in the
//! first evaluation with s > s0, i.e. at t ∈ (t*, t* + dt]. The axial force
//! across a cut at least m nodes from the ends is the sum over the
//! m(m+1)/2 bonds crossing it, each c s V² = c s A²Δx², so
//! F = c s A²Δx² m(m+1)/2 = E A s: the stress F/A, read from the reactions
//! of the right-end conditions, is E ε̇ t (E s0 at t*). Rigid grips (all end
//! nodes at ±v_rel/2) break the symmetry at the grip edge: see
//! [`fracture::Grips`]. A crossover bond is measured against
//! L = max(r0, d) = d (src/model/bonds.rs), so in an isotropic expansion
//! y = (1 + ε̇t)X it has s = ε̇t r0/d and breaks at its own
//! t*_b = f s0 d/(r0 ε̇) (f the crossover stretch factor).
//!
//! # Energy drift
//!
//! H = total energy − external work is conserved by the dynamics; velocity
//! Verlet conserves a modified energy that differs from H by O(dt²), so the
//! drift D = max_t |H(t) − H(0)| / max_t KE(t) over a fixed physical time
//! scales as dt² ([`energy`]). The contact force has a kink at its range
//! and the shifted van der Waals force a small jump at its cutoff; these
//! could lower the order, and the measured slope says whether they do at
//! the step sizes used.

pub mod bending;
pub mod energy;
pub mod fracture;
pub mod wave;

pub use fracture::measure_fracture;
pub use wave::{measure_wave_1d, measure_wave_1d_dispersion, measure_wave_3d};

use crate::base::error::{Error, Result};
use crate::input::scene::{BreakRule, MaterialSpec, RunSpec};
use crate::verify::case::{CaseResult, SeriesAxes};

/// Young's modulus of every analytic case, GPa (a polymer).
pub const E_GPA: f64 = 1.5;
/// Density of every analytic case, kg/m³ (a polymer), as the scenes give it.
pub const RHO_KG_PER_M3: f64 = 1200.0;
/// Density of every analytic case, fg/nm³ (1.2e-6).
pub const RHO: f64 = crate::base::units::density_from_kg_per_m3(RHO_KG_PER_M3);

/// Knobs a user turns, shared by the measurements (used by the
/// speed–accuracy sweep too).
#[derive(Clone, Copy, Debug)]
pub struct Knobs {
    /// `bonds.horizon_factor` (m = floor of it; δ = m·spacing).
    pub horizon_factor: f64,
    /// Node spacing, nm.
    pub spacing_nm: f64,
    /// `run.safety_factor` on the stable time step.
    pub safety_factor: f64,
}

impl Default for Knobs {
    fn default() -> Self {
        Knobs {
            horizon_factor: 3.0,
            spacing_nm: 1.0,
            safety_factor: 0.7,
        }
    }
}

/// One measurement: a dimensionless relative error and its cost.
#[derive(Clone, Debug)]
pub struct Measurement {
    /// Relative error (dimensionless).
    pub error: f64,
    /// Wall time of the run, s.
    pub wall_s: f64,
    /// Steps taken.
    pub steps: u64,
    /// Nodes.
    pub nodes: usize,
    /// Directed bond entries.
    pub bond_entries: usize,
}

/// The material `m` of every case: E = [`E_GPA`], ρ = [`RHO_KG_PER_M3`],
/// critical stretch `s0`.
fn material(s0: f64) -> MaterialSpec {
    MaterialSpec {
        critical_stretch: s0,
        ..MaterialSpec::new("m", E_GPA, RHO_KG_PER_M3)
    }
}

/// Run control at the knobs' safety factor, break rule
/// perinet, every other key at its default.
fn run_at(k: &Knobs) -> RunSpec {
    RunSpec {
        safety_factor: k.safety_factor,
        break_rule: BreakRule::Perinet,
        ..RunSpec::default()
    }
}

pub(crate) fn check_knobs(k: &Knobs) -> Result<()> {
    if !(k.horizon_factor >= 1.0 && k.horizon_factor.is_finite()) {
        return Err(Error::invalid(
            "knobs.horizon_factor",
            k.horizon_factor,
            "must be ≥ 1",
        ));
    }
    if !(k.spacing_nm > 0.0 && k.spacing_nm.is_finite()) {
        return Err(Error::invalid(
            "knobs.spacing_nm",
            k.spacing_nm,
            "must be > 0",
        ));
    }
    if !(k.safety_factor > 0.0 && k.safety_factor <= 1.0) {
        return Err(Error::invalid(
            "knobs.safety_factor",
            k.safety_factor,
            "must be in (0, 1]",
        ));
    }
    Ok(())
}

/// The cost of a run of `sim` started at `t0`, with its relative `error`.
fn cost(sim: &crate::sim::Simulation, t0: std::time::Instant, error: f64) -> Measurement {
    Measurement {
        error,
        wall_s: t0.elapsed().as_secs_f64(),
        steps: sim.state().step,
        nodes: sim.model().len(),
        bond_entries: sim.model().bond_entries(),
    }
}

/// Least-squares slope of y against x.
pub fn fit_slope(x: &[f64], y: &[f64]) -> f64 {
    let n = x.len() as f64;
    let mx = x.iter().sum::<f64>() / n;
    let my = y.iter().sum::<f64>() / n;
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = x.iter().map(|a| (a - mx) * (a - mx)).sum();
    sxy / sxx
}

fn case(
    name: &str,
    metric: String,
    value: f64,
    tolerance: f64,
    extra_ok: bool,
    series: Vec<(f64, f64)>,
    axes: SeriesAxes,
) -> CaseResult {
    CaseResult {
        name: name.into(),
        kind: "analytic".into(),
        metric,
        value,
        tolerance,
        passed: value <= tolerance && extra_ok,
        series,
        axes,
    }
}

/// A (step, value) series as plot points.
fn steps(v: Vec<(u64, f64)>) -> Vec<(f64, f64)> {
    v.into_iter().map(|(s, y)| (s as f64, y)).collect()
}

/// Axes of a wave case: distance travelled against the step.
fn travel() -> SeriesAxes {
    SeriesAxes::new("step", "energy-centroid distance travelled (nm)")
}

/// Axes of a fracture case: bonds broken against the step.
fn breaks() -> SeriesAxes {
    SeriesAxes::new("step", "bonds broken")
}

/// Every analytic case for the validation report (kind `analytic`), about
/// 10 s in release on 2 cores.
pub fn cases() -> Result<Vec<CaseResult>> {
    let k = Knobs::default();
    let mut out = wave_1d_cases(&k)?;
    out.extend(wave_3d_cases(&k)?);
    out.push(fracture_fiber_case(&k)?);
    out.push(fracture_crossover_case(&k)?);
    out.push(fracture_bar_case(&k)?);
    out.extend(energy_cases()?);
    Ok(out)
}

/// The chain's long-wave speed, and the group velocity of wave packets at
/// two m values.
fn wave_1d_cases(k: &Knobs) -> Result<Vec<CaseResult>> {
    let mut out = Vec::new();
    let c0 = (E_GPA / RHO).sqrt();
    // 1. Long-wave speed of the chain.
    let r = wave::pulse_1d(k, wave::PULSE_1D_NM, 0.0)?;
    out.push(case(
        "wave_1d_long",
        format!(
            "straight fiber, m = 3, Δx = 1 nm, safety 0.7: speed of the energy centroid of the right-going half of a Gaussian displacement pulse (std {} nm), least-squares over a travel of 3–7 widths, relative error |v − sqrt(E/ρ)|/sqrt(E/ρ) (v = {:.3} nm/ns, sqrt(E/ρ) = {:.3} nm/ns)",
            wave::PULSE_1D_NM, r.speed, c0
        ),
        (r.speed - c0).abs() / c0,
        0.005,
        true,
        steps(r.series),
        travel(),
    ));

    // 2. Group velocity of wave packets, two m values.
    for m in [3.0, 5.0] {
        let km = Knobs {
            horizon_factor: m,
            ..*k
        };
        let d = wave::measure_wave_1d_dispersion(&km, 0.6)?;
        out.push(case(
            &format!("wave_1d_group_m{m}"),
            format!(
                "straight fiber, m = {m}, Δx = 1 nm: envelope (energy-centroid) speed of a packet with carrier kΔx = 0.6 and Gaussian envelope of {} spacings, relative to the group velocity dω/dk of the discrete chain with the velocity-Verlet relation sin(ω dt/2) = Ω dt/2 ({:.3} nm/ns; measured {:.3}; space-only dΩ/dk = {:.3}, i.e. the time discretisation shifts it by {:.2} %; spectral mean over the packet {:.3})",
                wave::PACKET_SPACINGS,
                d.group_verlet,
                d.measured,
                d.group_space,
                100.0 * (d.group_verlet / d.group_space - 1.0),
                d.spectral
            ),
            d.error,
            0.01,
            true,
            steps(d.run.series),
            travel(),
        ));
    }
    Ok(out)
}

/// The 3-D plane wave: against the lattice's own prediction, δ-convergence,
/// and against the continuum with m-convergence.
fn wave_3d_cases(k: &Knobs) -> Result<Vec<CaseResult>> {
    let mut out = Vec::new();
    let w1 = wave::wave_3d(k)?;
    out.push(case(
        "wave_3d_lattice_prediction",
        format!(
            "simple-cubic PMB bar, m = 3, Δx = 1 nm, laterally periodic by ghost columns: centroid speed of a Gaussian pulse (std {} nm) along the central column, relative to the energy-weighted group velocity of the lattice dispersion relation ρΩ² = Σ cV(ξx²/|ξ|³)(1 − cos kξx) with the Verlet relation (measured {:.3}, predicted {:.3} nm/ns)",
            wave::PULSE_3D_NM, w1.measured, w1.spectral
        ),
        (w1.measured - w1.spectral).abs() / w1.spectral,
        1e-3,
        true,
        steps(w1.run.series.clone()),
        travel(),
    ));
    let w2 = wave::wave_3d(&Knobs {
        spacing_nm: 0.5,
        ..*k
    })?;
    let e1 = (w1.measured - w1.lattice).abs() / w1.lattice;
    let e2 = (w2.measured - w2.lattice).abs() / w2.lattice;
    out.push(case(
        "wave_3d_delta_convergence",
        format!(
            "simple-cubic PMB bar (ghost-periodic), m = 3, pulse std {} nm: relative error of the centroid speed against the lattice's long-wave speed sqrt(M/ρ), M = cΔx⁴Σ a cos³θ = {:.4} E (not the continuum 1.2 E: at fixed m the lattice sum is scale-free); Δx = 1 nm: {:.3e}, Δx = 0.5 nm: {:.3e} (ratio {:.2}; dispersion predicts ≈ 4); passes if the finest is within 0.5 % and the ratio ≥ 3. Against the continuum sqrt(1.2E/ρ) the errors are {:.3e} and {:.3e}: they tend to the lattice bias {:.3e}",
            wave::PULSE_3D_NM,
            wave::lattice_modulus(1.0, 3.0),
            e1,
            e2,
            e1 / e2,
            w1.run.cost.error,
            w2.run.cost.error,
            w1.lattice / w1.continuum - 1.0
        ),
        e2,
        0.005,
        e1 / e2 >= 3.0,
        steps(w2.run.series.clone()),
        travel(),
    ));
    out.push(wave_3d_m_convergence_case(k, &w1)?);
    Ok(out)
}

/// The 3-D plane wave at δ = 3 nm and m = 2, 3 (the run `w1` at the
/// knobs `k`) and 4, against the continuum speed.
fn wave_3d_m_convergence_case(k: &Knobs, w1: &wave::Wave3d) -> Result<CaseResult> {
    let mut txt = Vec::new();
    let mut last = (0.0, 0.0);
    let mut worst_pred = 0.0f64;
    for (m, dx) in [(2.0, 1.5), (3.0, 1.0), (4.0, 0.75)] {
        let w = if m == 3.0 {
            w1.clone()
        } else {
            wave::wave_3d(&Knobs {
                horizon_factor: m,
                spacing_nm: dx,
                ..*k
            })?
        };
        let bias = w.lattice / w.continuum - 1.0;
        let pred = (w.measured - w.spectral).abs() / w.spectral;
        worst_pred = worst_pred.max(pred);
        txt.push(format!(
            "m = {m} (Δx = {dx} nm): {:+.3e} (lattice sum {:+.3e}; measured vs this pulse's lattice prediction {:.1e})",
            w.measured / w.continuum - 1.0,
            bias,
            pred
        ));
        last = (w.run.cost.error, bias.abs());
    }
    // The lattice-sum speed error for m = 1..12: the m-convergence curve.
    let curve: Vec<(u64, f64)> = (1..=12u64)
        .map(|m| {
            (
                m,
                ((wave::lattice_modulus(1.0, m as f64) / 1.2).sqrt() - 1.0).abs(),
            )
        })
        .collect();
    Ok(case(
        "wave_3d_m_convergence",
        format!(
            "simple-cubic PMB bar (ghost-periodic), δ = 3 nm fixed, pulse std {} nm: relative error of the centroid speed against the continuum sqrt((λ+2μ)/ρ) = sqrt(1.2E/ρ); {}. It does not fall over m = 2..4: the lattice sum (no partial volumes) converges to 1.2E only as m → ∞ and not monotonically (series: |sqrt(M_m/1.2E) − 1| for m = 1..12). Value = m = 4; tolerance = its lattice-sum bias + 0.5 % (this pulse's dispersion), and each m must match its lattice prediction within 1e-3",
            wave::PULSE_3D_NM,
            txt.join(", ")
        ),
        last.0,
        last.1 + 0.005,
        worst_pred < 1e-3,
        steps(curve),
        SeriesAxes {
            y_log: true,
            ..SeriesAxes::new("m = δ/Δx", "lattice-sum speed error |sqrt(M_m/1.2E) − 1|")
        },
    ))
}

/// A straight fiber in homogeneous stretch breaks everywhere at t*.
fn fracture_fiber_case(k: &Knobs) -> Result<CaseResult> {
    let f = fracture::fiber_stretch(k, fracture::Grips::Ideal)?;
    let stress_err = (f.stress_before - f.stress_expected).abs() / f.stress_expected;
    let t_last = f.t_last.unwrap_or(f64::INFINITY);
    Ok(case(
        "fracture_fiber",
        format!(
            "straight fiber, L = {} nm, m = 3, s0 = {}, v_rel = {} nm/ns, every end node held at the linear profile (homogeneous stretch), break rule perinet: max(|t_first − t*|, |t_last − t*|)/t*, t* = s0 L/v_rel = {:.5} ns, tolerance one step dt/t*; first break at t* + {:.3} dt ({} of {} bonds), last at t* + {:.3} dt; reaction stress Σ R_x/A just before = {:.6e} GPa vs E ε̇ t = {:.6e} (rel. {:.1e}; E s0 = {:.4e})",
            fracture::FIBER_LENGTH_NM,
            fracture::S0,
            fracture::V_REL_FIBER,
            f.t_star,
            (f.t_first - f.t_star) / f.dt,
            f.first_count,
            f.bonds,
            (t_last - f.t_star) / f.dt,
            f.stress_before,
            f.stress_expected,
            stress_err,
            E_GPA * fracture::S0
        ),
        f.cost.error,
        f.dt / f.t_star,
        f.t_first > f.t_star && stress_err < 1e-6,
        steps(f.series),
        breaks(),
    ))
}

/// Weak crossover bonds of two crossing fibers break at their own t*.
fn fracture_crossover_case(k: &Knobs) -> Result<CaseResult> {
    let c = fracture::crossing_stretch(k, 0.5, 1e-4)?;
    let worst = c
        .crossover
        .iter()
        .filter(|x| x.1 < c.t_star_fiber)
        .map(|x| (x.2 - x.1) / c.dt)
        .fold(0.0f64, |a, b| a.max(b.abs()));
    let early = c
        .crossover
        .iter()
        .filter(|x| x.1 < c.t_star_fiber)
        .all(|x| x.2 > x.1 && x.2 < c.t_first_fiber);
    let n_weak = c.crossover.iter().filter(|x| x.1 < c.t_star_fiber).count();
    Ok(case(
        "fracture_crossover",
        format!(
            "two crossing fibers (x at z = −0.25, y at z = +0.25 nm), crossover distance 2 nm, stretch factor 0.5, stiffness factor 1e-4, isotropic expansion at ε̇ = {:.4} /ns: max over the {n_weak} crossover bonds with t*_b = 0.5 s0 d/(r0 ε̇) < t*_fiber of |t_break − t*_b|/dt (tolerance 1 step); all of them must break after their t*_b and before the first fiber bond (t* + {:.3} dt). With stiffness factor 1e-2 they break up to 12 steps late (their pull moves the crossing nodes)",
            fracture::V_REL_FIBER / (2.0 * (fracture::FIBER_LENGTH_NM / 2.0).round()),
            (c.t_first_fiber - c.t_star_fiber) / c.dt
        ),
        worst,
        1.0,
        early && n_weak > 0,
        steps(c.series),
        breaks(),
    ))
}

/// The axial bonds of a 3-D bar away from its grips break at t*.
fn fracture_bar_case(k: &Knobs) -> Result<CaseResult> {
    let b = fracture::bar_stretch(k)?;
    Ok(case(
        "fracture_bar",
        format!(
            "60×3×3 PMB bar, m = 3, s0 = {}, v_rel = 100 nm/ns, every end layer held at the linear profile: |t − t*|/dt for the first break of the {} axial bonds farther than c·t* + δ = {:.1} nm from the grips (all must break in that step: {} did), t* = {:.5} ns; no bond in that region may break before (0 did of {} earlier breaks, which lie at x ∈ [{:.0}, {:.0}] nm near the grips, at t* {:+.3} dt)",
            fracture::S0,
            b.axial_clear,
            b.clear_nm,
            b.t_axial.1,
            b.t_star,
            b.before_axial.0,
            b.first_x.0,
            b.first_x.1,
            (b.t_first - b.t_star) / b.dt
        ),
        (b.t_axial.0 - b.t_star).abs() / b.dt,
        1.0,
        b.t_axial.0 > b.t_star && b.t_axial.1 == b.axial_clear && b.before_axial.1 == 0,
        Vec::new(),
        SeriesAxes::default(),
    ))
}

/// The order of the energy drift in dt, on three scenes.
fn energy_cases() -> Result<Vec<CaseResult>> {
    let mut out = Vec::new();
    for (which, q, name) in [
        (
            energy::EnergyScene::ElasticFiber,
            0.4,
            "energy_order_elastic",
        ),
        (energy::EnergyScene::PulledFiber, 0.4, "energy_order_pulled"),
        (
            energy::EnergyScene::ContactVdw,
            0.1,
            "energy_order_contact_vdw",
        ),
    ] {
        let (runs, slope) = energy::energy_drift_order(which, q, 3)?;
        let desc = match which {
            energy::EnergyScene::ElasticFiber => "wavy fiber (40 nodes, σ = 0.3), bonds only, stretching, bending and rotating for 0.5 ns",
            energy::EnergyScene::PulledFiber => "straight fiber (40 nodes) fixed at one end and pulled at 30 nm/ns at the other, with transverse waves, for 0.3 ns (external work by the grips)",
            energy::EnergyScene::ContactVdw => "two fibers fired at each other at ±100 nm/ns with [contact] (fiber form, 1 nm) and [vdw] (shifted), approach, contact and bounce in 0.04 ns",
        };
        out.push(case(
            name,
            format!(
                "{desc}: |p − 2| with p the least-squares log-log slope of the drift D = max_t |H(t) − H(0)| / max_t KE(t), H = total energy − external work, at dt = {} (q·dt_s, halved twice; D = {}); tolerance 0.25",
                runs.iter().map(|r| format!("{:.3e}", r.dt)).collect::<Vec<_>>().join(", "),
                runs.iter().map(|r| format!("{:.3e}", r.drift)).collect::<Vec<_>>().join(", ")
            ),
            (slope - 2.0).abs(),
            0.25,
            true,
            runs.iter().map(|r| (r.dt, r.drift)).collect(),
            SeriesAxes {
                x_log: true,
                y_log: true,
                ..SeriesAxes::new("time step dt (ns)", "drift D = max|H(t) − H(0)| / max KE")
            },
        ));
    }
    Ok(out)
}
