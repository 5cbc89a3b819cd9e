//! Node-by-node comparison of two dumps (perinet's and LAMMPS's), the core
//! of `perinet compare`.

use super::dump::DumpFrame;
use serde::Serialize;
use std::collections::BTreeMap;

/// Differences of one field in one frame.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct FieldDiff {
    /// Step.
    pub step: u64,
    /// Field (column of the first dump).
    pub field: String,
    /// max_i |a_i − b_i|.
    pub max_abs: f64,
    /// sqrt(mean_i (a_i − b_i)²).
    pub rms: f64,
    /// max_i |a_i − b_i| / max_i ‖A_i‖, with A the field's vector
    /// (position, velocity or force) in the first dump: the max-norm
    /// relative difference, scaled by the vector so that a component that
    /// is zero everywhere (z in a planar case) is not divided by nothing.
    /// Equal to max_abs when the vector is zero everywhere.
    pub max_rel: f64,
}

/// The comparison of two sets of frames.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Comparison {
    /// Steps present in both.
    pub steps: Vec<u64>,
    /// Per step and field.
    pub fields: Vec<FieldDiff>,
    /// Per step: ids whose damage is zero in one dump and not in the other
    /// (nodes with broken bonds in one only).
    pub damage_mismatch: Vec<(u64, Vec<u64>)>,
    /// Largest `max_rel` over all fields and steps.
    pub worst: f64,
    /// Problems that make the dumps incomparable (atom counts, ids, steps
    /// one dump lacks, a field or damage column one dump lacks).
    pub errors: Vec<String>,
    /// Steps only the first dump has (not compared).
    pub only_first: Vec<u64>,
    /// Steps only the second dump has (not compared).
    pub only_second: Vec<u64>,
    /// The damage columns compared (first dump's, second dump's); `None`
    /// when damage was not compared.
    pub damage_columns: Option<[String; 2]>,
}

/// The damage column names perinet knows, matched exactly: `c_damage`
/// (perinet's own dump), `c_dmg` (the decks `export-lammps` writes:
/// `compute dmg all damage/atom`), `c_d` (the hand-written deck of
/// `lammps_inputs/two_nodes_break`) and `damage`.
pub const DAMAGE_COLUMNS: [&str; 4] = ["c_damage", "c_dmg", "c_d", "damage"];

/// Which column of each dump holds the damage (a dimensionless fraction of
/// broken bonds per node, compared as damaged or not).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub enum Damage {
    /// The one column of [`DAMAGE_COLUMNS`] a dump has: a dump with two of
    /// them is ambiguous (an error naming both), a dump with none while the
    /// other has one is an error; when neither has one, damage is not
    /// compared.
    #[default]
    Known,
    /// This column in each dump that has it (the other dump by the rule of
    /// [`Damage::Known`]); neither dump having it is an error.
    Column(String),
    /// Damage is not compared (dumps without damage, such as the bpm decks',
    /// which compare intact bonds instead).
    Skip,
}

/// What is done with steps that only one dump has.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Partial {
    /// Every step must be in both dumps: a step of one only is an error.
    Refuse,
    /// The first dump is the reference and may hold more steps (LAMMPS
    /// dumps step 0 and at a divisor of perinet's frame interval): every
    /// step of the second must be in the first.
    #[default]
    FirstMayHaveMore,
    /// The shared steps are compared; the others are listed in
    /// [`Comparison::only_first`] and [`Comparison::only_second`] only.
    Allow,
}

/// What [`compare_with`] compares.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CompareOptions<'a> {
    /// The fields compared (names of [`FIELDS`]); `None`: all of them.
    pub fields: Option<&'a [&'a str]>,
    /// How the damage columns are found.
    pub damage: Damage,
    /// What steps of one dump only do.
    pub partial: Partial,
    /// The LAMMPS unit system each dump is known to be in besides its own
    /// `ITEM: UNITS` (a perinet run's `[lammps] units`); `None`: only the
    /// file's item says.
    pub units: [Option<&'a str>; 2],
    /// Only the frames of steps up to this one, in both dumps (the range
    /// in which two runs of a fracture are not yet chaotic); `None`: all.
    pub until: Option<u64>,
}

/// The relative tolerance of two frames' times: a shared step whose
/// `ITEM: TIME` values differ by more than this times the larger is a
/// failure. Both are written with 16 significant digits (LAMMPS `%.16g`),
/// and perinet's time is a sum of its steps while LAMMPS's is the step
/// count times dt (src/update.cpp, Update::update_time), so they agree to
/// round-off.
pub const TIME_REL_TOL: f64 = 1e-9;

/// The steps of one dump only, as "N steps only in the NAME: s1, s2, ..."
/// (the first five).
pub fn one_sided(steps: &[u64], name: &str) -> String {
    let shown: Vec<String> = steps.iter().take(5).map(u64::to_string).collect();
    format!(
        "{} step{} only in the {name}: {}{}",
        steps.len(),
        if steps.len() == 1 { "" } else { "s" },
        shown.join(", "),
        if steps.len() > 5 { ", ..." } else { "" }
    )
}

/// Column pairs compared: (name in the first dump, name in the second).
pub const FIELDS: [(&str, &str); 9] = [
    ("x", "x"),
    ("y", "y"),
    ("z", "z"),
    ("vx", "vx"),
    ("vy", "vy"),
    ("vz", "vz"),
    ("fx", "fx"),
    ("fy", "fy"),
    ("fz", "fz"),
];

/// max_i of the norm of the vector made of the given columns of frame f.
fn vector_scale(f: &DumpFrame, cols: &[(&str, &str)]) -> f64 {
    let ks: Vec<usize> = cols.iter().filter_map(|(a, _)| f.column(a)).collect();
    f.rows
        .iter()
        .map(|r| ks.iter().map(|&k| r[k] * r[k]).sum::<f64>().sqrt())
        .fold(0.0, f64::max)
}

/// The damage column of a frame by `rule` (not [`Damage::Skip`]): its
/// index, none, or an error naming the two candidates.
fn damage_col(f: &DumpFrame, rule: &Damage) -> std::result::Result<Option<usize>, String> {
    if let Damage::Column(name) = rule {
        if let Some(k) = f.column(name) {
            return Ok(Some(k));
        }
    }
    let found: Vec<usize> = DAMAGE_COLUMNS.iter().filter_map(|n| f.column(n)).collect();
    match found[..] {
        [] => Ok(None),
        [k] => Ok(Some(k)),
        [k, l, ..] => Err(format!(
            "has two damage columns, `{}` and `{}` (name the one to compare)",
            f.columns[k], f.columns[l]
        )),
    }
}

/// Compares two dumps field by field (see [`compare_with`] with the
/// default options): every field of [`FIELDS`] must be in both dumps, and
/// every step of the second in the first.
pub fn compare(a: &BTreeMap<u64, DumpFrame>, b: &BTreeMap<u64, DumpFrame>) -> Comparison {
    compare_fields(a, b, None, ["first dump", "second dump"])
}

/// The fields of [`FIELDS`] (their names in the first dump) in the order
/// given, or an error naming a name that is not one of them.
pub fn parse_fields(list: &str) -> Result<Vec<&'static str>, String> {
    let mut out = Vec::new();
    for name in list.split(',').map(str::trim) {
        let Some((f, _)) = FIELDS.iter().find(|(f, _)| *f == name) else {
            return Err(format!(
                "`{name}` is not a compared field (one of {})",
                FIELDS.map(|(f, _)| f).join(",")
            ));
        };
        if !out.contains(f) {
            out.push(*f);
        }
    }
    Ok(out)
}

/// Compares two dumps field by field: [`compare_with`] of `fields`, the
/// damage by [`Damage::Known`] and steps by [`Partial::FirstMayHaveMore`].
pub fn compare_fields(
    a: &BTreeMap<u64, DumpFrame>,
    b: &BTreeMap<u64, DumpFrame>,
    fields: Option<&[&str]>,
    names: [&str; 2],
) -> Comparison {
    let opts = CompareOptions {
        fields,
        ..CompareOptions::default()
    };
    compare_with(a, b, &opts, names)
}

impl Comparison {
    /// An empty comparison of the steps up to `until`, with the steps of
    /// one dump only.
    fn of_steps(a: &BTreeMap<u64, DumpFrame>, b: &BTreeMap<u64, DumpFrame>, until: u64) -> Self {
        let only = |x: &BTreeMap<u64, DumpFrame>, y: &BTreeMap<u64, DumpFrame>| {
            x.range(..=until)
                .map(|(s, _)| *s)
                .filter(|s| !y.contains_key(s))
                .collect()
        };
        Comparison {
            steps: Vec::new(),
            fields: Vec::new(),
            damage_mismatch: Vec::new(),
            worst: 0.0,
            errors: Vec::new(),
            only_first: only(a, b),
            only_second: only(b, a),
            damage_columns: None,
        }
    }
}

/// Compares the frames the two dumps share, field by field, and their
/// damage.
///
/// Each of these is an entry of [`Comparison::errors`], which name the dump
/// (by `names`), the field, the step and the atom id: a compared field
/// that either dump lacks; a damage column one dump lacks, or two
/// candidate damage columns ([`Damage`]); a value of a compared field (or
/// of the damage) that is NaN or infinite; a step whose atom counts or ids
/// differ; a step of one dump only that `opts.partial` does not allow
/// ([`Partial`]); comparing nothing (no shared step, no field, no atom).
pub fn compare_with(
    a: &BTreeMap<u64, DumpFrame>,
    b: &BTreeMap<u64, DumpFrame>,
    opts: &CompareOptions,
    names: [&str; 2],
) -> Comparison {
    let until = opts.until.unwrap_or(u64::MAX);
    let mut c = Comparison::of_steps(a, b, until);
    let wanted = wanted_fields(opts.fields);
    if wanted.is_empty() {
        c.errors.push("no field to compare".into());
        return c;
    }
    refuse_one_sided(&mut c, opts.partial, names);
    if let Some(e) = units_mismatch(a, b, opts.units, names) {
        c.errors.push(e);
        return c;
    }
    // A missing column is reported once per dump and field, at the first
    // step that lacks it.
    let mut missing: Vec<(usize, usize)> = Vec::new();
    let mut shared = 0;
    for (step, fa) in a.range(..=until) {
        let Some(fb) = b.get(step) else { continue };
        shared += 1;
        if let Err(e) = same_atoms(*step, fa, fb, names) {
            c.errors.push(e);
            continue;
        }
        c.steps.push(*step);
        if let Some(e) = time_mismatch(*step, fa, fb, names) {
            c.errors.push(e);
        }
        for &fi in &wanted {
            compare_field(&mut c, *step, [fa, fb], fi, names, &mut missing);
        }
        if opts.damage != Damage::Skip {
            compare_damage(&mut c, *step, [fa, fb], &opts.damage, names);
        }
    }
    if shared == 0 {
        c.errors.push("the dumps share no timestep".into());
    }
    if c.fields.is_empty() && c.errors.is_empty() {
        c.errors.push("no field was compared".into());
    }
    c
}

/// The unit system of each dump (its `ITEM: UNITS`, or `known` of it),
/// and the error of a dump whose item and known system differ, or of two
/// dumps in different systems (naming both).
fn units_mismatch(
    a: &BTreeMap<u64, DumpFrame>,
    b: &BTreeMap<u64, DumpFrame>,
    known: [Option<&str>; 2],
    names: [&str; 2],
) -> Option<String> {
    let mut units: [Option<&str>; 2] = [None, None];
    for (side, frames) in [a, b].into_iter().enumerate() {
        let item = frames.values().find_map(|f| f.units.as_deref());
        units[side] = match (item, known[side]) {
            (Some(i), Some(k)) if i != k => {
                return Some(format!(
                "the {} says ITEM: UNITS {i}, and its run's scene says [lammps] units = \"{k}\"",
                names[side]
            ))
            }
            (i, k) => i.or(k),
        };
    }
    match units {
        [Some(x), Some(y)] if x != y => Some(format!(
            "the {} is in units {x} and the {} in units {y}: compare dumps of one unit system (set [lammps] units of the perinet scene to the deck's)",
            names[0], names[1]
        )),
        _ => None,
    }
}

/// The error of a step whose two frames give times that differ beyond
/// [`TIME_REL_TOL`] (naming the step and both times); none when either
/// frame has no time.
fn time_mismatch(step: u64, fa: &DumpFrame, fb: &DumpFrame, names: [&str; 2]) -> Option<String> {
    let (ta, tb) = (fa.time?, fb.time?);
    let scale = ta.abs().max(tb.abs());
    ((ta - tb).abs() > TIME_REL_TOL * scale).then(|| {
        format!(
            "step {step}: time {ta:e} in the {} against {tb:e} in the {} (relative tolerance {TIME_REL_TOL:e})",
            names[0], names[1]
        )
    })
}

/// Indices into [`FIELDS`] of the fields to compare: all, or those named
/// (unknown names left out).
fn wanted_fields(fields: Option<&[&str]>) -> Vec<usize> {
    match fields {
        None => (0..FIELDS.len()).collect(),
        Some(list) => list
            .iter()
            .filter_map(|n| FIELDS.iter().position(|(f, _)| f == n))
            .collect(),
    }
}

/// An error for the steps of one dump only that `partial` does not allow.
fn refuse_one_sided(c: &mut Comparison, partial: Partial, names: [&str; 2]) {
    let refused = match partial {
        Partial::Refuse => [true, true],
        Partial::FirstMayHaveMore => [false, true],
        Partial::Allow => [false, false],
    };
    for (side, steps) in [&c.only_first, &c.only_second].into_iter().enumerate() {
        if refused[side] && !steps.is_empty() {
            let e = format!("{} (not compared)", one_sided(steps, names[side]));
            c.errors.push(e);
        }
    }
}

/// Whether the frames of one step hold the same atoms: as many, at least
/// one, and the same ids row by row (when both have an `id` column); else
/// the error naming the step.
fn same_atoms(step: u64, fa: &DumpFrame, fb: &DumpFrame, names: [&str; 2]) -> Result<(), String> {
    if fa.rows.len() != fb.rows.len() {
        return Err(format!(
            "step {step}: {} atoms in the {} against {} in the {}",
            fa.rows.len(),
            names[0],
            fb.rows.len(),
            names[1]
        ));
    }
    if fa.rows.is_empty() {
        return Err(format!("step {step}: no atoms to compare"));
    }
    if let (Some(ia), Some(ib)) = (fa.column("id"), fb.column("id")) {
        if fa
            .rows
            .iter()
            .zip(&fb.rows)
            .any(|(ra, rb)| ra[ia] != rb[ib])
        {
            return Err(format!("step {step}: the atom ids differ"));
        }
    }
    Ok(())
}

/// Field `FIELDS[fi]` of one step: a column either dump lacks is an error
/// once per dump and field (`missing` remembers which were reported), a
/// NaN or infinite value an error naming the atom; else its differences
/// join `c.fields` and `c.worst`.
fn compare_field(
    c: &mut Comparison,
    step: u64,
    frames: [&DumpFrame; 2],
    fi: usize,
    names: [&str; 2],
    missing: &mut Vec<(usize, usize)>,
) {
    let [fa, fb] = frames;
    let (na, nb) = FIELDS[fi];
    let (ka, kb) = (fa.column(na), fb.column(nb));
    for (side, (k, name)) in [(ka, na), (kb, nb)].into_iter().enumerate() {
        if k.is_none() && !missing.contains(&(side, fi)) {
            missing.push((side, fi));
            c.errors.push(format!(
                "step {step}: the {} has no field `{name}`",
                names[side]
            ));
        }
    }
    let (Some(ka), Some(kb)) = (ka, kb) else {
        return;
    };
    let what = |_: usize| format!("field `{}`", FIELDS[fi].0);
    if !all_finite(c, step, frames, [ka, kb], names, what) {
        return;
    }
    let d = field_diff(step, fa, fb, (ka, kb), fi);
    c.worst = c.worst.max(d.max_rel);
    c.fields.push(d);
}

/// The differences of field `FIELDS[fi]` (columns `ka` of `fa`, `kb` of
/// `fb`), relative to the largest norm of its vector in `fa`.
fn field_diff(
    step: u64,
    fa: &DumpFrame,
    fb: &DumpFrame,
    (ka, kb): (usize, usize),
    fi: usize,
) -> FieldDiff {
    let scale = vector_scale(fa, &FIELDS[fi / 3 * 3..fi / 3 * 3 + 3]);
    let n = fa.rows.len().max(1) as f64;
    let mut max_abs: f64 = 0.0;
    let mut sq = 0.0;
    for (ra, rb) in fa.rows.iter().zip(&fb.rows) {
        let d = (ra[ka] - rb[kb]).abs();
        max_abs = max_abs.max(d);
        sq += d * d;
    }
    let max_rel = if scale.is_finite() && scale > 0.0 {
        max_abs / scale
    } else {
        max_abs
    };
    FieldDiff {
        step,
        field: FIELDS[fi].0.to_string(),
        max_abs,
        rms: (sq / n).sqrt(),
        max_rel,
    }
}

/// An error not yet in `c.errors` joins it (a problem of every frame is
/// reported once).
fn push_once(c: &mut Comparison, e: String) {
    if !c.errors.contains(&e) {
        c.errors.push(e);
    }
}

/// Errors, in `c`, for the first NaN or infinite value of column
/// `cols[side]` in each frame, naming it by `what(side)` and the atom by
/// its dump's own id column (the ids agree row by row, but the columns may
/// stand in another order); whether every value is finite.
fn all_finite(
    c: &mut Comparison,
    step: u64,
    frames: [&DumpFrame; 2],
    cols: [usize; 2],
    names: [&str; 2],
    what: impl Fn(usize) -> String,
) -> bool {
    let mut finite = true;
    for side in 0..2 {
        let k = cols[side];
        if let Some(r) = frames[side].rows.iter().find(|r| !r[k].is_finite()) {
            finite = false;
            let id = frames[side].column("id").map_or(f64::NAN, |i| r[i]);
            c.errors.push(format!(
                "step {step}: {} of atom id {} is {} in the {}",
                what(side),
                id,
                r[k],
                names[side]
            ));
        }
    }
    finite
}

/// The damage columns of both frames, found by `rule`; `None` when neither
/// has one, or, with an error in `c`, when `rule` names a column neither
/// has, a frame has two candidates, or only one frame has a column.
fn damage_pair(
    c: &mut Comparison,
    frames: [&DumpFrame; 2],
    rule: &Damage,
    names: [&str; 2],
) -> Option<(usize, usize)> {
    if let Damage::Column(name) = rule {
        if frames.iter().all(|f| f.column(name).is_none()) {
            push_once(c, format!("neither dump has the damage column `{name}`"));
            return None;
        }
    }
    let mut cols = [None, None];
    for side in 0..2 {
        match damage_col(frames[side], rule) {
            Ok(k) => cols[side] = k,
            Err(e) => {
                push_once(c, format!("the {} {e}", names[side]));
                return None;
            }
        }
    }
    match cols {
        [Some(da), Some(db)] => Some((da, db)),
        [None, None] => None,
        [Some(k), None] | [None, Some(k)] => {
            let (has, lacks) = if cols[0].is_some() { (0, 1) } else { (1, 0) };
            let wanted = match rule {
                Damage::Column(name) => format!("`{name}` or one of {}", DAMAGE_COLUMNS.join(", ")),
                _ => format!("one of {}", DAMAGE_COLUMNS.join(", ")),
            };
            push_once(
                c,
                format!(
                    "the {} has no damage column ({wanted}) but the {} has `{}`",
                    names[lacks], names[has], frames[has].columns[k]
                ),
            );
            None
        }
    }
}

/// The damage of one step, each dump's column found by `rule`: a column
/// one dump lacks while the other has one, two candidate columns, or a NaN
/// or infinite damage is an error (naming the dump, the columns, the atom);
/// the ids damaged in one dump only join `c.damage_mismatch`. Nothing when
/// neither dump has a damage column (and `rule` names none).
fn compare_damage(
    c: &mut Comparison,
    step: u64,
    frames: [&DumpFrame; 2],
    rule: &Damage,
    names: [&str; 2],
) {
    let [fa, fb] = frames;
    let Some((da, db)) = damage_pair(c, frames, rule, names) else {
        return;
    };
    if c.damage_columns.is_none() {
        c.damage_columns = Some([fa.columns[da].clone(), fb.columns[db].clone()]);
    }
    let what = |side: usize| format!("the damage `{}`", frames[side].columns[[da, db][side]]);
    let finite = all_finite(c, step, frames, [da, db], names, what);
    let Some(ia) = fa.column("id") else {
        push_once(c, format!("the {} has no `id` column", names[0]));
        return;
    };
    if !finite {
        return;
    }
    let ids: Vec<u64> = fa
        .rows
        .iter()
        .zip(&fb.rows)
        .filter(|(ra, rb)| (ra[da] > 0.0) != (rb[db] > 0.0))
        .map(|(ra, _)| ra[ia] as u64)
        .collect();
    if !ids.is_empty() {
        c.damage_mismatch.push((step, ids));
    }
}
