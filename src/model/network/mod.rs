//! The node set of a scene: fibers grown by the paper's algorithm, CNT
//! tubes, and the structure-of-arrays layout the solver runs on.
//!
//! Nodes of one body (a fiber or a CNT) are contiguous, in growth order,
//! so that bonds along a fiber are near in memory. Ids in output files are
//! the node index + 1 (as LAMMPS numbers atoms from 1).

mod cnt;
mod data;
mod families;
mod fiber;
mod stats;

pub use cnt::cnt_nodes;
pub use families::fiber_rng;
pub use fiber::{grow_fiber, FiberGrowth, FiberParams, MeanDirection};
pub use stats::{expected_mean_cosine, FamilyStats, Stats};

use crate::base::error::Result;
use crate::base::geometry::Vec3;
use crate::input::scene::{DirectionMode, Scene};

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

/// Generates the network of a scene (fibers in parallel, one random stream
/// per fiber: the result is the same on any number of threads).
pub fn generate(scene: &Scene) -> Result<Network> {
    let mut parts = Parts::default();
    let domain_volumes = families::place_families(scene, &mut parts)?;
    place_cnts(scene, &mut parts);
    place_blocks(scene, &mut parts);
    data::place_lammps_data(scene, &mut parts)?;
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

/// The group of a solid body (a block, a data file) of `material` and
/// lattice `spacing` (nm).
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
