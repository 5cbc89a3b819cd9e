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

/// A LAMMPS unit system a deck may be written in (LAMMPS manual, `units`
/// command). `lj` is not one: its reduced units have no scale that maps
/// to nm, ns and fg ([`LammpsUnits::parse`] refuses it by name).
///
/// Each system is given by its units of mass, length, time and energy in
/// SI. In `si`, `cgs`, `micro` and `nano` the energy unit is mass ·
/// length² / time². In `metal` (g/mol, Å, ps, eV) and `real` (g/mol, Å,
/// fs, kcal/mol) it is not, and LAMMPS bridges the two with its
/// `mvv2e` constant (LAMMPS src/update.cpp, Update::set_units: metal
/// 1.0364269e-4, real 48.88821291²). The mass unit here is the one
/// LAMMPS's equations of motion use, mvv2e · energy · time² / length²
/// (a = f / m · ftm2v, ftm2v = 1 / mvv2e), so a deck's dynamics map
/// exactly; it is 1 g/mol to the digits of LAMMPS's constants. The eV is
/// k_B / boltz of `metal` (1.3806504e-23 J/K / 8.617343e-5 eV/K, the
/// CODATA 2006 values LAMMPS uses) and the kcal/mol is 4184 J / N_A.
///
/// Forces and everything holding a force are in energy / length, as
/// LAMMPS's force unit is (eV/Å in metal): force density (peri's `f`) is
/// energy / length⁴, the micromodulus c energy / length⁷, energy density
/// energy / length³; a density is mass / length³ (peri's `rmass`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum LammpsUnits {
    /// kg, m, s, J.
    Si,
    /// g, cm, s, erg.
    Cgs,
    /// pg, µm, µs, pg·µm²/µs².
    Micro,
    /// ag, nm, ns, zJ (LAMMPS `units nano`).
    Nano,
    /// g/mol, Å, ps, eV.
    Metal,
    /// g/mol, Å, fs, kcal/mol.
    Real,
}

/// One base unit of a system against perinet's: perinet numbers are
/// 10^`k` · `extra` deck numbers.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Ratio {
    k: i32,
    extra: f64,
}

/// x · 10^k, with 10^|k| exact (|k| ≤ 22) and a division for k < 0, so
/// that a power of ten converts with one correctly rounded operation.
fn scale10(x: f64, k: i32) -> f64 {
    let p = 10f64.powi(k.abs());
    if k >= 0 {
        x * p
    } else {
        x / p
    }
}

/// LAMMPS `mvv2e` of `metal` (src/update.cpp).
const MVV2E_METAL: f64 = 1.0364269e-4;
/// LAMMPS `mvv2e` of `real` (src/update.cpp: 48.88821291 * 48.88821291).
const MVV2E_REAL: f64 = 48.88821291 * 48.88821291;
/// J per eV as LAMMPS's `metal` constants imply it: k_B (J/K) / boltz
/// (eV/K), both from src/update.cpp.
const J_PER_EV: f64 = 1.3806504e-23 / 8.617343e-5;
/// J per kcal/mol: 4184 J / N_A (N_A = 6.02214076e23 /mol, SI 2019).
const J_PER_KCAL_PER_MOL: f64 = 4184.0 / 6.02214076e23;

impl LammpsUnits {
    /// Every system perinet maps, in LAMMPS's manual order.
    pub const ALL: [LammpsUnits; 6] = [
        LammpsUnits::Si,
        LammpsUnits::Cgs,
        LammpsUnits::Micro,
        LammpsUnits::Nano,
        LammpsUnits::Metal,
        LammpsUnits::Real,
    ];

    /// The system a `units` command names; `lj` and unknown names are
    /// refused with the reason.
    pub fn parse(name: &str) -> Result<LammpsUnits, String> {
        Ok(match name {
            "si" => LammpsUnits::Si,
            "cgs" => LammpsUnits::Cgs,
            "micro" => LammpsUnits::Micro,
            "nano" => LammpsUnits::Nano,
            "metal" => LammpsUnits::Metal,
            "real" => LammpsUnits::Real,
            "lj" => {
                return Err("units lj: reduced units have no length, time or mass scale to map to \
                     perinet's nm, ns and fg; write the deck in si, cgs, micro, nano, metal or real"
                    .into())
            }
            other => {
                return Err(format!(
                    "units `{other}` is not a LAMMPS unit system perinet maps (si, cgs, micro, \
                     nano, metal, real)"
                ))
            }
        })
    }

    /// The name the `units` command takes.
    pub const fn name(self) -> &'static str {
        match self {
            LammpsUnits::Si => "si",
            LammpsUnits::Cgs => "cgs",
            LammpsUnits::Micro => "micro",
            LammpsUnits::Nano => "nano",
            LammpsUnits::Metal => "metal",
            LammpsUnits::Real => "real",
        }
    }

    /// Perinet's units of mass, length, time and energy in this system's.
    fn bases(self) -> [Ratio; 4] {
        let r = |k, extra| Ratio { k, extra };
        match self {
            // fg = 1e-18 kg, nm = 1e-9 m, ns = 1e-9 s, aJ = 1e-18 J.
            LammpsUnits::Si => [r(-18, 1.0), r(-9, 1.0), r(-9, 1.0), r(-18, 1.0)],
            // 1e-15 g, 1e-7 cm, 1e-9 s, 1e-11 erg.
            LammpsUnits::Cgs => [r(-15, 1.0), r(-7, 1.0), r(-9, 1.0), r(-11, 1.0)],
            // 1e-3 pg, 1e-3 µm, 1e-3 µs, 1e-3 pg·µm²/µs² (1e-15 J).
            LammpsUnits::Micro => [r(-3, 1.0), r(-3, 1.0), r(-3, 1.0), r(-3, 1.0)],
            // 1e3 ag, 1 nm, 1 ns, 1e3 zJ.
            LammpsUnits::Nano => [r(3, 1.0), r(0, 1.0), r(0, 1.0), r(3, 1.0)],
            // 10 Å, 1e3 ps; mass from mvv2e (see the type's doc).
            LammpsUnits::Metal => {
                let e = 1e-18 / J_PER_EV;
                let m = 1e-18 / (MVV2E_METAL * J_PER_EV * 1e-24 / 1e-20);
                [r(0, m), r(1, 1.0), r(3, 1.0), r(0, e)]
            }
            // 10 Å, 1e6 fs; mass from mvv2e.
            LammpsUnits::Real => {
                let e = 1e-18 / J_PER_KCAL_PER_MOL;
                let m = 1e-18 / (MVV2E_REAL * J_PER_KCAL_PER_MOL * 1e-30 / 1e-20);
                [r(0, m), r(1, 1.0), r(6, 1.0), r(0, e)]
            }
        }
    }

    /// Exponents of (mass, length, time, energy) in a quantity, with
    /// forces as energy / length (see the type's doc).
    const fn dims(q: Quantity) -> [i32; 4] {
        match q {
            Quantity::Length => [0, 1, 0, 0],
            Quantity::Time => [0, 0, 1, 0],
            Quantity::Velocity => [0, 1, -1, 0],
            Quantity::Mass => [1, 0, 0, 0],
            Quantity::Density => [1, -3, 0, 0],
            Quantity::Force => [0, -1, 0, 1],
            Quantity::ForceDensity => [0, -4, 0, 1],
            Quantity::Energy => [0, 0, 0, 1],
            Quantity::EnergyDensity | Quantity::Pressure => [0, -3, 0, 1],
            Quantity::Micromodulus => [0, -7, 0, 1],
        }
    }

    fn ratio(self, q: Quantity) -> Ratio {
        let b = self.bases();
        let d = Self::dims(q);
        let mut k = 0;
        let mut extra = 1.0;
        for (r, p) in b.iter().zip(d) {
            k += r.k * p;
            if p != 0 {
                extra *= r.extra.powi(p);
            }
        }
        Ratio { k, extra }
    }

    /// Deck numbers per perinet number of `q` (1000 for a force in
    /// `nano`, 1e-9 for a length in `si`).
    pub fn per_perinet(self, q: Quantity) -> f64 {
        let r = self.ratio(q);
        scale10(r.extra, r.k)
    }

    /// A perinet value of `q` in this system. In `nano` this is
    /// [`to_nano`], bit for bit.
    pub fn to_deck(self, q: Quantity, x: f64) -> f64 {
        let r = self.ratio(q);
        let y = scale10(x, r.k);
        if r.extra == 1.0 {
            y
        } else {
            y * r.extra
        }
    }

    /// A value of `q` in this system in perinet's units. In `nano` this
    /// is [`from_nano`], bit for bit.
    pub fn from_deck(self, q: Quantity, x: f64) -> f64 {
        let r = self.ratio(q);
        let y = scale10(x, -r.k);
        if r.extra == 1.0 {
            y
        } else {
            y / r.extra
        }
    }

    /// Boltzmann's constant in the system's energy per kelvin, as LAMMPS
    /// has it (`force->boltz`, src/update.cpp).
    pub const fn boltzmann(self) -> f64 {
        match self {
            LammpsUnits::Si => 1.3806504e-23,
            LammpsUnits::Cgs => 1.3806504e-16,
            LammpsUnits::Micro => 1.3806504e-8,
            LammpsUnits::Nano => BOLTZMANN_NANO_ZJ_PER_K,
            LammpsUnits::Metal => 8.617343e-5,
            LammpsUnits::Real => 0.0019872067,
        }
    }
}

impl Default for LammpsUnits {
    /// `nano`, the system perinet's exports use.
    fn default() -> Self {
        LammpsUnits::Nano
    }
}

impl std::fmt::Display for LammpsUnits {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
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
    #[test]
    fn lammps_nano_is_to_nano_bit_for_bit() {
        use Quantity::*;
        // nano is to_nano / from_nano bit for bit.
        for q in [
            Length,
            Time,
            Velocity,
            Mass,
            Density,
            Force,
            ForceDensity,
            Energy,
            EnergyDensity,
            Pressure,
            Micromodulus,
        ] {
            for x in [1.0, 0.1, 1.2e-6, 69.338, 3.015] {
                assert_eq!(LammpsUnits::Nano.to_deck(q, x), to_nano(q, x), "{q:?}");
                assert_eq!(LammpsUnits::Nano.from_deck(q, x), from_nano(q, x), "{q:?}");
            }
        }
    }

    #[test]
    fn lammps_si_values_in_perinet_units() {
        use Quantity::*;
        // A density of 2200 kg/m³ in si is 2.2e-6 fg/nm³.
        let rho = LammpsUnits::Si.from_deck(Density, 2200.0);
        assert!((rho - 2.2e-6).abs() < 1e-21, "{rho}");
        // 1 m/s = 1 nm/ns; 0.5 mm = 5e5 nm; 1e-7 s = 100 ns.
        assert_eq!(LammpsUnits::Si.from_deck(Velocity, -100.0), -100.0);
        assert!((LammpsUnits::Si.from_deck(Length, 0.0005) - 5e5).abs() < 1e-9);
        assert!((LammpsUnits::Si.from_deck(Time, 1e-7) - 100.0).abs() < 1e-12);
    }

    #[test]
    fn lammps_systems_round_trip_one_value() {
        use Quantity::*;
        // Round trips, and the same value through every system.
        for u in LammpsUnits::ALL {
            for q in [
                Length,
                Time,
                Velocity,
                Mass,
                Density,
                ForceDensity,
                Energy,
                Micromodulus,
            ] {
                let x = 1.234_567;
                let back = u.from_deck(q, u.to_deck(q, x));
                assert!((back - x).abs() < 1e-14 * x, "{u} {q:?}: {back}");
                assert!(
                    (u.per_perinet(q) * x - u.to_deck(q, x)).abs() < 1e-13 * u.to_deck(q, x).abs(),
                    "{u} {q:?}"
                );
            }
        }
    }

    #[test]
    fn newtons_law_holds_in_every_lammps_system() {
        use Quantity::*;
        for u in LammpsUnits::ALL {
            // Newton's law holds in every system: a force density over a
            // density is an acceleration (length / time²), with LAMMPS's
            // ftm2v = 1 / mvv2e in metal and real.
            let ftm2v = match u {
                LammpsUnits::Metal => 1.0 / MVV2E_METAL,
                LammpsUnits::Real => 1.0 / MVV2E_REAL,
                _ => 1.0,
            };
            let a_deck = ftm2v * u.per_perinet(ForceDensity) / u.per_perinet(Density);
            let a_want = u.per_perinet(Length) / u.per_perinet(Time).powi(2);
            assert!(
                (a_deck / a_want - 1.0).abs() < 1e-12,
                "{u}: {a_deck} vs {a_want}"
            );
        }
    }

    #[test]
    fn lammps_metal_mass_and_unit_names() {
        // metal's mass unit is 1 g/mol to LAMMPS's digits: 1 fg is N_A·1e-15 g/mol.
        let m = LammpsUnits::Metal.per_perinet(Quantity::Mass);
        assert!((m / 6.02214076e8 - 1.0).abs() < 1e-6, "{m}");
        assert!(LammpsUnits::parse("lj")
            .unwrap_err()
            .contains("reduced units"));
        assert!(LammpsUnits::parse("electron")
            .unwrap_err()
            .contains("`electron`"));
        for u in LammpsUnits::ALL {
            assert_eq!(LammpsUnits::parse(u.name()), Ok(u));
        }
    }
}
