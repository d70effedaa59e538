//! The whole chain on a private copy of the Fokker 100 gear (docs/model.md starting point): the
//! response numbers docs/model.md reports for it, and the three methods' agreement.

use crate::common;

use common::Lti;
use common::gear::{ALPHA, Gear, PSI};
use solver::{
    Dp5Settings, ExactSettings, Method, ResponseSpec, Rk4Settings, evaluate_response,
    evaluate_response_exact, max_real_part,
};

#[test]
fn default_device_reproduces_model_md_numbers() {
    let a = Gear::default().state_matrix();
    let spec = ResponseSpec::<8>::paper(PSI, ALPHA).unwrap();
    let m = evaluate_response_exact(&a, &spec, &ExactSettings::default()).unwrap();
    eprintln!("default device: {m:?}");
    // docs/model.md prints ψ_peak 0.01468, t_settle 0.1106, second peak 0.00372 for this set:
    // half a unit of the last printed digit each.
    assert!((m.peak - 0.01468).abs() <= 0.5e-5, "peak {}", m.peak);
    assert!((m.settling_time().unwrap() - 0.1106).abs() <= 0.5e-4);
    assert!(
        (m.second_peak - 0.00372).abs() <= 0.5e-5,
        "2nd {}",
        m.second_peak
    );
    // "all eigenvalues in the left half-plane (largest real part −9.0 s⁻¹)".
    let re = max_real_part(&a).unwrap();
    assert!((re + 9.0).abs() <= 0.05, "max Re {re}");
}

#[test]
fn three_methods_agree_on_the_gear() {
    let a = Gear::default().state_matrix();
    let model = Lti { a };
    let spec = ResponseSpec::<8>::paper(PSI, ALPHA).unwrap();
    let exact = evaluate_response(&model, &spec, &Method::Exact(ExactSettings::default())).unwrap();
    let dp5 = evaluate_response(
        &model,
        &spec,
        &Method::Dp5(Dp5Settings::with_tolerances(1e-12, 1e-15).unwrap()),
    )
    .unwrap();
    let rk4 = evaluate_response(
        &model,
        &spec,
        &Method::Rk4(Rk4Settings::with_step(2e-6).unwrap()),
    )
    .unwrap();
    eprintln!("exact {exact:?}\ndp5 {dp5:?}\nrk4 {rk4:?}");
    // The brief's cross-method bound is 1e-9 rad on the peaks. Expected errors are far smaller:
    // DP5 at rtol 1e-12 (global error ~100 tol relative), RK4 at h = 2 µs with
    // (ρh)⁴/120 ≈ (300 · 2e-6)⁴/120 ≈ 1e-15 relative. Event times: δt ≈ δy′/|y″| with
    // |y″| ≈ ω² · 0.015 ≈ 150 rad/s², so 1e-7 s is a loose bound for them.
    for (name, m) in [("dp5", dp5), ("rk4", rk4)] {
        assert!((m.peak - exact.peak).abs() < 1e-9, "{name} peak");
        assert!(
            (m.second_peak - exact.second_peak).abs() < 1e-9,
            "{name} 2nd"
        );
        assert!(
            (m.peak_time - exact.peak_time).abs() < 1e-7,
            "{name} peak time"
        );
        assert!(
            (m.settling_time().unwrap() - exact.settling_time().unwrap()).abs() < 1e-7,
            "{name} settling"
        );
    }
}

#[test]
fn exact_grid_misses_no_extremum_of_the_gear_response() {
    // The exact path brackets events on its coarse grid (θ_max = 1); RK4 at h = 2 µs steps
    // ~700× finer. The same extrema (count, times, values) on both shows that the grid rule
    // resolves every extremum of ψ, v₁ and Λ-like outputs of this gear.
    let a = Gear::default().state_matrix();
    let spec = ResponseSpec::<8>::paper(PSI, ALPHA).unwrap();
    let exact = solver::propagate_exact(&a, &spec.x0, 0.5, &ExactSettings::default()).unwrap();
    let fine = solver::integrate_rk4(
        &Lti { a },
        0.0,
        &spec.x0,
        0.5,
        &Rk4Settings::with_step(2e-6).unwrap(),
    )
    .unwrap();
    // ψ, α and a mix of η and φ (the shape of Λ) as outputs.
    let mut lambda_like = nalgebra::SVector::<f64, 8>::zeros();
    lambda_like[1] = 1.459;
    lambda_like[2] = 1.0;
    for (k, w) in [
        nalgebra::SVector::<f64, 8>::from_fn(|i, _| if i == PSI { 1.0 } else { 0.0 }),
        nalgebra::SVector::<f64, 8>::from_fn(|i, _| if i == ALPHA { 1.0 } else { 0.0 }),
        lambda_like,
    ]
    .iter()
    .enumerate()
    {
        let e = solver::analyse(&exact, w, 0.0015, solver::IntegrationStatus::Completed).unwrap();
        let f = solver::analyse(&fine, w, 0.0015, fine.status()).unwrap();
        assert_eq!(e.extrema.len(), f.extrema.len(), "output {k}");
        for (x, y) in e.extrema.iter().zip(&f.extrema) {
            // RK4 at 2 µs: value errors ~1e-15 relative, time errors ~1e-12 s.
            assert!((x.t - y.t).abs() < 1e-9, "output {k}: {} vs {}", x.t, y.t);
            assert!((x.value - y.value).abs() < 1e-12, "output {k}");
        }
    }
}

#[test]
fn lazy_exact_metrics_equal_the_full_polynomial_analysis() {
    // evaluate_response_exact screens steps by their end values and builds the polynomial
    // lazily; analyse() processes every step's full polynomial. Same grid, same arithmetic for
    // the located events: results must agree to round-off.
    for k in [5e4, 1.85e5, 1e6] {
        for c in [3e3, 7.4e3, 2e4] {
            let a = Gear {
                k,
                c,
                ..Gear::default()
            }
            .state_matrix();
            let spec = ResponseSpec::<8>::paper(PSI, ALPHA).unwrap();
            let lazy = evaluate_response_exact(&a, &spec, &ExactSettings::default()).unwrap();
            let traj =
                solver::propagate_exact(&a, &spec.x0, 0.5, &ExactSettings::default()).unwrap();
            let full = solver::analyse(
                &traj,
                &spec.output,
                spec.band,
                solver::IntegrationStatus::Completed,
            )
            .unwrap()
            .metrics;
            assert_eq!(lazy.extremum_count, full.extremum_count, "k={k} c={c}");
            assert!((lazy.peak - full.peak).abs() < 1e-16);
            assert!((lazy.peak_time - full.peak_time).abs() < 1e-12);
            assert!((lazy.second_peak - full.second_peak).abs() < 1e-16);
            let (ts_l, ts_f) = (lazy.settling_time(), full.settling_time());
            assert_eq!(ts_l.is_some(), ts_f.is_some());
            if let (Some(a), Some(b)) = (ts_l, ts_f) {
                assert!((a - b).abs() < 1e-12, "k={k} c={c}: {a} vs {b}");
            }
        }
    }
}

#[test]
fn metrics_do_not_depend_on_the_exact_grid() {
    // θ_max from 0.25 to 4 changes the grid 16-fold and the Taylor degree from ~11 to ~34; the
    // response is the same function, so the metrics must agree to round-off (1e-15 rad on
    // values; times are simple roots, 1e-12 s).
    let a = Gear::default().state_matrix();
    let spec = ResponseSpec::<8>::paper(PSI, ALPHA).unwrap();
    let reference = evaluate_response_exact(&a, &spec, &ExactSettings::default()).unwrap();
    for theta in [0.25, 0.5, 2.0, 4.0] {
        let s = ExactSettings::builder()
            .max_step_norm(theta)
            .build()
            .unwrap();
        let m = evaluate_response_exact(&a, &spec, &s).unwrap();
        assert_eq!(m.extremum_count, reference.extremum_count, "θ = {theta}");
        assert!((m.peak - reference.peak).abs() < 1e-15, "θ = {theta}");
        assert!((m.second_peak - reference.second_peak).abs() < 1e-15);
        assert!((m.peak_time - reference.peak_time).abs() < 1e-12);
        let dt = m.settling_time().unwrap() - reference.settling_time().unwrap();
        assert!(dt.abs() < 1e-12, "θ = {theta}: {dt}");
    }
}
