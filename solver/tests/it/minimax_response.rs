//! The degenerate response cases of issue 11's "Bad input" through [`ResponseMinimax`]: a
//! defective A, no extrema, the peak at the window's end, and entries of 1e300, each ending with
//! a named status and never worse than the start.

use nalgebra::{SMatrix, SVector};
use solver::optimise::*;
use solver::{FallbackReason, ResponseSpec, SolverError};

fn spec<const N: usize>(x0: SVector<f64, N>, output: SVector<f64, N>) -> ResponseSpec<N> {
    ResponseSpec {
        x0,
        output,
        window: 1.0,
        band: 0.1,
    }
}

fn one_param(lo: f64, hi: f64) -> Space {
    Space::new(vec![Variable::linear("p", lo, hi)]).unwrap()
}

#[test]
fn defective_matrix_is_a_failed_start_naming_the_reason() {
    // A = [[−p, 1], [0, −p]] is a Jordan block for every p: no eigenvector basis, no exact
    // modal gradient.
    let matrices = |x: &[f64]| -> Result<MatrixAndDerivatives<2>, SolverError> {
        let a = SMatrix::<f64, 2, 2>::new(-x[0], 1.0, 0.0, -x[0]);
        Ok((a, vec![SMatrix::<f64, 2, 2>::new(-1.0, 0.0, 0.0, -1.0)]))
    };
    let mut p = ResponseMinimax::new(
        spec(SVector::from([0.0, 1.0]), SVector::from([1.0, 0.0])),
        matrices,
    );
    let r = minimax_refine(
        &mut p,
        &one_param(1.0, 3.0),
        &[2.0],
        &MinimaxSettings::default(),
    )
    .unwrap();
    assert_eq!(r.status, MinimaxStatus::StartFailed);
    assert!(
        matches!(
            r.failure,
            Some(PieceError::NoDerivative(
                FallbackReason::IllConditioned { .. }
                    | FallbackReason::InaccurateEigenvectors { .. }
            ))
        ),
        "{:?}",
        r.failure
    );
    assert_eq!(r.x, vec![2.0]);
}

#[test]
fn monotone_response_without_extrema_is_certified_at_its_start_peak() {
    // y = e^{−pt}: no extremum; the peak is y(0) = 1 whatever p, so every p is optimal and the
    // start is certified at once by the t = 0 piece (gradient 0), with no QP.
    let matrices = |x: &[f64]| -> Result<MatrixAndDerivatives<1>, SolverError> {
        Ok((
            SMatrix::<f64, 1, 1>::new(-x[0]),
            vec![SMatrix::<f64, 1, 1>::new(-1.0)],
        ))
    };
    let mut p = ResponseMinimax::new(spec(SVector::from([1.0]), SVector::from([1.0])), matrices);
    let r = minimax_refine(
        &mut p,
        &one_param(0.5, 2.0),
        &[1.0],
        &MinimaxSettings::default(),
    )
    .unwrap();
    assert_eq!(r.status, MinimaxStatus::Converged);
    assert_eq!((r.x.clone(), r.f, r.iterations), (vec![1.0], 1.0, 0));
    assert!(!r.pieces.iter().any(|q| q.kind == PieceKind::Extremum));
    let c = r.certificate.unwrap();
    assert!(
        c.pieces
            .iter()
            .any(|q| q.kind == PieceKind::Start && q.multiplier > 0.5)
    );
}

#[test]
fn peak_at_the_window_end_moves_to_the_bound() {
    // y = e^{pt} grows: the peak is y(T) = e^{p}, increasing in p, so the optimum is the lower
    // bound p = 0.1 with F = e^{0.1}, the window-end piece active and ν = T e^{pT} = e^{0.1}
    // (dF/dp), which in the scaled coordinate s = (p − 0.1)/0.9 is 0.9 e^{0.1}.
    let matrices = |x: &[f64]| -> Result<MatrixAndDerivatives<1>, SolverError> {
        Ok((
            SMatrix::<f64, 1, 1>::new(x[0]),
            vec![SMatrix::<f64, 1, 1>::new(1.0)],
        ))
    };
    let mut p = ResponseMinimax::new(spec(SVector::from([1.0]), SVector::from([1.0])), matrices);
    let r = minimax_refine(
        &mut p,
        &one_param(0.1, 1.0),
        &[0.7],
        &MinimaxSettings::default(),
    )
    .unwrap();
    assert_eq!(r.status, MinimaxStatus::Converged, "{r:#?}");
    assert!((r.x[0] - 0.1).abs() < 1e-12);
    // Modal sum against the closed form, to round-off.
    assert!((r.f - 0.1_f64.exp()).abs() < 1e-13, "{}", r.f);
    let c = r.certificate.unwrap();
    assert!(
        c.pieces
            .iter()
            .any(|q| q.kind == PieceKind::WindowEnd && q.multiplier > 0.99)
    );
    assert_eq!(c.bounds.len(), 1);
    assert!(
        (c.bounds[0].multiplier - 0.9 * 0.1_f64.exp()).abs() < 1e-9,
        "{c:#?}"
    );
}

#[test]
fn entries_of_1e300_are_a_failed_start_naming_the_entry() {
    let matrices = |x: &[f64]| -> Result<MatrixAndDerivatives<1>, SolverError> {
        Ok((
            SMatrix::<f64, 1, 1>::new(-x[0]),
            vec![SMatrix::<f64, 1, 1>::new(-1.0)],
        ))
    };
    let mut p = ResponseMinimax::new(spec(SVector::from([1.0]), SVector::from([1.0])), matrices);
    let space = Space::new(vec![Variable::log("p", 1e299, 1e300)]).unwrap();
    let r = minimax_refine(&mut p, &space, &[5e299], &MinimaxSettings::default()).unwrap();
    assert_eq!(r.status, MinimaxStatus::StartFailed);
    assert!(
        matches!(
            r.failure,
            Some(PieceError::Solver(SolverError::InvalidSetting {
                name: "state matrix entry",
                ..
            }))
        ),
        "{:?}",
        r.failure
    );
}

#[test]
fn wrong_number_of_derivatives_is_named() {
    let matrices = |x: &[f64]| -> Result<MatrixAndDerivatives<1>, SolverError> {
        Ok((SMatrix::<f64, 1, 1>::new(-x[0]), vec![]))
    };
    let mut p = ResponseMinimax::new(spec(SVector::from([1.0]), SVector::from([1.0])), matrices);
    let r = minimax_refine(
        &mut p,
        &one_param(0.5, 2.0),
        &[1.0],
        &MinimaxSettings::default(),
    )
    .unwrap();
    assert_eq!(r.status, MinimaxStatus::StartFailed);
    assert!(matches!(
        r.failure,
        Some(PieceError::Solver(SolverError::InvalidSetting {
            name: "number of state-matrix derivatives",
            ..
        }))
    ));
}
