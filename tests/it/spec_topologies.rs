//! Topologies declared only here, each checked against equations derived by hand in this
//! file (Newton's second law at every node, written out below in comments), and energy
//! conservation of conservative specs.

use model_macros::model;
use nalgebra::{SMatrix, SVector};
use solver::{OdeModel, StateNames};

model! {
    /// A mass on a spring in parallel with (a damper in series with an inerter):
    /// x —[k ∥ (c + b)]— ground, the node y between damper and inerter.
    pub struct SpringParDamperInerter;
    params { m = 2.0 [kg] positive, k = 50.0 [N/m], c = 3.0 [N s/m], b = 0.7 [kg] positive }
    coordinates { x }
    mass m on x;
    network x to ground: spring(k) | damper(c) + node(y) + inerter(b);
}

model! {
    /// The same with the inerter first: x —[k ∥ (b + c)]— ground.
    pub struct SpringParInerterDamper;
    params { m = 2.0, k = 50.0, c = 3.0, b = 0.7 }
    coordinates { x }
    mass m on x;
    network x to ground: spring(k) | inerter(b) + node(y) + damper(c);
}

model! {
    /// A mass on a spring in series with a damper (a Maxwell element), node auto-named.
    pub struct Maxwell;
    params { m = 2.0, k = 50.0, c = 3.0 }
    coordinates { x }
    mass m on x;
    network x to ground: spring(k) + damper(c);
}

model! {
    /// Two springs in series: the massless, undamped node between them is eliminated.
    pub struct SeriesSprings;
    params { m = 2.0, k1 = 50.0, k2 = 30.0 }
    coordinates { x }
    mass m on x;
    network x to ground: spring(k1) + spring(k2);
}

model! {
    /// Conservative: two masses, springs, an inerter between them, an inerter-spring
    /// branch to ground (its node has inertia through the inerter).
    pub struct Conservative;
    params { m1 = 1.5, m2 = 0.8, k1 = 40.0, k2 = 25.0, k3 = 10.0, b = 0.3, b2 = 0.2 }
    coordinates { x1, x2 }
    mass m1 on x1;
    mass m2 on x2;
    spring k1 on x1;
    spring k2 on x2 - x1;
    inerter b on x2 - x1;
    network x2 to ground: inerter(b2) + spring(k3);
    initial { x1 = 0.1, d_x2 = -0.5 }
}

model! {
    /// Nonlinear and conservative: V = ½ k sin²(q) + ½ k2 q⁴ / 2 through nonlinear springs.
    pub struct NonlinearSpring;
    params { m = 1.0, k = 9.0, k2 = 2.0 }
    coordinates { q }
    mass m on q;
    spring k on sin(q);
    spring k2 on q^2 / sqrt(2);
    initial { q = 1.2 }
}

model! {
    /// A pendulum written with Cartesian inertia and a gravity force: θ̈ = −(g/l) sin θ.
    pub struct Pendulum;
    params { m = 1.3, l = 0.7, g = 9.81 }
    coordinates { th }
    mass m on l * sin(th);
    mass m on l * cos(th);
    force -m * g * l * sin(th) on th;
}

model! {
    /// A damped oscillator driven by F0 cos(w t): time enters the generated rhs.
    pub struct Forced;
    params { m = 2.0, k = 8.0, c = 0.3, F0 = 1.5, w = 3.0 }
    coordinates { x }
    mass m on x;
    spring k on x;
    damper c on x;
    force F0 * cos(w * t) on x;
}

fn state_index<M: StateNames>(m: &M, n: &str) -> usize {
    m.state_index(n).unwrap_or_else(|| panic!("no state {n}"))
}

/// Checks A[row, col] == want for every listed entry and zero elsewhere. The entries are
/// short products and quotients of the parameters: 1e-14 relative covers rounding.
fn check_matrix<const N: usize, M: StateNames>(
    m: &M,
    a: &SMatrix<f64, N, N>,
    want: &[(&str, &str, f64)],
) {
    let names = m.state_names();
    for (i, ni) in names.iter().enumerate() {
        for (j, nj) in names.iter().enumerate() {
            let w = want
                .iter()
                .find(|(r, c, _)| r == ni && c == nj)
                .map_or(0.0, |e| e.2);
            assert!(
                (a[(i, j)] - w).abs() <= 1e-14 * w.abs().max(1.0),
                "A[{ni}, {nj}] = {} want {w}",
                a[(i, j)]
            );
        }
    }
}

#[test]
fn spring_parallel_damper_series_inerter() {
    // Hand: node y between damper and inerter, inerter to ground.
    //   m ẍ = −k x − c (ẋ − ẏ)        (mass)
    //   b ÿ = c (ẋ − ẏ)               (node: inerter force balances the damper)
    let (m, k, c, b) = (2.0, 50.0, 3.0, 0.7);
    let g = SpringParDamperInerter::new(SpringParDamperInerterParams::default()).unwrap();
    assert_eq!(
        SpringParDamperInerter::STATE_NAMES,
        ["x", "y", "d_x", "d_y"]
    );
    check_matrix(
        &g,
        &g.state_matrix(),
        &[
            ("x", "d_x", 1.0),
            ("y", "d_y", 1.0),
            ("d_x", "x", -k / m),
            ("d_x", "d_x", -c / m),
            ("d_x", "d_y", c / m),
            ("d_y", "d_x", c / b),
            ("d_y", "d_y", -c / b),
        ],
    );
}

#[test]
fn spring_parallel_inerter_series_damper() {
    // Hand: inerter between x and y, damper from y to ground.
    //   (m + b) ẍ − b ÿ + k x = 0,   −b ẍ + b ÿ + c ẏ = 0
    // Adding: m ẍ = −k x − c ẏ; then ÿ = ẍ − (c/b) ẏ.
    let (m, k, c, b) = (2.0, 50.0, 3.0, 0.7);
    let g = SpringParInerterDamper::new(SpringParInerterDamperParams::default()).unwrap();
    check_matrix(
        &g,
        &g.state_matrix(),
        &[
            ("x", "d_x", 1.0),
            ("y", "d_y", 1.0),
            ("d_x", "x", -k / m),
            ("d_x", "d_y", -c / m),
            ("d_y", "x", -k / m),
            ("d_y", "d_y", -c / m - c / b),
        ],
    );
}

#[test]
fn spring_series_damper() {
    // Hand: node n between spring and damper (massless, damped: first order).
    //   m ẍ = −k (x − n),   c ṅ = k (x − n)
    let (m, k, c) = (2.0, 50.0, 3.0);
    let g = Maxwell::new(MaxwellParams::default()).unwrap();
    assert_eq!(Maxwell::STATE_NAMES, ["x", "d_x", "node1"]);
    check_matrix(
        &g,
        &g.state_matrix(),
        &[
            ("x", "d_x", 1.0),
            ("d_x", "x", -k / m),
            ("d_x", "node1", k / m),
            ("node1", "x", k / c),
            ("node1", "node1", -k / c),
        ],
    );
}

#[test]
fn series_springs_are_eliminated() {
    // Hand: k_eff = k1 k2 / (k1 + k2); m ẍ = −k_eff x; the node is not a state.
    let (m, k1, k2) = (2.0, 50.0, 30.0);
    let g = SeriesSprings::new(SeriesSpringsParams::default()).unwrap();
    assert_eq!(SeriesSprings::STATE_NAMES, ["x", "d_x"]);
    check_matrix(
        &g,
        &g.state_matrix(),
        &[("x", "d_x", 1.0), ("d_x", "x", -k1 * k2 / (k1 + k2) / m)],
    );
    // Its potential energy is that of the effective spring: ½ k_eff x².
    let x = SVector::<f64, 2>::new(0.3, 0.0);
    let want = 0.5 * k1 * k2 / (k1 + k2) * 0.09;
    assert!((g.potential_energy(&x) - want).abs() < 1e-14 * want);
}

#[test]
fn conservative_linear_spec_conserves_energy_exactly_propagated() {
    let g = Conservative::new(ConservativeParams::default()).unwrap();
    let a = g.state_matrix();
    let x0 = g.initial_state();
    assert_eq!(x0[state_index(&g, "x1")], 0.1);
    assert_eq!(x0[state_index(&g, "d_x2")], -0.5);
    let e0 = g.kinetic_energy(&x0) + g.potential_energy(&x0);
    assert!(e0 > 0.0);
    for step in 1..=200 {
        let t = 0.05 * step as f64;
        let x = (a * t).exp() * x0;
        let e = g.kinetic_energy(&x) + g.potential_energy(&x);
        // The matrix exponential is accurate to ~1e-13 here; 1e-9 is the required bound.
        assert!((e - e0).abs() <= 1e-9 * e0, "t = {t}: E = {e}, E0 = {e0}");
    }
}

fn rk4<const N: usize, M: OdeModel<N>>(m: &M, x: &SVector<f64, N>, h: f64) -> SVector<f64, N> {
    let mut k1 = SVector::zeros();
    let mut k2 = SVector::zeros();
    let mut k3 = SVector::zeros();
    let mut k4 = SVector::zeros();
    m.rhs(0.0, x, &mut k1);
    m.rhs(0.0, &(x + k1 * (h / 2.0)), &mut k2);
    m.rhs(0.0, &(x + k2 * (h / 2.0)), &mut k3);
    m.rhs(0.0, &(x + k3 * h), &mut k4);
    x + (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0)
}

#[test]
fn conservative_nonlinear_spec_conserves_energy_under_fine_rk4() {
    let g = NonlinearSpring::new(NonlinearSpringParams::default()).unwrap();
    let mut x = g.initial_state();
    let e0 = g.kinetic_energy(&x) + g.potential_energy(&x);
    // V = ½ k sin²q + ½ k2 (q²/√2)² = ½ k sin²q + ¼ k2 q⁴ at q = 1.2, q̇ = 0.
    let want = 0.5 * 9.0 * 1.2f64.sin().powi(2) + 0.25 * 2.0 * 1.2f64.powi(4);
    assert!((e0 - want).abs() < 1e-14 * want);
    let h = 1e-3;
    for _ in 0..10_000 {
        x = rk4(&g, &x, h);
    }
    let e = g.kinetic_energy(&x) + g.potential_energy(&x);
    // RK4's energy drift is O(h⁴) per unit time: about 1e-12 here, well inside 1e-9.
    assert!((e - e0).abs() <= 1e-9 * e0, "E = {e}, E0 = {e0}");
}

#[test]
fn pendulum_from_cartesian_inertia() {
    let (l, g0) = (0.7, 9.81);
    let p = Pendulum::new(PendulumParams::default()).unwrap();
    for th in [-2.0, -0.3, 0.0, 0.5, 1.7] {
        let x = SVector::<f64, 2>::new(th, 0.4);
        let mut dx = SVector::zeros();
        p.rhs(0.0, &x, &mut dx);
        // Hand: m l² θ̈ = −m g l sin θ (sin² + cos² = 1 in the inertia).
        let want = -(g0 / l) * f64::sin(th);
        assert_eq!(dx[0], 0.4);
        assert!(
            (dx[1] - want).abs() < 1e-13 * (1.0 + want.abs()),
            "θ = {th}: {} vs {want}",
            dx[1]
        );
        // The exact Jacobian: ∂θ̈/∂θ = −(g/l) cos θ.
        let jac = p.jacobian(0.0, &x);
        assert!((jac[(1, 0)] + (g0 / l) * th.cos()).abs() < 1e-12);
        assert_eq!(jac[(0, 1)], 1.0);
    }
}

#[test]
fn time_dependent_force() {
    let (m, k, c, f0, w) = (2.0, 8.0, 0.3, 1.5, 3.0);
    let g = Forced::new(ForcedParams::default()).unwrap();
    for t in [0.0, 0.4, 2.5] {
        let x = SVector::<f64, 2>::new(0.2, -0.7);
        let mut dx = SVector::zeros();
        g.rhs(t, &x, &mut dx);
        // Hand: m ẍ = −k x − c ẋ + F0 cos(w t).
        let want = (-k * x[0] - c * x[1] + f0 * (w * t).cos()) / m;
        assert_eq!(dx[0], x[1]);
        assert!((dx[1] - want).abs() < 1e-14 * (1.0 + want.abs()), "t = {t}");
    }
}
