//! Short-range repulsive contact forces (Silling & Askari 2005; LAMMPS
//! pair_peri_pmb's built-in term), on a Verlet list.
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
//!   (it starts at the distance at the break, [`crate::model::BondFamily`]
//!   `separation`). So the contact energy is zero at the break (a bond that
//!   breaks at r < range does not fire its nodes apart with
//!   7.5 c V_i V_j (range − r)²/δ of energy from nothing), and d_ij only
//!   grows while the gap is zero: the potential never jumps, and the
//!   energy ledger stays flat through a break. h_ij is raised in every
//!   evaluation in which the pair is closer than the range, so it ends
//!   within one step's motion of the range once the pair has left it.
//!   Under `run.break_rule = "bpm"` (LAMMPS bpm/spring) no history is kept:
//!   a broken pair feels the plain range from the next evaluation on, and
//!   the energy that switches on then is the term's jump in the energy
//!   ledger ([`ForceTerm::add_forces`]).
//!
//! Nodes at (nearly) the same position: for r < 1e-9 d_ij the direction is
//! taken from the reference positions, or, if those coincide too, +x for
//! the higher node index ([`separation_direction`]); never a NaN.

use super::pair_view::{can_reach, surely_beyond, PairView};
use super::{add_over_pairs, gather_nodes, separation_direction, EvalCtx, ForceTerm};
use crate::choices::ContactForm;
use crate::geometry::Vec3;
use crate::model::Model;
use crate::neighbors::{ListSpec, VerletList};

/// The contact term's parameters, in the crate's units (the scene's
/// `[contact]` table converts into them: `From<&ContactSpec>` in
/// [`crate::sim`], where the terms are built).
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
#[derive(Debug)]
pub struct ContactForce {
    form: ContactForm,
    range: f64,
    list: ListSpec,
    /// Per node, its class: an index into `classes`.
    class: Vec<u32>,
    /// The distinct (body micromodulus, horizon (nm), lattice constant
    /// (nm)) of the nodes, in order of first appearance (4 bytes a node
    /// instead of 24).
    classes: Vec<NodeCoefs>,
    /// The listed pairs that can come within their contact distance
    /// before the next rebuild, with their bonds.
    view: PairView,
    /// The forces of the pairs switched on in the last evaluation
    /// ([`ForceTerm::switched_forces`]).
    switched: Vec<(u32, Vec3)>,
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

/// Each node's class (an index into the returned table) and the table of
/// the distinct coefficients, in order of first appearance (compared by
/// bits, so a class holds exactly the values it replaces).
fn node_classes(nodes: impl Iterator<Item = NodeCoefs>) -> (Vec<u32>, Vec<NodeCoefs>) {
    let mut index = std::collections::HashMap::new();
    let mut classes = Vec::new();
    let class = nodes
        .map(|k| {
            let key = [k.c.to_bits(), k.delta.to_bits(), k.lc.to_bits()];
            *index.entry(key).or_insert_with(|| {
                classes.push(k);
                (classes.len() - 1) as u32
            })
        })
        .collect();
    (class, classes)
}

impl ContactForce {
    /// The term for a model: `params` are [`ContactParams`] or anything that
    /// converts into them (the scene's `&ContactSpec`).
    pub fn new(params: impl Into<ContactParams>, model: &Model) -> ContactForce {
        let params: ContactParams = params.into();
        let n = model.len();
        let body = |i: usize| model.nodes.body[i] as usize;
        // A solid's c per node from its own material (a data body may mix
        // materials: LAMMPS's contact takes the type pair's c); the same
        // bits as the body's c when the body has one material.
        let c = |i: usize| {
            let b = body(i);
            if model.bodies[b].kind != crate::network::BodyKind::Solid
                || model.body_micromodulus[b] == 0.0
            {
                return model.body_micromodulus[b];
            }
            crate::model::calibrate::micromodulus_3d(
                model.materials[model.nodes.material[i] as usize].youngs_modulus_gpa,
                model.body_horizon[b],
            )
        };
        let (class, classes) = node_classes((0..n).map(|i| {
            NodeCoefs {
                c: c(i),
                delta: model.body_horizon[body(i)],
                lc: params
                    .lattice_constant_nm
                    .unwrap_or(model.groups[model.nodes.group[i] as usize].spacing_nm),
            }
        }));
        let cutoff = match params.form {
            ContactForm::Lammps => 1.35 * classes.iter().map(|k| k.lc).fold(0.0, f64::max),
            ContactForm::Fiber => params.range_nm,
        };
        ContactForce {
            form: params.form,
            range: params.range_nm,
            list: ListSpec {
                cutoff,
                skin: params.skin_nm,
            },
            class,
            classes,
            view: PairView::default(),
            switched: Vec::new(),
        }
    }
}

impl ContactForce {
    /// The contact distance d_ij of a pair (before the broken-pair
    /// history): LAMMPS pair_peri_pmb's min(0.9|x0_i − x0_j|, 1.35 lc), or
    /// the fiber form's range.
    #[inline]
    fn distance(&self, x0: &[Vec3], i: usize, j: usize) -> f64 {
        match self.form {
            ContactForm::Lammps => {
                let (a, b) = self.coefs(i, j);
                (0.9 * (x0[i] - x0[j]).norm()).min(1.35 * 0.5 * (a.lc + b.lc))
            }
            ContactForm::Fiber => self.range,
        }
    }

    /// The pair's (c_ij, δ_ij): the means of the two nodes' coefficients
    /// and horizons (module doc).
    #[inline]
    fn pair_coefs(&self, i: usize, j: usize) -> (f64, f64) {
        let (a, b) = self.coefs(i, j);
        (0.5 * (a.c + b.c), 0.5 * (a.delta + b.delta))
    }

    /// The coefficients of nodes i and j.
    #[inline]
    fn coefs(&self, i: usize, j: usize) -> (&NodeCoefs, &NodeCoefs) {
        (
            &self.classes[self.class[i] as usize],
            &self.classes[self.class[j] as usize],
        )
    }
}

impl ForceTerm for ContactForce {
    fn pair_list(&self) -> Option<ListSpec> {
        Some(self.list)
    }

    /// 15 c_ij V_j/δ_ij (the slope of the force density in the gap) for
    /// every listed pair that can come within its contact distance before
    /// the next rebuild (r < d_ij + skin).
    fn add_pair_stiffness(&self, model: &Model, pos: &[Vec3], pairs: &VerletList, k: &mut [f64]) {
        let skin = pairs.skin;
        let x0 = &model.nodes.position;
        let vol = &model.nodes.volume;
        let this = self;
        // Every d_ij is at most the term's cutoff: a pair surely beyond
        // cutoff + skin is skipped without its root, with the 0 the test
        // below gives it.
        let far = this.list.cutoff + skin;
        add_over_pairs(pairs, pos, k, |i, j| {
            let r2 = (pos[j] - pos[i]).norm_squared();
            if surely_beyond(r2, far) {
                return 0.0;
            }
            let d_ij = this.distance(x0, i, j);
            if r2.sqrt() >= d_ij + skin {
                return 0.0;
            }
            let (cij, dlt) = this.pair_coefs(i, j);
            if dlt > 0.0 {
                15.0 * cij * vol[j] / dlt
            } else {
                0.0
            }
        });
    }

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

    fn name(&self) -> &'static str {
        "contact"
    }

    fn switched_forces(&self) -> &[(u32, Vec3)] {
        &self.switched
    }

    fn add_forces(
        &mut self,
        model: &Model,
        pos: &[Vec3],
        force: &mut [Vec3],
        node_energy: &mut [f64],
        ctx: &EvalCtx,
    ) -> f64 {
        let pairs = ctx.pairs.expect("the contact term's pair list");
        let x0 = &model.nodes.position;
        let vol = &model.nodes.volume;
        let mut view = std::mem::take(&mut self.view);
        let this = &*self;
        view.refresh(pairs, model, pos, |i, j, r2, skin| {
            can_reach(r2, this.distance(x0, i, j), skin)
        });
        let (form, view_ref) = (this.form, &view);
        gather_nodes(force, node_energy, ctx.want_energy, |i| {
            let mut acc = Vec3::zeros();
            let mut w = 0.0;
            for e in view_ref.row(i) {
                let j = e.j as usize;
                let mut d_ij = this.distance(x0, i, j);
                let d = pos[j] - pos[i];
                let r2 = d.norm_squared();
                if surely_beyond(r2, d_ij) {
                    continue;
                }
                let r = r2.sqrt();
                if r >= d_ij {
                    continue;
                }
                if form == ContactForm::Fiber {
                    if let Some((f, b)) = view_ref.bond(model, i, e) {
                        let fam = &model.bonds[f];
                        if !fam.is_broken(b) {
                            continue;
                        }
                        // History-aware distance: min(range, largest
                        // distance since the break), raised to r first.
                        if let Some(h) = fam.raise_separation(b, r) {
                            d_ij = d_ij.min(h);
                        }
                        if r >= d_ij {
                            continue;
                        }
                    }
                }
                let (cij, dlt) = this.pair_coefs(i, j);
                if cij == 0.0 || dlt == 0.0 {
                    continue;
                }
                let gap = d_ij - r;
                let mag = 15.0 * cij * vol[j] * gap / dlt;
                acc -= separation_direction(i, j, &d, r, d_ij, x0) * mag;
                if ctx.want_energy {
                    w += 0.5 * 7.5 * cij * vol[j] * gap * gap / dlt;
                }
            }
            (acc, w * vol[i])
        });
        self.view = view;
        self.switched_on(model, pos)
    }
}

impl ContactForce {
    /// The energy (aJ) this term switched on in this evaluation: for each
    /// bond in the families' break logs (each pair once), the pair's
    /// contact energy now, 7.5 c_ij V_i V_j (d_ij − r)²/δ_ij (the sum of
    /// the two halves [`ForceTerm::add_forces`] books, module doc). With
    /// the separation history (perinet and LAMMPS rules) the bond term
    /// logged the break in this evaluation at this distance, so d_ij = r
    /// and it is zero. Under the bpm rule there is no history and this
    /// term runs before the bonds ([`crate::sim`]'s term order): the log
    /// holds the last evaluation's breaks, whose pairs feel the plain
    /// potential from this evaluation on, and their energy is what
    /// switched on. The LAMMPS form acts on bonded pairs too: nothing
    /// switches on.
    /// Their forces go to [`ForceTerm::switched_forces`].
    fn switched_on(&mut self, model: &Model, pos: &[Vec3]) -> f64 {
        self.switched.clear();
        if self.form == ContactForm::Lammps {
            return 0.0;
        }
        let (x0, vol) = (&model.nodes.position, &model.nodes.volume);
        let mut sum = 0.0;
        for fam in &model.bonds {
            for e in fam.take_breaks_copy() {
                let (i, j) = (e.i as usize, e.j as usize);
                if i > j {
                    continue;
                }
                // The term reads the pair's first bond entry (PairView::bond).
                let Some((f, b)) = model.bond_entry(i, j) else {
                    continue;
                };
                let bonds = &model.bonds[f];
                if !bonds.is_broken(b) {
                    continue;
                }
                let d = pos[j] - pos[i];
                let r = d.norm();
                let mut d_ij = self.distance(x0, i, j);
                if let Some(h) = bonds.separation(b) {
                    d_ij = d_ij.min(h.max(r));
                }
                let (cij, dlt) = self.pair_coefs(i, j);
                if r >= d_ij || cij == 0.0 || dlt == 0.0 {
                    continue;
                }
                let gap = d_ij - r;
                sum += 7.5 * cij * vol[i] * vol[j] * gap * gap / dlt;
                // The force on i, V_i f_i = −15 c V_i V_j (d_ij − r)/δ ê_ij
                // (module doc), and its opposite on j.
                let fi = separation_direction(i, j, &d, r, d_ij, x0)
                    * (-15.0 * cij * vol[i] * vol[j] * gap / dlt);
                self.switched.push((e.i, fi));
                self.switched.push((e.j, -fi));
            }
        }
        sum
    }
}
