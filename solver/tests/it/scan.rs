//! The adaptive stability scan on synthetic matrices with known crossings, and on the hand
//! Fokker copy against brute-force dense sampling.

use crate::common;

use common::gear::Gear;
use nalgebra::SMatrix;
use solver::{
    CriticalSpeedSettings, CriticalSpeedStatus, ScanSettings, ScanStatus, SolverError,
    StabilityScan, critical_speed, max_real_part, scan_stability,
};

/// Block-diagonal 4×4 with modes σ₁ ± iω₁ and σ₂ ± iω₂.
fn two_modes(s1: f64, w1: f64, s2: f64, w2: f64) -> SMatrix<f64, 4, 4> {
    let mut a = SMatrix::<f64, 4, 4>::zeros();
    a[(0, 0)] = s1;
    a[(0, 1)] = w1;
    a[(1, 0)] = -w1;
    a[(1, 1)] = s1;
    a[(2, 2)] = s2;
    a[(2, 3)] = w2;
    a[(3, 2)] = -w2;
    a[(3, 3)] = s2;
    a
}

/// Unstable exactly on (140, 160): σ = 0.5 − ((p − 150)/√200)², narrower than the old grid
/// spacing (1e4 − 1)/100 ≈ 100; a second, well-damped mode whose frequency grows with p.
fn narrow_band(p: f64) -> SMatrix<f64, 4, 4> {
    let s = 0.5 - (p - 150.0).powi(2) / 200.0;
    two_modes(s, 30.0 + 0.01 * p, -5.0, 2.0 * p)
}

/// Stable, unstable from 141.223 to 5000, stable again: the "band that closes".
fn closing_band(p: f64) -> SMatrix<f64, 4, 4> {
    let s = (p - 141.223) * (5000.0 - p) / 1e6;
    two_modes(s, 50.0, -2.0 - 1e-3 * p, 10.0)
}

/// The crossings must agree with the known ones to the scan's tolerance (1e-10 relative;
/// 1e-8 leaves room for the conditioning of the roots, which are simple).
fn assert_crossings(scan: &StabilityScan, expected: &[(f64, bool)]) {
    assert!(scan.is_complete(), "{:?}", scan.status);
    assert_eq!(
        scan.crossings.len(),
        expected.len(),
        "crossings {:?}",
        scan.crossings
    );
    for (c, &(at, up)) in scan.crossings.iter().zip(expected) {
        assert!((c.at - at).abs() <= 1e-8 * at, "{} vs {at}", c.at);
        assert_eq!(c.becomes_unstable, up);
        assert!(c.converged);
    }
    assert!(scan.unresolved.is_empty(), "{:?}", scan.unresolved);
    assert!(scan.intervals.iter().all(|i| i.certified));
}

#[test]
fn a_band_narrower_than_the_old_grid_spacing_is_found() {
    // The old fixed 101-point scan steps over it and reports "stable throughout".
    let old = critical_speed(narrow_band, 1.0, 1e4, &CriticalSpeedSettings::default()).unwrap();
    assert_eq!(old.status, CriticalSpeedStatus::StableThroughout);

    let scan = scan_stability(narrow_band, 1.0, 1e4, &ScanSettings::default()).unwrap();
    assert_crossings(&scan, &[(140.0, true), (160.0, false)]);
    let u = scan.unstable_intervals();
    assert_eq!(u.len(), 1);
    assert!((u[0][0] - 140.0).abs() < 1e-6 && (u[0][1] - 160.0).abs() < 1e-6);
    let s = scan.stable_intervals();
    assert_eq!(s.len(), 2);
    assert_eq!((s[0][0], s[1][1]), (1.0, 1e4));
}

#[test]
fn a_band_that_closes_is_reported_closed() {
    let scan = scan_stability(closing_band, 1.0, 1e4, &ScanSettings::default()).unwrap();
    assert_crossings(&scan, &[(141.223, true), (5000.0, false)]);
    let v: Vec<bool> = scan.intervals.iter().map(|i| i.stable).collect();
    assert_eq!(v, [true, false, true]);
    assert_eq!(scan.intervals.last().unwrap().hi, 1e4);
}

#[test]
fn doubling_the_initial_samples_does_not_change_the_result() {
    for f in [narrow_band as fn(f64) -> SMatrix<f64, 4, 4>, closing_band] {
        let mut previous: Option<Vec<f64>> = None;
        for n in [2, 4, 8, 16, 32, 64, 128] {
            let s = ScanSettings::builder().initial_samples(n).build().unwrap();
            let scan = scan_stability(f, 1.0, 1e4, &s).unwrap();
            assert!(scan.is_complete());
            let at: Vec<f64> = scan.crossings.iter().map(|c| c.at).collect();
            if let Some(prev) = &previous {
                assert_eq!(prev.len(), at.len(), "n = {n}");
                // Both are Brent roots to 1e-10 relative of the same simple zero.
                for (x, y) in prev.iter().zip(&at) {
                    assert!((x - y).abs() <= 1e-9 * x, "n = {n}: {x} vs {y}");
                }
            }
            previous = Some(at);
        }
    }
}

#[test]
fn linear_spacing_and_ranges_through_zero_work() {
    // σ = p: crossing at 0, range [−1, 1] (no log spacing possible).
    let f = |p: f64| two_modes(p, 1.0, -1.0, 3.0);
    let scan = scan_stability(f, -1.0, 1.0, &ScanSettings::default()).unwrap();
    assert_eq!(scan.crossings.len(), 1);
    assert!(scan.crossings[0].at.abs() < 1e-9);
}

#[test]
fn a_damping_ratio_margin_moves_the_crossing() {
    // One mode with ωn = 40 rad/s and ζ(p) = 0.02 + 1e-5 p: ζ = 0.05 at p = 3000.
    let f = |p: f64| {
        let (wn, z) = (40.0, 0.02 + 1e-5 * p);
        two_modes(-z * wn, wn * (1.0 - z * z).sqrt(), -30.0, 5.0)
    };
    let plain = scan_stability(f, 1.0, 1e4, &ScanSettings::default()).unwrap();
    assert!(plain.crossings.is_empty());
    assert_eq!(plain.stable_intervals(), vec![[1.0, 1e4]]);
    let s = ScanSettings::builder()
        .min_damping_ratio(0.05)
        .build()
        .unwrap();
    let margin = scan_stability(f, 1.0, 1e4, &s).unwrap();
    // Below 3000 the mode is damped less than the margin: "unstable" for this criterion.
    assert_crossings(&margin, &[(3000.0, false)]);
    assert_eq!(margin.unstable_intervals().len(), 1);
}

#[test]
fn unstable_everywhere_is_a_result_not_an_error() {
    // (A frequency that moves by Δω forces steps with |Δω| < θ σ: certifying a mode that
    // drifts parallel to the boundary costs samples in proportion to the drift.)
    let f = |p: f64| two_modes(1.0, 10.0 + 0.01 * p, -1.0, 1.0);
    let scan = scan_stability(f, 1.0, 1e4, &ScanSettings::default()).unwrap();
    assert!(scan.is_complete() && scan.crossings.is_empty());
    assert_eq!(scan.unstable_intervals(), vec![[1.0, 1e4]]);
}

#[test]
fn bad_ranges_and_settings_are_errors() {
    let s = ScanSettings::default();
    for (lo, hi) in [
        (10.0, 1.0),
        (5.0, 5.0),
        (f64::NAN, 1.0),
        (1.0, f64::INFINITY),
    ] {
        assert!(
            matches!(
                scan_stability(narrow_band, lo, hi, &s),
                Err(SolverError::InvalidRange { .. })
            ),
            "[{lo}, {hi}]"
        );
    }
    for bad in [
        ScanSettings::builder().min_damping_ratio(-0.1).build(),
        ScanSettings::builder().min_damping_ratio(1.0).build(),
        ScanSettings::builder().initial_samples(1).build(),
        ScanSettings::builder().step_fraction(1.0).build(),
        ScanSettings::builder().tolerance(0.0).build(),
    ] {
        assert!(bad.is_err());
    }
    let e = ScanSettings::builder()
        .min_damping_ratio(-0.1)
        .build()
        .unwrap_err();
    assert!(e.to_string().contains("min_damping_ratio"), "{e}");
}

#[test]
fn an_unusable_matrix_ends_the_scan_with_a_status() {
    // A(p) has an infinite entry above p = 200: the scan covers [1, ≤ 200] and says so.
    let f = |p: f64| {
        let mut a = narrow_band(p);
        if p > 200.0 {
            a[(0, 0)] = f64::INFINITY;
        }
        a
    };
    let scan = scan_stability(f, 1.0, 1e4, &ScanSettings::default()).unwrap();
    match &scan.status {
        ScanStatus::MatrixUnusable {
            at,
            covered_to,
            error,
        } => {
            // The first failing sample is the grid point after 200; the scan covers up to
            // the sample before it.
            assert!(*at > 200.0 && *covered_to <= 200.0 && *covered_to >= 100.0);
            assert!(matches!(error, SolverError::NonFiniteStateMatrix { .. }));
            assert_eq!(scan.intervals.last().unwrap().hi, *covered_to);
            assert!(scan.crossings.iter().all(|c| c.at < *covered_to));
            if *covered_to > 160.0 {
                assert_eq!(scan.crossings.len(), 2);
            }
        }
        other => panic!("{other:?}"),
    }
    assert!(!scan.is_complete());
}

#[test]
fn the_evaluation_cap_is_a_status() {
    let s = ScanSettings::builder()
        .initial_samples(8)
        .max_evaluations(8)
        .build()
        .unwrap();
    let scan = scan_stability(narrow_band, 1.0, 1e4, &s).unwrap();
    assert!(matches!(
        scan.status,
        ScanStatus::MaxEvaluationsReached { covered_to } if covered_to < 1e4
    ));
    assert!(scan.evaluations <= 8 + 202, "{}", scan.evaluations);
}

/// Brute force: g at `n` log-spaced speeds; the sign changes between neighbours.
/// A structural zero eigenvalue beside the pair of s² − (p − 1) s + 1, hidden by a dense
/// similarity so that round-off gives the zero a sign: stable for p < 1, unstable above.
fn zero_beside_a_pair(p: f64) -> SMatrix<f64, 3, 3> {
    let d = SMatrix::<f64, 3, 3>::new(0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, -1.0, p - 1.0);
    let t = SMatrix::<f64, 3, 3>::new(1.0, 2.0, 0.0, 0.0, 1.0, 3.0, 1.0, 0.0, 1.0);
    t * d * t.try_inverse().expect("det T = 7")
}

#[test]
fn a_neutral_mode_is_left_out_and_the_real_crossing_found() {
    let scan = scan_stability(zero_beside_a_pair, 0.0, 2.0, &ScanSettings::default()).unwrap();
    assert!(scan.is_complete(), "{}", scan.status);
    assert_eq!(scan.neutral_modes, 1);
    // The pair crosses at p = 1 exactly (its trace p − 1 vanishes there).
    assert_crossings(&scan, &[(1.0, true)]);
    // A mode that only passes through zero is not neutral: λ = p − 1 on its own.
    let moving = |p: f64| SMatrix::<f64, 1, 1>::new(p - 1.0);
    let scan = scan_stability(moving, 0.0, 2.0, &ScanSettings::default()).unwrap();
    assert_eq!(scan.neutral_modes, 0);
    assert_crossings(&scan, &[(1.0, true)]);
}

fn brute_force_sign_changes(f: impl Fn(f64) -> SMatrix<f64, 8, 8>, n: usize) -> Vec<(f64, f64)> {
    let (lo, hi) = (1.0f64, 1e4f64);
    let p = |i: usize| (lo.ln() + (hi.ln() - lo.ln()) * i as f64 / (n - 1) as f64).exp();
    let mut out = Vec::new();
    let mut prev = (lo, max_real_part(&f(lo)).unwrap());
    for i in 1..n {
        let q = (p(i), max_real_part(&f(p(i))).unwrap());
        if (prev.1 < 0.0) != (q.1 < 0.0) {
            out.push((prev.0, q.0));
        }
        prev = q;
    }
    out
}

#[test]
fn the_fokker_copy_matches_brute_force_dense_sampling() {
    let f = |v: f64| {
        Gear {
            v,
            ..Gear::default()
        }
        .state_matrix()
    };
    let scan = scan_stability(f, 1.0, 1e4, &ScanSettings::default()).unwrap();
    assert!(scan.is_complete(), "{:?}", scan.status);
    // 100 000 log-spaced speeds: a spacing of 9.2e-5 relative; the independent check.
    let brute = brute_force_sign_changes(f, 100_000);
    assert!(!brute.is_empty());
    assert_eq!(
        scan.crossings.len(),
        brute.len(),
        "scan {:?} vs brute force {:?}",
        scan.crossings,
        brute
    );
    for (c, (a, b)) in scan.crossings.iter().zip(&brute) {
        assert!(*a <= c.at && c.at <= *b, "{} not in [{a}, {b}]", c.at);
    }
    eprintln!(
        "Fokker copy 1–1e4 m/s: {} crossings {:?}, {} evaluations",
        scan.crossings.len(),
        scan.crossings.iter().map(|c| c.at).collect::<Vec<_>>(),
        scan.evaluations
    );
}
