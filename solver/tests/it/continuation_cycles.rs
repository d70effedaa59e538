//! Periodic orbits by collocation: closed forms, van der Pol, a fold of cycles, DP5 checks
//! and mesh doubling.

use nalgebra::SVector;
use solver::continuation::{
    BranchStatus, CycleBifurcationKind, CyclePoint, CycleSettings, CycleStability,
    EquilibriumEventKind, FnSystem, HopfPoint, Location, ParamSystem, continue_cycles,
    continue_equilibria, cycles_from_hopf, periodic_orbit,
};
use solver::{Dp5Settings, OdeModel, integrate_dp5};

/// ṙ = μr + l r³ + k r⁵, θ̇ = ω in Cartesian form, parameter μ.
fn radial(x: &[f64], mu: f64, omega: f64, l: f64, k: f64, out: &mut [f64]) {
    let r2 = x[0] * x[0] + x[1] * x[1];
    let g = mu + l * r2 + k * r2 * r2;
    out[0] = g * x[0] - omega * x[1];
    out[1] = omega * x[0] + g * x[1];
}

fn van_der_pol(x: &[f64], mu: f64, out: &mut [f64]) {
    out[0] = x[1];
    out[1] = mu * (1.0 - x[0] * x[0]) * x[1] - x[0];
}

/// The same right-hand side as a fixed-N model at fixed p, for DP5.
struct Fixed<F: Fn(&[f64], f64, &mut [f64])> {
    f: F,
    p: f64,
}

impl<F: Fn(&[f64], f64, &mut [f64])> OdeModel<2> for Fixed<F> {
    fn rhs(&self, _t: f64, x: &SVector<f64, 2>, dx: &mut SVector<f64, 2>) {
        (self.f)(x.as_slice(), self.p, dx.as_mut_slice())
    }
}

/// max |xᵢ| over the last `periods` periods of a DP5 run of `periods_total` periods started
/// near the orbit (x(0) + 1e-3 in every state), sampled at 40 points per accepted step.
fn dp5_max_abs<F: Fn(&[f64], f64, &mut [f64]) + Copy>(
    f: F,
    pt: &CyclePoint,
    periods_total: f64,
) -> Vec<f64> {
    let model = Fixed { f, p: pt.param };
    let x0 = pt.state_at(0.0);
    let x0 = SVector::<f64, 2>::new(x0[0] + 1e-3, x0[1] + 1e-3);
    let t_end = periods_total * pt.period;
    let settings = Dp5Settings::builder()
        .rtol(1e-11)
        .atol(1e-13)
        .max_steps(2_000_000)
        .build()
        .unwrap();
    let traj = integrate_dp5(&model, 0.0, &x0, t_end, &settings).unwrap();
    assert!(traj.status().is_complete());
    let mut m = vec![0.0f64; 2];
    for seg in traj.segments() {
        if seg.t1() < t_end - 2.0 * pt.period {
            continue;
        }
        for s in 0..=40 {
            let x = seg.state(seg.t0 + seg.h * s as f64 / 40.0);
            for c in 0..2 {
                m[c] = m[c].max(x[c].abs());
            }
        }
    }
    m
}

fn hopf_of(sys: &dyn ParamSystem, p0: f64, range: (f64, f64)) -> HopfPoint {
    let branch =
        continue_equilibria(sys, &vec![0.0; sys.dim()], p0, range, &Default::default()).unwrap();
    branch
        .events
        .iter()
        .find_map(|e| match &e.kind {
            EquilibriumEventKind::Hopf(h) => Some(h.as_ref().clone()),
            _ => None,
        })
        .expect("a Hopf point")
}

#[test]
fn hopf_normal_form_cycles_match_the_closed_form() {
    // l = −1, ω = 2: r = √μ, T = π, nontrivial multiplier exp(T·d(μr − r³)/dr) = exp(−2μπ).
    let (omega, l) = (2.0, -1.0);
    let f = move |x: &[f64], mu: f64, out: &mut [f64]| radial(x, mu, omega, l, 0.0, out);
    let sys = FnSystem::new(2, f);
    let hopf = hopf_of(&sys, -0.5, (-0.5, 0.5));
    let settings = CycleSettings {
        max_points: 40,
        ..Default::default()
    };
    let branch = cycles_from_hopf(&sys, &hopf, (-0.5, 0.5), &settings).unwrap();
    assert!(branch.points.len() > 10, "{:?}", branch.status);
    assert!(branch.events.is_empty(), "{:?}", branch.events);
    let mut worst = [0.0f64; 4];
    for pt in &branch.points {
        let r = (-pt.param / l).sqrt();
        let mu2 = (-2.0 * pt.param * std::f64::consts::PI).exp();
        let nontrivial = pt
            .multipliers
            .iter()
            .map(|z| (z - mu2).norm())
            .fold(f64::INFINITY, f64::min);
        worst[0] = worst[0].max((pt.max_abs[0] - r).abs());
        worst[1] = worst[1].max((pt.period - std::f64::consts::PI).abs());
        worst[2] = worst[2].max(nontrivial);
        worst[3] = worst[3].max(pt.trivial_multiplier_error);
        assert_eq!(pt.stability, CycleStability::Stable, "{}", pt.param);
    }
    println!("normal form worst errors: amplitude, period, multiplier, trivial: {worst:?}");
    // Collocation of degree 4 on 40 intervals: the orbit's error is O(h⁸) at the mesh points
    // and O(h⁵) between them (~1e-9 here); amplitude sampling after the parabola refinement
    // ~1e-10. 1e-7 on amplitude and period, 1e-6 on the multipliers (the brief's bound).
    assert!(worst[0] < 1e-7 && worst[1] < 1e-7, "{worst:?}");
    assert!(worst[2] < 1e-6 && worst[3] < 1e-6, "{worst:?}");
}

#[test]
fn subcritical_bautin_case_fold_of_cycles_at_minus_a_quarter() {
    // ṙ = μr + r³ − r⁵: cycles at μ = r⁴ − r², a fold at r² = 1/2, μ = −1/4; the inner
    // cycles are unstable, the outer stable; multiplier exp(2π(μ + 3r² − 5r⁴)).
    let f = |x: &[f64], mu: f64, out: &mut [f64]| radial(x, mu, 1.0, 1.0, -1.0, out);
    let sys = FnSystem::new(2, f);
    let hopf = hopf_of(&sys, -0.5, (-0.5, 0.5));
    assert_eq!(
        hopf.criticality,
        solver::continuation::Criticality::Subcritical
    );
    let settings = CycleSettings {
        max_points: 120,
        ..Default::default()
    };
    let branch = cycles_from_hopf(&sys, &hopf, (-1.0, 0.3), &settings).unwrap();
    assert_eq!(
        branch.status,
        BranchStatus::ReachedBoundary,
        "{:?}",
        branch.status
    );
    let folds: Vec<_> = branch
        .events
        .iter()
        .filter(|e| e.kind == CycleBifurcationKind::FoldOfCycles)
        .collect();
    assert_eq!(folds.len(), 1, "{:?}", branch.events);
    let fold = folds[0];
    assert!(
        matches!(fold.location, Location::Located { .. }),
        "{:?}",
        fold.location
    );
    let (mu_err, r_err) = (
        (fold.point.param + 0.25).abs(),
        (fold.point.max_abs[0] - 0.5f64.sqrt()).abs(),
    );
    println!("fold of cycles: mu error {mu_err:e}, r error {r_err:e}");
    // μ(r) is quadratic at the fold, so the regula-falsi tolerance 1e-10 on the arclength
    // gives μ to ~1e-12 and r to ~1e-10 plus the discretisation (~1e-9).
    assert!(mu_err < 1e-8, "{mu_err}");
    assert!(r_err < 1e-6, "{r_err}");
    let mut worst = 0.0f64;
    for pt in &branch.points {
        let r2 = pt.max_abs[0] * pt.max_abs[0];
        let want = (2.0 * std::f64::consts::PI * (pt.param + 3.0 * r2 - 5.0 * r2 * r2)).exp();
        let err = pt
            .multipliers
            .iter()
            .map(|z| (z - want).norm())
            .fold(f64::INFINITY, f64::min);
        worst = worst.max(err / want.max(1.0));
        assert!(
            pt.trivial_multiplier_error < 1e-6,
            "{}",
            pt.trivial_multiplier_error
        );
        let stable = r2 > 0.5;
        if (r2 - 0.5).abs() > 1e-3 {
            assert_eq!(pt.stability == CycleStability::Stable, stable, "r² = {r2}");
        }
    }
    println!("Bautin worst relative multiplier error {worst:e}");
    assert!(worst < 1e-6);
    // Every tenth stable orbit is reached by a long DP5 run from a nearby state.
    for pt in branch
        .points
        .iter()
        .filter(|p| p.stability == CycleStability::Stable)
        .step_by(10)
    {
        let m = dp5_max_abs(f, pt, 60.0);
        assert!(
            (m[0] - pt.max_abs[0]).abs() < 1e-4,
            "{} vs {}",
            m[0],
            pt.max_abs[0]
        );
    }
}

/// T(μ = 1) of van der Pol's oscillator x″ − μ(1 − x²)x′ + x = 0: the published
/// high-precision value 6.66328685932313... (e.g. Buonomo's series, SIAM J. Appl. Math. 1998).
const VDP_PERIOD_MU1: f64 = 6.663_286_859_323_13;
/// max x on the μ = 1 cycle: the published high-precision value 2.00861986087484...
const VDP_AMPLITUDE_MU1: f64 = 2.008_619_860_874_84;

fn vdp_at(mu: f64, intervals: usize) -> CyclePoint {
    let sys = FnSystem::new(2, van_der_pol);
    let settings = CycleSettings {
        intervals,
        ..Default::default()
    };
    let two_pi = 2.0 * std::f64::consts::PI;
    let guess = |tau: f64| vec![2.0 * (two_pi * tau).cos(), -2.0 * (two_pi * tau).sin()];
    periodic_orbit(&sys, &guess, two_pi, mu, &settings).unwrap()
}

#[test]
fn van_der_pol_period_and_amplitude_at_mu_one() {
    let pt = vdp_at(1.0, 40);
    let fine = vdp_at(1.0, 80);
    println!(
        "vdP mu=1: T = {:.15} (err {:e}), max x = {:.15} (err {:e}), trivial {:e}; doubled \
         mesh: T err {:e}, max x err {:e}",
        pt.period,
        pt.period - VDP_PERIOD_MU1,
        pt.max_abs[0],
        pt.max_abs[0] - VDP_AMPLITUDE_MU1,
        pt.trivial_multiplier_error,
        fine.period - VDP_PERIOD_MU1,
        fine.max_abs[0] - VDP_AMPLITUDE_MU1
    );
    // NTST = 40, NCOL = 4: error O(h⁸) in T; 1e-8 leaves a factor ~10 over what was measured.
    assert!((pt.period - VDP_PERIOD_MU1).abs() < 1e-8);
    assert!((pt.max_abs[0] - VDP_AMPLITUDE_MU1).abs() < 1e-7);
    assert!(pt.trivial_multiplier_error < 1e-6);
    assert_eq!(pt.stability, CycleStability::Stable);
    // Mesh doubled: the same period, amplitude and multipliers within the tolerances above.
    assert!((fine.period - pt.period).abs() < 1e-8);
    assert!((fine.max_abs[0] - pt.max_abs[0]).abs() < 1e-7);
    assert!((fine.multipliers[1] - pt.multipliers[1]).norm() < 1e-6);
    // The nontrivial multiplier is exp(∫ div f dt) = exp(∫ μ(1 − x²) dt) < 1.
    assert!(pt.multipliers[1].re > 0.0 && pt.multipliers[1].re < 1.0);
    // DP5 from a nearby state reaches the same cycle.
    let m = dp5_max_abs(van_der_pol, &pt, 40.0);
    assert!(
        (m[0] - pt.max_abs[0]).abs() < 1e-4 && (m[1] - pt.max_abs[1]).abs() < 1e-4,
        "{m:?}"
    );
}

#[test]
fn van_der_pol_branch_is_stable_and_mesh_independent() {
    let sys = FnSystem::new(2, van_der_pol);
    let mut results = Vec::new();
    for intervals in [40, 80] {
        let settings = CycleSettings {
            intervals,
            max_points: 400,
            max_step: 0.1,
            ..Default::default()
        };
        let start = vdp_at(0.5, intervals);
        let branch = continue_cycles(&sys, &start, (0.2, 2.0), &settings).unwrap();
        assert_eq!(
            branch.status,
            BranchStatus::ReachedBoundary,
            "{:?}",
            branch.status
        );
        for pt in &branch.points {
            assert_eq!(pt.stability, CycleStability::Stable, "{}", pt.param);
            assert!(pt.trivial_multiplier_error < 1e-6);
        }
        let last = branch.points.last().unwrap().clone();
        results.push((branch, last));
    }
    let (a, b) = (&results[0].1, &results[1].1);
    // The last points differ in p; compare at the coarse branch's last p (μ ≈ 2, where the
    // cycle is becoming a relaxation oscillation) by fixed-p solves on uniform meshes of 40,
    // 80 and 160 intervals. Collocation at Gauss points converges as h^(2·NCOL) = h⁸ in T
    // (mesh-point superconvergence) and as h^(NCOL+1) = h⁵ between mesh points, where the
    // maximum of x lies; so doubling the mesh must shrink the change by about 2⁸ = 256 and
    // 2⁵ = 32: the test asks for > 100 and > 16, and for the changes themselves to be below
    // 1e-6 and 1e-5 relative (measured: 1.2e-7 in T and 2.0e-6 in max x, 40 -> 80). The
    // branch's own point, on its adapted 40-interval mesh, must be closer to the 160-interval
    // solution than the uniform 40-interval one is (measured: 12x closer in T).
    let solve = |intervals| {
        let settings = CycleSettings {
            intervals,
            ..Default::default()
        };
        periodic_orbit(&sys, &|tau| a.state_at(tau), a.period, a.param, &settings).unwrap()
    };
    let (m40, m80, m160) = (solve(40), solve(80), solve(160));
    let (dt1, dt2) = (
        (m80.period - m40.period).abs(),
        (m160.period - m80.period).abs(),
    );
    let (da1, da2) = (
        (m80.max_abs[0] - m40.max_abs[0]).abs(),
        (m160.max_abs[0] - m80.max_abs[0]).abs(),
    );
    let adapted = (a.period - m160.period).abs();
    println!(
        "vdP mu={}: uniform T 40/80/160 = {} {} {} (changes {dt1:e}, {dt2:e}); max x changes \
         {da1:e}, {da2:e}; adapted-mesh T error vs 160: {adapted:e} (uniform 40: {:e}); the \
         fine branch ends at mu={}",
        a.param,
        m40.period,
        m80.period,
        m160.period,
        (m40.period - m160.period).abs(),
        b.param
    );
    assert!(dt1 / m40.period < 1e-6 && da1 / m40.max_abs[0] < 1e-5);
    assert!(
        dt1 > 100.0 * dt2,
        "period converges as h^8: {dt1:e} then {dt2:e}"
    );
    assert!(
        da1 > 16.0 * da2,
        "amplitude converges as h^5: {da1:e} then {da2:e}"
    );
    assert!(adapted < (m40.period - m160.period).abs());
}

#[test]
fn torus_point_of_a_cycle_times_a_damped_oscillator_is_at_its_closed_form() {
    // States (x, y) carry the normal form ṙ = p r − r³, θ̇ = 1 (cycle r = √p, T = 2π); states
    // (u, v) are a decoupled oscillator with eigenvalues (p − ½) ± i√2. Its Floquet
    // multipliers on the cycle are e^{((p − ½) ± i√2)2π}: a complex pair through |μ| = 1 at
    // p = ½ exactly (a torus point), and the radial multiplier e^{−4πp}.
    let sys = FnSystem::new(4, |x: &[f64], p: f64, out: &mut [f64]| {
        radial(&x[..2], p, 1.0, -1.0, 0.0, &mut out[..2]);
        let (a, w) = (p - 0.5, 2f64.sqrt());
        out[2] = a * x[2] - w * x[3];
        out[3] = w * x[2] + a * x[3];
    });
    let hopf = hopf_of(&sys, -0.5, (-0.5, 0.25));
    assert!(hopf.param.abs() < 1e-9 && (hopf.omega - 1.0).abs() < 1e-9);
    let settings = CycleSettings {
        max_points: 100,
        ..Default::default()
    };
    let branch = cycles_from_hopf(&sys, &hopf, (-0.5, 0.8), &settings).unwrap();
    assert_eq!(
        branch.status,
        BranchStatus::ReachedBoundary,
        "{:?}",
        branch.status
    );
    let tori: Vec<_> = branch
        .events
        .iter()
        .filter(|e| e.kind == CycleBifurcationKind::Torus)
        .collect();
    assert_eq!(tori.len(), 1, "{:?}", branch.events);
    let t = tori[0];
    assert!(
        matches!(t.location, Location::Located { .. }),
        "{:?}",
        t.location
    );
    println!(
        "torus at p = {} (error {:e})",
        t.point.param,
        t.point.param - 0.5
    );
    // The regula-falsi tolerance on the arclength is 1e-10 and |μ| − 1 is linear in p there;
    // the multipliers are good to ~1e-9 (closed-form test above), so p to 1e-8.
    assert!((t.point.param - 0.5).abs() < 1e-8);
    for pt in &branch.points {
        let want = pt.param < 0.5;
        if (pt.param - 0.5).abs() > 1e-6 {
            assert_eq!(pt.stability == CycleStability::Stable, want, "{}", pt.param);
        }
    }
}

#[test]
fn stable_normal_form_cycles_are_reached_by_dp5() {
    let f = |x: &[f64], mu: f64, out: &mut [f64]| radial(x, mu, 2.0, -1.0, 0.0, out);
    let sys = FnSystem::new(2, f);
    let hopf = hopf_of(&sys, -0.5, (-0.5, 0.5));
    let settings = CycleSettings {
        max_step: 0.02,
        ..Default::default()
    };
    let branch = cycles_from_hopf(&sys, &hopf, (-0.5, 0.5), &settings).unwrap();
    let stable: Vec<_> = branch
        .points
        .iter()
        .filter(|p| p.stability == CycleStability::Stable && p.param > 0.05)
        .collect();
    assert!(stable.len() > 5);
    for pt in stable.iter().step_by(5) {
        // The contraction per period is e^{−2μT}; 60 periods at μ > 0.05 leave < 1e-8 of the
        // 1e-3 offset, far below the 1e-4 asked.
        let m = dp5_max_abs(f, pt, 60.0);
        assert!(
            (m[0] - pt.max_abs[0]).abs() < 1e-4,
            "{} vs {}",
            m[0],
            pt.max_abs[0]
        );
        assert!(
            (m[1] - pt.max_abs[1]).abs() < 1e-4,
            "{} vs {}",
            m[1],
            pt.max_abs[1]
        );
    }
}

#[test]
fn period_doubling_of_a_twisted_bundle_is_at_its_closed_form() {
    // A stable circle r = 1 (θ̇ = 1, T = 2π) in (x, y), and a fibre w = (u, v) that turns at
    // θ̇/2 with a stretch along the axis at angle θ/2: w′ = ½Jw + a w + b S(θ) w, with
    // J = [[0, −1], [1, 0]], S(θ) = [[cos θ, sin θ], [sin θ, −cos θ]], a = p − ½, b = 0.3.
    // In the frame turning by θ/2 the fibre is diag(a + b, a − b); after one period the frame
    // has turned by π, so the multipliers are −e^{(a ± b)2π}: a real multiplier through −1
    // (period doubling) at p = ½ − b = 0.2 and at p = ½ + b = 0.8.
    let b = 0.3;
    let f = move |x: &[f64], p: f64, out: &mut [f64]| {
        radial(&x[..2], 1.0, 1.0, -1.0, 0.0, &mut out[..2]);
        let r = (x[0] * x[0] + x[1] * x[1]).sqrt();
        let (c, s) = (x[0] / r, x[1] / r);
        let a = p - 0.5;
        let (u, v) = (x[2], x[3]);
        out[2] = -0.5 * v + a * u + b * (c * u + s * v);
        out[3] = 0.5 * u + a * v + b * (s * u - c * v);
    };
    let sys = FnSystem::new(4, f);
    let two_pi = 2.0 * std::f64::consts::PI;
    let guess = |tau: f64| vec![(two_pi * tau).cos(), (two_pi * tau).sin(), 0.0, 0.0];
    let settings = CycleSettings {
        max_step: 0.05,
        ..Default::default()
    };
    let start = periodic_orbit(&sys, &guess, two_pi, 0.0, &settings).unwrap();
    let branch = continue_cycles(&sys, &start, (-0.1, 1.0), &settings).unwrap();
    assert_eq!(
        branch.status,
        BranchStatus::ReachedBoundary,
        "{:?}",
        branch.status
    );
    let pd: Vec<f64> = branch
        .events
        .iter()
        .filter(|e| e.kind == CycleBifurcationKind::PeriodDoubling)
        .map(|e| {
            assert!(matches!(e.location, Location::Located { .. }), "{e:?}");
            e.point.param
        })
        .collect();
    println!("period doubling at {pd:?}");
    assert_eq!(pd.len(), 2, "{:?}", branch.events);
    // Multipliers good to ~1e-9 (the closed-form tests above), |μ| − 1 linear in p: 1e-8.
    assert!(
        (pd[0] - 0.2).abs() < 1e-8 && (pd[1] - 0.8).abs() < 1e-8,
        "{pd:?}"
    );
    for pt in &branch.points {
        if (pt.param - 0.2).abs() > 1e-6 {
            assert_eq!(
                pt.stability == CycleStability::Stable,
                pt.param < 0.2,
                "{}",
                pt.param
            );
        }
    }
}

#[test]
fn cycle_bad_input_is_a_typed_error_naming_the_point() {
    let sys = FnSystem::new(2, van_der_pol);
    let two_pi = 2.0 * std::f64::consts::PI;
    let guess = |tau: f64| vec![2.0 * (two_pi * tau).cos(), -2.0 * (two_pi * tau).sin()];
    let bad = CycleSettings {
        intervals: 1,
        ..Default::default()
    };
    let e = periodic_orbit(&sys, &guess, two_pi, 1.0, &bad).unwrap_err();
    assert!(e.to_string().contains("intervals"), "{e}");
    let e = periodic_orbit(&sys, &guess, -1.0, 1.0, &Default::default()).unwrap_err();
    assert!(e.to_string().contains("period"), "{e}");
    // A guess of the wrong dimension.
    let e = periodic_orbit(&sys, &|_| vec![0.0; 3], two_pi, 1.0, &Default::default()).unwrap_err();
    assert!(e.to_string().contains("3 components"), "{e}");
    // Van der Pol at μ = 0.25 from a guess offset by 5 from its cycle, with period 1 instead
    // of ≈ 6.3 and 3 Newton iterations: no convergence, and the error names μ.
    let one = CycleSettings {
        max_newton_iterations: 3,
        ..Default::default()
    };
    let far = |tau: f64| vec![(two_pi * tau).cos() + 5.0, 0.3 * (two_pi * tau).sin()];
    let e = periodic_orbit(&sys, &far, 1.0, 0.25, &one).unwrap_err();
    assert!(e.to_string().contains("parameter 0.25"), "{e}");
    // No stability verdict when the trivial multiplier is further from 1 than asked (here
    // an impossible 1e-15 against the ~3e-11 measured).
    let strict = CycleSettings {
        trivial_multiplier_tolerance: 1e-15,
        ..Default::default()
    };
    let pt = periodic_orbit(&sys, &guess, two_pi, 1.0, &strict).unwrap();
    assert!(
        matches!(pt.stability, CycleStability::Undetermined { trivial_multiplier_error } if trivial_multiplier_error > 1e-15),
        "{:?}",
        pt.stability
    );
}
