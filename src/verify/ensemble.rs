//! The paper's answers, statistically: a seed ensemble measured again
//! against the committed one, quantity by quantity.
//!
//! A quantity passes when the two ensemble means lie within
//! [`Z_LIMIT`] combined standard errors, |m₁ − m₂| ≤ 2 √(s₁²/n₁ + s₂²/n₂)
//! (the standard error of a difference of independent means), or when the
//! two ensembles hold the same values bit for bit. The energy ledger's
//! residual is a tolerance, not an answer: it passes when it does not
//! grow by more than that ([`Sense::NotAbove`]). It fails closed: a
//! quantity that cannot be compared (fewer than two seeds on a side whose
//! values differ, a value that is not finite, ensembles of different
//! seeds, no quantity at all) is a failure, named with its reason.

use super::reproduce::{AtTime, Measures};

/// Combined standard errors within which two ensemble means agree.
pub const Z_LIMIT: f64 = 2.0;

/// How a quantity's two means are compared.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Sense {
    /// An answer of the model: it must not move either way.
    Either,
    /// An error measure: it must not grow (a fall is an improvement).
    NotAbove,
}

/// One quantity of a run: its label (with its unit), its value and how
/// it is compared.
pub type Quantity = (String, Box<dyn Fn(&Measures) -> f64>, Sense);

/// A quantity at one paper time: its label and its field.
type AtField = (String, fn(&AtTime) -> f64);

/// The quantities of `validation/PAPER.md`'s tables for a test whose
/// paper times are `times` (ns), in the tables' order, less the wall time
/// (a property of the machine, not of the model).
pub fn quantities(times: &[f64]) -> Vec<Quantity> {
    let mut q: Vec<Quantity> = vec![(
        "broken-bond fraction (end)".into(),
        Box::new(|m: &Measures| m.broken_fraction),
        Sense::Either,
    )];
    for (k, &time) in times.iter().enumerate() {
        let at = move |m: &Measures| m.at.get(k).cloned();
        let per_time: [AtField; 6] = [
            (format!("mean damage at {time} ns"), |a| a.damage_mean),
            (
                format!("largest intact cluster at {time} ns (fraction of nodes)"),
                |a| a.largest_cluster_fraction,
            ),
            (format!("fragments of ≥ 10 nodes at {time} ns"), |a| {
                a.fragments as f64
            }),
            (format!("strain energy at {time} ns (aJ)"), |a| a.strain_aj),
            (format!("van der Waals energy at {time} ns (aJ)"), |a| {
                a.vdw_aj
            }),
            (format!("kinetic energy at {time} ns (aJ)"), |a| {
                a.kinetic_aj
            }),
        ];
        for (label, f) in per_time {
            q.push((
                label,
                Box::new(move |m| at(m).map_or(f64::NAN, |a| f(&a))),
                Sense::Either,
            ));
        }
    }
    q.push((
        "peak force along the pulled boundary's velocity (nN)".into(),
        Box::new(|m: &Measures| m.peaks.first().map_or(f64::NAN, |p| p.peak_nn)),
        Sense::Either,
    ));
    q.push((
        "peak of the filtered force (nN)".into(),
        Box::new(|m: &Measures| m.peaks.first().map_or(f64::NAN, |p| p.peak_filtered_nn)),
        Sense::Either,
    ));
    q.push((
        "ledger residual / peak kinetic energy".into(),
        Box::new(|m: &Measures| m.residual_ratio),
        Sense::NotAbove,
    ));
    q
}

/// Mean and sample variance (over n − 1; NaN for fewer than two values).
pub fn mean_var(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    if v.len() < 2 {
        return (m, f64::NAN);
    }
    (
        m,
        v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (n - 1.0),
    )
}

/// Mean and standard error of the mean (sample standard deviation over
/// √n; NaN for fewer than two values).
pub fn mean_se(v: &[f64]) -> (f64, f64) {
    let (m, var) = mean_var(v);
    (m, (var / v.len() as f64).sqrt())
}

/// The verdict on one quantity.
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    /// The quantity's label.
    pub quantity: String,
    /// Committed ensemble: mean and standard error.
    pub committed: (f64, f64),
    /// Measured again: mean and standard error.
    pub today: (f64, f64),
    /// (today's mean − the committed mean) over the combined standard
    /// error (0 when identical; NaN when it cannot be formed).
    pub z: f64,
    /// None: passes; Some(why): fails.
    pub failure: Option<String>,
}

/// Compares each quantity of two ensembles of the same seeds (`committed`
/// and `today`, run i of one with run i of the other's seed): see the
/// module's rule. Returns one row per quantity; an empty or mismatched
/// input gives a single failing row.
pub fn compare(
    quantities: &[Quantity],
    committed: &[(u64, &Measures)],
    today: &[(u64, &Measures)],
) -> Vec<Row> {
    let seeds = |v: &[(u64, &Measures)]| {
        let mut s: Vec<u64> = v.iter().map(|x| x.0).collect();
        s.sort_unstable();
        s
    };
    let whole = |why: String| {
        vec![Row {
            quantity: "(the ensemble)".into(),
            committed: (f64::NAN, f64::NAN),
            today: (f64::NAN, f64::NAN),
            z: f64::NAN,
            failure: Some(why),
        }]
    };
    if committed.is_empty() || quantities.is_empty() {
        return whole("nothing to compare: no committed runs or no quantities".into());
    }
    if seeds(committed) != seeds(today) {
        return whole(format!(
            "the seeds differ: committed {:?}, measured {:?}",
            seeds(committed),
            seeds(today)
        ));
    }
    quantities
        .iter()
        .map(|(label, f, sense)| {
            let a: Vec<f64> = committed.iter().map(|(_, m)| f(m)).collect();
            let b: Vec<f64> = today.iter().map(|(_, m)| f(m)).collect();
            row(label, *sense, &a, &b)
        })
        .collect()
}

/// The verdict on one quantity's values `a` (committed) and `b`.
fn row(label: &str, sense: Sense, a: &[f64], b: &[f64]) -> Row {
    let (ca, cb) = (mean_se(a), mean_se(b));
    let mut r = Row {
        quantity: label.to_string(),
        committed: ca,
        today: cb,
        z: f64::NAN,
        failure: None,
    };
    let identical = a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits());
    if let Some(x) = a.iter().chain(b).find(|x| !x.is_finite()) {
        r.failure = Some(format!("a value is not finite ({x})"));
    } else if identical {
        r.z = 0.0;
    } else if a.len() < 2 || b.len() < 2 {
        r.failure = Some(format!(
            "the values differ and {} and {} seeds give no standard error",
            a.len(),
            b.len()
        ));
    } else {
        // Standard error of the difference of two independent means.
        let se = (ca.1 * ca.1 + cb.1 * cb.1).sqrt();
        // z signed as today − committed.
        let diff = cb.0 - ca.0;
        r.z = if diff == 0.0 { 0.0 } else { diff / se };
        let over = match sense {
            Sense::Either => r.z.abs() > Z_LIMIT,
            Sense::NotAbove => r.z > Z_LIMIT,
        };
        if r.z.is_nan() || over {
            r.failure = Some(format!(
                "today's mean is {:+.2} combined standard errors from the committed one (limit {}{Z_LIMIT})",
                r.z,
                if sense == Sense::NotAbove { "+" } else { "±" }
            ));
        }
    }
    r
}

#[cfg(test)]
mod tests {
    use super::*;

    fn m(broken_fraction: f64) -> Measures {
        Measures {
            broken_fraction,
            ..Default::default()
        }
    }

    fn q() -> Vec<Quantity> {
        vec![(
            "broken fraction".into(),
            Box::new(|m: &Measures| m.broken_fraction),
            Sense::Either,
        )]
    }

    fn cmp(a: &[f64], b: &[f64]) -> Row {
        let (ma, mb): (Vec<Measures>, Vec<Measures>) = (
            a.iter().map(|&x| m(x)).collect(),
            b.iter().map(|&x| m(x)).collect(),
        );
        let ra: Vec<(u64, &Measures)> = ma.iter().enumerate().map(|(i, x)| (i as u64, x)).collect();
        let rb: Vec<(u64, &Measures)> = mb.iter().enumerate().map(|(i, x)| (i as u64, x)).collect();
        compare(&q(), &ra, &rb).remove(0)
    }

    /// By hand: a = [0.1, 0.3] (mean 0.2, sd √0.02, SE 0.1) and
    /// b = [0.2, 0.4] (mean 0.3, SE 0.1) give z = 0.1/√0.02 = 0.7071.
    #[test]
    fn z_of_two_small_ensembles_by_hand() {
        let r = cmp(&[0.1, 0.3], &[0.2, 0.4]);
        assert!((r.z - 0.1 / 0.02f64.sqrt()).abs() < 1e-12, "{r:?}");
        assert_eq!(r.failure, None);
    }

    /// A shift of three combined standard errors fails, one passes.
    #[test]
    fn shifted_means_fail_beyond_two_standard_errors() {
        let a = [1.0, 2.0, 3.0, 4.0, 5.0];
        let se = (mean_se(&a).1.powi(2) * 2.0).sqrt();
        let b3: Vec<f64> = a.iter().map(|x| x + 3.0 * se).collect();
        let b1: Vec<f64> = a.iter().map(|x| x + 1.0 * se).collect();
        assert!(cmp(&a, &b3).failure.is_some());
        assert_eq!(cmp(&a, &b1).failure, None);
        let down: Vec<f64> = a.iter().map(|x| x - 3.0 * se).collect();
        assert!(cmp(&a, &down).failure.is_some());
        // An error measure may fall, not grow.
        assert_eq!(row("r", Sense::NotAbove, &a, &down).failure, None);
        assert!(row("r", Sense::NotAbove, &a, &b3).failure.is_some());
        assert!((row("r", Sense::NotAbove, &a, &down).z + 3.0).abs() < 1e-12);
    }

    /// Fails closed: NaN, a single differing seed, zero spread with a
    /// difference, different seeds, nothing at all.
    #[test]
    fn what_cannot_be_compared_fails() {
        assert!(cmp(&[0.1, f64::NAN], &[0.1, f64::NAN]).failure.is_some());
        assert!(cmp(&[0.1], &[0.2]).failure.is_some());
        assert!(cmp(&[0.1, 0.1], &[0.2, 0.2]).failure.is_some());
        assert_eq!(cmp(&[0.1], &[0.1]).failure, None);
        let (x, y) = (m(0.1), m(0.1));
        assert!(compare(&q(), &[(0, &x)], &[(1, &y)])[0].failure.is_some());
        assert!(compare(&q(), &[], &[])[0].failure.is_some());
        assert!(compare(&[], &[(0, &x)], &[(0, &y)])[0].failure.is_some());
    }

    /// A paper time the runs lack gives NaN, a failure.
    #[test]
    fn a_missing_paper_time_fails() {
        let qs = quantities(&[4.5]);
        let (x, y) = (m(0.1), m(0.1));
        let rows = compare(&qs, &[(0, &x), (1, &y)], &[(0, &x), (1, &y)]);
        assert!(rows
            .iter()
            .any(|r| r.quantity.contains("4.5") && r.failure.is_some()));
    }
}
