//! Nelder–Mead (fminsearch) against problems with known optima.

use solver::optimise::*;

/// Rosenbrock's function; unique minimum f = 0 at (1, 1).
fn rosenbrock(x: &[f64]) -> f64 {
    100.0 * (x[1] - x[0] * x[0]).powi(2) + (1.0 - x[0]).powi(2)
}

fn boxed(lo: f64, hi: f64) -> Space {
    Space::new(vec![
        Variable::linear("x", lo, hi),
        Variable::linear("y", lo, hi),
    ])
    .unwrap()
}

#[test]
fn rosenbrock_unbounded_as_fminsearch() {
    // MATLAB's documented fminsearch example: from (−1.2, 1) it returns (1.0000, 1.0000).
    let space = Space::new(vec![Variable::free("x"), Variable::free("y")]).unwrap();
    let r = nelder_mead(
        &mut Objective(rosenbrock),
        &space,
        &[-1.2, 1.0],
        &NelderMeadSettings::default(),
    )
    .unwrap();
    assert_eq!(r.status, Status::Converged(Tolerance::Simplex));
    // TolX = 1e-4 bounds the simplex size; the valley (condition ≈ 2500) lets the best vertex
    // sit a few TolX along it, hence 1e-3.
    assert!(
        (r.x[0] - 1.0).abs() < 1e-3 && (r.x[1] - 1.0).abs() < 1e-3,
        "{:?}",
        r.x
    );
    assert!(
        r.evaluations <= 400 && r.iterations <= 400,
        "fminsearch's 200·N limits"
    );
}

#[test]
fn rosenbrock_bounded() {
    let r = nelder_mead(
        &mut Objective(rosenbrock),
        &boxed(-5.0, 5.0),
        &[-1.2, 1.0],
        &NelderMeadSettings::default(),
    )
    .unwrap();
    assert!(r.converged(), "{:?}", r.status);
    // Same reason as the unbounded case; the box transformation scales z-steps by ≤ 5.
    assert!(
        (r.x[0] - 1.0).abs() < 1e-3 && (r.x[1] - 1.0).abs() < 1e-3,
        "{:?}",
        r.x
    );
}

#[test]
fn bounded_quadratic_optimum_on_the_bound() {
    // (x − 2)² + 2 (y + ½)² on [−1, 1]²: minimiser (1, −½).
    let q = |x: &[f64]| (x[0] - 2.0).powi(2) + 2.0 * (x[1] + 0.5).powi(2);
    let r = nelder_mead(
        &mut Objective(q),
        &boxed(-1.0, 1.0),
        &[0.0, 0.0],
        &NelderMeadSettings::default(),
    )
    .unwrap();
    assert!(r.converged(), "{:?}", r.status);
    // TolX = 1e-4 in z, and |dx/dz| ≤ (width / 2) = 1: x within 1e-4 on the interior axis;
    // at the bound sin is flat, so 1 − x ~ ½ (Δz)² is far smaller.
    assert!((r.x[0] - 1.0).abs() < 1e-6, "{:?}", r.x);
    assert!((r.x[1] + 0.5).abs() < 1e-4, "{:?}", r.x);
    assert!(r.x.iter().all(|v| (-1.0..=1.0).contains(v)));
}

#[test]
fn active_nonlinear_constraint_reaches_kkt_point() {
    let mut p = Constrained {
        num_constraints: 1,
        function: |x: &[f64], c: &mut [f64]| {
            c[0] = x[0] * x[0] + x[1] * x[1] - 2.0;
            x[0] + x[1]
        },
    };
    let r = nelder_mead(
        &mut p,
        &boxed(-3.0, 3.0),
        &[0.5, 0.0],
        &NelderMeadSettings::default(),
    )
    .unwrap();
    assert!(r.converged(), "{:?}", r.status);
    assert!(r.max_violation <= 1e-6);
    // TolX = 1e-4 in z maps to ≤ 3e-4 in x on [−3, 3]; the stage restarts add a little: 1e-3.
    assert!(
        (r.x[0] + 1.0).abs() < 1e-3 && (r.x[1] + 1.0).abs() < 1e-3,
        "{:?}",
        r.x
    );
}

#[test]
fn infeasible_problem_is_reported_infeasible() {
    let mut p = Constrained {
        num_constraints: 1,
        function: |x: &[f64], c: &mut [f64]| {
            c[0] = x[0] + x[1] + 3.0;
            x[0] * x[0] + x[1] * x[1]
        },
    };
    let r = nelder_mead(
        &mut p,
        &boxed(-1.0, 1.0),
        &[0.5, 0.0],
        &NelderMeadSettings::default(),
    )
    .unwrap();
    assert_eq!(r.status, Status::Infeasible);
    // The least violation on the box is 1, at (−1, −1); the penalty drives the simplex there.
    assert!((r.max_violation - 1.0).abs() < 1e-6, "{}", r.max_violation);
}

#[test]
fn limits_are_reported() {
    let s = NelderMeadSettings::builder()
        .max_iterations(10)
        .build()
        .unwrap();
    let r = nelder_mead(
        &mut Objective(rosenbrock),
        &boxed(-5.0, 5.0),
        &[-1.2, 1.0],
        &s,
    )
    .unwrap();
    assert_eq!(r.status, Status::MaxIterations);
    assert_eq!(r.iterations, 10);
    assert_eq!(r.trace.len(), 10);
    let s = NelderMeadSettings::builder()
        .max_evaluations(30)
        .build()
        .unwrap();
    let r = nelder_mead(
        &mut Objective(rosenbrock),
        &boxed(-5.0, 5.0),
        &[-1.2, 1.0],
        &s,
    )
    .unwrap();
    assert_eq!(r.status, Status::MaxEvaluations);
    assert!(r.evaluations <= 30);
}

#[test]
fn non_finite_values_are_barriers() {
    let f = |x: &[f64]| {
        if x[0] > 0.5 {
            f64::INFINITY
        } else {
            (x[0] - 1.0).powi(2) + x[1] * x[1]
        }
    };
    let r = nelder_mead(
        &mut Objective(f),
        &boxed(-1.0, 1.0),
        &[0.0, 0.3],
        &NelderMeadSettings::default(),
    )
    .unwrap();
    assert!(r.f.is_finite() && r.x[0] <= 0.5);
}

#[test]
fn bad_settings_are_typed_errors() {
    let e = NelderMeadSettings::builder()
        .tol_x(0.0)
        .build()
        .unwrap_err();
    assert!(matches!(
        e,
        OptimError::InvalidSetting { name: "tol_x", .. }
    ));
    let e = NelderMeadSettings::builder()
        .tol_fun(f64::NAN)
        .build()
        .unwrap_err();
    assert!(matches!(
        e,
        OptimError::InvalidSetting {
            name: "tol_fun",
            ..
        }
    ));
    let e = NelderMeadSettings::builder()
        .max_evaluations(0)
        .build()
        .unwrap_err();
    assert!(matches!(
        e,
        OptimError::InvalidSetting {
            name: "max_evaluations",
            ..
        }
    ));
    let e = nelder_mead(
        &mut Objective(rosenbrock),
        &boxed(-1.0, 1.0),
        &[3.0, 0.0],
        &NelderMeadSettings::default(),
    )
    .unwrap_err();
    assert!(matches!(&e, OptimError::StartOutsideBounds { variable, .. } if variable == "x"));
}
