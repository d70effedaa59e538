//! The Clarabel QP helper against QPs with closed-form solutions.

use nalgebra::{DMatrix, DVector, dmatrix, dvector};
use solver::optimise::*;

/// Clarabel runs with gap/feasibility tolerances 1e-10, so 1e-8 on solutions and multipliers
/// of these well-conditioned QPs leaves two orders of margin.
const TOL: f64 = 1e-8;

fn close(a: &DVector<f64>, b: &DVector<f64>) -> bool {
    (a - b).amax() < TOL
}

#[test]
fn unconstrained_qp_is_the_linear_solve() {
    // x = −P⁻¹q with P = [[4, 1], [1, 2]], q = (1, 1): P⁻¹ = [[2, −1], [−1, 4]] / 7.
    let sol = solve_qp(&Qp::new(dmatrix![4.0, 1.0; 1.0, 2.0], dvector![1.0, 1.0])).unwrap();
    assert_eq!(sol.status, QpStatus::Solved);
    assert!(
        close(&sol.x, &dvector![-1.0 / 7.0, -3.0 / 7.0]),
        "{}",
        sol.x
    );
    // At the minimiser ½xᵀPx + qᵀx = −½ qᵀP⁻¹q = −½ · (1/7 + 3/7) = −2/7.
    assert!((sol.objective + 2.0 / 7.0).abs() < TOL);
}

#[test]
fn equality_constrained_least_norm() {
    // min ½‖x‖² s.t. x₁ + x₂ + x₃ = 1: x = (⅓, ⅓, ⅓), and x + Eᵀy = 0 gives y = −⅓.
    let qp = Qp::new(DMatrix::identity(3, 3), DVector::zeros(3))
        .with_equalities(dmatrix![1.0, 1.0, 1.0], dvector![1.0]);
    let sol = solve_qp(&qp).unwrap();
    assert!(sol.is_solved());
    assert!(close(&sol.x, &DVector::from_element(3, 1.0 / 3.0)));
    assert!((sol.eq_multipliers[0] + 1.0 / 3.0).abs() < TOL);
}

#[test]
fn active_inequality_is_a_projection() {
    // min ½‖x − (1, 2)‖² s.t. x₁ + x₂ ≤ 1: projection onto the half-plane,
    // x = (1, 2) − ((3 − 1)/2)(1, 1) = (0, 1), multiplier z = 1.
    let qp = Qp::new(DMatrix::identity(2, 2), dvector![-1.0, -2.0])
        .with_inequalities(dmatrix![1.0, 1.0], dvector![1.0]);
    let sol = solve_qp(&qp).unwrap();
    assert!(close(&sol.x, &dvector![0.0, 1.0]), "{}", sol.x);
    assert!((sol.ineq_multipliers[0] - 1.0).abs() < TOL);
}

#[test]
fn bounds_clip_the_minimiser_with_signed_multipliers() {
    // min ½‖x − (2, −3)‖² on [0, 1]²: x = (1, 0); x − (2, −3) + ν_u − ν_l = 0 gives
    // ν_u = (1, 0), ν_l = (0, 3).
    let qp = Qp::new(DMatrix::identity(2, 2), dvector![-2.0, 3.0])
        .with_bounds(dvector![0.0, 0.0], dvector![1.0, 1.0]);
    let sol = solve_qp(&qp).unwrap();
    assert!(close(&sol.x, &dvector![1.0, 0.0]), "{}", sol.x);
    assert!(close(&sol.upper_multipliers, &dvector![1.0, 0.0]));
    assert!(close(&sol.lower_multipliers, &dvector![0.0, 3.0]));
}

#[test]
fn infinite_bounds_add_no_rows() {
    // Only x₁ ≤ 0.5 is finite: min ½‖x − (1, 1)‖² → x = (0.5, 1).
    let qp = Qp::new(DMatrix::identity(2, 2), dvector![-1.0, -1.0]).with_bounds(
        dvector![f64::NEG_INFINITY, f64::NEG_INFINITY],
        dvector![0.5, f64::INFINITY],
    );
    let sol = solve_qp(&qp).unwrap();
    assert!(close(&sol.x, &dvector![0.5, 1.0]));
}

#[test]
fn infeasible_qp_is_a_status_not_an_error() {
    // x ≤ −1 and −x ≤ −1 (x ≥ 1) cannot both hold.
    let qp = Qp::new(DMatrix::identity(1, 1), dvector![0.0])
        .with_inequalities(dmatrix![1.0; -1.0], dvector![-1.0, -1.0]);
    let sol = solve_qp(&qp).unwrap();
    assert!(!sol.is_solved());
    assert!(matches!(
        sol.status,
        QpStatus::PrimalInfeasible | QpStatus::AlmostPrimalInfeasible
    ));
}

#[test]
fn malformed_data_is_a_typed_error() {
    let e = solve_qp(&Qp::new(DMatrix::identity(2, 2), dvector![1.0])).unwrap_err();
    assert!(
        matches!(e, OptimError::DimensionMismatch { what: "P rows", .. }),
        "{e:?}"
    );
    let e = solve_qp(&Qp::new(dmatrix![f64::NAN], dvector![1.0])).unwrap_err();
    assert!(matches!(
        e,
        OptimError::NonFiniteData {
            what: "P",
            index: 0
        }
    ));
    let e = solve_qp(
        &Qp::new(DMatrix::identity(1, 1), dvector![0.0]).with_bounds(dvector![1.0], dvector![0.0]),
    )
    .unwrap_err();
    assert!(matches!(e, OptimError::InvalidBounds { .. }));
}
