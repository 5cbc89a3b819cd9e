//! The scene's boundary conditions and initial velocity field as the
//! physics' own types ([`crate::physics::bc`]): which nodes each `[[boundary]]`
//! selects, and what it does to them. The physics layer never reads the
//! scene; this module is where the scene's words become its values.

use crate::base::error::{Error, Result};
use crate::base::geometry::Vec3;
use crate::input::scene::{self, BoundaryKind, BoundarySpec, InitialVelocitySpec, Scene};
use crate::model::Model;
use crate::physics::bc::{
    BodyForce, Boundaries, Constraint, Indenter, IndenterShape, IndenterSide, VelocityRamp,
};

/// Selects the nodes of each boundary condition of the scene (by reference
/// position and optional group filter). A condition that selects no node,
/// or a node claimed by two velocity constraints, is an error naming the
/// condition.
pub fn boundaries(scene: &Scene, model: &Model) -> Result<Boundaries> {
    let mut b = Boundaries {
        constrained: vec![0; model.len()],
        ..Default::default()
    };
    for (k, spec) in scene.boundary.iter().enumerate() {
        let field = format!("boundary[{k}]");
        let nodes = selected_nodes(spec, model, &field)?;
        match spec.kind {
            BoundaryKind::Fixed | BoundaryKind::Velocity => {
                claim(&mut b, spec, &nodes, &field)?;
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
            BoundaryKind::Indenter => b.indenters.push(indenter(spec, nodes, &field)?),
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

/// The nodes, ascending, whose reference position lies in the boundary's
/// region and, if it names groups, whose group is one of them; none is an
/// error. `field` is the boundary's path (`boundary[0]`).
fn selected_nodes(spec: &BoundarySpec, model: &Model, field: &str) -> Result<Vec<u32>> {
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
    let nodes: Vec<u32> = (0..model.len())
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
    Ok(nodes)
}

/// Marks `nodes` as held by the next velocity constraint of `b`; a node
/// another constraint holds already is an error naming both.
fn claim(b: &mut Boundaries, spec: &BoundarySpec, nodes: &[u32], field: &str) -> Result<()> {
    let idx = b.constraints.len() as u32 + 1;
    for &i in nodes {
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
    Ok(())
}

/// The indenter of an `indenter` boundary on `nodes`; one without its
/// `[boundary.indenter]` table is an error (the scene's check refuses it).
fn indenter(spec: &BoundarySpec, nodes: Vec<u32>, field: &str) -> Result<Indenter> {
    let Some(d) = spec.indenter.as_ref() else {
        return Err(Error::invalid(
            format!("{field}.indenter"),
            "none",
            "an indenter boundary needs its [boundary.indenter] table",
        ));
    };
    let axis = d.axis.map_or(0, |a| a.index());
    let mut centre = Vec3::from(d.centre_nm.unwrap_or_default());
    if let Some(p) = d.position_nm {
        centre[axis] = p;
    }
    Ok(Indenter {
        name: spec.name.clone(),
        shape: match d.shape {
            scene::IndenterShape::Sphere => IndenterShape::Sphere,
            scene::IndenterShape::Cylinder => IndenterShape::Cylinder,
            scene::IndenterShape::Plane => IndenterShape::Plane,
        },
        k: d.k_nn_per_nm5,
        radius: d.radius_nm.unwrap_or(0.0),
        centre,
        velocity: Vec3::from(d.velocity_nm_per_ns),
        axis,
        side: match d.side.unwrap_or(scene::IndenterSide::Out) {
            scene::IndenterSide::Out => IndenterSide::Out,
            scene::IndenterSide::In => IndenterSide::In,
            scene::IndenterSide::Lo => IndenterSide::Lo,
            scene::IndenterSide::Hi => IndenterSide::Hi,
        },
        nodes,
    })
}

/// The scene's `[initial_velocity]` ramp in the physics' terms.
pub fn velocity_ramp(spec: &InitialVelocitySpec) -> VelocityRamp {
    VelocityRamp {
        axis: spec.axis,
        from_nm: spec.from_nm,
        to_nm: spec.to_nm,
        velocity_from: Vec3::from(spec.velocity_from),
        velocity_to: Vec3::from(spec.velocity_to),
    }
}
