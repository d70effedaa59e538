//! Response metrics against analytic oscillator and lag responses, for all three methods.

use crate::common;

use common::{Oscillator, bisect, lag};
use nalgebra::SVector;
use solver::{
    DenseOutput, Dp5Settings, ExactSettings, ExtremumKind, IntegrationStatus, Method, ResponseSpec,
    Rk4Settings, Settling, SolverError, analyse, evaluate_response, evaluate_response_exact,
    evaluate_response_ode, integrate_dp5, integrate_rk4, propagate_exact,
};

const BAND: f64 = 0.0015;

fn spec_x_from_velocity(v0: f64) -> ResponseSpec<2> {
    ResponseSpec {
        x0: SVector::<f64, 2>::new(0.0, v0),
        output: SVector::<f64, 2>::new(1.0, 0.0),
        window: 0.5,
        band: BAND,
    }
}

/// The analytic settling time of x(t) for x(0) = 0, x′(0) = v0: the crossing |x| = b after the
/// last extremum outside the band (found by bisection on the closed form).
fn analytic_settling(osc: &Oscillator, v0: f64, band: f64) -> f64 {
    let x = |t: f64| osc.exact(0.0, v0, t)[0];
    let mut k = 0;
    while x(osc.extremum_time(k + 1)).abs() > band {
        k += 1;
    }
    let (a, b) = (osc.extremum_time(k), osc.extremum_time(k + 1));
    let level = band.copysign(x(a));
    bisect(|t| x(t) - level, a, b)
}

fn methods() -> Vec<(&'static str, Method, f64, f64)> {
    // (name, method, time tolerance s, value tolerance relative to the 0.016 amplitude)
    vec![
        // Exact: round-off. Peak times are roots of x′ with |x″| ≈ ω ≈ 63 at the peak, so
        // ~1e-16 errors in x′ move them by ~1e-17 s; 1e-10 s is the brief's requirement.
        (
            "exact",
            Method::Exact(ExactSettings::default()),
            1e-10,
            1e-12,
        ),
        // DP5 at rtol 1e-10: the dense x′ error is ~2e-9 (measured in the integrator tests'
        // bound of 100 × tol), giving δt ≈ δx′/|x″| ≈ 3e-11 s; allow 1e-9 s and 1e-8 in value.
        (
            "dp5",
            Method::Dp5(Dp5Settings::with_tolerances(1e-10, 1e-12).unwrap()),
            1e-9,
            1e-8,
        ),
        // RK4 at h = 1e-4: x′ error ~2e-9 as well (cubic Hermite derivative), same bands.
        (
            "rk4",
            Method::Rk4(Rk4Settings::with_step(1e-4).unwrap()),
            1e-9,
            1e-8,
        ),
    ]
}

#[test]
fn oscillator_peak_second_peak_and_settling_match_analytic() {
    let osc = Oscillator::gear_like();
    let model = osc.model();
    let v0 = 1.0;
    let spec = spec_x_from_velocity(v0);
    let (t1, t2) = (osc.extremum_time(0), osc.extremum_time(1));
    let x = |t: f64| osc.exact(0.0, v0, t)[0];
    let t_settle = analytic_settling(&osc, v0, BAND);
    for (name, method, dt, dv) in methods() {
        let m = evaluate_response(&model, &spec, &method).unwrap();
        assert_eq!(m.status, IntegrationStatus::Completed);
        eprintln!(
            "{name}: peak time err {:e}, 2nd peak time err {:e}, settle err {:e}",
            m.peak_time - t1,
            m.second_peak_time.unwrap_or(f64::NAN) - t2,
            m.settling_time().unwrap_or(f64::NAN) - t_settle
        );
        assert!(
            (m.peak_time - t1).abs() < dt,
            "{name}: peak time {} vs {t1}",
            m.peak_time
        );
        assert!(
            (m.peak - x(t1)).abs() < dv * 0.016,
            "{name}: peak {} vs {}",
            m.peak,
            x(t1)
        );
        assert!(m.peak_value > 0.0);
        let t2_got = m.second_peak_time.expect("a second peak");
        assert!(
            (t2_got - t2).abs() < dt,
            "{name}: 2nd peak time {t2_got} vs {t2}"
        );
        assert!(
            (m.second_peak - x(t2).abs()).abs() < dv * 0.016,
            "{name}: 2nd peak"
        );
        let ts = m.settling_time().expect("settles");
        assert!(
            (ts - t_settle).abs() < dt,
            "{name}: settling {ts} vs {t_settle}"
        );
        assert!(matches!(m.settling, Settling::Settled { .. }));
        assert!((m.final_value - x(0.5)).abs() < dv * 0.016);
        assert_eq!(m.t_end, 0.5);
    }
}

#[test]
fn negative_main_peak_makes_the_overshoot_positive() {
    let osc = Oscillator::gear_like();
    let spec = spec_x_from_velocity(-1.0);
    let m = evaluate_response_exact(&osc.matrix(), &spec, &ExactSettings::default()).unwrap();
    let x = |t: f64| osc.exact(0.0, -1.0, t)[0];
    assert!(m.peak_value < 0.0);
    // The overshoot is the first positive extremum: |x(t₂)| = e^{-ζω π/ω_d} |x(t₁)|.
    let t2 = osc.extremum_time(1);
    assert!((m.second_peak - x(t2)).abs() < 1e-15);
    assert!((m.second_peak_time.unwrap() - t2).abs() < 1e-10);
}

#[test]
fn extrema_sequence_matches_analytic_for_every_method() {
    let osc = Oscillator::gear_like();
    let model = osc.model();
    let x0 = SVector::<f64, 2>::new(0.0, 1.0);
    let c = SVector::<f64, 2>::new(1.0, 0.0);
    let mut expected = Vec::new();
    let mut k = 0;
    while osc.extremum_time(k) < 0.5 {
        expected.push(osc.extremum_time(k));
        k += 1;
    }
    let exact = propagate_exact(&osc.matrix(), &x0, 0.5, &ExactSettings::default()).unwrap();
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
    let analyses = [
        (
            "exact",
            analyse(&exact, &c, BAND, IntegrationStatus::Completed).unwrap(),
            1e-10,
        ),
        ("dp5", analyse(&dp5, &c, BAND, dp5.status()).unwrap(), 1e-9),
        ("rk4", analyse(&rk4, &c, BAND, rk4.status()).unwrap(), 1e-9),
    ];
    for (name, a, dt) in analyses {
        assert_eq!(a.extrema.len(), expected.len(), "{name}: {:?}", a.extrema);
        assert_eq!(a.metrics.extremum_count, expected.len());
        for (i, (e, &t)) in a.extrema.iter().zip(&expected).enumerate() {
            assert!(
                (e.t - t).abs() < dt,
                "{name}: extremum {i} at {} vs {t}",
                e.t
            );
            let kind = if i % 2 == 0 {
                ExtremumKind::Maximum
            } else {
                ExtremumKind::Minimum
            };
            assert_eq!(e.kind, kind);
            assert!((e.value - osc.exact(0.0, 1.0, t)[0]).abs() < 1e-10);
        }
    }
}

#[test]
fn an_extremum_on_a_step_boundary_is_counted_once() {
    let osc = Oscillator::gear_like();
    let t1 = osc.extremum_time(0);
    // Window 20 t₁ and steps of t₁/5: the first extremum falls on grid point 5 (up to
    // round-off), the one place where the two steps either side could both claim it.
    let settings = ExactSettings::builder().max_step(t1 / 5.0).build().unwrap();
    let spec = ResponseSpec {
        window: 20.0 * t1,
        ..spec_x_from_velocity(1.0)
    };
    let prop = solver::ExactPropagator::new(&osc.matrix(), spec.window, &settings).unwrap();
    assert_eq!(
        prop.steps() % 20,
        0,
        "grid must contain t1; {} steps",
        prop.steps()
    );
    let traj = prop.propagate(&spec.x0).unwrap();
    let a = analyse(&traj, &spec.output, BAND, IntegrationStatus::Completed).unwrap();
    let expected = (0..)
        .take_while(|&k| osc.extremum_time(k) < spec.window)
        .count();
    assert_eq!(a.extrema.len(), expected, "{:?}", a.extrema);
    assert!((a.extrema[0].t - t1).abs() < 1e-10);
}

#[test]
fn lag_has_its_peak_at_zero_no_overshoot_and_analytic_settling() {
    let tau = 0.03;
    let model = lag(tau);
    let spec = ResponseSpec {
        x0: SVector::<f64, 1>::new(1.0),
        output: SVector::<f64, 1>::new(1.0),
        window: 0.5,
        band: BAND,
    };
    let t_settle = tau * (1.0 / BAND).ln();
    for (name, method, dt) in [
        ("exact", Method::Exact(ExactSettings::default()), 1e-12),
        // δt = δx/|x′| = δx τ/b: DP5 δx ≤ 100 (rtol b + atol) ≈ 1e-11 gives ≈ 2e-10 s.
        (
            "dp5",
            Method::Dp5(Dp5Settings::with_tolerances(1e-10, 1e-13).unwrap()),
            1e-9,
        ),
        // RK4 relative error ~(h/τ)⁴/120 per τ ≈ 1e-13 → δt ≈ 1e-13 τ ≪ 1e-9.
        (
            "rk4",
            Method::Rk4(Rk4Settings::with_step(1e-4).unwrap()),
            1e-9,
        ),
    ] {
        let m = evaluate_response(&model, &spec, &method).unwrap();
        assert_eq!(m.peak, 1.0, "{name}");
        assert_eq!(m.peak_time, 0.0);
        assert_eq!(m.extremum_count, 0);
        assert_eq!(m.second_peak, 0.0);
        assert_eq!(m.second_peak_time, None);
        let ts = m.settling_time().unwrap();
        assert!((ts - t_settle).abs() < dt, "{name}: {ts} vs {t_settle}");
    }
}

#[test]
fn settling_statuses_are_explicit() {
    let osc = Oscillator::gear_like();
    // Amplitude 1e-3/ω ≈ 1.6e-5 ≪ b: never leaves the band.
    let small = spec_x_from_velocity(1e-3);
    let m = evaluate_response_exact(&osc.matrix(), &small, &ExactSettings::default()).unwrap();
    assert_eq!(m.settling, Settling::AlwaysWithinBand);
    assert_eq!(m.settling_time(), Some(0.0));

    // A negatively damped oscillator ending on an extremum far outside the band.
    let unstable = Oscillator { zeta: -0.05, ..osc };
    let t_end = unstable.extremum_time(10);
    let spec = ResponseSpec {
        window: t_end,
        ..spec_x_from_velocity(1.0)
    };
    assert!(unstable.exact(0.0, 1.0, t_end)[0].abs() > 10.0 * BAND);
    let m = evaluate_response_exact(&unstable.matrix(), &spec, &ExactSettings::default()).unwrap();
    assert_eq!(m.settling, Settling::NotSettled);
    assert_eq!(m.settling_time(), None);
    // Growing: the main peak is the window end itself, so there is no overshoot after it.
    assert!((m.peak_time - t_end).abs() < 1e-10);
    assert_eq!(m.second_peak, 0.0);
}

#[test]
fn paper_spec_and_exact_method_needs_a_linear_model() {
    let spec = ResponseSpec::<8>::paper(0, 6).unwrap();
    assert_eq!(spec.window, 0.5);
    assert_eq!(spec.band, 0.0015);
    assert_eq!(spec.x0[6], 0.1);
    assert_eq!(spec.x0.iter().filter(|v| **v != 0.0).count(), 1);
    assert_eq!(spec.output[0], 1.0);
    assert!(matches!(
        ResponseSpec::<8>::paper(8, 0),
        Err(SolverError::InvalidSetting {
            name: "psi index",
            ..
        })
    ));

    let osc = Oscillator::gear_like();
    let r = evaluate_response_ode(
        &osc.model(),
        &spec_x_from_velocity(1.0),
        &Method::Exact(ExactSettings::default()),
    );
    assert_eq!(r, Err(SolverError::ExactNeedsLinearModel));
}

#[test]
fn dense_samples_of_the_output_and_its_derivative() {
    let osc = Oscillator::gear_like();
    let x0 = SVector::<f64, 2>::new(0.0, 1.0);
    let traj = propagate_exact(&osc.matrix(), &x0, 0.5, &ExactSettings::default()).unwrap();
    let c = SVector::<f64, 2>::new(1.0, 0.0);
    let out = solver::sample_output(&traj, &c, &[0.0, 0.1, 0.37]).unwrap();
    for (t, y, dy) in out {
        let want = osc.exact(0.0, 1.0, t);
        assert!((y - want[0]).abs() < 1e-15 && (dy - want[1]).abs() < 1e-13);
    }
    assert!(matches!(
        traj.state(0.6),
        Err(SolverError::TimeOutOfRange { t, .. }) if t == 0.6
    ));
}

#[test]
fn defective_matrix_on_the_exact_path_matches_the_closed_form() {
    // A = [[−a, 1], [0, −a]] is a Jordan block: no eigenvector basis at all, the case where a
    // modal sum breaks down. The exact path never decomposes A, so nothing changes for it:
    // from x₀ = (0, 1), y = x₁ = t e^{−at}, with its one maximum 1/(a e) at t = 1/a and the
    // band exit the root of t e^{−at} = b after it (bisected here on the closed form).
    let a = 20.0;
    let m = nalgebra::Matrix2::new(-a, 1.0, 0.0, -a);
    let spec = ResponseSpec {
        x0: SVector::<f64, 2>::new(0.0, 1.0),
        output: SVector::<f64, 2>::new(1.0, 0.0),
        window: 0.5,
        band: 0.002,
    };
    let r = evaluate_response_exact(&m, &spec, &ExactSettings::default()).unwrap();
    // Round-off of the exact path: ~1e-16 relative in y and y′; both roots (y′ = 0 at the
    // maximum, y = b at the exit) are simple, so their times are good to ~1e-15 s; 1e-12 s
    // is the metrics' promise.
    assert!((r.peak - 1.0 / (a * std::f64::consts::E)).abs() < 1e-15);
    assert!((r.peak_time - 1.0 / a).abs() < 1e-12, "{}", r.peak_time);
    assert_eq!(r.extremum_count, 1);
    assert_eq!(r.second_peak, 0.0);
    let f = |t: f64| t * (-a * t).exp() - spec.band;
    let exit = bisect(f, 1.0 / a, 0.5);
    let ts = r.settling_time().unwrap();
    assert!((ts - exit).abs() < 1e-12, "{ts} vs {exit}");
}
