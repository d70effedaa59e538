//! Pattern search (GPS 2N) against problems with known optima.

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

/// min x + y s.t. x² + y² ≤ 2: KKT point (−1, −1) with multiplier ½ (∇f = (1,1) = −λ∇c,
/// ∇c = (−2, −2)).
fn circle() -> Constrained<impl FnMut(&[f64], &mut [f64]) -> f64> {
    Constrained {
        num_constraints: 1,
        function: |x: &[f64], c: &mut [f64]| {
            c[0] = x[0] * x[0] + x[1] * x[1] - 2.0;
            x[0] + x[1]
        },
    }
}

fn big_budget() -> PatternSearchSettings {
    PatternSearchSettings::builder()
        .max_iterations(20_000)
        .max_evaluations(100_000)
        .build()
        .unwrap()
}

#[test]
fn rosenbrock_with_default_budget_reports_max_iterations() {
    // GPS 2N needs thousands of polls in Rosenbrock's curved valley, so MATLAB's default
    // 100·N iterations run out first: the status must say so, not claim convergence.
    let r = pattern_search(
        &mut Objective(rosenbrock),
        &boxed(-5.0, 5.0),
        &[-1.2, 1.0],
        &PatternSearchSettings::default(),
    )
    .unwrap();
    assert_eq!(r.status, Status::MaxIterations);
    assert_eq!(r.iterations, 200);
    assert!(r.f < rosenbrock(&[-1.2, 1.0]), "never worse than the start");
}

#[test]
fn rosenbrock_converges_to_one_one() {
    let r = pattern_search(
        &mut Objective(rosenbrock),
        &boxed(-5.0, 5.0),
        &[-1.2, 1.0],
        &big_budget(),
    )
    .unwrap();
    assert!(r.converged(), "{:?}", r.status);
    // GPS stops where no coordinate step of the final mesh (1e-6 scaled = 1e-5 here) descends;
    // in the valley (Hessian condition ≈ 2500 at the optimum) that leaves the point up to about
    // mesh × condition ≈ 2.5e-2 along the valley, so 1e-2 on x and 1e-4 on f.
    assert!(
        (r.x[0] - 1.0).abs() < 1e-2 && (r.x[1] - 1.0).abs() < 1e-2,
        "{:?}",
        r.x
    );
    assert!(r.f < 1e-4, "{}", r.f);
}

#[test]
fn bounded_quadratic_optimum_on_the_bound() {
    // (x − 2)² + 2 (y + ½)² on [−1, 1]²: the minimiser is (1, −½), x on its upper bound.
    let q = |x: &[f64]| (x[0] - 2.0).powi(2) + 2.0 * (x[1] + 0.5).powi(2);
    for poll in [PollMode::Opportunistic, PollMode::Complete] {
        let settings = PatternSearchSettings::builder().poll(poll).build().unwrap();
        let r =
            pattern_search(&mut Objective(q), &boxed(-1.0, 1.0), &[0.0, 0.0], &settings).unwrap();
        assert!(r.converged(), "{poll:?}: {:?}", r.status);
        // Projection puts x exactly on its bound; y is on the mesh lattice of the start, so it
        // is found to the mesh tolerance (1e-6 scaled = 2e-6 physical).
        assert_eq!(r.x[0], 1.0);
        assert!((r.x[1] + 0.5).abs() <= 2e-6, "{poll:?}: {:?}", r.x);
        assert!(r.x.iter().all(|v| (-1.0..=1.0).contains(v)));
    }
}

#[test]
fn active_nonlinear_constraint_reaches_kkt_point() {
    let r = pattern_search(&mut circle(), &boxed(-3.0, 3.0), &[0.5, 0.0], &big_budget()).unwrap();
    assert!(r.converged(), "{:?}", r.status);
    assert!(
        r.max_violation <= 1e-6,
        "feasible to the constraint tolerance"
    );
    // The augmented-Lagrangian subproblem is a valley at 45° to the poll directions; GPS stops
    // within mesh × its condition (≈ 6e-6 × 10²) of the KKT point, hence 1e-3.
    assert!(
        (r.x[0] + 1.0).abs() < 1e-3 && (r.x[1] + 1.0).abs() < 1e-3,
        "{:?}",
        r.x
    );
    assert!((r.f + 2.0).abs() < 1e-4, "{}", r.f);
}

#[test]
fn infeasible_problem_is_reported_infeasible() {
    // x + y + 3 ≤ 0 cannot hold on [−1, 1]² (min of x + y + 3 is 1, at (−1, −1)).
    let mut p = Constrained {
        num_constraints: 1,
        function: |x: &[f64], c: &mut [f64]| {
            c[0] = x[0] + x[1] + 3.0;
            x[0] * x[0] + x[1] * x[1]
        },
    };
    let r = pattern_search(
        &mut p,
        &boxed(-1.0, 1.0),
        &[0.5, 0.0],
        &PatternSearchSettings::default(),
    )
    .unwrap();
    assert_eq!(r.status, Status::Infeasible);
    assert!(!r.converged());
    // The penalty drives the iterate to the least-violating corner; projection hits it exactly.
    assert_eq!(r.x, vec![-1.0, -1.0]);
    assert!((r.max_violation - 1.0).abs() < 1e-12);
}

#[test]
fn non_finite_objective_is_never_returned() {
    // NaN for x > 0.5, else (x − 1)² + y²: the best finite point is (0.5, 0).
    let f = |x: &[f64]| {
        if x[0] > 0.5 {
            f64::NAN
        } else {
            (x[0] - 1.0).powi(2) + x[1] * x[1]
        }
    };
    let r = pattern_search(
        &mut Objective(f),
        &boxed(-1.0, 1.0),
        &[0.0, 0.3],
        &PatternSearchSettings::default(),
    )
    .unwrap();
    assert!(r.f.is_finite());
    // The NaN region is read as +∞, a barrier at x = 0.5 approached to the mesh tolerance
    // (1e-6 scaled = 2e-6 physical) on the lattice of the start.
    assert!(r.x[0] <= 0.5 && r.x[0] > 0.5 - 4e-6, "{:?}", r.x);
}

#[test]
fn trace_is_consistent_with_counts() {
    let r = pattern_search(
        &mut circle(),
        &boxed(-3.0, 3.0),
        &[0.5, 0.0],
        &PatternSearchSettings::default(),
    )
    .unwrap();
    assert_eq!(r.trace.len(), r.iterations);
    assert!(
        r.trace
            .windows(2)
            .all(|w| w[1].evaluations >= w[0].evaluations)
    );
    assert!(r.trace.last().unwrap().evaluations <= r.evaluations);
    assert!(r.evaluations <= 2000 * 2);
    let quiet = PatternSearchSettings::builder()
        .record_trace(false)
        .build()
        .unwrap();
    let r = pattern_search(&mut circle(), &boxed(-3.0, 3.0), &[0.5, 0.0], &quiet).unwrap();
    assert!(r.trace.is_empty());
}

#[test]
fn evaluation_limit_is_respected_and_reported() {
    let settings = PatternSearchSettings::builder()
        .max_evaluations(50)
        .build()
        .unwrap();
    let r = pattern_search(
        &mut Objective(rosenbrock),
        &boxed(-5.0, 5.0),
        &[-1.2, 1.0],
        &settings,
    )
    .unwrap();
    assert_eq!(r.status, Status::MaxEvaluations);
    assert_eq!(r.evaluations, 50);
}

#[test]
fn log_scaled_variables_are_searched_in_log_space() {
    // f = (log10 k − 5)² + (log10 c − 4)², minimum at k = 1e5, c = 1e4, bounds spanning decades.
    let space = Space::new(vec![
        Variable::log("k", 1e3, 1e7),
        Variable::log("c", 1e2, 1e6),
    ])
    .unwrap();
    let f = |x: &[f64]| (x[0].log10() - 5.0).powi(2) + (x[1].log10() - 4.0).powi(2);
    let r = pattern_search(
        &mut Objective(f),
        &space,
        &[1.85e5, 7.4e3],
        &PatternSearchSettings::default(),
    )
    .unwrap();
    assert!(r.converged(), "{:?}", r.status);
    // Mesh tolerance 1e-6 in scaled units is 4e-6 decades: relative error ≲ 1e-5.
    assert!(
        (r.x[0] / 1e5 - 1.0).abs() < 1e-4 && (r.x[1] / 1e4 - 1.0).abs() < 1e-4,
        "{:?}",
        r.x
    );
}

#[test]
fn s1_shaped_problem_fits_the_evaluation_budget() {
    // A smooth stand-in with S1's shape (log-scaled k and c, one active constraint): pattern
    // search with default settings followed by refinement must stay within the ~1000
    // evaluations the S1 time budget allows; the real S1 is measured by the integrator.
    let space = Space::new(vec![
        Variable::log("k", 1e4, 1e7),
        Variable::log("c", 1e2, 1e6),
    ])
    .unwrap();
    let mut p = Constrained {
        num_constraints: 1,
        function: |x: &[f64], c: &mut [f64]| {
            let (u, w) = (x[0].ln(), x[1].ln());
            c[0] = (w - 9.7) + 0.1 * (u - 11.5).powi(2);
            (u - 11.5).powi(2) + 0.5 * (w - 10.0).powi(2) + 0.3 * (u - 11.5) * (w - 10.0)
        },
    };
    let ps = pattern_search(
        &mut p,
        &space,
        &[1.85e5, 7.4e3],
        &PatternSearchSettings::default(),
    )
    .unwrap();
    let rf = refine(&mut p, &space, &ps.x, &RefineSettings::default()).unwrap();
    assert!(
        ps.evaluations + rf.evaluations <= 1000,
        "{} + {}",
        ps.evaluations,
        rf.evaluations
    );
    assert_eq!(rf.status, RefineStatus::Kkt);
}

#[test]
fn bad_settings_and_inputs_are_typed_errors() {
    for (v, name) in [
        (0.0, "mesh_tolerance"),
        (-1.0, "mesh_tolerance"),
        (f64::NAN, "mesh_tolerance"),
    ] {
        let e = PatternSearchSettings::builder()
            .mesh_tolerance(v)
            .build()
            .unwrap_err();
        assert!(
            matches!(e, OptimError::InvalidSetting { name: n, .. } if n == name),
            "{e:?}"
        );
    }
    let e = PatternSearchSettings::builder()
        .step_tolerance(0.0)
        .build()
        .unwrap_err();
    assert!(matches!(
        e,
        OptimError::InvalidSetting {
            name: "step_tolerance",
            ..
        }
    ));
    let e = PatternSearchSettings::builder()
        .function_tolerance(-1e-6)
        .build()
        .unwrap_err();
    assert!(matches!(
        e,
        OptimError::InvalidSetting {
            name: "function_tolerance",
            ..
        }
    ));
    let e = PatternSearchSettings::builder()
        .contraction_factor(1.5)
        .build()
        .unwrap_err();
    assert!(matches!(
        e,
        OptimError::InvalidSetting {
            name: "contraction_factor",
            ..
        }
    ));
    let e = PatternSearchSettings::builder()
        .constraint_tolerance(0.0)
        .build()
        .unwrap_err();
    assert!(matches!(
        e,
        OptimError::InvalidSetting {
            name: "constraint_tolerance",
            ..
        }
    ));

    let e = Space::new(vec![Variable::linear("k", 2.0, 1.0)]).unwrap_err();
    assert!(
        matches!(&e, OptimError::InvalidBounds { variable, .. } if variable == "k"),
        "{e:?}"
    );
    let e = Space::new(vec![Variable::linear("k", f64::NAN, 1.0)]).unwrap_err();
    assert!(matches!(&e, OptimError::InvalidBounds { variable, .. } if variable == "k"));
    let e = Space::new(vec![Variable::log("c", 0.0, 1e6)]).unwrap_err();
    assert!(matches!(&e, OptimError::InvalidBounds { variable, .. } if variable == "c"));
    assert_eq!(Space::new(vec![]).unwrap_err(), OptimError::Empty);

    let space = boxed(-1.0, 1.0);
    let e = pattern_search(
        &mut Objective(rosenbrock),
        &space,
        &[0.0, 2.0],
        &PatternSearchSettings::default(),
    )
    .unwrap_err();
    assert!(
        matches!(&e, OptimError::StartOutsideBounds { variable, .. } if variable == "y"),
        "{e:?}"
    );
    let e = pattern_search(
        &mut Objective(rosenbrock),
        &space,
        &[f64::NAN, 0.0],
        &PatternSearchSettings::default(),
    )
    .unwrap_err();
    assert!(matches!(&e, OptimError::StartOutsideBounds { variable, .. } if variable == "x"));
    let e = pattern_search(
        &mut Objective(rosenbrock),
        &space,
        &[0.0],
        &PatternSearchSettings::default(),
    )
    .unwrap_err();
    assert!(matches!(
        e,
        OptimError::DimensionMismatch {
            expected: 2,
            got: 1,
            ..
        }
    ));
}
