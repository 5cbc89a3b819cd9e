//! The stability checks: the model's stable step refused when a bond's
//! stiffness is not usable ([`checked_stable_dt`], naming the input that
//! caused it), and the scan of a running simulation for non-finite or
//! runaway motion ([`Simulation::check_stability`]).

use super::Simulation;
use crate::bc::Boundaries;
use crate::error::{Error, Result};
use crate::geometry::Vec3;
use crate::model::Model;
use crate::scene::Scene;

/// Steps between two scans for non-finite or runaway velocities.
pub const CHECK_EVERY: u64 = 10;

/// The error for a node whose bonds have no usable stiffness (not finite,
/// or a stable time step of 0): it names the input of the node's body
/// farthest from an ordinary value (log scale, against 1 nm, 1 GPa,
/// 1000 kg/m³ and a horizon factor of 3), which is the one that overflowed,
/// and lists the others.
fn stiffness_error(scene: &Scene, model: &Model, node: usize, what: &str) -> Error {
    let g = model.nodes.group[node] as usize;
    let (nf, nc, nb) = (scene.families.len(), scene.cnts.len(), scene.blocks.len());
    let m = model.nodes.material[node] as usize;
    let mut cands: Vec<(String, f64, f64)> = Vec::new();
    let (body, name) = if g < nf {
        let f = &scene.families[g];
        cands.push((format!("families[{g}].spacing_nm"), f.spacing_nm, 1.0));
        cands.push((format!("families[{g}].diameter_nm"), f.diameter_nm, 1.0));
        ("family", f.name.as_str())
    } else if g < nf + nc {
        let k = g - nf;
        let c = &scene.cnts[k];
        cands.push((format!("cnts[{k}].ring_spacing_nm"), c.ring_spacing_nm, 1.0));
        cands.push((format!("cnts[{k}].diameter_nm"), c.diameter_nm, 1.0));
        cands.push((
            format!("cnts[{k}].wall_thickness_nm"),
            c.wall_thickness_nm,
            1.0,
        ));
        ("CNT", c.name.as_str())
    } else if g < nf + nc + nb {
        let k = g - nf - nc;
        let b = &scene.blocks[k];
        cands.push((format!("blocks[{k}].spacing_nm"), b.spacing_nm, 1.0));
        ("block", b.name.as_str())
    } else {
        let k = g - nf - nc - nb;
        let d = &scene.lammps_data[k];
        cands.push((format!("lammps_data[{k}].spacing_nm"), d.spacing_nm, 1.0));
        ("lammps_data", d.name.as_str())
    };
    if let Some(mat) = scene.materials.get(m) {
        cands.push((
            format!("materials[{m}].youngs_modulus_gpa"),
            mat.youngs_modulus_gpa,
            1.0,
        ));
        cands.push((
            format!("materials[{m}].density_kg_per_m3"),
            mat.density_kg_per_m3,
            1000.0,
        ));
    }
    cands.push((
        "bonds.horizon_factor".into(),
        scene.bonds.horizon_factor,
        3.0,
    ));
    let far = |v: f64, r: f64| (v.abs() / r).log10().abs();
    let (field, value, _) = cands
        .iter()
        .max_by(|a, b| far(a.1, a.2).total_cmp(&far(b.1, b.2)))
        .cloned()
        .unwrap_or_default();
    let inputs: Vec<String> = cands
        .iter()
        .map(|(f, v, _)| format!("{f} = {v:?}"))
        .collect();
    Error::invalid(
        field,
        format!("{value:?}"),
        format!(
            "the bond stiffness of node {} ({body} `{name}`) {what}: an input of the body is out of the range floats can carry ({})",
            node + 1,
            inputs.join(", ")
        ),
    )
}

/// The model's stable time step and the node that sets it. A bond whose
/// stiffness overflows (or is 0 × ∞), or that gives a stable step of 0, is
/// refused naming the input that caused it, not run.dt_ns.
pub(super) fn checked_stable_dt(scene: &Scene, model: &Model) -> Result<(f64, Option<usize>)> {
    if let Some(i) = (0..model.len()).find(|&i| !model.bond_stiffness(i).is_finite()) {
        return Err(stiffness_error(scene, model, i, "is not finite"));
    }
    let (stable, stable_node) = model.stable_dt();
    if let (Some(i), false) = (stable_node, stable > 0.0) {
        return Err(stiffness_error(
            scene,
            model,
            i,
            "gives a stable time step of 0 ns",
        ));
    }
    Ok((stable, stable_node))
}

/// The speed above which a node counts as running away: 100 × (the
/// fastest material wave speed sqrt(E/ρ) + the fastest boundary speed +
/// the fastest initial speed), nm/ns.
pub(super) fn speed_limit(model: &Model, bcs: &Boundaries, vel: &[Vec3]) -> f64 {
    let wave = model
        .materials
        .iter()
        .map(|m| (m.youngs_modulus_gpa / m.density_fg_per_nm3()).sqrt())
        .fold(0.0, f64::max);
    let v0max = vel.iter().map(|v| v.norm()).fold(0.0, f64::max);
    100.0 * (wave + bcs.max_speed() + v0max)
}

impl Simulation {
    /// Scans velocities and positions for non-finite values and runaway
    /// speeds (above 100 × (wave speed + prescribed and initial speeds)).
    pub fn check_stability(&self) -> Result<()> {
        let mut worst = (0.0f64, 0usize);
        for (i, (v, x)) in self
            .run
            .state
            .vel
            .iter()
            .zip(&self.run.state.pos)
            .enumerate()
        {
            let s = v.norm();
            if !s.is_finite() || !x.iter().all(|c| c.is_finite()) {
                return Err(self.unstable(format!(
                    "non-finite velocity or position at node {} (reference position {:?})",
                    i + 1,
                    self.model.nodes.position[i].as_slice()
                )));
            }
            if s > worst.0 {
                worst = (s, i);
            }
        }
        if worst.0 > self.speed_limit {
            let i = worst.1;
            return Err(self.unstable(format!(
                "node {} (reference position {:?}) moves at {:.3e} nm/ns, above the blow-up limit {:.3e} nm/ns",
                i + 1,
                self.model.nodes.position[i].as_slice(),
                worst.0,
                self.speed_limit
            )));
        }
        Ok(())
    }

    /// An [`Error::Unstable`] at the current step, with `detail`.
    pub fn unstable(&self, detail: String) -> Error {
        Error::Unstable {
            step: self.run.state.step,
            time_ns: self.time(),
            detail,
            dt_ns: self.dt(),
            stable_dt_ns: self.steps.stable_dt,
        }
    }
}
