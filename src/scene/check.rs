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
        Err(Error::invalid(
            field,
            v,
            "must be zero or positive and finite",
        ))
    }
}

fn nonzero_dir(field: String, v: &[f64; 3]) -> Result<()> {
    let n2: f64 = v.iter().map(|x| x * x).sum();
    if v.iter().all(|x| x.is_finite()) && n2 > 1e-24 {
        Ok(())
    } else {
        Err(Error::invalid(
            field,
            format!("{v:?}"),
            "must be a finite, non-zero vector",
        ))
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
                return Err(Error::invalid(
                    f("name"),
                    &m.name,
                    "is used by an earlier material",
                ));
            }
            positive(f("youngs_modulus_gpa"), m.youngs_modulus_gpa)?;
            positive(f("density_kg_per_m3"), m.density_kg_per_m3)?;
            // s0 = +inf is allowed (bonds never break); NaN and negative are not.
            if m.critical_stretch.is_nan() || m.critical_stretch < 0.0 {
                return Err(Error::invalid(
                    f("critical_stretch"),
                    m.critical_stretch,
                    "must be zero or positive (inf: never breaks)",
                ));
            }
        }
        for (i, fam) in self.families.iter().enumerate() {
            let f = |k: &str| format!("families[{i}].{k}");
            if self.families[..i].iter().any(|o| o.name == fam.name) {
                return Err(Error::invalid(
                    f("name"),
                    &fam.name,
                    "is used by an earlier family",
                ));
            }
            if self.material_index(&fam.material).is_none() {
                return Err(Error::invalid(
                    f("material"),
                    &fam.material,
                    self.known_materials(),
                ));
            }
            // An empty family is a mistake (remove the family to have none):
            // rejected as nodes_per_fiber = 0 and block counts of 0 are.
            if fam.count == 0 {
                return Err(Error::invalid(
                    f("count"),
                    0,
                    "must be at least 1 (remove the family to have no fibers of it)",
                ));
            }
            if fam.nodes_per_fiber == 0 {
                return Err(Error::invalid(
                    f("nodes_per_fiber"),
                    0,
                    "must be at least 1",
                ));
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
                    return Err(Error::invalid(
                        f("direction"),
                        "(missing)",
                        "direction_mode = \"fixed\" needs a direction vector",
                    ));
                }
                (_, Some(d)) => nonzero_dir(f("direction"), d)?,
                _ => {}
            }
            match fam.seed_distribution {
                SeedDistribution::Normal => {
                    let std = fam.seed_std_nm.ok_or_else(|| {
                        Error::invalid(
                            f("seed_std_nm"),
                            "(missing)",
                            "seed_distribution = \"normal\" needs seed_std_nm",
                        )
                    })?;
                    for (k, s) in std.iter().enumerate() {
                        nonneg(format!("families[{i}].seed_std_nm[{k}]"), *s)?;
                    }
                    if let Some(m) = fam.seed_mean_nm {
                        if !m.iter().all(|x| x.is_finite()) {
                            return Err(Error::invalid(
                                f("seed_mean_nm"),
                                format!("{m:?}"),
                                "must be finite",
                            ));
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
                return Err(Error::invalid(
                    f("domain"),
                    "(missing)",
                    "the family has no domain and the scene gives no default `domain`",
                ));
            }
        }
        for (i, c) in self.cnts.iter().enumerate() {
            let f = |k: &str| format!("cnts[{i}].{k}");
            if self.cnts[..i].iter().any(|o| o.name == c.name) {
                return Err(Error::invalid(
                    f("name"),
                    &c.name,
                    "is used by an earlier CNT",
                ));
            }
            if self.material_index(&c.material).is_none() {
                return Err(Error::invalid(
                    f("material"),
                    &c.material,
                    self.known_materials(),
                ));
            }
            if !c.base_nm.iter().all(|x| x.is_finite()) {
                return Err(Error::invalid(
                    f("base_nm"),
                    format!("{:?}", c.base_nm),
                    "must be finite",
                ));
            }
            nonzero_dir(f("axis"), &c.axis)?;
            positive(f("length_nm"), c.length_nm)?;
            positive(f("diameter_nm"), c.diameter_nm)?;
            positive(f("ring_spacing_nm"), c.ring_spacing_nm)?;
            positive(f("wall_thickness_nm"), c.wall_thickness_nm)?;
            if c.nodes_per_ring < 3 {
                return Err(Error::invalid(
                    f("nodes_per_ring"),
                    c.nodes_per_ring,
                    "must be at least 3",
                ));
            }
            if c.ring_spacing_nm > c.length_nm {
                return Err(Error::invalid(
                    f("ring_spacing_nm"),
                    c.ring_spacing_nm,
                    format!("exceeds length_nm = {}", c.length_nm),
                ));
            }
        }
        if self.families.is_empty()
            && self.cnts.is_empty()
            && self.blocks.is_empty()
            && self.lammps_data.is_empty()
        {
            return Err(Error::invalid(
                "families",
                "[]",
                "the scene has no families, CNTs, blocks or lammps_data: nothing to generate",
            ));
        }
        self.validate_physics()
    }

    /// Families, CNTs, blocks and lammps_data bodies share one namespace:
    /// a boundary's `groups` select by name, so a second body of a name
    /// would be silently left out of it.
    fn validate_group_names(&self) -> Result<()> {
        let names: Vec<(String, &str)> = [
            (
                "families",
                self.families
                    .iter()
                    .map(|x| x.name.as_str())
                    .collect::<Vec<_>>(),
            ),
            ("cnts", self.cnts.iter().map(|x| x.name.as_str()).collect()),
            (
                "blocks",
                self.blocks.iter().map(|x| x.name.as_str()).collect(),
            ),
            (
                "lammps_data",
                self.lammps_data.iter().map(|x| x.name.as_str()).collect(),
            ),
        ]
        .into_iter()
        .flat_map(|(kind, v)| {
            v.into_iter()
                .enumerate()
                .map(move |(i, n)| (format!("{kind}[{i}]"), n))
        })
        .collect();
        for (k, (field, name)) in names.iter().enumerate() {
            if let Some((first, _)) = names[..k].iter().find(|(_, n)| n == name) {
                return Err(Error::invalid(
                    format!("{field}.name"),
                    name,
                    format!("is the name of {first}: families, CNTs, blocks and lammps_data need distinct names (a boundary's groups select them by name)"),
                ));
            }
        }
        Ok(())
    }

    fn validate_physics(&self) -> Result<()> {
        self.validate_group_names()?;
        for (i, b) in self.blocks.iter().enumerate() {
            let f = |k: &str| format!("blocks[{i}].{k}");
            if self.material_index(&b.material).is_none() {
                return Err(Error::invalid(
                    f("material"),
                    &b.material,
                    self.known_materials(),
                ));
            }
            if !b.origin_nm.iter().all(|x| x.is_finite()) {
                return Err(Error::invalid(
                    f("origin_nm"),
                    format!("{:?}", b.origin_nm),
                    "must be finite",
                ));
            }
            if b.counts.contains(&0) {
                return Err(Error::invalid(
                    f("counts"),
                    format!("{:?}", b.counts),
                    "every count must be at least 1",
                ));
            }
            positive(f("spacing_nm"), b.spacing_nm)?;
        }
        for (i, d) in self.lammps_data.iter().enumerate() {
            let f = |k: &str| format!("lammps_data[{i}].{k}");
            for (k, m) in d.materials.iter().enumerate() {
                if self.material_index(m).is_none() {
                    return Err(Error::invalid(
                        format!("lammps_data[{i}].materials[{k}]"),
                        m,
                        self.known_materials(),
                    ));
                }
            }
            positive(f("spacing_nm"), d.spacing_nm)?;
        }
        // The node count must fit the solver's 32-bit indices (n × 3 < 2³¹):
        // checked here, before anything is allocated.
        const MAX_NODES: u128 = (i32::MAX as u128) / 3;
        let mut total: u128 = 0;
        for (i, f) in self.families.iter().enumerate() {
            let nodes = f.count as u128 * f.nodes_per_fiber as u128;
            total += nodes;
            if total > MAX_NODES {
                // Blame the factor that makes the family too big: the
                // larger one (count on a tie), naming both.
                let (key, value) = if f.nodes_per_fiber > f.count {
                    ("nodes_per_fiber", f.nodes_per_fiber)
                } else {
                    ("count", f.count)
                };
                return Err(Error::invalid(
                    format!("families[{i}].{key}"),
                    value,
                    format!(
                        "count × nodes_per_fiber = {} × {} = {nodes} nodes: the scene would exceed {MAX_NODES} nodes",
                        f.count, f.nodes_per_fiber
                    ),
                ));
            }
        }
        for (i, c) in self.cnts.iter().enumerate() {
            let rings = (c.length_nm / c.ring_spacing_nm).min(1e18) as u128 + 1;
            total += rings * c.nodes_per_ring as u128;
            if total > MAX_NODES {
                return Err(Error::invalid(
                    format!("cnts[{i}].nodes_per_ring"),
                    c.nodes_per_ring,
                    format!("the scene would exceed {MAX_NODES} nodes"),
                ));
            }
        }
        for (i, b) in self.blocks.iter().enumerate() {
            total += b.counts.iter().map(|&c| c as u128).product::<u128>();
            if total > MAX_NODES {
                return Err(Error::invalid(
                    format!("blocks[{i}].counts"),
                    format!("{:?}", b.counts),
                    format!("the scene would exceed {MAX_NODES} nodes"),
                ));
            }
        }
        let b = &self.bonds;
        positive("bonds.horizon_factor".into(), b.horizon_factor)?;
        // δ = horizon_factor × spacing: below 1 no fiber, tube or block node
        // reaches its nearest neighbour, so no body has bonds of its own (and
        // crossover and interface bonds, which take the smaller of the two
        // bodies' micromoduli, would have zero stiffness).
        if b.horizon_factor < 1.0 {
            return Err(Error::invalid(
                "bonds.horizon_factor",
                b.horizon_factor,
                "must be at least 1: the horizon (horizon_factor × node spacing) must reach the nearest neighbour, or no body forms bonds",
            ));
        }
        if let Some(d) = b.crossover_distance_nm {
            nonneg("bonds.crossover_distance_nm".into(), d)?;
        }
        nonneg(
            "bonds.crossover_stiffness_factor".into(),
            b.crossover_stiffness_factor,
        )?;
        if b.crossover_stretch_factor.is_nan() || b.crossover_stretch_factor < 0.0 {
            return Err(Error::invalid(
                "bonds.crossover_stretch_factor",
                b.crossover_stretch_factor,
                "must be zero or positive",
            ));
        }
        nonneg(
            "bonds.interface_distance_nm".into(),
            b.interface_distance_nm,
        )?;
        nonneg(
            "bonds.interface_stiffness_factor".into(),
            b.interface_stiffness_factor,
        )?;
        if b.interface_stretch_factor.is_nan() || b.interface_stretch_factor < 0.0 {
            return Err(Error::invalid(
                "bonds.interface_stretch_factor",
                b.interface_stretch_factor,
                "must be zero or positive",
            ));
        }
        let r = &self.run;
        if let (Some(steps), Some(d)) = (r.steps, r.duration_ns) {
            return Err(Error::invalid(
                "run.steps",
                steps,
                format!(
                    "and run.duration_ns = {d} are both set: give one (or --steps on the command line)"
                ),
            ));
        }
        if let Some(d) = r.duration_ns {
            nonneg("run.duration_ns".into(), d)?;
        }
        if let Some(dt) = r.dt_ns {
            positive("run.dt_ns".into(), dt)?;
        }
        if !(r.safety_factor > 0.0 && r.safety_factor <= 1.0) {
            return Err(Error::invalid(
                "run.safety_factor",
                r.safety_factor,
                "must be in (0, 1]",
            ));
        }
        if r.energy_every == 0 {
            return Err(Error::invalid("run.energy_every", 0, "must be at least 1"));
        }
        for (k, t) in r.frames_ns.iter().enumerate() {
            nonneg(format!("run.frames_ns[{k}]"), *t)?;
        }
        for (i, bc) in self.boundary.iter().enumerate() {
            let f = |k: &str| format!("boundary[{i}].{k}");
            if self.boundary[..i].iter().any(|o| o.name == bc.name) {
                return Err(Error::invalid(
                    f("name"),
                    &bc.name,
                    "is used by an earlier boundary condition",
                ));
            }
            if bc.name.is_empty() || bc.name.contains([',', ' ', '"']) {
                return Err(Error::invalid(
                    f("name"),
                    format!("{:?}", bc.name),
                    "must be non-empty, without spaces, commas or quotes (it names CSV columns)",
                ));
            }
            bc.region.build(&f("region"))?;
            for g in &bc.groups {
                let known = self.families.iter().any(|x| &x.name == g)
                    || self.cnts.iter().any(|x| &x.name == g)
                    || self.blocks.iter().any(|x| &x.name == g)
                    || self.lammps_data.iter().any(|x| &x.name == g);
                if !known {
                    return Err(Error::invalid(
                        f("groups"),
                        g,
                        "no family, CNT, block or lammps_data of that name",
                    ));
                }
            }
            use super::BoundaryKind as K;
            match bc.kind {
                K::Velocity => {
                    let v = bc.velocity_nm_per_ns.ok_or_else(|| {
                        Error::invalid(
                            f("velocity_nm_per_ns"),
                            "(missing)",
                            "kind = \"velocity\" needs velocity_nm_per_ns",
                        )
                    })?;
                    if !v.iter().all(|x| x.is_finite()) {
                        return Err(Error::invalid(
                            f("velocity_nm_per_ns"),
                            format!("{v:?}"),
                            "must be finite",
                        ));
                    }
                }
                K::BodyForce => {
                    let v = bc.body_force.ok_or_else(|| {
                        Error::invalid(
                            f("body_force"),
                            "(missing)",
                            "kind = \"body_force\" needs body_force",
                        )
                    })?;
                    if !v.iter().all(|x| x.is_finite()) {
                        return Err(Error::invalid(
                            f("body_force"),
                            format!("{v:?}"),
                            "must be finite",
                        ));
                    }
                }
                K::Fixed => {}
            }
            if bc.kind != K::Velocity && bc.velocity_nm_per_ns.is_some() {
                return Err(Error::invalid(
                    f("velocity_nm_per_ns"),
                    format!("{:?}", bc.velocity_nm_per_ns),
                    "only for kind = \"velocity\"",
                ));
            }
            if bc.kind != K::BodyForce && bc.body_force.is_some() {
                return Err(Error::invalid(
                    f("body_force"),
                    format!("{:?}", bc.body_force),
                    "only for kind = \"body_force\"",
                ));
            }
        }
        if let Some(c) = &self.contact {
            positive("contact.range_nm".into(), c.range_nm)?;
            nonneg("contact.skin_nm".into(), c.skin_nm)?;
            if let Some(l) = c.lattice_constant_nm {
                positive("contact.lattice_constant_nm".into(), l)?;
            }
        }
        if let Some(v) = &self.vdw {
            nonneg("vdw.hamaker_aj".into(), v.hamaker_aj)?;
            positive("vdw.cutoff_factor".into(), v.cutoff_factor)?;
            positive("vdw.cap_factor".into(), v.cap_factor)?;
            if v.cap_factor >= v.cutoff_factor {
                return Err(Error::invalid(
                    "vdw.cap_factor",
                    v.cap_factor,
                    format!("must be below cutoff_factor = {}", v.cutoff_factor),
                ));
            }
            nonneg("vdw.skin_nm".into(), v.skin_nm)?;
            for (k, p) in v.pairs.iter().enumerate() {
                let f = |x: &str| format!("vdw.pairs[{k}].{x}");
                for (q, m) in p.materials.iter().enumerate() {
                    if self.material_index(m).is_none() {
                        return Err(Error::invalid(
                            format!("vdw.pairs[{k}].materials[{q}]"),
                            m,
                            self.known_materials(),
                        ));
                    }
                }
                if let Some(h) = p.hamaker_aj {
                    nonneg(f("hamaker_aj"), h)?;
                }
                if let Some(e) = p.epsilon_aj {
                    nonneg(f("epsilon_aj"), e)?;
                }
                if let Some(s) = p.sigma_nm {
                    positive(f("sigma_nm"), s)?;
                }
                if let Some(c) = p.cutoff_nm {
                    positive(f("cutoff_nm"), c)?;
                    let sigma = p.sigma_nm.unwrap_or(0.0);
                    if c <= v.cap_factor * sigma {
                        return Err(Error::invalid(
                            f("cutoff_nm"),
                            c,
                            format!(
                                "must exceed cap_factor × sigma_nm = {}",
                                v.cap_factor * sigma
                            ),
                        ));
                    }
                }
            }
        }
        if let Some(iv) = &self.initial_velocity {
            if iv.axis > 2 {
                return Err(Error::invalid(
                    "initial_velocity.axis",
                    iv.axis,
                    "must be 0 (x), 1 (y) or 2 (z)",
                ));
            }
            if !iv.from_nm.is_finite() {
                return Err(Error::invalid(
                    "initial_velocity.from_nm",
                    iv.from_nm,
                    "must be finite",
                ));
            }
            if !iv.to_nm.is_finite() || iv.from_nm == iv.to_nm {
                return Err(Error::invalid(
                    "initial_velocity.to_nm",
                    iv.to_nm,
                    format!("must be finite and differ from from_nm = {}", iv.from_nm),
                ));
            }
            for (k, v) in [
                ("velocity_from", iv.velocity_from),
                ("velocity_to", iv.velocity_to),
            ] {
                if !v.iter().all(|x| x.is_finite()) {
                    return Err(Error::invalid(
                        format!("initial_velocity.{k}"),
                        format!("{v:?}"),
                        "must be finite",
                    ));
                }
            }
        }
        Ok(())
    }

    fn known_materials(&self) -> String {
        let names: Vec<&str> = self.materials.iter().map(|m| m.name.as_str()).collect();
        format!("no material of that name (materials: {names:?})")
    }
}
