//! Checkpoints: the whole dynamic state in one file, written atomically
//! (temporary file, fsync, rename), so a kill at any moment leaves the last
//! good checkpoint.
//!
//! Layout (little endian): magic `PERINETCKPT\0`, u32 format version, u64
//! length of a JSON header ([`CheckpointMeta`]), the header, then f64
//! arrays pos, vel, force (3n each), reactions (3k), one byte per bond
//! entry per family (broken flags), then per family the separation history
//! (u64 bits of an f64 per entry, for families that track it), the α
//! rule's per-node critical stretch (u64 bits of an f64 per node, when
//! `bonds.critical_stretch_alpha` ≠ 0), per
//! neighbour list its build count, length and build positions, and last a
//! u64 FNV-1a 64 checksum of every byte before it. The reader checks the
//! checksum before it reads anything else, and every length against the
//! bytes left before it uses it, so that a damaged file is refused with a
//! message, never read half or in a panic.
//!
//! The checksum catches damage, not forgery. What `--resume` trusts is
//! checked against the files themselves: the header records the FNV-1a 64
//! of every byte of `energy.csv` and `dump.lammpstrj` up to its recorded
//! length and of every input file the run read ([`InputDigest`], the
//! `[[lammps_data]]` files; the stored `scene.toml` is self-contained,
//! its `extends` bases flattened into it), and each is re-hashed before a
//! resume. A checkpoint written by another perinet version
//! (`perinet_version`) is refused, naming both versions: the state and
//! the outputs it continues may differ between versions.

use crate::base::error::{Error, Result};
use crate::io::output::write_atomic;
use crate::sim::{Persist, Reader, Simulation};
use serde::{Deserialize, Serialize};
use std::io::Write;
use std::path::Path;

const MAGIC: &[u8; 12] = b"PERINETCKPT\0";
/// Format version (3: the trailing checksum; 4: the hashes of the
/// appended outputs and of the input files in the header).
pub const VERSION: u32 = 4;

pub use crate::io::output::{fnv1a64, fnv1a64_more, FNV_OFFSET};

/// A writer that passes bytes on and keeps the FNV-1a 64 of what it
/// passed, so that a checkpoint is streamed to its file with its checksum
/// instead of being assembled in memory first (about 290 bytes a node of
/// the million-node membrane).
struct Hashing<'a> {
    w: &'a mut dyn std::io::Write,
    h: u64,
}

impl std::io::Write for Hashing<'_> {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let n = self.w.write(buf)?;
        self.h = fnv1a64_more(self.h, &buf[..n]);
        Ok(n)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.w.flush()
    }
}

/// The header of a checkpoint.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct CheckpointMeta {
    /// Step of the state.
    pub step: u64,
    /// Total steps of the run.
    pub total_steps: u64,
    /// Time step at step 0, ns (must match the scene's on resume).
    pub dt: f64,
    /// Time step in force at this step, ns (the adaptive step changes).
    pub dt_now: f64,
    /// Time and step of the last change of the time step.
    pub time_anchor: (f64, u64),
    /// Times the adaptive step changed, and its smallest and largest value.
    pub dt_updates: u64,
    /// Smallest and largest time step so far, ns.
    pub dt_range: (f64, f64),
    /// The fastest node's drift summed since the adaptive step's last
    /// update, and the margin of that update, nm ([`Simulation::dt_travel`];
    /// (0, 0) in a checkpoint without them: the next step updates).
    #[serde(default)]
    pub dt_travel_nm: (f64, f64),
    /// Simulated time to run to, ns, when the run is bounded by time (an
    /// adaptive step), not by `total_steps`.
    pub duration_ns: Option<f64>,
    /// External work, aJ.
    pub external_work: f64,
    /// External power of the last step, aJ/ns.
    pub power: f64,
    /// Energy carried off by broken bonds, aJ.
    pub broken_energy: f64,
    /// Broken-bond energy not yet booked (LAMMPS rule), aJ.
    pub pending_broken_energy: f64,
    /// Energy pair terms gained switching on, aJ.
    pub switched_energy: f64,
    /// Energy the broken bonds would carry at s0, aJ.
    pub critical_energy: f64,
    /// Largest |ledger residual| of the rows written so far, aJ.
    pub max_abs_residual: f64,
    /// Largest kinetic energy of the rows written so far, aJ.
    pub max_kinetic: f64,
    /// Nodes.
    pub nodes: usize,
    /// Bond entries per family.
    pub family_entries: Vec<usize>,
    /// Number of constraints.
    pub constraints: usize,
    /// Bytes of `energy.csv` at this step.
    pub energy_csv_len: u64,
    /// Bytes of `dump.lammpstrj` at this step.
    pub dump_len: u64,
    /// FNV-1a 64 of the first `energy_csv_len` bytes of `energy.csv`.
    pub energy_csv_fnv: u64,
    /// FNV-1a 64 of the first `dump_len` bytes of `dump.lammpstrj`
    /// ([`FNV_OFFSET`] without a dump).
    pub dump_fnv: u64,
    /// The input files the run read besides its `scene.toml`, in the
    /// scene's order: its `[[lammps_data]]` files.
    pub inputs: Vec<InputDigest>,
    /// Frames written so far.
    pub frames_written: usize,
    /// FNV-1a 64 ([`fnv1a64`]) of the run's `scene.toml` text (the scene as
    /// run: overrides and seed applied): `--resume` refuses a scene.toml
    /// edited since, or a checkpoint of another run.
    pub scene_fingerprint: u64,
    /// perinet version that wrote it.
    pub perinet_version: String,
}

impl CheckpointMeta {
    /// The header of `sim`'s current state: step, time step and its
    /// history, energy counters, model sizes. What belongs to the run's
    /// files is left empty (no steps planned, no duration, no rows, frames,
    /// residual or fingerprint); the run driver fills it in.
    pub fn of(sim: &Simulation) -> CheckpointMeta {
        let st = sim.state();
        CheckpointMeta {
            step: st.step,
            total_steps: 0,
            duration_ns: None,
            dt: sim.dt0(),
            dt_now: sim.dt(),
            time_anchor: sim.time_anchor(),
            dt_updates: sim.dt_updates(),
            dt_range: sim.dt_range(),
            dt_travel_nm: sim.dt_travel(),
            external_work: st.external_work,
            power: st.power,
            broken_energy: st.broken_energy,
            pending_broken_energy: st.pending_broken_energy,
            switched_energy: st.switched_energy,
            critical_energy: st.critical_energy,
            max_abs_residual: 0.0,
            max_kinetic: 0.0,
            nodes: sim.model().len(),
            family_entries: sim.model().bonds.iter().map(|f| f.entries()).collect(),
            constraints: sim.bcs().constraints.len(),
            energy_csv_len: 0,
            dump_len: 0,
            energy_csv_fnv: FNV_OFFSET,
            dump_fnv: FNV_OFFSET,
            inputs: Vec::new(),
            frames_written: 0,
            scene_fingerprint: 0,
            perinet_version: env!("CARGO_PKG_VERSION").into(),
        }
    }
}

impl CheckpointMeta {
    /// Checks the header's counts against each other (the checksum does
    /// not catch a forged header): the step within the run's
    /// `total_steps`, at most one frame per step up to it. The files'
    /// checks follow on resume ([`crate::io::run::resume`]).
    pub fn check_bounds(&self, path: &Path) -> Result<()> {
        let bad = |m: String| Error::Checkpoint {
            path: path.into(),
            message: format!("{m}: the header is not one a run writes; refusing to resume"),
        };
        if self.step > self.total_steps {
            return Err(bad(format!(
                "step {} is past the run's total_steps {}",
                self.step, self.total_steps
            )));
        }
        if self.frames_written as u64 > self.step.saturating_add(1) {
            return Err(bad(format!(
                "frames_written {} is more than one frame per step up to step {}",
                self.frames_written, self.step
            )));
        }
        Ok(())
    }
}

/// The content of an input file a run read, as its checkpoint records it:
/// `--resume` refuses a file whose bytes changed since.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq, Eq)]
pub struct InputDigest {
    /// The file, as the stored `scene.toml` names it (absolute).
    pub path: String,
    /// Its length, bytes.
    pub bytes: u64,
    /// FNV-1a 64 of its bytes.
    pub fnv: u64,
}

impl InputDigest {
    /// The digest of the file `path` (named `name` in the record), read
    /// in blocks.
    pub fn of(path: &Path, name: &str) -> Result<InputDigest> {
        let (bytes, fnv) = hash_file(path)?;
        Ok(InputDigest {
            path: name.to_string(),
            bytes,
            fnv,
        })
    }

    /// Checks that `path` (the file this digest names, as the scene
    /// resolves it; `what` is its field) still holds the bytes the run read;
    /// refuses, naming the file, the field and both lengths, if not.
    pub fn verify(&self, path: &Path, what: &str) -> Result<()> {
        let (bytes, fnv) = hash_file(path)?;
        if (bytes, fnv) != (self.bytes, self.fnv) {
            return Err(Error::Read {
                path: path.into(),
                message: format!(
                    "the input file of `{what}` changed since the run read it ({bytes} bytes, FNV-1a 64 {fnv:016x}; the checkpoint recorded {} bytes, {:016x}): resuming would continue a run of another model; restore the file, or start the run again with --force",
                    self.bytes, self.fnv
                ),
            });
        }
        Ok(())
    }
}

/// `s` cut to 80 characters (a forged header's version string is echoed
/// at most that long).
fn clip(s: &str) -> String {
    match s.char_indices().nth(80) {
        Some((at, _)) => format!("{}…", &s[..at]),
        None => s.to_string(),
    }
}

/// Length (bytes) and FNV-1a 64 of a file's content, read in blocks.
fn hash_file(path: &Path) -> Result<(u64, u64)> {
    use std::io::Read;
    use std::os::unix::fs::OpenOptionsExt;
    // O_NONBLOCK: a FIFO put in the file's place is refused below, not
    // waited on.
    let mut f = std::fs::OpenOptions::new()
        .read(true)
        .custom_flags(0o4000)
        .open(path)
        .map_err(|e| Error::io(path, e))?;
    if !f.metadata().map_err(|e| Error::io(path, e))?.is_file() {
        return Err(Error::Read {
            path: path.into(),
            message: "is not a regular file: an input file of a run must be one".into(),
        });
    }
    let mut buf = vec![0u8; 1 << 16];
    let (mut len, mut h) = (0u64, FNV_OFFSET);
    loop {
        let n = f.read(&mut buf).map_err(|e| Error::io(path, e))?;
        if n == 0 {
            return Ok((len, h));
        }
        len += n as u64;
        h = fnv1a64_more(h, &buf[..n]);
    }
}

/// Writes a checkpoint of `sim` to `path` atomically.
pub fn write(path: &Path, sim: &Simulation, meta: &CheckpointMeta) -> Result<()> {
    let header = serde_json::to_vec(meta).map_err(|e| Error::Output(e.to_string()))?;
    write_atomic(path, |w| {
        let mut hw = Hashing {
            w: &mut *w,
            h: FNV_OFFSET,
        };
        hw.write_all(MAGIC)?;
        hw.write_all(&VERSION.to_le_bytes())?;
        hw.write_all(&(header.len() as u64).to_le_bytes())?;
        hw.write_all(&header)?;
        sim.save(&mut hw)?;
        let sum = hw.h;
        w.write_all(&sum.to_le_bytes())
    })
}

/// Checks magic, version and checksum of a checkpoint's bytes and reads its
/// header; returns it and a reader at the first array.
fn open<'a>(data: &'a [u8], path: &'a Path) -> Result<(CheckpointMeta, Reader<'a>)> {
    let bad = |m: String| Error::Checkpoint {
        path: path.into(),
        message: m,
    };
    let mut r = Reader::new(data, path);
    if r.take(12)? != MAGIC {
        return Err(bad("not a perinet checkpoint (bad magic)".into()));
    }
    let ver = r.u32()?;
    if ver != VERSION {
        return Err(bad(format!(
            "format version {ver}, this perinet reads {VERSION}"
        )));
    }
    if data.len() < 12 + 4 + 8 + 8 {
        return Err(bad(format!(
            "truncated: {} bytes, shorter than any checkpoint",
            data.len()
        )));
    }
    let (body, sum) = data.split_at(data.len() - 8);
    let mut stored = [0u8; 8];
    stored.copy_from_slice(sum);
    if fnv1a64(body) != u64::from_le_bytes(stored) {
        return Err(bad(
            "checksum mismatch: the file is damaged or truncated (refusing to resume from it)"
                .into(),
        ));
    }
    // The checksum is not part of the fields.
    r.end_at(body.len());
    let hl = r.len("header")?;
    let header = r.take(hl)?;
    // The version first: another version's header may not parse as this
    // one's.
    let value: serde_json::Value =
        serde_json::from_slice(header).map_err(|e| bad(format!("header: {e}")))?;
    let ours = env!("CARGO_PKG_VERSION");
    let theirs = value.get("perinet_version").and_then(|v| v.as_str());
    if theirs != Some(ours) {
        let theirs = theirs.map_or("a perinet that records no version".to_string(), |v| {
            format!("perinet {}", clip(v))
        });
        return Err(bad(format!(
            "written by {theirs}, this is perinet {ours}: a run resumes only under the version that wrote its checkpoint (the state and the outputs it continues may differ between versions); resume it with that version, or start the run again with --force"
        )));
    }
    let meta: CheckpointMeta =
        serde_json::from_value(value).map_err(|e| bad(format!("header: {e}")))?;
    Ok((meta, r))
}

/// Reads only the header of a checkpoint (after checking its magic,
/// version and checksum).
pub fn read_meta(path: &Path) -> Result<CheckpointMeta> {
    let data = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    Ok(open(&data, path)?.0)
}

/// Reads a checkpoint into `sim` (whose model must be the same scene's) and
/// returns its header.
pub fn read(path: &Path, sim: &mut Simulation) -> Result<CheckpointMeta> {
    let data = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    let (meta, mut r) = open(&data, path)?;
    check_fit(&meta, sim, &r)?;
    sim.load(&mut r)?;
    if r.left() != 0 {
        return Err(r.bad(format!("{} trailing bytes", r.left())));
    }
    if !(meta.dt_now > 0.0 && meta.dt_now.is_finite()) {
        return Err(r.bad(format!(
            "time step {} is not positive and finite",
            meta.dt_now
        )));
    }
    let (travel, margin) = meta.dt_travel_nm;
    if ![travel, margin].iter().all(|v| *v >= 0.0 && v.is_finite()) {
        return Err(r.bad(format!(
            "dt_travel_nm ({travel}, {margin}) is not finite and at least 0"
        )));
    }
    sim.set_time_step(
        meta.dt_now,
        meta.time_anchor,
        (meta.dt_updates, meta.dt_range),
        meta.dt_travel_nm,
    );
    let st = sim.state_mut();
    st.step = meta.step;
    st.external_work = meta.external_work;
    st.power = meta.power;
    st.broken_energy = meta.broken_energy;
    st.pending_broken_energy = meta.pending_broken_energy;
    st.switched_energy = meta.switched_energy;
    st.critical_energy = meta.critical_energy;
    Ok(meta)
}

/// Checks that the checkpoint's header fits `sim` (its node, bond entry
/// and constraint counts, its time step at step 0) before its state is
/// read into it.
fn check_fit(meta: &CheckpointMeta, sim: &Simulation, r: &Reader<'_>) -> Result<()> {
    let n = sim.model().len();
    let fam: Vec<usize> = sim.model().bonds.iter().map(|f| f.entries()).collect();
    let k = sim.bcs().constraints.len();
    if meta.nodes != n || meta.family_entries != fam || meta.constraints != k {
        return Err(r.bad(format!(
            "does not fit the scene: {} nodes, bonds {:?}, {} constraints in the checkpoint; the scene gives {n}, {fam:?}, {k}",
            meta.nodes, meta.family_entries, meta.constraints
        )));
    }
    if meta.dt.to_bits() != sim.dt().to_bits() {
        return Err(r.bad(format!(
            "dt {} differs from the scene's {}",
            meta.dt,
            sim.dt()
        )));
    }
    Ok(())
}
