//! Bounds of the command line's inputs: `--threads` at most 4 × the cores;
//! scene files, `extends` bases and LAMMPS data files bounded in size and
//! regular files only. Each refusal names the flag or file and exits 2
//! before anything is written.

mod common;
use common::perinet;

#[test]
fn threads_beyond_four_per_core_are_refused() {
    let d = common::tmp_dir("threads");
    std::fs::write(d.join("block.toml"), common::PULLED_BLOCK).unwrap();
    let cores = std::thread::available_parallelism().unwrap().get();
    let most = (4 * cores).to_string();
    let run = |threads: &str| {
        perinet(
            &[
                "run",
                "block.toml",
                "--out",
                "out",
                "--quiet",
                "--threads",
                threads,
            ],
            &d,
        )
    };
    for t in ["100000", &(4 * cores + 1).to_string()] {
        let o = run(t);
        let e = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{e}");
        assert!(
            e.contains("`--threads`") && e.contains(t) && e.contains(&format!("at most {most}")),
            "{e}"
        );
        assert!(!d.join("out").exists());
    }
    let o = run(&most);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// A sparse file of `len` bytes (nothing is written to disk).
fn sparse(path: &std::path::Path, len: u64) {
    std::fs::File::create(path).unwrap().set_len(len).unwrap();
}

fn refused(args: &[&str], dir: &std::path::Path, needles: &[&str]) {
    let o = perinet(args, dir);
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {e}");
    for n in needles {
        assert!(e.contains(n), "{args:?}: no `{n}` in {e}");
    }
    assert!(!dir.join("out").exists(), "{args:?}: output written");
}

#[test]
fn scenes_must_be_bounded_regular_files() {
    let d = common::tmp_dir("scenes");
    refused(
        &["run", "/dev/zero", "--out", "out", "--quiet"],
        &d,
        &["/dev/zero", "regular file"],
    );
    std::fs::create_dir_all(d.join("adir")).unwrap();
    refused(
        &["run", "adir", "--out", "out"],
        &d,
        &["adir", "a directory"],
    );
    sparse(
        &d.join("huge.toml"),
        perinet::base::bounded::MAX_SCENE_BYTES + 1,
    );
    refused(
        &["run", "huge.toml", "--out", "out"],
        &d,
        &[
            "huge.toml",
            &format!("at most {}", perinet::base::bounded::MAX_SCENE_BYTES),
        ],
    );
    // A file of exactly the bound is read (and then is not valid TOML).
    sparse(
        &d.join("edge.toml"),
        perinet::base::bounded::MAX_SCENE_BYTES,
    );
    let o = perinet(&["run", "edge.toml", "--out", "out"], &d);
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("edge.toml") && !e.contains("at most"), "{e}");
    // `extends` bases: a device, a huge file.
    for (base, needle) in [("/dev/zero", "regular file"), ("huge.toml", "at most")] {
        std::fs::write(
            d.join("child.toml"),
            format!("extends = \"{base}\"\n{}", common::PULLED_BLOCK),
        )
        .unwrap();
        refused(
            &["generate", "child.toml", "--out", "out"],
            &d,
            &["extends", base, needle],
        );
    }
    // generate and export-lammps read scenes the same way.
    refused(
        &["generate", "/dev/zero", "--out", "out"],
        &d,
        &["/dev/zero"],
    );
    refused(
        &["export-lammps", "/dev/zero", "--out", "out"],
        &d,
        &["/dev/zero"],
    );
}

#[test]
fn lammps_files_must_be_bounded_regular_files() {
    let d = common::tmp_dir("lammps");
    let e = perinet::interop::lammps::read_peri_data(std::path::Path::new("/dev/zero"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("/dev/zero") && e.contains("regular file"), "{e}");
    let huge = d.join("huge.peri");
    sparse(&huge, perinet::base::bounded::MAX_LAMMPS_BYTES + 1);
    let e = perinet::interop::lammps::read_peri_data(&huge)
        .unwrap_err()
        .to_string();
    assert!(e.contains("huge.peri") && e.contains("at most"), "{e}");
    refused(
        &["compare", "/dev/zero", "/dev/zero"],
        &d,
        &["/dev/zero", "regular file"],
    );
    let path = huge.display().to_string();
    refused(&["compare", &path, &path], &d, &["huge.peri", "at most"]);
}
