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
pub mod overrides;
pub mod preset;
mod region;
mod sections;

pub use builder::SceneBuilder;
pub use region::RegionSpec;
pub use sections::{
    Axis, BlockSpec, BondsSpec, BoundaryKind, BoundarySpec, BreakRule, ContactForm, ContactSpec,
    Crossover, FrameFormat, IndenterShape, IndenterSide, IndenterSpec, InitialVelocitySpec,
    LammpsDataSpec, Precision, RunSpec, SameBody, VdwPairSpec, VdwSpec,
};

use crate::error::{Error, Result};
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
    /// Initial velocity field.
    #[serde(default)]
    pub initial_velocity: Option<InitialVelocitySpec>,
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
    /// fg/nm³; see [`crate::units`]).
    pub fn density_fg_per_nm3(&self) -> f64 {
        crate::units::density_from_kg_per_m3(self.density_kg_per_m3)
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
    /// for `previous`). Need not be normalised.
    #[serde(default)]
    pub direction: Option<[f64; 3]>,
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

/// Reads the text of a scene file: a regular file of at most
/// [`crate::input::MAX_SCENE_BYTES`].
pub fn read_scene_text(path: &Path) -> Result<String> {
    crate::input::read_text(path, "a scene file", crate::input::MAX_SCENE_BYTES)
}

fn resolve_extends(path: &Path, mut table: toml::Table, depth: usize) -> Result<toml::Table> {
    let Some(base) = table.remove("extends") else {
        return Ok(table);
    };
    let origin = path.display().to_string();
    let base = base
        .as_str()
        .ok_or_else(|| Error::invalid("extends", &base, "must be a file name (string)"))?;
    if depth > 8 {
        return Err(Error::invalid(
            "extends",
            base,
            "more than 8 levels of `extends` (a cycle?)",
        ));
    }
    let base_path = path.parent().unwrap_or(Path::new(".")).join(base);
    let text = read_scene_text(&base_path).map_err(|e| {
        Error::invalid(
            "extends",
            base,
            format!("{origin}: cannot read {}: {e}", base_path.display()),
        )
    })?;
    let base_table: toml::Table = toml::from_str(&text)
        .map_err(|e| text_error(&base_path.display().to_string(), &text, e))?;
    let mut base_table = base_table;
    anchor_data_paths(&mut base_table, &base_path);
    let mut merged = resolve_extends(&base_path, base_table, depth + 1)?;
    merge(&mut merged, table);
    Ok(merged)
}

/// Makes the relative `lammps_data[*].path` of a base scene's own table
/// absolute against the base's directory, so that they name the base's
/// files after the merge (the merged scene resolves paths against the
/// child's directory).
fn anchor_data_paths(table: &mut toml::Table, base_path: &Path) {
    let dir = base_path.parent().unwrap_or(Path::new("."));
    let dir = std::path::absolute(dir).unwrap_or_else(|_| dir.to_path_buf());
    let Some(items) = table.get_mut("lammps_data").and_then(|v| v.as_array_mut()) else {
        return;
    };
    for item in items {
        if let Some(p) = item.get_mut("path") {
            if let Some(rel) = p.as_str().filter(|s| Path::new(s).is_relative()) {
                *p = toml::Value::String(dir.join(rel).display().to_string());
            }
        }
    }
}

/// What an integer beyond TOML's range is told: scene integers are 64-bit
/// signed.
pub const INTEGER_RANGE: &str = "out of range: scene integers are 64-bit signed (TOML), from -9223372036854775808 to 9223372036854775807";

/// The error of a scene text that is not valid TOML (or does not match
/// the schema): the parser's message (with line and column), plus the
/// dotted key path of the line it points at (`in run.steps`), and for an
/// integer beyond 64 bits the range a scene integer has.
pub(crate) fn text_error(origin: &str, text: &str, e: toml::de::Error) -> Error {
    let mut message = e.to_string();
    if e.message().contains("value was too large") || e.message().contains("value was too small") {
        message = format!("{}: {INTEGER_RANGE}", message.trim_end());
    }
    if let Some(path) = e.span().and_then(|sp| key_path_at(text, sp.start)) {
        if !message.contains(&format!("in `{path}`")) {
            message = format!("{}\nin `{path}`", message.trim_end());
        }
    }
    Error::SceneParse {
        path: origin.to_string(),
        message: cut_parse_message(&message),
    }
}

/// A parser's message with the echoed input cut: the lines quoting the
/// scene (`1 | text`, `  |    ^`) at [`crate::error::MAX_ECHO_CHARS`]
/// characters, the others (which may hold a value) at
/// [`crate::error::MAX_MESSAGE_LINE_CHARS`] ([`crate::error::echo_within`]).
fn cut_parse_message(message: &str) -> String {
    use crate::error::{echo, echo_within, MAX_MESSAGE_LINE_CHARS};
    if message.len() <= crate::error::MAX_ECHO_CHARS {
        return echo(message);
    }
    let quotes = |l: &str| {
        let t = l.trim_start_matches(|c: char| c.is_ascii_digit() || c == ' ');
        t.starts_with('|')
    };
    let lines: Vec<String> = message
        .split('\n')
        .map(|l| {
            if quotes(l) {
                echo(l)
            } else {
                echo_within(l, MAX_MESSAGE_LINE_CHARS)
            }
        })
        .collect();
    echo_within(&lines.join("\n"), MAX_MESSAGE_LINE_CHARS)
}

/// The dotted key path (`families[1].count`) of the `key = value` line of
/// `text` holding byte `offset`, from the table headers above it; `None`
/// where the line is no such line.
fn key_path_at(text: &str, offset: usize) -> Option<String> {
    let upto = text.get(..offset.min(text.len()))?;
    let line_no = upto.matches('\n').count();
    let mut prefix = String::new();
    let mut arrays: std::collections::HashMap<String, usize> = std::collections::HashMap::new();
    for (k, line) in text.lines().enumerate() {
        let t = line.trim();
        if k == line_no {
            let (key, _) = t.split_once('=')?;
            let key = key.trim().trim_matches('"');
            if key.is_empty() || key.starts_with('#') || key.starts_with('[') {
                return None;
            }
            return Some(if prefix.is_empty() {
                key.to_string()
            } else {
                format!("{prefix}.{key}")
            });
        }
        if let Some(name) = t.strip_prefix("[[").and_then(|r| r.split("]]").next()) {
            let name = name.trim().to_string();
            let n = arrays.entry(name.clone()).or_insert(0);
            prefix = format!("{name}[{n}]");
            *n += 1;
        } else if let Some(name) = t.strip_prefix('[').and_then(|r| r.split(']').next()) {
            prefix = name.trim().to_string();
        }
    }
    None
}

/// For an `unknown field` error of a merged scene, adds the line of the
/// key in the file's own text (the merged text has no lines of its own).
fn locate_unknown_key(e: Error, text: &str) -> Error {
    let Error::SceneParse { path, message } = e else {
        return e;
    };
    let key = message
        .split("unknown field `")
        .nth(1)
        .and_then(|r| r.split('`').next())
        .map(str::to_string);
    let line = key.as_ref().and_then(|k| {
        text.lines().position(|l| {
            let t = l.trim_start();
            t.strip_prefix(k.as_str())
                .is_some_and(|rest| rest.trim_start().starts_with('=') || rest.starts_with('.'))
        })
    });
    let message = match (key, line) {
        (Some(k), Some(n)) => format!("line {}, column 1: `{k}`: {message}", n + 1),
        _ => message,
    };
    Error::SceneParse { path, message }
}

/// Keys removed from the scene format: (array of tables, old key, new
/// key, the new key's unit, new value per old value).
const REMOVED_KEYS: &[(&str, &str, &str, &str, f64)] = &[(
    "materials",
    "density_ag_per_nm3",
    "density_kg_per_m3",
    "kg/m³",
    // The old key's "ag/nm³" held fg/nm³ numbers: 1 fg/nm³ = 1e9 kg/m³.
    crate::units::KG_PER_M3_PER_FG_PER_NM3,
)];

/// A removed key is an error naming its field path, its value and the key
/// that replaces it (with the value converted), before the schema would
/// call it only an unknown field.
fn reject_removed_keys(table: &toml::Table) -> Result<()> {
    for &(array, old, new, unit, factor) in REMOVED_KEYS {
        let Some(items) = table.get(array).and_then(|v| v.as_array()) else {
            continue;
        };
        for (i, item) in items.iter().enumerate() {
            let Some(v) = item.get(old) else { continue };
            let num = v.as_float().or_else(|| v.as_integer().map(|n| n as f64));
            let (shown, converted) = match num {
                // 12 significant digits: 1.2e-6 · 1e9 reads as 1200.
                Some(x) => (
                    format!("{x:?}"),
                    format!(
                        "; this value is {} {unit}",
                        format!("{:.11e}", x * factor)
                            .parse::<f64>()
                            .unwrap_or(x * factor)
                    ),
                ),
                None => (v.to_string(), String::new()),
            };
            return Err(Error::invalid(
                format!("{array}[{i}].{old}"),
                shown,
                format!("removed; give {new} ({unit}{converted})"),
            ));
        }
    }
    Ok(())
}

/// Refuses a table of the schema given as an array (`run = [0.001]`,
/// `materials = [["m", 1.5, 1200]]`): serde reads a struct from a
/// sequence by position, so such a scene would load with its values in
/// whatever fields come first. Every table of the scene as it serializes
/// must be a table in `input` where `input` gives it.
fn named_fields(scene: &Scene, input: &toml::Table) -> Result<()> {
    let out = toml::Value::try_from(scene)
        .map_err(|e| Error::Internal(format!("scene `{}` as TOML: {e}", scene.name)))?;
    match out {
        toml::Value::Table(o) => tables_of(&o, input, ""),
        _ => Ok(()),
    }
}

/// [`named_fields`] below the table at `path` (`""`: the top level).
fn tables_of(out: &toml::Table, input: &toml::Table, path: &str) -> Result<()> {
    for (k, o) in out {
        if let Some(i) = input.get(k) {
            let p = if path.is_empty() {
                k.clone()
            } else {
                format!("{path}.{k}")
            };
            shape_of(o, i, &p)?;
        }
    }
    Ok(())
}

/// The value `i` the input gives at `path` has the shape of the schema's
/// `o` where `o` is a table (recursively, through arrays).
fn shape_of(o: &toml::Value, i: &toml::Value, path: &str) -> Result<()> {
    use toml::Value as V;
    match (o, i) {
        (V::Table(o), V::Table(i)) => tables_of(o, i, path),
        (V::Table(_), other) => Err(Error::invalid(
            path,
            other.to_string(),
            "must be a table (`[table]` or `{ key = value, ... }`) naming its fields, not an array or a value",
        )),
        (V::Array(o), V::Array(i)) if o.len() == i.len() => {
            for (k, (o, i)) in o.iter().zip(i).enumerate() {
                shape_of(o, i, &format!("{path}[{k}]"))?;
            }
            Ok(())
        }
        _ => Ok(()),
    }
}

/// The scene of a table, or the schema error's message with the key path
/// (`families[1].count`: the table's own errors drop the indices) and the
/// echoed input cut.
fn deserialize_table(table: toml::Table) -> std::result::Result<Scene, String> {
    serde_path_to_error::deserialize(toml::Value::Table(table)).map_err(|e| {
        let path = e.path().to_string();
        cut_parse_message(&format!(
            "{}\nin `{path}`",
            e.into_inner().message().trim_end()
        ))
    })
}

/// The schema error `message` of a scene with `sets` applied over the
/// file's table `before`, blamed on the first override with which the
/// table gives that error ([`Error::Override`]), or on the file
/// (`origin`, [`Error::SceneParse`]) if the file's table gives it alone.
fn blame_override(
    mut before: toml::Table,
    sets: &[String],
    origin: &str,
    message: String,
) -> Error {
    let same = |t: &toml::Table| {
        let mut t = t.clone();
        preset::apply(&mut t).is_ok() && deserialize_table(t).err().as_ref() == Some(&message)
    };
    if !same(&before) {
        for s in sets {
            if overrides::apply(&mut before, s).is_err() {
                break;
            }
            if same(&before) {
                return Error::override_of(s, message);
            }
        }
    }
    Error::SceneParse {
        path: origin.to_string(),
        message,
    }
}

fn merge(base: &mut toml::Table, over: toml::Table) {
    for (k, v) in over {
        match (base.get_mut(&k), v) {
            (Some(toml::Value::Table(b)), toml::Value::Table(o)) => merge(b, o),
            (_, v) => {
                base.insert(k, v);
            }
        }
    }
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
    /// [`crate::input::MAX_SCENE_BYTES`] ([`read_scene_text`]).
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
