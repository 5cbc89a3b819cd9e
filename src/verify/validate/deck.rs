//! What a LAMMPS case's deck asks of the comparison when the deck is
//! LAMMPS's own (as it ships, with no dump, in any unit system): the
//! case's `validate.toml` settings, the dump the harness adds to LAMMPS's
//! copy of the deck, the deck's damage column, and its dump in `units
//! nano` numbers (the numbers of perinet's dump).

use crate::base::error::{Error, Result};
use crate::base::units::{to_nano, LammpsUnits, Quantity};
use crate::formats::dump::DumpFrame;
use crate::input::scene::Scene;
use crate::verify::case::CaseResult;
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::Path;

/// The file of a case's settings, beside its `in.lammps`.
pub const SETTINGS_FILE: &str = "validate.toml";

/// The name of the dump the harness adds to LAMMPS's copy of a deck
/// that has none.
pub const ADDED_DUMP_ID: &str = "perinet_validate";

/// A case's `validate.toml` (every key optional; no file: all absent).
#[derive(Clone, Debug, Default, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct CaseSettings {
    /// Steps between the frames compared, for a deck without a dump: the
    /// harness adds `dump ... custom N dump.lammpstrj ...` before `run` in
    /// LAMMPS's copy, and perinet's run dumps every N steps.
    pub dump_every: Option<u64>,
    /// Last step at which positions, velocities, force densities and
    /// damage per node are compared (the runs part after it: measured).
    pub compare_until: Option<u64>,
    /// Tolerance of the max-norm relative difference up to
    /// `compare_until` (default: the scene's `# Tolerance:` or 1e-9).
    pub tolerance: Option<f64>,
    /// Largest |mean damage of LAMMPS − of perinet| at the last frame.
    pub mean_damage_tolerance: Option<f64>,
}

impl CaseSettings {
    /// The settings of the case in `dir` (its `validate.toml`, if any);
    /// a file that does not parse is an error naming it.
    pub fn of(dir: &Path) -> Result<CaseSettings> {
        let path = dir.join(SETTINGS_FILE);
        if !path.exists() {
            return Ok(CaseSettings::default());
        }
        let text = std::fs::read_to_string(&path).map_err(|e| Error::io(&path, e))?;
        toml::from_str(&text).map_err(|e| Error::DataParse {
            path: path.display().to_string(),
            message: e.to_string(),
        })
    }

    /// The tolerance of the case in `dir`: `tolerance`, else its
    /// `scene.toml`'s `# Tolerance:` line ([`super::case_tolerance`]).
    pub fn tolerance_of(&self, dir: &Path) -> Result<f64> {
        if let Some(t) = self.tolerance {
            return Ok(t);
        }
        let path = dir.join("scene.toml");
        let text = std::fs::read_to_string(&path).map_err(|e| Error::io(&path, e))?;
        Ok(super::case_tolerance(&text))
    }

    /// The scene perinet runs for the case: `dump_every`, when given,
    /// sets `run.dump_every`.
    pub fn apply(&self, scene: &mut Scene) {
        if let Some(n) = self.dump_every {
            scene.run.dump_every = n;
        }
    }
}

/// The words of the deck's commands (comments and blank lines dropped;
/// `&` continuations are not joined, the lines looked for have none).
fn commands(deck: &str) -> impl Iterator<Item = Vec<&str>> {
    deck.lines()
        .map(|l| l.split('#').next().unwrap_or(""))
        .map(|l| l.split_whitespace().collect::<Vec<_>>())
        .filter(|w| !w.is_empty())
}

/// `c_ID` of the deck's first `compute ID all damage/atom`.
pub fn damage_column(deck: &str) -> Option<String> {
    commands(deck).find_map(|w| {
        (w.len() == 4 && w[0] == "compute" && w[3] == "damage/atom").then(|| format!("c_{}", w[1]))
    })
}

/// The deck's damage column when perinet's comparison does not know it
/// by name (`c_1`; not one of
/// [`crate::interop::lammps::compare::DAMAGE_COLUMNS`]).
pub fn unknown_damage_column(deck: &str) -> Option<String> {
    damage_column(deck)
        .filter(|c| !crate::interop::lammps::compare::DAMAGE_COLUMNS.contains(&c.as_str()))
}

/// The dump perinet's run of `scene` writes in `out` (`run.dump_file`).
pub fn perinet_dump(scene: &Scene, out: &Path) -> std::path::PathBuf {
    out.join(&scene.run.dump_file)
}

/// LAMMPS's copy of a deck without a `dump ... custom` command: the deck
/// with `dump perinet_validate all custom EVERY dump.lammpstrj id type x
/// y z vx vy vz [c_ID]` (positions, velocities and its damage compute's
/// column: what such a case compares) and its
/// `dump_modify ... format float %.17g sort id` inserted before the first
/// `run`. `None` when the deck has a custom dump (it runs as it is); an
/// error when it has no `run`.
pub fn with_dump(deck: &str, every: u64) -> std::result::Result<Option<String>, String> {
    if commands(deck).any(|w| w.len() > 3 && w[0] == "dump" && w[3] == "custom") {
        return Ok(None);
    }
    let damage = damage_column(deck).map_or(String::new(), |c| format!(" {c}"));
    let mut out = String::new();
    let mut added = false;
    for line in deck.lines() {
        let first = line
            .split('#')
            .next()
            .unwrap_or("")
            .split_whitespace()
            .next();
        if !added && first == Some("run") {
            out.push_str(&format!(
                "dump {ADDED_DUMP_ID} all custom {every} dump.lammpstrj id type x y z vx vy vz{damage}\ndump_modify {ADDED_DUMP_ID} format float %.17g sort id\n"
            ));
            added = true;
        }
        out.push_str(line);
        out.push('\n');
    }
    if !added {
        return Err("the deck has no `run` to add the validation dump before".into());
    }
    Ok(Some(out))
}

/// The deck at `path` (text `deck`) with the dump [`with_dump`] adds
/// every `every` steps (`every` > 0), if it adds one.
pub fn added_dump(path: &Path, deck: &str, every: u64) -> Result<Option<String>> {
    if every == 0 {
        return Ok(None);
    }
    with_dump(deck, every).map_err(|why| Error::DataParse {
        path: path.display().to_string(),
        message: why,
    })
}

/// LAMMPS's copy of the deck at `path`, made in place: with the dump
/// [`with_dump`] adds every `every` steps when the deck has none (a deck
/// as LAMMPS ships it). Returns the text LAMMPS runs.
pub fn lammps_copy(path: &Path, every: u64) -> Result<String> {
    let deck = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    match added_dump(path, &deck, every)? {
        Some(copy) => {
            crate::io::output::write_atomic(path, |w| {
                std::io::Write::write_all(w, copy.as_bytes())
            })?;
            Ok(copy)
        }
        None => Ok(deck),
    }
}

/// LAMMPS's frames against perinet's (`[lammps, perinet]`) in `fields`,
/// at the steps up to `until` (all without it); the damage of LAMMPS's
/// column `damage` (a `c_ID` perinet's comparison does not know by name)
/// or of the known columns.
pub fn compare_until(
    [lammps, perinet]: [&BTreeMap<u64, DumpFrame>; 2],
    fields: &[&str],
    damage: Option<String>,
    until: Option<u64>,
) -> crate::interop::lammps::Comparison {
    use crate::interop::lammps::compare::{compare_with, CompareOptions, Damage};
    let opts = CompareOptions {
        fields: Some(fields),
        damage: damage.map_or(Damage::Known, Damage::Column),
        until,
        ..CompareOptions::default()
    };
    compare_with(lammps, perinet, &opts, ["LAMMPS dump", "perinet dump"])
}

/// A dump's frames in `units nano` numbers from the system `u`: x, y, z
/// lengths, vx, vy, vz velocities, fx, fy, fz force densities (peri's f),
/// converted by [`LammpsUnits::from_deck`] and [`to_nano`]; other columns
/// as they are (ids, types, damage); the frame time (`ITEM: TIME`) in ns.
pub fn frames_in_nano(
    mut frames: BTreeMap<u64, DumpFrame>,
    u: LammpsUnits,
) -> BTreeMap<u64, DumpFrame> {
    if u == LammpsUnits::Nano {
        return frames;
    }
    let quantity = |c: &str| match c {
        "x" | "y" | "z" | "xu" | "yu" | "zu" => Some(Quantity::Length),
        "vx" | "vy" | "vz" => Some(Quantity::Velocity),
        "fx" | "fy" | "fz" => Some(Quantity::ForceDensity),
        _ => None,
    };
    for f in frames.values_mut() {
        f.time = f
            .time
            .map(|t| to_nano(Quantity::Time, u.from_deck(Quantity::Time, t)));
        let qs: Vec<Option<Quantity>> = f.columns.iter().map(|c| quantity(c)).collect();
        for row in &mut f.rows {
            for (v, q) in row.iter_mut().zip(&qs) {
                if let Some(q) = q {
                    *v = to_nano(*q, u.from_deck(*q, *v));
                }
            }
        }
    }
    frames
}

/// The mean of a frame's damage column `col` (`None` without the column
/// or atoms).
pub fn mean_damage(f: &DumpFrame, col: &str) -> Option<f64> {
    let k = f.column(col)?;
    (!f.rows.is_empty()).then(|| f.rows.iter().map(|r| r[k]).sum::<f64>() / f.rows.len() as f64)
}

/// Whether a deck's step-0 dump frame is not its run's state: the
/// exporter's decks of separate bodies form their bonds in a first `run
/// 0` under `neigh_modify exclude molecule/inter all`, so LAMMPS writes
/// the frame of step 0 there, without the pair forces between bodies, and
/// never dumps step 0 of the run that follows (LAMMPS writes a step once).
pub fn setup_frame(deck: &str) -> bool {
    let commands: Vec<Vec<&str>> = deck
        .lines()
        .map(|l| {
            l.split('#')
                .next()
                .unwrap_or("")
                .split_whitespace()
                .collect()
        })
        .filter(|w: &Vec<&str>| !w.is_empty())
        .collect();
    let Some(first_run) = commands.iter().position(|w| w[0] == "run") else {
        return false;
    };
    let excluded = commands[..first_run]
        .iter()
        .any(|w| w[..] == ["neigh_modify", "exclude", "molecule/inter", "all"]);
    let later_run = commands[first_run + 1..].iter().any(|w| w[0] == "run");
    excluded && commands[first_run].get(1) == Some(&"0") && later_run
}

/// perinet's dump in `units nano` numbers: perinet writes the dump of a
/// scene in its `[lammps] units`, converted from `units` as LAMMPS's.
pub fn perinet_frames(path: &Path, units: LammpsUnits) -> Result<BTreeMap<u64, DumpFrame>> {
    Ok(frames_in_nano(
        crate::interop::lammps::read_dump(path)?,
        units,
    ))
}

/// "`name`: mean damage at the end": |mean damage of LAMMPS's last frame
/// − perinet's| (frames `[lammps, perinet]`, the same last step) against
/// `tol`; the damage column `col` (LAMMPS's; perinet's is `c_damage`),
/// else [`crate::interop::lammps::compare::DAMAGE_COLUMNS`]'s.
pub fn mean_damage_case(
    name: &str,
    [lammps, perinet]: [&BTreeMap<u64, DumpFrame>; 2],
    col: Option<&str>,
    tol: f64,
) -> CaseResult {
    let known = |f: &DumpFrame, first: Option<&str>| {
        first
            .into_iter()
            .chain(crate::interop::lammps::compare::DAMAGE_COLUMNS)
            .find_map(|c| mean_damage(f, c))
    };
    let last = |d: &BTreeMap<u64, DumpFrame>| d.last_key_value().map(|(s, f)| (*s, f.clone()));
    let (means, step) = match (last(lammps), last(perinet)) {
        (Some((sa, fa)), Some((sb, fb))) if sa == sb => {
            ((known(&fa, col), known(&fb, None)), Some(sa))
        }
        _ => ((None, None), None),
    };
    let (value, ok) = match means {
        (Some(a), Some(b)) => ((a - b).abs(), (a - b).abs() <= tol),
        _ => (f64::INFINITY, false),
    };
    super::lammps_result(
        format!("{name}: mean damage at the end"),
        format!(
            "|mean damage of LAMMPS − of perinet| at the last frame (step {}: LAMMPS {}, perinet {})",
            step.map_or("none shared".into(), |s| s.to_string()),
            shown(means.0),
            shown(means.1)
        ),
        value,
        tol,
        ok,
    )
}

/// A mean damage for a report: its value, or that the frame has none.
fn shown(m: Option<f64>) -> String {
    m.map_or("no damage column".into(), |v| format!("{v:.6}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_dump_is_added_before_run_only_when_the_deck_has_none() {
        let deck = "units si\ncompute 1 all damage/atom\n#dump 1 all custom 100 d id\nrun 10\n";
        let with = with_dump(deck, 50).unwrap().unwrap();
        assert!(with.contains(
            "dump perinet_validate all custom 50 dump.lammpstrj id type x y z vx vy vz c_1\ndump_modify perinet_validate format float %.17g sort id\nrun 10\n"
        ));
        assert!(with.starts_with(deck.split("run").next().unwrap()));
        let dumped = "dump a all custom 5 d.x id x\nrun 10\n";
        assert_eq!(with_dump(dumped, 50).unwrap(), None);
        assert!(with_dump("units si\n", 5).is_err());
        assert_eq!(damage_column(deck).as_deref(), Some("c_1"));
    }

    #[test]
    fn a_setup_run_under_an_inter_molecule_exclusion_is_seen() {
        let two = "read_data d\nneigh_modify exclude molecule/inter all\nrun 0\nneigh_modify exclude none\nrun 500\n";
        assert!(setup_frame(two));
        assert!(!setup_frame(&two.replace("run 0\n", "")));
        assert!(!setup_frame(&two.replace("run 500\n", "")));
        assert!(!setup_frame(
            &two.replace("molecule/inter", "molecule/intra")
        ));
        assert!(!setup_frame(&two.replace(
            "neigh_modify exclude molecule/inter all\n",
            "# neigh_modify exclude molecule/inter all\n"
        )));
        assert!(!setup_frame(
            "run 0\nneigh_modify exclude molecule/inter all\nrun 5\n"
        ));
    }

    #[test]
    fn si_frames_become_nano_numbers() {
        let f = DumpFrame {
            step: 0,
            time: Some(2e-9),
            units: Some("si".into()),
            columns: ["id", "x", "vx", "fx", "c_1"].map(String::from).to_vec(),
            rows: vec![vec![1.0, 2e-9, 3.0, 1e21, 0.5]],
        };
        let out = frames_in_nano(BTreeMap::from([(0, f)]), LammpsUnits::Si);
        let r = &out[&0].rows[0];
        // 1 N/m³ = 1e-27 N/nm³ = 1e-18 nN/nm³ = 1e-15 pN/nm³.
        assert_eq!(r[0], 1.0);
        assert!((r[1] - 2.0).abs() < 1e-15 && r[2] == 3.0 && r[4] == 0.5);
        assert!((r[3] - 1e6).abs() < 1e-9, "{}", r[3]);
        assert!((out[&0].time.unwrap() - 2.0).abs() < 1e-15);
    }
}
