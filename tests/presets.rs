//! Named presets (`preset = "fast" | "balanced" | "accurate"`, see
//! `src/input/scene/preset.rs`): the preset's values fill the knobs a scene
//! leaves out; explicit keys, `extends` bases and `--set` overrides win; an
//! unknown name is an error naming the field, the value and the valid
//! names; a scene without a preset is today's defaults bit for bit.

use perinet::input::scene::preset::{self, PRESETS};
use perinet::input::scene::{RunSpec, Scene};
use perinet::sim::Simulation;

mod common;

/// A small network of two crossing families with `[contact]` and `[vdw]`
/// tables that set none of the preset's knobs; `head` goes at the top
/// level, `run` into `[run]`, `vdw` into `[vdw]`.
fn text(head: &str, run: &str, vdw: &str) -> String {
    let family = |name: &str, direction: &str, seed_max: &str| {
        format!(
            r#"
[[families]]
name = "{name}"
material = "polymer"
count = 3
nodes_per_fiber = 12
spacing_nm = 2.0
diameter_nm = 1.0
sigma = 0.15
direction = {direction}
seed_region = {{ shape = "box", min_nm = [0.0, 0.0, 0.0], max_nm = {seed_max} }}
"#
        )
    };
    let x = family("x", "[1.0, 0.0, 0.0]", "[2.0, 24.0, 3.0]");
    let y = family("y", "[0.0, 1.0, 0.0]", "[24.0, 2.0, 3.0]");
    format!(
        r#"
name = "presets"
seed = 3
{head}
domain = {{ shape = "box", min_nm = [0.0, 0.0, 0.0], max_nm = [24.0, 24.0, 3.0] }}

[[materials]]
name = "polymer"
youngs_modulus_gpa = 1.5
density_kg_per_m3 = 1200

{x}
{y}
[contact]
range_nm = 1.0

[vdw]
hamaker_aj = 0.065
{vdw}

[run]
steps = 40
{run}

[[boundary]]
name = "left"
kind = "velocity"
velocity_nm_per_ns = [-20.0, 0.0, 0.0]
region = {{ shape = "box", min_nm = [-1.0, -1.0, -1.0], max_nm = [3.0, 25.0, 4.0] }}
"#
    )
}

fn parse(t: &str, sets: &[&str]) -> Result<Scene, String> {
    Scene::from_toml_str(t, "presets", &common::sets(sets)).map_err(|e| e.to_string())
}

fn scene(t: &str, sets: &[&str]) -> Scene {
    parse(t, sets).unwrap_or_else(|e| panic!("rejected: {e}"))
}

/// (safety, contact skin, vdW skin, vdW cutoff factor) of a scene.
fn knobs(s: &Scene) -> (f64, f64, f64, f64) {
    let c = s.contact.as_ref().expect("a [contact] table");
    let v = s.vdw.as_ref().expect("a [vdw] table");
    (s.run.safety_factor, c.skin_nm, v.skin_nm, v.cutoff_factor)
}

#[test]
fn each_preset_supplies_its_values() {
    for p in &PRESETS {
        let s = scene(&text(&format!("preset = {:?}", p.name), "", ""), &[]);
        assert_eq!(s.preset.as_deref(), Some(p.name));
        assert_eq!(
            knobs(&s),
            (p.safety_factor, p.skin_nm, p.skin_nm, p.vdw_cutoff_factor),
            "preset {}",
            p.name
        );
        // Selected by --set as well.
        let s = scene(&text("", "", ""), &[&format!("preset={}", p.name)]);
        assert_eq!(
            knobs(&s),
            (p.safety_factor, p.skin_nm, p.skin_nm, p.vdw_cutoff_factor)
        );
    }
    // The presets are ordered from cheap to accurate: the time step falls
    // and the van der Waals cutoff grows.
    for w in PRESETS.windows(2) {
        assert!(w[0].safety_factor >= w[1].safety_factor, "{w:?}");
        assert!(w[0].vdw_cutoff_factor <= w[1].vdw_cutoff_factor, "{w:?}");
    }
    assert!(PRESETS[0].safety_factor > PRESETS[2].safety_factor);
    assert_eq!(preset::names(), "fast, balanced, accurate");
}

#[test]
fn explicit_keys_and_overrides_win() {
    let fast = preset::find("fast").expect("the fast preset");
    let s = scene(
        &text(
            "preset = \"fast\"",
            "safety_factor = 0.42",
            "cutoff_factor = 3.3",
        ),
        &[],
    );
    assert_eq!(knobs(&s), (0.42, fast.skin_nm, fast.skin_nm, 3.3));
    // --set over the file's explicit key and over the preset.
    let s = scene(
        &text("preset = \"fast\"", "safety_factor = 0.42", ""),
        &["run.safety_factor=0.33", "contact.skin_nm=0.75"],
    );
    assert_eq!(
        knobs(&s),
        (0.33, 0.75, fast.skin_nm, fast.vdw_cutoff_factor)
    );
    // --set preset replaces the file's preset.
    let acc = preset::find("accurate").expect("the accurate preset");
    let s = scene(&text("preset = \"fast\"", "", ""), &["preset=accurate"]);
    assert_eq!(s.preset.as_deref(), Some("accurate"));
    assert_eq!(knobs(&s).0, acc.safety_factor);
}

#[test]
fn a_preset_never_turns_a_term_on() {
    let t = text("preset = \"accurate\"", "", "");
    let cut = t.find("[contact]").expect("contact table");
    let end = t.find("[run]").expect("run table");
    let bare = format!("{}{}", &t[..cut], &t[end..]);
    let s = scene(&bare, &[]);
    assert!(s.contact.is_none() && s.vdw.is_none());
    assert_eq!(
        s.run.safety_factor,
        preset::find("accurate").unwrap().safety_factor
    );
    // No [run] table at all: the preset still sets the safety factor.
    let run_at = bare.find("[run]").unwrap();
    let no_run = format!(
        "{}{}",
        &bare[..run_at],
        &bare[bare.find("[[boundary]]").unwrap()..]
    );
    let s = scene(&no_run, &[]);
    assert_eq!(
        s.run.safety_factor,
        preset::find("accurate").unwrap().safety_factor
    );
}

#[test]
fn presets_are_the_lowest_layer_under_extends() {
    let d = common::tmp_dir("extends");
    let fast = preset::find("fast").unwrap();
    // The base selects the preset; the extending file sets one knob.
    std::fs::write(
        d.join("base.toml"),
        text("preset = \"fast\"", "", "cutoff_factor = 3.1"),
    )
    .unwrap();
    std::fs::write(
        d.join("child.toml"),
        "extends = \"base.toml\"\nname = \"child\"\n[run]\nsafety_factor = 0.5\n",
    )
    .unwrap();
    let s = Scene::from_file(&d.join("child.toml"), &[]).expect("a valid scene");
    assert_eq!(s.preset.as_deref(), Some("fast"));
    assert_eq!(knobs(&s), (0.5, fast.skin_nm, fast.skin_nm, 3.1));
    // The extending file selects the preset; the base's explicit key wins.
    std::fs::write(d.join("base2.toml"), text("", "safety_factor = 0.6", "")).unwrap();
    std::fs::write(
        d.join("child2.toml"),
        "extends = \"base2.toml\"\nname = \"child2\"\npreset = \"fast\"\n",
    )
    .unwrap();
    let s = Scene::from_file(&d.join("child2.toml"), &[]).expect("a valid scene");
    assert_eq!(
        knobs(&s),
        (0.6, fast.skin_nm, fast.skin_nm, fast.vdw_cutoff_factor)
    );
}

#[test]
fn an_unknown_preset_names_the_field_the_value_and_the_choices() {
    for (head, sets, value) in [
        ("preset = \"turbo\"", vec![], "\"turbo\""),
        ("", vec!["preset=Fast"], "\"Fast\""),
        ("", vec!["preset=3"], "3"),
    ] {
        let e = parse(&text(head, "", ""), &sets).expect_err("an unknown preset");
        assert!(e.contains(&format!("`preset` = {value}")), "{e}");
        assert!(e.contains("valid names: fast, balanced, accurate"), "{e}");
    }
    // A non-string in the file is a schema error with its line.
    let t = text("preset = 3", "", "");
    let line = t.lines().position(|l| l == "preset = 3").unwrap() + 1;
    let e = parse(&t, &[]).expect_err("not a string");
    assert!(
        e.contains("preset") && e.contains(&format!("line {line}")),
        "{e}"
    );
}

/// The final state of a short run, as bits.
fn run_bits(s: &Scene) -> Vec<u64> {
    let mut sim = Simulation::from_scene(s).expect("a simulation");
    for _ in 0..s.run.steps.unwrap() {
        sim.step(false).expect("a stable step");
    }
    sim.state()
        .pos
        .iter()
        .chain(&sim.state().vel)
        .flat_map(|v| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>())
        .collect()
}

#[test]
fn no_preset_is_todays_defaults_bit_for_bit() {
    let t = text("", "", "");
    let s = scene(&t, &[]);
    assert!(s.preset.is_none());
    // Nothing is added: the scene equals the plain schema's (serde
    // defaults only) ...
    let plain: Scene = toml::from_str(&t).expect("the schema");
    assert_eq!(s, plain);
    assert_eq!(
        s.run,
        RunSpec {
            steps: Some(40),
            ..RunSpec::default()
        }
    );
    // ... and `balanced` is those defaults: same knobs, same run, bit for
    // bit.
    let b = scene(&text("preset = \"balanced\"", "", ""), &[]);
    assert_eq!(knobs(&b), knobs(&s));
    assert_eq!(
        Scene {
            preset: None,
            ..b.clone()
        },
        s
    );
    let bits = run_bits(&s);
    assert_eq!(run_bits(&b), bits);
    // The other presets do change the run (so the comparison can fail).
    let f = scene(&text("preset = \"fast\"", "", ""), &[]);
    assert_ne!(run_bits(&f), bits);
}

/// Each knob's TOML path is the field `Knob::read` names: a value set at
/// the path (by `--set`) reads back from that field and from no other
/// knob's, and the preset's entries give every knob its own value.
#[test]
fn each_knob_path_names_its_field() {
    use preset::Knob;
    for (i, k) in Knob::ALL.into_iter().enumerate() {
        let (section, key) = k.path();
        // Valid and unlike any default or preset value.
        let v = [0.375, 0.5, 0.625, 2.75][i];
        let s = scene(&text("", "", ""), &[&format!("{section}.{key}={v}")]);
        assert_eq!(k.read(&s), Some(v), "{k:?} at {section}.{key}");
        let base = scene(&text("", "", ""), &[]);
        for other in Knob::ALL.into_iter().filter(|o| *o != k) {
            assert_eq!(
                other.read(&s),
                other.read(&base),
                "{other:?} moved by {k:?}"
            );
        }
    }
    for p in &PRESETS {
        for (k, v) in p.entries() {
            assert_eq!(k.of(p), v, "{}", p.name);
        }
    }
}
