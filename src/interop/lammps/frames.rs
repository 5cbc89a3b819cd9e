//! A LAMMPS run of a `--bonds bpm` export as render frames, so that
//! `perinet render` draws a cluster run as it draws its own: the deck's
//! directory after LAMMPS ran in it holds the data file ([`BPM_DATA`]:
//! initial positions, molecules, bonds, volumes), the bond coefficients
//! ([`BPM_COEFFS`]), `in.lammps` (the time step), `dump.lammpstrj` (the
//! positions per frame) and [`BOND_DUMP`] (the intact bonds per frame,
//! written when exported with `--dump-bonds`).
//!
//! Per frame and node: damage = 1 − intact / initial bonds (perinet's
//! definition), and the strain-energy density W_i = Σ_b ½ E_b / V_i over
//! the node's intact bonds, E_b = ½ k (r − r0)² / r0 (bond_bpm_spring.cpp,
//! `normalize yes`, `smooth no`; r0 the bond's length in the data file),
//! in zJ/nm³ = 1e-3 GPa.

use super::dump::{self, read_dump};
use super::export::bpm::{BOND_DUMP, BPM_COEFFS, BPM_DATA};
use crate::base::error::{echo, Error, Result};
use crate::input::scene::Scene;
use crate::io::viz::render::Frame;
use crate::io::viz::{style_for, FrameSelection, RenderRequest};
use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};

/// zJ/nm³ (LAMMPS units nano: pN·nm per nm³) in GPa (aJ/nm³).
const ZJ_PER_NM3_IN_GPA: f64 = 1e-3;

fn bad(path: &Path, line: usize, what: impl Into<String>) -> Error {
    Error::data_line(path.display(), line, what)
}

/// Fewest bytes an atom takes in [`BPM_DATA`]: its `Atoms` row (`1 1 1 0
/// 0 0` and a newline, 12) and its `Volumes` row (`1 1 1` and a newline,
/// 6). The header's atom count may not exceed the file's length over it.
pub const MIN_BYTES_PER_ATOM: usize = 18;

/// Most atoms a data file may declare: the solver's node bound (3 × the
/// nodes below 2³¹, as [`crate::input::scene::Scene::validate`] checks a scene).
pub const MAX_ATOMS: u64 = (i32::MAX / 3) as u64;

/// The atom count of a header line `N atoms` of a data file of
/// `file_bytes` bytes: at most [`MAX_ATOMS`] and at most `file_bytes /`
/// [`MIN_BYTES_PER_ATOM`], checked before anything is allocated for them.
fn atom_count(path: &Path, ln: usize, n: &str, file_bytes: usize) -> Result<usize> {
    let n: u64 = n.trim().parse().map_err(|_| {
        bad(
            path,
            ln,
            format!(
                "`{}` is not an atom count",
                crate::base::error::echo(n.trim())
            ),
        )
    })?;
    let fit = (file_bytes / MIN_BYTES_PER_ATOM) as u64;
    if n > fit || n > MAX_ATOMS {
        return Err(bad(
            path,
            ln,
            format!(
                "{n} atoms: the file's {file_bytes} bytes hold at most {fit} (an atom's Atoms and Volumes rows take at least {MIN_BYTES_PER_ATOM} bytes), and perinet reads at most {MAX_ATOMS}"
            ),
        ));
    }
    Ok(n as usize)
}

/// What the data file of a bpm export holds (0-based nodes).
#[derive(Clone, Debug, Default)]
pub struct BpmData {
    /// The data file's title line (it names the scene).
    pub title: String,
    /// Initial positions, nm.
    pub pos0: Vec<[f64; 3]>,
    /// Molecule id − 1 (the exporter writes body + 1).
    pub body: Vec<i64>,
    /// Volume per node, nm³.
    pub volume: Vec<f64>,
    /// Bonds (i < j, bond type from 1).
    pub bonds: Vec<(u32, u32, u32)>,
}

/// `n` numbers of a row, or an error naming the line.
fn numbers(path: &Path, ln: usize, l: &str, n: usize) -> Result<Vec<f64>> {
    let v: Vec<f64> = l
        .split_whitespace()
        .take(n)
        .map(|w| w.parse::<f64>().ok().filter(|x| x.is_finite()))
        .collect::<Option<_>>()
        .ok_or_else(|| bad(path, ln, format!("`{}`: expected {n} numbers", echo(l))))?;
    if v.len() < n {
        return Err(bad(
            path,
            ln,
            format!("`{}`: expected {n} numbers", echo(l)),
        ));
    }
    Ok(v)
}

/// An atom id of a row as a 0-based index below `n`.
fn index(path: &Path, ln: usize, id: f64, n: usize) -> Result<usize> {
    if id.fract() != 0.0 || id < 1.0 || id > n as f64 {
        return Err(bad(
            path,
            ln,
            format!(
                "atom id {} is not in 1..{n}",
                crate::base::error::fmt_num(id)
            ),
        ));
    }
    Ok(id as usize - 1)
}

impl BpmData {
    /// Reads [`BPM_DATA`] as the exporter writes it: the header counts,
    /// `Atoms # bond` (id mol type x y z), `Bonds` (id type i j) and
    /// `Volumes` (id rmass V); other sections are skipped.
    pub fn read(path: &Path) -> Result<BpmData> {
        let text = crate::base::bounded::read_text(
            path,
            "a data file",
            crate::base::bounded::MAX_LAMMPS_BYTES,
        )?;
        let mut d = BpmData {
            title: text.lines().next().unwrap_or("").trim().to_string(),
            ..BpmData::default()
        };
        let (mut atoms, mut seen_vol) = (None::<usize>, Vec::new());
        let mut section = String::new();
        for (k, raw) in text.lines().enumerate().skip(1) {
            let (ln, l) = (k + 1, raw.split('#').next().unwrap_or("").trim());
            if l.is_empty() {
                continue;
            }
            if l.starts_with(|c: char| c.is_ascii_alphabetic()) {
                section = l.to_string();
                continue;
            }
            if section.is_empty() {
                if let Some(n) = l.strip_suffix(" atoms") {
                    if atoms.is_some() {
                        return Err(bad(path, ln, "a second `N atoms` line"));
                    }
                    let n = atom_count(path, ln, n, text.len())?;
                    d.pos0 = vec![[f64::NAN; 3]; n];
                    d.body = vec![-1; n];
                    d.volume = vec![f64::NAN; n];
                    seen_vol = vec![false; n];
                    atoms = Some(n);
                }
                continue;
            }
            let n = atoms.ok_or_else(|| bad(path, ln, "a section before the `N atoms` line"))?;
            d.row(path, ln, l, &section, n, &mut seen_vol)?;
        }
        d.check(path, atoms)?;
        Ok(d)
    }

    /// One row of `section`.
    fn row(
        &mut self,
        path: &Path,
        ln: usize,
        l: &str,
        section: &str,
        n: usize,
        seen_vol: &mut [bool],
    ) -> Result<()> {
        match section {
            "Atoms" => {
                let v = numbers(path, ln, l, 6)?;
                let i = index(path, ln, v[0], n)?;
                if self.body[i] >= 0 {
                    return Err(bad(path, ln, format!("atom {} listed twice", i + 1)));
                }
                self.body[i] = v[1] as i64 - 1;
                self.pos0[i] = [v[3], v[4], v[5]];
            }
            "Bonds" => {
                let v = numbers(path, ln, l, 4)?;
                let (a, b) = (index(path, ln, v[2], n)?, index(path, ln, v[3], n)?);
                if a == b || v[1] < 1.0 || v[1].fract() != 0.0 {
                    return Err(bad(path, ln, format!("`{}` is not a bond", echo(l))));
                }
                self.bonds
                    .push((a.min(b) as u32, a.max(b) as u32, v[1] as u32));
            }
            "Volumes" => {
                let v = numbers(path, ln, l, 3)?;
                let i = index(path, ln, v[0], n)?;
                if v[2] <= 0.0 || seen_vol[i] {
                    return Err(bad(
                        path,
                        ln,
                        format!("volume of atom {}: `{}`", i + 1, echo(l)),
                    ));
                }
                (self.volume[i], seen_vol[i]) = (v[2], true);
            }
            _ => {}
        }
        Ok(())
    }

    /// Every atom has a row and a volume.
    fn check(&self, path: &Path, atoms: Option<usize>) -> Result<()> {
        let n = atoms.ok_or_else(|| bad(path, 1, "no `N atoms` line"))?;
        if let Some(i) = (0..n).find(|&i| self.body[i] < 0 || !self.volume[i].is_finite()) {
            return Err(bad(
                path,
                1,
                format!("atom {} has no Atoms or no Volumes row", i + 1),
            ));
        }
        Ok(())
    }
}

/// The k (pN) of each bond type (index type − 1) from [`BPM_COEFFS`]'s
/// `bond_coeff T k ecrit gamma` lines (a type T above the number of those
/// lines is refused).
pub fn read_bond_k(path: &Path) -> Result<Vec<f64>> {
    let text = crate::base::bounded::read_text(
        path,
        "bond coefficients",
        crate::base::bounded::MAX_LAMMPS_BYTES,
    )?;
    // Types are 1..T, each on a line: a type beyond the file's count of
    // `bond_coeff` lines is refused before the table is sized by it.
    let lines = text
        .lines()
        .filter(|l| l.split_whitespace().next() == Some("bond_coeff"))
        .count();
    let mut k = Vec::new();
    for (n, l) in text.lines().enumerate() {
        let w: Vec<&str> = l.split_whitespace().collect();
        if w.first() != Some(&"bond_coeff") {
            continue;
        }
        let t = w
            .get(1)
            .and_then(|t| t.parse::<usize>().ok())
            .filter(|&t| t >= 1);
        let kv = w
            .get(2)
            .and_then(|x| x.parse::<f64>().ok())
            .filter(|x| x.is_finite());
        let (Some(t), Some(kv)) = (t, kv) else {
            return Err(bad(
                path,
                n + 1,
                format!("`{}`: expected bond_coeff T k ecrit gamma", echo(l)),
            ));
        };
        if t > lines {
            return Err(bad(
                path,
                n + 1,
                format!(
                    "bond type {t} in a file of {lines} bond_coeff lines: types are 1..{lines}"
                ),
            ));
        }
        if k.len() < t {
            k.resize(t, f64::NAN);
        }
        k[t - 1] = kv;
    }
    Ok(k)
}

/// The deck's `timestep`, ns.
fn read_timestep(path: &Path) -> Result<f64> {
    let text = crate::base::bounded::read_text(
        path,
        "a LAMMPS deck",
        crate::base::bounded::MAX_LAMMPS_BYTES,
    )?;
    text.lines()
        .rev()
        .find_map(|l| l.strip_prefix("timestep "))
        .and_then(|v| v.trim().parse::<f64>().ok())
        .filter(|v| v.is_finite() && *v > 0.0)
        .ok_or_else(|| bad(path, 0, "no `timestep DT` line with a positive DT"))
}

/// The frames of a `dump local` of bond atom pairs (`index c_x[1]
/// c_x[2]`), keyed by step: each frame's pairs (i < j, 0-based, sorted,
/// once each however many ranks listed them).
pub fn read_bond_dump(path: &Path, n: usize) -> Result<BTreeMap<u64, Vec<(u32, u32)>>> {
    let text = crate::base::bounded::read_text(
        path,
        "a bond dump",
        crate::base::bounded::MAX_LAMMPS_BYTES,
    )?;
    let lines: Vec<&str> = text.lines().collect();
    let origin = path.display().to_string();
    let mut out = BTreeMap::new();
    for framed in dump::frames(&lines, &origin, dump::ENTRIES) {
        let framed = framed?;
        let mut pairs = Vec::with_capacity(framed.rows.len());
        for (r, l) in framed.rows.iter().enumerate() {
            let ln = framed.row_line(r);
            let v = numbers(path, ln, l, 3)?;
            let (a, b) = (index(path, ln, v[1], n)?, index(path, ln, v[2], n)?);
            pairs.push((a.min(b) as u32, a.max(b) as u32));
        }
        pairs.sort_unstable();
        pairs.dedup();
        out.insert(framed.step, pairs);
    }
    Ok(out)
}

/// Reads the LAMMPS run in `dir` as frames (positions, intact bonds,
/// damage, log10 strain-energy density), one per atom-dump frame in step
/// order. `scene` (the exported scene), when given, supplies each node's
/// body and material; it must have the data file's node count.
pub fn read_run(dir: &Path, scene: Option<&Scene>) -> Result<Vec<Frame>> {
    let data = BpmData::read(&dir.join(BPM_DATA))?;
    frames_of(dir, &data, scene)
}

/// [`read_run`] with the data file already read.
fn frames_of(dir: &Path, data: &BpmData, scene: Option<&Scene>) -> Result<Vec<Frame>> {
    let n = data.pos0.len();
    let k = read_bond_k(&dir.join(BPM_COEFFS))?;
    let dt = read_timestep(&dir.join("in.lammps"))?;
    let dump_path = dir.join("dump.lammpstrj");
    let dumps = read_dump(&dump_path)?;
    let bond_path = dir.join(BOND_DUMP);
    if !bond_path.exists() {
        return Err(Error::invalid(
            "RUN_DIR",
            dir.display(),
            format!("has no {BOND_DUMP}: export with `perinet export-lammps --bonds bpm --dump-bonds` to render a LAMMPS run"),
        ));
    }
    let intact = read_bond_dump(&bond_path, n)?;
    let (body, material) = labels(data, scene)?;
    let table = BondTable::new(data, &k, &dir.join(BPM_COEFFS))?;
    let mut frames = Vec::with_capacity(dumps.len());
    for (f_no, (step, df)) in dumps.iter().enumerate() {
        let pos = positions(&dump_path, df, n)?;
        let lines = intact.get(step).ok_or_else(|| {
            bad(
                &bond_path,
                0,
                format!("no frame at step {step}, which dump.lammpstrj has"),
            )
        })?;
        let (damage, log_sed) =
            table
                .node_fields(&pos, lines, &data.volume)
                .map_err(|(i, j)| {
                    bad(
                        &bond_path,
                        0,
                        format!("step {step}: bond {}–{} is not in {BPM_DATA}", i + 1, j + 1),
                    )
                })?;
        frames.push(Frame {
            path: dir.join(format!("frame_{f_no:04}.vtk")),
            step: *step,
            time_ns: *step as f64 * dt,
            damage,
            log_sed,
            pos,
            lines: lines.clone(),
            body: body.clone(),
            material: material.clone(),
        });
    }
    Ok(frames)
}

/// The bonds of the data file: each one's (k in pN, r0 in nm) by its atom
/// pair, and every node's initial bond count.
struct BondTable {
    of: HashMap<(u32, u32), (f64, f64)>,
    initial: Vec<u32>,
}

impl BondTable {
    fn new(data: &BpmData, k: &[f64], coeffs: &Path) -> Result<BondTable> {
        let mut t = BondTable {
            of: HashMap::with_capacity(data.bonds.len()),
            initial: vec![0; data.pos0.len()],
        };
        for &(i, j, ty) in &data.bonds {
            let kt = k
                .get(ty as usize - 1)
                .copied()
                .filter(|x| x.is_finite())
                .ok_or_else(|| bad(coeffs, 0, format!("no bond_coeff for bond type {ty}")))?;
            let r0 = dist(data.pos0[i as usize], data.pos0[j as usize]);
            t.of.insert((i, j), (kt, r0));
            t.initial[i as usize] += 1;
            t.initial[j as usize] += 1;
        }
        Ok(t)
    }

    /// Damage and log10 strain-energy density (GPa) per node with the
    /// `intact` bonds at positions `pos`; a pair the data file lacks is
    /// returned as the error.
    fn node_fields(
        &self,
        pos: &[[f64; 3]],
        intact: &[(u32, u32)],
        volume: &[f64],
    ) -> std::result::Result<(Vec<f64>, Vec<f64>), (u32, u32)> {
        let n = pos.len();
        let mut count = vec![0u32; n];
        let mut energy = vec![0.0f64; n];
        for &(i, j) in intact {
            let &(kb, r0) = self.of.get(&(i, j)).ok_or((i, j))?;
            // bond_bpm_spring.cpp (normalize yes): E = ½ k (r − r0)² / r0,
            // half of it to each end.
            let dr = dist(pos[i as usize], pos[j as usize]) - r0;
            let half = 0.25 * kb * dr * dr / r0;
            for a in [i as usize, j as usize] {
                count[a] += 1;
                energy[a] += half;
            }
        }
        let damage = (0..n)
            .map(|a| match self.initial[a] {
                0 => 0.0,
                m => 1.0 - f64::from(count[a]) / f64::from(m),
            })
            .collect();
        let log_sed = (0..n)
            .map(|a| {
                (energy[a] / volume[a] * ZJ_PER_NM3_IN_GPA)
                    .max(1e-30)
                    .log10()
            })
            .collect();
        Ok((damage, log_sed))
    }
}

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    let d = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
    (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt()
}

/// The x, y, z of a dump frame, one row per atom 1..n.
fn positions(path: &Path, df: &super::dump::DumpFrame, n: usize) -> Result<Vec<[f64; 3]>> {
    let col = |c: &str| {
        df.column(c)
            .ok_or_else(|| bad(path, 0, format!("step {}: no `{c}` column", df.step)))
    };
    let (id, x, y, z) = (col("id")?, col("x")?, col("y")?, col("z")?);
    if df.rows.len() != n
        || df
            .rows
            .iter()
            .enumerate()
            .any(|(a, r)| r[id] != (a + 1) as f64)
    {
        return Err(bad(
            path,
            0,
            format!(
                "step {}: {} rows, expected atoms 1..{n} once each",
                df.step,
                df.rows.len()
            ),
        ));
    }
    Ok(df.rows.iter().map(|r| [r[x], r[y], r[z]]).collect())
}

/// Body and material per node: the scene's (its network generated
/// afresh; no bonds are needed) when given, else the data file's
/// molecules and material 0.
fn labels(data: &BpmData, scene: Option<&Scene>) -> Result<(Vec<i64>, Vec<i64>)> {
    let n = data.pos0.len();
    let Some(sc) = scene else {
        return Ok((data.body.clone(), vec![0; n]));
    };
    let net = crate::model::network::generate(sc)?;
    if net.nodes.len() != n {
        return Err(Error::invalid(
            "--scene",
            &sc.name,
            format!(
                "has {} nodes, the LAMMPS run {n}: not the scene it was exported from",
                net.nodes.len()
            ),
        ));
    }
    let to_i64 = |v: &[u32]| v.iter().map(|&x| i64::from(x)).collect();
    Ok((to_i64(&net.nodes.body), to_i64(&net.nodes.material)))
}

/// `perinet render` of a LAMMPS run directory: its frames (selected as
/// for perinet's frames, by number in dump order) as PNGs in `req.out`.
/// The time-series plots need perinet's `energy.csv` and are not drawn.
pub fn render_run(dir: &Path, scene: Option<&Scene>, req: &RenderRequest) -> Result<Vec<PathBuf>> {
    let data = BpmData::read(&dir.join(BPM_DATA))?;
    let mut frames = frames_of(dir, &data, scene)?;
    let total = frames.len();
    frames = match &req.frames {
        FrameSelection::All => frames,
        FrameSelection::Last => frames.pop().into_iter().collect(),
        FrameSelection::Numbers(v) => {
            let mut out = Vec::new();
            for &k in v {
                let f = frames.get(k).cloned().ok_or_else(|| {
                    Error::invalid("--frames", k, format!("the LAMMPS run has {total} frames"))
                })?;
                out.push(f);
            }
            out
        }
    };
    let name = data_scene_name(&data.title);
    let title = match scene {
        Some(s) if !s.description.is_empty() => format!("{} (LAMMPS)", s.description),
        Some(s) => format!("{} (LAMMPS)", s.name),
        None => format!("{name} (LAMMPS)"),
    };
    let style = style_for(scene, req, title);
    std::fs::create_dir_all(&req.out).map_err(|e| Error::io(&req.out, e))?;
    crate::io::viz::render::render_frames(&frames, &style, &req.out)
}

/// The scene named by the exporter's data-file title ("... for scene NAME").
fn data_scene_name(title: &str) -> String {
    title
        .rsplit_once(" for scene ")
        .map(|(_, s)| s.trim().to_string())
        .unwrap_or_else(|| "LAMMPS run".to_string())
}

/// Whether `dir` holds a LAMMPS run of a bpm export rather than perinet
/// frames: it has [`BPM_DATA`] and `dump.lammpstrj` and no `frame_*.vtk`.
pub fn is_lammps_run(dir: &Path) -> bool {
    dir.join(BPM_DATA).is_file()
        && dir.join("dump.lammpstrj").is_file()
        && crate::io::viz::render::frame_files(dir).is_ok_and(|f| f.is_empty())
}
