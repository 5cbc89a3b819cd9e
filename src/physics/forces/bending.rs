//! Fiber bending: an angle term over every three consecutive nodes of a
//! fiber (LAMMPS `angle_style harmonic`, src/MOLECULE/angle_harmonic.cpp),
//! E = K (θ − θ0)² per node triple, θ the angle at the middle node between
//! its two segments and θ0 its reference value, so that a wavy fiber is
//! stress-free at rest. The bonds (PMB, central forces) give a straight
//! fiber no bending stiffness; this term gives it Euler–Bernoulli's EI.
//!
//! K = E I / (2ℓ), I = π d⁴/64 and ℓ the mean of the triple's two
//! reference segment lengths: a fiber bent to curvature κ turns by
//! θ − θ0 = κℓ at each node, so the term stores K κ² ℓ² per node, and
//! Euler–Bernoulli stores ½ E I κ² over the length ℓ a node stands for
//! (docs/physics.md "Fiber bending").
//!
//! A triple acts while both its bonds are intact: when either breaks, the
//! triple switches off, and its energy and the half kick of its force are
//! booked as a jump (the mirror image of [`ForceTerm::switched_forces`]'s
//! pairs switching on), so the energy ledger closes through a fiber's
//! fracture.

use super::{gather_nodes, EvalCtx, ForceTerm};
use crate::base::geometry::Vec3;
use crate::model::network::BodyKind;
use crate::model::{BondStates, Model};

/// No triple is centred on the node.
const NONE: u32 = u32::MAX;

/// The bending term's parameters (the scene's `[bending]`).
#[derive(Clone, Debug, PartialEq)]
pub struct BendingParams {
    /// Young's modulus of EI, GPa; `None`: each fiber's material modulus.
    pub modulus_gpa: Option<f64>,
}

/// One triple of consecutive fiber nodes.
#[derive(Clone, Copy, Debug)]
struct Triple {
    /// The nodes, the middle one second.
    nodes: [u32; 3],
    /// K, aJ per rad².
    k: f64,
    /// Reference turn φ0 = π − θ0 at the middle node, rad (0: straight).
    phi0: f64,
    /// The bonds (family, entry) of its two segments, if bonded.
    bonds: [Option<(usize, usize)>; 2],
}

/// The turn φ = π − θ of a triple, θ the angle between the segments u
/// and v from its middle node: φ = atan2(|u × v|, −u · v), accurate near
/// straight (acos is not, and θ − π loses the digits of a small turn),
/// with n = u × v.
#[inline]
fn turn(u: &Vec3, v: &Vec3) -> (f64, Vec3) {
    let n = u.cross(v);
    (n.norm().atan2(-u.dot(v)), n)
}

/// The energy K (θ − θ0)² = K (φ − φ0)² (aJ) and the forces −∂E/∂x on
/// the triple's three nodes (nN) at positions `x`. With u = x0 − x1,
/// v = x2 − x1, n = u × v and q = (θ − θ0)/sin θ = (φ0 − φ)/sin φ
/// (LAMMPS angle_harmonic.cpp's a = −2K q):
/// F0 = 2K q (n × u)/(|u|³|v|) = 2K q (v̂ − cos θ û)/|u|,
/// F2 = 2K q (v × n)/(|u||v|³), F1 = −F0 − F2. The cross products keep
/// the perpendicular parts accurate for nearly straight triples; at an
/// exactly straight one (n = 0) q is its limit −1 when φ0 = 0 and the
/// force is zero whatever q.
#[inline]
fn triple_forces(k: f64, phi0: f64, x: [Vec3; 3]) -> (f64, [Vec3; 3]) {
    let u = x[0] - x[1];
    let v = x[2] - x[1];
    let (phi, n) = turn(&u, &v);
    let dtheta = phi0 - phi;
    let (r1, r2) = (u.norm(), v.norm());
    let s = n.norm() / (r1 * r2);
    let q = if s > 0.0 {
        dtheta / s
    } else if phi0 == 0.0 {
        -1.0
    } else {
        0.0
    };
    let f0 = n.cross(&u) * (2.0 * k * q / (r1 * r1 * r1 * r2));
    let f2 = v.cross(&n) * (2.0 * k * q / (r1 * r2 * r2 * r2));
    (k * dtheta * dtheta, [f0, -f0 - f2, f2])
}

/// The bending term (the module docs of `src/physics/forces/bending.rs`).
#[derive(Clone, Debug)]
pub struct BendingForce {
    /// Per node, the index of the triple centred on it, or [`NONE`].
    mid: Vec<u32>,
    triples: Vec<Triple>,
    /// The forces the triples that switched off in the last evaluation
    /// no longer give, negated ([`ForceTerm::switched_forces`]).
    switched: Vec<(u32, Vec3)>,
}

impl BendingForce {
    /// The term on every fiber of `model` with at least three nodes: a
    /// triple per interior node, K = E I/(2ℓ) with I = π d⁴/64 of the
    /// fiber's diameter d (nm), E = `params.modulus_gpa` or the fiber's
    /// material modulus (GPa), ℓ the mean of the two reference segment
    /// lengths (nm); θ0 from the reference positions.
    pub fn new(params: &BendingParams, model: &Model) -> BendingForce {
        let x = &model.nodes.position;
        let mut mid = vec![NONE; model.len()];
        let mut triples = Vec::new();
        for body in model.bodies.iter().filter(|b| b.kind == BodyKind::Fiber) {
            let g = &model.groups[body.group as usize];
            let e = params
                .modulus_gpa
                .unwrap_or(model.materials[g.material as usize].youngs_modulus_gpa);
            // Second moment of area of a round section, nm⁴.
            let inertia = std::f64::consts::PI * g.diameter_nm.powi(4) / 64.0;
            for b in body.start + 1..(body.start + body.len).saturating_sub(1) {
                let (a, c) = (b - 1, b + 1);
                let (u, v) = (x[a] - x[b], x[c] - x[b]);
                let ell = 0.5 * (u.norm() + v.norm());
                mid[b] = triples.len() as u32;
                triples.push(Triple {
                    nodes: [a as u32, b as u32, c as u32],
                    k: e * inertia / (2.0 * ell),
                    phi0: turn(&u, &v).0,
                    bonds: [model.bond_entry(a, b), model.bond_entry(b, c)],
                });
            }
        }
        BendingForce {
            mid,
            triples,
            switched: Vec::new(),
        }
    }

    /// The triples' count.
    pub fn len(&self) -> usize {
        self.triples.len()
    }

    /// Whether there are no triples.
    pub fn is_empty(&self) -> bool {
        self.triples.is_empty()
    }

    /// K of the triple centred on node `i` (aJ/rad²), if there is one.
    pub fn stiffness_at(&self, i: usize) -> Option<f64> {
        let t = *self.mid.get(i)?;
        (t != NONE).then(|| self.triples[t as usize].k)
    }

    /// Energy and forces of triple `t` at `pos`.
    fn eval(&self, t: &Triple, pos: &[Vec3]) -> (f64, [Vec3; 3]) {
        let [a, b, c] = t.nodes.map(|n| pos[n as usize]);
        triple_forces(t.k, t.phi0, [a, b, c])
    }

    /// Node i's force density (nN/nm³) and energy (aJ: the triple centred
    /// on it) from the active triples centred on i − 1, i and i + 1, in
    /// that order.
    fn node(&self, model: &Model, states: &BondStates, pos: &[Vec3], i: usize) -> (Vec3, f64) {
        let mut f = Vec3::zeros();
        let mut energy = 0.0;
        for j in i.saturating_sub(1)..(i + 2).min(self.mid.len()) {
            let Some(t) = self.triple(j) else { continue };
            if !active(t, states) {
                continue;
            }
            let (e, fs) = self.eval(t, pos);
            let slot = t.nodes.iter().position(|&n| n as usize == i);
            if let Some(s) = slot {
                f += fs[s];
            }
            if j == i {
                energy = e;
            }
        }
        (f / model.nodes.volume[i], energy)
    }

    /// The triple centred on node j.
    #[inline]
    fn triple(&self, j: usize) -> Option<&Triple> {
        let t = self.mid[j];
        (t != NONE).then(|| &self.triples[t as usize])
    }

    /// The triples that switched off in this evaluation (one of their bonds
    /// in the break log, neither broken before it): their energy at `pos`,
    /// summed, with their forces negated into `self.switched`.
    fn switched_off(&mut self, states: &BondStates, pos: &[Vec3]) -> f64 {
        self.switched.clear();
        let mut now: Vec<(u32, u32)> = states
            .all_breaks()
            .map(|e| (e.i.min(e.j), e.i.max(e.j)))
            .collect();
        now.sort_unstable();
        now.dedup();
        let mut centres: Vec<usize> = now
            .iter()
            .filter(|(a, b)| b - a == 1)
            .flat_map(|&(a, b)| [a as usize, b as usize])
            .filter(|&j| j < self.mid.len() && self.mid[j] != NONE)
            .collect();
        centres.dedup();
        let mut lost = 0.0;
        for j in centres {
            let t = self.triples[self.mid[j] as usize];
            let [a, b, c] = t.nodes;
            let in_log = |p: (u32, u32)| now.binary_search(&p).is_ok();
            let broke_now = in_log((a, b)) || in_log((b, c));
            let before =
                t.bonds.iter().zip([(a, b), (b, c)]).any(|(bond, p)| {
                    bond.is_some_and(|(f, e)| states.is_broken(f, e)) && !in_log(p)
                });
            if !broke_now || before {
                continue;
            }
            let (e, fs) = self.eval(&t, pos);
            lost += e;
            for (n, f) in t.nodes.iter().zip(fs) {
                self.switched.push((*n, -f));
            }
        }
        lost
    }
}

/// Whether both of a triple's bonds are intact (a segment without a bond
/// counts as intact).
#[inline]
fn active(t: &Triple, states: &BondStates) -> bool {
    t.bonds
        .iter()
        .all(|b| b.is_none_or(|(f, e)| !states.is_broken(f, e)))
}

impl ForceTerm for BendingForce {
    fn name(&self) -> &'static str {
        "bending"
    }

    /// The triples' forces and energies; the jump is minus the energy of
    /// the triples that switched off in this evaluation.
    fn add_forces(
        &mut self,
        (model, states): (&Model, &mut BondStates),
        pos: &[Vec3],
        force: &mut [Vec3],
        node_energy: &mut [f64],
        ctx: &EvalCtx,
    ) -> f64 {
        let states = &*states;
        let this = &*self;
        gather_nodes(force, node_energy, ctx.want_energy, |i| {
            this.node(model, states, pos, i)
        });
        -self.switched_off(states, pos)
    }

    fn switched_forces(&self) -> &[(u32, Vec3)] {
        &self.switched
    }

    /// Half the block Gershgorin row bound of the triples' Hessian at
    /// rest, 2K ∇θ ∇θᵀ (θ = θ0 there): for node a of a triple,
    /// K |∇_a θ| Σ_b |∇_b θ| / V_a, with |∇θ| = 1/|u| and 1/|v| at the
    /// ends and at most 1/|u| + 1/|v| at the middle: the bonds' Silling &
    /// Askari sum Σ c V_j/L is half their row bound in the same way.
    fn add_node_stiffness(&self, model: &Model, k: &mut [f64]) {
        let x = &model.nodes.position;
        for t in &self.triples {
            let [a, b, c] = t.nodes.map(|n| n as usize);
            let (g0, g2) = (1.0 / (x[a] - x[b]).norm(), 1.0 / (x[c] - x[b]).norm());
            let sum = 2.0 * (g0 + g2);
            for (n, g) in [(a, g0), (b, g0 + g2), (c, g2)] {
                k[n] += t.k * g * sum / model.nodes.volume[n];
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_straight_triple_has_no_force_and_its_limit() {
        let x = [
            Vec3::new(-1.0, 0.0, 0.0),
            Vec3::zeros(),
            Vec3::new(1.0, 0.0, 0.0),
        ];
        let (e, f) = triple_forces(2.0, 0.0, x);
        assert_eq!(e, 0.0);
        assert!(f.iter().all(|v| v.norm() == 0.0), "{f:?}");
    }

    #[test]
    fn the_forces_sum_to_zero_and_carry_no_torque() {
        let x = [
            Vec3::new(-1.0, 0.2, 0.1),
            Vec3::new(0.0, 0.05, -0.02),
            Vec3::new(0.9, 0.3, 0.2),
        ];
        let (_, f) = triple_forces(1.3, 0.6, x);
        let sum = f[0] + f[1] + f[2];
        let torque = x[0].cross(&f[0]) + x[1].cross(&f[1]) + x[2].cross(&f[2]);
        assert!(
            sum.norm() < 1e-15 && torque.norm() < 1e-14,
            "{sum:?} {torque:?}"
        );
        assert!(f[0].norm() > 0.1, "{f:?}");
    }
}
