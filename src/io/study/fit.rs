//! Power-law fits y = a·x^b by least squares on log–log axes, with the
//! 95 % confidence interval of b from Student's t distribution (its
//! quantile computed here: [`t_quantile`]).

use serde::Serialize;

/// A power-law fit y = a·x^b.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PowerFit {
    /// The exponent b (slope of ln y on ln x).
    pub exponent: f64,
    /// The prefactor a = exp(intercept), in the unit of y.
    pub prefactor: f64,
    /// Lower end of the 95 % confidence interval of b; `None` with two
    /// points (no degree of freedom left).
    pub exponent_ci_low: Option<f64>,
    /// Upper end of the 95 % confidence interval of b.
    pub exponent_ci_high: Option<f64>,
    /// Points fitted.
    pub n: usize,
    /// Coefficient of determination of the log–log line,
    /// 1 − SS_res / SS_tot; `None` when every ln y is the same.
    pub r2: Option<f64>,
}

/// The least-squares fit of ln y = ln a + b ln x over `points` (x, y):
/// b = S_xy / S_xx, ln a = mean(ln y) − b mean(ln x); the standard error
/// of b is sqrt(SS_res / (n − 2) / S_xx) and its 95 % interval
/// b ± t_{0.975, n−2} · se (any regression text, e.g. Montgomery & Runger,
/// *Applied Statistics and Probability for Engineers*, §11-5). `Err` says
/// why there is no fit: a point not finite or not above zero, fewer than
/// two distinct x.
pub fn power_fit(points: &[(f64, f64)]) -> Result<PowerFit, String> {
    if let Some(p) = points
        .iter()
        .find(|(x, y)| !(x.is_finite() && y.is_finite() && *x > 0.0 && *y > 0.0))
    {
        return Err(format!("the point ({}, {}) is not above zero on both axes (a log–log fit needs positive values)", p.0, p.1));
    }
    let n = points.len();
    let lx: Vec<f64> = points.iter().map(|p| p.0.ln()).collect();
    let ly: Vec<f64> = points.iter().map(|p| p.1.ln()).collect();
    let nf = n as f64;
    let (mx, my) = (lx.iter().sum::<f64>() / nf, ly.iter().sum::<f64>() / nf);
    let sxx: f64 = lx.iter().map(|x| (x - mx) * (x - mx)).sum();
    if n < 2 || sxx <= 0.0 {
        return Err(format!("{n} points with fewer than two distinct x"));
    }
    let sxy: f64 = lx.iter().zip(&ly).map(|(x, y)| (x - mx) * (y - my)).sum();
    let b = sxy / sxx;
    let c = my - b * mx;
    let ss_res: f64 = lx
        .iter()
        .zip(&ly)
        .map(|(x, y)| (y - c - b * x).powi(2))
        .sum();
    let ss_tot: f64 = ly.iter().map(|y| (y - my) * (y - my)).sum();
    let half = (n > 2).then(|| {
        let se = (ss_res / (nf - 2.0) / sxx).sqrt();
        t_quantile(0.975, (n - 2) as f64) * se
    });
    Ok(PowerFit {
        exponent: b,
        prefactor: c.exp(),
        exponent_ci_low: half.map(|h| b - h),
        exponent_ci_high: half.map(|h| b + h),
        n,
        r2: (ss_tot > 0.0).then(|| 1.0 - ss_res / ss_tot),
    })
}

/// ln Γ(x) for x > 0 by the Lanczos approximation (g = 7, 9 terms;
/// Press et al., *Numerical Recipes*, 3rd ed., §6.1; ~1e-15 relative),
/// with the reflection formula below ½.
pub fn ln_gamma(x: f64) -> f64 {
    const G: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        let pi = std::f64::consts::PI;
        return (pi / (pi * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let t = x + 7.5;
    let s = G[1..]
        .iter()
        .enumerate()
        .fold(G[0], |s, (k, g)| s + g / (x + k as f64 + 1.0));
    0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + s.ln()
}

/// The regularized incomplete beta function I_x(a, b) by its continued
/// fraction, evaluated with the modified Lentz method (Numerical Recipes,
/// 3rd ed., §6.4, `betacf`), on the side where it converges fast.
pub fn incomplete_beta(x: f64, a: f64, b: f64) -> f64 {
    if x <= 0.0 {
        return 0.0;
    }
    if x >= 1.0 {
        return 1.0;
    }
    let ln_front = ln_gamma(a + b) - ln_gamma(a) - ln_gamma(b) + a * x.ln() + b * (1.0 - x).ln();
    if x < (a + 1.0) / (a + b + 2.0) {
        ln_front.exp() * beta_fraction(x, a, b) / a
    } else {
        1.0 - ln_front.exp() * beta_fraction(1.0 - x, b, a) / b
    }
}

/// The continued fraction of I_x(a, b) (Numerical Recipes' `betacf`).
fn beta_fraction(x: f64, a: f64, b: f64) -> f64 {
    const TINY: f64 = 1e-300;
    let (qab, qap, qam) = (a + b, a + 1.0, a - 1.0);
    let mut c = 1.0;
    let mut d = 1.0 - qab * x / qap;
    d = if d.abs() < TINY { TINY } else { d }.recip();
    let mut h = d;
    for m in 1..10_000 {
        let m = m as f64;
        let m2 = 2.0 * m;
        for aa in [
            m * (b - m) * x / ((qam + m2) * (a + m2)),
            -(a + m) * (qab + m) * x / ((a + m2) * (qap + m2)),
        ] {
            d = 1.0 + aa * d;
            d = if d.abs() < TINY { TINY } else { d }.recip();
            c = 1.0 + aa / c;
            c = if c.abs() < TINY { TINY } else { c };
            h *= d * c;
        }
        if (d * c - 1.0).abs() < 1e-16 {
            break;
        }
    }
    h
}

/// The CDF of Student's t distribution with `nu` degrees of freedom:
/// for t ≥ 0, 1 − ½ I_{ν/(ν+t²)}(ν/2, ½) (Abramowitz & Stegun 26.7.1
/// with 26.5.27); symmetric about 0.
pub fn t_cdf(t: f64, nu: f64) -> f64 {
    let tail = 0.5 * incomplete_beta(nu / (nu + t * t), 0.5 * nu, 0.5);
    if t >= 0.0 {
        1.0 - tail
    } else {
        tail
    }
}

/// The quantile t_{p, ν} of Student's t distribution (p in (0, 1)), by
/// bisection of [`t_cdf`] to the last bit.
pub fn t_quantile(p: f64, nu: f64) -> f64 {
    if p < 0.5 {
        return -t_quantile(1.0 - p, nu);
    }
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    while t_cdf(hi, nu) < p && hi < 1e300 {
        hi *= 2.0;
    }
    for _ in 0..2000 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if t_cdf(mid, nu) < p {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}
