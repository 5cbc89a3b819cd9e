//! Short-range repulsive contact (Silling & Askari 2005; LAMMPS
//! pair_peri_pmb's built-in term), a [`PairPotential`] of [`PairTerm`].
//!
//! For a pair closer than d_ij the force density on i is
//! f_i = −15 c V_j (d_ij − r)/δ · ê_ij (ê_ij from i towards j): repulsive
//! only, along the line between the nodes. Pair energy
//! 7.5 c V_i V_j (d_ij − r)²/δ, half to each node. c and δ of a pair are the
//! means of the two nodes' micromoduli and horizons (a node's are its
//! body's, a bonded solid's c from the node's own material: exactly the
//! body's own within a body of one material).
//!
//! - LAMMPS form: d_ij = min(0.9 |x0_i − x0_j|, 1.35 lc) on every pair,
//!   bonded or not. LAMMPS evaluates a half list with V_j of the second
//!   atom for both; the two agree when the volumes are equal.
//! - Fiber form: d_ij = `range_nm`, only between nodes not joined by an
//!   intact bond. For a pair whose bond has broken, d_ij = min(range,
//!   h_ij), with h_ij the largest distance the pair has had since the break
//!   (it starts at the distance at the break). So the contact energy is
//!   zero at the break and d_ij only grows while the gap is zero: the
//!   potential never jumps, and the energy ledger stays flat through a
//!   break. h_ij is raised in every evaluation in which the pair is closer
//!   than the range. Under `run.break_rule = "bpm"` no history is kept: a
//!   broken pair feels the plain range from the next evaluation on, and
//!   the energy that switches on then is the term's jump.

use super::pair_term::{classes_of, Bonded, History, PairPotential, PairTerm, Switched};
use super::pair_view::surely_beyond;
use crate::base::choices::ContactForm;
use crate::base::neighbors::ListSpec;
use crate::model::Model;

/// The contact term's parameters, in the crate's units (the scene's
/// `[contact]` table converts into them in [`crate::sim::pair_params`]).
#[derive(Clone, Debug, PartialEq)]
pub struct ContactParams {
    /// Form of the force.
    pub form: ContactForm,
    /// Contact distance of the fiber form, nm.
    pub range_nm: f64,
    /// Lattice constant lc of the LAMMPS form, nm (`None`: each node's
    /// group spacing).
    pub lattice_constant_nm: Option<f64>,
    /// Verlet skin of the term's pair list, nm.
    pub skin_nm: f64,
}

/// The contact term.
pub type ContactForce = PairTerm<Contact>;

/// The contact potential of a model's nodes.
#[derive(Debug)]
pub struct Contact {
    form: ContactForm,
    range: f64,
    list: ListSpec,
    /// Per node, its class: an index into `classes`.
    class: Vec<u32>,
    /// The distinct coefficients of the nodes, in order of first
    /// appearance (4 bytes a node instead of 24).
    classes: Vec<NodeCoefs>,
}

/// A node's contact coefficients.
#[derive(Clone, Copy, Debug, PartialEq)]
struct NodeCoefs {
    /// Body micromodulus (the node's material's for a solid).
    c: f64,
    /// Body horizon, nm.
    delta: f64,
    /// Lattice constant, nm.
    lc: f64,
}

/// The constants of a node pair.
#[derive(Clone, Copy, Debug)]
pub struct ContactPair {
    /// Contact distance d_ij, nm.
    d: f64,
    /// Mean micromodulus c_ij.
    c: f64,
    /// Mean horizon δ_ij, nm.
    delta: f64,
}

impl ContactPair {
    /// Whether the pair feels nothing (c_ij or δ_ij zero).
    fn inert(&self) -> bool {
        self.c == 0.0 || self.delta == 0.0
    }
}

/// Node i's micromodulus: its body's, or for a bonded solid the one of
/// its own material (a data body may mix materials: LAMMPS's contact
/// takes the type pair's c); the same bits as the body's c when the body
/// has one material.
fn node_c(model: &Model, i: usize) -> f64 {
    let b = model.nodes.body[i] as usize;
    if model.bodies[b].kind != crate::model::network::BodyKind::Solid
        || model.body_micromodulus[b] == 0.0
    {
        return model.body_micromodulus[b];
    }
    crate::model::calibrate::micromodulus_3d(
        model.materials[model.nodes.material[i] as usize].youngs_modulus_gpa,
        model.body_horizon[b],
    )
}

impl PairTerm<Contact> {
    /// The term for a model: `params` are [`ContactParams`] or anything that
    /// converts into them (the scene's `&ContactSpec`).
    pub fn new(params: impl Into<ContactParams>, model: &Model) -> ContactForce {
        let params: ContactParams = params.into();
        let nodes = (0..model.len()).map(|i| NodeCoefs {
            c: node_c(model, i),
            delta: model.body_horizon[model.nodes.body[i] as usize],
            lc: params
                .lattice_constant_nm
                .unwrap_or(model.groups[model.nodes.group[i] as usize].spacing_nm),
        });
        let (class, classes) = classes_of(nodes, |k| {
            [k.c.to_bits(), k.delta.to_bits(), k.lc.to_bits()]
        });
        let cutoff = match params.form {
            ContactForm::Lammps => 1.35 * classes.iter().map(|k| k.lc).fold(0.0, f64::max),
            ContactForm::Fiber => params.range_nm,
        };
        PairTerm::of(Contact {
            form: params.form,
            range: params.range_nm,
            list: ListSpec {
                cutoff,
                skin: params.skin_nm,
            },
            class,
            classes,
        })
    }
}

impl PairPotential for Contact {
    type Pair = ContactPair;

    fn name(&self) -> &'static str {
        "contact"
    }

    fn bonded(&self) -> Bonded {
        match self.form {
            ContactForm::Lammps => Bonded::Interact,
            ContactForm::Fiber => Bonded::Exclude,
        }
    }

    fn list(&self) -> ListSpec {
        self.list
    }

    /// The fiber form's range, or 1.35 × the smallest lattice constant.
    fn length_scale(&self) -> f64 {
        match self.form {
            ContactForm::Fiber => self.range,
            ContactForm::Lammps => {
                1.35 * self
                    .classes
                    .iter()
                    .map(|k| k.lc)
                    .fold(f64::INFINITY, f64::min)
            }
        }
    }

    /// d_ij: LAMMPS pair_peri_pmb's min(0.9|x0_i − x0_j|, 1.35 lc), or the
    /// fiber form's range; (c_ij, δ_ij) the nodes' means (module doc).
    #[inline]
    fn pair(&self, model: &Model, i: usize, j: usize) -> ContactPair {
        let a = &self.classes[self.class[i] as usize];
        let b = &self.classes[self.class[j] as usize];
        let x0 = &model.nodes.position;
        let d = match self.form {
            ContactForm::Lammps => (0.9 * (x0[i] - x0[j]).norm()).min(1.35 * 0.5 * (a.lc + b.lc)),
            ContactForm::Fiber => self.range,
        };
        ContactPair {
            d,
            c: 0.5 * (a.c + b.c),
            delta: 0.5 * (a.delta + b.delta),
        }
    }

    fn cutoff(&self, p: &ContactPair) -> f64 {
        p.d
    }

    #[inline]
    fn acts(&self, p: &ContactPair, r2: f64) -> Option<f64> {
        if surely_beyond(r2, p.d) {
            return None;
        }
        let r = r2.sqrt();
        // A NaN distance acts (and makes the force NaN).
        if r >= p.d {
            None
        } else {
            Some(r)
        }
    }

    /// d_ij = min(d_ij, h), h raised to r first.
    #[inline]
    fn history(&self, p: &mut ContactPair, r: f64, h: &mut History) -> Option<f64> {
        if let Some(h) = h.raise(r) {
            p.d = p.d.min(h);
        }
        if r >= p.d {
            None
        } else {
            Some(r)
        }
    }

    /// The force 15 c_ij V_i V_j (d_ij − r)/δ_ij and half of the energy
    /// 7.5 c_ij V_i V_j (d_ij − r)²/δ_ij (Silling & Askari 2005, module
    /// doc).
    #[inline]
    fn force(&self, p: &ContactPair, r: f64, _: f64, vi: f64, vj: f64) -> Option<(f64, f64)> {
        if p.inert() {
            return None;
        }
        let (gap, vv) = (p.d - r, vi * vj);
        Some((
            15.0 * p.c * vv * gap / p.delta,
            0.5 * 7.5 * p.c * vv * gap * gap / p.delta,
        ))
    }

    fn scale(&self, p: &ContactPair) -> f64 {
        p.d
    }

    /// 7.5 c_ij V_i V_j (d_ij − r)²/δ_ij and the force 15 c_ij V_i V_j
    /// (d_ij − r)/δ_ij, with d_ij = min(d_ij, max(h, r)).
    fn switched(
        &self,
        p: &mut ContactPair,
        r: f64,
        h: Option<f64>,
        vi: f64,
        vj: f64,
    ) -> Option<Switched> {
        if let Some(h) = h {
            p.d = p.d.min(h.max(r));
        }
        if r >= p.d || p.inert() {
            return None;
        }
        let gap = p.d - r;
        let u = 7.5 * p.c * vi * vj * gap * gap / p.delta;
        Some((u, Some(15.0 * p.c * vi * vj * gap / p.delta)))
    }

    /// 15 c_ij V_j/δ_ij (the slope of the force density in the gap) when
    /// the pair can come within d_ij (r < d_ij + skin).
    fn stiffness(&self, p: &ContactPair, r: f64, skin: f64, _: f64, vj: f64) -> f64 {
        if r >= p.d + skin {
            return 0.0;
        }
        if p.delta > 0.0 {
            15.0 * p.c * vj / p.delta
        } else {
            0.0
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A fiber-form contact of range 1 nm (no nodes: pairs are made by
    /// hand).
    fn fiber() -> Contact {
        Contact {
            form: ContactForm::Fiber,
            range: 1.0,
            list: ListSpec {
                cutoff: 1.0,
                skin: 0.3,
            },
            class: Vec::new(),
            classes: Vec::new(),
        }
    }

    const PAIR: ContactPair = ContactPair {
        d: 1.0,
        c: 2.0,
        delta: 3.0,
    };

    /// The pair energy 7.5 c V_i V_j (d − r)²/δ and force, and the
    /// general path's force and node i's energy share.
    fn eval(r: f64) -> (f64, f64, f64, f64) {
        let pot = fiber();
        let (u, f) = pot
            .switched(&mut PAIR.clone(), r, None, 0.5, 0.5)
            .unwrap_or((0.0, None));
        let (fd, w) = pot.force(&PAIR, r, r, 0.5, 0.5).unwrap_or((0.0, 0.0));
        (u, f.unwrap_or(0.0), fd, w)
    }

    /// c = 2, δ = 3 nm, d = 1 nm, V = 0.5 nm³, r = 0.4 nm: gap 0.6 nm,
    /// E = 7.5·2·0.25·0.36/3 = 0.45 aJ, F = 15·2·0.25·0.6/3 = 1.5 nN,
    /// the same from both paths; node i: half of E.
    #[test]
    fn two_nodes_by_hand() {
        let (u, f, fd, w) = eval(0.4);
        assert!(
            (u - 0.45).abs() < 1e-15 && (f - 1.5).abs() < 1e-15,
            "{u} {f}"
        );
        assert!(
            (fd - 1.5).abs() < 1e-15 && (w - 0.225).abs() < 1e-15,
            "{fd} {w}"
        );
        assert_eq!(eval(1.0), (0.0, 0.0, 0.0, 0.0));
    }

    /// −dE/dr by central differences matches F to 1e-9 relative across
    /// the range, and the general path's force is F.
    #[test]
    fn force_is_minus_the_energy_derivative() {
        for k in 1..100 {
            let r = f64::from(k) / 100.0;
            let h = 1e-6;
            let fd = -(eval(r + h).0 - eval(r - h).0) / (2.0 * h);
            let (_, f, dens, _) = eval(r);
            assert!(
                (fd - f).abs() <= 1e-9 * f.abs().max(1.0),
                "{r}: {fd} vs {f}"
            );
            assert!((dens - f).abs() <= 1e-14 * f, "{r}");
        }
    }

    /// The history: a pair whose bond broke at 0.4 nm feels d = 0.4 nm
    /// (no energy) until it separates, and the switch-on energy is zero.
    #[test]
    fn history_caps_the_distance() {
        let pot = fiber();
        let mut p = PAIR;
        assert_eq!(pot.switched(&mut p, 0.4, Some(0.4), 0.5, 0.5), None);
        let mut p = PAIR;
        assert_eq!(
            pot.switched(&mut p, 0.4, Some(0.7), 0.5, 0.5)
                .map(|s| s.0 > 0.0),
            Some(true)
        );
        assert!((p.d - 0.7).abs() < 1e-15);
    }
}
