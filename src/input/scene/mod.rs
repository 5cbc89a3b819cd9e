//! Scene files: the TOML schema, its validation, and `--set` overrides.
//!
//! A scene is read in three steps: the text is parsed into a TOML table,
//! `--set key.path=value` overrides are applied to that table
//! ([`overrides`]), and the table is deserialised into [`Scene`] with
//! `deny_unknown_fields` everywhere (so a misspelt key is an error with line
//! and column). [`Scene::validate`] then checks values and names the field
//! and the value of anything out of range. [`Scene::builder`] builds the
//! same scene in code ([`builder`]), with the same defaults and checks.
//! The shipped scenes under
//! `scenes/` are the reference for the format; `docs/scenes.md` documents it.

pub mod builder;
mod check;
mod direction;
mod output;
pub mod overrides;
pub mod preset;
mod read;
mod region;
mod sections;

pub use builder::SceneBuilder;
pub use direction::{FamilyDirection, DIRECTION_OPTIONS};
pub use output::{LammpsSpec, DEFAULT_DUMP_FILE, OTHER_RUN_FILES};
use read::*;
pub use read::{read_scene_text, INTEGER_RANGE};
pub use region::RegionSpec;
pub use sections::solver::{
    relaxation_settings, Relaxation, DEFAULT_MAX_ITERATIONS, DEFAULT_TOLERANCE,
};
pub use sections::{
    Axis, BendingSpec, BlockSpec, BondsSpec, BoundaryKind, BoundarySpec, BreakRule, ContactForm,
    ContactSpec, Crossover, FrameFormat, IndenterShape, IndenterSide, IndenterSpec,
    InitialVelocitySpec, LammpsDataSpec, Precision, RunSpec, SameBody, Solver, VdwPairSpec,
    VdwSpec,
};

use crate::base::error::{Error, Result};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Default seed of a scene that names none.
pub const DEFAULT_SEED: u64 = 2007;

/// A whole scene: geometry now, physics and run control in later sections.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// Short name, used in outputs.
    pub name: String,
    /// Free text.
    #[serde(default)]
    pub description: String,
    /// Seed of every random draw (overridden by `--seed`).
    #[serde(default = "default_seed")]
    pub seed: u64,
    /// The default domain of fiber families (a family may give its own).
    #[serde(default)]
    pub domain: Option<RegionSpec>,
    /// Materials, referred to by name.
    #[serde(default)]
    pub materials: Vec<MaterialSpec>,
    /// Fiber families.
    #[serde(default)]
    pub families: Vec<FamilySpec>,
    /// Carbon nanotubes.
    #[serde(default)]
    pub cnts: Vec<CntSpec>,
    /// 3-D solid blocks on a simple-cubic lattice.
    #[serde(default)]
    pub blocks: Vec<BlockSpec>,
    /// Nodes read from LAMMPS data files.
    #[serde(default)]
    pub lammps_data: Vec<LammpsDataSpec>,
    /// How bonds form.
    #[serde(default)]
    pub bonds: BondsSpec,
    /// Run control.
    #[serde(default)]
    pub run: RunSpec,
    /// Boundary conditions.
    #[serde(default)]
    pub boundary: Vec<BoundarySpec>,
    /// Short-range contact forces (absent: off).
    #[serde(default, with = "sections::switch")]
    pub contact: Option<ContactSpec>,
    /// Van der Waals forces (absent: off).
    #[serde(default, with = "sections::switch")]
    pub vdw: Option<VdwSpec>,
    /// Fiber bending (absent: off).
    #[serde(
        default,
        with = "sections::switch",
        skip_serializing_if = "Option::is_none"
    )]
    pub bending: Option<BendingSpec>,
    /// Initial velocity field.
    #[serde(default)]
    pub initial_velocity: Option<InitialVelocitySpec>,
    /// The LAMMPS side: the unit system of the scene's deck (absent:
    /// nano).
    #[serde(default, skip_serializing_if = "LammpsSpec::is_default")]
    pub lammps: LammpsSpec,
    /// Named speed–accuracy preset (`fast`, `balanced`, `accurate`): the
    /// lowest layer, filling only the knobs the scene leaves out (see
    /// [`preset`]; applied when the scene is read).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub preset: Option<String>,
    /// A base scene file this one extends (resolved when the file is read).
    #[serde(default, skip_serializing)]
    pub extends: Option<String>,
    /// Directory of the scene file (relative paths resolve against it).
    #[serde(skip)]
    pub base_dir: std::path::PathBuf,
}

fn default_seed() -> u64 {
    DEFAULT_SEED
}

/// A material.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct MaterialSpec {
    /// Name, referred to by families and CNTs.
    pub name: String,
    /// Young's modulus E, GPa.
    pub youngs_modulus_gpa: f64,
    /// Mass density ρ, kg/m³ (a polymer: 1200). perinet computes with
    /// [`MaterialSpec::density_fg_per_nm3`].
    pub density_kg_per_m3: f64,
    /// Critical bond stretch s0 (the paper: 0.3).
    #[serde(default = "default_s0")]
    pub critical_stretch: f64,
}

fn default_s0() -> f64 {
    0.3
}

impl MaterialSpec {
    /// Mass density ρ in perinet's unit, fg/nm³ (1200 kg/m³ = 1.2e-6
    /// fg/nm³; see [`crate::base::units`]).
    pub fn density_fg_per_nm3(&self) -> f64 {
        crate::base::units::density_from_kg_per_m3(self.density_kg_per_m3)
    }
}

/// How a fiber chooses its preferred direction d of Eq. (1).
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum DirectionMode {
    /// d is the family's fixed `direction` (membrane families).
    Fixed,
    /// d is the fiber's previous segment (polymer chains of random
    /// orientation); the first segment follows `direction` if given, else a
    /// uniformly random direction.
    Previous,
}

/// What a fiber does when every draw of step 5 (σ, σ − β, ..., 0) falls
/// outside its domain.
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum WhenBlocked {
    /// The fiber ends there (paper's algorithm; a membrane fiber that
    /// reaches the far side of its box stops).
    Stop,
    /// Up to `max_attempts` more draws of a uniformly random direction; the
    /// first inside is taken (a chain turns away from the wall and crawls
    /// along it, as the paper observes for its polymer chains). The fiber
    /// ends only if all of them fail.
    RandomDirection,
}

/// The distribution of seed nodes in the seed region.
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum SeedDistribution {
    /// Uniform over the seed region.
    Uniform,
    /// Normal with `seed_mean_nm` and per-axis `seed_std_nm`, restricted to
    /// the seed region.
    Normal,
}

/// A family of fibers grown by the paper's 5-step algorithm.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct FamilySpec {
    /// Name of the family.
    pub name: String,
    /// Material name.
    pub material: String,
    /// Number of fibers.
    pub count: usize,
    /// Nodes per fiber (a fiber cut short at the domain's edge has fewer).
    pub nodes_per_fiber: usize,
    /// Distance between consecutive nodes δ, nm.
    pub spacing_nm: f64,
    /// Fiber diameter, nm (cross-section A = π d²/4).
    pub diameter_nm: f64,
    /// Waviness σ of Eq. (1) (standard deviation of the random kick).
    pub sigma: f64,
    /// Step β by which σ is reduced at each rejected draw (step 5).
    #[serde(default = "default_beta")]
    pub beta: f64,
    /// Draws of one node before the fiber stops (a bound when β = 0).
    #[serde(default = "default_max_attempts")]
    pub max_attempts: usize,
    /// What a fiber does when no draw of the σ schedule lands inside.
    #[serde(default = "default_blocked")]
    pub when_blocked: WhenBlocked,
    /// Direction mode.
    #[serde(default = "default_mode")]
    pub direction_mode: DirectionMode,
    /// Preferred direction d (required for `fixed`; optional first segment
    /// for `previous`): a vector (need not be normalised), or
    /// `"isotropic_in_plane"` / `"isotropic"` for a d drawn per fiber.
    #[serde(default)]
    pub direction: Option<FamilyDirection>,
    /// Normal of the plane of `direction = "isotropic_in_plane"` (default
    /// z: fibers in the x–y plane); only with that option.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub plane_normal: Option<[f64; 3]>,
    /// Region the seed nodes are drawn in.
    pub seed_region: RegionSpec,
    /// Distribution of the seed nodes.
    #[serde(default = "default_dist")]
    pub seed_distribution: SeedDistribution,
    /// Mean of a normal seed distribution, nm (default: centre of the seed
    /// region's bounding box).
    #[serde(default)]
    pub seed_mean_nm: Option<[f64; 3]>,
    /// Per-axis standard deviation of a normal seed distribution, nm.
    #[serde(default)]
    pub seed_std_nm: Option<[f64; 3]>,
    /// The region fibers must stay in (default: the scene's `domain`).
    #[serde(default)]
    pub domain: Option<RegionSpec>,
}

fn default_beta() -> f64 {
    0.01
}
fn default_max_attempts() -> usize {
    1000
}
fn default_blocked() -> WhenBlocked {
    WhenBlocked::Stop
}
fn default_mode() -> DirectionMode {
    DirectionMode::Fixed
}
fn default_dist() -> SeedDistribution {
    SeedDistribution::Uniform
}

/// A carbon nanotube: rings of nodes along an axis.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct CntSpec {
    /// Name of the tube.
    pub name: String,
    /// Material name.
    pub material: String,
    /// Centre of the bottom ring, nm.
    pub base_nm: [f64; 3],
    /// Axis direction (normalised here).
    #[serde(default = "default_axis")]
    pub axis: [f64; 3],
    /// Length along the axis, nm.
    pub length_nm: f64,
    /// Tube diameter, nm.
    pub diameter_nm: f64,
    /// Distance between rings, nm.
    pub ring_spacing_nm: f64,
    /// Nodes on each ring.
    pub nodes_per_ring: usize,
    /// Wall thickness that gives the node volumes, nm (graphene: 0.34).
    #[serde(default = "default_wall")]
    pub wall_thickness_nm: f64,
}

fn default_axis() -> [f64; 3] {
    [0.0, 0.0, 1.0]
}
fn default_wall() -> f64 {
    0.34
}

impl Scene {
    /// Indices (into `materials`) of the materials some CNT is made of.
    pub fn cnt_materials(&self) -> Vec<i64> {
        self.materials
            .iter()
            .enumerate()
            .filter(|(_, m)| self.cnts.iter().any(|c| c.material == m.name))
            .map(|(k, _)| k as i64)
            .collect()
    }

    /// Parses scene text; `origin` names it in errors.
    pub fn from_toml_str(text: &str, origin: &str, sets: &[String]) -> Result<Scene> {
        let table: toml::Table = toml::from_str(text).map_err(|e| text_error(origin, text, e))?;
        Scene::from_table(table, Some(text), origin, sets)
    }

    /// Builds a scene from a parsed table. Schema errors carry line and
    /// column when `text` is the table's own text and no override changed
    /// it; otherwise they name the key path (`in families`).
    fn from_table(
        mut table: toml::Table,
        text: Option<&str>,
        origin: &str,
        sets: &[String],
    ) -> Result<Scene> {
        // The table before the overrides, to tell which one a schema error
        // comes from.
        let before = (!sets.is_empty()).then(|| table.clone());
        for s in sets {
            overrides::apply(&mut table, s)?;
        }
        reject_removed_keys(&table)?;
        let text = text.filter(|_| sets.is_empty());
        // Schema errors of the file's own text first (they carry lines).
        let from_text: Option<Scene> = match text {
            Some(t) => Some(toml::from_str(t).map_err(|e| text_error(origin, t, e))?),
            None => None,
        };
        // The preset is the lowest layer: it fills only keys still absent.
        let scene = match (preset::apply(&mut table)?, from_text) {
            (false, Some(s)) => s,
            // The path of a schema error with its array indices
            // (`families[1].count`: the table's own errors drop them).
            _ => deserialize_table(table.clone()).map_err(|message| match &before {
                Some(t) => blame_override(t.clone(), sets, origin, message),
                None => Error::SceneParse {
                    path: origin.to_string(),
                    message,
                },
            })?,
        };
        named_fields(&scene, &table)?;
        scene.validate()?;
        Ok(scene)
    }

    /// Reads and validates a scene file, applying `--set` overrides (a
    /// schema error an override brings in is blamed on it: `override
    /// `nope=1`: unknown field `nope``). A
    /// top-level `extends = "base.toml"` (relative to the file) reads the
    /// base first and merges this file over it: tables merge key by key,
    /// any other value (arrays included) replaces the base's; a base's
    /// `lammps_data` paths resolve against the base's directory. Schema errors
    /// of a merged scene name the key path (the merged text has no lines of
    /// its own). The file and its bases must be regular files of at most
    /// [`crate::base::bounded::MAX_SCENE_BYTES`] ([`read_scene_text`]).
    pub fn from_file(path: &Path, sets: &[String]) -> Result<Scene> {
        let text = read_scene_text(path)?;
        let origin = path.display().to_string();
        let table: toml::Table =
            toml::from_str(&text).map_err(|e| text_error(&origin, &text, e))?;
        let mut s = match table
            .get("extends")
            .and_then(|v| v.as_str())
            .map(str::to_string)
        {
            Some(base) => {
                let merged = resolve_extends(path, table, 0)?;
                Scene::from_table(merged, None, &format!("{origin} (extends {base})"), sets)
                    .map_err(|e| locate_unknown_key(e, &text))?
            }
            None => Scene::from_table(table, Some(&text), &origin, sets)?,
        };
        s.base_dir = path.parent().map(|p| p.to_path_buf()).unwrap_or_default();
        Ok(s)
    }

    /// Index of a material by name.
    pub fn material_index(&self, name: &str) -> Option<usize> {
        self.materials.iter().position(|m| m.name == name)
    }
}
