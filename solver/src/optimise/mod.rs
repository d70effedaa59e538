//! Optimisers: pattern search, Nelder–Mead, Clarabel refinement and least-squares calibration.
//!
//! All optimisers are dimension-generic at run time (slices, `nalgebra::DVector`) and know
//! nothing about any model. A problem is
//!
//! min f(x)  subject to  c(x) ≤ 0,  l ≤ x ≤ u,
//!
//! given as a [`Problem`] (objective and constraints from one evaluation) over a [`Space`] of
//! named, bounded [`Variable`]s, each linearly or logarithmically scaled; every search happens
//! in the scaled coordinates s ∈ [0, 1] (see [`space`](mod@space)).
//!
//! - [`pattern_search()`]: GPS 2N pattern search (MATLAB's `patternsearch`), constraints by an
//!   augmented Lagrangian;
//! - [`nelder_mead()`]: Nelder–Mead simplex (MATLAB's `fminsearch`), same constraint handling;
//! - [`refine()`]: trust-region SQP steps solved by Clarabel, around a pattern-search optimum,
//!   never returning a worse or less feasible point;
//! - [`least_squares()`]: bounded Levenberg–Marquardt with Clarabel QP steps;
//! - [`solve_qp()`]: the plain "solve this QP with Clarabel" helper.
//!
//! Non-finite objective or constraint values are read as +∞ (infeasible), never propagated.
//! Bad input is an [`OptimError`]; how a run ended is a status in its result.

mod auglag;
mod error;
mod fd;
pub mod least_squares;
pub mod nelder_mead;
pub mod pattern;
mod problem;
pub mod qp;
pub mod refine;
mod result;
pub mod space;

pub use auglag::AugLagSettings;
pub use error::OptimError;
pub use fd::FdSettings;
pub use least_squares::{
    LeastSquaresResult, LeastSquaresSettings, LeastSquaresStatus, ResidualFn, Residuals,
    least_squares,
};
pub use nelder_mead::{NelderMeadSettings, nelder_mead};
pub use pattern::{PatternSearchSettings, PollMode, pattern_search};
pub use problem::{Constrained, Objective, Problem, max_violation};
pub use qp::{Qp, QpSolution, QpStatus, solve_qp};
pub use refine::{KktResidual, RefineResult, RefineSettings, RefineStatus, refine};
pub use result::{OptimResult, Status, Tolerance, TraceEntry};
pub use space::{Scale, Space, Variable};
