//! The augmented-Lagrangian scheme shared by pattern search and Nelder–Mead.
//!
//! Inequality constraints cᵢ(x) ≤ 0 are handled by the Powell–Hestenes–Rockafellar augmented
//! Lagrangian
//!
//! Φ(x; λ, ρ) = f(x) + 1/(2ρ) Σᵢ [ max(0, λᵢ + ρ cᵢ(x))² − λᵢ² ],
//!
//! minimised over the bounds by the derivative-free inner solver in a sequence of stages with a
//! tightening stopping tolerance. After each stage the multipliers are updated,
//! λᵢ ← max(0, λᵢ + ρ cᵢ), and the penalty ρ is multiplied by `penalty_factor` unless the
//! infeasibility/complementarity measure σ = maxᵢ |max(cᵢ, −λᵢ/ρ)| fell below a quarter of its
//! previous value. The run stops when a stage at the final tolerance ends with σ ≤
//! `constraint_tolerance` (so the point is feasible and complementary to that tolerance).
//!
//! Why an augmented Lagrangian and not a progressive barrier: with the coordinate poll set of
//! GPS a barrier stalls anywhere on a curved active constraint (no poll direction is both
//! feasible and descending there), while the augmented Lagrangian subproblem is a bound-only
//! problem on which GPS converges to stationary points, so the stages converge to KKT points
//! (Kolda, Lewis and Torczon 2006). It also starts from infeasible points and needs one problem
//! evaluation per trial point. Discontinuous constraints (a settling time) only make Φ
//! discontinuous, which direct search tolerates.
//!
//! ## Reference
//! - A. R. Conn, N. I. M. Gould, Ph. L. Toint, "A globally convergent augmented Lagrangian
//!   algorithm for optimization with general constraints and simple bounds", SIAM J. Numer.
//!   Anal. 28 (1991) 545–572.
//! - T. G. Kolda, R. M. Lewis, V. Torczon, "A generating set direct search augmented Lagrangian
//!   algorithm for optimization with a combination of general and linear constraints",
//!   Sandia report SAND2006-5315 (2006).
//! - E. G. Birgin, J. M. Martínez, "Practical Augmented Lagrangian Methods for Constrained
//!   Optimization", SIAM (2014) — the σ measure and the penalty update.

use super::error::OptimError;
use super::problem::{Evaluator, Problem, max_violation};

/// Settings of the augmented-Lagrangian constraint handling (used only when m > 0).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AugLagSettings {
    /// Largest constraint violation accepted as feasible. Default 1e-6 (MATLAB's
    /// `ConstraintTolerance`).
    pub constraint_tolerance: f64,
    /// Initial penalty ρ₀. Default 10 (MATLAB's `InitialPenalty`).
    pub initial_penalty: f64,
    /// Factor applied to ρ when σ does not fall fast enough. Default 100 (MATLAB's
    /// `PenaltyFactor`).
    pub penalty_factor: f64,
    /// Penalty beyond which the run stops. Default 1e12.
    pub max_penalty: f64,
}

impl Default for AugLagSettings {
    fn default() -> Self {
        Self {
            constraint_tolerance: 1e-6,
            initial_penalty: 10.0,
            penalty_factor: 100.0,
            max_penalty: 1e12,
        }
    }
}

impl AugLagSettings {
    pub(crate) fn validate(&self) -> Result<(), OptimError> {
        positive("constraint_tolerance", self.constraint_tolerance)?;
        positive("initial_penalty", self.initial_penalty)?;
        if !(self.penalty_factor > 1.0 && self.penalty_factor.is_finite()) {
            return Err(OptimError::InvalidSetting {
                name: "penalty_factor",
                value: self.penalty_factor,
                reason: "must be a finite number > 1",
            });
        }
        if self.max_penalty.is_nan() || self.max_penalty < self.initial_penalty {
            return Err(OptimError::InvalidSetting {
                name: "max_penalty",
                value: self.max_penalty,
                reason: "must be at least initial_penalty",
            });
        }
        Ok(())
    }
}

/// Rejects NaN, infinite, zero and negative values.
pub(crate) fn positive(name: &'static str, value: f64) -> Result<(), OptimError> {
    if value > 0.0 && value.is_finite() {
        Ok(())
    } else {
        Err(OptimError::InvalidSetting {
            name,
            value,
            reason: "must be a finite number > 0",
        })
    }
}

/// A value of the merit function with its parts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Point {
    /// Φ(x; λ, ρ) (just f when unconstrained).
    pub merit: f64,
    /// f(x), sanitised.
    pub f: f64,
    /// max(0, maxᵢ cᵢ(x)).
    pub viol: f64,
}

/// Φ evaluated through a counting evaluator; also remembers the best feasible point seen.
pub(crate) struct Merit<'a, P: Problem + ?Sized> {
    pub ev: Evaluator<'a, P>,
    pub lambda: Vec<f64>,
    pub rho: f64,
    ctol: f64,
    /// Best feasible point seen: (scaled point, f, c).
    pub best_feasible: Option<(Vec<f64>, f64, Vec<f64>)>,
}

impl<'a, P: Problem + ?Sized> Merit<'a, P> {
    pub(crate) fn new(ev: Evaluator<'a, P>, al: &AugLagSettings) -> Self {
        let m = ev.num_constraints();
        Self {
            ev,
            lambda: vec![0.0; m],
            rho: al.initial_penalty,
            ctol: al.constraint_tolerance,
            best_feasible: None,
        }
    }

    /// Evaluates the problem at scaled point `s`.
    pub(crate) fn value(&mut self, s: &[f64]) -> Point {
        let f = self.ev.eval(s);
        let p = self.combine(f, self.ev.constraints());
        if p.viol <= self.ctol && f.is_finite() {
            match &mut self.best_feasible {
                Some((bs, bf, bc)) => {
                    if f < *bf {
                        bs.copy_from_slice(s);
                        *bf = f;
                        bc.copy_from_slice(self.ev.constraints());
                    }
                }
                None => self.best_feasible = Some((s.to_vec(), f, self.ev.constraints().to_vec())),
            }
        }
        p
    }

    /// Φ from known f and c (no evaluation), e.g. after a multiplier update.
    pub(crate) fn combine(&self, f: f64, c: &[f64]) -> Point {
        let viol = max_violation(c);
        if !f.is_finite() || !viol.is_finite() {
            return Point {
                merit: f64::INFINITY,
                f,
                viol,
            };
        }
        let mut pen = 0.0;
        for (&ci, &li) in c.iter().zip(&self.lambda) {
            let t = (li + self.rho * ci).max(0.0);
            pen += t * t - li * li;
        }
        Point {
            merit: f + pen / (2.0 * self.rho),
            f,
            viol,
        }
    }

    /// Constraint values of the last evaluation.
    pub(crate) fn constraints(&self) -> &[f64] {
        self.ev.constraints()
    }

    /// σ = maxᵢ |max(cᵢ, −λᵢ/ρ)| at constraint values `c`.
    pub(crate) fn sigma(&self, c: &[f64]) -> f64 {
        c.iter().zip(&self.lambda).fold(0.0_f64, |acc, (&ci, &li)| {
            acc.max(ci.max(-li / self.rho).abs())
        })
    }

    /// λᵢ ← max(0, λᵢ + ρ cᵢ).
    pub(crate) fn update_multipliers(&mut self, c: &[f64]) {
        for (li, &ci) in self.lambda.iter_mut().zip(c) {
            *li = (*li + self.rho * ci).max(0.0);
        }
    }
}

/// Why one stage (or an unconstrained run) of an inner solver stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum StageStop {
    Converged(super::Tolerance),
    MaxIterations,
    MaxEvaluations,
}

/// What the outer loop needs from an inner derivative-free solver.
pub(crate) trait InnerSolver {
    /// Runs one stage to stopping tolerance `tol` from the current incumbent.
    fn run_stage<P: Problem + ?Sized>(&mut self, merit: &mut Merit<'_, P>, tol: f64) -> StageStop;
    /// The incumbent's constraint values.
    fn incumbent_constraints(&self) -> &[f64];
    /// Recomputes the incumbent's merit after λ or ρ changed (no evaluation).
    fn refresh<P: Problem + ?Sized>(&mut self, merit: &Merit<'_, P>);
}

/// How the outer loop ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum OuterStop {
    Stage(StageStop),
    PenaltyLimit,
}

/// Runs the stages: tolerance `first_tol`, then ×0.1 per stage down to `final_tol`, then
/// further stages at `final_tol` until σ ≤ constraint tolerance.
pub(crate) fn run<P: Problem + ?Sized, S: InnerSolver>(
    merit: &mut Merit<'_, P>,
    solver: &mut S,
    al: &AugLagSettings,
    first_tol: f64,
    final_tol: f64,
) -> OuterStop {
    if merit.lambda.is_empty() {
        return OuterStop::Stage(solver.run_stage(merit, final_tol));
    }
    let mut tol = first_tol.max(final_tol);
    let mut prev_sigma = f64::INFINITY;
    loop {
        let stop = solver.run_stage(merit, tol);
        if !matches!(stop, StageStop::Converged(_)) {
            return OuterStop::Stage(stop);
        }
        let c = solver.incumbent_constraints();
        let sigma = merit.sigma(c);
        if tol <= final_tol && sigma <= al.constraint_tolerance {
            return OuterStop::Stage(stop);
        }
        let c = c.to_vec();
        merit.update_multipliers(&c);
        if sigma > 0.25 * prev_sigma {
            merit.rho *= al.penalty_factor;
            if merit.rho > al.max_penalty {
                return OuterStop::PenaltyLimit;
            }
        }
        prev_sigma = sigma;
        solver.refresh(merit);
        tol = (tol * 0.1).max(final_tol);
    }
}

/// Builds the result: the incumbent, or the best feasible point seen if that is better
/// (or the incumbent is infeasible); the status says `Infeasible` whenever the returned point
/// violates the constraints beyond tolerance.
#[allow(clippy::too_many_arguments)]
pub(crate) fn finish<P: Problem + ?Sized>(
    merit: Merit<'_, P>,
    s_inc: &[f64],
    p_inc: Point,
    c_inc: &[f64],
    stop: OuterStop,
    iterations: usize,
    trace: Vec<super::TraceEntry>,
    ctol: f64,
) -> super::OptimResult {
    use super::Status;
    // First-order multiplier estimate at the augmented-Lagrangian incumbent.
    let multipliers: Vec<f64> = merit
        .lambda
        .iter()
        .zip(c_inc)
        .map(|(&l, &ci)| {
            if ci.is_finite() {
                (l + merit.rho * ci).max(0.0)
            } else {
                l
            }
        })
        .collect();
    let (mut s, mut f, mut c) = (s_inc.to_vec(), p_inc.f, c_inc.to_vec());
    if let Some((bs, bf, bc)) = &merit.best_feasible
        && (p_inc.viol > ctol || *bf < p_inc.f)
    {
        s.clone_from(bs);
        f = *bf;
        c.clone_from(bc);
    }
    let viol = max_violation(&c);
    let status = if viol > ctol || !f.is_finite() {
        Status::Infeasible
    } else {
        match stop {
            OuterStop::Stage(StageStop::Converged(t)) => Status::Converged(t),
            OuterStop::Stage(StageStop::MaxIterations) => Status::MaxIterations,
            OuterStop::Stage(StageStop::MaxEvaluations) => Status::MaxEvaluations,
            OuterStop::PenaltyLimit => Status::Stalled,
        }
    };
    let space = merit.ev.space();
    let mut x = vec![0.0; s.len()];
    space.to_physical(&s, &mut x);
    super::OptimResult {
        x,
        f,
        constraints: c,
        max_violation: viol,
        multipliers,
        status,
        evaluations: merit.ev.evals,
        iterations,
        trace,
    }
}
