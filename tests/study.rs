//! `perinet study` (src/io/study): the grid's order, the study file's
//! refusals, the power-law fit and its t quantile, the measured
//! quantities of a hand-checked load–displacement record (and of a real
//! chain), records that cannot be measured, and the tiny study of
//! studies/tiny.toml: bit-identical tables from two runs and on 1 and 2
//! threads, reuse of finished runs, rerun of a partial one, refusal of a
//! changed one.

mod common;

use common::{perinet, tmp_dir};
use perinet::io::study::fit::{power_fit, t_quantile};
use perinet::io::study::measure::{curve_of_energy, curve_of_load_steps, measure, Curve};
use perinet::io::study::{run_study, RunEvent, Study, StudyOptions};
use rand::{RngExt, SeedableRng};
use std::path::{Path, PathBuf};

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A study of studies/tiny_network.toml with `body` after its `scene`
/// line, parsed as if it were studies/test.toml.
fn parse(body: &str) -> perinet::Result<Study> {
    let text = format!("scene = \"tiny_network.toml\"\n{body}");
    Study::parse(&repo().join("studies/test.toml"), &text)
}

const MEASURE: &str =
    "[measure]\nboundary = \"pull\"\naxis = \"x\"\narea_nm2 = 80.0\ngauge_length_nm = 30.0\n";

#[test]
fn the_grid_is_the_product_first_axis_slowest() {
    let s = parse(&format!(
        "seeds = 3\nfit_against = \"families.0.count\"\n[[axes]]\nkey = \"families.0.count\"\nvalues = [4, 8]\n[[axes]]\nkey = \"families.0.sigma\"\nvalues = [0.0, 0.1, 0.2]\n{MEASURE}"
    ))
    .unwrap();
    assert_eq!(s.seeds, vec![1, 2, 3]);
    let got: Vec<Vec<String>> = s.settings().iter().map(|g| g.overrides(&s.axes)).collect();
    let want: Vec<Vec<String>> = [
        (4, "0.0"),
        (4, "0.1"),
        (4, "0.2"),
        (8, "0.0"),
        (8, "0.1"),
        (8, "0.2"),
    ]
    .iter()
    .map(|(c, x)| {
        vec![
            format!("families.0.count={c}"),
            format!("families.0.sigma={x}"),
        ]
    })
    .collect();
    assert_eq!(got, want);
    assert_eq!(
        s.settings().iter().map(|g| g.index).collect::<Vec<_>>(),
        (0..6).collect::<Vec<_>>()
    );
    assert_eq!(perinet::io::study::run_dir_name(5, 3), "runs/s005_seed3");
    let listed = parse(&format!("seeds = [7, 2]\nfit_against = \"families.0.count\"\n[[axes]]\nkey = \"families.0.count\"\nvalues = [4]\n{MEASURE}")).unwrap();
    assert_eq!(listed.seeds, vec![7, 2]);
}

/// Each bad study file and the start of its error (golden).
#[test]
fn bad_study_files_are_refused_naming_the_field_and_value() {
    let axis = "[[axes]]\nkey = \"families.0.count\"\nvalues = [4, 8]\n";
    let fit = "fit_against = \"families.0.count\"\n";
    let cases: Vec<(String, &str)> = vec![
        (format!("seeds = 2\n{fit}colour = 1\n{axis}{MEASURE}"), "unknown field `colour`"),
        (format!("seeds = 0\n{fit}{axis}{MEASURE}"), "invalid value for `seeds` = 0: must be a count N of at least 1"),
        (
            format!("seeds = 1000000000000\n{fit}{axis}{MEASURE}"),
            "invalid value for `seeds` = 1000000000000: must be a count N of at least 1 and at most 100000",
        ),
        (
            format!("seeds = 1000\n{fit}{axis}[[axes]]\nkey = \"families.0.sigma\"\nvalues = [{}]\n{MEASURE}", vec!["0.1"; 101].join(", ")),
            "invalid value for `axes` = [2, 101] values × 1000 seeds: a study runs at most 100000 runs",
        ),
        (format!("seeds = []\n{fit}{axis}{MEASURE}"), "invalid value for `seeds` = []: must be a count"),
        (format!("seeds = [1, 1]\n{fit}{axis}{MEASURE}"), "invalid value for `seeds[1]` = 1: must be a count"),
        (format!("seeds = 2\n{fit}[[axes]]\nkey = \"families.0.count\"\nvalues = []\n{MEASURE}"), "invalid value for `axes[0].values` = []: an axis needs at least one value"),
        (format!("seeds = 2\n{fit}[[axes]]\nkey = \"families.0.count\"\nvalues = [4, \"many\"]\n{MEASURE}"), "invalid value for `axes[0].values[1]` = \"many\": the fit_against axis needs numbers above zero"),
        (format!("seeds = 2\nfit_against = \"families.0.sigma\"\n{axis}{MEASURE}"), "invalid value for `fit_against` = families.0.sigma: is not the key of one of the [[axes]]"),
        (format!("seeds = 2\n{fit}{MEASURE}"), "invalid value for `axes` = []: a study needs at least one [[axes]] table"),
        (format!("seeds = 2\n{fit}{axis}[measure]\nboundary = \"pull\"\naxis = \"x\"\ngauge_length_nm = -1.0\n"), "invalid value for `measure.gauge_length_nm` = -1: must be a finite length above zero, nm"),
        (format!("seeds = 2\n{fit}{axis}[measure]\nboundary = \"pull\"\naxis = \"w\"\ngauge_length_nm = 1.0\n"), "unknown variant `w`"),
    ];
    for (text, want) in cases {
        let e = parse(&text).expect_err(&text).to_string();
        assert!(
            e.contains(want),
            "study:\n{text}\nerror: {e}\nwanted: {want}"
        );
    }
}

/// Settings the scene refuses: a key path it does not have, a value of
/// the wrong type, a measured boundary it lacks or that does not move.
#[test]
fn settings_the_scene_refuses_are_named() {
    let cases = [
        ("families.0.cuont", "4", "unknown field `cuont`"),
        (
            "families.3.count",
            "4",
            "index 3 out of range for `families` (length 1)",
        ),
        ("nothere.x", "4", "no key `nothere` under `<top level>`"),
        (
            "families.0.nodes_per_fiber",
            "\"many\"",
            "invalid type: string \"many\"",
        ),
    ];
    for (key, value, want) in cases {
        let s = parse(&format!("seeds = 1\nfit_against = \"families.0.count\"\n[[axes]]\nkey = \"families.0.count\"\nvalues = [4]\n[[axes]]\nkey = \"{key}\"\nvalues = [{value}]\n{MEASURE}")).unwrap();
        let e = s.scene_of(&s.settings()[0], 1).expect_err(key).to_string();
        assert!(e.contains(want), "{key}={value}: {e}");
        let named = format!("setting 0 (families.0.count=4, {key}={value})");
        assert!(e.contains(&named) && e.contains("= seed 1"), "{e}");
    }
    let e = parse("seeds = 1\nfit_against = \"families.0.count\"\n[[axes]]\nkey = \"families.0.count\"\nvalues = [4]\n[measure]\nboundary = \"pull\"\nreaction_boundary = \"gone\"\naxis = \"x\"\ngauge_length_nm = 1.0\n")
        .and_then(|s| s.scene_of(&s.settings()[0], 1))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("`measure.reaction_boundary` = \"gone\": is not a fixed or velocity boundary"),
        "{e}"
    );
    for (b, want) in [
        ("gone", "the scene has no boundary of that name"),
        ("held", "is not a velocity boundary moving along x"),
    ] {
        let s = parse(&format!("seeds = 1\nfit_against = \"families.0.count\"\n[[axes]]\nkey = \"families.0.count\"\nvalues = [4]\n[measure]\nboundary = \"{b}\"\naxis = \"x\"\ngauge_length_nm = 1.0\n")).unwrap();
        let e = s.scene_of(&s.settings()[0], 1).unwrap_err().to_string();
        assert!(
            e.contains(&format!("`measure.boundary` = \"{b}\"")) && e.contains(want),
            "{e}"
        );
    }
}

#[test]
fn the_t_quantile_matches_closed_forms_and_tables() {
    // ν = 1: tan(π(p − ½)); ν = 2: (2p − 1)/sqrt(2p(1 − p)).
    for p in [0.6, 0.9, 0.975, 0.995] {
        let c = (std::f64::consts::PI * (p - 0.5)).tan();
        assert!(
            (t_quantile(p, 1.0) - c).abs() <= 1e-11 * c,
            "nu 1, p {p}: {}",
            t_quantile(p, 1.0)
        );
        let c2 = (2.0 * p - 1.0) / (2.0 * p * (1.0 - p)).sqrt();
        assert!((t_quantile(p, 2.0) - c2).abs() <= 1e-11 * c2, "nu 2, p {p}");
    }
    // Tables (Abramowitz & Stegun 26.10, 9 digits).
    for (nu, t) in [
        (3.0, 3.182446305),
        (4.0, 2.776445105),
        (10.0, 2.228138852),
        (30.0, 2.042272456),
    ] {
        assert!(
            (t_quantile(0.975, nu) - t).abs() < 2e-9,
            "nu {nu}: {}",
            t_quantile(0.975, nu)
        );
    }
    assert!((t_quantile(0.025, 4.0) + 2.776445105).abs() < 2e-9);
    // Large ν: z + (z³ + z)/(4ν) + O(1/ν²) (A&S 26.7.5), z = 1.959963985.
    let z: f64 = 1.959963984540054;
    let big = z + (z.powi(3) + z) / 4e7;
    assert!(
        (t_quantile(0.975, 1e7) - big).abs() < 1e-9,
        "{}",
        t_quantile(0.975, 1e7)
    );
}

#[test]
fn a_noise_free_power_law_gives_its_exponent() {
    let pts: Vec<(f64, f64)> = [1.0, 2.0, 3.5, 7.0, 11.0]
        .iter()
        .map(|&x: &f64| (x, 3.0 * x.powf(1.5)))
        .collect();
    let f = power_fit(&pts).unwrap();
    assert!((f.exponent - 1.5).abs() < 1e-12, "{f:?}");
    assert!((f.prefactor - 3.0).abs() < 1e-12, "{f:?}");
    assert!((f.r2.unwrap() - 1.0).abs() < 1e-12 && f.n == 5, "{f:?}");
    let (lo, hi) = (f.exponent_ci_low.unwrap(), f.exponent_ci_high.unwrap());
    assert!(lo <= 1.5 && hi >= 1.5 && hi - lo < 1e-10, "{f:?}");
    // Two points: an exponent, no interval.
    let two = power_fit(&pts[..2]).unwrap();
    assert!((two.exponent - 1.5).abs() < 1e-12 && two.exponent_ci_low.is_none());
    // What a log–log fit cannot take.
    assert!(power_fit(&[(1.0, 1.0), (2.0, 0.0)])
        .unwrap_err()
        .contains("not above zero"));
    assert!(power_fit(&[(1.0, 1.0), (2.0, f64::NAN)]).is_err());
    assert!(power_fit(&[(2.0, 1.0), (2.0, 3.0)])
        .unwrap_err()
        .contains("fewer than two distinct x"));
}

/// With log-normal noise the 95 % interval covers the true exponent in
/// about 95 % of 2,000 fits of 6 points (binomial s.d. 0.5 %), and a
/// narrower interval (a wrong quantile) would not.
#[test]
fn a_noisy_power_law_is_covered_by_its_interval() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(31);
    let xs = [1.0, 1.6, 2.5, 4.0, 6.3, 10.0];
    let (mut covered, trials) = (0, 2000);
    for _ in 0..trials {
        let pts: Vec<(f64, f64)> = xs
            .iter()
            .map(|&x: &f64| {
                let noise: f64 = rng.sample(rand_distr::StandardNormal);
                (x, 3.0 * x.powf(1.5) * (0.2 * noise).exp())
            })
            .collect();
        let f = power_fit(&pts).unwrap();
        covered +=
            usize::from(f.exponent_ci_low.unwrap() <= 1.5 && 1.5 <= f.exponent_ci_high.unwrap());
    }
    let rate = covered as f64 / trials as f64;
    assert!((0.93..=0.97).contains(&rate), "coverage {rate}");
}

/// A linear elastic bar of modulus E, section A and length L pulled to
/// u: F = (E A / L) u, so stress F/A against strain u/L has slope
/// (E A / L)(L / A) = E. Here E = 2 GPa, A = 0.5 nm², L = 10 nm:
/// F = 0.1 u nN; 0.5 nm steps to u = 2 nm (F = 0.2 nN), then it breaks.
const BAR: &str = "step,pull_ux,pull_uy,pull_uz,pull_fx,pull_fy,pull_fz,residual,iterations,broken_bonds,strain,external_work,broken_energy
0,0.0,0.0,0.0,0.0,0.0,0.0,0.0,0,0,0.0,0.0,0.0
1,0.5,0.0,0.0,0.05,0.0,0.0,0.0,1,0,0.0,0.0,0.0
2,1.0,0.0,0.0,0.1,0.0,0.0,0.0,1,0,0.0,0.0,0.0
3,1.5,0.0,0.0,0.15,0.0,0.0,0.0,1,0,0.0,0.0,0.0
4,2.0,0.0,0.0,0.2,0.0,0.0,0.0,1,0,0.0,0.0,0.0
5,2.5,0.0,0.0,0.01,0.0,0.0,0.0,1,3,0.0,0.0,0.0
6,3.0,0.0,0.0,0.0,0.0,0.0,0.0,1,4,0.0,0.0,0.0
";

fn bar_study(extra: &str) -> Study {
    parse(&format!("seeds = 1\nfit_against = \"families.0.count\"\n[[axes]]\nkey = \"families.0.count\"\nvalues = [4]\n[measure]\nboundary = \"pull\"\naxis = \"x\"\narea_nm2 = 0.5\ngauge_length_nm = 10.0\n{extra}")).unwrap()
}

#[test]
fn a_linear_bar_gives_its_hand_quantities() {
    let s = bar_study("");
    let c = curve_of_load_steps(Path::new("bar.csv"), BAR, &s.measure, 8.0).unwrap();
    let q = measure(&c, &s.measure, "bar").unwrap();
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs().max(1e-300);
    assert!(close(q.initial_stiffness, 2.0), "E: {q:?}");
    assert!(close(q.peak, 0.4), "0.2 nN / 0.5 nm²: {q:?}");
    assert!(close(q.strain_at_peak, 0.2), "2 nm / 10 nm: {q:?}");
    // ½·0.2·2 (the elastic triangle) + ½(0.2 + 0.01)·0.5 + ½(0.01 + 0)·0.5.
    assert!(close(q.work_to_failure_aj, 0.2 + 0.0525 + 0.0025), "{q:?}");
    assert!(close(q.broken_fraction, 0.5), "4 of 8: {q:?}");
    // Up to the first row below 10 % of the peak after it (row 5).
    let cut = bar_study("failure_fraction = 0.1\n");
    let q = measure(&c, &cut.measure, "bar").unwrap();
    assert!(close(q.work_to_failure_aj, 0.2 + 0.0525), "{q:?}");
    // Without an area: forces, nN per unit strain.
    let f = parse("seeds = 1\nfit_against = \"families.0.count\"\n[[axes]]\nkey = \"families.0.count\"\nvalues = [4]\n[measure]\nboundary = \"pull\"\naxis = \"x\"\ngauge_length_nm = 10.0\n").unwrap();
    let q = measure(&c, &f.measure, "bar").unwrap();
    assert!(
        close(q.initial_stiffness, 1.0) && close(q.peak, 0.2),
        "EA = 1 nN: {q:?}"
    );
    // A bar pulled in −x measures the same (tension is the direction of motion).
    let flipped = Curve {
        displacement_nm: c.displacement_nm.iter().map(|u| -u).collect(),
        reaction_nn: c.reaction_nn.iter().map(|u| -u).collect(),
        ..c.clone()
    };
    assert_eq!(
        measure(&flipped, &s.measure, "bar").unwrap(),
        measure(&c, &s.measure, "bar").unwrap()
    );
    // energy.csv: displacement = 0.5 nm/ns × time.
    let e = "step,time,pull_fx,pull_fy,pull_fz,broken_bonds\n0,0,0,0,0,0\n1,1,0.05,0,0,0\n2,2,0.1,0,0,0\n3,3,0.15,0,0,1\n";
    let c = curve_of_energy(Path::new("energy.csv"), e, &s.measure, 0.5, 8.0).unwrap();
    let q = measure(&c, &s.measure, "explicit").unwrap();
    // The reaction of the opposite grip, which holds the body against the
    // motion (held_fx = −pull_fx), gives the same quantities.
    let held = "step,time,pull_fx,pull_fy,pull_fz,held_fx,held_fy,held_fz,broken_bonds\n0,0,9,9,9,0,0,0,0\n1,1,9,9,9,-0.05,0,0,0\n2,2,9,9,9,-0.1,0,0,0\n3,3,9,9,9,-0.15,0,0,1\n";
    let mut by_held = s.measure.clone();
    by_held.reaction_boundary = Some("held".into());
    let c2 = curve_of_energy(Path::new("energy.csv"), held, &by_held, 0.5, 8.0).unwrap();
    assert_eq!(measure(&c2, &by_held, "held").unwrap(), q);
    assert!(
        close(q.initial_stiffness, 2.0) && close(q.strain_at_peak, 0.15),
        "{q:?}"
    );
}

#[test]
fn records_that_cannot_be_measured_are_errors_not_nan_rows() {
    let s = bar_study("");
    let m = &s.measure;
    let head = BAR.lines().next().unwrap();
    let no_rows = format!("{head}\n");
    let e = curve_of_load_steps(Path::new("x.csv"), &no_rows, m, 8.0)
        .unwrap_err()
        .to_string();
    assert!(e.contains("no rows"), "{e}");
    let nan = BAR.replace("2,1.0,0.0,0.0,0.1,", "2,1.0,0.0,0.0,NaN,");
    let e = curve_of_load_steps(Path::new("x.csv"), &nan, m, 8.0)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("line 4") && e.contains("not a finite number"),
        "{e}"
    );
    let e = curve_of_load_steps(
        Path::new("x.csv"),
        &BAR.replace("pull_fx", "other_fx"),
        m,
        8.0,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("`x.csv` = pull_fx: no such column"), "{e}");
    let short: String = BAR.lines().take(3).map(|l| format!("{l}\n")).collect();
    let c = curve_of_load_steps(Path::new("x.csv"), &short, m, 8.0).unwrap();
    let e = measure(&c, m, "run").unwrap_err().to_string();
    assert!(e.contains("need at least 4 rows"), "{e}");
    let c = curve_of_load_steps(Path::new("x.csv"), BAR, m, 8.0).unwrap();
    for bad in [
        Curve {
            reaction_nn: vec![f64::NAN; 7],
            ..c.clone()
        },
        Curve {
            initial_bonds: 0.0,
            ..c.clone()
        },
        Curve {
            displacement_nm: vec![0.0; 7],
            ..c.clone()
        },
    ] {
        assert!(measure(&bad, m, "run").is_err(), "{bad:?}");
    }
}

/// The files of a study's tables in `dir`, as bytes.
fn tables(dir: &Path) -> Vec<(String, Vec<u8>)> {
    ["study.csv", "summary.csv", "fits.json", "fits.csv"]
        .iter()
        .map(|n| {
            (
                n.to_string(),
                std::fs::read(dir.join(n)).unwrap_or_else(|e| panic!("{n}: {e}")),
            )
        })
        .collect()
}

#[test]
fn the_tiny_study_reproduces_and_reuses_its_runs() {
    let study = Study::read(&repo().join("studies/tiny.toml")).unwrap();
    let (a, b) = (tmp_dir("tiny_a"), tmp_dir("tiny_b"));
    let mut events = Vec::new();
    let opts = |d: &Path| StudyOptions {
        out: d.to_path_buf(),
        force: false,
    };
    let rows = run_study(&study, &opts(&a), &mut |e| events.push(e.clone())).unwrap();
    assert_eq!(rows.len(), 4);
    assert!(
        events.iter().all(|e| matches!(e, RunEvent::Ran { .. })),
        "{events:?}"
    );
    run_study(&study, &opts(&b), &mut |_| {}).unwrap();
    assert_eq!(tables(&a), tables(&b));
    let csv = String::from_utf8(tables(&a)[0].1.clone()).unwrap();
    assert!(csv.starts_with("setting,families.0.count,seed,run_dir,initial_stiffness_gpa,peak_stress_gpa,strain_at_peak,work_to_failure_aj,broken_fraction\n0,4,1,runs/s000_seed1,"), "{csv}");
    // Aligned fibers in parallel: stiffness and strength go as the count.
    let fits: serde_json::Value = serde_json::from_slice(&tables(&a)[2].1).unwrap();
    let b_stiff = fits[0]["fit"]["exponent"].as_f64().unwrap();
    assert!(
        fits[0]["quantity"] == "initial_stiffness_gpa" && (b_stiff - 1.0).abs() < 0.01,
        "{fits}"
    );
    // Again into the same directory: every run reused, the same bytes.
    let before = tables(&a);
    events.clear();
    run_study(&study, &opts(&a), &mut |e| events.push(e.clone())).unwrap();
    assert!(
        events.iter().all(|e| matches!(e, RunEvent::Reused { .. })),
        "{events:?}"
    );
    assert_eq!(tables(&a), before);
    // A partial run (no summary.json) is rerun, the others reused.
    std::fs::remove_file(a.join("runs/s001_seed2/summary.json")).unwrap();
    events.clear();
    run_study(&study, &opts(&a), &mut |e| events.push(e.clone())).unwrap();
    let ran: Vec<&RunEvent> = events
        .iter()
        .filter(|e| matches!(e, RunEvent::Ran { .. }))
        .collect();
    assert!(
        ran.len() == 1
            && matches!(
                ran[0],
                RunEvent::Ran {
                    setting: 1,
                    seed: 2,
                    ..
                }
            ),
        "{events:?}"
    );
    assert_eq!(tables(&a), before);
}

#[test]
fn a_changed_study_is_refused_without_force() {
    let dir = tmp_dir("tiny_changed");
    let study = Study::read(&repo().join("studies/tiny.toml")).unwrap();
    run_study(
        &study,
        &StudyOptions {
            out: dir.clone(),
            force: false,
        },
        &mut |_| {},
    )
    .unwrap();
    // The same directory, a stiffer material: every finished run differs.
    let text = std::fs::read_to_string(repo().join("studies/tiny.toml"))
        .unwrap()
        .replace(
            "values = [4, 8]",
            "values = [4, 8]\n[[axes]]\nkey = \"materials.0.youngs_modulus_gpa\"\nvalues = [3.0]",
        );
    let changed = Study::parse(&repo().join("studies/tiny.toml"), &text).unwrap();
    let e = run_study(
        &changed,
        &StudyOptions {
            out: dir.clone(),
            force: false,
        },
        &mut |_| {},
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("runs/s000_seed1") && e.contains("holds a finished run of another scene"),
        "{e}"
    );
    assert!(
        dir.join("study.csv").exists(),
        "a refusal before anything runs leaves the earlier tables"
    );
    let mut ran = 0;
    run_study(
        &changed,
        &StudyOptions {
            out: dir.clone(),
            force: true,
        },
        &mut |e| ran += usize::from(matches!(e, RunEvent::Ran { .. })),
    )
    .unwrap();
    assert_eq!(ran, 4);
    let csv = std::fs::read_to_string(dir.join("study.csv")).unwrap();
    assert!(
        csv.lines()
            .next()
            .unwrap()
            .contains(",materials.0.youngs_modulus_gpa,"),
        "{csv}"
    );
}

#[test]
fn the_cli_gives_the_same_bytes_on_one_and_two_threads_and_refuses_bad_files() {
    let base = tmp_dir("tiny_cli");
    let study = repo().join("studies/tiny.toml");
    let s = study.to_str().unwrap();
    for t in ["1", "2"] {
        let out = base.join(format!("t{t}"));
        let o = perinet(
            &["study", s, "--out", out.to_str().unwrap(), "--threads", t],
            &base,
        );
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let text = String::from_utf8_lossy(&o.stdout);
        assert!(
            text.contains("setting 1 seed 2: ran runs/s001_seed2")
                && text.contains("4 runs; tables in"),
            "{text}"
        );
    }
    assert_eq!(tables(&base.join("t1")), tables(&base.join("t2")));
    for p in [
        "initial_stiffness_gpa",
        "peak_stress_gpa",
        "strain_at_peak",
        "work_to_failure_aj",
        "broken_fraction",
    ] {
        let png = std::fs::read(base.join(format!("t1/plots/{p}.png"))).unwrap();
        assert!(png.starts_with(b"\x89PNG") && png.len() > 10_000, "{p}");
    }
    // A bad file: exit 2, the field and value named, nothing written.
    let bad = base.join("bad.toml");
    std::fs::write(
        &bad,
        std::fs::read_to_string(&study)
            .unwrap()
            .replace("seeds = 2 ", "seeds = 0 ")
            .replace(
                "tiny_network.toml",
                &repo()
                    .join("studies/tiny_network.toml")
                    .display()
                    .to_string(),
            ),
    )
    .unwrap();
    let out = base.join("bad_out");
    let o = perinet(
        &[
            "study",
            bad.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ],
        &base,
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("invalid value for `seeds` = 0"), "{err}");
    assert!(!out.exists(), "nothing is written for a bad study file");
}

/// A run that fails (its relaxation does not converge in one iteration)
/// stops the study with its error, naming the run, and the earlier
/// tables are gone: no study.csv is left that this study did not write.
#[test]
fn a_failed_run_stops_the_study_and_leaves_no_tables() {
    let dir = tmp_dir("tiny_failed");
    let study = Study::read(&repo().join("studies/tiny.toml")).unwrap();
    let opts = StudyOptions {
        out: dir.clone(),
        force: true,
    };
    run_study(&study, &opts, &mut |_| {}).unwrap();
    let text = std::fs::read_to_string(repo().join("studies/tiny.toml"))
        .unwrap()
        .replace(
            "values = [4, 8]",
            "values = [4, 8]\n[[axes]]\nkey = \"run.max_iterations\"\nvalues = [1]",
        );
    let failing = Study::parse(&repo().join("studies/tiny.toml"), &text).unwrap();
    let e = run_study(&failing, &opts, &mut |_| {})
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("setting 0 seed 1")
            && e.contains("runs/s000_seed1")
            && e.contains("did not converge in 1 iterations"),
        "{e}"
    );
    for f in [
        "study.csv",
        "summary.csv",
        "fits.json",
        "fits.csv",
        "plots/peak_stress_gpa.png",
    ] {
        assert!(!dir.join(f).exists(), "{f} left behind");
    }
}

/// An explicit study (energy.csv, displacement = velocity × time): the
/// recorded scene of a finished explicit run (its steps in place of the
/// duration) is recognised, so that a second study reuses every run.
#[test]
fn an_explicit_study_measures_energy_csv_and_reuses_its_runs() {
    let dir = tmp_dir("tiny_explicit");
    let scene = std::fs::read_to_string(repo().join("studies/tiny_network.toml")).unwrap();
    let run_at = scene.find("[run]").unwrap();
    let end = scene[run_at..].find("[[boundary]]").unwrap() + run_at;
    let explicit = format!(
        "{}[run]\nduration_ns = 0.02\nenergy_every = 1\n\n{}",
        &scene[..run_at],
        &scene[end..]
    );
    std::fs::write(dir.join("explicit.toml"), explicit).unwrap();
    let text = std::fs::read_to_string(repo().join("studies/tiny.toml"))
        .unwrap()
        .replace("tiny_network.toml", "explicit.toml")
        .replace("stiffness_points = 2 ", "stiffness_points = 3 ");
    let study = Study::parse(&dir.join("study.toml"), &text).unwrap();
    let opts = StudyOptions {
        out: dir.join("out"),
        force: false,
    };
    let rows = run_study(&study, &opts, &mut |_| {}).unwrap();
    assert_eq!(rows.len(), 4);
    for r in &rows {
        let q = r.quantities;
        assert!(
            q.peak > 0.0 && q.strain_at_peak > 0.0 && q.strain_at_peak <= 0.4 / 30.0 + 1e-12,
            "{r:?}"
        );
    }
    let mut reused = 0;
    run_study(&study, &opts, &mut |e| {
        reused += usize::from(matches!(e, RunEvent::Reused { .. }))
    })
    .unwrap();
    assert_eq!(reused, 4);
}

/// A directory that holds a `study.csv` but no study's `runs/` is the
/// user's: the study refuses it and leaves the file as it was.
#[test]
fn a_foreign_study_csv_is_not_removed() {
    let dir = tmp_dir("tiny_foreign");
    std::fs::write(dir.join("study.csv"), "mine\n").unwrap();
    let study = Study::read(&repo().join("studies/tiny.toml")).unwrap();
    let opts = StudyOptions {
        out: dir.clone(),
        force: true,
    };
    let e = run_study(&study, &opts, &mut |_| {})
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("holds a study.csv but no runs/ of a study"),
        "{e}"
    );
    assert_eq!(
        std::fs::read_to_string(dir.join("study.csv")).unwrap(),
        "mine\n"
    );
    assert!(!dir.join("runs").exists());
}
