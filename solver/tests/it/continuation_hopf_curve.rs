//! Two-parameter continuation of Hopf points against closed forms.

use solver::continuation::{
    BranchStatus, Criticality, HopfCurveSettings, TwoParamSystem, continue_hopf_curve,
};

/// ẋ = S C(p, q) S⁻¹ x, C the companion matrix of s³ + q s² + 2 s + p: the Hopf curve is
/// p = 2q with ω = √2 for every q > 0, since s³ + q s² + 2s + 2q = (s + q)(s² + 2).
struct Companion;

impl TwoParamSystem for Companion {
    fn dim(&self) -> usize {
        3
    }
    fn rhs(&self, x: &[f64], p: f64, q: f64, out: &mut [f64]) {
        let s = nalgebra::Matrix3::new(2.0, 0.3, -0.1, 0.2, 1.5, 0.4, -0.3, 0.1, 1.0);
        let c = nalgebra::Matrix3::new(0.0, 1.0, 0.0, 0.0, 0.0, 1.0, -p, -2.0, -q);
        let y = s * c * s.try_inverse().unwrap() * nalgebra::Vector3::new(x[0], x[1], x[2]);
        out.copy_from_slice(y.as_slice());
    }
}

#[test]
fn hopf_curve_of_the_linear_oscillator_is_p_equals_two_q() {
    let curve = continue_hopf_curve(
        &Companion,
        &[0.0; 3],
        5.5,
        3.0,
        1.4,
        (0.0, 20.0),
        (1.0, 6.0),
        &HopfCurveSettings::default(),
    )
    .unwrap();
    assert_eq!(
        curve.status,
        BranchStatus::ReachedBoundary,
        "{:?}",
        curve.status
    );
    assert!(curve.points.len() > 10);
    let last = curve.points.last().unwrap();
    assert!(last.q > 5.5, "the curve ends at q = {}", last.q);
    let mut worst = 0.0f64;
    for pt in &curve.points {
        // Linear: the difference Jacobian is exact to rounding; Newton tolerance 1e-10
        // relative to 1 + ‖z‖ ≈ 13: 1e-8 on p and ω.
        worst = worst.max((pt.hopf.param - 2.0 * pt.q).abs());
        assert!(
            (pt.hopf.omega - 2f64.sqrt()).abs() < 1e-8,
            "{}",
            pt.hopf.omega
        );
        assert_eq!(pt.hopf.criticality, Criticality::Degenerate);
    }
    println!(
        "Hopf curve p = 2q: worst |p - 2q| = {worst:e} over {} points",
        curve.points.len()
    );
    assert!(worst < 1e-8);
}

/// ṙ = μ r + ν r³ − r⁵, θ̇ = 1: the Hopf curve is μ = 0 for all ν with l₁ = 2ν (the
/// normal-form coordinate of the equilibria tests), so the criticality changes at the
/// Bautin point (μ, ν) = (0, 0).
struct Bautin;

impl TwoParamSystem for Bautin {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&self, x: &[f64], mu: f64, nu: f64, out: &mut [f64]) {
        let r2 = x[0] * x[0] + x[1] * x[1];
        let g = mu + nu * r2 - r2 * r2;
        out[0] = g * x[0] - x[1];
        out[1] = x[0] + g * x[1];
    }
}

#[test]
fn bautin_point_where_the_first_lyapunov_coefficient_changes_sign() {
    let curve = continue_hopf_curve(
        &Bautin,
        &[0.0, 0.0],
        0.01,
        -0.5,
        1.0,
        (-1.0, 1.0),
        (-0.5, 0.5),
        &HopfCurveSettings::default(),
    )
    .unwrap();
    assert_eq!(
        curve.status,
        BranchStatus::ReachedBoundary,
        "{:?}",
        curve.status
    );
    for pt in &curve.points {
        // μ = 0 up to the difference Jacobian's truncation ν h² ≈ 4e-11.
        assert!(pt.hopf.param.abs() < 1e-9, "{}", pt.hopf.param);
        assert!((pt.hopf.first_lyapunov - 2.0 * pt.q).abs() < 1e-6, "{pt:?}");
    }
    assert_eq!(curve.bautin.len(), 1, "{:?}", curve.bautin);
    let b = curve.bautin[0];
    // l₁ is linear in ν, so the interpolated zero is exact up to l₁'s error (~1e-8).
    println!("Bautin point at ({}, {})", b.p, b.q);
    assert!(b.p.abs() < 1e-9 && b.q.abs() < 1e-7, "{b:?}");
}
