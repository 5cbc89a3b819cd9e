//! "Model only what a scene requires" (issue 6, item 7): force terms that
//! are off are not built (no term, no neighbor list, no energy column);
//! outputs not asked for are not written; and the membrane with only bonds
//! gives the same bits as a simulation holding nothing but a bare
//! `BondForce`.
//!
//! What `run::run` really writes (src/io/run.rs): `scene.toml`, `energy.csv`
//! (a row at step 0, at every multiple of `run.energy_every` and at the last
//! step), one VTK frame and one dump frame at each of `run.frames_ns` and
//! always one for the final state (so `frames_ns = []` still gives one
//! frame), `checkpoint.bin` every `run.checkpoint_every` steps and at the end
//! (with `checkpoint_every = 0` only at the end, and not at all if the run
//! fails), and `summary.json`.

use perinet::input::scene::{InitialVelocitySpec, RunSpec, Scene};
use perinet::io::checkpoint;
use perinet::io::output::run_files::energy_header;
use perinet::io::run::{self, RunOptions};
use perinet::physics::forces::BondForce;
use perinet::sim::{Energies, Simulation};
use perinet::Error;
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

mod common;
use common::sets as strs;

/// Stretches the membrane along x (±40 nm/ns at the ends, 0.4 /ns) and
/// shears it along y, so that bonds are loaded and nodes move.
const MEMBRANE_MOTION: &str = "initial_velocity={axis=0, from_nm=-100.0, to_nm=100.0, velocity_from=[-40.0,5.0,0.0], velocity_to=[40.0,-5.0,0.0]}";

/// The shipped membrane with `sets` applied.
fn membrane(sets: &[&str]) -> Scene {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/membrane.toml");
    Scene::from_file(&p, &strs(sets)).expect("membrane scene")
}

fn term_names(sim: &Simulation) -> Vec<&'static str> {
    sim.terms().iter().map(|t| t.name()).collect()
}

/// Contact and van der Waals absent, present but disabled, or on: only the
/// terms that are on exist, with their energy slots and columns; a term
/// that is off builds no neighbor list (only a term that exists can build
/// one, and the bond term has none), while the terms that are on build
/// theirs, contact and van der Waals sharing one.
#[test]
fn force_terms_that_are_off_are_not_built() {
    let off_contact = "contact={enabled=false}";
    let off_vdw = "vdw={enabled=false}";
    let cases: [(&[&str], &[&str]); 6] = [
        (&[], &["strain"]),
        (&[off_contact], &["strain"]),
        (&[off_vdw], &["strain"]),
        (&[off_contact, off_vdw], &["strain"]),
        (&["contact={}", off_vdw], &["strain", "contact"]),
        (&["contact={}", "vdw={}"], &["strain", "contact", "vdw"]),
    ];
    for (sets, want) in cases {
        let mut all = sets.to_vec();
        all.push(MEMBRANE_MOTION);
        let mut sim = Simulation::from_scene(&membrane(&all)).unwrap();
        assert_eq!(term_names(&sim), want, "{sets:?}");
        assert_eq!(
            sim.term_energies().len(),
            want.len(),
            "{sets:?}: energy slots"
        );
        let header = energy_header(&sim);
        for t in ["contact", "vdw"] {
            assert_eq!(
                header.split(',').any(|h| h == t),
                want.contains(&t),
                "{sets:?}: energy.csv column `{t}` in {header}"
            );
        }
        for _ in 0..20 {
            sim.step(false).unwrap();
        }
        let builds: Vec<u64> = sim.list_builds_per_term();
        assert_eq!(builds[0], 0, "the bond term has no list");
        for (name, b) in want.iter().zip(&builds).skip(1) {
            assert!(*b >= 1, "{sets:?}: `{name}` built its list");
        }
        if want.len() == 3 {
            assert_eq!(builds[1], builds[2], "contact and vdW share one list");
        }
        eprintln!("{sets:?}: terms {want:?}, list builds {builds:?}");
    }
}

fn assert_same_bits(a: &Simulation, b: &Simulation, what: &str) {
    let bits = |v: &[perinet::base::geometry::Vec3]| -> Vec<u64> {
        v.iter()
            .flat_map(|p| p.iter().map(|c| c.to_bits()))
            .collect()
    };
    assert_eq!(
        bits(&a.state().pos),
        bits(&b.state().pos),
        "{what}: positions"
    );
    assert_eq!(
        bits(&a.state().vel),
        bits(&b.state().vel),
        "{what}: velocities"
    );
    assert_eq!(
        bits(&a.state().force),
        bits(&b.state().force),
        "{what}: forces"
    );
    assert_eq!(a.state().step, b.state().step);
    assert_eq!(
        a.state().external_work.to_bits(),
        b.state().external_work.to_bits()
    );
    assert_eq!(a.bonds().families(), b.bonds().families());
    for f in 0..a.bonds().families() {
        let (fa, fb) = (a.bonds().broken_bytes(f), b.bonds().broken_bytes(f));
        assert_eq!(fa, fb, "{what}: broken flags");
    }
}

fn run_steps(sim: &mut Simulation, steps: u64) -> Vec<Energies> {
    (1..=steps)
        .filter_map(|k| sim.step(k % 50 == 0).unwrap())
        .collect()
}

/// The moving membrane for 300 steps: (a) the scene as shipped (no
/// contact or vdW tables), (b) both tables present with `enabled = false`,
/// (c) (a)'s simulation with its terms replaced by a fresh bare
/// `BondForce`, (d) the scene with contact and vdW on, its terms then
/// replaced by a bare `BondForce` and its forces re-evaluated: all four
/// give the same positions, velocities, forces, broken flags and energy
/// rows, bit for bit; with contact on and kept, the state differs (the
/// comparison can fail).
#[test]
fn membrane_with_only_bonds_matches_a_bare_bond_term_bit_for_bit() {
    let steps = 300;
    let shipped = membrane(&[MEMBRANE_MOTION]);
    let mut a = Simulation::from_scene(&shipped).unwrap();
    let ea = run_steps(&mut a, steps);
    assert!(
        a.state().vel.iter().any(|v| v.norm() > 0.0) && ea.last().unwrap().strain > 0.0,
        "the membrane moves and its bonds are loaded"
    );

    let mut b = Simulation::from_scene(&membrane(&[
        MEMBRANE_MOTION,
        "contact={enabled=false}",
        "vdw={enabled=false}",
    ]))
    .unwrap();
    let eb = run_steps(&mut b, steps);
    assert_same_bits(&a, &b, "tables disabled");
    assert_eq!(ea, eb);

    let mut c = Simulation::from_scene(&shipped).unwrap();
    c.set_terms(vec![Box::new(BondForce)]);
    let ec = run_steps(&mut c, steps);
    assert_same_bits(&a, &c, "bare BondForce");
    assert_eq!(ea, ec);

    // The bonds' time step (the adaptive one would follow the pairs that
    // are then removed).
    let on = membrane(&[
        MEMBRANE_MOTION,
        "contact={}",
        "vdw={}",
        "run={adaptive_dt=false}",
    ]);
    let mut d = Simulation::from_scene(&on).unwrap();
    let mut kept = Simulation::from_scene(&on).unwrap();
    assert_eq!(term_names(&d), ["strain", "contact", "vdw"]);
    d.set_terms(vec![Box::new(BondForce)]);
    d.recompute_forces();
    let ed = run_steps(&mut d, steps);
    assert_same_bits(&a, &d, "contact+vdW scene reduced to a bare BondForce");
    assert_eq!(ea, ed);

    run_steps(&mut kept, steps);
    assert_ne!(
        a.state().pos,
        kept.state().pos,
        "with contact and vdW on the membrane moves differently"
    );
}

/// A 5-node chain (tests/common), s0 = inf, moving (so that energies
/// change), 30 steps; `edit` changes its run control.
fn chain(edit: impl FnOnce(&mut RunSpec)) -> Scene {
    let mut run = RunSpec {
        steps: Some(30),
        energy_every: 7,
        checkpoint_every: 0,
        ..RunSpec::default()
    };
    edit(&mut run);
    common::chain(5)
        .with_run(run)
        .initial_velocity(InitialVelocitySpec::ramp(
            0,
            0.0,
            4.0,
            [-0.5, 0.0, 0.0],
            [0.5, 0.0, 0.0],
        ))
        .build()
        .unwrap()
}

fn run_into(scene: &Scene, name: &str) -> (perinet::Result<run::Summary>, PathBuf) {
    let out = common::tmp_path(name);
    let r = run::run_scene(
        scene,
        &RunOptions {
            out: out.clone(),
            ..Default::default()
        },
    );
    (r, out)
}

fn files(dir: &Path) -> BTreeSet<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect()
}

fn energy_steps(dir: &Path) -> Vec<u64> {
    std::fs::read_to_string(dir.join("energy.csv"))
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap().parse().unwrap())
        .collect()
}

fn dump_steps(dir: &Path) -> Vec<u64> {
    let text = std::fs::read_to_string(dir.join("dump.lammpstrj")).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    lines
        .windows(2)
        .filter(|w| w[0] == "ITEM: TIMESTEP")
        .map(|w| w[1].trim().parse().unwrap())
        .collect()
}

/// With `frames_ns = []`, `energy_every = 7` and `checkpoint_every = 0`
/// over 30 steps the run directory holds exactly the files of a run,
/// energy rows at steps 0, 7, 14, 21, 28 and 30 only, two frames (t = 0
/// and the final state, which a run always writes) with their series, and
/// a checkpoint of step 30 only. Asking for a frame at step 10 adds
/// exactly that frame.
#[test]
fn outputs_not_asked_for_are_not_written() {
    let sc = chain(|_| {});
    let (r, out) = run_into(&sc, "minimal");
    let s = r.unwrap();
    assert_eq!(s.steps, 30);
    let want: BTreeSet<String> = [
        ".perinet.lock",
        "scene.toml",
        "energy.csv",
        "dump.lammpstrj",
        "frame_0000.vtk",
        "frame_0001.vtk",
        "frames.vtk.series",
        "checkpoint.bin",
        "summary.json",
        "network.data",
        "units.json",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    assert_eq!(files(&out), want);
    assert_eq!(energy_steps(&out), vec![0, 7, 14, 21, 28, 30]);
    assert_eq!(dump_steps(&out), vec![0, 30], "t = 0 and the final frame");
    let mut sim = Simulation::from_scene(&sc).unwrap();
    let meta = checkpoint::read(&out.join("checkpoint.bin"), &mut sim).unwrap();
    assert_eq!(meta.step, 30, "checkpoint_every = 0: the end only");
    assert_eq!(meta.frames_written, 2);

    let dt = Simulation::from_scene(&sc).unwrap().dt();
    let t10 = 10.0 * dt;
    let (r, out) = run_into(&chain(|r| r.frames_ns = vec![t10]), "one_frame");
    r.unwrap();
    assert_eq!(dump_steps(&out), vec![0, 10, 30]);
    let frames: Vec<String> = files(&out)
        .into_iter()
        .filter(|f| f.starts_with("frame_"))
        .collect();
    assert_eq!(
        frames,
        ["frame_0000.vtk", "frame_0001.vtk", "frame_0002.vtk"]
    );
    assert_eq!(
        energy_steps(&out),
        vec![0, 7, 14, 21, 28, 30],
        "a frame step adds no energy row"
    );
}

/// A run that goes unstable (dt = 2 × stable, force_dt) writes no
/// checkpoint at all with `checkpoint_every = 0`, and with
/// `checkpoint_every = 5` the last multiple of 5 before the failure.
#[test]
fn no_checkpoint_is_written_mid_run_when_checkpoint_every_is_zero() {
    let stable = perinet::model::Model::from_scene(&chain(|_| {}))
        .unwrap()
        .stable_dt()
        .0;
    let fast = |r: &mut RunSpec| {
        r.dt_ns = Some(2.0 * stable);
        r.force_dt = true;
        r.steps = Some(1000);
    };
    let (r, out) = run_into(&chain(fast), "unstable_no_ck");
    let failed_at = match r {
        Err(Error::Unstable { step, .. }) => step,
        other => panic!("expected an unstable run, got {other:?}"),
    };
    assert!(failed_at > 5);
    assert!(
        !files(&out).contains("checkpoint.bin"),
        "no checkpoint written"
    );

    let sc = chain(|r| {
        fast(r);
        r.checkpoint_every = 5;
    });
    let (r, out) = run_into(&sc, "unstable_ck5");
    assert!(matches!(r, Err(Error::Unstable { step, .. }) if step == failed_at));
    let mut sim = Simulation::from_scene(&sc).unwrap();
    let meta = checkpoint::read(&out.join("checkpoint.bin"), &mut sim).unwrap();
    assert_eq!(
        meta.step,
        (failed_at - 1) / 5 * 5,
        "the last checkpoint before step {failed_at}"
    );
}

/// A force term that adds no force and 1 aJ per node of energy, under the
/// bond term's name.
struct NamedStrain;

impl perinet::physics::forces::ForceTerm for NamedStrain {
    fn name(&self) -> &'static str {
        "strain"
    }
    fn add_forces(
        &mut self,
        _bonds: (&perinet::model::Model, &mut perinet::model::BondStates),
        _pos: &[perinet::base::geometry::Vec3],
        _force: &mut [perinet::base::geometry::Vec3],
        node_energy: &mut [f64],
        ctx: &perinet::physics::forces::EvalCtx,
    ) -> f64 {
        if ctx.want_energy {
            node_energy.iter_mut().for_each(|e| *e += 1.0);
        }
        0.0
    }
}

/// Energies are booked by the term's slot, not its name: a new term named
/// "strain" is a pair term (a column of its own), and the strain energy,
/// the frames' strain-energy density and the jumps stay the bond term's.
#[test]
fn a_term_named_strain_is_not_the_strain_energy() {
    let mut a = Simulation::from_scene(&membrane(&[MEMBRANE_MOTION])).unwrap();
    let mut b = Simulation::from_scene(&membrane(&[MEMBRANE_MOTION])).unwrap();
    let n = b.model().len();
    b.push_term(Box::new(NamedStrain));
    assert_eq!(b.strain_term(), Some(0));
    assert_eq!(
        b.pair_terms().map(|t| t.name()).collect::<Vec<_>>(),
        ["strain"]
    );
    let (ea, eb) = (run_steps(&mut a, 50), run_steps(&mut b, 50));
    let (la, lb) = (ea.last().unwrap(), eb.last().unwrap());
    assert_eq!(la.strain.to_bits(), lb.strain.to_bits());
    assert!(la.strain > 0.0);
    assert_eq!(lb.terms, vec![("strain", n as f64)]);
    assert!(energy_header(&b).starts_with("step,time,kinetic,strain,strain,total"));
}
