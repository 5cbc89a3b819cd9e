//! Property tests of the drawn fiber directions (`direction =
//! "isotropic_in_plane"` / `"isotropic"`, `src/model/network/fiber.rs`
//! `MeanDirection`), and that a family with a vector keeps its bits.
//!
//! The directions are read off generated networks: with σ = 0 and two
//! nodes per fiber each fiber's one segment is its mean direction d
//! (up to the rounding of q = p + δ d and q − p, ≲ 1e-13 here).
//!
//! Bounds, for N fibers (N = 4,000 in every case):
//! - a mean of a statistic with known variance v under uniformity must be
//!   within 6 √(v/N) of its expected value (6 standard errors: a false
//!   alarm has probability ≈ 2e-9 per check, by the central limit theorem);
//! - a Kolmogorov–Smirnov distance D_N of a sample from its uniform CDF
//!   must be at most ε = √(ln(2/α)/(2N)) with α = 1e-9 (ε ≈ 0.0517): by
//!   the Dvoretzky–Kiefer–Wolfowitz inequality with Massart's constant,
//!   P(D_N > ε) ≤ 2 exp(−2Nε²) = α for every N, no asymptotics.
//!
//! The negative controls run the same statistics, same bounds, on a
//! fixed-direction family, on the in-plane family tested for the sphere,
//! and on a mildly anisotropic sample (density ∝ 1 + 0.3 cos 2θ): each is
//! rejected.

use perinet::base::geometry::Vec3;
use perinet::input::scene::{FamilySpec, MaterialSpec, RegionSpec, Scene};
use perinet::model::network::{self, fiber_rng, BodyKind, MeanDirection, Network};
use proptest::prelude::*;
use rand::RngExt;
use std::f64::consts::TAU;
use std::path::Path;
use std::process::Command;

/// Fibers per sample.
const N: usize = 4000;
/// Standard errors a mean may be off.
const SE: f64 = 6.0;
/// The DKW false-alarm probability of one KS check.
const ALPHA: f64 = 1e-9;
/// A drawn direction's distance from its plane, rounding only.
const PLANE_TOL: f64 = 1e-12;

fn v3(a: [f64; 3]) -> Vec3 {
    Vec3::new(a[0], a[1], a[2])
}

/// A scene of one family of `N` straight two-node fibers (σ = 0) seeded in
/// a 1 nm cube at the centre of a 10 nm box: no fiber is blocked.
fn scene(seed: u64, family: impl FnOnce(FamilySpec) -> FamilySpec) -> Scene {
    let base = FamilySpec {
        count: N,
        ..FamilySpec::straight("f")
            .material("m")
            .nodes_per_fiber(2)
            .spacing_nm(1.0)
            .diameter_nm(0.01)
            .direction([1.0, 0.0, 0.0])
            .seed_region(RegionSpec::box_nm([-0.5; 3], [0.5; 3]))
    };
    Scene::builder("iso")
        .seed(seed)
        .domain(RegionSpec::box_nm([-5.0; 3], [5.0; 3]))
        .material(MaterialSpec::new("m", 1.0, 1000.0))
        .family(family(base))
        .build()
        .unwrap_or_else(|e| panic!("scene rejected: {e}"))
}

fn gen(scene: &Scene) -> Network {
    network::generate(scene).unwrap_or_else(|e| panic!("generation failed: {e}"))
}

/// Each fiber's first segment, normalised (its d when σ = 0).
fn directions(net: &Network) -> Vec<Vec3> {
    net.bodies
        .iter()
        .filter(|b| b.kind == BodyKind::Fiber && b.len >= 2)
        .map(|b| {
            let p = &net.nodes.position[b.range()];
            (p[1] - p[0]).normalize()
        })
        .collect()
}

/// An orthonormal basis (a, b) of the plane normal to `n`, built here
/// independently of `MeanDirection::in_plane`.
fn plane_basis(n: Vec3) -> (Vec3, Vec3) {
    let n = n.normalize();
    let t = if n.x.abs() < 0.9 {
        Vec3::x()
    } else {
        Vec3::y()
    };
    let a = n.cross(&t).normalize();
    (a, n.cross(&a))
}

/// Whether the mean of `x` is within `SE` standard errors √(v/n) of `mu`.
fn mean_ok(x: &[f64], mu: f64, v: f64) -> Result<(), String> {
    let n = x.len() as f64;
    let m = x.iter().sum::<f64>() / n;
    let bound = SE * (v / n).sqrt();
    if (m - mu).abs() <= bound {
        Ok(())
    } else {
        Err(format!(
            "mean {m:.5} vs {mu:.5} (bound ±{bound:.5}, n = {n})"
        ))
    }
}

/// The DKW bound ε on the KS distance of `n` points.
fn dkw(n: usize) -> f64 {
    ((2.0 / ALPHA).ln() / (2.0 * n as f64)).sqrt()
}

/// Whether the KS distance of `u` (values in [0, 1]) from the uniform CDF
/// is within the DKW bound.
fn ks_uniform_ok(u: &[f64]) -> Result<(), String> {
    let mut s = u.to_vec();
    s.sort_by(f64::total_cmp);
    let n = s.len() as f64;
    let d = s
        .iter()
        .enumerate()
        .map(|(i, &x)| (x - i as f64 / n).max((i + 1) as f64 / n - x))
        .fold(0.0, f64::max);
    let eps = dkw(s.len());
    if d <= eps {
        Ok(())
    } else {
        Err(format!("KS distance {d:.5} > {eps:.5} (n = {n})"))
    }
}

/// The in-plane uniformity checks on angles θ: mean cos θ, sin θ, cos 2θ,
/// sin 2θ near 0 (each of variance 1/2) and θ/2π uniform by KS.
fn angles_uniform(theta: &[f64]) -> Result<(), String> {
    for k in [1.0, 2.0] {
        let c: Vec<f64> = theta.iter().map(|t| (k * t).cos()).collect();
        let s: Vec<f64> = theta.iter().map(|t| (k * t).sin()).collect();
        mean_ok(&c, 0.0, 0.5).map_err(|e| format!("cos {k}θ: {e}"))?;
        mean_ok(&s, 0.0, 0.5).map_err(|e| format!("sin {k}θ: {e}"))?;
    }
    let u: Vec<f64> = theta.iter().map(|t| t.rem_euclid(TAU) / TAU).collect();
    ks_uniform_ok(&u).map_err(|e| format!("θ: {e}"))
}

/// The angles of `d` in the plane of the basis (a, b).
fn angles(d: &[Vec3], (a, b): (Vec3, Vec3)) -> Vec<f64> {
    d.iter().map(|v| v.dot(&b).atan2(v.dot(&a))).collect()
}

/// The sphere checks along the unit axis `u`: t = d·u has mean 0
/// (variance 1/3), t² mean 1/3 (variance 1/5 − 1/9 = 4/45), and is
/// uniform on [−1, 1] by KS (Archimedes).
fn sphere_uniform(d: &[Vec3], u: Vec3) -> Result<(), String> {
    let t: Vec<f64> = d.iter().map(|v| v.dot(&u)).collect();
    mean_ok(&t, 0.0, 1.0 / 3.0).map_err(|e| format!("d·u: {e}"))?;
    let t2: Vec<f64> = t.iter().map(|x| x * x).collect();
    mean_ok(&t2, 1.0 / 3.0, 4.0 / 45.0).map_err(|e| format!("(d·u)²: {e}"))?;
    let w: Vec<f64> = t.iter().map(|x| (x + 1.0) / 2.0).collect();
    ks_uniform_ok(&w).map_err(|e| format!("d·u: {e}"))
}

fn arb_unit() -> impl Strategy<Value = [f64; 3]> {
    prop::array::uniform3(-1.0f64..1.0).prop_filter("not tiny", |v| v3(*v).norm() > 0.1)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    /// `isotropic_in_plane`: every fiber's d is a unit vector in the plane
    /// normal to `plane_normal` (within rounding), and its angle in the
    /// plane is uniform.
    #[test]
    fn in_plane_directions_lie_in_the_plane_uniformly(normal in arb_unit(), seed in any::<u64>()) {
        let net = gen(&scene(seed, |f| f.isotropic_in_plane(normal)));
        let d = directions(&net);
        prop_assert_eq!(d.len(), N);
        let n = v3(normal).normalize();
        for (k, v) in d.iter().enumerate() {
            prop_assert!(v.dot(&n).abs() <= PLANE_TOL, "fiber {} d = {:?} off the plane by {:e}", k, v, v.dot(&n));
        }
        let r = angles_uniform(&angles(&d, plane_basis(n)));
        prop_assert!(r.is_ok(), "normal {:?}: {}", normal, r.unwrap_err());
    }

    /// `isotropic`: d·u is uniform on [−1, 1] along the coordinate axes and
    /// a random axis u (uniform on the sphere: every projection is).
    #[test]
    fn isotropic_directions_are_uniform_on_the_sphere(u in arb_unit(), seed in any::<u64>()) {
        let net = gen(&scene(seed, |f| f.isotropic()));
        let d = directions(&net);
        prop_assert_eq!(d.len(), N);
        for v in &d {
            prop_assert!((v.norm() - 1.0).abs() < 1e-12);
        }
        for axis in [Vec3::x(), Vec3::y(), Vec3::z(), v3(u).normalize()] {
            let r = sphere_uniform(&d, axis);
            prop_assert!(r.is_ok(), "axis {:?}: {}", axis, r.unwrap_err());
        }
    }

    /// The drawn d comes after the seed point on the fiber's stream: the
    /// seeds of an isotropic family are those of a fixed family.
    #[test]
    fn drawn_directions_leave_the_seeds_alone(seed in any::<u64>()) {
        let seeds = |net: &Network| -> Vec<Vec3> {
            net.bodies.iter().map(|b| net.nodes.position[b.start]).collect()
        };
        let fixed = seeds(&gen(&scene(seed, |f| f)));
        prop_assert_eq!(&fixed, &seeds(&gen(&scene(seed, |f| f.isotropic()))));
        prop_assert_eq!(&fixed, &seeds(&gen(&scene(seed, |f| f.isotropic_in_plane([0.0, 0.0, 1.0])))));
    }
}

/// Negative control: a fixed-direction family (σ = 0.3 around +x, in the
/// x–y plane) fails the in-plane angle statistics and the sphere ones.
#[test]
fn a_fixed_direction_family_is_rejected() {
    let net = gen(&scene(7, |f| FamilySpec { sigma: 0.3, ..f }));
    let d = directions(&net);
    let theta = angles(&d, (Vec3::x(), Vec3::y()));
    let e = angles_uniform(&theta).expect_err("a fixed direction is not uniform in angle");
    assert!(e.contains("cos 1θ"), "{e}");
    let e = sphere_uniform(&d, Vec3::x()).expect_err("nor uniform on the sphere");
    assert!(e.contains("d·u"), "{e}");
}

/// Negative control: in-plane isotropic directions are not uniform on the
/// sphere (along z: (d·z)² has mean 0, not 1/3).
#[test]
fn in_plane_directions_fail_the_sphere_check() {
    let net = gen(&scene(8, |f| f.isotropic_in_plane([0.0, 0.0, 1.0])));
    let d = directions(&net);
    let e = sphere_uniform(&d, Vec3::z()).expect_err("d·z = 0 is not uniform on [-1, 1]");
    assert!(e.contains("(d·u)²"), "{e}");
}

/// The bounds have power: angles with density (1 + 0.3 cos 2θ)/2π (drawn
/// by rejection; E[cos 2θ] = 0.15 against a bound of 6 √(1/2N) ≈ 0.067)
/// are rejected, uniform angles from `MeanDirection` itself are not.
#[test]
fn a_mild_anisotropy_is_rejected() {
    let mut rng = fiber_rng(9, 0, 0);
    let mut theta = Vec::with_capacity(N);
    while theta.len() < N {
        let t = TAU * rng.random::<f64>();
        if rng.random::<f64>() * 1.3 <= 1.0 + 0.3 * (2.0 * t).cos() {
            theta.push(t);
        }
    }
    let e = angles_uniform(&theta).expect_err("1 + 0.3 cos 2θ is anisotropic");
    assert!(e.contains("cos 2θ"), "{e}");
    let m = MeanDirection::in_plane(Vec3::z());
    let d: Vec<Vec3> = (0..N)
        .map(|_| m.draw(&mut rng).expect("a drawn direction"))
        .collect();
    angles_uniform(&angles(&d, (Vec3::x(), Vec3::y()))).expect("uniform angles pass");
}

/// FNV-1a, 64 bits.
fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// Fixed-direction scenes keep their bits: `perinet generate` writes the
/// `nodes.csv` that the code before drawn directions wrote (its length and
/// FNV-1a hash, from `perinet generate` of commit b827170). Test 1's
/// membrane (two `fixed` families) and the composite (chains in
/// `previous` mode with no direction, `random_direction` when blocked).
#[test]
fn fixed_direction_scenes_generate_the_same_nodes() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let cases = [
        ("test1_stretch", 700_171, 0x1561_28ae_0e07_b3f0_u64),
        ("composite", 2_378_425, 0x79a5_67d2_5b7d_46b3_u64),
    ];
    for (name, len, hash) in cases {
        let out = std::env::temp_dir().join(format!("perinet_iso_{name}_{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&out);
        let status = Command::new(env!("CARGO_BIN_EXE_perinet"))
            .arg("generate")
            .arg(root.join("scenes").join(format!("{name}.toml")))
            .arg("--out")
            .arg(&out)
            .output()
            .expect("perinet runs");
        assert!(status.status.success(), "{name}: {status:?}");
        let bytes = std::fs::read(out.join("nodes.csv")).expect("nodes.csv");
        let _ = std::fs::remove_dir_all(&out);
        assert_eq!(
            (bytes.len(), fnv1a(&bytes)),
            (len, hash),
            "{name}: nodes.csv changed"
        );
    }
}

/// The shipped in-plane isotropic membrane runs 200 steps with its energy
/// ledger closed (`summary.json`: completed, `energy_conserved`), and has
/// a few thousand nodes.
#[test]
fn the_isotropic_membrane_runs_with_its_ledger_closed() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let out = std::env::temp_dir().join(format!("perinet_iso_run_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let o = Command::new(env!("CARGO_BIN_EXE_perinet"))
        .arg("run")
        .arg(root.join("scenes/membrane_isotropic.toml"))
        .args(["--steps", "200", "--out"])
        .arg(&out)
        .output()
        .expect("perinet runs");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(out.join("summary.json")).expect("summary.json");
    let _ = std::fs::remove_dir_all(&out);
    let s: serde_json::Value = serde_json::from_str(&text).expect("JSON");
    assert_eq!(s["status"], "completed", "{text}");
    assert_eq!(s["energy_conserved"], true, "{text}");
    assert_eq!(s["steps"], 200, "{text}");
    let nodes = s["nodes"].as_u64().expect("nodes");
    assert!((2000..=4500).contains(&nodes), "{nodes} nodes");
}
