//! A quasi-static run (`run.solver = "relaxation"`, [`crate::sim::relax`])
//! to files: `scene.toml`, `load_steps.csv` (one row per load step, row 0
//! the initial state), a VTK frame per load step (`run.frame_format`;
//! no dump), `summary.json`. No checkpoint: such a run is not resumed.

use super::{dir, RunOptions, Summary};
use crate::base::error::{Error, Result};
use crate::input::scene::{relaxation_settings, Scene};
use crate::io::output::lock::DirLock;
use crate::io::output::run_files::AppendFile;
use crate::io::output::series::FrameSeries;
use crate::io::output::{create_out_dir, write_atomic};
use crate::sim::relax::{LoadStep, Relaxer};
use crate::sim::Simulation;
use std::time::Instant;

/// The load–displacement file of a quasi-static run.
pub const LOAD_STEPS_CSV: &str = "load_steps.csv";

/// The header of `load_steps.csv`: `step`, per constraint (fixed and
/// velocity boundaries, by name) its prescribed displacement `NAME_ux,
/// NAME_uy, NAME_uz` (nm) and reaction `NAME_fx, NAME_fy, NAME_fz` (nN),
/// then `residual` (out-of-balance over external force norm),
/// `iterations`, `broken_bonds`, `strain`, `external_work` and
/// `broken_energy` (aJ).
pub fn load_steps_header(sim: &Simulation) -> String {
    let mut h = String::from("step");
    for name in sim.constraint_names() {
        for c in ["ux", "uy", "uz", "fx", "fy", "fz"] {
            h.push_str(&format!(",{name}_{c}"));
        }
    }
    h.push_str(",residual,iterations,broken_bonds,strain,external_work,broken_energy\n");
    h
}

/// One row of `load_steps.csv` (numbers in shortest round-trip form).
pub fn load_steps_row(r: &LoadStep) -> String {
    let mut s = r.step.to_string();
    for (d, f) in r.displacements.iter().zip(&r.reactions) {
        for v in d.iter().chain(f.iter()) {
            s.push_str(&format!(",{v:?}"));
        }
    }
    s.push_str(&format!(
        ",{:?},{},{},{:?},{:?},{:?}\n",
        r.residual, r.iterations, r.broken_bonds, r.strain, r.external_work, r.broken_energy
    ));
    s
}

/// Runs a quasi-static scene into `opts.out` (a fresh run; `--force`
/// removes an earlier run's files, `load_steps.csv` among them). A load
/// step that does not converge is [`Error::NotConverged`], after the rows
/// of the steps before it are written.
pub fn run_relaxation(scene: &Scene, opts: &RunOptions) -> Result<Summary> {
    let settings = relaxation_settings(&scene.run)?;
    crate::sim::relax::check_supported(scene)?;
    let mut sim = Simulation::from_scene(scene)?;
    let mut relaxer = Relaxer::new(scene, &mut sim, settings)?;
    create_out_dir(&opts.out)?;
    let _lock = DirLock::acquire(&opts.out, "perinet run")?;
    dir::prepare_out_dir(opts, &scene.run.dump_file)?;
    let csv = opts.out.join(LOAD_STEPS_CSV);
    if csv.exists() {
        if !opts.force {
            return Err(Error::invalid(
                "--out",
                opts.out.display(),
                "holds a load_steps.csv of an earlier run (use --force to replace it)",
            ));
        }
        std::fs::remove_file(&csv).map_err(|e| Error::io(&csv, e))?;
    }
    let text = toml::to_string(scene).map_err(|e| Error::Output(format!("scene.toml: {e}")))?;
    write_atomic(&opts.out.join("scene.toml"), |w| {
        w.write_all(text.as_bytes())
    })?;
    let start = Instant::now();
    let mut rows = AppendFile::create(&csv)?;
    rows.append(load_steps_header(&sim).as_bytes())?;
    let mut series = FrameSeries::new(scene.run.frame_format);
    let first = relaxer.record(&mut sim, 0);
    rows.append(load_steps_row(&first).as_bytes())?;
    series.write_frame(&opts.out, 0, &sim, &sim.damage())?;
    let mut iterations = 0;
    for k in 1..=settings.load_steps {
        let r = match relaxer.load_step(&mut sim) {
            Ok(r) => r,
            Err(e) => {
                rows.sync()?;
                return Err(e);
            }
        };
        iterations += r.iterations;
        rows.append(load_steps_row(&r).as_bytes())?;
        series.write_frame(&opts.out, k as usize, &sim, &sim.damage())?;
    }
    rows.sync()?;
    let summary = relaxation_summary(scene, &sim, start.elapsed().as_secs_f64(), iterations);
    let json = serde_json::to_string_pretty(&summary)
        .map_err(|e| Error::Output(format!("summary.json: {e}")))?;
    write_atomic(&opts.out.join("summary.json"), |w| {
        w.write_all(json.as_bytes())
    })?;
    Ok(summary)
}

/// The summary of a finished quasi-static run: `steps` counts load
/// steps, `time_ns` is load steps × `load_step_ns`, the time step fields
/// are the model's stable explicit step (unused), the ledger fields hold
/// the relaxation's: its residual (strain + broken − external work) over
/// the external work.
fn relaxation_summary(scene: &Scene, sim: &Simulation, wall: f64, iterations: u64) -> Summary {
    let e = sim.energies();
    let m = sim.model();
    let ratio = e.residual.abs() / e.external_work.abs().max(f64::MIN_POSITIVE);
    let per_it = |count: usize| iterations as f64 * count as f64 / wall.max(1e-12);
    Summary {
        scene: scene.name.clone(),
        status: "completed".into(),
        error: None,
        nodes: m.len(),
        bonds: m.bond_count(),
        bytes_per_bond_entry: m.bytes_per_bond_entry(),
        peak_rss_bytes: super::peak_resident_bytes(),
        peak_rss_bytes_per_node: None,
        peak_rss_bytes_per_bond_entry: None,
        steps: sim.state().step,
        dt: sim.stable_dt(),
        adaptive_dt: false,
        dt_min: sim.stable_dt(),
        dt_max: sim.stable_dt(),
        dt_updates: 0,
        dt_limit: crate::sim::StepLimit::Bonds,
        stable_dt: sim.stable_dt(),
        stable_dt_pairs: None,
        dt_above_pair_limit: false,
        time_ns: sim.state().step as f64
            * relaxation_settings(&scene.run).map_or(0.0, |s| s.load_step_ns),
        wall_seconds: wall,
        node_steps_per_second: per_it(m.len()),
        bond_updates_per_second: per_it(m.bond_entries()),
        broken_bonds: sim.broken_count(),
        broken_energy: e.broken_energy,
        max_abs_residual: e.residual.abs(),
        max_kinetic: 0.0,
        residual_ratio: ratio,
        energy_conserved: true,
        energy_violation_step: None,
        neighbor_builds: Vec::new(),
        threads: rayon::current_num_threads(),
        perinet_version: env!("CARGO_PKG_VERSION").into(),
        relaxation_iterations: Some(iterations),
    }
}
