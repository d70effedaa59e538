//! Runs one cost evaluation (0.5 s response + all ψ metrics) `COUNT` times on the solver's
//! hand-written gear, by the path named on the command line, so that `valgrind --tool=callgrind`
//! can count its instructions: a measure that, unlike criterion's wall-clock medians, does not
//! depend on the load of a shared machine. See BENCHMARKS.md ("Modal evaluator against the
//! exact propagator") for the figures and the exact command.
//!
//! Paths: `p8`/`m8`/`d8` (S1, 8 states: propagator, modal, modal decomposition only) and
//! `p9`/`m9`/`d9` (S2, 9 states), or `none` (setup only, to subtract).

#[path = "../tests/common/gear.rs"]
mod gear;

use gear::{ALPHA, Gear, PSI};
use solver::{
    ExactSettings, ModalDecomposition, ModalSettings, ResponseSpec, evaluate_response_exact,
    evaluate_response_modal,
};
use std::hint::black_box;

fn main() {
    let mut args = std::env::args().skip(1);
    let (Some(path), Some(count)) = (args.next(), args.next().and_then(|c| c.parse().ok())) else {
        eprintln!("usage: modal_instructions p8|m8|d8|p9|m9|d9|none COUNT");
        std::process::exit(2);
    };
    let exact = ExactSettings::default();
    let modal = ModalSettings::default();
    let a8 = Gear::default().state_matrix();
    let s8 = ResponseSpec::<8>::paper(PSI, ALPHA).expect("indices in range");
    let g = Gear {
        k: 7.16e5,
        c: 1.30e4,
        ..Gear::default()
    };
    let a9 = g.state_matrix_s2(144.85);
    let s9 = ResponseSpec::<9>::paper(PSI, ALPHA).expect("indices in range");
    let run = |f: &dyn Fn()| (0..count).for_each(|_| f());
    match path.as_str() {
        "p8" => run(&|| {
            drop(black_box(evaluate_response_exact(
                black_box(&a8),
                &s8,
                &exact,
            )))
        }),
        "m8" => run(&|| {
            drop(black_box(evaluate_response_modal(
                black_box(&a8),
                &s8,
                &modal,
            )))
        }),
        "d8" => run(&|| drop(black_box(ModalDecomposition::new(black_box(&a8), 1e5)))),
        "p9" => run(&|| {
            drop(black_box(evaluate_response_exact(
                black_box(&a9),
                &s9,
                &exact,
            )))
        }),
        "m9" => run(&|| {
            drop(black_box(evaluate_response_modal(
                black_box(&a9),
                &s9,
                &modal,
            )))
        }),
        "d9" => run(&|| drop(black_box(ModalDecomposition::new(black_box(&a9), 1e5)))),
        "none" => {}
        other => {
            eprintln!("unknown path {other:?}");
            std::process::exit(2);
        }
    }
}
