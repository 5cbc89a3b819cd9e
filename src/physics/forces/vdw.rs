//! Van der Waals forces: Lennard-Jones 12-6 ([`lj`]) between nodes
//! of different bodies (fibers, CNTs), a [`PairPotential`] of
//! [`PairTerm`]. Unlike bonds they are never broken: they act whenever two
//! nodes are within the cutoff.
//!
//! Below r_cap = cap_factor·σ the force is held at F(r_cap) and the
//! energy continues linearly, so overlapping nodes get a bounded push. The
//! default cap_factor is 2^(1/6): the force is zero below the minimum, so
//! van der Waals only attracts and the contact term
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
use super::pair_term::{classes_of, Bonded, History, PairPotential, PairTerm, Switched};
use crate::base::choices::SameBody;
use crate::base::neighbors::ListSpec;
use crate::model::network::BodyKind;
use crate::model::Model;

pub use super::lj::{lj, lj_curvature};
pub use crate::base::units::TWO_POW_SIXTH;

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
    /// Per node, its class (material, size, volume).
    class: Vec<u32>,
    /// The number of classes when there are at most [`MAX_CLASSES`]
    /// (fiber networks have one per family): then `class_coef` holds the
    /// [`LjCoef`] of every class pair (row-major); otherwise each pair's
    /// is computed when needed.
    nc: Option<usize>,
    class_coef: Vec<LjCoef>,
    /// Per class, the largest r_c² (nm²) of its class pairs.
    class_rc2_max: Vec<f64>,
    /// The smallest σ of any class pair, nm.
    sigma_min: f64,
}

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

impl PairTerm<Vdw> {
    /// The term for a model: per material pair parameters from `params`
    /// ([`VdwParams`] or anything that converts into them: the scene's
    /// `&VdwSpec`), defaults for the rest (Hamaker: the given one, CNT–CNT
    /// 0.47 aJ, CNT–other the geometric mean).
    pub fn new(params: impl Into<VdwParams>, model: &Model) -> VdwForce {
        let params: VdwParams = params.into();
        let size = node_sizes(model);
        let (m, vol) = (&model.nodes.material, &model.nodes.volume);
        let (class, classes) = classes_of(
            (0..model.len()).map(|i| (m[i] as usize, size[i], vol[i])),
            |&(m, s, v)| (m, s.to_bits(), v.to_bits()),
        );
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
            size,
            class,
            nc: None,
            class_coef: Vec::new(),
            class_rc2_max: Vec::new(),
            sigma_min: f64::INFINITY,
        };
        if classes.len() <= MAX_CLASSES {
            let coef: Vec<LjCoef> = classes
                .iter()
                .flat_map(|a| classes.iter().map(move |b| (a, b)))
                .map(|(a, b)| v.coef(v.params(a.0, b.0, a.1, b.1, a.2, b.2)))
                .collect();
            v.class_rc2_max = coef
                .chunks(classes.len().max(1))
                .map(|row| row.iter().map(|p| p.rc2).fold(f64::NEG_INFINITY, f64::max))
                .collect();
            (v.class_coef, v.nc) = (coef, Some(classes.len()));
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
    /// The capped, shifted LJ of (ε, σ, r_c).
    fn coef(&self, (eps, sigma, rc): (f64, f64, f64)) -> LjCoef {
        LjCoef::new(eps, sigma, rc, self.cap_factor * sigma, self.shift)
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
    /// when there is one (the same bits as computing it per pair).
    #[inline]
    pub fn pair_params(&self, i: usize, j: usize, model: &Model) -> (f64, f64, f64) {
        if let Some(nc) = self.nc {
            let p = &self.class_coef[self.class[i] as usize * nc + self.class[j] as usize];
            return (p.eps, p.sigma, p.rc);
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
        if let Some(nc) = self.nc {
            return self.class_coef[self.class[i] as usize * nc + self.class[j] as usize];
        }
        self.coef(self.pair_params(i, j, model))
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
        match self.nc {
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

    /// The plain range r_cap ≤ r < r_c from r² with no root
    /// (`LjCoef::eval_r2`): g = F/r and half of U.
    #[inline]
    fn plain(&self, p: &LjCoef, r2: f64) -> Option<(f64, f64)> {
        p.eval_r2(r2).map(|(u, f_over_r)| (f_over_r, 0.5 * u))
    }

    /// U(max(r, h)) while h < r_cap, h raised to r when r < r_cap.
    #[inline]
    fn history(&self, p: &mut LjCoef, r: f64, h: &mut History) -> Option<f64> {
        let h = if r < p.r_cap { h.raise(r) } else { h.get() };
        match h {
            Some(h) if h < p.r_cap && r < h => Some(h),
            _ => Some(r),
        }
    }

    /// F(r) (LAMMPS lj/cut under peri adds F as a force density: the
    /// term divides by V_i) and half of U(r_eff); below the history
    /// distance the energy is flat: no force.
    #[inline]
    fn force(&self, p: &LjCoef, r: f64, r_eff: f64, _: f64, _: f64) -> Option<(f64, f64)> {
        let (u, fr) = p.eval(r_eff);
        let fr = if r_eff > r { 0.0 } else { fr };
        Some((fr, 0.5 * u))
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

#[cfg(test)]
mod tests {
    use super::*;

    /// A potential with no nodes (its methods on hand-made pairs).
    fn bare() -> Vdw {
        Vdw {
            list: ListSpec {
                cutoff: 2.5,
                skin: 0.3,
            },
            shift: false,
            cap_factor: 0.5,
            cutoff_factor: 2.5,
            same_body: SameBody::Exclude,
            nmat: 0,
            pairs: Vec::new(),
            size: Vec::new(),
            class: Vec::new(),
            nc: None,
            class_coef: Vec::new(),
            class_rc2_max: Vec::new(),
            sigma_min: 1.0,
        }
    }

    /// ε = 0.5 aJ, σ = 1 nm at r = σ: U = 0, F = 24ε/σ = 12 nN; held
    /// below a history h = 1.2 nm, the energy is U(h) and there is no
    /// force.
    #[test]
    fn two_nodes_by_hand() {
        let v = bare();
        let p = LjCoef::new(0.5, 1.0, 2.5, 0.5, false);
        let (f, w) = v.force(&p, 1.0, 1.0, 0.25, 0.25).unwrap();
        assert!((f - 12.0).abs() < 1e-12 && w.abs() < 1e-15, "{f} {w}");
        let (u, f) = v.switched(&mut p.clone(), 1.0, None, 0.25, 0.25).unwrap();
        assert!(u.abs() < 1e-15 && (f.unwrap() - 12.0).abs() < 1e-12);
        let (f, w) = v.force(&p, 1.0, 1.2, 0.25, 0.25).unwrap();
        assert_eq!(f, 0.0);
        assert_eq!(2.0 * w, p.eval(1.2).0);
        // Finite differences of the node's energy against its force.
        for k in 0..50 {
            let r = 0.6 + 1.8 * f64::from(k) / 50.0;
            let e = |r: f64| 2.0 * v.force(&p, r, r, 0.25, 0.25).unwrap().1;
            let fd = -(e(r + 1e-6) - e(r - 1e-6)) / 2e-6;
            let f = v.force(&p, r, r, 0.25, 0.25).unwrap().0;
            assert!((fd - f).abs() <= 1e-6 * (1.0 + f.abs()), "{r}: {fd} vs {f}");
        }
    }
}
