//! Continuation on a 9-state test system (issue 23's speed item): the equilibrium branch with
//! its Hopf point, and a branch of 100 periodic orbits with Floquet multipliers from it.
//!
//! The system: a supercritical Hopf normal form (x₀, x₁) in μ, coupled both ways to a stable
//! chain of 7 linear states z, so that every Jacobian is full and nothing is in closed form:
//! x₀′ = μx₀ − 2x₁ − r²x₀ + 0.1 z₀ x₁, x₁′ = 2x₀ + μx₁ − r²x₁ + 0.05 z₆,
//! z₀′ = −z₀ + x₀², zᵢ′ = −(1 + i/2) zᵢ + 0.3 zᵢ₋₁ (i = 1..6).

use criterion::{Criterion, criterion_group, criterion_main};
use solver::continuation::{
    CycleSettings, EquilibriumEventKind, EquilibriumSettings, FnSystem, continue_equilibria,
    cycles_from_hopf,
};
use std::hint::black_box;

#[path = "common/nine_state.rs"]
mod nine_state;
use nine_state::rhs;

fn run(intervals: usize) -> usize {
    let sys = FnSystem::new(9, rhs);
    let branch = continue_equilibria(
        &sys,
        &[0.0; 9],
        -0.5,
        (-0.5, 0.5),
        &EquilibriumSettings::default(),
    )
    .unwrap();
    let hopf = branch
        .events
        .iter()
        .find_map(|e| match &e.kind {
            EquilibriumEventKind::Hopf(h) => Some(h.as_ref().clone()),
            _ => None,
        })
        .expect("a Hopf point");
    let settings = CycleSettings {
        intervals,
        max_points: 100,
        max_step: 0.05,
        ..Default::default()
    };
    let cycles = cycles_from_hopf(&sys, &hopf, (-0.5, 100.0), &settings).unwrap();
    assert_eq!(cycles.points.len(), 100, "{:?}", cycles.status);
    cycles.points.len()
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("continuation");
    g.sample_size(10);
    for intervals in [20, 40] {
        g.bench_function(
            format!("9 states: equilibria + Hopf + 100 cycles (NTST {intervals}, NCOL 4)"),
            |b| b.iter(|| run(black_box(intervals))),
        );
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
