//! One full cost evaluation (0.5 s response + all ψ metrics), modal sum against the exact
//! propagator, on the same state matrix: the 8-state S1 gear at the default device and the
//! 9-state S2 gear at the paper's S2 device.

#[path = "../tests/common/gear.rs"]
mod gear;

use criterion::{Criterion, criterion_group, criterion_main};
use gear::{ALPHA, Gear, PSI};
use solver::{
    ExactSettings, ModalDecomposition, ModalSettings, ResponseSpec, evaluate_response_exact,
    evaluate_response_modal,
};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let exact = ExactSettings::default();
    let modal = ModalSettings::default();

    let a8 = Gear::default().state_matrix();
    let s8 = ResponseSpec::<8>::paper(PSI, ALPHA).unwrap();
    c.bench_function("S1 8 states: propagator", |b| {
        b.iter(|| evaluate_response_exact(black_box(&a8), black_box(&s8), &exact).unwrap())
    });
    c.bench_function("S1 8 states: modal", |b| {
        b.iter(|| evaluate_response_modal(black_box(&a8), black_box(&s8), &modal).unwrap())
    });
    c.bench_function("S1 8 states: modal decomposition only", |b| {
        b.iter(|| {
            ModalDecomposition::new(black_box(&a8), 1e5)
                .unwrap()
                .unwrap()
        })
    });

    let g = Gear {
        k: 7.16e5,
        c: 1.30e4,
        ..Gear::default()
    };
    let a9 = g.state_matrix_s2(144.85);
    let s9 = ResponseSpec::<9>::paper(PSI, ALPHA).unwrap();
    c.bench_function("S2 9 states: propagator", |b| {
        b.iter(|| evaluate_response_exact(black_box(&a9), black_box(&s9), &exact).unwrap())
    });
    c.bench_function("S2 9 states: modal", |b| {
        b.iter(|| evaluate_response_modal(black_box(&a9), black_box(&s9), &modal).unwrap())
    });
    c.bench_function("S2 9 states: modal decomposition only", |b| {
        b.iter(|| {
            ModalDecomposition::new(black_box(&a9), 1e5)
                .unwrap()
                .unwrap()
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
