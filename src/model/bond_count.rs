//! The guards of bond formation: the most bond entries a model may have
//! here, the count of a network's entries before any is allocated, and the
//! bound on a pair term's neighbour list, each refusing with the field
//! that sets it.

use crate::base::error::{Error, Result};
use crate::base::geometry::Vec3;
use crate::base::neighbors;
use crate::input::scene::BondsSpec;
use crate::model::network::{BodyKind, Network};

/// Bytes a bond entry takes while the bonds are formed (an estimate of the
/// peak: the row entry, 40, the neighbour search's partner, 4, the
/// family's partner and two parameter indices, 12, and for a wavy fiber a
/// parameter set of its own with its hash entry, about 44).
pub const BUILD_BYTES_PER_ENTRY: u64 = 100;

/// Most bond entries a model may have whatever the memory: i32::MAX / 4 − 2
/// (the AVX2 loop gathers a family's parameter table at 4 × an i32 index,
/// a wavy fiber has about one parameter set per entry plus the broken
/// bond's, and the model's check wants the table below i32::MAX / 4).
pub const MAX_BOND_ENTRIES: u64 = (i32::MAX / 4 - 2) as u64;

pub use crate::base::bounded::total_memory;

/// The bond entries (two per bond) bond formation may allocate here: the
/// smaller of [`MAX_BOND_ENTRIES`] and half the machine's memory at
/// [`BUILD_BYTES_PER_ENTRY`] each; and why that bound.
pub fn max_bond_entries() -> (u64, String) {
    let by_mem = total_memory().map(|m| (m / 2 / BUILD_BYTES_PER_ENTRY, m));
    match by_mem {
        Some((e, m)) if e < MAX_BOND_ENTRIES => (
            e,
            format!(
                "half of this machine's {:.1} GiB of memory at {BUILD_BYTES_PER_ENTRY} bytes per entry",
                m as f64 / (1u64 << 30) as f64
            ),
        ),
        _ => (
            MAX_BOND_ENTRIES,
            "the bond loop's 32-bit parameter indices".into(),
        ),
    }
}

/// Bond entries of a chain of `len` nodes bonded to `m` nodes on each side:
/// 2 Σ_{k=1..m'} (len − k) with m' = min(m, len − 1).
pub(super) fn chain_entries(len: usize, m: usize) -> u128 {
    let (l, k) = (len as u128, m.min(len.saturating_sub(1)) as u128);
    2 * (k * l - k * (k + 1) / 2)
}

/// The search for crossover and interface bonds: the fiber and CNT
/// positions, the cutoff, the pair filter, and the field (and value) that
/// sets the cutoff.
pub(super) type CrossSearch<'a> = (
    &'a [Vec3],
    f64,
    &'a (dyn Fn(usize, usize) -> bool + Sync),
    (&'a str, String),
);

/// Refuses, before anything is allocated, a bond formation whose entries
/// would exceed [`max_bond_entries`]: a cheap bound first
/// ([`entry_bound`]), and only when it is above the limit an exact count
/// (the fibers' in closed form, the rest with [`neighbors::count_within`],
/// stopping at the limit). The error names `bonds.horizon_factor` (a
/// body's own bonds) or the crossover or interface distance (the search
/// between bodies), with the estimated entries and memory.
pub(super) fn check_bond_count(
    net: &Network,
    spec: &BondsSpec,
    m: usize,
    cross: Option<CrossSearch<'_>>,
) -> Result<()> {
    let (limit, why) = max_bond_entries();
    if entry_bound(net, m, cross.as_ref()) <= limit as u128 {
        return Ok(());
    }
    let refusal = Refusal { limit, why: &why };
    let total = count_own_entries(net, spec, m, &refusal)?;
    match cross {
        Some(search) => count_cross_entries(total, search, &refusal),
        None => Ok(()),
    }
}

/// The cheap bound on the entries: n_b(n_b − 1) per body (a fiber's in
/// closed form) and for the crossover search.
fn entry_bound(net: &Network, m: usize, cross: Option<&CrossSearch<'_>>) -> u128 {
    let pairs = |n: usize| (n as u128) * (n as u128).saturating_sub(1);
    let own = |b: &crate::model::network::Body| match b.kind {
        BodyKind::Fiber => chain_entries(b.len, m),
        _ => pairs(b.len),
    };
    net.bodies.iter().map(own).sum::<u128>() + cross.map_or(0, |c| pairs(c.0.len()))
}

/// The limit of [`check_bond_count`] and why it is that, for its refusals.
struct Refusal<'a> {
    limit: u64,
    why: &'a str,
}

impl Refusal<'_> {
    /// The error naming `field` = `value`: the bonds would need `entries`
    /// entries, `how.0` "at least" (an exact count stopped at the limit) or
    /// "about" (extrapolated), `how.1` what was counted.
    fn error(&self, field: &str, value: String, entries: u128, how: (&str, String)) -> Error {
        let (limit, why) = (self.limit, self.why);
        let gib = entries as f64 * BUILD_BYTES_PER_ENTRY as f64 / (1u64 << 30) as f64;
        Error::invalid(
            field,
            value,
            format!(
                "the bonds would need {} {entries} entries (two per bond{}), about {gib:.1} GiB while they are formed, above the {limit} entries allowed ({why}): lower it",
                how.0, how.1
            ),
        )
    }
}

/// Counts the bodies' own entries exactly (a lattice body's with
/// [`neighbors::count_within`], stopping at what the limit leaves),
/// refusing once they pass the limit; returns their total.
fn count_own_entries(
    net: &Network,
    spec: &BondsSpec,
    m: usize,
    refusal: &Refusal<'_>,
) -> Result<u128> {
    let limit = refusal.limit;
    let horizon = || format!("{:?}", spec.horizon_factor);
    let mut total: u128 = 0;
    for b in &net.bodies {
        total += match b.kind {
            BodyKind::Fiber => chain_entries(b.len, m),
            _ => {
                let g = &net.groups[b.group as usize];
                let left = (limit as u128).saturating_sub(total) as u64;
                let pos = &net.nodes.position[b.range()];
                let delta = spec.horizon_factor * g.spacing_nm;
                match neighbors::count_within(pos, delta, |_, _| true, left) {
                    Ok(c) => c as u128,
                    Err((counted, scanned)) => {
                        let est = total + counted as u128 * b.len as u128 / scanned as u128;
                        return Err(refusal.error(
                            "bonds.horizon_factor",
                            horizon(),
                            est,
                            (
                                "about",
                                format!(
                                    "; counted on {scanned} of the {} nodes of `{}`",
                                    b.len, g.name
                                ),
                            ),
                        ));
                    }
                }
            }
        };
        if total > limit as u128 {
            return Err(refusal.error(
                "bonds.horizon_factor",
                horizon(),
                total,
                ("at least", String::new()),
            ));
        }
    }
    Ok(total)
}

/// Counts the entries of the search between bodies on top of the bodies'
/// own `total`, refusing them (naming the search's field) when they would
/// pass the limit.
fn count_cross_entries(
    total: u128,
    (sub, cut, keep, (field, value)): CrossSearch<'_>,
    refusal: &Refusal<'_>,
) -> Result<()> {
    let left = (refusal.limit as u128).saturating_sub(total) as u64;
    if let Err((counted, scanned)) = neighbors::count_within(sub, cut, keep, left) {
        let est = total + counted as u128 * sub.len() as u128 / scanned as u128;
        return Err(refusal.error(
            field,
            value,
            est,
            (
                "about",
                format!(
                    "; counted on {scanned} of the {} fiber and CNT nodes searched",
                    sub.len()
                ),
            ),
        ));
    }
    Ok(())
}

/// Refuses, before a pair term's neighbour list is allocated, a list whose
/// entries (two per pair of nodes within `reach_nm` of each other at
/// `pos`) would exceed [`max_bond_entries`]: the cheap bound n(n − 1)
/// first, then [`neighbors::count_within`] stopping at the limit. The
/// error names `field` = `value` (the knob that sets the reach: the
/// contact range, the van der Waals cutoff, a skin) with the estimated
/// entries.
pub fn check_pair_count(pos: &[Vec3], reach_nm: f64, field: &str, value: String) -> Result<()> {
    let (limit, why) = max_bond_entries();
    let n = pos.len() as u128;
    if n * n.saturating_sub(1) <= limit as u128 {
        return Ok(());
    }
    match neighbors::count_within(pos, reach_nm, |_, _| true, limit) {
        Ok(_) => Ok(()),
        Err((counted, scanned)) => {
            let est = counted as u128 * n / scanned.max(1) as u128;
            Err(Error::invalid(
                field,
                value,
                format!(
                    "a pair list of the nodes within {} nm of each other would need about {est} entries (two per pair; counted on {scanned} of the {n} nodes), above the {limit} entries allowed ({why}): lower it",
                    crate::base::error::fmt_num(reach_nm)
                ),
            ))
        }
    }
}

/// Partners of an index-distance chain: m = floor(horizon_factor) nodes on
/// each side (1e-9 tolerance so that m = 3.0 gives 3).
pub fn chain_reach(horizon_factor: f64) -> usize {
    (horizon_factor + 1e-9).floor() as usize
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The closed form the bond-count guard uses is the count of the
    /// chain's partner loop.
    #[test]
    fn chain_entries_is_the_partner_loop_count() {
        for len in 0..40usize {
            for m in 0..45usize {
                let mut n = 0u128;
                for a in 0..len {
                    let (lo, hi) = (a.saturating_sub(m), (a + m).min(len - 1));
                    n += (hi - lo) as u128;
                }
                assert_eq!(chain_entries(len, m), n, "len {len}, m {m}");
            }
        }
    }
}
