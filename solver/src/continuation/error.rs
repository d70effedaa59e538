//! Typed errors of continuation: each names the stage and the parameter value where it failed.

use thiserror::Error;

use crate::error::SolverError;

/// Which computation failed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stage {
    /// Correcting a point of an equilibrium branch.
    Equilibrium,
    /// Locating a Hopf point.
    Hopf,
    /// Locating a fold (limit point) of equilibria.
    Fold,
    /// Locating a branch point of equilibria.
    BranchPoint,
    /// Correcting a periodic orbit (collocation).
    Cycle,
    /// Locating a bifurcation of periodic orbits.
    CycleBifurcation,
}

impl std::fmt::Display for Stage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Stage::Equilibrium => "equilibrium",
            Stage::Hopf => "Hopf point",
            Stage::Fold => "fold of equilibria",
            Stage::BranchPoint => "branch point",
            Stage::Cycle => "periodic orbit",
            Stage::CycleBifurcation => "bifurcation of periodic orbits",
        })
    }
}

/// Everything that can go wrong in continuation.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ContinuationError {
    /// A setting or a matrix check of the solver failed.
    #[error(transparent)]
    Solver(#[from] SolverError),

    /// A vector given to the continuation has the wrong length.
    #[error("`{name}` has {got} components, the system has {expected} states")]
    DimensionMismatch {
        /// What the vector is.
        name: &'static str,
        /// The system's dimension.
        expected: usize,
        /// The vector's length.
        got: usize,
    },

    /// The right-hand side (or a derivative) is not finite.
    #[error("{stage}: the right-hand side is not finite at parameter {param}")]
    NonFinite {
        /// The computation.
        stage: Stage,
        /// The parameter value.
        param: f64,
    },

    /// Newton's method did not converge within its iteration limit.
    #[error(
        "{stage}: Newton did not converge at parameter {param} in {iterations} iterations \
         (last correction {correction:e})"
    )]
    NoConvergence {
        /// The computation.
        stage: Stage,
        /// The parameter value of the last iterate.
        param: f64,
        /// Iterations spent.
        iterations: usize,
        /// ‖Δ‖∞ of the last correction.
        correction: f64,
    },

    /// A linear system of Newton's method (or of a tangent) was singular.
    #[error("{stage}: singular Jacobian at parameter {param}")]
    SingularJacobian {
        /// The computation.
        stage: Stage,
        /// The parameter value.
        param: f64,
    },

    /// The continuation step fell below its minimum without a converged point.
    #[error(
        "{stage}: the branch cannot be continued beyond parameter {param}: step {step:e} below \
         the minimum {min_step:e}"
    )]
    StepBelowMinimum {
        /// The computation.
        stage: Stage,
        /// The parameter value of the last accepted point.
        param: f64,
        /// The step that failed.
        step: f64,
        /// The minimum step.
        min_step: f64,
    },

    /// A Hopf point was found whose frequency is (numerically) zero.
    #[error(
        "the Hopf point at parameter {param} has zero frequency (omega = {omega:e}): a \
         Bogdanov-Takens point or a neutral saddle, not a Hopf point"
    )]
    ZeroFrequency {
        /// The parameter value.
        param: f64,
        /// The frequency found, rad per unit time.
        omega: f64,
    },

    /// A detected special point was not located because location is switched off.
    #[error("{stage} near parameter {param}: detected, not located (location is switched off)")]
    NotLocated {
        /// The computation.
        stage: Stage,
        /// The parameter value of the bracketing point.
        param: f64,
    },

    /// The location of a special point did not converge within its iteration limit.
    #[error("{stage} near parameter {param}: not located in {iterations} iterations")]
    LocationLimit {
        /// The computation.
        stage: Stage,
        /// The parameter value of the bracketing point.
        param: f64,
        /// The iteration limit.
        iterations: usize,
    },

    /// The eigenvalues at a point could not be computed.
    #[error("{stage}: eigenvalues at parameter {param}: {source}")]
    Eigenvalues {
        /// The computation.
        stage: Stage,
        /// The parameter value.
        param: f64,
        /// The solver's error.
        source: SolverError,
    },
}
