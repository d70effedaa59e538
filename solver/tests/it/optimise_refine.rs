//! Trust-region SQP refinement with Clarabel QPs.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use solver::optimise::*;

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

/// min x + y s.t. x² + y² ≤ 2: KKT point (−1, −1), multiplier ½.
fn circle(x: &[f64], c: &mut [f64]) -> f64 {
    c[0] = x[0] * x[0] + x[1] * x[1] - 2.0;
    x[0] + x[1]
}

#[test]
fn rosenbrock_refined_to_the_optimum() {
    let space = boxed(-5.0, 5.0);
    let settings = RefineSettings::builder()
        .max_iterations(200)
        .max_evaluations(5000)
        .build()
        .unwrap();
    let r = refine(&mut Objective(rosenbrock), &space, &[-1.2, 1.0], &settings).unwrap();
    assert_eq!(r.status, RefineStatus::Kkt);
    // Stationarity ≤ 1e-6 in s = (x + 5)/10 is ‖∇f‖ ≤ 1e-7 in x; the Hessian at (1, 1) has
    // smallest eigenvalue ≈ 0.4, so ‖x − (1, 1)‖ ≲ 2.5e-7. 1e-6 leaves room for the
    // finite-difference gradient.
    assert!(
        (r.x[0] - 1.0).abs() < 1e-6 && (r.x[1] - 1.0).abs() < 1e-6,
        "{:?}",
        r.x
    );
    let k = r.kkt.unwrap();
    assert!(k.stationarity <= 1e-6 && k.feasibility == 0.0);
}

#[test]
fn pattern_search_then_refine_on_the_circle() {
    let space = boxed(-3.0, 3.0);
    let mut p = Constrained {
        num_constraints: 1,
        function: circle,
    };
    let ps = pattern_search(
        &mut p,
        &space,
        &[0.5, 0.0],
        &PatternSearchSettings::default(),
    )
    .unwrap();
    let r = refine(&mut p, &space, &ps.x, &RefineSettings::default()).unwrap();
    assert_eq!(r.status, RefineStatus::Kkt);
    assert_eq!(r.qp_status, Some(QpStatus::Solved));
    // The KKT point is regular and the Lagrangian Hessian (2λ I = I) positive definite, so a
    // residual ≤ 1e-6 (scaled; ×1/6 in physical units) puts x within ~1e-6 of (−1, −1).
    assert!(
        (r.x[0] + 1.0).abs() < 1e-6 && (r.x[1] + 1.0).abs() < 1e-6,
        "{:?}",
        r.x
    );
    assert!(r.max_violation <= 1e-6);
    // In s = (x + 3)/6 both ∇f and ∇c are multiplied by 6, so the multiplier is the physical
    // one, ½; its error is of the order of the stationarity tolerance.
    assert!((r.multipliers[0] - 0.5).abs() < 1e-6, "{:?}", r.multipliers);
    assert!(r.f <= ps.f && r.max_violation <= ps.max_violation.max(0.0));
}

#[test]
fn bounded_quadratic_optimum_on_the_bound() {
    let q = |x: &[f64]| (x[0] - 2.0).powi(2) + 2.0 * (x[1] + 0.5).powi(2);
    let r = refine(
        &mut Objective(q),
        &boxed(-1.0, 1.0),
        &[0.0, 0.0],
        &RefineSettings::default(),
    )
    .unwrap();
    assert_eq!(r.status, RefineStatus::Kkt);
    // KKT tolerance 1e-6 (scaled) on a quadratic with curvature ≥ 2 (physical): |Δy| ≲ 1e-6;
    // x sits on the bound up to the QP solver's interior-point margin.
    assert!(
        (r.x[0] - 1.0).abs() < 1e-8 && (r.x[1] + 0.5).abs() < 1e-6,
        "{:?}",
        r.x
    );
}

/// A problem with two constraints and a NaN region, for the property test.
fn two_constraints(x: &[f64], c: &mut [f64]) -> f64 {
    c[0] = x[0] * x[0] + x[1] * x[1] - 2.0;
    c[1] = x[1] - x[0] - 0.5;
    if x[0] > 2.5 {
        f64::NAN
    } else {
        (x[0] - 2.0).powi(2) + (x[1] - 1.0).powi(2) + x[0] * x[1]
    }
}

/// Objective-and-constraints closure of the property test.
type ProblemFn = dyn FnMut(&[f64], &mut [f64]) -> f64;

fn sanitised(f: f64) -> f64 {
    if f.is_finite() { f } else { f64::INFINITY }
}

#[test]
fn refinement_never_worsens_its_start() {
    // Property: over 60 seeded random starts per problem, the returned point is never less
    // feasible than the start, and never has a larger objective if the start was feasible.
    let mut rng = ChaCha8Rng::seed_from_u64(20240613);
    let space = boxed(-3.0, 3.0);
    let settings = RefineSettings::default();
    let ctol = settings.constraint_tolerance;
    let mut improved = 0;
    for trial in 0..60 {
        let x0 = [rng.random_range(-3.0..3.0), rng.random_range(-3.0..3.0)];
        let mut problems: Vec<(usize, Box<ProblemFn>)> = vec![
            (0, Box::new(|x: &[f64], _c: &mut [f64]| rosenbrock(x))),
            (1, Box::new(circle)),
            (2, Box::new(two_constraints)),
            // Infeasible on the whole box: x + y + 7 ≤ 0 (min of x + y + 7 is 1).
            (
                1,
                Box::new(|x: &[f64], c: &mut [f64]| {
                    c[0] = x[0] + x[1] + 7.0;
                    x[0] * x[0] + x[1]
                }),
            ),
        ];
        for (k, (m, func)) in problems.iter_mut().enumerate() {
            let mut c0 = vec![0.0; *m];
            let f0 = sanitised(func(&x0, &mut c0));
            let v0 = max_violation(&c0);
            let mut p = Constrained {
                num_constraints: *m,
                function: &mut *func,
            };
            let r = refine(&mut p, &space, &x0, &settings).unwrap();
            let tag = format!("trial {trial} problem {k} x0 {x0:?}: {r:?}");
            assert!(r.max_violation <= v0, "less feasible: {tag}");
            if v0 <= ctol {
                assert!(r.f <= f0, "worse: {tag}");
            }
            // The result's own numbers are those of its point.
            let mut c = vec![0.0; *m];
            assert_eq!(sanitised(func(&r.x, &mut c)), r.f, "{tag}");
            assert_eq!(c, r.constraints, "{tag}");
            if r.f < f0 || r.max_violation < v0 {
                improved += 1;
            }
        }
    }
    // Not a vacuous property: most runs must actually move.
    assert!(improved > 150, "only {improved} of 240 runs improved");
}

#[test]
fn infeasible_start_moves_to_feasibility() {
    // From (2, 2) (c = 6) the elastic QP steps restore x² + y² ≤ 2, then converge.
    let mut p = Constrained {
        num_constraints: 1,
        function: circle,
    };
    let r = refine(
        &mut p,
        &boxed(-3.0, 3.0),
        &[2.0, 2.0],
        &RefineSettings::default(),
    )
    .unwrap();
    assert_eq!(r.status, RefineStatus::Kkt, "{r:?}");
    assert!(
        (r.x[0] + 1.0).abs() < 1e-6 && (r.x[1] + 1.0).abs() < 1e-6,
        "{:?}",
        r.x
    );
}

#[test]
fn bad_settings_are_typed_errors() {
    let e = RefineSettings::builder()
        .kkt_tolerance(0.0)
        .build()
        .unwrap_err();
    assert!(matches!(
        e,
        OptimError::InvalidSetting {
            name: "kkt_tolerance",
            ..
        }
    ));
    let e = RefineSettings::builder()
        .initial_radius(f64::NAN)
        .build()
        .unwrap_err();
    assert!(matches!(
        e,
        OptimError::InvalidSetting {
            name: "initial_radius",
            ..
        }
    ));
    let e = RefineSettings::builder()
        .max_radius(0.01)
        .build()
        .unwrap_err();
    assert!(matches!(
        e,
        OptimError::InvalidSetting {
            name: "max_radius",
            ..
        }
    ));
    let e = RefineSettings::builder()
        .fd(FdSettings {
            step: -1.0,
            central: true,
        })
        .build()
        .unwrap_err();
    assert!(matches!(
        e,
        OptimError::InvalidSetting {
            name: "fd.step",
            ..
        }
    ));
}
