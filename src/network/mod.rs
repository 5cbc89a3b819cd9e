//! The node set of a scene: fibers grown by the paper's algorithm, CNT
//! tubes, and the structure-of-arrays layout the solver runs on.
//!
//! Nodes of one body (a fiber or a CNT) are contiguous, in growth order,
//! so that bonds along a fiber are near in memory. Ids in output files are
//! the node index + 1 (as LAMMPS numbers atoms from 1).

mod cnt;
mod fiber;
mod stats;

pub use cnt::cnt_nodes;
pub use fiber::{grow_fiber, FiberGrowth, FiberParams};
pub use stats::{expected_mean_cosine, FamilyStats, Stats};

use crate::error::{Error, Result};
use crate::geometry::{Region, Vec3};
use crate::scene::{DirectionMode, FamilySpec, Scene, SeedDistribution};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

/// Largest relative difference between a LAMMPS data file's per-atom
/// density (after the unit conversion) and its material's
/// `density_kg_per_m3`: beyond it the file is refused, naming the atom.
pub const DATA_DENSITY_TOL: f64 = 1e-9;

/// What a body is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum BodyKind {
    /// A fiber (1-D string of nodes) of a family.
    Fiber,
    /// A carbon nanotube (rings of nodes).
    Cnt,
    /// A 3-D solid (lattice block or LAMMPS data).
    Solid,
}

/// One body: a contiguous range of nodes.
#[derive(Clone, Debug, PartialEq)]
pub struct Body {
    /// Fiber or CNT.
    pub kind: BodyKind,
    /// Index into [`Network::groups`].
    pub group: u32,
    /// First node index.
    pub start: usize,
    /// Number of nodes.
    pub len: usize,
    /// Whether the fiber stopped before `nodes_per_fiber` (domain edge).
    pub cut_short: bool,
}

impl Body {
    /// The node indices of the body.
    pub fn range(&self) -> std::ops::Range<usize> {
        self.start..self.start + self.len
    }
}

/// A group of bodies: a fiber family or one CNT.
#[derive(Clone, Debug, PartialEq)]
pub struct Group {
    /// Name, from the scene.
    pub name: String,
    /// Fiber family or CNT.
    pub kind: BodyKind,
    /// Material index.
    pub material: u32,
    /// Node spacing along a fiber (ring spacing for a CNT), nm.
    pub spacing_nm: f64,
    /// Fiber (or tube) diameter, nm.
    pub diameter_nm: f64,
    /// Fixed preferred direction of the family, if any.
    pub direction: Option<Vec3>,
    /// Direction mode (fibers).
    pub direction_mode: Option<DirectionMode>,
    /// Waviness σ of the family (fibers).
    pub sigma: Option<f64>,
    /// Nodes on each ring (CNTs).
    pub nodes_per_ring: Option<usize>,
    /// Wall thickness (CNTs), diameter (fibers) or spacing (solids), nm:
    /// the size a node stands for across its surface.
    pub thickness_nm: f64,
}

/// Nodes as a structure of arrays.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Nodes {
    /// Reference positions, nm.
    pub position: Vec<Vec3>,
    /// Body index (the `fiber` column of `nodes.csv`).
    pub body: Vec<u32>,
    /// Group index (the `family` column).
    pub group: Vec<u32>,
    /// Material index.
    pub material: Vec<u32>,
    /// Node volume, nm³.
    pub volume: Vec<f64>,
    /// Mass density, fg/nm³.
    pub density: Vec<f64>,
}

impl Nodes {
    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.position.len()
    }
    /// Whether there are no nodes.
    pub fn is_empty(&self) -> bool {
        self.position.is_empty()
    }
    fn push(&mut self, p: Vec3, body: u32, group: u32, material: u32, volume: f64, density: f64) {
        self.position.push(p);
        self.body.push(body);
        self.group.push(group);
        self.material.push(material);
        self.volume.push(volume);
        self.density.push(density);
    }
}

/// A generated network: nodes, bodies and groups, and the generation
/// statistics.
#[derive(Debug)]
pub struct Network {
    /// All nodes.
    pub nodes: Nodes,
    /// Fibers then CNTs, in scene order.
    pub bodies: Vec<Body>,
    /// Fiber families then CNTs, in scene order.
    pub groups: Vec<Group>,
    /// Statistics of the generation.
    pub stats: Stats,
}

/// Seed of the random stream of fiber `fiber` of family `family`: every
/// fiber has its own ChaCha8 stream, so results do not depend on threads.
pub fn fiber_rng(seed: u64, family: usize, fiber: usize) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(((family as u64) << 32) | fiber as u64);
    rng
}

/// Regions of one family, built and checked.
struct FamilyRegions {
    domain: Box<dyn Region>,
    domain_volume: f64,
    seed: Box<dyn Region>,
}

fn family_regions(scene: &Scene, i: usize, fam: &FamilySpec) -> Result<FamilyRegions> {
    let (domain_spec, domain_field) = match &fam.domain {
        Some(d) => (d, format!("families[{i}].domain")),
        None => (
            scene.domain.as_ref().expect("validated: a domain exists"),
            "domain".to_string(),
        ),
    };
    let (domain, dv) = domain_spec.build_nonempty(&domain_field)?;
    let seed_field = format!("families[{i}].seed_region");
    let (seed, _) = fam.seed_region.build_nonempty(&seed_field)?;
    // The seed region must overlap the domain: probe it with a fixed stream.
    let mut rng = fiber_rng(scene.seed, i, u32::MAX as usize);
    let overlaps = (0..4096).any(|_| {
        seed.sample_uniform(&mut rng)
            .is_some_and(|p| domain.contains(&p))
    });
    if !overlaps {
        return Err(Error::invalid(
            seed_field,
            format!("{:?}", fam.seed_region),
            format!(
                "lies outside the family's domain (`{domain_field}`): no seed point can be placed"
            ),
        ));
    }
    // More fibers than fit: their volume would exceed the domain's.
    let area = std::f64::consts::PI * fam.diameter_nm * fam.diameter_nm / 4.0;
    let fiber_volume = fam.count as f64 * fam.nodes_per_fiber as f64 * area * fam.spacing_nm;
    if fiber_volume > dv {
        return Err(Error::invalid(
            format!("families[{i}].count"),
            fam.count,
            format!(
                "{} fibers of {} nodes ({fiber_volume:.4e} nm³ of fiber) do not fit in the domain ({dv:.4e} nm³)",
                fam.count, fam.nodes_per_fiber
            ),
        ));
    }
    Ok(FamilyRegions {
        domain,
        domain_volume: dv,
        seed,
    })
}

/// The nodes, bodies and groups of a network as they are placed, body
/// after body (families, then CNTs, blocks and data bodies).
#[derive(Default)]
struct Parts {
    nodes: Nodes,
    bodies: Vec<Body>,
    groups: Vec<Group>,
}

/// What the nodes of a uniform body share: material index, volume (nm³)
/// and density (fg/nm³).
#[derive(Clone, Copy)]
struct NodeProps {
    material: u32,
    volume: f64,
    density: f64,
}

impl Parts {
    /// The index the next group gets.
    fn next_group(&self) -> u32 {
        self.groups.len() as u32
    }
    /// The index the next body gets.
    fn next_body(&self) -> u32 {
        self.bodies.len() as u32
    }
    /// Adds a body of `kind` in group `group` whose nodes, at `points`, all
    /// have the properties `props`.
    fn push_body(
        &mut self,
        kind: BodyKind,
        group: u32,
        props: NodeProps,
        points: impl IntoIterator<Item = Vec3>,
        cut_short: bool,
    ) {
        let (body, start) = (self.next_body(), self.nodes.len());
        for p in points {
            self.nodes
                .push(p, body, group, props.material, props.volume, props.density);
        }
        self.close_body(kind, group, start, cut_short);
    }
    /// Adds the body of `kind` in group `group` whose nodes are those
    /// pushed from `start` on.
    fn close_body(&mut self, kind: BodyKind, group: u32, start: usize, cut_short: bool) {
        self.bodies.push(Body {
            kind,
            group,
            start,
            len: self.nodes.len() - start,
            cut_short,
        });
    }
}

/// The index and density (fg/nm³) of the scene's material `name` (the
/// scene checked that it exists).
fn material_of(scene: &Scene, name: &str) -> (u32, f64) {
    let material = scene.material_index(name).expect("validated") as u32;
    (
        material,
        scene.materials[material as usize].density_fg_per_nm3(),
    )
}

/// Grows every fiber family (one group each); returns each family's domain
/// volume.
fn place_families(scene: &Scene, parts: &mut Parts) -> Result<Vec<f64>> {
    let mut domain_volumes = Vec::new();
    for (fi, fam) in scene.families.iter().enumerate() {
        let regions = family_regions(scene, fi, fam)?;
        let (material, rho) = material_of(scene, &fam.material);
        let direction = fam
            .direction
            .map(|d| Vec3::new(d[0], d[1], d[2]).normalize());
        let params = FiberParams {
            nodes: fam.nodes_per_fiber,
            spacing: fam.spacing_nm,
            sigma: fam.sigma,
            beta: fam.beta,
            max_attempts: fam.max_attempts,
            mode: fam.direction_mode,
            when_blocked: fam.when_blocked,
            direction,
        };
        let seed_mean = fam
            .seed_mean_nm
            .map(|m| Vec3::new(m[0], m[1], m[2]))
            .unwrap_or_else(|| regions.seed.bounding_box().center());
        let seed_std = fam
            .seed_std_nm
            .map(|s| Vec3::new(s[0], s[1], s[2]))
            .unwrap_or_else(Vec3::zeros);
        let grown: Vec<Result<FiberGrowth>> = (0..fam.count)
            .into_par_iter()
            .map(|k| {
                let mut rng = fiber_rng(scene.seed, fi, k);
                let seed_point = draw_seed(&regions, fam.seed_distribution, &seed_mean, &seed_std, &mut rng)
                    .ok_or_else(|| {
                        Error::Generation(format!(
                            "family `{}` fiber {k}: no seed point inside both `families[{fi}].seed_region` and the domain after {} draws",
                            fam.name,
                            crate::geometry::MAX_SAMPLE_TRIES
                        ))
                    })?;
                Ok(grow_fiber(&params, seed_point, regions.domain.as_ref(), &mut rng))
            })
            .collect();
        let area = std::f64::consts::PI * fam.diameter_nm * fam.diameter_nm / 4.0;
        // Node volume: cross-section times the node's share of fiber length,
        // A·δ (each node stands for one segment length).
        let props = NodeProps {
            material,
            volume: area * fam.spacing_nm,
            density: rho,
        };
        let group = parts.next_group();
        for g in grown {
            let g = g?;
            parts.push_body(BodyKind::Fiber, group, props, g.points, g.cut_short);
        }
        parts.groups.push(Group {
            name: fam.name.clone(),
            kind: BodyKind::Fiber,
            material,
            spacing_nm: fam.spacing_nm,
            diameter_nm: fam.diameter_nm,
            direction,
            direction_mode: Some(fam.direction_mode),
            sigma: Some(fam.sigma),
            nodes_per_ring: None,
            thickness_nm: fam.diameter_nm,
        });
        domain_volumes.push(regions.domain_volume);
    }
    Ok(domain_volumes)
}

/// Places every CNT (one body and one group each).
fn place_cnts(scene: &Scene, parts: &mut Parts) {
    for c in &scene.cnts {
        let (material, density) = material_of(scene, &c.material);
        let group = parts.next_group();
        let (pts, volume) = cnt_nodes(c);
        let props = NodeProps {
            material,
            volume,
            density,
        };
        parts.push_body(BodyKind::Cnt, group, props, pts, false);
        parts.groups.push(Group {
            name: c.name.clone(),
            kind: BodyKind::Cnt,
            material,
            spacing_nm: c.ring_spacing_nm,
            diameter_nm: c.diameter_nm,
            direction: Some(Vec3::new(c.axis[0], c.axis[1], c.axis[2]).normalize()),
            direction_mode: None,
            sigma: None,
            nodes_per_ring: Some(c.nodes_per_ring),
            thickness_nm: c.wall_thickness_nm,
        });
    }
}

/// Places every lattice block (one body and one group each).
fn place_blocks(scene: &Scene, parts: &mut Parts) {
    for b in &scene.blocks {
        let (material, density) = material_of(scene, &b.material);
        let group = parts.next_group();
        let o = Vec3::new(b.origin_nm[0], b.origin_nm[1], b.origin_nm[2]);
        let h = b.spacing_nm;
        let [nx, ny, nz] = b.counts;
        // x fastest, as LAMMPS create_atoms orders a lattice.
        let points = (0..nz).flat_map(|k| {
            (0..ny).flat_map(move |j| {
                (0..nx).map(move |i| o + Vec3::new(i as f64, j as f64, k as f64) * h)
            })
        });
        let props = NodeProps {
            material,
            volume: h * h * h,
            density,
        };
        parts.push_body(BodyKind::Solid, group, props, points, false);
        parts.groups.push(solid_group(&b.name, material, h));
    }
}

/// The bodies of a data file's atoms (sorted by id), as (first atom, atom
/// count): one per molecule when the file has molecule ids, else one. A
/// body's nodes are contiguous, so a molecule's atoms must be contiguous in
/// id order (as `perinet export-lammps` writes them); refused otherwise,
/// naming the file, the molecule and two of its atoms apart.
fn molecule_runs(
    atoms: &[crate::formats::lammps_data::PeriAtom],
    di: usize,
    path: &std::path::Path,
) -> Result<Vec<(usize, usize)>> {
    if atoms.iter().all(|a| a.molecule.is_none()) {
        return Ok(vec![(0, atoms.len())]);
    }
    let mut runs: Vec<(usize, usize)> = Vec::new();
    let mut seen: std::collections::HashMap<u64, usize> = std::collections::HashMap::new();
    for (k, a) in atoms.iter().enumerate() {
        if k > 0 && atoms[k - 1].molecule == a.molecule {
            runs.last_mut().expect("a run").1 += 1;
            continue;
        }
        let mol = a.molecule.expect("the reader gives every atom a molecule");
        if let Some(&first) = seen.get(&mol) {
            return Err(Error::invalid(
                format!("lammps_data[{di}].path"),
                path.display(),
                format!(
                    "molecule {mol} is split: atoms {} and {} are in it with other molecules' atoms between them (a body's atoms must be contiguous in atom-id order)",
                    atoms[first].id, a.id
                ),
            ));
        }
        seen.insert(mol, k);
        runs.push((k, 1));
    }
    Ok(runs)
}

/// Places the bodies of every LAMMPS data file (one group each; one body
/// per molecule, or one body when the file has no molecule ids).
fn place_lammps_data(scene: &Scene, parts: &mut Parts) -> Result<()> {
    for (di, d) in scene.lammps_data.iter().enumerate() {
        let path = scene.base_dir.join(&d.path);
        let atoms = crate::formats::lammps_data::read_peri_data(&path)?;
        if atoms.is_empty() {
            return Err(Error::invalid(
                format!("lammps_data[{di}].path"),
                path.display(),
                "the data file has no atoms (`0 atoms`): a lammps_data body needs at least one",
            ));
        }
        let (group, first_body) = (parts.next_group(), parts.next_body());
        let start = parts.nodes.len();
        // One body per molecule (run of atoms): each node in its own.
        let runs = molecule_runs(&atoms, di, &path)?;
        let body_of: Vec<u32> = runs
            .iter()
            .enumerate()
            .flat_map(|(k, &(_, len))| std::iter::repeat_n(first_body + k as u32, len))
            .collect();
        for (a, &body) in atoms.iter().zip(&body_of) {
            let m = d.materials.get(a.atom_type - 1).ok_or_else(|| {
                Error::invalid(
                    format!("lammps_data[{di}].materials"),
                    format!("{:?}", d.materials),
                    format!(
                        "{} has atom type {} but only {} materials are listed",
                        path.display(),
                        a.atom_type,
                        d.materials.len()
                    ),
                )
            })?;
            let material = scene.material_index(m).expect("validated") as u32;
            // The file is LAMMPS units nano (ag/nm³); perinet's unit is fg/nm³.
            let rho = crate::units::from_nano(crate::units::Quantity::Density, a.density);
            let mat = &scene.materials[material as usize];
            let want = mat.density_fg_per_nm3();
            if rho.is_nan() || (rho - want).abs() > DATA_DENSITY_TOL * want.abs() {
                return Err(Error::invalid(
                    format!("lammps_data[{di}].path"),
                    path.display(),
                    format!(
                        "atom {} has density {} ag/nm³ (= {} kg/m³), but its material `{}` has density_kg_per_m3 = {}: they differ by more than {DATA_DENSITY_TOL:e} relative",
                        a.id,
                        a.density,
                        // 12 significant digits: 1.3e-3 ag/nm³ reads as 1300.
                        format!("{:.11e}", rho * crate::units::KG_PER_M3_PER_FG_PER_NM3)
                            .parse::<f64>()
                            .unwrap_or(rho),
                        mat.name,
                        mat.density_kg_per_m3
                    ),
                ));
            }
            parts
                .nodes
                .push(a.position, body, group, material, a.volume, rho);
        }
        check_distinct_atoms(&parts.nodes.position[start..], &atoms, di, &path)?;
        for (from, len) in runs {
            parts.bodies.push(Body {
                kind: BodyKind::Solid,
                group,
                start: start + from,
                len,
                cut_short: false,
            });
        }
        parts.groups.push(solid_group(&d.name, 0, d.spacing_nm));
    }
    Ok(())
}

/// Generates the network of a scene (fibers in parallel, one random stream
/// per fiber: the result is the same on any number of threads).
pub fn generate(scene: &Scene) -> Result<Network> {
    let mut parts = Parts::default();
    let domain_volumes = place_families(scene, &mut parts)?;
    place_cnts(scene, &mut parts);
    place_blocks(scene, &mut parts);
    place_lammps_data(scene, &mut parts)?;
    let Parts {
        nodes,
        bodies,
        groups,
    } = parts;
    // The scene domain is usually every family's: reuse its volume then.
    let scene_domain_volume = match &scene.domain {
        Some(d) => match scene.families.iter().position(|f| f.domain.is_none()) {
            Some(i) => Some(domain_volumes[i]),
            None => Some(d.build_nonempty("domain")?.1),
        },
        None => None,
    };
    let stats = Stats::compute(
        &nodes,
        &bodies,
        &groups,
        &domain_volumes,
        scene_domain_volume,
    );
    Ok(Network {
        nodes,
        bodies,
        groups,
        stats,
    })
}

/// Two atoms of one data body at the same position would be joined by a
/// bond of zero length: infinite stiffness, a stable time step of 0 and a
/// 0/0 stretch. Rejected, naming the file and the two atom ids.
fn check_distinct_atoms(
    pos: &[Vec3],
    atoms: &[crate::formats::lammps_data::PeriAtom],
    di: usize,
    path: &std::path::Path,
) -> Result<()> {
    let key = |i: usize| [pos[i].x, pos[i].y, pos[i].z];
    let mut order: Vec<usize> = (0..pos.len()).collect();
    order.sort_by(|&a, &b| {
        let (ka, kb) = (key(a), key(b));
        ka[0]
            .total_cmp(&kb[0])
            .then(ka[1].total_cmp(&kb[1]))
            .then(ka[2].total_cmp(&kb[2]))
    });
    for w in order.windows(2) {
        if pos[w[0]] == pos[w[1]] {
            let (a, b) = (
                atoms[w[0]].id.min(atoms[w[1]].id),
                atoms[w[0]].id.max(atoms[w[1]].id),
            );
            return Err(Error::invalid(
                format!("lammps_data[{di}].path"),
                path.display(),
                format!(
                    "atoms {a} and {b} are both at {:?} nm (a bond between them would have zero length)",
                    pos[w[0]].as_slice()
                ),
            ));
        }
    }
    Ok(())
}

fn solid_group(name: &str, material: u32, spacing: f64) -> Group {
    Group {
        name: name.to_string(),
        kind: BodyKind::Solid,
        material,
        spacing_nm: spacing,
        diameter_nm: 0.0,
        direction: None,
        direction_mode: None,
        sigma: None,
        nodes_per_ring: None,
        thickness_nm: spacing,
    }
}

fn draw_seed(
    regions: &FamilyRegions,
    dist: SeedDistribution,
    mean: &Vec3,
    std: &Vec3,
    rng: &mut ChaCha8Rng,
) -> Option<Vec3> {
    for _ in 0..crate::geometry::MAX_SAMPLE_TRIES {
        let p = match dist {
            SeedDistribution::Uniform => regions.seed.sample_uniform(rng)?,
            SeedDistribution::Normal => regions.seed.sample_normal(mean, std, rng)?,
        };
        if regions.domain.contains(&p) {
            return Some(p);
        }
    }
    None
}
