//! The input layer: the scene schema (TOML), its checks, overrides, presets and builder.

pub mod scene;
