//! Scene sections of the solver: bonds, 3-D blocks, run control, boundary
//! conditions and the initial velocity field.
//!
//! Over 600 lines because it is the schema of the solver's TOML tables:
//! one struct per table with its serde defaults, each field's unit and
//! meaning in its doc, so that the format reads in one file
//! (docs/scenes.md is written from it).

use super::RegionSpec;
pub use crate::base::choices::{BreakRule, ContactForm, Precision, SameBody};
use crate::base::error::{Error, Result};
use serde::{Deserialize, Serialize};

/// How bonds form (the `[bonds]` table).
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct BondsSpec {
    /// m: horizon δ = m × node spacing (fibers: along the fiber; CNTs: the
    /// ring spacing; blocks: the lattice spacing).
    #[serde(default = "default_m")]
    pub horizon_factor: f64,
    /// Crossovers between fibers: bonded (the paper's "perfect bonds") or
    /// decoupled (none).
    #[serde(default = "default_crossover")]
    pub crossover: Crossover,
    /// Nodes of different fibers closer than this bond, nm (default: the
    /// mean diameter of the two fibers).
    #[serde(default)]
    pub crossover_distance_nm: Option<f64>,
    /// Crossover micromodulus over the fibers' (the smaller of the two).
    #[serde(default = "one")]
    pub crossover_stiffness_factor: f64,
    /// Crossover critical stretch over the fibers' (the smaller of the two).
    #[serde(default = "one")]
    pub crossover_stretch_factor: f64,
    /// Fiber–CNT and CNT–CNT nodes closer than this bond, nm.
    #[serde(default = "default_interface")]
    pub interface_distance_nm: f64,
    /// Interface micromodulus over the smaller of the two bodies'.
    #[serde(default = "one")]
    pub interface_stiffness_factor: f64,
    /// Interface critical stretch over the smaller of the two bodies'.
    #[serde(default = "one")]
    pub interface_stretch_factor: f64,
    /// Scale partner volumes near the horizon edge as LAMMPS peri/pmb does
    /// (ν = (δ + lc/2 − r0)/lc for |r0 − δ| ≤ lc/2; blocks only).
    #[serde(default)]
    pub partial_volume: bool,
    /// α of LAMMPS's critical-stretch rule (pair_style peri/pmb,
    /// `pair_coeff I J c δ s00 α`; pair_peri_pmb.cpp): with α ≠ 0 each node
    /// carries s0_i = max over its intact bonds of (s00 − α s) from the
    /// previous force evaluation (∞ before the first and for a node
    /// without intact bonds), and a bond breaks when its stretch exceeds
    /// min(s0_i, s0_j); s00 is the bond's critical stretch. 0 (the
    /// default) is the fixed threshold s00 ([`crate::physics::forces::AlphaBondForce`]).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub critical_stretch_alpha: f64,
}

fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

fn default_m() -> f64 {
    3.0
}
fn default_crossover() -> Crossover {
    Crossover::Bonded
}
fn one() -> f64 {
    1.0
}
fn default_interface() -> f64 {
    1.5
}

impl Default for BondsSpec {
    fn default() -> Self {
        BondsSpec {
            horizon_factor: default_m(),
            crossover: default_crossover(),
            crossover_distance_nm: None,
            crossover_stiffness_factor: 1.0,
            crossover_stretch_factor: 1.0,
            interface_distance_nm: default_interface(),
            interface_stiffness_factor: 1.0,
            interface_stretch_factor: 1.0,
            partial_volume: false,
            critical_stretch_alpha: 0.0,
        }
    }
}

/// Crossover treatment.
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum Crossover {
    /// Crossovers are bonds.
    Bonded,
    /// No crossover bonds.
    Decoupled,
}

/// A 3-D solid block on a simple-cubic lattice: nodes at
/// `origin + (i, j, k)·spacing`, `0 ≤ i < counts[0]` etc., each of volume
/// spacing³ (as LAMMPS `lattice sc` + `create_atoms`).
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct BlockSpec {
    /// Name.
    pub name: String,
    /// Material name.
    pub material: String,
    /// Position of node (0, 0, 0), nm.
    pub origin_nm: [f64; 3],
    /// Nodes along x, y, z.
    pub counts: [usize; 3],
    /// Lattice spacing, nm.
    pub spacing_nm: f64,
}

/// Run control (the `[run]` table).
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RunSpec {
    /// Simulated time, ns (or give `steps`).
    #[serde(default)]
    pub duration_ns: Option<f64>,
    /// Number of steps (instead of `duration_ns`: a scene giving both is
    /// refused).
    #[serde(default)]
    pub steps: Option<u64>,
    /// Time step, ns (default: safety × stable time step).
    #[serde(default)]
    pub dt_ns: Option<f64>,
    /// Allow a `dt_ns` above the stable one.
    #[serde(default)]
    pub force_dt: bool,
    /// Safety factor on the stable time step.
    #[serde(default = "default_safety")]
    pub safety_factor: f64,
    /// Steps between rows of `energy.csv`.
    #[serde(default = "default_energy_every")]
    pub energy_every: u64,
    /// Times of output frames, ns (the final state is always written).
    #[serde(default)]
    pub frames_ns: Vec<f64>,
    /// Steps between extra frames of `dump.lammpstrj` alone, without VTK
    /// (0: the dump holds the frames only). For step-by-step comparison
    /// with a LAMMPS dump of the same interval.
    #[serde(default)]
    pub dump_every: u64,
    /// Whether the run writes `dump.lammpstrj` at all (default true): a
    /// million-node dump is about 160 MB a frame, so a large scene sets
    /// `false` (and then `dump_every` must be 0).
    #[serde(default = "yes", skip_serializing_if = "is_true")]
    pub dump: bool,
    /// The dump's file name in the run directory (default
    /// `dump.lammpstrj`): a plain name, not another run file's.
    #[serde(
        default = "default_dump_file",
        skip_serializing_if = "is_default_dump_file"
    )]
    pub dump_file: String,
    /// The dump's columns, in order (LAMMPS `dump custom` keywords): of
    /// `id type mol x y z vx vy vz fx fy fz`, the damage column
    /// (`damage_column`) and `c_nbond` (the bpm rule). Default: `id type
    /// x y z vx vy vz fx fy fz` and the damage column (and `c_nbond` with
    /// the bpm rule). `mol` is the node's fiber (body) index + 1.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dump_columns: Option<Vec<String>>,
    /// The name of the dump's damage column, `c_<id>` as the deck's
    /// `compute <id> all damage/atom` (default `c_damage`).
    #[serde(
        default = "default_damage_column",
        skip_serializing_if = "is_default_damage_column"
    )]
    pub damage_column: String,
    /// Whether the dump's first frame starts with `ITEM: UNITS` and the
    /// `[lammps] units` name, as LAMMPS `dump_modify units yes` writes
    /// (default false).
    #[serde(default, skip_serializing_if = "is_false")]
    pub dump_units_header: bool,
    /// Whether every dump frame starts with `ITEM: TIME` and its time, as
    /// LAMMPS `dump_modify time yes` writes (default true: under the
    /// adaptive step a frame's step is not its time). `false` writes the
    /// frames without it, for readers that cannot skip the item
    /// (MDAnalysis 2.11's LAMMPSDUMP reader refuses it, LAMMPS's own
    /// `time yes` dumps included).
    #[serde(default = "yes", skip_serializing_if = "is_true")]
    pub dump_time: bool,
    /// Whether the run writes `network.data`, its initial network with
    /// its bonds as a LAMMPS data file (default true): about 150 B a node,
    /// bonds included (148 MB for `scenes/membrane_1m.toml`), so a
    /// million-node scene may set `false`.
    #[serde(default = "yes", skip_serializing_if = "is_true")]
    pub network_data: bool,
    /// Format of the frame files: `ascii` (the default) or `binary`
    /// (legacy VTK `frame_NNNN.vtk`; binary is big-endian, about 60 % of
    /// the size and no number formatting), which `perinet render` and
    /// ParaView read alike; `vtp` (VTK XML PolyData, `frame_NNNN.vtp`) or
    /// `vtu` (VTK XML UnstructuredGrid, `frame_NNNN.vtu`, which meshio
    /// reads), raw binary appended; `none` writes no VTK file (the
    /// frames' steps write their dump frame alone).
    #[serde(default, skip_serializing_if = "FrameFormat::is_ascii")]
    pub frame_format: FrameFormat,
    /// Steps between checkpoints (0: only at the end).
    #[serde(default = "default_checkpoint_every")]
    pub checkpoint_every: u64,
    /// Bond-breaking rule.
    #[serde(default = "default_rule")]
    pub break_rule: BreakRule,
    /// With contact or van der Waals on and no `dt_ns`: the time step
    /// follows the pairs (default true). At every rebuild of the pair
    /// list it becomes safety × Silling & Askari's step with the stiffness
    /// of every listed pair that can reach its stiff range before the next
    /// rebuild added to the bonds', and at most [`crate::sim::MOVE_FRACTION`]
    /// of the shortest pair length scale over the fastest node's speed.
    /// `false`: the bonds' step for the whole run.
    #[serde(default = "yes")]
    pub adaptive_dt: bool,
    /// Arithmetic of the bond forces: `f64`, the default and the only
    /// one accepted (`f32` is refused by name: [`Precision::F32`]).
    #[serde(default, skip_serializing_if = "Precision::is_f64")]
    pub precision: Precision,
    /// `explicit` (default) or `relaxation` (quasi-static,
    /// [`crate::sim::relax`]).
    #[serde(default, skip_serializing_if = "Solver::is_explicit")]
    pub solver: Solver,
    /// Relaxation: number of load steps.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub load_steps: Option<u64>,
    /// Relaxation: time per load step, ns (velocity boundaries move by
    /// velocity × it per load step); default `duration_ns / load_steps`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub load_step_ns: Option<f64>,
    /// Relaxation: out-of-balance over external force norm to converge to.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tolerance: Option<f64>,
    /// Relaxation: iterations allowed per relaxation.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_iterations: Option<u64>,
}

/// Encoding of a run's VTK frames (`run.frame_format`).
#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum FrameFormat {
    /// Legacy VTK ASCII (shortest round-trip numbers).
    #[default]
    Ascii,
    /// Legacy VTK BINARY: big-endian f64 and i32 blocks.
    Binary,
    /// VTK XML PolyData (`.vtp`): bonds as `Lines`, arrays appended raw.
    Vtp,
    /// VTK XML UnstructuredGrid (`.vtu`): bonds as line cells, arrays
    /// appended raw.
    Vtu,
    /// No VTK files: a frame's step writes its `dump.lammpstrj` frame
    /// alone (when `run.dump`), as a LAMMPS deck's dump does, for side by
    /// side timings and runs that need only the dump.
    None,
}

impl FrameFormat {
    /// Whether it is the default, ASCII (so that a scene without the key
    /// serializes as before).
    pub fn is_ascii(&self) -> bool {
        *self == FrameFormat::Ascii
    }

    /// The extension of its frame files (`frame_NNNN.EXT`, and the series
    /// `frames.EXT.series`), `None` for no VTK files.
    pub fn extension(&self) -> Option<&'static str> {
        match self {
            FrameFormat::Ascii | FrameFormat::Binary => Some("vtk"),
            FrameFormat::Vtp => Some("vtp"),
            FrameFormat::Vtu => Some("vtu"),
            FrameFormat::None => None,
        }
    }
}

fn is_true(b: &bool) -> bool {
    *b
}

fn is_false(b: &bool) -> bool {
    !*b
}

fn default_dump_file() -> String {
    super::output::DEFAULT_DUMP_FILE.to_string()
}

fn is_default_dump_file(f: &str) -> bool {
    f == super::output::DEFAULT_DUMP_FILE
}

fn default_damage_column() -> String {
    crate::formats::dump::DEFAULT_DAMAGE_COLUMN.to_string()
}

fn is_default_damage_column(c: &str) -> bool {
    c == crate::formats::dump::DEFAULT_DAMAGE_COLUMN
}

fn default_safety() -> f64 {
    0.7
}
fn default_energy_every() -> u64 {
    100
}
fn default_checkpoint_every() -> u64 {
    0
}
fn default_rule() -> BreakRule {
    BreakRule::Perinet
}

impl Default for RunSpec {
    fn default() -> Self {
        RunSpec {
            duration_ns: None,
            steps: None,
            dt_ns: None,
            force_dt: false,
            safety_factor: default_safety(),
            energy_every: default_energy_every(),
            frames_ns: Vec::new(),
            dump_every: 0,
            dump: true,
            dump_file: default_dump_file(),
            dump_columns: None,
            damage_column: default_damage_column(),
            dump_units_header: false,
            dump_time: true,
            network_data: true,
            frame_format: FrameFormat::Ascii,
            checkpoint_every: default_checkpoint_every(),
            break_rule: default_rule(),
            adaptive_dt: true,
            precision: Precision::F64,
            solver: Solver::Explicit,
            load_steps: None,
            load_step_ns: None,
            tolerance: None,
            max_iterations: None,
        }
    }
}

/// Kind of a boundary condition.
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum BoundaryKind {
    /// Zero displacement (velocity 0, force zeroed).
    Fixed,
    /// Constant prescribed velocity `velocity_nm_per_ns`.
    Velocity,
    /// Body force density `body_force` added to the nodes' equations.
    BodyForce,
    /// LAMMPS `fix indent`: the force density K (r − R)² on the nodes the
    /// `indenter` overlaps ([`IndenterSpec`]).
    Indenter,
}

/// The shape of an indenter (LAMMPS `fix indent` sphere, cylinder, plane).
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum IndenterShape {
    /// A sphere of `radius_nm` about `centre_nm`.
    Sphere,
    /// An infinite cylinder of `radius_nm` along `axis` through
    /// `centre_nm` (its coordinate along the axis is not used).
    Cylinder,
    /// The plane `axis` = `position_nm`.
    Plane,
}

/// Where an indenter pushes nodes (LAMMPS `fix indent ... side`, and a
/// plane's `lo`/`hi`).
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum IndenterSide {
    /// Sphere or cylinder: nodes inside are pushed out (LAMMPS's default).
    Out,
    /// Sphere or cylinder: nodes outside are pushed in.
    In,
    /// Plane: the indenter fills the side below the plane; nodes there are
    /// pushed up.
    Lo,
    /// Plane: the indenter fills the side above; nodes there are pushed
    /// down.
    Hi,
}

impl IndenterSpec {
    /// Checks the indenter's values; `field` is its path
    /// (`boundary[0].indenter`). Names the field and value of anything
    /// missing, out of range or not of its shape.
    pub fn validate(&self, field: &str) -> Result<()> {
        if !(self.k_nn_per_nm5 >= 0.0 && self.k_nn_per_nm5.is_finite()) {
            return Err(Error::invalid(
                format!("{field}.k_nn_per_nm5"),
                crate::base::error::fmt_num(self.k_nn_per_nm5),
                "must be zero or positive and finite",
            ));
        }
        if !self.velocity_nm_per_ns.iter().all(|x| x.is_finite()) {
            return Err(Error::invalid(
                format!("{field}.velocity_nm_per_ns"),
                format!("{:?}", self.velocity_nm_per_ns),
                "must be finite",
            ));
        }
        match self.shape {
            IndenterShape::Sphere | IndenterShape::Cylinder => self.validate_round(field),
            IndenterShape::Plane => self.validate_plane(field),
        }
    }

    /// The error of a field this shape needs and the scene left out.
    fn need(&self, field: &str, key: &str, present: bool) -> Result<()> {
        if present {
            return Ok(());
        }
        Err(Error::invalid(
            format!("{field}.{key}"),
            "(missing)",
            format!("a {} indenter needs {key}", self.shape_name()),
        ))
    }

    /// The error of a field this shape does not use.
    fn unused(&self, field: &str, key: &str, value: String) -> Result<()> {
        Err(Error::invalid(
            format!("{field}.{key}"),
            value,
            format!("not used by a {} indenter", self.shape_name()),
        ))
    }

    fn shape_name(&self) -> String {
        format!("{:?}", self.shape).to_lowercase()
    }

    /// A sphere's or a cylinder's fields.
    fn validate_round(&self, field: &str) -> Result<()> {
        let sphere = self.shape == IndenterShape::Sphere;
        self.need(field, "radius_nm", self.radius_nm.is_some())?;
        self.need(field, "centre_nm", self.centre_nm.is_some())?;
        self.need(field, "axis", sphere || self.axis.is_some())?;
        if let (true, Some(a)) = (sphere, self.axis) {
            return self.unused(field, "axis", format!("{a:?}").to_lowercase());
        }
        if let Some(p) = self.position_nm {
            return self.unused(field, "position_nm", format!("{p:?}"));
        }
        let r = self.radius_nm.unwrap_or_default();
        if !(r >= 0.0 && r.is_finite()) {
            return Err(Error::invalid(
                format!("{field}.radius_nm"),
                crate::base::error::fmt_num(r),
                "must be zero or positive and finite",
            ));
        }
        let c = self.centre_nm.unwrap_or_default();
        if !c.iter().all(|x| x.is_finite()) {
            return Err(Error::invalid(
                format!("{field}.centre_nm"),
                format!("{c:?}"),
                "must be finite",
            ));
        }
        if let Some(side @ (IndenterSide::Lo | IndenterSide::Hi)) = self.side {
            return Err(Error::invalid(
                format!("{field}.side"),
                format!("{side:?}").to_lowercase(),
                "a sphere or cylinder indenter pushes `out` or `in`",
            ));
        }
        Ok(())
    }

    /// A plane's fields.
    fn validate_plane(&self, field: &str) -> Result<()> {
        self.need(field, "axis", self.axis.is_some())?;
        self.need(field, "position_nm", self.position_nm.is_some())?;
        self.need(field, "side", self.side.is_some())?;
        if let Some(r) = self.radius_nm {
            return self.unused(field, "radius_nm", format!("{r:?}"));
        }
        if let Some(c) = self.centre_nm {
            return self.unused(field, "centre_nm", format!("{c:?}"));
        }
        let p = self.position_nm.unwrap_or_default();
        if !p.is_finite() {
            return Err(Error::invalid(
                format!("{field}.position_nm"),
                crate::base::error::fmt_num(p),
                "must be finite",
            ));
        }
        if let Some(side @ (IndenterSide::Out | IndenterSide::In)) = self.side {
            return Err(Error::invalid(
                format!("{field}.side"),
                format!("{side:?}").to_lowercase(),
                "a plane indenter is on the `lo` or the `hi` side of its plane",
            ));
        }
        let a = self.axis.map_or(0, Axis::index);
        let v = self.velocity_nm_per_ns;
        if (0..3).any(|k| k != a && v[k] != 0.0) {
            return Err(Error::invalid(
                format!("{field}.velocity_nm_per_ns"),
                format!("{v:?}"),
                "a plane moves along its axis only",
            ));
        }
        Ok(())
    }
}

/// Coordinate axis of a cylinder indenter or of a plane.
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum Axis {
    /// x.
    X,
    /// y.
    Y,
    /// z.
    Z,
}

impl Axis {
    /// 0, 1 or 2.
    pub fn index(self) -> usize {
        match self {
            Axis::X => 0,
            Axis::Y => 1,
            Axis::Z => 2,
        }
    }
}

/// An indenter (LAMMPS `fix indent`, src/fix_indent.cpp): on a node at
/// distance r from the centre (or axis) of a sphere (cylinder) of radius R
/// and inside it, the force density K (r − R)² pushing it out (side
/// `out`), or, side `in`, on a node outside, K (r − R)² pushing it in; a
/// plane pushes the nodes on its indenter side by K d² along its axis, d
/// their depth. The indenter's potential per node is V K/3 |r − R|³; the
/// work it does on the nodes is external work. The centre (or plane)
/// moves at `velocity_nm_per_ns` from where it is at time 0.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct IndenterSpec {
    /// Sphere, cylinder or plane.
    pub shape: IndenterShape,
    /// K, nN/nm⁵ (force density per nm² of depth; LAMMPS `units nano`:
    /// pN/nm⁵, 1000 times this).
    pub k_nn_per_nm5: f64,
    /// Radius of a sphere or cylinder, nm.
    #[serde(default)]
    pub radius_nm: Option<f64>,
    /// Centre of a sphere, a point on a cylinder's axis, at time 0, nm.
    #[serde(default)]
    pub centre_nm: Option<[f64; 3]>,
    /// Axis of a cylinder, normal of a plane.
    #[serde(default)]
    pub axis: Option<Axis>,
    /// Coordinate of a plane along its axis at time 0, nm.
    #[serde(default)]
    pub position_nm: Option<f64>,
    /// Side: `out` (default) or `in` for a sphere or cylinder, `lo` or
    /// `hi` for a plane.
    #[serde(default)]
    pub side: Option<IndenterSide>,
    /// Velocity of the centre (a plane: its component along the axis),
    /// nm/ns.
    #[serde(default)]
    pub velocity_nm_per_ns: [f64; 3],
}

/// A boundary condition on the nodes inside a region.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct BoundarySpec {
    /// Name (used for the reaction-force columns of `energy.csv`).
    pub name: String,
    /// Kind.
    pub kind: BoundaryKind,
    /// Nodes whose reference position is inside this region.
    pub region: RegionSpec,
    /// Only nodes of these groups (family or CNT names); all if empty.
    #[serde(default)]
    pub groups: Vec<String>,
    /// Velocity of a `velocity` condition, nm/ns.
    #[serde(default)]
    pub velocity_nm_per_ns: Option<[f64; 3]>,
    /// Body force density of a `body_force` condition, nN/nm³ =
    /// fg/(nm²·ns²).
    #[serde(default)]
    pub body_force: Option<[f64; 3]>,
    /// The indenter of an `indenter` condition.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub indenter: Option<IndenterSpec>,
}

impl BoundarySpec {
    /// Checks the `indenter` table (`field` is its path): there and valid
    /// for kind `indenter`, absent for the other kinds.
    pub fn validate_indenter(&self, field: &str) -> Result<()> {
        match (&self.indenter, self.kind == BoundaryKind::Indenter) {
            (Some(d), true) => d.validate(field),
            (None, true) => Err(Error::invalid(
                field,
                "(missing)",
                "kind = \"indenter\" needs an indenter table",
            )),
            (Some(d), false) => Err(Error::invalid(
                field,
                format!("{d:?}"),
                "only for kind = \"indenter\"",
            )),
            (None, false) => Ok(()),
        }
    }
}

/// An initial velocity that varies linearly along an axis: `velocity_from`
/// at coordinate `from_nm`, `velocity_to` at `to_nm`, constant beyond.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct InitialVelocitySpec {
    /// Axis: 0 = x, 1 = y, 2 = z.
    pub axis: usize,
    /// Coordinate where the velocity is `velocity_from`, nm.
    pub from_nm: f64,
    /// Coordinate where the velocity is `velocity_to`, nm.
    pub to_nm: f64,
    /// Velocity at `from_nm`, nm/ns.
    pub velocity_from: [f64; 3],
    /// Velocity at `to_nm`, nm/ns.
    pub velocity_to: [f64; 3],
}

/// Nodes read from a LAMMPS data file (`Atoms # peri`): atom type t gets
/// `materials[t − 1]`. The file is one body, or, when it has a `Molecules`
/// section, one body per molecule (bonds form within a body only, as
/// LAMMPS's `neigh_modify exclude molecule/inter all` before a first
/// `run 0` forms them); a molecule's atoms must then be contiguous in id
/// order.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct LammpsDataSpec {
    /// Name of the body.
    pub name: String,
    /// Path of the data file (relative to the scene file).
    pub path: String,
    /// Material name per atom type.
    pub materials: Vec<String>,
    /// Lattice spacing of the data, nm (horizon and partial volume).
    pub spacing_nm: f64,
}

/// Fiber bending (the `[bending]` table; present = on, and
/// `enabled = false` in it reads as no table): an angle term
/// K (θ − θ0)² over every three consecutive nodes of a fiber, with
/// K = E I/(2ℓ), I = π d⁴/64 (docs/physics.md "Fiber bending").
#[derive(Clone, Debug, Default, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct BendingSpec {
    /// Young's modulus E of the bending stiffness E I, GPa (absent: each
    /// fiber's material modulus).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub modulus_gpa: Option<f64>,
}

/// Short-range repulsive contact (the `[contact]` table; present = on,
/// and `enabled = false` in it reads as no table).
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ContactSpec {
    /// Form.
    #[serde(default = "default_form")]
    pub form: ContactForm,
    /// Range of the fiber form, nm (the paper: about 1 nm).
    #[serde(default = "default_range")]
    pub range_nm: f64,
    /// Lattice constant lc of the LAMMPS form, nm (default: each body's
    /// node spacing; LAMMPS: the `lattice` x spacing).
    #[serde(default)]
    pub lattice_constant_nm: Option<f64>,
    /// Verlet skin, nm.
    #[serde(default = "default_skin")]
    pub skin_nm: f64,
}

/// The table `[contact]` with no keys: the fiber form, range 1 nm.
impl Default for ContactSpec {
    fn default() -> Self {
        ContactSpec {
            form: default_form(),
            range_nm: default_range(),
            lattice_constant_nm: None,
            skin_nm: default_skin(),
        }
    }
}

fn yes() -> bool {
    true
}
fn default_form() -> ContactForm {
    ContactForm::Fiber
}
fn default_range() -> f64 {
    1.0
}
/// Default Verlet skin, nm: measured on Test 1 (contact on, 3,234 steps),
/// skins of 0.3 / 0.6 / 1.0 / 2.0 nm took 14.2 / 15.0 / 11.1 / 8.6 s, since
/// fragments of broken fibers move fast enough to force a rebuild nearly
/// every step with a thin skin.
fn default_skin() -> f64 {
    1.0
}

/// Lennard-Jones parameters of one material pair.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct VdwPairSpec {
    /// The two material names (order does not matter).
    pub materials: [String; 2],
    /// Hamaker constant, aJ = 1e-18 J (gives ε from the node volumes if
    /// `epsilon_aj` is not set).
    #[serde(default)]
    pub hamaker_aj: Option<f64>,
    /// Well depth ε, aJ = 1e-18 J (overrides the Hamaker value).
    #[serde(default)]
    pub epsilon_aj: Option<f64>,
    /// σ, nm.
    #[serde(default)]
    pub sigma_nm: Option<f64>,
    /// Cutoff, nm (default `cutoff_factor` × σ).
    #[serde(default)]
    pub cutoff_nm: Option<f64>,
}

/// Van der Waals forces, Lennard-Jones 12-6 between nodes of different
/// bodies (the `[vdw]` table; present = on, and `enabled = false` in it
/// reads as no table).
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct VdwSpec {
    /// Hamaker constant of pairs not listed in `pairs`, aJ = 1e-18 J
    /// (polymers: 0.065 aJ = 6.5e-20 J).
    #[serde(default = "default_hamaker")]
    pub hamaker_aj: f64,
    /// Cutoff over σ.
    #[serde(default = "default_cutoff_factor")]
    pub cutoff_factor: f64,
    /// Shift the energy to zero at the cutoff (default true). Unshifted,
    /// every pair that crosses the cutoff changes the energy by
    /// U(r_c) ≈ −0.016 ε with no force doing work: in a bundling membrane
    /// that is tens of thousands of crossings, a drift of the energy
    /// ledger that no time step removes (measured on Test 1 with van der
    /// Waals: 6.5 aJ in 2 ns unshifted, 0.3 aJ in 0.3 ns shifted at half
    /// the default step). The shift changes no force.
    #[serde(default = "yes")]
    pub shift: bool,
    /// Below cap_factor × σ the force stays at its value there (the
    /// repulsive core is capped; contact handles overlaps). Default 2^(1/6):
    /// no repulsion from van der Waals at all.
    #[serde(default = "default_cap")]
    pub cap_factor: f64,
    /// Pairs within one body.
    #[serde(default = "default_same_body")]
    pub same_body: SameBody,
    /// Verlet skin, nm.
    #[serde(default = "default_skin")]
    pub skin_nm: f64,
    /// Per material pair parameters.
    #[serde(default)]
    pub pairs: Vec<VdwPairSpec>,
}

fn default_hamaker() -> f64 {
    0.065
}
fn default_cutoff_factor() -> f64 {
    2.5
}
fn default_cap() -> f64 {
    crate::base::units::TWO_POW_SIXTH
}
fn default_same_body() -> SameBody {
    SameBody::Exclude
}

/// The table `[vdw]` with no keys: default Hamaker constant, cutoff 2.5σ,
/// shifted, capped at 2^(1/6)σ, between bodies only.
impl Default for VdwSpec {
    fn default() -> Self {
        VdwSpec {
            hamaker_aj: default_hamaker(),
            cutoff_factor: default_cutoff_factor(),
            shift: yes(),
            cap_factor: default_cap(),
            same_body: default_same_body(),
            skin_nm: default_skin(),
            pairs: Vec::new(),
        }
    }
}

pub mod solver;
pub mod switch;
pub use solver::Solver;
