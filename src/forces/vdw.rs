//! Van der Waals forces: Lennard-Jones 12-6 between nodes of different
//! bodies (fibers, CNTs), on a Verlet list. Unlike bonds they are never
//! broken: they act whenever two nodes are within the cutoff.
//!
//! Pair energy U(r) = 4ε[(σ/r)¹² − (σ/r)⁶] (aJ), optionally shifted by
//! −U(r_c); force F(r) = −dU/dr = (24ε/r)[2(σ/r)¹² − (σ/r)⁶] along the line
//! (positive: repulsive). Below r_cap = cap_factor·σ the force is held at
//! F(r_cap) and the energy continues linearly (C¹), so overlapping nodes
//! get a bounded push. The default cap_factor is 2^(1/6): the force is zero
//! below the minimum, so van der Waals only attracts and the contact term
//! alone handles the repulsive range (generated fibers cross within
//! hundredths of a nm, where an uncapped or 0.9σ-capped core exceeds a
//! fiber's breaking force by an order of magnitude). Pairs joined by an
//! intact bond (crossovers, interfaces) interact through the bond only.
//! A pair whose bond has broken feels U(max(r, h)) while h < r_cap, with h
//! the largest distance since the break (starting at the break distance),
//! and the plain capped potential once h ≥ r_cap: no force appears below
//! the break distance, and the potential is continuous in time. What
//! switches on is the energy U(r_break), recorded in the energy ledger as
//! the term's jump (with the default cap, r_break < r_cap gives −ε and no
//! force). Force density on i:
//! f_i = −F(r) ê_ij / V_i (LAMMPS lj/cut under peri adds F as a force
//! density, so an export uses ε/V for equal node volumes).
//!
//! Defaults (derivation): a node stands for a segment of volume V; for two
//! bodies of Hamaker constant A, the r⁻⁶ coefficient between two nodes is
//! C = A V_i V_j / π² (Hamaker: A = π² C ρ² with ρ = 1/V nodes per volume).
//! With C = 4εσ⁶, ε = A V_i V_j / (4π²σ⁶). σ puts the minimum
//! 2^(1/6)σ at the distance of touching surfaces, (a_i + a_j)/2 with a the
//! fiber diameter, the CNT wall thickness, or a solid's spacing. Hamaker
//! constants: polymers about 0.065 aJ (6.5e-20 J); graphitic CNTs about
//! 0.47 aJ, so CNT–polymer ≈ sqrt(0.47 · 0.065) ≈ 0.175 aJ (combining rule).
//! For 1 nm fibers at 2 nm spacing (V = 1.571 nm³): σ = 0.891 nm,
//! ε = 0.0081 aJ ≈ 2 kT at 300 K, cutoff 2.5σ = 2.23 nm.

use super::{gather_nodes, separation_direction, EvalCtx, ForceTerm};
use crate::geometry::Vec3;
use crate::model::Model;
use crate::neighbors::{ListSpec, VerletList};
use crate::network::BodyKind;
use crate::scene::{SameBody, VdwSpec};

pub use crate::units::TWO_POW_SIXTH;

/// Hamaker constant of graphitic CNTs, aJ (about 4.7e-19 J).
pub const HAMAKER_CNT_AJ: f64 = 0.47;

/// Lennard-Jones parameters of a material pair.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LjPair {
    /// Fixed ε (aJ), or None to derive it from the Hamaker constant.
    pub epsilon: Option<f64>,
    /// Hamaker constant, aJ.
    pub hamaker: f64,
    /// σ, nm (None: from the node sizes).
    pub sigma: Option<f64>,
    /// Cutoff, nm (None: cutoff_factor·σ).
    pub cutoff: Option<f64>,
}

/// Energy and force (−dU/dr, positive repulsive) of the capped, optionally
/// shifted LJ 12-6 at distance r.
#[inline]
pub fn lj(eps: f64, sigma: f64, rc: f64, r_cap: f64, shift: bool, r: f64) -> (f64, f64) {
    let raw = |r: f64| {
        let sr6 = (sigma / r).powi(6);
        let sr12 = sr6 * sr6;
        (
            4.0 * eps * (sr12 - sr6),
            24.0 * eps / r * (2.0 * sr12 - sr6),
        )
    };
    let u_shift = if shift { raw(rc).0 } else { 0.0 };
    if r >= rc {
        return (0.0, 0.0);
    }
    if r < r_cap {
        let (uc, fc) = raw(r_cap);
        return (uc + fc * (r_cap - r) - u_shift, fc);
    }
    let (u, f) = raw(r);
    (u - u_shift, f)
}

/// The van der Waals term.
#[derive(Debug)]
pub struct VdwForce {
    list: ListSpec,
    shift: bool,
    cap_factor: f64,
    cutoff_factor: f64,
    same_body: SameBody,
    nmat: usize,
    pairs: Vec<LjPair>,
    size: Vec<f64>,
    /// Per node: its class (material, size, volume), and (ε, σ, r_c) of
    /// every class pair, when there are few classes (fiber networks have
    /// one per family); otherwise the parameters are computed per pair.
    class: Vec<u32>,
    class_table: Option<ClassTable>,
    /// The smallest σ of any class pair, nm.
    sigma_min: f64,
}

/// U''(r) of the plain LJ 12-6, nN/nm: 4ε(156 σ¹²/r¹⁴ − 42 σ⁶/r⁸)
/// (second derivative of 4ε[(σ/r)¹² − (σ/r)⁶]).
pub fn lj_curvature(eps: f64, sigma: f64, r: f64) -> f64 {
    let sr6 = (sigma / r).powi(6);
    4.0 * eps * (156.0 * sr6 * sr6 - 42.0 * sr6) / (r * r)
}

/// (number of classes, (ε, σ, r_c) per class pair in row-major order).
type ClassTable = (usize, Vec<(f64, f64, f64)>);

/// Largest number of node classes for which the pair table is built.
const MAX_CLASSES: usize = 64;

impl VdwForce {
    /// The term for a model: per material pair parameters from the scene,
    /// defaults for the rest (Hamaker: the scene's, CNT–CNT 0.47 aJ,
    /// CNT–other the geometric mean).
    pub fn new(spec: &VdwSpec, model: &Model) -> VdwForce {
        let nmat = model.materials.len();
        let is_cnt: Vec<bool> = (0..nmat)
            .map(|m| {
                model
                    .bodies
                    .iter()
                    .any(|b| b.kind == BodyKind::Cnt && model.nodes.material[b.start] as usize == m)
            })
            .collect();
        let mut pairs = vec![
            LjPair {
                epsilon: None,
                hamaker: spec.hamaker_aj,
                sigma: None,
                cutoff: None
            };
            nmat * nmat
        ];
        for a in 0..nmat {
            for b in 0..nmat {
                let h = |c: bool| if c { HAMAKER_CNT_AJ } else { spec.hamaker_aj };
                pairs[a * nmat + b].hamaker = (h(is_cnt[a]) * h(is_cnt[b])).sqrt();
            }
        }
        for p in &spec.pairs {
            let ia = model
                .materials
                .iter()
                .position(|m| m.name == p.materials[0]);
            let ib = model
                .materials
                .iter()
                .position(|m| m.name == p.materials[1]);
            if let (Some(a), Some(b)) = (ia, ib) {
                for (x, y) in [(a, b), (b, a)] {
                    let e = &mut pairs[x * nmat + y];
                    if let Some(h) = p.hamaker_aj {
                        e.hamaker = h;
                    }
                    e.epsilon = p.epsilon_aj.or(e.epsilon);
                    e.sigma = p.sigma_nm.or(e.sigma);
                    e.cutoff = p.cutoff_nm.or(e.cutoff);
                }
            }
        }
        let size: Vec<f64> = (0..model.len())
            .map(|i| {
                let g = &model.groups[model.nodes.group[i] as usize];
                match g.kind {
                    BodyKind::Fiber => g.diameter_nm,
                    BodyKind::Cnt => g.thickness_nm,
                    BodyKind::Solid => g.spacing_nm,
                }
            })
            .collect();
        let mut v = VdwForce {
            list: ListSpec {
                cutoff: 0.0,
                skin: spec.skin_nm,
            },
            shift: spec.shift,
            cap_factor: spec.cap_factor,
            cutoff_factor: spec.cutoff_factor,
            same_body: spec.same_body,
            nmat,
            pairs,
            size,
            class: Vec::new(),
            class_table: None,
            sigma_min: f64::INFINITY,
        };
        // Node classes by (material, size, volume), numbered in node order.
        let mut seen: std::collections::HashMap<(u32, u64, u64), u32> =
            std::collections::HashMap::new();
        let mut classes: Vec<(usize, f64, f64)> = Vec::new();
        v.class = (0..model.len())
            .map(|i| {
                let key = (
                    model.nodes.material[i],
                    v.size[i].to_bits(),
                    model.nodes.volume[i].to_bits(),
                );
                *seen.entry(key).or_insert_with(|| {
                    classes.push((
                        model.nodes.material[i] as usize,
                        v.size[i],
                        model.nodes.volume[i],
                    ));
                    (classes.len() - 1) as u32
                })
            })
            .collect();
        if classes.len() <= MAX_CLASSES {
            let nc = classes.len();
            let mut t = Vec::with_capacity(nc * nc);
            for a in &classes {
                for b in &classes {
                    t.push(v.params(a.0, b.0, a.1, b.1, a.2, b.2));
                }
            }
            v.class_table = Some((nc, t));
        }
        // The list cutoff: the largest pair cutoff over node sizes present.
        let mut cut: f64 = 0.0;
        let sizes: Vec<(usize, f64)> = {
            let mut s: Vec<(usize, f64)> = (0..model.len())
                .map(|i| (model.nodes.material[i] as usize, v.size[i]))
                .collect();
            s.sort_by(|a, b| a.0.cmp(&b.0).then(a.1.total_cmp(&b.1)));
            s.dedup();
            s
        };
        for &(ma, sa) in &sizes {
            for &(mb, sb) in &sizes {
                let (_, sigma, rc) = v.params(ma, mb, sa, sb, 1.0, 1.0);
                cut = cut.max(rc);
                v.sigma_min = v.sigma_min.min(sigma);
            }
        }
        v.list.cutoff = cut;
        v
    }

    /// (ε, σ, r_c) of a node pair: materials, sizes (nm) and volumes (nm³).
    pub fn params(
        &self,
        ma: usize,
        mb: usize,
        size_a: f64,
        size_b: f64,
        va: f64,
        vb: f64,
    ) -> (f64, f64, f64) {
        let p = &self.pairs[ma * self.nmat + mb];
        // σ: minimum 2^(1/6)σ at the touching distance (a_i + a_j)/2.
        let sigma = p.sigma.unwrap_or(0.5 * (size_a + size_b) / TWO_POW_SIXTH);
        // ε = A V_i V_j / (4 π² σ⁶)
        let eps = p
            .epsilon
            .unwrap_or(p.hamaker * va * vb / (4.0 * std::f64::consts::PI.powi(2) * sigma.powi(6)));
        let rc = p.cutoff.unwrap_or(self.cutoff_factor * sigma);
        (eps, sigma, rc)
    }
}

impl VdwForce {
    /// (ε, σ, r_c) of the pair of nodes i and j: from the class-pair table
    /// when there is one (the same bits as [`VdwForce::params`]).
    #[inline]
    pub fn pair_params(&self, i: usize, j: usize, model: &Model) -> (f64, f64, f64) {
        if let Some((nc, t)) = &self.class_table {
            return t[self.class[i] as usize * nc + self.class[j] as usize];
        }
        let (m, v) = (&model.nodes.material, &model.nodes.volume);
        self.params(
            m[i] as usize,
            m[j] as usize,
            self.size[i],
            self.size[j],
            v[i],
            v[j],
        )
    }
}

impl VdwForce {
    /// The energy (aJ) this term switched on in the last evaluation: for
    /// each bond that broke in it (each pair once, in the break log's
    /// order), the pair's potential at the break, U(r_break) — zero for
    /// pairs this term does not couple or beyond the cutoff.
    fn switched_on(&self, model: &Model, pos: &[Vec3]) -> f64 {
        let exclude_same = self.same_body == SameBody::Exclude;
        let mut sum = 0.0;
        for fam in &model.bonds {
            for e in fam.take_breaks_copy() {
                let (i, j) = (e.i as usize, e.j as usize);
                if i > j || (exclude_same && model.nodes.body[i] == model.nodes.body[j]) {
                    continue;
                }
                let (eps, sigma, rc) = self.pair_params(i, j, model);
                let r = (pos[j] - pos[i]).norm();
                sum += lj(eps, sigma, rc, self.cap_factor * sigma, self.shift, r).0;
            }
        }
        sum
    }
}

impl ForceTerm for VdwForce {
    fn pair_list(&self) -> Option<ListSpec> {
        Some(self.list)
    }

    /// For every listed pair that can come within the cutoff before the
    /// next rebuild, the largest curvature it can reach, U''(max(r − skin,
    /// r_cap)) clamped at 0 (U'' falls with r up to the inflection point
    /// and is zero below the cap), over V_i.
    fn add_pair_stiffness(&self, model: &Model, pos: &[Vec3], pairs: &VerletList, k: &mut [f64]) {
        let list = &pairs.list;
        if list.rows() != pos.len() {
            return;
        }
        let skin = pairs.skin;
        let body = &model.nodes.body;
        let exclude_same = self.same_body == SameBody::Exclude;
        let this = self;
        let vol = &model.nodes.volume;
        super::gather_scalar(k, |i| {
            let mut sum = 0.0;
            for &j in list.row(i) {
                let j = j as usize;
                if exclude_same && body[i] == body[j] {
                    continue;
                }
                let (eps, sigma, rc) = this.pair_params(i, j, model);
                let r_near = (pos[j] - pos[i]).norm() - skin;
                if r_near >= rc {
                    continue;
                }
                let r_cap = this.cap_factor * sigma;
                if r_cap >= rc {
                    continue;
                }
                sum += lj_curvature(eps, sigma, r_near.max(r_cap)).max(0.0) / vol[i];
            }
            sum
        });
    }

    fn length_scale(&self) -> f64 {
        self.sigma_min
    }

    fn name(&self) -> &'static str {
        "vdw"
    }

    fn add_forces(
        &mut self,
        model: &Model,
        pos: &[Vec3],
        force: &mut [Vec3],
        node_energy: &mut [f64],
        ctx: &EvalCtx,
    ) -> f64 {
        let body = &model.nodes.body;
        let exclude_same = self.same_body == SameBody::Exclude;
        let list = &ctx.pairs.expect("the van der Waals term's pair list").list;
        let this = &*self;
        let x0 = &model.nodes.position;
        let vol = &model.nodes.volume;
        gather_nodes(force, node_energy, ctx.want_energy, |i| {
            let mut acc = Vec3::zeros();
            let mut w = 0.0;
            for &j in list.row(i) {
                let j = j as usize;
                if exclude_same && body[i] == body[j] {
                    continue;
                }
                let d = pos[j] - pos[i];
                let (eps, sigma, rc) = this.pair_params(i, j, model);
                let r2 = d.norm_squared();
                if r2 >= rc * rc {
                    continue;
                }
                let r = r2.sqrt();
                let r_cap = this.cap_factor * sigma;
                let mut r_eff = r;
                // A pair joined by an intact bond (a crossover or
                // interface bond) interacts through the bond only; one
                // whose bond broke feels U(max(r, h)) while h < r_cap.
                if let Some((f, b)) = model.bond_entry(i, j) {
                    let fam = &model.bonds[f];
                    if !fam.is_broken(b) {
                        continue;
                    }
                    if r < r_cap {
                        fam.raise_separation(b, r);
                    }
                    if let Some(h) = fam.separation(b) {
                        if h < r_cap && r < h {
                            r_eff = h;
                        }
                    }
                }
                let (u, fr) = lj(eps, sigma, rc, r_cap, this.shift, r_eff);
                // Below the history distance the energy is flat: no force.
                let fr = if r_eff > r { 0.0 } else { fr };
                // F_i = −F(r) ê_ij; force density F_i / V_i.
                acc -= separation_direction(i, j, &d, r, sigma, x0) * (fr / vol[i]);
                if ctx.want_energy {
                    w += 0.5 * u;
                }
            }
            (acc, w)
        });
        self.switched_on(model, pos)
    }
}
