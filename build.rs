//! Build facts `perinet --version` prints: the git commit of the checkout
//! (`git rev-parse --short HEAD`, "unknown" outside a checkout or without
//! git) and the crate features of the build.

use std::process::Command;

/// The output of `git ARGS` in the crate's directory, trimmed; `None`
/// when git is missing or fails (not a checkout).
fn git(args: &[&str]) -> Option<String> {
    let dir = std::env::var_os("CARGO_MANIFEST_DIR")?;
    let out = Command::new("git")
        .args(args)
        .current_dir(dir)
        .output()
        .ok()?;
    let text = String::from_utf8(out.stdout).ok()?;
    let text = text.trim();
    (out.status.success() && !text.is_empty()).then(|| text.to_string())
}

fn main() {
    let commit = git(&["rev-parse", "--short", "HEAD"]).unwrap_or_else(|| "unknown".into());
    println!("cargo:rustc-env=PERINET_GIT_COMMIT={commit}");
    // Cargo sets CARGO_FEATURE_<NAME> for each enabled feature.
    let features: Vec<&str> = ["cli", "plot", "verify"]
        .into_iter()
        .filter(|f| std::env::var_os(format!("CARGO_FEATURE_{}", f.to_uppercase())).is_some())
        .collect();
    let features = if features.is_empty() {
        "none".to_string()
    } else {
        features.join(", ")
    };
    println!("cargo:rustc-env=PERINET_FEATURES={features}");
    // Run again when the checkout moves to another commit (HEAD, the
    // branch it names, packed refs), not on every source change.
    println!("cargo:rerun-if-changed=build.rs");
    // A file that does not exist would make cargo run this every build.
    let mut watch = vec!["HEAD".to_string(), "packed-refs".to_string()];
    watch.extend(git(&["symbolic-ref", "-q", "HEAD"]));
    for file in watch {
        if let Some(p) = git(&["rev-parse", "--git-path", &file]) {
            let dir = std::env::var_os("CARGO_MANIFEST_DIR").unwrap_or_default();
            if std::path::Path::new(&dir).join(&p).exists() {
                println!("cargo:rerun-if-changed={p}");
            }
        }
    }
}
