//! Modal evaluation of the response metrics: y(t) = c·e^{At}x₀ as a sum of complex exponentials.
//!
//! ## The maths
//! If A is diagonalisable, A = V Λ V⁻¹, then x(t) = V e^{Λt} V⁻¹ x₀ and the output is
//! y(t) = Σₖ rₖ e^{λₖ t}, rₖ = (c·vₖ)(V⁻¹x₀)ₖ: one N × N eigen-decomposition replaces the
//! balancing, the Padé exponential and the N × N product per step of [`crate::linear`].
//! Conjugate pairs contribute 2 Re(rₖ e^{λₖ t}), so only one member of each pair is summed.
//!
//! The metrics are the same [`crate::metrics`] event logic on the same kind of grid: h = T/n
//! with n = ⌈T ρ / θ_max⌉, ρ = maxₖ |λₖ| (the exact spectral radius, where the propagator must use
//! the upper bound ‖B‖₁), so no mode turns by more than θ_max radians within a step. On step k,
//! with wₖ = rₖ e^{λₖ t_k} and μₖ = λₖ h, y(t_k + θh) = Re Σₖ wₖ e^{μₖθ} = Σⱼ (Re Σₖ wₖ μₖʲ/j!) θʲ,
//! truncated at the degree whose tail is below round-off (the propagator's rule, since |μₖ| ≤ θ_max).
//! wₖ advances by one complex multiplication per mode and step.
//!
//! ## Decomposition
//! A is balanced by a bounded Parlett–Reinsch loop of powers of two (private, at most
//! [`BALANCE_SWEEPS`] sweeps, so no input can make it loop for ever); the eigenvalues come from
//! the crate's stack-allocated Hessenberg reduction and Francis double-shift QR (bounded
//! sweeps per eigenvalue); each eigenvector from two steps of inverse iteration (one complex LU
//! of B − λI reused for both, λ nudged off the exact eigenvalue by a relative 10⁻¹²·‖B‖), once
//! per conjugate pair (the partner is the conjugate vector). Everything is `SMatrix` on the
//! stack: no allocation on the evaluation path.
//!
//! ## Cost
//! Per grid step, one complex product per modal term advances wₖ, and y, y′, y″ at the step's
//! end are Re Σₖ wₖ (μₖʲ/j!), j ≤ 2, from a table of μₖʲ/j! built once per evaluation (μₖ is
//! the same on every step); the Taylor polynomial of an event step is read off the same table
//! (two real products per term and coefficient). Events are then located as on every path
//! (Newton from a cubic Hermite start, [`crate::poly`]).
//!
//! ## Fallback
//! The modal sum loses about κ(V)·ε of the modal amplitudes to round-off, κ(V) the condition
//! number of the (column-normalised) eigenvector matrix; a defective or nearly defective A has
//! κ(V) = ∞ or huge. When κ₁(V) exceeds [`ModalSettings::max_condition`] (default 10⁵, so the
//! round-off stays below ~10⁻¹¹ of the amplitudes), when the eigenvector residual
//! ‖BV − VΛ‖ is not small, or when the Schur iteration does not converge, the evaluation falls
//! back to the exact propagator of [`crate::linear`] and says so ([`ModalPath::Fallback`]).

use std::ops::SubAssign;

use nalgebra::{Complex, SMatrix, SVector};

use crate::error::{SolverError, check_matrix_finite};
use crate::expm::taylor_degree;
use crate::integrate::IntegrationStatus;
use crate::linear::ExactSettings;
use crate::linear::propagate_exact;
use crate::metrics::{
    MetricsAccumulator, ResponseAnalysis, ResponseMetrics, ResponseSpec, analyse,
    evaluate_response_exact,
};
use crate::poly::{MAX_COEFFS, OutputSegment, StepEnd};

type C64 = Complex<f64>;

/// Largest number of balancing sweeps.
pub const BALANCE_SWEEPS: usize = 64;

/// Largest |Aᵢⱼ| the modal path accepts: beyond it, squaring an entry in the eigen routines
/// overflows, and no window of practical length could be resolved anyway.
pub const MAX_ENTRY: f64 = 1e150;

/// Settings of the modal evaluator.
///
/// Defaults: `max_condition` κ₁(V) ≤ 10⁵, `max_step_norm` θ_max = 1 (|λ|h per step, as the
/// propagator's default), and the propagator's default settings for the fallback.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModalSettings {
    /// Largest accepted condition number κ₁(V) of the column-normalised eigenvector matrix.
    pub max_condition: f64,
    /// θ_max: the largest |λ| h of a step, in (0, 4].
    pub max_step_norm: f64,
    /// Settings of the exact propagator used on fallback.
    pub fallback: ExactSettings,
}

impl Default for ModalSettings {
    fn default() -> Self {
        Self {
            max_condition: 1e5,
            max_step_norm: 1.0,
            fallback: ExactSettings::default(),
        }
    }
}

impl ModalSettings {
    /// Checks the fields.
    pub fn validate(&self) -> Result<(), SolverError> {
        if !(self.max_condition >= 1.0 && self.max_condition.is_finite()) {
            return Err(SolverError::InvalidSetting {
                name: "max_condition",
                value: self.max_condition,
                reason: "must be finite and at least 1",
            });
        }
        if !(self.max_step_norm > 0.0 && self.max_step_norm <= crate::linear::MAX_STEP_NORM) {
            return Err(SolverError::InvalidSetting {
                name: "max_step_norm",
                value: self.max_step_norm,
                reason: "must be in (0, 4]",
            });
        }
        self.fallback.validate()
    }
}

/// Why the modal path was not taken.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FallbackReason {
    /// κ₁(V) above the limit (defective or nearly defective A).
    IllConditioned {
        /// The estimated κ₁(V) (infinite if V is singular).
        condition: f64,
    },
    /// The eigenvector residual ‖BV − VΛ‖ / ‖B‖ was not small.
    InaccurateEigenvectors {
        /// The relative residual.
        residual: f64,
    },
    /// The Schur iteration hit its limit.
    SchurNoConvergence,
}

/// Which path computed the metrics.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ModalPath {
    /// The modal sum, with the κ₁(V) it had.
    Modal {
        /// κ₁(V) of the column-normalised eigenvector matrix.
        condition: f64,
    },
    /// The exact propagator, for the reason given.
    Fallback(FallbackReason),
}

/// An eigen-decomposition B = V Λ V⁻¹ of the balanced matrix B = D⁻¹AD.
#[derive(Debug, Clone, PartialEq)]
pub struct ModalDecomposition<const N: usize> {
    lambda: SVector<C64, N>,
    v: SMatrix<C64, N, N>,
    v_inv: SMatrix<C64, N, N>,
    d: SVector<f64, N>,
    condition: f64,
}

/// Balances `b` in place by powers of two (Parlett–Reinsch), at most [`BALANCE_SWEEPS`] sweeps;
/// returns the diagonal D with B = D⁻¹AD.
fn balance<const N: usize>(b: &mut SMatrix<f64, N, N>) -> SVector<f64, N> {
    let mut d = SVector::<f64, N>::repeat(1.0);
    for _ in 0..BALANCE_SWEEPS {
        let mut converged = true;
        for i in 0..N {
            let c: f64 = (0..N).filter(|&j| j != i).map(|j| b[(j, i)].abs()).sum();
            let r: f64 = (0..N).filter(|&j| j != i).map(|j| b[(i, j)].abs()).sum();
            if c == 0.0 || r == 0.0 {
                continue;
            }
            // Bounded: f stays within 2^±60.
            let (mut f, mut cc) = (1.0, c);
            while cc < r / 2.0 && f < 1.2e18 {
                f *= 2.0;
                cc *= 4.0;
            }
            while cc >= 2.0 * r && f > 8.7e-19 {
                f /= 2.0;
                cc /= 4.0;
            }
            if c * f + r / f < 0.95 * (c + r) {
                converged = false;
                d[i] *= f;
                for j in 0..N {
                    b[(j, i)] *= f;
                    b[(i, j)] /= f;
                }
            }
        }
        if converged {
            break;
        }
    }
    d
}

/// An LU factorisation P M = L U with partial pivoting (L's multipliers below U's diagonal),
/// kept so that inverse iteration solves twice with one factorisation.
struct Lu<const N: usize> {
    lu: SMatrix<C64, N, N>,
    perm: [usize; N],
}

impl<const N: usize> Lu<N> {
    /// Factors B − σI; None if a pivot is zero or not finite.
    fn shifted(b: &SMatrix<C64, N, N>, sigma: C64) -> Option<Self> {
        let mut lu = *b;
        for i in 0..N {
            lu[(i, i)] -= sigma;
        }
        let mut perm: [usize; N] = std::array::from_fn(|i| i);
        for col in 0..N {
            let p = pivot_row(&lu, col);
            let piv = lu[(p, col)];
            if !(cabs1(piv) > 0.0 && cabs1(piv).is_finite()) {
                return None;
            }
            lu.swap_rows(col, p);
            perm.swap(col, p);
            for i in col + 1..N {
                let f = lu[(i, col)] / piv;
                lu[(i, col)] = f;
                for j in col + 1..N {
                    let v = lu[(col, j)];
                    lu[(i, j)] -= f * v;
                }
            }
        }
        Some(Self { lu, perm })
    }

    /// Solves with the factorisation.
    fn solve(&self, rhs: &SVector<C64, N>) -> SVector<C64, N> {
        let mut x = SVector::<C64, N>::from_fn(|i, _| rhs[self.perm[i]]);
        for i in 0..N {
            for k in 0..i {
                let v = self.lu[(i, k)] * x[k];
                x[i] -= v;
            }
        }
        for i in (0..N).rev() {
            for k in i + 1..N {
                let v = self.lu[(i, k)] * x[k];
                x[i] -= v;
            }
            x[i] /= self.lu[(i, i)];
        }
        x
    }
}

/// Gaussian elimination with partial pivoting on M X = R, in place (X overwrites R); false if a
/// pivot is zero or not finite. Written out because nalgebra's LU needs type-level dimension
/// bounds that a const-generic N does not carry.
fn solve_in_place<const N: usize, const M: usize>(
    m: &mut SMatrix<C64, N, N>,
    r: &mut SMatrix<C64, N, M>,
) -> bool {
    for col in 0..N {
        let p = pivot_row(m, col);
        let piv = m[(p, col)];
        if !(cabs1(piv) > 0.0 && cabs1(piv).is_finite()) {
            return false;
        }
        m.swap_rows(col, p);
        r.swap_rows(col, p);
        for i in col + 1..N {
            let f = m[(i, col)] / piv;
            if f == C64::new(0.0, 0.0) {
                continue;
            }
            for j in col..N {
                let v = m[(col, j)];
                m[(i, j)] -= f * v;
            }
            for j in 0..M {
                let v = r[(col, j)];
                r[(i, j)] -= f * v;
            }
        }
    }
    for col in (0..N).rev() {
        for j in 0..M {
            let mut acc = r[(col, j)];
            for k in col + 1..N {
                acc -= m[(col, k)] * r[(k, j)];
            }
            r[(col, j)] = acc / m[(col, col)];
        }
    }
    r.iter().all(|z| z.re.is_finite() && z.im.is_finite())
}

/// |Re z| + |Im z|: the pivot measure of LAPACK's complex LU (no square root, no `hypot`).
fn cabs1(z: C64) -> f64 {
    z.re.abs() + z.im.abs()
}

/// The row at or below `col` with the largest [`cabs1`] entry in column `col`.
fn pivot_row<const N: usize, const M: usize>(m: &SMatrix<C64, N, M>, col: usize) -> usize {
    let mut best = col;
    let mut size = cabs1(m[(col, col)]);
    for i in col + 1..N {
        let s = cabs1(m[(i, col)]);
        if s > size {
            (best, size) = (i, s);
        }
    }
    best
}

/// ‖M‖₁, the largest column sum of moduli. The moduli are √(re² + im²) without `hypot`'s
/// overflow care: an entry past 10¹⁵⁴ gives ∞, which reads as "ill-conditioned" (fallback).
fn norm1_cols<const N: usize>(m: &SMatrix<C64, N, N>) -> f64 {
    (0..N)
        .map(|j| {
            m.column(j)
                .iter()
                .map(|z| (z.re * z.re + z.im * z.im).sqrt())
                .sum::<f64>()
        })
        .fold(0.0, f64::max)
}

impl<const N: usize> ModalDecomposition<N> {
    /// Decomposes A; `Ok(Err(reason))` when the modal path should not be used.
    ///
    /// Errors: a non-finite entry, an entry beyond [`MAX_ENTRY`] in magnitude (named by its
    /// position), or N = 0.
    pub fn new(
        a: &SMatrix<f64, N, N>,
        max_condition: f64,
    ) -> Result<Result<Self, FallbackReason>, SolverError> {
        if N == 0 {
            return Err(SolverError::InvalidSetting {
                name: "state dimension N",
                value: 0.0,
                reason: "a system needs at least one state",
            });
        }
        check_matrix_finite(a)?;
        if let Some(i) = a.iter().position(|v| v.abs() > MAX_ENTRY) {
            return Err(SolverError::InvalidSetting {
                name: "state matrix entry",
                value: a[i],
                reason: "magnitude beyond 1e150: outside the range eigen routines can balance",
            });
        }
        let mut b = *a;
        let d = balance(&mut b);
        let Some(ev) = crate::eigen::real_eigenvalues(&b) else {
            return Ok(Err(FallbackReason::SchurNoConvergence));
        };
        let bc: SMatrix<C64, N, N> = b.map(|x| C64::new(x, 0.0));
        let norm_b = norm1_cols(&bc).max(f64::MIN_POSITIVE);
        let mut lambda = SVector::<C64, N>::zeros();
        let mut v = SMatrix::<C64, N, N>::zeros();
        // A fixed, generic start vector (no component zero, no special direction).
        let start =
            SVector::<C64, N>::from_fn(|i, _| C64::new(1.0 + 0.37 * i as f64, 0.11 * i as f64));
        for k in 0..N {
            let l = ev[k];
            lambda[k] = l;
            // The lower member of a conjugate pair (it follows its partner) takes the conjugate
            // of its partner's vector.
            if l.im < 0.0 && k > 0 && ev[k - 1] == l.conj() {
                let col = v.column(k - 1).map(|z| z.conj());
                v.set_column(k, &col);
                continue;
            }
            let sigma = l + C64::new(1e-12 * norm_b, 1e-12 * norm_b);
            // Two steps of inverse iteration (one is not enough: on the gear it leaves ~10 % of
            // devices with residuals above 10⁻¹⁰, see tests/it/modal.rs).
            let singular = FallbackReason::IllConditioned {
                condition: f64::INFINITY,
            };
            let Some(lu) = Lu::shifted(&bc, sigma) else {
                return Ok(Err(singular));
            };
            let mut x = start;
            for _ in 0..2 {
                x = lu.solve(&x);
                let n = x.norm();
                if !(n.is_finite() && n > 0.0) {
                    return Ok(Err(singular));
                }
                x /= C64::new(n, 0.0);
            }
            v.set_column(k, &x);
        }
        // Residual of the eigen-pairs, relative to ‖B‖.
        let mut r = bc * v;
        for k in 0..N {
            let col = v.column(k) * lambda[k];
            r.column_mut(k).sub_assign(&col);
        }
        let residual = norm1_cols(&r) / norm_b;
        if residual.is_nan() || residual > 1e-10 {
            return Ok(Err(FallbackReason::InaccurateEigenvectors { residual }));
        }
        let mut v_inv = SMatrix::<C64, N, N>::identity();
        let mut v_work = v;
        if !solve_in_place(&mut v_work, &mut v_inv) {
            return Ok(Err(FallbackReason::IllConditioned {
                condition: f64::INFINITY,
            }));
        }
        let condition = norm1_cols(&v) * norm1_cols(&v_inv);
        if condition.is_nan() || condition > max_condition {
            return Ok(Err(FallbackReason::IllConditioned { condition }));
        }
        Ok(Ok(Self {
            lambda,
            v,
            v_inv,
            d,
            condition,
        }))
    }

    /// The eigenvalues λₖ of A.
    pub fn eigenvalues(&self) -> &SVector<C64, N> {
        &self.lambda
    }

    /// κ₁(V) of the column-normalised eigenvector matrix of the balanced A.
    pub fn condition(&self) -> f64 {
        self.condition
    }

    /// The spectral radius ρ = maxₖ |λₖ|.
    pub fn spectral_radius(&self) -> f64 {
        self.lambda.iter().map(|l| l.norm()).fold(0.0, f64::max)
    }

    /// y(t) = c·x(t) from x(0) = x₀, summed over every mode.
    pub fn output_at(&self, x0: &SVector<f64, N>, output: &SVector<f64, N>, t: f64) -> f64 {
        let (cv, beta) = self.projections(x0, output);
        (0..N)
            .map(|k| (cv[k] * beta[k] * (self.lambda[k] * t).exp()).re)
            .sum()
    }

    /// ∂y(t)/∂p at fixed t for x′ = A(p) x, given ∂A/∂p (exact, no finite differences).
    ///
    /// With B = D⁻¹AD and D held fixed, ∂z(t) = ∫₀ᵗ e^{B(t−s)} ∂B e^{Bs} z₀ ds
    /// = V (G ∘ Φ(t)) V⁻¹ z₀, G = V⁻¹ (D⁻¹ ∂A D) V, Φₖₗ(t) = (e^{λₖt} − e^{λₗt})/(λₖ − λₗ)
    /// (t e^{λt} for λₖ = λₗ). At an interior extremum tᵢ(p) of y, y′(tᵢ) = 0, so this is also
    /// d y(tᵢ(p); p)/dp (envelope theorem), the gradient of a peak.
    ///
    /// Round-off: Φₖₗ loses ε/|λₖ − λₗ|t relative for close eigenvalues; below
    /// |λₖ − λₗ| t = 10⁻⁶ the midpoint form t e^{(λₖ+λₗ)t/2} is used, whose error is
    /// (|λₖ − λₗ| t)²/24 ≤ 5·10⁻¹⁴ relative.
    pub fn output_sensitivity(
        &self,
        x0: &SVector<f64, N>,
        output: &SVector<f64, N>,
        da: &SMatrix<f64, N, N>,
        t: f64,
    ) -> f64 {
        let mut out = [0.0];
        self.output_sensitivities(x0, output, da, &[t], &mut out);
        out[0]
    }

    /// [`Self::output_sensitivity`] at several times, `out[i]` = ∂y(`times[i]`)/∂p; the
    /// projection G = V⁻¹ ∂B V is formed once for all of them.
    ///
    /// # Panics
    /// If `out` is shorter than `times`.
    pub fn output_sensitivities(
        &self,
        x0: &SVector<f64, N>,
        output: &SVector<f64, N>,
        da: &SMatrix<f64, N, N>,
        times: &[f64],
        out: &mut [f64],
    ) {
        let (cv, beta) = self.projections(x0, output);
        let db =
            SMatrix::<C64, N, N>::from_fn(|i, j| C64::new(da[(i, j)] * self.d[j] / self.d[i], 0.0));
        let mut g = self.v_inv * db * self.v;
        // Fold the projections in once: Gₖₗ ← (c·vₖ) Gₖₗ βₗ.
        for k in 0..N {
            for l in 0..N {
                g[(k, l)] *= cv[k] * beta[l];
            }
        }
        for (&t, o) in times.iter().zip(out.iter_mut()) {
            let e: [C64; N] = std::array::from_fn(|k| (self.lambda[k] * t).exp());
            let mut sum = C64::new(0.0, 0.0);
            for k in 0..N {
                for l in 0..N {
                    let dl = self.lambda[k] - self.lambda[l];
                    let phi = if (dl * t).norm() < 1e-6 {
                        ((self.lambda[k] + self.lambda[l]) * (0.5 * t)).exp() * t
                    } else {
                        (e[k] - e[l]) / dl
                    };
                    sum += g[(k, l)] * phi;
                }
            }
            *o = sum.re;
        }
    }

    /// (c_z·vₖ)ₖ and β = V⁻¹z₀ for z₀ = D⁻¹x₀, c_z = Dc.
    fn projections(
        &self,
        x0: &SVector<f64, N>,
        output: &SVector<f64, N>,
    ) -> (SVector<C64, N>, SVector<C64, N>) {
        let z0 = x0.component_div(&self.d).map(|x| C64::new(x, 0.0));
        let cz = output.component_mul(&self.d).map(|x| C64::new(x, 0.0));
        (self.v.transpose() * cz, self.v_inv * z0)
    }

    /// The output's modal terms: (rₖ, λₖ, weight), one per real eigenvalue (weight 1) and one
    /// per conjugate pair (the member with λ.im > 0, weight 2), with y(t) = Σ weight·Re(rₖe^{λₖt}).
    pub fn output_terms(
        &self,
        x0: &SVector<f64, N>,
        output: &SVector<f64, N>,
    ) -> Vec<(C64, C64, f64)> {
        let z0 = x0.component_div(&self.d).map(|x| C64::new(x, 0.0));
        let beta = self.v_inv * z0;
        let cz = output.component_mul(&self.d).map(|x| C64::new(x, 0.0));
        (0..N)
            .filter(|&k| self.lambda[k].im >= 0.0)
            .map(|k| {
                let r = self.v.column(k).dot(&cz) * beta[k];
                let weight = if self.lambda[k].im > 0.0 { 2.0 } else { 1.0 };
                (r, self.lambda[k], weight)
            })
            .collect()
    }
}

/// The output's modal terms as [`ModalDecomposition::output_terms`], in a stack array: the
/// first `count` entries are used.
struct Terms<const N: usize> {
    terms: [(C64, C64, f64); N],
    count: usize,
}

impl<const N: usize> ModalDecomposition<N> {
    fn terms(&self, x0: &SVector<f64, N>, output: &SVector<f64, N>) -> Terms<N> {
        let (cv, beta) = self.projections(x0, output);
        let mut terms = [(C64::new(0.0, 0.0), C64::new(0.0, 0.0), 0.0); N];
        let mut count = 0;
        for k in 0..N {
            let l = self.lambda[k];
            if l.im >= 0.0 {
                let weight = if l.im > 0.0 { 2.0 } else { 1.0 };
                terms[count] = (cv[k] * beta[k], l, weight);
                count += 1;
            }
        }
        Terms { terms, count }
    }
}

/// Streams the metrics of y(t) = Σ weight·Re(rₖ e^{λₖt}) over [0, window] (see the module docs).
///
/// Per step: one complex product per term to advance wₖ = rₖe^{λₖtₖ}, and y, y′, y″ at the
/// step's end as Re Σ wₖ (μₖʲ/j!) for j ≤ 2. The table μₖʲ/j! is the same on every step, so
/// the Taylor polynomial of an event step costs two real products per term and coefficient.
fn modal_metrics<const N: usize>(
    terms: &Terms<N>,
    window: f64,
    band: f64,
    max_step_norm: f64,
    record: bool,
    initial: [f64; 3],
) -> Result<ResponseAnalysis, SolverError> {
    let m = terms.count.min(N);
    let terms = &terms.terms[..m];
    let rho = terms.iter().map(|t| t.1.norm()).fold(0.0, f64::max);
    let n = (window * rho / max_step_norm).ceil().max(1.0);
    if n > 1e8 {
        return Err(SolverError::InvalidSetting {
            name: "window",
            value: window,
            reason: "needs more than 10^8 modal steps; the spectral radius of A is too large",
        });
    }
    let n_steps = n as usize;
    let h = window / n;
    let len = taylor_degree(rho * h) + 1;
    // Real and imaginary parts in separate arrays over all N slots (slots past the terms stay
    // zero and contribute nothing), so that every loop below has a constant trip count and
    // compiles to straight-line vector code.
    let (mut wre, mut wim) = ([0.0; N], [0.0; N]);
    let (mut ere, mut eim) = ([0.0; N], [0.0; N]);
    // table[j][k] = μₖʲ/j!, μₖ = λₖh; at least three rows for y, y′, y″ at the step ends.
    let rows = len.clamp(3, MAX_COEFFS);
    let (mut tre, mut tim) = ([[0.0; N]; MAX_COEFFS], [[0.0; N]; MAX_COEFFS]);
    for (k, &(r, l, weight)) in terms.iter().enumerate() {
        let w0 = r * weight;
        (wre[k], wim[k]) = (w0.re, w0.im);
        let mu = l * h;
        let e = mu.exp();
        (ere[k], eim[k]) = (e.re, e.im);
        let mut t = C64::new(1.0, 0.0);
        for j in 0..rows {
            if j > 0 {
                t = t * mu * (1.0 / j as f64);
            }
            (tre[j][k], tim[j][k]) = (t.re, t.im);
        }
    }
    // Re Σₖ wₖ tₖ for row j of the table, summed in four interleaved partial sums.
    let re_dot = |wre: &[f64; N], wim: &[f64; N], j: usize| -> f64 {
        let (a, b) = (&tre[j], &tim[j]);
        let mut part = [0.0; 4];
        for k in 0..N {
            part[k % 4] += wre[k] * a[k] - wim[k] * b[k];
        }
        (part[0] + part[1]) + (part[2] + part[3])
    };
    let ends = |wre: &[f64; N], wim: &[f64; N]| {
        let mut part = [0.0; 4];
        for k in 0..N {
            part[k % 4] += wre[k];
        }
        StepEnd {
            y: (part[0] + part[1]) + (part[2] + part[3]),
            dy: re_dot(wre, wim, 1),
            ddy: 2.0 * re_dot(wre, wim, 2),
        }
    };
    let mut acc = MetricsAccumulator::new(band, record);
    // At t = 0 the exact y, y′, y″ = c·x₀, c·Ax₀, c·A²x₀ replace the modal sums: where they
    // are exactly 0 (ψ′(0) = 0 from a state with ψ′ = 0) the sums give ±10⁻¹⁹ of random sign,
    // which would make the metrics count a spurious extremum at t = 0.
    let [y0, dy0, ddy0] = initial;
    let mut start = StepEnd {
        y: y0,
        dy: dy0 * h,
        ddy: ddy0 * h * h,
    };
    // The step's polynomial from its start time and modal weights.
    let build = |t0: f64, wre: &[f64; N], wim: &[f64; N]| {
        let mut c = [0.0; MAX_COEFFS];
        for (j, cj) in c[..len].iter_mut().enumerate() {
            *cj = re_dot(wre, wim, j);
        }
        OutputSegment::from_array(t0, h, c, len)
    };
    // The start time and weights of the step whose band exit is pending (its polynomial is
    // built once, after the run).
    let mut kept = None;
    for k in 0..n_steps {
        let (mut nre, mut nim) = ([0.0; N], [0.0; N]);
        for j in 0..N {
            nre[j] = wre[j] * ere[j] - wim[j] * eim[j];
            nim[j] = wre[j] * eim[j] + wim[j] * ere[j];
        }
        let end = ends(&nre, &nim);
        if !(end.y.is_finite() && end.dy.is_finite()) {
            return Err(SolverError::NonFiniteState {
                t: (k + 1) as f64 * h,
                index: 0,
            });
        }
        let t0 = k as f64 * h;
        if acc.push_lazy(t0, h, start, end, || build(t0, &wre, &wim)) {
            kept = Some((t0, wre, wim));
        }
        start = end;
        (wre, wim) = (nre, nim);
    }
    let kept = kept.map(|(t0, wre, wim)| build(t0, &wre, &wim));
    Ok(acc.finish_kept(IntegrationStatus::Completed, kept))
}

/// y, y′, y″ at t = 0: c·x₀, c·Ax₀, c·A²x₀.
fn initial_derivatives<const N: usize>(a: &SMatrix<f64, N, N>, spec: &ResponseSpec<N>) -> [f64; 3] {
    let ax = a * spec.x0;
    [
        spec.output.dot(&spec.x0),
        spec.output.dot(&ax),
        spec.output.dot(&(a * ax)),
    ]
}

impl<const N: usize> ModalDecomposition<N> {
    /// Metrics and every extremum (time order) of the response of x′ = A x from this
    /// decomposition of A (no fallback: the decomposition exists), on the grid of
    /// `max_step_norm` radians per step (θ_max, in (0, 4]).
    ///
    /// `a` must be the matrix this decomposition was made from: only y, y′, y″ at t = 0 are
    /// taken from it (see the module docs).
    pub fn analyse(
        &self,
        a: &SMatrix<f64, N, N>,
        spec: &ResponseSpec<N>,
        max_step_norm: f64,
    ) -> Result<ResponseAnalysis, SolverError> {
        spec.validate()?;
        if !(max_step_norm > 0.0 && max_step_norm <= crate::linear::MAX_STEP_NORM) {
            return Err(SolverError::InvalidSetting {
                name: "max_step_norm",
                value: max_step_norm,
                reason: "must be in (0, 4]",
            });
        }
        let terms = self.terms(&spec.x0, &spec.output);
        modal_metrics::<N>(
            &terms,
            spec.window,
            spec.band,
            max_step_norm,
            true,
            initial_derivatives(a, spec),
        )
    }
}

/// The response metrics of x′ = A x by the modal sum, falling back to the exact propagator
/// where the eigenvector matrix is ill-conditioned; returns which path was taken.
///
/// Agrees with [`evaluate_response_exact`] to round-off on the modal path (tested to 10⁻¹⁰ on
/// random gear devices).
pub fn evaluate_response_modal<const N: usize>(
    a: &SMatrix<f64, N, N>,
    spec: &ResponseSpec<N>,
    settings: &ModalSettings,
) -> Result<(ResponseMetrics, ModalPath), SolverError> {
    settings.validate()?;
    spec.validate()?;
    match ModalDecomposition::new(a, settings.max_condition)? {
        Ok(dec) => {
            let terms = dec.terms(&spec.x0, &spec.output);
            let m = modal_metrics::<N>(
                &terms,
                spec.window,
                spec.band,
                settings.max_step_norm,
                false,
                initial_derivatives(a, spec),
            )?
            .metrics;
            Ok((
                m,
                ModalPath::Modal {
                    condition: dec.condition,
                },
            ))
        }
        Err(reason) => Ok((
            evaluate_response_exact(a, spec, &settings.fallback)?,
            ModalPath::Fallback(reason),
        )),
    }
}

/// Metrics and every extremum (time order) of the response of x′ = A x, modal path with the
/// same fallback as [`evaluate_response_modal`].
pub fn analyse_response_modal<const N: usize>(
    a: &SMatrix<f64, N, N>,
    spec: &ResponseSpec<N>,
    settings: &ModalSettings,
) -> Result<(ResponseAnalysis, ModalPath), SolverError> {
    settings.validate()?;
    spec.validate()?;
    match ModalDecomposition::new(a, settings.max_condition)? {
        Ok(dec) => {
            let terms = dec.terms(&spec.x0, &spec.output);
            let r = modal_metrics::<N>(
                &terms,
                spec.window,
                spec.band,
                settings.max_step_norm,
                true,
                initial_derivatives(a, spec),
            )?;
            Ok((
                r,
                ModalPath::Modal {
                    condition: dec.condition,
                },
            ))
        }
        Err(reason) => {
            let traj = propagate_exact(a, &spec.x0, spec.window, &settings.fallback)?;
            Ok((
                analyse(&traj, &spec.output, spec.band, IntegrationStatus::Completed)?,
                ModalPath::Fallback(reason),
            ))
        }
    }
}
