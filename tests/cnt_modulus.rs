//! The CNT has the modulus the paper gives (Bobaru & Silling: "for the
//! CNTs a Young's modulus of 40.5 GPa"): a lone tube, pulled, carries
//! F = E·(π D t)·ε.
//!
//! The tube is the composite's (scenes/composite.toml, Test 3): diameter
//! D = 6 nm, 19 nodes per ring, rings 1 nm apart, wall t = 0.34 nm (the
//! node volumes π D t Δ/n, src/model/network/cnt.rs), m = 3 (δ = 3 nm), E = 40.5
//! GPa; 20 nm (Test 3's length) and 60 nm long. Its micromodulus is
//! [`micromodulus_tube`]'s: calibrated under uniaxial axial stress with the
//! radius free to contract.
//!
//! How each figure is measured (ε = 1e-5, small enough that the PMB
//! stretch is linear to 1e-5):
//!
//! - **Interior (Cauchy–Born).** Every node is given the homogeneous field
//!   of a tube that stays a circular cylinder: z → (1+ε_z) z, R → (1+ε_θ)
//!   R, and a twist γ (a node at height z turns by γz/R). Every interior
//!   node is equivalent (rotation by 2π/19, translation by a ring), so this
//!   field is the interior's exact equilibrium when the free strain is
//!   chosen to cancel its load: for an axial pull ε_θ zeroes the radial
//!   force on a middle-ring node (found from two evaluations of the bond
//!   term, the force being linear in ε_θ). The axial force is the force
//!   across the mid-plane between two rings, −Σ_{z_i above} V_i f_i,z (the
//!   bond forces among the upper part cancel in pairs), so it involves only
//!   bonds far (≥ 7 nm) from either end: E = F/(π D t ε).
//! - **Gripped pull (the end effect).** The bottom ring held, the top ring
//!   moved by εL along the axis (both rings fully prescribed, as
//!   `kind = "fixed"` / `"velocity"` boundaries hold them, so their radius
//!   cannot contract), every other node in static equilibrium (conjugate
//!   gradients on the linearised bond forces built from the model's own
//!   bond table, then checked with the solver's bond term: free-node
//!   forces below 1e-6 of the pull). "End" is the pull's reaction over the
//!   nominal strain εL/L; "mid" the same force over the strain of the
//!   middle half (the mean axial displacement of ring L/4 to ring 3L/4).
//!
//! Figures (GPa; before = the calibration under uniaxial strain this
//! replaced, c = 2E/S40):
//!
//! | | before | after |
//! |---|---|---|
//! | interior, uniaxial stress (E) | 36.33 | 40.50 |
//! | interior, uniaxial strain (C_zz, radius held) | 40.50 | 45.14 |
//! | 20 nm tube, gripped, mid-section | 36.32 | 40.49 |
//! | 20 nm tube, gripped, end rings (nominal strain) | 32.86 | 36.63 |
//! | 60 nm tube, gripped, mid-section | 36.33 | 40.50 |
//! | 60 nm tube, gripped, end rings (nominal strain) | 35.10 | 39.12 |
//! | hoop, uniaxial hoop stress (E_θ) | 34.56 | 38.53 |
//! | shear, torsion (G) | 11.73 | 13.07 |
//!
//! The end figures (before) are the dynamic ones (33.1 and 35.1
//! GPa), statically. The end effect: the end rings lack partners, so the
//! last ring spacing at each end stretches about 2.1–2.2 ε (the interior
//! 0.90–0.97 ε): each end adds the compliance of about 1 nm (one ring
//! spacing) of tube, and the end-ring figure is E·L/(L + 2.1 nm) — 9.6 %
//! low at 20 nm, 3.4 % at 60 nm. Poisson's ratio of the axial pull
//! ν_zθ = S22/S04 = 0.329 (a bond-based sheet's 1/3); of a hoop stretch
//! ν_θz = S22/S40 = 0.313. The hoop modulus is 0.951 E and the torsional
//! shear modulus 0.323 E, below an isotropic sheet's E/(2(1 + ν)) =
//! 0.375 E = 15.2 GPa at ν = 1/3: on this lattice the in-plane shear
//! modulus ½cS22 is 14.12 GPa, and a twist γ gives a bond the stretch
//! s = R sin φ·γ Δz/|ξ|² (φ its angle around the tube, Δz its axial
//! length), less than a flat sheet's Rφ·γ Δz/|ξ|². The hoop and shear
//! figures are measured with
//! the solver's bond term (the radial force density f_r of a middle-ring
//! node gives the hoop stress σ_θ = −R f_r; the torque across the mid-plane
//! T gives τ = T/(2π R² t)) and agree with the lattice sums of a middle-ring
//! node's family: E_θ = ½c(S04 − S22²/S40), G = ½c Σ (ξ·t̂)²(ξ·a)²/|ξ|³ V
//! (t̂ the node's hoop direction).
//!
//! `cargo test --release --test cnt_modulus -- --nocapture` prints them.

use perinet::base::geometry::Vec3;
use perinet::input::scene::{CntSpec, Scene};
use perinet::model::calibrate::{micromodulus_tube, tube_sums};
use perinet::model::Model;
use std::f64::consts::PI;

mod common;
use common::bond_forces;

/// The paper's CNT modulus, GPa.
const E_GPA: f64 = 40.5;
/// Tube diameter, nm.
const D_NM: f64 = 6.0;
/// Tube radius, nm.
const R_NM: f64 = D_NM / 2.0;
/// Wall thickness, nm.
const T_NM: f64 = 0.34;
/// Nodes per ring.
const RING: usize = 19;
/// Ring spacing, nm.
const DZ_NM: f64 = 1.0;
/// Strain of every measurement.
const EPS: f64 = 1e-5;

/// The wall's cross-section π D t, nm².
fn wall_area_nm2() -> f64 {
    PI * D_NM * T_NM
}

/// The composite's tube alone, `length_nm` long, axis z through the origin.
fn tube(length_nm: f64) -> Model {
    let tube = CntSpec {
        wall_thickness_nm: T_NM,
        ..CntSpec::new("tube", "cnt", [0.0; 3], length_nm, D_NM, DZ_NM, RING)
    };
    let m = common::model(
        Scene::builder("lone_tube")
            .material(common::unbreakable("cnt", E_GPA, 1300.0))
            .cnt(tube),
    );
    assert_eq!(m.len() % RING, 0);
    m
}

/// Rings of the tube.
fn rings(m: &Model) -> usize {
    m.len() / RING
}

/// First node of the middle ring.
fn mid_node(m: &Model) -> usize {
    (rings(m) / 2) * RING
}

/// Height of the plane between the middle ring and the next, nm.
fn mid_plane_nm(m: &Model) -> f64 {
    (rings(m) / 2) as f64 * DZ_NM + 0.5 * DZ_NM
}

/// The homogeneous field of a tube that stays a circular cylinder: axial
/// strain `ez`, hoop strain `eth` (radius R → (1+eth)R), twist `gamma` (a
/// node at height z turns by γz/R about the axis).
fn homogeneous(model: &Model, ez: f64, eth: f64, gamma: f64) -> Vec<Vec3> {
    model
        .nodes
        .position
        .iter()
        .map(|x| {
            let (s, c) = (gamma * x.z / R_NM).sin_cos();
            Vec3::new(
                (1.0 + eth) * (c * x.x - s * x.y),
                (1.0 + eth) * (s * x.x + c * x.y),
                (1.0 + ez) * x.z,
            )
        })
        .collect()
}

/// (tension nN, torque nN·nm) across the plane z = `zc`: minus the bond
/// force (and its moment about the axis) on the nodes above it (bonds among
/// them cancel in pairs).
fn section(model: &Model, f: &[Vec3], zc: f64) -> (f64, f64) {
    let (mut tension, mut torque) = (0.0, 0.0);
    for (i, x) in model.nodes.position.iter().enumerate() {
        if x.z > zc {
            let fi = f[i] * model.nodes.volume[i];
            tension -= fi.z;
            torque -= x.x * fi.y - x.y * fi.x;
        }
    }
    (tension, torque)
}

/// Radial component of `v` at reference position `x`.
fn radial(x: &Vec3, v: &Vec3) -> f64 {
    (x.x * v.x + x.y * v.y) / x.x.hypot(x.y)
}

/// The root of a function linear in its argument, from two evaluations.
fn linear_root(g: impl Fn(f64) -> f64, probe: f64) -> f64 {
    let (a, b) = (g(0.0), g(probe));
    -a * probe / (b - a)
}

/// Interior moduli measured with the solver's bond term on homogeneous
/// fields, GPa: (E under axial stress, ν_zθ, C_zz with the radius held,
/// E_θ under hoop stress, G in torsion).
fn interior_moduli(m: &Model) -> (f64, f64, f64, f64, f64) {
    let x = &m.nodes.position;
    let (i, zc, area) = (mid_node(m), mid_plane_nm(m), wall_area_nm2());
    let eval = |ez: f64, eth: f64, g: f64| bond_forces(m, &homogeneous(m, ez, eth, g));
    // Axial pull, radius free: ε_θ zeroes the middle ring's radial force.
    let radial_force = |eth: f64| radial(&x[i], &eval(EPS, eth, 0.0)[i]);
    let eth = linear_root(radial_force, -0.3 * EPS);
    assert!(
        radial_force(eth).abs() < 1e-6 * radial_force(0.0).abs(),
        "the radius relaxes"
    );
    let e_axial = section(m, &eval(EPS, eth, 0.0), zc).0 / area / EPS;
    let c_zz = section(m, &eval(EPS, 0.0, 0.0), zc).0 / area / EPS;
    // Hoop stretch, length free: ε_z zeroes the mid-plane tension; the hoop
    // stress is σ_θ = −R f_r (a ring of n nodes of volume V = 2πRtΔ/n held
    // by a pressure p: p·2πRΔ = −n V f_r and σ_θ t = pR).
    let tension = |ez: f64| section(m, &eval(ez, EPS, 0.0), zc).0;
    let ez = linear_root(tension, -0.3 * EPS);
    assert!(
        tension(ez).abs() < 1e-6 * tension(0.0).abs(),
        "the length relaxes"
    );
    let e_hoop = -R_NM * radial(&x[i], &eval(ez, EPS, 0.0)[i]) / EPS;
    // Twist: torque T = τ·2πRt·R across the mid-plane.
    let torque = section(m, &eval(0.0, 0.0, EPS), zc).1;
    let g = torque / (2.0 * PI * R_NM * R_NM * T_NM) / EPS;
    (e_axial, -eth / EPS, c_zz, e_hoop, g)
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// A lone tube's interior recovers E = 40.5 GPa from the force across its
/// mid-section over π D t ε (the issue asks 1 %; the homogeneous field is
/// the exact interior equilibrium, so it agrees to O(ε)), for Test 3's
/// 20 nm tube and a 60 nm one; ν, C_zz, E_θ and G are the lattice sums'.
#[test]
fn lone_tube_interior_has_the_papers_modulus_and_the_lattice_sums_hoop_and_shear() {
    for len in [20.0, 60.0] {
        let m = tube(len);
        let (e, nu, c_zz, e_hoop, g) = interior_moduli(&m);
        eprintln!(
            "{len} nm tube, interior: E = {e:.4} GPa (ν = {nu:.4}), C_zz = {c_zz:.4}, E_θ = {e_hoop:.4}, G = {g:.4} GPa"
        );
        assert!(rel(e, E_GPA) < 1e-3, "E = {e} GPa, want {E_GPA}");
        // The lattice sums of the middle-ring node's family (its own bonds).
        let x = &m.nodes.position;
        let i = mid_node(&m);
        let fam = &m.bonds[0];
        let partners: Vec<(Vec3, f64)> = fam
            .row_range(i)
            .map(|b| {
                let j = fam.partner(b) as usize;
                (x[j] - x[i], m.nodes.volume[j])
            })
            .collect();
        let c = m.body_micromodulus[0];
        assert_eq!(c, micromodulus_tube(E_GPA, &partners, &Vec3::z()));
        let [s40, s22, s04] = tube_sums(&partners, &Vec3::z());
        let a = Vec3::z();
        let hoop = a.cross(&Vec3::new(x[i].x, x[i].y, 0.0)).normalize();
        let s_twist: f64 = partners
            .iter()
            .map(|(xi, v)| (xi.dot(&hoop) * xi.dot(&a)).powi(2) / xi.norm().powi(3) * v)
            .sum();
        let want = [
            (nu, s22 / s04, "ν_zθ"),
            (c_zz, 0.5 * c * s40, "C_zz"),
            (e_hoop, 0.5 * c * (s04 - s22 * s22 / s40), "E_θ"),
            (g, 0.5 * c * s_twist, "G"),
        ];
        for (got, sum, what) in want {
            assert!(
                rel(got, sum) < 1e-4,
                "{what}: measured {got}, lattice sum {sum}"
            );
        }
        // The figures of the module doc.
        for (got, doc, what) in [
            (nu, 0.3288, "ν_zθ"),
            (c_zz, 45.14, "C_zz"),
            (e_hoop, 38.53, "E_θ"),
            (g, 13.07, "G"),
        ] {
            assert!(rel(got, doc) < 5e-4, "{what} = {got}, documented {doc}");
        }
    }
}

/// Linearised nodal bond forces, nN: K·u = −Σ_j V_i c V_j (n·(u_j − u_i))/L n
/// over node i's entries (n = ξ/|ξ|; the first-order PMB stretch
/// s = n·(u_j − u_i)/L, src/physics/forces/bond.rs), from the model's own table.
fn k_apply(model: &Model, u: &[Vec3], out: &mut [Vec3]) {
    let x = &model.nodes.position;
    for (i, o) in out.iter_mut().enumerate() {
        let mut s = Vec3::zeros();
        for fam in &model.bonds {
            for b in fam.row_range(i) {
                let j = fam.partner(b) as usize;
                let p = fam.params(b);
                let n = (x[j] - x[i]) / p.r0;
                s += n * (p.coef * p.inv_len * n.dot(&(u[j] - u[i])));
            }
        }
        *o = -s * model.nodes.volume[i];
    }
}

/// The static pull: the bottom ring held, the top ring moved by `u_top_nm`
/// along z (both fully prescribed), the rest in equilibrium; Jacobi-
/// preconditioned conjugate gradients on K restricted to the free nodes
/// (symmetric: V_i c V_j is). Returns the displacements, nm.
fn static_pull(model: &Model, u_top_nm: f64) -> Vec<Vec3> {
    let n = model.len();
    let top = (rings(model) - 1) * RING;
    let free = |i: usize| (RING..top).contains(&i);
    let mut u = vec![Vec3::zeros(); n];
    for ui in &mut u[top..] {
        ui.z = u_top_nm;
    }
    let mask = |v: &mut [Vec3]| {
        for (i, vi) in v.iter_mut().enumerate() {
            if !free(i) {
                *vi = Vec3::zeros();
            }
        }
    };
    let mut r = vec![Vec3::zeros(); n];
    k_apply(model, &u, &mut r);
    r.iter_mut().for_each(|ri| *ri = -*ri);
    mask(&mut r);
    let x = &model.nodes.position;
    let diag: Vec<Vec3> = (0..n)
        .map(|i| {
            let fam = &model.bonds[0];
            fam.row_range(i).fold(Vec3::zeros(), |d, b| {
                let p = fam.params(b);
                let nn = (x[fam.partner(b) as usize] - x[i]) / p.r0;
                d + nn.component_mul(&nn) * (p.coef * p.inv_len * model.nodes.volume[i])
            })
        })
        .collect();
    let dot = |a: &[Vec3], b: &[Vec3]| a.iter().zip(b).map(|(p, q)| p.dot(q)).sum::<f64>();
    let prec = |r: &[Vec3]| -> Vec<Vec3> {
        r.iter()
            .zip(&diag)
            .map(|(a, d)| a.component_div(d))
            .collect()
    };
    let mut z = prec(&r);
    let mut p = z.clone();
    let mut rz = dot(&r, &z);
    let r0 = dot(&r, &r).sqrt();
    let mut kp = vec![Vec3::zeros(); n];
    let mut it = 0;
    while dot(&r, &r).sqrt() > 1e-13 * r0 {
        it += 1;
        assert!(it < 20_000, "conjugate gradients did not converge");
        k_apply(model, &p, &mut kp);
        mask(&mut kp);
        let alpha = rz / dot(&p, &kp);
        for i in 0..n {
            u[i] += p[i] * alpha;
            r[i] -= kp[i] * alpha;
        }
        z = prec(&r);
        let rz_next = dot(&r, &z);
        for i in 0..n {
            p[i] = z[i] + p[i] * (rz_next / rz);
        }
        rz = rz_next;
    }
    u
}

/// A lone tube gripped at its end rings and pulled statically: the force
/// over the middle half's strain recovers E within 1 % (0.04 % at 20 nm,
/// 0.001 % at 60 nm); the force over the nominal end-to-end strain is the
/// end effect (36.63 and 39.12 GPa). Equilibrium is checked with the
/// solver's bond term.
#[test]
fn gripped_lone_tube_recovers_the_modulus_away_from_its_ends() {
    for (len, e_end_doc) in [(20.0, 36.63), (60.0, 39.12)] {
        let m = tube(len);
        let nr = rings(&m);
        let length = (nr - 1) as f64 * DZ_NM;
        let u = static_pull(&m, EPS * length);
        let x = &m.nodes.position;
        let pos: Vec<Vec3> = x.iter().zip(&u).map(|(a, b)| a + b).collect();
        let f = bond_forces(&m, &pos);
        let vol = &m.nodes.volume;
        // The grip's reaction: minus the bond force on the top ring.
        let pull: f64 = (m.len() - RING..m.len()).map(|i| -f[i].z * vol[i]).sum();
        let worst = (RING..m.len() - RING)
            .map(|i| (f[i] * vol[i]).norm())
            .fold(0.0, f64::max);
        assert!(
            worst < 1e-6 * pull,
            "free node out of equilibrium: {worst:e} nN"
        );
        let (mid_tension, _) = section(&m, &f, mid_plane_nm(&m));
        assert!(rel(mid_tension, pull) < 1e-4, "{mid_tension} vs {pull}");
        let ring_uz =
            |k: usize| (k * RING..(k + 1) * RING).map(|i| u[i].z).sum::<f64>() / RING as f64;
        let (k1, k2) = (nr / 4, nr - 1 - nr / 4);
        let eps_mid = (ring_uz(k2) - ring_uz(k1)) / ((k2 - k1) as f64 * DZ_NM);
        let area = wall_area_nm2();
        let e_mid = pull / area / eps_mid;
        let e_end = pull / area / EPS;
        let last = (ring_uz(1) - ring_uz(0)) / DZ_NM / EPS;
        eprintln!(
            "{len} nm tube gripped: E from the end rings {e_end:.4} GPa, from rings {k1}–{k2} {e_mid:.4} GPa; end spacing strain {last:.3} ε, middle {:.3} ε",
            eps_mid / EPS
        );
        assert!(rel(e_mid, E_GPA) < 1e-2, "E_mid = {e_mid} GPa");
        assert!(
            rel(e_end, e_end_doc) < 5e-4,
            "E_end = {e_end}, documented {e_end_doc}"
        );
    }
}
