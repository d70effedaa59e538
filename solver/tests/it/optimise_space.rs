//! Scaled coordinates and the sanitising of non-finite values.

use solver::optimise::*;

#[test]
fn log_scaling_maps_decades_to_equal_steps() {
    let sp = Space::new(vec![
        Variable::log("c", 1e2, 1e6),
        Variable::linear("k", -2.0, 6.0),
    ])
    .unwrap();
    let mut s = [0.0; 2];
    // 1e4 is two of four decades up: s = 0.5; −2 + 0.25·8 = 0: s = 0.25 (exact up to round-off
    // of ln, 1e-15).
    sp.to_scaled(&[1e4, 0.0], &mut s);
    assert!(
        (s[0] - 0.5).abs() < 1e-15 && (s[1] - 0.25).abs() < 1e-15,
        "{s:?}"
    );
    let mut x = [0.0; 2];
    sp.to_physical(&[0.75, 1.0], &mut x);
    assert!((x[0] / 1e5 - 1.0).abs() < 1e-13 && x[1] == 6.0, "{x:?}");
    // dx/ds = x ln(hi/lo) for the log map, the width for the linear one.
    let mut d = [0.0; 2];
    sp.dx_ds(&[0.5, 0.0], &mut d);
    assert!(
        (d[0] / (1e4 * 1e4_f64.ln()) - 1.0).abs() < 1e-12 && d[1] == 8.0,
        "{d:?}"
    );
    assert_eq!(sp.lower_scaled(), &[0.0, 0.0]);
}

#[test]
fn free_variables_are_searched_in_their_own_units() {
    let sp = Space::new(vec![Variable::free("x")]).unwrap();
    let mut s = [0.0];
    sp.to_scaled(&[3.5], &mut s);
    assert_eq!(s, [3.5]);
    assert_eq!(sp.lower_scaled(), &[f64::NEG_INFINITY]);
}

#[test]
fn nan_constraints_count_as_violated() {
    // c is NaN for x < 0 (think: a failed simulation); min (x + 1)² + y² s.t. c ≤ 0 with
    // c = −1 elsewhere: the best admissible point is x = 0 (within the mesh tolerance).
    let mut p = Constrained {
        num_constraints: 1,
        function: |x: &[f64], c: &mut [f64]| {
            c[0] = if x[0] < 0.0 { f64::NAN } else { -1.0 };
            (x[0] + 1.0).powi(2) + x[1] * x[1]
        },
    };
    let sp = Space::new(vec![
        Variable::linear("x", -1.0, 1.0),
        Variable::linear("y", -1.0, 1.0),
    ])
    .unwrap();
    let r = pattern_search(&mut p, &sp, &[0.5, 0.5], &PatternSearchSettings::default()).unwrap();
    assert!(r.constraints.iter().all(|c| c.is_finite()), "{r:?}");
    assert!(r.max_violation == 0.0 && r.x[0] >= 0.0, "{r:?}");
    // Reached to the mesh tolerance 1e-6 (scaled) = 2e-6 physical, on the start's lattice.
    assert!(r.x[0] < 4e-6 && r.x[1].abs() < 4e-6, "{:?}", r.x);
}

#[test]
fn nowhere_finite_objective_is_not_converged() {
    // Every evaluation fails: no admissible point exists, which must not read as convergence.
    let sp = Space::new(vec![
        Variable::linear("x", -1.0, 1.0),
        Variable::linear("y", -1.0, 1.0),
    ])
    .unwrap();
    let r = pattern_search(
        &mut Objective(|_: &[f64]| f64::NAN),
        &sp,
        &[0.0, 0.0],
        &PatternSearchSettings::default(),
    )
    .unwrap();
    assert_eq!(r.status, Status::Infeasible);
    let r = nelder_mead(
        &mut Objective(|_: &[f64]| f64::NAN),
        &sp,
        &[0.0, 0.0],
        &NelderMeadSettings::default(),
    )
    .unwrap();
    assert_eq!(r.status, Status::Infeasible);
    let r = refine(
        &mut Objective(|_: &[f64]| f64::NAN),
        &sp,
        &[0.0, 0.0],
        &RefineSettings::default(),
    )
    .unwrap();
    assert_eq!(r.status, RefineStatus::NonFiniteStart);
}
