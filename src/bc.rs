//! Boundary conditions on regions of nodes: fixed, prescribed velocity,
//! body force; the initial velocity field; reaction forces.

use crate::error::{Error, Result};
use crate::geometry::Vec3;
use crate::model::Model;
use crate::scene::{BoundaryKind, InitialVelocitySpec, Scene};

/// A group of nodes whose velocity is prescribed (fixed: zero).
#[derive(Clone, Debug)]
pub struct Constraint {
    /// Name (CSV columns `<name>_fx` etc.).
    pub name: String,
    /// Prescribed velocity, nm/ns (zero for fixed).
    pub velocity: Vec3,
    /// Node indices, ascending.
    pub nodes: Vec<u32>,
}

/// A body force density on a group of nodes.
#[derive(Clone, Debug)]
pub struct BodyForce {
    /// Name.
    pub name: String,
    /// Force density, nN/nm³ = fg/(nm²·ns²).
    pub density: Vec3,
    /// Node indices, ascending.
    pub nodes: Vec<u32>,
}

/// All boundary conditions of a run.
#[derive(Clone, Debug, Default)]
pub struct Boundaries {
    /// Velocity constraints (fixed and prescribed).
    pub constraints: Vec<Constraint>,
    /// Body forces.
    pub body_forces: Vec<BodyForce>,
    /// Per node: 0 free, k + 1 constrained by `constraints[k]`.
    pub constrained: Vec<u32>,
}

impl Boundaries {
    /// Selects the nodes of each boundary condition of the scene (by
    /// reference position and optional group filter). A condition that
    /// selects no node, or a node claimed by two velocity constraints, is an
    /// error naming the condition.
    pub fn from_scene(scene: &Scene, model: &Model) -> Result<Boundaries> {
        let n = model.len();
        let mut b = Boundaries {
            constrained: vec![0; n],
            ..Default::default()
        };
        for (k, spec) in scene.boundary.iter().enumerate() {
            let field = format!("boundary[{k}]");
            let region = spec.region.build(&format!("{field}.region"))?;
            let groups: Vec<u32> = spec
                .groups
                .iter()
                .filter_map(|g| {
                    model
                        .groups
                        .iter()
                        .position(|x| &x.name == g)
                        .map(|p| p as u32)
                })
                .collect();
            let nodes: Vec<u32> = (0..n)
                .filter(|&i| region.contains(&model.nodes.position[i]))
                .filter(|&i| groups.is_empty() || groups.contains(&model.nodes.group[i]))
                .map(|i| i as u32)
                .collect();
            if nodes.is_empty() {
                return Err(Error::invalid(
                    format!("{field}.region"),
                    format!("{:?}", spec.region),
                    format!("boundary `{}` selects no node", spec.name),
                ));
            }
            match spec.kind {
                BoundaryKind::Fixed | BoundaryKind::Velocity => {
                    let idx = b.constraints.len() as u32 + 1;
                    for &i in &nodes {
                        let prev = b.constrained[i as usize];
                        if prev != 0 {
                            return Err(Error::invalid(
                                format!("{field}.region"),
                                format!("{:?}", spec.region),
                                format!(
                                    "boundary `{}` overlaps `{}` (node {})",
                                    spec.name,
                                    b.constraints[prev as usize - 1].name,
                                    i + 1
                                ),
                            ));
                        }
                        b.constrained[i as usize] = idx;
                    }
                    let v = spec
                        .velocity_nm_per_ns
                        .map(|v| Vec3::new(v[0], v[1], v[2]))
                        .unwrap_or_else(Vec3::zeros);
                    b.constraints.push(Constraint {
                        name: spec.name.clone(),
                        velocity: v,
                        nodes,
                    });
                }
                BoundaryKind::BodyForce => {
                    let f = spec.body_force.unwrap_or([0.0; 3]);
                    b.body_forces.push(BodyForce {
                        name: spec.name.clone(),
                        density: Vec3::new(f[0], f[1], f[2]),
                        nodes,
                    });
                }
            }
        }
        Ok(b)
    }

    /// Largest prescribed speed, nm/ns.
    pub fn max_speed(&self) -> f64 {
        self.constraints
            .iter()
            .map(|c| c.velocity.norm())
            .fold(0.0, f64::max)
    }

    /// Sets the prescribed velocities into `vel`.
    pub fn impose_velocities(&self, vel: &mut [Vec3]) {
        for c in &self.constraints {
            for &i in &c.nodes {
                vel[i as usize] = c.velocity;
            }
        }
    }
}

/// The initial velocity field: linear along an axis between two values,
/// constant beyond the two coordinates (none: zero everywhere).
pub fn initial_velocity(spec: Option<&InitialVelocitySpec>, x0: &[Vec3]) -> Vec<Vec3> {
    let Some(s) = spec else {
        return vec![Vec3::zeros(); x0.len()];
    };
    let (va, vb) = (Vec3::from(s.velocity_from), Vec3::from(s.velocity_to));
    x0.iter()
        .map(|p| {
            let t = ((p[s.axis] - s.from_nm) / (s.to_nm - s.from_nm)).clamp(0.0, 1.0);
            va + (vb - va) * t
        })
        .collect()
}
