//! Property tests of fiber generation (the 5-step algorithm documented at
//! the top of `src/model/network/fiber.rs`, `network::generate` and the seed
//! distributions).
//!
//! Statistical checks use a tolerance of 5 standard errors (a false alarm
//! has probability ~6e-7 per check) computed from the sample itself; the
//! sample sizes are chosen so that the effects checked are far larger than
//! that. Where a quantity is exact but goes through floating point, a
//! rounding floor is added and stated.
//!
//! Regressions found by proptest are saved in
//! `tests/generation_props.proptest-regressions` (proptest's default
//! `SourceParallel("proptest-regressions")` finds no `lib.rs`/`main.rs` in
//! `tests/` or above it, so it falls back to `WithSource`, i.e. the test
//! file's path with that extension; checked by running a failing test).

use perinet::base::geometry::{BoxRegion, Cylinder, Difference, Region, Vec3};
use perinet::input::scene::{
    DirectionMode, FamilySpec, MaterialSpec, RegionSpec, Scene, SceneBuilder, SeedDistribution,
    WhenBlocked,
};
use perinet::model::network::{self, fiber_rng, grow_fiber, BodyKind, FiberParams, Network};
use proptest::prelude::*;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

// ---------------------------------------------------------------- helpers

const COMPOSITE: &str = include_str!("../scenes/composite.toml");
const MEMBRANE: &str = include_str!("../scenes/membrane.toml");

fn v3(a: [f64; 3]) -> Vec3 {
    Vec3::new(a[0], a[1], a[2])
}

fn parse(text: &str, sets: &[String]) -> Scene {
    Scene::from_toml_str(text, "test scene", sets)
        .unwrap_or_else(|e| panic!("scene rejected: {e}\n{text}"))
}

fn build(scene: SceneBuilder) -> Scene {
    scene
        .build()
        .unwrap_or_else(|e| panic!("scene rejected: {e}"))
}

fn gen(scene: &Scene) -> Network {
    network::generate(scene).unwrap_or_else(|e| panic!("generation failed: {e}"))
}

/// The parameters of one fiber family in a box-domain test scene.
#[derive(Clone, Debug)]
struct Fam {
    count: usize,
    nodes: usize,
    spacing: f64,
    diameter: f64,
    sigma: f64,
    beta: f64,
    max_attempts: usize,
    mode: DirectionMode,
    blocked: WhenBlocked,
    direction: Option<[f64; 3]>,
}

/// A scene with one family `f` in a box domain, seeded uniformly in
/// `seed_region` (other seed keys: change the family with `.with`).
fn box_scene(
    seed: u64,
    domain: ([f64; 3], [f64; 3]),
    f: &Fam,
    seed_region: RegionSpec,
) -> SceneBuilder {
    let family = FamilySpec {
        count: f.count,
        sigma: f.sigma,
        beta: f.beta,
        max_attempts: f.max_attempts,
        direction_mode: f.mode,
        when_blocked: f.blocked,
        direction: f.direction.map(Into::into),
        ..FamilySpec::straight("f")
            .material("m")
            .nodes_per_fiber(f.nodes)
            .spacing_nm(f.spacing)
            .diameter_nm(f.diameter)
            .direction([0.0; 3])
            .seed_region(seed_region)
    };
    Scene::builder("props")
        .seed(seed)
        .domain(RegionSpec::box_nm(domain.0, domain.1))
        .material(MaterialSpec::new("m", 1.0, 1000.0))
        .family(family)
}

/// A family of `count` one-node fibers: its seeds alone.
fn seeds_only(count: usize, direction: [f64; 3]) -> Fam {
    Fam {
        count,
        nodes: 1,
        spacing: 1.0,
        diameter: 0.01,
        sigma: 0.0,
        beta: 0.01,
        max_attempts: 10,
        mode: DirectionMode::Fixed,
        blocked: WhenBlocked::Stop,
        direction: Some(direction),
    }
}

/// Closed-box membership, written independently of `BoxRegion`.
fn in_box(p: &Vec3, min: [f64; 3], max: [f64; 3]) -> bool {
    (0..3).all(|i| p[i] >= min[i] && p[i] <= max[i])
}

/// Slack for the cylinder tests below, nm: the membership test here is
/// written independently of `Cylinder::contains` (x² + y² instead of
/// |d|² − t²), and the two can round differently for a point on the
/// surface itself. 1e-9 nm is far below any modelling length.
const SURFACE_SLACK: f64 = 1e-9;

/// Whether `p` is inside one of the composite scene's holes (radius 4 nm at
/// x = ±9 nm, z in [-1, 21]), shrunk by the slack.
fn in_composite_hole(p: &Vec3) -> bool {
    let z_in = p.z >= -1.0 && p.z <= 21.0;
    let h = |cx: f64| (p.x - cx).powi(2) + p.y * p.y < 16.0 - SURFACE_SLACK;
    z_in && (h(-9.0) || h(9.0))
}

/// Whether `p` is in the composite's outer cylinder (radius 24, z in [0, 20]),
/// grown by the slack.
fn in_composite_outer(p: &Vec3) -> bool {
    p.x * p.x + p.y * p.y <= 576.0 + SURFACE_SLACK && p.z >= 0.0 && p.z <= 20.0
}

/// The composite domain as geometry objects, for `grow_fiber` directly.
fn composite_domain() -> Difference {
    let outer = Cylinder::new(Vec3::zeros(), Vec3::z(), 24.0, 20.0);
    let h1 = Cylinder::new(Vec3::new(-9.0, 0.0, -1.0), Vec3::z(), 4.0, 22.0);
    let h2 = Cylinder::new(Vec3::new(9.0, 0.0, -1.0), Vec3::z(), 4.0, 22.0);
    Difference::new(Box::new(outer), vec![Box::new(h1), Box::new(h2)])
}

/// Relative tolerance of a segment length: the brief's 1e-12. The strategies
/// keep |coordinates| ≤ ~160 nm and spacing ≥ 0.5 nm, so the rounding of
/// q = p + δ·dir and of q − p is ≲ 3 ulp(160)/0.5 ≈ 2e-13 relative.
const SEG_REL_TOL: f64 = 1e-12;

fn check_segments(points: &[Vec3], spacing: f64, what: &str) {
    for (k, w) in points.windows(2).enumerate() {
        let l = (w[1] - w[0]).norm();
        assert!(
            ((l - spacing) / spacing).abs() <= SEG_REL_TOL,
            "{what}: segment {k} has length {l:e}, spacing {spacing:e} (rel. error {:e})",
            (l - spacing) / spacing
        );
    }
}

fn fiber_points(net: &Network) -> impl Iterator<Item = (usize, &[Vec3])> {
    net.bodies
        .iter()
        .enumerate()
        .filter(|(_, b)| b.kind == BodyKind::Fiber)
        .map(move |(i, b)| (i, &net.nodes.position[b.range()]))
}

/// Sample mean and sample standard deviation.
fn mean_sd(x: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let m = x.iter().sum::<f64>() / n;
    let v = x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (n - 1.0);
    (m, v.sqrt())
}

/// Cosines as `Stats` defines them: fixed mode, segment vs d; previous
/// mode, consecutive segments.
fn cosines(net: &Network, d: Option<Vec3>) -> Vec<f64> {
    let mut out = Vec::new();
    for (_, p) in fiber_points(net) {
        let segs: Vec<Vec3> = p.windows(2).map(|w| w[1] - w[0]).collect();
        match d {
            Some(d) => out.extend(segs.iter().map(|s| s.dot(&d) / s.norm())),
            None => out.extend(
                segs.windows(2)
                    .map(|w| w[0].dot(&w[1]) / (w[0].norm() * w[1].norm())),
            ),
        }
    }
    out
}

/// Independent Monte-Carlo of Eq. (1): u = d + σ r, r a 3-D standard
/// normal, cos = u·d/|u| (|d| = 1). Returns (mean, standard error).
fn mc_mean_cosine(sigma: f64, d: Vec3, n: usize, seed: u64) -> (f64, f64) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut c = Vec::with_capacity(n);
    while c.len() < n {
        let r = Vec3::new(
            rng.sample(StandardNormal),
            rng.sample(StandardNormal),
            rng.sample(StandardNormal),
        );
        let u = d + r * sigma;
        let l = u.norm();
        if l < 1e-12 {
            continue; // no direction: the algorithm redraws too
        }
        c.push(u.dot(&d) / l);
    }
    let (m, s) = mean_sd(&c);
    (m, s / (n as f64).sqrt())
}

/// erf by its everywhere-convergent series of positive terms
/// erf z = 2/√π e^{−z²} Σ 2ⁿ z^{2n+1} / (1·3·…·(2n+1)); erfc(6) ≈ 2e-17.
fn erf(z: f64) -> f64 {
    assert!(z >= 0.0);
    if z > 6.0 {
        return 1.0;
    }
    let (mut term, mut sum, mut n) = (z, z, 0.0);
    while term > 1e-18 * sum {
        n += 1.0;
        term *= 2.0 * z * z / (2.0 * n + 1.0);
        sum += term;
    }
    2.0 / std::f64::consts::PI.sqrt() * (-z * z).exp() * sum
}

/// Closed form of E[u·d/|u|] for u = d + σ r (derived in this test from the
/// same spherical integral as `stats.rs`, done exactly with Gaussian
/// integrals): σ √(2/π) e^{−1/(2σ²)} + (1 − σ²) erf(1/(σ√2)).
fn exact_mean_cosine(s: f64) -> f64 {
    if s == 0.0 {
        return 1.0;
    }
    s * (2.0 / std::f64::consts::PI).sqrt() * (-1.0 / (2.0 * s * s)).exp()
        + (1.0 - s * s) * erf(1.0 / (s * std::f64::consts::SQRT_2))
}

/// `network::expected_mean_cosine(sigma)`, reached through the only public
/// path there is: `Stats::families[_].expected_mean_cosine_unbounded`.
///
/// NOTE (API bug, see the report): `perinet::model::network::expected_mean_cosine`
/// does not exist for users of the crate. It is `pub fn` in
/// `src/model/network/stats.rs`, but `mod stats` is private and
/// `src/model/network/mod.rs` line 14 re-exports only `FamilyStats` and `Stats`.
fn library_expected_mean_cosine(sigma: f64) -> f64 {
    let sets = [
        "families.0.count=1".to_string(),
        "families.1.count=1".to_string(),
        "families.0.nodes_per_fiber=1".to_string(),
        "families.1.nodes_per_fiber=1".to_string(),
        format!("families.0.sigma={sigma:?}"),
    ];
    let net = gen(&parse(MEMBRANE, &sets));
    net.stats.families[0]
        .expected_mean_cosine_unbounded
        .expect("a fiber family has one")
}

/// Bit-for-bit equality of two networks.
fn assert_same_bits(a: &Network, b: &Network, what: &str) {
    assert_eq!(a.nodes.len(), b.nodes.len(), "{what}: node counts");
    for i in 0..a.nodes.len() {
        let (p, q) = (a.nodes.position[i], b.nodes.position[i]);
        assert!(
            (0..3).all(|k| p[k].to_bits() == q[k].to_bits()),
            "{what}: node {i} differs: {p:?} vs {q:?}"
        );
        assert_eq!(
            a.nodes.volume[i].to_bits(),
            b.nodes.volume[i].to_bits(),
            "{what}: volume {i}"
        );
    }
    assert_eq!(a.nodes.body, b.nodes.body, "{what}: body");
    assert_eq!(a.nodes.group, b.nodes.group, "{what}: group");
    assert_eq!(a.nodes.material, b.nodes.material, "{what}: material");
    assert_eq!(a.bodies, b.bodies, "{what}: bodies");
    assert_eq!(a.stats, b.stats, "{what}: stats");
}

fn composite_sets(seed: u64, count: usize, extra: &[String]) -> Vec<String> {
    let mut s = vec![format!("seed={seed}"), format!("families.0.count={count}")];
    s.extend_from_slice(extra);
    s
}

// ------------------------------------------------------------- strategies

/// Seeds of scenes. Only 0..=i64::MAX: `Scene::seed` is a u64, but a TOML
/// integer is an i64, so a seed ≥ 2^63 cannot be written in a scene file or
/// given with `--set seed=`. That is TOML's limit for a file or `--set`,
/// but `perinet generate --seed` takes a u64 and fails the same way (a bug,
/// pinned down by the ignored test `seed_above_i64_max_is_accepted_by_the_cli`
/// in tests/cli_generate.rs).
fn arb_seed() -> impl Strategy<Value = u64> {
    0..=i64::MAX as u64
}

fn arb_sigma(max: f64) -> impl Strategy<Value = f64> {
    // σ = 0 exactly is a special case of the algorithm: draw it often.
    prop_oneof![1 => Just(0.0), 4 => 0.0..=max]
}

/// A box with corners in [-60, 100]³ and edges of `lo..hi` nm.
fn arb_box(lo: f64, hi: f64) -> impl Strategy<Value = ([f64; 3], [f64; 3])> {
    (
        prop::array::uniform3(-60.0f64..0.0),
        prop::array::uniform3(lo..hi),
    )
        .prop_map(|(min, e)| (min, [min[0] + e[0], min[1] + e[1], min[2] + e[2]]))
}

fn arb_dir() -> impl Strategy<Value = [f64; 3]> {
    prop::array::uniform3(-1.0f64..1.0).prop_filter("non-zero direction", |v| v3(*v).norm() > 0.1)
}

fn arb_mode() -> impl Strategy<Value = DirectionMode> {
    prop_oneof![Just(DirectionMode::Fixed), Just(DirectionMode::Previous)]
}

fn arb_blocked() -> impl Strategy<Value = WhenBlocked> {
    prop_oneof![Just(WhenBlocked::Stop), Just(WhenBlocked::RandomDirection)]
}

prop_compose! {
    /// A family for a box of edges ≥ 5 nm (so that the volume check passes:
    /// 12 fibers · 120 nodes · π/4 · 0.1² · 5 nm³ < 125 nm³).
    fn arb_fam()(
        count in 1usize..12,
        nodes in 1usize..120,
        spacing in 0.5f64..5.0,
        sigma in arb_sigma(2.5),
        beta in prop_oneof![Just(0.0), 0.0f64..0.5],
        max_attempts in 1usize..200,
        mode in arb_mode(),
        blocked in arb_blocked(),
        dir in arb_dir(),
        scale in 0.1f64..10.0,
        previous_has_dir in any::<bool>(),
    ) -> Fam {
        let direction = match mode {
            DirectionMode::Fixed => Some(dir.map(|x| x * scale)),
            DirectionMode::Previous => previous_has_dir.then(|| dir.map(|x| x * scale)),
        };
        Fam { count, nodes, spacing, diameter: 0.1, sigma, beta, max_attempts, mode, blocked, direction }
    }
}

/// A seed box that overlaps the domain `[min, max]` on a fraction ≥ 0.23 of
/// each axis and may stick out of it below.
fn seed_box_for(min: [f64; 3], max: [f64; 3], f: [f64; 3], g: [f64; 3]) -> ([f64; 3], [f64; 3]) {
    let mut lo = [0.0; 3];
    let mut hi = [0.0; 3];
    for i in 0..3 {
        let e = max[i] - min[i];
        lo[i] = min[i] - f[i] * e;
        hi[i] = min[i] + g[i] * e;
    }
    (lo, hi)
}

// ------------------------------------------------------------------ tests

proptest! {
    #![proptest_config(ProptestConfig { cases: 32, ..ProptestConfig::default() })]

    /// grow_fiber in a box: every node inside, the seed first, at most the
    /// nodes asked, cut short exactly when fewer, every segment δ long.
    #[test]
    fn grow_fiber_stays_in_box((min, max) in arb_box(0.5, 100.0), f in arb_fam(), seed in arb_seed()) {
        let domain = BoxRegion::new(v3(min), v3(max));
        let mut rng = fiber_rng(seed, 0, 0);
        let u: [f64; 3] = [rng.random(), rng.random(), rng.random()];
        let start = Vec3::from_fn(|i, _| (min[i] + u[i] * (max[i] - min[i])).min(max[i]));
        let params = FiberParams {
            nodes: f.nodes,
            spacing: f.spacing,
            sigma: f.sigma,
            beta: f.beta,
            max_attempts: f.max_attempts,
            mode: f.mode,
            when_blocked: f.blocked,
            direction: f.direction.map(|d| v3(d).normalize()),
        };
        let g = grow_fiber(&params, start, &domain, &mut rng);
        prop_assert_eq!(g.points[0], start);
        prop_assert!(g.points.len() <= f.nodes);
        prop_assert_eq!(g.cut_short, g.points.len() < f.nodes);
        for (k, p) in g.points.iter().enumerate() {
            prop_assert!(in_box(p, min, max), "node {} at {:?} outside [{:?}, {:?}]", k, p, min, max);
        }
        check_segments(&g.points, f.spacing, "grow_fiber in a box");
    }

    /// grow_fiber in the cylinder minus two holes of scenes/composite.toml.
    #[test]
    fn grow_fiber_stays_in_cylinder_with_holes(
        sigma in arb_sigma(2.5),
        beta in 0.0f64..0.3,
        spacing in 0.5f64..3.0,
        mode in arb_mode(),
        blocked in arb_blocked(),
        dir in arb_dir(),
        seed in arb_seed(),
    ) {
        let domain = composite_domain();
        let mut rng = fiber_rng(seed, 0, 0);
        let start = domain.sample_uniform(&mut rng).expect("the domain is not empty");
        prop_assert!(in_composite_outer(&start) && !in_composite_hole(&start));
        let params = FiberParams {
            nodes: 200,
            spacing,
            sigma,
            beta,
            max_attempts: 100,
            mode,
            when_blocked: blocked,
            direction: Some(v3(dir).normalize()),
        };
        let g = grow_fiber(&params, start, &domain, &mut rng);
        for (k, p) in g.points.iter().enumerate() {
            prop_assert!(in_composite_outer(p), "node {} at {:?} outside the outer cylinder", k, p);
            prop_assert!(!in_composite_hole(p), "node {} at {:?} in a hole", k, p);
        }
        check_segments(&g.points, spacing, "grow_fiber in the composite domain");
    }

    /// generate() on a box scene whose seed region sticks out of the domain:
    /// every node (seeds included) is in the domain, bodies are consistent.
    #[test]
    fn generated_nodes_stay_in_box_domain(
        (min, max) in arb_box(5.0, 100.0),
        fa in prop::array::uniform3(0.0f64..1.0),
        ga in prop::array::uniform3(0.3f64..1.0),
        f in arb_fam(),
        seed in arb_seed(),
    ) {
        let (slo, shi) = seed_box_for(min, max, fa, ga);
        let net = gen(&build(box_scene(seed, (min, max), &f, RegionSpec::box_nm(slo, shi))));
        prop_assert_eq!(net.bodies.len(), f.count);
        prop_assert_eq!(net.stats.nodes, net.nodes.len());
        let mut next = 0;
        for (bi, b) in net.bodies.iter().enumerate() {
            prop_assert_eq!(b.start, next);
            next += b.len;
            prop_assert!(b.len >= 1 && b.len <= f.nodes);
            prop_assert_eq!(b.cut_short, b.len < f.nodes);
            prop_assert!(net.nodes.body[b.range()].iter().all(|&x| x as usize == bi));
        }
        prop_assert_eq!(next, net.nodes.len());
        for (i, p) in net.nodes.position.iter().enumerate() {
            prop_assert!(in_box(p, min, max), "node {} at {:?} outside the domain [{:?}, {:?}]", i, p, min, max);
        }
    }

    /// generate() on the composite scene with random waviness and modes:
    /// every chain node is in the outer cylinder and outside both holes.
    #[test]
    fn generated_nodes_stay_in_cylinder_with_holes(
        sigma in arb_sigma(2.5),
        beta in 0.0f64..0.3,
        fixed in any::<bool>(),
        blocked in arb_blocked(),
        dir in arb_dir(),
        seed in arb_seed(),
    ) {
        let chains = SceneBuilder::from(parse(COMPOSITE, &composite_sets(seed, 12, &[]))).with(|s| {
            let fam = &mut s.families[0];
            fam.nodes_per_fiber = 80;
            fam.sigma = sigma;
            fam.beta = beta;
            fam.direction_mode = if fixed { DirectionMode::Fixed } else { DirectionMode::Previous };
            fam.when_blocked = blocked;
            fam.direction = Some(dir.into());
        });
        let net = gen(&build(chains));
        for (bi, p) in fiber_points(&net) {
            for (k, q) in p.iter().enumerate() {
                prop_assert!(in_composite_outer(q), "fiber {} node {} at {:?} outside the cylinder", bi, k, q);
                prop_assert!(!in_composite_hole(q), "fiber {} node {} at {:?} in a hole", bi, k, q);
            }
        }
    }

    /// Every segment of a generated network is δ long (1e-12 relative), and
    /// Stats' min/max segment lengths say so.
    #[test]
    fn segments_have_the_node_spacing((min, max) in arb_box(5.0, 100.0), f in arb_fam(), seed in arb_seed()) {
        let net = gen(&build(box_scene(seed, (min, max), &f, RegionSpec::box_nm(min, max))));
        for (bi, p) in fiber_points(&net) {
            check_segments(p, f.spacing, &format!("fiber {bi}"));
        }
        if let (Some(lo), Some(hi)) = (net.stats.segment_length_min_nm, net.stats.segment_length_max_nm) {
            prop_assert!(((lo - f.spacing) / f.spacing).abs() <= SEG_REL_TOL, "min segment {}", lo);
            prop_assert!(((hi - f.spacing) / f.spacing).abs() <= SEG_REL_TOL, "max segment {}", hi);
        } else {
            prop_assert!(net.bodies.iter().all(|b| b.len < 2), "segments exist but Stats has no lengths");
        }
    }

    /// σ = 0 in fixed mode (stop when blocked): every segment is along d,
    /// and a fiber stops only where its next straight step leaves the domain.
    #[test]
    fn sigma_zero_gives_straight_fibers(
        (min, max) in arb_box(5.0, 100.0),
        f in arb_fam(),
        dir in arb_dir(),
        scale in 0.1f64..10.0,
        seed in arb_seed(),
    ) {
        let f = Fam {
            sigma: 0.0,
            mode: DirectionMode::Fixed,
            blocked: WhenBlocked::Stop,
            direction: Some(dir.map(|x| x * scale)),
            ..f
        };
        let net = gen(&build(box_scene(seed, (min, max), &f, RegionSpec::box_nm(min, max))));
        // d as generate() and grow_fiber() compute it, so `next` is
        // bit-identical to the point the algorithm tried.
        let d = v3(dir.map(|x| x * scale)).normalize();
        let step = d / d.norm();
        for (bi, p) in fiber_points(&net) {
            for (k, w) in p.windows(2).enumerate() {
                let s = w[1] - w[0];
                let e = (s / s.norm() - d).amax();
                prop_assert!(e <= 1e-12, "fiber {} segment {} direction {:?} is not d = {:?} ({:e})", bi, k, s / s.norm(), d, e);
            }
            let last = p[p.len() - 1];
            let next = last + step * f.spacing;
            if p.len() < f.nodes {
                prop_assert!(!in_box(&next, min, max), "fiber {} stopped at {:?} though {:?} is inside", bi, last, next);
            }
        }
    }

    /// Step 5 (σ' ← max(σ' − β, 0) after each rejected draw): with β > 0 and
    /// enough attempts for σ' to reach 0, a fiber in fixed mode that stops
    /// (`when_blocked = "stop"`) has made the deterministic draw q = p + δ d
    /// last, so q, computed here as the algorithm does, is outside the domain.
    /// Half the cases are thin slabs (thickness 0.1–1.5 δ) with d in the
    /// plane, where most wavy draws leave the slab but the straight step
    /// stays in: there the schedule decides whether a fiber goes on.
    #[test]
    fn fiber_stops_only_where_the_straight_step_leaves(
        min in prop::array::uniform3(-60.0f64..0.0),
        ext in prop::array::uniform3(5.0f64..100.0),
        thin in any::<bool>(),
        thickness in 0.1f64..1.5,
        phi in 0.0f64..std::f64::consts::TAU,
        f in arb_fam(),
        sigma in 0.0f64..2.5,
        beta in 0.01f64..0.5,
        extra_attempts in 0usize..20,
        dir in arb_dir(),
        seed in arb_seed(),
    ) {
        let mut max = [min[0] + ext[0], min[1] + ext[1], min[2] + ext[2]];
        let dir = if thin {
            max[2] = min[2] + thickness * f.spacing;
            [phi.cos(), phi.sin(), 0.0]
        } else {
            dir
        };
        // Draws with σ' = σ, σ − β, ..., then σ' = 0: ⌈σ/β⌉ + 1 of them.
        let needed = (sigma / beta).ceil() as usize + 1;
        let f = Fam {
            sigma,
            beta,
            max_attempts: needed + 1 + extra_attempts,
            mode: DirectionMode::Fixed,
            blocked: WhenBlocked::Stop,
            direction: Some(dir),
            diameter: 0.01, // thin slabs: keep the volume check out of the way
            ..f
        };
        let net = gen(&build(box_scene(seed, (min, max), &f, RegionSpec::box_nm(min, max))));
        let d = v3(dir).normalize();
        let step = d / d.norm();
        for (bi, p) in fiber_points(&net) {
            if p.len() < f.nodes {
                let last = p[p.len() - 1];
                let next = last + step * f.spacing;
                prop_assert!(!in_box(&next, min, max),
                    "fiber {} (sigma {}, beta {}) stopped at {:?} though the straight step {:?} is inside",
                    bi, sigma, beta, last, next);
            }
        }
    }

    /// The mean cosine of Eq. (1) in an unbounded setting (a domain so large
    /// that no draw can be rejected) matches `expected_mean_cosine` (the
    /// library's quadrature) and an independent Monte-Carlo of Eq. (1);
    /// in both direction modes. Tolerance: 5 standard errors, each SE the
    /// sample standard deviation of the cosines over √n, plus a 1e-12
    /// rounding floor (at σ = 0 every cosine is 1 up to rounding, SE = 0).
    #[test]
    fn mean_cosine_matches_eq1(sigma in arb_sigma(2.5), fixed in any::<bool>(), dir in arb_dir(), seed in arb_seed()) {
        const FIBERS: usize = 200;
        const NODES: usize = 201;
        // Seeds in [-1, 1]³ and 200 steps of 1 nm: nodes stay within 202 nm
        // of the origin, so a ±250 nm box never rejects a draw.
        let half = 250.0;
        let f = Fam {
            count: FIBERS,
            nodes: NODES,
            spacing: 1.0,
            diameter: 0.1,
            sigma,
            beta: 0.01,
            max_attempts: 1000,
            mode: if fixed { DirectionMode::Fixed } else { DirectionMode::Previous },
            blocked: WhenBlocked::Stop,
            direction: Some(dir),
        };
        let net = gen(&build(box_scene(seed, ([-half; 3], [half; 3]), &f, RegionSpec::box_nm([-1.0; 3], [1.0; 3]))));
        prop_assert_eq!(net.stats.fibers_cut_short, 0);
        prop_assert_eq!(net.nodes.len(), FIBERS * NODES);
        let d = v3(dir).normalize();
        let c = cosines(&net, fixed.then_some(d));
        let (m, sd) = mean_sd(&c);
        let se = sd / (c.len() as f64).sqrt();
        // Stats computes the same mean.
        let st = net.stats.families[0].mean_cosine.expect("segments exist");
        prop_assert!((st - m).abs() <= 1e-12, "Stats mean cosine {} vs {}", st, m);
        // The library's expected value.
        let expected = net.stats.families[0].expected_mean_cosine_unbounded.expect("a fiber family");
        prop_assert!((m - expected).abs() <= 5.0 * se + 1e-12,
            "sigma {}: mean cosine {} vs expected_mean_cosine {} (5 SE = {:e}, n = {})", sigma, m, expected, 5.0 * se, c.len());
        // An independent Monte-Carlo of Eq. (1).
        let (mc, se_mc) = mc_mean_cosine(sigma, d, 200_000, seed ^ 0x9e37_79b9_7f4a_7c15);
        let tol = 5.0 * (se * se + se_mc * se_mc).sqrt() + 1e-12;
        prop_assert!((m - mc).abs() <= tol,
            "sigma {}: mean cosine {} vs Monte-Carlo of Eq. (1) {} (tolerance {:e})", sigma, m, mc, tol);
        prop_assert!((mc - expected).abs() <= 5.0 * se_mc + 1e-12,
            "sigma {}: Monte-Carlo {} vs expected_mean_cosine {}", sigma, mc, expected);
    }

    /// The mean cosine falls as σ grows: σ vs σ + 0.3 for σ in [0, 2.2].
    /// The smallest expected drop on that range is E(2.2) − E(2.5) = 0.0275
    /// (closed form), and with n = 150 000 segments per network the SE of
    /// the difference is at most 0.58·√(2/n) ≈ 0.0021: the drop is ≥ 13 SE;
    /// the test asks for more than 5 SE.
    #[test]
    fn mean_cosine_falls_as_sigma_grows(sigma in arb_sigma(2.2), dir in arb_dir(), seed in arb_seed()) {
        const FIBERS: usize = 300;
        const NODES: usize = 501;
        let half = 550.0;
        let d = v3(dir).normalize();
        let measure = |s: f64, seed: u64| {
            let f = Fam {
                count: FIBERS,
                nodes: NODES,
                spacing: 1.0,
                diameter: 0.1,
                sigma: s,
                beta: 0.01,
                max_attempts: 1000,
                mode: DirectionMode::Fixed,
                blocked: WhenBlocked::Stop,
                direction: Some(dir),
            };
            let net = gen(&build(box_scene(seed, ([-half; 3], [half; 3]), &f, RegionSpec::box_nm([-1.0; 3], [1.0; 3]))));
            assert_eq!(net.stats.fibers_cut_short, 0);
            let c = cosines(&net, Some(d));
            assert_eq!(c.len(), FIBERS * (NODES - 1));
            let (m, sd) = mean_sd(&c);
            (m, sd / (c.len() as f64).sqrt())
        };
        let (m0, se0) = measure(sigma, seed);
        let (m1, se1) = measure(sigma + 0.3, seed ^ 1);
        let se = (se0 * se0 + se1 * se1).sqrt();
        prop_assert!(m0 - m1 > 5.0 * se,
            "mean cosine {} at sigma {} vs {} at sigma {}: drop {:e} is not > 5 SE = {:e}", m0, sigma, m1, sigma + 0.3, m0 - m1, 5.0 * se);
    }

    /// Normal seeds (mean, per-axis std, possibly 0 on an axis) in a seed box
    /// that reaches ≥ 20 std from the mean on every side (the truncation is
    /// ~1e-88): the sample mean is within 5 SE (s/√n) of the mean and the
    /// sample variance within 5 SE (s²·√(2/(n−1))) of std². A rounding
    /// floor of 1e-9·(1 + |mean|) applies to the mean, and its square to the
    /// variance (on an axis with std 0 every seed is the mean, but the
    /// sample mean and variance of n equal values are exact only up to
    /// rounding).
    /// Half the cases omit `seed_mean_nm`: the mean is then the centre of
    /// the seed region's bounding box, which the asymmetric box moves away
    /// from the centre of the distribution one would get with it.
    #[test]
    fn normal_seeds_match_distribution(
        mean in prop::array::uniform3(-50.0f64..50.0),
        stdev in prop::array::uniform3(prop_oneof![1 => Just(0.0), 6 => 0.5f64..10.0]),
        give_mean in any::<bool>(),
        seed in arb_seed(),
    ) {
        const N: usize = 4000;
        // Seed box [mean − 20 s, mean + 30 s] (s ≥ 0.05 nm so it is not empty).
        let sw = stdev.map(|s| s.max(0.05));
        let lo = [mean[0] - 20.0 * sw[0], mean[1] - 20.0 * sw[1], mean[2] - 20.0 * sw[2]];
        let hi = [mean[0] + 30.0 * sw[0], mean[1] + 30.0 * sw[1], mean[2] + 30.0 * sw[2]];
        let true_mean: [f64; 3] = if give_mean {
            mean
        } else {
            [(lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0, (lo[2] + hi[2]) / 2.0]
        };
        let f = seeds_only(N, [1.0, 0.0, 0.0]);
        // The domain: the seed box grown by 1 nm.
        let scene = box_scene(seed, (lo.map(|x| x - 1.0), hi.map(|x| x + 1.0)), &f, RegionSpec::box_nm(lo, hi))
            .with(|s| {
                let fam = &mut s.families[0];
                fam.seed_distribution = SeedDistribution::Normal;
                fam.seed_std_nm = Some(stdev);
                if give_mean {
                    fam.seed_mean_nm = Some(mean);
                }
            });
        let net = gen(&build(scene));
        prop_assert_eq!(net.nodes.len(), N);
        for i in 0..3 {
            let x: Vec<f64> = net.nodes.position.iter().map(|p| p[i]).collect();
            prop_assert!(x.iter().all(|&v| v >= lo[i] && v <= hi[i]), "axis {}: a seed outside the seed region", i);
            let (m, s) = mean_sd(&x);
            let n = N as f64;
            let se_m = s / n.sqrt();
            prop_assert!((m - true_mean[i]).abs() <= 5.0 * se_m + 1e-9 * (1.0 + true_mean[i].abs()),
                "axis {}: seed mean {} vs {} (5 SE = {:e})", i, m, true_mean[i], 5.0 * se_m);
            let var = s * s;
            let se_v = var * (2.0 / (n - 1.0)).sqrt();
            let want = stdev[i] * stdev[i];
            let floor = (1e-9 * (1.0 + true_mean[i].abs())).powi(2);
            prop_assert!((var - want).abs() <= 5.0 * se_v + floor,
                "axis {}: seed variance {} vs std² = {} (5 SE = {:e})", i, var, want, 5.0 * se_v);
        }
    }

    /// Uniform seeds in a box (inside a larger domain): mean = centre and
    /// variance = L²/12 per axis, within 5 SE. SE of the mean: s/√n. SE of
    /// the variance: √((m₄ − s⁴ (n−3)/(n−1))/n) from the sample fourth
    /// central moment m₄ (the normal-theory s²√(2/(n−1)) would be 1.6 times
    /// too wide for a uniform, whose kurtosis is 1.8).
    #[test]
    fn uniform_seeds_match_distribution((min, max) in arb_box(0.5, 100.0), seed in arb_seed()) {
        const N: usize = 4000;
        let f = seeds_only(N, [0.0, 0.0, 1.0]);
        let net = gen(&build(box_scene(seed, (min.map(|x| x - 3.0), max.map(|x| x + 3.0)), &f, RegionSpec::box_nm(min, max))));
        prop_assert_eq!(net.nodes.len(), N);
        let n = N as f64;
        for i in 0..3 {
            let x: Vec<f64> = net.nodes.position.iter().map(|p| p[i]).collect();
            prop_assert!(x.iter().all(|&v| v >= min[i] && v <= max[i]), "axis {}: a seed outside the seed box", i);
            let l = max[i] - min[i];
            let (m, s) = mean_sd(&x);
            let c = (min[i] + max[i]) / 2.0;
            prop_assert!((m - c).abs() <= 5.0 * s / n.sqrt(), "axis {}: mean {} vs centre {}", i, m, c);
            let var = s * s;
            let m4 = x.iter().map(|v| (v - m).powi(4)).sum::<f64>() / n;
            let se_v = ((m4 - var * var * (n - 3.0) / (n - 1.0)) / n).sqrt();
            let want = l * l / 12.0;
            prop_assert!((var - want).abs() <= 5.0 * se_v,
                "axis {}: variance {} vs L²/12 = {} (5 SE = {:e})", i, var, want, 5.0 * se_v);
        }
    }

    /// A fixed seed reproduces the network bit for bit; another seed gives
    /// another network (membrane and composite, reduced counts).
    #[test]
    fn fixed_seed_reproduces_and_other_seed_differs(seed in arb_seed(), other in arb_seed()) {
        prop_assume!(seed != other);
        for (text, sets) in [
            (MEMBRANE, vec!["families.0.count=6".to_string(), "families.1.count=6".to_string()]),
            (COMPOSITE, vec!["families.0.count=6".to_string(), "families.0.nodes_per_fiber=40".to_string()]),
        ] {
            let with_seed = |s: u64| {
                let mut v = sets.clone();
                v.push(format!("seed={s}"));
                gen(&parse(text, &v))
            };
            let a = with_seed(seed);
            let b = with_seed(seed);
            assert_same_bits(&a, &b, "same seed");
            let c = with_seed(other);
            let differs = a.nodes.len() != c.nodes.len()
                || a.nodes.position.iter().zip(&c.nodes.position).any(|(p, q)| p != q);
            prop_assert!(differs, "seeds {} and {} gave the same network", seed, other);
        }
    }

    /// Chains of the composite scene (its own σ, modes and seeds; 20 chains)
    /// never enter the holes, and stay in the outer cylinder.
    #[test]
    fn composite_chains_never_enter_holes(seed in arb_seed()) {
        let net = gen(&parse(COMPOSITE, &composite_sets(seed, 20, &[])));
        prop_assert_eq!(net.stats.fibers, 20);
        let mut n = 0;
        for (bi, p) in fiber_points(&net) {
            for (k, q) in p.iter().enumerate() {
                prop_assert!(!in_composite_hole(q), "chain {} node {} at {:?} is in a hole", bi, k, q);
                prop_assert!(in_composite_outer(q), "chain {} node {} at {:?} is outside the cylinder", bi, k, q);
                n += 1;
            }
        }
        prop_assert!(n > 20 * 100, "chains unexpectedly short: {} nodes", n);
    }

    /// generate() gives the same bits on 1 and on 4 rayon threads.
    #[test]
    fn thread_count_does_not_change_result(seed in arb_seed()) {
        let scenes = [
            parse(MEMBRANE, &[format!("seed={seed}"), "families.0.count=16".into(), "families.1.count=16".into()]),
            parse(COMPOSITE, &composite_sets(seed, 16, &["families.0.nodes_per_fiber=60".to_string()])),
        ];
        let pool = |n: usize| rayon::ThreadPoolBuilder::new().num_threads(n).build().expect("a thread pool");
        let (p1, p4) = (pool(1), pool(4));
        for s in &scenes {
            let a = p1.install(|| gen(s));
            let b = p4.install(|| gen(s));
            assert_same_bits(&a, &b, "1 vs 4 threads");
        }
    }
}

/// `expected_mean_cosine` (through Stats) agrees with the closed form
/// σ√(2/π)e^{−1/(2σ²)} + (1 − σ²) erf(1/(σ√2)) to 1e-12 over σ in [0, 5],
/// is 1 at σ = 0 and decreases strictly.
#[test]
fn expected_mean_cosine_matches_closed_form() {
    let mut last = f64::INFINITY;
    for k in 0..=50 {
        let s = k as f64 * 0.1;
        let q = library_expected_mean_cosine(s);
        let e = exact_mean_cosine(s);
        assert!(
            (q - e).abs() <= 1e-12,
            "sigma {s}: quadrature {q} vs closed form {e}"
        );
        assert!(q < last, "not decreasing at sigma {s}");
        last = q;
    }
    for s in [1e-6, 1e-4, 1e-2, 0.15, 0.4, 2.5] {
        let (q, e) = (library_expected_mean_cosine(s), exact_mean_cosine(s));
        assert!(
            (q - e).abs() <= 1e-12,
            "sigma {s}: quadrature {q} vs closed form {e}"
        );
    }
    // The closed form against the test's Monte-Carlo (5 SE).
    for s in [0.15, 0.4, 1.0, 2.5] {
        let (m, se) = mc_mean_cosine(s, Vec3::new(0.0, 0.6, 0.8), 400_000, 7);
        assert!(
            (m - exact_mean_cosine(s)).abs() <= 5.0 * se,
            "sigma {s}: MC {m} vs {}",
            exact_mean_cosine(s)
        );
    }
}

/// The shipped composite scene's chains (all 150) never enter the holes.
#[test]
fn shipped_composite_never_enters_holes() {
    let net = gen(&parse(COMPOSITE, &[]));
    assert_eq!(net.stats.fibers, 150);
    for (bi, p) in fiber_points(&net) {
        for (k, q) in p.iter().enumerate() {
            assert!(
                !in_composite_hole(q),
                "chain {bi} node {k} at {q:?} is in a hole"
            );
            assert!(
                in_composite_outer(q),
                "chain {bi} node {k} at {q:?} is outside the cylinder"
            );
        }
        check_segments(p, 1.0, "composite chain");
    }
}
