//! `perinet render` and `perinet run --render`: PNGs of every frame and
//! the time-series plots, and clear refusals of bad flags and run
//! directories.

use perinet::input::scene::{BoundarySpec, RegionSpec, RunSpec, Scene, SceneBuilder};
use std::path::Path;

mod common;
use common::perinet;

/// A small membrane pulled apart, with frames at t = 0, mid-run and the end.
fn small_run(d: &Path) {
    let base =
        Scene::from_file(&common::manifest("tests/scenes/good/box_fixed.toml"), &[]).unwrap();
    let scene = SceneBuilder::from(base)
        .with_run(RunSpec {
            steps: Some(300),
            energy_every: 20,
            frames_ns: vec![0.0, 0.05],
            ..RunSpec::default()
        })
        .boundary(BoundarySpec::fixed(
            "left",
            RegionSpec::box_nm([-1.0; 3], [4.0, 21.0, 6.0]),
        ))
        .boundary(BoundarySpec::velocity(
            "right",
            RegionSpec::box_nm([30.0, -1.0, -1.0], [45.0, 21.0, 6.0]),
            [200.0, 0.0, 0.0],
        ))
        .build()
        .unwrap();
    std::fs::write(d.join("s.toml"), scene.to_toml().unwrap()).unwrap();
    let o = perinet(&["run", "s.toml", "--out", "out", "--quiet", "--render"], d);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

fn is_png(p: &Path) -> bool {
    std::fs::read(p)
        .map(|b| b.starts_with(b"\x89PNG"))
        .unwrap_or(false)
}

#[test]
fn run_render_writes_frames_and_plots() {
    let d = common::tmp_dir("ok");
    small_run(&d);
    let r = d.join("out/render");
    let frames: Vec<_> = std::fs::read_dir(d.join("out"))
        .unwrap()
        .filter_map(|e| {
            let n = e.unwrap().file_name().to_string_lossy().to_string();
            n.strip_suffix(".vtk").map(str::to_string)
        })
        .collect();
    assert!(frames.len() >= 2, "{frames:?}");
    for f in &frames {
        assert!(is_png(&r.join(format!("{f}.png"))), "{f}");
    }
    for p in ["energies.png", "damage.png", "forces.png"] {
        assert!(is_png(&r.join(p)), "{p}");
    }
    // Again, one frame, another view and colour, into another directory.
    let o = perinet(
        &[
            "render",
            "out",
            "--out",
            "pics",
            "--frames",
            "1",
            "--view",
            "side",
            "--color",
            "damage",
            "--no-plots",
        ],
        &d,
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(is_png(&d.join("pics/frame_0001.png")));
    assert!(!d.join("pics/frame_0000.png").exists());
    assert!(!d.join("pics/energies.png").exists());
}

#[test]
fn bad_flags_and_directories_are_refused() {
    let d = common::tmp_dir("bad");
    small_run(&d);
    for (args, needle) in [
        (vec!["--view", "front"], "invalid value 'front' for '--view"),
        (vec!["--color", "heat"], "invalid value 'heat' for '--color"),
        (vec!["--size", "10x10"], "`--size` = 10x10"),
        (vec!["--size", "big"], "`--size` = big"),
        (vec!["--cut", "third"], "`--cut` = third"),
        (vec!["--frames", "x"], "`--frames` = x"),
        (vec!["--frames", "9"], "no frame_0009.vtk"),
    ] {
        let mut a = vec!["render", "out", "--out", "bad"];
        a.extend(args.iter().copied());
        let o = perinet(&a, &d);
        let e = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {e}");
        assert!(e.contains(needle), "{args:?}: {e}");
        assert!(!d.join("bad").exists() || std::fs::read_dir(d.join("bad")).unwrap().count() == 0);
    }
    // Not a run directory.
    std::fs::create_dir_all(d.join("empty")).unwrap();
    let o = perinet(&["render", "empty"], &d);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("scene.toml"));
    // A run of XML frames alone is refused, naming the format.
    let x = d.join("xml");
    std::fs::create_dir_all(&x).unwrap();
    std::fs::copy(d.join("out/scene.toml"), x.join("scene.toml")).unwrap();
    std::fs::write(x.join("frame_0000.vtp"), "<VTKFile/>").unwrap();
    let o = perinet(&["render", "xml", "--no-plots"], &d);
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(
        e.contains("frame_0000.vtp") && e.contains("frame_format = \"vtp\""),
        "{e}"
    );
    // A corrupt frame names the file and the line.
    let f = d.join("out/frame_0001.vtk");
    let t = std::fs::read_to_string(&f).unwrap();
    std::fs::write(&f, t.replacen("POINT_DATA", "POINT_DATUM", 1)).unwrap();
    let o = perinet(&["render", "out", "--frames", "1", "--out", "bad2"], &d);
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(
        e.contains("frame_0001.vtk: line") && e.contains("POINT_DATUM"),
        "{e}"
    );
}
