//! The modal evaluator against the exact propagator: same metrics to 1e-10 on 1 000 seeded
//! random devices of the hand-written Fokker gear (8-state S1, 9-state S2), the fallback on
//! defective matrices, and bad input (non-finite, 1e±300 entries).

use crate::common::gear;

use gear::{ALPHA, Gear, PSI};
use nalgebra::{SMatrix, SVector};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use solver::{
    ExactSettings, FallbackReason, ModalDecomposition, ModalPath, ModalSettings, ResponseMetrics,
    ResponseSpec, SolverError, evaluate_response_exact, evaluate_response_modal,
};

/// Both paths locate the same events by Newton to 1e-13 s on polynomials exact to round-off,
/// so they agree far below 1e-10 (rad and s); 1e-10 is the bar.
const TOL: f64 = 1e-10;

fn assert_same(m: &ResponseMetrics, e: &ResponseMetrics, what: &str) {
    let close = |a: f64, b: f64| (a - b).abs() <= TOL;
    assert!(
        close(m.peak, e.peak),
        "{what}: peak {} vs {}",
        m.peak,
        e.peak
    );
    assert!(close(m.peak_time, e.peak_time), "{what}: peak time");
    assert!(close(m.second_peak, e.second_peak), "{what}: second peak");
    match (m.second_peak_time, e.second_peak_time) {
        (Some(a), Some(b)) => assert!(close(a, b), "{what}: second-peak time"),
        (a, b) => assert_eq!(a, b, "{what}: second-peak time"),
    }
    match (m.settling_time(), e.settling_time()) {
        (Some(a), Some(b)) => assert!(close(a, b), "{what}: settling {a} vs {b}"),
        (a, b) => assert_eq!(a, b, "{what}: settling"),
    }
    assert!(close(m.final_value, e.final_value), "{what}: final value");
    assert_eq!(m.extremum_count, e.extremum_count, "{what}: extremum count");
}

fn log_uniform(rng: &mut ChaCha8Rng, lo: f64, hi: f64) -> f64 {
    (rng.random_range(lo.ln()..hi.ln())).exp()
}

#[test]
fn modal_metrics_equal_the_propagator_on_1000_random_devices() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let (mut modal, mut fallback) = (0, 0);
    for i in 0..1000 {
        let g = Gear {
            k: log_uniform(&mut rng, 1e4, 1e7),
            c: log_uniform(&mut rng, 1e3, 1e5),
            ..Gear::default()
        };
        let path = if i % 2 == 0 {
            let a = g.state_matrix();
            let spec = ResponseSpec::<8>::paper(PSI, ALPHA).unwrap();
            let e = evaluate_response_exact(&a, &spec, &ExactSettings::default()).unwrap();
            let (m, path) = evaluate_response_modal(&a, &spec, &ModalSettings::default()).unwrap();
            assert_same(&m, &e, &format!("S1 k = {}, c = {}", g.k, g.c));
            path
        } else {
            let b = log_uniform(&mut rng, 10.0, 1e3);
            let a = g.state_matrix_s2(b);
            let spec = ResponseSpec::<9>::paper(PSI, ALPHA).unwrap();
            let e = evaluate_response_exact(&a, &spec, &ExactSettings::default()).unwrap();
            let (m, path) = evaluate_response_modal(&a, &spec, &ModalSettings::default()).unwrap();
            assert_same(&m, &e, &format!("S2 k = {}, c = {}, b = {b}", g.k, g.c));
            path
        };
        match path {
            ModalPath::Modal { .. } => modal += 1,
            ModalPath::Fallback(_) => fallback += 1,
        }
    }
    // The comparison is only meaningful if the modal path was actually taken.
    println!("modal path {modal}, fallback {fallback}");
    assert!(modal >= 990, "modal {modal}, fallback {fallback}");
}

fn oscillator_spec() -> ResponseSpec<2> {
    ResponseSpec {
        x0: SVector::<f64, 2>::new(0.0, 1.0),
        output: SVector::<f64, 2>::new(1.0, 0.0),
        window: 0.5,
        band: 0.0015,
    }
}

#[test]
fn a_defective_matrix_falls_back_to_the_propagator_with_equal_metrics() {
    // Critically damped x″ + 2ω x′ + ω² x = 0: a double eigenvalue −ω with one eigenvector.
    let w = 40.0;
    let a = SMatrix::<f64, 2, 2>::new(0.0, 1.0, -w * w, -2.0 * w);
    let spec = oscillator_spec();
    let (m, path) = evaluate_response_modal(&a, &spec, &ModalSettings::default()).unwrap();
    assert!(
        matches!(
            path,
            ModalPath::Fallback(
                FallbackReason::IllConditioned { .. }
                    | FallbackReason::InaccurateEigenvectors { .. }
            )
        ),
        "{path:?}"
    );
    let e = evaluate_response_exact(&a, &spec, &ExactSettings::default()).unwrap();
    assert_eq!(m, e);
    // Independent check: x(t) = t e^{−ωt} peaks at t = 1/ω with value 1/(ωe).
    assert!((m.peak_time - 1.0 / w).abs() < 1e-10);
    assert!((m.peak - 1.0 / (w * std::f64::consts::E)).abs() < 1e-12);

    // Nearly defective: split the double root by 1e-9 relative; κ(V) ~ 1e9 > 1e5.
    let a = SMatrix::<f64, 2, 2>::new(0.0, 1.0, -w * w * (1.0 - 1e-18), -2.0 * w);
    let (_, path) = evaluate_response_modal(&a, &spec, &ModalSettings::default()).unwrap();
    assert!(matches!(path, ModalPath::Fallback(_)), "{path:?}");
}

#[test]
fn an_underdamped_oscillator_matches_its_closed_form() {
    // x = e^{−ζωt} sin(ω_d t)/ω_d: first extremum at ω_d t = arccos ζ (independent of both paths).
    let (w, z) = (2.0 * std::f64::consts::PI * 10.0, 0.1);
    let a = SMatrix::<f64, 2, 2>::new(0.0, 1.0, -w * w, -2.0 * z * w);
    let (m, path) =
        evaluate_response_modal(&a, &oscillator_spec(), &ModalSettings::default()).unwrap();
    assert!(matches!(path, ModalPath::Modal { .. }));
    let wd = w * (1.0 - z * z).sqrt();
    let t1 = z.acos() / wd;
    assert!((m.peak_time - t1).abs() < 1e-12);
    assert!((m.peak - (-z * w * t1).exp() * (wd * t1).sin() / wd).abs() < 1e-15);
}

#[test]
fn bad_input_is_an_error_never_a_hang() {
    let spec = oscillator_spec();
    let s = ModalSettings::default();
    let nan = SMatrix::<f64, 2, 2>::new(0.0, f64::NAN, -1.0, 0.0);
    assert!(matches!(
        evaluate_response_modal(&nan, &spec, &s),
        Err(SolverError::NonFiniteStateMatrix { .. })
    ));
    let huge = SMatrix::<f64, 2, 2>::new(0.0, 1e300, -1e300, 0.0);
    match evaluate_response_modal(&huge, &spec, &s) {
        Err(SolverError::InvalidSetting { name, value, .. }) => {
            assert_eq!(name, "state matrix entry");
            assert_eq!(value.abs(), 1e300);
        }
        other => panic!("{other:?}"),
    }
    // A badly scaled but legal matrix (1e-300 against 1e-2): balancing is bounded, the
    // response is a slow drift, and everything stays finite.
    let tiny = SMatrix::<f64, 2, 2>::new(-1e-2, 1e-300, 0.0, -1e-300);
    let (m, _) = evaluate_response_modal(&tiny, &spec, &s).unwrap();
    assert!(m.peak.is_finite() && m.final_value.is_finite());
    // The exact propagator's matrix-scale guard (branch `scan`) rejects 1e-300 entries by name;
    // where it accepts them, both paths must agree.
    match evaluate_response_exact(&tiny, &spec, &ExactSettings::default()) {
        Ok(e) => assert!((m.peak - e.peak).abs() <= 1e-15, "{} vs {}", m.peak, e.peak),
        Err(SolverError::StateMatrixEntryTooSmall { row: 0, col: 1, .. }) => {}
        Err(other) => panic!("{other:?}"),
    }
    let bad = ModalSettings {
        max_condition: f64::NAN,
        ..ModalSettings::default()
    };
    assert!(matches!(
        evaluate_response_modal(&huge, &spec, &bad),
        Err(SolverError::InvalidSetting {
            name: "max_condition",
            ..
        })
    ));
}

#[test]
fn every_extremum_matches_the_propagator() {
    // The device that once showed a spurious extremum at t = 0 from round-off in ψ′(0).
    let g = Gear {
        k: 19651.81406847101,
        c: 5377.838748219198,
        ..Gear::default()
    };
    let a = g.state_matrix_s2(22.178410206258924);
    let spec = ResponseSpec::<9>::paper(PSI, ALPHA).unwrap();
    let (m, path) = solver::analyse_response_modal(&a, &spec, &ModalSettings::default()).unwrap();
    assert!(matches!(path, ModalPath::Modal { .. }));
    let t = solver::propagate_exact(&a, &spec.x0, 0.5, &ExactSettings::default()).unwrap();
    let e = solver::analyse(
        &t,
        &spec.output,
        spec.band,
        solver::IntegrationStatus::Completed,
    )
    .unwrap();
    assert_eq!(m.extrema.len(), e.extrema.len());
    for (x, y) in m.extrema.iter().zip(&e.extrema) {
        assert_eq!(x.kind, y.kind);
        assert!(
            (x.t - y.t).abs() <= TOL && (x.value - y.value).abs() <= TOL,
            "{x:?} {y:?}"
        );
    }
}

/// ∂A/∂k and ∂A/∂c of the 8-state gear: only row 7, c ε′ = k_ψ (ψ − ε) − k ε, depends on the
/// device: A₇₀ = k_ψ/c, A₇₇ = −(k_ψ + k)/c (differentiated by hand).
fn device_derivatives(g: &Gear) -> (SMatrix<f64, 8, 8>, SMatrix<f64, 8, 8>) {
    let mut dk = SMatrix::<f64, 8, 8>::zeros();
    dk[(7, 7)] = -1.0 / g.c;
    let mut dc = SMatrix::<f64, 8, 8>::zeros();
    dc[(7, PSI)] = -g.k_psi / (g.c * g.c);
    dc[(7, 7)] = (g.k_psi + g.k) / (g.c * g.c);
    (dk, dc)
}

fn bump_k(g: &Gear, h: f64) -> Gear {
    Gear { k: g.k + h, ..*g }
}

fn bump_c(g: &Gear, h: f64) -> Gear {
    Gear { c: g.c + h, ..*g }
}

#[test]
fn output_sensitivity_matches_central_differences() {
    let spec = ResponseSpec::<8>::paper(PSI, ALPHA).unwrap();
    let g = Gear::default();
    let (dk, dc) = device_derivatives(&g);
    let dec = |g: &Gear| {
        ModalDecomposition::new(&g.state_matrix(), 1e5)
            .unwrap()
            .unwrap()
    };
    let d0 = dec(&g);
    for t in [0.0, 0.013, 0.05, 0.2, 0.5] {
        for (name, da, bump) in [
            ("k", dk, bump_k as fn(&Gear, f64) -> Gear),
            ("c", dc, bump_c),
        ] {
            let p = if name == "k" { g.k } else { g.c };
            // Central differences with h = 1e-4 p: truncation O(h²) ~ 1e-8 relative, round-off
            // ε|y|/h ~ 1e-11 absolute; 1e-6 of the largest sensitivity covers both.
            let h = 1e-4 * p;
            let yp = dec(&bump(&g, h)).output_at(&spec.x0, &spec.output, t);
            let ym = dec(&bump(&g, -h)).output_at(&spec.x0, &spec.output, t);
            let fd = (yp - ym) / (2.0 * h);
            let exact = d0.output_sensitivity(&spec.x0, &spec.output, &da, t);
            let scale = 0.01 / p; // |∂y/∂p| is at most ~ ψ_peak / p here
            assert!(
                (exact - fd).abs() <= 1e-6 * scale,
                "∂y({t})/∂{name}: exact {exact}, fd {fd}"
            );
        }
    }
}

#[test]
fn peak_gradient_by_the_envelope_theorem_matches_differences_of_the_propagator() {
    // d ψ_peak/dp = sign(y_peak) ∂y/∂p at the peak time; checked against central differences
    // of the *propagator's* peak (independent of the modal code). The peak is a unique interior
    // extremum at the default device, so ψ_peak is smooth there.
    let spec = ResponseSpec::<8>::paper(PSI, ALPHA).unwrap();
    let g = Gear::default();
    let (dk, dc) = device_derivatives(&g);
    let peak = |g: &Gear| {
        evaluate_response_exact(&g.state_matrix(), &spec, &ExactSettings::default()).unwrap()
    };
    let m0 = peak(&g);
    assert!(m0.peak_time > 0.0 && m0.peak_time < spec.window);
    let d0 = ModalDecomposition::new(&g.state_matrix(), 1e5)
        .unwrap()
        .unwrap();
    for (p, da, up, down) in [
        (
            g.k,
            dk,
            Gear {
                k: g.k * (1.0 + 1e-4),
                ..g
            },
            Gear {
                k: g.k * (1.0 - 1e-4),
                ..g
            },
        ),
        (
            g.c,
            dc,
            Gear {
                c: g.c * (1.0 + 1e-4),
                ..g
            },
            Gear {
                c: g.c * (1.0 - 1e-4),
                ..g
            },
        ),
    ] {
        let fd = (peak(&up).peak - peak(&down).peak) / (2e-4 * p);
        let exact = m0.peak_value.signum()
            * d0.output_sensitivity(&spec.x0, &spec.output, &da, m0.peak_time);
        // Same budget as above: O(h²) truncation ~1e-8 relative plus the peak's 1e-13 s
        // location error, which enters only at second order (y′ = 0 there).
        assert!(
            (exact - fd).abs() <= 1e-6 * fd.abs().max(1e-3 * 0.01 / p),
            "exact {exact}, fd {fd}"
        );
    }
}
