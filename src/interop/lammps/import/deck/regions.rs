//! Regions: the `region` command (block, cylinder, sphere), their
//! `inside` and bounds as LAMMPS's region classes, and `create_box`.

use super::{axis_of, int, invalid, num, show, units_scale, Deck, Refusal, Step, MAX_ATOM_TYPES};

/// A LAMMPS region (inside, including its surface).
#[derive(Clone, Debug, PartialEq)]
pub enum Region {
    /// `region ID block xlo xhi ylo yhi zlo zhi` (box units).
    Block {
        /// Lower corner, nm.
        lo: [f64; 3],
        /// Upper corner, nm.
        hi: [f64; 3],
    },
    /// `region ID cylinder dim c1 c2 radius lo hi`.
    Cylinder(CylinderRegion),
    /// `region ID sphere x y z radius`.
    Sphere {
        /// Centre, nm.
        centre: [f64; 3],
        /// Radius, nm.
        radius: f64,
    },
}

/// A LAMMPS cylinder region.
#[derive(Clone, Debug, PartialEq)]
pub struct CylinderRegion {
    /// Axis (0, 1, 2).
    pub axis: usize,
    /// The two other coordinates of the axis, nm, in axis order.
    pub centre: [f64; 2],
    /// Radius, nm.
    pub radius: f64,
    /// Extent along the axis, nm.
    pub lo: f64,
    /// Extent along the axis, nm.
    pub hi: f64,
}

impl Region {
    /// LAMMPS's `inside` (region_block.cpp, region_cylinder.cpp,
    /// region_sphere.cpp): on the surface counts as inside.
    pub fn inside(&self, x: [f64; 3]) -> bool {
        match self {
            Region::Block { lo, hi } => (0..3).all(|k| x[k] >= lo[k] && x[k] <= hi[k]),
            Region::Cylinder(c) => {
                let (a, b) = other_axes(c.axis);
                let (d1, d2) = (x[a] - c.centre[0], x[b] - c.centre[1]);
                (d1 * d1 + d2 * d2).sqrt() <= c.radius && x[c.axis] >= c.lo && x[c.axis] <= c.hi
            }
            Region::Sphere { centre, radius } => {
                let d: Vec<f64> = (0..3).map(|k| x[k] - centre[k]).collect();
                (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt() <= *radius
            }
        }
    }

    /// Its bounding box (lo, hi), nm (infinite where the region is).
    pub fn bounds(&self) -> ([f64; 3], [f64; 3]) {
        match self {
            Region::Block { lo, hi } => (*lo, *hi),
            Region::Cylinder(c) => {
                let (a, b) = other_axes(c.axis);
                let (mut l, mut h) = ([0.0; 3], [0.0; 3]);
                (l[a], h[a]) = (c.centre[0] - c.radius, c.centre[0] + c.radius);
                (l[b], h[b]) = (c.centre[1] - c.radius, c.centre[1] + c.radius);
                (l[c.axis], h[c.axis]) = (c.lo, c.hi);
                (l, h)
            }
            Region::Sphere { centre, radius } => (
                [centre[0] - radius, centre[1] - radius, centre[2] - radius],
                [centre[0] + radius, centre[1] + radius, centre[2] + radius],
            ),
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

impl Deck {
    /// A region bound: a number (scaled), INF/-INF, or EDGE (the box's).
    pub(super) fn bound(
        &self,
        w: &[String],
        k: usize,
        axis: usize,
        hi: bool,
        scale: f64,
    ) -> std::result::Result<f64, String> {
        match w.get(k).map(String::as_str) {
            // region_block.cpp: INF (or ±INF) is −BIG as a lower bound,
            // +BIG as an upper one.
            Some("INF" | "+INF" | "-INF") => Ok(if hi { f64::INFINITY } else { f64::NEG_INFINITY }),
            Some("EDGE") => {
                let (lo, up) = self.sim_box.ok_or("EDGE before the box exists")?;
                Ok(if hi { up[axis] } else { lo[axis] })
            }
            _ => Ok(num(w, k, "a region bound")? * scale),
        }
    }

    /// `region ID STYLE ARGS [units box|lattice] [side in]`: a block,
    /// cylinder or sphere, kept by id.
    pub(super) fn region(&mut self, w: &[String]) -> Step {
        let id = w.get(1).ok_or("the region id is missing")?.clone();
        let style = w.get(2).map(String::as_str).unwrap_or("");
        let nargs = match style {
            "block" => 6,
            "cylinder" => 6,
            "sphere" => 4,
            s => {
                return Err(
                    format!("region style `{s}`: block, cylinder and sphere are imported").into(),
                )
            }
        };
        if w.len() < 3 + nargs {
            return Err(format!("region {style} needs {nargs} values").into());
        }
        let scale = units_scale(self, &w[3 + nargs..], &["side"])?;
        if w[3 + nargs..]
            .windows(2)
            .any(|p| p[0] == "side" && p[1] == "out")
        {
            return Err("`side out` regions are not imported".into());
        }
        let r = match style {
            "block" => self.block(w, scale)?,
            "cylinder" => {
                let axis = axis_of(&w[3])?;
                Region::Cylinder(CylinderRegion {
                    axis,
                    centre: [num(w, 4, "c1")? * scale, num(w, 5, "c2")? * scale],
                    radius: num(w, 6, "the radius")? * scale,
                    lo: self.bound(w, 7, axis, false, scale)?,
                    hi: self.bound(w, 8, axis, true, scale)?,
                })
            }
            _ => Region::Sphere {
                centre: [
                    num(w, 3, "x")? * scale,
                    num(w, 4, "y")? * scale,
                    num(w, 5, "z")? * scale,
                ],
                radius: num(w, 6, "the radius")? * scale,
            },
        };
        check_shape(&r)?;
        self.regions.insert(id, r);
        Ok(())
    }

    /// The block of `region ID block xlo xhi ylo yhi zlo zhi`; a lower
    /// bound above its upper one is invalid.
    fn block(&self, w: &[String], scale: f64) -> Result<Region, Refusal> {
        let mut lo = [0.0; 3];
        let mut hi = [0.0; 3];
        for k in 0..3 {
            lo[k] = self.bound(w, 3 + 2 * k, k, false, scale)?;
            hi[k] = self.bound(w, 4 + 2 * k, k, true, scale)?;
            if lo[k] > hi[k] {
                let ax = ["x", "y", "z"][k];
                return invalid(format!(
                    "{ax}lo = {} nm is above {ax}hi = {} nm (LAMMPS refuses it too)",
                    show(lo[k]),
                    show(hi[k])
                ));
            }
        }
        Ok(Region::Block { lo, hi })
    }

    pub(super) fn create_box(&mut self, w: &[String]) -> Step {
        if w.len() != 3 {
            return Err("only `create_box N REGION` is imported".into());
        }
        let n = int(w, 1, "the number of atom types").map_err(Refusal::Invalid)?;
        if n == 0 || n > MAX_ATOM_TYPES as u64 {
            return invalid(format!(
                "{n} atom types: the import takes 1 to {MAX_ATOM_TYPES}"
            ));
        }
        let n = n as usize;
        match self.regions.get(&w[2]) {
            Some(Region::Block { lo, hi }) if lo.iter().chain(hi).all(|v| v.is_finite()) => {
                self.sim_box = Some((*lo, *hi));
                self.ntypes = n;
                Ok(())
            }
            Some(_) => Err("the box region must be a finite block".into()),
            None => Err(format!("no region `{}`", w[2]).into()),
        }
    }
}

/// A cylinder of positive finite radius with lo ≤ hi, a sphere of zero
/// or positive finite radius about a finite centre (LAMMPS's checks);
/// anything else is invalid.
fn check_shape(r: &Region) -> Step {
    match r {
        Region::Cylinder(c) if !(c.radius > 0.0 && c.lo <= c.hi && c.radius.is_finite()) => {
            invalid(format!(
                "radius {} nm must be positive and finite and lo = {} nm at most hi = {} nm (LAMMPS refuses it too)",
                show(c.radius),
                show(c.lo),
                show(c.hi)
            ))
        }
        Region::Sphere { radius, centre }
            if !(*radius >= 0.0 && radius.is_finite() && centre.iter().all(|x| x.is_finite())) =>
        {
            invalid(format!(
                "radius {} nm must be zero or positive and finite, the centre finite (LAMMPS refuses it too)",
                show(*radius)
            ))
        }
        _ => Ok(()),
    }
}
