//! Eigenvalues, modes, critical speed and stability maps on systems with known spectra.

use crate::common;

use common::{Oscillator, companion3};
use nalgebra::{Complex, SMatrix};
use solver::{
    CriticalSpeedSettings, CriticalSpeedStatus, SolverError, critical_speed, eigenvalues,
    max_real_part, min_damping_ratio, modes, stability_map,
};

#[test]
fn eigenvalues_of_a_known_polynomial() {
    // (s + 1)(s + 2)(s² + 2s + 5) = s⁴ + 5s³ + 13s² + 19s + 10: roots −1, −2, −1 ± 2i.
    let a = SMatrix::<f64, 4, 4>::new(
        0.0, 1.0, 0.0, 0.0, //
        0.0, 0.0, 1.0, 0.0, //
        0.0, 0.0, 0.0, 1.0, //
        -10.0, -19.0, -13.0, -5.0,
    );
    let ev = eigenvalues(&a).unwrap();
    let want = [
        Complex::new(-1.0, 2.0),
        Complex::new(-1.0, 0.0),
        Complex::new(-1.0, -2.0),
        Complex::new(-2.0, 0.0),
    ];
    assert_eq!(ev.len(), 4);
    // Well-separated roots of a balanced companion matrix: backward-stable QR gives ~1e-14.
    // The three roots with Re = −1 may come in any order, so match each wanted root.
    for w in want {
        assert!(
            ev.iter().any(|z| (z - w).norm() < 1e-12),
            "{w} not in {ev:?}"
        );
    }
    assert!((ev[3] - want[3]).norm() < 1e-12);
    let m = modes(&a).unwrap();
    assert_eq!(m.len(), 3); // one per real root, one per conjugate pair
    let osc = m.iter().find(|m| m.damped_frequency > 1.0).unwrap();
    assert!((osc.natural_frequency - 5f64.sqrt()).abs() < 1e-12);
    assert!((osc.damping_ratio - 1.0 / 5f64.sqrt()).abs() < 1e-12);
    assert!((osc.frequency_hz - 2.0 / (2.0 * std::f64::consts::PI)).abs() < 1e-12);
    assert!((max_real_part(&a).unwrap() + 1.0).abs() < 1e-12);
    assert!((min_damping_ratio(&a).unwrap() - 1.0 / 5f64.sqrt()).abs() < 1e-12);
}

#[test]
fn oscillator_mode_has_its_design_frequency_and_damping() {
    let osc = Oscillator::gear_like();
    let m = modes(&osc.matrix()).unwrap();
    assert_eq!(m.len(), 1);
    // |λ| = ω and ζ exactly by construction; relative round-off of the 2×2 eigen solve.
    assert!((m[0].natural_frequency - osc.omega).abs() < 1e-12 * osc.omega);
    assert!((m[0].damping_ratio - osc.zeta).abs() < 1e-12);
    assert!((m[0].frequency_hz - osc.omega_d() / (2.0 * std::f64::consts::PI)).abs() < 1e-10);
}

/// s³ + 2s² + (10 − V)s + 8: Routh–Hurwitz says stable iff 2(10 − V) > 8 (and 10 − V > 0),
/// i.e. V < 6; at V = 6 the polynomial is (s + 2)(s² + 4), roots ±2i on the axis.
fn family(v: f64) -> SMatrix<f64, 3, 3> {
    companion3(2.0, 10.0 - v, 8.0)
}

#[test]
fn critical_speed_of_a_routh_hurwitz_boundary() {
    let r = critical_speed(family, 0.0, 9.0, &CriticalSpeedSettings::default()).unwrap();
    match r.status {
        CriticalSpeedStatus::Found {
            speed,
            becomes_unstable,
        } => {
            // Brent to a relative tolerance of 1e-10 on a function with slope ~0.1 at the
            // crossing (d Re λ/dV of the ±2i pair): 1e-8 is a safe margin.
            assert!((speed - 6.0).abs() < 1e-8, "speed {speed}");
            assert!(becomes_unstable);
        }
        other => panic!("expected a crossing, got {other:?}"),
    }
    assert_eq!(r.scan.len(), 101);
}

#[test]
fn no_crossing_in_range_is_a_status() {
    let s = CriticalSpeedSettings::default();
    let r = critical_speed(family, 0.0, 5.0, &s).unwrap();
    assert_eq!(r.status, CriticalSpeedStatus::StableThroughout);
    let r = critical_speed(family, 7.0, 9.0, &s).unwrap();
    assert_eq!(r.status, CriticalSpeedStatus::UnstableThroughout);
    assert!(matches!(
        critical_speed(family, 5.0, 5.0, &s),
        Err(SolverError::InvalidRange { .. })
    ));
    assert!(matches!(
        CriticalSpeedSettings::new(1, 1e-10, 10),
        Err(SolverError::InvalidSetting {
            name: "scan_points",
            ..
        })
    ));
}

#[test]
fn stability_map_agrees_with_routh_hurwitz() {
    // s³ + a2 s² + a1 s + 8: stable iff a2 > 0, a1 > 0 and a2 a1 > 8.
    let a2: Vec<f64> = (1..=12).map(|i| 0.5 * i as f64).collect();
    let a1: Vec<f64> = (1..=12).map(|i| 0.75 * i as f64).collect();
    let map = stability_map(|p, q| companion3(p, q, 8.0), &a2, &a1).unwrap();
    assert_eq!(map.max_real_part.len(), 144);
    let mut checked = 0;
    for (i, &p) in a2.iter().enumerate() {
        for (j, &q) in a1.iter().enumerate() {
            let margin = p * q - 8.0;
            // Points within 1 % of the boundary have max Re λ ≈ 0 up to round-off: skip them.
            if margin.abs() < 0.08 {
                continue;
            }
            let re = map.max_real_part_at(i, j).unwrap();
            assert_eq!(re < 0.0, margin > 0.0, "a2={p} a1={q} re={re}");
            let zeta = map.min_damping_ratio_at(i, j).unwrap();
            assert_eq!(zeta > 0.0, margin > 0.0);
            checked += 1;
        }
    }
    assert!(checked > 130);
    assert_eq!(map.max_real_part_at(12, 0), None);
}

#[test]
fn non_finite_matrices_and_parameters_are_named() {
    let mut a = family(1.0);
    a[(2, 1)] = f64::NAN;
    assert!(matches!(
        eigenvalues(&a),
        Err(SolverError::NonFiniteStateMatrix { row: 2, col: 1, .. })
    ));
    assert!(matches!(
        stability_map(|p, q| companion3(p, q, 8.0), &[1.0, f64::INFINITY], &[1.0]),
        Err(SolverError::NonFiniteParameter { name: "p1", .. })
    ));
}
