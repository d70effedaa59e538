//! The integrators on non-linear and time-dependent right-hand sides with closed-form solutions.

use nalgebra::SVector;
use solver::{DenseOutput, Dp5Settings, OdeModel, Rk4Settings, integrate_dp5, integrate_rk4};

/// Logistic growth x′ = r x (1 − x): x(t) = 1 / (1 + (1/x₀ − 1) e^{−rt}).
struct Logistic {
    r: f64,
}
impl OdeModel<1> for Logistic {
    fn rhs(&self, _t: f64, x: &SVector<f64, 1>, dx: &mut SVector<f64, 1>) {
        dx[0] = self.r * x[0] * (1.0 - x[0]);
    }
}

/// Time-dependent forcing: x′ = cos(ωt), v′ = t, so x = sin(ωt)/ω and v = t²/2.
struct Forced {
    omega: f64,
}
impl OdeModel<2> for Forced {
    fn rhs(&self, t: f64, _x: &SVector<f64, 2>, dx: &mut SVector<f64, 2>) {
        dx[0] = (self.omega * t).cos();
        dx[1] = t;
    }
}

#[test]
fn logistic_growth_by_dp5_and_rk4() {
    let model = Logistic { r: 20.0 };
    let x0 = SVector::<f64, 1>::new(0.01);
    let exact = |t: f64| 1.0 / (1.0 + (1.0 / 0.01 - 1.0) * (-20.0 * t).exp());
    let dp5 = integrate_dp5(
        &model,
        0.0,
        &x0,
        0.5,
        &Dp5Settings::with_tolerances(1e-10, 1e-12).unwrap(),
    )
    .unwrap();
    let rk4 = integrate_rk4(
        &model,
        0.0,
        &x0,
        0.5,
        &Rk4Settings::with_step(1e-4).unwrap(),
    )
    .unwrap();
    for i in 0..=50 {
        let t = 0.5 * i as f64 / 50.0;
        // DP5: 100 × rtol on an O(1) solution; RK4: (rh)⁴/120 · r T ≈ 1.3e-14 · 10, allow 1e-11.
        assert!(
            (dp5.state(t).unwrap()[0] - exact(t)).abs() < 1e-8,
            "dp5 at {t}"
        );
        assert!(
            (rk4.state(t).unwrap()[0] - exact(t)).abs() < 1e-11,
            "rk4 at {t}"
        );
    }
}

#[test]
fn time_dependent_forcing_is_integrated_at_the_stage_times() {
    let omega = 30.0;
    let model = Forced { omega };
    let x0 = SVector::<f64, 2>::zeros();
    let traj = integrate_dp5(
        &model,
        0.0,
        &x0,
        1.0,
        &Dp5Settings::with_tolerances(1e-10, 1e-12).unwrap(),
    )
    .unwrap();
    for i in 0..=40 {
        let t = i as f64 / 40.0;
        let x = traj.state(t).unwrap();
        // Quadrature of cos(ωt): errors ~ tolerance × scale 1/ω; t²/2 is integrated exactly by
        // a 5th-order method (up to round-off).
        assert!((x[0] - (omega * t).sin() / omega).abs() < 1e-9, "x at {t}");
        assert!((x[1] - 0.5 * t * t).abs() < 1e-13, "v at {t}");
        let d = traj.derivative(t).unwrap();
        assert!((d[0] - (omega * t).cos()).abs() < 1e-6, "x' at {t}");
    }
}
