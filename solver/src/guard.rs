//! Scale and finiteness checks before matrix work (eigenvalues, Schur form, matrix exponential).
//!
//! ## Why
//! nalgebra's Parlett–Reinsch balancing scales rows and columns by powers of two until their
//! norms agree; with an entry near 10^±155 or beyond, the squared norms it compares overflow to
//! ∞ or underflow to 0 and the loop never ends. Francis QR and scaling-and-squaring Padé behave
//! no better on such inputs. So every entry point that does matrix work first checks that each
//! entry of A is finite and that every nonzero entry lies in
//! [[`MIN_ENTRY`], [`MAX_ENTRY`]] = [10⁻¹⁰⁰, 10¹⁰⁰]: squares and products of two entries then
//! stay far inside f64 (10^±308), and balancing, QR and Padé terminate. No physical gear comes
//! near these bounds (the Fokker 100's entries lie between about 10⁻² and 10⁷); an input that
//! does is a unit or typing error, reported with the entry's row and column so that the caller
//! can name the parameter that produced it.
//!
//! ## Exact propagation
//! The exact propagator takes n = ⌈T ‖B‖₁ / θ_max⌉ steps (B the balanced A). More than
//! [`MAX_EXACT_STEPS`] steps means the dynamics are too fast for the window, not that the window
//! is wrong: [`check_exact_steps`] reports the norm.

use nalgebra::{DMatrix, SMatrix};

use crate::error::{SolverError, check_matrix_finite, check_values_finite};

/// Largest accepted magnitude of an entry of the state matrix.
pub const MAX_ENTRY: f64 = 1e100;

/// Smallest accepted magnitude of a nonzero entry of the state matrix.
pub const MIN_ENTRY: f64 = 1e-100;

/// Largest number of steps of the exact propagator.
pub const MAX_EXACT_STEPS: f64 = 1e8;

/// Checks that every entry of `a` is finite and that every nonzero entry has a magnitude in
/// [`MIN_ENTRY`, `MAX_ENTRY`]. Reports the first offending entry in column-major order.
pub fn check_matrix_scale<const N: usize>(a: &SMatrix<f64, N, N>) -> Result<(), SolverError> {
    check_matrix_finite(a)?;
    check_scale_column_major(a.as_slice(), N)
}

/// [`check_matrix_scale`] for a matrix whose size is known at run time (continuation works on
/// dynamic matrices).
pub fn check_dmatrix_scale(a: &DMatrix<f64>) -> Result<(), SolverError> {
    check_values_finite(a.as_slice(), a.nrows())?;
    check_scale_column_major(a.as_slice(), a.nrows())
}

/// The scale check on the column-major entries of a matrix with `nrows` rows.
fn check_scale_column_major(values: &[f64], nrows: usize) -> Result<(), SolverError> {
    for (k, &value) in values.iter().enumerate() {
        let (row, col) = (k % nrows, k / nrows);
        let m = value.abs();
        if m > MAX_ENTRY {
            return Err(SolverError::StateMatrixEntryTooLarge { row, col, value });
        }
        if m != 0.0 && m < MIN_ENTRY {
            return Err(SolverError::StateMatrixEntryTooSmall { row, col, value });
        }
    }
    Ok(())
}

/// The 1-norm ‖B‖₁ (largest column sum of |bᵢⱼ|) of a matrix.
pub(crate) fn norm_1<const N: usize>(b: &SMatrix<f64, N, N>) -> f64 {
    (0..N)
        .map(|j| b.column(j).iter().map(|v| v.abs()).sum::<f64>())
        .fold(0.0, f64::max)
}

/// Checks, before the exact propagator is built, that the matrix is in scale
/// ([`check_matrix_scale`]) and that propagating it over `window` seconds with steps of
/// ‖B h‖₁ ≤ `max_step_norm` takes at most [`MAX_EXACT_STEPS`] steps.
///
/// Invalid `window` or `max_step_norm` values are left to the propagator's own checks.
pub fn check_exact_steps<const N: usize>(
    a: &SMatrix<f64, N, N>,
    window: f64,
    max_step_norm: f64,
) -> Result<(), SolverError> {
    check_matrix_scale(a)?;
    if !(window.is_finite() && window > 0.0 && max_step_norm > 0.0) {
        return Ok(());
    }
    let mut b = *a;
    // Safe after the scale check: balancing terminates on entries within 10^±100.
    nalgebra::linalg::balancing::balance_parlett_reinsch(&mut b);
    check_step_count(norm_1(&b), window, max_step_norm).map(|_| ())
}

/// The step count n = ⌈T ‖B‖₁ / θ_max⌉ of exact propagation with `norm` = ‖B‖₁ of the balanced
/// matrix; more than [`MAX_EXACT_STEPS`] is [`SolverError::DynamicsTooFast`]. The propagator
/// calls this on the B it has balanced itself.
pub(crate) fn check_step_count(
    norm: f64,
    window: f64,
    max_step_norm: f64,
) -> Result<f64, SolverError> {
    let steps = (window * norm / max_step_norm).ceil();
    if steps > MAX_EXACT_STEPS {
        return Err(SolverError::DynamicsTooFast {
            norm,
            window,
            steps,
        });
    }
    Ok(steps)
}
