//! Value checks of a parsed scene, one spec at a time, in the order of
//! [`Scene::validate`]. Each error names the field's dotted path and the
//! value. Names follow two rules: a material, family, CNT or boundary name
//! is used once in its own collection ([`not_earlier`]), and families,
//! CNTs, blocks and lammps_data bodies share one namespace
//! ([`Scene::body_names`]).

use super::{
    BendingSpec, BlockSpec, BondsSpec, BoundaryKind, BoundarySpec, CntSpec, ContactSpec,
    DirectionMode, FamilyDirection, FamilySpec, FrameFormat, InitialVelocitySpec, LammpsDataSpec,
    MaterialSpec, RunSpec, Scene, SeedDistribution, VdwPairSpec, VdwSpec,
};
use crate::base::error::{fmt_num, Error, Result};

mod specs;
use specs::*;

fn positive(field: String, v: f64) -> Result<()> {
    if v > 0.0 && v.is_finite() {
        Ok(())
    } else {
        Err(Error::invalid(
            field,
            fmt_num(v),
            "must be positive and finite",
        ))
    }
}

fn nonneg(field: String, v: f64) -> Result<()> {
    if v >= 0.0 && v.is_finite() {
        Ok(())
    } else {
        Err(Error::invalid(
            field,
            fmt_num(v),
            "must be zero or positive and finite",
        ))
    }
}

/// Zero, positive or +inf; `why` says so.
fn not_negative(field: String, v: f64, why: &str) -> Result<()> {
    if v.is_nan() || v < 0.0 {
        Err(Error::invalid(field, fmt_num(v), why))
    } else {
        Ok(())
    }
}

/// A count that must not be zero; `why` says so.
fn nonzero<T: PartialEq + Default + std::fmt::Display>(
    field: String,
    n: T,
    why: &str,
) -> Result<()> {
    if n == T::default() {
        Err(Error::invalid(field, n, why))
    } else {
        Ok(())
    }
}

fn finite_vec(field: String, v: &[f64; 3]) -> Result<()> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(Error::invalid(field, format!("{v:?}"), "must be finite"))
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

/// A family's `direction` and `plane_normal`: a finite non-zero vector or
/// a drawn option (needed in `fixed` mode); a finite non-zero
/// `plane_normal`, given only with `"isotropic_in_plane"`.
fn check_direction(i: usize, fam: &FamilySpec) -> Result<()> {
    let f = |k: &str| format!("families[{i}].{k}");
    match (fam.direction_mode, &fam.direction) {
        (DirectionMode::Fixed, None) => {
            return Err(Error::invalid(
                f("direction"),
                "(missing)",
                "direction_mode = \"fixed\" needs a direction vector, \"isotropic_in_plane\" or \"isotropic\"",
            ));
        }
        (_, Some(FamilyDirection::Vector(d))) => nonzero_dir(f("direction"), d)?,
        _ => {}
    }
    match (&fam.direction, &fam.plane_normal) {
        (Some(FamilyDirection::IsotropicInPlane), Some(n)) => nonzero_dir(f("plane_normal"), n),
        (_, Some(n)) => Err(Error::invalid(
            f("plane_normal"),
            format!("{n:?}"),
            "is used only with direction = \"isotropic_in_plane\" (remove it, or set that direction)",
        )),
        _ => Ok(()),
    }
}

/// The value of an optional field that `why` requires.
fn given<T>(field: String, v: Option<T>, why: &str) -> Result<T> {
    v.ok_or_else(|| Error::invalid(field, "(missing)", why))
}

/// The name rule within one collection: `name` is not among the `earlier`
/// names of its collection, whose members are called `what`.
fn not_earlier<'a>(
    field: String,
    name: &str,
    mut earlier: impl Iterator<Item = &'a str>,
    what: &str,
) -> Result<()> {
    if earlier.any(|o| o == name) {
        Err(Error::invalid(
            field,
            name,
            format!("is used by an earlier {what}"),
        ))
    } else {
        Ok(())
    }
}

impl Scene {
    /// Checks every value of the scene; the first problem found is returned,
    /// naming its field and value. Geometric checks that need the regions
    /// built (empty regions, seed regions outside the domain, more fibers
    /// than fit) are made by [`crate::model::network::generate`].
    pub fn validate(&self) -> Result<()> {
        if self.name.trim().is_empty() {
            return Err(Error::invalid("name", "\"\"", "must not be empty"));
        }
        for (i, m) in self.materials.iter().enumerate() {
            self.check_material(i, m)?;
        }
        for (i, fam) in self.families.iter().enumerate() {
            self.check_family(i, fam)?;
        }
        for (i, c) in self.cnts.iter().enumerate() {
            self.check_cnt(i, c)?;
        }
        self.check_has_bodies()?;
        self.check_body_names()?;
        for (i, b) in self.blocks.iter().enumerate() {
            self.check_block(i, b)?;
        }
        for (i, d) in self.lammps_data.iter().enumerate() {
            self.check_lammps_data(i, d)?;
        }
        self.check_node_count()?;
        check_bonds(&self.bonds)?;
        check_run(&self.run)?;
        super::sections::solver::check_solver(&self.run)?;
        super::output::check_dump(&self.run)?;
        check_precision(&self.run)?;
        for (i, bc) in self.boundary.iter().enumerate() {
            self.check_boundary(i, bc)?;
        }
        if let Some(c) = &self.contact {
            check_contact(c)?;
        }
        if let Some(v) = &self.vdw {
            self.check_vdw(v)?;
        }
        if let Some(iv) = &self.initial_velocity {
            check_initial_velocity(iv)?;
        }
        if let Some(b) = &self.bending {
            self.check_bending(b)?;
        }
        Ok(())
    }

    /// `[bending]`: a positive finite `modulus_gpa` if given, fibers to
    /// bend, and the default break rule (a triple switches off with the
    /// bond that breaks in the same evaluation, which the `lammps` and
    /// `bpm` rules do not give).
    fn check_bending(&self, b: &BendingSpec) -> Result<()> {
        if let Some(e) = b.modulus_gpa {
            positive("bending.modulus_gpa".into(), e)?;
        }
        if self.families.is_empty() {
            return Err(Error::invalid(
                "bending.enabled",
                "true",
                "the scene has no fiber families to bend (CNTs and solids get no bending term)",
            ));
        }
        let rule = self.run.break_rule;
        if rule != super::BreakRule::Perinet {
            return Err(Error::invalid(
                "run.break_rule",
                format!("{rule:?}").to_lowercase(),
                "[bending] needs the default break rule \"perinet\" (a bond exerts no force in the evaluation it breaks in, nor the triples across it)",
            ));
        }
        Ok(())
    }

    fn check_material(&self, i: usize, m: &MaterialSpec) -> Result<()> {
        let f = |k: &str| format!("materials[{i}].{k}");
        let earlier = self.materials[..i].iter().map(|o| o.name.as_str());
        not_earlier(f("name"), &m.name, earlier, "material")?;
        positive(f("youngs_modulus_gpa"), m.youngs_modulus_gpa)?;
        positive(f("density_kg_per_m3"), m.density_kg_per_m3)?;
        // s0 = +inf is allowed (bonds never break); NaN and negative are not.
        not_negative(
            f("critical_stretch"),
            m.critical_stretch,
            "must be zero or positive (inf: never breaks)",
        )
    }

    fn check_family(&self, i: usize, fam: &FamilySpec) -> Result<()> {
        let f = |k: &str| format!("families[{i}].{k}");
        let earlier = self.families[..i].iter().map(|o| o.name.as_str());
        not_earlier(f("name"), &fam.name, earlier, "family")?;
        self.known_material(f("material"), &fam.material)?;
        // An empty family is a mistake (remove the family to have none):
        // rejected as nodes_per_fiber = 0 and block counts of 0 are.
        nonzero(
            f("count"),
            fam.count,
            "must be at least 1 (remove the family to have no fibers of it)",
        )?;
        nonzero(
            f("nodes_per_fiber"),
            fam.nodes_per_fiber,
            "must be at least 1",
        )?;
        positive(f("spacing_nm"), fam.spacing_nm)?;
        positive(f("diameter_nm"), fam.diameter_nm)?;
        nonneg(f("sigma"), fam.sigma)?;
        nonneg(f("beta"), fam.beta)?;
        nonzero(f("max_attempts"), fam.max_attempts, "must be at least 1")?;
        check_direction(i, fam)?;
        check_seeds(i, fam)?;
        if fam.domain.is_none() && self.domain.is_none() {
            return Err(Error::invalid(
                f("domain"),
                "(missing)",
                "the family has no domain and the scene gives no default `domain`",
            ));
        }
        Ok(())
    }

    fn check_cnt(&self, i: usize, c: &CntSpec) -> Result<()> {
        let f = |k: &str| format!("cnts[{i}].{k}");
        let earlier = self.cnts[..i].iter().map(|o| o.name.as_str());
        not_earlier(f("name"), &c.name, earlier, "CNT")?;
        self.known_material(f("material"), &c.material)?;
        finite_vec(f("base_nm"), &c.base_nm)?;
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
                fmt_num(c.ring_spacing_nm),
                format!("exceeds length_nm = {}", fmt_num(c.length_nm)),
            ));
        }
        Ok(())
    }

    fn check_has_bodies(&self) -> Result<()> {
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
        Ok(())
    }

    /// The bodies' names in order (families, CNTs, blocks, lammps_data),
    /// each with its entry (`cnts[1]`): one namespace, since a boundary's
    /// `groups` select bodies by name.
    fn body_names(&self) -> Vec<(String, &str)> {
        let lists: [(&str, Vec<&str>); 4] = [
            (
                "families",
                self.families.iter().map(|x| x.name.as_str()).collect(),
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
        ];
        lists
            .into_iter()
            .flat_map(|(kind, v)| {
                v.into_iter()
                    .enumerate()
                    .map(move |(i, n)| (format!("{kind}[{i}]"), n))
            })
            .collect()
    }

    /// Families, CNTs, blocks and lammps_data bodies share one namespace:
    /// a boundary's `groups` select by name, so a second body of a name
    /// would be silently left out of it.
    fn check_body_names(&self) -> Result<()> {
        let names = self.body_names();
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

    fn check_block(&self, i: usize, b: &BlockSpec) -> Result<()> {
        let f = |k: &str| format!("blocks[{i}].{k}");
        self.known_material(f("material"), &b.material)?;
        finite_vec(f("origin_nm"), &b.origin_nm)?;
        if b.counts.contains(&0) {
            return Err(Error::invalid(
                f("counts"),
                format!("{:?}", b.counts),
                "every count must be at least 1",
            ));
        }
        positive(f("spacing_nm"), b.spacing_nm)
    }

    fn check_lammps_data(&self, i: usize, d: &LammpsDataSpec) -> Result<()> {
        for (k, m) in d.materials.iter().enumerate() {
            self.known_material(format!("lammps_data[{i}].materials[{k}]"), m)?;
        }
        positive(format!("lammps_data[{i}].spacing_nm"), d.spacing_nm)
    }

    /// The node count must fit the solver's 32-bit indices (n × 3 < 2³¹):
    /// checked here, before anything is allocated. Blames the first body
    /// with which the running total (families, CNTs, blocks) goes over.
    fn check_node_count(&self) -> Result<()> {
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
        let too_many = format!("the scene would exceed {MAX_NODES} nodes");
        for (i, c) in self.cnts.iter().enumerate() {
            let rings = (c.length_nm / c.ring_spacing_nm).min(1e18) as u128 + 1;
            total += rings * c.nodes_per_ring as u128;
            if total > MAX_NODES {
                let field = format!("cnts[{i}].nodes_per_ring");
                return Err(Error::invalid(field, c.nodes_per_ring, too_many));
            }
        }
        for (i, b) in self.blocks.iter().enumerate() {
            total += b.counts.iter().map(|&c| c as u128).product::<u128>();
            if total > MAX_NODES {
                let field = format!("blocks[{i}].counts");
                return Err(Error::invalid(field, format!("{:?}", b.counts), too_many));
            }
        }
        self.check_node_memory()
    }

    /// The nodes must fit half of the machine's memory at
    /// [`BYTES_PER_NODE`] each (where the memory is known), checked before
    /// the network is generated: a 800³ block (5.1e8 nodes, within the
    /// 32-bit bound) would otherwise be allocated until the process is
    /// killed. Blames the first body with which the running total goes
    /// over, naming the nodes and the memory.
    fn check_node_memory(&self) -> Result<()> {
        let Some(mem) = crate::base::bounded::total_memory() else {
            return Ok(());
        };
        let most = u128::from(mem / 2 / BYTES_PER_NODE);
        let bodies = self
            .families
            .iter()
            .enumerate()
            .map(|(i, f)| {
                (
                    format!("families[{i}].count"),
                    f.count.to_string(),
                    f.count as u128 * f.nodes_per_fiber as u128,
                )
            })
            .chain(self.cnts.iter().enumerate().map(|(i, c)| {
                let rings = (c.length_nm / c.ring_spacing_nm).min(1e18) as u128 + 1;
                (
                    format!("cnts[{i}].nodes_per_ring"),
                    c.nodes_per_ring.to_string(),
                    rings * c.nodes_per_ring as u128,
                )
            }))
            .chain(self.blocks.iter().enumerate().map(|(i, b)| {
                (
                    format!("blocks[{i}].counts"),
                    format!("{:?}", b.counts),
                    b.counts.iter().map(|&c| c as u128).product::<u128>(),
                )
            }));
        let mut total: u128 = 0;
        for (field, value, nodes) in bodies {
            total += nodes;
            if total > most {
                return Err(Error::invalid(
                    field,
                    value,
                    format!(
                        "the scene would have up to {total} nodes, about {:.1} GiB at {BYTES_PER_NODE} bytes a node, above half of this machine's {:.1} GiB of memory ({most} nodes)",
                        (total * u128::from(BYTES_PER_NODE)) as f64 / (1u64 << 30) as f64,
                        mem as f64 / (1u64 << 30) as f64
                    ),
                ));
            }
        }
        Ok(())
    }

    fn check_boundary(&self, i: usize, bc: &BoundarySpec) -> Result<()> {
        let f = |k: &str| format!("boundary[{i}].{k}");
        let earlier = self.boundary[..i].iter().map(|o| o.name.as_str());
        not_earlier(f("name"), &bc.name, earlier, "boundary condition")?;
        if bc.name.is_empty() || bc.name.contains([',', ' ', '"']) {
            return Err(Error::invalid(
                f("name"),
                format!("{:?}", bc.name),
                "must be non-empty, without spaces, commas or quotes (it names CSV columns)",
            ));
        }
        bc.region.build(&f("region"))?;
        let bodies = self.body_names();
        for g in &bc.groups {
            if !bodies.iter().any(|(_, n)| n == g) {
                return Err(Error::invalid(
                    f("groups"),
                    g,
                    "no family, CNT, block or lammps_data of that name",
                ));
            }
        }
        check_boundary_values(i, bc)
    }

    fn check_vdw(&self, v: &VdwSpec) -> Result<()> {
        nonneg("vdw.hamaker_aj".into(), v.hamaker_aj)?;
        positive("vdw.cutoff_factor".into(), v.cutoff_factor)?;
        positive("vdw.cap_factor".into(), v.cap_factor)?;
        if v.cap_factor >= v.cutoff_factor {
            return Err(Error::invalid(
                "vdw.cap_factor",
                v.cap_factor,
                format!("must be below cutoff_factor = {}", fmt_num(v.cutoff_factor)),
            ));
        }
        nonneg("vdw.skin_nm".into(), v.skin_nm)?;
        for (k, p) in v.pairs.iter().enumerate() {
            self.check_vdw_pair(k, p, v.cap_factor)?;
        }
        Ok(())
    }

    fn check_vdw_pair(&self, k: usize, p: &VdwPairSpec, cap_factor: f64) -> Result<()> {
        let f = |x: &str| format!("vdw.pairs[{k}].{x}");
        for (q, m) in p.materials.iter().enumerate() {
            self.known_material(format!("vdw.pairs[{k}].materials[{q}]"), m)?;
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
            if c <= cap_factor * sigma {
                return Err(Error::invalid(
                    f("cutoff_nm"),
                    fmt_num(c),
                    format!(
                        "must exceed cap_factor × sigma_nm = {}",
                        fmt_num(cap_factor * sigma)
                    ),
                ));
            }
        }
        Ok(())
    }

    /// `name` is one of the scene's materials.
    fn known_material(&self, field: String, name: &str) -> Result<()> {
        if self.material_index(name).is_none() {
            return Err(Error::invalid(field, name, self.known_materials()));
        }
        Ok(())
    }

    fn known_materials(&self) -> String {
        let names: Vec<&str> = self.materials.iter().map(|m| m.name.as_str()).collect();
        format!("no material of that name (materials: {names:?})")
    }
}
