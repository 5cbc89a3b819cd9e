//! Micromodulus calibration.
//!
//! Units: c is a force density per unit stretch per unit volume,
//! fg/(nm⁴·ns²) = GPa/nm², so that the pair force density c·s·V_j is in
//! fg/(nm²·ns²) = nN/nm³ (force per volume).

use crate::geometry::Vec3;

/// 3-D PMB micromodulus c = 18k/(πδ⁴) with k = 2E/3 (bond-based PD fixes
/// ν = 1/4), i.e. c = 12E/(πδ⁴) (Silling & Askari 2005, eq. 19).
pub fn micromodulus_3d(youngs_gpa: f64, horizon_nm: f64) -> f64 {
    let k = 2.0 * youngs_gpa / 3.0;
    18.0 * k / (std::f64::consts::PI * horizon_nm.powi(4))
}

/// Micromodulus of a discrete 1-D family (fiber or tube) calibrated so that
/// a representative interior node under uniaxial strain ε along `axis`
/// has the strain-energy density ½Eε².
///
/// Derivation: a bond ξ under uniaxial strain ε along a (no lateral
/// contraction) has stretch s = ε (ξ·a)²/|ξ|² to first order; the PMB
/// energy density of node i is W = ½ Σ_j ½ c s² |ξ| V_j
/// = ¼ c ε² Σ_j cos⁴θ_j |ξ_j| V_j. Setting W = ½ E ε² gives
/// c = 2E / Σ_j cos⁴θ_j |ξ_j| V_j.
///
/// For a straight chain of spacing Δx and cross-section A with partners
/// at k = ±1..±m (V_j = AΔx), Σ = 2 Σ_k kΔx·AΔx = A Δx² m(m+1), so
/// c = 2E / (A Δx² m(m+1)); the continuum value 2E/(Aδ²) with δ = mΔx is
/// (m+1)/m times larger, so a chain using it is (m+1)/m too stiff.
pub fn micromodulus_1d(youngs_gpa: f64, partners: &[(Vec3, f64)], axis: &Vec3) -> f64 {
    let a = axis.normalize();
    let sum: f64 = partners
        .iter()
        .map(|(xi, v)| {
            let l = xi.norm();
            let c = xi.dot(&a) / l;
            c.powi(4) * l * v
        })
        .sum();
    2.0 * youngs_gpa / sum
}

/// [`micromodulus_1d`] of a straight chain: spacing Δx (nm), cross-section
/// A (nm²), partners up to m nodes away: c = 2E/(A Δx² m(m+1)).
pub fn micromodulus_chain(youngs_gpa: f64, area_nm2: f64, spacing_nm: f64, m: usize) -> f64 {
    2.0 * youngs_gpa / (area_nm2 * spacing_nm * spacing_nm * (m * (m + 1)) as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chain_formula_matches_general_sum() {
        let (e, a, dx, m) = (1.5, 0.785, 2.0, 3);
        let partners: Vec<(Vec3, f64)> = (1..=m)
            .flat_map(|k| [1.0, -1.0].map(|s| (Vec3::new(s * k as f64 * dx, 0.0, 0.0), a * dx)))
            .collect();
        let c1 = micromodulus_1d(e, &partners, &Vec3::x());
        let c2 = micromodulus_chain(e, a, dx, m);
        assert!((c1 - c2).abs() < 1e-14 * c2);
        // The continuum value is (m+1)/m times the discrete one.
        let cont = 2.0 * e / (a * (m as f64 * dx).powi(2));
        assert!((cont / c2 - (m + 1) as f64 / m as f64).abs() < 1e-14);
    }
}
