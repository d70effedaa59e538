//! The minimax refinement on problems with known optima (two tying quadratics, the Chebyshev
//! line of eˣ on [0, 1], a constrained max, an optimum on a bound) and every degenerate case of
//! issue 11's "Bad input", each ending with a named status and never worse than its start.

use solver::optimise::*;

/// (role, value, gradient) of one piece.
type Triple = (PieceRole, f64, Vec<f64>);

/// A problem from a closure writing (role, value, gradient) triples.
struct Pieces<F>(F);

impl<F: FnMut(&[f64]) -> Option<Vec<Triple>>> MinimaxProblem for Pieces<F> {
    fn evaluate(&mut self, x: &[f64], pieces: &mut Vec<Piece>) -> Result<(), PieceError> {
        pieces.clear();
        let Some(list) = (self.0)(x) else {
            return Err(PieceError::NonFinite {
                kind: PieceKind::Other,
                time: None,
            });
        };
        for (i, (role, value, gradient)) in list.into_iter().enumerate() {
            pieces.push(Piece {
                role,
                kind: PieceKind::Other,
                branch: 0,
                index: i,
                time: None,
                value,
                gradient,
            });
        }
        Ok(())
    }
}

use PieceRole::{Constraint, Objective};

fn square(lim: f64) -> Space {
    Space::new(vec![
        Variable::linear("x", -lim, lim),
        Variable::linear("y", -lim, lim),
    ])
    .unwrap()
}

fn certified(r: &MinimaxResult) -> &KktCertificate {
    assert_eq!(r.status, MinimaxStatus::Converged, "{r:#?}");
    let c = r.certificate.as_ref().unwrap();
    assert!(
        c.stationarity <= 1e-6 && c.complementarity <= 1e-6,
        "{c:#?}"
    );
    assert!(r.f <= r.f_start);
    c
}

#[test]
fn two_tying_quadratics_meet_at_the_origin() {
    // max((x−1)² + y², (x+1)² + y²) = (|x| + 1)² + y²: minimum 1 at (0, 0), λ = (½, ½).
    let mut p = Pieces(|x: &[f64]| {
        Some(vec![
            (
                Objective,
                (x[0] - 1.0).powi(2) + x[1] * x[1],
                vec![2.0 * (x[0] - 1.0), 2.0 * x[1]],
            ),
            (
                Objective,
                (x[0] + 1.0).powi(2) + x[1] * x[1],
                vec![2.0 * (x[0] + 1.0), 2.0 * x[1]],
            ),
        ])
    });
    let r = minimax_refine(
        &mut p,
        &square(3.0),
        &[0.7, 0.5],
        &MinimaxSettings::default(),
    )
    .unwrap();
    let c = certified(&r);
    // Scaled stationarity 1e-6 bounds the distance to the optimum by ~1e-6 (the Hessian is 2I).
    assert!(r.x[0].abs() < 1e-5 && r.x[1].abs() < 1e-5, "{:?}", r.x);
    assert!((r.f - 1.0).abs() < 1e-9);
    assert_eq!(c.pieces.len(), 2);
    for piece in &c.pieces {
        assert!((piece.multiplier - 0.5).abs() < 1e-4, "{c:#?}");
    }
    assert!(r.iterations <= 30);
}

#[test]
fn chebyshev_line_of_exp_equioscillates() {
    // Best uniform line a + b t to eᵗ on [0, 1]: b = e − 1, ξ = ln b, E = (1 + bξ − b)/2,
    // a = 1 − E (equioscillation at 0, ξ, 1). On points containing 0, ξ, 1 the discrete optimum
    // is the continuous one, since |eᵗ − a − bt| ≤ E on all of [0, 1].
    let b = std::f64::consts::E - 1.0;
    let xi = b.ln();
    let e_opt = (1.0 + b * xi - b) / 2.0;
    let mut ts: Vec<f64> = (0..=10).map(|i| i as f64 / 10.0).collect();
    ts.push(xi);
    let mut p = Pieces(move |x: &[f64]| {
        let mut v = Vec::new();
        for &t in &ts {
            let r = t.exp() - x[0] - x[1] * t;
            v.push((Objective, r, vec![-1.0, -t]));
            v.push((Objective, -r, vec![1.0, t]));
        }
        Some(v)
    });
    let r = minimax_refine(
        &mut p,
        &square(5.0),
        &[0.5, 2.0],
        &MinimaxSettings::default(),
    )
    .unwrap();
    certified(&r);
    // A vertex optimum (3 active pieces, 2 variables): the QP steps find it to round-off.
    assert!((r.x[0] - (1.0 - e_opt)).abs() < 1e-9, "{:?}", r.x);
    assert!((r.x[1] - b).abs() < 1e-9);
    assert!((r.f - e_opt).abs() < 1e-12);
}

fn max_xy_with_sum_constraint() -> Pieces<impl FnMut(&[f64]) -> Option<Vec<Triple>>> {
    // min max(x, y) s.t. 2 − x − y ≤ 0: optimum (1, 1), F = 1, λ = (½, ½), μ = ½.
    Pieces(|x: &[f64]| {
        Some(vec![
            (Objective, x[0], vec![1.0, 0.0]),
            (Objective, x[1], vec![0.0, 1.0]),
            (Constraint, 2.0 - x[0] - x[1], vec![-1.0, -1.0]),
        ])
    })
}

#[test]
fn constrained_max_has_the_textbook_multipliers() {
    for start in [[3.0, 0.5], [0.0, 0.0]] {
        // (0, 0) is infeasible (c = 2): the elastic QP restores feasibility first.
        let mut p = max_xy_with_sum_constraint();
        let r = minimax_refine(&mut p, &square(5.0), &start, &MinimaxSettings::default()).unwrap();
        assert_eq!(r.status, MinimaxStatus::Converged, "{start:?}: {r:#?}");
        let c = r.certificate.as_ref().unwrap();
        assert!(c.stationarity <= 1e-6 && c.complementarity <= 1e-6);
        assert!(
            (r.x[0] - 1.0).abs() < 1e-8 && (r.x[1] - 1.0).abs() < 1e-8,
            "{:?}",
            r.x
        );
        let mu: Vec<f64> = c
            .pieces
            .iter()
            .filter(|p| p.role == Constraint)
            .map(|p| p.multiplier)
            .collect();
        assert_eq!(mu.len(), 1);
        assert!((mu[0] - 0.5).abs() < 1e-6, "{c:#?}");
    }
}

#[test]
fn optimum_on_a_bound_reports_its_bound_multiplier() {
    // min max(x, 2x − 1) on x ∈ [1, 2] (y free of the objective): F = x, active bound x ≥ 1
    // with ν = 1 (2x − 1 ties with x at x = 1, so λ may split; ν = Σλᵢ∂fᵢ/∂x ∈ [1, 2]).
    let mut p = Pieces(|x: &[f64]| {
        Some(vec![
            (Objective, x[0], vec![1.0, 0.0]),
            (Objective, 2.0 * x[0] - 1.0, vec![2.0, 0.0]),
        ])
    });
    let space = Space::new(vec![
        Variable::linear("x", 1.0, 2.0),
        Variable::linear("y", 0.0, 1.0),
    ])
    .unwrap();
    let r = minimax_refine(&mut p, &space, &[1.6, 0.3], &MinimaxSettings::default()).unwrap();
    let c = certified(&r);
    assert!((r.x[0] - 1.0).abs() < 1e-12);
    assert_eq!(c.bounds.len(), 1);
    assert_eq!(c.bounds[0].variable, "x");
    assert!(!c.bounds[0].upper && c.bounds[0].multiplier > 0.0);
}

#[test]
fn no_objective_piece_is_a_failed_start() {
    let mut p = Pieces(|_: &[f64]| Some(vec![(Constraint, -1.0, vec![0.0, 0.0])]));
    let r = minimax_refine(
        &mut p,
        &square(1.0),
        &[0.2, 0.1],
        &MinimaxSettings::default(),
    )
    .unwrap();
    assert_eq!(r.status, MinimaxStatus::StartFailed);
    assert_eq!(r.failure, Some(PieceError::NoObjective));
    assert_eq!(r.x, vec![0.2, 0.1]);
}

#[test]
fn non_finite_start_is_a_failed_start() {
    let mut p = Pieces(|_: &[f64]| Some(vec![(Objective, f64::NAN, vec![0.0, 0.0])]));
    let r = minimax_refine(
        &mut p,
        &square(1.0),
        &[0.2, 0.1],
        &MinimaxSettings::default(),
    )
    .unwrap();
    assert_eq!(r.status, MinimaxStatus::StartFailed);
    assert!(matches!(r.failure, Some(PieceError::NonFinite { .. })));
    let mut p = Pieces(|_: &[f64]| Some(vec![(Objective, 1.0, vec![0.0])]));
    let r = minimax_refine(
        &mut p,
        &square(1.0),
        &[0.2, 0.1],
        &MinimaxSettings::default(),
    )
    .unwrap();
    assert!(matches!(
        r.failure,
        Some(PieceError::GradientLength {
            expected: 2,
            got: 1,
            ..
        })
    ));
}

#[test]
fn failing_trial_points_never_move_the_start() {
    // Only the exact start evaluates; every trial fails: the start comes back, labelled.
    let mut p = Pieces(|x: &[f64]| {
        (x == [0.5, 0.5]).then(|| vec![(Objective, x[0] + x[1], vec![1.0, 1.0])])
    });
    let r = minimax_refine(
        &mut p,
        &square(1.0),
        &[0.5, 0.5],
        &MinimaxSettings::default(),
    )
    .unwrap();
    assert!(
        matches!(
            r.status,
            MinimaxStatus::SmallTrustRegion | MinimaxStatus::MaxIterations
        ),
        "{:?}",
        r.status
    );
    assert_eq!(r.x, vec![0.5, 0.5]);
    assert_eq!(r.f, 1.0);
    assert!(r.failed_evaluations > 0 && r.failure.is_some());
}

#[test]
fn qp_cut_short_is_qp_failed() {
    // One interior-point iteration cannot solve the step QP: Clarabel reports MaxIterations.
    let mut p = max_xy_with_sum_constraint();
    let settings = MinimaxSettings::builder()
        .qp_max_iterations(1)
        .build()
        .unwrap();
    let r = minimax_refine(&mut p, &square(5.0), &[3.0, 0.5], &settings).unwrap();
    assert_eq!(
        r.status,
        MinimaxStatus::QpFailed(QpStatus::MaxIterations),
        "{r:#?}"
    );
    assert_eq!(r.x, vec![3.0, 0.5]);
}

#[test]
fn exact_ties_at_the_start_are_handled() {
    // The start (0, 0.5) of the tying quadratics already has f₁ = f₂ exactly.
    let mut p = Pieces(|x: &[f64]| {
        Some(vec![
            (
                Objective,
                (x[0] - 1.0).powi(2) + x[1] * x[1],
                vec![2.0 * (x[0] - 1.0), 2.0 * x[1]],
            ),
            (
                Objective,
                (x[0] + 1.0).powi(2) + x[1] * x[1],
                vec![2.0 * (x[0] + 1.0), 2.0 * x[1]],
            ),
        ])
    });
    let r = minimax_refine(
        &mut p,
        &square(3.0),
        &[0.0, 0.5],
        &MinimaxSettings::default(),
    )
    .unwrap();
    certified(&r);
    assert!(r.x[1].abs() < 1e-5);
}

#[test]
fn extreme_magnitudes_end_with_a_named_status_never_worse() {
    // The tying quadratics scaled by 1e±300: the objective is divided by its start magnitude
    // and the certificate is relative, so the run converges as at scale 1, to the same point.
    for scale in [1e300, 1e-300] {
        let mut p = Pieces(move |x: &[f64]| {
            Some(vec![
                (
                    Objective,
                    scale * ((x[0] - 1.0).powi(2) + x[1] * x[1]),
                    vec![scale * 2.0 * (x[0] - 1.0), scale * 2.0 * x[1]],
                ),
                (
                    Objective,
                    scale * ((x[0] + 1.0).powi(2) + x[1] * x[1]),
                    vec![scale * 2.0 * (x[0] + 1.0), scale * 2.0 * x[1]],
                ),
            ])
        });
        let r = minimax_refine(
            &mut p,
            &square(3.0),
            &[0.7, 0.5],
            &MinimaxSettings::default(),
        )
        .unwrap();
        assert!(r.f <= r.f_start, "scale {scale}: {r:#?}");
        certified(&r);
        assert!(
            r.x[0].abs() < 1e-5 && r.x[1].abs() < 1e-5,
            "scale {scale}: {:?}",
            r.x
        );
    }
}

#[test]
fn bad_settings_are_named() {
    let e = MinimaxSettings::builder()
        .kkt_tolerance(-1.0)
        .build()
        .unwrap_err();
    assert!(matches!(
        e,
        OptimError::InvalidSetting {
            name: "kkt_tolerance",
            ..
        }
    ));
    let e = MinimaxSettings::builder()
        .max_iterations(0)
        .build()
        .unwrap_err();
    assert!(matches!(
        e,
        OptimError::InvalidSetting {
            name: "max_iterations",
            ..
        }
    ));
}
