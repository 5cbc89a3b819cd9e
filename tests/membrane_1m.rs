//! `scenes/membrane_1m.toml`, the million-node membrane: it parses and
//! validates with at least 10⁶ nodes, binary frames and no dump, and a
//! copy with 5 fibers per family (10,000 nodes, the same 1,000-node
//! fibers across the same 2,000 nm) runs a few steps: its binary frame
//! reads back as the ASCII frame of the same run does, value for value,
//! and its summary reports the peak memory.

use perinet::input::scene::{FrameFormat, Scene};
use perinet::io::run::{run_scene, RunOptions, Summary};
use perinet::io::viz::render::Frame;
use std::path::{Path, PathBuf};

fn scene(sets: &[&str]) -> Scene {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/membrane_1m.toml");
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    Scene::from_file(&p, &sets).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

fn run_small(tag: &str, sets: &[&str]) -> (PathBuf, Summary) {
    let out = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("membrane_1m_{tag}"));
    let _ = std::fs::remove_dir_all(&out);
    let mut all = vec!["families.0.count=5", "families.1.count=5"];
    all.extend_from_slice(sets);
    let opts = RunOptions {
        out: out.clone(),
        steps: Some(3),
        ..RunOptions::default()
    };
    let summary = run_scene(&scene(&all), &opts).expect("the small copy runs");
    (out, summary)
}

#[test]
fn the_million_node_scene_validates() {
    let s = scene(&[]);
    let nodes: usize = s.families.iter().map(|f| f.count * f.nodes_per_fiber).sum();
    assert!(nodes >= 1_000_000, "{nodes} nodes");
    assert!(s.contact.is_some() && s.vdw.is_some(), "contact and vdW on");
    assert_eq!(s.run.frame_format, FrameFormat::Binary);
    assert!(!s.run.dump);
}

#[test]
fn a_small_copy_runs_with_binary_frames_equal_to_ascii_ones() {
    let (bin, sb) = run_small("binary", &[]);
    let (asc, sa) = run_small("ascii", &["run.frame_format=\"ascii\"", "run.dump=true"]);
    assert_eq!((sb.nodes, sb.steps), (10_000, 3));
    assert!(!bin.join("dump.lammpstrj").exists(), "run.dump = false");
    assert!(asc.join("dump.lammpstrj").exists(), "run.dump = true");
    let fb = Frame::read(&bin.join("frame_0000.vtk")).expect("the binary frame");
    let fa = Frame::read(&asc.join("frame_0000.vtk")).expect("the ASCII frame");
    assert_eq!(fb.pos.len(), 10_000);
    assert_eq!((fb.step, fb.time_ns), (fa.step, fa.time_ns));
    assert_eq!(fb.pos, fa.pos);
    assert_eq!(fb.lines, fa.lines);
    assert_eq!(fb.damage, fa.damage);
    assert_eq!(fb.log_sed, fa.log_sed);
    assert_eq!((&fb.body, &fb.material), (&fa.body, &fa.material));
    assert_eq!(
        std::fs::read(bin.join("energy.csv")).unwrap(),
        std::fs::read(asc.join("energy.csv")).unwrap()
    );
    if cfg!(target_os = "linux") {
        let peak = sb.peak_rss_bytes.expect("VmHWM on Linux");
        let per_node = sb.peak_rss_bytes_per_node.unwrap();
        assert_eq!(per_node, peak as f64 / 10_000.0);
        let entries = 2.0 * sb.bonds as f64;
        assert_eq!(
            sb.peak_rss_bytes_per_bond_entry.unwrap(),
            peak as f64 / entries
        );
        assert!(sa.peak_rss_bytes.is_some());
    }
}

#[test]
fn no_dump_with_dump_frames_is_refused_naming_the_field() {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/membrane_1m.toml");
    let e = Scene::from_file(&p, &["run.dump_every=50".to_string()]).unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.contains("run.dump_every") && msg.contains("50"),
        "{msg}"
    );
}
