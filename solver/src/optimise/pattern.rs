//! Generalized pattern search (GPS) with the 2N positive basis, modelled on MATLAB's
//! `patternsearch`.
//!
//! In scaled coordinates s (see [`Space`]) each iteration polls the 2N points
//! s ± Δ eᵢ (order +e₁ … +e_N, −e₁ … −e_N, as MATLAB's `GPSPositiveBasis2N`). A poll is
//! successful if a point has a strictly lower merit; then the incumbent moves there and the
//! mesh size Δ is multiplied by `expansion_factor` (2), otherwise by `contraction_factor`
//! (0.5). The poll is opportunistic (stop at the first success) by default, complete on request
//! (move to the best point polled).
//!
//! Bounds: a poll point outside the box is projected onto it; a projected point equal to the
//! incumbent is skipped and not evaluated. Iterates therefore never leave the box. Since the
//! poll directions include the box's normals, GPS theory for bound constraints applies.
//!
//! Nonlinear inequality constraints: the augmented-Lagrangian stages of the `auglag` module
//! (PHR augmented Lagrangian, the approach of MATLAB's `patternsearch` and of Kolda, Lewis and
//! Torczon; why not a progressive barrier is explained there). Stage k stops at mesh size
//! `max(mesh_tolerance, initial_mesh_size·10⁻²⁻ᵏ)`; the next stage restarts at ten times its
//! tolerance (or the current mesh if larger).
//!
//! Stopping tests (MATLAB's): mesh size < `mesh_tolerance`; after a successful poll,
//! ‖step‖∞ < `step_tolerance` and mesh < `step_tolerance`; after a successful poll,
//! |Δ merit| < `function_tolerance` and mesh < `step_tolerance`; limits on iterations and
//! evaluations. The step/function tests apply in the last stage only.
//!
//! Defaults: `initial_mesh_size` 0.25 (MATLAB uses 1 in the user's units; here coordinates are
//! scaled to the unit box, where 1 is the whole range), tolerances 1e-6, `max_iterations`
//! 100·N, `max_evaluations` 2000·N, opportunistic poll, constraint tolerance 1e-6.
//!
//! ## Reference
//! - V. Torczon, "On the convergence of pattern search algorithms", SIAM J. Optim. 7 (1997)
//!   1–25.
//! - C. Audet, J. E. Dennis Jr., "Analysis of generalized pattern searches", SIAM J. Optim.
//!   13 (2003) 889–903.
//! - R. M. Lewis, V. Torczon, "Pattern search algorithms for bound constrained minimization",
//!   SIAM J. Optim. 9 (1999) 1082–1099.
//! - T. G. Kolda, R. M. Lewis, V. Torczon, "Optimization by direct search: new perspectives on
//!   some classical and modern methods", SIAM Review 45 (2003) 385–482.

use super::auglag::{self, AugLagSettings, InnerSolver, Merit, Point, StageStop, positive};
use super::error::OptimError;
use super::problem::{Evaluator, Problem};
use super::result::{OptimResult, Tolerance, TraceEntry};
use super::space::Space;

/// Opportunistic or complete polling.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum PollMode {
    /// Stop the poll at the first improving point (MATLAB's default, `UseCompletePoll` false).
    #[default]
    Opportunistic,
    /// Evaluate all 2N poll points and move to the best.
    Complete,
}

/// Settings of [`pattern_search`]; build with [`PatternSearchSettings::builder`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PatternSearchSettings {
    /// Initial mesh size Δ₀ in scaled coordinates. Default 0.25.
    pub initial_mesh_size: f64,
    /// Stop when Δ < this. Default 1e-6 (MATLAB's `MeshTolerance`).
    pub mesh_tolerance: f64,
    /// Step test threshold. Default 1e-6 (MATLAB's `StepTolerance`).
    pub step_tolerance: f64,
    /// Function-change test threshold. Default 1e-6 (MATLAB's `FunctionTolerance`).
    pub function_tolerance: f64,
    /// Mesh factor after a successful poll. Default 2.
    pub expansion_factor: f64,
    /// Mesh factor after an unsuccessful poll. Default 0.5.
    pub contraction_factor: f64,
    /// Iteration limit over all stages; `None` = 100·N.
    pub max_iterations: Option<usize>,
    /// Evaluation limit; `None` = 2000·N.
    pub max_evaluations: Option<usize>,
    /// Opportunistic (default) or complete poll.
    pub poll: PollMode,
    /// Constraint handling (used only when the problem has constraints).
    pub aug_lag: AugLagSettings,
    /// Record one [`TraceEntry`] per iteration. Default true.
    pub record_trace: bool,
}

impl Default for PatternSearchSettings {
    fn default() -> Self {
        Self {
            initial_mesh_size: 0.25,
            mesh_tolerance: 1e-6,
            step_tolerance: 1e-6,
            function_tolerance: 1e-6,
            expansion_factor: 2.0,
            contraction_factor: 0.5,
            max_iterations: None,
            max_evaluations: None,
            poll: PollMode::Opportunistic,
            aug_lag: AugLagSettings::default(),
            record_trace: true,
        }
    }
}

impl PatternSearchSettings {
    /// A builder starting from the defaults.
    pub fn builder() -> PatternSearchBuilder {
        PatternSearchBuilder(Self::default())
    }

    /// Checks every setting; names the first bad one.
    pub fn validate(&self) -> Result<(), OptimError> {
        positive("initial_mesh_size", self.initial_mesh_size)?;
        positive("mesh_tolerance", self.mesh_tolerance)?;
        positive("step_tolerance", self.step_tolerance)?;
        positive("function_tolerance", self.function_tolerance)?;
        if !(self.expansion_factor >= 1.0 && self.expansion_factor.is_finite()) {
            return Err(OptimError::InvalidSetting {
                name: "expansion_factor",
                value: self.expansion_factor,
                reason: "must be a finite number >= 1",
            });
        }
        if !(self.contraction_factor > 0.0 && self.contraction_factor < 1.0) {
            return Err(OptimError::InvalidSetting {
                name: "contraction_factor",
                value: self.contraction_factor,
                reason: "must lie in (0, 1)",
            });
        }
        if self.max_iterations == Some(0) {
            return Err(zero_limit("max_iterations"));
        }
        if self.max_evaluations == Some(0) {
            return Err(zero_limit("max_evaluations"));
        }
        self.aug_lag.validate()
    }
}

pub(crate) fn zero_limit(name: &'static str) -> OptimError {
    OptimError::InvalidSetting {
        name,
        value: 0.0,
        reason: "must be at least 1",
    }
}

/// Validating builder for [`PatternSearchSettings`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PatternSearchBuilder(PatternSearchSettings);

impl PatternSearchBuilder {
    /// Sets `initial_mesh_size`.
    pub fn initial_mesh_size(mut self, v: f64) -> Self {
        self.0.initial_mesh_size = v;
        self
    }
    /// Sets `mesh_tolerance`.
    pub fn mesh_tolerance(mut self, v: f64) -> Self {
        self.0.mesh_tolerance = v;
        self
    }
    /// Sets `step_tolerance`.
    pub fn step_tolerance(mut self, v: f64) -> Self {
        self.0.step_tolerance = v;
        self
    }
    /// Sets `function_tolerance`.
    pub fn function_tolerance(mut self, v: f64) -> Self {
        self.0.function_tolerance = v;
        self
    }
    /// Sets `expansion_factor`.
    pub fn expansion_factor(mut self, v: f64) -> Self {
        self.0.expansion_factor = v;
        self
    }
    /// Sets `contraction_factor`.
    pub fn contraction_factor(mut self, v: f64) -> Self {
        self.0.contraction_factor = v;
        self
    }
    /// Sets `max_iterations`.
    pub fn max_iterations(mut self, v: usize) -> Self {
        self.0.max_iterations = Some(v);
        self
    }
    /// Sets `max_evaluations`.
    pub fn max_evaluations(mut self, v: usize) -> Self {
        self.0.max_evaluations = Some(v);
        self
    }
    /// Sets the poll mode.
    pub fn poll(mut self, v: PollMode) -> Self {
        self.0.poll = v;
        self
    }
    /// Sets the augmented-Lagrangian settings.
    pub fn aug_lag(mut self, v: AugLagSettings) -> Self {
        self.0.aug_lag = v;
        self
    }
    /// Sets the constraint tolerance.
    pub fn constraint_tolerance(mut self, v: f64) -> Self {
        self.0.aug_lag.constraint_tolerance = v;
        self
    }
    /// Switches the iteration trace on or off.
    pub fn record_trace(mut self, v: bool) -> Self {
        self.0.record_trace = v;
        self
    }
    /// Validates and returns the settings.
    pub fn build(self) -> Result<PatternSearchSettings, OptimError> {
        self.0.validate()?;
        Ok(self.0)
    }
}

/// Minimises `problem` over `space` from the physical start point `x0` by GPS 2N.
///
/// Errors only for bad input (settings, start point); every run outcome is a
/// [`Status`](super::Status) in the result.
pub fn pattern_search<P: Problem + ?Sized>(
    problem: &mut P,
    space: &Space,
    x0: &[f64],
    settings: &PatternSearchSettings,
) -> Result<OptimResult, OptimError> {
    settings.validate()?;
    space.check_start(x0)?;
    let n = space.dim();
    let mut merit = Merit::new(Evaluator::new(problem, space), &settings.aug_lag);
    let mut u = vec![0.0; n];
    space.to_scaled(x0, &mut u);
    space.project(&mut u);
    let p = merit.value(&u);
    let c = merit.constraints().to_vec();
    let mut gps = Gps {
        space,
        settings,
        max_iterations: settings.max_iterations.unwrap_or(100 * n),
        max_evaluations: settings.max_evaluations.unwrap_or(2000 * n),
        trial: u.clone(),
        best: u.clone(),
        best_c: c.clone(),
        u,
        p,
        c,
        mesh: settings.initial_mesh_size,
        iterations: 0,
        trace: Vec::new(),
    };
    let first_tol = (settings.initial_mesh_size * 1e-2).max(settings.mesh_tolerance);
    let stop = auglag::run(
        &mut merit,
        &mut gps,
        &settings.aug_lag,
        first_tol,
        settings.mesh_tolerance,
    );
    Ok(auglag::finish(
        merit,
        &gps.u,
        gps.p,
        &gps.c,
        stop,
        gps.iterations,
        gps.trace,
        settings.aug_lag.constraint_tolerance,
    ))
}

/// GPS state: incumbent, mesh and reusable buffers.
struct Gps<'a> {
    space: &'a Space,
    settings: &'a PatternSearchSettings,
    max_iterations: usize,
    max_evaluations: usize,
    u: Vec<f64>,
    p: Point,
    c: Vec<f64>,
    trial: Vec<f64>,
    best: Vec<f64>,
    best_c: Vec<f64>,
    mesh: f64,
    iterations: usize,
    trace: Vec<TraceEntry>,
}

impl InnerSolver for Gps<'_> {
    fn run_stage<P: Problem + ?Sized>(&mut self, merit: &mut Merit<'_, P>, tol: f64) -> StageStop {
        let s = self.settings;
        let last_stage = tol <= s.mesh_tolerance;
        if self.iterations > 0 {
            // A new stage changed the merit landscape: give the mesh room to move again.
            self.mesh = self.mesh.max(10.0 * tol).min(s.initial_mesh_size);
        }
        let n = self.u.len();
        let (lo, hi) = (self.space.lower_scaled(), self.space.upper_scaled());
        loop {
            if self.mesh < tol {
                return StageStop::Converged(Tolerance::Mesh);
            }
            if self.iterations >= self.max_iterations {
                return StageStop::MaxIterations;
            }
            if merit.ev.evals >= self.max_evaluations {
                return StageStop::MaxEvaluations;
            }
            self.iterations += 1;
            let mesh = self.mesh;
            let mut best = self.p;
            let mut success = false;
            self.trial.copy_from_slice(&self.u);
            for k in 0..2 * n {
                let i = k % n;
                let step = if k < n { mesh } else { -mesh };
                let ti = (self.u[i] + step).clamp(lo[i], hi[i]);
                if ti == self.u[i] {
                    continue;
                }
                if merit.ev.evals >= self.max_evaluations {
                    break;
                }
                self.trial[i] = ti;
                let pt = merit.value(&self.trial);
                if pt.merit < best.merit {
                    best = pt;
                    success = true;
                    self.best.copy_from_slice(&self.trial);
                    self.best_c.copy_from_slice(merit.constraints());
                    if s.poll == PollMode::Opportunistic {
                        break;
                    }
                }
                self.trial[i] = self.u[i];
            }
            let mut stop = None;
            if success {
                let dx = self
                    .u
                    .iter()
                    .zip(&self.best)
                    .fold(0.0_f64, |acc, (a, b)| acc.max((a - b).abs()));
                let df = self.p.merit - best.merit;
                std::mem::swap(&mut self.u, &mut self.best);
                std::mem::swap(&mut self.c, &mut self.best_c);
                self.p = best;
                self.mesh *= s.expansion_factor;
                if last_stage && mesh < s.step_tolerance {
                    if dx < s.step_tolerance {
                        stop = Some(StageStop::Converged(Tolerance::Step));
                    } else if df < s.function_tolerance {
                        stop = Some(StageStop::Converged(Tolerance::Function));
                    }
                }
            } else {
                self.mesh *= s.contraction_factor;
            }
            if s.record_trace {
                self.trace.push(TraceEntry {
                    iteration: self.iterations,
                    evaluations: merit.ev.evals,
                    f: self.p.f,
                    mesh_size: self.mesh,
                    max_violation: self.p.viol,
                });
            }
            if let Some(stop) = stop {
                return stop;
            }
        }
    }

    fn incumbent_constraints(&self) -> &[f64] {
        &self.c
    }

    fn refresh<P: Problem + ?Sized>(&mut self, merit: &Merit<'_, P>) {
        self.p = merit.combine(self.p.f, &self.c);
    }
}
