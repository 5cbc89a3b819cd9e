//! Region specifications in scene files, and their construction.

use crate::base::error::{Error, Result};
use crate::base::geometry::{BoxRegion, Cylinder, Difference, Intersection, Region, Union, Vec3};
use serde::{Deserialize, Serialize};

/// A region as a scene file writes it, tagged by `shape`:
///
/// ```toml
/// domain = { shape = "box", min_nm = [-100, -100, -2.5], max_nm = [100, 100, 2.5] }
/// seed_region = { shape = "cylinder", base_nm = [0, 0, 0], axis = [0, 0, 1], radius_nm = 20, height_nm = 20 }
/// domain = { shape = "difference", base = { shape = "cylinder", ... }, minus = [ { ... }, { ... } ] }
/// ```
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(tag = "shape", rename_all = "lowercase", deny_unknown_fields)]
pub enum RegionSpec {
    /// Axis-aligned box.
    Box {
        /// Lower corner, nm.
        min_nm: [f64; 3],
        /// Upper corner, nm.
        max_nm: [f64; 3],
    },
    /// Circular cylinder of any axis.
    Cylinder {
        /// Centre of the base disc, nm.
        base_nm: [f64; 3],
        /// Axis direction (normalised).
        #[serde(default = "z_axis")]
        axis: [f64; 3],
        /// Radius, nm.
        radius_nm: f64,
        /// Height along the axis, nm.
        height_nm: f64,
    },
    /// `base` minus every region in `minus`.
    Difference {
        /// The region holes are cut from.
        base: Box<RegionSpec>,
        /// The holes.
        minus: Vec<RegionSpec>,
    },
    /// Points in any member of `of`.
    Union {
        /// The members.
        of: Vec<RegionSpec>,
    },
    /// Points in every member of `of`.
    Intersection {
        /// The members.
        of: Vec<RegionSpec>,
    },
}

fn z_axis() -> [f64; 3] {
    [0.0, 0.0, 1.0]
}

fn finite3(field: &str, v: &[f64; 3]) -> Result<Vec3> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(Vec3::new(v[0], v[1], v[2]))
    } else {
        Err(Error::invalid(field, format!("{v:?}"), "must be finite"))
    }
}

/// The box of `min_nm`..`max_nm`, finite and not empty; `field` is its
/// path in the scene.
fn box_region(field: &str, min_nm: &[f64; 3], max_nm: &[f64; 3]) -> Result<Box<dyn Region>> {
    let min = finite3(&format!("{field}.min_nm"), min_nm)?;
    let max = finite3(&format!("{field}.max_nm"), max_nm)?;
    for i in 0..3 {
        if min[i] >= max[i] {
            return Err(Error::invalid(
                format!("{field}.max_nm"),
                format!("{max_nm:?}"),
                format!("must exceed min_nm = {min_nm:?} on every axis (the box is empty)"),
            ));
        }
    }
    Ok(Box::new(BoxRegion::new(min, max)))
}

/// The cylinder on `base_nm` along `axis` (finite, not zero) of positive
/// finite radius and height; `field` is its path in the scene.
fn cylinder(
    field: &str,
    base_nm: &[f64; 3],
    axis: &[f64; 3],
    radius_nm: f64,
    height_nm: f64,
) -> Result<Box<dyn Region>> {
    let base = finite3(&format!("{field}.base_nm"), base_nm)?;
    let a = finite3(&format!("{field}.axis"), axis)?;
    if a.norm() < 1e-12 {
        return Err(Error::invalid(
            format!("{field}.axis"),
            format!("{axis:?}"),
            "must not be zero",
        ));
    }
    for (name, v) in [("radius_nm", radius_nm), ("height_nm", height_nm)] {
        if !(v > 0.0 && v.is_finite()) {
            return Err(Error::invalid(
                format!("{field}.{name}"),
                v,
                "must be positive and finite",
            ));
        }
    }
    Ok(Box::new(Cylinder::new(base, a, radius_nm, height_nm)))
}

impl RegionSpec {
    /// Builds the region, checking its parameters; `field` is its dotted
    /// path in the scene, used in errors.
    pub fn build(&self, field: &str) -> Result<Box<dyn Region>> {
        Ok(match self {
            RegionSpec::Box { min_nm, max_nm } => box_region(field, min_nm, max_nm)?,
            RegionSpec::Cylinder {
                base_nm,
                axis,
                radius_nm,
                height_nm,
            } => cylinder(field, base_nm, axis, *radius_nm, *height_nm)?,
            RegionSpec::Difference { base, minus } => {
                let b = base.build(&format!("{field}.base"))?;
                let holes = minus
                    .iter()
                    .enumerate()
                    .map(|(i, m)| m.build(&format!("{field}.minus[{i}]")))
                    .collect::<Result<Vec<_>>>()?;
                Box::new(Difference::new(b, holes))
            }
            RegionSpec::Union { of } | RegionSpec::Intersection { of } => {
                if of.is_empty() {
                    return Err(Error::invalid(
                        format!("{field}.of"),
                        "[]",
                        "needs at least one region",
                    ));
                }
                let members = of
                    .iter()
                    .enumerate()
                    .map(|(i, m)| m.build(&format!("{field}.of[{i}]")))
                    .collect::<Result<Vec<_>>>()?;
                if matches!(self, RegionSpec::Union { .. }) {
                    Box::new(Union::new(members))
                } else {
                    Box::new(Intersection::new(members))
                }
            }
        })
    }

    /// Builds the region and checks it is not empty; returns it with its
    /// volume (nm³).
    pub fn build_nonempty(&self, field: &str) -> Result<(Box<dyn Region>, f64)> {
        let r = self.build(field)?;
        let v = r.volume();
        if v <= 0.0 {
            return Err(Error::invalid(
                field,
                format!("{self:?}"),
                "the region is empty (volume 0)",
            ));
        }
        Ok((r, v))
    }
}
