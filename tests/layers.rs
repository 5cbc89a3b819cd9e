//! The crate's layers (ARCHITECTURE.md): a module imports only from its own
//! layer or the layers below it, and no two modules import each other,
//! directly or through others. Scans every `crate::NAME` path in
//! `src/**/*.rs` (comments left out; `src/bin` is the CLI, above every
//! layer) against the table below; a new top-level module must be given a
//! layer here.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// Layers, bottom to top, and their top-level modules.
const LAYERS: &[(&str, &[&str])] = &[
    (
        "base",
        &[
            "error",
            "units",
            "geometry",
            "input",
            "files",
            "neighbors",
            "choices",
        ],
    ),
    ("formats", &["formats"]),
    ("input", &["scene"]),
    ("setup", &["network", "model"]),
    ("physics", &["forces", "bc"]),
    ("run setup", &["conditions"]),
    ("sim", &["sim", "schedule"]),
    ("io", &["output", "checkpoint", "run", "viz", "reproduce"]),
    ("lammps", &["lammps"]),
    ("verify", &["case", "analytic", "validate"]),
];

fn layer_of(module: &str) -> Option<usize> {
    LAYERS.iter().position(|(_, ms)| ms.contains(&module))
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The text without `//` comments (doc comments name modules in links).
fn code_of(text: &str) -> String {
    text.lines()
        .map(|l| match l.find("//") {
            Some(k) if !l[..k].contains('"') => &l[..k],
            _ => l,
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// Top-level module → the top-level modules it names through `crate::`.
fn imports() -> BTreeMap<String, BTreeSet<String>> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    let mut out: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for f in files {
        let rel = f.strip_prefix(&src).unwrap();
        let first = rel
            .components()
            .next()
            .unwrap()
            .as_os_str()
            .to_str()
            .unwrap();
        let module = first.trim_end_matches(".rs").to_string();
        if module == "bin" || module == "lib" {
            continue;
        }
        let code = code_of(&std::fs::read_to_string(&f).unwrap());
        let deps = out.entry(module.clone()).or_default();
        for (k, _) in code.match_indices("crate::") {
            let name: String = code[k + 7..]
                .chars()
                .take_while(|c| c.is_alphanumeric() || *c == '_')
                .collect();
            if !name.is_empty() && name != module && name.chars().next().unwrap().is_lowercase() {
                deps.insert(name);
            }
        }
    }
    out
}

#[test]
fn every_module_imports_only_from_its_layer_or_below() {
    let mut wrong = Vec::new();
    for (module, deps) in imports() {
        let Some(own) = layer_of(&module) else {
            wrong.push(format!("`{module}` has no layer in tests/layers.rs"));
            continue;
        };
        for d in deps {
            match layer_of(&d) {
                None => wrong.push(format!("`{module}` imports `{d}`, which has no layer")),
                Some(l) if l > own => wrong.push(format!(
                    "`{module}` ({}) imports `{d}` ({}), a layer above it",
                    LAYERS[own].0, LAYERS[l].0
                )),
                _ => {}
            }
        }
    }
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
}

#[test]
fn no_two_modules_import_each_other() {
    let graph = imports();
    // Depth-first search for a cycle, reporting its path.
    fn visit(
        m: &str,
        graph: &BTreeMap<String, BTreeSet<String>>,
        path: &mut Vec<String>,
        done: &mut BTreeSet<String>,
    ) -> Option<Vec<String>> {
        if let Some(k) = path.iter().position(|p| p == m) {
            let mut cycle = path[k..].to_vec();
            cycle.push(m.to_string());
            return Some(cycle);
        }
        if done.contains(m) {
            return None;
        }
        path.push(m.to_string());
        for d in graph.get(m).into_iter().flatten() {
            if let Some(c) = visit(d, graph, path, done) {
                return Some(c);
            }
        }
        path.pop();
        done.insert(m.to_string());
        None
    }
    let mut done = BTreeSet::new();
    for m in graph.keys() {
        if let Some(c) = visit(m, &graph, &mut Vec::new(), &mut done) {
            panic!("import cycle: {}", c.join(" -> "));
        }
    }
}

/// The check itself finds what it is for: a scan that sees `crate::`
/// paths and not those in comments.
#[test]
fn the_scan_sees_imports_and_skips_comments() {
    let code = code_of(
        "use crate::sim::X; // crate::validate\n/// [`crate::run`]\nlet a = crate::units::NM;",
    );
    assert!(code.contains("crate::sim") && code.contains("crate::units"));
    assert!(!code.contains("crate::validate") && !code.contains("crate::run"));
    let g = imports();
    assert!(g["sim"].contains("forces") && g["forces"].contains("model"));
}

/// Pairs the layers allow but the design forbids: the force terms take
/// their own parameter structs (`forces::ContactParams`, `VdwParams`, built
/// in `sim/terms.rs`), and the boundary conditions their own types (built
/// in `conditions`), never a scene type, so that they can be built in code
/// without a scene.
const FORBIDDEN: &[(&str, &str)] = &[("forces", "scene"), ("bc", "scene")];

#[test]
fn the_force_terms_import_no_scene_type() {
    let g = imports();
    let wrong: Vec<String> = FORBIDDEN
        .iter()
        .filter(|(m, d)| g.get(*m).is_some_and(|deps| deps.contains(*d)))
        .map(|(m, d)| format!("`{m}` imports `{d}`"))
        .collect();
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
}
