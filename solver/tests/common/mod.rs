//! Analytic test systems shared by the integration tests.
#![allow(dead_code)]

use nalgebra::{SMatrix, SVector};
use solver::{LinearModel, OdeModel};

/// x′ = A x for a fixed matrix.
pub struct Lti<const N: usize> {
    pub a: SMatrix<f64, N, N>,
}

impl<const N: usize> OdeModel<N> for Lti<N> {
    fn rhs(&self, _t: f64, x: &SVector<f64, N>, dx: &mut SVector<f64, N>) {
        *dx = self.a * x;
    }
}

impl<const N: usize> LinearModel<N> for Lti<N> {
    fn state_matrix(&self) -> SMatrix<f64, N, N> {
        self.a
    }
}

/// The damped oscillator x″ + 2ζω x′ + ω² x = 0 with states (x, x′).
#[derive(Clone, Copy)]
pub struct Oscillator {
    pub omega: f64,
    pub zeta: f64,
}

impl Oscillator {
    /// 10 Hz, 10 % damping: close to the gear's torsional mode (ψ rings at ~10–15 Hz).
    pub fn gear_like() -> Self {
        Self {
            omega: 2.0 * std::f64::consts::PI * 10.0,
            zeta: 0.1,
        }
    }

    pub fn matrix(&self) -> SMatrix<f64, 2, 2> {
        SMatrix::<f64, 2, 2>::new(
            0.0,
            1.0,
            -self.omega * self.omega,
            -2.0 * self.zeta * self.omega,
        )
    }

    pub fn model(&self) -> Lti<2> {
        Lti { a: self.matrix() }
    }

    pub fn omega_d(&self) -> f64 {
        self.omega * (1.0 - self.zeta * self.zeta).sqrt()
    }

    /// The analytic solution (x, x′) from x(0) = x0, x′(0) = v0.
    pub fn exact(&self, x0: f64, v0: f64, t: f64) -> SVector<f64, 2> {
        let (s, wd) = (self.zeta * self.omega, self.omega_d());
        let e = (-s * t).exp();
        let (c, sn) = ((wd * t).cos(), (wd * t).sin());
        // x = e^{-st} (x0 cos + (v0 + s x0)/wd sin)
        let b = (v0 + s * x0) / wd;
        let x = e * (x0 * c + b * sn);
        let v = e * (-s * (x0 * c + b * sn) + (-x0 * wd * sn + b * wd * c));
        SVector::<f64, 2>::new(x, v)
    }

    /// Times of the extrema of x for x(0) = 0, x′(0) > 0: x′ ∝ e^{-st}(wd cos − s sin) = 0,
    /// i.e. wd t = arccos ζ + kπ.
    pub fn extremum_time(&self, k: usize) -> f64 {
        (self.zeta.acos() + k as f64 * std::f64::consts::PI) / self.omega_d()
    }
}

/// First-order lag x′ = −x/τ.
pub fn lag(tau: f64) -> Lti<1> {
    Lti {
        a: SMatrix::<f64, 1, 1>::new(-1.0 / tau),
    }
}

/// Companion matrix of s³ + a2 s² + a1 s + a0 (eigenvalues = roots of the polynomial).
pub fn companion3(a2: f64, a1: f64, a0: f64) -> SMatrix<f64, 3, 3> {
    SMatrix::<f64, 3, 3>::new(0.0, 1.0, 0.0, 0.0, 0.0, 1.0, -a0, -a1, -a2)
}

/// Bisection on a continuous function with f(a) f(b) < 0, to 1e-15 s (test oracle for
/// analytic crossing times; independent of the solver's root finders).
pub fn bisect(f: impl Fn(f64) -> f64, mut a: f64, mut b: f64) -> f64 {
    let mut fa = f(a);
    assert!(fa * f(b) < 0.0, "bisect: no sign change");
    while b - a > 1e-15 {
        let m = 0.5 * (a + b);
        let fm = f(m);
        if fm == 0.0 {
            return m;
        }
        if fa * fm < 0.0 {
            b = m;
        } else {
            a = m;
            fa = fm;
        }
    }
    0.5 * (a + b)
}

pub mod gear;
