//! Bad input gives a typed error naming the item, and budgets give a status, never a panic or NaN.

use crate::common;

use common::Oscillator;
use nalgebra::{SMatrix, SVector};
use solver::{
    Dp5Settings, ExactSettings, IntegrationStatus, Method, OdeModel, ResponseSpec, Rk4Settings,
    SolverError, evaluate_response, evaluate_response_exact, evaluate_response_ode, integrate_dp5,
    integrate_rk4, propagate_exact,
};

/// x′ = −x, but the right-hand side returns NaN from t = 0.1 s on (a model bug).
struct NanAfter;
impl OdeModel<1> for NanAfter {
    fn rhs(&self, t: f64, x: &SVector<f64, 1>, dx: &mut SVector<f64, 1>) {
        dx[0] = if t >= 0.1 { f64::NAN } else { -x[0] };
    }
}

/// x′ = x², x(0) = 1: x = 1/(1 − t) blows up at t = 1.
struct BlowUp;
impl OdeModel<1> for BlowUp {
    fn rhs(&self, _t: f64, x: &SVector<f64, 1>, dx: &mut SVector<f64, 1>) {
        dx[0] = x[0] * x[0];
    }
}

fn x1(v: f64) -> SVector<f64, 1> {
    SVector::<f64, 1>::new(v)
}

#[test]
fn non_finite_state_matrix_and_initial_state_are_named() {
    let osc = Oscillator::gear_like();
    let mut a = osc.matrix();
    a[(1, 0)] = f64::INFINITY;
    let x0 = SVector::<f64, 2>::new(0.0, 1.0);
    assert!(matches!(
        propagate_exact(&a, &x0, 0.5, &ExactSettings::default()),
        Err(SolverError::NonFiniteStateMatrix { row: 1, col: 0, .. })
    ));
    let bad_x0 = SVector::<f64, 2>::new(0.0, f64::NAN);
    assert!(matches!(
        propagate_exact(&osc.matrix(), &bad_x0, 0.5, &ExactSettings::default()),
        Err(SolverError::NonFiniteInitialState { index: 1, .. })
    ));
    assert!(matches!(
        integrate_dp5(&osc.model(), 0.0, &bad_x0, 0.5, &Dp5Settings::default()),
        Err(SolverError::NonFiniteInitialState { index: 1, .. })
    ));
    let spec = ResponseSpec {
        x0: bad_x0,
        output: SVector::<f64, 2>::new(1.0, 0.0),
        window: 0.5,
        band: 0.0015,
    };
    for method in [
        Method::Exact(ExactSettings::default()),
        Method::Dp5(Dp5Settings::default()),
        Method::Rk4(Rk4Settings::default()),
    ] {
        assert!(matches!(
            evaluate_response(&osc.model(), &spec, &method),
            Err(SolverError::NonFiniteInitialState { index: 1, .. })
        ));
    }
}

#[test]
fn a_nan_right_hand_side_is_reported_with_its_time() {
    for r in [
        integrate_dp5(&NanAfter, 0.0, &x1(1.0), 0.5, &Dp5Settings::default()).map(|_| ()),
        integrate_rk4(&NanAfter, 0.0, &x1(1.0), 0.5, &Rk4Settings::default()).map(|_| ()),
    ] {
        match r {
            // The first evaluation at or after 0.1 s fails: within one step (≤ 0.05 s here).
            Err(SolverError::NonFiniteDerivative { t, index: 0 }) => {
                assert!((0.1..0.15).contains(&t), "t = {t}")
            }
            other => panic!("expected NonFiniteDerivative, got {other:?}"),
        }
    }
}

#[test]
fn finite_time_blow_up_is_a_step_underflow_near_t_1() {
    // The controller shrinks the step as x = 1/(1 − t) steepens, until 0.1 h falls below the
    // resolution ε·t of the time itself; x stays finite (≈ 1/h ≪ 1e308) up to that point.
    let r =
        integrate_dp5(&BlowUp, 0.0, &x1(1.0), 2.0, &Dp5Settings::default()).map(|tr| tr.status());
    match r {
        Ok(IntegrationStatus::StepSizeUnderflow { t_reached: t, step }) => {
            assert!((t - 1.0).abs() < 1e-3, "t = {t}");
            assert!(
                step > 0.0 && step < 10.0 * f64::EPSILON * t,
                "step = {step}"
            );
        }
        other => panic!("expected StepSizeUnderflow near t = 1, got {other:?}"),
    }
}

#[test]
fn invalid_tolerances_and_settings_are_named() {
    assert!(matches!(
        Dp5Settings::with_tolerances(-1e-6, 1e-9),
        Err(SolverError::InvalidTolerance { name: "rtol", .. })
    ));
    assert!(matches!(
        Dp5Settings::with_tolerances(1e-17, 1e-9),
        Err(SolverError::InvalidTolerance { name: "rtol", .. })
    ));
    assert!(matches!(
        Dp5Settings::with_tolerances(1e-6, f64::NAN),
        Err(SolverError::InvalidTolerance { name: "atol", .. })
    ));
    assert!(matches!(
        Dp5Settings::builder().max_steps(0).build(),
        Err(SolverError::InvalidSetting {
            name: "max_steps",
            ..
        })
    ));
    assert!(matches!(
        Dp5Settings::builder().initial_step(-1.0).build(),
        Err(SolverError::InvalidSetting {
            name: "initial_step",
            ..
        })
    ));
    assert!(matches!(
        Rk4Settings::with_step(0.0),
        Err(SolverError::InvalidSetting { name: "step", .. })
    ));
    assert!(matches!(
        ExactSettings::builder().max_step_norm(5.0).build(),
        Err(SolverError::InvalidSetting {
            name: "max_step_norm",
            ..
        })
    ));
}

#[test]
fn a_window_shorter_than_one_step() {
    let osc = Oscillator::gear_like();
    let x0 = SVector::<f64, 2>::new(0.0, 1.0);
    let s = Rk4Settings::with_step(0.01).unwrap();
    assert_eq!(
        integrate_rk4(&osc.model(), 0.0, &x0, 0.005, &s).unwrap_err(),
        SolverError::WindowTooShort {
            window: 0.005,
            step: 0.01
        }
    );
}

#[test]
fn bad_windows_and_bands_are_rejected() {
    let osc = Oscillator::gear_like();
    let good = ResponseSpec {
        x0: SVector::<f64, 2>::new(0.0, 1.0),
        output: SVector::<f64, 2>::new(1.0, 0.0),
        window: 0.5,
        band: 0.0015,
    };
    let e = ExactSettings::default();
    for window in [0.0, -1.0, f64::NAN] {
        let spec = ResponseSpec { window, ..good };
        assert!(
            evaluate_response_exact(&osc.matrix(), &spec, &e).is_err(),
            "{window}"
        );
    }
    let spec = ResponseSpec { band: -1.0, ..good };
    assert!(matches!(
        evaluate_response_exact(&osc.matrix(), &spec, &e),
        Err(SolverError::InvalidSetting { name: "band", .. })
    ));
    let spec = ResponseSpec {
        output: SVector::<f64, 2>::new(f64::NAN, 0.0),
        ..good
    };
    assert!(matches!(
        evaluate_response_exact(&osc.matrix(), &spec, &e),
        Err(SolverError::NonFiniteParameter {
            name: "output weights",
            ..
        })
    ));
    assert!(matches!(
        integrate_dp5(&osc.model(), 0.5, &good.x0, 0.5, &Dp5Settings::default()),
        Err(SolverError::InvalidRange { .. })
    ));
}

#[test]
fn the_step_budget_is_a_status_not_an_error() {
    let osc = Oscillator::gear_like();
    let x0 = SVector::<f64, 2>::new(0.0, 1.0);
    let s = Dp5Settings::builder().max_steps(10).build().unwrap();
    let traj = integrate_dp5(&osc.model(), 0.0, &x0, 0.5, &s).unwrap();
    match traj.status() {
        IntegrationStatus::MaxStepsReached { t_reached } => {
            assert!(t_reached > 0.0 && t_reached < 0.5)
        }
        other => panic!("expected MaxStepsReached, got {other:?}"),
    }
    let spec = ResponseSpec {
        x0,
        output: SVector::<f64, 2>::new(1.0, 0.0),
        window: 0.5,
        band: 0.0015,
    };
    let m = evaluate_response_ode(&osc.model(), &spec, &Method::Dp5(s)).unwrap();
    assert!(matches!(
        m.status,
        IntegrationStatus::MaxStepsReached { .. }
    ));
    assert!(m.t_end < 0.5 && m.peak.is_finite());
}

#[test]
fn an_exploding_exact_propagation_is_an_error_not_infinity() {
    // λ = +2000 1/s over 0.5 s: e^{1000} overflows f64.
    let a = SMatrix::<f64, 1, 1>::new(2000.0);
    let r = propagate_exact(&a, &x1(1.0), 0.5, &ExactSettings::default());
    match r {
        Err(SolverError::NonFiniteState { t, index: 0 }) => {
            // e^{2000 t} passes 1.8e308 at t = ln(1.8e308)/2000 ≈ 0.355 s.
            assert!((0.35..0.36).contains(&t), "t = {t}");
        }
        other => panic!("expected NonFiniteState, got {other:?}"),
    }
}
