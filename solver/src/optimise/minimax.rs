//! Minimax refinement in epigraph form: trust-region SQP steps, each one Clarabel QP in (d, s),
//! ending with a KKT certificate.
//!
//! ## The problem
//! A [`MinimaxProblem`] returns, at a point x, a list of smooth [`Piece`]s with exact gradients:
//! objective pieces fᵢ(x) and constraint pieces cⱼ(x) ≤ 0. The problem is
//!
//! min F(x) = maxᵢ fᵢ(x)  s.t.  cⱼ(x) ≤ 0,  l ≤ x ≤ u,
//!
//! which is non-smooth where two pieces tie (typical at a minimax optimum), but its epigraph form
//! min s s.t. fᵢ(x) ≤ s, cⱼ(x) ≤ 0 is smooth. The list may change from point to point (a peak
//! of a response is born or dies): it is re-evaluated at every iterate, so the pieces are
//! tracked as the parameters move. Everything runs in the scaled coordinates of the
//! [`Space`]; gradients are converted with dx/ds.
//!
//! ## One step
//! At the current point, with s′ = s − F, each iteration solves the elastic QP
//!
//! min ½ dᵀH d + s′ + σ Σⱼ tⱼ   s.t.  fᵢ − F + ∇fᵢᵀd ≤ s′,  cⱼ + ∇cⱼᵀd − tⱼ ≤ τ,  t ≥ 0,
//!                                  max(l − x, −Δ) ≤ d ≤ min(u − x, Δ)
//!
//! over the objective pieces that can reach the maximum within the trust region
//! (fᵢ + ‖∇fᵢ‖₁Δ ≥ F − ‖∇f_top‖₁Δ; the others cannot be the maximum of the linear model) and the
//! constraint pieces that can become active (cⱼ + ‖∇cⱼ‖₁Δ ≥ 0), τ = v (the current violation)
//! if v ≤ `constraint_tolerance`, else 0. σ = `elastic_weight` · maxᵢ‖∇fᵢ‖₂ / minⱼ‖∇cⱼ‖₂. H is a
//! damped-BFGS approximation of the Hessian of the Lagrangian Σλᵢfᵢ + Σμⱼcⱼ, with the gradient
//! change taken over the same pieces (matched at the new point by role, kind, branch, index and
//! nearest time) and started at (maxᵢ‖∇fᵢ‖∞ / Δ₀) I.
//!
//! Acceptance (the guarantee): a trial point is accepted only if, from a feasible point
//! (v ≤ ε = `constraint_tolerance`), v_trial ≤ max(v, ε/2) and F_trial < F, and from an
//! infeasible one, v_trial < v. A trial point whose evaluation fails counts as rejected. So the
//! result is never worse than a feasible start and stays feasible (v ≤ max(v_start, ε/2)), and
//! is never less feasible than an infeasible start. (Unlike [`refine`](super::refine()), which
//! keeps v ≤ v_start exactly: along a curved active constraint that rejects every step.) Δ halves on rejection and on a ratio of
//! actual to predicted reduction < 0.25, doubles (≤ `max_radius`) on a ratio > 0.75 at the
//! boundary.
//!
//! ## The certificate
//! At every accepted point, with the ε-active objective pieces (F − fᵢ ≤ `active_tolerance`·|F|),
//! constraint pieces (cⱼ ≥ −`constraint_tolerance`) and bounds (within 10⁻⁸), the least-squares
//! multipliers λ, μ, ν ≥ 0 with Σλᵢ = 1 minimise ½‖Σλᵢ∇fᵢ + Σμⱼ∇cⱼ − ν_l + ν_u‖² (a small Clarabel
//! QP independent of the trust region). With the scale S = max(|F|, maxᵢ‖∇fᵢ‖∞) (1 if both are 0):
//! stationarity is that residual's ∞-norm / S, complementarity max(λᵢ(F − fᵢ)/S, μⱼ|cⱼ|,
//! ν·distance to the bound), feasibility v. The run is [`MinimaxStatus::Converged`] when
//! stationarity and complementarity are ≤ `kkt_tolerance` at a feasible point.
//!
//! Defaults: Δ₀ = 0.05, `min_radius` 1e-10, `max_radius` 0.5, `kkt_tolerance` 1e-6,
//! `active_tolerance` 1e-4, `constraint_tolerance` 1e-6, `max_iterations` 30 QPs,
//! `max_evaluations` 120 (a trial and up to three second-order corrections per QP), `elastic_weight` 100, `qp_max_iterations` 200 (Clarabel's default).
//!
//! ## Reference
//! - J. Nocedal, S. J. Wright, "Numerical Optimization", 2nd ed., Springer (2006), ch. 18.
//! - R. Fletcher, "Practical Methods of Optimization", 2nd ed., Wiley (1987), ch. 14
//!   (minimax as a nonlinear program in the epigraph variable).

use nalgebra::{DMatrix, DVector};
use thiserror::Error;

use super::auglag::positive;
use super::error::OptimError;
use super::pattern::zero_limit;
use super::qp::{Qp, QpSolution, QpStatus, solve_qp, solve_qp_limited};
use super::refine::damped_bfgs;
use super::space::Space;
use crate::error::SolverError;
use crate::modal::FallbackReason;

/// Whether a piece is part of the maximum (objective) or a constraint cⱼ ≤ 0.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PieceRole {
    /// fᵢ: F = maxᵢ fᵢ is minimised.
    Objective,
    /// cⱼ ≤ 0 must hold.
    Constraint,
}

/// What a piece measures (used to match pieces between iterates and in reports).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PieceKind {
    /// |y(0)|.
    Start,
    /// |y| at a local extremum tᵢ of the response.
    Extremum,
    /// |y(T)| at the window's end.
    WindowEnd,
    /// The settling limit |y| ≤ band at t_settle,max itself.
    SettlingLimit,
    /// The settling limit at an extremum after t_settle,max.
    SettlingExtremum,
    /// The settling limit at the window's end.
    SettlingWindowEnd,
    /// The second-peak bound at an opposite-sign extremum after the main peak.
    SecondPeak,
    /// A piece of a problem that is not a response (e.g. a Chebyshev point).
    Other,
}

/// One smooth piece of a minimax problem at one point.
#[derive(Debug, Clone, PartialEq)]
pub struct Piece {
    /// Objective or constraint.
    pub role: PieceRole,
    /// What it measures.
    pub kind: PieceKind,
    /// The sign branch (±1 for pieces ±y, 0 otherwise).
    pub branch: i8,
    /// A problem-defined index distinguishing pieces of the same kind without a time.
    pub index: usize,
    /// The time at which it is taken (None if it has none), s.
    pub time: Option<f64>,
    /// fᵢ(x) or cⱼ(x).
    pub value: f64,
    /// The exact gradient with respect to the physical x.
    pub gradient: Vec<f64>,
}

/// Why a problem could not be evaluated at a point.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum PieceError {
    /// The model or response could not be computed.
    #[error("the response could not be computed: {0}")]
    Solver(#[from] SolverError),
    /// No exact derivative: the modal decomposition is unusable there.
    #[error("no exact derivative: modal decomposition unusable ({0:?})")]
    NoDerivative(FallbackReason),
    /// A piece value or gradient entry is NaN or infinite.
    #[error("piece {kind:?} at t = {time:?} has a non-finite value or gradient")]
    NonFinite {
        /// The piece's kind.
        kind: PieceKind,
        /// Its time.
        time: Option<f64>,
    },
    /// A gradient has the wrong length.
    #[error("piece {kind:?} has a gradient of length {got}, expected {expected}")]
    GradientLength {
        /// The piece's kind.
        kind: PieceKind,
        /// The number of variables.
        expected: usize,
        /// The gradient's length.
        got: usize,
    },
    /// The problem returned no objective piece.
    #[error("the problem returned no objective piece")]
    NoObjective,
    /// The model behind the problem rejects the point (its message).
    #[error("the model cannot be evaluated here: {0}")]
    Model(String),
}

/// A minimax problem: pieces with exact gradients at a physical point.
pub trait MinimaxProblem {
    /// Clears `pieces` and fills it with the pieces at the physical point `x`.
    fn evaluate(&mut self, x: &[f64], pieces: &mut Vec<Piece>) -> Result<(), PieceError>;
}

/// Settings of [`minimax_refine`] (defaults in the module docs); build with
/// [`MinimaxSettings::builder`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MinimaxSettings {
    /// Initial trust-region radius Δ₀ (∞-norm, scaled units). Default 0.05.
    pub initial_radius: f64,
    /// Stop when Δ falls below this. Default 1e-10.
    pub min_radius: f64,
    /// Largest Δ. Default 0.5.
    pub max_radius: f64,
    /// Tolerance on scaled stationarity and complementarity. Default 1e-6.
    pub kkt_tolerance: f64,
    /// Relative gap F − fᵢ ≤ this·|F| within which an objective piece counts as active in the
    /// certificate. Default 1e-4.
    pub active_tolerance: f64,
    /// Largest violation counted as feasible. Default 1e-6.
    pub constraint_tolerance: f64,
    /// QP limit. Default 30.
    pub max_iterations: usize,
    /// Evaluation limit. Default 120.
    pub max_evaluations: usize,
    /// Relative weight of the elastic slacks. Default 100.
    pub elastic_weight: f64,
    /// Clarabel's iteration limit per QP. Default 200.
    pub qp_max_iterations: u32,
}

impl Default for MinimaxSettings {
    fn default() -> Self {
        Self {
            initial_radius: 0.05,
            min_radius: 1e-10,
            max_radius: 0.5,
            kkt_tolerance: 1e-6,
            active_tolerance: 1e-4,
            constraint_tolerance: 1e-6,
            max_iterations: 30,
            max_evaluations: 120,
            elastic_weight: 100.0,
            qp_max_iterations: super::qp::QP_MAX_ITERATIONS,
        }
    }
}

impl MinimaxSettings {
    /// A builder starting from the defaults.
    pub fn builder() -> MinimaxBuilder {
        MinimaxBuilder(Self::default())
    }

    /// Checks every setting; names the first bad one.
    pub fn validate(&self) -> Result<(), OptimError> {
        positive("initial_radius", self.initial_radius)?;
        positive("min_radius", self.min_radius)?;
        positive("max_radius", self.max_radius)?;
        positive("kkt_tolerance", self.kkt_tolerance)?;
        positive("active_tolerance", self.active_tolerance)?;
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
        if self.max_evaluations == 0 {
            return Err(zero_limit("max_evaluations"));
        }
        if self.qp_max_iterations == 0 {
            return Err(zero_limit("qp_max_iterations"));
        }
        Ok(())
    }
}

/// Validating builder for [`MinimaxSettings`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MinimaxBuilder(MinimaxSettings);

impl MinimaxBuilder {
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
    /// Sets `kkt_tolerance`.
    pub fn kkt_tolerance(mut self, v: f64) -> Self {
        self.0.kkt_tolerance = v;
        self
    }
    /// Sets `active_tolerance`.
    pub fn active_tolerance(mut self, v: f64) -> Self {
        self.0.active_tolerance = v;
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
        self.0.max_evaluations = v;
        self
    }
    /// Sets `qp_max_iterations`.
    pub fn qp_max_iterations(mut self, v: u32) -> Self {
        self.0.qp_max_iterations = v;
        self
    }
    /// Validates and returns the settings.
    pub fn build(self) -> Result<MinimaxSettings, OptimError> {
        self.0.validate()?;
        Ok(self.0)
    }
}

/// How a minimax refinement ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MinimaxStatus {
    /// The certificate holds: scaled stationarity and complementarity ≤ `kkt_tolerance` at a
    /// feasible point.
    Converged,
    /// The QP step vanished (‖d‖∞ < `min_radius`) but the certificate did not pass.
    UncertifiedStationary,
    /// Δ fell below `min_radius` (no improving step found).
    SmallTrustRegion,
    /// QP limit reached.
    MaxIterations,
    /// Evaluation limit reached.
    MaxEvaluations,
    /// Three consecutive step QPs were not solved by Clarabel (its last status given); the
    /// current point is returned.
    QpFailed(QpStatus),
    /// The start could not be evaluated (see [`MinimaxResult::failure`]); the start is returned.
    StartFailed,
}

/// An active piece in the certificate, with its multiplier.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ActivePiece {
    /// Objective or constraint.
    pub role: PieceRole,
    /// What it measures.
    pub kind: PieceKind,
    /// Its time, s.
    pub time: Option<f64>,
    /// Its value fᵢ or cⱼ.
    pub value: f64,
    /// λᵢ (objective, Σλ = 1) or μⱼ (constraint).
    pub multiplier: f64,
}

/// An active bound in the certificate.
#[derive(Debug, Clone, PartialEq)]
pub struct BoundMultiplier {
    /// The variable's name.
    pub variable: String,
    /// True for the upper bound.
    pub upper: bool,
    /// ν ≥ 0.
    pub multiplier: f64,
}

/// The KKT certificate of a point (see the module docs for the definitions).
#[derive(Debug, Clone, PartialEq)]
pub struct KktCertificate {
    /// ε-active pieces with their multipliers.
    pub pieces: Vec<ActivePiece>,
    /// Active bounds with their multipliers.
    pub bounds: Vec<BoundMultiplier>,
    /// ‖Σλ∇f + Σμ∇c − ν_l + ν_u‖∞ / S (scaled coordinates).
    pub stationarity: f64,
    /// The scale S = max(|F|, maxᵢ‖∇fᵢ‖∞).
    pub scale: f64,
    /// max(λᵢ(F − fᵢ)/S, μⱼ|cⱼ|, ν·distance).
    pub complementarity: f64,
    /// maxⱼ max(0, cⱼ).
    pub feasibility: f64,
    /// Clarabel's status of the multiplier QP.
    pub qp_status: QpStatus,
}

/// One step of the run: the QP solved at a point and what became of its trial point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MinimaxStep {
    /// F at the current point.
    pub f: f64,
    /// Violation at the current point.
    pub violation: f64,
    /// Trust-region radius of the QP.
    pub radius: f64,
    /// ‖d‖∞ of the step (scaled units).
    pub step: f64,
    /// F and violation at the trial point (None if its evaluation failed or no QP solution).
    pub trial: Option<(f64, f64)>,
    /// Whether the step (possibly after its second-order correction) was accepted.
    pub accepted: bool,
}

/// Outcome of [`minimax_refine`].
#[derive(Debug, Clone, PartialEq)]
pub struct MinimaxResult {
    /// The point returned (physical); never worse or less feasible than the start.
    pub x: Vec<f64>,
    /// F(x) = maxᵢ fᵢ(x) (+∞ if the start failed).
    pub f: f64,
    /// F at the start.
    pub f_start: f64,
    /// maxⱼ max(0, cⱼ) at the start (+∞ if the start failed).
    pub violation_start: f64,
    /// maxⱼ max(0, cⱼ(x)).
    pub max_violation: f64,
    /// The pieces at `x` (gradients in physical units).
    pub pieces: Vec<Piece>,
    /// The certificate at `x` (None if the start failed).
    pub certificate: Option<KktCertificate>,
    /// How the run ended.
    pub status: MinimaxStatus,
    /// Step QPs solved (the certificate QPs are not counted).
    pub iterations: usize,
    /// Accepted steps.
    pub accepted_steps: usize,
    /// Problem evaluations.
    pub evaluations: usize,
    /// Trial points whose evaluation failed (each counted as a rejected step).
    pub failed_evaluations: usize,
    /// Why the start (or else the last failed trial) could not be evaluated.
    pub failure: Option<PieceError>,
    /// Clarabel's status of the last step QP.
    pub qp_status: Option<QpStatus>,
    /// Final trust-region radius.
    pub radius: f64,
    /// One entry per solved step QP.
    pub trace: Vec<MinimaxStep>,
}

/// An evaluated point: scaled coordinates, pieces (physical and scaled gradients), F and v.
struct Point {
    s: Vec<f64>,
    x: Vec<f64>,
    pieces: Vec<Piece>,
    /// Piece values, objective pieces divided by the run's unit.
    vals: Vec<f64>,
    /// Gradients in scaled coordinates, objective pieces divided by the run's unit.
    grads: Vec<DVector<f64>>,
    /// F / unit.
    f: f64,
    v: f64,
}

fn evaluate<P: MinimaxProblem + ?Sized>(
    problem: &mut P,
    space: &Space,
    s: Vec<f64>,
    x: Vec<f64>,
    unit: f64,
) -> Result<Point, PieceError> {
    let n = space.dim();
    let mut pieces = Vec::new();
    problem.evaluate(&x, &mut pieces)?;
    let mut dxds = vec![0.0; n];
    space.dx_ds(&s, &mut dxds);
    let mut grads = Vec::with_capacity(pieces.len());
    let mut vals = Vec::with_capacity(pieces.len());
    let (mut f, mut v) = (f64::NEG_INFINITY, 0.0_f64);
    for p in &pieces {
        if p.gradient.len() != n {
            return Err(PieceError::GradientLength {
                kind: p.kind,
                expected: n,
                got: p.gradient.len(),
            });
        }
        if !p.value.is_finite() || p.gradient.iter().any(|g| !g.is_finite()) {
            return Err(PieceError::NonFinite {
                kind: p.kind,
                time: p.time,
            });
        }
        let u = match p.role {
            PieceRole::Objective => unit,
            PieceRole::Constraint => 1.0,
        };
        // dxds first: a gradient of 1e300 times a log-scale factor must not overflow early.
        grads.push(DVector::from_fn(n, |j, _| p.gradient[j] / u * dxds[j]));
        vals.push(p.value / u);
        match p.role {
            PieceRole::Objective => f = f.max(p.value / u),
            PieceRole::Constraint => v = v.max(p.value),
        }
    }
    if f == f64::NEG_INFINITY {
        return Err(PieceError::NoObjective);
    }
    Ok(Point {
        s,
        x,
        pieces,
        vals,
        grads,
        f,
        v,
    })
}

/// Refines the physical point `x0` of `problem` over `space` by the epigraph SQP of the module
/// docs. Errors only for bad settings or a bad start point; every outcome is a status.
pub fn minimax_refine<P: MinimaxProblem + ?Sized>(
    problem: &mut P,
    space: &Space,
    x0: &[f64],
    settings: &MinimaxSettings,
) -> Result<MinimaxResult, OptimError> {
    settings.validate()?;
    space.check_start(x0)?;
    let n = space.dim();
    let ctol = settings.constraint_tolerance;
    let (lo, hi) = (space.lower_scaled().to_vec(), space.upper_scaled().to_vec());
    let mut s0 = vec![0.0; n];
    space.to_scaled(x0, &mut s0);
    space.project(&mut s0);
    let mut evaluations = 1;
    let mut cur = match evaluate(problem, space, s0, x0.to_vec(), 1.0) {
        Ok(p) => p,
        Err(e) => {
            return Ok(MinimaxResult {
                x: x0.to_vec(),
                f: f64::INFINITY,
                f_start: f64::INFINITY,
                violation_start: f64::INFINITY,
                max_violation: f64::INFINITY,
                pieces: Vec::new(),
                certificate: None,
                status: MinimaxStatus::StartFailed,
                iterations: 0,
                accepted_steps: 0,
                evaluations,
                failed_evaluations: 0,
                failure: Some(e),
                qp_status: None,
                radius: settings.initial_radius,
                trace: Vec::new(),
            });
        }
    };
    let (f_start, violation_start) = (cur.f, cur.v);
    // From a feasible point a step may raise the violation up to half the tolerance (never
    // beyond it): holding it at exactly 0 rejects every step along a curved active constraint.
    let slack = 0.5 * ctol;
    // The unit of the objective: F and its gradients are divided by max(|F|, max‖∇fᵢ‖∞) of the
    // start, so the QPs see numbers of order 1 whatever the problem's magnitude (1e±300).
    let unit = match cur
        .pieces
        .iter()
        .zip(&cur.grads)
        .filter(|(p, _)| p.role == PieceRole::Objective)
        .map(|(_, g)| g.amax())
        .fold(cur.f.abs(), f64::max)
    {
        u if u > 0.0 && u.is_finite() => u,
        _ => 1.0,
    };
    for (i, p) in cur.pieces.iter().enumerate() {
        if p.role == PieceRole::Objective {
            cur.vals[i] /= unit;
            cur.grads[i].unscale_mut(unit);
        }
    }
    cur.f /= unit;
    let mut delta = settings.initial_radius;
    let (mut iterations, mut accepted, mut failed) = (0, 0, 0);
    let mut failure = None;
    let mut qp_status = None;
    let mut hess: Option<DMatrix<f64>> = None;
    let mut qp_failures = 0;
    let mut trace = Vec::new();

    let status = 'outer: loop {
        let cert = certificate(&cur, space, (&lo, &hi), settings, unit)?;
        if cur.v <= ctol
            && cert.stationarity <= settings.kkt_tolerance
            && cert.complementarity <= settings.kkt_tolerance
        {
            break MinimaxStatus::Converged;
        }
        let h = hess.get_or_insert_with(|| {
            let g = cur.grads.iter().map(|g| g.amax()).fold(1e-300, f64::max);
            DMatrix::identity(n, n) * (g / settings.initial_radius)
        });
        loop {
            if iterations >= settings.max_iterations {
                break 'outer MinimaxStatus::MaxIterations;
            }
            if evaluations >= settings.max_evaluations {
                break 'outer MinimaxStatus::MaxEvaluations;
            }
            iterations += 1;
            let target = if cur.v <= ctol { cur.v } else { 0.0 };
            let step = StepQp::build(
                &cur,
                h,
                (&lo, &hi),
                delta,
                target,
                settings.elastic_weight,
                None,
            );
            // Data Clarabel cannot take (an overflowed Hessian) is a failed QP, not an error.
            let sol = solve_qp_limited(&step.qp, settings.qp_max_iterations);
            let status = sol.as_ref().map_or(QpStatus::NumericalError, |s| s.status);
            qp_status = Some(status);
            let sol = match sol {
                Ok(sol) if sol.is_solved() => sol,
                _ => {
                    qp_failures += 1;
                    if qp_failures >= 3 {
                        break 'outer MinimaxStatus::QpFailed(status);
                    }
                    delta *= 0.25;
                    if delta < settings.min_radius {
                        break 'outer MinimaxStatus::SmallTrustRegion;
                    }
                    continue;
                }
            };
            qp_failures = 0;
            let d = sol.x.rows(0, n).into_owned();
            let step_len = d.amax();
            if step_len < settings.min_radius {
                break 'outer MinimaxStatus::UncertifiedStationary;
            }
            let mut st: Vec<f64> = cur.s.iter().zip(d.iter()).map(|(a, b)| a + b).collect();
            space.project(&mut st);
            let mut xt = vec![0.0; n];
            space.to_physical(&st, &mut xt);
            evaluations += 1;
            let trial = match evaluate(problem, space, st, xt, unit) {
                Ok(t) => Some(t),
                Err(e) => {
                    failed += 1;
                    failure = Some(e);
                    None
                }
            };
            let ok = trial.as_ref().is_some_and(|t| {
                if cur.v <= ctol {
                    t.v <= cur.v.max(slack) && t.f < cur.f
                } else {
                    t.v < cur.v
                }
            });
            // A step the constraints' curvature made less feasible: second-order corrections,
            // each linearised constraint tightened by the linearisation error seen at the latest
            // trial (a fixed-point iteration on that error; up to SOC_MAX of them). Along a
            // curved valley of two active constraints one correction leaves a few per cent of
            // the error, more than the acceptance slack; the next ones remove it.
            let (mut ok, mut trial, mut d, mut sol, mut step) = (ok, trial, d, sol, step);
            let mut probe = trial.take();
            let mut probe_d = d.clone();
            for _ in 0..SOC_MAX {
                let Some(t) = probe.as_ref().filter(|t| !ok && t.v > cur.v) else {
                    break;
                };
                if evaluations >= settings.max_evaluations {
                    break;
                }
                let mut shift = vec![0.0; cur.pieces.len()];
                for &i in &step.constraint_rows {
                    if let Some(j) = matching_piece(&cur.pieces[i], &t.pieces) {
                        shift[i] = (t.vals[j] - cur.vals[i] - cur.grads[i].dot(&probe_d)).max(0.0);
                    }
                }
                let step2 = StepQp::build(
                    &cur,
                    h,
                    (&lo, &hi),
                    delta,
                    target,
                    settings.elastic_weight,
                    Some(&shift),
                );
                let Some(sol2) = solve_qp_limited(&step2.qp, settings.qp_max_iterations)
                    .ok()
                    .filter(|s| s.is_solved())
                else {
                    break;
                };
                let d2 = sol2.x.rows(0, n).into_owned();
                let mut st: Vec<f64> = cur.s.iter().zip(d2.iter()).map(|(a, b)| a + b).collect();
                space.project(&mut st);
                let mut xt = vec![0.0; n];
                space.to_physical(&st, &mut xt);
                evaluations += 1;
                match evaluate(problem, space, st, xt, unit) {
                    Ok(t2)
                        if (cur.v <= ctol && t2.v <= cur.v.max(slack) && t2.f < cur.f)
                            || (cur.v > ctol && t2.v < cur.v) =>
                    {
                        (ok, trial, d, sol, step) = (true, Some(t2), d2, sol2, step2);
                        probe = None;
                    }
                    Ok(t2) => {
                        // Keep the first trial for the trace; correct from the latest.
                        if trial.is_none() {
                            trial = probe.take();
                        }
                        probe = Some(t2);
                        probe_d = d2;
                    }
                    Err(e) => {
                        failed += 1;
                        failure = Some(e);
                        break;
                    }
                }
            }
            if trial.is_none() {
                trial = probe;
            }
            trace.push(MinimaxStep {
                f: cur.f * unit,
                violation: cur.v,
                radius: delta,
                step: d.amax(),
                trial: trial.as_ref().map(|t| (t.f * unit, t.v)),
                accepted: ok,
            });
            if let (true, Some(t)) = (ok, trial) {
                let (actual, predicted) = if cur.v <= ctol {
                    let dhd = (d.transpose() * &*h * &d)[(0, 0)];
                    (cur.f - t.f, -sol.x[n] - 0.5 * dhd)
                } else {
                    let lin = step.linear_violation(&cur, &d);
                    (cur.v - t.v, cur.v - lin)
                };
                let ratio = if predicted > 0.0 {
                    actual / predicted
                } else {
                    0.0
                };
                if let Some(y) = step.lagrangian_change(&cur, &t, &sol) {
                    damped_bfgs(h, &d, &y);
                }
                cur = t;
                accepted += 1;
                if ratio > 0.75 && step_len >= 0.8 * delta {
                    delta = (2.0 * delta).min(settings.max_radius);
                } else if ratio < 0.25 {
                    delta *= 0.5;
                }
                if delta < settings.min_radius {
                    break 'outer MinimaxStatus::SmallTrustRegion;
                }
                continue 'outer;
            }
            delta = 0.5 * step_len.min(delta);
            if delta < settings.min_radius {
                break 'outer MinimaxStatus::SmallTrustRegion;
            }
        }
    };
    let certificate = Some(certificate(&cur, space, (&lo, &hi), settings, unit)?);
    Ok(MinimaxResult {
        x: cur.x,
        f: cur.f * unit,
        f_start,
        violation_start,
        max_violation: cur.v,
        pieces: cur.pieces,
        certificate,
        status,
        iterations,
        accepted_steps: accepted,
        evaluations,
        failed_evaluations: failed,
        failure,
        qp_status,
        radius: delta,
        trace,
    })
}

/// One step QP in z = (d, s′, t) and which pieces its rows are.
struct StepQp {
    qp: Qp,
    objective_rows: Vec<usize>,
    constraint_rows: Vec<usize>,
}

impl StepQp {
    fn build(
        cur: &Point,
        h: &DMatrix<f64>,
        (lo, hi): (&[f64], &[f64]),
        delta: f64,
        target: f64,
        elastic_weight: f64,
        shift: Option<&[f64]>,
    ) -> Self {
        let n = cur.s.len();
        let role = |i: usize| cur.pieces[i].role;
        let top = (0..cur.pieces.len())
            .filter(|&i| role(i) == PieceRole::Objective)
            .max_by(|&a, &b| cur.vals[a].total_cmp(&cur.vals[b]))
            .expect("evaluate() guarantees an objective piece");
        let floor = cur.f - cur.grads[top].lp_norm(1) * delta;
        let objective_rows: Vec<usize> = (0..cur.pieces.len())
            .filter(|&i| {
                role(i) == PieceRole::Objective
                    && cur.vals[i] + cur.grads[i].lp_norm(1) * delta >= floor
            })
            .collect();
        let constraint_rows: Vec<usize> = (0..cur.pieces.len())
            .filter(|&i| {
                role(i) == PieceRole::Constraint
                    && cur.vals[i] + cur.grads[i].lp_norm(1) * delta >= 0.0
            })
            .collect();
        let (no, nc) = (objective_rows.len(), constraint_rows.len());
        let nv = n + 1 + nc;
        let gmax = objective_rows
            .iter()
            .map(|&i| cur.grads[i].norm())
            .fold(1e-8, f64::max);
        let jmin = constraint_rows
            .iter()
            .map(|&i| cur.grads[i].norm())
            .fold(f64::INFINITY, f64::min)
            .max(1e-8);
        let sigma = (elastic_weight * gmax / jmin).clamp(1e-8, 1e12);
        let mut p = DMatrix::zeros(nv, nv);
        p.view_mut((0, 0), (n, n)).copy_from(h);
        let mut q = DVector::from_element(nv, sigma);
        q.rows_mut(0, n).fill(0.0);
        q[n] = 1.0;
        let mut a = DMatrix::zeros(no + nc, nv);
        let mut b = DVector::zeros(no + nc);
        for (r, &i) in objective_rows.iter().enumerate() {
            a.view_mut((r, 0), (1, n))
                .copy_from(&cur.grads[i].transpose());
            a[(r, n)] = -1.0;
            b[r] = cur.f - cur.vals[i];
        }
        for (r, &i) in constraint_rows.iter().enumerate() {
            a.view_mut((no + r, 0), (1, n))
                .copy_from(&cur.grads[i].transpose());
            a[(no + r, n + 1 + r)] = -1.0;
            b[no + r] = target - cur.vals[i] - shift.map_or(0.0, |sh| sh[i]);
        }
        let mut lower = DVector::zeros(nv);
        let mut upper = DVector::from_element(nv, f64::INFINITY);
        for j in 0..n {
            lower[j] = (lo[j] - cur.s[j]).max(-delta);
            upper[j] = (hi[j] - cur.s[j]).min(delta);
        }
        lower[n] = f64::NEG_INFINITY;
        Self {
            qp: Qp::new(p, q)
                .with_inequalities(a, b)
                .with_bounds(lower, upper),
            objective_rows,
            constraint_rows,
        }
    }

    /// max(0, maxⱼ cⱼ + ∇cⱼᵀd) over the linearised constraints.
    fn linear_violation(&self, cur: &Point, d: &DVector<f64>) -> f64 {
        self.constraint_rows
            .iter()
            .map(|&i| cur.vals[i] + cur.grads[i].dot(d))
            .fold(0.0, f64::max)
    }

    /// ∇L(new) − ∇L(old) with the QP's multipliers, each piece matched at the new point; None
    /// if a piece with a positive multiplier has no match there.
    fn lagrangian_change(
        &self,
        cur: &Point,
        new: &Point,
        sol: &QpSolution,
    ) -> Option<DVector<f64>> {
        let n = cur.s.len();
        let mut y = DVector::zeros(n);
        let rows = self.objective_rows.iter().chain(&self.constraint_rows);
        for (r, &i) in rows.enumerate() {
            let m = sol.ineq_multipliers[r];
            if m <= 0.0 {
                continue;
            }
            let j = matching_piece(&cur.pieces[i], &new.pieces)?;
            y += (&new.grads[j] - &cur.grads[i]) * m;
        }
        Some(y)
    }
}

/// The piece of `list` with the same role, kind, branch and index as `p` and the nearest time.
fn matching_piece(p: &Piece, list: &[Piece]) -> Option<usize> {
    list.iter()
        .enumerate()
        .filter(|(_, q)| {
            q.role == p.role && q.kind == p.kind && q.branch == p.branch && q.index == p.index
        })
        .min_by(|(_, a), (_, b)| {
            let gap = |q: &Piece| match (p.time, q.time) {
                (Some(t), Some(u)) => (t - u).abs(),
                (None, None) => 0.0,
                _ => f64::INFINITY,
            };
            gap(a).total_cmp(&gap(b))
        })
        .map(|(j, _)| j)
}

/// Second-order corrections tried on a step that made the point less feasible.
const SOC_MAX: usize = 3;

/// Distance (scaled units) within which a bound counts as active in the certificate.
const BOUND_ACTIVE: f64 = 1e-8;

/// The least-squares KKT certificate at `cur` (module docs).
fn certificate(
    cur: &Point,
    space: &Space,
    (lo, hi): (&[f64], &[f64]),
    settings: &MinimaxSettings,
    unit: f64,
) -> Result<KktCertificate, OptimError> {
    let n = cur.s.len();
    let ctol = settings.constraint_tolerance;
    let gap = settings.active_tolerance * cur.f.abs();
    let obj: Vec<usize> = (0..cur.pieces.len())
        .filter(|&i| cur.pieces[i].role == PieceRole::Objective && cur.f - cur.vals[i] <= gap)
        .collect();
    let cons: Vec<usize> = (0..cur.pieces.len())
        .filter(|&i| cur.pieces[i].role == PieceRole::Constraint && cur.vals[i] >= -ctol)
        .collect();
    let lower: Vec<usize> = (0..n)
        .filter(|&j| cur.s[j] - lo[j] <= BOUND_ACTIVE)
        .collect();
    let upper: Vec<usize> = (0..n)
        .filter(|&j| hi[j] - cur.s[j] <= BOUND_ACTIVE)
        .collect();
    let (no, nc) = (obj.len(), cons.len());
    let k = no + nc + lower.len() + upper.len();
    let mut mat = DMatrix::zeros(n, k);
    for (col, &i) in obj.iter().chain(&cons).enumerate() {
        mat.set_column(col, &cur.grads[i]);
    }
    for (r, &j) in lower.iter().enumerate() {
        mat[(j, no + nc + r)] = -1.0;
    }
    for (r, &j) in upper.iter().enumerate() {
        mat[(j, no + nc + lower.len() + r)] = 1.0;
    }
    let mut e = DMatrix::zeros(1, k);
    e.view_mut((0, 0), (1, no)).fill(1.0);
    let qp = Qp::new(mat.transpose() * &mat, DVector::zeros(k))
        .with_equalities(e, DVector::from_element(1, 1.0))
        .with_bounds(DVector::zeros(k), DVector::from_element(k, f64::INFINITY));
    let sol = solve_qp(&qp);
    let qp_status = sol.as_ref().map_or(QpStatus::NumericalError, |s| s.status);
    let y = if let Some(sol) = sol.ok().filter(|s| s.is_solved()) {
        let mut y = sol.x.map(|v| v.max(0.0));
        // Restore Σλ = 1 exactly after clipping round-off.
        let sum: f64 = y.rows(0, no).sum();
        if sum > 0.0 {
            y.rows_mut(0, no).unscale_mut(sum);
        }
        y
    } else {
        // Uniform weights: an honest (if poor) certificate rather than none.
        let mut y = DVector::zeros(k);
        y.rows_mut(0, no).fill(1.0 / no as f64);
        y
    };
    let gnorm = obj.iter().map(|&i| cur.grads[i].amax()).fold(0.0, f64::max);
    let scale = match cur.f.abs().max(gnorm) {
        s if s > 0.0 => s,
        _ => 1.0,
    };
    let stationarity = (&mat * &y).amax() / scale;
    let mut complementarity = 0.0_f64;
    let mut pieces = Vec::with_capacity(no + nc);
    for (col, &i) in obj.iter().chain(&cons).enumerate() {
        let p = &cur.pieces[i];
        let c = if col < no {
            y[col] * (cur.f - cur.vals[i]) / scale
        } else {
            y[col] * p.value.abs()
        };
        complementarity = complementarity.max(c);
        pieces.push(ActivePiece {
            role: p.role,
            kind: p.kind,
            time: p.time,
            value: p.value,
            // λ is a weight (Σλ = 1); μ and ν are in the objective's units.
            multiplier: if col < no { y[col] } else { y[col] * unit },
        });
    }
    let mut bounds = Vec::new();
    let names = space.variables();
    for (r, &j) in lower.iter().enumerate() {
        let nu = y[no + nc + r];
        complementarity = complementarity.max(nu * (cur.s[j] - lo[j]));
        bounds.push(BoundMultiplier {
            variable: names[j].name.clone(),
            upper: false,
            multiplier: nu * unit,
        });
    }
    for (r, &j) in upper.iter().enumerate() {
        let nu = y[no + nc + lower.len() + r];
        complementarity = complementarity.max(nu * (hi[j] - cur.s[j]));
        bounds.push(BoundMultiplier {
            variable: names[j].name.clone(),
            upper: true,
            multiplier: nu * unit,
        });
    }
    Ok(KktCertificate {
        pieces,
        bounds,
        stationarity,
        scale: scale * unit,
        complementarity,
        feasibility: cur.v,
        qp_status,
    })
}
