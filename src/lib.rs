//! # perinet
//!
//! A peridynamic solver for 3-D nanofiber networks and carbon-nanotube
//! reinforced polymer composites, after Bobaru & Silling, "Peridynamic 3D
//! models of nanofiber networks and carbon nanotube-reinforced composites".
//!
//! The data flow is one way: a [`Scene`] (TOML, or built in code) is
//! validated, a [`Network`] of nodes is generated from its regions, a
//! [`Model`] of bonds is formed from it, and a [`Simulation`] steps it;
//! [`io::run`] writes a run's files.
//!
//! ```
//! use perinet::{model::network, Scene};
//! let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/membrane.toml")).unwrap();
//! let scene = Scene::from_toml_str(&text, "membrane.toml", &["families.0.count=3".into(), "families.1.count=3".into()]).unwrap();
//! let net = network::generate(&scene).unwrap();
//! assert_eq!(net.stats.fibers, 6);
//! ```
//!
//! The modules are the layers, bottom to top; a module imports only from
//! its own layer or those below it (`tests/layers.rs`):
//! [`base`], [`formats`], [`input`], [`model`], [`physics`], [`sim`],
//! [`io`], [`interop`], [`verify`].
//!
//! Units: nm, ns, fg (1e-18 kg), so forces in nN, energies in aJ and
//! moduli in GPa; LAMMPS `units nano` (mass in ag = 1e-21 kg) only at the
//! export and the dump: see [`base::units`].
//!
//! Features (all default): `plot` (pictures: `io::viz`), `verify`
//! (the [`verify`] layer's modules) and `cli` (the `perinet` binary). A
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
pub use input::scene::Scene;
pub use model::network::Network;
pub use model::Model;
pub use sim::{Energies, EnergyKind, Simulation, StepObserver, Stop};

/// The README's code blocks, compiled and run as doc tests.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;
