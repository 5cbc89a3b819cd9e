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

/// Compares the frames the two dumps share, field by field.
pub fn compare(a: &BTreeMap<u64, DumpFrame>, b: &BTreeMap<u64, DumpFrame>) -> Comparison {
    let mut c = Comparison {
        steps: Vec::new(),
        fields: Vec::new(),
        damage_mismatch: Vec::new(),
        worst: 0.0,
        errors: Vec::new(),
    };
    for (step, fa) in a {
        let Some(fb) = b.get(step) else { continue };
        if fa.rows.len() != fb.rows.len() {
            c.errors.push(format!(
                "step {step}: {} atoms against {}",
                fa.rows.len(),
                fb.rows.len()
            ));
            continue;
        }
        let (ia, ib) = (fa.column("id"), fb.column("id"));
        if let (Some(ia), Some(ib)) = (ia, ib) {
            if fa
                .rows
                .iter()
                .zip(&fb.rows)
                .any(|(ra, rb)| ra[ia] != rb[ib])
            {
                c.errors.push(format!("step {step}: the atom ids differ"));
                continue;
            }
        }
        c.steps.push(*step);
        for (fi, (na, nb)) in FIELDS.iter().enumerate() {
            let (Some(ka), Some(kb)) = (fa.column(na), fb.column(nb)) else {
                continue;
            };
            let scale = vector_scale(fa, &FIELDS[fi / 3 * 3..fi / 3 * 3 + 3]);
            let n = fa.rows.len().max(1) as f64;
            let mut max_abs: f64 = 0.0;
            let mut sq = 0.0;
            for (ra, rb) in fa.rows.iter().zip(&fb.rows) {
                let d = (ra[ka] - rb[kb]).abs();
                max_abs = max_abs.max(d);
                sq += d * d;
            }
            let max_rel = if scale > 0.0 {
                max_abs / scale
            } else {
                max_abs
            };
            c.worst = c.worst.max(max_rel);
            c.fields.push(FieldDiff {
                step: *step,
                field: na.to_string(),
                max_abs,
                rms: (sq / n).sqrt(),
                max_rel,
            });
        }
        if let (Some(da), Some(db), Some(ia)) = (damage_col(fa), damage_col(fb), ia) {
            let ids: Vec<u64> = fa
                .rows
                .iter()
                .zip(&fb.rows)
                .filter(|(ra, rb)| (ra[da] > 0.0) != (rb[db] > 0.0))
                .map(|(ra, _)| ra[ia] as u64)
                .collect();
            if !ids.is_empty() {
                c.damage_mismatch.push((*step, ids));
            }
        }
    }
    if c.steps.is_empty() && c.errors.is_empty() {
        c.errors.push("the dumps share no timestep".into());
    }
    c
}
