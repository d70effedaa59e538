//! Constrained refinement: trust-region SQP steps, each QP solved by Clarabel.
//!
//! Around a point s (scaled coordinates), with central finite-difference gradient g of f and
//! Jacobian J of c (step `fd.step`, see [`FdSettings`]), each iteration solves the elastic QP
//!
//! min ½ dᵀH d + gᵀd + σ Σᵢ tᵢ   s.t.   cᵢ + Jᵢ d − tᵢ ≤ τ,  t ≥ 0,
//!                                     max(l − s, −Δ) ≤ d ≤ min(u − s, Δ)
//!
//! over the constraints i that the linear model can activate within the trust region
//! (cᵢ + ‖Jᵢ‖₁ Δ ≥ 0, the "near-active" set; the others are still checked at the trial point),
//! with τ = v, the current violation, if that is within `constraint_tolerance` (a step may keep
//! but not raise it) and τ = 0 otherwise.
//! The slacks t keep the QP feasible from an infeasible start; σ = `elastic_weight` ·
//! ‖g‖₂ / minᵢ ‖Jᵢ‖₂ exceeds the multipliers at a regular KKT point, so t = 0 whenever the
//! linearised constraints are compatible. H is a damped-BFGS (Powell) approximation of the
//! Hessian of the Lagrangian, started at (‖g‖∞ / Δ₀) I.
//!
//! Acceptance (the guarantee): with v = maxᵢ max(0, cᵢ) and feasibility meaning
//! v ≤ `constraint_tolerance`, a trial point is accepted only if
//! - the current point is feasible: v_trial ≤ v_current and f_trial < f_current;
//! - the current point is infeasible: v_trial < v_current.
//!
//! So the returned point is never less feasible than the start, and never has a larger
//! objective when the start is feasible. A rejected step shrinks Δ to half the step length;
//! an accepted one with ratio actual/predicted reduction (of f when feasible, of v against
//! its linearisation otherwise) > 0.75 at the trust-region boundary doubles Δ (at most
//! `max_radius`), one with ratio < 0.25 halves it.
//!
//! If the trial point violates a constraint more than allowed, one second-order correction is
//! tried: each linearised constraint is tightened by the linearisation error observed at the
//! trial point, cᵢ(s + d) − cᵢ(s) − Jᵢ d, and the QP re-solved (one more evaluation).
//!
//! KKT residual at the current point, with least-squares multipliers over the ε-active set
//! (constraints with cᵢ ≥ −`constraint_tolerance`, bounds within 1e-8): (λ, ν_l, ν_u) ≥ 0
//! minimising ½‖g + Jᵀλ − ν_l + ν_u‖² (a small Clarabel QP, independent of the trust region).
//! Stationarity is ‖g + Jᵀλ − ν_l + ν_u‖∞, complementarity max(|λᵢ cᵢ|, ν_l,ⱼ (sⱼ − lⱼ),
//! ν_u,ⱼ (uⱼ − sⱼ)), feasibility v. The run stops when
//! stationarity and complementarity are ≤ `kkt_tolerance` at a feasible point, when
//! Δ < `min_radius`, or at the iteration/evaluation limits. Everything is in scaled coordinates.
//!
//! Defaults: Δ₀ = 0.05, `min_radius` 1e-9, `max_radius` 0.5, `kkt_tolerance` 1e-6,
//! `max_iterations` 50, `max_evaluations` 50·(2N + 1), constraint tolerance 1e-6,
//! `elastic_weight` 100, central differences with h = 1e-6.
//!
//! ## Reference
//! - J. Nocedal, S. J. Wright, "Numerical Optimization", 2nd ed., Springer (2006), ch. 18
//!   (SQP, elastic mode, damped BFGS).
//! - A. R. Conn, N. I. M. Gould, Ph. L. Toint, "Trust-Region Methods", SIAM (2000).
//! - P. J. Goulart, Y. Chen, "Clarabel: An interior-point solver for conic programs with
//!   quadratic objectives", arXiv:2405.12762 (2024).

use nalgebra::{DMatrix, DVector};

use super::auglag::positive;
use super::error::OptimError;
use super::fd::FdSettings;
use super::fd::{FdBuffers, jacobian};
use super::pattern::zero_limit;
use super::problem::{Evaluator, Problem, max_violation};
use super::qp::{Qp, QpStatus, solve_qp};
use super::space::Space;

/// Settings of [`refine`]; build with [`RefineSettings::builder`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RefineSettings {
    /// Initial trust-region radius Δ₀ (∞-norm, scaled units). Default 0.05.
    pub initial_radius: f64,
    /// Stop when Δ falls below this. Default 1e-9.
    pub min_radius: f64,
    /// Largest Δ. Default 0.5.
    pub max_radius: f64,
    /// KKT tolerance on stationarity and complementarity. Default 1e-6.
    pub kkt_tolerance: f64,
    /// Largest violation counted as feasible. Default 1e-6.
    pub constraint_tolerance: f64,
    /// Iteration (QP) limit. Default 50.
    pub max_iterations: usize,
    /// Evaluation limit; `None` = 50·(2N + 1).
    pub max_evaluations: Option<usize>,
    /// Relative weight of the elastic slacks. Default 100.
    pub elastic_weight: f64,
    /// Finite-difference settings.
    pub fd: FdSettings,
}

impl Default for RefineSettings {
    fn default() -> Self {
        Self {
            initial_radius: 0.05,
            min_radius: 1e-9,
            max_radius: 0.5,
            kkt_tolerance: 1e-6,
            constraint_tolerance: 1e-6,
            max_iterations: 50,
            max_evaluations: None,
            elastic_weight: 100.0,
            fd: FdSettings::default(),
        }
    }
}

impl RefineSettings {
    /// A builder starting from the defaults.
    pub fn builder() -> RefineBuilder {
        RefineBuilder(Self::default())
    }

    /// Checks every setting; names the first bad one.
    pub fn validate(&self) -> Result<(), OptimError> {
        positive("initial_radius", self.initial_radius)?;
        positive("min_radius", self.min_radius)?;
        positive("max_radius", self.max_radius)?;
        positive("kkt_tolerance", self.kkt_tolerance)?;
        positive("constraint_tolerance", self.constraint_tolerance)?;
        positive("elastic_weight", self.elastic_weight)?;
        if self.max_radius < self.initial_radius {
            return Err(OptimError::InvalidSetting {
                name: "max_radius",
                value: self.max_radius,
                reason: "must be at least initial_radius",
            });
        }
        if self.max_iterations == 0 {
            return Err(zero_limit("max_iterations"));
        }
        if self.max_evaluations == Some(0) {
            return Err(zero_limit("max_evaluations"));
        }
        self.fd.validate()
    }
}

/// Validating builder for [`RefineSettings`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RefineBuilder(RefineSettings);

impl RefineBuilder {
    /// Sets `initial_radius`.
    pub fn initial_radius(mut self, v: f64) -> Self {
        self.0.initial_radius = v;
        self
    }
    /// Sets `min_radius`.
    pub fn min_radius(mut self, v: f64) -> Self {
        self.0.min_radius = v;
        self
    }
    /// Sets `max_radius`.
    pub fn max_radius(mut self, v: f64) -> Self {
        self.0.max_radius = v;
        self
    }
    /// Sets `kkt_tolerance`.
    pub fn kkt_tolerance(mut self, v: f64) -> Self {
        self.0.kkt_tolerance = v;
        self
    }
    /// Sets `constraint_tolerance`.
    pub fn constraint_tolerance(mut self, v: f64) -> Self {
        self.0.constraint_tolerance = v;
        self
    }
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
    /// Sets `elastic_weight`.
    pub fn elastic_weight(mut self, v: f64) -> Self {
        self.0.elastic_weight = v;
        self
    }
    /// Sets the finite-difference settings.
    pub fn fd(mut self, v: FdSettings) -> Self {
        self.0.fd = v;
        self
    }
    /// Validates and returns the settings.
    pub fn build(self) -> Result<RefineSettings, OptimError> {
        self.0.validate()?;
        Ok(self.0)
    }
}

/// How a refinement ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RefineStatus {
    /// Stationarity and complementarity ≤ `kkt_tolerance` at a feasible point.
    Kkt,
    /// The trust region shrank below `min_radius` (no further improving step found).
    SmallTrustRegion,
    /// Iteration limit reached.
    MaxIterations,
    /// Evaluation limit reached.
    MaxEvaluations,
    /// A finite-difference evaluation was not finite; the current point is returned.
    DerivativeFailed,
    /// The objective at the start is not finite; nothing can be done.
    NonFiniteStart,
}

/// The KKT residual of the current point (scaled coordinates).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KktResidual {
    /// ‖g + Jᵀλ − ν_l + ν_u‖∞.
    pub stationarity: f64,
    /// maxᵢ max(0, cᵢ).
    pub feasibility: f64,
    /// max(|λᵢ cᵢ|, ν_l,ⱼ (sⱼ − lⱼ), ν_u,ⱼ (uⱼ − sⱼ)).
    pub complementarity: f64,
}

/// Outcome of [`refine`].
#[derive(Debug, Clone, PartialEq)]
pub struct RefineResult {
    /// The point returned (physical coordinates); never worse or less feasible than the start.
    pub x: Vec<f64>,
    /// Objective at `x`.
    pub f: f64,
    /// Constraint values at `x`.
    pub constraints: Vec<f64>,
    /// max(0, maxᵢ cᵢ(x)).
    pub max_violation: f64,
    /// Multiplier estimates λ of the constraints from the last QP solved at `x` (0 for
    /// constraints outside the near-active set).
    pub multipliers: Vec<f64>,
    /// KKT residual at `x`, if a QP was solved there (`None` if the run ended right after
    /// moving).
    pub kkt: Option<KktResidual>,
    /// Clarabel's status of the last QP (`None` if no QP was solved).
    pub qp_status: Option<QpStatus>,
    /// How the run ended.
    pub status: RefineStatus,
    /// Number of QPs solved.
    pub iterations: usize,
    /// Number of accepted steps.
    pub accepted_steps: usize,
    /// Problem evaluations (including finite differences).
    pub evaluations: usize,
    /// Final trust-region radius.
    pub radius: f64,
}

/// Refines a point of `problem` over `space` from the physical point `x0` by trust-region SQP
/// with Clarabel QPs. Never returns a point worse or less feasible than `x0` (see the module
/// docs for the exact rule).
pub fn refine<P: Problem + ?Sized>(
    problem: &mut P,
    space: &Space,
    x0: &[f64],
    settings: &RefineSettings,
) -> Result<RefineResult, OptimError> {
    settings.validate()?;
    space.check_start(x0)?;
    let n = space.dim();
    let ctol = settings.constraint_tolerance;
    let max_evals = settings.max_evaluations.unwrap_or(50 * (2 * n + 1));
    let (lo, hi) = (space.lower_scaled().to_vec(), space.upper_scaled().to_vec());
    let mut ev = Evaluator::new(problem, space);
    let m = ev.num_constraints();

    let mut s = vec![0.0; n];
    space.to_scaled(x0, &mut s);
    space.project(&mut s);
    // The start is evaluated exactly as given, so "never worse than the start" is exact.
    let mut f = ev.eval_physical(x0);
    let mut c = ev.constraints().to_vec();
    let mut v = max_violation(&c);

    let mut delta = settings.initial_radius;
    let mut lambda = vec![0.0; m];
    let mut kkt = None;
    let mut qp_status = None;
    let (mut iterations, mut accepted) = (0, 0);
    let mut g = DVector::zeros(n);
    let mut jac = DMatrix::zeros(m, n);
    let mut grad_buf = DMatrix::zeros(1 + m, n);
    let mut hess: Option<DMatrix<f64>> = None;
    let mut fd_buf = FdBuffers::default();
    let mut need_derivatives = true;
    // The last accepted step and the derivatives before it, for the BFGS update.
    let mut last_step: Option<(DVector<f64>, DVector<f64>, DMatrix<f64>)> = None;
    let mut f0c = vec![0.0; 1 + m];
    let zero_shift = vec![0.0; m];

    let status = loop {
        if !f.is_finite() {
            break RefineStatus::NonFiniteStart;
        }
        if need_derivatives {
            if ev.evals + settings.fd.evals(n) > max_evals {
                break RefineStatus::MaxEvaluations;
            }
            f0c[0] = f;
            f0c[1..].copy_from_slice(&c);
            let ok = jacobian(
                &s,
                &f0c,
                (&lo, &hi),
                &settings.fd,
                &mut fd_buf,
                |p, out| {
                    out[0] = ev.eval(p);
                    out[1..].copy_from_slice(ev.constraints());
                    out.iter().all(|x| x.is_finite())
                },
                &mut grad_buf,
            );
            if !ok {
                break RefineStatus::DerivativeFailed;
            }
            g.copy_from(&grad_buf.row(0).transpose());
            jac.copy_from(&grad_buf.rows(1, m));
            need_derivatives = false;

            // Least-squares multipliers and the KKT residual at s.
            let (mult, res, status) = kkt_multipliers(&g, &jac, &c, &s, (&lo, &hi), v, ctol)?;
            qp_status = Some(status);
            kkt = Some(res);
            lambda.copy_from_slice(&mult);
            if v <= ctol
                && res.stationarity <= settings.kkt_tolerance
                && res.complementarity <= settings.kkt_tolerance
            {
                break RefineStatus::Kkt;
            }

            let lam = DVector::from_column_slice(&lambda);
            match (&mut hess, last_step.take()) {
                (None, _) => {
                    let scale = g.amax().max(1e-8) / settings.initial_radius;
                    hess = Some(DMatrix::identity(n, n) * scale);
                }
                (Some(h), Some((d, g_old, jac_old))) => {
                    let y = (&g - g_old) + (&jac - jac_old).transpose() * lam;
                    damped_bfgs(h, &d, &y)
                }
                _ => {}
            }
        }
        if iterations >= settings.max_iterations {
            break RefineStatus::MaxIterations;
        }
        if ev.evals + 1 > max_evals {
            break RefineStatus::MaxEvaluations;
        }
        iterations += 1;
        let h = hess
            .as_ref()
            .expect("initialised with the first derivatives");

        // Near-active constraints and the elastic QP in (d, t).
        let active: Vec<usize> = (0..m)
            .filter(|&i| c[i] + jac.row(i).abs().sum() * delta >= 0.0)
            .collect();
        let data = StepData {
            h,
            g: &g,
            jac: &jac,
            c: &c,
            s: &s,
            lo: &lo,
            hi: &hi,
            delta,
            target: if v <= ctol { v } else { 0.0 },
        };
        let sol = data.solve(&active, &zero_shift, settings.elastic_weight)?;
        qp_status = Some(sol.status);
        if !sol.is_solved() {
            delta *= 0.25;
            if delta < settings.min_radius {
                break RefineStatus::SmallTrustRegion;
            }
            continue;
        }
        // Trial point; if it violates a constraint the linearisation missed, one second-order
        // correction: shift each linearised constraint by the error seen at the trial point.
        let mut d = sol.x.rows(0, n).into_owned();
        let (mut trial, mut ft, mut ct) = try_step(&mut ev, space, &s, &d);
        let mut vt = max_violation(&ct);
        let accept = |vt: f64, ft: f64| {
            if v <= ctol {
                vt <= v && ft < f
            } else {
                vt < v && ft.is_finite()
            }
        };
        let mut ok = accept(vt, ft);
        if !ok && vt > v && ev.evals < max_evals {
            let jd = &jac * &d;
            let shift: Vec<f64> = (0..m).map(|i| (ct[i] - c[i] - jd[i]).max(0.0)).collect();
            let mut active2 = active.clone();
            active2.extend((0..m).filter(|&i| ct[i] > 0.0 && !active.contains(&i)));
            active2.sort_unstable();
            let sol2 = data.solve(&active2, &shift, settings.elastic_weight)?;
            if sol2.is_solved() {
                let d2 = sol2.x.rows(0, n).into_owned();
                let (trial2, ft2, ct2) = try_step(&mut ev, space, &s, &d2);
                let vt2 = max_violation(&ct2);
                if accept(vt2, ft2) {
                    (d, trial, ft, ct, vt, ok) = (d2, trial2, ft2, ct2, vt2, true);
                }
            }
        }
        let step_len = d.amax();
        if ok {
            // Ratio of actual to predicted reduction: of the objective when feasible, of the
            // violation (against its linearisation) when restoring feasibility.
            let (actual, predicted) = if v <= ctol {
                (
                    f - ft,
                    -(g.dot(&d) + 0.5 * (d.transpose() * h * &d)[(0, 0)]),
                )
            } else {
                let jd = &jac * &d;
                let linear = (0..m).fold(0.0_f64, |acc, i| acc.max(c[i] + jd[i]));
                (v - vt, v - linear)
            };
            let ratio = if predicted > 0.0 {
                actual / predicted
            } else {
                0.0
            };
            last_step = Some((d, g.clone(), jac.clone()));
            s = trial;
            f = ft;
            c = ct;
            v = vt;
            accepted += 1;
            kkt = None;
            need_derivatives = true;
            if ratio > 0.75 && step_len >= 0.8 * delta {
                delta = (2.0 * delta).min(settings.max_radius);
            } else if ratio < 0.25 {
                delta *= 0.5;
            }
        } else {
            delta = 0.5 * step_len.min(delta);
        }
        if delta < settings.min_radius {
            break RefineStatus::SmallTrustRegion;
        }
    };

    let mut x = x0.to_vec();
    if accepted > 0 {
        space.to_physical(&s, &mut x);
    }
    Ok(RefineResult {
        x,
        f,
        max_violation: v,
        constraints: c,
        multipliers: lambda,
        kkt,
        qp_status,
        status,
        iterations,
        accepted_steps: accepted,
        evaluations: ev.evals,
        radius: delta,
    })
}

/// Least-squares KKT multipliers at s over the ε-active set (constraints with cᵢ ≥ −`ctol`,
/// bounds within `BOUND_ACTIVE` of s): (λ, ν_l, ν_u) ≥ 0 minimising ½‖g + Jᵀλ − ν_l + ν_u‖²,
/// a bound-constrained QP solved by Clarabel. Returns λ (0 outside the set), the residual and
/// the QP status.
#[allow(clippy::too_many_arguments)]
fn kkt_multipliers(
    g: &DVector<f64>,
    jac: &DMatrix<f64>,
    c: &[f64],
    s: &[f64],
    (lo, hi): (&[f64], &[f64]),
    feasibility: f64,
    ctol: f64,
) -> Result<(Vec<f64>, KktResidual, QpStatus), OptimError> {
    let (n, m) = (g.len(), c.len());
    let cons: Vec<usize> = (0..m).filter(|&i| c[i] >= -ctol).collect();
    let lower: Vec<usize> = (0..n).filter(|&j| s[j] - lo[j] <= BOUND_ACTIVE).collect();
    let upper: Vec<usize> = (0..n).filter(|&j| hi[j] - s[j] <= BOUND_ACTIVE).collect();
    let k = cons.len() + lower.len() + upper.len();
    // Stationarity residual M y + g with y = (λ_active, ν_l, ν_u).
    let mut mat = DMatrix::zeros(n, k);
    for (col, &i) in cons.iter().enumerate() {
        mat.view_mut((0, col), (n, 1))
            .copy_from(&jac.row(i).transpose());
    }
    for (r, &j) in lower.iter().enumerate() {
        mat[(j, cons.len() + r)] = -1.0;
    }
    for (r, &j) in upper.iter().enumerate() {
        mat[(j, cons.len() + lower.len() + r)] = 1.0;
    }
    let (y, status) = if k == 0 {
        (DVector::zeros(0), QpStatus::Solved)
    } else {
        let p = mat.transpose() * &mat;
        let q = mat.transpose() * g;
        let bounds = (DVector::zeros(k), DVector::from_element(k, f64::INFINITY));
        let sol = solve_qp(&Qp::new(p, q).with_bounds(bounds.0, bounds.1))?;
        let y = if sol.is_solved() {
            sol.x.map(|v| v.max(0.0))
        } else {
            DVector::zeros(k)
        };
        (y, sol.status)
    };
    let stationarity = (&mat * &y + g).amax();
    let mut lambda = vec![0.0; m];
    let mut complementarity = 0.0_f64;
    for (col, &i) in cons.iter().enumerate() {
        lambda[i] = y[col];
        complementarity = complementarity.max((y[col] * c[i]).abs());
    }
    for (r, &j) in lower.iter().enumerate() {
        complementarity = complementarity.max(y[cons.len() + r] * (s[j] - lo[j]));
    }
    for (r, &j) in upper.iter().enumerate() {
        complementarity = complementarity.max(y[cons.len() + lower.len() + r] * (hi[j] - s[j]));
    }
    Ok((
        lambda,
        KktResidual {
            stationarity,
            feasibility,
            complementarity,
        },
        status,
    ))
}

/// Distance (scaled units) within which a bound counts as active for the KKT multipliers.
const BOUND_ACTIVE: f64 = 1e-8;

/// Evaluates the step `d` from `s` (projected onto the box): (trial, f, c).
fn try_step<P: Problem + ?Sized>(
    ev: &mut Evaluator<'_, P>,
    space: &Space,
    s: &[f64],
    d: &DVector<f64>,
) -> (Vec<f64>, f64, Vec<f64>) {
    let mut trial: Vec<f64> = s.iter().zip(d.iter()).map(|(a, b)| a + b).collect();
    space.project(&mut trial);
    let f = ev.eval(&trial);
    (trial, f, ev.constraints().to_vec())
}

/// The data of one step QP.
struct StepData<'a> {
    h: &'a DMatrix<f64>,
    g: &'a DVector<f64>,
    jac: &'a DMatrix<f64>,
    c: &'a [f64],
    s: &'a [f64],
    lo: &'a [f64],
    hi: &'a [f64],
    delta: f64,
    /// Right-hand side of the linearised constraints: the current violation v when feasible
    /// within tolerance (so the step may keep, never raise, it), else 0.
    target: f64,
}

impl StepData<'_> {
    /// Solves the elastic QP over the constraints `active`, each linearised constraint
    /// tightened by `shift[i]`. Variables (d, t); multipliers of the active rows in order.
    fn solve(
        &self,
        active: &[usize],
        shift: &[f64],
        elastic_weight: f64,
    ) -> Result<super::qp::QpSolution, OptimError> {
        let n = self.g.len();
        let na = active.len();
        let min_row = active
            .iter()
            .map(|&i| self.jac.row(i).norm())
            .fold(f64::INFINITY, f64::min);
        let sigma = (elastic_weight * self.g.norm().max(1e-8) / min_row.max(1e-8)).min(1e12);
        let nv = n + na;
        let mut p = DMatrix::zeros(nv, nv);
        p.view_mut((0, 0), (n, n)).copy_from(self.h);
        let mut q = DVector::from_element(nv, sigma);
        q.rows_mut(0, n).copy_from(self.g);
        let mut a = DMatrix::zeros(na, nv);
        let mut b = DVector::zeros(na);
        for (r, &i) in active.iter().enumerate() {
            a.view_mut((r, 0), (1, n)).copy_from(&self.jac.row(i));
            a[(r, n + r)] = -1.0;
            b[r] = self.target - self.c[i] - shift[i];
        }
        let mut lower = DVector::zeros(nv);
        let mut upper = DVector::from_element(nv, f64::INFINITY);
        for j in 0..n {
            lower[j] = (self.lo[j] - self.s[j]).max(-self.delta);
            upper[j] = (self.hi[j] - self.s[j]).min(self.delta);
        }
        solve_qp(
            &Qp::new(p, q)
                .with_inequalities(a, b)
                .with_bounds(lower, upper),
        )
    }
}

/// Powell-damped BFGS update of `h` with step `d` and gradient change `y`.
pub(super) fn damped_bfgs(h: &mut DMatrix<f64>, d: &DVector<f64>, y: &DVector<f64>) {
    let hd = &*h * d;
    let dhd = d.dot(&hd);
    if dhd <= 1e-300 {
        return;
    }
    let dy = d.dot(y);
    let theta = if dy >= 0.2 * dhd {
        1.0
    } else {
        0.8 * dhd / (dhd - dy)
    };
    let r = y * theta + &hd * (1.0 - theta);
    let dr = d.dot(&r);
    if dr <= 1e-300 {
        return;
    }
    *h += &r * r.transpose() / dr - &hd * hd.transpose() / dhd;
}
