//! Van der Waals forces: Lennard-Jones 12-6 ([`super::lj`]) between nodes
//! of different bodies (fibers, CNTs), a [`PairPotential`] of
//! [`PairTerm`]. Unlike bonds they are never broken: they act whenever two
//! nodes are within the cutoff.
//!
//! Below r_cap = cap_factor·σ the force is held at F(r_cap) and the energy
//! continues linearly, so overlapping nodes get a bounded push. The default cap_factor is 2^(1/6): the force is zero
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

use super::lj::LjCoef;
use super::pair_term::{Bonded, History, PairPotential, PairTerm, Switched};
use crate::choices::SameBody;
use crate::model::Model;
use crate::neighbors::ListSpec;
use crate::network::BodyKind;

pub use super::lj::{lj, lj_curvature};
pub use crate::units::TWO_POW_SIXTH;

/// Hamaker constant of graphitic CNTs, aJ (about 4.7e-19 J).
pub const HAMAKER_CNT_AJ: f64 = 0.47;

/// The van der Waals term's parameters, in the crate's units (the scene's
/// `[vdw]` table converts into them in [`crate::sim::pair_params`]).
#[derive(Clone, Debug, PartialEq)]
pub struct VdwParams {
    /// Hamaker constant of the material pairs without a CNT and without
    /// an entry in `pairs`, aJ.
    pub hamaker_aj: f64,
    /// Cutoff over σ, for pairs without a cutoff of their own.
    pub cutoff_factor: f64,
    /// Shift the energy to zero at the cutoff (changes no force).
    pub shift: bool,
    /// r_cap over σ: below r_cap the force stays at F(r_cap).
    pub cap_factor: f64,
    /// Which pairs within one body interact.
    pub same_body: SameBody,
    /// Verlet skin of the term's pair list, nm.
    pub skin_nm: f64,
    /// Parameters given for particular material pairs.
    pub pairs: Vec<VdwPairParams>,
}

/// Lennard-Jones parameters given for one material pair; each `None`
/// keeps the default.
#[derive(Clone, Debug, PartialEq)]
pub struct VdwPairParams {
    /// The two material names (order does not matter; a name that is not
    /// a material of the model leaves the entry unused).
    pub materials: [String; 2],
    /// Hamaker constant, aJ (gives ε from the node volumes).
    pub hamaker_aj: Option<f64>,
    /// Well depth ε, aJ (overrides the Hamaker value).
    pub epsilon_aj: Option<f64>,
    /// σ, nm.
    pub sigma_nm: Option<f64>,
    /// Cutoff, nm.
    pub cutoff_nm: Option<f64>,
}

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

/// The van der Waals term.
pub type VdwForce = PairTerm<Vdw>;

/// The Lennard-Jones potential of a model's nodes: (ε, σ, r_c) per node
/// pair from the material pairs and the node sizes and volumes.
#[derive(Debug)]
pub struct Vdw {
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
    /// The [`LjCoef`] of every class pair, in the order of `class_table`.
    class_coef: Vec<LjCoef>,
    /// Per class, the largest r_c² (nm²) of its class pairs.
    class_rc2_max: Vec<f64>,
    /// The smallest σ of any class pair, nm.
    sigma_min: f64,
}

/// (number of classes, (ε, σ, r_c) per class pair in row-major order).
type ClassTable = (usize, Vec<(f64, f64, f64)>);

/// Largest number of node classes for which the pair table is built.
const MAX_CLASSES: usize = 64;

/// The Lennard-Jones parameters of every material pair, row-major
/// (materials × materials): the Hamaker constant by the combining rule
/// sqrt(A_a A_b), A = 0.47 aJ for a CNT material and `params.hamaker_aj`
/// for the others, then the entries of `params.pairs` (both orders).
fn material_pairs(params: &VdwParams, model: &Model) -> Vec<LjPair> {
    let nmat = model.materials.len();
    let is_cnt: Vec<bool> = (0..nmat)
        .map(|m| {
            model
                .bodies
                .iter()
                .any(|b| b.kind == BodyKind::Cnt && model.nodes.material[b.start] as usize == m)
        })
        .collect();
    let h = |c: bool| if c { HAMAKER_CNT_AJ } else { params.hamaker_aj };
    let mut pairs = Vec::with_capacity(nmat * nmat);
    for a in 0..nmat {
        for b in 0..nmat {
            pairs.push(LjPair {
                epsilon: None,
                hamaker: (h(is_cnt[a]) * h(is_cnt[b])).sqrt(),
                sigma: None,
                cutoff: None,
            });
        }
    }
    let index = |name: &str| model.materials.iter().position(|m| m.name == name);
    for p in &params.pairs {
        if let (Some(a), Some(b)) = (index(&p.materials[0]), index(&p.materials[1])) {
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
    pairs
}

/// Per node, the size σ is derived from (nm): a fiber's diameter, a CNT's
/// wall thickness, a solid's spacing.
fn node_sizes(model: &Model) -> Vec<f64> {
    (0..model.len())
        .map(|i| {
            let g = &model.groups[model.nodes.group[i] as usize];
            match g.kind {
                BodyKind::Fiber => g.diameter_nm,
                BodyKind::Cnt => g.thickness_nm,
                BodyKind::Solid => g.spacing_nm,
            }
        })
        .collect()
}

/// Node classes by (material, size, volume), numbered in node order: the
/// class of each node, and each class's (material, size, volume).
fn node_classes(model: &Model, size: &[f64]) -> (Vec<u32>, Vec<(usize, f64, f64)>) {
    let mut seen: std::collections::HashMap<(u32, u64, u64), u32> =
        std::collections::HashMap::new();
    let mut classes: Vec<(usize, f64, f64)> = Vec::new();
    let class = (0..model.len())
        .map(|i| {
            let key = (
                model.nodes.material[i],
                size[i].to_bits(),
                model.nodes.volume[i].to_bits(),
            );
            *seen.entry(key).or_insert_with(|| {
                classes.push((
                    model.nodes.material[i] as usize,
                    size[i],
                    model.nodes.volume[i],
                ));
                (classes.len() - 1) as u32
            })
        })
        .collect();
    (class, classes)
}

impl PairTerm<Vdw> {
    /// The term for a model: per material pair parameters from `params`
    /// ([`VdwParams`] or anything that converts into them: the scene's
    /// `&VdwSpec`), defaults for the rest (Hamaker: the given one, CNT–CNT
    /// 0.47 aJ, CNT–other the geometric mean).
    pub fn new(params: impl Into<VdwParams>, model: &Model) -> VdwForce {
        let params: VdwParams = params.into();
        let mut v = Vdw {
            list: ListSpec {
                cutoff: 0.0,
                skin: params.skin_nm,
            },
            shift: params.shift,
            cap_factor: params.cap_factor,
            cutoff_factor: params.cutoff_factor,
            same_body: params.same_body,
            nmat: model.materials.len(),
            pairs: material_pairs(&params, model),
            size: node_sizes(model),
            class: Vec::new(),
            class_table: None,
            class_coef: Vec::new(),
            class_rc2_max: Vec::new(),
            sigma_min: f64::INFINITY,
        };
        let (class, classes) = node_classes(model, &v.size);
        v.class = class;
        v.class_table = v.class_pair_table(&classes);
        if let Some((_, t)) = &v.class_table {
            v.class_coef = t
                .iter()
                .map(|&(eps, sigma, rc)| LjCoef::new(eps, sigma, rc, v.cap_factor * sigma, v.shift))
                .collect();
            let nc = classes.len().max(1);
            v.class_rc2_max = v
                .class_coef
                .chunks(nc)
                .map(|row| row.iter().map(|p| p.rc2).fold(f64::NEG_INFINITY, f64::max))
                .collect();
        }
        (v.list.cutoff, v.sigma_min) = v.reach(model);
        PairTerm::of(v)
    }

    /// (ε, σ, r_c) of the pair of nodes i and j.
    pub fn pair_params(&self, i: usize, j: usize, model: &Model) -> (f64, f64, f64) {
        self.potential().pair_params(i, j, model)
    }
}

impl Vdw {
    /// The (ε, σ, r_c) table of every pair of node classes, when there
    /// are at most [`MAX_CLASSES`] classes.
    fn class_pair_table(&self, classes: &[(usize, f64, f64)]) -> Option<ClassTable> {
        if classes.len() > MAX_CLASSES {
            return None;
        }
        let nc = classes.len();
        let mut t = Vec::with_capacity(nc * nc);
        for a in classes {
            for b in classes {
                t.push(self.params(a.0, b.0, a.1, b.1, a.2, b.2));
            }
        }
        Some((nc, t))
    }

    /// (the list cutoff, the smallest σ): the largest pair cutoff and the
    /// smallest σ over the (material, node size) pairs present.
    fn reach(&self, model: &Model) -> (f64, f64) {
        let mut cut: f64 = 0.0;
        let mut sigma_min = f64::INFINITY;
        let sizes: Vec<(usize, f64)> = {
            let mut s: Vec<(usize, f64)> = (0..model.len())
                .map(|i| (model.nodes.material[i] as usize, self.size[i]))
                .collect();
            s.sort_by(|a, b| a.0.cmp(&b.0).then(a.1.total_cmp(&b.1)));
            s.dedup();
            s
        };
        for &(ma, sa) in &sizes {
            for &(mb, sb) in &sizes {
                let (_, sigma, rc) = self.params(ma, mb, sa, sb, 1.0, 1.0);
                cut = cut.max(rc);
                sigma_min = sigma_min.min(sigma);
            }
        }
        (cut, sigma_min)
    }

    /// (ε, σ, r_c) of a node pair: materials, sizes (nm) and volumes (nm³).
    fn params(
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

    /// (ε, σ, r_c) of the pair of nodes i and j: from the class-pair table
    /// when there is one (the same bits as [`Vdw::params`]).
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

    /// The [`LjCoef`] of the pair of nodes i and j (from the class-pair
    /// table when there is one).
    #[inline]
    fn pair_coef(&self, i: usize, j: usize, model: &Model) -> LjCoef {
        if let Some((nc, _)) = &self.class_table {
            return self.class_coef[self.class[i] as usize * nc + self.class[j] as usize];
        }
        let (eps, sigma, rc) = self.pair_params(i, j, model);
        LjCoef::new(eps, sigma, rc, self.cap_factor * sigma, self.shift)
    }
}

impl PairPotential for Vdw {
    type Pair = LjCoef;

    fn name(&self) -> &'static str {
        "vdw"
    }

    fn bonded(&self) -> Bonded {
        Bonded::Exclude
    }

    fn list(&self) -> ListSpec {
        self.list
    }

    /// The smallest σ.
    fn length_scale(&self) -> f64 {
        self.sigma_min
    }

    /// Nodes of one body interact only under `same_body = "include_unbonded"`.
    #[inline]
    fn couples(&self, model: &Model, i: usize, j: usize) -> bool {
        let body = &model.nodes.body;
        !(self.same_body == SameBody::Exclude && body[i] == body[j])
    }

    #[inline]
    fn pair(&self, model: &Model, i: usize, j: usize) -> LjCoef {
        self.pair_coef(i, j, model)
    }

    fn cutoff(&self, p: &LjCoef) -> f64 {
        p.rc
    }

    /// The largest r_c² of node i's class pairs: a pair beyond it is
    /// skipped before its partner's class is read (most of a view's pairs
    /// are beyond the cutoff, inside the skin).
    #[inline]
    fn row_cutoff2(&self, i: usize) -> f64 {
        match self.class_table {
            Some(_) => self.class_rc2_max[self.class[i] as usize],
            None => f64::INFINITY,
        }
    }

    #[inline]
    fn acts(&self, p: &LjCoef, r2: f64) -> Option<f64> {
        // A NaN distance acts (and makes the force NaN).
        if r2 >= p.rc2 {
            None
        } else {
            Some(r2.sqrt())
        }
    }

    /// U(max(r, h)) while h < r_cap, h raised to r when r < r_cap.
    #[inline]
    fn history(&self, p: &mut LjCoef, r: f64, h: &History) -> Option<f64> {
        let h = if r < p.r_cap { h.raise(r) } else { h.get() };
        match h {
            Some(h) if h < p.r_cap && r < h => Some(h),
            _ => Some(r),
        }
    }

    /// F(r)/V_i (LAMMPS lj/cut under peri adds F as a force density) and
    /// half of U(r_eff); below the history distance the energy is flat: no
    /// force.
    #[inline]
    fn density(&self, p: &LjCoef, r: f64, r_eff: f64, vi: f64, _: f64) -> Option<(f64, f64)> {
        let (u, fr) = p.eval(r_eff);
        let fr = if r_eff > r { 0.0 } else { fr };
        Some((fr / vi, 0.5 * u))
    }

    fn node_energy(&self, w: f64, _: f64) -> f64 {
        w
    }

    fn scale(&self, p: &LjCoef) -> f64 {
        p.sigma
    }

    /// U(r) at the break, and F(r) unless the history holds the pair
    /// below h < r_cap.
    fn switched(&self, p: &mut LjCoef, r: f64, h: Option<f64>, _: f64, _: f64) -> Option<Switched> {
        let (u, f_lj) = p.eval(r);
        let below_h = h.is_some_and(|h| h < p.r_cap && r < h);
        let fr = if below_h { 0.0 } else { f_lj };
        Some((u, (fr != 0.0).then_some(fr)))
    }

    /// U''(max(r − skin, r_cap)) clamped at 0, over V_i: U'' falls with r
    /// up to the inflection point and is zero below the cap.
    fn stiffness(&self, p: &LjCoef, r: f64, skin: f64, vi: f64, _: f64) -> f64 {
        let r_near = r - skin;
        if r_near >= p.rc || p.r_cap >= p.rc {
            return 0.0;
        }
        lj_curvature(p.eps, p.sigma, r_near.max(p.r_cap)).max(0.0) / vi
    }
}
