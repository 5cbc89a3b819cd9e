//! `run.precision`: the bond forces are computed in f64 only. `"f64"`
//! (the default) is accepted; `"f32"` is refused by name, from the scene
//! text, a `--set` override and the builder alike.

mod common;

use perinet::input::scene::{Precision, Scene};

/// What the refusal of f32 says: the field, the value and why.
fn assert_f32_refusal(err: &str) {
    assert!(err.contains("run.precision"), "{err}");
    assert!(err.contains("\"f32\""), "{err}");
    assert!(err.contains("did not pay"), "{err}");
    assert!(err.contains("0.95–1.13×"), "{err}");
}

#[test]
fn f64_is_accepted_in_the_scene_text() {
    let text = common::TINY.replace("[run]\n", "[run]\nprecision = \"f64\"\n");
    let scene = Scene::from_toml_str(&text, "tiny", &[]).expect("f64 is accepted");
    assert_eq!(scene.run.precision, Precision::F64);
}

#[test]
fn f32_in_the_scene_text_is_refused_naming_the_field_and_why() {
    let text = common::TINY.replace("[run]\n", "[run]\nprecision = \"f32\"\n");
    let err = Scene::from_toml_str(&text, "tiny", &[])
        .expect_err("f32 is refused")
        .to_string();
    assert_f32_refusal(&err);
}

#[test]
fn f32_by_override_is_refused_naming_the_field_and_why() {
    let sets = common::sets(&["run.precision=\"f32\""]);
    let err = Scene::from_toml_str(common::TINY, "tiny", &sets)
        .expect_err("f32 is refused")
        .to_string();
    assert_f32_refusal(&err);
}

#[test]
fn f32_from_the_builder_is_refused_naming_the_field_and_why() {
    let err = common::block([3, 3, 3])
        .with(|s| s.run.precision = Precision::F32)
        .build()
        .expect_err("f32 is refused")
        .to_string();
    assert_f32_refusal(&err);
}
