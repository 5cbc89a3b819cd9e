//! The model the solver runs on: nodes (structure of arrays, from the
//! network), materials, and bond families as flat CSR arrays.
//!
//! Bonds are formed once, from the reference configuration
//! ([`bonds::form_bonds`]), and stored twice (i→j in row i and j→i in row
//! j), so that each node gathers its own force without scatter or atomics.
//! The model does not change during a run: which bonds are broken, their
//! break logs and separation histories are the run's ([`BondStates`]).

mod bond_count;
pub mod bond_state;
pub mod bonds;
pub mod calibrate;
pub mod family;
pub mod network;
pub mod stretch;

pub use bond_state::{BondStates, ChunkFamily, ChunkMut, ChunkParams, ChunkState, RowParams};
pub use family::{BondEntry, BondFamily, BondKind, BondParams, BreakEvent, BROKEN};
pub use stretch::StretchLimits;

use crate::base::error::{Error, Result};
use crate::input::scene::{BondsSpec, MaterialSpec, Scene};
use crate::model::network::{Body, BodyKind, Group, Network, Nodes};

/// A model: nodes, bodies, materials and bonds.
#[derive(Debug)]
pub struct Model {
    /// Nodes in their reference configuration.
    pub nodes: Nodes,
    /// Bodies (fibers, CNTs, solids): contiguous node ranges.
    pub bodies: Vec<Body>,
    /// Groups (families, CNTs, blocks).
    pub groups: Vec<Group>,
    /// Materials, indexed by `nodes.material`.
    pub materials: Vec<Material>,
    /// Bond families.
    pub bonds: Vec<BondFamily>,
    /// Micromodulus of each body's own bonds, GPa/nm² (0 if it has none).
    pub body_micromodulus: Vec<f64>,
    /// Horizon of each body, nm.
    pub body_horizon: Vec<f64>,
    /// Where each group comes from in the scene, by group index.
    pub group_origins: Vec<GroupOrigin>,
    /// `bonds.horizon_factor`: each body's horizon over its spacing.
    pub horizon_factor: f64,
}

/// The scene table a group comes from, and its index in that table.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct GroupOrigin {
    /// The table: `families`, `cnts`, `blocks` or `lammps_data`.
    pub table: &'static str,
    /// The group's index in the table.
    pub index: usize,
}

/// The origin of every group of a network, its groups being the scene's
/// families, CNTs, blocks and `[[lammps_data]]` bodies in that order:
/// fibers are families, CNTs are CNTs, and solids are blocks up to
/// `blocks` of them, `[[lammps_data]]` bodies after.
fn group_origins(groups: &[Group], blocks: usize) -> Vec<GroupOrigin> {
    let mut seen = [0usize; 4];
    groups
        .iter()
        .map(|g| {
            let t = match g.kind {
                BodyKind::Fiber => 0,
                BodyKind::Cnt => 1,
                BodyKind::Solid if seen[2] < blocks => 2,
                BodyKind::Solid => 3,
            };
            seen[t] += 1;
            GroupOrigin {
                table: ["families", "cnts", "blocks", "lammps_data"][t],
                index: seen[t] - 1,
            }
        })
        .collect()
}

/// A material as the force terms read it.
#[derive(Clone, Debug, PartialEq)]
pub struct Material {
    /// Name (vdW pairs name their materials).
    pub name: String,
    /// Young's modulus E, GPa.
    pub youngs_modulus_gpa: f64,
    /// Mass density ρ, fg/nm³.
    pub density_fg_per_nm3: f64,
    /// Mass density as the input gave it, kg/m³ (for messages that name
    /// the input).
    pub density_kg_per_m3: f64,
    /// Critical bond stretch s0 (infinite: unbreakable).
    pub critical_stretch: f64,
}

impl From<&MaterialSpec> for Material {
    fn from(m: &MaterialSpec) -> Material {
        Material {
            name: m.name.clone(),
            youngs_modulus_gpa: m.youngs_modulus_gpa,
            density_fg_per_nm3: m.density_fg_per_nm3(),
            density_kg_per_m3: m.density_kg_per_m3,
            critical_stretch: m.critical_stretch,
        }
    }
}

/// Checks that every family covers the model's `n` nodes. What the
/// vectorised bond loop relies on within a family (partners below its node
/// count, parameter indices inside its table, 32-bit gathers) holds by
/// construction ([`BondFamily::new`]); the loop asserts the node count
/// against the positions it is given.
fn check_bonds(families: &[BondFamily], n: usize) -> Result<()> {
    if n.saturating_mul(3) >= i32::MAX as usize {
        return Err(Error::invalid(
            "nodes",
            n,
            "more than 715 million nodes are not supported",
        ));
    }
    for f in families {
        if f.node_count() != n {
            return Err(Error::Internal(format!(
                "bond family {:?} is inconsistent",
                f.kind
            )));
        }
    }
    Ok(())
}

impl Model {
    /// Generates the scene's network and forms its bonds.
    pub fn from_scene(scene: &Scene) -> Result<Model> {
        let net = network::generate(scene)?;
        let mut model = Model::from_network(net, scene.materials.clone(), &scene.bonds)?;
        model.group_origins = group_origins(&model.groups, scene.blocks.len());
        Ok(model)
    }

    /// Forms the bonds of a network (its solids taken as blocks in
    /// [`Model::group_origins`]).
    pub fn from_network(
        net: Network,
        materials: Vec<MaterialSpec>,
        spec: &BondsSpec,
    ) -> Result<Model> {
        if let Some(&m) = net
            .nodes
            .material
            .iter()
            .find(|&&m| m as usize >= materials.len())
        {
            return Err(Error::invalid(
                "materials",
                m,
                "a node refers to a material index that does not exist",
            ));
        }
        let formed = bonds::form_bonds(&net, &materials, spec)?;
        check_bonds(&formed.families, net.nodes.len())?;
        let group_origins = group_origins(&net.groups, usize::MAX);
        Ok(Model {
            nodes: net.nodes,
            bodies: net.bodies,
            groups: net.groups,
            materials: materials.iter().map(Material::from).collect(),
            bonds: formed.families,
            body_micromodulus: formed.body_micromodulus,
            body_horizon: formed.body_horizon,
            group_origins,
            horizon_factor: spec.horizon_factor,
        })
    }

    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// Whether the model has no nodes.
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    /// Number of bonds (each counted once, not per direction).
    pub fn bond_count(&self) -> usize {
        self.bonds.iter().map(|f| f.entries()).sum::<usize>() / 2
    }

    /// Directed bond entries (each bond appears twice).
    pub fn bond_entries(&self) -> usize {
        self.bonds.iter().map(|f| f.entries()).sum()
    }

    /// Memory per bond entry, bytes: partner u32, own parameter index u32
    /// and the run's broken bit ([`BondStates`]), plus the parameter
    /// tables and row offsets spread over the entries.
    pub fn bytes_per_bond_entry(&self) -> f64 {
        let entries = self.bond_entries().max(1) as f64;
        let extra: usize = self
            .bonds
            .iter()
            .map(|f| std::mem::size_of_val(f.offsets()) + std::mem::size_of_val(f.table()))
            .sum();
        (4 + 4) as f64 + 1.0 / 8.0 + extra as f64 / entries
    }

    /// Stable time step of Silling & Askari (2005, eq. 6.4):
    /// Δt_i = sqrt(2ρ_i / Σ_j V_j c_ij/|ξ_ij|), minimised over nodes; returns
    /// (Δt in ns, the node that sets it). Nodes with no bonds impose no
    /// limit; a model without bonds returns (∞, None).
    pub fn stable_dt(&self) -> (f64, Option<usize>) {
        let mut best = (f64::INFINITY, None);
        for i in 0..self.len() {
            let sum = self.bond_stiffness(i);
            if sum > 0.0 {
                let dt = (2.0 * self.nodes.density[i] / sum).sqrt();
                if dt < best.0 {
                    best = (dt, Some(i));
                }
            }
        }
        best
    }

    /// Σ_j c ν V_j / L over node i's bonds (broken or not): the force
    /// density on i per nm of displacement its bonds give (Silling &
    /// Askari 2005, eq. 6.4; L = |ξ| but for short crossovers).
    pub fn bond_stiffness(&self, i: usize) -> f64 {
        let mut sum = 0.0;
        for f in &self.bonds {
            for b in f.row_range(i) {
                // coef = c ν V_j: V_j c/|ξ| with the partial-volume factor.
                let p = f.params(b);
                sum += p.coef * p.inv_len;
            }
        }
        sum
    }

    /// Damage of every node, its bonds broken as in `bonds` (the run's
    /// states of this model's families): φ_i = 1 − Σ_intact V_j / Σ_all
    /// V_j over its bonds (LAMMPS compute damage/atom; no partial-volume
    /// factor); 0 for a node without bonds.
    pub fn damage(&self, bonds: &BondStates) -> Vec<f64> {
        (0..self.len())
            .map(|i| {
                let (mut all, mut intact) = (0.0, 0.0);
                for (fi, f) in self.bonds.iter().enumerate() {
                    for b in f.row_range(i) {
                        let v = self.nodes.volume[f.partner(b) as usize];
                        all += v;
                        if !bonds.is_broken(fi, b) {
                            intact += v;
                        }
                    }
                }
                if all > 0.0 {
                    1.0 - intact / all
                } else {
                    0.0
                }
            })
            .collect()
    }

    /// Whether nodes i and j are joined by a bond intact in `bonds` (the
    /// run's states of this model's families; binary search in each
    /// family's sorted row of i).
    pub fn intact_bond(&self, bonds: &BondStates, i: usize, j: usize) -> bool {
        self.bond_entry(i, j)
            .is_some_and(|(f, b)| !bonds.is_broken(f, b))
    }

    /// The (family, entry) of the bond i→j, if there is one (broken or not).
    pub fn bond_entry(&self, i: usize, j: usize) -> Option<(usize, usize)> {
        let j = j as u32;
        self.bonds.iter().enumerate().find_map(|(fi, f)| {
            let r = f.row_range(i);
            f.partners()[r.clone()]
                .binary_search(&j)
                .ok()
                .map(|k| (fi, r.start + k))
        })
    }
}
