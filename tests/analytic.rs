//! The analytic verification cases of `perinet::verify::analytic` (derivations in
//! its module doc), each asserted on the same functions that
//! `perinet validate` reports, plus hand-derived checks of the dispersion
//! relations against direct force evaluations.

use perinet::base::geometry::Vec3;
use perinet::model::Model;
use perinet::verify::analytic::fracture::{self, Grips};
use perinet::verify::analytic::wave::{self, chain_omega, lattice_modulus, lattice_omega};
use perinet::verify::analytic::{energy, Knobs, E_GPA, RHO, RHO_KG_PER_M3};

mod common;
use common::bond_forces as forces;

fn chain_model(n: usize, m: usize) -> Model {
    common::model(common::chain_with(n, E_GPA, RHO_KG_PER_M3, m as f64))
}

#[test]
fn chain_dispersion_matches_direct_force_evaluation_and_hand_value() {
    // Hand value: m = 1, kΔx = π/2: ρΩ² = (2cV/Δx)(1 − cos π/2) = 2cV/Δx
    // with cV = 2E/(Δx·1·2) = E/Δx, so Ω² = 2E/(ρΔx²) = 2.5e6 /ns².
    let om = chain_omega(std::f64::consts::FRAC_PI_2, E_GPA, RHO, 1.0, 1);
    assert!((om * om / 2.5e6 - 1.0).abs() < 1e-12, "Ω² = {}", om * om);
    // Long waves: Ω/k → sqrt(E/ρ).
    for m in 1..=6 {
        let k = 1e-4;
        let v = chain_omega(k, E_GPA, RHO, 1.0, m) / k;
        assert!(
            (v / (E_GPA / RHO).sqrt() - 1.0).abs() < 1e-7,
            "m = {m}: {v}"
        );
    }
    // Direct: u_i = A cos(k x_i) on a 60-node chain; an interior node's
    // force density is −ρΩ² u_i (the chain is exactly linear in axial u).
    for m in [1usize, 3, 5] {
        let model = chain_model(60, m);
        for kdx in [0.2, 0.6, 1.3, 2.5] {
            let a = 1e-3;
            let pos: Vec<Vec3> = model
                .nodes
                .position
                .iter()
                .map(|p| p + Vec3::new(a * (kdx * p.x).cos(), 0.0, 0.0))
                .collect();
            let f = forces(&model, &pos);
            let om = chain_omega(kdx, E_GPA, RHO, 1.0, m);
            for i in [20usize, 29, 37] {
                let u = a * (kdx * model.nodes.position[i].x).cos();
                if u.abs() < 0.1 * a {
                    continue;
                }
                let want = -RHO * om * om * u;
                assert!(
                    (f[i].x - want).abs() <= 1e-8 * want.abs(),
                    "m = {m}, kΔx = {kdx}, node {i}: {} vs {want}",
                    f[i].x
                );
            }
        }
    }
}

#[test]
fn lattice_dispersion_matches_direct_force_evaluation() {
    // The static sum of tests/solver_physics.rs (block_under_uniaxial_strain):
    // M = 1.2677 E for m = 3 without partial volumes.
    assert!((lattice_modulus(1.0, 3.0) - 1.267_694_554).abs() < 1e-8);
    let model = common::model(common::block_with([9, 9, 9], E_GPA, RHO_KG_PER_M3));
    let centre = model
        .nodes
        .position
        .iter()
        .position(|p| (p - Vec3::new(4.0, 4.0, 4.0)).norm() < 1e-9)
        .unwrap();
    for kdx in [0.3, 1.0, 2.0] {
        let a = 1e-7;
        let pos: Vec<Vec3> = model
            .nodes
            .position
            .iter()
            .map(|p| p + Vec3::new(a * (kdx * (p.x - 4.0)).cos(), 0.0, 0.0))
            .collect();
        let f = forces(&model, &pos);
        let om = lattice_omega(kdx, E_GPA, RHO, 1.0, 3.0);
        let want = -RHO * om * om * a;
        let fc = f[centre];
        // Linearisation error O(a): 1e-5 relative is far above it.
        assert!(
            (fc.x - want).abs() <= 1e-5 * want.abs(),
            "kΔx = {kdx}: {} vs {want}",
            fc.x
        );
        assert!(fc.y.abs() + fc.z.abs() <= 1e-9 * want.abs());
    }
}

#[test]
fn wave_1d_long_wave_speed_within_half_percent() {
    for m in [3.0, 5.0] {
        let k = Knobs {
            horizon_factor: m,
            ..Knobs::default()
        };
        let r = perinet::verify::analytic::measure_wave_1d(&k).unwrap();
        eprintln!(
            "1-D long wave, m = {m}: error {:.3e} ({} steps)",
            r.error, r.steps
        );
        assert!(r.steps > 100);
        assert!(r.error < 0.005, "m = {m}: {}", r.error);
    }
}

#[test]
fn wave_1d_group_velocity_within_one_percent_and_verlet_matters() {
    for m in [3.0, 5.0] {
        let k = Knobs {
            horizon_factor: m,
            ..Knobs::default()
        };
        // (At m = 5, kΔx = 1 the group velocity is small, Σ_p sin p ≈ 0.18,
        // and the packet would need too many steps: only m = 3 runs it.)
        let kdxs: &[f64] = if m == 3.0 {
            &[0.3, 0.6, 1.0]
        } else {
            &[0.3, 0.6]
        };
        for &kdx in kdxs {
            let d = perinet::verify::analytic::measure_wave_1d_dispersion(&k, kdx).unwrap();
            let space_err = (d.measured - d.group_space).abs() / d.group_space;
            eprintln!(
                "m = {m}, kΔx = {kdx}: measured {:.3}, Verlet dω/dk {:.3} (error {:.2e}), space-only {:.3} (error {:.2e}), spectral {:.3}",
                d.measured, d.group_verlet, d.error, d.group_space, space_err, d.spectral
            );
            assert!(d.error < 0.01, "m = {m}, kΔx = {kdx}: {}", d.error);
            // The time discretisation is resolved: the space-only relation
            // is off by more than 1 %, the spectral prediction much closer.
            assert!(space_err > 0.01);
            assert!((d.measured - d.spectral).abs() / d.spectral < 1e-3);
        }
    }
}

#[test]
fn wave_3d_matches_the_lattice_and_converges() {
    let k = Knobs::default();
    let w1 = wave::wave_3d(&k).unwrap();
    let w2 = wave::wave_3d(&Knobs {
        spacing_nm: 0.5,
        ..k
    })
    .unwrap();
    for w in [&w1, &w2] {
        assert!((w.measured - w.spectral).abs() / w.spectral < 1e-3, "{w:?}");
    }
    let e1 = (w1.measured - w1.lattice).abs() / w1.lattice;
    let e2 = (w2.measured - w2.lattice).abs() / w2.lattice;
    eprintln!(
        "3-D: vs lattice {e1:.3e} → {e2:.3e}; vs continuum {:.3e} → {:.3e}",
        w1.run.cost.error, w2.run.cost.error
    );
    assert!(e2 < 0.005 && e1 / e2 > 3.0);
    // Against the continuum the error tends to the lattice bias of m = 3.
    let bias = w1.lattice / w1.continuum - 1.0;
    assert!((w2.run.cost.error - bias).abs() < (w1.run.cost.error - bias).abs());
    // m-convergence at δ = 3 nm, m = 2: the measured speed follows the
    // lattice sum of that m.
    let w = wave::wave_3d(&Knobs {
        horizon_factor: 2.0,
        spacing_nm: 1.5,
        ..k
    })
    .unwrap();
    assert!((w.measured - w.spectral).abs() / w.spectral < 1e-3, "{w:?}");
}

#[test]
fn fiber_breaks_everywhere_within_one_step_of_t_star() {
    let f = fracture::fiber_stretch(&Knobs::default(), Grips::Ideal).unwrap();
    eprintln!(
        "{:?}",
        (
            f.t_star,
            f.dt,
            f.t_first,
            f.t_last,
            f.first_count,
            f.stress_before,
            f.stress_expected
        )
    );
    assert!(f.t_first > f.t_star && f.t_first <= f.t_star + f.dt);
    let last = f.t_last.expect("every bond broke");
    assert!(last > f.t_star && last <= f.t_star + f.dt);
    assert_eq!(f.first_count, f.bonds);
    assert!((f.stress_before - f.stress_expected).abs() < 1e-6 * f.stress_expected);
    assert!(
        (f.stress_before - E_GPA * fracture::S0).abs() <= E_GPA * fracture::S0 * f.dt / f.t_star
    );
    // With rigid grips the first bonds break at the grip edges, early.
    let r = fracture::fiber_stretch(&Knobs::default(), Grips::Rigid).unwrap();
    eprintln!(
        "rigid grips: first break at t* {:+.2} dt, {} bonds, x ∈ {:?}",
        (r.t_first - r.t_star) / r.dt,
        r.first_count,
        r.first_x
    );
    assert!(r.t_first < r.t_star);
    assert!(r.first_x.0 < 6.0 && r.first_x.1 > 94.0 && r.first_count < 10);
}

#[test]
fn weak_crossovers_break_first_at_their_own_t_star() {
    let k = Knobs::default();
    let c = fracture::crossing_stretch(&k, 0.5, 1e-4).unwrap();
    let weak: Vec<_> = c
        .crossover
        .iter()
        .filter(|x| x.1 < c.t_star_fiber)
        .collect();
    assert_eq!(weak.len(), 8, "{:?}", c.crossover);
    for x in &weak {
        assert!(x.2 > x.1 && x.2 <= x.1 + c.dt, "{x:?} dt {}", c.dt);
        assert!(x.2 < c.t_first_fiber);
    }
    assert!(c.t_first_fiber > c.t_star_fiber && c.t_first_fiber <= c.t_star_fiber + c.dt);
    // Stiffer crossovers pull the crossing together and break late.
    let s = fracture::crossing_stretch(&k, 0.5, 1e-2).unwrap();
    let late = s
        .crossover
        .iter()
        .filter(|x| x.1 < s.t_star_fiber)
        .map(|x| (x.2 - x.1) / s.dt)
        .fold(0.0, f64::max);
    eprintln!("stiffness factor 1e-2: crossovers up to {late:.2} steps late");
    assert!(late > 1.0);
}

#[test]
fn bar_axial_bonds_break_at_t_star_away_from_the_grips() {
    let b = fracture::bar_stretch(&Knobs::default()).unwrap();
    eprintln!("{b:?}");
    assert!(b.axial_clear > 100);
    assert_eq!(b.t_axial.1, b.axial_clear);
    assert!(b.t_axial.0 > b.t_star && b.t_axial.0 <= b.t_star + b.dt);
    assert_eq!(
        b.before_axial.1, 0,
        "nothing in the clear region broke before"
    );
}

#[test]
fn energy_drift_is_second_order_in_dt() {
    for (which, q) in [
        (energy::EnergyScene::ElasticFiber, 0.4),
        (energy::EnergyScene::ContactVdw, 0.1),
    ] {
        let (runs, slope) = energy::energy_drift_order(which, q, 3).unwrap();
        eprintln!(
            "{which:?}: drifts {:?}, slope {slope:.3}",
            runs.iter().map(|r| (r.dt, r.drift)).collect::<Vec<_>>()
        );
        assert!((slope - 2.0).abs() < 0.25, "{which:?}: slope {slope}");
        if which == energy::EnergyScene::PulledFiber {
            // The grip does work (≈ 1.35 aJ), which H = total − work balances.
            assert!(
                runs.iter().all(|r| r.work > 1.0),
                "external work {:?}",
                runs[0].work
            );
        }
        if which == energy::EnergyScene::ContactVdw {
            assert!(
                runs.iter()
                    .all(|r| r.max_contact > 0.01 && r.max_vdw > 0.01),
                "both terms act"
            );
        }
    }
}

#[test]
fn every_report_case_passes() {
    let t = std::time::Instant::now();
    let cases = perinet::verify::analytic::cases().unwrap();
    eprintln!("cases() took {:?}", t.elapsed());
    assert!(cases.len() >= 12);
    for c in &cases {
        eprintln!(
            "{}: {:.3e} (tol {:.3e}) {}",
            c.name, c.value, c.tolerance, c.passed
        );
        assert_eq!(c.kind, "analytic");
        assert!(c.value.is_finite() && c.tolerance.is_finite());
        assert!(c.passed, "{}: {}", c.name, c.metric);
    }
}
