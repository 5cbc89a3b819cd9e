//! Measuring a run of one of the paper's scenes: the quantities that carry
//! its claims (broken-bond fraction, damage, intact clusters, energies at
//! the paper's times, peak grip and pull forces, interface debonding),
//! read from the run's own outputs (`summary.json`, `energy.csv`,
//! `frame_NNNN.vtk`). `examples/paper.rs` runs the scenes over seeds and
//! time steps and writes `validation/PAPER.md` from these;
//! `tests/paper_regression.rs` checks that today's code reproduces the
//! committed numbers.

use crate::base::error::{Error, Result};
use crate::formats::summary::SummaryJson;
use crate::input::scene::{BoundarySpec, Scene};
use crate::io::viz::render::{frame_files, Frame};
use crate::io::viz::series::{moving_average, EnergyTable};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Quantities at one of the paper's times, from the frame nearest it and
/// the `energy.csv` row nearest it.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct AtTime {
    /// The paper's time, ns.
    pub time_ns: f64,
    /// The frame's time, ns (within a step of `time_ns`).
    pub frame_time_ns: f64,
    /// Mean damage over nodes (broken fraction of each node's bonds).
    pub damage_mean: f64,
    /// Nodes in the largest cluster joined by intact bonds, over all nodes.
    pub largest_cluster_fraction: f64,
    /// Clusters joined by intact bonds of at least 10 nodes (fragments).
    pub fragments: usize,
    /// Strain energy, aJ (the `energy.csv` row nearest in time).
    pub strain_aj: f64,
    /// Van der Waals energy, aJ (0 without the term).
    pub vdw_aj: f64,
    /// Kinetic energy, aJ.
    pub kinetic_aj: f64,
    /// Bonds broken by then.
    pub broken_bonds: f64,
}

/// The peak of a velocity boundary's force along its velocity.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct PeakForce {
    /// Boundary name.
    pub boundary: String,
    /// Largest force along the boundary's velocity, nN (raw rows).
    pub peak_nn: f64,
    /// The same of the moving average over ±2.5 % of the rows, nN.
    pub peak_filtered_nn: f64,
    /// Grip displacement |v| t at the raw peak, nm.
    pub displacement_at_peak_nm: f64,
}

/// Everything measured of one run.
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct Measures {
    /// Nodes.
    pub nodes: usize,
    /// Bonds at the start.
    pub bonds: usize,
    /// Bonds broken at the end.
    pub broken_bonds: usize,
    /// `broken_bonds / bonds`.
    pub broken_fraction: f64,
    /// Steps.
    pub steps: u64,
    /// Smallest and largest time step, ns.
    pub dt_ns: (f64, f64),
    /// Wall time of the run, s.
    pub wall_s: f64,
    /// Energy-ledger residual over the peak kinetic energy.
    pub residual_ratio: f64,
    /// The run's own verdict on the ledger.
    pub energy_conserved: bool,
    /// At each of the paper's times.
    pub at: Vec<AtTime>,
    /// Peak force of each velocity boundary.
    pub peaks: Vec<PeakForce>,
    /// Bonds broken against time (ns), at most [`SERIES_POINTS`] points.
    pub broken_series: Vec<(f64, f64)>,
    /// The first velocity boundary's force along its velocity (nN)
    /// against its displacement (nm), at most [`SERIES_POINTS`] points.
    pub force_series: Vec<(f64, f64)>,
    /// Intact CNT–polymer (interface) bonds against time (ns), one point a
    /// frame; empty without CNTs.
    pub interface_series: Vec<(f64, f64)>,
    /// The same per tube: (body index in the frames, series), tubes in
    /// body order (empty without CNTs, and in runs measured before it was
    /// added).
    #[serde(default)]
    pub interface_by_tube: Vec<(i64, Vec<(f64, f64)>)>,
}

/// Longest series kept in [`Measures`].
pub const SERIES_POINTS: usize = 400;

/// Smallest cluster counted as a fragment, nodes.
pub const FRAGMENT_NODES: usize = 10;

/// Clusters of nodes joined by the frame's intact bonds (union–find):
/// (nodes of the largest, clusters of at least [`FRAGMENT_NODES`]).
pub fn clusters(f: &Frame) -> (usize, usize) {
    let n = f.pos.len();
    let mut parent: Vec<u32> = (0..n as u32).collect();
    fn root(p: &mut [u32], mut i: u32) -> u32 {
        while p[i as usize] != i {
            p[i as usize] = p[p[i as usize] as usize];
            i = p[i as usize];
        }
        i
    }
    for &(a, b) in &f.lines {
        let (ra, rb) = (root(&mut parent, a), root(&mut parent, b));
        if ra != rb {
            parent[ra.max(rb) as usize] = ra.min(rb);
        }
    }
    let mut size = vec![0usize; n];
    for i in 0..n as u32 {
        let r = root(&mut parent, i);
        size[r as usize] += 1;
    }
    let largest = size.iter().copied().max().unwrap_or(0);
    let fragments = size.iter().filter(|s| **s >= FRAGMENT_NODES).count();
    (largest, fragments)
}

/// Every `k`-th point so that at most `max` remain (the last kept).
fn thin(v: Vec<(f64, f64)>, max: usize) -> Vec<(f64, f64)> {
    if v.len() <= max {
        return v;
    }
    let k = v.len().div_ceil(max);
    let last = *v.last().expect("non-empty");
    let mut out: Vec<(f64, f64)> = v.into_iter().step_by(k).collect();
    if out.last() != Some(&last) {
        out.push(last);
    }
    out
}

/// The time step `key` (`dt_min` or `dt_max`) of a summary, else its
/// step-0 `dt`.
fn summary_dt(s: &SummaryJson, key: &str) -> Result<f64> {
    s.num(key).or_else(|_| s.num("dt"))
}

/// The `energy.csv` columns the measures read (zeros where a column is
/// missing, as `vdw` without the term).
struct EnergyColumns {
    time: Vec<f64>,
    strain: Vec<f64>,
    vdw: Vec<f64>,
    kinetic: Vec<f64>,
    broken: Vec<f64>,
}

impl EnergyColumns {
    fn of(e: &EnergyTable) -> EnergyColumns {
        let time = e.column("time").unwrap_or_default();
        let col = |name: &str| e.column(name).unwrap_or_else(|| vec![0.0; time.len()]);
        EnergyColumns {
            strain: col("strain"),
            vdw: col("vdw"),
            kinetic: col("kinetic"),
            broken: col("broken_bonds"),
            time,
        }
    }
    /// The row nearest in time to `t` (ns).
    fn nearest(&self, t: f64) -> usize {
        let time = &self.time;
        (0..time.len())
            .min_by(|&a, &b| (time[a] - t).abs().total_cmp(&(time[b] - t).abs()))
            .unwrap_or(0)
    }
}

/// Measures the run in `run_dir` of `scene` at the paper's `times` (ns).
pub fn measure(run_dir: &Path, scene: &Scene, times: &[f64]) -> Result<Measures> {
    let s = SummaryJson::read(&run_dir.join("summary.json"))?;
    let bonds = s.num("bonds")? as usize;
    let broken = s.num("broken_bonds")? as usize;
    let e = EnergyTable::read(&run_dir.join("energy.csv"))?;
    let cols = EnergyColumns::of(&e);
    let frames: Vec<Frame> = frame_files(run_dir)?
        .iter()
        .map(|p| Frame::read(p))
        .collect::<Result<_>>()?;
    let cnt_mat = scene.cnt_materials();
    let at = times
        .iter()
        .map(|&t| at_time(run_dir, &s, &cols, &frames, t))
        .collect::<Result<Vec<_>>>()?;
    let (peaks, force_series) = boundary_peaks(scene, &e, &cols.time);
    Ok(Measures {
        nodes: s.num("nodes")? as usize,
        bonds,
        broken_bonds: broken,
        broken_fraction: broken as f64 / bonds.max(1) as f64,
        steps: s.num("steps")? as u64,
        dt_ns: (summary_dt(&s, "dt_min")?, summary_dt(&s, "dt_max")?),
        wall_s: s.num("wall_seconds")?,
        residual_ratio: s.num("residual_ratio")?,
        energy_conserved: s
            .value
            .get("energy_conserved")
            .and_then(|x| x.as_bool())
            .unwrap_or(false),
        at,
        peaks,
        broken_series: thin(
            cols.time
                .iter()
                .copied()
                .zip(cols.broken.iter().copied())
                .collect(),
            SERIES_POINTS,
        ),
        force_series,
        interface_series: interface_series(&frames, &cnt_mat),
        interface_by_tube: interface_by_tube(&frames, &cnt_mat),
    })
}

/// The measures at the paper's time `t` (ns): of the frame nearest it,
/// which must be within a step of it, and of the `energy.csv` row nearest
/// it.
fn at_time(
    run_dir: &Path,
    s: &SummaryJson,
    cols: &EnergyColumns,
    frames: &[Frame],
    t: f64,
) -> Result<AtTime> {
    let f = frames
        .iter()
        .min_by(|a, b| (a.time_ns - t).abs().total_cmp(&(b.time_ns - t).abs()))
        .ok_or_else(|| {
            Error::invalid(
                run_dir.display().to_string(),
                "no frames",
                "a frame at each paper time is needed",
            )
        })?;
    let dt = summary_dt(s, "dt_max")?;
    if (f.time_ns - t).abs() > dt.max(1e-12) * 1.01 {
        return Err(Error::invalid(
            format!("{}: frames", run_dir.display()),
            f.time_ns,
            format!("no frame within a step of the paper's t = {t} ns"),
        ));
    }
    let (largest, fragments) = clusters(f);
    let r = cols.nearest(t);
    Ok(AtTime {
        time_ns: t,
        frame_time_ns: f.time_ns,
        damage_mean: f.damage.iter().sum::<f64>() / f.damage.len().max(1) as f64,
        largest_cluster_fraction: largest as f64 / f.pos.len().max(1) as f64,
        fragments,
        strain_aj: cols.strain[r],
        vdw_aj: cols.vdw[r],
        kinetic_aj: cols.kinetic[r],
        broken_bonds: cols.broken[r],
    })
}

/// The peak force of each velocity boundary with force columns, and the
/// first one's force against displacement (thinned to [`SERIES_POINTS`]).
fn boundary_peaks(
    scene: &Scene,
    e: &EnergyTable,
    time: &[f64],
) -> (Vec<PeakForce>, Vec<(f64, f64)>) {
    let mut peaks = Vec::new();
    let mut force_series = Vec::new();
    for b in &scene.boundary {
        let Some(along) = force_along(b, e, time) else {
            continue;
        };
        peaks.push(peak_of(&b.name, &along));
        if force_series.is_empty() {
            force_series = thin(along, SERIES_POINTS);
        }
    }
    (peaks, force_series)
}

/// A velocity boundary's force along its velocity (nN) against its
/// displacement |v| t (nm), row by row; `None` for a boundary without a
/// velocity, a zero one, or no force columns.
fn force_along(b: &BoundarySpec, e: &EnergyTable, time: &[f64]) -> Option<Vec<(f64, f64)>> {
    let v = b.velocity_nm_per_ns?;
    let speed = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    let fx = e.column(&format!("{}_fx", b.name))?;
    let fy = e.column(&format!("{}_fy", b.name))?;
    let fz = e.column(&format!("{}_fz", b.name))?;
    if speed <= 0.0 {
        return None;
    }
    Some(
        (0..time.len())
            .map(|i| {
                (
                    speed * time[i],
                    (v[0] * fx[i] + v[1] * fy[i] + v[2] * fz[i]) / speed,
                )
            })
            .collect(),
    )
}

/// The peak of a boundary's force series: raw, of its moving average over
/// ±2.5 % of the rows, and the displacement at the raw peak.
fn peak_of(boundary: &str, along: &[(f64, f64)]) -> PeakForce {
    let filt = moving_average(along, (along.len() / 40).max(1));
    let (k, peak) = along
        .iter()
        .enumerate()
        .fold((0, f64::NEG_INFINITY), |(bk, bv), (i, p)| {
            if p.1 > bv {
                (i, p.1)
            } else {
                (bk, bv)
            }
        });
    PeakForce {
        boundary: boundary.to_string(),
        peak_nn: peak,
        peak_filtered_nn: filt.iter().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max),
        displacement_at_peak_nm: along.get(k).map_or(0.0, |p| p.0),
    }
}

/// Intact interface bonds (between a CNT material and another) of each
/// frame, against its time; empty without CNT materials.
fn interface_series(frames: &[Frame], cnt_mat: &[i64]) -> Vec<(f64, f64)> {
    if cnt_mat.is_empty() {
        return Vec::new();
    }
    frames
        .iter()
        .map(|f| {
            let n = f
                .lines
                .iter()
                .filter(|(a, b)| {
                    let (ma, mb) = (f.material[*a as usize], f.material[*b as usize]);
                    ma != mb && (cnt_mat.contains(&ma) != cnt_mat.contains(&mb))
                })
                .count();
            (f.time_ns, n as f64)
        })
        .collect()
}

/// The same per tube: each intact interface bond counted on its CNT end's
/// body, a series per body in body order (a tube appears from the first
/// frame in which it has one).
fn interface_by_tube(frames: &[Frame], cnt_mat: &[i64]) -> Vec<(i64, Vec<(f64, f64)>)> {
    let mut by_tube: std::collections::BTreeMap<i64, Vec<(f64, f64)>> = Default::default();
    for f in frames.iter().filter(|_| !cnt_mat.is_empty()) {
        let mut count: std::collections::BTreeMap<i64, usize> = Default::default();
        for &(a, b) in &f.lines {
            let (a, b) = (a as usize, b as usize);
            let (ca, cb) = (
                cnt_mat.contains(&f.material[a]),
                cnt_mat.contains(&f.material[b]),
            );
            if ca != cb {
                *count.entry(f.body[if ca { a } else { b }]).or_default() += 1;
            }
        }
        for k in count.keys() {
            by_tube.entry(*k).or_default();
        }
        for (k, series) in by_tube.iter_mut() {
            series.push((f.time_ns, *count.get(k).unwrap_or(&0) as f64));
        }
    }
    by_tube.into_iter().collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clusters_by_hand() {
        // 0-1-2 joined, 3 alone, 4-5 joined: largest 3; no fragment of 10.
        let f = Frame {
            pos: vec![[0.0; 3]; 6],
            lines: vec![(0, 1), (1, 2), (4, 5)],
            ..Frame::default()
        };
        assert_eq!(clusters(&f), (3, 0));
        let g = Frame {
            pos: vec![[0.0; 3]; 25],
            lines: (0..9)
                .map(|i| (i, i + 1))
                .chain((10..24).map(|i| (i, i + 1)))
                .collect(),
            ..Frame::default()
        };
        assert_eq!(clusters(&g), (15, 2));
    }

    #[test]
    fn thinning_keeps_the_ends() {
        let v: Vec<(f64, f64)> = (0..1001).map(|i| (i as f64, 0.0)).collect();
        let t = thin(v, 400);
        assert!(t.len() <= 401);
        assert_eq!(t.first().unwrap().0, 0.0);
        assert_eq!(t.last().unwrap().0, 1000.0);
    }
}
