//! The minimax refinement on the hand S1 gear from the rounded shipped optimum (3 QPs), and one
//! evaluation of its pieces (modal decomposition, extrema, exact gradients), against one exact
//! propagator cost evaluation for the ratio.

#[path = "../tests/common/gear.rs"]
mod gear;

use criterion::{Criterion, criterion_group, criterion_main};
use gear::{ALPHA, Gear, PSI};
use nalgebra::SMatrix;
use solver::optimise::*;
use solver::{ExactSettings, ResponseSpec, SolverError, evaluate_response_exact};
use std::hint::black_box;

fn s1(x: &[f64]) -> Result<MatrixAndDerivatives<8>, SolverError> {
    let g = Gear {
        k: x[0],
        c: x[1],
        ..Gear::default()
    };
    let mut dk = SMatrix::<f64, 8, 8>::zeros();
    dk[(7, 7)] = -1.0 / g.c;
    let mut dc = SMatrix::<f64, 8, 8>::zeros();
    dc[(7, PSI)] = -g.k_psi / (g.c * g.c);
    dc[(7, 7)] = (g.k_psi + g.k) / (g.c * g.c);
    Ok((g.state_matrix(), vec![dk, dc]))
}

fn bench(c: &mut Criterion) {
    let spec = ResponseSpec::<8>::paper(PSI, ALPHA).unwrap();
    let space = Space::new(vec![
        Variable::log("k", 1e3, 1e8),
        Variable::log("c", 1e2, 1e6),
    ])
    .unwrap();
    let start = [1.68e5, 1.82e4];
    let mut problem = ResponseMinimax::new(spec, s1);
    problem.settling_limit = Some(0.110);
    let settings = MinimaxSettings::default();
    c.bench_function("S1 minimax refinement (3 QPs)", |b| {
        b.iter(|| minimax_refine(&mut problem, &space, black_box(&start), &settings).unwrap())
    });
    let mut pieces = Vec::new();
    c.bench_function("S1 pieces with exact gradients", |b| {
        b.iter(|| problem.evaluate(black_box(&start), &mut pieces).unwrap())
    });
    let a = s1(&start).unwrap().0;
    c.bench_function("S1 propagator cost evaluation", |b| {
        b.iter(|| evaluate_response_exact(black_box(&a), &spec, &ExactSettings::default()).unwrap())
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30);
    targets = bench
}
criterion_main!(benches);
