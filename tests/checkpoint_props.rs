//! A damaged checkpoint is refused with a message, never read half or in a
//! panic: mutated, truncated and extended copies of the checkpoint of a
//! small real run either read back identically or (always, with the
//! checksum, for a changed byte) are errors.

use perinet::input::scene::Scene;
use perinet::io::checkpoint::{self, CheckpointMeta};
use perinet::io::run::{self, RunOptions};
use perinet::sim::Simulation;
use proptest::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

mod common;

/// The pulled block of the solver tests, pulled fast enough to break bonds.
const SETS: [&str; 3] = [
    "materials.0.critical_stretch=0.02",
    "run.steps=40",
    "boundary.1.velocity_nm_per_ns.0=200.0",
];

fn dir() -> PathBuf {
    PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("checkpoint_props")
}

struct Fixture {
    scene: Scene,
    bytes: Vec<u8>,
    meta: CheckpointMeta,
    state: Vec<u64>,
}

/// Every bit of the state a checkpoint restores.
fn state_bits(sim: &Simulation) -> Vec<u64> {
    let st = sim.state();
    let mut v: Vec<u64> = [&st.pos, &st.vel, &st.force]
        .iter()
        .flat_map(|a| a.iter().flat_map(|p| p.iter().map(|c| c.to_bits())))
        .collect();
    v.push(sim.state().step);
    v.push(sim.dt().to_bits());
    v.extend(
        (0..sim.bonds().families())
            .flat_map(|f| sim.bonds().broken_bytes(f))
            .map(u64::from),
    );
    v
}

fn read(scene: &Scene, path: &Path) -> perinet::Result<(CheckpointMeta, Vec<u64>)> {
    let mut sim = Simulation::from_scene(scene).unwrap();
    let meta = checkpoint::read(path, &mut sim)?;
    Ok((meta, state_bits(&sim)))
}

fn fixture() -> &'static Fixture {
    static F: OnceLock<Fixture> = OnceLock::new();
    F.get_or_init(|| {
        let d = dir();
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        let path = d.join("scene.toml");
        std::fs::write(&path, common::PULLED_BLOCK).unwrap();
        let scene = Scene::from_file(&path, &common::sets(&SETS)).unwrap();
        let out = d.join("run");
        let s = run::run_scene(
            &scene,
            &RunOptions {
                out: out.clone(),
                ..Default::default()
            },
        )
        .unwrap();
        assert!(s.broken_bonds > 0, "the run breaks bonds");
        let ck = out.join("checkpoint.bin");
        let bytes = std::fs::read(&ck).unwrap();
        let (meta, state) = read(&scene, &ck).unwrap();
        Fixture {
            scene,
            bytes,
            meta,
            state,
        }
    })
}

/// Reads `bytes` as a checkpoint: Ok only if identical to the original.
fn check(bytes: &[u8], tag: &str) -> std::result::Result<(), TestCaseError> {
    let f = fixture();
    let p = dir().join(format!(
        "mutated_{tag}_{:?}.bin",
        std::thread::current().id()
    ));
    std::fs::write(&p, bytes).unwrap();
    let r = std::panic::catch_unwind(|| read(&f.scene, &p));
    let r = r.map_err(|_| TestCaseError::fail("checkpoint::read panicked"))?;
    match r {
        Ok((meta, state)) => {
            prop_assert_eq!(bytes, &f.bytes[..], "a changed checkpoint was accepted");
            prop_assert_eq!(meta, f.meta.clone());
            prop_assert_eq!(state, f.state.clone());
        }
        Err(e) => {
            let msg = e.to_string();
            prop_assert!(
                msg.contains("checkpoint") && msg.contains(&p.display().to_string()),
                "{}",
                msg
            );
        }
    }
    Ok(())
}

#[test]
fn the_checkpoint_reads_back() {
    check(&fixture().bytes, "same").unwrap();
}

#[test]
fn a_length_of_all_ones_is_refused() {
    // 8 bytes of 0xff at offset 16 (the header length) must be refused, not
    // panic with "slice index starts at 24 but ends at 23".
    let mut b = fixture().bytes.clone();
    b[16..24].fill(0xff);
    let p = dir().join("ones.bin");
    std::fs::write(&p, &b).unwrap();
    let e = read(&fixture().scene, &p).unwrap_err().to_string();
    assert!(e.contains("checksum mismatch"), "{e}");
    // With the checksum made right again, the length itself is refused.
    common::resum_checkpoint(&mut b);
    std::fs::write(&p, &b).unwrap();
    let e = read(&fixture().scene, &p).unwrap_err().to_string();
    assert!(e.contains("header") || e.contains("truncated"), "{e}");
}

#[test]
fn every_single_flipped_byte_is_refused() {
    let f = fixture();
    // Every offset (the file is a few kB), one bit pattern per offset.
    for i in 0..f.bytes.len() {
        let mut b = f.bytes.clone();
        b[i] ^= 1 << (i % 8);
        let p = dir().join("flip.bin");
        std::fs::write(&p, &b).unwrap();
        assert!(read(&f.scene, &p).is_err(), "flipped byte {i} accepted");
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, .. ProptestConfig::default() })]

    #[test]
    fn mutated_checkpoints_never_panic(
        edits in proptest::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 1..8)
    ) {
        let mut b = fixture().bytes.clone();
        for (i, v) in &edits {
            let k = i.index(b.len());
            b[k] = *v;
        }
        check(&b, "edit")?;
    }

    #[test]
    fn truncated_or_extended_checkpoints_never_panic(
        cut in any::<prop::sample::Index>(),
        tail in proptest::collection::vec(any::<u8>(), 0..40),
    ) {
        let f = fixture();
        let mut b = f.bytes[..cut.index(f.bytes.len() + 1)].to_vec();
        b.extend_from_slice(&tail);
        check(&b, "cut")?;
    }

    #[test]
    fn re_summed_mutations_never_panic(
        edits in proptest::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 1..4)
    ) {
        // A mutation with a valid checksum reaches the field checks.
        let mut b = fixture().bytes.clone();
        let n = b.len() - 8;
        for (i, v) in &edits {
            let k = i.index(n);
            b[k] = *v;
        }
        common::resum_checkpoint(&mut b);
        let f = fixture();
        let p = dir().join(format!("resummed_{:?}.bin", std::thread::current().id()));
        std::fs::write(&p, &b).unwrap();
        let r = std::panic::catch_unwind(|| read(&f.scene, &p));
        prop_assert!(r.is_ok(), "checkpoint::read panicked");
    }
}
