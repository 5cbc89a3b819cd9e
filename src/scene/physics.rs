//! Scene sections of the solver: bonds, 3-D blocks, run control, boundary
//! conditions and the initial velocity field.

use super::RegionSpec;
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

/// Which bond-breaking rule the run follows.
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum BreakRule {
    /// perinet: a bond whose stretch exceeds s0 breaks and exerts no force
    /// in that force evaluation.
    Perinet,
    /// LAMMPS peri/pmb: the bond still acts in the evaluation in which its
    /// stretch first exceeds s0 and is gone from the next; no bond breaks in
    /// the set-up evaluation before the first step.
    Lammps,
}

/// Run control (the `[run]` table).
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RunSpec {
    /// Simulated time, ns (or give `steps`).
    #[serde(default)]
    pub duration_ns: Option<f64>,
    /// Number of steps (overrides `duration_ns`).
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
    /// Steps between checkpoints (0: only at the end).
    #[serde(default = "default_checkpoint_every")]
    pub checkpoint_every: u64,
    /// Bond-breaking rule.
    #[serde(default = "default_rule")]
    pub break_rule: BreakRule,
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
            checkpoint_every: default_checkpoint_every(),
            break_rule: default_rule(),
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
    /// Body force density of a `body_force` condition, ag/(nm²·ns²)
    /// (= nN/nm³).
    #[serde(default)]
    pub body_force: Option<[f64; 3]>,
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
/// `materials[t − 1]`.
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
