//! Nonlinear models through `model!` and through the run-time derivation: a pendulum and a
//! Duffing oscillator against their closed-form periods (complete elliptic integrals) and a
//! long-run energy balance integrated by DP5; the generated exact Jacobians ∂f/∂x and ∂f/∂p
//! against central differences of the generated rhs for models using every function of the
//! spec language; the same spec files derived at run time against `model!` to 1e-12.

use model_macros::model;
use nalgebra::{SMatrix, SVector};
use solver::{DenseOutput, Dp5Settings, integrate_dp5};

model! {
    /// A point mass on a massless rod, its position written as Cartesian coordinate
    /// expressions of the angle; gravity as the generalised force −m g l sin θ.
    pub struct Pendulum;
    params { m = 0.7 [kg] positive, l = 1.3 [m] positive, g = 9.81 [m/s^2] positive }
    coordinates { theta }
    mass m on l * sin(theta);
    mass m on l * cos(theta);
    force -m * g * l * sin(theta) on theta;
}

model! {
    /// The same pendulum as a rotational inertia.
    pub struct InertiaPendulum;
    params { m = 0.7 [kg] positive, l = 1.3 [m] positive, g = 9.81 [m/s^2] positive }
    coordinates { theta }
    inertia m * l^2 on theta;
    force -m * g * l * sin(theta) on theta;
}

model! {
    /// The undamped hardening Duffing oscillator m x″ + k x + k₃ x³ = 0, its cubic force
    /// from a spring on x²: V = ½ k x² + ¼ k₃ x⁴.
    pub struct Duffing;
    params { m = 1.3 [kg] positive, k = 2.0 [N/m], k3 = 5.0 [N/m^3] }
    coordinates { x }
    mass m on x;
    spring k on x;
    spring k3 / 2 on x^2;
}

model! {
    pub struct EveryFunction;
    include "tests/specs/every_function.shimmy" {}
}

model! {
    pub struct CoupledChain;
    include "tests/specs/coupled_chain.shimmy" {}
}

model! {
    pub struct ConstantChain;
    include "tests/specs/constant_chain.shimmy" {}
}

/// The complete elliptic integral of the first kind K(m) (parameter m = k²) by the
/// arithmetic-geometric mean: K = π / (2 AGM(1, √(1 − m))), converged to rounding.
fn elliptic_k(m: f64) -> f64 {
    let (mut a, mut b) = (1.0f64, (1.0 - m).sqrt());
    for _ in 0..40 {
        let (an, bn) = ((a + b) / 2.0, (a * b).sqrt());
        a = an;
        b = bn;
        if (a - b).abs() <= 1e-16 * a {
            break;
        }
    }
    std::f64::consts::PI / (2.0 * a)
}

/// The mean period of state 0 from its zero crossings on the dense output: each crossing
/// found by bisection to 1e-14 s, the period 2 (t_last − t_first) / (crossings − 1).
fn period<const N: usize>(traj: &impl DenseOutput<N>, t_end: f64, grid: f64) -> f64 {
    let f = |t: f64| traj.state(t).unwrap()[0];
    let mut crossings = Vec::new();
    let mut t = 0.0;
    while t + grid <= t_end {
        let (mut a, mut b) = (t, t + grid);
        if f(a).signum() != f(b).signum() {
            for _ in 0..200 {
                let c = 0.5 * (a + b);
                if f(a).signum() == f(c).signum() {
                    a = c;
                } else {
                    b = c;
                }
                if b - a < 1e-14 {
                    break;
                }
            }
            crossings.push(0.5 * (a + b));
        }
        t += grid;
    }
    assert!(crossings.len() > 10, "{} crossings", crossings.len());
    2.0 * (crossings[crossings.len() - 1] - crossings[0]) / (crossings.len() - 1) as f64
}

#[test]
fn pendulum_periods_match_the_closed_forms() {
    let p = PendulumParams::default();
    let model = Pendulum::new(p).unwrap();
    let t0 = 2.0 * std::f64::consts::PI * (p.l / p.g).sqrt();
    let settings = Dp5Settings::with_tolerances(1e-12, 1e-14).unwrap();
    // Small amplitude: the linear period 2π √(l/g); the amplitude correction is
    // θ₀²/16 = 6.3e-8 relative at θ₀ = 1e-3, so 2e-7 bounds it with room for the
    // integration (rtol 1e-12) and the crossing bisection (1e-14 s).
    let x0 = SVector::<f64, 2>::new(1e-3, 0.0);
    let traj = integrate_dp5(&model, 0.0, &x0, 40.0 * t0, &settings).unwrap();
    let small = period(&traj, 40.0 * t0, t0 / 40.0);
    assert!(
        ((small - t0) / t0).abs() < 2e-7,
        "small-angle period {small} against 2π√(l/g) = {t0}"
    );
    // Large amplitude θ₀ = 2 rad: T = 4 √(l/g) K(sin²(θ₀/2)). The dense output's error at
    // rtol 1e-12 moves each crossing by far less than 1e-9 of a period; 1e-9 relative.
    for x0 in [
        SVector::<f64, 2>::new(2.0, 0.0),
        SVector::<f64, 2>::new(-0.7, 0.0),
    ] {
        let exact = 4.0 * (p.l / p.g).sqrt() * elliptic_k((x0[0] / 2.0).sin().powi(2));
        let traj = integrate_dp5(&model, 0.0, &x0, 30.0 * exact, &settings).unwrap();
        let got = period(&traj, 30.0 * exact, exact / 40.0);
        assert!(
            ((got - exact) / exact).abs() < 1e-9,
            "θ₀ = {}: period {got} against the elliptic closed form {exact}",
            x0[0]
        );
    }
}

#[test]
fn pendulum_conserves_energy_over_a_long_run() {
    let p = PendulumParams::default();
    let model = Pendulum::new(p).unwrap();
    let inertia = InertiaPendulum::new(InertiaPendulumParams {
        m: p.m,
        l: p.l,
        g: p.g,
    })
    .unwrap();
    // Energy written by hand: ½ m l² ω² − m g l cos θ.
    let energy =
        |x: &SVector<f64, 2>| 0.5 * p.m * p.l * p.l * x[1] * x[1] - p.m * p.g * p.l * x[0].cos();
    let x0 = SVector::<f64, 2>::new(2.5, 0.3);
    let rtol = 1e-10;
    let settings = Dp5Settings::with_tolerances(rtol, 1e-12).unwrap();
    let t_end = 200.0 * 2.0 * std::f64::consts::PI * (p.l / p.g).sqrt();
    let traj = integrate_dp5(&model, 0.0, &x0, t_end, &settings).unwrap();
    let e0 = energy(&x0);
    let scale = p.m * p.g * p.l;
    // DP5 is not symplectic: each accepted step's error is held below rtol (relative to the
    // state, whose size here is O(1)), and the energy error grows at most by that much times
    // the energy's Lipschitz constant (≈ m g l) per step. So steps × rtol × m g l bounds it.
    let steps = traj.stats().accepted_steps as f64;
    let bound = steps * rtol * scale;
    let mut worst = 0.0f64;
    for s in traj.segments() {
        let x = s.state(s.t1());
        worst = worst.max((energy(&x) - e0).abs());
        // The generated kinetic energy is ½ m l² ω² (sin² + cos² of the coordinate
        // expressions): equal to the hand-written one to rounding.
        let t_gen = model.kinetic_energy(&x);
        assert!((t_gen - 0.5 * p.m * p.l * p.l * x[1] * x[1]).abs() <= 1e-12 * scale);
    }
    assert!(
        worst <= bound,
        "energy drift {worst} over {steps} steps exceeds {bound}"
    );
    // Both specs give the same right-hand side (to rounding).
    let (mut f1, mut f2) = (SVector::<f64, 2>::zeros(), SVector::<f64, 2>::zeros());
    for th in [-2.0, -0.3, 0.0, 0.4, 1.7, 3.0] {
        let x = SVector::<f64, 2>::new(th, 0.9);
        model.rhs(0.0, &x, &mut f1);
        inertia.rhs(0.0, &x, &mut f2);
        assert!(
            (f1 - f2).norm() <= 1e-14 * (1.0 + f2.norm()),
            "{f1} vs {f2}"
        );
    }
}

#[test]
fn duffing_matches_its_elliptic_period_and_conserves_energy() {
    let p = DuffingParams::default();
    let model = Duffing::new(p).unwrap();
    let energy = |x: &SVector<f64, 2>| {
        0.5 * p.m * x[1] * x[1] + 0.5 * p.k * x[0] * x[0] + 0.25 * p.k3 * x[0].powi(4)
    };
    for amp in [0.2, 1.5] {
        // x = A cn(Ω t | μ) with α = k/m, β = k₃/m, Ω² = α + β A², μ = β A² / (2 Ω²):
        // the period is 4 K(μ) / Ω.
        let (alpha, beta) = (p.k / p.m, p.k3 / p.m);
        let omega = (alpha + beta * amp * amp).sqrt();
        let mu = beta * amp * amp / (2.0 * omega * omega);
        let exact = 4.0 * elliptic_k(mu) / omega;
        let x0 = SVector::<f64, 2>::new(amp, 0.0);
        let rtol = 1e-11;
        let settings = Dp5Settings::with_tolerances(rtol, 1e-13).unwrap();
        let traj = integrate_dp5(&model, 0.0, &x0, 100.0 * exact, &settings).unwrap();
        let got = period(&traj, 100.0 * exact, exact / 40.0);
        // As for the pendulum: crossings from the rtol-1e-11 dense output, 1e-9 relative.
        assert!(
            ((got - exact) / exact).abs() < 1e-9,
            "A = {amp}: period {got} against 4K(μ)/Ω = {exact}"
        );
        // Energy: the per-step bound as for the pendulum, with the energy's Lipschitz
        // constant over the orbit max(|k x + k₃ x³|, m |v|) taken as the scale.
        let e0 = energy(&x0);
        let scale = (p.k * amp + p.k3 * amp.powi(3)).max(p.m * (2.0 * e0 / p.m).sqrt());
        let bound = traj.stats().accepted_steps as f64 * rtol * scale;
        let worst = traj
            .segments()
            .iter()
            .map(|s| (energy(&s.state(s.t1())) - e0).abs())
            .fold(0.0, f64::max);
        assert!(worst <= bound, "A = {amp}: energy drift {worst} > {bound}");
        // The generated energies are the hand-written ones.
        let x = traj.final_state();
        let e_gen = model.kinetic_energy(&x) + model.potential_energy(&x);
        assert!((e_gen - energy(&x)).abs() <= 1e-13 * e0);
    }
}

/// Central differences of `f` at `x` by each state: h = 1e-6 max(1, |xⱼ|). Their error is
/// h² |f‴| / 6 + ε |f| / h ≈ 1e-12 + 2e-10 for these O(1)-scaled models, so 1e-7 (1 + |J|)
/// is a bound with a wide margin that a wrong derivative (an O(1) error) cannot meet.
fn check_jacobian<const N: usize>(
    what: &str,
    f: &dyn Fn(&SVector<f64, N>) -> SVector<f64, N>,
    jac: &SMatrix<f64, N, N>,
    x: &SVector<f64, N>,
) {
    for j in 0..N {
        let h = 1e-6 * x[j].abs().max(1.0);
        let (mut xp, mut xm) = (*x, *x);
        xp[j] += h;
        xm[j] -= h;
        let col = (f(&xp) - f(&xm)) / (2.0 * h);
        for i in 0..N {
            let (want, got) = (col[i], jac[(i, j)]);
            assert!(
                (want - got).abs() <= 1e-7 * (1.0 + want.abs()),
                "{what}: ∂f{i}/∂x{j} = {got}, central difference {want} at {x}"
            );
        }
    }
}

/// States away from every kink (|x| ≠ g, ẋ ≠ 0, ẏ ≠ 0, x ≠ y, x ≠ y/2) by far more than
/// the difference step.
fn every_function_points() -> Vec<SVector<f64, 5>> {
    // Order: x, y, d_x, d_y, alpha (asserted below).
    vec![
        SVector::from_column_slice(&[0.3, -0.2, 0.4, -0.5, 0.05]),
        SVector::from_column_slice(&[-0.7, 0.9, -0.02, 0.3, -0.1]),
        SVector::from_column_slice(&[0.02, 0.5, 1.5, 0.01, 0.3]),
        SVector::from_column_slice(&[1.1, 0.0, -0.3, -1.2, 0.0]),
    ]
}

#[test]
fn every_function_jacobians_are_exact() {
    assert_eq!(
        EveryFunction::STATE_NAMES,
        ["x", "y", "d_x", "d_y", "alpha"]
    );
    let params = EveryFunctionParams::default();
    let model = EveryFunction::new(params).unwrap();
    let f = |x: &SVector<f64, 5>| {
        let mut dx = SVector::zeros();
        model.rhs(0.0, x, &mut dx);
        dx
    };
    for x in every_function_points() {
        check_jacobian("EveryFunction", &f, &model.jacobian(0.0, &x), &x);
        // ∂f/∂p against central differences in each parameter (step as for the states).
        let dp = model.param_jacobian(0.0, &x);
        for (k, name) in EveryFunctionParams::PARAM_NAMES.iter().enumerate() {
            let v = params.get(name).unwrap();
            let h = 1e-6 * v.abs().max(1.0);
            let at = |v: f64| {
                let mut p = params;
                p.set(name, v).unwrap();
                let mut dx = SVector::zeros();
                EveryFunction::new(p).unwrap().rhs(0.0, &x, &mut dx);
                dx
            };
            let col = (at(v + h) - at(v - h)) / (2.0 * h);
            for i in 0..5 {
                assert!(
                    (col[i] - dp[(i, k)]).abs() <= 1e-7 * (1.0 + col[i].abs()),
                    "∂f{i}/∂{name} = {}, central difference {} at {x}",
                    dp[(i, k)],
                    col[i]
                );
            }
        }
    }
}

#[test]
fn numeric_block_jacobians_are_exact() {
    let chain = CoupledChain::new(CoupledChainParams::default()).unwrap();
    let constant = ConstantChain::new(ConstantChainParams::default()).unwrap();
    let points = [
        [0.2, -0.3, 0.1, -0.1, 0.5, -0.4, 0.3, 0.2],
        [-0.5, 0.4, -0.2, 0.6, -0.1, 0.7, -0.3, -0.6],
        [1.0, 0.05, 0.3, -0.8, 0.2, 0.1, -0.5, 0.04],
    ];
    for p in points {
        let x = SVector::<f64, 8>::from_column_slice(&p);
        let f = |x: &SVector<f64, 8>| {
            let mut dx = SVector::zeros();
            chain.rhs(0.0, x, &mut dx);
            dx
        };
        check_jacobian("CoupledChain", &f, &chain.jacobian(0.0, &x), &x);
        let g = |x: &SVector<f64, 8>| {
            let mut dx = SVector::zeros();
            constant.rhs(0.0, x, &mut dx);
            dx
        };
        check_jacobian("ConstantChain", &g, &constant.jacobian(0.0, &x), &x);
        // ∂f/∂p of the state-dependent block: ∂z/∂p = J⁻¹(∂r/∂p − ∂J/∂p z).
        let params = CoupledChainParams::default();
        let dp = chain.param_jacobian(0.0, &x);
        for (k, name) in CoupledChainParams::PARAM_NAMES.iter().enumerate() {
            let v = params.get(name).unwrap();
            let h = 1e-6 * v.abs().max(1.0);
            let at = |v: f64| {
                let mut q = params;
                q.set(name, v).unwrap();
                let mut dx = SVector::zeros();
                CoupledChain::new(q).unwrap().rhs(0.0, &x, &mut dx);
                dx
            };
            let col = (at(v + h) - at(v - h)) / (2.0 * h);
            for i in 0..8 {
                assert!(
                    (col[i] - dp[(i, k)]).abs() <= 1e-7 * (1.0 + col[i].abs()),
                    "∂f{i}/∂{name} = {}, central difference {}",
                    dp[(i, k)],
                    col[i]
                );
            }
        }
    }
}

/// The relative agreement of two numbers, with an absolute floor of 1 (so that values near
/// zero are compared absolutely).
fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * a.abs().max(b.abs()).max(1.0)
}

/// A model's f, ∂f/∂x and ∂f/∂p at one state.
type Evaluated<const N: usize, const P: usize> =
    (SVector<f64, N>, SMatrix<f64, N, N>, SMatrix<f64, N, P>);

/// The spec file derived at run time (text → `Reduced`, interpreted) against the same file
/// through `model!` (compiled): rhs, ∂f/∂x and ∂f/∂p to 1e-12. The two evaluate the same
/// expressions in different association orders (precomputed coefficients, shared
/// subexpressions), so they agree to a few roundings, far inside 1e-12.
fn runtime_agrees<const N: usize, const P: usize>(
    file: &str,
    defaults: &[f64],
    points: &[SVector<f64, N>],
    generated: &dyn Fn(&SVector<f64, N>) -> Evaluated<N, P>,
) {
    let path = format!("{}/tests/specs/{file}", env!("CARGO_MANIFEST_DIR"));
    let (parsed, red) = model_syntax::derive_file(std::path::Path::new(&path)).unwrap();
    assert!(!red.is_linear());
    assert_eq!(parsed.defaults(), defaults);
    let jx = red.state_jacobian();
    let jp = red.param_jacobian();
    for x in points {
        let (f, j, dp) = generated(x);
        let rf = red.rhs_at(defaults, 0.0, x.as_slice()).unwrap();
        let rj = red
            .eval_rate_derivative(&jx, defaults, 0.0, x.as_slice())
            .unwrap();
        let rp = red
            .eval_rate_derivative(&jp, defaults, 0.0, x.as_slice())
            .unwrap();
        for i in 0..N {
            assert!(
                close(rf[i], f[i], 1e-12),
                "{file}: f{i} {} vs {}",
                rf[i],
                f[i]
            );
            for k in 0..N {
                assert!(close(rj[i][k], j[(i, k)], 1e-12), "{file}: J{i}{k}");
            }
            for k in 0..P {
                assert!(close(rp[i][k], dp[(i, k)], 1e-12), "{file}: dp{i}{k}");
            }
        }
    }
}

#[test]
fn spec_files_derived_at_run_time_agree_with_model() {
    let p = EveryFunctionParams::default();
    let m = EveryFunction::new(p).unwrap();
    let defaults: Vec<f64> = EveryFunctionParams::PARAM_NAMES
        .iter()
        .map(|n| p.get(n).unwrap())
        .collect();
    runtime_agrees::<5, 7>(
        "every_function.shimmy",
        &defaults,
        &every_function_points(),
        &|x| {
            let mut f = SVector::zeros();
            m.rhs(0.0, x, &mut f);
            (f, m.jacobian(0.0, x), m.param_jacobian(0.0, x))
        },
    );
    let p = CoupledChainParams::default();
    let m = CoupledChain::new(p).unwrap();
    let defaults: Vec<f64> = CoupledChainParams::PARAM_NAMES
        .iter()
        .map(|n| p.get(n).unwrap())
        .collect();
    let points = [SVector::<f64, 8>::from_column_slice(&[
        0.2, -0.3, 0.1, -0.1, 0.5, -0.4, 0.3, 0.2,
    ])];
    runtime_agrees::<8, 7>("coupled_chain.shimmy", &defaults, &points, &|x| {
        let mut f = SVector::zeros();
        m.rhs(0.0, x, &mut f);
        (f, m.jacobian(0.0, x), m.param_jacobian(0.0, x))
    });
}

model! {
    pub struct Somieski;
    include "tests/specs/somieski.shimmy" {}
}

/// The Somieski-type gear written by hand, independently of the spec: ψ̈ = (−k ψ − c ψ̇
/// − e F(α)) / I, λ̇ = V sin ψ + (e − a) ψ̇ cos ψ − (V/σ) λ cos ψ, α = atan(λ/σ),
/// F = C_Fα α_s tanh(α/α_s).
struct HandSomieski(SomieskiParams);

impl solver::OdeModel<3> for HandSomieski {
    fn rhs(&self, _t: f64, x: &SVector<f64, 3>, dx: &mut SVector<f64, 3>) {
        let p = &self.0;
        let (psi, w, lam) = (x[0], x[1], x[2]);
        let alpha = (lam / p.sigma).atan();
        let force = p.C_Fa * p.alpha_s * (alpha / p.alpha_s).tanh();
        dx[0] = w;
        dx[1] = (-p.k_psi * psi - p.c_psi * w - p.e * force) / p.I_z;
        dx[2] = p.V * psi.sin() + (p.e - p.a) * w * psi.cos() - p.V / p.sigma * lam * psi.cos();
    }
}

#[test]
fn a_hand_written_tyre_rate_law_simulates_as_the_hand_rhs() {
    use solver::OdeModel as _;
    assert_eq!(Somieski::STATE_NAMES, ["psi", "d_psi", "lam"]);
    let p = SomieskiParams::default();
    let model = Somieski::new(p).unwrap();
    let hand = HandSomieski(p);
    let path = format!("{}/tests/specs/somieski.shimmy", env!("CARGO_MANIFEST_DIR"));
    let (parsed, red) = model_syntax::derive_file(std::path::Path::new(&path)).unwrap();
    let base = parsed.defaults();
    // Pointwise: the same arithmetic up to association, 1e-13 relative.
    for x in [[0.05, 0.0, 0.0], [-0.1, 3.0, 0.01], [0.3, -20.0, -0.05]] {
        let x = SVector::<f64, 3>::from_column_slice(&x);
        let (mut f, mut g) = (SVector::zeros(), SVector::zeros());
        model.rhs(0.0, &x, &mut f);
        hand.rhs(0.0, &x, &mut g);
        let r = red.rhs_at(&base, 0.0, x.as_slice()).unwrap();
        for i in 0..3 {
            assert!(
                close(f[i], g[i], 1e-13),
                "generated f{i} {} vs hand {}",
                f[i],
                g[i]
            );
            assert!(
                close(r[i], g[i], 1e-13),
                "run-time f{i} {} vs hand {}",
                r[i],
                g[i]
            );
        }
        let fx = |x: &SVector<f64, 3>| {
            let mut dx = SVector::zeros();
            model.rhs(0.0, x, &mut dx);
            dx
        };
        check_jacobian("Somieski", &fx, &model.jacobian(0.0, &x), &x);
    }
    // Simulated: 0.5 s from the spec's initial state, DP5 at rtol 1e-10. Each run is within
    // its global error of the true solution (steps × rtol × |x| ≲ 1e-7 of the state's
    // scale here); the two runs agree far inside 1e-6 of it.
    let settings = Dp5Settings::with_tolerances(1e-10, 1e-12).unwrap();
    let x0 = model.initial_state();
    let a = integrate_dp5(&model, 0.0, &x0, 0.5, &settings).unwrap();
    let b = integrate_dp5(&hand, 0.0, &x0, 0.5, &settings).unwrap();
    let times: Vec<f64> = (1..=50).map(|k| 0.01 * k as f64).collect();
    // Each state's scale: its largest magnitude over the run.
    let mut scale = SVector::<f64, 3>::zeros();
    for &t in &times {
        scale = scale.zip_map(&b.state(t).unwrap(), |s, x| s.max(x.abs()));
    }
    assert!(scale.iter().all(|s| *s > 0.0));
    for &t in &times {
        let (xa, xb) = (a.state(t).unwrap(), b.state(t).unwrap());
        for i in 0..3 {
            assert!(
                (xa[i] - xb[i]).abs() <= 1e-6 * scale[i],
                "t = {t}: state {i} {} vs hand {}",
                xa[i],
                xb[i]
            );
        }
    }
}
