//! Dense Newton iteration, finite-difference Jacobians of extended systems and singular vectors.

use nalgebra::{Complex, DMatrix, DVector};

/// Why a Newton iteration stopped without converging.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum NewtonFailure {
    /// The residual was not finite.
    NonFinite,
    /// The Jacobian was singular.
    Singular,
    /// The iteration limit was reached; the last correction ‖Δ‖∞.
    NoConvergence { iterations: usize, correction: f64 },
}

/// A residual r(z).
pub(crate) type Residual<'a> = dyn FnMut(&DVector<f64>, &mut DVector<f64>) + 'a;

/// A Jacobian callback (z, r(z), out).
pub(crate) type JacobianFn<'a> = dyn FnMut(&DVector<f64>, &DVector<f64>, &mut DMatrix<f64>) + 'a;

/// A complex vector.
pub(crate) type CVector = DVector<Complex<f64>>;

/// Newton's method on r(z) = 0 with the Jacobian from `jacobian`, until
/// ‖Δz‖∞ ≤ `tol`·(1 + ‖z‖∞), at most `max_iter` iterations. Returns the iterations spent.
pub(crate) fn newton(
    z: &mut DVector<f64>,
    tol: f64,
    max_iter: usize,
    residual: &mut Residual,
    jacobian: &mut JacobianFn,
) -> Result<usize, NewtonFailure> {
    let m = z.len();
    let mut r = DVector::zeros(m);
    let mut jac = DMatrix::zeros(m, m);
    let mut correction = f64::INFINITY;
    for it in 1..=max_iter {
        residual(z, &mut r);
        if r.iter().any(|v| !v.is_finite()) {
            return Err(NewtonFailure::NonFinite);
        }
        jacobian(z, &r, &mut jac);
        if jac.iter().any(|v| !v.is_finite()) {
            return Err(NewtonFailure::NonFinite);
        }
        let dz = jac
            .clone()
            .lu()
            .solve(&r)
            .filter(|d| d.iter().all(|v| v.is_finite()))
            .ok_or(NewtonFailure::Singular)?;
        *z -= &dz;
        correction = dz.amax();
        if correction <= tol * (1.0 + z.amax()) {
            return Ok(it);
        }
    }
    Err(NewtonFailure::NoConvergence {
        iterations: max_iter,
        correction,
    })
}

/// The Jacobian of `residual` at `z` (residual `r0` there) by central differences with step
/// ε^{1/3}·max(1, |zⱼ|).
pub(crate) fn fd_jacobian(residual: &mut Residual, z: &DVector<f64>, jac: &mut DMatrix<f64>) {
    let m = z.len();
    let mut zs = z.clone();
    let mut rp = DVector::zeros(jac.nrows());
    let mut rm = DVector::zeros(jac.nrows());
    for j in 0..m {
        let h = super::system::FIRST_DERIVATIVE_STEP * z[j].abs().max(1.0);
        zs[j] = z[j] + h;
        residual(&zs, &mut rp);
        zs[j] = z[j] - h;
        residual(&zs, &mut rm);
        zs[j] = z[j];
        jac.set_column(j, &((&rp - &rm) / (2.0 * h)));
    }
}

/// The right singular vector v of the smallest singular value of a complex square matrix:
/// ‖M v‖ = σ_min, ‖v‖ = 1. (Only Vᴴ of the SVD is used: left vectors are taken as right
/// vectors of Mᴴ by the caller, which is what was found reliable.)
pub(crate) fn complex_null_vector(m: DMatrix<Complex<f64>>) -> Option<CVector> {
    let svd = m.try_svd(false, true, f64::EPSILON, 1000)?;
    let vt = svd.v_t?;
    let k = svd.singular_values.imin();
    Some(vt.row(k).transpose().map(|c| c.conj()))
}

/// The right singular vector of the smallest singular value of a real square matrix.
pub(crate) fn real_null_vector(m: &DMatrix<f64>) -> Option<DVector<f64>> {
    let svd = m.clone().try_svd(false, true, f64::EPSILON, 1000)?;
    let vt = svd.v_t?;
    let k = svd.singular_values.imin();
    Some(vt.row(k).transpose())
}
