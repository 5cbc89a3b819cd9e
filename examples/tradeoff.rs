//! The speed–accuracy sweep (issue 6, item 5): runs every setting of the
//! knobs a user turns, measures its error and wall time, and writes
//! `validation/TRADEOFF.md`, `validation/tradeoff.png` and
//! `validation/tradeoff.json`.
//!
//! `cargo run --release --example tradeoff` (from anywhere: paths are those
//! of the repository; `RAYON_NUM_THREADS` sets the thread count, which the
//! report records).
//!
//! Cases (the metrics are stated in full in TRADEOFF.md, from
//! [`case_doc`]):
//! - `test1`: `scenes/test1_stretch.toml` (contact on) over the first
//!   [`TEST1_NS`] ns, against a reference run at `run.safety_factor` =
//!   [`TEST1_REF_SAFETY`]: elastic-window errors of the strain energy and
//!   the grip reactions, and the error of the fracture onset time;
//! - `test1_vdw`: `scenes/test1_stretch_vdw.toml` over [`VDW_NS`] ns
//!   against a reference at `vdw.cutoff_factor` = [`VDW_REF_CUTOFF`] and
//!   safety [`VDW_REF_SAFETY`]: the initial force field and the series;
//! - `test1_m`: `bonds.horizon_factor` on Test 1, a change of the model, so
//!   its "error" is the difference from the default m = 3 model's
//!   reference;
//! - the analytic cases of `perinet::verify::analytic` (wave speed in 1-D and 3-D,
//!   homogeneous fracture), over horizon factor, spacing and safety factor.

use perinet::input::scene::{preset, Scene};
use perinet::sim::Simulation;
use perinet::verify::analytic::{self, Knobs, Measurement};
use serde::{Deserialize, Serialize};
use std::path::Path;
use std::time::Instant;

/// Simulated time of the Test 1 runs, ns (the first bond breaks at about
/// 1.6 ns, the grip force falls from about 1.75 ns).
const TEST1_NS: f64 = 1.8;
/// End of the elastic window of Test 1 (no bond broken yet), ns.
const TEST1_ELASTIC_NS: f64 = 1.5;
/// Broken bonds that mark the fracture onset of Test 1.
const ONSET_BONDS: usize = 10;
/// Simulated time of the Test 1 van der Waals runs, ns (about 4× the cost
/// per step of Test 1 without van der Waals; bonds break from 0.02 ns on).
const VDW_NS: f64 = 0.8;
/// Time between samples of the membrane series, ns.
const SAMPLE_NS: f64 = 0.01;
/// Width of the bins over which the grip reactions are averaged, ns.
const BIN_NS: f64 = 0.05;
/// Safety factor of the Test 1 reference run.
const TEST1_REF_SAFETY: f64 = 0.05;
/// Cutoff factor (× σ) of the van der Waals reference run.
const VDW_REF_CUTOFF: f64 = 5.0;
/// Safety factor of the van der Waals reference run.
const VDW_REF_SAFETY: f64 = 0.175;
/// Safety factor of the perturbed run that measures how far two runs that
/// differ by a negligible change (dt 1.4 % smaller than the default) drift
/// apart: the noise floor of a metric.
const PERTURBED_SAFETY: f64 = 0.69;
/// Timed repeats of each membrane setting (the wall time is the smallest;
/// one since the adaptive time step made the van der Waals runs 5-10×
/// longer: the timing-noise line then compares distinct runs).
const REPEATS: usize = 1;

/// One measured setting.
/// JSON writes NaN as null: read null back as NaN.
fn nan_f64<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}

/// As [`nan_f64`] for the parts of an error.
fn nan_parts<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Vec<(String, f64)>, D::Error> {
    let v = Vec::<(String, Option<f64>)>::deserialize(d)?;
    Ok(v.into_iter()
        .map(|(n, x)| (n, x.unwrap_or(f64::NAN)))
        .collect())
}

#[derive(Clone, Debug, Serialize, Deserialize)]
struct Point {
    /// Case (`test1`, `test1_vdw`, `test1_m`, `wave_1d`, ...).
    case: String,
    /// The knob varied (`safety_factor`, `skin_nm`, `preset`, ...).
    knob: String,
    /// Its value (or the preset's name).
    setting: String,
    /// The `--set` overrides of a membrane run (empty for analytic cases).
    sets: Vec<String>,
    /// Relative error (dimensionless; see the case's metric).
    #[serde(deserialize_with = "nan_f64")]
    error: f64,
    /// Parts of the error (name, relative error); `error` is their largest.
    #[serde(deserialize_with = "nan_parts")]
    parts: Vec<(String, f64)>,
    /// Relative L2 difference of the raw series over the whole run,
    /// fracture included (membrane cases; not part of `error`).
    #[serde(deserialize_with = "nan_f64")]
    whole_run: f64,
    /// Wall time, s (the smallest of the repeats).
    #[serde(deserialize_with = "nan_f64")]
    wall_s: f64,
    /// Steps.
    steps: u64,
    /// Nodes.
    nodes: usize,
    /// Directed bond entries.
    bond_entries: usize,
    /// Pair-list builds (0 without pair terms).
    list_builds: u64,
    /// Largest |difference| of the sampled series from the run with default
    /// settings (0: identical; skin runs show the lists are exact), or NaN.
    #[serde(deserialize_with = "nan_f64")]
    vs_default: f64,
    /// On the Pareto front of its case (no other point is both cheaper and
    /// more accurate).
    pareto: bool,
}

/// What a membrane run records.
#[derive(Clone, Debug, PartialEq)]
struct Series {
    /// Sample times, ns.
    t: Vec<f64>,
    /// `right` grip reaction R_x, nN, at the sample times.
    right: Vec<f64>,
    /// `left` grip reaction R_x, nN.
    left: Vec<f64>,
    /// Bond strain energy, aJ.
    strain: Vec<f64>,
    /// Time of the first step with at least [`ONSET_BONDS`] broken bonds, ns.
    onset_ns: Option<f64>,
    /// Force densities of the initial evaluation, nN/nm³, flattened.
    force0: Vec<f64>,
}

/// Cost figures of one run.
struct Cost {
    wall_s: f64,
    steps: u64,
    nodes: usize,
    bond_entries: usize,
    list_builds: u64,
}

/// Runs a membrane scene for `duration_ns` with `sets`, sampling the grip
/// reactions and the strain energy every [`SAMPLE_NS`] (linear
/// interpolation between the two steps around each sample time, the only
/// steps that compute energies). The wall time covers building the network,
/// the model and the simulation, and the steps; not file output, nor the
/// broken-bond count taken after each step for the onset time.
fn run_series(path: &str, sets: &[String], duration_ns: f64) -> perinet::Result<(Series, Cost)> {
    let scene = Scene::from_file(Path::new(path), sets)?;
    let t0 = Instant::now();
    let mut sim = Simulation::from_scene(&scene)?;
    let find = |name: &str| {
        sim.bcs()
            .constraints
            .iter()
            .position(|c| c.name == name)
            .expect("Test 1 has `right` and `left` grips")
    };
    let (ir, il) = (find("right"), find("left"));
    let pick = |e: &perinet::sim::Energies| [e.reactions[ir].x, e.reactions[il].x, e.strain];
    let force0: Vec<f64> = sim
        .state()
        .force
        .iter()
        .flat_map(|f| [f.x, f.y, f.z])
        .collect();
    let dt = sim.dt();
    let samples = (duration_ns / SAMPLE_NS).round() as usize;
    let mut v: [Vec<f64>; 3] = Default::default();
    let mut times = Vec::with_capacity(samples);
    let mut excluded = std::time::Duration::ZERO;
    let e0 = sim.refresh_energies();
    let mut prev = (0.0, pick(&e0));
    let mut onset_ns = None;
    let mut k = 1;
    while k <= samples {
        let tk = k as f64 * SAMPLE_NS;
        let t_next = (sim.state().step + 1) as f64 * dt;
        let e = sim.step(t_next >= tk - dt)?;
        if onset_ns.is_none() {
            let c0 = Instant::now();
            if sim.broken_count() >= ONSET_BONDS {
                onset_ns = Some(sim.time());
            }
            excluded += c0.elapsed();
        }
        if let Some(e) = e {
            let cur = (e.time, pick(&e));
            while k <= samples && cur.0 >= k as f64 * SAMPLE_NS {
                let t = k as f64 * SAMPLE_NS;
                // Linear interpolation between the steps around t.
                let w = (t - prev.0) / (cur.0 - prev.0);
                for (c, x) in v.iter_mut().enumerate() {
                    x.push(prev.1[c] + w * (cur.1[c] - prev.1[c]));
                }
                times.push(t);
                k += 1;
            }
            prev = cur;
        }
    }
    let wall_s = (t0.elapsed() - excluded).as_secs_f64();
    let cost = Cost {
        wall_s,
        steps: sim.state().step,
        nodes: sim.model().len(),
        bond_entries: sim.model().bond_entries(),
        list_builds: sim.list_builds_per_term().iter().sum(),
    };
    let [right, left, strain] = v;
    Ok((
        Series {
            t: times,
            right,
            left,
            strain,
            onset_ns,
            force0,
        },
        cost,
    ))
}

/// [`run_series`] `repeats` times: the series (checked identical: runs are
/// deterministic) and the smallest wall time.
fn timed(
    path: &str,
    sets: &[String],
    duration_ns: f64,
    repeats: usize,
) -> perinet::Result<(Series, Cost)> {
    let (s, mut c) = run_series(path, sets, duration_ns)?;
    for _ in 1..repeats {
        let (s2, c2) = run_series(path, sets, duration_ns)?;
        assert_eq!(s, s2, "{path} {sets:?}: a repeat gave other results");
        c.wall_s = c.wall_s.min(c2.wall_s);
    }
    Ok((s, c))
}

/// Relative L2 difference ‖x − r‖₂ / ‖r‖₂.
fn rel_l2(x: &[f64], r: &[f64]) -> f64 {
    let num: f64 = x.iter().zip(r).map(|(a, b)| (a - b).powi(2)).sum();
    let den: f64 = r.iter().map(|b| b * b).sum();
    (num / den).sqrt()
}

/// Means over consecutive bins of `n` samples.
fn bins(x: &[f64], n: usize) -> Vec<f64> {
    x.chunks(n)
        .map(|c| c.iter().sum::<f64>() / c.len() as f64)
        .collect()
}

/// Which errors make up a case's error.
#[derive(Clone, Copy, PartialEq)]
enum Metric {
    /// Test 1: strain energy and binned reactions over the elastic window,
    /// and the onset time.
    Elastic,
    /// Test 1 with van der Waals: the initial force field, and strain energy
    /// and binned reactions over the whole run.
    Vdw,
}

/// A run's error against the reference and its parts (name, value): for
/// [`Metric::Elastic`] the error is the strain-energy part (the reactions
/// and the onset time are reported: their noise floor is above every
/// setting's strain error); for [`Metric::Vdw`] the larger of the initial
/// force field's and the strain energy's.
fn error_parts(s: &Series, r: &Series, metric: Metric) -> (f64, Vec<(String, f64)>) {
    let n = match metric {
        Metric::Elastic => {
            s.t.iter()
                .filter(|&&t| t <= TEST1_ELASTIC_NS + 1e-9)
                .count()
        }
        Metric::Vdw => s.t.len(),
    };
    let per_bin = (BIN_NS / SAMPLE_NS).round() as usize;
    let reaction = rel_l2(&bins(&s.right[..n], per_bin), &bins(&r.right[..n], per_bin)).max(
        rel_l2(&bins(&s.left[..n], per_bin), &bins(&r.left[..n], per_bin)),
    );
    let strain = rel_l2(&s.strain[..n], &r.strain[..n]);
    match metric {
        Metric::Elastic => {
            // NaN: fewer than ONSET_BONDS bonds broke in the run.
            let onset = match (s.onset_ns, r.onset_ns) {
                (Some(a), Some(b)) => (a - b).abs() / b,
                _ => f64::NAN,
            };
            (
                strain,
                vec![
                    ("strain".into(), strain),
                    ("reactions".into(), reaction),
                    ("onset".into(), onset),
                ],
            )
        }
        Metric::Vdw => {
            let force0 = rel_l2(&s.force0, &r.force0);
            (
                force0.max(strain),
                vec![
                    ("force0".into(), force0),
                    ("strain".into(), strain),
                    ("reactions".into(), reaction),
                ],
            )
        }
    }
}

/// Relative L2 difference of the raw series over the whole run (largest of
/// the three).
fn whole_run(s: &Series, r: &Series) -> f64 {
    rel_l2(&s.right, &r.right)
        .max(rel_l2(&s.left, &r.left))
        .max(rel_l2(&s.strain, &r.strain))
}

/// Largest absolute difference between two runs' series.
fn max_abs_diff(a: &Series, b: &Series) -> f64 {
    [
        (&a.right, &b.right),
        (&a.left, &b.left),
        (&a.strain, &b.strain),
    ]
    .iter()
    .flat_map(|(x, y)| x.iter().zip(y.iter()).map(|(p, q)| (p - q).abs()))
    .fold(0.0, f64::max)
}

/// One membrane sweep entry: (knob, setting, sets).
type Setting = (&'static str, String, Vec<String>);

/// A membrane point from its run.
#[allow(clippy::too_many_arguments)]
fn membrane_point(
    case: &str,
    knob: &str,
    setting: &str,
    sets: &[String],
    s: &Series,
    c: &Cost,
    reference: &Series,
    default: &Series,
    metric: Metric,
) -> Point {
    let (error, parts) = error_parts(s, reference, metric);
    eprintln!(
        "{case:10} {knob:20} {setting:9} error {error:.3e} ({}) wall {:.3} s  steps {}",
        parts
            .iter()
            .map(|(n, e)| format!("{n} {e:.2e}"))
            .collect::<Vec<_>>()
            .join(", "),
        c.wall_s,
        c.steps
    );
    Point {
        case: case.into(),
        knob: knob.into(),
        setting: setting.into(),
        sets: sets.to_vec(),
        error,
        parts,
        whole_run: whole_run(s, reference),
        wall_s: c.wall_s,
        steps: c.steps,
        nodes: c.nodes,
        bond_entries: c.bond_entries,
        list_builds: c.list_builds,
        vs_default: max_abs_diff(s, default),
        pareto: false,
    }
}

/// Runs each setting of a membrane case against `reference`.
fn membrane_case(
    case: &str,
    path: &str,
    duration_ns: f64,
    settings: &[Setting],
    reference: &Series,
    default: &Series,
    metric: Metric,
) -> perinet::Result<Vec<Point>> {
    let mut pts = Vec::new();
    for (knob, setting, s) in settings {
        let (series, c) = timed(path, s, duration_ns, REPEATS)?;
        pts.push(membrane_point(
            case, knob, setting, s, &series, &c, reference, default, metric,
        ));
    }
    Ok(pts)
}

/// A reference run as a table row (not plotted, not on the front).
fn reference_point(case: &str, setting: &str, s: &[String], c: &Cost) -> Point {
    Point {
        case: case.into(),
        knob: "reference".into(),
        setting: setting.into(),
        sets: s.to_vec(),
        error: 0.0,
        parts: Vec::new(),
        whole_run: 0.0,
        wall_s: c.wall_s,
        steps: c.steps,
        nodes: c.nodes,
        bond_entries: c.bond_entries,
        list_builds: c.list_builds,
        vs_default: f64::NAN,
        pareto: false,
    }
}

/// The noise floor of a metric: the perturbed run (safety
/// [`PERTURBED_SAFETY`]) against the default run, as a table row.
fn floor_point(
    case: &str,
    path: &str,
    duration_ns: f64,
    default: &Series,
    metric: Metric,
) -> perinet::Result<Point> {
    let sets = vec![format!("run.safety_factor={PERTURBED_SAFETY}")];
    let (s, c) = timed(path, &sets, duration_ns, 1)?;
    let mut p = membrane_point(
        case,
        "noise floor",
        &format!("safety {PERTURBED_SAFETY} vs 0.7"),
        &sets,
        &s,
        &c,
        default,
        default,
        metric,
    );
    p.knob = "noise floor".into();
    Ok(p)
}

fn preset_settings() -> Vec<Setting> {
    preset::PRESETS
        .iter()
        .map(|p| {
            (
                "preset",
                p.name.to_string(),
                vec![format!("preset={}", p.name)],
            )
        })
        .collect()
}

fn one(knob: &'static str, value: f64, keys: &[&str]) -> Setting {
    (
        knob,
        format!("{value}"),
        keys.iter().map(|k| format!("{k}={value}")).collect(),
    )
}

fn test1() -> perinet::Result<Vec<Point>> {
    let path = "scenes/test1_stretch.toml";
    let ref_sets = vec![format!("run.safety_factor={TEST1_REF_SAFETY}")];
    let (reference, rc) = timed(path, &ref_sets, TEST1_NS, 1)?;
    let (default, _) = timed(path, &[], TEST1_NS, 1)?;
    let mut settings: Vec<Setting> = Vec::new();
    for s in [1.0, 0.8, 0.7, 0.5, 0.35, 0.25] {
        settings.push(one("run.safety_factor", s, &["run.safety_factor"]));
    }
    for k in [0.5, 1.0, 2.0] {
        settings.push(one("contact.skin_nm", k, &["contact.skin_nm"]));
    }
    settings.extend(preset_settings());
    let mut pts = vec![reference_point(
        "test1",
        &format!("safety {TEST1_REF_SAFETY}"),
        &ref_sets,
        &rc,
    )];
    pts.push(floor_point(
        "test1",
        path,
        TEST1_NS,
        &default,
        Metric::Elastic,
    )?);
    pts.extend(membrane_case(
        "test1",
        path,
        TEST1_NS,
        &settings,
        &reference,
        &default,
        Metric::Elastic,
    )?);
    // The horizon factor changes the model: compared with the m = 3
    // reference (the default model), not with a finer one.
    let msets: Vec<Setting> = [1.0, 2.0, 3.0, 4.0]
        .iter()
        .map(|&m| one("bonds.horizon_factor", m, &["bonds.horizon_factor"]))
        .collect();
    pts.extend(membrane_case(
        "test1_m",
        path,
        TEST1_NS,
        &msets,
        &reference,
        &default,
        Metric::Elastic,
    )?);
    Ok(pts)
}

fn test1_vdw() -> perinet::Result<Vec<Point>> {
    let path = "scenes/test1_stretch_vdw.toml";
    let ref_sets = vec![
        format!("vdw.cutoff_factor={VDW_REF_CUTOFF}"),
        format!("run.safety_factor={VDW_REF_SAFETY}"),
    ];
    let (reference, rc) = timed(path, &ref_sets, VDW_NS, 1)?;
    let (default, _) = timed(path, &[], VDW_NS, 1)?;
    let mut settings: Vec<Setting> = Vec::new();
    for c in [2.0, 2.5, 3.0, 3.5] {
        settings.push(one("vdw.cutoff_factor", c, &["vdw.cutoff_factor"]));
    }
    for k in [0.5, 1.0, 2.0] {
        settings.push(one("skin_nm", k, &["contact.skin_nm", "vdw.skin_nm"]));
    }
    for s in [1.0, 0.8, 0.5, 0.35] {
        settings.push(one("run.safety_factor", s, &["run.safety_factor"]));
    }
    let mut pts = vec![reference_point(
        "test1_vdw",
        &format!("cutoff {VDW_REF_CUTOFF} σ, safety {VDW_REF_SAFETY}"),
        &ref_sets,
        &rc,
    )];
    pts.push(floor_point(
        "test1_vdw",
        path,
        VDW_NS,
        &default,
        Metric::Vdw,
    )?);
    pts.extend(membrane_case(
        "test1_vdw",
        path,
        VDW_NS,
        &settings,
        &reference,
        &default,
        Metric::Vdw,
    )?);
    pts.extend(membrane_case(
        "test1_vdw",
        path,
        VDW_NS,
        &preset_settings(),
        &reference,
        &default,
        Metric::Vdw,
    )?);
    Ok(pts)
}

/// The analytic cases over horizon factor, spacing and safety factor.
fn analytic_cases() -> perinet::Result<Vec<Point>> {
    type Measure = fn(&Knobs) -> perinet::Result<Measurement>;
    let cases: [(&str, Measure, Knobs); 3] = [
        ("wave_1d", analytic::measure_wave_1d, Knobs::default()),
        ("wave_3d", analytic::measure_wave_3d, Knobs::default()),
        ("fracture", analytic::measure_fracture, Knobs::default()),
    ];
    let mut pts = Vec::new();
    for (case, f, base) in cases {
        let mut knobs: Vec<(&str, String, Knobs)> = vec![("default", "-".into(), base)];
        for m in ANALYTIC_M {
            if m != base.horizon_factor {
                knobs.push((
                    "horizon_factor",
                    format!("{m}"),
                    Knobs {
                        horizon_factor: m,
                        ..base
                    },
                ));
            }
        }
        for r in ANALYTIC_SPACING_RATIO {
            knobs.push((
                "spacing_nm",
                format!("{}", base.spacing_nm * r),
                Knobs {
                    spacing_nm: base.spacing_nm * r,
                    ..base
                },
            ));
        }
        for s in ANALYTIC_SAFETY {
            if s != base.safety_factor {
                knobs.push((
                    "safety_factor",
                    format!("{s}"),
                    Knobs {
                        safety_factor: s,
                        ..base
                    },
                ));
            }
        }
        // The presets: only their time step is a knob of these cases.
        for p in &preset::PRESETS {
            knobs.push((
                "preset",
                p.name.to_string(),
                Knobs {
                    safety_factor: p.safety_factor,
                    ..base
                },
            ));
        }
        for (knob, setting, k) in knobs {
            let m = f(&k)?;
            eprintln!(
                "{case:10} {knob:18} {setting:9} error {:.3e}  wall {:.3} s  steps {}",
                m.error, m.wall_s, m.steps
            );
            pts.push(Point {
                case: case.into(),
                knob: knob.into(),
                setting,
                sets: Vec::new(),
                error: m.error,
                parts: Vec::new(),
                whole_run: f64::NAN,
                wall_s: m.wall_s,
                steps: m.steps,
                nodes: m.nodes,
                bond_entries: m.bond_entries,
                list_builds: 0,
                vs_default: f64::NAN,
                pareto: false,
            });
        }
    }
    Ok(pts)
}

/// Horizon factors of the analytic sweep.
const ANALYTIC_M: [f64; 4] = [1.0, 2.0, 3.0, 4.0];
/// Spacings of the analytic sweep over the base spacing.
const ANALYTIC_SPACING_RATIO: [f64; 2] = [2.0, 0.5];
/// Safety factors of the analytic sweep.
const ANALYTIC_SAFETY: [f64; 5] = [1.0, 0.8, 0.5, 0.35, 0.15];

/// Marks the Pareto front of each case: a point is on it when no other
/// point of the case has wall ≤ and error ≤ with one of them strictly.
/// References and the `test1_m` case (a model change) are left out.
fn mark_pareto(pts: &mut [Point]) {
    let eligible =
        |p: &Point| p.knob != "reference" && p.knob != "noise floor" && p.case != "test1_m";
    let snapshot = pts.to_vec();
    for p in pts.iter_mut().filter(|p| eligible(p)) {
        p.pareto = !snapshot
            .iter()
            .filter(|q| eligible(q) && q.case == p.case)
            .any(|q| {
                q.wall_s <= p.wall_s
                    && q.error <= p.error
                    && (q.wall_s < p.wall_s || q.error < p.error)
            });
    }
}

/// Cases in plot order.
const CASES: [&str; 6] = [
    "test1",
    "test1_vdw",
    "test1_m",
    "wave_1d",
    "wave_3d",
    "fracture",
];

/// Smallest error drawn, and the value shown for an error of zero.
const ERROR_FLOOR: f64 = 1e-16;
/// Smallest wall time drawn, s.
const WALL_FLOOR_S: f64 = 1e-5;

/// Decade range [lo, hi] (powers of ten) covering the values.
fn decades(v: impl Iterator<Item = f64>, floor: f64) -> (i32, i32) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for x in v.filter(|x| x.is_finite()) {
        let l = x.max(floor).log10();
        lo = lo.min(l);
        hi = hi.max(l);
    }
    if !lo.is_finite() {
        return (0, 1);
    }
    let (a, b) = (lo.floor() as i32, hi.ceil() as i32);
    (a, if b > a { b } else { a + 1 })
}

/// Panel axes: (case, x decades of wall time, y decades of error).
type Axes = (String, (i32, i32), (i32, i32));

/// The log-log plot, one panel per case in a 2-column grid: error against
/// wall time, settings, Pareto front and presets, each panel titled and
/// its axes labelled (`perinet::io::viz::chart`).
fn plot(path: &Path, pts: &[Point]) -> Result<Vec<Axes>, Box<dyn std::error::Error>> {
    use perinet::io::viz::chart::{write_png, Chart, Mark, Series};
    use plotters::style::RGBColor;
    let cases: Vec<&str> = CASES
        .iter()
        .copied()
        .filter(|c| pts.iter().any(|p| p.case == *c))
        .collect();
    let mut axes = Vec::new();
    let mut charts = Vec::new();
    for case in &cases {
        let mine: Vec<&Point> = pts
            .iter()
            .filter(|p| p.case == *case && p.knob != "reference" && p.knob != "noise floor")
            .collect();
        let xd = decades(mine.iter().map(|p| p.wall_s), WALL_FLOOR_S);
        let yd = decades(mine.iter().map(|p| p.error), ERROR_FLOOR);
        axes.push((case.to_string(), xd, yd));
        let at = |p: &&Point| (p.wall_s.max(WALL_FLOOR_S), p.error.max(ERROR_FLOOR));
        let mut front: Vec<&&Point> = mine.iter().filter(|p| p.pareto).collect();
        front.sort_by(|a, b| a.wall_s.total_cmp(&b.wall_s));
        let mut ch = Chart::new(
            format!("{case}: error against wall time"),
            "wall time (s)",
            "relative error",
        )
        .log_x()
        .log_y()
        .y_range(yd.0 as f64, yd.1 as f64)
        .with(
            Series::line(
                "settings",
                mine.iter().filter(|p| p.error > 0.0).map(at).collect(),
            )
            .mark(Mark::Points)
            .color(RGBColor(90, 90, 230)),
        );
        let zeros: Vec<(f64, f64)> = mine.iter().filter(|p| p.error <= 0.0).map(at).collect();
        if !zeros.is_empty() {
            ch = ch.with(
                Series::line(
                    format!("error exactly 0 (drawn at {ERROR_FLOOR:.0e})"),
                    zeros,
                )
                .mark(Mark::Hollow)
                .color(RGBColor(30, 30, 200)),
            );
        }
        ch = ch
            .with(
                Series::line("Pareto front", front.iter().map(|p| at(p)).collect())
                    .mark(Mark::LinePoints)
                    .color(RGBColor(214, 39, 40)),
            )
            .with(
                Series::line(
                    "presets",
                    mine.iter().filter(|p| p.knob == "preset").map(at).collect(),
                )
                .mark(Mark::Squares)
                .color(RGBColor(0, 150, 0)),
            );
        charts.push(ch);
    }
    write_png(path, &charts, 2, (640, 420))?;
    Ok(axes)
}

fn fmt_e(x: f64) -> String {
    if x == 0.0 {
        "0".into()
    } else if x.is_nan() {
        "–".into()
    } else {
        format!("{x:.2e}")
    }
}

/// Case descriptions for the markdown.
fn case_doc(case: &str) -> String {
    match case {
        "test1" => format!(
            "Test 1 (`scenes/test1_stretch.toml`, contact on), the first {TEST1_NS} ns: elastic until about 1.6 ns, then the first bonds break and the grip force falls. Reference: the same scene at `run.safety_factor = {TEST1_REF_SAFETY}`. Sampled every {SAMPLE_NS} ns (linear interpolation between the two steps around each sample time): the grip reactions R_x of `right` and `left` (nN) and the bond strain energy U (aJ). Parts, each a relative L2 difference ‖x − x_ref‖₂/‖x_ref‖₂ over the samples of the elastic window t ≤ {TEST1_ELASTIC_NS} ns: *strain* (U); *reactions* (R_x of either grip, averaged over bins of {BIN_NS} ns first; the larger of the two); *onset*: |t₁₀ − t₁₀,ref|/t₁₀,ref with t₁₀ the time of the first step with ≥ {ONSET_BONDS} broken bonds. **Error = strain**: the *noise floor* row (the default run against one whose time step is 1.4 % smaller, a change too small to matter for an integrator of order 2) shows that the reactions and the onset time of this network move by about that much under any perturbation (the wavy fibers' contacts and the first breaks are sensitive), so no setting can be told apart by them; they are listed, not used. *Whole run*: the raw series over all {TEST1_NS} ns, fracture included (largest of the three), likewise dominated by that sensitivity."
        ),
        "test1_vdw" => format!(
            "Test 1 with van der Waals (`scenes/test1_stretch_vdw.toml`), the first {VDW_NS} ns; the van der Waals pull breaks bonds from about 0.02 ns on, so there is no elastic window. Reference: `vdw.cutoff_factor = {VDW_REF_CUTOFF}`, `run.safety_factor = {VDW_REF_SAFETY}`. Parts: *force0*: relative L2 difference over all nodes of the force-density field of the set-up evaluation (t = 0, before any step: the truncation of the Lennard-Jones tail alone); *strain* and *reactions* as for `test1` but over the whole {VDW_NS} ns. **Error = max(force0, strain)**; the reactions are listed (noise floor)."
        ),
        "test1_m" => format!(
            "`bonds.horizon_factor` m on Test 1 (safety 0.7), {TEST1_NS} ns, metric as for `test1` (error = strain in the elastic window), against the default m = 3 model's reference. A change of the model (m neighbours per side, the micromodulus recalibrated so that E is kept: c = 2E/(AΔx²m(m+1)), src/model/calibrate.rs), so the \"error\" measures how much the result depends on m, not accuracy: the network has no finer model to converge to at a fixed node spacing. Not on any front, not in the presets. NaN onset: fewer than {ONSET_BONDS} bonds broke in {TEST1_NS} ns."
        ),
        "wave_1d" => "`perinet::verify::analytic::measure_wave_1d`: the centroid speed of a long Gaussian pulse in a straight fiber against sqrt(E/ρ), |v − c|/c (the other engineer's module; see its docs).".into(),
        "wave_3d" => "`perinet::verify::analytic::measure_wave_3d`: the longitudinal plane-wave speed in a laterally periodic PMB lattice against sqrt(1.2E/ρ) (ν = 1/4), relative.".into(),
        "fracture" => "`perinet::verify::analytic::measure_fracture`: a straight fiber in homogeneous stretch; max(|t_first − t*|, |t_last − t*|)/t* with t* = s0 L/v_rel (at most dt/t* by construction, so it measures the time step).".into(),
        _ => String::new(),
    }
}

fn markdown(pts: &[Point], axes: &[Axes], threads: usize, total_s: f64) -> String {
    let mut md = String::new();
    md.push_str("# Speed–accuracy trade-off and presets\n\n");
    md.push_str("Generated by `cargo run --release --example tradeoff`, which writes this file, `tradeoff.png` and `tradeoff.json` (every point with its parts); every figure below is measured by that command. ");
    md.push_str(&format!(
        "Threads: {threads} (rayon; set `RAYON_NUM_THREADS`); available cores: {}; the whole sweep took {total_s:.0} s. The errors are deterministic (bit-identical on any thread count); the wall times are those of one machine under its load at the time: re-run the command for yours.\n\n",
        std::thread::available_parallelism().map_or(0, |n| n.get())
    ));
    md.push_str(&timing_noise(pts));
    md.push_str(KNOBS_DOC);
    md.push_str("\n## Presets\n\n");
    md.push_str("A scene selects one with a top-level `preset = \"fast\" | \"balanced\" | \"accurate\"` (or `--set preset=fast`). The preset is the lowest layer: it fills only the knobs that the scene, its `extends` bases and `--set` leave out, and it never turns a term on (`contact.*` and `vdw.*` are filled only when the scene has that table). Without `preset` nothing is added. Values (`src/input/scene/preset.rs`):\n\n");
    md.push_str("| preset | run.safety_factor | contact.skin_nm = vdw.skin_nm | vdw.cutoff_factor |\n|---|---|---|---|\n");
    for p in &preset::PRESETS {
        md.push_str(&format!(
            "| `{}` | {} | {} | {} |\n",
            p.name, p.safety_factor, p.skin_nm, p.vdw_cutoff_factor
        ));
    }
    md.push_str(PRESETS_DOC);
    md.push_str("\nMeasured (the same runs as in the tables below):\n\n| case | preset | error | parts | wall s | steps | on the front |\n|---|---|---|---|---|---|---|\n");
    for p in pts.iter().filter(|p| p.knob == "preset") {
        md.push_str(&format!(
            "| {} | `{}` | {} | {} | {} | {} | {} |\n",
            p.case,
            p.setting,
            fmt_e(p.error),
            parts_text(p),
            fmt_s(p.wall_s),
            p.steps,
            if p.pareto { "yes" } else { "no" }
        ));
    }
    md.push_str("\n## Plot\n\n![error against wall time](tradeoff.png)\n\n");
    md.push_str("One panel per case, left to right then top to bottom, in the order of the list below. Each panel is log-log: wall time (s) horizontal, relative error vertical. Blue dots: the settings; red dots joined by a red line: the Pareto front; green squares: the presets; a hollow blue circle on the bottom edge: an error of exactly zero. References and noise-floor rows are not drawn.\n\n");
    for (k, (case, xd, yd)) in axes.iter().enumerate() {
        md.push_str(&format!(
            "{}. `{case}`: wall time 1e{} to 1e{} s, error 1e{} to 1e{}.\n",
            k + 1,
            xd.0,
            xd.1,
            yd.0,
            yd.1
        ));
    }
    md.push_str("\n## Tables\n\nColumns: the knob and its setting (every other knob at the scene's value); error (see the case); its parts; whole run (membrane cases: raw series over the whole run, fracture included; not part of the error); wall s: building the network, model and initial forces plus the steps, without file output, the smallest of the repeats (membrane cases: ");
    md.push_str(&format!(
        "{REPEATS} repeats of each; analytic cases: as the analytic module times its run, one run); steps; nodes; bond entries (directed); pair-list builds; Δ default: the largest absolute difference of the sampled series from the run at the scene's own settings (0: identical series); front: on the Pareto front of the case.\n\n"
    ));
    for case in CASES {
        let mine: Vec<&Point> = pts.iter().filter(|p| p.case == case).collect();
        if mine.is_empty() {
            continue;
        }
        md.push_str(&format!("### `{case}`\n\n{}\n\n", case_doc(case)));
        md.push_str("| knob | setting | error | parts | whole run | wall s | steps | nodes | bond entries | list builds | Δ default | front |\n|---|---|---|---|---|---|---|---|---|---|---|---|\n");
        for p in mine {
            md.push_str(&format!(
                "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n",
                p.knob,
                p.setting,
                if p.knob == "reference" {
                    "(reference)".into()
                } else {
                    fmt_e(p.error)
                },
                parts_text(p),
                if p.knob == "reference" {
                    "".into()
                } else {
                    fmt_e(p.whole_run)
                },
                fmt_s(p.wall_s),
                p.steps,
                p.nodes,
                p.bond_entries,
                p.list_builds,
                fmt_e(p.vs_default),
                if p.pareto { "**yes**" } else { "" }
            ));
        }
        md.push('\n');
    }
    md.push_str("## Regenerate\n\n```\ncargo run --release --example tradeoff\n```\n\n(optionally with `RAYON_NUM_THREADS=n`). Wall times taken while other jobs run are noisy, the errors are not.\n");
    md
}

/// The spread of the wall times of runs identical to their case's default
/// run (same steps, Δ default = 0: the default setting's rows, the
/// `balanced` preset), as a measure of the timing noise.
fn timing_noise(pts: &[Point]) -> String {
    let mut out = String::from("Timing noise: runs identical to the default run (Δ default = 0, the same steps and the default skin: the rows of the default settings and the `balanced` preset) took");
    for case in ["test1", "test1_vdw"] {
        let default_steps = pts
            .iter()
            .find(|p| p.case == case && p.knob == "preset" && p.setting == "balanced")
            .map(|p| p.steps);
        let w: Vec<f64> = pts
            .iter()
            .filter(|p| {
                // A skin changes the cost, not the results: only the default skin.
                p.case == case
                    && p.vs_default == 0.0
                    && Some(p.steps) == default_steps
                    && (!p.knob.contains("skin") || p.setting == "1")
            })
            .map(|p| p.wall_s)
            .collect();
        let lo = w.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = w.iter().copied().fold(0.0, f64::max);
        out.push_str(&format!(
            " {lo:.3}–{hi:.3} s over {} runs in `{case}`;",
            w.len()
        ));
    }
    out.pop();
    out.push_str(": differences of wall time smaller than that spread are noise.\n\n");
    out
}

/// A wall time as text, s: three decimals, or three digits below 0.1 s.
fn fmt_s(x: f64) -> String {
    if x >= 0.1 {
        format!("{x:.3}")
    } else {
        format!("{x:.2e}")
    }
}

/// The parts of a point's error as text.
fn parts_text(p: &Point) -> String {
    p.parts
        .iter()
        .map(|(n, e)| format!("{n} {}", fmt_e(*e)))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Why the presets have their values (static text: the measured figures
/// are in the tables, regenerated with them).
const PRESETS_DOC: &str = "\nHow the values were chosen from this sweep (see the rows below and the tables): \
the membrane cases now run the adaptive step, which adds the pairs' stiffness and a displacement limit to the bonds' bound, \
so the safety factor no longer decides the van der Waals error: from 1.0 to 0.35 the strain error of `test1_vdw` stays at 3.0–4.1e-2, \
within 3–4 times its noise floor (1.1e-2 between two runs whose steps differ by 1.4 %), and `test1` stays at its noise floor (3.3–4.1e-5) at every safety factor. \
The safety factor still sets velocity Verlet's own error, which the energy ledger measures (`residual` in energy.csv), \
so the presets keep 0.8, 0.7 and 0.5: `fast` one step up, `accurate` one down. \
The van der Waals cutoff is the knob that decides the van der Waals error: its error is that of the initial force field (`force0`), which falls steeply with the cutoff while the pairs grow with its cube; \
`fast` takes 2σ (error 1.0e-1), `balanced` 2.5σ (4.1e-2), `accurate` 3.5σ (1.2e-2, at the noise floor of the series). \
The skin now changes the step as well as the cost (the adaptive bound counts every pair that can come within its stiff range before the next rebuild, i.e. within r − skin): \
a thinner skin gives fewer steps and more rebuilds (0.5 nm: 2,139 steps and 1,094 builds against 2,630 and 576 at 1 nm on `test1_vdw`). \
This sweep ran beside other runs on the same two cores (the timing-noise line above shows identical runs taking 7.5–16.2 s), so its wall times cannot tell the skins apart, and every preset keeps 1 nm. \
`balanced` is today's defaults (0.7, 1 nm, 2.5σ), bit for bit (tests/presets.rs). \
Model choices (horizon factor, spacing) are not preset: they change the model (see `test1_m` and the analytic cases).\n";

/// What each knob does (static text; the figures are in the tables).
const KNOBS_DOC: &str = "## The knobs\n\n\
- `run.safety_factor` (default 0.7, at most 1): the time step over the stable one. With contact or van der Waals on (both membrane cases) the step is adaptive (`run.adaptive_dt`, src/sim.rs): at every rebuild of the pair list it is safety × the Silling–Askari step with the stiffness of every listed pair that can reach its stiff range before the next rebuild added to the bonds', and the fastest node may cover at most safety/7 of the shortest pair length scale per step; so the safety factor scales every limit of the step. Without pair terms (the analytic cases) it is safety × the bonds' Silling–Askari step. Cost ∝ 1/safety; velocity Verlet's error ∝ dt² before fracture; once bonds break, the order in which they break depends on dt.\n\
- `contact.skin_nm` / `vdw.skin_nm` (default 1 nm): the Verlet skin of the pair list that contact and van der Waals share (built with the larger skin, rebuilt when a node has moved half of it). The list is exact at every skin; with the adaptive step (membrane cases) the skin also bounds how close a listed pair can come before the next rebuild, so a thicker skin gives a more cautious step (a thin skin rebuilds often; a thick one carries more pairs and takes more steps); the Δ default column shows the runs differ.\n\
- `vdw.cutoff_factor` (default 2.5): the Lennard-Jones cutoff over σ; the pairs and cost grow with its cube, the truncated tail falls with it.\n\
- `bonds.horizon_factor` m (default 3): fibers bond to m = floor(m) neighbours on each side, the micromodulus recalibrated so E is kept (c = 2E/(AΔx²m(m+1))). Cost ∝ m; it changes dispersion and breaking, i.e. the model.\n\
- node spacing (`families[].spacing_nm`, `blocks[].spacing_nm`): the discretisation; on a random fiber network it also changes the random walk of the fibers, so it is swept only on the analytic cases, where an exact answer exists.\n\
- `run.precision`: `f64` only (the default); `\"f32\"` is refused by name. A single-precision bond loop (lengths, stretches and force factors in f32, eight bonds at a time, sums in f64) measured 0.95–1.13× the f64 loop's speed (block41 and test1_stretch_vdw, 1 and 2 threads, 17 Dec) while its forces differed from LAMMPS's by 2e-6 to 1 of the largest force, against at most 6e-11 in f64 (2e-8 with a tabulated potential): too little speed for the error, so perinet has none.\n\
- Not swept: `run.energy_every`, `frames_ns`, `checkpoint_every` (file output, excluded from the timings).\n";

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    std::env::set_current_dir(root)?;
    let out = root.join("validation");
    // `--from-json`: redraw TRADEOFF.md and tradeoff.png from the points of
    // the last sweep (tradeoff.json) without running it again (after an
    // edit of the prose).
    if std::env::args().any(|a| a == "--from-json") {
        let doc: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("tradeoff.json"))?)?;
        let pts: Vec<Point> = serde_json::from_value(doc["points"].clone())?;
        let threads = doc["threads"].as_u64().unwrap_or(0) as usize;
        let total_s = doc["total_s"].as_f64().unwrap_or(f64::NAN);
        let axes = plot(&out.join("tradeoff.png"), &pts)?;
        let md = markdown(&pts, &axes, threads, total_s);
        std::fs::write(out.join("TRADEOFF.md"), md)?;
        eprintln!("redrew validation/TRADEOFF.md and tradeoff.png from tradeoff.json");
        return Ok(());
    }
    let t0 = Instant::now();
    let threads = rayon::current_num_threads();
    let mut pts = Vec::new();
    pts.extend(test1()?);
    pts.extend(test1_vdw()?);
    pts.extend(analytic_cases()?);
    mark_pareto(&mut pts);
    let axes = plot(&out.join("tradeoff.png"), &pts)?;
    let total_s = t0.elapsed().as_secs_f64();
    let md = markdown(&pts, &axes, threads, total_s);
    std::fs::write(out.join("TRADEOFF.md"), md)?;
    #[derive(Serialize)]
    struct Doc<'a> {
        command: &'a str,
        threads: usize,
        total_s: f64,
        presets: Vec<serde_json::Value>,
        points: &'a [Point],
    }
    let presets = preset::PRESETS
        .iter()
        .map(|p| {
            serde_json::json!({"name": p.name, "run.safety_factor": p.safety_factor,
            "skin_nm": p.skin_nm, "vdw.cutoff_factor": p.vdw_cutoff_factor})
        })
        .collect();
    let doc = Doc {
        command: "cargo run --release --example tradeoff",
        threads,
        total_s,
        presets,
        points: &pts,
    };
    std::fs::write(
        out.join("tradeoff.json"),
        serde_json::to_string_pretty(&doc)? + "\n",
    )?;
    eprintln!("wrote validation/TRADEOFF.md, tradeoff.png, tradeoff.json in {total_s:.0} s");
    Ok(())
}
