//! The reduced-precision mode (`run.precision = "f32"`) against f64:
//! its error on the analytic cases (against theory) and on the LAMMPS
//! cases (against LAMMPS's committed dumps, which CI checks live), its
//! effect on a paper scene, and its speed. Writes the section between
//! the `precision` markers of `validation/TRADEOFF.md` (the tradeoff
//! example keeps it) and `validation/precision.json`.
//!
//! Run: `cargo run --release --example precision` (about 3 minutes).

use perinet::analytic::{self, Knobs, Measurement};
use perinet::lammps::compare::compare_fields;
use perinet::lammps::dump::{read_dump, DumpFrame};
use perinet::run::{run_scene, RunOptions};
use perinet::scene::{Precision, Scene};
use serde::Serialize;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The markers of the section in TRADEOFF.md.
const BEGIN: &str = "<!-- precision:begin -->";
const END: &str = "<!-- precision:end -->";

#[derive(Serialize)]
struct Analytic {
    case: String,
    error_f64: f64,
    error_f32: f64,
    wall_f64_s: f64,
    wall_f32_s: f64,
}

#[derive(Serialize)]
struct Lammps {
    case: String,
    /// Max-norm relative difference against LAMMPS (or why not run).
    f64_vs_lammps: f64,
    /// Worst over the frames, per vector: position, velocity, force.
    f32_vs_lammps: [f64; 3],
    f32_vs_f64: f64,
    /// Nodes damaged in one and not the other, summed over frames.
    damage_mismatch_f64: usize,
    damage_mismatch_f32: usize,
    tolerance: f64,
    note: String,
}

#[derive(Serialize)]
struct Speed {
    scene: String,
    steps: u64,
    threads: usize,
    /// Wall seconds of each run, in the order run (f64 and f32 alternated).
    f64_s: Vec<f64>,
    f32_s: Vec<f64>,
}

#[derive(Serialize)]
struct Paper {
    scene: String,
    broken_f64: u64,
    broken_f32: u64,
    residual_ratio_f64: f64,
    residual_ratio_f32: f64,
    last_frame_f32_vs_f64: f64,
}

fn with_precision(scene: &Scene, p: Precision) -> Scene {
    let mut s = scene.clone();
    s.run.precision = p;
    s
}

/// Runs `scene` into `out` on `threads` threads; the summary.
fn run_in(scene: &Scene, out: &Path, threads: usize, steps: Option<u64>) -> serde_json::Value {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("a thread pool");
    pool.install(|| {
        run_scene(
            scene,
            &RunOptions {
                out: out.to_path_buf(),
                force: true,
                steps,
                ..Default::default()
            },
        )
    })
    .unwrap_or_else(|e| panic!("{}: {e}", scene.name));
    let text = std::fs::read_to_string(out.join("summary.json")).expect("summary.json");
    serde_json::from_str(&text).expect("summary.json parses")
}

fn analytic_cases() -> perinet::Result<Vec<Analytic>> {
    type Measure = fn(&Knobs) -> perinet::Result<Measurement>;
    let cases: [(&str, Measure); 3] = [
        ("wave_1d", analytic::measure_wave_1d),
        ("wave_3d", analytic::measure_wave_3d),
        ("fracture", analytic::measure_fracture),
    ];
    let mut out = Vec::new();
    for (case, f) in cases {
        let a = f(&Knobs::default())?;
        let b = f(&Knobs {
            precision: Precision::F32,
            ..Knobs::default()
        })?;
        eprintln!("{case}: error f64 {:.4e}, f32 {:.4e}", a.error, b.error);
        out.push(Analytic {
            case: case.into(),
            error_f64: a.error,
            error_f32: b.error,
            wall_f64_s: a.wall_s,
            wall_f32_s: b.wall_s,
        });
    }
    Ok(out)
}

/// One LAMMPS case: perinet in f64 and in f32 against the committed
/// LAMMPS dump.
fn lammps_case(root: &Path, work: &Path, name: &str) -> perinet::Result<Lammps> {
    let dir = root.join("lammps_inputs").join(name);
    let scene = perinet::lammps::import::case_scene(&dir, &work.join(name).join("import"))?;
    let text = std::fs::read_to_string(dir.join("scene.toml")).unwrap_or_default();
    let deck = std::fs::read_to_string(dir.join("in.lammps")).unwrap_or_default();
    let fields = perinet::validate::deck_fields(&deck);
    let theirs = read_dump(
        &root
            .join("validation/reference")
            .join(name)
            .join("dump.lammpstrj"),
    )?;
    let mut row = Lammps {
        case: name.into(),
        f64_vs_lammps: f64::NAN,
        f32_vs_lammps: [f64::NAN; 3],
        f32_vs_f64: f64::NAN,
        damage_mismatch_f64: 0,
        damage_mismatch_f32: 0,
        tolerance: perinet::validate::case_tolerance(&text),
        note: String::new(),
    };
    if scene.bonds.critical_stretch_alpha != 0.0 {
        row.note = "f32 refused (the alpha rule is f64 only)".into();
        return Ok(row);
    }
    let mut dumps = Vec::new();
    for p in [Precision::F64, Precision::F32] {
        let out = work.join(name).join(format!("{p:?}"));
        run_in(&with_precision(&scene, p), &out, 2, None);
        dumps.push(read_dump(&out.join("dump.lammpstrj"))?);
    }
    let cmp = |a, b, what| {
        let c = compare_fields(a, b, Some(&fields), what);
        let worst = if c.errors.is_empty() && !c.steps.is_empty() {
            c.worst
        } else {
            f64::NAN
        };
        let mismatch = c.damage_mismatch.iter().map(|(_, ids)| ids.len()).sum();
        // The worst of the position, velocity and force columns.
        let group = |cols: [&str; 3]| {
            c.fields
                .iter()
                .filter(|d| cols.contains(&d.field.as_str()))
                .map(|d| d.max_rel)
                .fold(f64::NAN, f64::max)
        };
        let groups = [["x", "y", "z"], ["vx", "vy", "vz"], ["fx", "fy", "fz"]].map(group);
        (worst, mismatch, groups)
    };
    let (w64, m64, _) = cmp(&theirs, &dumps[0], ["LAMMPS", "f64"]);
    let (_, m32, g32) = cmp(&theirs, &dumps[1], ["LAMMPS", "f32"]);
    (row.f64_vs_lammps, row.damage_mismatch_f64) = (w64, m64);
    (row.f32_vs_lammps, row.damage_mismatch_f32) = (g32, m32);
    row.f32_vs_f64 = cmp(&dumps[0], &dumps[1], ["f64", "f32"]).0;
    eprintln!(
        "{name}: f64 {:.3e}, f32 {:?} (damage mismatches {} / {})",
        row.f64_vs_lammps, row.f32_vs_lammps, row.damage_mismatch_f64, row.damage_mismatch_f32
    );
    Ok(row)
}

/// A paper scene in f64 and f32: bonds broken, the energy ledger, and the
/// last dump frame of one against the other.
fn paper(root: &Path, work: &Path, file: &str) -> perinet::Result<Paper> {
    let scene = Scene::from_file(&root.join("scenes").join(file), &[])?;
    let mut sums = Vec::new();
    let mut dumps = Vec::new();
    for p in [Precision::F64, Precision::F32] {
        let out = work.join("paper").join(format!("{p:?}"));
        sums.push(run_in(&with_precision(&scene, p), &out, 2, None));
        dumps.push(read_dump(&out.join("dump.lammpstrj"))?);
    }
    // The final frames, keyed alike: with the adaptive step the two runs
    // end at different step numbers.
    let last = |d: &BTreeMap<u64, DumpFrame>| -> BTreeMap<u64, DumpFrame> {
        d.values()
            .next_back()
            .map(|v| (0, v.clone()))
            .into_iter()
            .collect()
    };
    let c = compare_fields(&last(&dumps[0]), &last(&dumps[1]), None, ["f64", "f32"]);
    let num = |v: &serde_json::Value, k: &str| v[k].as_f64().unwrap_or(f64::NAN);
    Ok(Paper {
        scene: file.into(),
        broken_f64: sums[0]["broken_bonds"].as_u64().unwrap_or(0),
        broken_f32: sums[1]["broken_bonds"].as_u64().unwrap_or(0),
        residual_ratio_f64: num(&sums[0], "residual_ratio"),
        residual_ratio_f32: num(&sums[1], "residual_ratio"),
        last_frame_f32_vs_f64: if c.errors.is_empty() {
            c.worst
        } else {
            f64::NAN
        },
    })
}

/// Wall times of `file` over `steps` steps, f64 and f32 alternated, twice.
fn speed(
    root: &Path,
    work: &Path,
    file: &str,
    steps: u64,
    threads: usize,
) -> perinet::Result<Speed> {
    let scene = Scene::from_file(&root.join(file), &[])?;
    let mut s = Speed {
        scene: file.into(),
        steps,
        threads,
        f64_s: Vec::new(),
        f32_s: Vec::new(),
    };
    for _ in 0..2 {
        for p in [Precision::F64, Precision::F32] {
            let out = work.join("speed").join(format!("{p:?}"));
            let sum = run_in(&with_precision(&scene, p), &out, threads, Some(steps));
            let wall = sum["wall_seconds"].as_f64().unwrap_or(f64::NAN);
            match p {
                Precision::F64 => s.f64_s.push(wall),
                Precision::F32 => s.f32_s.push(wall),
            }
        }
    }
    eprintln!(
        "{file} {threads} threads: f64 {:?} s, f32 {:?} s",
        s.f64_s, s.f32_s
    );
    Ok(s)
}

fn e(x: f64) -> String {
    if x.is_nan() {
        "—".into()
    } else {
        format!("{x:.2e}")
    }
}

fn min(v: &[f64]) -> f64 {
    v.iter().copied().fold(f64::INFINITY, f64::min)
}

fn markdown(a: &[Analytic], l: &[Lammps], p: &[Paper], s: &[Speed], total_s: f64) -> String {
    let mut md = String::new();
    let _ = writeln!(
        md,
        "{BEGIN}\n## Reduced precision (`run.precision = \"f32\"`)\n"
    );
    let _ = writeln!(md, "Generated by `cargo run --release --example precision` ({total_s:.0} s; it writes this section and `validation/precision.json`; the tradeoff example keeps it). What f32 does: each bond vector is taken in f64 and rounded to f32; length, stretch and force factor are computed in f32 from the bond parameters rounded to f32, eight bonds at a time; forces and energies are summed in f64 (src/forces/bond_f32.rs). Contact and van der Waals stay in f64. f64 stays the default and its bits are unchanged.\n");
    md.push_str("### Analytic cases: error against theory\n\n| case | f64 | f32 | wall f64 s | wall f32 s |\n|---|---|---|---|---|\n");
    for r in a {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {:.3} | {:.3} |",
            r.case,
            e(r.error_f64),
            e(r.error_f32),
            r.wall_f64_s,
            r.wall_f32_s
        );
    }
    md.push_str("\n### LAMMPS cases: max-norm relative difference against LAMMPS's committed dumps (2 threads)\n\nThe worst over the dumped frames of max_i |a_i − b_i| / max_i ‖A_i‖ per column, A the LAMMPS vector (src/lammps/compare.rs); for f32, the worst of the position, velocity and force columns separately. A force that is round-off in f64 (a body at rest or in rigid motion) is f32's round-off in f32, which the force column then shows at order 1.\n\n| case | tolerance | f64 vs LAMMPS | f32 vs LAMMPS: x / v / f | f32 vs f64 | damage mismatches f64 / f32 | note |\n|---|---|---|---|---|---|---|\n");
    for r in l {
        let [x, v, f] = r.f32_vs_lammps.map(e);
        let _ = writeln!(
            md,
            "| {} | {} | {} | {x} / {v} / {f} | {} | {} / {} | {} |",
            r.case,
            e(r.tolerance),
            e(r.f64_vs_lammps),
            e(r.f32_vs_f64),
            r.damage_mismatch_f64,
            r.damage_mismatch_f32,
            r.note
        );
    }
    md.push_str("\n### A paper scene, whole run (2 threads)\n\nOnce bonds break, which bond breaks first and when depends on round-off (as it does on dt, TRADEOFF above), so the two runs part ways after the first breaks: the final frames differ at order 1 where the fracture paths differ. The ledger residual is the energy check of each run.\n\n| scene | broken f64 | broken f32 | ledger residual ratio f64 | f32 | final frame, f32 vs f64 |\n|---|---|---|---|---|---|\n");
    for r in p {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} | {} |",
            r.scene,
            r.broken_f64,
            r.broken_f32,
            e(r.residual_ratio_f64),
            e(r.residual_ratio_f32),
            e(r.last_frame_f32_vs_f64)
        );
    }
    md.push_str("\n### Speed (wall seconds of `perinet run`, f64 and f32 alternated, two runs each; the best of each)\n\n| scene | steps | threads | f64 s | f32 s | f64/f32 |\n|---|---|---|---|---|---|\n");
    for r in s {
        let (a, b) = (min(&r.f64_s), min(&r.f32_s));
        let _ = writeln!(
            md,
            "| {} | {} | {} | {:.3} | {:.3} | {:.2} |",
            r.scene,
            r.steps,
            r.threads,
            a,
            b,
            a / b
        );
    }
    let _ = writeln!(md, "\n{END}");
    md
}

/// TRADEOFF.md with its precision section replaced by `section` (added
/// at the end when it has none).
fn splice(old: &str, section: &str) -> String {
    match (old.find(BEGIN), old.find(END)) {
        (Some(b), Some(e)) if b < e => {
            format!(
                "{}{}{}",
                &old[..b],
                section.trim_end(),
                &old[e + END.len()..]
            )
        }
        _ => format!("{}\n{}", old.trim_end(), section),
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let t0 = std::time::Instant::now();
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let work = root.join("target/precision");
    let a = analytic_cases()?;
    let mut l = Vec::new();
    for name in perinet::validate::case_names(&root)? {
        l.push(lammps_case(&root, &work, &name)?);
    }
    let p = vec![paper(&root, &work, "test1_stretch.toml")?];
    let mut s = Vec::new();
    for threads in [1, 2] {
        s.push(speed(&root, &work, "scenes/block41.toml", 200, threads)?);
        s.push(speed(
            &root,
            &work,
            "scenes/test1_stretch_vdw.toml",
            1000,
            threads,
        )?);
    }
    let md = markdown(&a, &l, &p, &s, t0.elapsed().as_secs_f64());
    let path = root.join("validation/TRADEOFF.md");
    let old = std::fs::read_to_string(&path)?;
    let json = serde_json::json!({ "analytic": a, "lammps": l, "paper": p, "speed": s });
    let text = serde_json::to_string_pretty(&json)?;
    for (file, body) in [
        (path, splice(&old, &md)),
        (root.join("validation/precision.json"), text),
    ] {
        perinet::output::write_atomic(&file, |w| w.write_all(body.as_bytes()))?;
    }
    eprintln!("wrote validation/TRADEOFF.md (precision section), validation/precision.json");
    Ok(())
}
