//! Statistics of a generated network (`stats.json`).

use super::{Body, BodyKind, Group, Nodes};
use crate::input::scene::DirectionMode;
use serde::Serialize;

/// Statistics of one group.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct FamilyStats {
    /// Group name.
    pub name: String,
    /// `fiber` or `cnt`.
    pub kind: BodyKind,
    /// Bodies in the group.
    pub fibers: usize,
    /// Nodes in the group.
    pub nodes: usize,
    /// Fibers that stopped early at the domain's edge.
    pub cut_short: usize,
    /// Fixed mode with the family's vector: mean cosine between segments
    /// and the preferred direction. Previous mode, or a direction drawn
    /// per fiber (`"isotropic_in_plane"`, `"isotropic"`): mean cosine
    /// between consecutive segments.
    pub mean_cosine: Option<f64>,
    /// The value Eq. (1) gives far from any boundary
    /// ([`expected_mean_cosine`]); the measured one differs where the
    /// domain rejects draws (higher in a thin slab, where rejected draws
    /// shrink σ' and straighten the fiber; lower where fibers turn at walls).
    pub expected_mean_cosine_unbounded: Option<f64>,
    /// Fiber volume of the group over the volume of its domain.
    pub volume_fraction: Option<f64>,
    /// Volume of the group's domain, nm³.
    pub domain_volume_nm3: Option<f64>,
}

/// Statistics of the whole network.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Stats {
    /// Number of nodes.
    pub nodes: usize,
    /// Number of fibers (not counting CNTs).
    pub fibers: usize,
    /// Number of CNTs.
    pub cnts: usize,
    /// Shortest fiber segment, nm.
    pub segment_length_min_nm: Option<f64>,
    /// Longest fiber segment, nm.
    pub segment_length_max_nm: Option<f64>,
    /// Fibers with fewer nodes than asked.
    pub fibers_cut_short: usize,
    /// Total fiber volume, nm³.
    pub fiber_volume_nm3: f64,
    /// Fiber volume over the scene domain's volume.
    pub volume_fraction: Option<f64>,
    /// Per group.
    pub families: Vec<FamilyStats>,
}

impl Stats {
    /// Computes the statistics. `domain_volumes[g]` is the domain volume of
    /// fiber family `g`.
    pub fn compute(
        nodes: &Nodes,
        bodies: &[Body],
        groups: &[Group],
        domain_volumes: &[f64],
        scene_domain_volume: Option<f64>,
    ) -> Stats {
        let mut seg_min = f64::INFINITY;
        let mut seg_max = f64::NEG_INFINITY;
        let mut fam = Vec::new();
        let mut fiber_volume = 0.0;
        for (gi, g) in groups.iter().enumerate() {
            let members: Vec<&Body> = bodies.iter().filter(|b| b.group as usize == gi).collect();
            let n_nodes: usize = members.iter().map(|b| b.len).sum();
            let vol: f64 = members
                .iter()
                .flat_map(|b| b.range())
                .map(|i| nodes.volume[i])
                .sum();
            let (mut cos_sum, mut cos_n) = (0.0, 0usize);
            if g.kind == BodyKind::Fiber {
                fiber_volume += vol;
                for b in &members {
                    let p = &nodes.position[b.range()];
                    fiber_segments(p, g, (&mut seg_min, &mut seg_max), &mut cos_sum, &mut cos_n);
                }
            }
            let dv = domain_volumes.get(gi).copied();
            fam.push(FamilyStats {
                name: g.name.clone(),
                kind: g.kind,
                fibers: members.len(),
                nodes: n_nodes,
                cut_short: members.iter().filter(|b| b.cut_short).count(),
                mean_cosine: (cos_n > 0).then(|| cos_sum / cos_n as f64),
                expected_mean_cosine_unbounded: g.sigma.map(expected_mean_cosine),
                volume_fraction: dv.map(|d| vol / d),
                domain_volume_nm3: dv,
            });
        }
        Stats {
            nodes: nodes.len(),
            fibers: bodies.iter().filter(|b| b.kind == BodyKind::Fiber).count(),
            cnts: bodies.iter().filter(|b| b.kind == BodyKind::Cnt).count(),
            segment_length_min_nm: seg_min.is_finite().then_some(seg_min),
            segment_length_max_nm: seg_max.is_finite().then_some(seg_max),
            fibers_cut_short: bodies.iter().filter(|b| b.cut_short).count(),
            fiber_volume_nm3: fiber_volume,
            volume_fraction: scene_domain_volume.map(|v| fiber_volume / v),
            families: fam,
        }
    }
}

/// Folds one fiber's segments (between its points `p`) into the shortest
/// and longest segment `seg` and the cosine sum and count: against the
/// family's fixed direction, else between consecutive segments.
fn fiber_segments(
    p: &[crate::base::geometry::Vec3],
    g: &Group,
    seg: (&mut f64, &mut f64),
    cos_sum: &mut f64,
    cos_n: &mut usize,
) {
    let segs: Vec<_> = p.windows(2).map(|w| w[1] - w[0]).collect();
    for s in &segs {
        let l = s.norm();
        *seg.0 = seg.0.min(l);
        *seg.1 = seg.1.max(l);
    }
    match (g.direction_mode, g.direction) {
        (Some(DirectionMode::Fixed), Some(d)) => {
            for s in &segs {
                *cos_sum += s.dot(&d) / s.norm();
                *cos_n += 1;
            }
        }
        _ => {
            for w in segs.windows(2) {
                *cos_sum += w[0].dot(&w[1]) / (w[0].norm() * w[1].norm());
                *cos_n += 1;
            }
        }
    }
}

/// Mean cosine between d_new of Eq. (1) and d, for u = d + σ r with r a
/// 3-D standard normal and |d| = 1, far from any boundary.
///
/// Derivation: in spherical coordinates about d (ρ = |u|, θ the angle),
/// the density of u is ∝ exp(−(ρ² − 2ρ cos θ + 1)/(2σ²)). Integrating
/// over θ with a = ρ/σ²: ∫₋₁¹ e^{at} dt = 2 sinh a / a and
/// ∫₋₁¹ t e^{at} dt = 2(a cosh a − sinh a)/a², so
/// E[cos θ] = ∫ρ² e^{−ρ²/2σ²}(a cosh a − sinh a)/a² dρ / ∫ρ² e^{−ρ²/2σ²} sinh a / a dρ.
/// Both integrands are multiplied by e^{−a}·e^{−1/2σ²} (which cancels) to
/// keep them finite, then integrated by Simpson's rule on [0, 1 + 12σ].
pub fn expected_mean_cosine(sigma: f64) -> f64 {
    if sigma <= 0.0 {
        return 1.0;
    }
    let s2 = sigma * sigma;
    let top = 1.0 + 12.0 * sigma;
    let n = 20_000; // even
    let h = top / n as f64;
    let (mut num, mut den) = (0.0, 0.0);
    for i in 0..=n {
        let rho = i as f64 * h;
        let w = if i == 0 || i == n {
            1.0
        } else if i % 2 == 1 {
            4.0
        } else {
            2.0
        };
        let a = rho / s2;
        let g = rho * rho * (-(rho - 1.0) * (rho - 1.0) / (2.0 * s2)).exp();
        // e^{−a} sinh a / a and e^{−a}(a cosh a − sinh a)/a², with series
        // near a = 0 (sinh a/a → 1, (a cosh a − sinh a)/a² → a/3).
        let (f0, f1) = if a < 1e-4 {
            ((-a).exp() * (1.0 + a * a / 6.0), (-a).exp() * (a / 3.0))
        } else {
            let em = (-2.0 * a).exp();
            let sh = 0.5 * (1.0 - em); // e^{−a} sinh a
            let ch = 0.5 * (1.0 + em); // e^{−a} cosh a
            (sh / a, (a * ch - sh) / (a * a))
        };
        num += w * g * f1;
        den += w * g * f0;
    }
    num / den
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn expected_cosine_limits() {
        assert_eq!(expected_mean_cosine(0.0), 1.0);
        // Small σ: E[cos] ≈ 1 − σ² (two transverse components of variance σ²).
        let s: f64 = 0.01;
        assert!((expected_mean_cosine(s) - (1.0 - s * s)).abs() < 1e-6);
        // Decreasing in σ, and towards 0 (isotropic) for large σ.
        let mut last = 1.0;
        for k in 1..40 {
            let v = expected_mean_cosine(k as f64 * 0.1);
            assert!(v < last);
            last = v;
        }
        assert!(expected_mean_cosine(50.0) < 0.02);
    }
}
