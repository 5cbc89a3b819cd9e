//! The unit system of perinet, in one place.
//!
//! perinet works in LAMMPS `units nano` throughout, so that exported decks
//! need no conversion:
//!
//! | quantity | unit | SI |
//! |---|---|---|
//! | length | nm | 1e-9 m |
//! | time | ns | 1e-9 s |
//! | mass | ag (attogram) | 1e-18 kg |
//! | velocity | nm/ns | 1 m/s |
//! | force | ag·nm/ns² | 1e-9 N (1 nN) |
//! | energy | ag·nm²/ns² | 1e-18 J (1 aJ) |
//! | pressure, modulus | ag/(nm·ns²) | 1e9 Pa (1 GPa) |
//! | density | ag/nm³ | 1e9 kg/m³ |
//!
//! So a Young's modulus given in GPa is used as it stands, and a polymer of
//! 1200 kg/m³ has density 1.2e-6 ag/nm³.
//! Field names in scene files and in code carry their unit as a suffix
//! (`_nm`, `_ns`, `_gpa`, `_ag_per_nm3`) where the unit is not obvious.

/// kg/m³ per ag/nm³ (1 ag/nm³ = 1e-18 kg / 1e-27 m³ = 1e9 kg/m³).
pub const KG_PER_M3_PER_AG_PER_NM3: f64 = 1e9;

/// Converts a density from kg/m³ to ag/nm³.
pub fn density_from_kg_per_m3(rho_kg_per_m3: f64) -> f64 {
    rho_kg_per_m3 / KG_PER_M3_PER_AG_PER_NM3
}

/// Pa per perinet pressure unit (ag/(nm·ns²) = 1 GPa).
pub const PA_PER_PRESSURE_UNIT: f64 = 1e9;

/// Joule per perinet energy unit (ag·nm²/ns² = 1e-18 J).
pub const J_PER_ENERGY_UNIT: f64 = 1e-18;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn polymer_density_in_nano_units() {
        assert!((density_from_kg_per_m3(1200.0) - 1.2e-6).abs() < 1e-18);
    }
}
