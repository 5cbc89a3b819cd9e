//! The crate's layers: `src/` holds one folder per layer, bottom to top
//! (the table below), and a module imports only from its own layer or the
//! layers below it; no two modules import each other, directly or through
//! others. Scans every `crate::LAYER::MODULE` path in `src/**/*.rs`
//! (comments left out; `src/bin` is the CLI, above every layer).
//!
//! A module is a layer's direct child (`src/io/run`, `src/model/bonds`),
//! or the layer's own root file (`src/model/mod.rs` is `model`).

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// Layers, bottom to top: each is a folder of `src/`.
const LAYERS: &[&str] = &[
    "base", "formats", "input", "model", "physics", "sim", "io", "interop", "verify",
];

fn src() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("src")
}

fn layer_of(unit: &str) -> Option<usize> {
    let layer = unit.split("::").next().unwrap_or(unit);
    LAYERS.iter().position(|l| *l == layer)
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

/// The module a path `LAYER::NAME` names: `LAYER::NAME` when `NAME` is a
/// file or folder of the layer, else the layer's root (`model::Model`).
fn unit_of(layer: &str, name: &str) -> String {
    let d = src().join(layer);
    if d.join(format!("{name}.rs")).is_file() || d.join(name).is_dir() {
        format!("{layer}::{name}")
    } else {
        layer.to_string()
    }
}

/// The module of a source file (`None` for `lib.rs` and `src/bin`).
fn unit_of_file(rel: &Path) -> Option<String> {
    let parts: Vec<&str> = rel.iter().map(|c| c.to_str().unwrap()).collect();
    match parts.as_slice() {
        ["bin", ..] | ["lib.rs"] => None,
        [layer, "mod.rs"] => Some(layer.to_string()),
        [layer, child, ..] => Some(format!("{layer}::{}", child.trim_end_matches(".rs"))),
        [file] => Some(file.trim_end_matches(".rs").to_string()),
        [] => None,
    }
}

/// The modules a file's code names through `crate::`.
fn deps_of(code: &str) -> BTreeSet<String> {
    let mut deps = BTreeSet::new();
    for (k, _) in code.match_indices("crate::") {
        let path: Vec<String> = code[k + 7..]
            .split("::")
            .take(2)
            .map(|s| {
                s.chars()
                    .take_while(|c| c.is_alphanumeric() || *c == '_')
                    .collect()
            })
            .collect();
        let layer = path[0].as_str();
        if layer.is_empty() || !layer.chars().next().unwrap().is_lowercase() {
            continue;
        }
        let name = path.get(1).map(String::as_str).unwrap_or("");
        deps.insert(unit_of(layer, name));
    }
    deps
}

/// Module → the modules it names through `crate::`.
fn imports() -> BTreeMap<String, BTreeSet<String>> {
    let mut files = Vec::new();
    rust_files(&src(), &mut files);
    let mut out: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for f in files {
        let Some(unit) = unit_of_file(f.strip_prefix(src()).unwrap()) else {
            continue;
        };
        let code = code_of(&std::fs::read_to_string(&f).unwrap());
        let mut deps = deps_of(&code);
        deps.remove(&unit);
        out.entry(unit).or_default().extend(deps);
    }
    out
}

#[test]
fn src_holds_only_the_layers() {
    let mut wrong = Vec::new();
    for e in std::fs::read_dir(src()).unwrap() {
        let name = e.unwrap().file_name().into_string().unwrap();
        let stem = name.trim_end_matches(".rs");
        if !(LAYERS.contains(&stem) || name == "lib.rs" || name == "bin") {
            wrong.push(name);
        }
    }
    assert!(
        wrong.is_empty(),
        "src/ entries outside the layers: {wrong:?}"
    );
}

#[test]
fn every_module_imports_only_from_its_layer_or_below() {
    let mut wrong = Vec::new();
    for (unit, deps) in imports() {
        let Some(own) = layer_of(&unit) else {
            wrong.push(format!("`{unit}` is in no layer of tests/layers.rs"));
            continue;
        };
        for d in deps {
            match layer_of(&d) {
                None => wrong.push(format!("`{unit}` imports `{d}`, which is in no layer")),
                Some(l) if l > own => wrong.push(format!(
                    "`{unit}` ({}) imports `{d}` ({}), a layer above it",
                    LAYERS[own], LAYERS[l]
                )),
                _ => {}
            }
        }
    }
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
}

/// A cycle in `graph`, as its path, if there is one.
fn find_cycle(graph: &BTreeMap<String, BTreeSet<String>>) -> Option<Vec<String>> {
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
    graph
        .keys()
        .find_map(|m| visit(m, graph, &mut Vec::new(), &mut done))
}

#[test]
fn no_two_modules_import_each_other() {
    if let Some(c) = find_cycle(&imports()) {
        panic!("import cycle: {}", c.join(" -> "));
    }
}

/// The checks find what they are for: the scan sees `crate::` paths and
/// not those in comments, names modules as the layers do, and the cycle
/// search finds a planted cycle.
#[test]
fn the_scan_sees_imports_and_skips_comments() {
    let code = code_of(
        "use crate::sim::X; // crate::verify::validate\n/// [`crate::io::run`]\nlet a = crate::base::units::NM;",
    );
    let deps = deps_of(&code);
    assert!(
        deps.contains("sim") && deps.contains("base::units"),
        "{deps:?}"
    );
    assert!(!deps.contains("verify::validate") && !deps.contains("io::run"));
    let g = imports();
    assert!(g["sim"].contains("physics::forces") && g["physics::forces"].contains("model"));
    let mut planted = g.clone();
    planted
        .entry("base::units".into())
        .or_default()
        .insert("sim".into());
    assert!(find_cycle(&planted).is_some());
}

/// Pairs the layers allow but the design forbids: the physics layer takes
/// perinet's own types (`physics::forces::ContactParams`, the model's
/// materials, boundary conditions built in `model`), never a scene type,
/// so that a term can be built in code without a scene.
const FORBIDDEN: &[(&str, &str)] = &[("physics", "input")];

#[test]
fn the_physics_imports_no_scene_type() {
    let mut wrong = Vec::new();
    for (unit, deps) in imports() {
        for (m, d) in FORBIDDEN {
            let layer = unit.split("::").next().unwrap();
            if layer == *m && deps.iter().any(|x| x.split("::").next() == Some(*d)) {
                wrong.push(format!("`{unit}` imports from `{d}`"));
            }
        }
    }
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
}

/// The type names defined in the input layer (`pub struct X`, `pub enum X`)
/// that `code` names through a `crate::input::` path (a `use` or a full path).
fn input_types_named(code: &str, defined: &BTreeSet<String>) -> BTreeSet<String> {
    let mut names = BTreeSet::new();
    for (k, _) in code.match_indices("crate::input::") {
        let tail = &code[k..];
        let end = tail.find(';').unwrap_or(tail.len());
        for w in tail[..end].split(|c: char| !(c.is_alphanumeric() || c == '_')) {
            if defined.contains(w) {
                names.insert(w.to_string());
            }
        }
    }
    names
}

/// The type names defined in the input layer.
fn input_types() -> BTreeSet<String> {
    let mut files = Vec::new();
    rust_files(&src().join("input"), &mut files);
    let mut names = BTreeSet::new();
    for f in files {
        let code = code_of(&std::fs::read_to_string(&f).unwrap());
        for kw in ["pub struct ", "pub enum "] {
            for (k, _) in code.match_indices(kw) {
                let n: String = code[k + kw.len()..]
                    .chars()
                    .take_while(|c| c.is_alphanumeric() || *c == '_')
                    .collect();
                names.insert(n);
            }
        }
    }
    names
}

/// The public fields of `code` (`pub name: Type`) whose type names one of
/// `types`, as `name: Type`.
fn leaking_fields(code: &str, types: &BTreeSet<String>) -> Vec<String> {
    let mut out = Vec::new();
    for line in code.lines() {
        let l = line.trim();
        let Some(rest) = l.strip_prefix("pub ") else {
            continue;
        };
        let Some((name, ty)) = rest.split_once(':') else {
            continue;
        };
        if name.contains(' ') || name.contains('(') || ty.starts_with(':') {
            continue;
        }
        let words = ty.split(|c: char| !(c.is_alphanumeric() || c == '_'));
        if words.clone().any(|w| types.contains(w)) {
            out.push(format!("{name}:{ty}"));
        }
    }
    out
}

/// A scene type must not reach the physics through a public field of the
/// model's or the physics' structures (e.g. the model's materials as
/// scene specs): a field there whose type is one the file takes from the
/// input layer fails. The generator (`model/network`), whose input is the
/// scene, is not scanned.
#[test]
fn no_public_field_of_model_or_physics_holds_a_scene_type() {
    let defined = input_types();
    assert!(defined.contains("MaterialSpec") && defined.contains("Scene"));
    let planted =
        "use crate::input::scene::{MaterialSpec, Scene};\n    pub materials: Vec<MaterialSpec>,\n";
    let named = input_types_named(planted, &defined);
    assert_eq!(
        leaking_fields(planted, &named).len(),
        1,
        "the scan sees a planted leak"
    );
    let mut wrong = Vec::new();
    for layer in ["model", "physics"] {
        let mut files = Vec::new();
        rust_files(&src().join(layer), &mut files);
        for f in files {
            let rel = f.strip_prefix(src()).unwrap();
            if rel.starts_with("model/network") {
                continue;
            }
            let code = code_of(&std::fs::read_to_string(&f).unwrap());
            for l in leaking_fields(&code, &input_types_named(&code, &defined)) {
                wrong.push(format!("{}: pub {l}", rel.display()));
            }
        }
    }
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
}

/// Types that change behind a shared reference: atomics, locks, cells.
/// The model holds none, so that what a run changes (broken bonds, their
/// histories) lives in the run's state and is written through `&mut`.
const INTERIOR_MUTABLE: &[&str] = &[
    "Mutex",
    "RwLock",
    "RefCell",
    "Cell",
    "UnsafeCell",
    "OnceCell",
    "OnceLock",
    "LazyLock",
];

/// Where the code of the `.rs` files under `dir` names an interior-mutable
/// type (an `Atomic…` type or one of [`INTERIOR_MUTABLE`]; comments left
/// out), as `file:line: word`.
fn interior_mutability(dir: &Path) -> Vec<String> {
    let mut files = Vec::new();
    rust_files(dir, &mut files);
    files.sort();
    let mut found = Vec::new();
    for f in files {
        let code = code_of(&std::fs::read_to_string(&f).unwrap());
        for (n, line) in code.lines().enumerate() {
            for w in line.split(|c: char| !(c.is_alphanumeric() || c == '_')) {
                if w.starts_with("Atomic") || INTERIOR_MUTABLE.contains(&w) {
                    let rel = f.strip_prefix(dir).unwrap_or(&f);
                    found.push(format!("{}:{}: {w}", rel.display(), n + 1));
                }
            }
        }
    }
    found
}

/// Copies the `.rs` files under `from` to `to` (same relative paths).
fn copy_tree(from: &Path, to: &Path) {
    let mut files = Vec::new();
    rust_files(from, &mut files);
    for f in files {
        let dst = to.join(f.strip_prefix(from).unwrap());
        std::fs::create_dir_all(dst.parent().unwrap()).unwrap();
        std::fs::copy(&f, dst).unwrap();
    }
}

/// The model holds no atomic, lock or cell: the run's changing state
/// (which bonds are broken, break logs, separation histories) is the
/// run's (`model::BondStates`, owned by `sim`), written through `&mut`.
/// The scan is shown to fail on a temporary copy of `src/model` with an
/// atomic planted in a family (and to skip one in a comment).
#[test]
fn the_model_holds_no_atomics_locks_or_cells() {
    let model = src().join("model");
    let found = interior_mutability(&model);
    assert!(found.is_empty(), "src/model:\n{}", found.join("\n"));

    let copy = Path::new(env!("CARGO_TARGET_TMPDIR")).join("layers_model_copy");
    let _ = std::fs::remove_dir_all(&copy);
    copy_tree(&model, &copy);
    let fam = copy.join("family.rs");
    let text = std::fs::read_to_string(&fam).unwrap();
    assert!(interior_mutability(&copy).is_empty(), "the copy is clean");
    let commented = format!("{text}\n// param: Vec<AtomicU32> (a comment)\n");
    std::fs::write(&fam, commented).unwrap();
    assert!(
        interior_mutability(&copy).is_empty(),
        "comments are skipped"
    );
    let planted = text.replacen(
        "pub struct BondFamily {",
        "pub struct BondFamily {\n    param: Vec<std::sync::atomic::AtomicU32>,",
        1,
    );
    assert_ne!(planted, text, "the family's struct is found to plant in");
    std::fs::write(&fam, planted).unwrap();
    let found = interior_mutability(&copy);
    assert!(
        found.len() == 1 && found[0].starts_with("family.rs:") && found[0].ends_with(": AtomicU32"),
        "the planted atomic: {found:?}"
    );
    std::fs::write(copy.join("cache.rs"), "struct C(std::cell::RefCell<u8>);\n").unwrap();
    assert_eq!(interior_mutability(&copy).len(), 2, "a planted RefCell too");
    std::fs::remove_dir_all(&copy).unwrap();
}
