//! Micromodulus calibration.
//!
//! Units: c is a force density per unit stretch per unit volume,
//! fg/(nm⁴·ns²) = GPa/nm², so that the pair force density c·s·V_j is in
//! fg/(nm²·ns²) = nN/nm³ (force per volume).

use crate::base::geometry::Vec3;

/// 3-D PMB micromodulus c = 18k/(πδ⁴) with k = 2E/3 (bond-based PD fixes
/// ν = 1/4), i.e. c = 12E/(πδ⁴) (Silling & Askari 2005, eq. 19).
pub fn micromodulus_3d(youngs_gpa: f64, horizon_nm: f64) -> f64 {
    let k = 2.0 * youngs_gpa / 3.0;
    18.0 * k / (std::f64::consts::PI * horizon_nm.powi(4))
}

/// Micromodulus of a discrete 1-D family calibrated so that a
/// representative interior node under uniaxial strain ε along `axis` has
/// the strain-energy density ½Eε². On a straight chain uniaxial strain is
/// uniaxial stress (no partner off the axis); a tube's family has partners
/// around its hoop, which contracts under axial stress, and is calibrated
/// by [`micromodulus_tube`] instead.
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

/// Lattice sums S_pq = Σ_j cos^pθ_j sin^qθ_j |ξ_j| V_j (nm⁴) of a tube
/// node's family, θ_j the angle between ξ_j and the tube's axis:
/// `[S40, S22, S04]`.
pub fn tube_sums(partners: &[(Vec3, f64)], axis: &Vec3) -> [f64; 3] {
    let a = axis.normalize();
    partners.iter().fold([0.0; 3], |[s40, s22, s04], (xi, v)| {
        let l = xi.norm();
        let c2 = (xi.dot(&a) / l).powi(2);
        let s2 = 1.0 - c2;
        let w = l * v;
        [s40 + c2 * c2 * w, s22 + c2 * s2 * w, s04 + s2 * s2 * w]
    })
}

/// Micromodulus of a tube (CNT) calibrated so that a representative
/// interior node under uniaxial axial *stress* (the tube's radius free to
/// contract, as a lone tube's lateral surface is traction-free) has the
/// strain-energy density ½Eε²: the tube's axial stiffness is E·(π D t).
///
/// Derivation (perinet's; PMB energy of Silling & Askari 2005, eq. 13:
/// w = ½ c s² |ξ| per unit volume squared, half to each node). All nodes of
/// a tube lie on one cylinder of radius R. Split a bond as
/// ξ = ξ_∥ a + ξ_⊥ (ξ_⊥ is the chord across the tube, normal to the axis
/// a). A homogeneous deformation that keeps the tube a circular cylinder —
/// axial strain ε_z (z → (1+ε_z) z) and hoop strain ε_θ (R → (1+ε_θ) R) —
/// scales ξ_∥ by 1+ε_z and ξ_⊥ by 1+ε_θ, so to first order
/// s = cos²θ ε_z + sin²θ ε_θ (cos θ = ξ·a/|ξ|) and node i stores
///
/// W = ¼ c Σ_j s_j² |ξ_j| V_j = ¼ c (S40 ε_z² + 2 S22 ε_z ε_θ + S04 ε_θ²)
///
/// per unit volume ([`tube_sums`]): the wall's membrane moduli are
/// C_zz = ½cS40, C_zθ = ½cS22, C_θθ = ½cS04 (GPa). Under uniaxial stress
/// along the axis ∂W/∂ε_θ = 0 gives ε_θ = −(S22/S04) ε_z (Poisson's ratio
/// ν = S22/S04, ≈ 1/3 as for any bond-based sheet) and
/// W = ¼ c (S40 − S22²/S04) ε_z². Setting W = ½Eε_z²:
///
/// c = 2E / (S40 − S22²/S04).
///
/// Every interior node of a tube is equivalent (rotation by 2π/n and
/// translation by a ring spacing map the lattice onto itself), so the
/// homogeneous field is the exact interior equilibrium and one node's
/// family calibrates them all; tests/cnt_modulus.rs recovers E from the
/// force across a mid-section. The uniaxial-strain modulus C_zz is larger
/// than E by S40/(S40 − S22²/S04) (1/(1 − ν²) on an isotropic sheet, 9/8 at
/// ν = 1/3). Without partners off the axis (S04 = 0) the hoop does not
/// couple and c = 2E/S40, [`micromodulus_1d`]'s value. The denominator is
/// positive (Cauchy–Schwarz: S22² ≤ S40 S04, equal only if every partner
/// makes the same angle with the axis, which the next ring's partner along
/// the axis rules out).
pub fn micromodulus_tube(youngs_gpa: f64, partners: &[(Vec3, f64)], axis: &Vec3) -> f64 {
    let [s40, s22, s04] = tube_sums(partners, axis);
    let free = if s04 > 0.0 {
        s40 - s22 * s22 / s04
    } else {
        s40
    };
    2.0 * youngs_gpa / free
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

    /// Three partners of unit volume about a node, the axis z: one along
    /// the axis ξ = (0, 0, 1), one across it ξ = (1, 0, 0), one at 45°
    /// ξ = (1, 0, 1) (|ξ| = √2, cos²θ = sin²θ = ½). By hand, with
    /// q = √2/4: S40 = S04 = 1 + q, S22 = q, so
    /// c = 2E(1 + q)/((1 + q)² − q²) = 2E(1 + q)/(1 + 2q) = (3 − √2)E,
    /// and ν = S22/S04 = q/(1 + q) = √2/(4 + √2).
    #[test]
    fn tube_formula_on_three_partners_by_hand() {
        let e = 2.0;
        let p = [
            (Vec3::new(0.0, 0.0, 1.0), 1.0),
            (Vec3::new(1.0, 0.0, 0.0), 1.0),
            (Vec3::new(1.0, 0.0, 1.0), 1.0),
        ];
        let c = micromodulus_tube(e, &p, &Vec3::z());
        let hand = (3.0 - 2f64.sqrt()) * e;
        assert!((c - hand).abs() < 1e-14 * hand, "{c} vs {hand}");
        // The energy density, with stretches from the deformed geometry:
        // axial strain ε with the hoop (x here) at ε_θ = −ν ε stores ½Eε²,
        // and any other ε_θ stores more.
        let nu = 2f64.sqrt() / (4.0 + 2f64.sqrt());
        let eps = 1e-6;
        let w = |eth: f64| {
            p.iter()
                .map(|(xi, v)| {
                    let y = Vec3::new(xi.x * (1.0 + eth), xi.y * (1.0 + eth), xi.z * (1.0 + eps));
                    let s = (y.norm() - xi.norm()) / xi.norm();
                    0.25 * c * s * s * xi.norm() * v
                })
                .sum::<f64>()
        };
        let w0 = w(-nu * eps);
        assert!((w0 / (0.5 * e * eps * eps) - 1.0).abs() < 1e-5, "{w0}");
        assert!(w(-nu * eps * 1.01) > w0 && w(-nu * eps * 0.99) > w0);
        // With the hoop held (ε_θ = 0) the node is stiffer: C_zz = ½cS40.
        let czz = 0.5 * c * (1.0 + 2f64.sqrt() / 4.0);
        assert!((w(0.0) / (0.5 * czz * eps * eps) - 1.0).abs() < 1e-5);
    }

    /// Two nodes, one partner along the axis: no hoop coupling, and the
    /// tube formula is the 1-D one, c = 2E/(|ξ| V).
    #[test]
    fn tube_formula_without_hoop_partners_is_the_1d_one() {
        let p = [(Vec3::new(0.0, 0.0, 1.5), 0.4)];
        let c = micromodulus_tube(3.0, &p, &Vec3::z());
        assert_eq!(c, micromodulus_1d(3.0, &p, &Vec3::z()));
        assert!((c - 2.0 * 3.0 / (1.5 * 0.4)).abs() < 1e-14 * c);
    }
}
