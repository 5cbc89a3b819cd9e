//! The checks of single specs (seeds, bonds, run, boundaries, contact,
//! initial velocity) that [`super`]'s `Scene::validate` calls.

use super::*;

/// A normal seed distribution needs its standard deviations (and a finite
/// mean if given); a uniform one takes neither.
pub(super) fn check_seeds(i: usize, fam: &FamilySpec) -> Result<()> {
    let f = |k: &str| format!("families[{i}].{k}");
    match fam.seed_distribution {
        SeedDistribution::Normal => {
            let std = given(
                f("seed_std_nm"),
                fam.seed_std_nm,
                "seed_distribution = \"normal\" needs seed_std_nm",
            )?;
            for (k, s) in std.iter().enumerate() {
                nonneg(format!("families[{i}].seed_std_nm[{k}]"), *s)?;
            }
            if let Some(m) = &fam.seed_mean_nm {
                finite_vec(f("seed_mean_nm"), m)?;
            }
        }
        SeedDistribution::Uniform => {
            if fam.seed_std_nm.is_some() || fam.seed_mean_nm.is_some() {
                return Err(Error::invalid(
                    f("seed_distribution"),
                    "\"uniform\"",
                    "seed_mean_nm / seed_std_nm are only for seed_distribution = \"normal\"",
                ));
            }
        }
    }
    Ok(())
}

pub(super) fn check_bonds(b: &BondsSpec) -> Result<()> {
    positive("bonds.horizon_factor".into(), b.horizon_factor)?;
    // δ = horizon_factor × spacing: below 1 no fiber, tube or block node
    // reaches its nearest neighbour, so no body has bonds of its own (and
    // crossover and interface bonds, which take the smaller of the two
    // bodies' micromoduli, would have zero stiffness).
    if b.horizon_factor < 1.0 {
        return Err(Error::invalid(
            "bonds.horizon_factor",
            fmt_num(b.horizon_factor),
            "must be at least 1: the horizon (horizon_factor × node spacing) must reach the nearest neighbour, or no body forms bonds",
        ));
    }
    if let Some(d) = b.crossover_distance_nm {
        nonneg("bonds.crossover_distance_nm".into(), d)?;
    }
    nonneg(
        "bonds.crossover_stiffness_factor".into(),
        b.crossover_stiffness_factor,
    )?;
    let why = "must be zero or positive";
    not_negative(
        "bonds.crossover_stretch_factor".into(),
        b.crossover_stretch_factor,
        why,
    )?;
    nonneg(
        "bonds.interface_distance_nm".into(),
        b.interface_distance_nm,
    )?;
    nonneg(
        "bonds.interface_stiffness_factor".into(),
        b.interface_stiffness_factor,
    )?;
    not_negative(
        "bonds.interface_stretch_factor".into(),
        b.interface_stretch_factor,
        why,
    )?;
    if !b.critical_stretch_alpha.is_finite() {
        return Err(Error::invalid(
            "bonds.critical_stretch_alpha",
            fmt_num(b.critical_stretch_alpha),
            "must be finite",
        ));
    }
    Ok(())
}

/// `run.precision = "f32"` is refused: perinet computes bonds in f64
/// only.
pub(super) fn check_precision(r: &RunSpec) -> Result<()> {
    if r.precision == super::super::Precision::F32 {
        return Err(Error::invalid(
            "run.precision",
            "\"f32\"",
            "is not available: f32 was removed from perinet because it did not pay (its bond loop measured 0.95–1.13× the speed of f64's); remove the field or set \"f64\"",
        ));
    }
    Ok(())
}

/// Fewest bytes a node takes in a run, its bonds aside (the network's
/// position, volume, density and three indices, 52, and the solver's
/// state, forces and per-node tables): the node bound of
/// [`Scene::validate`] below the 32-bit one is half the machine's memory
/// at this many bytes a node.
pub const BYTES_PER_NODE: u64 = 200;

/// Most entries of `run.frames_ns`: each is a frame file.
pub const MAX_FRAMES: usize = 100_000;

pub(super) fn check_run(r: &RunSpec) -> Result<()> {
    if let (Some(steps), Some(d)) = (r.steps, r.duration_ns) {
        return Err(Error::invalid(
            "run.steps",
            steps,
            format!(
                "and run.duration_ns = {} are both set: give one (or --steps on the command line)",
                fmt_num(d)
            ),
        ));
    }
    if let Some(d) = r.duration_ns {
        nonneg("run.duration_ns".into(), d)?;
    }
    if let Some(dt) = r.dt_ns {
        positive("run.dt_ns".into(), dt)?;
    }
    if !(r.safety_factor > 0.0 && r.safety_factor <= 1.0) {
        return Err(Error::invalid(
            "run.safety_factor",
            fmt_num(r.safety_factor),
            "must be in (0, 1]",
        ));
    }
    nonzero(
        "run.energy_every".into(),
        r.energy_every,
        "must be at least 1",
    )?;
    check_frame_times(&r.frames_ns)?;
    if !r.dump && r.frame_format == FrameFormat::None && !r.frames_ns.is_empty() {
        return Err(Error::invalid(
            "run.frames_ns",
            format!("{:?}", r.frames_ns),
            "asks for frames, but run.frame_format = \"none\" writes no VTK file and run.dump = false no dump: set one of them",
        ));
    }
    if !r.dump && r.dump_every > 0 {
        return Err(Error::invalid(
            "run.dump_every",
            r.dump_every,
            "asks for dump frames, but run.dump = false writes no dump: set run.dump = true or run.dump_every = 0",
        ));
    }
    Ok(())
}

/// `run.frames_ns`: at most [`MAX_FRAMES`] times, each non-negative and
/// given once.
pub(super) fn check_frame_times(times: &[f64]) -> Result<()> {
    if times.len() > MAX_FRAMES {
        return Err(Error::invalid(
            "run.frames_ns",
            format!("({} times)", times.len()),
            format!("asks for more than {MAX_FRAMES} frames (a file each)"),
        ));
    }
    let mut seen = std::collections::HashMap::with_capacity(times.len());
    for (k, t) in times.iter().enumerate() {
        nonneg(format!("run.frames_ns[{k}]"), *t)?;
        if let Some(j) = seen.insert(t.to_bits(), k) {
            return Err(Error::invalid(
                format!("run.frames_ns[{k}]"),
                fmt_num(*t),
                format!("repeats run.frames_ns[{j}]: each time gives one frame"),
            ));
        }
    }
    Ok(())
}

/// A boundary's kind-specific values: a velocity condition's velocity, a
/// body force's force, each given (and finite) exactly for its kind.
pub(super) fn check_boundary_values(i: usize, bc: &BoundarySpec) -> Result<()> {
    let f = |k: &str| format!("boundary[{i}].{k}");
    use BoundaryKind as K;
    match bc.kind {
        K::Velocity => {
            let why = "kind = \"velocity\" needs velocity_nm_per_ns";
            let v = given(f("velocity_nm_per_ns"), bc.velocity_nm_per_ns, why)?;
            finite_vec(f("velocity_nm_per_ns"), &v)?;
        }
        K::BodyForce => {
            let why = "kind = \"body_force\" needs body_force";
            let v = given(f("body_force"), bc.body_force, why)?;
            finite_vec(f("body_force"), &v)?;
        }
        K::Fixed | K::Indenter => {}
    }
    bc.validate_indenter(&f("indenter"))?;
    if bc.kind != K::Velocity && bc.velocity_nm_per_ns.is_some() {
        return Err(Error::invalid(
            f("velocity_nm_per_ns"),
            format!("{:?}", bc.velocity_nm_per_ns),
            "only for kind = \"velocity\"",
        ));
    }
    if bc.kind != K::BodyForce && bc.body_force.is_some() {
        return Err(Error::invalid(
            f("body_force"),
            format!("{:?}", bc.body_force),
            "only for kind = \"body_force\"",
        ));
    }
    Ok(())
}

pub(super) fn check_contact(c: &ContactSpec) -> Result<()> {
    positive("contact.range_nm".into(), c.range_nm)?;
    nonneg("contact.skin_nm".into(), c.skin_nm)?;
    if let Some(l) = c.lattice_constant_nm {
        positive("contact.lattice_constant_nm".into(), l)?;
    }
    Ok(())
}

pub(super) fn check_initial_velocity(iv: &InitialVelocitySpec) -> Result<()> {
    if iv.axis > 2 {
        return Err(Error::invalid(
            "initial_velocity.axis",
            iv.axis,
            "must be 0 (x), 1 (y) or 2 (z)",
        ));
    }
    if !iv.from_nm.is_finite() {
        return Err(Error::invalid(
            "initial_velocity.from_nm",
            fmt_num(iv.from_nm),
            "must be finite",
        ));
    }
    if !iv.to_nm.is_finite() || iv.from_nm == iv.to_nm {
        return Err(Error::invalid(
            "initial_velocity.to_nm",
            fmt_num(iv.to_nm),
            format!(
                "must be finite and differ from from_nm = {}",
                fmt_num(iv.from_nm)
            ),
        ));
    }
    finite_vec("initial_velocity.velocity_from".into(), &iv.velocity_from)?;
    finite_vec("initial_velocity.velocity_to".into(), &iv.velocity_to)
}
