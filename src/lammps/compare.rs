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
    /// Problems that make the dumps incomparable (atom counts, ids).
    pub errors: Vec<String>,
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

fn damage_col(f: &DumpFrame) -> Option<usize> {
    f.columns
        .iter()
        .position(|c| c == "c_damage" || c.starts_with("c_d"))
}

/// Compares the frames the two dumps share, field by field: every field of
/// [`FIELDS`] must be in both dumps (see [`compare_fields`]).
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

/// Compares the frames the two dumps share, field by field.
///
/// `fields` names the fields compared (names of [`FIELDS`]); `None` means
/// all of [`FIELDS`]. A compared field that either dump lacks, a value of
/// a compared field (or of the damage) that is NaN or infinite, a step
/// whose atom counts or ids differ, and comparing nothing (no shared step,
/// no field, no atom) are each an entry of [`Comparison::errors`], which
/// name the dump (by `names`), the field, the step and the atom id.
pub fn compare_fields(
    a: &BTreeMap<u64, DumpFrame>,
    b: &BTreeMap<u64, DumpFrame>,
    fields: Option<&[&str]>,
    names: [&str; 2],
) -> Comparison {
    let mut c = Comparison {
        steps: Vec::new(),
        fields: Vec::new(),
        damage_mismatch: Vec::new(),
        worst: 0.0,
        errors: Vec::new(),
    };
    let wanted: Vec<usize> = match fields {
        None => (0..FIELDS.len()).collect(),
        Some(list) => list
            .iter()
            .filter_map(|n| FIELDS.iter().position(|(f, _)| f == n))
            .collect(),
    };
    if wanted.is_empty() {
        c.errors.push("no field to compare".into());
        return c;
    }
    // A missing column is reported once per dump and field, at the first
    // step that lacks it.
    let mut missing: Vec<(usize, usize)> = Vec::new();
    for (step, fa) in a {
        let Some(fb) = b.get(step) else { continue };
        if let Err(e) = same_atoms(*step, fa, fb, names) {
            c.errors.push(e);
            continue;
        }
        c.steps.push(*step);
        for &fi in &wanted {
            compare_field(&mut c, *step, [fa, fb], fi, names, &mut missing);
        }
        compare_damage(&mut c, *step, fa, fb, names);
    }
    if c.steps.is_empty() && c.errors.is_empty() {
        c.errors.push("the dumps share no timestep".into());
    }
    if c.fields.is_empty() && c.errors.is_empty() {
        c.errors.push("no field was compared".into());
    }
    c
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
    // Atoms are named by each dump's own id column (the ids agree row by
    // row, but the columns may stand in another order).
    let mut finite = true;
    for (side, (rows, k)) in [(&fa.rows, ka), (&fb.rows, kb)].into_iter().enumerate() {
        if let Some(r) = rows.iter().find(|r| !r[k].is_finite()) {
            finite = false;
            let id_col = [fa, fb][side].column("id");
            c.errors.push(format!(
                "step {step}: field `{}` of atom id {} is {} in the {}",
                FIELDS[fi].0,
                id_col.map_or(f64::NAN, |i| r[i]),
                r[k],
                names[side]
            ));
        }
    }
    if !finite {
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

/// The damage of one step, when both dumps have a damage column and the
/// first an id: a NaN or infinite damage is an error naming the atom;
/// the ids damaged in one dump only join `c.damage_mismatch`.
fn compare_damage(c: &mut Comparison, step: u64, fa: &DumpFrame, fb: &DumpFrame, names: [&str; 2]) {
    let (Some(da), Some(db), Some(ia)) = (damage_col(fa), damage_col(fb), fa.column("id")) else {
        return;
    };
    for (side, (rows, k)) in [(&fa.rows, da), (&fb.rows, db)].into_iter().enumerate() {
        if let Some(r) = rows.iter().find(|r| !r[k].is_finite()) {
            let id = [fa, fb][side].column("id").map_or(f64::NAN, |i| r[i]);
            c.errors.push(format!(
                "step {step}: the damage `{}` of atom id {} is {} in the {}",
                [fa, fb][side].columns[k],
                id,
                r[k],
                names[side]
            ));
        }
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
