//! `perinet export-lammps` and the files in its `--out`: a user's deck or
//! data file there is never replaced, perinet's own earlier export only
//! with `--force`, the scene and the files it reads never; the directory
//! is locked while the export writes (issue 26 M5).
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn temp(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("perinet_export_files_{tag}_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A small scene LAMMPS expresses (a 20 x 3 x 3 bar).
fn scene() -> PathBuf {
    root().join("lammps_inputs/bar_fracture/scene.toml")
}

fn export(scene: &Path, out: &Path, extra: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_perinet"))
        .arg("export-lammps")
        .arg(scene)
        .arg("--out")
        .arg(out)
        .args(extra)
        .output()
        .unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A hand-written `in.lammps` or `data.peri` in `--out` is kept byte for
/// byte, with or without `--force`, and nothing else is written.
#[test]
fn a_users_deck_or_data_file_is_kept() {
    for (user, other) in [("in.lammps", "data.peri"), ("data.peri", "in.lammps")] {
        let out = temp(&format!("user_{user}"));
        let mine = b"# my own deck\nunits real\n";
        std::fs::write(out.join(user), mine).unwrap();
        for extra in [&[][..], &["--force"][..]] {
            let o = export(&scene(), &out, extra);
            let e = stderr(&o);
            assert!(!o.status.success(), "{user} {extra:?}: rc 0");
            assert!(
                e.contains(&format!("{user} exists and is not perinet's output"))
                    && e.contains("nothing was written"),
                "{e}"
            );
            assert!(!e.contains("pass --force"), "{e}");
            assert_eq!(std::fs::read(out.join(user)).unwrap(), mine);
            assert!(!out.join(other).exists(), "{other} written");
        }
        std::fs::remove_dir_all(&out).unwrap();
    }
}

/// An earlier export is replaced with `--force` only.
#[test]
fn an_earlier_export_is_replaced_only_with_force() {
    let out = temp("again");
    assert!(export(&scene(), &out, &[]).status.success());
    let deck = std::fs::read(out.join("in.lammps")).unwrap();
    let o = export(&scene(), &out, &[]);
    let e = stderr(&o);
    assert!(!o.status.success());
    assert!(
        e.contains("in.lammps holds perinet's earlier output")
            && e.contains("data.peri holds")
            && e.contains("pass --force"),
        "{e}"
    );
    let o = export(&scene(), &out, &["--force"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(std::fs::read(out.join("in.lammps")).unwrap(), deck);
    std::fs::remove_dir_all(&out).unwrap();
}

/// The bpm export's files too: a user's data.bpm is kept.
#[test]
fn a_users_bpm_data_file_is_kept() {
    let out = temp("bpm");
    std::fs::write(out.join("data.bpm"), "mine\n").unwrap();
    let o = export(
        &scene(),
        &out,
        &["--bonds", "bpm", "--skip-unsupported", "--force"],
    );
    let e = stderr(&o);
    assert!(!o.status.success());
    assert!(
        e.contains("data.bpm exists and is not perinet's output"),
        "{e}"
    );
    assert_eq!(
        std::fs::read_to_string(out.join("data.bpm")).unwrap(),
        "mine\n"
    );
    assert!(!out.join("in.lammps").exists() && !out.join("bonds.lammps").exists());
    std::fs::remove_dir_all(&out).unwrap();
}

/// The scene, its `extends` bases and its `[[lammps_data]]` files are
/// never written over, even with `--force`.
#[test]
fn the_scene_and_its_data_file_are_never_written_over() {
    let out = temp("inputs");
    let case = root().join("lammps_inputs/import_alpha");
    let text = std::fs::read_to_string(case.join("scene.toml"))
        .unwrap()
        .replace("path = \"scene.data\"", "path = \"data.peri\"");
    assert!(text.contains("path = \"data.peri\""));
    std::fs::write(out.join("scene.toml"), &text).unwrap();
    std::fs::copy(case.join("scene.data"), out.join("data.peri")).unwrap();
    let data = std::fs::read(out.join("data.peri")).unwrap();
    let o = export(
        &out.join("scene.toml"),
        &out,
        &["--force", "--skip-unsupported"],
    );
    let e = stderr(&o);
    assert!(!o.status.success());
    assert!(
        e.contains("data.peri is a [[lammps_data]] file of the scene"),
        "{e}"
    );
    assert_eq!(std::fs::read(out.join("data.peri")).unwrap(), data);
    assert!(!out.join("in.lammps").exists());
    // A scene file named in.lammps.
    let sub = out.join("sub");
    std::fs::create_dir(&sub).unwrap();
    std::fs::copy(scene(), sub.join("in.lammps")).unwrap();
    let o = export(&sub.join("in.lammps"), &sub, &["--force"]);
    let e = stderr(&o);
    assert!(!o.status.success());
    assert!(e.contains("in.lammps is the scene"), "{e}");
    assert_eq!(
        std::fs::read(sub.join("in.lammps")).unwrap(),
        std::fs::read(scene()).unwrap()
    );
    // An `extends` base named in.lammps.
    let base = out.join("base");
    std::fs::create_dir(&base).unwrap();
    std::fs::copy(scene(), base.join("in.lammps")).unwrap();
    std::fs::write(
        base.join("s.toml"),
        "extends = \"in.lammps\"\nname = \"s\"\n",
    )
    .unwrap();
    let o = export(&base.join("s.toml"), &base, &["--force"]);
    let e = stderr(&o);
    assert!(!o.status.success());
    assert!(
        e.contains("in.lammps is an `extends` base of the scene"),
        "{e}"
    );
    assert_eq!(
        std::fs::read(base.join("in.lammps")).unwrap(),
        std::fs::read(scene()).unwrap()
    );
    std::fs::remove_dir_all(&out).unwrap();
}

/// A second process is refused while one holds `--out`.
#[test]
fn export_takes_the_directory_lock() {
    let out = temp("lock");
    let lock = perinet::io::output::lock::DirLock::acquire(&out, "a test").unwrap();
    let o = export(&scene(), &out, &[]);
    let e = stderr(&o);
    assert!(!o.status.success());
    assert!(e.contains("is in use by") && e.contains("a test"), "{e}");
    assert!(!out.join("in.lammps").exists());
    drop(lock);
    let o = export(&scene(), &out, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    std::fs::remove_dir_all(&out).unwrap();
}
