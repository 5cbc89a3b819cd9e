//! The deck's numbers, in its own unit system, as LAMMPS `units nano`
//! numbers, the system the rest of the map (and the data file perinet
//! reads) is written in: every value is converted once, here, with
//! [`LammpsUnits::from_deck`] into perinet's units and [`to_nano`] on.
//! A `units nano` deck is not touched (bit for bit the deck's numbers).

use super::super::deck::{Deck, PairCoeff};
use crate::base::units::{to_nano, LammpsUnits, Quantity};

/// LAMMPS's default `timestep` of a unit system, in its time unit
/// (LAMMPS src/update.cpp, Update::set_units: `dt`).
pub fn default_dt(u: LammpsUnits) -> f64 {
    match u {
        LammpsUnits::Si | LammpsUnits::Cgs => 1.0e-8,
        LammpsUnits::Micro => 2.0,
        LammpsUnits::Nano => 0.00045,
        LammpsUnits::Metal => 0.001,
        LammpsUnits::Real => 1.0,
    }
}

/// The units' names of a system, for notes and scene comments:
/// (length, time, density, micromodulus c).
pub fn unit_names(u: LammpsUnits) -> [&'static str; 4] {
    match u {
        LammpsUnits::Si => ["m", "s", "kg/m^3", "N/m^6"],
        LammpsUnits::Cgs => ["cm", "s", "g/cm^3", "dyne/cm^6"],
        LammpsUnits::Micro => ["um", "us", "pg/um^3", "pg/(um^5 us^2)"],
        LammpsUnits::Nano => ["nm", "ns", "ag/nm^3", "pN/nm^6"],
        LammpsUnits::Metal => ["A", "ps", "(g/mol)/A^3", "eV/A^7"],
        LammpsUnits::Real => ["A", "fs", "(g/mol)/A^3", "(kcal/mol)/A^7"],
    }
}

/// A deck value of `q` as a `units nano` number.
fn nano(u: LammpsUnits, q: Quantity, x: f64) -> f64 {
    to_nano(q, u.from_deck(q, x))
}

/// A deck volume (length³) in nm³: divided by (deck lengths per nm)³.
pub fn volume_nm3(u: LammpsUnits, v: f64) -> f64 {
    let per = u.per_perinet(Quantity::Length);
    v / (per * per * per)
}

/// The deck with its atoms, lattice, box, pair coefficients and time
/// step in `units nano` numbers (`u` is the deck's system; the time step
/// is LAMMPS's default of `u` when the deck gives none). Fixes keep their
/// words: the indenter is converted where it is mapped.
pub fn in_nano(deck: &Deck, u: LammpsUnits) -> Deck {
    let mut d = deck.clone();
    if u == LammpsUnits::Nano {
        return d;
    }
    let len = |x: f64| nano(u, Quantity::Length, x);
    for a in &mut d.atoms {
        a.pos = a.pos.map(len);
        a.vel = a.vel.map(|v| nano(u, Quantity::Velocity, v));
        a.volume = volume_nm3(u, a.volume);
        a.density = nano(u, Quantity::Density, a.density);
    }
    d.lattice = len(d.lattice);
    d.sim_box = d.sim_box.map(|(lo, hi)| (lo.map(len), hi.map(len)));
    for pc in d.coeffs.values_mut() {
        *pc = PairCoeff {
            c: nano(u, Quantity::Micromodulus, pc.c),
            delta: len(pc.delta),
            ..*pc
        };
    }
    d.dt = Some(nano(u, Quantity::Time, deck.dt.unwrap_or(default_dt(u))));
    d
}
