//! Files of a run: `energy.csv` rows, VTK frames and the LAMMPS-style
//! dump of a simulation (encoded by [`crate::formats`]), and the
//! append-only files that hold the rows and dump frames, checked on
//! resume.

use super::lock::O_NOFOLLOW;
use super::write_atomic;
use super::{fnv1a64_more, FNV_OFFSET};
use crate::base::error::{Error, Result};
use crate::base::geometry::Vec3;
use crate::formats::dump::{self, DumpAtoms, DumpLayout};
use crate::formats::energy_csv::{self, EnergyRow};
use crate::formats::records::Records;
pub use crate::formats::records::{Prefix, RecordLayout};
use crate::formats::vtk::{self, FrameSource, XmlKind};
use crate::input::scene::{FrameFormat, Scene};
use crate::sim::{Energies, Simulation};
use std::fs::{File, OpenOptions};
use std::io::{Seek, SeekFrom, Write};
use std::os::unix::fs::{MetadataExt, OpenOptionsExt};
use std::path::{Path, PathBuf};

/// The header line of `energy.csv` for a simulation
/// ([`crate::formats::energy_csv::header`]): its pair terms and
/// boundaries.
pub fn energy_header(sim: &Simulation) -> String {
    energy_csv::header(
        sim.pair_terms().map(|t| t.name()),
        sim.bcs().constraints.iter().map(|c| c.name.as_str()),
    )
}

/// One row of `energy.csv` ([`crate::formats::energy_csv::row`]).
pub fn energy_row(e: &Energies) -> String {
    energy_csv::row(&EnergyRow {
        step: e.step,
        time: e.time,
        kinetic: e.kinetic,
        strain: e.strain,
        terms: &e.terms,
        total: e.total,
        external_work: e.external_work,
        broken_energy: e.broken_energy,
        critical_energy: e.critical_energy,
        switched_energy: e.switched_energy,
        residual: e.residual,
        dt: e.dt,
        broken_bonds: e.broken_bonds,
        damage_max: e.damage_max,
        damage_mean: e.damage_mean,
        damaged_nodes: e.damaged_nodes,
        reactions: &e.reactions,
    })
}

/// What an [`AppendFile`] writes to: a file, or in tests a writer that
/// fails as a full disk does.
pub trait RecordSink: Write {
    /// Cuts the sink back to its first `len` bytes, the next write going
    /// there.
    fn truncate_to(&mut self, len: u64) -> std::io::Result<()>;
    /// Flushes it to disk.
    fn sync(&self) -> std::io::Result<()>;
}

impl RecordSink for File {
    fn truncate_to(&mut self, len: u64) -> std::io::Result<()> {
        self.set_len(len)?;
        self.seek(SeekFrom::Start(len)).map(|_| ())
    }
    fn sync(&self) -> std::io::Result<()> {
        self.sync_data()
    }
}

/// An append-only text file written in whole records: each record is one
/// `write_all` followed by a flush, and a record that fails part-way (a
/// full disk: `ENOSPC`) is cut off again before the error is returned, so
/// the file is complete to its last record at any moment but a kill inside
/// a write. It keeps the FNV-1a 64 of every byte written to it from its
/// start ([`AppendFile::hash`]), which a checkpoint records beside the
/// length. Resuming checks the file's first bytes against both
/// ([`AppendFile::open_verified`]) and truncates it to that length. It is
/// never opened through a symlink, and only as a regular file.
pub struct AppendFile<W: RecordSink = File> {
    path: PathBuf,
    file: W,
    len: u64,
    hash: u64,
}

/// A run file opened for a resume whose first bytes were checked against
/// the checkpoint, not yet cut back to them: [`Verified::cut`] does, once
/// every other check of the resume has passed, so that a refused resume
/// modifies no file.
pub struct Verified {
    file: AppendFile,
    /// What the checked bytes hold.
    pub prefix: Prefix,
}

impl Verified {
    /// Truncates the file to the checked length (dropping what a killed
    /// run wrote after its checkpoint); appends go on from there.
    pub fn cut(mut self) -> Result<AppendFile> {
        let len = self.file.len;
        self.file
            .file
            .truncate_to(len)
            .map_err(|e| Error::io(&self.file.path, e))?;
        Ok(self.file)
    }
}

/// A resume's refusal of the run file `path` (`PATH: message`).
fn refuse(path: &Path, message: String) -> Error {
    Error::Read {
        path: path.into(),
        message,
    }
}

/// Refuses `path` unless it is a regular file of one link (not a symlink,
/// a directory, a device or a FIFO, and no other name of the file
/// elsewhere that writing it would change); returns its metadata.
fn regular_file(path: &Path) -> Result<std::fs::Metadata> {
    let m = std::fs::symlink_metadata(path).map_err(|e| Error::io(path, e))?;
    let what = if m.file_type().is_symlink() {
        Some("a symlink".to_string())
    } else if !m.is_file() {
        Some("not a regular file".to_string())
    } else if m.nlink() != 1 {
        Some(format!("a file of {} hard links", m.nlink()))
    } else {
        None
    };
    match what {
        Some(what) => Err(refuse(
            path,
            format!(
                "is {what}: a run writes its outputs only as regular files of its own directory, never through another name; refusing to write it (move it away and start the run again with --force)"
            ),
        )),
        None => Ok(m),
    }
}

impl AppendFile<File> {
    /// Creates the file, which must not exist (a fresh run removed any
    /// earlier one): never a file or symlink planted there.
    pub fn create(path: &Path) -> Result<AppendFile> {
        let file = OpenOptions::new()
            .write(true)
            .create_new(true)
            .custom_flags(O_NOFOLLOW)
            .open(path)
            .map_err(|e| Error::io(path, e))?;
        Ok(AppendFile::with_sink(path, file, 0, FNV_OFFSET))
    }

    /// Opens the file for a resume and checks its first `len` bytes: a
    /// regular file (`regular_file`) at least `len` bytes long, whose
    /// first `len` bytes hash to `hash` (FNV-1a 64) and are whole records
    /// of `layout`. Refuses, naming the file and the length, if not. The
    /// file is not modified ([`Verified::cut`] truncates it).
    pub fn open_verified(
        path: &Path,
        len: u64,
        hash: u64,
        layout: RecordLayout,
    ) -> Result<Verified> {
        let before = regular_file(path)?;
        let file = OpenOptions::new()
            .read(true)
            .write(true)
            .custom_flags(O_NOFOLLOW)
            .open(path)
            .map_err(|e| Error::io(path, e))?;
        let m = file.metadata().map_err(|e| Error::io(path, e))?;
        if !m.is_file() || (m.dev(), m.ino()) != (before.dev(), before.ino()) || m.nlink() != 1 {
            return Err(refuse(
                path,
                "was replaced while it was opened: refusing to write it".into(),
            ));
        }
        let have = m.len();
        if have < len {
            return Err(refuse(
                path,
                format!("is {have} bytes, shorter than the {len} bytes the checkpoint recorded"),
            ));
        }
        let (got, prefix) = read_prefix(&file, path, len, layout)?;
        if got != hash {
            return Err(refuse(
                path,
                format!(
                    "its first {len} bytes (the length the checkpoint recorded) are not the bytes the run wrote (FNV-1a 64 {got:016x}, the checkpoint recorded {hash:016x}): the file was edited, or replaced by another run's; refusing to resume"
                ),
            ));
        }
        let prefix = prefix.map_err(|m| {
            refuse(
                path,
                format!("its first {len} bytes (the length the checkpoint recorded) {m}: refusing to resume"),
            )
        })?;
        Ok(Verified {
            file: AppendFile::with_sink(path, file, len, hash),
            prefix,
        })
    }
}

/// Reads the first `len` bytes of `file` line by line: their FNV-1a 64,
/// and what they hold as records of `layout` (or why they are not whole
/// records of it).
fn read_prefix(
    file: &File,
    path: &Path,
    len: u64,
    layout: RecordLayout,
) -> Result<(u64, std::result::Result<Prefix, String>)> {
    use std::io::{BufRead, Read};
    let mut r = std::io::BufReader::with_capacity(1 << 16, file.take(len));
    let mut h = FNV_OFFSET;
    let mut line = Vec::new();
    let mut lines = Records::new(layout);
    let mut read = 0u64;
    loop {
        line.clear();
        let n = r
            .read_until(b'\n', &mut line)
            .map_err(|e| Error::io(path, e))?;
        if n == 0 {
            break;
        }
        read += n as u64;
        h = fnv1a64_more(h, &line);
        lines.bytes(&line, read - n as u64);
    }
    if read != len {
        return Err(refuse(
            path,
            format!("ended after {read} of the {len} bytes the checkpoint recorded"),
        ));
    }
    Ok((h, lines.finish()))
}

impl<W: RecordSink + Send> AppendFile<W> {
    /// Appends to `sink`, which holds `len` bytes hashing to `hash`
    /// (FNV-1a 64; [`FNV_OFFSET`] for none), named `path` in errors.
    pub fn with_sink(path: &Path, sink: W, len: u64, hash: u64) -> AppendFile<W> {
        AppendFile {
            path: path.into(),
            file: sink,
            len,
            hash,
        }
    }
    /// The error `e` of a failed append, after cutting the sink back to
    /// its last whole record (and saying so if that fails too).
    fn cut_back(&mut self, e: std::io::Error) -> Error {
        let e = match self.file.truncate_to(self.len) {
            Ok(()) => e,
            Err(cut) => std::io::Error::new(
                e.kind(),
                format!(
                    "{e}; cutting the partial record off (back to {} bytes) failed too: {cut}",
                    self.len
                ),
            ),
        };
        Error::io(&self.path, e)
    }

    /// Appends one record whole, or returns the error with the sink cut
    /// back to its last whole record.
    pub fn append(&mut self, record: &[u8]) -> Result<()> {
        if let Err(e) = self.file.write_all(record).and_then(|_| self.file.flush()) {
            return Err(self.cut_back(e));
        }
        self.len += record.len() as u64;
        self.hash = fnv1a64_more(self.hash, record);
        Ok(())
    }
    /// Appends one record written in pieces by `write` (streamed: no
    /// buffer holds it whole), or returns the error with the sink cut back
    /// to its last whole record, as [`AppendFile::append`].
    pub fn append_with(
        &mut self,
        write: impl FnOnce(&mut (dyn Write + Send)) -> std::io::Result<()>,
    ) -> Result<()> {
        let mut w = Hashing {
            sink: &mut self.file,
            len: 0,
            hash: self.hash,
        };
        let done = write(&mut w).and_then(|_| w.flush());
        let (len, hash) = (w.len, w.hash);
        if let Err(e) = done {
            return Err(self.cut_back(e));
        }
        self.len += len;
        self.hash = hash;
        Ok(())
    }
    /// Bytes written.
    pub fn len(&self) -> u64 {
        self.len
    }
    /// FNV-1a 64 of the bytes written ([`super::fnv1a64`] of
    /// the file's first [`AppendFile::len`] bytes).
    pub fn hash(&self) -> u64 {
        self.hash
    }
    /// Whether nothing was written.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
    /// Flushes to disk.
    pub fn sync(&self) -> Result<()> {
        self.file.sync().map_err(|e| Error::io(&self.path, e))
    }
    /// The sink (tests).
    pub fn sink(&self) -> &W {
        &self.file
    }
}

/// A writer to a sink that counts and hashes (FNV-1a 64) what it
/// writes.
struct Hashing<'a, W: Write> {
    sink: &'a mut W,
    len: u64,
    hash: u64,
}

impl<W: Write> Write for Hashing<'_, W> {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let n = self.sink.write(buf)?;
        self.len += n as u64;
        self.hash = fnv1a64_more(self.hash, &buf[..n]);
        Ok(n)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.sink.flush()
    }
}

/// The layout of the scene's dump: `run.dump_columns` (or the default,
/// [`crate::input::scene::RunSpec::dump_column_names`]) in the scene's
/// `[lammps] units`, with `ITEM: UNITS` when `run.dump_units_header` and
/// `ITEM: TIME` unless `run.dump_time = false`.
pub fn dump_layout(scene: &Scene) -> Result<DumpLayout> {
    let r = &scene.run;
    let names = r.dump_column_names();
    DumpLayout::new(
        &names,
        &r.damage_column,
        scene.lammps.units,
        r.dump_units_header,
    )
    .map_err(|(k, why)| {
        let field = k.map_or("run.dump_columns".to_string(), |k| {
            format!("run.dump_columns[{k}]")
        });
        Error::invalid(field, format!("{names:?}"), why)
    })
    .map(|mut layout| {
        layout.time_item = r.dump_time;
        layout
    })
}

/// Appends one frame of the dump ([`crate::formats::dump::write_frame`],
/// streamed) to `file`: the state's atoms in `layout`, with each node's
/// intact bonds when the layout has `c_nbond` (the bpm rule; validation
/// against LAMMPS bpm/spring, as LAMMPS compute nbond/atom). The first
/// frame of the file carries `ITEM: UNITS` when the layout asks.
pub fn append_dump_frame(
    file: &mut AppendFile,
    layout: &DumpLayout,
    sim: &Simulation,
    damage: &[f64],
) -> Result<()> {
    let st = sim.state();
    let nbond = layout.has(dump::Column::Nbond).then(|| intact_bonds(sim));
    let atoms = DumpAtoms {
        step: st.step,
        time_ns: sim.time(),
        pos: &st.pos,
        vel: &st.vel,
        force: &st.force,
        material: &sim.model().nodes.material,
        body: &sim.model().nodes.body,
        damage,
        nbond: nbond.as_deref(),
    };
    let first = file.is_empty();
    file.append_with(|w| dump::write_frame(w, &atoms, layout, first))
}

/// Intact bonds of every node, over all families (LAMMPS compute
/// nbond/atom of the bpm export: each bond counted at both its nodes).
pub fn intact_bonds(sim: &Simulation) -> Vec<u32> {
    let (m, st) = (sim.model(), sim.bonds());
    (0..m.len())
        .map(|i| {
            m.bonds
                .iter()
                .enumerate()
                .map(|(fi, f)| f.row_range(i).filter(|&b| !st.is_broken(fi, b)).count() as u32)
                .sum()
        })
        .collect()
}

/// Writes a VTK frame of `sim` in `format` ([`crate::formats::vtk`]);
/// [`FrameFormat::None`] writes nothing.
pub fn write_frame_vtk(
    path: &Path,
    sim: &Simulation,
    damage: &[f64],
    format: FrameFormat,
) -> Result<()> {
    let fr = SimFrame {
        sim,
        damage,
        strain: sim.strain_term(),
    };
    match format {
        FrameFormat::Ascii => write_atomic(path, |w| vtk::write_ascii(w, &fr)),
        FrameFormat::Binary => write_atomic(path, |w| vtk::write_binary(w, &fr)),
        FrameFormat::Vtp => write_atomic(path, |w| vtk::write_xml(w, &fr, XmlKind::PolyData)),
        FrameFormat::Vtu => {
            write_atomic(path, |w| vtk::write_xml(w, &fr, XmlKind::UnstructuredGrid))
        }
        FrameFormat::None => Ok(()),
    }
}

/// Nodes whose bonds make one block of a frame's lines.
const LINE_NODES: usize = 4096;

/// A simulation's current state as the VTK writers read a frame.
struct SimFrame<'a> {
    sim: &'a Simulation,
    damage: &'a [f64],
    /// The strain term's index (its node energies give the strain-energy
    /// density), if there is one.
    strain: Option<usize>,
}

impl FrameSource for SimFrame<'_> {
    fn step(&self) -> u64 {
        self.sim.state().step
    }
    fn time_ns(&self) -> f64 {
        self.sim.time()
    }
    fn positions(&self) -> &[Vec3] {
        &self.sim.state().pos
    }
    fn displacement(&self, i: usize) -> Vec3 {
        self.sim.state().pos[i] - self.sim.model().nodes.position[i]
    }
    fn velocities(&self) -> &[Vec3] {
        &self.sim.state().vel
    }
    fn damage(&self) -> &[f64] {
        self.damage
    }
    /// Its strain energy over its volume; 0 without a strain term.
    fn strain_energy_density(&self, i: usize) -> f64 {
        let m = self.sim.model();
        self.strain
            .map(|_| self.sim.strain_node_energy()[i] / m.nodes.volume[i])
            .unwrap_or(0.0)
    }
    /// Each family's rows in blocks of [`LINE_NODES`] nodes, family by
    /// family.
    fn line_blocks(&self) -> usize {
        let n = self.sim.state().pos.len();
        self.sim.model().bonds.len() * n.div_ceil(LINE_NODES)
    }
    /// Row by row, each row's bonds to a higher node in row order.
    fn lines_in(&self, k: usize, out: &mut dyn FnMut(u32, u32)) {
        let n = self.sim.state().pos.len();
        let per = n.div_ceil(LINE_NODES);
        let (fi, st) = (k / per, self.sim.bonds());
        let f = &self.sim.model().bonds[fi];
        let start = (k % per) * LINE_NODES;
        for i in start..(start + LINE_NODES).min(n) {
            for b in f.row_range(i) {
                let j = f.partner(b);
                if (i as u32) < j && !st.is_broken(fi, b) {
                    out(i as u32, j);
                }
            }
        }
    }
    fn bodies(&self) -> &[u32] {
        &self.sim.model().nodes.body
    }
    fn materials(&self) -> &[u32] {
        &self.sim.model().nodes.material
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A disk with `room` bytes left: writes fill it, then fail with
    /// `ENOSPC` (a write that does not fit writes what fits first).
    struct FullDisk {
        data: Vec<u8>,
        room: usize,
    }

    impl Write for FullDisk {
        fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
            if self.data.len() >= self.room {
                return Err(std::io::Error::from_raw_os_error(28));
            }
            let n = buf.len().min(self.room - self.data.len());
            self.data.extend_from_slice(&buf[..n]);
            Ok(n)
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }

    impl RecordSink for FullDisk {
        fn truncate_to(&mut self, len: u64) -> std::io::Result<()> {
            self.data.truncate(len as usize);
            Ok(())
        }
        fn sync(&self) -> std::io::Result<()> {
            Ok(())
        }
    }

    /// After a full disk, the file ends with its last whole row (or frame),
    /// never mid-line, whatever the byte the disk filled at; the error names
    /// the file.
    #[test]
    fn a_full_disk_leaves_the_file_whole_up_to_its_last_record() {
        let rows: Vec<String> = (0..20)
            .map(|k| format!("{k},{},{}\n", k as f64 * 0.1, 1e-3 / (k + 1) as f64))
            .collect();
        let all: String = rows.concat();
        for room in 0..=all.len() + 1 {
            let disk = FullDisk {
                data: Vec::new(),
                room,
            };
            let mut f = AppendFile::with_sink(Path::new("out/energy.csv"), disk, 0, FNV_OFFSET);
            let mut written = 0;
            let mut failed = None;
            for r in &rows {
                match f.append(r.as_bytes()) {
                    Ok(()) => written += 1,
                    Err(e) => {
                        failed = Some(e.to_string());
                        break;
                    }
                }
            }
            let whole: String = rows[..written].concat();
            assert_eq!(f.len(), whole.len() as u64, "room {room}");
            assert_eq!(
                f.hash(),
                crate::io::output::fnv1a64(whole.as_bytes()),
                "room {room}"
            );
            assert_eq!(f.sink().data, whole.as_bytes(), "room {room}");
            if room < all.len() {
                let e = failed.expect("the disk filled");
                assert!(e.contains("out/energy.csv"), "{e}");
                assert!(e.contains("No space left"), "{e}");
            } else {
                assert!(failed.is_none(), "room {room}");
            }
        }
    }
}
