//! Value checks of a parsed scene. Each error names the field's dotted path
//! and the value.

use super::{DirectionMode, Scene, SeedDistribution};
use crate::error::{Error, Result};

fn positive(field: String, v: f64) -> Result<()> {
    if v > 0.0 && v.is_finite() {
        Ok(())
    } else {
        Err(Error::invalid(field, v, "must be positive and finite"))
    }
}

fn nonneg(field: String, v: f64) -> Result<()> {
    if v >= 0.0 && v.is_finite() {
        Ok(())
    } else {
        Err(Error::invalid(field, v, "must be zero or positive and finite"))
    }
}

fn nonzero_dir(field: String, v: &[f64; 3]) -> Result<()> {
    let n2: f64 = v.iter().map(|x| x * x).sum();
    if v.iter().all(|x| x.is_finite()) && n2 > 1e-24 {
        Ok(())
    } else {
        Err(Error::invalid(field, format!("{v:?}"), "must be a finite, non-zero vector"))
    }
}

impl Scene {
    /// Checks every value of the scene; the first problem found is returned,
    /// naming its field and value. Geometric checks that need the regions
    /// built (empty regions, seed regions outside the domain, more fibers
    /// than fit) are made by [`crate::network::generate`].
    pub fn validate(&self) -> Result<()> {
        if self.name.trim().is_empty() {
            return Err(Error::invalid("name", "\"\"", "must not be empty"));
        }
        for (i, m) in self.materials.iter().enumerate() {
            let f = |k: &str| format!("materials[{i}].{k}");
            if self.materials[..i].iter().any(|o| o.name == m.name) {
                return Err(Error::invalid(f("name"), &m.name, "is used by an earlier material"));
            }
            positive(f("youngs_modulus_gpa"), m.youngs_modulus_gpa)?;
            positive(f("density_ag_per_nm3"), m.density_ag_per_nm3)?;
            // s0 = +inf is allowed (bonds never break); NaN and negative are not.
            if m.critical_stretch.is_nan() || m.critical_stretch < 0.0 {
                return Err(Error::invalid(f("critical_stretch"), m.critical_stretch, "must be zero or positive (inf: never breaks)"));
            }
        }
        for (i, fam) in self.families.iter().enumerate() {
            let f = |k: &str| format!("families[{i}].{k}");
            if self.families[..i].iter().any(|o| o.name == fam.name) {
                return Err(Error::invalid(f("name"), &fam.name, "is used by an earlier family"));
            }
            if self.material_index(&fam.material).is_none() {
                return Err(Error::invalid(f("material"), &fam.material, self.known_materials()));
            }
            if fam.nodes_per_fiber == 0 {
                return Err(Error::invalid(f("nodes_per_fiber"), 0, "must be at least 1"));
            }
            positive(f("spacing_nm"), fam.spacing_nm)?;
            positive(f("diameter_nm"), fam.diameter_nm)?;
            nonneg(f("sigma"), fam.sigma)?;
            nonneg(f("beta"), fam.beta)?;
            if fam.max_attempts == 0 {
                return Err(Error::invalid(f("max_attempts"), 0, "must be at least 1"));
            }
            match (fam.direction_mode, &fam.direction) {
                (DirectionMode::Fixed, None) => {
                    return Err(Error::invalid(f("direction"), "(missing)", "direction_mode = \"fixed\" needs a direction vector"));
                }
                (_, Some(d)) => nonzero_dir(f("direction"), d)?,
                _ => {}
            }
            match fam.seed_distribution {
                SeedDistribution::Normal => {
                    let std = fam.seed_std_nm.ok_or_else(|| {
                        Error::invalid(f("seed_std_nm"), "(missing)", "seed_distribution = \"normal\" needs seed_std_nm")
                    })?;
                    for (k, s) in std.iter().enumerate() {
                        nonneg(format!("families[{i}].seed_std_nm[{k}]"), *s)?;
                    }
                    if let Some(m) = fam.seed_mean_nm {
                        if !m.iter().all(|x| x.is_finite()) {
                            return Err(Error::invalid(f("seed_mean_nm"), format!("{m:?}"), "must be finite"));
                        }
                    }
                }
                SeedDistribution::Uniform => {
                    if fam.seed_std_nm.is_some() || fam.seed_mean_nm.is_some() {
                        return Err(Error::invalid(
                            f("seed_distribution"),
                            "\"uniform\"",
                            "seed_mean_nm / seed_std_nm are only for seed_distribution = \"normal\"",
                        ));
                    }
                }
            }
            if fam.domain.is_none() && self.domain.is_none() {
                return Err(Error::invalid(f("domain"), "(missing)", "the family has no domain and the scene gives no default `domain`"));
            }
        }
        for (i, c) in self.cnts.iter().enumerate() {
            let f = |k: &str| format!("cnts[{i}].{k}");
            if self.cnts[..i].iter().any(|o| o.name == c.name) {
                return Err(Error::invalid(f("name"), &c.name, "is used by an earlier CNT"));
            }
            if self.material_index(&c.material).is_none() {
                return Err(Error::invalid(f("material"), &c.material, self.known_materials()));
            }
            if !c.base_nm.iter().all(|x| x.is_finite()) {
                return Err(Error::invalid(f("base_nm"), format!("{:?}", c.base_nm), "must be finite"));
            }
            nonzero_dir(f("axis"), &c.axis)?;
            positive(f("length_nm"), c.length_nm)?;
            positive(f("diameter_nm"), c.diameter_nm)?;
            positive(f("ring_spacing_nm"), c.ring_spacing_nm)?;
            positive(f("wall_thickness_nm"), c.wall_thickness_nm)?;
            if c.nodes_per_ring < 3 {
                return Err(Error::invalid(f("nodes_per_ring"), c.nodes_per_ring, "must be at least 3"));
            }
            if c.ring_spacing_nm > c.length_nm {
                return Err(Error::invalid(f("ring_spacing_nm"), c.ring_spacing_nm, format!("exceeds length_nm = {}", c.length_nm)));
            }
        }
        if self.families.is_empty() && self.cnts.is_empty() {
            return Err(Error::invalid("families", "[]", "the scene has no families and no CNTs: nothing to generate"));
        }
        Ok(())
    }

    fn known_materials(&self) -> String {
        let names: Vec<&str> = self.materials.iter().map(|m| m.name.as_str()).collect();
        format!("no material of that name (materials: {names:?})")
    }
}
