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
//! - [`minimax_refine()`]: the same kind of steps for min maxᵢ fᵢ in epigraph form, with exact
//!   gradients of smooth pieces (peaks of a response: [`ResponseMinimax`]) and a KKT certificate;
//! - [`least_squares()`]: bounded Levenberg–Marquardt with Clarabel QP steps;
//! - [`solve_qp()`]: the plain "solve this QP with Clarabel" helper.
//!
//! Non-finite objective or constraint values are read as +∞ (infeasible), never propagated.
//! Bad input is an [`OptimError`]; how a run ended is a status in its result.
//!
//! The intended pipeline for a device optimisation is [`pattern_search()`] (global-ish, robust
//! to the kinks of a peak and the jumps of a settling time) followed by [`refine()`] (fast local
//! convergence to a KKT point, never worse than its start):
//!
//! ```
//! use solver::optimise::*;
//!
//! // min x + y  s.t.  x² + y² ≤ 2, on [−3, 3]²: the KKT point is (−1, −1).
//! let mut problem = Constrained {
//!     num_constraints: 1,
//!     function: |x: &[f64], c: &mut [f64]| {
//!         c[0] = x[0] * x[0] + x[1] * x[1] - 2.0;
//!         x[0] + x[1]
//!     },
//! };
//! let space = Space::new(vec![Variable::linear("x", -3.0, 3.0), Variable::linear("y", -3.0, 3.0)])?;
//! let coarse = pattern_search(&mut problem, &space, &[0.5, 0.0], &PatternSearchSettings::default())?;
//! let fine = refine(&mut problem, &space, &coarse.x, &RefineSettings::default())?;
//! assert_eq!(fine.status, RefineStatus::Kkt);
//! assert!((fine.x[0] + 1.0).abs() < 1e-6 && (fine.x[1] + 1.0).abs() < 1e-6);
//! # Ok::<(), OptimError>(())
//! ```

mod auglag;
mod error;
mod fd;
pub mod least_squares;
pub mod minimax;
pub mod nelder_mead;
pub mod pattern;
mod problem;
pub mod qp;
pub mod refine;
pub mod response_pieces;
mod result;
pub mod space;

pub use auglag::AugLagSettings;
pub use error::OptimError;
pub use fd::FdSettings;
pub use least_squares::{
    LeastSquaresBuilder, LeastSquaresResult, LeastSquaresSettings, LeastSquaresStatus, ResidualFn,
    Residuals, least_squares,
};
pub use minimax::{
    ActivePiece, BoundMultiplier, KktCertificate, MinimaxBuilder, MinimaxProblem, MinimaxResult,
    MinimaxSettings, MinimaxStatus, MinimaxStep, Piece, PieceError, PieceKind, PieceRole,
    minimax_refine,
};
pub use nelder_mead::{NelderMeadBuilder, NelderMeadSettings, nelder_mead};
pub use pattern::{PatternSearchBuilder, PatternSearchSettings, PollMode, pattern_search};
pub use problem::{Constrained, Objective, Problem, max_violation};
pub use qp::{Qp, QpSolution, QpStatus, solve_qp, solve_qp_limited};
pub use refine::{KktResidual, RefineBuilder, RefineResult, RefineSettings, RefineStatus, refine};
pub use response_pieces::{MatrixAndDerivatives, ResponseMinimax};
pub use result::{OptimResult, Status, Tolerance, TraceEntry};
pub use space::{Scale, Space, Variable};
