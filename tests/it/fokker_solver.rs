//! The solver on the Fokker 100 model: the three methods agree, and the default gear is stable.

use crate::hand;
use nalgebra::SVector;
use shimmy::gear::GearParams;

use hand::{FokkerS1, FokkerS2};
use solver::integrate::{Dp5Settings, Rk4Settings, integrate_dp5, integrate_rk4};
use solver::{DenseOutput, ExactSettings, LinearModel, propagate_exact, stability};

/// ψ(t) at 501 times by exact propagation, DP5 and RK4: the largest pairwise difference.
fn max_psi_disagreement<const N: usize, M: LinearModel<N>>(m: &M, x0: SVector<f64, N>) -> f64 {
    let window = 0.5;
    let exact = propagate_exact(&m.state_matrix(), &x0, window, &ExactSettings::default()).unwrap();
    // Tight tolerances so that the methods' own errors sit well below the 1e-9 rad asked for:
    // DP5's 4th-order dense output at rtol 1e-12 errs ~1e-13 rad on a 0.015 rad response.
    let dp5 = integrate_dp5(
        m,
        0.0,
        &x0,
        window,
        &Dp5Settings::with_tolerances(1e-12, 1e-15).unwrap(),
    )
    .unwrap();
    // RK4's global error ~ (|λ|max h)⁴ / 5! relative; |λ|max ≈ 1.3e3 s⁻¹ and h = 1e-5 s give
    // ~1e-10 of 0.015 rad.
    let rk4 = integrate_rk4(m, 0.0, &x0, window, &Rk4Settings::with_step(1e-5).unwrap()).unwrap();
    let mut worst: f64 = 0.0;
    for i in 0..=500 {
        let t = window * i as f64 / 500.0;
        let a = exact.state(t).unwrap()[0];
        let b = dp5.state(t).unwrap()[0];
        let c = rk4.state(t).unwrap()[0];
        worst = worst
            .max((a - b).abs())
            .max((a - c).abs())
            .max((b - c).abs());
    }
    worst
}

#[test]
fn exact_dp5_and_rk4_agree_on_psi_to_1e_9_rad() {
    let p = GearParams::default();
    let m = FokkerS1::new(&p).unwrap();
    let d = max_psi_disagreement(&m, m.initial_state());
    assert!(d < 1e-9, "default layout: methods disagree by {d:e} rad");

    // The paper's S2 device: the stiffest case (k = 2.9e6 with an inerter).
    let p2 = GearParams {
        k: 2.90e6,
        c: 1.50e4,
        b: 318.71,
        ..p
    };
    let m2 = FokkerS2::new(&p2).unwrap();
    let d2 = max_psi_disagreement(&m2, m2.initial_state());
    assert!(d2 < 1e-9, "S2: methods disagree by {d2:e} rad");
}

#[test]
fn shipped_gear_is_stable_at_50_m_per_s() {
    let m = FokkerS1::new(&GearParams::default()).unwrap();
    let ev = stability::eigenvalues(&m.state_matrix()).unwrap();
    assert!(ev.iter().all(|z| z.re < 0.0), "unstable: {ev:?}");
}

#[test]
fn starting_point_gear_is_stable_at_50_m_per_s() {
    // The paper treats the gear as free of instability; docs/model.md's starting point gives a
    // largest real part of −9.0 s⁻¹.
    let m = FokkerS1::new(&GearParams::starting_point()).unwrap();
    let ev = stability::eigenvalues(&m.state_matrix()).unwrap();
    assert_eq!(ev.len(), 8);
    let max_re = ev.iter().map(|z| z.re).fold(f64::NEG_INFINITY, f64::max);
    assert!(max_re < 0.0, "unstable eigenvalue, max Re = {max_re}");
    // docs/model.md prints −9.0 (two digits): this pins the model as well as the eigen-solver.
    assert!(
        (max_re + 9.0).abs() < 0.05,
        "max Re λ = {max_re}, docs/model.md says −9.0"
    );
}

#[test]
fn the_reference_names_bad_parameters() {
    use hand::GearParamError;
    let p = GearParams {
        sigma: 0.0,
        ..Default::default()
    };
    assert_eq!(
        FokkerS1::new(&p).unwrap_err(),
        GearParamError::NotPositive {
            name: "sigma",
            value: 0.0
        }
    );
    let p = GearParams {
        m1: f64::NAN,
        ..Default::default()
    };
    assert!(matches!(
        FokkerS1::new(&p),
        Err(GearParamError::NotFinite { name: "m1", .. })
    ));
    // S2 needs an inerter: b = 0 would make ε massless with the wrong state count.
    assert!(matches!(
        FokkerS2::new(&GearParams::default()),
        Err(GearParamError::NotPositive { name: "b", .. })
    ));
}
