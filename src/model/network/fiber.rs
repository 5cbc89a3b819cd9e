//! One fiber grown by the algorithm of Bobaru & Silling (their Eq. 1 and
//! its 5 steps).
//!
//! From node p with preferred direction d (unit):
//! 1. draw r, a 3-D standard normal, and set d_new = d + σ' r (Eq. 1, with
//!    σ' = σ at the first draw);
//! 2. rescale d_new to the node spacing δ: d_new ← δ d_new/|d_new| (the
//!    paper prints `/‖d‖`, a typo: the segment must have length δ);
//! 3. q = p + d_new; if q is inside the fiber's domain it is the next node;
//! 4. otherwise redraw r with σ' ← max(σ' − β, 0) (step 5).
//!
//! Decisions where the paper is silent:
//! - σ' starts again from σ at every node (the reduction is a local search
//!   aid, not a change of the family's waviness).
//! - When σ' has reached 0 the draw is deterministic (q = p + δ d); if that
//!   point is outside, no later draw can differ, so the fiber stops there.
//!   With β = 0, at most `max_attempts` draws are made per node. Either way
//!   the fiber ends with fewer nodes and is counted as cut short (a fiber
//!   that reaches the far side of its domain stops there): never an endless
//!   loop.
//! - With `when_blocked = "random_direction"` a blocked fiber first tries up
//!   to `max_attempts` uniformly random directions before it stops.
//! - A draw with |d_new| < 1e-12 (possible only for σ' ≥ 1) has no
//!   direction and is redrawn without reducing σ'.
//! - In `previous` mode d is the last segment's direction; the first
//!   segment uses the family's `direction` or a uniformly random one.
//! - A family without a preferred direction (`direction =
//!   "isotropic_in_plane"` or `"isotropic"`, [`MeanDirection`]) draws each
//!   fiber's d once, from the fiber's own stream after its seed point,
//!   then grows the fiber around it as above; a family with a vector
//!   draws nothing more, so its streams and nodes are unchanged.

use crate::base::geometry::{random_unit_vector, standard_normal3, Region, Vec3};
use crate::input::scene::{DirectionMode, WhenBlocked};
use rand::RngExt;
use rand_chacha::ChaCha8Rng;

/// How each fiber of a family gets its preferred (mean) direction d.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum MeanDirection {
    /// The family's d for every fiber (none: `previous` mode with a random
    /// first segment); nothing is drawn.
    Family(Option<Vec3>),
    /// d = cos θ e1 + sin θ e2 with θ uniform in [0, 2π): uniform in angle
    /// in the plane spanned by the orthonormal e1, e2.
    InPlane {
        /// Where θ = 0.
        e1: Vec3,
        /// Where θ = π/2 (n × e1 for the plane's unit normal n).
        e2: Vec3,
    },
    /// d uniform on the unit sphere.
    Sphere,
}

impl MeanDirection {
    /// Uniform in the plane normal to `normal` (need not be unit). e1 is
    /// the coordinate axis least aligned with n (the first of equals),
    /// projected into the plane and normalised; e2 = n × e1. For n = z:
    /// e1 = x, e2 = y, θ the angle from x in the x–y plane.
    pub fn in_plane(normal: Vec3) -> MeanDirection {
        let n = normal.normalize();
        let k = (0..3)
            .min_by(|&a, &b| n[a].abs().total_cmp(&n[b].abs()))
            .expect("three axes");
        let mut a = Vec3::zeros();
        a[k] = 1.0;
        let e1 = (a - n * a.dot(&n)).normalize();
        MeanDirection::InPlane {
            e1,
            e2: n.cross(&e1),
        }
    }

    /// One fiber's d, drawn from its own stream `rng` (two uniform draws),
    /// or the family's without touching the stream.
    pub fn draw(&self, rng: &mut ChaCha8Rng) -> Option<Vec3> {
        use std::f64::consts::TAU;
        match *self {
            MeanDirection::Family(d) => d,
            MeanDirection::InPlane { e1, e2 } => {
                let theta = TAU * rng.random::<f64>();
                Some(e1 * theta.cos() + e2 * theta.sin())
            }
            // Archimedes' hat-box theorem: the unit sphere's zone between
            // heights z and z + h has area 2πh, so z uniform in [-1, 1] and
            // φ uniform in [0, 2π) give a uniform point on S² (Weisstein,
            // "Sphere Point Picking", MathWorld).
            MeanDirection::Sphere => {
                let z = 2.0 * rng.random::<f64>() - 1.0;
                let phi = TAU * rng.random::<f64>();
                let r = (1.0 - z * z).max(0.0).sqrt();
                Some(Vec3::new(r * phi.cos(), r * phi.sin(), z))
            }
        }
    }
}

/// Parameters of the walk.
#[derive(Clone, Debug)]
pub struct FiberParams {
    /// Nodes wanted.
    pub nodes: usize,
    /// Node spacing δ, nm.
    pub spacing: f64,
    /// Waviness σ.
    pub sigma: f64,
    /// σ decrement β per rejected draw.
    pub beta: f64,
    /// Draws per node before the fiber stops.
    pub max_attempts: usize,
    /// Fixed direction or previous segment.
    pub mode: DirectionMode,
    /// Behaviour once the σ schedule is exhausted.
    pub when_blocked: WhenBlocked,
    /// Preferred (unit) direction, or first direction in `previous` mode.
    pub direction: Option<Vec3>,
}

/// Result of growing one fiber.
#[derive(Clone, Debug, PartialEq)]
pub struct FiberGrowth {
    /// Node positions, nm, from the seed on.
    pub points: Vec<Vec3>,
    /// Whether the fiber stopped before `nodes` nodes.
    pub cut_short: bool,
    /// Draws that were rejected (outside the domain).
    pub rejected_draws: usize,
}

/// Grows one fiber from `seed` inside `domain` (the seed must be inside).
pub fn grow_fiber(
    p: &FiberParams,
    seed: Vec3,
    domain: &dyn Region,
    rng: &mut ChaCha8Rng,
) -> FiberGrowth {
    let mut points = Vec::with_capacity(p.nodes);
    points.push(seed);
    let mut rejected = 0;
    let mut prev_dir = match (p.mode, p.direction) {
        (_, Some(d)) => d,
        (DirectionMode::Previous, None) => random_unit_vector(rng),
        (DirectionMode::Fixed, None) => Vec3::x(), // validated away; a defined fallback
    };
    let mut cut_short = false;
    while points.len() < p.nodes {
        let d = match p.mode {
            DirectionMode::Fixed => p.direction.unwrap_or(prev_dir),
            DirectionMode::Previous => prev_dir,
        };
        let here = *points.last().expect("a seed is there");
        let mut placed = perturbed_step(p, d, here, domain, rng, &mut rejected);
        if placed.is_none() && p.when_blocked == WhenBlocked::RandomDirection {
            placed = random_step(p, here, domain, rng, &mut rejected);
        }
        match placed {
            Some((q, dir)) => {
                points.push(q);
                prev_dir = dir;
            }
            None => {
                cut_short = true;
                break;
            }
        }
    }
    FiberGrowth {
        points,
        cut_short,
        rejected_draws: rejected,
    }
}

/// The next point from `here` along `d` perturbed by Eq. (1), retried
/// with σ lowered by β after each draw outside the domain, for at most
/// `max_attempts` draws: (point, unit direction), or none. Each draw
/// outside counts in `rejected`.
fn perturbed_step(
    p: &FiberParams,
    d: Vec3,
    here: Vec3,
    domain: &dyn Region,
    rng: &mut ChaCha8Rng,
    rejected: &mut usize,
) -> Option<(Vec3, Vec3)> {
    let mut s = p.sigma;
    let mut attempts = 0;
    while attempts < p.max_attempts {
        attempts += 1;
        // Eq. (1): d_new = d/|d| + σ r
        let u = d + standard_normal3(rng) * s;
        let n = u.norm();
        if n < 1e-12 {
            continue;
        }
        // Step 3: rescale to the spacing δ; step 4: next point.
        let dir = u / n;
        let q = here + dir * p.spacing;
        if domain.contains(&q) {
            return Some((q, dir));
        }
        *rejected += 1;
        if s == 0.0 {
            return None; // deterministic draw failed: no later draw differs
        }
        // Step 5: σ ← σ − β
        s = (s - p.beta).max(0.0);
    }
    None
}

/// The next point from `here` in a uniformly random direction, for at
/// most `max_attempts` draws: (point, unit direction), or none. Each draw
/// outside the domain counts in `rejected`.
fn random_step(
    p: &FiberParams,
    here: Vec3,
    domain: &dyn Region,
    rng: &mut ChaCha8Rng,
    rejected: &mut usize,
) -> Option<(Vec3, Vec3)> {
    for _ in 0..p.max_attempts {
        let dir = random_unit_vector(rng);
        let q = here + dir * p.spacing;
        if domain.contains(&q) {
            return Some((q, dir));
        }
        *rejected += 1;
    }
    None
}
