//! The force terms a scene asks for, and the one place where the scene's
//! `[contact]` and `[vdw]` tables become the physics layer's parameters
//! ([`ContactParams`], [`VdwParams`]): the terms never see a scene type.

use crate::base::error::{fmt_num, Result};
use crate::input::scene::{BendingSpec, ContactForm, ContactSpec, Scene, VdwPairSpec, VdwSpec};
use crate::model::Model;
use crate::physics::forces::{
    AlphaBondForce, BendingForce, BendingParams, BondForce, ContactForce, ContactParams, ForceTerm,
    VdwForce, VdwPairParams, VdwParams,
};

impl From<&ContactSpec> for ContactParams {
    fn from(spec: &ContactSpec) -> ContactParams {
        ContactParams {
            form: spec.form,
            range_nm: spec.range_nm,
            lattice_constant_nm: spec.lattice_constant_nm,
            skin_nm: spec.skin_nm,
        }
    }
}

impl From<&BendingSpec> for BendingParams {
    fn from(spec: &BendingSpec) -> BendingParams {
        BendingParams {
            modulus_gpa: spec.modulus_gpa,
        }
    }
}

impl From<&VdwPairSpec> for VdwPairParams {
    fn from(spec: &VdwPairSpec) -> VdwPairParams {
        VdwPairParams {
            materials: spec.materials.clone(),
            hamaker_aj: spec.hamaker_aj,
            epsilon_aj: spec.epsilon_aj,
            sigma_nm: spec.sigma_nm,
            cutoff_nm: spec.cutoff_nm,
        }
    }
}

impl From<&VdwSpec> for VdwParams {
    fn from(spec: &VdwSpec) -> VdwParams {
        VdwParams {
            hamaker_aj: spec.hamaker_aj,
            cutoff_factor: spec.cutoff_factor,
            shift: spec.shift,
            cap_factor: spec.cap_factor,
            same_body: spec.same_body,
            skin_nm: spec.skin_nm,
            pairs: spec.pairs.iter().map(VdwPairParams::from).collect(),
        }
    }
}

/// The pair terms' parameters of a scene, for the terms the scene turns
/// on.
#[derive(Clone, Debug, PartialEq)]
pub struct PairParams {
    /// Contact, when on.
    pub contact: Option<ContactParams>,
    /// Van der Waals, when on.
    pub vdw: Option<VdwParams>,
}

/// The one place where the scene's `[contact]` and `[vdw]` tables become
/// force parameters: the terms a run builds and the LAMMPS exports both
/// take them from here.
pub fn pair_params(scene: &Scene) -> PairParams {
    PairParams {
        contact: scene.contact.as_ref().map(ContactParams::from),
        vdw: scene.vdw.as_ref().map(VdwParams::from),
    }
}

/// The terms of `scene` on `model`, in evaluation order: bonds, then
/// fiber bending, contact and van der Waals when the scene turns them on. Only these are
/// built: a term that is off costs nothing (no list, no pass over the
/// nodes). Also says whether the run keeps the broken pairs' separation
/// history, which a term reads (the fiber form of contact, van der
/// Waals). Under
/// `run.break_rule = "bpm"` (validation against LAMMPS bpm/spring) the
/// pair terms come first, as LAMMPS computes pair styles before bonds, and
/// no history is kept: a broken pair feels the plain potentials from the
/// next evaluation on.
pub(super) fn build_terms(scene: &Scene, model: &Model) -> Result<(Vec<Box<dyn ForceTerm>>, bool)> {
    let PairParams { contact, vdw } = pair_params(scene);
    let bpm = scene.run.break_rule == crate::input::scene::BreakRule::Bpm;
    let track = (contact
        .as_ref()
        .is_some_and(|c| c.form == ContactForm::Fiber)
        || vdw.is_some())
        && !bpm;
    let mut terms: Vec<Box<dyn ForceTerm>> = vec![bond_term(scene)?];
    if let Some(b) = &scene.bending {
        // After the bonds, whose break log it reads.
        terms.push(Box::new(BendingForce::new(&b.into(), model)));
    }
    if let Some(c) = contact {
        let (field, reach) = match (c.form, c.lattice_constant_nm) {
            (ContactForm::Fiber, _) => ("contact.range_nm", fmt_num(c.range_nm)),
            (ContactForm::Lammps, Some(lc)) => ("contact.lattice_constant_nm", fmt_num(lc)),
            (ContactForm::Lammps, None) => (
                "contact.lattice_constant_nm",
                "(default: the spacing)".into(),
            ),
        };
        let value = format!("{reach} (skin_nm = {})", fmt_num(c.skin_nm));
        let t = ContactForce::new(c, model);
        bounded_list(model, &t, field, value)?;
        terms.push(Box::new(t));
    }
    if let Some(v) = vdw {
        let value = format!(
            "{} (skin_nm = {})",
            fmt_num(v.cutoff_factor),
            fmt_num(v.skin_nm)
        );
        let t = VdwForce::new(v, model);
        bounded_list(
            model,
            &t,
            "vdw.cutoff_factor (or a pair's cutoff_nm)",
            value,
        )?;
        terms.push(Box::new(t));
    }
    if bpm {
        terms.rotate_left(1);
    }
    Ok((terms, track))
}

/// Refuses a pair term whose neighbour list would be too large to
/// allocate ([`crate::model::bonds::check_pair_count`]), naming `field` =
/// `value`.
fn bounded_list(model: &Model, term: &dyn ForceTerm, field: &str, value: String) -> Result<()> {
    match term.pair_list() {
        Some(l) => crate::model::bonds::check_pair_count(
            &model.nodes.position,
            l.cutoff + l.skin,
            field,
            value,
        ),
        None => Ok(()),
    }
}

/// The bond term: [`BondForce`] with the fixed threshold when
/// `bonds.critical_stretch_alpha` is 0; else [`AlphaBondForce`], LAMMPS's
/// α rule, which keeps per-node stretch limits.
fn bond_term(scene: &Scene) -> Result<Box<dyn ForceTerm>> {
    let alpha = scene.bonds.critical_stretch_alpha;
    if alpha == 0.0 {
        return Ok(Box::new(BondForce));
    }
    Ok(Box::new(AlphaBondForce::new(alpha)))
}
