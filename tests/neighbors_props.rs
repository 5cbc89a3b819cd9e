//! Property tests of the neighbor search (`src/base/neighbors.rs`).
//!
//! - [`neighbors::within`] (cell grid, parallel) returns exactly the CSR of
//!   [`neighbors::brute_force_within`] (the O(N²) oracle): same rows, same
//!   order, for point sets of up to 400 points that are spread, clustered,
//!   on lattices whose nodes lie exactly on cell faces, full of duplicates,
//!   or degenerate (all on a line, all in a plane, all at one point), or a
//!   bulk with far outliers, with random cutoffs and a random (asymmetric)
//!   `keep` filter; and the same inside rayon pools of 1 and 4 threads.
//! - Known bug (tests marked `//!   one cutoff wide, so a pair whose *computed* distance equals the cutoff
//!   can fall in cells two apart and `within` drops it while the oracle
//!   keeps it; on lattices of non-dyadic step this changes the bonds of a
//!   block with its position.
//! - [`VerletList`]: after random displacements below skin/2 the list is
//!   not rebuilt and still holds every pair within the cutoff; a
//!   displacement above skin/2 rebuilds it; over a random walk, a rebuild
//!   happens exactly when some node has moved more than skin/2 from its
//!   position at the last build.
//!
//! Regressions found by proptest are saved next to this file in
//! `tests/neighbors_props.proptest-regressions`.

use perinet::base::geometry::Vec3;
use perinet::base::neighbors::{self, brute_force_within, within, Csr, VerletList};
use perinet::input::scene::{BlockSpec, MaterialSpec, Scene};
use perinet::model::Model;
use proptest::prelude::*;
use std::sync::OnceLock;

// ---------------------------------------------------------------- helpers

/// A rayon pool of `n` threads (built once per test binary).
fn pool(n: usize) -> &'static rayon::ThreadPool {
    static P1: OnceLock<rayon::ThreadPool> = OnceLock::new();
    static P4: OnceLock<rayon::ThreadPool> = OnceLock::new();
    let cell = match n {
        1 => &P1,
        4 => &P4,
        _ => unreachable!("only pools of 1 and 4 threads are used"),
    };
    cell.get_or_init(|| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .expect("a rayon pool")
    })
}

/// An asymmetric filter, so that a row-swap in `within` would show.
fn keep_some(i: usize, j: usize) -> bool {
    !(7 * i + 3 * j).is_multiple_of(5)
}

fn v(p: (f64, f64, f64)) -> Vec3 {
    Vec3::new(p.0, p.1, p.2)
}

/// The pairs of `csr` as a sorted list of (i, j).
fn pairs(csr: &Csr) -> Vec<(usize, usize)> {
    (0..csr.rows())
        .flat_map(|i| csr.row(i).iter().map(move |&j| (i, j as usize)))
        .collect()
}

/// Both searches, with and without the filter, must agree exactly.
fn check_within(pos: &[Vec3], cutoff: f64) -> Result<(), TestCaseError> {
    let all = brute_force_within(pos, cutoff, |_, _| true);
    prop_assert_eq!(all.rows(), pos.len());
    prop_assert_eq!(
        &within(pos, cutoff, |_, _| true),
        &all,
        "within != brute force, cutoff {:e}, {} points",
        cutoff,
        pos.len()
    );
    prop_assert_eq!(
        within(pos, cutoff, keep_some),
        brute_force_within(pos, cutoff, keep_some),
        "within != brute force with a keep filter"
    );
    Ok(())
}

// ------------------------------------------------------------- strategies

/// Uniform over a box of half-width `l`, cutoff up to twice the box.
fn spread() -> impl Strategy<Value = (Vec<Vec3>, f64)> {
    (0.05f64..50.0)
        .prop_flat_map(|l| {
            (
                prop::collection::vec((-l..l, -l..l, -l..l), 0..400),
                (1e-3 * l)..(2.0 * l),
            )
        })
        .prop_map(|(p, c)| (p.into_iter().map(v).collect(), c))
}

/// A few tight clusters far apart (many pairs inside, none between, or all
/// between when the cutoff is large).
fn clustered() -> impl Strategy<Value = (Vec<Vec3>, f64)> {
    (
        prop::collection::vec((-30.0f64..30.0, -30.0f64..30.0, -30.0f64..30.0), 1..6),
        1e-4f64..1.0,
        prop::collection::vec(
            (0usize..6, -1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0),
            0..400,
        ),
        prop_oneof![1e-4f64..0.1, 0.1f64..2.0, 2.0f64..80.0],
    )
        .prop_map(|(centres, w, pts, cutoff)| {
            let pos = pts
                .into_iter()
                .map(|(k, x, y, z)| v(centres[k % centres.len()]) + Vec3::new(x, y, z) * w)
                .collect();
            (pos, cutoff)
        })
}

/// Integer lattice points times a dyadic cutoff (0.25 .. 4, exact in
/// binary), the lattice step being the cutoff: the cell grid (cells one
/// cutoff wide from the lowest point) puts every point exactly on a cell
/// face, and pairs sit at exactly the cutoff, √2 and √3 times it. All
/// coordinates and differences are exact, so `≤ cutoff` has no rounding.
fn dyadic_lattice() -> impl Strategy<Value = (Vec<Vec3>, f64)> {
    (
        -2i32..3,
        prop::collection::vec((-4i32..5, -4i32..5, -4i32..5), 1..400),
        -20i32..20,
    )
        .prop_map(|(e, pts, shift)| {
            let c = 2f64.powi(e);
            let pos = pts
                .into_iter()
                .map(|(i, j, k)| {
                    Vec3::new(i as f64, j as f64, k as f64) * c + Vec3::repeat(shift as f64 * c)
                })
                .collect();
            (pos, c)
        })
}

/// A lattice of step c (any float, not exact in binary) from a random
/// origin, with cutoff c: the computed coordinates and distances carry
/// rounding, pairs sit within an ulp or two of the cutoff, and points
/// within an ulp of cell faces.
fn rounded_lattice() -> impl Strategy<Value = (Vec<Vec3>, f64)> {
    (
        0.05f64..3.0,
        (-50.0f64..50.0, -50.0f64..50.0, -50.0f64..50.0),
        prop::collection::vec((0i32..6, 0i32..6, 0i32..6), 1..300),
    )
        .prop_map(|(c, o, pts)| {
            let o = v(o);
            let pos = pts
                .into_iter()
                .map(|(i, j, k)| o + Vec3::new(i as f64, j as f64, k as f64) * c)
                .collect();
            (pos, c)
        })
}

/// A bulk of points plus a few far outliers (fragments flying off), some
/// of them in pairs or triples closer than the cutoff: the grid may then
/// cover only the bulk and clamp outliers into its edge cells.
fn with_outliers() -> impl Strategy<Value = (Vec<Vec3>, f64)> {
    (
        prop::collection::vec((-5.0f64..5.0, -5.0f64..5.0, -5.0f64..5.0), 1..400),
        prop::collection::vec(
            (
                (-1e5f64..1e5, -1e5f64..1e5, -1e5f64..1e5),
                prop::collection::vec((-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0), 1..4),
            ),
            1..5,
        ),
        0.01f64..2.0,
        any::<prop::sample::Index>(),
    )
        .prop_map(|(bulk, out, cutoff, at)| {
            let mut pos: Vec<Vec3> = bulk.into_iter().map(v).collect();
            for (c, members) in out {
                for m in members {
                    let p = v(c) + v(m) * cutoff;
                    // Insert at a random place so that outliers are not
                    // always the last indices.
                    let k = at.index(pos.len() + 1);
                    pos.insert(k, p);
                }
            }
            (pos, cutoff)
        })
}

/// Duplicated points: a small base set repeated many times (distance 0
/// pairs, many points per cell).
fn duplicates() -> impl Strategy<Value = (Vec<Vec3>, f64)> {
    (
        prop::collection::vec((-5.0f64..5.0, -5.0f64..5.0, -5.0f64..5.0), 1..20),
        prop::collection::vec(0usize..20, 1..400),
        prop_oneof![Just(0.0f64), 1e-6f64..0.5, 0.5f64..12.0],
    )
        .prop_map(|(base, idx, cutoff)| {
            let pos = idx.into_iter().map(|k| v(base[k % base.len()])).collect();
            (pos, cutoff)
        })
}

/// Degenerate sets: all on a line (axis-aligned or oblique), all in a
/// plane (axis-aligned or oblique), or all at one point.
fn degenerate() -> impl Strategy<Value = (Vec<Vec3>, f64)> {
    (
        0usize..5,
        (-10.0f64..10.0, -10.0f64..10.0, -10.0f64..10.0),
        (-1.0f64..1.0, -1.0f64..1.0, 0.1f64..1.0),
        (0.1f64..1.0, -1.0f64..1.0, -1.0f64..1.0),
        prop::collection::vec((-20.0f64..20.0, -20.0f64..20.0), 0..400),
        prop_oneof![1e-3f64..0.5, 0.5f64..5.0, 5.0f64..60.0],
    )
        .prop_map(|(kind, o, a, b, st, cutoff)| {
            let (o, a, b) = (v(o), v(a), v(b));
            let pos = st
                .into_iter()
                .map(|(s, t)| match kind {
                    0 => o + Vec3::new(s, 0.0, 0.0), // line along x
                    1 => o + a.normalize() * s,      // oblique line
                    2 => o + Vec3::new(s, t, 0.0),   // plane z = const
                    3 => o + a * s + b * t,          // oblique plane
                    _ => o,                          // one point
                })
                .collect();
            (pos, cutoff)
        })
}

/// Every family but the rounded lattice (whose rare failures are a known
/// bug, tested on its own).
fn any_set() -> impl Strategy<Value = (Vec<Vec3>, f64)> {
    prop_oneof![
        spread(),
        clustered(),
        duplicates(),
        degenerate(),
        dyadic_lattice(),
        with_outliers()
    ]
}

// ------------------------------------------------------------------ tests

proptest! {
    // Failing cases are rare (about one lattice in a few thousand), hence
    // more cases; the case saved in the regressions file fails at once.
    #![proptest_config(ProptestConfig { cases: 5000, ..ProptestConfig::default() })]

    #[test]
    fn within_equals_brute_force_on_a_rounded_lattice((pos, cutoff) in rounded_lattice()) {
        check_within(&pos, cutoff)?;
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]

    #[test]
    fn within_equals_brute_force_spread((pos, cutoff) in spread()) {
        check_within(&pos, cutoff)?;
    }

    #[test]
    fn within_equals_brute_force_clustered((pos, cutoff) in clustered()) {
        check_within(&pos, cutoff)?;
    }

    #[test]
    fn within_equals_brute_force_on_cell_faces((pos, cutoff) in dyadic_lattice()) {
        check_within(&pos, cutoff)?;
        // Also with cutoffs just below and above the lattice step, and a
        // cutoff of exactly twice it (cells two steps wide).
        for f in [1.0 - 1e-12, 1.0 + 1e-12, 2.0] {
            check_within(&pos, cutoff * f)?;
        }
    }

    #[test]
    fn within_equals_brute_force_with_far_outliers((pos, cutoff) in with_outliers()) {
        check_within(&pos, cutoff)?;
    }

    #[test]
    fn within_equals_brute_force_duplicates((pos, cutoff) in duplicates()) {
        check_within(&pos, cutoff)?;
    }

    #[test]
    fn within_equals_brute_force_degenerate((pos, cutoff) in degenerate()) {
        check_within(&pos, cutoff)?;
    }

    #[test]
    fn within_same_in_pools_of_1_and_4_threads((pos, cutoff) in any_set()) {
        let reference = brute_force_within(&pos, cutoff, keep_some);
        for n in [1, 4] {
            let got = pool(n).install(|| within(&pos, cutoff, keep_some));
            prop_assert_eq!(&got, &reference, "within in a pool of {} threads", n);
            let mut list = VerletList::new(cutoff, 0.1 * cutoff);
            pool(n).install(|| list.update(&pos));
            // Compared as pairs: over zero points the list is never built
            // and keeps its empty default (no row offsets at all).
            prop_assert_eq!(list.list.rows(), pos.len());
            prop_assert_eq!(
                pairs(&list.list.to_csr()),
                pairs(&brute_force_within(&pos, 1.1 * cutoff, |_, _| true)),
                "Verlet list built in a pool of {} threads", n
            );
        }
    }
}

/// Points, cutoff, skin and per-node displacement directions.
fn verlet_case() -> impl Strategy<Value = (Vec<Vec3>, f64, f64, Vec<Vec3>)> {
    // At least one point: a list over zero points is never built (see
    // `verlet_list_over_no_points_is_never_built`).
    any_set()
        .prop_filter("at least one point", |(p, _)| !p.is_empty())
        .prop_flat_map(|(pos, cutoff)| {
            let n = pos.len();
            (
                Just(pos),
                Just(cutoff.max(1e-3)),
                prop_oneof![Just(0.0f64), 0.0f64..1.0, 1.0f64..3.0],
                prop::collection::vec((-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0), n..=n),
            )
                .prop_map(|(p, c, skin_frac, d)| {
                    (p, c, skin_frac * c, d.into_iter().map(v).collect())
                })
        })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]

    /// Displacements below skin/2: no rebuild, and every pair now within
    /// the cutoff is in the list. Then one node moved more than skin/2:
    /// a rebuild, and the list is that of the new positions.
    #[test]
    fn verlet_small_moves_keep_every_pair_large_move_rebuilds(
        (pos0, cutoff, skin, dirs) in verlet_case(),
        frac in 0.0f64..0.999,
        mover in any::<prop::sample::Index>(),
        over in 1.001f64..4.0,
    ) {
        let mut list = VerletList::new(cutoff, skin);
        list.update(&pos0);
        prop_assert_eq!(list.builds, 1);
        prop_assert_eq!(&list.list.to_csr(), &brute_force_within(&pos0, cutoff + skin, |_, _| true));

        // |u| ≤ √3 for u in [-1, 1]³, so |u|·frac·skin/(2√3) < skin/2.
        let step = frac * skin / (2.0 * 3f64.sqrt());
        let pos1: Vec<Vec3> = pos0.iter().zip(&dirs).map(|(p, u)| p + u * step).collect();
        prop_assert!(!list.needs_rebuild(&pos1));
        list.update(&pos1);
        prop_assert_eq!(list.builds, 1, "moves below skin/2 must not rebuild");
        let now = brute_force_within(&pos1, cutoff, |_, _| true);
        for (i, j) in pairs(&now) {
            prop_assert!(
                list.list.row(i).binary_search(&(j as u32)).is_ok(),
                "pair ({}, {}) at {:e} ≤ cutoff {:e} is missing from the list (skin {:e})",
                i, j, (pos1[i] - pos1[j]).norm(), cutoff, skin
            );
        }

        // One node moves more than skin/2 from where the list was built
        // (at least 1e-9 nm when the skin is 0).
        let k = mover.index(pos0.len());
        let dist = (over * 0.5 * skin).max(1e-9 * (1.0 + pos0[k].norm()));
        let mut pos2 = pos1.clone();
        pos2[k] = pos0[k] + Vec3::new(1.0, 2.0, -2.0) / 3.0 * dist;
        prop_assert!(list.needs_rebuild(&pos2));
        list.update(&pos2);
        prop_assert_eq!(list.builds, 2, "a move over skin/2 must rebuild");
        prop_assert_eq!(&list.list.to_csr(), &within(&pos2, cutoff + skin, |_, _| true));
    }

    /// A random walk: at every update the list is rebuilt exactly when some
    /// node has moved more than skin/2 since the last build, and always
    /// holds every pair within the cutoff.
    #[test]
    fn verlet_random_walk_rebuilds_exactly_when_needed(
        (pos0, cutoff, skin, dirs) in verlet_case(),
        steps in prop::collection::vec((0.0f64..0.6, any::<prop::sample::Index>()), 1..12),
    ) {
        let mut list = VerletList::new(cutoff, skin);
        list.update(&pos0);
        let mut built = pos0.clone();
        let mut pos = pos0.clone();
        let mut builds = 1;
        for (s, (amp, who)) in steps.into_iter().enumerate() {
            if pos.is_empty() {
                break;
            }
            // Move a varying subset: every node whose index is ≡ s mod 3,
            // plus one chosen node, by amp·skin along its direction
            // (rotated per step).
            let k = who.index(pos.len());
            for (i, p) in pos.iter_mut().enumerate() {
                if i % 3 == s % 3 || i == k {
                    let u = dirs[(i + s) % dirs.len()];
                    *p += u * (amp * skin.max(1e-6));
                }
            }
            let lim = 0.25 * skin * skin;
            let expect = pos.iter().zip(&built).any(|(p, q)| (p - q).norm_squared() > lim);
            list.update(&pos);
            if expect {
                builds += 1;
                built = pos.clone();
            }
            prop_assert_eq!(list.builds, builds, "step {}: rebuild expected: {}", s, expect);
            let now = brute_force_within(&pos, cutoff, |_, _| true);
            for (i, j) in pairs(&now) {
                prop_assert!(
                    list.list.row(i).binary_search(&(j as u32)).is_ok(),
                    "step {}: pair ({}, {}) within the cutoff is missing", s, i, j
                );
            }
        }
    }
}

// ----------------------------------------------------- fixed edge cases

#[test]
fn empty_and_single_point_sets() {
    for cutoff in [0.0, 1e-9, 1.0] {
        let empty: Vec<Vec3> = Vec::new();
        let got = within(&empty, cutoff, |_, _| true);
        assert_eq!(got.offsets, vec![0]);
        assert!(got.partner.is_empty());
        assert_eq!(got, brute_force_within(&empty, cutoff, |_, _| true));
        let one = vec![Vec3::new(1.0, -2.0, 3.0)];
        assert_eq!(within(&one, cutoff, |_, _| true).offsets, vec![0, 0]);
    }
}

#[test]
fn pairs_at_exactly_the_cutoff_are_included() {
    // Two points 1.5 nm apart along y (exact in binary): included at
    // cutoff 1.5, excluded just below it.
    let pos = vec![Vec3::new(0.0, 0.0, 0.0), Vec3::new(0.0, 1.5, 0.0)];
    assert_eq!(pairs(&within(&pos, 1.5, |_, _| true)), vec![(0, 1), (1, 0)]);
    assert!(pairs(&within(&pos, 1.5 - 1e-12, |_, _| true)).is_empty());
    // A cutoff of zero keeps only exact duplicates.
    let dup = vec![
        Vec3::new(0.25, 0.5, 0.0),
        Vec3::new(0.25, 0.5, 0.0),
        Vec3::new(0.25, 0.5, 1e-100),
    ];
    assert_eq!(
        within(&dup, 0.0, |_, _| true),
        brute_force_within(&dup, 0.0, |_, _| true)
    );
    assert_eq!(pairs(&within(&dup, 0.0, |_, _| true)), vec![(0, 1), (1, 0)]);
}

#[test]
fn verlet_list_with_zero_skin_rebuilds_on_any_move_only() {
    let pos = vec![Vec3::new(0.0, 0.0, 0.0), Vec3::new(0.9, 0.0, 0.0)];
    let mut l = VerletList::new(1.0, 0.0);
    l.update(&pos);
    l.update(&pos);
    assert_eq!(l.builds, 1, "no move, no rebuild");
    let moved = vec![pos[0], Vec3::new(0.9 + 1e-12, 0.0, 0.0)];
    l.update(&moved);
    assert_eq!(l.builds, 2, "any move rebuilds with a zero skin");
    // A list built for a different number of nodes is rebuilt.
    let three = vec![pos[0], pos[1], Vec3::new(5.0, 0.0, 0.0)];
    l.update(&three);
    assert_eq!(l.builds, 3);
    assert_eq!(l.list.rows(), 3);
}

#[test]
fn verlet_list_over_no_points_is_never_built() {
    // `needs_rebuild` compares the stored positions' count with the current
    // one: 0 = 0, so an empty set never triggers the first build. Harmless
    // (there are no rows to read), but `builds` stays 0 and the CSR keeps
    // its default with no row offsets.
    let mut l = VerletList::new(1.0, 0.3);
    l.update(&[]);
    assert_eq!(l.builds, 0);
    assert_eq!(l.list.rows(), 0);
}

#[test]
fn cell_grid_visits_only_the_cells_around_a_point() {
    // Cells one cutoff wide from x = 0: the point at x = 3 is three cells
    // away from the one at 0 and is not visited.
    let pos = vec![Vec3::new(0.0, 0.0, 0.0), Vec3::new(3.0, 0.0, 0.0)];
    let g = neighbors::CellGrid::new(&pos, 1.0);
    let mut seen = Vec::new();
    g.for_each_near(&pos[0], |j| seen.push(j));
    assert_eq!(seen, vec![0]);
}

/// Minimal reproduction of a disagreement between `within` and its
/// oracle. Points x = 0, a = 1 − 2⁻⁵³ (the largest double below 1) and 2,
/// cutoff 1. The computed distance of the last two is fl(2 − a) = 1 exactly
/// (the exact 1 + 2⁻⁵³ is a tie that rounds to even, 1.0), so
/// `brute_force_within` keeps the pair (|d|² = 1 ≤ 1). The grid has cells
/// one cutoff wide from x = 0: a falls in cell floor(a) = 0, x = 2 in cell
/// 2, and the 27-cell stencil of cell 0 does not reach cell 2, so `within`
/// drops the pair. The same happens in 3-D lattices of non-dyadic step
/// (`within_equals_brute_force_on_a_rounded_lattice` finds such sets):
/// cells exactly one cutoff wide leave no margin for rounding.
#[test]
fn cell_grid_misses_a_pair_at_the_cutoff() {
    let a = 1.0 - f64::EPSILON / 2.0;
    let pos = vec![
        Vec3::new(0.0, 0.0, 0.0),
        Vec3::new(a, 0.0, 0.0),
        Vec3::new(2.0, 0.0, 0.0),
    ];
    assert_eq!((pos[2] - pos[1]).norm(), 1.0, "fl(2 - a) = 1 exactly");
    assert_eq!(
        within(&pos, 1.0, |_, _| true),
        brute_force_within(&pos, 1.0, |_, _| true),
        "the pair (1, 2) at computed distance exactly 1 = cutoff"
    );
}

/// The same bug found by `within_equals_brute_force_on_a_rounded_lattice`
/// (shrunk): a lattice of step c = 1.3948777437528914 nm; the points at
/// y = 6.1582924909489964 and 7.553170234701888 are c apart as computed,
/// but (y − y_min)/c is just below 2 for the first (cell 1) and 3 for the
/// second (cell 3).
#[test]
fn cell_grid_misses_a_lattice_pair_at_the_cutoff() {
    let c = 1.3948777437528914;
    let pos = vec![
        Vec3::new(0.0, 3.368537003443214, 0.0),
        Vec3::new(4.184633231258674, 6.1582924909489964, 4.184633231258674),
        Vec3::new(4.184633231258674, 7.553170234701888, 4.184633231258674),
    ];
    assert!(
        (pos[2] - pos[1]).norm() <= c,
        "the pair (1, 2) is within the cutoff as computed"
    );
    assert_eq!(
        within(&pos, c, |_, _| true),
        brute_force_within(&pos, c, |_, _| true)
    );
}

/// A consequence in the model: a block's bonds (all pairs within δ = m ×
/// spacing, src/model/bonds.rs, formed with `within`) depend on where the
/// block sits. Spacing 0.5 nm and m = 3 (δ = 1.5 nm) are exact in binary, so
/// at the origin every pair at exactly δ is found; the same block moved to
/// (1.3, −2.7, 0.1) has coordinates with rounding, and `within` drops some
/// of the pairs at δ (64 bonds of 19 492 when this was written; the
/// brute-force search over the moved block finds the full count).
#[test]
fn block_bonds_do_not_depend_on_where_the_block_sits() {
    let bonds = |origin: [f64; 3]| {
        let scene = Scene::builder("block")
            .material(MaterialSpec::new("m", 1.0, 1000.0))
            .block(BlockSpec::new("b", "m", origin, [8, 8, 8], 0.5))
            .build()
            .expect("a valid scene");
        let model = Model::from_scene(&scene).expect("a model");
        let oracle = brute_force_within(&model.nodes.position, 1.5, |_, _| true);
        (model.bond_count(), oracle.partner.len() / 2)
    };
    let (at_origin, oracle_origin) = bonds([0.0, 0.0, 0.0]);
    assert_eq!(
        at_origin, oracle_origin,
        "exact coordinates: every pair within δ is bonded"
    );
    let (moved, oracle_moved) = bonds([1.3, -2.7, 0.1]);
    assert_eq!(
        oracle_moved, oracle_origin,
        "the oracle finds the same pairs after the move"
    );
    assert_eq!(moved, at_origin, "bonds of the moved block");
}

#[test]
fn huge_extents_with_tiny_cutoffs() {
    // The grid grows its cells (×1.5) until it has at most 2^24 cells;
    // extents far beyond the cutoff must still give the oracle's pairs.
    // 1e6 nm across with cutoff 1e-6: (1e12)³ cells wanted.
    let mut pos = vec![
        Vec3::new(0.0, 0.0, 0.0),
        Vec3::new(5e-7, 0.0, 0.0),
        Vec3::new(1e6, 1e6, 1e6),
        Vec3::new(1e6, 1e6, 1e6 + 1e-6),
        Vec3::new(-3e5, 2e5, 7.0),
    ];
    for k in 0..50 {
        pos.push(Vec3::new(k as f64 * 2e4, -(k as f64) * 1e4, 3.0));
    }
    for cutoff in [1e-6, 1e-3, 1.0, 1e4] {
        assert_eq!(
            within(&pos, cutoff, |_, _| true),
            brute_force_within(&pos, cutoff, |_, _| true),
            "cutoff {cutoff:e}"
        );
    }
}

#[test]
fn extent_beyond_usize_cells_per_axis() {
    // ext/cell = 1e300: the per-axis cell count floor(ext/cell) + 1 does
    // not fit a usize (`as usize` saturates to usize::MAX, + 1 overflows:
    // a panic in debug builds, a wrap to 0 then `.max(1)` in release, which
    // happens to give a valid one-cell axis).
    let pos = vec![
        Vec3::new(0.0, 0.0, 0.0),
        Vec3::new(0.5, 0.0, 0.0),
        Vec3::new(1e300, 0.0, 0.0),
    ];
    assert_eq!(
        within(&pos, 1.0, |_, _| true),
        brute_force_within(&pos, 1.0, |_, _| true)
    );
}
