//! The energy ledger: a step's energies ([`Energies`], a row of
//! `energy.csv`), the blow-up bounds a row is held to, and the booking of
//! the energy that breaking bonds carry off and switching pair terms bring
//! in, so that H = total − external work + broken − switched stays flat up
//! to integration error.

use super::state;
use super::Simulation;
use crate::base::geometry::Vec3;
use crate::input::scene::BreakRule;
use crate::physics::forces::{EnergySlot, ForceTerm};

/// Energies and counters at one step (a row of `energy.csv`).
#[derive(Clone, Debug, PartialEq)]
pub struct Energies {
    /// Step.
    pub step: u64,
    /// Time, ns.
    pub time: f64,
    /// Time step in force, ns.
    pub dt: f64,
    /// Kinetic energy Σ ½ ρ V |v|², aJ.
    pub kinetic: f64,
    /// Bond strain energy, aJ.
    pub strain: f64,
    /// Energies of the other force terms (name, aJ), in term order.
    pub terms: Vec<(&'static str, f64)>,
    /// kinetic + strain + other terms, aJ.
    pub total: f64,
    /// External work, aJ.
    pub external_work: f64,
    /// Energy carried off by broken bonds, aJ (cumulative).
    pub broken_energy: f64,
    /// Energy pair terms gained when they switched on, aJ (cumulative).
    pub switched_energy: f64,
    /// Energy the broken bonds would carry off breaking exactly at s0, aJ
    /// (cumulative); `broken_energy − critical_energy` is the energy the
    /// discrete breaks added, an error of first order in Δt.
    pub critical_energy: f64,
    /// The ledger's drift: H − H(step 0) with H = total − external_work +
    /// broken_energy − switched_energy, aJ; zero up to integration error.
    pub residual: f64,
    /// Broken bonds (each counted once).
    pub broken_bonds: usize,
    /// Largest node damage.
    pub damage_max: f64,
    /// Mean node damage.
    pub damage_mean: f64,
    /// Nodes with damage above zero.
    pub damaged_nodes: usize,
    /// Reaction force on each constraint (the force that holds it), nN.
    pub reactions: Vec<Vec3>,
}

impl Energies {
    /// The first value of the row that is not finite, as (its
    /// `energy.csv` column, the value): such a row is never written.
    pub fn non_finite(&self) -> Option<(String, f64)> {
        let mut cols: Vec<(String, f64)> = vec![
            ("time".into(), self.time),
            ("kinetic".into(), self.kinetic),
            ("strain".into(), self.strain),
        ];
        cols.extend(self.terms.iter().map(|(n, v)| (n.to_string(), *v)));
        cols.extend([
            ("total".into(), self.total),
            ("external_work".into(), self.external_work),
            ("broken_energy".into(), self.broken_energy),
            ("critical_energy".into(), self.critical_energy),
            ("switched_energy".into(), self.switched_energy),
            ("residual".into(), self.residual),
            ("dt".into(), self.dt),
            ("damage_max".into(), self.damage_max),
            ("damage_mean".into(), self.damage_mean),
        ]);
        for (k, f) in self.reactions.iter().enumerate() {
            for (ax, v) in ["x", "y", "z"].iter().zip(f.iter()) {
                cols.push((format!("reaction {k} f{ax}"), *v));
            }
        }
        cols.into_iter().find(|(_, v)| !v.is_finite())
    }

    /// The most kinetic energy the row can hold if its ledger holds, aJ:
    /// |H(0)| + |external_work| + |switched_energy| + Σ |pair term
    /// energies|. With H = total − external_work + broken_energy −
    /// switched_energy = H(0) (a residual of zero), kinetic = H(0) +
    /// external_work + switched_energy − strain − Σ pair terms −
    /// broken_energy, and strain ≥ 0, broken_energy ≥ 0. H(0) = H −
    /// residual is read off the row itself (it needs no state, and is the
    /// same after a resume).
    pub fn energy_budget(&self) -> f64 {
        let h0 = self.total - self.external_work + self.broken_energy
            - self.switched_energy
            - self.residual;
        let pairs: f64 = self.terms.iter().map(|t| t.1.abs()).sum();
        h0.abs() + self.external_work.abs() + self.switched_energy.abs() + pairs
    }

    /// Why the row shows a run that blew up, or `None`: its kinetic energy
    /// is above [`BLOW_UP_KINETIC`] × [`Energies::energy_budget`] (energy
    /// from nowhere), or its |residual| is above [`BLOW_UP_RESIDUAL`] × the
    /// largest energy in play (the budget, `max_kinetic` — the largest
    /// kinetic energy of the run's rows so far, aJ —, this row's kinetic
    /// and strain energies). `perinet run` stops such a run as unstable
    /// (see [`BLOW_UP_RESIDUAL`] for the bounds' justification).
    pub fn blow_up(&self, max_kinetic: f64) -> Option<String> {
        let budget = self.energy_budget();
        if self.kinetic > BLOW_UP_KINETIC * budget {
            return Some(format!(
                "the kinetic energy {:.3e} aJ is {:.3e} times the {:.3e} aJ a run whose energy ledger holds can have (initial energy, external work, pair terms; above {BLOW_UP_KINETIC:e} times is energy from nowhere); ledger residual {:.3e} aJ",
                self.kinetic,
                self.kinetic / budget,
                budget,
                self.residual
            ));
        }
        let scale = budget.max(max_kinetic).max(self.kinetic).max(self.strain);
        if self.residual.abs() > BLOW_UP_RESIDUAL * scale {
            return Some(format!(
                "the energy ledger residual {:.3e} aJ is {:.3e} times the largest energy in play, {:.3e} aJ (kinetic energy so far, strain, pair terms, external and initial energy; the bound is {BLOW_UP_RESIDUAL:e} times)",
                self.residual,
                self.residual.abs() / scale,
                scale
            ));
        }
        None
    }
}

/// The ledger's blow-up bound on the residual: a row whose |residual| is
/// above this many times the largest energy in play stops the run as
/// unstable ([`Energies::blow_up`]). A run the ledger trusts keeps
/// |residual| within [`crate::io::run::LEDGER_WARN`] (1 %) of its largest
/// kinetic energy, 10⁶ times below this bound. Measured (residual over
/// the energy in play, the largest of a run's rows): the shipped scenes
/// (400 steps, a row every 10) at most 0.011; the hostile probe's 6³ block
/// 0.02 at its own step and 0.19 at 2 × its stable step (forced);
/// the probe's fiber scene at 0.1 and 1 ns (40 and 400 × its stable step)
/// 1.3e6 and 1.3e10, caught. The crossing fibers of
/// tests/energy_ledger.rs, forced to 2–10 × their stable step so that
/// only the ledger fails them, reach 5.5–2.4e3 and run to their end.
pub const BLOW_UP_RESIDUAL: f64 = 1e4;

/// The ledger's blow-up bound on the kinetic energy: a row whose kinetic
/// energy is above this many times [`Energies::energy_budget`] (the most
/// a run whose ledger holds can have: ratio ≤ 1) stops the run as
/// unstable: kinetic energy grown by orders of magnitude with no external
/// work or potential energy to account for it. Measured: the shipped
/// scenes and the probe's block at 0.9–2 × its stable step at most 1; the
/// probe's block at 3 and 4.2 × its stable step (forced: every bond but a
/// few broken in the first 10 steps) 6.6e8 and 1.1e9, caught at its
/// first row; the crossing fibers of tests/energy_ledger.rs at 2–10 ×
/// their stable step 190–3.2e3, run to their end (their ledger fails).
pub const BLOW_UP_KINETIC: f64 = 1e4;

impl Simulation {
    /// Books the energy the bonds that broke in the last evaluation carried
    /// off, and the energy pair terms switched on. In velocity Verlet a
    /// bond that is gone from the kick closing a step carries off
    ///
    /// U_b + ½Δt Σ F_b,i·v_i + ⅛Δt² Σ V_i (|f_i + g_i|² − |f_i|²)/ρ_i,
    ///
    /// its energy at the break, the trapezoidal work of the half kick it no
    /// longer gives, and that half kick's own kinetic term (g_i its force
    /// density on node i, f_i the node's force density without it; free
    /// nodes only: a constrained node's share is in the external work).
    /// This is the kinetic energy the step gives with the bond minus the
    /// one it gives without, so the ledger is flat through a break
    /// (checked on two nodes in tests/energy_ledger.rs). Under the LAMMPS rule the bond acts in the
    /// evaluation in which it breaks and is gone from the next: the same
    /// energy, approximated with this step's velocities and forces, is
    /// booked one evaluation later (first order in Δt per break).
    ///
    /// A pair potential that switches on (`on_forces`: its pairs' forces,
    /// nN, [`ForceTerm::switched_forces`]) is the mirror image: it adds
    /// its energy at the switch and the half kick it now gives,
    /// ½Δt Σ F_i·v_i + ⅛Δt² Σ V_i (|f_i|² − |f_i − g_i|²)/ρ_i (f_i the
    /// node's force density with it), the kinetic energy the step gives
    /// with the pair's force minus the one it gives without.
    pub(super) fn book_breaks(&mut self, carried: f64, switched: f64, on_forces: &[(u32, Vec3)]) {
        let mut critical = 0.0;
        let mut broke: Vec<(u32, Vec3)> = Vec::new();
        for e in self.run.bonds.all_breaks() {
            critical += e.critical;
            broke.push((e.i, Vec3::new(e.force[0], e.force[1], e.force[2])));
        }
        let (kick, terms) = self.kick_terms(&broke, false);
        let shadow = terms.iter().fold(0.0, |a, t| a + t);
        // The switched-on pairs' half kick (doc above): its shadow terms
        // summed onto its kick.
        let (on_kick, on_terms) = self.kick_terms(on_forces, true);
        let on_kick = on_terms.iter().fold(on_kick, |a, t| a + t);
        let st = &mut self.run.state;
        st.switched_energy += switched + on_kick;
        st.critical_energy += critical;
        match self.rule {
            BreakRule::Perinet | BreakRule::Bpm => st.broken_energy += carried + kick + shadow,
            BreakRule::Lammps => {
                st.broken_energy += st.pending_broken_energy;
                st.pending_broken_energy = carried - kick - shadow;
            }
        }
    }

    /// The half kick that forces `fs` (node, nN; several per node summed,
    /// in node order) add to the step's closing kick: ½Δt Σ F·v_i over
    /// `fs` in their order, and per unconstrained node i the shadow term
    /// ⅛Δt² V_i (|f_with|² − |f_without|²)/ρ_i, where the step's force
    /// density f_i holds the forces (`held`: f_with = f_i, f_without =
    /// f_i − g_i) or lacks them (f_with = f_i + g_i, f_without = f_i),
    /// g_i = Σ F / V_i ([`Simulation::book_breaks`]).
    fn kick_terms(&self, fs: &[(u32, Vec3)], held: bool) -> (f64, Vec<f64>) {
        let dt = self.dt();
        let mut kick = 0.0;
        let mut per: std::collections::BTreeMap<u32, Vec3> = std::collections::BTreeMap::new();
        for &(i, f) in fs {
            kick += 0.5 * dt * f.dot(&self.run.state.vel[i as usize]);
            *per.entry(i).or_insert_with(Vec3::zeros) += f;
        }
        let mut terms = Vec::new();
        for (&i, g) in &per {
            let i = i as usize;
            if self.bcs.constrained[i] != 0 {
                continue;
            }
            let vol = self.model.nodes.volume[i];
            let fi = self.run.state.force[i];
            let gi = g / vol;
            let (with, without) = if held { (fi, fi - gi) } else { (fi + gi, fi) };
            terms.push(
                0.125
                    * dt
                    * dt
                    * vol
                    * (with.norm_squared() - without.norm_squared())
                    * self.inv_mass_density[i],
            );
        }
        (kick, terms)
    }

    /// External power: reactions times prescribed velocities plus body
    /// forces and indenter forces times node velocities, aJ/ns (an
    /// indenter's work on the nodes is external: its potential and the work
    /// that moves it are outside the model).
    pub(super) fn external_power(&self) -> f64 {
        let mut p = 0.0;
        for (c, r) in self.bcs.constraints.iter().zip(&self.run.reactions) {
            p += r.dot(&c.velocity);
        }
        for bf in &self.bcs.body_forces {
            for &i in &bf.nodes {
                p += self.model.nodes.volume[i as usize]
                    * bf.density.dot(&self.run.state.vel[i as usize]);
            }
        }
        for (d, last) in self.bcs.indenters.iter().zip(&self.run.indenter_forces) {
            for (&i, f) in d.nodes.iter().zip(last) {
                let i = i as usize;
                p += self.model.nodes.volume[i] * f.dot(&self.run.state.vel[i]);
            }
        }
        p
    }

    /// Adds the step's external work by the trapezoidal rule, ½Δt (P_last
    /// + P), P the external power at the step's end, which becomes P_last.
    pub(super) fn book_external_work(&mut self, dt: f64) {
        let p = self.external_power();
        let st = &mut self.run.state;
        st.external_work += 0.5 * dt * (st.power + p);
        st.power = p;
    }

    /// Energies of the current state. Term energies are those of the last
    /// force evaluation made with energies on (the set-up evaluation is
    /// one; after steps without energies call
    /// [`Simulation::refresh_energies`] first).
    pub fn energies(&self) -> Energies {
        let m = &self.model;
        let st = &self.run.state;
        let kinetic: f64 = (0..m.len())
            .map(|i| 0.5 * m.nodes.density[i] * m.nodes.volume[i] * st.vel[i].norm_squared())
            .sum();
        let sums: Vec<(EnergySlot, &'static str, f64)> = self
            .terms
            .iter()
            .zip(&self.run.energy.totals)
            .map(|(t, &e)| (t.slot(), t.name(), e))
            .collect();
        let strain = self.strain_term().map(|k| sums[k].2).unwrap_or(0.0);
        let terms: Vec<(&'static str, f64)> = sums
            .iter()
            .filter(|t| t.0 == EnergySlot::Pair)
            .map(|t| (t.1, t.2))
            .collect();
        let other: f64 = terms.iter().map(|t| t.1).sum();
        let damage = self.damage();
        let dmax = damage.iter().copied().fold(0.0, f64::max);
        let dmean = if damage.is_empty() {
            0.0
        } else {
            damage.iter().sum::<f64>() / damage.len() as f64
        };
        let total = kinetic + strain + other;
        let ledger = total - st.external_work + st.broken_energy - st.switched_energy;
        Energies {
            step: st.step,
            time: self.time(),
            dt: self.dt(),
            kinetic,
            strain,
            total,
            broken_energy: st.broken_energy,
            switched_energy: st.switched_energy,
            critical_energy: st.critical_energy,
            residual: ledger - self.run.ledger0,
            terms,
            external_work: st.external_work,
            broken_bonds: self.broken_count(),
            damage_max: dmax,
            damage_mean: dmean,
            damaged_nodes: damage.iter().filter(|d| **d > 0.0).count(),
            reactions: self.run.reactions.clone(),
        }
    }

    /// Evaluates the energies at the current positions without breaking
    /// bonds; the state's forces and reactions are left as they were.
    pub fn refresh_energies(&mut self) -> Energies {
        let force = self.run.state.force.clone();
        let reactions = self.run.reactions.clone();
        // The α rule's limits are those of the last step, not this look.
        let kept: Vec<Vec<f64>> = self.terms.iter().map(|t| t.node_state().to_vec()).collect();
        self.evaluate_forces(false, true);
        self.run.state.force = force;
        self.run.reactions = reactions;
        for (t, v) in self.terms.iter_mut().zip(kept) {
            t.set_node_state(v);
        }
        self.energies()
    }

    /// Re-evaluates forces, reactions and energies at the current positions
    /// (no bond breaks), e.g. after positions were set or terms replaced
    /// by hand; the next step then starts from these forces, and the
    /// energy ledger counts from this state (its residual is zero here).
    pub fn recompute_forces(&mut self) -> Energies {
        self.evaluate_forces(false, true);
        self.run.ledger0 = 0.0;
        self.run.ledger0 = self.energies().residual;
        self.energies()
    }

    /// The index (in [`Simulation::terms`] and
    /// [`Simulation::term_energies`]) of the term whose energy is the
    /// strain energy, if there is one (its per-node energies are
    /// [`Simulation::strain_node_energy`]).
    pub fn strain_term(&self) -> Option<usize> {
        state::strain_index(&self.terms)
    }

    /// The pair terms, in term order (their energies are the columns after
    /// `strain` in `energy.csv`).
    pub fn pair_terms(&self) -> impl Iterator<Item = &dyn ForceTerm> {
        self.terms
            .iter()
            .filter(|t| t.slot() == EnergySlot::Pair)
            .map(|t| t.as_ref())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row() -> Energies {
        Energies {
            step: 3,
            time: 0.1,
            dt: 0.01,
            kinetic: 1.0,
            strain: 2.0,
            terms: vec![("contact", 0.5)],
            total: 3.5,
            external_work: 0.0,
            broken_energy: 0.0,
            switched_energy: 0.0,
            critical_energy: 0.0,
            residual: 0.0,
            broken_bonds: 0,
            damage_max: 0.0,
            damage_mean: 0.0,
            damaged_nodes: 0,
            reactions: vec![Vec3::zeros()],
        }
    }

    /// The ledger's blow-up detector: a row whose ledger holds passes; one
    /// with kinetic energy from nowhere (above 1e4 × the budget) or a
    /// residual above 1e4 × the energy in play is caught, and just below
    /// either bound is not; a row of zeros passes.
    #[test]
    fn blow_up_follows_its_two_bounds() {
        let e = row();
        // H(0) = 3.5 (the row's H, residual 0) plus the contact's 0.5.
        assert_eq!(e.energy_budget(), 4.0);
        assert_eq!(e.blow_up(1.0), None);
        // Kinetic energy 1e4 from nowhere: H(0) stays 3.5, the residual
        // is the gain.
        let gained = |k: f64| {
            let mut e = row();
            e.kinetic = k;
            e.total = k + 2.5;
            e.residual = k - 1.0;
            e
        };
        assert_eq!(gained(3000.0).energy_budget(), 4.0);
        let why = gained(4.1e4).blow_up(4.1e4).expect("caught");
        assert!(why.contains("times the 4.000e0 aJ"), "{why}");
        // 39999 aJ is below 1e4 × 4 aJ; its residual, 39998 aJ, is below
        // 1e4 × the 39999 aJ in play.
        assert_eq!(gained(39999.0).blow_up(39999.0), None);
        // A residual from energy carried off by broken bonds that no
        // term held: 1e4 × the largest energy in play (4 aJ) is the bound.
        let broken = |b: f64| {
            let mut e = row();
            e.broken_energy = b;
            e.residual = b;
            e
        };
        assert_eq!(broken(39999.0).blow_up(1.0), None);
        let why = broken(40001.0).blow_up(1.0).expect("caught");
        assert!(why.contains("residual 4.000e4 aJ"), "{why}");
        // The largest kinetic energy so far is energy in play.
        assert_eq!(broken(40001.0).blow_up(5.0), None);
        let mut zero = row();
        zero.kinetic = 0.0;
        zero.strain = 0.0;
        zero.terms[0].1 = 0.0;
        zero.total = 0.0;
        assert_eq!(zero.energy_budget(), 0.0);
        assert_eq!(zero.blow_up(0.0), None);
    }

    /// The guard that keeps non-finite values out of energy.csv names the
    /// first such column.
    #[test]
    fn non_finite_names_the_first_column() {
        assert_eq!(row().non_finite(), None);
        let mut e = row();
        e.terms[0].1 = f64::NAN;
        e.total = f64::INFINITY;
        assert_eq!(e.non_finite().map(|c| c.0), Some("contact".to_string()));
        let mut e = row();
        e.reactions[0].y = f64::NEG_INFINITY;
        assert_eq!(
            e.non_finite(),
            Some(("reaction 0 fy".to_string(), f64::NEG_INFINITY))
        );
    }
}
