//! Primitive shapes: axis-aligned box and cylinder of any axis.

use super::{Aabb, Region, Vec3};
use rand::RngExt;
use rand_chacha::ChaCha8Rng;

/// An axis-aligned box `[min, max]`, nm.
#[derive(Clone, Debug, PartialEq)]
pub struct BoxRegion {
    /// Lower corner, nm.
    pub min: Vec3,
    /// Upper corner, nm.
    pub max: Vec3,
}

impl BoxRegion {
    /// A box from its corners (the caller checks `min < max`).
    pub fn new(min: Vec3, max: Vec3) -> Self {
        BoxRegion { min, max }
    }
}

impl Region for BoxRegion {
    fn contains(&self, p: &Vec3) -> bool {
        self.bounding_box().contains(p)
    }
    fn bounding_box(&self) -> Aabb {
        Aabb {
            min: self.min,
            max: self.max,
        }
    }
    fn volume(&self) -> f64 {
        self.bounding_box().volume()
    }
    fn sample_uniform(&self, rng: &mut ChaCha8Rng) -> Option<Vec3> {
        if self.volume() == 0.0 {
            return None;
        }
        let e = self.max - self.min;
        let u: [f64; 3] = [rng.random(), rng.random(), rng.random()];
        Some(self.min + Vec3::new(u[0] * e.x, u[1] * e.y, u[2] * e.z))
    }
}

/// A solid circular cylinder: base centre, unit axis, radius and height, nm.
/// It holds the points `base + t·axis + r` with `0 ≤ t ≤ height`,
/// `r ⟂ axis`, `|r| ≤ radius`.
#[derive(Clone, Debug, PartialEq)]
pub struct Cylinder {
    /// Centre of the base disc, nm.
    pub base: Vec3,
    /// Unit vector along the axis.
    pub axis: Vec3,
    /// Radius, nm.
    pub radius: f64,
    /// Height along the axis, nm.
    pub height: f64,
}

impl Cylinder {
    /// A cylinder; `axis` is normalised here (the caller checks it is not zero).
    pub fn new(base: Vec3, axis: Vec3, radius: f64, height: f64) -> Self {
        Cylinder {
            base,
            axis: axis.normalize(),
            radius,
            height,
        }
    }
}

impl Region for Cylinder {
    fn contains(&self, p: &Vec3) -> bool {
        let d = p - self.base;
        let t = d.dot(&self.axis);
        if t < 0.0 || t > self.height {
            return false;
        }
        let radial2 = d.norm_squared() - t * t;
        radial2 <= self.radius * self.radius
    }
    fn bounding_box(&self) -> Aabb {
        // Extent of a disc of radius r with normal a along coordinate i:
        // r·sqrt(1 − a_i²).
        let top = self.base + self.axis * self.height;
        let mut min = self.base.inf(&top);
        let mut max = self.base.sup(&top);
        for i in 0..3 {
            let e = self.radius * (1.0 - self.axis[i] * self.axis[i]).max(0.0).sqrt();
            min[i] -= e;
            max[i] += e;
        }
        Aabb { min, max }
    }
    fn volume(&self) -> f64 {
        // V = π r² h
        std::f64::consts::PI * self.radius * self.radius * self.height
    }
}
