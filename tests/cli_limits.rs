//! Bounds of the command line's inputs: `--threads` at most 4 × the cores;
//! scene files, `extends` bases and LAMMPS data files bounded in size and
//! regular files only. Each refusal names the flag or file and exits 2
//! before anything is written.

use std::path::PathBuf;
use std::process::{Command, Output};

mod common;

fn tmp_dir(name: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("cli_limits_{name}"));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn perinet(args: &[&str], dir: &std::path::Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_perinet"))
        .current_dir(dir)
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn threads_beyond_four_per_core_are_refused() {
    let d = tmp_dir("threads");
    std::fs::write(d.join("block.toml"), common::PULLED_BLOCK).unwrap();
    let cores = std::thread::available_parallelism().unwrap().get();
    let most = (4 * cores).to_string();
    for t in ["100000", &(4 * cores + 1).to_string()] {
        let o = perinet(
            &[
                "run",
                "block.toml",
                "--out",
                "out",
                "--quiet",
                "--threads",
                t,
            ],
            &d,
        );
        let e = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{e}");
        assert!(
            e.contains("`--threads`") && e.contains(t) && e.contains(&format!("at most {most}")),
            "{e}"
        );
        assert!(!d.join("out").exists());
    }
    let o = perinet(
        &[
            "run",
            "block.toml",
            "--out",
            "out",
            "--quiet",
            "--threads",
            &most,
        ],
        &d,
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}
