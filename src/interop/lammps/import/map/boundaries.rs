//! The deck's fixes and velocities as the scene's boundaries: held groups
//! (`fix setforce 0 0 0`) and indenters (`fix indent`) on regions that
//! select exactly their atoms, and the free atoms' velocities as
//! `[initial_velocity]`.

use super::{arr, Mapper, Why};
use crate::base::units::{LammpsUnits, Quantity};
use crate::interop::lammps::import::deck::{self, other_axes, Atom, Deck, FixKind, IndentFix};
use crate::interop::lammps::import::expr;
use std::collections::BTreeSet;
use std::fmt::Write as _;

impl Mapper<'_> {
    /// Held groups (setforce 0 0 0) and indenters.
    pub(super) fn boundaries(&mut self) -> Why {
        let d = self.deck;
        let (dt, u) = (self.deck_dt, self.units);
        // The atoms a setforce before the current fix holds.
        let mut held = vec![false; d.atoms.len()];
        for f in &d.fixes {
            let atoms = d.group_atoms(&f.group)?;
            if atoms.is_empty() {
                return Err(format!(
                    "fix {} (line {}): group `{}` has no atoms",
                    f.id, f.line, f.group
                ));
            }
            match &f.kind {
                FixKind::SetForce => {
                    let v = d.atoms[atoms[0]].vel;
                    if atoms.iter().any(|&i| d.atoms[i].vel != v) {
                        return Err(format!(
                            "fix {} (line {}): the held group `{}` has different velocities",
                            f.id, f.line, f.group
                        ));
                    }
                    let kind = if v == [0.0; 3] { "fixed" } else { "velocity" };
                    for &i in &atoms {
                        held[i] = true;
                    }
                    let region = exact_region(d, &atoms)?;
                    let _ = writeln!(self.toml, "\n# fix {} {} setforce 0 0 0 (line {})\n[[boundary]]\nname = {:?}\nkind = \"{kind}\"\nregion = {region}", f.id, f.group, f.line, f.id);
                    if kind == "velocity" {
                        let _ = writeln!(self.toml, "velocity_nm_per_ns = {}", arr(&v));
                    }
                }
                FixKind::Indent(ind) => {
                    if atoms.iter().any(|&i| held[i]) {
                        return Err(format!("fix {} (line {}): a setforce before it holds some of its atoms (LAMMPS then adds the indenter's force after zeroing; perinet zeroes last)", f.id, f.line));
                    }
                    let table = indenter_table(ind, (dt, u), &d.equal_vars)
                        .map_err(|e| format!("fix {} (line {}): {e}", f.id, f.line))?;
                    let region = exact_region(d, &atoms)?;
                    let _ = writeln!(self.toml, "\n# fix {} {} indent (line {})\n[[boundary]]\nname = {:?}\nkind = \"indenter\"\nregion = {region}\nindenter = {table}", f.id, f.group, f.line, f.id);
                }
                FixKind::Nve | FixKind::MoleculeIds => {}
            }
        }
        Ok(())
    }

    /// `[initial_velocity]` for the atoms no setforce holds.
    pub(super) fn initial_velocity(&mut self) -> Why {
        let d = self.deck;
        let mut held = vec![false; d.atoms.len()];
        for f in d.fixes.iter().filter(|f| f.kind == FixKind::SetForce) {
            for i in d.group_atoms(&f.group)? {
                held[i] = true;
            }
        }
        let free: Vec<&Atom> = d
            .atoms
            .iter()
            .zip(&held)
            .filter(|(_, h)| !**h)
            .map(|(a, _)| a)
            .collect();
        if free.iter().all(|a| a.vel == [0.0; 3]) {
            return Ok(());
        }
        let spec = ramp_of(&free).ok_or(
            "the initial velocities are not a ramp along one axis (perinet's [initial_velocity])",
        )?;
        let _ = writeln!(
            self.toml,
            "\n[initial_velocity]\naxis = {}\nfrom_nm = {:?}\nto_nm = {:?}\nvelocity_from = {}\nvelocity_to = {}",
            spec.0, spec.1, spec.2, arr(&spec.3), arr(&spec.4)
        );
        Ok(())
    }
}

/// A coordinate of an indenter in the deck's units: a number (× scale)
/// or `v_name` linear in time; (value at t = 0, velocity).
fn coordinate(
    s: &str,
    scale: f64,
    dt: f64,
    vars: &std::collections::BTreeMap<String, String>,
) -> std::result::Result<(f64, f64), String> {
    if let Some(v) = s.strip_prefix("v_") {
        let f = vars
            .get(v)
            .ok_or(format!("no equal-style variable `{v}`"))?;
        return expr::linear_in_time(f, dt, vars);
    }
    let x: f64 = s
        .parse()
        .map_err(|_| format!("`{s}` is not a number or v_name"))?;
    Ok((x * scale, 0.0))
}

/// The `indenter = { ... }` table of a fix indent, in perinet's units:
/// the deck's numbers (time step `dt` and variables in its system `u`)
/// converted with [`LammpsUnits::from_deck`]. K (force density per
/// length², LAMMPS src/fix_indent.cpp: F = K (r − R)²) is a force density
/// times (deck lengths per nm)².
fn indenter_table(
    ind: &IndentFix,
    (dt, u): (f64, LammpsUnits),
    vars: &std::collections::BTreeMap<String, String>,
) -> std::result::Result<String, String> {
    let per_nm = u.per_perinet(Quantity::Length);
    let k = u.from_deck(Quantity::ForceDensity, ind.k * per_nm * per_nm);
    let c = |s: &str| {
        coordinate(s, ind.scale, dt, vars).map(|(x, v)| {
            (
                u.from_deck(Quantity::Length, x),
                u.from_deck(Quantity::Velocity, v),
            )
        })
    };
    let side = if ind.inside { "in" } else { "out" };
    let a = &ind.args;
    match ind.style.as_str() {
        "sphere" => sphere_table(k, side, a, &c),
        "cylinder" => cylinder_table(k, side, a, &c),
        _ => plane_table(k, a, &c),
    }
}

/// An indenter's coordinate of the deck as perinet's position (nm) and
/// velocity (nm/ns).
type Coordinate<'a> = dyn Fn(&str) -> std::result::Result<(f64, f64), String> + 'a;

/// An indenter's radius `s`: a coordinate that does not change in time.
fn radius(c: &Coordinate<'_>, s: &str) -> std::result::Result<f64, String> {
    match c(s)? {
        (r, 0.0) => Ok(r),
        _ => Err("a radius that changes in time is not imported".into()),
    }
}

/// A sphere indenter's table: `x y z R` in `a`.
fn sphere_table(
    k: f64,
    side: &str,
    a: &[String],
    c: &Coordinate<'_>,
) -> std::result::Result<String, String> {
    let (x, y, z) = (c(&a[0])?, c(&a[1])?, c(&a[2])?);
    Ok(format!(
        "{{ shape = \"sphere\", k_nn_per_nm5 = {k:?}, radius_nm = {:?}, centre_nm = {}, velocity_nm_per_ns = {}, side = \"{side}\" }}",
        radius(c, &a[3])?,
        arr(&[x.0, y.0, z.0]),
        arr(&[x.1, y.1, z.1])
    ))
}

/// A cylinder indenter's table: `dim c1 c2 R` in `a`.
fn cylinder_table(
    k: f64,
    side: &str,
    a: &[String],
    c: &Coordinate<'_>,
) -> std::result::Result<String, String> {
    let axis = deck::axis_of(&a[0])?;
    let (p, q) = other_axes(axis);
    let (c1, c2) = (c(&a[1])?, c(&a[2])?);
    let (mut at, mut v) = ([0.0; 3], [0.0; 3]);
    (at[p], at[q], v[p], v[q]) = (c1.0, c2.0, c1.1, c2.1);
    Ok(format!(
        "{{ shape = \"cylinder\", k_nn_per_nm5 = {k:?}, axis = \"{}\", radius_nm = {:?}, centre_nm = {}, velocity_nm_per_ns = {}, side = \"{side}\" }}",
        a[0],
        radius(c, &a[3])?,
        arr(&at),
        arr(&v)
    ))
}

/// A plane indenter's table: `dim plane lo|hi` in `a`.
fn plane_table(k: f64, a: &[String], c: &Coordinate<'_>) -> std::result::Result<String, String> {
    let axis = deck::axis_of(&a[0])?;
    let (pos, vel) = c(&a[1])?;
    let mut v = [0.0; 3];
    v[axis] = vel;
    if a[2] != "lo" && a[2] != "hi" {
        return Err(format!("plane side `{}` is not lo or hi", a[2]));
    }
    Ok(format!(
        "{{ shape = \"plane\", k_nn_per_nm5 = {k:?}, axis = \"{}\", position_nm = {pos:?}, velocity_nm_per_ns = {}, side = \"{}\" }}",
        a[0],
        arr(&v),
        a[2]
    ))
}

/// A region (TOML inline table) whose reference positions are exactly the
/// atoms `sel`: their bounding box padded by 1e-3 of the smallest gap to
/// another atom's coordinate, or, if that box holds other atoms, a union
/// of a small box per atom.
fn exact_region(d: &Deck, sel: &[usize]) -> std::result::Result<String, String> {
    let inside: BTreeSet<usize> = sel.iter().copied().collect();
    if inside.is_empty() {
        return Err("a group without atoms".into());
    }
    let pad = 1e-3 * d.lattice.min(1.0);
    let boxed = |lo: [f64; 3], hi: [f64; 3]| {
        let l = [lo[0] - pad, lo[1] - pad, lo[2] - pad];
        let h = [hi[0] + pad, hi[1] + pad, hi[2] + pad];
        (
            l,
            h,
            format!(
                "{{ shape = \"box\", min_nm = {}, max_nm = {} }}",
                arr(&l),
                arr(&h)
            ),
        )
    };
    let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    for &i in sel {
        for k in 0..3 {
            lo[k] = lo[k].min(d.atoms[i].pos[k]);
            hi[k] = hi[k].max(d.atoms[i].pos[k]);
        }
    }
    let (l, h, text) = boxed(lo, hi);
    let within =
        |p: &[f64; 3], l: &[f64; 3], h: &[f64; 3]| (0..3).all(|k| p[k] >= l[k] && p[k] <= h[k]);
    let exact = (0..d.atoms.len()).all(|i| within(&d.atoms[i].pos, &l, &h) == inside.contains(&i));
    if exact {
        return Ok(text);
    }
    let boxes: Vec<String> = sel
        .iter()
        .map(|&i| boxed(d.atoms[i].pos, d.atoms[i].pos).2)
        .collect();
    Ok(format!(
        "{{ shape = \"union\", of = [{}] }}",
        boxes.join(", ")
    ))
}

/// perinet's ramp (axis, from, to, velocity from, velocity to) that gives
/// every atom its velocity (to 1e-14 relative): a uniform velocity, or two
/// velocities on two sides of a plane, or a LAMMPS `velocity ramp` along
/// one axis.
type Ramp = (usize, f64, f64, [f64; 3], [f64; 3]);

fn ramp_of(atoms: &[&Atom]) -> Option<Ramp> {
    let fits = |r: &Ramp| {
        atoms.iter().all(|a| {
            let t = ((a.pos[r.0] - r.1) / (r.2 - r.1)).clamp(0.0, 1.0);
            (0..3).all(|k| {
                let v = r.3[k] + (r.4[k] - r.3[k]) * t;
                (v - a.vel[k]).abs() <= 1e-14 * a.vel[k].abs().max(1.0)
            })
        })
    };
    let v0 = atoms[0].vel;
    if atoms.iter().all(|a| a.vel == v0) {
        return Some((0, 0.0, 1.0, v0, v0));
    }
    let mut cands: Vec<Ramp> = Vec::new();
    for axis in 0..3 {
        let lo = atoms
            .iter()
            .copied()
            .min_by(|a, b| a.pos[axis].total_cmp(&b.pos[axis]))?;
        let hi = atoms
            .iter()
            .copied()
            .max_by(|a, b| a.pos[axis].total_cmp(&b.pos[axis]))?;
        // A linear ramp between the extreme atoms.
        cands.push((axis, lo.pos[axis], hi.pos[axis], lo.vel, hi.vel));
        // Two velocities split by a gap along the axis.
        let va = lo.vel;
        let last_a = atoms
            .iter()
            .filter(|a| a.vel == va)
            .map(|a| a.pos[axis])
            .fold(f64::NEG_INFINITY, f64::max);
        let first_b = atoms
            .iter()
            .filter(|a| a.vel != va)
            .map(|a| a.pos[axis])
            .fold(f64::INFINITY, f64::min);
        if last_a < first_b {
            let gap = first_b - last_a;
            cands.push((axis, last_a + 0.25 * gap, first_b - 0.25 * gap, va, hi.vel));
        }
        cands.extend(ramp_through_interior(atoms, axis, lo.vel, hi.vel));
    }
    cands.into_iter().filter(|r| r.2 > r.1).find(fits)
}

/// A ramp along `axis` from `va` to `vb` whose ends lie between atoms
/// (atoms beyond them clamped, as perinet's and LAMMPS's ramps clamp):
/// its ends from the two atoms farthest apart whose velocity is strictly
/// between va and vb, t = (v − va)/(vb − va) on the component that
/// changes most.
fn ramp_through_interior(atoms: &[&Atom], axis: usize, va: [f64; 3], vb: [f64; 3]) -> Option<Ramp> {
    let c = (0..3).max_by(|&i, &j| (vb[i] - va[i]).abs().total_cmp(&(vb[j] - va[j]).abs()))?;
    let span = vb[c] - va[c];
    if span == 0.0 {
        return None;
    }
    let t = |a: &Atom| (a.vel[c] - va[c]) / span;
    let inner: Vec<&&Atom> = atoms.iter().filter(|a| t(a) > 0.0 && t(a) < 1.0).collect();
    let p = inner
        .iter()
        .min_by(|a, b| a.pos[axis].total_cmp(&b.pos[axis]))?;
    let q = inner
        .iter()
        .max_by(|a, b| a.pos[axis].total_cmp(&b.pos[axis]))?;
    let (t1, t2) = (t(p), t(q));
    if t2 == t1 {
        return None;
    }
    let len = (q.pos[axis] - p.pos[axis]) / (t2 - t1);
    let from = p.pos[axis] - t1 * len;
    Some((axis, from, from + len, va, vb))
}
