//! The integration tests of the `solver` crate, one module per topic (each module's docs say
//! what it checks), in one test binary so that the crate, nalgebra and clarabel are linked once.

// Analytic systems and the hand-written gear shared by several modules (the benches include
// `tests/common/gear.rs` too).
#[path = "../common/mod.rs"]
mod common;

mod continuation_cycles;
mod continuation_equilibria;
mod continuation_gear;
mod continuation_hopf_curve;
mod errors;
mod gear;
mod guard;
mod integrators;
mod metrics;
mod metrics_oracle;
mod minimax_gear;
mod minimax_response;
mod modal;
mod nonlinear;
mod optimise_least_squares;
mod optimise_minimax;
mod optimise_nelder_mead;
mod optimise_pattern;
mod optimise_qp;
mod optimise_refine;
mod optimise_space;
mod partial_runs;
mod scan;
mod stability;
