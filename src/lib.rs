//! # perinet
//!
//! A peridynamic solver for 3-D nanofiber networks and carbon-nanotube
//! reinforced polymer composites, after Bobaru & Silling, "Peridynamic 3D
//! models of nanofiber networks and carbon nanotube-reinforced composites".
//!
//! The data flow is one way: a [`scene::Scene`] (TOML) is validated, a
//! [`network::Network`] of nodes is generated from its regions
//! ([`geometry`]), and [`output`] writes it.
//!
//! ```
//! use perinet::{input::scene::Scene, model::network};
//! let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/membrane.toml")).unwrap();
//! let scene = Scene::from_toml_str(&text, "membrane.toml", &["families.0.count=3".into(), "families.1.count=3".into()]).unwrap();
//! let net = network::generate(&scene).unwrap();
//! assert_eq!(net.stats.fibers, 6);
//! ```
//!
//! Units: nm, ns, fg (1e-18 kg), so forces in nN, energies in aJ and
//! moduli in GPa; LAMMPS `units nano` (mass in ag = 1e-21 kg) only at the
//! export and the dump: see [`units`].
//!
//! Features (all default): `plot` (pictures: `viz`), `verify` (`analytic`,
//! `case`, `validate`, `reproduce`) and `cli` (the `perinet` binary). A
//! program that only simulates depends with `default-features = false`
//! (docs/library.md).
#![warn(missing_docs)]

pub mod base;
pub mod formats;
pub mod input;
pub mod interop;
pub mod io;
pub mod model;
pub mod physics;
pub mod sim;
pub mod verify;

pub use base::error::{Error, Result};
