//! Combinations of regions: difference, union, intersection.

use super::{Aabb, Region, Vec3};

/// `base` minus every region of `holes`: "a cylinder with two holes".
#[derive(Debug)]
pub struct Difference {
    /// The region holes are cut from.
    pub base: Box<dyn Region>,
    /// The regions removed.
    pub holes: Vec<Box<dyn Region>>,
}

impl Difference {
    /// `base` minus `holes`.
    pub fn new(base: Box<dyn Region>, holes: Vec<Box<dyn Region>>) -> Self {
        Difference { base, holes }
    }
}

impl Region for Difference {
    fn contains(&self, p: &Vec3) -> bool {
        self.base.contains(p) && !self.holes.iter().any(|h| h.contains(p))
    }
    fn bounding_box(&self) -> Aabb {
        self.base.bounding_box()
    }
}

/// Points in any member.
#[derive(Debug)]
pub struct Union {
    /// The members.
    pub members: Vec<Box<dyn Region>>,
}

impl Union {
    /// The union of `members` (at least one).
    pub fn new(members: Vec<Box<dyn Region>>) -> Self {
        Union { members }
    }
}

impl Region for Union {
    fn contains(&self, p: &Vec3) -> bool {
        self.members.iter().any(|m| m.contains(p))
    }
    fn bounding_box(&self) -> Aabb {
        let mut it = self.members.iter().map(|m| m.bounding_box());
        let first = it.next().unwrap_or(Aabb {
            min: Vec3::zeros(),
            max: Vec3::zeros(),
        });
        it.fold(first, |a, b| a.union(&b))
    }
}

/// Points in every member.
#[derive(Debug)]
pub struct Intersection {
    /// The members.
    pub members: Vec<Box<dyn Region>>,
}

impl Intersection {
    /// The intersection of `members` (at least one).
    pub fn new(members: Vec<Box<dyn Region>>) -> Self {
        Intersection { members }
    }
}

impl Region for Intersection {
    fn contains(&self, p: &Vec3) -> bool {
        self.members.iter().all(|m| m.contains(p))
    }
    fn bounding_box(&self) -> Aabb {
        let mut it = self.members.iter().map(|m| m.bounding_box());
        let first = it.next().unwrap_or(Aabb {
            min: Vec3::zeros(),
            max: Vec3::zeros(),
        });
        it.fold(first, |a, b| a.intersection(&b))
    }
}
