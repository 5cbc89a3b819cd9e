//! Named speed–accuracy presets: `preset = "fast" | "balanced" | "accurate"`
//! at the top level of a scene.
//!
//! A preset is the lowest layer of a scene: it supplies values only for the
//! knobs the scene (with its `extends` bases and `--set` overrides, which
//! are merged first) leaves out. Its knobs are numerical ones, whose change
//! converges to the same model:
//!
//! - `run.safety_factor`: the time step over the stable one;
//! - `contact.skin_nm` and `vdw.skin_nm`: the Verlet skin of the pair list
//!   (contact and van der Waals share one list, built with the larger of
//!   the two skins and rebuilt when a node has moved half of it). The list
//!   is exact at any skin, so the skin changes only the cost;
//! - `vdw.cutoff_factor`: the van der Waals cutoff over σ (truncation of the
//!   Lennard-Jones tail).
//!
//! A preset never turns a term on: `contact.*` and `vdw.*` are filled only
//! when the scene has that table. Model choices (`bonds.horizon_factor`,
//! node spacing) are not preset: they change the model, not only how
//! accurately it is integrated.
//!
//! The values come from the sweep of `cargo run --release --example
//! tradeoff`, which writes `validation/TRADEOFF.md` with the measured error
//! and cost of each preset. A scene without `preset` gets today's defaults
//! bit for bit (nothing is added).

use crate::base::error::{Error, Result};
use toml::{Table, Value};

/// The values one preset supplies.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Preset {
    /// Name, as written in `preset = "..."`.
    pub name: &'static str,
    /// `run.safety_factor`: time step over the stable time step.
    pub safety_factor: f64,
    /// `contact.skin_nm` and `vdw.skin_nm`: Verlet skin, nm.
    pub skin_nm: f64,
    /// `vdw.cutoff_factor`: van der Waals cutoff over σ.
    pub vdw_cutoff_factor: f64,
}

/// Every preset, from the cheapest to the most accurate.
pub const PRESETS: [Preset; 3] = [
    Preset {
        name: "fast",
        safety_factor: 0.8,
        skin_nm: 1.0,
        vdw_cutoff_factor: 2.0,
    },
    Preset {
        name: "balanced",
        safety_factor: 0.7,
        skin_nm: 1.0,
        vdw_cutoff_factor: 2.5,
    },
    Preset {
        name: "accurate",
        safety_factor: 0.5,
        skin_nm: 1.0,
        vdw_cutoff_factor: 3.5,
    },
];

/// The names of the presets, comma-separated (for messages and docs).
pub fn names() -> String {
    PRESETS
        .iter()
        .map(|p| p.name)
        .collect::<Vec<_>>()
        .join(", ")
}

/// The preset of that name.
pub fn find(name: &str) -> Option<&'static Preset> {
    PRESETS.iter().find(|p| p.name == name)
}

/// A knob a preset fills: one field of the scene, named by its TOML path.
/// The path is written once, here; [`Knob::read`] names the same field
/// as Rust, and a test of every knob sets the path and reads the field, so
/// the two cannot part.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Knob {
    /// `run.safety_factor`.
    SafetyFactor,
    /// `contact.skin_nm`.
    ContactSkin,
    /// `vdw.skin_nm`.
    VdwSkin,
    /// `vdw.cutoff_factor`.
    VdwCutoffFactor,
}

impl Knob {
    /// Every knob, in the order a preset fills them.
    pub const ALL: [Knob; 4] = [
        Knob::SafetyFactor,
        Knob::ContactSkin,
        Knob::VdwSkin,
        Knob::VdwCutoffFactor,
    ];

    /// The knob's (table, key) in the scene's TOML.
    pub fn path(self) -> (&'static str, &'static str) {
        match self {
            Knob::SafetyFactor => ("run", "safety_factor"),
            Knob::ContactSkin => ("contact", "skin_nm"),
            Knob::VdwSkin => ("vdw", "skin_nm"),
            Knob::VdwCutoffFactor => ("vdw", "cutoff_factor"),
        }
    }

    /// The value preset `p` gives the knob.
    pub fn of(self, p: &Preset) -> f64 {
        match self {
            Knob::SafetyFactor => p.safety_factor,
            Knob::ContactSkin | Knob::VdwSkin => p.skin_nm,
            Knob::VdwCutoffFactor => p.vdw_cutoff_factor,
        }
    }

    /// The scene's value of the knob's field (`None` when its table is
    /// absent: the term is off).
    pub fn read(self, scene: &super::Scene) -> Option<f64> {
        match self {
            Knob::SafetyFactor => Some(scene.run.safety_factor),
            Knob::ContactSkin => scene.contact.as_ref().map(|c| c.skin_nm),
            Knob::VdwSkin => scene.vdw.as_ref().map(|v| v.skin_nm),
            Knob::VdwCutoffFactor => scene.vdw.as_ref().map(|v| v.cutoff_factor),
        }
    }
}

impl Preset {
    /// The knobs this preset supplies, with their values.
    pub fn entries(&self) -> [(Knob, f64); 4] {
        Knob::ALL.map(|k| (k, k.of(self)))
    }
}

/// Applies the top-level `preset` of a merged scene table: every knob of
/// the preset that the table does not set is inserted. Returns whether the
/// table names a preset. An unknown name (or a value that is not a
/// string) is an error that names the field and the value and lists the
/// valid names.
pub fn apply(table: &mut Table) -> Result<bool> {
    let Some(v) = table.get("preset") else {
        return Ok(false);
    };
    let preset = v.as_str().and_then(find).ok_or_else(|| {
        let shown = v
            .as_str()
            .map_or_else(|| v.to_string(), |s| format!("{s:?}"));
        Error::invalid(
            "preset",
            shown,
            format!("unknown preset; valid names: {}", names()),
        )
    })?;
    for (knob, value) in preset.entries() {
        let (section, key) = knob.path();
        // `run` is always there (its defaults): create it if absent. A
        // pair-term table is filled only if the scene has it.
        if section == "run" && !table.contains_key("run") {
            table.insert("run".into(), Value::Table(Table::new()));
        }
        if let Some(Value::Table(t)) = table.get_mut(section) {
            t.entry(key).or_insert(Value::Float(value));
        }
    }
    Ok(true)
}
