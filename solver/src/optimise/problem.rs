//! The problem interface: an objective f(x) and optional inequality constraints c(x) ≤ 0.
//!
//! One call of [`Problem::evaluate`] returns the objective and fills the constraint vector,
//! because in this project both usually come from the same simulated response (peak and
//! settling time of one run). Evaluations are counted by the optimisers.
//!
//! Non-finite values are never propagated: a NaN or ±∞ objective is read as +∞ (the point is
//! worse than any finite one) and a NaN constraint value as +∞ (violated).

/// A minimisation problem: min f(x) subject to cᵢ(x) ≤ 0, i = 1…m (bounds live in the
/// [`Space`](super::Space)).
pub trait Problem {
    /// Number m of inequality constraints (0 for an unconstrained problem).
    fn num_constraints(&self) -> usize {
        0
    }

    /// Evaluates the objective at the physical point `x` and writes the m constraint values
    /// cᵢ(x) (feasible when ≤ 0) into `c`.
    fn evaluate(&mut self, x: &[f64], c: &mut [f64]) -> f64;
}

/// An unconstrained problem from a closure `f(x)`.
#[derive(Debug, Clone)]
pub struct Objective<F>(pub F);

impl<F: FnMut(&[f64]) -> f64> Problem for Objective<F> {
    fn evaluate(&mut self, x: &[f64], _c: &mut [f64]) -> f64 {
        (self.0)(x)
    }
}

/// A constrained problem from a closure `f(x, c) -> objective` that also fills the
/// `num_constraints` constraint values.
#[derive(Debug, Clone)]
pub struct Constrained<F> {
    /// Number of inequality constraints the closure writes.
    pub num_constraints: usize,
    /// The closure: returns f(x), writes c(x) into its second argument.
    pub function: F,
}

impl<F: FnMut(&[f64], &mut [f64]) -> f64> Problem for Constrained<F> {
    fn num_constraints(&self) -> usize {
        self.num_constraints
    }
    fn evaluate(&mut self, x: &[f64], c: &mut [f64]) -> f64 {
        (self.function)(x, c)
    }
}

/// The largest violation max(0, maxᵢ cᵢ) of a constraint vector.
pub fn max_violation(c: &[f64]) -> f64 {
    c.iter().fold(0.0_f64, |acc, &ci| acc.max(ci))
}

/// Counting, sanitising evaluator in scaled coordinates (reuses its buffers).
pub(crate) struct Evaluator<'a, P: Problem + ?Sized> {
    problem: &'a mut P,
    space: &'a super::Space,
    x: Vec<f64>,
    c: Vec<f64>,
    /// Number of problem evaluations so far.
    pub evals: usize,
}

impl<'a, P: Problem + ?Sized> Evaluator<'a, P> {
    pub(crate) fn new(problem: &'a mut P, space: &'a super::Space) -> Self {
        let m = problem.num_constraints();
        Self {
            problem,
            space,
            x: vec![0.0; space.dim()],
            c: vec![0.0; m],
            evals: 0,
        }
    }

    pub(crate) fn num_constraints(&self) -> usize {
        self.c.len()
    }

    pub(crate) fn space(&self) -> &'a super::Space {
        self.space
    }

    /// Evaluates at the scaled point `s`; returns the sanitised objective. The sanitised
    /// constraints are then in [`Self::constraints`].
    pub(crate) fn eval(&mut self, s: &[f64]) -> f64 {
        self.space.to_physical(s, &mut self.x);
        self.eval_here()
    }

    /// Evaluates at the physical point `x` exactly (no round trip through scaled coordinates).
    pub(crate) fn eval_physical(&mut self, x: &[f64]) -> f64 {
        self.x.copy_from_slice(x);
        self.eval_here()
    }

    fn eval_here(&mut self) -> f64 {
        self.evals += 1;
        let f = self.problem.evaluate(&self.x, &mut self.c);
        for ci in &mut self.c {
            if ci.is_nan() {
                *ci = f64::INFINITY;
            }
        }
        if f.is_finite() { f } else { f64::INFINITY }
    }

    /// Constraint values of the last evaluation.
    pub(crate) fn constraints(&self) -> &[f64] {
        &self.c
    }
}
