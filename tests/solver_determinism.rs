//! Bit-for-bit reproducibility: across thread counts, across a stop and
//! resume, and across a real kill of the `perinet` process and
//! `perinet run --resume`.

use perinet::input::scene::Scene;
use perinet::io::checkpoint::{self, CheckpointMeta};
use perinet::io::run::{self, RunOptions};
use perinet::sim::Simulation;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

mod common;
use common::{manifest, sets};

/// Test 1 (membrane stretching, contact on) with `count` + `count` fibers
/// of 100 nodes and the critical stretch lowered to 0.05, so that bonds
/// break within a few hundred steps at the paper's 20 nm/ns.
fn stretch_scene(count: usize, extra: &[&str]) -> Scene {
    let c0 = format!("families.0.count={count}");
    let c1 = format!("families.1.count={count}");
    let mut s = sets(&[&c0, &c1, "materials.0.critical_stretch=0.05"]);
    s.extend(sets(extra));
    Scene::from_file(&manifest("scenes/test1_stretch.toml"), &s).unwrap()
}

struct Final {
    pos: Vec<u64>,
    vel: Vec<u64>,
    force: Vec<u64>,
    broken: Vec<Vec<u8>>,
    energies: Vec<u64>,
    broken_count: usize,
}

fn bits3(v: &[perinet::base::geometry::Vec3]) -> Vec<u64> {
    v.iter()
        .flat_map(|p| p.iter().map(|c| c.to_bits()))
        .collect()
}

fn run_in_pool(threads: usize, steps: u64) -> Final {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        assert_eq!(rayon::current_num_threads(), threads);
        // All 40 + 40 fibers: 8000 nodes, eight work chunks of 1024 nodes,
        // so that eight threads all have work.
        let sc = stretch_scene(40, &[]);
        let mut sim = Simulation::from_scene(&sc).unwrap();
        assert!(sim.terms().iter().any(|t| t.name() == "contact"));
        let mut energies = Vec::new();
        for n in 1..=steps {
            if let Some(e) = sim.step(n.is_multiple_of(50)).unwrap() {
                energies.extend(
                    [
                        e.kinetic,
                        e.strain,
                        e.total,
                        e.external_work,
                        e.damage_max,
                        e.damage_mean,
                    ]
                    .map(f64::to_bits),
                );
                energies.extend(e.terms.iter().map(|t| t.1.to_bits()));
                energies.extend(
                    e.reactions
                        .iter()
                        .flat_map(|r| r.iter().map(|c| c.to_bits())),
                );
                energies.push(e.broken_bonds as u64);
            }
        }
        Final {
            pos: bits3(&sim.state().pos),
            vel: bits3(&sim.state().vel),
            force: bits3(&sim.state().force),
            broken: (0..sim.bonds().families())
                .map(|f| sim.bonds().broken_bytes(f))
                .collect(),
            energies,
            broken_count: sim.broken_count(),
        }
    })
}

#[test]
fn results_do_not_depend_on_the_thread_count() {
    // The adaptive step (contact on) is shorter than the bonds' step: 700
    // steps reach the first breaks.
    let steps = 700;
    let one = run_in_pool(1, steps);
    assert!(
        one.broken_count > 0,
        "bonds break in the run (flags are compared)"
    );
    eprintln!("{} bonds broken in {steps} steps", one.broken_count);
    for threads in [2, 8] {
        let other = run_in_pool(threads, steps);
        assert!(
            one.pos == other.pos,
            "positions differ with {threads} threads"
        );
        assert!(
            one.vel == other.vel,
            "velocities differ with {threads} threads"
        );
        assert!(
            one.force == other.force,
            "forces differ with {threads} threads"
        );
        assert!(
            one.broken == other.broken,
            "broken flags differ with {threads} threads"
        );
        assert!(
            one.energies == other.energies,
            "energies differ with {threads} threads"
        );
    }
}

/// Every file of `dir` (name → bytes), without `summary.json` (it holds
/// wall times) and temporary files.
fn files(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap())
        .filter(|e| e.file_type().unwrap().is_file())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n != "summary.json" && !n.ends_with(".tmp"))
        .map(|n| {
            let b = std::fs::read(dir.join(&n)).unwrap();
            (n, b)
        })
        .collect();
    v.sort();
    v
}

fn assert_same_files(a: &Path, b: &Path, what: &str) {
    let fa = files(a);
    let fb = files(b);
    let na: Vec<&str> = fa.iter().map(|f| f.0.as_str()).collect();
    let nb: Vec<&str> = fb.iter().map(|f| f.0.as_str()).collect();
    assert_eq!(na, nb, "{what}: file sets differ");
    for ((name, x), (_, y)) in fa.iter().zip(&fb) {
        if x != y {
            let at = x
                .iter()
                .zip(y)
                .position(|(p, q)| p != q)
                .unwrap_or(x.len().min(y.len()));
            panic!(
                "{what}: {name} differs (lengths {} and {}, first difference at byte {at})",
                x.len(),
                y.len()
            );
        }
    }
}

fn summary_status(dir: &Path) -> (String, u64) {
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    (
        s["status"].as_str().unwrap().to_string(),
        s["steps"].as_u64().unwrap(),
    )
}

/// The header of a checkpoint file (None if there is none yet, or it is
/// not a whole checkpoint).
fn checkpoint_meta(path: &Path) -> Option<CheckpointMeta> {
    checkpoint::read_meta(path).ok()
}

/// `perinet run --resume DIR --quiet`.
fn resume_cli(dir: &Path) -> std::process::Output {
    perinet()
        .arg("run")
        .arg("--resume")
        .arg(dir)
        .arg("--quiet")
        .output()
        .unwrap()
}

/// Runs the stop/resume comparison on the stretch scene with `extra`
/// overrides; `tag` names the output directories.
fn stop_and_resume(tag: &str, extra: &[&str]) {
    let total = 400u64;
    let probe = Simulation::from_scene(&stretch_scene(20, extra)).unwrap();
    let dt = probe.dt();
    // Frames at steps 60, 170 and 260 (and the final one at 400).
    let frames = format!(
        "run.frames_ns=[{:e}, {:e}, {:e}]",
        60.3 * dt,
        170.2 * dt,
        259.8 * dt
    );
    let mut all = vec!["run.checkpoint_every=50", "run.energy_every=10", &frames];
    all.extend_from_slice(extra);
    let sc = stretch_scene(20, &all);
    let opts = |dir: &Path, stop: Option<u64>| RunOptions {
        out: dir.to_path_buf(),
        steps: Some(total),
        stop_after: stop,
        ..Default::default()
    };

    // A: uninterrupted.
    let a = common::tmp_path(&format!("{tag}_a"));
    let sa = run::run_scene(&sc, &opts(&a, None)).unwrap();
    assert_eq!(sa.status, "completed");
    assert_eq!(sa.steps, total);
    assert!(sa.broken_bonds > 0);
    for k in 0..4 {
        assert!(a.join(format!("frame_{k:04}.vtk")).exists(), "frame {k}");
    }

    // B: stopped after 130 steps (not a multiple of 50), then resumed.
    let b = common::tmp_path(&format!("{tag}_b"));
    let sb = run::run_scene(&sc, &opts(&b, Some(130))).unwrap();
    assert_eq!(sb.status, "stopped");
    assert_eq!(sb.steps, 130);
    assert_eq!(
        checkpoint_meta(&b.join("checkpoint.bin")).unwrap().step,
        130
    );
    let rb = run::resume(&b, &opts(&b, None)).unwrap();
    assert_eq!(rb.status, "completed");
    assert_eq!(rb.steps, total);
    assert_eq!(summary_status(&b), ("completed".to_string(), total));
    assert_same_files(&a, &b, "stop at 130 + resume");

    // C: a crash between two checkpoints, simulated: stop at 100 (the
    // checkpoint there is kept aside), run on to step 177 (rows, a frame
    // at 170 and dump records past the checkpoint), then put the step-100
    // checkpoint back: the directory is then as a kill between steps 100
    // and 150 leaves it, with files longer than the checkpoint records.
    // Resuming must truncate them and redo the steps.
    let c = common::tmp_path(&format!("{tag}_c"));
    run::run_scene(&sc, &opts(&c, Some(100))).unwrap();
    let saved = std::fs::read(c.join("checkpoint.bin")).unwrap();
    assert_eq!(
        checkpoint_meta(&c.join("checkpoint.bin")).unwrap().step,
        100
    );
    let mid = run::resume(&c, &opts(&c, Some(77))).unwrap();
    assert_eq!(mid.steps, 177);
    let long_csv = std::fs::metadata(c.join("energy.csv")).unwrap().len();
    std::fs::write(c.join("checkpoint.bin"), &saved).unwrap();
    let meta = checkpoint_meta(&c.join("checkpoint.bin")).unwrap();
    assert!(
        meta.energy_csv_len < long_csv,
        "the files run past the checkpoint"
    );
    let rc = run::resume(&c, &opts(&c, None)).unwrap();
    assert_eq!(rc.steps, total);
    assert_same_files(&a, &c, "crash after 177 with checkpoint at 100 + resume");
}

#[test]
fn stop_and_resume_is_bit_identical_to_an_uninterrupted_run() {
    stop_and_resume("resume", &[]);
}

/// The adaptive time step with van der Waals on, a run bounded by time
/// (frames by time): the step changes at list rebuilds, and the files are
/// the same bits on 1 and 2 threads and after a stop (at a step that is not
/// a checkpoint) and a resume, whose lists are rebuilt from the
/// checkpoint's build positions.
#[test]
fn adaptive_step_is_bit_identical_across_threads_and_resume() {
    let sc = stretch_scene(
        12,
        &[
            "vdw={}",
            "run.duration_ns=0.12",
            "run.checkpoint_every=40",
            "run.energy_every=10",
            "run.frames_ns=[0.04, 0.08]",
        ],
    );
    let opts = |dir: &Path, stop: Option<u64>| RunOptions {
        out: dir.to_path_buf(),
        steps: None,
        stop_after: stop,
        ..Default::default()
    };
    let in_pool = |threads: usize, dir: &Path| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| run::run_scene(&sc, &opts(dir, None)).unwrap())
    };
    let a = common::tmp_path("adaptive_a");
    let sa = in_pool(2, &a);
    assert_eq!(sa.status, "completed");
    assert!(sa.adaptive_dt, "contact and vdW on: adaptive");
    assert!(
        sa.dt_updates > 3,
        "the step changed: {} updates",
        sa.dt_updates
    );
    assert!(sa.dt_min < sa.dt_max);
    assert!(
        (sa.time_ns - 0.12).abs() <= 0.5 * sa.dt_max,
        "ends at the duration: {}",
        sa.time_ns
    );
    for k in 0..3 {
        assert!(a.join(format!("frame_{k:04}.vtk")).exists(), "frame {k}");
    }
    let one = common::tmp_path("adaptive_one");
    in_pool(1, &one);
    assert_same_files(&a, &one, "adaptive step, 1 vs 2 threads");
    let b = common::tmp_path("adaptive_b");
    let stopped = run::run_scene(&sc, &opts(&b, Some(97))).unwrap();
    assert_eq!(stopped.status, "stopped");
    let rb = run::resume(&b, &opts(&b, None)).unwrap();
    assert_eq!(rb.status, "completed");
    assert_eq!(rb.steps, sa.steps);
    assert_same_files(&a, &b, "adaptive step, stop at 97 + resume");
}

#[test]
fn checkpoint_header_keeps_floats_bit_for_bit() {
    // Write a checkpoint and read it back into a simulation of the same
    // scene: the state must come back bit for bit. The header's floats are
    // set to 9.414069767288701e-4 (the default dt of Test 1 before the
    // short-range terms), a value serde_json without its float_roundtrip
    // feature parses back as 9.4140697672887e-4 (one ulp off). A run of
    // the stretch scene hits the same: after 20 steps its power
    // 1.0956786339528815 reads back as 1.0956786339528817.
    let bad: f64 = 9.414069767288701e-4;
    let sc = stretch_scene(20, &["run.dt_ns=9.414069767288701e-4"]);
    let mut sim = Simulation::from_scene(&sc).unwrap();
    assert_eq!(sim.dt().to_bits(), bad.to_bits());
    for _ in 0..20 {
        sim.step(false).unwrap();
    }
    sim.set_external_work(bad, bad);
    let dir = common::tmp_path("ck_roundtrip");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("checkpoint.bin");
    let meta = CheckpointMeta {
        total_steps: 100,
        dt: sim.dt(),
        ..CheckpointMeta::of(&sim)
    };
    perinet::io::checkpoint::write(&path, &sim, &meta).unwrap();
    let mut back = Simulation::from_scene(&sc).unwrap();
    let got = perinet::io::checkpoint::read(&path, &mut back).expect("checkpoint reads back");
    assert_eq!(got.dt.to_bits(), sim.dt().to_bits(), "dt");
    assert_eq!(back.state().step, sim.state().step);
    assert!(
        bits3(&back.state().pos) == bits3(&sim.state().pos),
        "positions"
    );
    assert!(
        bits3(&back.state().vel) == bits3(&sim.state().vel),
        "velocities"
    );
    assert!(
        bits3(&back.state().force) == bits3(&sim.state().force),
        "forces"
    );
    assert_eq!(
        back.state().external_work.to_bits(),
        sim.state().external_work.to_bits(),
        "external work {:e} read back as {:e}",
        sim.state().external_work,
        back.state().external_work
    );
    assert_eq!(
        back.state().power.to_bits(),
        sim.state().power.to_bits(),
        "power {:e} read back as {:e}",
        sim.state().power,
        back.state().power
    );
}

fn perinet() -> Command {
    Command::new(env!("CARGO_BIN_EXE_perinet"))
}

/// Starts `perinet run` on Test 1 into `dir`.
fn spawn_run(dir: &Path, steps: u64, extra: &[&str]) -> std::process::Child {
    let mut cmd = perinet();
    cmd.arg("run")
        .arg(manifest("scenes/test1_stretch.toml"))
        .arg("--out")
        .arg(dir)
        .arg("--quiet")
        .arg("--steps")
        .arg(steps.to_string());
    for s in extra {
        cmd.arg("--set").arg(s);
    }
    cmd.stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

fn wait_until(deadline: Duration, mut cond: impl FnMut() -> bool) -> bool {
    let t = Instant::now();
    while t.elapsed() < deadline {
        if cond() {
            return true;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    false
}

/// Runs Test 1 uninterrupted and, in another directory, kills it in the
/// middle and resumes it with `perinet run --resume`; the files must be
/// the same bytes.
fn kill_and_resume(tag: &str, more: &[&str]) {
    // 3000 steps of Test 1 with 20 + 20 fibers (4000 nodes) take a few
    // seconds; checkpoints every 250 steps, frames at 0.5, 1, 2, 3, 4 ns.
    let steps = 3000;
    let mut extra = vec![
        "families.0.count=20",
        "families.1.count=20",
        "run.checkpoint_every=250",
        "run.energy_every=50",
        "run.frames_ns=[0.5, 1.0, 2.0, 3.0, 4.0]",
    ];
    extra.extend_from_slice(more);
    let reference = common::tmp_path(&format!("{tag}_ref"));
    let out = spawn_run(&reference, steps, &extra)
        .wait_with_output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(summary_status(&reference), ("completed".to_string(), steps));

    let dir = common::tmp_path(&format!("{tag}_run"));
    let mut child = spawn_run(&dir, steps, &extra);
    // Kill it in the middle: after a checkpoint past step 1000 exists, and
    // while the process is still running.
    let ck = dir.join("checkpoint.bin");
    let reached = wait_until(Duration::from_secs(60), || {
        checkpoint_meta(&ck).is_some_and(|m| m.step >= 1000)
    });
    assert!(reached, "no checkpoint past step 1000");
    std::thread::sleep(Duration::from_millis(100));
    assert!(
        child.try_wait().unwrap().is_none(),
        "the run ended before it could be killed: make it longer"
    );
    child.kill().unwrap();
    let status = child.wait().unwrap();
    assert!(!status.success());
    let at = checkpoint_meta(&ck).unwrap().step;
    eprintln!("killed; last checkpoint at step {at} of {steps}");
    assert!(at < steps && at.is_multiple_of(250), "checkpoint step {at}");
    assert!(
        !dir.join("summary.json").exists(),
        "a killed run writes no summary"
    );

    let out = resume_cli(&dir);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(summary_status(&dir), ("completed".to_string(), steps));
    for name in ["energy.csv", "dump.lammpstrj"] {
        let x = std::fs::read(reference.join(name)).unwrap();
        let y = std::fs::read(dir.join(name)).unwrap();
        assert!(x == y, "{name} differs after kill + resume");
    }
    assert_same_files(&reference, &dir, "kill + resume");
}

#[test]
fn killed_process_resumes_to_the_same_bytes() {
    kill_and_resume("kill", &[]);
}

#[test]
fn resume_without_a_checkpoint_fails_clearly() {
    // Killed before its first checkpoint (checkpoint_every = 0: only at
    // the end): there is nothing to resume from.
    let dir = common::tmp_path("kill_early");
    let mut child = spawn_run(&dir, 20_000, &["run.checkpoint_every=0"]);
    let started = wait_until(Duration::from_secs(60), || dir.join("energy.csv").exists());
    assert!(started);
    assert!(child.try_wait().unwrap().is_none());
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(!dir.join("checkpoint.bin").exists());
    let out = resume_cli(&dir);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    eprintln!("{err}");
    assert!(err.contains("checkpoint.bin"), "{err}");
    assert!(err.contains("resuming"), "{err}");
}
