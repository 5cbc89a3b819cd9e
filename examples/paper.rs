//! The paper's three tests, reproduced: `cargo run --release --example paper`
//! runs Tests 1–3 (scenes/test{1,2,3}_*.toml) with and without van der
//! Waals over a seed ensemble, at half (and a quarter of) the time step and
//! at a larger horizon, measures each run (`perinet::verify::reproduce`), renders
//! the pictures at the paper's times and writes `validation/PAPER.md`,
//! `validation/paper/*.png` and `validation/paper/runs.json`.
//!
//! Runs already in `runs.json` are not run again (delete an entry, or the
//! file, to redo it), so an interrupted sweep continues where it stopped.
//! Flags:
//! - `--from-json`: run nothing; redraw the report from `runs.json` (the
//!   pictures need the first seed's run directories under target/paper/);
//! - `--only SCENE[,SCENE]`: run only these scenes (file stems);
//! - `--budget-minutes M`: start no new run after M minutes;
//! - `--cache FILE`: record runs in FILE (default validation/paper/runs.json);
//!   every `validation/paper/runs*.json` is read;
//! - `--refresh`: run the plan's entries of the chosen scenes again even
//!   when `runs.json` has them, replacing them (after a change that moves
//!   the numbers: `--refresh --only test1_stretch_vdw`, then commit
//!   runs.json and PAPER.md saying which change moved them);
//! - `--check`: run the committed entries of the chosen scenes again (every
//!   seed, into target/paper_check/; nothing committed is written) and
//!   compare each quantity's seed-ensemble mean with the committed one
//!   (`perinet::verify::ensemble`: within 2 combined standard errors, or
//!   bit-identical); prints the table, writes target/paper_check/CHECK.md
//!   and exits non-zero if a quantity fails. With `--only SCENES` and
//!   `--variants base,dt/2,...` (default `base`). With `--against FILE`
//!   (an earlier sweep's runs.json), nothing runs: the committed entries
//!   are compared with FILE's of the same scene, seed and variant, and
//!   the table goes to validation/paper/CHECK.md (after `--refresh`: the
//!   new sweep against the one it replaced).

use perinet::input::scene::Scene;
use perinet::io::viz::chart::{write_png, Chart, Series, PALETTE};
use perinet::io::viz::render::{self, ColorBy, Frame, Style, View};
use perinet::verify::ensemble::{self, Quantity};
use perinet::verify::reproduce::{measure, Measures};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Seeds of the ensemble: the scene's own seed and the next four.
const SEEDS: u64 = 5;

/// A variant of a scene's discretisation.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Variant {
    /// The scene as shipped.
    Base,
    /// `run.safety_factor` divided by this (dt/2, dt/4).
    Dt(u32),
    /// `bonds.horizon_factor` set to this.
    Horizon(f64),
}

impl Variant {
    fn name(self) -> String {
        match self {
            Variant::Base => "base".into(),
            Variant::Dt(k) => format!("dt/{k}"),
            Variant::Horizon(m) => format!("m={m}"),
        }
    }
}

/// What is run, in this order (cheap first, so an interrupted sweep has
/// the most complete tables): (test index, scene index, variant, seeds).
const PLAN: [(usize, usize, Variant, u64); 17] = [
    (0, 0, Variant::Base, SEEDS),
    (1, 0, Variant::Base, SEEDS),
    (1, 0, Variant::Dt(2), SEEDS),
    (0, 0, Variant::Dt(2), SEEDS),
    (1, 0, Variant::Dt(4), 2),
    (0, 0, Variant::Dt(4), 2),
    (0, 0, Variant::Horizon(4.0), 3),
    (1, 0, Variant::Horizon(4.0), 3),
    (0, 1, Variant::Base, SEEDS),
    (1, 1, Variant::Base, SEEDS),
    (1, 1, Variant::Dt(2), 3),
    (2, 0, Variant::Base, SEEDS),
    (2, 0, Variant::Dt(2), 2),
    (2, 1, Variant::Base, 2),
    (0, 1, Variant::Dt(2), 1),
    (1, 1, Variant::Dt(4), 1),
    (2, 1, Variant::Dt(2), 1),
];

/// One of the paper's tests: a scene without and one with van der Waals.
struct Test {
    id: &'static str,
    title: &'static str,
    scenes: [&'static str; 2],
    /// The paper's times, ns.
    times: &'static [f64],
    /// Frames to write (besides the scene's), ns.
    frames: &'static [f64],
    view: View,
    /// What the paper states and shows.
    paper: &'static str,
    /// What the scene had to assume.
    assumed: &'static str,
}

const TESTS: [Test; 3] = [
    Test {
        id: "test1",
        title: "Test 1: membrane stretching",
        scenes: ["test1_stretch", "test1_stretch_vdw"],
        times: &[4.5],
        frames: &[],
        view: View::Top,
        paper: "Two orthogonal families of fibers (σ = 0.15) in a 200 × 200 × 5 nm box, fibers of 100 nodes and 200 nm, 1 nm diameter; the right end (x ∈ [85, 100] nm) held, the left end pulled at 20 nm/ns in −x, initial velocities linear in x. Figure 3b shows the network at 4.5 ns with van der Waals forces, figure 3c without; \"the importance of including the molecular forces is demonstrated\". Darker is higher strain energy (log scale).",
        assumed: "The paper gives no number of fibers, no density, no crossover strength and no van der Waals parameters. The scenes (scenes/membrane.toml and test1_*.toml) assume 2 × 40 fibers, 1200 kg/m³, crossovers bonded with stiffness and stretch factors from the scene, contact of the fiber form within 1 nm, and Lennard-Jones van der Waals with ε and σ of scenes/test1_stretch_vdw.toml, shifted and capped. So the comparison is qualitative: the paper's figures against ours, and the size of the van der Waals effect on numbers the paper does not give.",
    },
    Test {
        id: "test2",
        title: "Test 2: membrane shearing",
        scenes: ["test2_shear", "test2_shear_vdw"],
        times: &[2.35, 3.1],
        frames: &[],
        view: View::Top,
        paper: "The membrane of Test 1; only the left end moves, at 50 nm/ns in +y, initial velocities linear in x (zero at the right end). Figures 4a, 4b: with van der Waals forces at 2.35 and 3.1 ns; 4c, 4d: without, at the same times. \"The dynamics, fracture patterns, and damage are drastically influenced by the inclusion of the nanoscale effects via van der Waals forces.\"",
        assumed: "As Test 1 (scenes/test2_*.toml): the same assumed fiber count, density, crossover and van der Waals parameters.",
    },
    Test {
        id: "test3",
        title: "Test 3: CNT pull-out",
        scenes: ["test3_pullout", "test3_pullout_vdw"],
        times: &[0.35, 0.67],
        frames: &[0.0, 0.05, 0.1, 0.15, 0.2, 0.25, 0.3, 0.35, 0.4, 0.45, 0.5, 0.55, 0.6, 0.65],
        view: View::Side,
        paper: "About 150 polymer chains (σ = 0.4, 1 nm diameter, 60 % volume fraction) in a cylinder of radius 24 nm around two CNTs (E = 40.5 GPa); chains held beyond a radius of 20 nm; the top of the left CNT pulled at 25 nm/ns; chains at rest initially; van der Waals forces included. Figure 5b and 5c: log strain energy at 0.35 and 0.67 ns, half of the system shown. The paper notes out-of-plane motion of the tubes and a shielding effect of the CNT at rest. It gives no pull-out force.",
        assumed: "The paper gives no chain length, CNT wall geometry or density, interface bond strength or van der Waals parameters; scenes/composite.toml and test3_*.toml assume 150 chains of 175 nodes, tubes of 19 nodes a ring at 1 nm, wall 0.34 nm, chain–CNT bonds within 1.5 nm. The paper's Test 3 has van der Waals forces; the run without them is ours, to size their effect.",
    },
];

#[derive(Clone, Debug, Serialize, Deserialize)]
struct Entry {
    scene: String,
    seed: u64,
    variant: String,
    sets: Vec<String>,
    measures: Measures,
}

type Cache = BTreeMap<String, Entry>;

fn key(scene: &str, seed: u64, variant: &str) -> String {
    format!("{scene}|{seed}|{variant}")
}

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn load_cache(p: &Path) -> Cache {
    std::fs::read_to_string(p)
        .ok()
        .and_then(|t| serde_json::from_str::<Vec<Entry>>(&t).ok())
        .map(|v| {
            v.into_iter()
                .map(|e| (key(&e.scene, e.seed, &e.variant), e))
                .collect()
        })
        .unwrap_or_default()
}

fn save_cache(p: &Path, c: &Cache) -> Result<(), Box<dyn std::error::Error>> {
    let v: Vec<&Entry> = c.values().collect();
    let json = serde_json::to_string_pretty(&v)?;
    perinet::io::output::write_atomic(p, |w| {
        std::io::Write::write_all(w, format!("{json}\n").as_bytes())
    })?;
    Ok(())
}

/// The directory name of a run: scene, seed and variant.
fn run_name(scene: &str, seed: u64, variant: &str) -> String {
    format!(
        "{scene}_{seed}_{}",
        variant.replace('/', "_").replace('=', "")
    )
}

fn run_dir(scene: &str, seed: u64, variant: &str) -> PathBuf {
    root()
        .join("target/paper")
        .join(run_name(scene, seed, variant))
}

/// Loads a scene of a test with its variant's overrides and the extra
/// frames.
fn scene_for(
    t: &Test,
    scene: &str,
    seed: u64,
    v: Variant,
) -> Result<(Scene, Vec<String>), Box<dyn std::error::Error>> {
    let path = root().join("scenes").join(format!("{scene}.toml"));
    let base = Scene::from_file(&path, &[])?;
    let mut sets = Vec::new();
    match v {
        Variant::Base => {}
        Variant::Dt(k) => sets.push(format!(
            "run.safety_factor={}",
            base.run.safety_factor / k as f64
        )),
        Variant::Horizon(m) => sets.push(format!("bonds.horizon_factor={m}")),
    }
    let mut frames: Vec<f64> = base.run.frames_ns.clone();
    frames.extend(t.frames.iter().copied());
    frames.extend(
        t.times
            .iter()
            .copied()
            .filter(|x| *x < base.run.duration_ns.unwrap_or(f64::INFINITY) - 1e-9),
    );
    frames.sort_by(f64::total_cmp);
    frames.dedup();
    sets.push(format!(
        "run.frames_ns=[{}]",
        frames
            .iter()
            .map(|x| format!("{x:?}"))
            .collect::<Vec<_>>()
            .join(",")
    ));
    let mut sc = Scene::from_file(&path, &sets)?;
    sc.seed = base.seed + seed;
    Ok((sc, sets))
}

/// Mean and sample standard deviation ([`ensemble::mean_var`]).
fn mean_sd(v: &[f64]) -> (f64, f64) {
    let (m, var) = ensemble::mean_var(v);
    (m, var.sqrt())
}

fn fmt(x: f64) -> String {
    if !x.is_finite() {
        "–".into()
    } else if x == 0.0 {
        "0".into()
    } else if x.abs() >= 1e4 || x.abs() < 1e-3 {
        format!("{x:.3e}")
    } else if x.abs() >= 100.0 {
        format!("{x:.1}")
    } else if x.abs() >= 10.0 {
        format!("{x:.2}")
    } else {
        format!("{x:.4}")
    }
}

/// The quantities of the tables ([`ensemble::quantities`]) and the wall
/// time.
fn quantities(t: &Test) -> Vec<Quantity> {
    let mut q = ensemble::quantities(t.times);
    q.push((
        "wall time (s)".into(),
        Box::new(|m: &Measures| m.wall_s),
        ensemble::Sense::Either,
    ));
    q
}

fn entries<'a>(c: &'a Cache, scene: &str, variant: &str) -> Vec<&'a Entry> {
    c.values()
        .filter(|e| e.scene == scene && e.variant == variant)
        .collect()
}

/// Renders the paper-time frames of the first seed's base runs, with and
/// without van der Waals, with one colour range and extent; returns the
/// markdown table (or a note when the run directories are missing).
fn pictures(t: &Test, out: &Path) -> Result<String, Box<dyn std::error::Error>> {
    let mut frames: Vec<(usize, usize, Frame)> = Vec::new();
    let mut missing = String::new();
    for (si, scene) in t.scenes.iter().enumerate() {
        let dir = run_dir(scene, 0, "base");
        if !dir.join("summary.json").exists() {
            missing.push_str(&format!(
                "(no picture of `{scene}`: its run directory {} is missing; run the example without --from-json)\n\n",
                dir.display()
            ));
            continue;
        }
        let files = render::frame_files(&dir)?;
        let all: Vec<Frame> = files
            .iter()
            .map(|p| Frame::read(p))
            .collect::<Result<_, _>>()?;
        for (k, &time) in t.times.iter().enumerate() {
            let f = all
                .iter()
                .min_by(|a, b| {
                    (a.time_ns - time)
                        .abs()
                        .total_cmp(&(b.time_ns - time).abs())
                })
                .ok_or("no frames")?;
            frames.push((si, k, f.clone()));
        }
    }
    let sc = Scene::from_file(
        &root().join("scenes").join(format!("{}.toml", t.scenes[0])),
        &[],
    )?;
    let whole = sc.cnt_materials();
    let mut style = Style {
        view: t.view,
        color: ColorBy::LogStrainEnergy,
        cut: !whole.is_empty(),
        whole,
        size: (900, 700),
        ..Style::default()
    };
    let refs: Vec<&Frame> = frames.iter().map(|f| &f.2).collect();
    let range = render::color_range(&refs, &style);
    let ext = render::extent(&refs, &style);
    let mut md =
        String::from("| t (ns) | without van der Waals | with van der Waals |\n|---|---|---|\n");
    for (k, &time) in t.times.iter().enumerate() {
        let mut cells = Vec::new();
        for si in 0..2 {
            let Some((_, _, f)) = frames.iter().find(|f| f.0 == si && f.1 == k) else {
                cells.push("–".to_string());
                continue;
            };
            style.title = format!(
                "{}, {}, seed 0",
                t.title,
                if si == 0 {
                    "no van der Waals"
                } else {
                    "van der Waals"
                }
            );
            let name = format!(
                "{}_{}_t{}.png",
                t.id,
                if si == 0 { "novdw" } else { "vdw" },
                time
            );
            render::draw_frame(&out.join(&name), f, &style, range, ext)?;
            cells.push(format!("![{name}](paper/{name})"));
        }
        md.push_str(&format!("| {time} | {} | {} |\n", cells[0], cells[1]));
    }
    md.push('\n');
    md.push_str(&missing);
    Ok(md)
}

/// Plots over seeds: broken bonds against time and the pulled boundary's
/// force against displacement, both scenes.
fn series_plots(t: &Test, c: &Cache, out: &Path) -> Result<String, Box<dyn std::error::Error>> {
    let mut b = Chart::new(
        format!("{}: bonds broken, every seed", t.title),
        "time (ns)",
        "bonds broken",
    );
    let mut f = Chart::new(
        format!("{}: force along the pulled boundary's velocity", t.title),
        "pulled boundary displacement (nm)",
        "force (nN), moving average ±2.5 %",
    );
    let mut i_chart = Chart::new(
        format!("{}: intact CNT–polymer bonds", t.title),
        "time (ns)",
        "intact interface bonds",
    );
    let mut any_interface = false;
    let mut sum_labelled = [false; 2];
    for (si, scene) in t.scenes.iter().enumerate() {
        let col = PALETTE[si];
        for (k, e) in entries(c, scene, "base").iter().enumerate() {
            let label = if k == 0 {
                format!(
                    "{} ({} seeds)",
                    if si == 0 {
                        "no van der Waals"
                    } else {
                        "van der Waals"
                    },
                    entries(c, scene, "base").len()
                )
            } else {
                String::new()
            };
            b = b.with(Series::line(label.clone(), e.measures.broken_series.clone()).color(col));
            let fs = &e.measures.force_series;
            f = f.with(
                Series::line(
                    label.clone(),
                    perinet::io::viz::series::moving_average(fs, (fs.len() / 40).max(1)),
                )
                .color(col),
            );
            if !e.measures.interface_by_tube.is_empty() {
                // Per tube (runs measured with the split): the pulled tube
                // is the one that lost the most interface bonds.
                any_interface = true;
                let tubes = &e.measures.interface_by_tube;
                let drop = |s: &Vec<(f64, f64)>| {
                    s.first().map_or(0.0, |a| a.1) - s.last().map_or(0.0, |a| a.1)
                };
                let pulled = (0..tubes.len())
                    .max_by(|&a, &b| drop(&tubes[a].1).total_cmp(&drop(&tubes[b].1)))
                    .unwrap_or(0);
                for (j, (_, ser)) in tubes.iter().enumerate() {
                    let what = if j == pulled {
                        "pulled tube"
                    } else {
                        "tube at rest"
                    };
                    let sc = if si == 0 { "no vdW" } else { "vdW" };
                    i_chart = i_chart.with(
                        Series::line(format!("{what}, {sc}, seed {}", e.seed), ser.clone())
                            .color(PALETTE[2 + 2 * si + usize::from(j != pulled)]),
                    );
                }
            } else if !e.measures.interface_series.is_empty() {
                any_interface = true;
                let l = if sum_labelled[si] {
                    String::new()
                } else {
                    sum_labelled[si] = true;
                    format!(
                        "both tubes, {}, other seeds",
                        if si == 0 { "no vdW" } else { "vdW" }
                    )
                };
                i_chart =
                    i_chart.with(Series::line(l, e.measures.interface_series.clone()).color(col));
            }
        }
    }
    let mut charts = vec![b, f];
    if any_interface {
        charts.push(i_chart);
    }
    let name = format!("{}_series.png", t.id);
    write_png(&out.join(&name), &charts, 1, (1000, 420))?;
    Ok(format!("![{name}](paper/{name})\n\n"))
}

fn section(t: &Test, c: &Cache, out: &Path) -> Result<String, Box<dyn std::error::Error>> {
    let mut md = format!(
        "## {}\n\n**The paper.** {}\n\n**Assumed here.** {}\n\n",
        t.title, t.paper, t.assumed
    );
    md.push_str(&format!(
        "### Pictures at the paper's times\n\nThe first seed (`{}`, `{}`), intact bonds coloured by log10 of the strain-energy density with one colour range for all the pictures of this test; broken bonds are not drawn.\n\n",
        t.scenes[0], t.scenes[1]
    ));
    md.push_str(&pictures(t, out)?);
    md.push_str(&series_plots(t, c, out)?);
    // Seed ensemble.
    let q = quantities(t);
    let (a, b) = (
        entries(c, t.scenes[0], "base"),
        entries(c, t.scenes[1], "base"),
    );
    md.push_str(&format!(
        "### Over seeds\n\nMean ± sample standard deviation over the seeds run ({} without, {} with van der Waals; seeds are the scene's seed + 0…4). Effect: the difference of the means (with − without) and its standard error sqrt(s₁²/n₁ + s₂²/n₂); |effect|/SE above about 3 is a difference the seeds cannot explain.\n\n",
        a.len(),
        b.len()
    ));
    md.push_str(
        "| quantity | without vdW | with vdW | effect ± SE | effect/SE |\n|---|---|---|---|---|\n",
    );
    for (label, f, _) in &q {
        let va: Vec<f64> = a.iter().map(|e| f(&e.measures)).collect();
        let vb: Vec<f64> = b.iter().map(|e| f(&e.measures)).collect();
        if va.is_empty() && vb.is_empty() {
            continue;
        }
        let ms = |v: &[f64]| {
            if v.is_empty() {
                (f64::NAN, f64::NAN)
            } else {
                mean_sd(v)
            }
        };
        let ((ma, sa), (mb, sb)) = (ms(&va), ms(&vb));
        let se = (sa * sa / va.len() as f64 + sb * sb / vb.len() as f64).sqrt();
        md.push_str(&format!(
            "| {label} | {} ± {} | {} ± {} | {} ± {} | {} |\n",
            fmt(ma),
            fmt(sa),
            fmt(mb),
            fmt(sb),
            fmt(mb - ma),
            fmt(se),
            if se > 0.0 && se.is_finite() {
                format!("{:.1}", (mb - ma) / se)
            } else {
                "–".into()
            }
        ));
    }
    md.push('\n');
    // Convergence.
    md.push_str("### Convergence in the time step and the horizon\n\nEach variant against the base run of the same seeds: mean over the seeds both have, and the mean relative change |variant − base| / |base| (in the base's seed spread units in brackets: |Δ mean| / sd over seeds of the base). dt/2 and dt/4 halve `run.safety_factor` (the adaptive step scales with it); m = 4 sets `bonds.horizon_factor` = 4 (3 in the scenes). A quantity is a property of the model when its change under dt/2 is well inside the seed spread.\n\n");
    for scene in t.scenes {
        let variants: Vec<String> = {
            let mut v: Vec<String> = c
                .values()
                .filter(|e| e.scene == scene && e.variant != "base")
                .map(|e| e.variant.clone())
                .collect();
            v.sort();
            v.dedup();
            v
        };
        if variants.is_empty() {
            continue;
        }
        md.push_str(&format!(
            "`{scene}`:\n\n| quantity | base | {} |\n|---|---|{}\n",
            variants.join(" | "),
            "---|".repeat(variants.len())
        ));
        let base = entries(c, scene, "base");
        for (label, f, _) in &q {
            let mut row = format!("| {label} |");
            let all_base: Vec<f64> = base.iter().map(|e| f(&e.measures)).collect();
            if all_base.iter().all(|x| *x == 0.0) {
                continue; // a term the scene does not have
            }
            let (_, sd_base) = mean_sd(&all_base);
            let mut first = true;
            for v in &variants {
                let pairs: Vec<(f64, f64)> = entries(c, scene, v)
                    .iter()
                    .filter_map(|e| {
                        let b = base.iter().find(|b| b.seed == e.seed)?;
                        Some((f(&b.measures), f(&e.measures)))
                    })
                    .collect();
                if first {
                    let (mb, _) = mean_sd(&all_base);
                    row.push_str(&format!(" {} (n = {}) |", fmt(mb), all_base.len()));
                    first = false;
                }
                if pairs.is_empty() {
                    row.push_str(" – |");
                    continue;
                }
                let mv = pairs.iter().map(|p| p.1).sum::<f64>() / pairs.len() as f64;
                let mb = pairs.iter().map(|p| p.0).sum::<f64>() / pairs.len() as f64;
                let rel = pairs
                    .iter()
                    .map(|p| {
                        if p.0 != 0.0 {
                            ((p.1 - p.0) / p.0).abs()
                        } else {
                            (p.1 - p.0).abs()
                        }
                    })
                    .sum::<f64>()
                    / pairs.len() as f64;
                row.push_str(&format!(
                    " {} (n = {}; {:.1} %; {:.2} sd) |",
                    fmt(mv),
                    pairs.len(),
                    100.0 * rel,
                    if sd_base > 0.0 {
                        (mv - mb).abs() / sd_base
                    } else {
                        f64::NAN
                    }
                ));
            }
            md.push_str(&row);
            md.push('\n');
        }
        md.push('\n');
    }
    Ok(md)
}

/// `--check`: the committed entries of the chosen scenes and variants run
/// again with their own overrides and seeds into target/paper_check/, and
/// each quantity's ensemble compared with the committed one
/// ([`ensemble::compare`]). Returns whether every quantity passed.
fn check(
    committed: &Cache,
    only: Option<&[String]>,
    variants: &[String],
    against: Option<&Cache>,
) -> Result<bool, Box<dyn std::error::Error>> {
    let dir = root().join("target/paper_check");
    std::fs::create_dir_all(&dir)?;
    let mut md = match against {
        None => format!(
            "# Paper check (`cargo run --release --example paper -- --check`), perinet {}\n\n\
             Each quantity's mean over the committed seeds (validation/paper/runs.json) against \
             its mean over the same seeds run again: pass within {} combined standard errors, or \
             bit-identical.\n\n",
            env!("PERINET_GIT_COMMIT"),
            ensemble::Z_LIMIT
        ),
        Some(_) => format!(
            "# Paper check of a new sweep (`cargo run --release --example paper -- --check \
             --against OLD.json`), perinet {}\n\n\
             Each quantity's mean over the earlier sweep's seeds (\"committed\") against its mean \
             over the same seeds in validation/paper/runs.json (\"today\"): pass within {} \
             combined standard errors, or bit-identical.\n\n",
            env!("PERINET_GIT_COMMIT"),
            ensemble::Z_LIMIT
        ),
    };
    let (mut ok, mut compared) = (true, 0usize);
    for t in &TESTS {
        for scene in t.scenes {
            if only.is_some_and(|o| !o.iter().any(|s| s == scene)) {
                continue;
            }
            for v in variants {
                let (old, new) = match against {
                    None => {
                        let old: Vec<&Entry> = entries(committed, scene, v);
                        let new = old
                            .iter()
                            .map(|e| rerun(t, e, &dir))
                            .collect::<Result<Vec<_>, _>>()?;
                        (old, new)
                    }
                    // The earlier sweep's entries that the new one has.
                    Some(prev) => entries(prev, scene, v)
                        .into_iter()
                        .filter_map(|e| {
                            let k = key(&e.scene, e.seed, &e.variant);
                            committed.get(&k).map(|n| (e, n.measures.clone()))
                        })
                        .unzip(),
                };
                if old.is_empty() {
                    continue;
                }
                let a: Vec<(u64, &Measures)> = old.iter().map(|e| (e.seed, &e.measures)).collect();
                let b: Vec<(u64, &Measures)> =
                    old.iter().zip(&new).map(|(e, m)| (e.seed, m)).collect();
                let rows = ensemble::compare(&ensemble::quantities(t.times), &a, &b);
                md.push_str(&check_table(scene, v, old.len(), &rows));
                compared += rows.len();
                ok &= rows.iter().all(|r| r.failure.is_none());
            }
        }
    }
    if compared == 0 {
        md.push_str("**FAIL**: no committed entry matched the scenes and variants asked for.\n");
        ok = false;
    } else {
        md.push_str(&format!(
            "**{}**: {compared} quantities compared.\n",
            if ok { "PASS" } else { "FAIL" }
        ));
    }
    print!("{md}");
    let to = match against {
        None => dir.join("CHECK.md"),
        Some(_) => root().join("validation/paper/CHECK.md"),
    };
    perinet::io::output::write_atomic(&to, |w| std::io::Write::write_all(w, md.as_bytes()))?;
    Ok(ok)
}

/// One committed entry run again (its scene with its own overrides and
/// seed) into `dir` and measured.
fn rerun(t: &Test, e: &Entry, dir: &Path) -> Result<Measures, Box<dyn std::error::Error>> {
    let path = root().join("scenes").join(format!("{}.toml", e.scene));
    let base = Scene::from_file(&path, &[])?;
    let mut sc = Scene::from_file(&path, &e.sets)?;
    sc.seed = base.seed + e.seed;
    let out = dir.join(run_name(&e.scene, e.seed, &e.variant));
    let (m, wall) = run_and_measure(&sc, &out, t.times)?;
    eprintln!("checked {}|{}|{}: {wall:.1} s", e.scene, e.seed, e.variant);
    let _ = std::fs::remove_dir_all(&out);
    Ok(m)
}

/// Runs `sc` into `dir` (replacing an earlier run there) and measures it
/// at the paper's `times`; returns the measures and the seconds it took.
fn run_and_measure(
    sc: &Scene,
    dir: &Path,
    times: &[f64],
) -> Result<(Measures, f64), Box<dyn std::error::Error>> {
    let opts = perinet::io::run::RunOptions {
        out: dir.to_path_buf(),
        force: true,
        ..Default::default()
    };
    let t0 = Instant::now();
    perinet::io::run::run_scene(sc, &opts)?;
    Ok((measure(dir, sc, times)?, t0.elapsed().as_secs_f64()))
}

/// The markdown table of one scene's check.
fn check_table(scene: &str, variant: &str, n: usize, rows: &[ensemble::Row]) -> String {
    let mut md = format!(
        "## `{scene}`, {variant}, {n} seeds\n\n| quantity | committed mean ± SE | today mean ± SE | z | verdict |\n|---|---|---|---|---|\n"
    );
    for r in rows {
        md.push_str(&format!(
            "| {} | {} ± {} | {} ± {} | {} | {} |\n",
            r.quantity,
            fmt(r.committed.0),
            fmt(r.committed.1),
            fmt(r.today.0),
            fmt(r.today.1),
            if r.z.is_finite() {
                format!("{:.2}", r.z)
            } else {
                "–".into()
            },
            r.failure
                .as_deref()
                .map_or("pass".to_string(), |w| format!("**FAIL**: {w}"))
        ));
    }
    md.push('\n');
    md
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let from_json = args.iter().any(|a| a == "--from-json");
    let only: Option<Vec<String>> = args
        .iter()
        .position(|a| a == "--only")
        .and_then(|k| args.get(k + 1))
        .map(|s| s.split(',').map(str::to_string).collect());
    let budget_s: f64 = args
        .iter()
        .position(|a| a == "--budget-minutes")
        .and_then(|k| args.get(k + 1))
        .and_then(|s| s.parse::<f64>().ok())
        .map_or(f64::INFINITY, |m| 60.0 * m);
    let out = root().join("validation/paper");
    std::fs::create_dir_all(&out)?;
    // `--cache FILE`: another cache (for a second sweep beside a first);
    // entries of every `runs*.json` in validation/paper/ are read.
    let cache_path = args
        .iter()
        .position(|a| a == "--cache")
        .and_then(|k| args.get(k + 1))
        .map_or_else(|| out.join("runs.json"), PathBuf::from);
    let mut cache = load_cache(&cache_path);
    for e in std::fs::read_dir(&out)? {
        let p = e?.path();
        let n = p
            .file_name()
            .map(|n| n.to_string_lossy().to_string())
            .unwrap_or_default();
        if n.starts_with("runs") && n.ends_with(".json") && p != cache_path {
            for (k, v) in load_cache(&p) {
                cache.entry(k).or_insert(v);
            }
        }
    }
    if args.iter().any(|a| a == "--check") {
        let variants: Vec<String> = args
            .iter()
            .position(|a| a == "--variants")
            .and_then(|k| args.get(k + 1))
            .map_or_else(
                || vec!["base".into()],
                |s| s.split(',').map(str::to_string).collect(),
            );
        let committed = load_cache(&out.join("runs.json"));
        let against = match args.iter().position(|a| a == "--against") {
            Some(k) => {
                let p = args.get(k + 1).ok_or("--against needs a runs.json file")?;
                let c = load_cache(Path::new(p));
                if c.is_empty() {
                    return Err(format!("--against {p}: no entries read").into());
                }
                Some(c)
            }
            None => None,
        };
        if !check(&committed, only.as_deref(), &variants, against.as_ref())? {
            std::process::exit(1);
        }
        return Ok(());
    }
    // `--refresh`: run the plan's entries (of `--only`'s scenes) again even
    // when they are recorded, replacing them: the one command that
    // refreshes the committed numbers after a change that moves them.
    let refresh = args.iter().any(|a| a == "--refresh");
    let start = Instant::now();
    // `--remeasure`: measure again every entry whose run directory is kept
    // (the first seed's base runs), e.g. after `measure` learnt more.
    if args.iter().any(|a| a == "--remeasure") {
        for (k, e) in cache.iter_mut() {
            let dir = run_dir(&e.scene, e.seed, &e.variant);
            let Some(t) = TESTS.iter().find(|t| t.scenes.contains(&e.scene.as_str())) else {
                continue;
            };
            if dir.join("summary.json").exists() {
                let sc = Scene::from_file(&dir.join("scene.toml"), &[])?;
                e.measures = measure(&dir, &sc, t.times)?;
                eprintln!("remeasured {k}");
            }
        }
        let mut disk = load_cache(&cache_path);
        for (k, e) in &cache {
            if disk.contains_key(k) {
                disk.insert(k.clone(), e.clone());
            }
        }
        save_cache(&cache_path, &disk)?;
    }
    if !from_json {
        // Cheap runs first: the plan in order, seeds in order.
        for &(ti, si, v, n) in &PLAN {
            let t = &TESTS[ti];
            {
                let scene = t.scenes[si];
                if only.as_ref().is_some_and(|o| !o.iter().any(|s| s == scene)) {
                    continue;
                }
                for seed in 0..n {
                    let k = key(scene, seed, &v.name());
                    if cache.contains_key(&k) && !refresh {
                        continue;
                    }
                    if start.elapsed().as_secs_f64() > budget_s {
                        eprintln!("budget reached; not running {k}");
                        continue;
                    }
                    let (sc, sets) = scene_for(t, scene, seed, v)?;
                    let dir = run_dir(scene, seed, &v.name());
                    let (m, wall) = run_and_measure(&sc, &dir, t.times)?;
                    eprintln!(
                        "{k}: {} of {} bonds broken, residual/KE {:.2e}, {wall:.1} s",
                        m.broken_bonds, m.bonds, m.residual_ratio
                    );
                    cache.insert(
                        k,
                        Entry {
                            scene: scene.into(),
                            seed,
                            variant: v.name(),
                            sets,
                            measures: m,
                        },
                    );
                    // Merge with what is on disk (another sweep may share it).
                    let mut disk = load_cache(&cache_path);
                    let k = key(scene, seed, &v.name());
                    disk.insert(k.clone(), cache[&k].clone());
                    save_cache(&cache_path, &disk)?;
                    // Keep only the first seed's base runs (the pictures).
                    if !(seed == 0 && v == Variant::Base) {
                        let _ = std::fs::remove_dir_all(&dir);
                    }
                }
            }
        }
    }
    let mut md = String::from("# The paper's three tests, reproduced\n\n");
    md.push_str("Generated by `cargo run --release --example paper` (which writes this file, `validation/paper/*.png` and `validation/paper/runs.json`; `--from-json` redraws from the committed runs). Every number below is measured by that command from the runs' own outputs (`perinet::verify::reproduce`). Runs already in `runs.json` are reused; a full sweep from nothing costs the sum of the wall times in `runs.json`");
    let total: f64 = cache.values().map(|e| e.measures.wall_s).sum();
    md.push_str(&format!(
        " ({:.0} s of runs for the {} runs below, on this 2-core machine, beside other work).\n\n",
        total,
        cache.len()
    ));
    md.push_str("Paper: Bobaru & Silling, *Peridynamic 3D models of nanofiber networks and carbon nanotube-reinforced composites* (`../shared/seed/`). Its evidence is figures 3–5: deformed networks coloured by the logarithm of the strain energy at stated times. It gives no numbers to compare with, so the tables below give the numbers that carry its claims, with their spread over seeds and their change under a smaller time step and a larger horizon.\n\n");
    md.push_str(
        &std::fs::read_to_string(root().join("validation/paper/READING.md")).unwrap_or_default(),
    );
    for t in &TESTS {
        md.push_str(&section(t, &cache, &out)?);
    }
    md.push_str(&test3_extra(&cache));
    perinet::io::output::write_atomic(&root().join("validation/PAPER.md"), |w| {
        std::io::Write::write_all(w, md.as_bytes())
    })?;
    eprintln!("wrote validation/PAPER.md ({} runs)", cache.len());
    Ok(())
}

/// Test 3's pull-out force and interfacial shear stress.
fn test3_extra(c: &Cache) -> String {
    // The pulled tube: diameter 6 nm, embedded over the matrix height
    // z ∈ [0, 20] nm at the start (scenes/composite.toml).
    const D_NM: f64 = 6.0;
    const EMBEDDED_NM: f64 = 20.0;
    let mut md = String::from("### Test 3: pull-out force and interfacial shear stress\n\nτ = F_peak / (π D L), D = 6 nm, L = 20 nm (the tube's length inside the matrix at the start): the mean interfacial shear stress at the peak force, 1 nN/nm² = 1 GPa. For a single-walled tube in polystyrene, molecular mechanics gives an interfacial shear stress of about 160 MPa (Liao & Li, Appl. Phys. Lett. 79, 4225 (2001)), i.e. of order 10² MPa.\n\n| scene | seeds | peak force (nN) | filtered peak (nN) | τ from the filtered peak (MPa) | displacement at the peak (nm) |\n|---|---|---|---|---|---|\n");
    for scene in ["test3_pullout", "test3_pullout_vdw"] {
        let e = entries(c, scene, "base");
        if e.is_empty() {
            continue;
        }
        let p: Vec<f64> = e
            .iter()
            .filter_map(|e| e.measures.peaks.first().map(|p| p.peak_nn))
            .collect();
        let pf: Vec<f64> = e
            .iter()
            .filter_map(|e| e.measures.peaks.first().map(|p| p.peak_filtered_nn))
            .collect();
        let dp: Vec<f64> = e
            .iter()
            .filter_map(|e| e.measures.peaks.first().map(|p| p.displacement_at_peak_nm))
            .collect();
        let tau: Vec<f64> = pf
            .iter()
            .map(|f| 1000.0 * f / (std::f64::consts::PI * D_NM * EMBEDDED_NM))
            .collect();
        let ms = |v: &[f64]| {
            let (m, s) = mean_sd(v);
            format!("{} ± {}", fmt(m), fmt(s))
        };
        md.push_str(&format!(
            "| `{scene}` | {} | {} | {} | {} | {} |\n",
            e.len(),
            ms(&p),
            ms(&pf),
            ms(&tau),
            ms(&dp)
        ));
    }
    md.push('\n');
    md
}
