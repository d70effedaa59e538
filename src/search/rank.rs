//! Ranking of search results and their Pareto sets.
//!
//! Order: verified feasible networks first, then the unverified, the infeasible (by
//! ψ_peak) and the failed (by key). Among the feasible, sorted by ψ_peak, a *near-tie group*
//! is led by the lowest ψ_peak not yet grouped and holds every network within
//! [`NEAR_TIE`] (0.1 %) of the leader's ψ_peak; inside a group the order is second peak, then
//! t_settle (unsettled last), then ψ_peak, then the key. Leading by the lowest value (rather
//! than chaining neighbours) keeps a group's width at 0.1 % however many devices tie.

use super::network::{NetworkResult, NetworkStatus};
use std::cmp::Ordering;

/// Relative ψ_peak difference below which two devices are a near-tie.
pub const NEAR_TIE: f64 = 1e-3;

/// A ranking of results (indices into the slice given to [`rank`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Ranking {
    /// Every result, best first.
    pub order: Vec<usize>,
    /// The best feasible result of each element count (count, index), by count.
    pub best_by_elements: Vec<(usize, usize)>,
    /// The best feasible result of each composition ((#k, #c, #b), index), by composition.
    pub best_by_composition: Vec<([usize; 3], usize)>,
    /// The best feasible result of each inerter count (count, index), by count.
    pub best_by_inerters: Vec<(usize, usize)>,
}

fn class(r: &NetworkResult) -> u8 {
    match r.status {
        NetworkStatus::Feasible => 0,
        NetworkStatus::Unverified => 1,
        NetworkStatus::Infeasible => 2,
        NetworkStatus::Failed => 3,
    }
}

fn psi(r: &NetworkResult) -> f64 {
    r.psi_peak.unwrap_or(f64::INFINITY)
}

fn tie_break(a: &NetworkResult, b: &NetworkResult) -> Ordering {
    let sp = |r: &NetworkResult| r.second_peak.unwrap_or(f64::INFINITY);
    let ts = |r: &NetworkResult| r.t_settle.unwrap_or(f64::INFINITY);
    sp(a)
        .total_cmp(&sp(b))
        .then(ts(a).total_cmp(&ts(b)))
        .then(psi(a).total_cmp(&psi(b)))
        .then(a.key.cmp(&b.key))
}

/// Ranks `results` (see the module doc).
pub fn rank(results: &[NetworkResult]) -> Ranking {
    let mut by_class: Vec<usize> = (0..results.len()).collect();
    by_class.sort_by(|&i, &j| {
        let (a, b) = (&results[i], &results[j]);
        class(a)
            .cmp(&class(b))
            .then(psi(a).total_cmp(&psi(b)))
            .then(a.key.cmp(&b.key))
    });
    let feasible = by_class
        .iter()
        .take_while(|&&i| results[i].status == NetworkStatus::Feasible)
        .count();
    let mut order = Vec::with_capacity(results.len());
    let mut start = 0;
    while start < feasible {
        let lead = psi(&results[by_class[start]]);
        let end = (start..feasible)
            .find(|&i| psi(&results[by_class[i]]) > lead * (1.0 + NEAR_TIE))
            .unwrap_or(feasible);
        let mut group = by_class[start..end].to_vec();
        group.sort_by(|&i, &j| tie_break(&results[i], &results[j]));
        order.extend(group);
        start = end;
    }
    order.extend_from_slice(&by_class[feasible..]);

    let mut best_by_elements: Vec<(usize, usize)> = Vec::new();
    let mut best_by_composition: Vec<([usize; 3], usize)> = Vec::new();
    let mut best_by_inerters: Vec<(usize, usize)> = Vec::new();
    for &i in &order[..feasible] {
        let r = &results[i];
        if !best_by_elements.iter().any(|(n, _)| *n == r.elements) {
            best_by_elements.push((r.elements, i));
        }
        if !best_by_composition.iter().any(|(c, _)| *c == r.composition) {
            best_by_composition.push((r.composition, i));
        }
        if !best_by_inerters.iter().any(|(n, _)| *n == r.composition[2]) {
            best_by_inerters.push((r.composition[2], i));
        }
    }
    best_by_elements.sort();
    best_by_composition.sort();
    best_by_inerters.sort();
    Ranking {
        order,
        best_by_elements,
        best_by_composition,
        best_by_inerters,
    }
}

/// The Pareto set of the verified feasible results under (ψ_peak, `other`), both minimised:
/// indices of the results no other result is at least as good as in both and better in one,
/// sorted by ψ_peak. Results where `other` is `None` (e.g. unsettled) are left out.
pub fn pareto(
    results: &[NetworkResult],
    other: impl Fn(&NetworkResult) -> Option<f64>,
) -> Vec<usize> {
    let points: Vec<(usize, f64, f64)> = results
        .iter()
        .enumerate()
        .filter(|(_, r)| r.status == NetworkStatus::Feasible)
        .filter_map(|(i, r)| Some((i, r.psi_peak?, other(r)?)))
        .collect();
    let mut set: Vec<(usize, f64, f64)> = points
        .iter()
        .filter(|&&(_, p, o)| {
            !points
                .iter()
                .any(|&(_, q, u)| q <= p && u <= o && (q < p || u < o))
        })
        .copied()
        .collect();
    set.sort_by(|a, b| a.1.total_cmp(&b.1).then(a.2.total_cmp(&b.2)));
    set.into_iter().map(|(i, _, _)| i).collect()
}
