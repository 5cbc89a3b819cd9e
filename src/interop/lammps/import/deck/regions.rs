//! Regions: the `region` command (block, cylinder, sphere, cone, prism,
//! plane, union, intersect; `side`, `units`, INF and EDGE), LAMMPS's
//! match and extent of each (src/region*.cpp), and `create_box` on any
//! region with a bounding box. Lengths are in the deck's length unit.

use super::{axis_of, int, invalid, num, show, Deck, Refusal, Step, MAX_ATOM_TYPES};

/// LAMMPS's INF of block, cylinder and cone (src/region_block.cpp BIG).
pub const BIG: f64 = 1.0e20;
/// LAMMPS's INF of a prism (src/region_prism.cpp BIG).
pub const BIG_PRISM: f64 = 1.0e200;
/// SMALL of src/domain.cpp: an `s` face widens the box by this × its length.
pub const SHRINK_SMALL: f64 = 1.0e-4;

/// A LAMMPS region: a shape and its side.
#[derive(Clone, Debug, PartialEq)]
pub struct Region {
    /// The shape.
    pub shape: Shape,
    /// `side in` (the default): the inside and its surface; `side out`:
    /// strictly outside.
    pub interior: bool,
}

/// The shape of a region, in the deck's length unit.
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    /// `block xlo xhi ylo yhi zlo zhi`.
    Block {
        /// Lower corner.
        lo: [f64; 3],
        /// Upper corner.
        hi: [f64; 3],
    },
    /// `cylinder dim c1 c2 radius lo hi`.
    Cylinder(CylinderRegion),
    /// `sphere x y z radius`.
    Sphere {
        /// Centre.
        centre: [f64; 3],
        /// Radius.
        radius: f64,
    },
    /// `cone dim c1 c2 radlo radhi lo hi`.
    Cone {
        /// The axis, its centre and extent (radius: the larger end's).
        axis: CylinderRegion,
        /// Radius at `lo` and at `hi`.
        radii: [f64; 2],
    },
    /// `prism xlo xhi ylo yhi zlo zhi xy xz yz`.
    Prism {
        /// xlo, ylo, zlo.
        lo: [f64; 3],
        /// xhi, yhi, zhi.
        hi: [f64; 3],
        /// Tilts xy, xz, yz.
        tilt: [f64; 3],
    },
    /// `plane px py pz nx ny nz`: the side the unit normal points to.
    Plane {
        /// A point of the plane.
        point: [f64; 3],
        /// Unit normal.
        normal: [f64; 3],
    },
    /// `union N ids`: in any of them (each with its own side).
    Union(Vec<Region>),
    /// `intersect N ids`: in all of them.
    Intersect(Vec<Region>),
}

/// A LAMMPS cylinder region.
#[derive(Clone, Debug, PartialEq)]
pub struct CylinderRegion {
    /// Axis (0, 1, 2).
    pub axis: usize,
    /// The two other coordinates of the axis, in axis order.
    pub centre: [f64; 2],
    /// Radius.
    pub radius: f64,
    /// Extent along the axis.
    pub lo: f64,
    /// Extent along the axis.
    pub hi: f64,
}

impl CylinderRegion {
    /// Distance from the axis, as LAMMPS (sqrt of the squares).
    fn dist(&self, x: [f64; 3]) -> f64 {
        let (a, b) = other_axes(self.axis);
        let (d1, d2) = (x[a] - self.centre[0], x[b] - self.centre[1]);
        (d1 * d1 + d2 * d2).sqrt()
    }

    /// The bounding box of the cylinder (the radius about the axis).
    fn extent(&self) -> ([f64; 3], [f64; 3]) {
        let (a, b) = other_axes(self.axis);
        let (mut l, mut h) = ([0.0; 3], [0.0; 3]);
        (l[a], h[a]) = (self.centre[0] - self.radius, self.centre[0] + self.radius);
        (l[b], h[b]) = (self.centre[1] - self.radius, self.centre[1] + self.radius);
        (l[self.axis], h[self.axis]) = (self.lo, self.hi);
        (l, h)
    }
}

impl Shape {
    /// LAMMPS's `inside` of each style (src/region_*.cpp): the surface
    /// counts as inside.
    fn inside(&self, x: [f64; 3]) -> bool {
        match self {
            Shape::Block { lo, hi } => (0..3).all(|k| x[k] >= lo[k] && x[k] <= hi[k]),
            Shape::Cylinder(c) => c.dist(x) <= c.radius && x[c.axis] >= c.lo && x[c.axis] <= c.hi,
            Shape::Sphere { centre, radius } => {
                let d = [x[0] - centre[0], x[1] - centre[1], x[2] - centre[2]];
                (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt() <= *radius
            }
            Shape::Cone { axis: c, radii } => {
                let t = x[c.axis];
                // src/region_cone.cpp: the radius grows linearly lo → hi.
                let r = radii[0] + (t - c.lo) * (radii[1] - radii[0]) / (c.hi - c.lo);
                c.dist(x) <= r && t >= c.lo && t <= c.hi
            }
            Shape::Prism { lo, hi, tilt } => prism_inside(*lo, *hi, *tilt, x),
            Shape::Plane { point, normal } => {
                let d: f64 = (0..3).map(|k| (x[k] - point[k]) * normal[k]).sum();
                d >= 0.0
            }
            Shape::Union(rs) => rs.iter().any(|r| r.inside(x)),
            Shape::Intersect(rs) => rs.iter().all(|r| r.inside(x)),
        }
    }
}

/// src/region_prism.cpp inside: tilt coordinates a, b, c = h⁻¹(x − lo)
/// in [0, 1], with h the upper-triangular matrix of the edge vectors.
fn prism_inside(lo: [f64; 3], hi: [f64; 3], tilt: [f64; 3], x: [f64; 3]) -> bool {
    let h00 = hi[0] - lo[0];
    let h11 = hi[1] - lo[1];
    let h22 = hi[2] - lo[2];
    let (h01, h02, h12) = (tilt[0], tilt[1], tilt[2]);
    let i00 = 1.0 / h00;
    let i01 = -h01 / (h00 * h11);
    let i02 = (h01 * h12 - h02 * h11) / (h00 * h11 * h22);
    let i11 = 1.0 / h11;
    let i12 = -h12 / (h11 * h22);
    let i22 = 1.0 / h22;
    let a = i00 * (x[0] - lo[0]) + i01 * (x[1] - lo[1]) + i02 * (x[2] - lo[2]);
    let b = i11 * (x[1] - lo[1]) + i12 * (x[2] - lo[2]);
    let c = i22 * (x[2] - lo[2]);
    let unit = |v: f64| (0.0..=1.0).contains(&v);
    unit(a) && unit(b) && unit(c)
}

impl Region {
    /// LAMMPS's Region::match: inside (or on the surface) for `side in`,
    /// strictly outside for `side out`.
    pub fn inside(&self, x: [f64; 3]) -> bool {
        self.shape.inside(x) == self.interior
    }

    /// LAMMPS's extent (bboxflag, extent_*): the bounding box of a
    /// `side in` region of a style that has one (src/region_*.cpp); None
    /// for `side out`, a plane, and a union with a member without one.
    /// An intersection's is that of its members that have one.
    pub fn extent(&self) -> Option<([f64; 3], [f64; 3])> {
        if !self.interior {
            return None;
        }
        match &self.shape {
            Shape::Block { lo, hi } => Some((*lo, *hi)),
            Shape::Cylinder(c) => Some(c.extent()),
            Shape::Cone { axis, .. } => Some(axis.extent()),
            Shape::Sphere { centre, radius } => Some((
                [centre[0] - radius, centre[1] - radius, centre[2] - radius],
                [centre[0] + radius, centre[1] + radius, centre[2] + radius],
            )),
            Shape::Prism { lo, hi, tilt } => {
                // src/region_prism.cpp: x extent with xy, then xz.
                let xlo = lo[0].min(lo[0] + tilt[0]);
                let xhi = hi[0].max(hi[0] + tilt[0]);
                Some((
                    [xlo.min(xlo + tilt[1]), lo[1].min(lo[1] + tilt[2]), lo[2]],
                    [xhi.max(xhi + tilt[1]), hi[1].max(hi[1] + tilt[2]), hi[2]],
                ))
            }
            Shape::Plane { .. } => None,
            Shape::Union(rs) => {
                let (mut lo, mut hi) = ([BIG; 3], [-BIG; 3]);
                for r in rs {
                    let (l, h) = r.extent()?;
                    for k in 0..3 {
                        lo[k] = lo[k].min(l[k]);
                        hi[k] = hi[k].max(h[k]);
                    }
                }
                Some((lo, hi))
            }
            Shape::Intersect(rs) => {
                let mut it = rs.iter().filter_map(Region::extent);
                let (mut lo, mut hi) = it.next()?;
                for (l, h) in it {
                    for k in 0..3 {
                        lo[k] = lo[k].max(l[k]);
                        hi[k] = hi[k].min(h[k]);
                    }
                }
                Some((lo, hi))
            }
        }
    }
}

/// The two axes other than `axis`, in order (LAMMPS's c1, c2).
pub fn other_axes(axis: usize) -> (usize, usize) {
    match axis {
        0 => (1, 2),
        1 => (0, 2),
        _ => (0, 1),
    }
}

/// The options of a region (src/region.cpp options): side and the
/// per-axis scale; move, rotate and open refused by name.
fn options(d: &Deck, kw: &[String]) -> Result<(bool, [f64; 3]), Refusal> {
    let mut interior = true;
    let mut lattice = true;
    let mut k = 0;
    while k < kw.len() {
        let v = kw.get(k + 1).map(String::as_str);
        match (kw[k].as_str(), v) {
            ("units", Some("box")) => lattice = false,
            ("units", Some("lattice")) => lattice = true,
            ("side", Some("in")) => interior = true,
            ("side", Some("out")) => interior = false,
            ("move" | "rotate", _) => {
                return Err(format!(
                    "region keyword `{}`: a moving region is not imported (perinet's regions are fixed)",
                    kw[k]
                )
                .into())
            }
            ("open", _) => {
                return Err("region keyword `open`: an open face only changes wall contacts (fix wall/region), which perinet has not".into())
            }
            (key, _) => return invalid(format!("region keyword `{key}` with `{}`", v.unwrap_or(""))),
        }
        k += 2;
    }
    let scale = if lattice {
        d.lattice_spec.spacing
    } else {
        [1.0; 3]
    };
    Ok((interior, scale))
}

impl Deck {
    /// A region bound: a number (scaled), INF (±`big`), or EDGE (the
    /// box's); INF and EDGE need the box, as LAMMPS.
    fn bound(
        &self,
        w: &[String],
        k: usize,
        axis: usize,
        hi: bool,
        scale: f64,
        big: f64,
    ) -> Result<f64, Refusal> {
        match w.get(k).map(String::as_str) {
            Some(s @ ("INF" | "EDGE")) => {
                let Some((lo, up)) = self.sim_box else {
                    return invalid(format!("{s} before the box exists (LAMMPS refuses it too)"));
                };
                Ok(match (s, hi) {
                    ("INF", false) => -big,
                    ("INF", true) => big,
                    (_, false) => lo[axis],
                    _ => up[axis],
                })
            }
            _ => Ok(num(w, k, "a region bound").map_err(Refusal::Invalid)? * scale),
        }
    }

    /// `region ID STYLE ARGS [side in|out] [units box|lattice]`, kept by id.
    pub(super) fn region(&mut self, w: &[String]) -> Step {
        let id = w.get(1).ok_or("the region id is missing")?.clone();
        if self.regions.contains_key(&id) {
            return invalid(format!(
                "region `{id}` exists already (LAMMPS refuses it too)"
            ));
        }
        let style = w.get(2).map(String::as_str).unwrap_or("");
        let nargs = match style {
            "block" | "cylinder" => 6,
            "sphere" => 4,
            "cone" => 7,
            "prism" => 9,
            "plane" => 6,
            "union" | "intersect" => {
                (int(w, 3, "the number of regions")? as usize).saturating_add(1)
            }
            s => {
                return Err(format!(
                    "region style `{s}`: block, cylinder, sphere, cone, prism, plane, union and intersect are imported"
                )
                .into())
            }
        };
        if w.len() < nargs.saturating_add(3) {
            return invalid(format!("region {style} needs {nargs} values"));
        }
        let (interior, s) = options(self, &w[3 + nargs..])?;
        let shape = match style {
            "block" => self.block(w, s)?,
            "cylinder" | "cone" => self.round(w, s, style == "cone")?,
            "sphere" => {
                let c = [
                    num_at(w, 3, s[0])?,
                    num_at(w, 4, s[1])?,
                    num_at(w, 5, s[2])?,
                ];
                let radius = num_at(w, 6, s[0])?;
                if radius < 0.0 {
                    return invalid(format!(
                        "radius {} must be zero or positive (LAMMPS refuses it too)",
                        show(radius)
                    ));
                }
                Shape::Sphere { centre: c, radius }
            }
            "prism" => self.prism(w, s)?,
            "plane" => plane(w, s)?,
            _ => self.combination(w, style == "union")?,
        };
        self.regions.insert(id, Region { shape, interior });
        Ok(())
    }

    /// The block of `region ID block xlo xhi ylo yhi zlo zhi`; a lower
    /// bound above its upper one is invalid.
    fn block(&self, w: &[String], s: [f64; 3]) -> Result<Shape, Refusal> {
        let (mut lo, mut hi) = ([0.0; 3], [0.0; 3]);
        for k in 0..3 {
            lo[k] = self.bound(w, 3 + 2 * k, k, false, s[k], BIG)?;
            hi[k] = self.bound(w, 4 + 2 * k, k, true, s[k], BIG)?;
            if lo[k] > hi[k] {
                let ax = ["x", "y", "z"][k];
                return invalid(format!(
                    "{ax}lo = {} is above {ax}hi = {} (LAMMPS refuses it too)",
                    show(lo[k]),
                    show(hi[k])
                ));
            }
        }
        Ok(Shape::Block { lo, hi })
    }

    /// A cylinder (`dim c1 c2 R lo hi`) or a cone (`dim c1 c2 Rlo Rhi lo
    /// hi`), scaled as src/region_cylinder.cpp and src/region_cone.cpp:
    /// c1, c2 by their axes' spacings, radii by y's for axis x, else x's.
    fn round(&self, w: &[String], s: [f64; 3], cone: bool) -> Result<Shape, Refusal> {
        let axis = axis_of(&w[3]).map_err(Refusal::Invalid)?;
        let (a, b) = other_axes(axis);
        let rs = if axis == 0 { s[1] } else { s[0] };
        let centre = [num_at(w, 4, s[a])?, num_at(w, 5, s[b])?];
        let r0 = num_at(w, 6, rs)?;
        let r1 = if cone { num_at(w, 7, rs)? } else { r0 };
        let e = if cone { 8 } else { 7 };
        let lo = self.bound(w, e, axis, false, s[axis], BIG)?;
        let hi = self.bound(w, e + 1, axis, true, s[axis], BIG)?;
        let radius = r0.max(r1);
        let c = CylinderRegion {
            axis,
            centre,
            radius,
            lo,
            hi,
        };
        if !cone {
            if radius <= 0.0 {
                return invalid(format!(
                    "cylinder radius {} must be positive (LAMMPS refuses it too)",
                    show(radius)
                ));
            }
            return Ok(Shape::Cylinder(c));
        }
        if r0 < 0.0 || r1 < 0.0 || (r0 == 0.0 && r1 == 0.0) || lo == hi {
            return invalid(format!(
                "cone radii {} and {} must be non-negative, not both zero, and lo {} differ from hi {} (LAMMPS refuses it too)",
                show(r0),
                show(r1),
                show(lo),
                show(hi)
            ));
        }
        Ok(Shape::Cone {
            axis: c,
            radii: [r0, r1],
        })
    }

    /// `prism xlo xhi ylo yhi zlo zhi xy xz yz` (src/region_prism.cpp):
    /// each extent of positive length, a tilt only along finite extents.
    fn prism(&self, w: &[String], s: [f64; 3]) -> Result<Shape, Refusal> {
        let (mut lo, mut hi) = ([0.0; 3], [0.0; 3]);
        for k in 0..3 {
            lo[k] = self.bound(w, 3 + 2 * k, k, false, s[k], BIG_PRISM)?;
            hi[k] = self.bound(w, 4 + 2 * k, k, true, s[k], BIG_PRISM)?;
            if lo[k] >= hi[k] {
                return invalid(format!(
                    "prism {} lo {} is not below hi {} (LAMMPS refuses it too)",
                    ["x", "y", "z"][k],
                    show(lo[k]),
                    show(hi[k])
                ));
            }
        }
        let tilt = [
            num_at(w, 9, s[0])?,
            num_at(w, 10, s[0])?,
            num_at(w, 11, s[1])?,
        ];
        let infinite = |k: usize| lo[k] == -BIG_PRISM && hi[k] == BIG_PRISM;
        for (t, (p, q)) in tilt.iter().zip([(0, 1), (0, 2), (1, 2)]) {
            if *t != 0.0 && (infinite(p) || infinite(q)) {
                return invalid(
                    "a prism tilt along an infinite extent (LAMMPS refuses it too)".into(),
                );
            }
        }
        Ok(Shape::Prism { lo, hi, tilt })
    }

    /// `union|intersect N id1 .. idN` of regions defined before (copies:
    /// perinet has no `region delete`).
    fn combination(&self, w: &[String], union: bool) -> Result<Shape, Refusal> {
        let n = int(w, 3, "the number of regions")? as usize;
        if n < 2 {
            return invalid(format!(
                "{n} regions: a union or intersection takes at least 2 (LAMMPS refuses it too)"
            ));
        }
        let mut rs = Vec::with_capacity(n);
        for id in &w[4..4 + n] {
            let r = self
                .regions
                .get(id)
                .ok_or_else(|| Refusal::Invalid(format!("no region `{id}`")))?;
            rs.push(r.clone());
        }
        Ok(if union {
            Shape::Union(rs)
        } else {
            Shape::Intersect(rs)
        })
    }

    /// `create_box N REGION`: the box is the region's extent (LAMMPS
    /// src/create_box.cpp), widened by [`SHRINK_SMALL`] of its length on
    /// each `s` face (src/domain.cpp set_initial_box). A region without
    /// an extent (side out, plane, a union with such a member) is
    /// refused, as LAMMPS refuses it, and so is a prism (a triclinic box).
    pub(super) fn create_box(&mut self, w: &[String]) -> Step {
        if w.len() != 3 {
            return Err("only `create_box N REGION` is imported (no keywords)".into());
        }
        if self.sim_box.is_some() {
            return invalid("create_box after the box exists (LAMMPS refuses it too)".into());
        }
        let n = int(w, 1, "the number of atom types").map_err(Refusal::Invalid)?;
        if n == 0 || n > MAX_ATOM_TYPES as u64 {
            return invalid(format!(
                "{n} atom types: the import takes 1 to {MAX_ATOM_TYPES}"
            ));
        }
        let r = self
            .regions
            .get(&w[2])
            .ok_or_else(|| Refusal::Invalid(format!("no region `{}`", w[2])))?;
        if matches!(r.shape, Shape::Prism { .. }) {
            return Err(
                "create_box on a prism makes a triclinic box, which perinet has not".into(),
            );
        }
        let Some((mut lo, mut hi)) = r.extent() else {
            return invalid(format!(
                "region `{}` has no bounding box (side out, a plane, or a union with one): LAMMPS refuses it too",
                w[2]
            ));
        };
        for k in 0..3 {
            let finite = lo[k].is_finite() && hi[k].is_finite();
            if !finite || lo[k] >= hi[k] {
                return invalid(format!(
                    "the box of region `{}` is empty or not finite along {} ([{}, {}])",
                    w[2],
                    ["x", "y", "z"][k],
                    show(lo[k]),
                    show(hi[k])
                ));
            }
            let small = SHRINK_SMALL * (hi[k] - lo[k]);
            if self.shrink[k][0] {
                lo[k] -= small;
            }
            if self.shrink[k][1] {
                hi[k] += small;
            }
        }
        self.sim_box = Some((lo, hi));
        self.ntypes = n as usize;
        Ok(())
    }
}

/// Word `k` as a number times `scale` (an invalid number is refused).
fn num_at(w: &[String], k: usize, scale: f64) -> Result<f64, Refusal> {
    Ok(num(w, k, "a region value").map_err(Refusal::Invalid)? * scale)
}

/// `plane px py pz nx ny nz` (src/region_plane.cpp): point and normal
/// scaled per axis, the normal then normalised; a zero normal is refused.
fn plane(w: &[String], s: [f64; 3]) -> Result<Shape, Refusal> {
    let point = [
        num_at(w, 3, s[0])?,
        num_at(w, 4, s[1])?,
        num_at(w, 5, s[2])?,
    ];
    let n = [
        num_at(w, 6, s[0])?,
        num_at(w, 7, s[1])?,
        num_at(w, 8, s[2])?,
    ];
    let rsq = n[0] * n[0] + n[1] * n[1] + n[2] * n[2];
    if rsq == 0.0 {
        return invalid("a plane of zero normal (LAMMPS refuses it too)".into());
    }
    let normal = [n[0] / rsq.sqrt(), n[1] / rsq.sqrt(), n[2] / rsq.sqrt()];
    Ok(Shape::Plane { point, normal })
}
