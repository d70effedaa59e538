//! The typed error every optimiser returns for bad input.
//!
//! Outcomes of a run (iteration limits, infeasibility) are never errors: they are a status in the
//! result. An error means the request itself was malformed, and it names the offending item.

use thiserror::Error;

/// Bad input to an optimiser: a setting, a variable, a start point or a dimension.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum OptimError {
    /// A setting has a value outside its admissible range (non-positive tolerance, NaN, …).
    #[error("setting `{name}` = {value} is invalid: {reason}")]
    InvalidSetting {
        /// The setting's field name.
        name: &'static str,
        /// The rejected value.
        value: f64,
        /// Why it is rejected.
        reason: &'static str,
    },
    /// A variable's bounds are NaN, inverted, empty or incompatible with its scaling.
    #[error("variable `{variable}` has invalid bounds [{lower}, {upper}]: {reason}")]
    InvalidBounds {
        /// The variable's name.
        variable: String,
        /// Its lower bound.
        lower: f64,
        /// Its upper bound.
        upper: f64,
        /// Why the bounds are rejected.
        reason: &'static str,
    },
    /// A start point component is NaN/infinite or outside its variable's bounds.
    #[error(
        "start value {value} of variable `{variable}` is outside [{lower}, {upper}] or not finite"
    )]
    StartOutsideBounds {
        /// The variable's name.
        variable: String,
        /// The rejected start value.
        value: f64,
        /// Its lower bound.
        lower: f64,
        /// Its upper bound.
        upper: f64,
    },
    /// Two pieces of input that must agree in size do not.
    #[error("dimension mismatch for `{what}`: expected {expected}, got {got}")]
    DimensionMismatch {
        /// The input whose size is wrong.
        what: &'static str,
        /// The size it must have.
        expected: usize,
        /// The size it has.
        got: usize,
    },
    /// Problem data (a QP matrix or vector entry) is NaN or infinite where a finite value is needed.
    #[error("`{what}` contains a non-finite entry at index {index}")]
    NonFiniteData {
        /// The matrix or vector holding the entry.
        what: &'static str,
        /// Flat (column-major for matrices) index of the entry.
        index: usize,
    },
    /// The problem has no variables.
    #[error("the problem has no variables")]
    Empty,
    /// Clarabel rejected the problem data during setup.
    #[error("Clarabel rejected the QP: {0}")]
    Clarabel(String),
}
