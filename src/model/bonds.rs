//! Bond formation from the reference configuration: every body's own
//! bonds, the crossover and interface bonds between bodies, and the guards
//! that refuse a network whose bonds would not fit in memory.

use super::bond_count::{chain_entries, check_bond_count};
pub use super::bond_count::{
    chain_reach, check_pair_count, max_bond_entries, total_memory, BUILD_BYTES_PER_ENTRY,
    MAX_BOND_ENTRIES,
};
use super::calibrate::{micromodulus_3d, micromodulus_chain, micromodulus_tube};
use super::family::{BondEntry, BondFamily, BondKind, FamilyBuilder};
use crate::base::error::{Error, Result};
use crate::base::geometry::Vec3;
use crate::base::neighbors;
use crate::input::scene::{BondsSpec, Crossover, MaterialSpec};
use crate::model::network::{BodyKind, Network};

/// The result of bond formation.
pub struct Formed {
    /// Non-empty families.
    pub families: Vec<BondFamily>,
    /// Micromodulus of each body's own bonds.
    pub body_micromodulus: Vec<f64>,
    /// Horizon of each body, nm.
    pub body_horizon: Vec<f64>,
}

/// Forms every bond of the network.
///
/// - Fibers: node a bonds to nodes a ± 1..m of the same fiber (m =
///   floor(horizon_factor)); c from [`micromodulus_chain`] at the family's
///   spacing and cross-section with min(m, nodes − 1) partners (those that
///   exist), so a straight chain has modulus E.
/// - CNTs: all pairs of the tube within δ = m × ring spacing; c from
///   [`micromodulus_tube`] on a node of the middle ring (the partners that
///   exist), so that the tube's Young's modulus under axial stress, its
///   radius free to contract, is E (axial stiffness E·πDt).
/// - Solids: all pairs within δ = m × spacing (≤ δ, as LAMMPS forms
///   partners); c = 12E/(πδ⁴), with the LAMMPS partial-volume factor if
///   asked. Within a solid the pair's E is the mean of both materials'.
/// - Crossovers: fiber nodes of different fibers, or of one fiber more than
///   m nodes apart, closer than the crossover distance d; c and s0 are the
///   smaller of the two bodies' times the crossover factors, and the
///   stretch is (r − r0)/max(r0, d) (a perinet choice; see
///   [`crate::model::BondParams::inv_len`]).
/// - Interfaces: fiber–CNT and CNT–CNT pairs closer than the interface
///   distance; c and s0 likewise with the interface factors.
///
/// A horizon below the spacing gives no bonds of that kind (a defined
/// result, not an error; a scene's `bonds.horizon_factor` below 1 is
/// rejected by [`crate::input::scene::Scene::validate`]). Bonds beyond
/// [`max_bond_entries`] are refused before they are allocated, naming the
/// horizon factor or the crossover or interface distance (an error).
pub fn form_bonds(net: &Network, materials: &[MaterialSpec], spec: &BondsSpec) -> Result<Formed> {
    let m = chain_reach(spec.horizon_factor);
    let between = Between::plan(net, spec);
    let keep = |a: usize, b: usize| between.keep(net, m, a, b);
    check_bond_count(
        net,
        spec,
        m,
        (between.cut > 0.0).then(|| {
            (
                &between.sub[..],
                between.cut,
                &keep as _,
                between.field(spec),
            )
        }),
    )?;
    let mats = NodeMaterials { net, materials };
    let own = own_bonds(net, &mats, spec, m)?;
    let between_families = between.form(net, &mats, spec, &own.micromodulus, keep)?;
    // The non-empty families: the bodies' own bonds by body kind (fiber,
    // CNT, solid), then the crossovers and the interfaces.
    let families = own
        .families
        .into_iter()
        .chain(between_families)
        .filter(|f| f.entries() > 0)
        .collect();
    Ok(Formed {
        families,
        body_micromodulus: own.micromodulus,
        body_horizon: own.horizon,
    })
}

/// The body kind of node i.
fn kind_of(net: &Network, i: usize) -> BodyKind {
    net.bodies[net.nodes.body[i] as usize].kind
}

/// The material constants of the nodes, by node.
struct NodeMaterials<'a> {
    net: &'a Network,
    materials: &'a [MaterialSpec],
}

impl NodeMaterials<'_> {
    fn of(&self, i: usize) -> &MaterialSpec {
        &self.materials[self.net.nodes.material[i] as usize]
    }
    /// Young's modulus of node i's material, GPa.
    fn youngs(&self, i: usize) -> f64 {
        self.of(i).youngs_modulus_gpa
    }
    /// Critical stretch of a bond i–j: the smaller of both materials'.
    fn pair_s0(&self, i: usize, j: usize) -> f64 {
        self.of(i).critical_stretch.min(self.of(j).critical_stretch)
    }
}

/// Every body's own bonds as one family per body kind (fiber, CNT,
/// solid; empty where no body is of the kind), with each body's
/// micromodulus (0 if it has no bonds) and horizon.
struct OwnBonds {
    families: Vec<BondFamily>,
    micromodulus: Vec<f64>,
    horizon: Vec<f64>,
}

/// The slot of a body kind among the own families.
fn kind_slot(k: BodyKind) -> usize {
    match k {
        BodyKind::Fiber => 0,
        BodyKind::Cnt => 1,
        BodyKind::Solid => 2,
    }
}

/// The bonds within each body: along a fiber ([`fiber_bonds`]), within the
/// horizon of a CNT or a solid ([`horizon_bonds`]), formed body by body in
/// node order (a body's nodes are contiguous) straight into its kind's
/// family.
fn own_bonds(
    net: &Network,
    mats: &NodeMaterials<'_>,
    spec: &BondsSpec,
    m: usize,
) -> Result<OwnBonds> {
    let n = net.nodes.len();
    let mut fams = [BondKind::Fiber, BondKind::Cnt, BondKind::Solid]
        .map(|k| FamilyBuilder::new(k, n))
        .into_iter()
        .collect::<Result<Vec<_>>>()?;
    let fiber_entries: u128 = net
        .bodies
        .iter()
        .filter(|b| b.kind == BodyKind::Fiber)
        .map(|b| chain_entries(b.len, m))
        .sum();
    fams[0].reserve(fiber_entries as usize);
    let mut micromodulus = vec![0.0; net.bodies.len()];
    let mut horizon = vec![0.0; net.bodies.len()];
    let mut order: Vec<usize> = (0..net.bodies.len()).collect();
    order.sort_by_key(|&bi| net.bodies[bi].start);
    for bi in order {
        let b = &net.bodies[bi];
        let g = &net.groups[b.group as usize];
        let delta = spec.horizon_factor * g.spacing_nm;
        horizon[bi] = delta;
        let fam = &mut fams[kind_slot(b.kind)];
        micromodulus[bi] = match b.kind {
            BodyKind::Fiber => fiber_bonds(net, mats, b, g, m, fam)?,
            BodyKind::Cnt | BodyKind::Solid => horizon_bonds(net, mats, spec, b, g, delta, fam)?,
        };
    }
    Ok(OwnBonds {
        families: fams.into_iter().map(FamilyBuilder::finish).collect(),
        micromodulus,
        horizon,
    })
}

/// A fiber's bonds: node a to nodes a ± 1..m, into `fam`; returns their
/// micromodulus (0 without bonds).
fn fiber_bonds(
    net: &Network,
    mats: &NodeMaterials<'_>,
    b: &crate::model::network::Body,
    g: &crate::model::network::Group,
    m: usize,
    fam: &mut FamilyBuilder,
) -> Result<f64> {
    if m == 0 || b.len < 2 {
        return Ok(0.0);
    }
    // The partners that exist: a horizon factor of 1e9 (m = 1e9) or 1e300
    // (m = usize::MAX) on a fiber of 30 nodes gives each node at most 29.
    let m = m.min(b.len - 1);
    let mut row = Vec::with_capacity(2 * m);
    let (pos, vol) = (&net.nodes.position, &net.nodes.volume);
    let area = std::f64::consts::PI * g.diameter_nm * g.diameter_nm / 4.0;
    let e = mats.youngs(b.start);
    // Calibrated on the partners that exist: a horizon beyond
    // the fiber's length adds none.
    let c = micromodulus_chain(e, area, g.spacing_nm, m);
    for a in 0..b.len {
        let i = b.start + a;
        let lo = a.saturating_sub(m);
        let hi = (a + m).min(b.len - 1);
        for bb in lo..=hi {
            if bb == a {
                continue;
            }
            let j = b.start + bb;
            let r0 = (pos[j] - pos[i]).norm();
            row.push(BondEntry {
                partner: j as u32,
                r0,
                len: r0,
                coef: c * vol[j],
                s0: mats.pair_s0(i, j),
            });
        }
        fam.push_row(i, &mut row)?;
    }
    Ok(c)
}

/// `c`, a body's micromodulus (GPa/nm²), if it is a positive finite
/// stiffness; else the refusal naming `bonds.horizon_factor` and the
/// body's horizon `delta`.
fn usable_micromodulus(
    c: f64,
    spec: &BondsSpec,
    g: &crate::model::network::Group,
    delta: f64,
) -> Result<f64> {
    if c > 0.0 && c.is_finite() {
        return Ok(c);
    }
    Err(Error::invalid(
        "bonds.horizon_factor",
        crate::base::error::fmt_num(spec.horizon_factor),
        format!(
            "the horizon of `{}`, δ = horizon_factor × spacing = {} nm, gives its bonds a micromodulus of {} GPa/nm² (12E/(πδ⁴) for a solid), not a positive finite stiffness: change the horizon factor or the body's spacing",
            g.name,
            crate::base::error::fmt_num(delta),
            crate::base::error::fmt_num(c)
        ),
    ))
}

/// The micromodulus of a CNT of Young's modulus `e` (GPa), calibrated on
/// the partners of the first node of its middle ring
/// ([`micromodulus_tube`]): `sub` the tube's positions and `csr` their
/// pairs within the horizon, `vol` every node's volume.
fn tube_micromodulus(
    e: f64,
    b: &crate::model::network::Body,
    g: &crate::model::network::Group,
    (sub, csr): (&[Vec3], &neighbors::Csr),
    vol: &[f64],
) -> f64 {
    let ring = g.nodes_per_ring.unwrap_or(1).max(1);
    let mid = (b.len / ring / 2) * ring; // first node of the middle ring
    let partners: Vec<(Vec3, f64)> = csr
        .row(mid)
        .iter()
        .map(|&j| (sub[j as usize] - sub[mid], vol[b.start + j as usize]))
        .collect();
    micromodulus_tube(e, &partners, &g.direction.unwrap_or(Vec3::z()))
}

/// A CNT's or a solid's bonds: every pair within the horizon `delta`, into
/// `fam`; returns the body's micromodulus (0 without bonds).
fn horizon_bonds(
    net: &Network,
    mats: &NodeMaterials<'_>,
    spec: &BondsSpec,
    b: &crate::model::network::Body,
    g: &crate::model::network::Group,
    delta: f64,
    fam: &mut FamilyBuilder,
) -> Result<f64> {
    let stiff = |c: f64| usable_micromodulus(c, spec, g, delta);
    if b.kind == BodyKind::Solid {
        stiff(micromodulus_3d(mats.youngs(b.start), delta))?;
    }
    let (pos, vol) = (&net.nodes.position, &net.nodes.volume);
    let sub: Vec<Vec3> = pos[b.range()].to_vec();
    let csr = neighbors::within(&sub, delta, |_, _| true);
    if csr.partner.is_empty() {
        return Ok(0.0);
    }
    fam.reserve(csr.partner.len());
    let c_body = if b.kind == BodyKind::Cnt {
        tube_micromodulus(mats.youngs(b.start), b, g, (&sub, &csr), vol)
    } else {
        micromodulus_3d(mats.youngs(b.start), delta)
    };
    let c_body = stiff(c_body)?;
    let lc = g.spacing_nm;
    let mut row = Vec::new();
    for a in 0..b.len {
        let i = b.start + a;
        for &jj in csr.row(a) {
            let j = b.start + jj as usize;
            let r0 = (pos[j] - pos[i]).norm();
            let c = if b.kind == BodyKind::Solid {
                micromodulus_3d(0.5 * (mats.youngs(i) + mats.youngs(j)), delta)
            } else {
                c_body
            };
            let nu = if spec.partial_volume && b.kind == BodyKind::Solid {
                partial_volume(r0, delta, lc)
            } else {
                1.0
            };
            row.push(BondEntry {
                partner: j as u32,
                r0,
                len: r0,
                coef: c * vol[j] * nu,
                s0: mats.pair_s0(i, j),
            });
        }
        fam.push_row(i, &mut row)?;
    }
    Ok(c_body)
}

/// The partial-volume factor ν of a solid's bond of length r0, horizon
/// `delta` and lattice spacing `lc`. LAMMPS pair_peri_pmb: ν = (δ + lc/2 −
/// r0)/lc within lc/2 of δ, 1 inside.
fn partial_volume(r0: f64, delta: f64, lc: f64) -> f64 {
    if (r0 - delta).abs() <= 0.5 * lc {
        (-1.0 / (2.0 * (0.5 * lc))) * r0 + (1.0 + (delta - 0.5 * lc) / (2.0 * (0.5 * lc)))
    } else {
        1.0
    }
}

/// The one neighbour search for crossover and interface bonds, over the
/// fiber and CNT nodes (solids bond only within themselves).
struct Between {
    /// Whether crossovers are bonded.
    cross_on: bool,
    /// Crossover cutoff, nm (0 when crossovers are not bonded).
    cross_cut: f64,
    /// Interface cutoff, nm (0 without CNTs).
    iface_cut: f64,
    /// The search's cutoff, the larger of the two (no search at 0).
    cut: f64,
    /// Largest fiber diameter, nm (the default crossover distance).
    max_diam: f64,
    /// Node index of each searched node.
    idx: Vec<usize>,
    /// Position of each searched node, nm.
    sub: Vec<Vec3>,
}

impl Between {
    /// The cutoffs and the searched nodes of a network's bonds.
    fn plan(net: &Network, spec: &BondsSpec) -> Between {
        let cross_on = spec.crossover == Crossover::Bonded;
        let max_diam = net
            .groups
            .iter()
            .filter(|g| g.kind == BodyKind::Fiber)
            .map(|g| g.diameter_nm)
            .fold(0.0, f64::max);
        let cross_cut = if cross_on {
            spec.crossover_distance_nm.unwrap_or(max_diam)
        } else {
            0.0
        };
        let has_cnt = net.bodies.iter().any(|b| b.kind == BodyKind::Cnt);
        let iface_cut = if has_cnt {
            spec.interface_distance_nm
        } else {
            0.0
        };
        let cut = cross_cut.max(iface_cut);
        let idx: Vec<usize> = if cut > 0.0 {
            (0..net.nodes.len())
                .filter(|&i| kind_of(net, i) != BodyKind::Solid)
                .collect()
        } else {
            Vec::new()
        };
        let sub = idx.iter().map(|&i| net.nodes.position[i]).collect();
        Between {
            cross_on,
            cross_cut,
            iface_cut,
            cut,
            max_diam,
            idx,
            sub,
        }
    }

    /// Whether searched nodes a and b may bond: of two bodies (two fibers
    /// only if crossovers are bonded), or of one fiber more than m nodes
    /// apart.
    fn keep(&self, net: &Network, m: usize, a: usize, b: usize) -> bool {
        let (i, j) = (self.idx[a], self.idx[b]);
        let (bi, bj) = (net.nodes.body[i], net.nodes.body[j]);
        let (ki, kj) = (kind_of(net, i), kind_of(net, j));
        if bi == bj {
            // Only a fiber far along its own length can cross itself.
            ki == BodyKind::Fiber && i.abs_diff(j) > m
        } else {
            !(ki == BodyKind::Fiber && kj == BodyKind::Fiber) || self.cross_on
        }
    }

    /// The field (and its value) that sets the search's cutoff.
    fn field(&self, spec: &BondsSpec) -> (&'static str, String) {
        if self.cross_cut >= self.iface_cut {
            (
                "bonds.crossover_distance_nm",
                match spec.crossover_distance_nm {
                    Some(d) => format!("{d:?}"),
                    None => format!(
                        "(default: the largest fiber diameter, {:?} nm)",
                        self.max_diam
                    ),
                },
            )
        } else {
            (
                "bonds.interface_distance_nm",
                format!("{:?}", spec.interface_distance_nm),
            )
        }
    }

    /// The crossover and the interface families (empty without a
    /// search), formed node by node from the search's pairs; `body_c` is
    /// each body's own micromodulus.
    fn form(
        &self,
        net: &Network,
        mats: &NodeMaterials<'_>,
        spec: &BondsSpec,
        body_c: &[f64],
        keep: impl Fn(usize, usize) -> bool + Sync,
    ) -> Result<[BondFamily; 2]> {
        let n = net.nodes.len();
        let mut fams = [
            FamilyBuilder::new(BondKind::Crossover, n)?,
            FamilyBuilder::new(BondKind::Interface, n)?,
        ];
        if self.cut > 0.0 {
            let csr = neighbors::within(&self.sub, self.cut, keep);
            if self.iface_cut == 0.0 {
                // Fibers only: nearly every pair found is a crossover.
                fams[0].reserve(csr.partner.len());
            }
            let mut rows = [Vec::new(), Vec::new()];
            for (a, &i) in self.idx.iter().enumerate() {
                for &bj in csr.row(a) {
                    let j = self.idx[bj as usize];
                    if let Some((slot, e)) = self.entry(net, mats, spec, body_c, i, j) {
                        rows[slot].push(e);
                    }
                }
                for (f, row) in fams.iter_mut().zip(&mut rows) {
                    f.push_row(i, row)?;
                }
            }
        }
        Ok(fams.map(FamilyBuilder::finish))
    }

    /// The bond i–j of a found pair: a crossover (slot 0) between two
    /// fiber nodes closer than the crossover distance d, an interface
    /// (slot 1) otherwise when closer than the interface distance; c and s0
    /// the smaller of both bodies' times the kind's factors.
    fn entry(
        &self,
        net: &Network,
        mats: &NodeMaterials<'_>,
        spec: &BondsSpec,
        body_c: &[f64],
        i: usize,
        j: usize,
    ) -> Option<(usize, BondEntry)> {
        let pos = &net.nodes.position;
        let vol = &net.nodes.volume;
        let r0 = (pos[j] - pos[i]).norm();
        let (bi, bj) = (net.nodes.body[i] as usize, net.nodes.body[j] as usize);
        let both_fiber = kind_of(net, i) == BodyKind::Fiber && kind_of(net, j) == BodyKind::Fiber;
        let cmin = body_c[bi].min(body_c[bj]);
        let s0 = mats.pair_s0(i, j);
        if both_fiber {
            let d = spec.crossover_distance_nm.unwrap_or_else(|| {
                0.5 * (net.groups[net.bodies[bi].group as usize].diameter_nm
                    + net.groups[net.bodies[bj].group as usize].diameter_nm)
            });
            (r0 < d).then(|| {
                let e = BondEntry {
                    partner: j as u32,
                    r0,
                    len: r0.max(d),
                    coef: spec.crossover_stiffness_factor * cmin * vol[j],
                    s0: spec.crossover_stretch_factor * s0,
                };
                (0, e)
            })
        } else {
            (r0 < self.iface_cut).then(|| {
                let e = BondEntry {
                    partner: j as u32,
                    r0,
                    len: r0,
                    coef: spec.interface_stiffness_factor * cmin * vol[j],
                    s0: spec.interface_stretch_factor * s0,
                };
                (1, e)
            })
        }
    }
}
