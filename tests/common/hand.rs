//! The Fokker 100 main-gear model written by hand from docs/model.md's equations 6–10.
//!
//! This is the independent reference the generated models are checked against (to 1e-12) and
//! benchmarked against, and nothing else: it lives beside the tests (`tests/common/`) and is
//! included by the tests and benches that need it with `#[path]`, so the product cannot call
//! it. Nothing here is derived: every coefficient is typed from the equations.
//!
//! With q = (ψ, η, φ), the mechanical equations 6–8 read M q̈ + C q̇ + K q + t α + d ε = 0 with
//!
//! ```text
//! M = | I_ψtot     m₁ e f_a            0       |     G = 2 I_yb Ω,  Ω = V / r
//!     | m₁ e f_a   m_f + I_φ f_a′²     I_φ f_a′|
//!     | 0          I_φ f_a′            I_φ     |
//!
//! C = | c_ψ        −G f_a′             −G  |     K = | k_ψ  0                         0               |
//!     | G f_a′     2 m_f ζ_n τ₁         0  |         | 0    τ₁² m_f + ½k_v s² f_a′²    ½k_v s² f_a′     |
//!     | G          0                   c_φ |         | 0    ½k_v s² f_a′              k_φ + ½k_v s²   |
//!
//! t = (2(e C_Fα + C_Mα), 2 C_Fα (f_a + r f_a′), 2 r C_Fα)ᵀ,   d = (−k_ψ, 0, 0)ᵀ
//! ```
//!
//! (F_d = k_ψ(ψ − ε) from eq. 10 puts k_ψ ψ in K and −k_ψ ε in d.) The tyre (eq. 9):
//! σ α̇ = V (ψ − α) + (f_a + r f_a′) η̇ + r φ̇ + (e − a) ψ̇. The device (eq. 10):
//! b ε̈ + c ε̇ + k ε = k_ψ (ψ − ε), with b = 0 for the default damper and S1 (ε first-order).

#![allow(dead_code)] // each including test or bench uses part of it

use nalgebra::{DMatrix, Matrix3, SMatrix, SVector, Vector3};
use shimmy::gear::params::{GearParams, Layout, STATE_NAMES_S1, STATE_NAMES_S2};
use solver::{LinearModel, OdeModel, StateNames};

/// The mechanical matrices of equations 6–8 (see the module docs).
struct Mechanics {
    m: Matrix3<f64>,
    c: Matrix3<f64>,
    k: Matrix3<f64>,
    tyre: Vector3<f64>,
    device: Vector3<f64>,
}

fn mechanics(p: &GearParams) -> Mechanics {
    let omega = p.V / p.r;
    let g = 2.0 * p.I_yb * omega;
    let coupling = p.m1 * p.e * p.f_a;
    let roll = 0.5 * p.k_v * p.s * p.s;
    Mechanics {
        m: Matrix3::new(
            p.I_psi_tot,
            coupling,
            0.0,
            coupling,
            p.m_f + p.I_phi * p.f_a1 * p.f_a1,
            p.I_phi * p.f_a1,
            0.0,
            p.I_phi * p.f_a1,
            p.I_phi,
        ),
        c: Matrix3::new(
            p.c_psi,
            -g * p.f_a1,
            -g,
            g * p.f_a1,
            2.0 * p.m_f * p.zeta_n * p.tau1,
            0.0,
            g,
            0.0,
            p.c_phi,
        ),
        k: Matrix3::new(
            p.k_psi,
            0.0,
            0.0,
            0.0,
            p.tau1 * p.tau1 * p.m_f + roll * p.f_a1 * p.f_a1,
            roll * p.f_a1,
            0.0,
            roll * p.f_a1,
            p.k_phi + roll,
        ),
        tyre: Vector3::new(
            2.0 * (p.e * p.C_Fa + p.C_Ma),
            2.0 * p.C_Fa * (p.f_a + p.r * p.f_a1),
            2.0 * p.r * p.C_Fa,
        ),
        device: Vector3::new(-p.k_psi, 0.0, 0.0),
    }
}

/// The state matrix A of `layout`, states ordered as `shimmy::gear::params::state_names`.
///
/// Returns an error if a parameter is unusable (see [`validate`]).
pub fn state_matrix(p: &GearParams, layout: Layout) -> Result<DMatrix<f64>, GearParamError> {
    Ok(match layout {
        Layout::Default | Layout::S1 => {
            let m = FokkerS1::new(p)?;
            DMatrix::from_iterator(8, 8, m.a.iter().copied())
        }
        Layout::S2 => {
            let m = FokkerS2::new(p)?;
            DMatrix::from_iterator(9, 9, m.a.iter().copied())
        }
    })
}

/// The acceleration rows q̈ = −M⁻¹ (C q̇ + K q + t α + d ε), split by the states they multiply.
struct AccelerationRows {
    positions: Matrix3<f64>,
    velocities: Matrix3<f64>,
    alpha: Vector3<f64>,
    eps: Vector3<f64>,
}

fn acceleration_rows(p: &GearParams) -> Result<AccelerationRows, GearParamError> {
    let mech = mechanics(p);
    let m_inv = mech.m.try_inverse().ok_or(GearParamError::SingularMass)?;
    Ok(AccelerationRows {
        positions: -m_inv * mech.k,
        velocities: -m_inv * mech.c,
        alpha: -m_inv * mech.tyre,
        eps: -m_inv * mech.device,
    })
}

/// The tyre row σ α̇ = V (ψ − α) + (f_a + r f_a′) η̇ + r φ̇ + (e − a) ψ̇, divided by σ:
/// coefficients of (ψ, ψ̇, η̇, φ̇, α).
fn tyre_row(p: &GearParams) -> [f64; 5] {
    let inv = 1.0 / p.sigma;
    [
        p.V * inv,
        (p.e - p.a) * inv,
        (p.f_a + p.r * p.f_a1) * inv,
        p.r * inv,
        -p.V * inv,
    ]
}

/// The default / S1 model (8 states) with its state matrix precomputed.
#[derive(Debug, Clone)]
pub struct FokkerS1 {
    a: SMatrix<f64, 8, 8>,
}

impl FokkerS1 {
    /// Builds the model; ε̇ = (k_ψ ψ − (k_ψ + k) ε) / c.
    pub fn new(p: &GearParams) -> Result<Self, GearParamError> {
        validate(p, Layout::S1)?;
        let rows = acceleration_rows(p)?;
        let mut a = SMatrix::<f64, 8, 8>::zeros();
        for i in 0..3 {
            a[(i, 3 + i)] = 1.0;
            for j in 0..3 {
                a[(3 + i, j)] = rows.positions[(i, j)];
                a[(3 + i, 3 + j)] = rows.velocities[(i, j)];
            }
            a[(3 + i, 6)] = rows.alpha[i];
            a[(3 + i, 7)] = rows.eps[i];
        }
        let [v_psi, v_dpsi, v_deta, v_dphi, v_alpha] = tyre_row(p);
        a[(6, 0)] = v_psi;
        a[(6, 3)] = v_dpsi;
        a[(6, 4)] = v_deta;
        a[(6, 5)] = v_dphi;
        a[(6, 6)] = v_alpha;
        a[(7, 0)] = p.k_psi / p.c;
        a[(7, 7)] = -(p.k_psi + p.k) / p.c;
        Ok(FokkerS1 { a })
    }

    /// The initial state of the paper's experiment: α(0) = 0.1 rad, all else 0.
    pub fn initial_state(&self) -> SVector<f64, 8> {
        let mut x = SVector::zeros();
        x[6] = 0.1;
        x
    }
}

impl OdeModel<8> for FokkerS1 {
    /// Only the structurally non-zero entries: positions integrate velocities, then the
    /// three acceleration rows, the tyre row and the device row.
    fn rhs(&self, _t: f64, x: &SVector<f64, 8>, dx: &mut SVector<f64, 8>) {
        let a = &self.a;
        dx[0] = x[3];
        dx[1] = x[4];
        dx[2] = x[5];
        for i in 3..6 {
            let mut acc = 0.0;
            for j in 0..8 {
                acc += a[(i, j)] * x[j];
            }
            dx[i] = acc;
        }
        dx[6] = a[(6, 0)] * x[0]
            + a[(6, 3)] * x[3]
            + a[(6, 4)] * x[4]
            + a[(6, 5)] * x[5]
            + a[(6, 6)] * x[6];
        dx[7] = a[(7, 0)] * x[0] + a[(7, 7)] * x[7];
    }

    fn jacobian(&self, _t: f64, _x: &SVector<f64, 8>) -> SMatrix<f64, 8, 8> {
        self.a
    }
}

impl LinearModel<8> for FokkerS1 {
    fn state_matrix(&self) -> SMatrix<f64, 8, 8> {
        self.a
    }
}

impl StateNames for FokkerS1 {
    fn state_names(&self) -> &'static [&'static str] {
        &STATE_NAMES_S1
    }
}

/// The S2 model (9 states, ε second-order through the inerter) with its state matrix
/// precomputed.
#[derive(Debug, Clone)]
pub struct FokkerS2 {
    a: SMatrix<f64, 9, 9>,
}

impl FokkerS2 {
    /// Builds the model; ε̈ = (k_ψ (ψ − ε) − c ε̇ − k ε) / b.
    pub fn new(p: &GearParams) -> Result<Self, GearParamError> {
        validate(p, Layout::S2)?;
        let rows = acceleration_rows(p)?;
        // States: 0..3 q, 3 ε, 4..7 q̇, 7 ε̇, 8 α.
        let mut a = SMatrix::<f64, 9, 9>::zeros();
        for i in 0..3 {
            a[(i, 4 + i)] = 1.0;
            for j in 0..3 {
                a[(4 + i, j)] = rows.positions[(i, j)];
                a[(4 + i, 4 + j)] = rows.velocities[(i, j)];
            }
            a[(4 + i, 3)] = rows.eps[i];
            a[(4 + i, 8)] = rows.alpha[i];
        }
        a[(3, 7)] = 1.0;
        a[(7, 0)] = p.k_psi / p.b;
        a[(7, 3)] = -(p.k_psi + p.k) / p.b;
        a[(7, 7)] = -p.c / p.b;
        let [v_psi, v_dpsi, v_deta, v_dphi, v_alpha] = tyre_row(p);
        a[(8, 0)] = v_psi;
        a[(8, 4)] = v_dpsi;
        a[(8, 5)] = v_deta;
        a[(8, 6)] = v_dphi;
        a[(8, 8)] = v_alpha;
        Ok(FokkerS2 { a })
    }

    /// The initial state of the paper's experiment: α(0) = 0.1 rad, all else 0.
    pub fn initial_state(&self) -> SVector<f64, 9> {
        let mut x = SVector::zeros();
        x[8] = 0.1;
        x
    }
}

impl OdeModel<9> for FokkerS2 {
    /// Only the structurally non-zero entries (see [`FokkerS1`]'s `rhs`).
    fn rhs(&self, _t: f64, x: &SVector<f64, 9>, dx: &mut SVector<f64, 9>) {
        let a = &self.a;
        dx[0] = x[4];
        dx[1] = x[5];
        dx[2] = x[6];
        dx[3] = x[7];
        for i in 4..7 {
            let mut acc = 0.0;
            for j in 0..9 {
                acc += a[(i, j)] * x[j];
            }
            dx[i] = acc;
        }
        dx[7] = a[(7, 0)] * x[0] + a[(7, 3)] * x[3] + a[(7, 7)] * x[7];
        dx[8] = a[(8, 0)] * x[0]
            + a[(8, 4)] * x[4]
            + a[(8, 5)] * x[5]
            + a[(8, 6)] * x[6]
            + a[(8, 8)] * x[8];
    }

    fn jacobian(&self, _t: f64, _x: &SVector<f64, 9>) -> SMatrix<f64, 9, 9> {
        self.a
    }
}

impl LinearModel<9> for FokkerS2 {
    fn state_matrix(&self) -> SMatrix<f64, 9, 9> {
        self.a
    }
}

impl StateNames for FokkerS2 {
    fn state_names(&self) -> &'static [&'static str] {
        &STATE_NAMES_S2
    }
}

/// A parameter value the hand-written model cannot use.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GearParamError {
    /// The value is NaN or infinite.
    #[error("parameter '{name}' is not finite ({value})")]
    NotFinite {
        /// The parameter's name.
        name: &'static str,
        /// The offending value.
        value: f64,
    },
    /// The value must be strictly positive.
    #[error("parameter '{name}' must be positive, got {value}")]
    NotPositive {
        /// The parameter's name.
        name: &'static str,
        /// The offending value.
        value: f64,
    },
    /// The coupled ψ–η–φ mass matrix is singular.
    #[error("the psi-eta-phi mass matrix is singular for these parameters")]
    SingularMass,
}

/// Checks what the layout's equations need: every value finite; inertias, masses, σ, V, r
/// and F_z0 positive; c positive when ε is first-order (it divides ε̇), b positive for S2.
pub fn validate(p: &GearParams, layout: Layout) -> Result<(), GearParamError> {
    for (name, value) in p.values() {
        if !value.is_finite() {
            return Err(GearParamError::NotFinite { name, value });
        }
    }
    let mut positive = vec![
        ("I_psi_tot", p.I_psi_tot),
        ("I_phi", p.I_phi),
        ("m_f", p.m_f),
        ("sigma", p.sigma),
        ("V", p.V),
        ("r", p.r),
        ("F_z0", p.F_z0),
    ];
    positive.push(if layout.has_inerter() {
        ("b", p.b)
    } else {
        ("c", p.c)
    });
    for (name, value) in positive {
        if value <= 0.0 {
            return Err(GearParamError::NotPositive { name, value });
        }
    }
    Ok(())
}
