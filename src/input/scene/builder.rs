//! Scenes built in code: [`Scene::builder`] and constructors of the
//! sections with the scene format's defaults.
//!
//! A scene file and a builder give the same [`Scene`]: the builder fills
//! every key the file would leave out with the same default (the
//! constructors here and the sections' `Default` use the schema's own
//! default values), and [`SceneBuilder::build`] runs the same checks as
//! [`Scene::from_toml_str`] ([`Scene::validate`]), so a bad value is the
//! same error naming the same field. Two layers of scene files have no
//! builder counterpart: `extends` (build on a [`Scene`] with
//! [`SceneBuilder::from`]) and `preset` (give its knobs directly; the
//! values are in [`crate::input::scene::preset::PRESETS`]).
//!
//! ```
//! use perinet::input::scene::{BondsSpec, Crossover, FamilySpec, MaterialSpec, RegionSpec, RunSpec, Scene};
//! // A straight fiber of 20 nodes along +x, 10 steps.
//! let scene = Scene::builder("chain")
//!     .domain(RegionSpec::box_nm([-1.0, -1.0, -1.0], [25.0, 1.0, 1.0]))
//!     .material(MaterialSpec::new("pa", 2.0, 1000.0))
//!     .family(
//!         FamilySpec::straight("f")
//!             .material("pa")
//!             .nodes_per_fiber(20)
//!             .spacing_nm(1.0)
//!             .diameter_nm(1.0)
//!             .direction([1.0, 0.0, 0.0])
//!             .seed_region(RegionSpec::box_nm([0.0; 3], [1e-6; 3])),
//!     )
//!     .bonds(BondsSpec { crossover: Crossover::Decoupled, ..BondsSpec::default() })
//!     .with_run(RunSpec { steps: Some(10), ..RunSpec::default() })
//!     .build()
//!     .unwrap();
//! let text = r#"
//! name = "chain"
//! domain = { shape = "box", min_nm = [-1, -1, -1], max_nm = [25, 1, 1] }
//! [[materials]]
//! name = "pa"
//! youngs_modulus_gpa = 2
//! density_kg_per_m3 = 1000
//! [[families]]
//! name = "f"
//! material = "pa"
//! count = 1
//! nodes_per_fiber = 20
//! spacing_nm = 1
//! diameter_nm = 1
//! sigma = 0
//! direction = [1, 0, 0]
//! seed_region = { shape = "box", min_nm = [0, 0, 0], max_nm = [1e-6, 1e-6, 1e-6] }
//! [bonds]
//! crossover = "decoupled"
//! [run]
//! steps = 10
//! "#;
//! assert_eq!(scene, Scene::from_toml_str(text, "chain.toml", &[]).unwrap());
//! ```
//!
//! A bad value is refused by `build`, naming the field as a scene file's
//! error does:
//!
//! ```
//! use perinet::input::scene::{MaterialSpec, Scene};
//! let e = Scene::builder("bad")
//!     .material(MaterialSpec::new("pa", -2.0, 1000.0))
//!     .build()
//!     .unwrap_err();
//! assert!(e.to_string().contains("materials[0].youngs_modulus_gpa"), "{e}");
//! ```

use super::{
    default_axis, default_beta, default_blocked, default_dist, default_max_attempts, default_mode,
    default_s0, default_seed, default_wall, BendingSpec, BlockSpec, BondsSpec, BoundaryKind,
    BoundarySpec, CntSpec, ContactSpec, FamilyDirection, FamilySpec, IndenterShape, IndenterSpec,
    InitialVelocitySpec, LammpsDataSpec, LammpsSpec, MaterialSpec, RegionSpec, RunSpec, Scene,
    VdwSpec,
};
use crate::base::error::{Error, Result};
use std::path::PathBuf;

/// Builds a [`Scene`] in code, section by section (see the [module
/// docs](self)). Every section left out has the scene format's default;
/// [`SceneBuilder::build`] checks the values.
#[derive(Clone, Debug)]
#[must_use = "a builder does nothing until `build` is called"]
pub struct SceneBuilder {
    scene: Scene,
}

impl Scene {
    /// A builder of a scene named `name` with every section at the scene
    /// format's default (as a file holding only `name = "..."`).
    pub fn builder(name: impl Into<String>) -> SceneBuilder {
        SceneBuilder {
            scene: Scene {
                name: name.into(),
                description: String::new(),
                seed: default_seed(),
                domain: None,
                materials: Vec::new(),
                families: Vec::new(),
                cnts: Vec::new(),
                blocks: Vec::new(),
                lammps_data: Vec::new(),
                bonds: BondsSpec::default(),
                run: RunSpec::default(),
                boundary: Vec::new(),
                contact: None,
                vdw: None,
                bending: None,
                initial_velocity: None,
                lammps: LammpsSpec::default(),
                preset: None,
                extends: None,
                base_dir: PathBuf::new(),
            },
        }
    }
}

impl Scene {
    /// The scene as TOML text, as a run writes it to `scene.toml`: the
    /// text a scene file would hold (every key, defaults included), which
    /// [`Scene::from_toml_str`] reads back to this scene (`base_dir` is
    /// not part of it). For a built scene that a command line reads.
    pub fn to_toml(&self) -> Result<String> {
        toml::to_string(self)
            .map_err(|e| Error::Internal(format!("scene `{}` as TOML: {e}", self.name)))
    }
}

/// A builder that starts from a whole scene (a parsed one, or one built
/// before), to change some of it and check it again.
impl From<Scene> for SceneBuilder {
    fn from(scene: Scene) -> SceneBuilder {
        SceneBuilder { scene }
    }
}

impl SceneBuilder {
    /// Free text (`description`).
    pub fn description(mut self, text: impl Into<String>) -> Self {
        self.scene.description = text.into();
        self
    }

    /// The seed of every random draw (`seed`).
    pub fn seed(mut self, seed: u64) -> Self {
        self.scene.seed = seed;
        self
    }

    /// The default domain of the fiber families (`domain`).
    pub fn domain(mut self, region: RegionSpec) -> Self {
        self.scene.domain = Some(region);
        self
    }

    /// Adds a material (`[[materials]]`).
    pub fn material(mut self, material: MaterialSpec) -> Self {
        self.scene.materials.push(material);
        self
    }

    /// Adds a fiber family (`[[families]]`).
    pub fn family(mut self, family: FamilySpec) -> Self {
        self.scene.families.push(family);
        self
    }

    /// Adds a carbon nanotube (`[[cnts]]`).
    pub fn cnt(mut self, cnt: CntSpec) -> Self {
        self.scene.cnts.push(cnt);
        self
    }

    /// Adds a lattice block (`[[blocks]]`).
    pub fn block(mut self, block: BlockSpec) -> Self {
        self.scene.blocks.push(block);
        self
    }

    /// Adds a body read from a LAMMPS data file (`[[lammps_data]]`; a
    /// relative path resolves against [`SceneBuilder::base_dir`]).
    pub fn lammps_data(mut self, data: LammpsDataSpec) -> Self {
        self.scene.lammps_data.push(data);
        self
    }

    /// How bonds form (`[bonds]`).
    pub fn bonds(mut self, bonds: BondsSpec) -> Self {
        self.scene.bonds = bonds;
        self
    }

    /// Run control (`[run]`).
    pub fn with_run(mut self, run: RunSpec) -> Self {
        self.scene.run = run;
        self
    }

    /// Adds a boundary condition (`[[boundary]]`).
    pub fn boundary(mut self, boundary: BoundarySpec) -> Self {
        self.scene.boundary.push(boundary);
        self
    }

    /// Turns contact on with these parameters (`[contact]`).
    pub fn contact(mut self, contact: ContactSpec) -> Self {
        self.scene.contact = Some(contact);
        self
    }

    /// Turns fiber bending on with these parameters (`[bending]`).
    pub fn bending(mut self, bending: BendingSpec) -> Self {
        self.scene.bending = Some(bending);
        self
    }

    /// Turns van der Waals on with these parameters (`[vdw]`).
    pub fn vdw(mut self, vdw: VdwSpec) -> Self {
        self.scene.vdw = Some(vdw);
        self
    }

    /// The initial velocity field (`[initial_velocity]`).
    pub fn initial_velocity(mut self, velocity: InitialVelocitySpec) -> Self {
        self.scene.initial_velocity = Some(velocity);
        self
    }

    /// The directory relative data paths resolve against (a scene file's
    /// own directory; default: the working directory).
    pub fn base_dir(mut self, dir: impl Into<PathBuf>) -> Self {
        self.scene.base_dir = dir.into();
        self
    }

    /// Changes any part of the scene in place: for what the other methods
    /// do not reach (one key of a section, an entry added before).
    ///
    /// ```
    /// use perinet::input::scene::{BlockSpec, MaterialSpec, Scene};
    /// let s = Scene::builder("s")
    ///     .material(MaterialSpec::new("m", 2.0, 1000.0))
    ///     .block(BlockSpec::new("b", "m", [0.0; 3], [3, 3, 3], 1.0))
    ///     .with(|s| s.run.steps = Some(5))
    ///     .build()
    ///     .unwrap();
    /// assert_eq!(s.run.steps, Some(5));
    /// ```
    pub fn with(mut self, edit: impl FnOnce(&mut Scene)) -> Self {
        edit(&mut self.scene);
        self
    }

    /// The scene, after the checks a scene file passes
    /// ([`Scene::validate`]): the first bad value is an error naming its
    /// field and value.
    pub fn build(self) -> Result<Scene> {
        self.scene.validate()?;
        Ok(self.scene)
    }
}

impl RegionSpec {
    /// The axis-aligned box from `min_nm` to `max_nm` (`shape = "box"`).
    pub fn box_nm(min_nm: [f64; 3], max_nm: [f64; 3]) -> RegionSpec {
        RegionSpec::Box { min_nm, max_nm }
    }

    /// The box of half-size `half_nm` around the point `p_nm`: from
    /// p − h to p + h on each axis (a region that holds one node).
    pub fn around(p_nm: [f64; 3], half_nm: f64) -> RegionSpec {
        RegionSpec::box_nm(p_nm.map(|x| x - half_nm), p_nm.map(|x| x + half_nm))
    }
}

impl MaterialSpec {
    /// A material of Young's modulus `youngs_modulus_gpa` (GPa) and
    /// density `density_kg_per_m3` (kg/m³), with the scene format's
    /// critical stretch (0.3); give another with
    /// `MaterialSpec { critical_stretch, ..MaterialSpec::new(..) }`.
    pub fn new(name: &str, youngs_modulus_gpa: f64, density_kg_per_m3: f64) -> MaterialSpec {
        MaterialSpec {
            name: name.into(),
            youngs_modulus_gpa,
            density_kg_per_m3,
            critical_stretch: default_s0(),
        }
    }
}

impl FamilySpec {
    /// One straight fiber (count 1, σ = 0) named `name`, its other values
    /// given by name: [`FamilySpec::material`], [`FamilySpec::nodes_per_fiber`],
    /// [`FamilySpec::spacing_nm`], [`FamilySpec::diameter_nm`],
    /// [`FamilySpec::direction`] and [`FamilySpec::seed_region`]. One left
    /// out stays empty or zero (no material, no nodes, spacing and
    /// diameter 0, no direction, the point at the origin as the seed
    /// region), which [`SceneBuilder::build`] refuses where the scene
    /// format does, naming the field. Every other key is at the scene
    /// format's default (fixed direction mode, β = 0.01, 1000 attempts,
    /// stop when blocked, uniform seeds, the scene's domain). More fibers,
    /// waviness and the rest: `FamilySpec { count: 10, sigma: 0.3,
    /// ..FamilySpec::straight("f") }`.
    pub fn straight(name: &str) -> FamilySpec {
        FamilySpec {
            name: name.into(),
            material: String::new(),
            count: 1,
            nodes_per_fiber: 0,
            spacing_nm: 0.0,
            diameter_nm: 0.0,
            sigma: 0.0,
            beta: default_beta(),
            max_attempts: default_max_attempts(),
            when_blocked: default_blocked(),
            direction_mode: default_mode(),
            direction: None,
            plane_normal: None,
            seed_region: RegionSpec::around([0.0; 3], 0.0),
            seed_distribution: default_dist(),
            seed_mean_nm: None,
            seed_std_nm: None,
            domain: None,
        }
    }

    /// The material's name (`material`).
    pub fn material(mut self, material: &str) -> Self {
        self.material = material.into();
        self
    }

    /// Fibers of the family (`count`).
    pub fn count(mut self, count: usize) -> Self {
        self.count = count;
        self
    }

    /// Nodes of each fiber (`nodes_per_fiber`).
    pub fn nodes_per_fiber(mut self, nodes: usize) -> Self {
        self.nodes_per_fiber = nodes;
        self
    }

    /// Distance between a fiber's nodes, nm (`spacing_nm`).
    pub fn spacing_nm(mut self, spacing_nm: f64) -> Self {
        self.spacing_nm = spacing_nm;
        self
    }

    /// Fiber diameter, nm (`diameter_nm`).
    pub fn diameter_nm(mut self, diameter_nm: f64) -> Self {
        self.diameter_nm = diameter_nm;
        self
    }

    /// The fibers' direction (`direction`).
    pub fn direction(mut self, direction: [f64; 3]) -> Self {
        self.direction = Some(FamilyDirection::Vector(direction));
        self
    }

    /// Each fiber's mean direction drawn uniformly in angle in the plane
    /// normal to `normal` (`direction = "isotropic_in_plane"`,
    /// `plane_normal`).
    pub fn isotropic_in_plane(mut self, normal: [f64; 3]) -> Self {
        self.direction = Some(FamilyDirection::IsotropicInPlane);
        self.plane_normal = Some(normal);
        self
    }

    /// Each fiber's mean direction drawn uniformly on the sphere
    /// (`direction = "isotropic"`).
    pub fn isotropic(mut self) -> Self {
        self.direction = Some(FamilyDirection::Isotropic);
        self.plane_normal = None;
        self
    }

    /// Where fibers start (`seed_region`).
    pub fn seed_region(mut self, region: RegionSpec) -> Self {
        self.seed_region = region;
        self
    }
}

impl CntSpec {
    /// A tube along +z from the centre of its bottom ring `base_nm`, of
    /// `length_nm`, `diameter_nm`, rings every `ring_spacing_nm` of
    /// `nodes_per_ring` nodes, with the scene format's wall thickness
    /// (0.34 nm); another axis: `CntSpec { axis, ..CntSpec::new(..) }`.
    pub fn new(
        name: &str,
        material: &str,
        base_nm: [f64; 3],
        length_nm: f64,
        diameter_nm: f64,
        ring_spacing_nm: f64,
        nodes_per_ring: usize,
    ) -> CntSpec {
        CntSpec {
            name: name.into(),
            material: material.into(),
            base_nm,
            axis: default_axis(),
            length_nm,
            diameter_nm,
            ring_spacing_nm,
            nodes_per_ring,
            wall_thickness_nm: default_wall(),
        }
    }
}

impl BlockSpec {
    /// A simple-cubic block of `counts` nodes at `spacing_nm` from node
    /// (0, 0, 0) at `origin_nm`.
    pub fn new(
        name: &str,
        material: &str,
        origin_nm: [f64; 3],
        counts: [usize; 3],
        spacing_nm: f64,
    ) -> BlockSpec {
        BlockSpec {
            name: name.into(),
            material: material.into(),
            origin_nm,
            counts,
            spacing_nm,
        }
    }
}

impl BoundarySpec {
    fn of_kind(name: &str, kind: BoundaryKind, region: RegionSpec) -> BoundarySpec {
        BoundarySpec {
            name: name.into(),
            kind,
            region,
            groups: Vec::new(),
            velocity_nm_per_ns: None,
            body_force: None,
            indenter: None,
        }
    }

    /// Zero displacement of the nodes in `region` (every group; only some:
    /// `BoundarySpec { groups, ..BoundarySpec::fixed(..) }`).
    pub fn fixed(name: &str, region: RegionSpec) -> BoundarySpec {
        BoundarySpec::of_kind(name, BoundaryKind::Fixed, region)
    }

    /// The nodes in `region` move at `velocity_nm_per_ns` (nm/ns).
    pub fn velocity(name: &str, region: RegionSpec, velocity_nm_per_ns: [f64; 3]) -> BoundarySpec {
        BoundarySpec {
            velocity_nm_per_ns: Some(velocity_nm_per_ns),
            ..BoundarySpec::of_kind(name, BoundaryKind::Velocity, region)
        }
    }

    /// The body force density `body_force` (nN/nm³) on the nodes in
    /// `region`.
    pub fn body_force(name: &str, region: RegionSpec, body_force: [f64; 3]) -> BoundarySpec {
        BoundarySpec {
            body_force: Some(body_force),
            ..BoundarySpec::of_kind(name, BoundaryKind::BodyForce, region)
        }
    }

    /// The indenter `indenter` acting on the nodes in `region` (LAMMPS
    /// `fix indent`).
    pub fn indenter(name: &str, region: RegionSpec, indenter: IndenterSpec) -> BoundarySpec {
        BoundarySpec {
            indenter: Some(indenter),
            ..BoundarySpec::of_kind(name, BoundaryKind::Indenter, region)
        }
    }
}

impl IndenterSpec {
    /// A sphere of `radius_nm` about `centre_nm` at rest, of force
    /// constant `k_nn_per_nm5` (nN/nm⁵), pushing the nodes inside it out
    /// (the default side); a moving one:
    /// `IndenterSpec { velocity_nm_per_ns, ..IndenterSpec::sphere(..) }`.
    pub fn sphere(k_nn_per_nm5: f64, radius_nm: f64, centre_nm: [f64; 3]) -> IndenterSpec {
        IndenterSpec {
            shape: IndenterShape::Sphere,
            k_nn_per_nm5,
            radius_nm: Some(radius_nm),
            centre_nm: Some(centre_nm),
            axis: None,
            position_nm: None,
            side: None,
            velocity_nm_per_ns: [0.0; 3],
        }
    }
}

impl InitialVelocitySpec {
    /// The velocity ramp along `axis` (0 = x, 1 = y, 2 = z): `from` (nm/ns)
    /// at coordinate `from_nm`, `to` at `to_nm`, constant beyond.
    pub fn ramp(axis: usize, from_nm: f64, to_nm: f64, from: [f64; 3], to: [f64; 3]) -> Self {
        InitialVelocitySpec {
            axis,
            from_nm,
            to_nm,
            velocity_from: from,
            velocity_to: to,
        }
    }
}

impl LammpsDataSpec {
    /// The body `name` read from the `Atoms # peri` data file at `path`,
    /// atom type t of material `materials[t − 1]`, lattice spacing
    /// `spacing_nm`.
    pub fn new(name: &str, path: &str, materials: &[&str], spacing_nm: f64) -> LammpsDataSpec {
        LammpsDataSpec {
            name: name.into(),
            path: path.into(),
            materials: materials.iter().map(|m| m.to_string()).collect(),
            spacing_nm,
        }
    }
}
