//! The result type shared by pattern search and Nelder–Mead.

/// Which stopping test a converged run met.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Tolerance {
    /// Pattern search: the mesh size fell below `mesh_tolerance`.
    Mesh,
    /// Pattern search: after a successful poll both the step and the mesh size were below
    /// `step_tolerance`.
    Step,
    /// Pattern search: after a successful poll the change in the (merit) function was below
    /// `function_tolerance` while the mesh size was below `step_tolerance`.
    Function,
    /// Nelder–Mead: fminsearch's test — the simplex is within `tol_x` of its best vertex and
    /// the function values within `tol_fun` of the best value.
    Simplex,
}

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    /// A stopping tolerance was met at a point satisfying the constraints to
    /// `constraint_tolerance`.
    Converged(Tolerance),
    /// The iteration limit was reached (the point returned is feasible).
    MaxIterations,
    /// The evaluation limit was reached (the point returned is feasible).
    MaxEvaluations,
    /// The returned point violates a constraint by more than `constraint_tolerance`, or no
    /// point with a finite objective was found, whatever stopped the run. Never reported as
    /// converged.
    Infeasible,
    /// The augmented-Lagrangian penalty reached `max_penalty` at a feasible point whose
    /// complementarity did not settle to `constraint_tolerance`.
    Stalled,
}

/// One line of the iteration trace.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TraceEntry {
    /// Iteration number (1-based, counted over all augmented-Lagrangian stages).
    pub iteration: usize,
    /// Problem evaluations so far.
    pub evaluations: usize,
    /// True objective f at the incumbent.
    pub f: f64,
    /// Mesh size (pattern search) or simplex size max‖vⱼ − v₁‖∞ (Nelder–Mead), scaled units.
    pub mesh_size: f64,
    /// Largest constraint violation max(0, maxᵢ cᵢ) at the incumbent.
    pub max_violation: f64,
}

/// Outcome of [`pattern_search`](super::pattern_search()) or
/// [`nelder_mead`](super::nelder_mead()).
#[derive(Debug, Clone, PartialEq)]
pub struct OptimResult {
    /// The point returned, in physical coordinates.
    pub x: Vec<f64>,
    /// Objective at `x`.
    pub f: f64,
    /// Constraint values c(x) (feasible when ≤ 0).
    pub constraints: Vec<f64>,
    /// max(0, maxᵢ cᵢ(x)).
    pub max_violation: f64,
    /// Lagrange-multiplier estimates max(0, λᵢ + ρ cᵢ) at the augmented-Lagrangian incumbent
    /// (empty if unconstrained).
    pub multipliers: Vec<f64>,
    /// How the run ended.
    pub status: Status,
    /// Number of problem evaluations.
    pub evaluations: usize,
    /// Number of iterations (polls or simplex steps) over all stages.
    pub iterations: usize,
    /// One entry per iteration (empty if the trace was switched off).
    pub trace: Vec<TraceEntry>,
}

impl OptimResult {
    /// True if the status is [`Status::Converged`].
    pub fn converged(&self) -> bool {
        matches!(self.status, Status::Converged(_))
    }
}
