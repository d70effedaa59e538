//! Hopf points: location on the standard extended system, the first Lyapunov coefficient and
//! the transversality of the crossing.

use nalgebra::{Complex, DMatrix, DVector};

use super::error::{ContinuationError, Stage};
use super::linalg::{NewtonFailure, complex_null_vector, fd_jacobian, newton};
use super::system::{
    ParamSystem, SECOND_DERIVATIVE_STEP, THIRD_DERIVATIVE_STEP, second_derivative, third_derivative,
};

/// Whether the cycles born at a Hopf point are stable (l₁ < 0) or unstable (l₁ > 0).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Criticality {
    /// l₁ < 0: stable small cycles on the side where the equilibrium is unstable.
    Supercritical,
    /// l₁ > 0: unstable small cycles on the side where the equilibrium is stable.
    Subcritical,
    /// |l₁| is not larger than ten times its estimated error: a degenerate (Bautin) point or a
    /// linear system; the sign is not reported.
    Degenerate,
}

/// A located Hopf point with its normal-form data.
#[derive(Debug, Clone, PartialEq)]
pub struct HopfPoint {
    /// The parameter value p*.
    pub param: f64,
    /// The equilibrium x*.
    pub x: Vec<f64>,
    /// The frequency ω > 0 of the critical pair ±iω, rad per unit time.
    pub omega: f64,
    /// ω/2π, Hz when time is in seconds.
    pub frequency_hz: f64,
    /// The right eigenvector: A q = iω q, ⟨q, q⟩ = 1.
    pub q: Vec<Complex<f64>>,
    /// The adjoint eigenvector: Aᵀ p = −iω p, ⟨p, q⟩ = p̄ᵀq = 1.
    pub p: Vec<Complex<f64>>,
    /// The first Lyapunov coefficient l₁ (normalisation of [`HopfPoint::q`], [`HopfPoint::p`]).
    pub first_lyapunov: f64,
    /// |l₁(h) − l₁(2h)|/3: the size of the Richardson correction applied to l₁ (a
    /// conservative estimate of its error).
    pub first_lyapunov_error: f64,
    /// The sign of l₁, when it is resolved.
    pub criticality: Criticality,
    /// d Re λ/dp along the equilibrium branch at p*.
    pub transversality: f64,
    /// Newton iterations on the extended system.
    pub iterations: usize,
}

/// Settings of [`locate_hopf`].
///
/// Defaults: `tolerance` 1e-10 (on ‖Δz‖∞ relative to 1 + ‖z‖∞), `max_iterations` 20.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HopfSettings {
    /// Newton tolerance.
    pub tolerance: f64,
    /// Newton iteration limit.
    pub max_iterations: usize,
}

impl Default for HopfSettings {
    fn default() -> Self {
        Self {
            tolerance: 1e-10,
            max_iterations: 20,
        }
    }
}

/// ⟨a, b⟩ = āᵀb.
fn dot_c(a: &[Complex<f64>], b: &[Complex<f64>]) -> Complex<f64> {
    a.iter().zip(b).map(|(x, y)| x.conj() * y).sum()
}

fn re(v: &[Complex<f64>]) -> Vec<f64> {
    v.iter().map(|z| z.re).collect()
}

fn im(v: &[Complex<f64>]) -> Vec<f64> {
    v.iter().map(|z| z.im).collect()
}

fn jacobian_at(sys: &dyn ParamSystem, x: &[f64], p: f64) -> DMatrix<f64> {
    let n = sys.dim();
    let mut j = DMatrix::zeros(n, n);
    sys.jacobian(x, p, &mut j);
    j
}

/// Newton on the standard extended system in z = (x, p, ω, v, w), 3n + 2 unknowns:
/// f(x, p) = 0, A v + ω w = 0, A w − ω v = 0, c·v = 1, c·w = 0, with A = f_x(x, p),
/// q = v + iw the critical eigenvector and c fixed, from the guess (x, p, ω).
pub fn locate_hopf(
    sys: &dyn ParamSystem,
    x: &[f64],
    p: f64,
    omega: f64,
    settings: &HopfSettings,
) -> Result<HopfPoint, ContinuationError> {
    let n = sys.dim();
    if x.len() != n {
        return Err(ContinuationError::DimensionMismatch {
            name: "x",
            expected: n,
            got: x.len(),
        });
    }
    let fail = |param| ContinuationError::SingularJacobian {
        stage: Stage::Hopf,
        param,
    };
    // Initial eigenvector: the null vector of A − iωI, rotated so that v ⊥ w, scaled |v| = 1.
    let a = jacobian_at(sys, x, p);
    let shifted =
        a.map(|v| Complex::new(v, 0.0)) - DMatrix::identity(n, n) * Complex::new(0.0, omega);
    let q0 = complex_null_vector(shifted).ok_or_else(|| fail(p))?;
    let (qa, qb) = (re(q0.as_slice()), im(q0.as_slice()));
    let (aa, bb, ab) = (dot(&qa, &qa), dot(&qb, &qb), dot(&qa, &qb));
    let theta = 0.5 * (-2.0 * ab).atan2(aa - bb);
    let rot = Complex::from_polar(1.0, theta);
    let q0: Vec<Complex<f64>> = q0.iter().map(|z| z * rot).collect();
    let vn = re(&q0).iter().map(|v| v * v).sum::<f64>().sqrt();
    if vn == 0.0 {
        return Err(fail(p));
    }
    let c: Vec<f64> = re(&q0).iter().map(|v| v / vn).collect();
    let mut z = DVector::zeros(3 * n + 2);
    for i in 0..n {
        z[i] = x[i];
        z[n + 2 + i] = q0[i].re / vn;
        z[2 * n + 2 + i] = q0[i].im / vn;
    }
    z[n] = p;
    z[n + 1] = omega;

    let mut residual = |z: &DVector<f64>, r: &mut DVector<f64>| extended_residual(sys, &c, n, z, r);
    let mut jac_of = |z: &DVector<f64>, _r: &DVector<f64>, j: &mut DMatrix<f64>| {
        let mut res = |z: &DVector<f64>, r: &mut DVector<f64>| extended_residual(sys, &c, n, z, r);
        fd_jacobian(&mut res, z, j)
    };
    let iterations = newton(
        &mut z,
        settings.tolerance,
        settings.max_iterations,
        &mut residual,
        &mut jac_of,
    )
    .map_err(|e| newton_error(e, Stage::Hopf, p))?;
    let xs: Vec<f64> = z.as_slice()[..n].to_vec();
    let (ps, mut w) = (z[n], z[n + 1]);
    let mut q: Vec<Complex<f64>> = (0..n)
        .map(|i| Complex::new(z[n + 2 + i], z[2 * n + 2 + i]))
        .collect();
    let a = jacobian_at(sys, &xs, ps);
    let scale = a.amax().max(1e-300);
    if w.abs() <= 1e-8 * scale {
        return Err(ContinuationError::ZeroFrequency {
            param: ps,
            omega: w,
        });
    }
    if w < 0.0 {
        // −ω with q̄ is the same pair.
        w = -w;
        q.iter_mut().for_each(|z| *z = z.conj());
    }
    hopf_data(sys, xs, ps, w, q, iterations)
}

/// The residual of the extended system of [`locate_hopf`].
fn extended_residual(
    sys: &dyn ParamSystem,
    c: &[f64],
    n: usize,
    z: &DVector<f64>,
    r: &mut DVector<f64>,
) {
    let xs = &z.as_slice()[..n];
    let (pz, w) = (z[n], z[n + 1]);
    let vv = DVector::from_column_slice(&z.as_slice()[n + 2..2 * n + 2]);
    let ww = DVector::from_column_slice(&z.as_slice()[2 * n + 2..]);
    let mut f = vec![0.0; n];
    sys.rhs(xs, pz, &mut f);
    let a = jacobian_at(sys, xs, pz);
    let av = &a * &vv + &ww * w;
    let aw = &a * &ww - &vv * w;
    for i in 0..n {
        r[i] = f[i];
        r[n + i] = av[i];
        r[2 * n + i] = aw[i];
    }
    r[3 * n] = dot(c, vv.as_slice()) - 1.0;
    r[3 * n + 1] = dot(c, ww.as_slice());
}

pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

pub(crate) fn newton_error(e: NewtonFailure, stage: Stage, param: f64) -> ContinuationError {
    match e {
        NewtonFailure::NonFinite => ContinuationError::NonFinite { stage, param },
        NewtonFailure::Singular => ContinuationError::SingularJacobian { stage, param },
        NewtonFailure::NoConvergence {
            iterations,
            correction,
        } => ContinuationError::NoConvergence {
            stage,
            param,
            iterations,
            correction,
        },
    }
}

/// Normalises q and p, computes l₁ (twice, for its error), the criticality and d Re λ/dp.
pub(crate) fn hopf_data(
    sys: &dyn ParamSystem,
    x: Vec<f64>,
    param: f64,
    omega: f64,
    q: Vec<Complex<f64>>,
    iterations: usize,
) -> Result<HopfPoint, ContinuationError> {
    let n = x.len();
    let singular = ContinuationError::SingularJacobian {
        stage: Stage::Hopf,
        param,
    };
    let a = jacobian_at(sys, &x, param);
    let ac = a.map(|v| Complex::new(v, 0.0));
    let iw = Complex::new(0.0, omega);
    // Adjoint vector: the null vector of Aᵀ + iωI, so that Aᵀu = −iωu.
    let u = complex_null_vector(ac.transpose() + DMatrix::identity(n, n) * iw)
        .ok_or(singular.clone())?;
    let qn = dot_c(&q, &q).re.sqrt();
    let q: Vec<Complex<f64>> = q.iter().map(|z| z / qn).collect();
    let pq = dot_c(u.as_slice(), &q);
    if pq.norm() < 1e-12 {
        return Err(singular);
    }
    let p: Vec<Complex<f64>> = u.iter().map(|z| z / pq.conj()).collect();

    // Richardson: l₁(h) = l₁ + c h² + O(h⁴), so (4 l₁(h) − l₁(2h))/3 removes the h² term of
    // the difference formulas (which dominates for quintic and higher terms of f).
    let l1_h = first_lyapunov(sys, &x, param, omega, &a, &q, &p, 1.0).ok_or(singular.clone())?;
    let l1_2h = first_lyapunov(sys, &x, param, omega, &a, &q, &p, 2.0).ok_or(singular.clone())?;
    let l1 = (4.0 * l1_h - l1_2h) / 3.0;
    let err = (l1_h - l1_2h).abs() / 3.0;
    let criticality = if l1.abs() <= 10.0 * err || l1 == 0.0 {
        Criticality::Degenerate
    } else if l1 < 0.0 {
        Criticality::Supercritical
    } else {
        Criticality::Subcritical
    };

    // dλ/dp = ⟨p, (dA/dp) q⟩ with dA/dp the total derivative along the branch,
    // x_p = −A⁻¹ f_p, by a central difference of A over δ = 1e-4·max(1, |p|) (truncation
    // ~1e-8, rounding of the difference Jacobian ~4e-11/δ).
    let mut fp = vec![0.0; n];
    sys.dfdp(&x, param, &mut fp);
    let xp = a
        .clone()
        .lu()
        .solve(&DVector::from_vec(fp))
        .ok_or(singular.clone())?
        * -1.0;
    let d = 1e-4 * param.abs().max(1.0);
    let xplus: Vec<f64> = (0..n).map(|i| x[i] + d * xp[i]).collect();
    let xminus: Vec<f64> = (0..n).map(|i| x[i] - d * xp[i]).collect();
    let da =
        (jacobian_at(sys, &xplus, param + d) - jacobian_at(sys, &xminus, param - d)) / (2.0 * d);
    let daq: Vec<Complex<f64>> = (0..n)
        .map(|i| (0..n).map(|j| q[j] * da[(i, j)]).sum())
        .collect();
    let transversality = dot_c(&p, &daq).re;

    Ok(HopfPoint {
        param,
        x,
        omega,
        frequency_hz: omega / (2.0 * std::f64::consts::PI),
        q,
        p,
        first_lyapunov: l1,
        first_lyapunov_error: err,
        criticality,
        transversality,
        iterations,
    })
}

/// B(u, v) for complex u, v by bilinearity over the real and imaginary parts.
fn b_complex(
    sys: &dyn ParamSystem,
    x: &[f64],
    p: f64,
    u: &[Complex<f64>],
    v: &[Complex<f64>],
    h: f64,
) -> Vec<Complex<f64>> {
    let parts = |w: &[Complex<f64>]| [re(w), im(w)];
    let (us, vs) = (parts(u), parts(v));
    let mut out = vec![Complex::new(0.0, 0.0); x.len()];
    for (a, ua) in us.iter().enumerate() {
        for (b, vb) in vs.iter().enumerate() {
            let factor = Complex::new(0.0, 1.0).powu((a + b) as u32);
            let term = second_derivative(sys, x, p, ua, vb, h);
            for (o, t) in out.iter_mut().zip(term) {
                *o += factor * t;
            }
        }
    }
    out
}

/// C(u, v, w) for complex arguments by trilinearity.
fn c_complex(
    sys: &dyn ParamSystem,
    x: &[f64],
    p: f64,
    args: [&[Complex<f64>]; 3],
    h: f64,
) -> Vec<Complex<f64>> {
    let parts: Vec<[Vec<f64>; 2]> = args.iter().map(|w| [re(w), im(w)]).collect();
    let mut out = vec![Complex::new(0.0, 0.0); x.len()];
    for mask in 0..8usize {
        let pick = |k: usize| (mask >> k) & 1;
        let factor = Complex::new(0.0, 1.0).powu((pick(0) + pick(1) + pick(2)) as u32);
        let term = third_derivative(
            sys,
            x,
            p,
            &parts[0][pick(0)],
            &parts[1][pick(1)],
            &parts[2][pick(2)],
            h,
        );
        for (o, t) in out.iter_mut().zip(term) {
            *o += factor * t;
        }
    }
    out
}

/// l₁ = Re[⟨p, C(q,q,q̄)⟩ − 2⟨p, B(q, A⁻¹B(q,q̄))⟩ + ⟨p, B(q̄, (2iωI − A)⁻¹B(q,q))⟩]/(2ω),
/// with the difference steps scaled by `step_factor`.
#[allow(clippy::too_many_arguments)]
fn first_lyapunov(
    sys: &dyn ParamSystem,
    x: &[f64],
    param: f64,
    omega: f64,
    a: &DMatrix<f64>,
    q: &[Complex<f64>],
    p: &[Complex<f64>],
    step_factor: f64,
) -> Option<f64> {
    let n = x.len();
    let h2 = SECOND_DERIVATIVE_STEP * step_factor;
    let h3 = THIRD_DERIVATIVE_STEP * step_factor;
    let qbar: Vec<Complex<f64>> = q.iter().map(|z| z.conj()).collect();
    let c = c_complex(sys, x, param, [q, q, &qbar], h3);
    let b11 = b_complex(sys, x, param, q, &qbar, h2);
    let b20 = b_complex(sys, x, param, q, q, h2);
    let ac = a.map(|v| Complex::new(v, 0.0));
    let h11 = ac.clone().lu().solve(&DVector::from_vec(b11))?;
    let m20 = DMatrix::identity(n, n) * Complex::new(0.0, 2.0 * omega) - ac;
    let h20 = m20.lu().solve(&DVector::from_vec(b20))?;
    let t2 = b_complex(sys, x, param, q, h11.as_slice(), h2);
    let t3 = b_complex(sys, x, param, &qbar, h20.as_slice(), h2);
    let s = dot_c(p, &c) - dot_c(p, &t2) * 2.0 + dot_c(p, &t3);
    let l1 = s.re / (2.0 * omega);
    l1.is_finite().then_some(l1)
}
