//! Typed errors of the solver.
//!
//! Every failure names what went wrong and where: the setting or parameter by name, the state
//! component by index, the simulated time in seconds. The solver never panics on bad input and
//! never returns a result that contains NaN; it returns one of these instead. Outcomes that are
//! not failures of the input, such as "maximum number of steps reached", are status enums in the
//! results, not errors.

use thiserror::Error;

/// Everything that can go wrong in the solver.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SolverError {
    /// A model parameter or a swept parameter value is NaN or infinite.
    #[error("parameter `{name}` is not finite: {value}")]
    NonFiniteParameter {
        /// The parameter's name.
        name: &'static str,
        /// Its value.
        value: f64,
    },

    /// A component of the initial state is NaN or infinite.
    #[error("initial state component {index} is not finite: {value}")]
    NonFiniteInitialState {
        /// Index of the component in the state vector.
        index: usize,
        /// Its value.
        value: f64,
    },

    /// An entry of the state matrix A is NaN or infinite.
    #[error("state matrix entry A[{row}, {col}] is not finite: {value}")]
    NonFiniteStateMatrix {
        /// Row of the entry.
        row: usize,
        /// Column of the entry.
        col: usize,
        /// Its value.
        value: f64,
    },

    /// The model's right-hand side returned NaN or infinity.
    #[error("right-hand side component {index} is not finite at t = {t} s")]
    NonFiniteDerivative {
        /// Time of the evaluation, s.
        t: f64,
        /// Index of the offending component of f(t, x).
        index: usize,
    },

    /// The state overflowed to infinity (or became NaN) during integration or propagation.
    #[error(
        "the response grows without bound: state component {index} overflowed at t = {t} s \
         (the model is unstable, or too stiff for the step of a fixed-step method)"
    )]
    NonFiniteState {
        /// Time at which the state became non-finite, s.
        t: f64,
        /// Index of the offending component.
        index: usize,
    },

    /// The adaptive integrator needed a step too small to be represented at the current time.
    #[error("step size underflow at t = {t} s (step {step} s)")]
    StepSizeUnderflow {
        /// Time at which the step became too small, s.
        t: f64,
        /// The rejected step size, s.
        step: f64,
    },

    /// The simulated window is shorter than one step of a fixed-step method.
    #[error("window of {window} s is shorter than one step of {step} s")]
    WindowTooShort {
        /// Window length, s.
        window: f64,
        /// Step size, s.
        step: f64,
    },

    /// A relative or absolute tolerance is not a finite positive number (or is too small).
    #[error("invalid tolerance `{name}` = {value}: {reason}")]
    InvalidTolerance {
        /// The tolerance's name (`rtol`, `atol`, ...).
        name: &'static str,
        /// Its value.
        value: f64,
        /// Why it is rejected.
        reason: &'static str,
    },

    /// Any other setting outside its valid range.
    #[error("invalid setting `{name}` = {value}: {reason}")]
    InvalidSetting {
        /// The setting's name.
        name: &'static str,
        /// Its value (as f64; counts are converted).
        value: f64,
        /// Why it is rejected.
        reason: &'static str,
    },

    /// A search or evaluation range is empty, reversed or not finite.
    #[error("invalid range for `{name}`: [{lo}, {hi}]")]
    InvalidRange {
        /// What the range is for.
        name: &'static str,
        /// Lower end.
        lo: f64,
        /// Upper end.
        hi: f64,
    },

    /// A dense trajectory was asked for a time outside the interval it covers.
    #[error("time t = {t} s is outside the trajectory's interval [{start}, {end}] s")]
    TimeOutOfRange {
        /// The requested time, s.
        t: f64,
        /// Start of the trajectory, s.
        start: f64,
        /// End of the trajectory, s.
        end: f64,
    },

    /// The QR iteration for the eigenvalues did not converge.
    #[error("eigenvalue iteration did not converge for a {dim}x{dim} matrix")]
    EigenvalueNoConvergence {
        /// Dimension of the matrix.
        dim: usize,
    },

    /// An entry of the state matrix is too large for reliable matrix work (see [`crate::guard`]).
    #[error(
        "the state matrix has an entry of magnitude {value:e} (row {row}, column {col}, from 0), \
         above the limit 1e100: a parameter of this row or column is out of range"
    )]
    StateMatrixEntryTooLarge {
        /// Row of the entry.
        row: usize,
        /// Column of the entry.
        col: usize,
        /// Its value.
        value: f64,
    },

    /// A nonzero entry of the state matrix is too small for reliable matrix work.
    #[error(
        "the state matrix has a nonzero entry of magnitude {value:e} (row {row}, column {col}, \
         from 0), below the limit 1e-100: a parameter of this row or column is out of range"
    )]
    StateMatrixEntryTooSmall {
        /// Row of the entry.
        row: usize,
        /// Column of the entry.
        col: usize,
        /// Its value.
        value: f64,
    },

    /// The dynamics are too fast for exact propagation over the window.
    #[error(
        "the dynamics are too fast: the balanced state matrix has 1-norm {norm:e} 1/s, so exact \
         propagation over {window} s would need {steps:e} steps (limit 1e8); a parameter is \
         probably far out of range"
    )]
    DynamicsTooFast {
        /// ‖B‖₁ of the balanced state matrix, 1/s (bounds the fastest rate of the system).
        norm: f64,
        /// The window, s.
        window: f64,
        /// Steps that would be needed.
        steps: f64,
    },

    /// Exact propagation was requested for a model that is only an [`crate::OdeModel`].
    #[error("exact propagation needs a linear model (state matrix); use DP5 or RK4")]
    ExactNeedsLinearModel,
}

/// Checks that every entry of `a` is finite.
pub(crate) fn check_matrix_finite<const N: usize>(
    a: &nalgebra::SMatrix<f64, N, N>,
) -> Result<(), SolverError> {
    check_values_finite(a.as_slice(), N)
}

/// Checks that every column-major entry of a matrix with `nrows` rows is finite.
pub(crate) fn check_values_finite(values: &[f64], nrows: usize) -> Result<(), SolverError> {
    match values.iter().position(|v| !v.is_finite()) {
        Some(k) => Err(SolverError::NonFiniteStateMatrix {
            row: k % nrows,
            col: k / nrows,
            value: values[k],
        }),
        None => Ok(()),
    }
}

/// Checks that every component of the initial state is finite.
pub(crate) fn check_initial_state<const N: usize>(
    x0: &nalgebra::SVector<f64, N>,
) -> Result<(), SolverError> {
    match x0.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(SolverError::NonFiniteInitialState {
            index,
            value: x0[index],
        }),
        None => Ok(()),
    }
}

/// Returns the index of the first non-finite component, if any.
pub(crate) fn first_non_finite<const N: usize>(v: &nalgebra::SVector<f64, N>) -> Option<usize> {
    v.iter().position(|x| !x.is_finite())
}

/// Checks that a named scalar is finite.
pub(crate) fn check_finite(name: &'static str, value: f64) -> Result<(), SolverError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(SolverError::NonFiniteParameter { name, value })
    }
}
