//! The stability checks: the model's stable step refused when a bond's
//! stiffness is not usable (`checked_stable_dt`, naming the input that
//! caused it), and the scan of a running simulation for non-finite or
//! runaway motion ([`Simulation::check_stability`]).

use super::Simulation;
use crate::base::error::{Error, Result};
use crate::base::geometry::Vec3;
use crate::model::Model;
use crate::physics::bc::Boundaries;

/// Steps between two scans for non-finite or runaway velocities.
pub const CHECK_EVERY: u64 = 10;

/// The inputs of node `node`'s body that its bonds' stiffness is made of,
/// as (field, value, ordinary value), and the body's kind and name: its
/// group's sizes, its material's modulus and density, the horizon factor.
fn stiffness_inputs(model: &Model, node: usize) -> (Vec<(String, f64, f64)>, &str, &str) {
    let g = model.nodes.group[node] as usize;
    let grp = &model.groups[g];
    let (t, k) = model
        .group_origins
        .get(g)
        .map_or(("groups", g), |o| (o.table, o.index));
    let mut cands: Vec<(String, f64, f64)> = Vec::new();
    let mut put = |field: &str, v: f64| cands.push((format!("{t}[{k}].{field}"), v, 1.0));
    let body = match t {
        "families" => {
            put("spacing_nm", grp.spacing_nm);
            put("diameter_nm", grp.diameter_nm);
            "family"
        }
        "cnts" => {
            put("ring_spacing_nm", grp.spacing_nm);
            put("diameter_nm", grp.diameter_nm);
            put("wall_thickness_nm", grp.thickness_nm);
            "CNT"
        }
        "blocks" => {
            put("spacing_nm", grp.spacing_nm);
            "block"
        }
        _ => {
            put("spacing_nm", grp.spacing_nm);
            "lammps_data"
        }
    };
    let m = model.nodes.material[node] as usize;
    if let Some(mat) = model.materials.get(m) {
        let f = |name: &str| format!("materials[{m}].{name}");
        cands.push((f("youngs_modulus_gpa"), mat.youngs_modulus_gpa, 1.0));
        cands.push((f("density_kg_per_m3"), mat.density_kg_per_m3, 1000.0));
    }
    cands.push(("bonds.horizon_factor".into(), model.horizon_factor, 3.0));
    (cands, body, grp.name.as_str())
}

/// The error for a node whose bonds have no usable stiffness (not finite,
/// or a stable time step of 0): it names the input of the node's body
/// farthest from an ordinary value (log scale, against 1 nm, 1 GPa,
/// 1000 kg/m³ and a horizon factor of 3), which is the one that overflowed,
/// and lists the others.
fn stiffness_error(model: &Model, node: usize, what: &str) -> Error {
    let (cands, body, name) = stiffness_inputs(model, node);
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
pub(super) fn checked_stable_dt(model: &Model) -> Result<(f64, Option<usize>)> {
    if let Some(i) = (0..model.len()).find(|&i| !model.bond_stiffness(i).is_finite()) {
        return Err(stiffness_error(model, i, "is not finite"));
    }
    let (stable, stable_node) = model.stable_dt();
    if let (Some(i), false) = (stable_node, stable > 0.0) {
        return Err(stiffness_error(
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
        .map(|m| (m.youngs_modulus_gpa / m.density_fg_per_nm3).sqrt())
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
