//! `perinet export-lammps`: a LAMMPS data file (`atom_style peri`, molecule
//! ids per body) and an input deck (in the scene's `[lammps] units`,
//! default nano) that run the physics of a scene, for the features
//! LAMMPS's PERI package can express. Anything it
//! cannot express is listed in an error, unless the caller skips them
//! (the list then comes back as warnings). [`Export::outputs`] names the
//! files it writes, for the CLI's check that none is an input or a user's
//! file ([`crate::interop::lammps::replace`]).
//!
//! Units: every value is converted by [`crate::base::units::LammpsUnits::to_deck`]
//! into the scene's `[lammps] units` (the bpm deck and the van der Waals
//! table: nano only). In the default, LAMMPS `units nano` (nm, ns, ag = 1e-21 kg):
//! every number that carries mass — densities, the micromodulus c, ε/V,
//! the table's energy and force densities, `fix addforce` force densities
//! — is perinet's times 1000 ([`crate::base::units::to_nano`]); lengths, times
//! and velocities are the same. LAMMPS's thermo pe and ke are then in zJ
//! (sums of energy densities, zJ/nm³, as `rmass` holds the density) and
//! its temp in K.
//!
//! Mapping (checked against LAMMPS 22 Jul 2025 by `lammps_inputs/`):
//! - one atom type per material (type = material index + 1, as perinet's
//!   dump writes it); `pair_coeff I J c δ s0 0` with the bodies' c and δ;
//! - bonds: LAMMPS forms them once, between atoms within δ; with fibers the
//!   first `run 0` excludes pairs of different molecules, so bonds stay
//!   within a fiber; then `neigh_modify exclude molecule/intra all` keeps
//!   contact and Lennard-Jones between fibers only;
//! - partial volumes and LAMMPS's contact force both follow `lattice`: on
//!   with `lattice none <spacing>`, both off with `lattice none 1e-12`;
//! - shrink-wrapped boundaries with the data file's box as minimum
//!   (`boundary m m m`), so fragments that fly off are not lost;
//! - initial velocities: the `Velocities` section of the data file; fixed
//!   and velocity boundaries: `velocity G set` + `fix setforce 0 0 0`;
//!   body forces: `fix addforce` (a force density, as LAMMPS's peri
//!   forces are);
//! - van der Waals: `pair_style hybrid/overlay peri/pmb lj/cut`, ε divided
//!   by the node volume (LAMMPS adds the LJ force as a force density); a
//!   capped core (cap above [`LJ_CUT_MAX_CAP`]·σ, the default) as
//!   `pair_style table` written from perinet's own `lj()` into `vdw.table`.
//!
//! One file per job: `features.rs` lists what LAMMPS cannot express (and
//! finds the peri/pmb coefficients on the way), `data.rs` writes the data
//! file, `deck.rs` the deck's style-independent sections (preamble,
//! boundary conditions, integration and thermo, dump), `peri.rs` the
//! peri/pmb deck that uses them, and `table.rs` the van der Waals table. A
//! deck of another style (a bond style) is a writer beside `peri.rs` that
//! reuses `deck.rs`.

pub mod bpm;
mod data;
mod deck;
mod features;
mod peri;
mod table;

use crate::base::error::{Error, Result};
use crate::input::scene::Scene;
use crate::interop::lammps::replace::Output;
use crate::io::output::write_atomic;
use crate::model::network::BodyKind;
use crate::model::Model;
use crate::sim::Simulation;
use std::path::Path;

pub use table::{table_grid, LJ_CUT_MAX_CAP, TABLE_POINTS_MAX, TABLE_POINTS_MIN};

/// An exported case.
#[derive(Clone, Debug)]
pub struct Export {
    /// The data file (`data.peri`).
    pub data: String,
    /// The input deck (`in.lammps`), reading `data.peri`.
    pub deck: String,
    /// The tabulated van der Waals potential (`vdw.table`), when the scene's
    /// Lennard-Jones core is capped (see [`table_grid`]).
    pub table: Option<String>,
    /// Features not expressed (empty unless skipped).
    pub warnings: Vec<String>,
}

impl Export {
    /// Writes `data.peri`, `in.lammps` and (when there is one) `vdw.table`
    /// into `dir` (which must exist), each whole or not at all.
    pub fn write(&self, dir: &Path) -> Result<()> {
        write_atomic(&dir.join("data.peri"), |w| {
            w.write_all(self.data.as_bytes())
        })?;
        write_atomic(&dir.join("in.lammps"), |w| {
            w.write_all(self.deck.as_bytes())
        })?;
        self.write_table(dir)
    }

    /// Writes `vdw.table` into `dir` when the export has one.
    pub fn write_table(&self, dir: &Path) -> Result<()> {
        write_table_file(dir, self.table.as_deref())
    }

    /// The files [`Export::write`] writes into `dir`, with the marks of an
    /// earlier export's (for [`crate::interop::lammps::replace::check`]).
    pub fn outputs(&self, dir: &Path) -> Vec<Output> {
        let mut v = vec![
            Output {
                path: dir.join("data.peri"),
                marks: vec![DATA_MARK],
            },
            Output {
                path: dir.join("in.lammps"),
                marks: vec![EXPORT_MARK, bpm::BPM_MARK],
            },
        ];
        v.extend(table_output(dir, self.table.is_some()));
        v
    }
}

/// The start of the first line of the data files the exporter writes
/// (`data.peri`, and `data.bpm`'s `LAMMPS data file (atom_style bond, ...)
/// written by perinet` is matched by [`bpm::BPM_DATA_MARK`]).
pub const DATA_MARK: &str = "LAMMPS data file written by perinet";

/// The start of the first line of `vdw.table`.
pub const TABLE_MARK: &str = "# perinet ";

/// `vdw.table` as an output, when the export has one.
fn table_output(dir: &Path, has: bool) -> Option<Output> {
    has.then(|| Output {
        path: dir.join("vdw.table"),
        marks: vec![TABLE_MARK],
    })
}

/// The start of the first line of every exported deck (how `perinet
/// validate --update-references` tells exported decks from hand-written
/// ones).
pub const EXPORT_MARK: &str = "# perinet export of scene";

/// The comment line of every exported deck that states its units.
// The text is part of every committed deck (lammps_inputs/) and of the
// LAMMPS references run from them, so it is kept byte for byte; the unit
// conversions are in `src/base/units.rs`.
pub const UNITS_COMMENT: &str = "# units nano: nm, ns, ag (1e-21 kg); density ag/nm^3, c pN/nm^6, force density pN/nm^3, energy zJ, temp K (perinet's fg-based numbers x1000 where mass enters; src/units.rs)";

/// Exports `sim` (built from `scene`) for LAMMPS. With `skip_unsupported
/// = false` any feature LAMMPS cannot express is an [`Error::Unsupported`]
/// listing all of them; with it they come back as warnings.
pub fn export(scene: &Scene, sim: &Simulation, skip_unsupported: bool) -> Result<Export> {
    let (params, mut unsupported) = features::unsupported_features(scene, sim);
    let u = scene.lammps.units;
    let capped = crate::sim::pair_params(scene)
        .vdw
        .is_some_and(|v| v.cap_factor > LJ_CUT_MAX_CAP);
    if capped && u != crate::base::units::LammpsUnits::Nano {
        unsupported.push(format!(
            "van der Waals with a capped core is exported as a `pair_style table` in units nano only, and the scene has [lammps] units = \"{u}\""
        ));
    }
    if !unsupported.is_empty() && !skip_unsupported {
        return Err(Error::Unsupported(format!(
            "the scene uses features LAMMPS cannot express:\n  - {}\n(pass --skip-unsupported to export anyway, without them)",
            unsupported.join("\n  - ")
        )));
    }
    let (deck, table) = peri::deck_text(scene, sim, &params);
    Ok(Export {
        data: data::data_file(scene, sim),
        deck,
        table,
        warnings: unsupported,
    })
}

/// Writes `table` (if any) as `dir/vdw.table`, whole or not at all.
fn write_table_file(dir: &Path, table: Option<&str>) -> Result<()> {
    match table {
        Some(t) => write_atomic(&dir.join("vdw.table"), |w| w.write_all(t.as_bytes())),
        None => Ok(()),
    }
}

/// Whether the model has fibers (their bodies are LAMMPS molecules).
fn has_fibers(m: &Model) -> bool {
    m.bodies.iter().any(|b| b.kind == BodyKind::Fiber)
}
