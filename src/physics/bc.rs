//! Boundary conditions on regions of nodes: fixed, prescribed velocity,
//! body force, indenter; the initial velocity field; reaction forces.

use crate::base::geometry::Vec3;

/// The shape of an indenter.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum IndenterShape {
    /// A sphere of `radius` about `centre`.
    Sphere,
    /// An infinite cylinder of `radius` along `axis` through `centre`.
    Cylinder,
    /// The plane `axis` = `centre[axis]`.
    Plane,
}

/// Where an indenter pushes nodes (LAMMPS `fix indent ... side`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum IndenterSide {
    /// Sphere or cylinder: nodes inside are pushed out.
    Out,
    /// Sphere or cylinder: nodes outside are pushed in.
    In,
    /// Plane: the indenter fills the side below the plane.
    Lo,
    /// Plane: the indenter fills the side above the plane.
    Hi,
}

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

/// An indenter on a group of nodes (LAMMPS `fix indent`,
/// src/fix_indent.cpp).
#[derive(Clone, Debug)]
pub struct Indenter {
    /// Name.
    pub name: String,
    /// Sphere, cylinder or plane.
    pub shape: IndenterShape,
    /// K, nN/nm⁵.
    pub k: f64,
    /// Radius, nm (0 for a plane).
    pub radius: f64,
    /// Centre (sphere, cylinder) at time 0, nm; a plane's position is
    /// its `axis` coordinate.
    pub centre: Vec3,
    /// Velocity of the centre, nm/ns.
    pub velocity: Vec3,
    /// Axis of a cylinder or plane (0, 1, 2).
    pub axis: usize,
    /// Side it pushes to.
    pub side: IndenterSide,
    /// Node indices, ascending.
    pub nodes: Vec<u32>,
}

impl Indenter {
    /// The force density (nN/nm³) on a node at `x` at time `t` (ns), and
    /// the indenter's potential energy density K/3 |r − R|³ there (aJ/nm³),
    /// if the node is inside the indenter. The arithmetic is fix_indent.cpp
    /// `post_force`'s, in its order.
    #[inline]
    pub fn force_at(&self, x: Vec3, t: f64) -> Option<(Vec3, f64)> {
        let ctr = self.centre + self.velocity * t;
        let k3 = self.k / 3.0;
        let (f, dr) = match self.shape {
            IndenterShape::Plane => {
                let a = self.axis;
                // fix_indent.cpp: dr = planeside·(plane − x); f = −planeside·k·dr².
                let planeside = if self.side == IndenterSide::Lo {
                    -1.0
                } else {
                    1.0
                };
                let dr = planeside * (ctr[a] - x[a]);
                if dr >= 0.0 {
                    return None;
                }
                let mut f = Vec3::zeros();
                f[a] = -planeside * self.k * dr * dr;
                (f, dr)
            }
            IndenterShape::Sphere | IndenterShape::Cylinder => {
                let mut del = x - ctr;
                if self.shape == IndenterShape::Cylinder {
                    del[self.axis] = 0.0;
                }
                let r = (del.x * del.x + del.y * del.y + del.z * del.z).sqrt();
                // fix_indent.cpp: out: dr = r − R, fmag = k dr²; in: dr = R − r,
                // fmag = −k dr²; the force is del·fmag/r.
                let (dr, fmag) = if self.side == IndenterSide::In {
                    let dr = self.radius - r;
                    (dr, -self.k * dr * dr)
                } else {
                    let dr = r - self.radius;
                    (dr, self.k * dr * dr)
                };
                if dr >= 0.0 {
                    return None;
                }
                let f = Vec3::new(del.x * fmag / r, del.y * fmag / r, del.z * fmag / r);
                (f, dr)
            }
        };
        // fix_indent.cpp: indenter energy −= k3·dr³ (dr < 0).
        Some((f, -(k3 * dr * dr * dr)))
    }

    /// Adds the indenter's force densities at time `t` into `force` and
    /// keeps each of its nodes' share in `last` (zero where it does not
    /// touch), for the external power. Returns the indenter's potential
    /// energy, Σ V_i K/3 |r − R|³ (aJ).
    pub fn apply(
        &self,
        t: f64,
        pos: &[Vec3],
        vol: &[f64],
        force: &mut [Vec3],
        last: &mut Vec<Vec3>,
    ) -> f64 {
        last.clear();
        let mut energy = 0.0;
        for &i in &self.nodes {
            let i = i as usize;
            let (f, e) = self.force_at(pos[i], t).unwrap_or_default();
            force[i] += f;
            last.push(f);
            energy += vol[i] * e;
        }
        energy
    }
}

/// All boundary conditions of a run.
#[derive(Clone, Debug, Default)]
pub struct Boundaries {
    /// Velocity constraints (fixed and prescribed).
    pub constraints: Vec<Constraint>,
    /// Body forces.
    pub body_forces: Vec<BodyForce>,
    /// Indenters (applied after body forces, before the constraints zero
    /// their nodes' forces).
    pub indenters: Vec<Indenter>,
    /// Per node: 0 free, k + 1 constrained by `constraints[k]`.
    pub constrained: Vec<u32>,
}

impl Boundaries {
    /// Largest prescribed speed (constraints and indenters), nm/ns.
    pub fn max_speed(&self) -> f64 {
        self.constraints
            .iter()
            .map(|c| c.velocity.norm())
            .chain(self.indenters.iter().map(|d| d.velocity.norm()))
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

/// A velocity field linear along one axis between two coordinates and
/// constant beyond them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VelocityRamp {
    /// Axis: 0 = x, 1 = y, 2 = z.
    pub axis: usize,
    /// Coordinate where the velocity is `velocity_from`, nm.
    pub from_nm: f64,
    /// Coordinate where the velocity is `velocity_to`, nm.
    pub to_nm: f64,
    /// Velocity at `from_nm`, nm/ns.
    pub velocity_from: Vec3,
    /// Velocity at `to_nm`, nm/ns.
    pub velocity_to: Vec3,
}

/// The initial velocity field of the nodes at `x0`: the ramp's, or zero
/// everywhere without one.
pub fn initial_velocity(ramp: Option<&VelocityRamp>, x0: &[Vec3]) -> Vec<Vec3> {
    let Some(s) = ramp else {
        return vec![Vec3::zeros(); x0.len()];
    };
    let (va, vb) = (s.velocity_from, s.velocity_to);
    x0.iter()
        .map(|p| {
            let t = ((p[s.axis] - s.from_nm) / (s.to_nm - s.from_nm)).clamp(0.0, 1.0);
            va + (vb - va) * t
        })
        .collect()
}
