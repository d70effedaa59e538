//! Equilibrium continuation: folds, Hopf points, l₁, against closed forms.

use solver::continuation::{
    BranchStatus, ContinuationError, Criticality, EquilibriumEventKind, EquilibriumSettings,
    FnSystem, HopfPoint, Location, continue_equilibria,
};

/// The Hopf normal form ẋ = μx − ωy + l(x²+y²)x, ẏ = ωx + μy + l(x²+y²)y, parameter μ.
fn hopf_normal_form(omega: f64, l: f64) -> FnSystem<impl Fn(&[f64], f64, &mut [f64])> {
    FnSystem::new(2, move |x: &[f64], mu: f64, out: &mut [f64]| {
        let r2 = x[0] * x[0] + x[1] * x[1];
        out[0] = mu * x[0] - omega * x[1] + l * r2 * x[0];
        out[1] = omega * x[0] + mu * x[1] + l * r2 * x[1];
    })
}

fn only_hopf(events: &[solver::continuation::EquilibriumEvent]) -> &HopfPoint {
    let hopfs: Vec<&HopfPoint> = events
        .iter()
        .filter_map(|e| match &e.kind {
            EquilibriumEventKind::Hopf(h) => {
                assert!(matches!(e.location, Location::Located { .. }), "{e:?}");
                Some(h.as_ref())
            }
            _ => None,
        })
        .collect();
    assert_eq!(hopfs.len(), 1, "{events:?}");
    hopfs[0]
}

#[test]
fn fold_of_x_prime_equals_p_minus_x_squared_is_at_p_zero() {
    // x' = p − x²: equilibria x = ±√p meet at the fold p = 0, x = 0.
    let sys = FnSystem::new(1, |x: &[f64], p: f64, out: &mut [f64]| {
        out[0] = p - x[0] * x[0]
    });
    let settings = EquilibriumSettings {
        increasing: false,
        ..Default::default()
    };
    let branch = continue_equilibria(&sys, &[1.0], 1.0, (-1.0, 2.0), &settings).unwrap();
    // Round the fold and come back up along x = −√p to the boundary p = 2.
    assert_eq!(
        branch.status,
        BranchStatus::ReachedBoundary,
        "{:?}",
        branch.status
    );
    let last = branch.points.last().unwrap();
    assert!((last.param - 2.0).abs() < 1e-12 && (last.x[0] + 2f64.sqrt()).abs() < 1e-9);
    let folds: Vec<_> = branch
        .events
        .iter()
        .filter(|e| e.kind == EquilibriumEventKind::Fold)
        .collect();
    assert_eq!(folds.len(), 1, "{:?}", branch.events);
    let f = folds[0];
    assert!(matches!(f.location, Location::Located { .. }));
    // Newton on the fold system converges quadratically to the exact fold; 1e-10 is its
    // tolerance; x is the square root of the residual scale, so 1e-7 for x.
    assert!(f.param.abs() < 1e-10, "fold at p = {}", f.param);
    assert!(f.x[0].abs() < 1e-7, "fold at x = {}", f.x[0]);
    // Stability: x = +√p is stable (f_x = −2x < 0), x = −√p unstable.
    for pt in &branch.points {
        if pt.x[0] > 1e-6 {
            assert!(pt.stable);
        }
        if pt.x[0] < -1e-6 {
            assert!(!pt.stable && pt.unstable == 1);
        }
    }
}

#[test]
fn hopf_normal_form_point_frequency_and_first_lyapunov_coefficient() {
    for (omega, l, crit) in [
        (2.0, -1.0, Criticality::Supercritical),
        (2.0, 1.0, Criticality::Subcritical),
        (0.5, -3.0, Criticality::Supercritical),
    ] {
        let sys = hopf_normal_form(omega, l);
        let branch =
            continue_equilibria(&sys, &[0.0, 0.0], -0.5, (-0.5, 0.5), &Default::default()).unwrap();
        assert_eq!(branch.status, BranchStatus::ReachedBoundary);
        let h = only_hopf(&branch.events);
        // The Hopf point is μ = 0, x = 0 with eigenvalues μ ± iω. The difference Jacobian
        // (step h = 6.06e-6) of l r² x has the diagonal error l h² ≈ 3.7e-11·|l|, which moves
        // the computed point by as much (measured: 1.1e-10 for l = −3); 1e-9 covers |l| ≤ 3.
        assert!(h.param.abs() < 1e-9, "{}", h.param);
        assert!((h.omega - omega).abs() < 1e-9, "{}", h.omega);
        // l₁ in closed form: with ⟨q, q⟩ = ⟨p, q⟩ = 1, q = (1, −i)/√2, the coordinate
        // z = ⟨p, x⟩ = (x + iy)/√2 obeys ż = (μ + iω) z + 2l|z|²z, so c₁ = 2l and
        // l₁ = Re c₁/ω = 2l/ω. The third differences are exact on a cubic up to rounding,
        // ~1e-10; 1e-7 relative leaves room.
        let want = 2.0 * l / omega;
        assert!(
            (h.first_lyapunov - want).abs() < 1e-7 * want.abs(),
            "l1 = {} want {want}",
            h.first_lyapunov
        );
        assert!(h.first_lyapunov_error < 1e-7 * want.abs());
        assert_eq!(h.criticality, crit);
        // d Re λ/dμ = 1; the difference of the difference Jacobian is good to ~1e-6.
        assert!(
            (h.transversality - 1.0).abs() < 1e-6,
            "{}",
            h.transversality
        );
        // Stability flips at the Hopf point.
        for pt in &branch.points {
            assert_eq!(pt.stable, pt.param < 0.0, "{}", pt.param);
        }
    }
}

/// ẋ = S C(p, q) S⁻¹ x with C the companion matrix of s³ + q s² + 2 s + p: Routh–Hurwitz puts
/// the Hopf point at p = 2q with ω = √2, since s³ + q s² + 2s + 2q = (s + q)(s² + 2).
#[test]
fn linear_oscillator_hopf_parameter_in_closed_form() {
    let q = 3.0;
    let s = nalgebra::Matrix3::new(2.0, 0.3, -0.1, 0.2, 1.5, 0.4, -0.3, 0.1, 1.0);
    let si = s.try_inverse().unwrap();
    let sys = FnSystem::new(3, move |x: &[f64], p: f64, out: &mut [f64]| {
        let c = nalgebra::Matrix3::new(0.0, 1.0, 0.0, 0.0, 0.0, 1.0, -p, -2.0, -q);
        let y = s * c * si * nalgebra::Vector3::new(x[0], x[1], x[2]);
        out.copy_from_slice(y.as_slice());
    });
    let branch =
        continue_equilibria(&sys, &[0.0; 3], 1.0, (1.0, 10.0), &Default::default()).unwrap();
    let h = only_hopf(&branch.events);
    // Linear in x: the difference Jacobian is exact to rounding, the extended system's
    // solution to the Newton tolerance 1e-10 (relative to 1 + |z|).
    assert!((h.param - 2.0 * q).abs() < 1e-8, "Hopf at p = {}", h.param);
    assert!((h.omega - 2f64.sqrt()).abs() < 1e-8, "omega = {}", h.omega);
    // A linear system has l₁ = 0: no criticality is claimed.
    assert_eq!(h.criticality, Criticality::Degenerate, "{h:?}");
    assert!(
        branch
            .points
            .iter()
            .all(|pt| pt.stable == (pt.param < 2.0 * q))
    );
}

#[test]
fn bad_input_is_a_typed_error() {
    let sys = hopf_normal_form(1.0, -1.0);
    let e = continue_equilibria(&sys, &[0.0], 0.0, (-1.0, 1.0), &Default::default()).unwrap_err();
    assert!(matches!(
        e,
        ContinuationError::DimensionMismatch {
            expected: 2,
            got: 1,
            ..
        }
    ));
    let e =
        continue_equilibria(&sys, &[0.0, 0.0], 2.0, (-1.0, 1.0), &Default::default()).unwrap_err();
    assert!(matches!(e, ContinuationError::Solver(_)), "{e}");
    let bad = EquilibriumSettings {
        min_step: 0.0,
        ..Default::default()
    };
    let e = continue_equilibria(&sys, &[0.0, 0.0], 0.0, (-1.0, 1.0), &bad).unwrap_err();
    assert!(e.to_string().contains("min_step"), "{e}");
    // No equilibrium near the start: x' = 1 + x² has none; the error names the parameter.
    let none = FnSystem::new(1, |x: &[f64], p: f64, out: &mut [f64]| {
        out[0] = 1.0 + p * p + x[0] * x[0]
    });
    let e = continue_equilibria(&none, &[0.0], 0.5, (0.0, 1.0), &Default::default()).unwrap_err();
    assert!(e.to_string().contains("parameter 0.5"), "{e}");
}

#[test]
fn first_lyapunov_coefficient_with_quadratic_terms_matches_guckenheimer_holmes() {
    // ẋ = μx − y + x² + xy − x³, ẏ = x + μy + y². For ẋ = −ωy + f, ẏ = ωx + g at μ = 0,
    // Guckenheimer & Holmes (3.4.11) give the cubic coefficient of ṙ = μr + a r³:
    // a = (f_xxx + f_xyy + g_xxy + g_yyy)/16
    //   + (f_xy(f_xx + f_yy) − g_xy(g_xx + g_yy) − f_xx g_xx + f_yy g_yy)/(16ω)
    //   = −6/16 + (1·2)/16 = −1/4 (ω = 1). In the normalisation ⟨q, q⟩ = 1, l₁ = 2a/ω
    // (as for the normal form above, where a = l), so l₁ = −1/2. The quadratic terms enter
    // only through the B(q, A⁻¹B) and B(q̄, (2iω − A)⁻¹B) terms.
    let sys = FnSystem::new(2, |x: &[f64], mu: f64, out: &mut [f64]| {
        out[0] = mu * x[0] - x[1] + x[0] * x[0] + x[0] * x[1] - x[0].powi(3);
        out[1] = x[0] + mu * x[1] + x[1] * x[1];
    });
    let branch =
        continue_equilibria(&sys, &[0.0, 0.0], -0.2, (-0.2, 0.2), &Default::default()).unwrap();
    let h = only_hopf(&branch.events);
    println!(
        "l1 = {} (error estimate {:e})",
        h.first_lyapunov, h.first_lyapunov_error
    );
    // Richardson-extrapolated differences of a cubic: exact to rounding, ~1e-9.
    assert!(
        (h.first_lyapunov + 0.5).abs() < 1e-7,
        "{}",
        h.first_lyapunov
    );
    assert_eq!(h.criticality, Criticality::Supercritical);
}

#[test]
fn branch_point_of_the_pitchfork_is_located_at_p_zero() {
    // x' = p x − x³: along x = 0 the bordered determinant det [[p, 0], [0, 1]] = p changes
    // sign at the pitchfork p = 0 (no fold: ṗ = 1 throughout; no Hopf: the eigenvalue is real).
    let sys = FnSystem::new(1, |x: &[f64], p: f64, out: &mut [f64]| {
        out[0] = p * x[0] - x[0].powi(3)
    });
    let branch = continue_equilibria(&sys, &[0.0], -1.0, (-1.0, 1.0), &Default::default()).unwrap();
    assert_eq!(branch.events.len(), 1, "{:?}", branch.events);
    let e = &branch.events[0];
    assert_eq!(e.kind, EquilibriumEventKind::BranchPoint);
    assert!(matches!(e.location, Location::Located { .. }), "{e:?}");
    // The test function is linear in the arclength, so regula falsi lands on it to rounding.
    assert!(e.param.abs() < 1e-10 && e.x[0].abs() < 1e-12, "{e:?}");
}
