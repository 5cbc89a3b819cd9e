//! The unit system of perinet, in one place.
//!
//! perinet computes in one consistent system built on the nanometre, the
//! nanosecond and the femtogram (fg = 1e-18 kg). It is not LAMMPS
//! `units nano`, whose mass unit is the attogram (ag = 1e-21 kg): length,
//! time and velocity are the same in both, and every quantity whose
//! dimension holds mass to the first power is 1000 times larger in
//! `units nano` numbers (LAMMPS manual, `units` command: nano has mass in
//! attograms, energy ag·nm²/ns², force ag·nm/ns², pressure ag/(nm·ns²)).
//!
//! | quantity | perinet unit | SI | LAMMPS `units nano` |
//! |---|---|---|---|
//! | length | nm | 1e-9 m | nm (× 1) |
//! | time | ns | 1e-9 s | ns (× 1) |
//! | velocity | nm/ns | 1 m/s | nm/ns (× 1) |
//! | mass | fg (femtogram) | 1e-18 kg | ag = 1e-21 kg (× 1000) |
//! | density | fg/nm³ | 1e9 kg/m³ | ag/nm³ = 1e6 kg/m³ (× 1000) |
//! | force | fg·nm/ns² = nN | 1e-9 N | ag·nm/ns² = pN (× 1000) |
//! | force density | nN/nm³ | 1e18 N/m³ | pN/nm³ (× 1000) |
//! | energy | fg·nm²/ns² = aJ | 1e-18 J | ag·nm²/ns² = zJ = 1e-21 J (× 1000) |
//! | energy density | aJ/nm³ = GPa | 1e9 J/m³ | zJ/nm³ = MPa (× 1000) |
//! | pressure, modulus | fg/(nm·ns²) = GPa | 1e9 Pa | ag/(nm·ns²) = MPa (× 1000) |
//!
//! So a Young's modulus in GPa is used as it stands, a polymer of
//! 1200 kg/m³ has density 1.2e-6 fg/nm³ (1.2e-3 ag/nm³ in LAMMPS), and
//! the Hamaker constants and well depths (`hamaker_aj`, `epsilon_aj`) are
//! in aJ = 1e-18 J. Scene files give densities in kg/m³
//! (`density_kg_per_m3`, converted by [`density_from_kg_per_m3`]). Field
//! names in scene files and in code carry their unit as a suffix (`_nm`,
//! `_ns`, `_gpa`, `_aj`, `_kg_per_m3`) where the unit is not obvious.
//!
//! Everything perinet writes for or reads from LAMMPS is converted at that
//! boundary with [`to_nano`] and [`from_nano`]: the exported data file and
//! deck (`crate::interop::lammps::export`), the data-file reader, and the force
//! densities of perinet's own `dump.lammpstrj`.

/// kg/m³ per fg/nm³: 1 fg/nm³ = 1e-18 kg / 1e-27 m³ = 1e9 kg/m³.
pub const KG_PER_M3_PER_FG_PER_NM3: f64 = 1e9;

/// Converts a density from kg/m³ to fg/nm³. A division by the exactly
/// representable 1e9 is correctly rounded, so 1200 kg/m³ gives the same
/// f64 as the literal 1.2e-6.
pub const fn density_from_kg_per_m3(rho_kg_per_m3: f64) -> f64 {
    rho_kg_per_m3 / KG_PER_M3_PER_FG_PER_NM3
}

/// kg per perinet mass unit (fg).
pub const KG_PER_MASS_UNIT: f64 = 1e-18;

/// kg per LAMMPS `units nano` mass unit (ag; LAMMPS manual, `units`).
pub const KG_PER_NANO_MASS_UNIT: f64 = 1e-21;

/// Joule per perinet energy unit (fg·nm²/ns² = 1 aJ = 1e-18 J).
pub const J_PER_ENERGY_UNIT: f64 = 1e-18;

/// LAMMPS `units nano` numbers per perinet number of a quantity with mass
/// to the first power (mass, density, force, energy, pressure and their
/// densities): fg / ag = 1e-18 / 1e-21.
pub const NANO_PER_PERINET: f64 = 1e3;

/// Boltzmann's constant in LAMMPS `units nano`, zJ/K: `force->boltz` of
/// `units nano` in LAMMPS src/update.cpp (Update::set_units), the
/// CODATA 2006 value 1.3806504e-23 J/K; the LAMMPS 22 Jul 2025 used for
/// validation computes temperatures with exactly this value.
pub const BOLTZMANN_NANO_ZJ_PER_K: f64 = 0.013806504;

/// A quantity, for the conversion to and from LAMMPS `units nano`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Quantity {
    /// Length, nm.
    Length,
    /// Time, ns.
    Time,
    /// Velocity, nm/ns.
    Velocity,
    /// Mass, fg (nano: ag).
    Mass,
    /// Mass density, fg/nm³ (nano: ag/nm³; LAMMPS peri's `rmass`).
    Density,
    /// Force, nN (nano: pN).
    Force,
    /// Force density, nN/nm³ (nano: pN/nm³; LAMMPS peri's `f`).
    ForceDensity,
    /// Energy, aJ (nano: zJ).
    Energy,
    /// Energy density, aJ/nm³ (nano: zJ/nm³; LAMMPS peri's pe and ke).
    EnergyDensity,
    /// Pressure or modulus, GPa (nano: MPa).
    Pressure,
    /// PMB micromodulus c, nN/nm⁶ (nano: pN/nm⁶; `pair_coeff` of
    /// peri/pmb).
    Micromodulus,
}

impl Quantity {
    /// The power of mass in the quantity's dimension (length and time are
    /// the same unit in both systems, so only it matters).
    pub const fn mass_power(self) -> i32 {
        match self {
            Quantity::Length | Quantity::Time | Quantity::Velocity => 0,
            Quantity::Mass
            | Quantity::Density
            | Quantity::Force
            | Quantity::ForceDensity
            | Quantity::Energy
            | Quantity::EnergyDensity
            | Quantity::Pressure
            | Quantity::Micromodulus => 1,
        }
    }

    /// LAMMPS `units nano` numbers per perinet number of this quantity:
    /// [`NANO_PER_PERINET`] to the power of mass in its dimension.
    pub fn nano_per_perinet(self) -> f64 {
        NANO_PER_PERINET.powi(self.mass_power())
    }
}

/// A perinet value of `q` in LAMMPS `units nano`.
pub fn to_nano(q: Quantity, x: f64) -> f64 {
    x * q.nano_per_perinet()
}

/// A LAMMPS `units nano` value of `q` in perinet's units.
pub fn from_nano(q: Quantity, x: f64) -> f64 {
    x / q.nano_per_perinet()
}

/// The temperature LAMMPS reports for a kinetic energy in zJ over `dof`
/// degrees of freedom, K: T = 2 KE / (dof k_B) (LAMMPS compute temp,
/// src/compute_temp.cpp: tfactor = mvv2e / (dof · boltz), mvv2e = 1 in
/// `units nano`).
pub fn lammps_temperature_k(kinetic_zj: f64, dof: f64) -> f64 {
    2.0 * kinetic_zj / (dof * BOLTZMANN_NANO_ZJ_PER_K)
}

/// 2^(1/6): the Lennard-Jones minimum sits at 2^(1/6) σ.
pub const TWO_POW_SIXTH: f64 = 1.122_462_048_309_373;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn polymer_density_from_kg_per_m3_is_the_literal() {
        // Every density of the repository's scenes and tests.
        for (kg, lit) in [
            (1200.0, 1.2e-6),
            (1300.0, 1.3e-6),
            (1000.0, 1.0e-6),
            (1e9, 1.0),
        ] {
            assert_eq!(density_from_kg_per_m3(kg), lit, "{kg} kg/m³");
        }
    }

    #[test]
    fn nano_factor_follows_from_the_si_mass_units() {
        // fg / ag from their SI definitions, not from NANO_PER_PERINET.
        let ratio = KG_PER_MASS_UNIT / KG_PER_NANO_MASS_UNIT;
        assert!((ratio - NANO_PER_PERINET).abs() < 1e-12 * NANO_PER_PERINET);
        assert_eq!(Quantity::Energy.nano_per_perinet(), NANO_PER_PERINET);
        for q in [Quantity::Length, Quantity::Time, Quantity::Velocity] {
            assert_eq!(to_nano(q, 2.5), 2.5, "{q:?}");
        }
        // 1200 kg/m³ is 1.2e-3 ag/nm³; 1.5 GPa is 1500 MPa; 1 nN is 1000 pN.
        assert_eq!(to_nano(Quantity::Density, 1.2e-6), 1.2e-3);
        assert_eq!(to_nano(Quantity::Pressure, 1.5), 1500.0);
        assert_eq!(to_nano(Quantity::Force, 1.0), 1000.0);
        // and back: the data-file reader gives the scene's literal again.
        assert_eq!(from_nano(Quantity::Density, 1.2e-3), 1.2e-6);
        // An energy in SI: 1 aJ = 1e-18 J = 1000 zJ.
        let zj = to_nano(Quantity::Energy, 1.0) * KG_PER_NANO_MASS_UNIT;
        assert!((zj - J_PER_ENERGY_UNIT).abs() < 1e-12 * J_PER_ENERGY_UNIT);
    }

    #[test]
    fn boltzmann_constant_in_nano_units() {
        // k_B = 1.3806504e-23 J/K (CODATA 2006, as LAMMPS) in zJ = 1e-21 J.
        let zj = 1.3806504e-23 / KG_PER_NANO_MASS_UNIT;
        assert!((BOLTZMANN_NANO_ZJ_PER_K - zj).abs() < 1e-15);
        // ½ k_B T per degree of freedom: T back from KE.
        let t = lammps_temperature_k(0.5 * 3.0 * BOLTZMANN_NANO_ZJ_PER_K * 300.0, 3.0);
        assert!((t - 300.0).abs() < 1e-12);
    }
}
