//! Dense convex QPs solved with Clarabel's interior-point `DefaultSolver`.
//!
//! Problem: min ½ xᵀP x + qᵀx  s.t.  A x ≤ b,  E x = d,  l ≤ x ≤ u,
//! with P symmetric positive semidefinite (only its upper triangle is read) and bounds that may
//! be infinite (an infinite bound adds no row). In Clarabel's conic form A x + s = b, s ∈ K,
//! the equalities are a zero cone and the inequalities and finite bounds one nonnegative cone.
//!
//! Multipliers follow the Lagrangian
//! L = ½ xᵀPx + qᵀx + zᵀ(Ax − b) + yᵀ(Ex − d) + ν_uᵀ(x − u) + ν_lᵀ(l − x),
//! so at a solution P x + q + Aᵀz + Eᵀy + ν_u − ν_l = 0 with z, ν_u, ν_l ≥ 0.
//!
//! Clarabel runs silently with gap and feasibility tolerances 1e-10 (defaults 1e-8), since
//! the refinement and least-squares steps want accurate multipliers.
//!
//! ## Reference
//! - P. J. Goulart, Y. Chen, "Clarabel: An interior-point solver for conic programs with
//!   quadratic objectives", arXiv:2405.12762 (2024).

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT, SupportedConeT, ZeroConeT,
};
use nalgebra::{DMatrix, DVector};

use super::error::OptimError;

/// Clarabel's termination status.
pub use clarabel::solver::SolverStatus as QpStatus;

/// A dense QP; build with [`Qp::new`] and the `with_*` methods.
#[derive(Debug, Clone, PartialEq)]
pub struct Qp {
    /// Hessian P (n × n, symmetric PSD; the upper triangle is used).
    pub p: DMatrix<f64>,
    /// Linear term q (n).
    pub q: DVector<f64>,
    /// Inequality matrix A (m × n) of A x ≤ b.
    pub a_ineq: DMatrix<f64>,
    /// Inequality right-hand side b (m).
    pub b_ineq: DVector<f64>,
    /// Equality matrix E (k × n) of E x = d.
    pub a_eq: DMatrix<f64>,
    /// Equality right-hand side d (k).
    pub b_eq: DVector<f64>,
    /// Lower bounds l (n; −∞ allowed).
    pub lower: DVector<f64>,
    /// Upper bounds u (n; +∞ allowed).
    pub upper: DVector<f64>,
}

impl Qp {
    /// min ½ xᵀP x + qᵀx with no constraints yet.
    pub fn new(p: DMatrix<f64>, q: DVector<f64>) -> Self {
        let n = q.len();
        Self {
            p,
            q,
            a_ineq: DMatrix::zeros(0, n),
            b_ineq: DVector::zeros(0),
            a_eq: DMatrix::zeros(0, n),
            b_eq: DVector::zeros(0),
            lower: DVector::from_element(n, f64::NEG_INFINITY),
            upper: DVector::from_element(n, f64::INFINITY),
        }
    }

    /// Sets the inequalities A x ≤ b.
    pub fn with_inequalities(mut self, a: DMatrix<f64>, b: DVector<f64>) -> Self {
        self.a_ineq = a;
        self.b_ineq = b;
        self
    }

    /// Sets the equalities E x = d.
    pub fn with_equalities(mut self, e: DMatrix<f64>, d: DVector<f64>) -> Self {
        self.a_eq = e;
        self.b_eq = d;
        self
    }

    /// Sets the bounds l ≤ x ≤ u.
    pub fn with_bounds(mut self, lower: DVector<f64>, upper: DVector<f64>) -> Self {
        self.lower = lower;
        self.upper = upper;
        self
    }

    fn validate(&self) -> Result<(), OptimError> {
        let n = self.q.len();
        if n == 0 {
            return Err(OptimError::Empty);
        }
        let dim = |what, expected, got| {
            if expected == got {
                Ok(())
            } else {
                Err(OptimError::DimensionMismatch {
                    what,
                    expected,
                    got,
                })
            }
        };
        dim("P rows", n, self.p.nrows())?;
        dim("P columns", n, self.p.ncols())?;
        dim("inequality matrix columns", n, self.a_ineq.ncols())?;
        dim(
            "inequality right-hand side",
            self.a_ineq.nrows(),
            self.b_ineq.len(),
        )?;
        dim("equality matrix columns", n, self.a_eq.ncols())?;
        dim(
            "equality right-hand side",
            self.a_eq.nrows(),
            self.b_eq.len(),
        )?;
        dim("lower bounds", n, self.lower.len())?;
        dim("upper bounds", n, self.upper.len())?;
        let finite = |what, data: &[f64]| match data.iter().position(|v| !v.is_finite()) {
            Some(index) => Err(OptimError::NonFiniteData { what, index }),
            None => Ok(()),
        };
        finite("P", self.p.as_slice())?;
        finite("q", self.q.as_slice())?;
        finite("inequality matrix", self.a_ineq.as_slice())?;
        finite("inequality right-hand side", self.b_ineq.as_slice())?;
        finite("equality matrix", self.a_eq.as_slice())?;
        finite("equality right-hand side", self.b_eq.as_slice())?;
        for i in 0..n {
            let (l, u) = (self.lower[i], self.upper[i]);
            if l.is_nan() || u.is_nan() || l > u || l == f64::INFINITY || u == f64::NEG_INFINITY {
                return Err(OptimError::InvalidBounds {
                    variable: format!("x[{i}]"),
                    lower: l,
                    upper: u,
                    reason: "QP bounds must satisfy lower <= upper, not NaN",
                });
            }
        }
        Ok(())
    }
}

/// Solution of [`solve_qp`].
#[derive(Debug, Clone, PartialEq)]
pub struct QpSolution {
    /// The minimiser x.
    pub x: DVector<f64>,
    /// ½ xᵀPx + qᵀx at `x`.
    pub objective: f64,
    /// Clarabel's status.
    pub status: QpStatus,
    /// Multipliers z ≥ 0 of A x ≤ b.
    pub ineq_multipliers: DVector<f64>,
    /// Multipliers y of E x = d.
    pub eq_multipliers: DVector<f64>,
    /// Multipliers ν_l ≥ 0 of x ≥ l (0 for infinite bounds).
    pub lower_multipliers: DVector<f64>,
    /// Multipliers ν_u ≥ 0 of x ≤ u (0 for infinite bounds).
    pub upper_multipliers: DVector<f64>,
    /// Interior-point iterations.
    pub iterations: u32,
}

impl QpSolution {
    /// True for `Solved` and `AlmostSolved` (reduced accuracy).
    pub fn is_solved(&self) -> bool {
        matches!(self.status, QpStatus::Solved | QpStatus::AlmostSolved)
    }
}

/// Clarabel's default interior-point iteration limit, used by [`solve_qp`].
pub const QP_MAX_ITERATIONS: u32 = 200;

/// Solves a dense convex QP with Clarabel. Errors only for malformed data; an infeasible or
/// unbounded QP is reported in [`QpSolution::status`].
pub fn solve_qp(qp: &Qp) -> Result<QpSolution, OptimError> {
    solve_qp_limited(qp, QP_MAX_ITERATIONS)
}

/// [`solve_qp`] with at most `max_iterations` interior-point iterations (a run cut short is
/// reported as Clarabel's `MaxIterations` status, never as solved).
pub fn solve_qp_limited(qp: &Qp, max_iterations: u32) -> Result<QpSolution, OptimError> {
    qp.validate()?;
    let n = qp.q.len();
    let (k, m) = (qp.a_eq.nrows(), qp.a_ineq.nrows());
    let upper_rows: Vec<usize> = (0..n).filter(|&i| qp.upper[i].is_finite()).collect();
    let lower_rows: Vec<usize> = (0..n).filter(|&i| qp.lower[i].is_finite()).collect();
    let rows = k + m + upper_rows.len() + lower_rows.len();

    // Stacked constraint matrix and right-hand side: [E; A; I_u; −I_l].
    let mut a = DMatrix::<f64>::zeros(rows, n);
    let mut b = vec![0.0; rows];
    a.view_mut((0, 0), (k, n)).copy_from(&qp.a_eq);
    b[..k].copy_from_slice(qp.b_eq.as_slice());
    a.view_mut((k, 0), (m, n)).copy_from(&qp.a_ineq);
    b[k..k + m].copy_from_slice(qp.b_ineq.as_slice());
    for (r, &i) in upper_rows.iter().enumerate() {
        a[(k + m + r, i)] = 1.0;
        b[k + m + r] = qp.upper[i];
    }
    let off = k + m + upper_rows.len();
    for (r, &i) in lower_rows.iter().enumerate() {
        a[(off + r, i)] = -1.0;
        b[off + r] = -qp.lower[i];
    }

    let p_csc = dense_to_csc(&qp.p, true);
    let a_csc = dense_to_csc(&a, false);
    let mut cones: Vec<SupportedConeT<f64>> = Vec::with_capacity(2);
    if k > 0 {
        cones.push(ZeroConeT(k));
    }
    if rows > k {
        cones.push(NonnegativeConeT(rows - k));
    }
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .tol_gap_abs(1e-10)
        .tol_gap_rel(1e-10)
        .tol_feas(1e-10)
        .max_iter(max_iterations)
        .build()
        .map_err(|e| OptimError::Clarabel(e.to_string()))?;
    let mut solver = DefaultSolver::new(&p_csc, qp.q.as_slice(), &a_csc, &b, &cones, settings)
        .map_err(|e| OptimError::Clarabel(format!("{e:?}")))?;
    solver.solve();
    let sol = &solver.solution;
    let z = &sol.z;
    let mut lower_mult = DVector::zeros(n);
    let mut upper_mult = DVector::zeros(n);
    for (r, &i) in upper_rows.iter().enumerate() {
        upper_mult[i] = z[k + m + r];
    }
    for (r, &i) in lower_rows.iter().enumerate() {
        lower_mult[i] = z[off + r];
    }
    let x = DVector::from_column_slice(&sol.x);
    let objective = 0.5 * (x.transpose() * symmetric_upper(&qp.p) * &x)[(0, 0)] + qp.q.dot(&x);
    Ok(QpSolution {
        objective,
        x,
        status: sol.status,
        ineq_multipliers: DVector::from_column_slice(&z[k..k + m]),
        eq_multipliers: DVector::from_column_slice(&z[..k]),
        lower_multipliers: lower_mult,
        upper_multipliers: upper_mult,
        iterations: sol.iterations,
    })
}

/// The symmetric matrix whose upper triangle is that of `p`.
fn symmetric_upper(p: &DMatrix<f64>) -> DMatrix<f64> {
    let mut s = p.clone();
    for j in 0..p.ncols() {
        for i in j + 1..p.nrows() {
            s[(i, j)] = p[(j, i)];
        }
    }
    s
}

/// Column-compressed copy of a dense matrix, dropping exact zeros (upper triangle only if
/// `upper`).
fn dense_to_csc(a: &DMatrix<f64>, upper: bool) -> CscMatrix<f64> {
    let (m, n) = a.shape();
    let mut colptr = Vec::with_capacity(n + 1);
    let mut rowval = Vec::new();
    let mut nzval = Vec::new();
    colptr.push(0);
    for j in 0..n {
        let last = if upper { (j + 1).min(m) } else { m };
        for i in 0..last {
            let v = a[(i, j)];
            if v != 0.0 {
                rowval.push(i);
                nzval.push(v);
            }
        }
        colptr.push(rowval.len());
    }
    CscMatrix::new(m, n, colptr, rowval, nzval)
}
