//! The whole chain on a private copy of the Fokker 100 gear (MODEL.md starting point): the
//! response numbers MODEL.md reports for it, and the three methods' agreement.

mod common;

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
    // MODEL.md prints ψ_peak 0.01468, t_settle 0.1106, second peak 0.00372 for this set:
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
