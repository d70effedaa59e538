//! Specs whose coupled mass-matrix block exceeds the symbolic limit (3 unknowns), so the
//! generated code solves it numerically: a linear chain (A precomputed by LU at
//! construction), a nonlinear chain with a constant mass matrix (inverse precomputed) and a
//! chain whose mass matrix depends on the state (solved at every evaluation). Each is checked
//! against M q̈ = F written by hand in this file.

use model_macros::model;
use nalgebra::{SMatrix, SVector};

use crate::inerter_chain;
use inerter_chain::{InerterChain, InerterChainParams};

model! {
    /// The same chain with a nonlinear spring on x0: V += ½ kn sin²(x0).
    pub struct NonlinearInerterChain;
    params { m = 1.2, b = 0.4, k = 30.0, k0 = 5.0, kn = 7.0 }
    coordinates { x0, x1, x2, x3, x4 }
    mass m on x0; mass m on x1; mass m on x2; mass m on x3; mass m on x4;
    spring k0 on x0; spring k0 on x1; spring k0 on x2; spring k0 on x3; spring k0 on x4;
    spring kn on sin(x0);
    network x0 to x1: spring(k) | inerter(b);
    network x1 to x2: spring(k) | inerter(b);
    network x2 to x3: spring(k) | inerter(b);
    network x3 to x4: spring(k) | inerter(b);
}

model! {
    /// Four masses with inerters between neighbours and T += ½ mu (x0 ẋ0)²: the mass
    /// matrix depends on x0.
    pub struct StateDependentChain;
    params { m = 1.2, b = 0.4, k = 30.0, mu = 0.8 }
    coordinates { x0, x1, x2, x3 }
    mass m on x0; mass m on x1; mass m on x2; mass m on x3;
    mass mu on x0 * x0 / 2;
    spring k on x0; spring k on x1; spring k on x2; spring k on x3;
    inerter b on x1 - x0; inerter b on x2 - x1; inerter b on x3 - x2;
}

/// The chain's mass matrix m I + b L and stiffness matrix k0 I + k L (L the path Laplacian).
fn chain_matrices<const N: usize>(
    m: f64,
    b: f64,
    k: f64,
    k0: f64,
) -> (SMatrix<f64, N, N>, SMatrix<f64, N, N>) {
    let lap = SMatrix::<f64, N, N>::from_fn(|i, j| {
        if i == j {
            (if i > 0 { 1.0 } else { 0.0 }) + (if i + 1 < N { 1.0 } else { 0.0 })
        } else if i.abs_diff(j) == 1 {
            -1.0
        } else {
            0.0
        }
    });
    let eye = SMatrix::<f64, N, N>::identity();
    (eye * m + lap * b, eye * k0 + lap * k)
}

/// Positions come first, then velocities (`x0..x4`, `d_x0..d_x4`).
#[test]
fn linear_chain_state_matrix_is_minus_m_inverse_k() {
    let g = InerterChain::new(InerterChainParams::default()).unwrap();
    assert_eq!(
        &InerterChain::STATE_NAMES[..6],
        ["x0", "x1", "x2", "x3", "x4", "d_x0"]
    );
    let (mm, kk) = chain_matrices::<5>(1.2, 0.4, 30.0, 5.0);
    let want = -(mm.try_inverse().unwrap() * kk);
    let a = g.state_matrix();
    for i in 0..5 {
        for j in 0..5 {
            assert_eq!(a[(i, 5 + j)], if i == j { 1.0 } else { 0.0 });
            assert_eq!(a[(i, j)], 0.0);
            assert_eq!(a[(5 + i, 5 + j)], 0.0);
            // Two different factorisations of a well-conditioned 5×5 matrix.
            assert!(
                (a[(5 + i, j)] - want[(i, j)]).abs() <= 1e-12 * want.abs().max(),
                "({i},{j})"
            );
        }
    }
}

#[test]
fn nonlinear_chain_with_constant_mass_matrix() {
    let g = NonlinearInerterChain::new(NonlinearInerterChainParams::default()).unwrap();
    let (mm, kk) = chain_matrices::<5>(1.2, 0.4, 30.0, 5.0);
    let minv = mm.try_inverse().unwrap();
    let x = SVector::<f64, 10>::from_column_slice(&[
        0.9, -0.2, 0.3, 0.1, -0.4, 0.5, 0.2, -0.1, 0.3, 0.7,
    ]);
    let mut dx = SVector::zeros();
    g.rhs(0.0, &x, &mut dx);
    let q = x.fixed_rows::<5>(0).into_owned();
    // Hand: M q̈ = −K q − kn sin(x0) cos(x0) e0 (from V = ½ kn sin²x0).
    let mut f = -(kk * q);
    f[0] -= 7.0 * x[0].sin() * x[0].cos();
    let acc = minv * f;
    for i in 0..5 {
        assert_eq!(dx[i], x[5 + i]);
        assert!(
            (dx[5 + i] - acc[i]).abs() <= 1e-12 * acc.abs().max(),
            "acc {i}: {} vs {}",
            dx[5 + i],
            acc[i]
        );
    }
    // The Jacobian (central differences for numeric blocks) agrees with the rhs's slope.
    let jac = g.jacobian(0.0, &x);
    let want_00 = -(minv * (kk.column(0) + SVector::<f64, 5>::x() * 7.0 * (2.0 * x[0]).cos()));
    for i in 0..5 {
        // Central differences with h ≈ 1.5e-8: truncation and rounding ~1e-7 relative.
        assert!((jac[(5 + i, 0)] - want_00[i]).abs() <= 1e-6 * want_00.abs().max());
    }
}

#[test]
fn chain_with_state_dependent_mass_matrix() {
    let g = StateDependentChain::new(StateDependentChainParams::default()).unwrap();
    let (m, b, k, mu) = (1.2, 0.4, 30.0, 0.8);
    let x = SVector::<f64, 8>::from_column_slice(&[0.7, -0.2, 0.3, 0.1, 0.5, 0.2, -0.1, 0.3]);
    let mut dx = SVector::zeros();
    g.rhs(0.0, &x, &mut dx);
    // Hand: T = Σ ½ m ẋᵢ² + Σ ½ b (ẋᵢ₊₁ − ẋᵢ)² + ½ mu x0² ẋ0², so
    // d/dt ∂T/∂ẋ0 − ∂T/∂x0 = (M q̈)_0 + mu x0² ẍ0 + mu x0 ẋ0²; M = m I + b L, K = k I.
    let (mut mm, _) = chain_matrices::<4>(m, b, 0.0, 0.0);
    mm[(0, 0)] += mu * x[0] * x[0];
    let q = x.fixed_rows::<4>(0).into_owned();
    let mut f = -(q * k);
    f[0] -= mu * x[0] * x[4] * x[4];
    let acc = mm.try_inverse().unwrap() * f;
    for i in 0..4 {
        assert_eq!(dx[i], x[4 + i]);
        assert!(
            (dx[4 + i] - acc[i]).abs() <= 1e-12 * acc.abs().max(),
            "acc {i}: {} vs {}",
            dx[4 + i],
            acc[i]
        );
    }
    // T is the quadratic form above.
    let v = x.fixed_rows::<4>(4).into_owned();
    let (mm0, _) = chain_matrices::<4>(m, b, 0.0, 0.0);
    let t_want = 0.5 * (v.transpose() * mm0 * v)[0] + 0.5 * mu * (x[0] * x[4]).powi(2);
    assert!((g.kinetic_energy(&x) - t_want).abs() <= 1e-14 * t_want);
}
