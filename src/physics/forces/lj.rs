//! The Lennard-Jones 12-6 pair law of the van der Waals term
//! ([`super::vdw`]): energy U(r) = 4ε[(σ/r)¹² − (σ/r)⁶] (aJ), optionally
//! shifted by −U(r_c), force F(r) = −dU/dr = (24ε/r)[2(σ/r)¹² − (σ/r)⁶]
//! (nN, positive repulsive), zero from the cutoff r_c on; below
//! r_cap = cap_factor·σ the force is held at F(r_cap) and the energy
//! continues linearly (C¹).

/// Energy and force (−dU/dr, positive repulsive) of the capped, optionally
/// shifted LJ 12-6 at distance r.
#[inline]
pub fn lj(eps: f64, sigma: f64, rc: f64, r_cap: f64, shift: bool, r: f64) -> (f64, f64) {
    LjCoef::new(eps, sigma, rc, r_cap, shift).eval(r)
}

/// Energy and force of the plain LJ 12-6 at r: 4ε[(σ/r)¹² − (σ/r)⁶] and
/// (24ε/r)[2(σ/r)¹² − (σ/r)⁶] (Lennard-Jones 1924).
#[inline]
fn lj_raw(eps: f64, sigma: f64, r: f64) -> (f64, f64) {
    let sr6 = (sigma / r).powi(6);
    let sr12 = sr6 * sr6;
    (
        4.0 * eps * (sr12 - sr6),
        24.0 * eps / r * (2.0 * sr12 - sr6),
    )
}

/// U''(r) of the plain LJ 12-6, nN/nm: 4ε(156 σ¹²/r¹⁴ − 42 σ⁶/r⁸)
/// (second derivative of 4ε[(σ/r)¹² − (σ/r)⁶]).
pub fn lj_curvature(eps: f64, sigma: f64, r: f64) -> f64 {
    let sr6 = (sigma / r).powi(6);
    4.0 * eps * (156.0 * sr6 * sr6 - 42.0 * sr6) / (r * r)
}

/// The capped, optionally shifted LJ 12-6 of one pair with its constants
/// evaluated once: the shift U(r_c), the cap's U(r_cap) and F(r_cap) (aJ,
/// nN) and r_c² (nm²). [`LjCoef::eval`] gives the bits of [`lj`].
#[derive(Clone, Copy, Debug)]
pub struct LjCoef {
    /// Well depth ε, aJ.
    pub eps: f64,
    /// σ, nm.
    pub sigma: f64,
    /// Cutoff r_c, nm.
    pub rc: f64,
    /// r_c², nm².
    pub rc2: f64,
    /// r_cap, nm.
    pub r_cap: f64,
    /// r_cap², nm².
    r_cap2: f64,
    /// σ², nm².
    sigma2: f64,
    /// 24ε/σ², aJ/nm² (F/r = (24ε/σ²) s (2s⁶ − s³), s = σ²/r²).
    c24: f64,
    u_shift: f64,
    u_cap: f64,
    f_cap: f64,
}

impl LjCoef {
    /// The constants for ε (aJ), σ, r_c and r_cap (nm) and the shift.
    pub fn new(eps: f64, sigma: f64, rc: f64, r_cap: f64, shift: bool) -> LjCoef {
        let (u_cap, f_cap) = lj_raw(eps, sigma, r_cap);
        LjCoef {
            eps,
            sigma,
            rc,
            rc2: rc * rc,
            r_cap,
            r_cap2: r_cap * r_cap,
            sigma2: sigma * sigma,
            c24: 24.0 * eps / (sigma * sigma),
            u_shift: if shift { lj_raw(eps, sigma, rc).0 } else { 0.0 },
            u_cap,
            f_cap,
        }
    }

    /// Energy and force at r: zero from r_c on, the force held at
    /// F(r_cap) below r_cap with the energy linear (C¹).
    #[inline]
    pub fn eval(&self, r: f64) -> (f64, f64) {
        if r >= self.rc {
            return (0.0, 0.0);
        }
        if r < self.r_cap {
            return (
                self.u_cap + self.f_cap * (self.r_cap - r) - self.u_shift,
                self.f_cap,
            );
        }
        let (u, f) = lj_raw(self.eps, self.sigma, r);
        (u - self.u_shift, f)
    }

    /// The plain range from the squared distance alone, with no root:
    /// `Some((U, F/r))` (aJ, nN/nm) for r_cap² ≤ r² < r_c², from
    /// s = σ²/r²: U = 4ε(s⁶ − s³) − U(r_c) and F/r = (24ε/σ²) s (2s⁶ − s³)
    /// (the LJ 12-6 of [`lj_raw`] with (σ/r)⁶ = s³; one division).
    /// None outside that range (beyond the cutoff, under the cap, or a
    /// NaN distance): the caller takes [`LjCoef::eval`] at r.
    #[inline]
    pub fn eval_r2(&self, r2: f64) -> Option<(f64, f64)> {
        if !(r2 >= self.r_cap2 && r2 < self.rc2) {
            return None;
        }
        let s = self.sigma2 / r2;
        let s3 = s * s * s;
        let s6 = s3 * s3;
        Some((
            4.0 * self.eps * (s6 - s3) - self.u_shift,
            self.c24 * s * (2.0 * s6 - s3),
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// −dU/dr by central differences matches F to 1e-6 relative, below
    /// the cap, between cap and cutoff, shifted or not.
    #[test]
    fn force_is_minus_the_energy_derivative() {
        let (eps, sigma) = (0.0081, 0.891);
        for shift in [false, true] {
            for cap in [0.9, crate::base::units::TWO_POW_SIXTH] {
                let p = LjCoef::new(eps, sigma, 2.5 * sigma, cap * sigma, shift);
                for k in 1..200 {
                    let r = 0.5 * sigma + 2.0 * sigma * f64::from(k) / 200.0;
                    if (r - p.r_cap).abs() < 1e-4 || (r - p.rc).abs() < 1e-4 {
                        continue;
                    }
                    let h = 1e-6 * sigma;
                    let fd = -(p.eval(r + h).0 - p.eval(r - h).0) / (2.0 * h);
                    let f = p.eval(r).1;
                    assert!(
                        (fd - f).abs() <= 1e-6 * eps / sigma + 1e-6 * f.abs(),
                        "{r}: {fd} vs {f}"
                    );
                }
            }
        }
    }

    /// The root-free plain range gives U and F/r of [`LjCoef::eval`] to
    /// round-off (1e-14 of the value plus the well's scale) over the whole
    /// range r_cap ≤ r < r_c, shifted or not, and declines outside it.
    #[test]
    fn plain_range_from_r2_matches_eval() {
        let (eps, sigma) = (0.0081, 0.891);
        for shift in [false, true] {
            for cap in [0.9, crate::base::units::TWO_POW_SIXTH] {
                let p = LjCoef::new(eps, sigma, 2.5 * sigma, cap * sigma, shift);
                let mut inside = 0;
                for k in 0..=400 {
                    let r = 0.5 * sigma + 2.2 * sigma * f64::from(k) / 400.0;
                    let Some((u2, fr2)) = p.eval_r2(r * r) else {
                        assert!(
                            r < p.r_cap * (1.0 + 1e-15) || r >= p.rc * (1.0 - 1e-15),
                            "{r}"
                        );
                        continue;
                    };
                    inside += 1;
                    let (u, f) = p.eval(r);
                    assert!(
                        (u2 - u).abs() <= 1e-14 * (u.abs() + eps),
                        "U at {r}: {u2} vs {u}"
                    );
                    let tol = 1e-14 * (f.abs() + eps / sigma);
                    assert!((fr2 * r - f).abs() <= tol, "F at {r}: {} vs {f}", fr2 * r);
                }
                assert!(inside > 100, "{inside} points in the plain range");
                assert_eq!(p.eval_r2(f64::NAN), None);
                assert_eq!(p.eval_r2(p.rc2), None);
            }
        }
    }

    /// Hand values: U(2^(1/6)σ) = −ε with F = 0; U(σ) = 0 with
    /// F = 24ε/σ; shifted, U(r_c) → 0 from inside.
    #[test]
    fn hand_values() {
        let (eps, sigma) = (0.5, 1.0);
        let p = LjCoef::new(eps, sigma, 2.5, 0.5, false);
        let rmin = crate::base::units::TWO_POW_SIXTH;
        let (u, f) = p.eval(rmin);
        assert!((u + eps).abs() < 1e-15 && f.abs() < 1e-14, "{u} {f}");
        let (u, f) = p.eval(sigma);
        assert!(u.abs() < 1e-15 && (f - 24.0 * eps).abs() < 1e-13, "{u} {f}");
        let s = LjCoef::new(eps, sigma, 2.5, 0.5, true);
        assert!(s.eval(2.5 * (1.0 - 1e-12)).0.abs() < 1e-10);
        assert_eq!(s.eval(2.5), (0.0, 0.0));
        assert!((lj_curvature(eps, sigma, rmin) - 57.146_437_8 * eps).abs() < 1e-6);
    }
}
