//! A private hand-written copy of the Fokker 100 gear (docs/model.md equations 6–10, default
//! spring ∥ damper device) at the starting-point parameters, for tests and benches only.
//!
//! States: x = [ψ, η, φ, ψ′, η′, φ′, α, ε].

use nalgebra::{SMatrix, SVector};

/// Index of ψ.
pub const PSI: usize = 0;
/// Index of α.
pub const ALPHA: usize = 6;

/// The starting-point parameters of docs/model.md (full precision from data/starting-point.json).
#[derive(Clone, Copy, Debug)]
pub struct Gear {
    pub i_psi: f64,
    pub m1: f64,
    pub e: f64,
    pub s: f64,
    pub f_a: f64,
    pub f_a1: f64,
    pub i_phi: f64,
    pub m_f: f64,
    pub i_yb: f64,
    pub r: f64,
    pub c_fa: f64,
    pub c_ma: f64,
    pub sigma: f64,
    pub a: f64,
    pub c_psi: f64,
    pub c_phi: f64,
    pub k_v: f64,
    pub k_psi: f64,
    pub k_phi: f64,
    pub tau1: f64,
    pub zeta_n: f64,
    pub v: f64,
    pub k: f64,
    pub c: f64,
}

impl Default for Gear {
    fn default() -> Self {
        Self {
            i_psi: 72.2315939306741,
            m1: 576.5521712695502,
            e: 0.02874251606728535,
            s: 0.642528634834501,
            f_a: 1.0,
            f_a1: 1.4591492732145386,
            i_phi: 47.00753974592669,
            m_f: 312.0948735740018,
            i_yb: 11.16082918724466,
            r: 0.4355591430560425,
            c_fa: 2202852.925700785,
            c_ma: 10455.297663074214,
            sigma: 0.3732179389176278,
            a: 0.16414752532582938,
            c_psi: 1.06e3,
            c_phi: 540.0,
            k_v: 8.64e5,
            k_psi: 6.45e5,
            k_phi: 2.15e6,
            tau1: 72.0,
            zeta_n: 0.05,
            v: 50.0,
            k: 1.85e5,
            c: 7.40e3,
        }
    }
}

impl Gear {
    /// The state matrix A of x′ = A x.
    pub fn state_matrix(&self) -> SMatrix<f64, 8, 8> {
        let p = self;
        let g = 2.0 * p.i_yb * p.v / p.r; // gyroscopic coefficient 2 I_yb Ω
        let kvs = 0.5 * p.k_v * p.s * p.s;
        let mass = SMatrix::<f64, 3, 3>::new(
            p.i_psi,
            p.m1 * p.e * p.f_a,
            0.0,
            p.m1 * p.e * p.f_a,
            p.m_f + p.i_phi * p.f_a1 * p.f_a1,
            p.i_phi * p.f_a1,
            0.0,
            p.i_phi * p.f_a1,
            p.i_phi,
        );
        let damp = SMatrix::<f64, 3, 3>::new(
            p.c_psi,
            -g * p.f_a1,
            -g,
            g * p.f_a1,
            2.0 * p.m_f * p.zeta_n * p.tau1,
            0.0,
            g,
            0.0,
            p.c_phi,
        );
        let stiff = SMatrix::<f64, 3, 3>::new(
            p.k_psi,
            0.0,
            0.0,
            0.0,
            p.tau1 * p.tau1 * p.m_f + kvs * p.f_a1 * p.f_a1,
            kvs * p.f_a1,
            0.0,
            kvs * p.f_a1,
            p.k_phi + kvs,
        );
        // Columns for α and ε in the three second-order equations.
        let k_alpha = SVector::<f64, 3>::new(
            2.0 * (p.e * p.c_fa + p.c_ma),
            2.0 * p.c_fa * (p.f_a + p.r * p.f_a1),
            2.0 * p.r * p.c_fa,
        );
        let k_eps = SVector::<f64, 3>::new(-p.k_psi, 0.0, 0.0);
        let minv = mass
            .try_inverse()
            .expect("mass matrix is positive definite");
        let mut a = SMatrix::<f64, 8, 8>::zeros();
        for i in 0..3 {
            a[(i, 3 + i)] = 1.0;
        }
        let mk = -(minv * stiff);
        let mc = -(minv * damp);
        let ma = -(minv * k_alpha);
        let me = -(minv * k_eps);
        for i in 0..3 {
            for j in 0..3 {
                a[(3 + i, j)] = mk[(i, j)];
                a[(3 + i, 3 + j)] = mc[(i, j)];
            }
            a[(3 + i, ALPHA)] = ma[i];
            a[(3 + i, 7)] = me[i];
        }
        // (9): σ α′ = V (ψ − α) + (f_a + r f_a′) η′ + r φ′ + (e − a) ψ′
        a[(ALPHA, PSI)] = p.v / p.sigma;
        a[(ALPHA, ALPHA)] = -p.v / p.sigma;
        a[(ALPHA, 4)] = (p.f_a + p.r * p.f_a1) / p.sigma;
        a[(ALPHA, 5)] = p.r / p.sigma;
        a[(ALPHA, 3)] = (p.e - p.a) / p.sigma;
        // (10) with F_d = c ε′ + k ε: c ε′ = k_ψ (ψ − ε) − k ε
        a[(7, PSI)] = p.k_psi / p.c;
        a[(7, 7)] = -(p.k_psi + p.k) / p.c;
        a
    }
}

impl Gear {
    /// The 9-state matrix of the spring ∥ damper ∥ inerter device (S2) with inertance `b`:
    /// states [ψ, η, φ, ψ′, η′, φ′, α, ε, ε′], and (10) with F_d = b ε″ + c ε′ + k ε:
    /// b ε″ = k_ψ (ψ − ε) − k ε − c ε′. Rows 0–6 are those of the 8-state matrix (ε enters the
    /// gear equations only through k_ψ (ψ − ε)).
    #[allow(dead_code)] // not every test target that includes this file uses S2
    pub fn state_matrix_s2(&self, b: f64) -> SMatrix<f64, 9, 9> {
        let a8 = self.state_matrix();
        let mut a = SMatrix::<f64, 9, 9>::zeros();
        for i in 0..7 {
            for j in 0..8 {
                a[(i, j)] = a8[(i, j)];
            }
        }
        a[(7, 8)] = 1.0;
        a[(8, PSI)] = self.k_psi / b;
        a[(8, 7)] = -(self.k_psi + self.k) / b;
        a[(8, 8)] = -self.c / b;
        a
    }
}
