//! Regions of space: the shapes that hold fibers and seed points.
//!
//! A region is anything that implements [`Region`]: it says whether a point
//! is inside, gives a bounding box, and can draw seed points from a uniform
//! or a normal distribution restricted to itself. Generic code (fiber
//! generation, node selection for boundary conditions) only sees the trait,
//! so a new shape is a new type (the Rust counterpart of the paper's
//! `classBox` run-time polymorphism). Shapes: [`BoxRegion`],
//! [`Cylinder`] (any axis) and the combinations [`Difference`], [`Union`],
//! [`Intersection`]; "a cylinder minus two holes" is one [`Difference`].
//! All lengths are in nm.

mod csg;
mod shapes;

pub use csg::{Difference, Intersection, Union};
pub use shapes::{BoxRegion, Cylinder};

use rand::RngExt;
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

/// A 3-vector of f64 (positions in nm, directions, velocities).
pub type Vec3 = nalgebra::Vector3<f64>;

/// Attempts a rejection sampler makes before it gives up.
pub const MAX_SAMPLE_TRIES: usize = 100_000;

/// An axis-aligned bounding box, nm.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    /// Lower corner, nm.
    pub min: Vec3,
    /// Upper corner, nm.
    pub max: Vec3,
}

impl Aabb {
    /// The box's edge lengths, nm.
    pub fn extent(&self) -> Vec3 {
        self.max - self.min
    }
    /// The box's centre, nm.
    pub fn center(&self) -> Vec3 {
        (self.min + self.max) * 0.5
    }
    /// Volume, nm³ (zero for an inverted box).
    pub fn volume(&self) -> f64 {
        let e = self.extent();
        if e.x <= 0.0 || e.y <= 0.0 || e.z <= 0.0 {
            0.0
        } else {
            e.x * e.y * e.z
        }
    }
    /// Smallest box holding both.
    pub fn union(&self, o: &Aabb) -> Aabb {
        Aabb {
            min: self.min.inf(&o.min),
            max: self.max.sup(&o.max),
        }
    }
    /// Overlap of both (possibly inverted, i.e. empty).
    pub fn intersection(&self, o: &Aabb) -> Aabb {
        Aabb {
            min: self.min.sup(&o.min),
            max: self.max.inf(&o.max),
        }
    }
    /// Whether `p` lies in the closed box.
    pub fn contains(&self, p: &Vec3) -> bool {
        (0..3).all(|i| p[i] >= self.min[i] && p[i] <= self.max[i])
    }
}

/// A region of space. Implementors need only `contains` and `bounding_box`;
/// volume and sampling have generic defaults that shapes may specialise.
pub trait Region: Send + Sync + std::fmt::Debug {
    /// Whether `p` (nm) is inside the closed region.
    fn contains(&self, p: &Vec3) -> bool;

    /// A box that holds the whole region.
    fn bounding_box(&self) -> Aabb;

    /// Volume, nm³. The default integrates `contains` with the midpoint rule
    /// on a 96³ grid over the bounding box (deterministic; relative error of
    /// order 1/96 of the surface-to-volume ratio times the cell size).
    fn volume(&self) -> f64 {
        grid_volume(self, 96)
    }

    /// A point drawn uniformly from the region, by rejection from the
    /// bounding box; `None` after [`MAX_SAMPLE_TRIES`] misses (an empty or
    /// vanishingly thin region).
    fn sample_uniform(&self, rng: &mut ChaCha8Rng) -> Option<Vec3> {
        let bb = self.bounding_box();
        let e = bb.extent();
        for _ in 0..MAX_SAMPLE_TRIES {
            let u: [f64; 3] = [rng.random(), rng.random(), rng.random()];
            let p = bb.min + Vec3::new(u[0] * e.x, u[1] * e.y, u[2] * e.z);
            if self.contains(&p) {
                return Some(p);
            }
        }
        None
    }

    /// A point drawn from the normal distribution N(mean, diag(std²))
    /// restricted to the region (rejection: draws outside are redrawn);
    /// `None` after [`MAX_SAMPLE_TRIES`] misses.
    fn sample_normal(&self, mean: &Vec3, std: &Vec3, rng: &mut ChaCha8Rng) -> Option<Vec3> {
        for _ in 0..MAX_SAMPLE_TRIES {
            let p = mean + std.component_mul(&standard_normal3(rng));
            if self.contains(&p) {
                return Some(p);
            }
        }
        None
    }
}

/// A vector of three independent standard normal draws.
pub fn standard_normal3(rng: &mut ChaCha8Rng) -> Vec3 {
    Vec3::new(
        rng.sample(StandardNormal),
        rng.sample(StandardNormal),
        rng.sample(StandardNormal),
    )
}

/// A direction drawn uniformly on the unit sphere (a normalised 3-D
/// standard normal; redrawn in the measure-zero case of a tiny vector).
pub fn random_unit_vector(rng: &mut ChaCha8Rng) -> Vec3 {
    loop {
        let v = standard_normal3(rng);
        let n = v.norm();
        if n > 1e-9 {
            return v / n;
        }
    }
}

/// Midpoint-rule volume of a region on an `n`³ grid over its bounding box.
pub fn grid_volume<R: Region + ?Sized>(region: &R, n: usize) -> f64 {
    let bb = region.bounding_box();
    let full = bb.volume();
    if full == 0.0 {
        return 0.0;
    }
    let e = bb.extent();
    let h = Vec3::new(e.x / n as f64, e.y / n as f64, e.z / n as f64);
    let mut inside = 0usize;
    for i in 0..n {
        for j in 0..n {
            for k in 0..n {
                let p = bb.min
                    + Vec3::new(
                        (i as f64 + 0.5) * h.x,
                        (j as f64 + 0.5) * h.y,
                        (k as f64 + 0.5) * h.z,
                    );
                if region.contains(&p) {
                    inside += 1;
                }
            }
        }
    }
    full * inside as f64 / (n * n * n) as f64
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn box_volume_and_contains() {
        let b = BoxRegion::new(Vec3::new(0.0, 0.0, 0.0), Vec3::new(2.0, 3.0, 4.0));
        assert_eq!(b.volume(), 24.0);
        assert!(b.contains(&Vec3::new(1.0, 1.0, 1.0)));
        assert!(b.contains(&Vec3::new(2.0, 3.0, 4.0)));
        assert!(!b.contains(&Vec3::new(2.0001, 1.0, 1.0)));
    }

    #[test]
    fn cylinder_any_axis() {
        let c = Cylinder::new(Vec3::zeros(), Vec3::new(1.0, 1.0, 0.0), 1.0, 10.0);
        let a = Vec3::new(1.0, 1.0, 0.0).normalize();
        assert!(c.contains(&(a * 5.0)));
        assert!(!c.contains(&(a * 10.5)));
        assert!(!c.contains(&(a * -0.1)));
        assert!(c.contains(&(a * 5.0 + Vec3::new(0.0, 0.0, 0.99))));
        assert!(!c.contains(&(a * 5.0 + Vec3::new(0.0, 0.0, 1.01))));
        let exact = std::f64::consts::PI * 10.0;
        assert!((c.volume() - exact).abs() < 1e-12 * exact);
        // The generic grid estimate agrees with the exact value.
        assert!((grid_volume(&c, 96) - exact).abs() < 0.02 * exact);
        // The bounding box holds sampled points.
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        for _ in 0..1000 {
            let p = c.sample_uniform(&mut rng).unwrap();
            assert!(c.contains(&p) && c.bounding_box().contains(&p));
        }
    }

    #[test]
    fn difference_of_cylinders() {
        let outer = Cylinder::new(Vec3::zeros(), Vec3::z(), 24.0, 20.0);
        let h1 = Cylinder::new(Vec3::new(-9.0, 0.0, -1.0), Vec3::z(), 4.0, 22.0);
        let h2 = Cylinder::new(Vec3::new(9.0, 0.0, -1.0), Vec3::z(), 4.0, 22.0);
        let d = Difference::new(Box::new(outer), vec![Box::new(h1), Box::new(h2)]);
        assert!(!d.contains(&Vec3::new(-9.0, 0.0, 5.0)));
        assert!(d.contains(&Vec3::new(0.0, 0.0, 5.0)));
        let exact = std::f64::consts::PI * (576.0 - 32.0) * 20.0;
        assert!((d.volume() - exact).abs() < 0.01 * exact, "{}", d.volume());
    }

    #[test]
    fn union_and_intersection() {
        let a = BoxRegion::new(Vec3::zeros(), Vec3::new(2.0, 1.0, 1.0));
        let b = BoxRegion::new(Vec3::new(1.0, 0.0, 0.0), Vec3::new(3.0, 1.0, 1.0));
        let u = Union::new(vec![Box::new(a.clone()), Box::new(b.clone())]);
        let i = Intersection::new(vec![Box::new(a), Box::new(b)]);
        assert!((u.volume() - 3.0).abs() < 0.05);
        assert!((i.volume() - 1.0).abs() < 0.05);
        assert!(i.contains(&Vec3::new(1.5, 0.5, 0.5)));
        assert!(!i.contains(&Vec3::new(0.5, 0.5, 0.5)));
    }

    #[test]
    fn empty_region_samples_none() {
        let a = BoxRegion::new(Vec3::zeros(), Vec3::new(1.0, 1.0, 1.0));
        let b = BoxRegion::new(Vec3::new(5.0, 5.0, 5.0), Vec3::new(6.0, 6.0, 6.0));
        let i = Intersection::new(vec![Box::new(a), Box::new(b)]);
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        assert_eq!(i.volume(), 0.0);
        assert!(i.sample_uniform(&mut rng).is_none());
    }
}
