//! The three methods against analytic solutions, their convergence orders and their agreement.

use crate::common;

use common::{Oscillator, lag};
use nalgebra::SVector;
use solver::{
    DenseOutput, Dp5Settings, ExactSettings, IntegrationStatus, Rk4Settings, integrate_dp5,
    integrate_dp5_fixed, integrate_rk4, propagate_exact,
};

/// Times spread over the window, deliberately off any grid.
fn probe_times(t_end: f64) -> Vec<f64> {
    (0..=97).map(|i| t_end * i as f64 / 97.0).collect()
}

/// Max error of (x, x′) against the analytic oscillator over the probes.
fn oscillator_error<T: DenseOutput<2>>(traj: &T, osc: &Oscillator, x0: f64, v0: f64) -> (f64, f64) {
    let mut ex: f64 = 0.0;
    let mut ev: f64 = 0.0;
    for t in probe_times(traj.t_end()) {
        let want = osc.exact(x0, v0, t);
        let got = traj.state(t).unwrap();
        ex = ex.max((got[0] - want[0]).abs());
        // The dense derivative must be the time derivative of the solution, x′ = state[1].
        let d = traj.derivative(t).unwrap();
        ev = ev.max((d[0] - want[1]).abs());
    }
    (ex, ev)
}

#[test]
fn exact_oscillator_matches_analytic_to_round_off() {
    let osc = Oscillator::gear_like();
    let x0 = SVector::<f64, 2>::new(0.0, 1.0);
    let traj = propagate_exact(&osc.matrix(), &x0, 0.5, &ExactSettings::default()).unwrap();
    let (ex, ev) = oscillator_error(&traj, &osc, 0.0, 1.0);
    eprintln!("max errors x {ex:e}, x' {ev:e}");
    // Amplitude 1/ω ≈ 0.016; a few hundred products with Φ accumulate ~1e-14 relative error.
    assert!(ex < 1e-14, "x error {ex:e}");
    // x′ = A x exactly; its scale is 1, so the same relative round-off gives ~1e-13.
    assert!(ev < 1e-12, "x' error {ev:e}");
}

#[test]
fn exact_lag_matches_analytic() {
    let tau = 0.03;
    let traj = propagate_exact(
        &lag(tau).a,
        &SVector::<f64, 1>::new(1.0),
        0.5,
        &ExactSettings::default(),
    )
    .unwrap();
    for t in probe_times(0.5) {
        let want = (-t / tau).exp();
        let got = traj.state(t).unwrap()[0];
        // Relative: x decays to e^{-16.7} ≈ 6e-8; the propagation is exact up to round-off.
        assert!(
            (got - want).abs() <= 1e-13 * want.max(1e-300) + 1e-300,
            "t={t} {got} vs {want}"
        );
        let d = traj.derivative(t).unwrap()[0];
        assert!((d + want / tau).abs() <= 1e-13 * want / tau);
    }
}

#[test]
fn dp5_oscillator_meets_tolerance() {
    let osc = Oscillator::gear_like();
    let model = osc.model();
    let x0 = SVector::<f64, 2>::new(0.0, 1.0);
    let s = Dp5Settings::with_tolerances(1e-10, 1e-12).unwrap();
    let traj = integrate_dp5(&model, 0.0, &x0, 0.5, &s).unwrap();
    assert_eq!(traj.status(), IntegrationStatus::Completed);
    let (ex, ev) = oscillator_error(&traj, &osc, 0.0, 1.0);
    eprintln!("max errors x {ex:e}, x' {ev:e}");
    // Local error per step ≤ tol; over ~5 periods the global error of a well-controlled DP5 is
    // some tens of tolerances: allow 100 × rtol × scale (scale 0.016 for x, 1 for x′). The dense
    // output is 4th order but shares the step's error budget.
    assert!(ex < 100.0 * 1e-10 * 0.016, "x error {ex:e}");
    assert!(ev < 100.0 * 1e-10, "x' error {ev:e}");
}

#[test]
fn dp5_lag_meets_tolerance() {
    let tau = 0.03;
    let s = Dp5Settings::with_tolerances(1e-9, 1e-12).unwrap();
    let traj = integrate_dp5(&lag(tau), 0.0, &SVector::<f64, 1>::new(1.0), 0.5, &s).unwrap();
    for t in probe_times(0.5) {
        let want = (-t / tau).exp();
        let got = traj.state(t).unwrap()[0];
        // Mixed tolerance: 100 × (rtol |x| + atol), as for the oscillator.
        assert!((got - want).abs() < 100.0 * (1e-9 * want + 1e-12), "t={t}");
    }
}

#[test]
fn rk4_oscillator_and_lag_match_analytic() {
    let osc = Oscillator::gear_like();
    let x0 = SVector::<f64, 2>::new(0.0, 1.0);
    let h = 1e-4;
    let traj = integrate_rk4(
        &osc.model(),
        0.0,
        &x0,
        0.5,
        &Rk4Settings::with_step(h).unwrap(),
    )
    .unwrap();
    let (ex, ev) = oscillator_error(&traj, &osc, 0.0, 1.0);
    eprintln!("max errors x {ex:e}, x' {ev:e}");
    // RK4 global error ≈ T ω (ωh)⁴ / 120 × amplitude: 0.5·62.8·(6.3e-3)⁴/120 ≈ 4e-10 relative;
    // the Hermite interpolant adds (ωh)⁴/384 ≈ 4e-12. Allow 1e-9 relative to 0.016.
    assert!(ex < 1e-9 * 0.016, "x error {ex:e}");
    // x′ of a cubic Hermite is O(h³): (ωh)³/12·ω·amplitude ≈ 2e-8 × 1: allow 1e-7.
    assert!(ev < 1e-7, "x' error {ev:e}");

    let tau = 0.03;
    let traj = integrate_rk4(
        &lag(tau),
        0.0,
        &SVector::<f64, 1>::new(1.0),
        0.5,
        &Rk4Settings::with_step(h).unwrap(),
    )
    .unwrap();
    for t in probe_times(0.5) {
        let want = (-t / tau).exp();
        // (h/τ)⁴/120 per unit of t/τ ≈ 1e-11 × 17 relative.
        assert!((traj.state(t).unwrap()[0] - want).abs() < 1e-9 * want.max(1e-3));
    }
}

/// Error at t = 0.5 s of the oscillator for a trajectory.
fn end_error<T: DenseOutput<2>>(traj: &T, osc: &Oscillator) -> f64 {
    let want = osc.exact(0.0, 1.0, 0.5);
    (traj.state(0.5).unwrap() - want).norm()
}

#[test]
fn rk4_converges_at_fourth_order() {
    let osc = Oscillator::gear_like();
    let x0 = SVector::<f64, 2>::new(0.0, 1.0);
    let errs: Vec<f64> = [2e-3, 1e-3, 5e-4, 2.5e-4]
        .iter()
        .map(|&h| {
            let s = Rk4Settings::with_step(h).unwrap();
            end_error(
                &integrate_rk4(&osc.model(), 0.0, &x0, 0.5, &s).unwrap(),
                &osc,
            )
        })
        .collect();
    eprintln!("RK4 end errors {errs:?}");
    for w in errs.windows(2) {
        let order = (w[0] / w[1]).log2();
        // In the asymptotic range (ωh ≤ 0.13) the observed order of a 4th-order method is
        // 4 ± O(ωh); a band of ±0.25 separates it clearly from orders 3 and 5.
        assert!((order - 4.0).abs() < 0.25, "order {order}, errors {errs:?}");
    }
}

#[test]
fn dp5_converges_at_fifth_order() {
    let osc = Oscillator::gear_like();
    let x0 = SVector::<f64, 2>::new(0.0, 1.0);
    let errs: Vec<f64> = [5e-3, 2.5e-3, 1.25e-3, 6.25e-4]
        .iter()
        .map(|&h| {
            end_error(
                &integrate_dp5_fixed(&osc.model(), 0.0, &x0, 0.5, h).unwrap(),
                &osc,
            )
        })
        .collect();
    eprintln!("DP5 fixed-step end errors {errs:?}");
    for w in errs.windows(2) {
        let order = (w[0] / w[1]).log2();
        // The propagated solution is the 5th-order one; ±0.3 separates 5 from 4 and 6.
        assert!((order - 5.0).abs() < 0.3, "order {order}, errors {errs:?}");
    }
}

#[test]
fn dp5_error_scales_with_tolerance() {
    let osc = Oscillator::gear_like();
    let x0 = SVector::<f64, 2>::new(0.0, 1.0);
    let mut prev: Option<(f64, usize)> = None;
    for tol in [1e-6, 1e-8, 1e-10] {
        let s = Dp5Settings::with_tolerances(tol, tol * 1e-3).unwrap();
        let traj = integrate_dp5(&osc.model(), 0.0, &x0, 0.5, &s).unwrap();
        let e = end_error(&traj, &osc);
        let steps = traj.stats().accepted_steps;
        eprintln!("DP5 tol {tol:e}: end error {e:e}, {steps} steps");
        if let Some((e_prev, steps_prev)) = prev {
            // A 100× tighter tolerance must buy a smaller error (by 10–1000×: tolerance
            // proportionality is only approximate) and take ≈ 100^{1/5} ≈ 2.5× more steps.
            let gain = e_prev / e;
            assert!(gain > 10.0 && gain < 1000.0, "gain {gain} at tol {tol}");
            let ratio = steps as f64 / steps_prev as f64;
            assert!(
                ratio > 1.8 && ratio < 3.5,
                "step ratio {ratio} at tol {tol}"
            );
        }
        prev = Some((e, steps));
    }
}

#[test]
fn three_methods_agree_on_the_oscillator() {
    let osc = Oscillator::gear_like();
    let model = osc.model();
    let x0 = SVector::<f64, 2>::new(0.02, -0.5);
    let exact = propagate_exact(&osc.matrix(), &x0, 0.5, &ExactSettings::default()).unwrap();
    let dp5 = integrate_dp5(
        &model,
        0.0,
        &x0,
        0.5,
        &Dp5Settings::with_tolerances(1e-12, 1e-14).unwrap(),
    )
    .unwrap();
    let rk4 = integrate_rk4(
        &model,
        0.0,
        &x0,
        0.5,
        &Rk4Settings::with_step(2.5e-5).unwrap(),
    )
    .unwrap();
    for t in probe_times(0.5) {
        let want = osc.exact(0.02, -0.5, t);
        let e = exact.state(t).unwrap();
        let d = dp5.state(t).unwrap();
        let r = rk4.state(t).unwrap();
        // Exact: round-off. DP5 at rtol 1e-12: ≤ 100 × tol × scale 0.02. RK4 at h = 2.5e-5:
        // (ωh)⁴ ≈ 6e-12 times T ω / 120 ≈ 0.26 → ~2e-12 relative; allow 1e-11 × 0.02.
        assert!((e[0] - want[0]).abs() < 1e-15, "exact at {t}");
        assert!((d[0] - e[0]).abs() < 100.0 * 1e-12 * 0.02, "dp5 at {t}");
        assert!((r[0] - e[0]).abs() < 1e-11 * 0.02, "rk4 at {t}");
    }
}

#[test]
fn trajectories_sample_uniformly_for_output() {
    let osc = Oscillator::gear_like();
    let x0 = SVector::<f64, 2>::new(0.0, 1.0);
    let traj = propagate_exact(&osc.matrix(), &x0, 0.5, &ExactSettings::default()).unwrap();
    let samples = traj.sample_uniform(11);
    assert_eq!(samples.len(), 11);
    assert_eq!(samples[0].0, 0.0);
    assert_eq!(samples[10].0, 0.5);
    assert!((samples[5].0 - 0.25).abs() < 1e-15);
    let want = osc.exact(0.0, 1.0, 0.25);
    assert!((samples[5].1 - want).norm() < 1e-13);
}
