//! Integrations that stop early say so: the trajectory and the metrics carry a status other
//! than `Completed` (step budget, step-size underflow, divergence), never a plain result.

use crate::common;

use common::Lti;
use common::gear::{ALPHA, Gear, PSI};
use nalgebra::{SMatrix, SVector};
use solver::{
    Dp5Settings, IntegrationStatus, Method, ResponseSpec, Rk4Settings, SolverError,
    evaluate_response_ode, integrate_dp5, integrate_rk4, max_real_part,
};

fn growth() -> Lti<1> {
    Lti {
        a: SMatrix::<f64, 1, 1>::new(2000.0),
    }
}

#[test]
fn exponential_growth_is_a_divergence_status_at_the_right_time() {
    // x = e^{2000 t} passes the divergence bound 1e100 at t = ln(1e100)/2000 ≈ 0.1151 s.
    let t_div = 1e100f64.ln() / 2000.0;
    let x0 = SVector::<f64, 1>::new(1.0);
    let dp5 = integrate_dp5(&growth(), 0.0, &x0, 0.5, &Dp5Settings::default()).unwrap();
    let rk4 = integrate_rk4(
        &growth(),
        0.0,
        &x0,
        0.5,
        &Rk4Settings::with_step(1e-4).unwrap(),
    )
    .unwrap();
    for (name, status) in [("dp5", dp5.status()), ("rk4", rk4.status())] {
        match status {
            IntegrationStatus::Diverged {
                t_reached, index, ..
            } => {
                assert_eq!(index, 0);
                // Detected on the first step past the bound; steps here are ≤ 1e-3 s.
                assert!(
                    t_reached >= t_div && t_reached < t_div + 1e-3,
                    "{name}: {t_reached}"
                );
            }
            other => panic!("{name}: expected Diverged, got {other:?}"),
        }
        assert!(!status.is_complete());
        assert!(status.to_string().contains("grows without bound"));
    }
}

#[test]
fn metrics_of_a_partial_run_say_so() {
    let spec = ResponseSpec {
        x0: SVector::<f64, 1>::new(1.0),
        output: SVector::<f64, 1>::new(1.0),
        window: 0.5,
        band: 0.0015,
    };
    let m = evaluate_response_ode(&growth(), &spec, &Method::Dp5(Dp5Settings::default())).unwrap();
    assert!(!m.is_complete());
    assert!(matches!(m.status, IntegrationStatus::Diverged { .. }));
    assert!(m.t_end < 0.5 && m.peak.is_finite());
}

fn gear_spec() -> ResponseSpec<8> {
    ResponseSpec::<8>::paper(PSI, ALPHA).unwrap()
}

#[test]
fn a_stiff_gear_with_tiny_damping_is_not_reported_complete() {
    // c = 1e-3 (issue 13): DP5 with the default budget used to print psi_peak 8e-6 rad and
    // t_settle 0 s as if complete. Whatever the reason it stops, it must not say Completed
    // unless it covered the whole window.
    let gear = Gear {
        c: 1e-3,
        ..Gear::default()
    };
    let lti = Lti {
        a: gear.state_matrix(),
    };
    let m = evaluate_response_ode(&lti, &gear_spec(), &Method::Dp5(Dp5Settings::default()));
    match m {
        Ok(m) => {
            eprintln!("c = 1e-3: status {}, t_end {}", m.status, m.t_end);
            // Observed: the 100 000-step budget runs out after ~0.4 ms of the 0.5 s window.
            assert!(
                matches!(m.status, IntegrationStatus::MaxStepsReached { t_reached } if t_reached < 0.5),
                "{:?}",
                m.status
            );
            assert!(!m.is_complete() && m.t_end < 0.5);
        }
        Err(e) => panic!("expected metrics with a status, got the error {e}"),
    }
}

#[test]
fn an_unstable_stiff_gear_says_it_grows_without_bound() {
    // I_psi = 1e-6 (issue 13): unstable (max Re λ > 0, checked independently by the
    // eigenvalues) and stiff. The run must end in a status, not "state component 3 is not
    // finite".
    let gear = Gear {
        i_psi: 1e-6,
        ..Gear::default()
    };
    let a = gear.state_matrix();
    assert!(max_real_part(&a).unwrap() > 0.0);
    let m = evaluate_response_ode(
        &Lti { a },
        &gear_spec(),
        &Method::Dp5(Dp5Settings::default()),
    );
    match m {
        Ok(m) => {
            eprintln!("i_psi = 1e-6: status {}", m.status);
            assert!(!m.is_complete(), "{:?}", m.status);
        }
        Err(SolverError::NonFiniteState { .. }) => panic!("overflow reported as an error"),
        Err(e) => panic!("unexpected error {e}"),
    }
}
