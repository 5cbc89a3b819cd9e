//! Fiber families: their regions, the seed points and the parallel growth
//! of their fibers, one random stream per fiber.

use super::{
    grow_fiber, material_of, BodyKind, FiberGrowth, FiberParams, Group, MeanDirection, NodeProps,
    Parts,
};
use crate::base::error::{Error, Result};
use crate::base::geometry::{Region, Vec3};
use crate::input::scene::{FamilyDirection, FamilySpec, Scene, SeedDistribution};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

/// Seed of the random stream of fiber `fiber` of family `family`: every
/// fiber has its own ChaCha8 stream, so results do not depend on threads.
pub fn fiber_rng(seed: u64, family: usize, fiber: usize) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(((family as u64) << 32) | fiber as u64);
    rng
}

/// Regions of one family, built and checked.
struct FamilyRegions {
    domain: Box<dyn Region>,
    domain_volume: f64,
    seed: Box<dyn Region>,
}

/// The domain and seed region of family `i`, built; a seed region outside
/// the domain, or more fiber volume than the domain holds, is an error.
fn family_regions(scene: &Scene, i: usize, fam: &FamilySpec) -> Result<FamilyRegions> {
    let (domain_spec, domain_field) = match &fam.domain {
        Some(d) => (d, format!("families[{i}].domain")),
        None => (
            scene.domain.as_ref().expect("validated: a domain exists"),
            "domain".to_string(),
        ),
    };
    let (domain, dv) = domain_spec.build_nonempty(&domain_field)?;
    let seed_field = format!("families[{i}].seed_region");
    let (seed, _) = fam.seed_region.build_nonempty(&seed_field)?;
    // The seed region must overlap the domain: probe it with a fixed stream.
    let mut rng = fiber_rng(scene.seed, i, u32::MAX as usize);
    let overlaps = (0..4096).any(|_| {
        seed.sample_uniform(&mut rng)
            .is_some_and(|p| domain.contains(&p))
    });
    if !overlaps {
        return Err(Error::invalid(
            seed_field,
            format!("{:?}", fam.seed_region),
            format!(
                "lies outside the family's domain (`{domain_field}`): no seed point can be placed"
            ),
        ));
    }
    // More fibers than fit: their volume would exceed the domain's.
    let area = std::f64::consts::PI * fam.diameter_nm * fam.diameter_nm / 4.0;
    let fiber_volume = fam.count as f64 * fam.nodes_per_fiber as f64 * area * fam.spacing_nm;
    if fiber_volume > dv {
        return Err(Error::invalid(
            format!("families[{i}].count"),
            fam.count,
            format!(
                "{} fibers of {} nodes ({fiber_volume:.4e} nm³ of fiber) do not fit in the domain ({dv:.4e} nm³)",
                fam.count, fam.nodes_per_fiber
            ),
        ));
    }
    Ok(FamilyRegions {
        domain,
        domain_volume: dv,
        seed,
    })
}

/// Grows every fiber family (one group each); returns each family's domain
/// volume.
pub(super) fn place_families(scene: &Scene, parts: &mut Parts) -> Result<Vec<f64>> {
    let mut domain_volumes = Vec::new();
    for (fi, fam) in scene.families.iter().enumerate() {
        let regions = family_regions(scene, fi, fam)?;
        let (material, rho) = material_of(scene, &fam.material);
        let mean = mean_direction(fam);
        let direction = match mean {
            MeanDirection::Family(d) => d,
            _ => None, // each fiber has its own
        };
        let grown = grow_family(scene, fi, fam, &regions, mean);
        let area = std::f64::consts::PI * fam.diameter_nm * fam.diameter_nm / 4.0;
        // Node volume: cross-section times the node's share of fiber length,
        // A·δ (each node stands for one segment length).
        let props = NodeProps {
            material,
            volume: area * fam.spacing_nm,
            density: rho,
        };
        let group = parts.next_group();
        for g in grown {
            let g = g?;
            parts.push_body(BodyKind::Fiber, group, props, g.points, g.cut_short);
        }
        parts.groups.push(Group {
            name: fam.name.clone(),
            kind: BodyKind::Fiber,
            material,
            spacing_nm: fam.spacing_nm,
            diameter_nm: fam.diameter_nm,
            direction,
            direction_mode: Some(fam.direction_mode),
            sigma: Some(fam.sigma),
            nodes_per_ring: None,
            thickness_nm: fam.diameter_nm,
        });
        domain_volumes.push(regions.domain_volume);
    }
    Ok(domain_volumes)
}

/// The fibers of family `fi`, grown in parallel, each from its own seed
/// point on its own random stream ([`fiber_rng`]); a fiber whose seed
/// cannot be placed is an error naming the family.
fn grow_family(
    scene: &Scene,
    fi: usize,
    fam: &FamilySpec,
    regions: &FamilyRegions,
    mean: MeanDirection,
) -> Vec<Result<FiberGrowth>> {
    let params = FiberParams {
        nodes: fam.nodes_per_fiber,
        spacing: fam.spacing_nm,
        sigma: fam.sigma,
        beta: fam.beta,
        max_attempts: fam.max_attempts,
        mode: fam.direction_mode,
        when_blocked: fam.when_blocked,
        direction: None, // per fiber, below
    };
    let seed_mean = fam
        .seed_mean_nm
        .map(|m| Vec3::new(m[0], m[1], m[2]))
        .unwrap_or_else(|| regions.seed.bounding_box().center());
    let seed_std = fam
        .seed_std_nm
        .map(|s| Vec3::new(s[0], s[1], s[2]))
        .unwrap_or_else(Vec3::zeros);
    (0..fam.count)
        .into_par_iter()
        .map(|k| {
            let mut rng = fiber_rng(scene.seed, fi, k);
            let seed_point = draw_seed(regions, fam.seed_distribution, &seed_mean, &seed_std, &mut rng)
                .ok_or_else(|| {
                    Error::Generation(format!(
                        "family `{}` fiber {k}: no seed point inside both `families[{fi}].seed_region` and the domain after {} draws",
                        fam.name,
                        crate::base::geometry::MAX_SAMPLE_TRIES
                    ))
                })?;
            // The fiber's own d after its seed (a family's vector: no draw).
            let params = FiberParams { direction: mean.draw(&mut rng), ..params.clone() };
            Ok(grow_fiber(&params, seed_point, regions.domain.as_ref(), &mut rng))
        })
        .collect()
}

/// How the fibers of `fam` get their preferred direction: the family's
/// unit vector, or drawn per fiber in the plane normal to `plane_normal`
/// (default z) or on the sphere.
fn mean_direction(fam: &FamilySpec) -> MeanDirection {
    let v = |d: [f64; 3]| Vec3::new(d[0], d[1], d[2]);
    match fam.direction {
        Some(FamilyDirection::Vector(d)) => MeanDirection::Family(Some(v(d).normalize())),
        None => MeanDirection::Family(None),
        Some(FamilyDirection::IsotropicInPlane) => {
            MeanDirection::in_plane(fam.plane_normal.map(v).unwrap_or_else(Vec3::z))
        }
        Some(FamilyDirection::Isotropic) => MeanDirection::Sphere,
    }
}

/// A seed point of the family's distribution inside its domain, within
/// [`crate::base::geometry::MAX_SAMPLE_TRIES`] draws.
fn draw_seed(
    regions: &FamilyRegions,
    dist: SeedDistribution,
    mean: &Vec3,
    std: &Vec3,
    rng: &mut ChaCha8Rng,
) -> Option<Vec3> {
    for _ in 0..crate::base::geometry::MAX_SAMPLE_TRIES {
        let p = match dist {
            SeedDistribution::Uniform => regions.seed.sample_uniform(rng)?,
            SeedDistribution::Normal => regions.seed.sample_normal(mean, std, rng)?,
        };
        if regions.domain.contains(&p) {
            return Some(p);
        }
    }
    None
}
