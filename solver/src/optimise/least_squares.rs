//! Bounded nonlinear least squares: Levenberg–Marquardt steps solved as Clarabel QPs.
//!
//! Minimises F(x) = ½‖r(x)‖² over the bounds, in scaled coordinates s. At s with Jacobian J
//! (finite differences, [`FdSettings`]) each iteration solves
//!
//! min ½‖J d + r‖² + ½ μ ‖d‖²   s.t.   l − s ≤ d ≤ u − s,
//!
//! i.e. the QP with P = JᵀJ + μI and q = Jᵀr, by [`solve_qp`]. With the gain ratio
//! ϱ = (F(s) − F(s + d)) / (L(0) − L(d)), L(d) = ½‖J d + r‖², the step is accepted if ϱ > 0 and
//! μ ← μ · max(⅓, 1 − (2ϱ − 1)³), ν ← 2; otherwise μ ← μ ν, ν ← 2ν (Nielsen's update);
//! μ₀ = `initial_damping` · maxⱼ (JᵀJ)ⱼⱼ.
//!
//! Stopping: the projected gradient (components of Jᵀr that push into an active bound
//! dropped) ‖·‖∞ ≤ `gradient_tolerance`; ‖d‖∞ ≤ `step_tolerance` · (‖s‖∞ + `step_tolerance`);
//! an accepted step reducing F by ≤ `cost_tolerance` · F; iteration and evaluation limits.
//!
//! Optionally a [`pattern_search`] on F runs first as a global start.
//!
//! Identifiability report at the solution: the singular values of J (scaled coordinates;
//! a small one means a poorly determined direction), and, if m > n and J has full rank,
//! approximate standard errors of x from cov(s) ≈ σ̂² (JᵀJ)⁻¹, σ̂² = 2F/(m − n), mapped to
//! physical units with dx/ds.
//!
//! Defaults: `max_iterations` 100, `max_evaluations` 100·(2N + 1), tolerances 1e-10 (gradient,
//! step) and 1e-14 (cost), `initial_damping` 1e-3, central differences with h = 1e-6.
//!
//! ## Reference
//! - J. J. Moré, "The Levenberg–Marquardt algorithm: implementation and theory", in Numerical
//!   Analysis, Lecture Notes in Mathematics 630, Springer (1978) 105–116.
//! - H. B. Nielsen, "Damping parameter in Marquardt's method", IMM-REP-1999-05, DTU (1999).
//! - P. J. Goulart, Y. Chen, "Clarabel: An interior-point solver for conic programs with
//!   quadratic objectives", arXiv:2405.12762 (2024).

use nalgebra::{DMatrix, DVector};

use super::auglag::positive;
use super::error::OptimError;
use super::fd::FdSettings;
use super::fd::{FdBuffers, jacobian};
use super::pattern::{PatternSearchSettings, pattern_search, zero_limit};
use super::problem::Problem;
use super::qp::{Qp, QpStatus, solve_qp};
use super::space::Space;

/// A residual function r(x) ∈ Rᵐ.
pub trait Residuals {
    /// Number m of residuals.
    fn num_residuals(&self) -> usize;
    /// Writes r(x) into `r` (length m).
    fn residuals(&mut self, x: &[f64], r: &mut [f64]);
}

/// Residuals from a closure `r(x, out)`.
#[derive(Debug, Clone)]
pub struct ResidualFn<F> {
    /// Number of residuals the closure writes.
    pub num_residuals: usize,
    /// The closure.
    pub function: F,
}

impl<F: FnMut(&[f64], &mut [f64])> Residuals for ResidualFn<F> {
    fn num_residuals(&self) -> usize {
        self.num_residuals
    }
    fn residuals(&mut self, x: &[f64], r: &mut [f64]) {
        (self.function)(x, r)
    }
}

/// Settings of [`least_squares`]; build with [`LeastSquaresSettings::builder`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LeastSquaresSettings {
    /// Iteration limit. Default 100.
    pub max_iterations: usize,
    /// Evaluation limit (residual vectors, including finite differences); `None` =
    /// 100·(2N + 1).
    pub max_evaluations: Option<usize>,
    /// Projected-gradient tolerance. Default 1e-10.
    pub gradient_tolerance: f64,
    /// Relative step tolerance. Default 1e-10.
    pub step_tolerance: f64,
    /// Relative cost-decrease tolerance. Default 1e-14.
    pub cost_tolerance: f64,
    /// τ in μ₀ = τ · max diag(JᵀJ). Default 1e-3.
    pub initial_damping: f64,
    /// Finite-difference settings.
    pub fd: FdSettings,
    /// Run a pattern search on F first (`None` = no global start). Default `None`.
    pub global_start: Option<PatternSearchSettings>,
}

impl Default for LeastSquaresSettings {
    fn default() -> Self {
        Self {
            max_iterations: 100,
            max_evaluations: None,
            gradient_tolerance: 1e-10,
            step_tolerance: 1e-10,
            cost_tolerance: 1e-14,
            initial_damping: 1e-3,
            fd: FdSettings::default(),
            global_start: None,
        }
    }
}

impl LeastSquaresSettings {
    /// A builder starting from the defaults.
    pub fn builder() -> LeastSquaresBuilder {
        LeastSquaresBuilder(Self::default())
    }

    /// Checks every setting; names the first bad one.
    pub fn validate(&self) -> Result<(), OptimError> {
        if self.max_iterations == 0 {
            return Err(zero_limit("max_iterations"));
        }
        if self.max_evaluations == Some(0) {
            return Err(zero_limit("max_evaluations"));
        }
        positive("gradient_tolerance", self.gradient_tolerance)?;
        positive("step_tolerance", self.step_tolerance)?;
        positive("cost_tolerance", self.cost_tolerance)?;
        positive("initial_damping", self.initial_damping)?;
        self.fd.validate()?;
        if let Some(ps) = &self.global_start {
            ps.validate()?;
        }
        Ok(())
    }
}

/// Validating builder for [`LeastSquaresSettings`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LeastSquaresBuilder(LeastSquaresSettings);

impl LeastSquaresBuilder {
    /// Sets `max_iterations`.
    pub fn max_iterations(mut self, v: usize) -> Self {
        self.0.max_iterations = v;
        self
    }
    /// Sets `max_evaluations`.
    pub fn max_evaluations(mut self, v: usize) -> Self {
        self.0.max_evaluations = Some(v);
        self
    }
    /// Sets `gradient_tolerance`.
    pub fn gradient_tolerance(mut self, v: f64) -> Self {
        self.0.gradient_tolerance = v;
        self
    }
    /// Sets `step_tolerance`.
    pub fn step_tolerance(mut self, v: f64) -> Self {
        self.0.step_tolerance = v;
        self
    }
    /// Sets `cost_tolerance`.
    pub fn cost_tolerance(mut self, v: f64) -> Self {
        self.0.cost_tolerance = v;
        self
    }
    /// Sets `initial_damping`.
    pub fn initial_damping(mut self, v: f64) -> Self {
        self.0.initial_damping = v;
        self
    }
    /// Sets the finite-difference settings.
    pub fn fd(mut self, v: FdSettings) -> Self {
        self.0.fd = v;
        self
    }
    /// Runs a pattern search with these settings first.
    pub fn global_start(mut self, v: PatternSearchSettings) -> Self {
        self.0.global_start = Some(v);
        self
    }
    /// Validates and returns the settings.
    pub fn build(self) -> Result<LeastSquaresSettings, OptimError> {
        self.0.validate()?;
        Ok(self.0)
    }
}

/// How a least-squares run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LeastSquaresStatus {
    /// Projected gradient below `gradient_tolerance`.
    Gradient,
    /// Step below `step_tolerance`.
    Step,
    /// Cost decrease below `cost_tolerance`.
    Cost,
    /// Iteration limit reached.
    MaxIterations,
    /// Evaluation limit reached.
    MaxEvaluations,
    /// A finite-difference residual was not finite at the current point.
    DerivativeFailed,
    /// The residuals at the start are not finite.
    NonFiniteStart,
    /// Clarabel did not solve a step QP even with heavy damping.
    QpFailed,
}

/// Outcome of [`least_squares`].
#[derive(Debug, Clone, PartialEq)]
pub struct LeastSquaresResult {
    /// The solution (physical coordinates).
    pub x: Vec<f64>,
    /// r(x).
    pub residuals: Vec<f64>,
    /// F(x) = ½‖r(x)‖².
    pub cost: f64,
    /// How the run ended.
    pub status: LeastSquaresStatus,
    /// Levenberg–Marquardt iterations (QPs solved).
    pub iterations: usize,
    /// Residual evaluations, including finite differences and the global start.
    pub evaluations: usize,
    /// Clarabel's status of the last QP.
    pub qp_status: Option<QpStatus>,
    /// Singular values of J at x (scaled coordinates), largest first.
    pub singular_values: Vec<f64>,
    /// Approximate standard errors of x (physical units), if m > n and J has full rank.
    pub std_errors: Option<Vec<f64>>,
}

/// The cost F as a [`Problem`], for the global pattern search.
struct CostProblem<'a, R: Residuals + ?Sized> {
    res: &'a mut R,
    r: Vec<f64>,
}

impl<R: Residuals + ?Sized> Problem for CostProblem<'_, R> {
    fn evaluate(&mut self, x: &[f64], _c: &mut [f64]) -> f64 {
        self.res.residuals(x, &mut self.r);
        half_sq(&self.r)
    }
}

fn half_sq(r: &[f64]) -> f64 {
    let v = 0.5 * r.iter().map(|x| x * x).sum::<f64>();
    if v.is_finite() { v } else { f64::INFINITY }
}

/// Minimises ½‖r(x)‖² over `space` from the physical start `x0`.
pub fn least_squares<R: Residuals + ?Sized>(
    res: &mut R,
    space: &Space,
    x0: &[f64],
    settings: &LeastSquaresSettings,
) -> Result<LeastSquaresResult, OptimError> {
    settings.validate()?;
    space.check_start(x0)?;
    let n = space.dim();
    let m = res.num_residuals();
    if m == 0 {
        return Err(OptimError::DimensionMismatch {
            what: "residual count",
            expected: 1,
            got: 0,
        });
    }
    let max_evals = settings.max_evaluations.unwrap_or(100 * (2 * n + 1));
    let mut evals = 0;
    let mut start = x0.to_vec();
    if let Some(ps) = &settings.global_start {
        let mut cp = CostProblem {
            res: &mut *res,
            r: vec![0.0; m],
        };
        let out = pattern_search(&mut cp, space, x0, ps)?;
        evals += out.evaluations;
        start = out.x;
    }

    let (lo, hi) = (space.lower_scaled(), space.upper_scaled());
    let mut x_phys = vec![0.0; n];
    let mut eval_r = |s: &[f64], r: &mut [f64], evals: &mut usize| -> bool {
        space.to_physical(s, &mut x_phys);
        *evals += 1;
        res.residuals(&x_phys, r);
        r.iter().all(|v| v.is_finite())
    };

    let mut s = vec![0.0; n];
    space.to_scaled(&start, &mut s);
    space.project(&mut s);
    let mut r = vec![0.0; m];
    let finite = eval_r(&s, &mut r, &mut evals);
    let mut cost = half_sq(&r);
    let mut jac = DMatrix::zeros(m, n);
    let mut fd_buf = FdBuffers::default();
    let mut rt = vec![0.0; m];
    let (mut mu, mut nu) = (0.0, 2.0);
    let mut iterations = 0;
    let mut qp_status = None;
    let mut have_jac = false;
    let mut jac_ok = true;

    let status = if !finite {
        LeastSquaresStatus::NonFiniteStart
    } else {
        loop {
            if !have_jac {
                if evals + settings.fd.evals(n) > max_evals {
                    break LeastSquaresStatus::MaxEvaluations;
                }
                let r0 = r.clone();
                let mut count = 0;
                jac_ok = jacobian(
                    &s,
                    &r0,
                    (lo, hi),
                    &settings.fd,
                    &mut fd_buf,
                    |p, out| eval_r(p, out, &mut count),
                    &mut jac,
                );
                evals += count;
                if !jac_ok {
                    break LeastSquaresStatus::DerivativeFailed;
                }
                have_jac = true;
                if iterations == 0 {
                    let jtj = jac.transpose() * &jac;
                    mu = settings.initial_damping * jtj.diagonal().max().max(1e-300);
                }
            }
            let rv = DVector::from_column_slice(&r);
            let grad = jac.transpose() * &rv;
            let pg = (0..n).fold(0.0_f64, |acc, j| {
                let gj = grad[j];
                let blocked = (s[j] <= lo[j] && gj > 0.0) || (s[j] >= hi[j] && gj < 0.0);
                if blocked { acc } else { acc.max(gj.abs()) }
            });
            if pg <= settings.gradient_tolerance {
                break LeastSquaresStatus::Gradient;
            }
            if iterations >= settings.max_iterations {
                break LeastSquaresStatus::MaxIterations;
            }
            if evals + 1 > max_evals {
                break LeastSquaresStatus::MaxEvaluations;
            }
            iterations += 1;
            let jtj = jac.transpose() * &jac;
            let p = &jtj + DMatrix::identity(n, n) * mu;
            let lower = DVector::from_iterator(n, (0..n).map(|j| lo[j] - s[j]));
            let upper = DVector::from_iterator(n, (0..n).map(|j| hi[j] - s[j]));
            let sol = solve_qp(&Qp::new(p, grad.clone()).with_bounds(lower, upper))?;
            qp_status = Some(sol.status);
            if !sol.is_solved() {
                mu *= nu;
                nu *= 2.0;
                if mu > 1e30 {
                    break LeastSquaresStatus::QpFailed;
                }
                continue;
            }
            let d = sol.x;
            let s_norm = s.iter().fold(0.0_f64, |a, v| a.max(v.abs()));
            if d.amax() <= settings.step_tolerance * (s_norm + settings.step_tolerance) {
                break LeastSquaresStatus::Step;
            }
            let mut trial: Vec<f64> = s.iter().zip(d.iter()).map(|(a, b)| a + b).collect();
            space.project(&mut trial);
            let ok = eval_r(&trial, &mut rt, &mut evals);
            let cost_t = if ok { half_sq(&rt) } else { f64::INFINITY };
            let jd = &jac * &d;
            let predicted = -(grad.dot(&d) + 0.5 * jd.norm_squared());
            let gain = if predicted > 0.0 {
                (cost - cost_t) / predicted
            } else {
                -1.0
            };
            if gain > 0.0 && cost_t < cost {
                let decrease = cost - cost_t;
                s = trial;
                std::mem::swap(&mut r, &mut rt);
                cost = cost_t;
                have_jac = false;
                mu *= (1.0_f64 / 3.0).max(1.0 - (2.0 * gain - 1.0).powi(3));
                nu = 2.0;
                if decrease <= settings.cost_tolerance * cost {
                    break LeastSquaresStatus::Cost;
                }
            } else {
                mu *= nu;
                nu *= 2.0;
            }
        }
    };

    // Identifiability report from the Jacobian at s (recompute if it is stale).
    let mut singular_values = Vec::new();
    let mut std_errors = None;
    // This may cost one Jacobian beyond `max_evaluations`: the report is worth it.
    if finite && jac_ok {
        if !have_jac {
            let r0 = r.clone();
            let mut count = 0;
            have_jac = jacobian(
                &s,
                &r0,
                (lo, hi),
                &settings.fd,
                &mut fd_buf,
                |p, out| eval_r(p, out, &mut count),
                &mut jac,
            );
            evals += count;
        }
        if have_jac {
            let svd = jac.clone().svd(false, true);
            let mut sv: Vec<f64> = svd.singular_values.iter().copied().collect();
            sv.sort_by(|a, b| b.total_cmp(a));
            let smax = sv.first().copied().unwrap_or(0.0);
            let full_rank = sv.len() == n && sv.iter().all(|&x| x > smax * 1e-12 && x > 0.0);
            if m > n && full_rank {
                let var = 2.0 * cost / (m - n) as f64;
                let vt = svd.v_t.as_ref().expect("requested");
                let mut dxds = vec![0.0; n];
                space.dx_ds(&s, &mut dxds);
                let errs = (0..n)
                    .map(|j| {
                        // (JᵀJ)⁻¹ = V Σ⁻² Vᵀ; its j-th diagonal entry.
                        let d: f64 = (0..n)
                            .map(|k| vt[(k, j)].powi(2) / svd.singular_values[k].powi(2))
                            .sum();
                        (var * d).sqrt() * dxds[j].abs()
                    })
                    .collect();
                std_errors = Some(errs);
            }
            singular_values = sv;
        }
    }

    let mut x = vec![0.0; n];
    space.to_physical(&s, &mut x);
    Ok(LeastSquaresResult {
        x,
        residuals: r,
        cost,
        status,
        iterations,
        evaluations: evals,
        qp_status,
        singular_values,
        std_errors,
    })
}
