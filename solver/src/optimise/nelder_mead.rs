//! Nelder–Mead simplex search, as MATLAB's `fminsearch` (Lagarias et al. 1998).
//!
//! Initial simplex (as fminsearch, in physical units): x₀ and, for each j, x₀ with component j
//! multiplied by 1.05, or set to 0.00025 if it is zero; if that leaves the bounds the factor
//! 0.95 is used instead (then clamped). The vertices are then mapped to scaled coordinates,
//! where the search runs.
//!
//! Each iteration, with the vertices sorted f₁ ≤ … ≤ f_{n+1} and x̄ the centroid of the best n:
//! reflect x_r = 2x̄ − x_{n+1}; if f_r < f₁ try the expansion x_e = 3x̄ − 2x_{n+1} (keep the
//! better of the two); else if f_r < f_n accept x_r; else contract outside
//! x_c = 1.5x̄ − 0.5x_{n+1} (if f_r < f_{n+1}, accept if f_c ≤ f_r) or inside
//! x_cc = 0.5x̄ + 0.5x_{n+1} (accept if f_cc < f_{n+1}); failing that, shrink towards x₁ by ½.
//! Coefficients: reflection 1, expansion 2, contraction ½, shrink ½.
//!
//! Stopping test (fminsearch's): max_j |f₁ − f_j| ≤ max(`tol_fun`, 10 eps(f₁)) and
//! max_j ‖x_j − x₁‖∞ ≤ max(`tol_x`, 10 eps(max x₁)), in scaled coordinates.
//!
//! Bounds: the simplex lives in unconstrained coordinates z mapped onto the scaled box by the
//! transformation of D'Errico's `fminsearchbnd`: s = a + (b − a)(sin z + 1)/2 for a variable
//! with both bounds, s = a + z² (lower bound only), s = b − z² (upper bound only), s = z (none).
//! Every vertex is therefore feasible and, unlike projecting trial points, the simplex never
//! flattens against a bound. `tol_x` is measured in z.
//! Constraints: the augmented-Lagrangian stages of the `auglag` module, each stage a fresh
//! fminsearch run from the incumbent with `tol_x`, `tol_fun` scaled by 10^(2−k) (stage k),
//! down to the final values.
//!
//! Defaults: `tol_x` = `tol_fun` = 1e-4, `max_iterations` = `max_evaluations` = 200·N (both
//! counted over all stages), constraint tolerance 1e-6.
//!
//! ## Reference
//! - J. C. Lagarias, J. A. Reeds, M. H. Wright, P. E. Wright, "Convergence properties of the
//!   Nelder–Mead simplex method in low dimensions", SIAM J. Optim. 9 (1998) 112–147.
//! - J. A. Nelder, R. Mead, "A simplex method for function minimization", Comput. J. 7 (1965)
//!   308–313.

use super::auglag::{self, AugLagSettings, InnerSolver, Merit, Point, StageStop, positive};
use super::error::OptimError;
use super::pattern::zero_limit;
use super::problem::{Evaluator, Problem};
use super::result::{OptimResult, Tolerance, TraceEntry};
use super::space::Space;

/// Settings of [`nelder_mead`]; build with [`NelderMeadSettings::builder`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NelderMeadSettings {
    /// Simplex-size tolerance (scaled units). Default 1e-4 (fminsearch's `TolX`).
    pub tol_x: f64,
    /// Function-spread tolerance. Default 1e-4 (fminsearch's `TolFun`).
    pub tol_fun: f64,
    /// Iteration limit; `None` = 200·N (fminsearch's `MaxIter`).
    pub max_iterations: Option<usize>,
    /// Evaluation limit; `None` = 200·N (fminsearch's `MaxFunEvals`).
    pub max_evaluations: Option<usize>,
    /// Constraint handling (used only when the problem has constraints).
    pub aug_lag: AugLagSettings,
    /// Record one [`TraceEntry`] per iteration. Default true.
    pub record_trace: bool,
}

impl Default for NelderMeadSettings {
    fn default() -> Self {
        Self {
            tol_x: 1e-4,
            tol_fun: 1e-4,
            max_iterations: None,
            max_evaluations: None,
            aug_lag: AugLagSettings::default(),
            record_trace: true,
        }
    }
}

impl NelderMeadSettings {
    /// A builder starting from the defaults.
    pub fn builder() -> NelderMeadBuilder {
        NelderMeadBuilder(Self::default())
    }

    /// Checks every setting; names the first bad one.
    pub fn validate(&self) -> Result<(), OptimError> {
        positive("tol_x", self.tol_x)?;
        positive("tol_fun", self.tol_fun)?;
        if self.max_iterations == Some(0) {
            return Err(zero_limit("max_iterations"));
        }
        if self.max_evaluations == Some(0) {
            return Err(zero_limit("max_evaluations"));
        }
        self.aug_lag.validate()
    }
}

/// Validating builder for [`NelderMeadSettings`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NelderMeadBuilder(NelderMeadSettings);

impl NelderMeadBuilder {
    /// Sets `tol_x`.
    pub fn tol_x(mut self, v: f64) -> Self {
        self.0.tol_x = v;
        self
    }
    /// Sets `tol_fun`.
    pub fn tol_fun(mut self, v: f64) -> Self {
        self.0.tol_fun = v;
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
    pub fn build(self) -> Result<NelderMeadSettings, OptimError> {
        self.0.validate()?;
        Ok(self.0)
    }
}

/// Minimises `problem` over `space` from the physical start point `x0` by Nelder–Mead.
pub fn nelder_mead<P: Problem + ?Sized>(
    problem: &mut P,
    space: &Space,
    x0: &[f64],
    settings: &NelderMeadSettings,
) -> Result<OptimResult, OptimError> {
    settings.validate()?;
    space.check_start(x0)?;
    let n = space.dim();
    let mut merit = Merit::new(Evaluator::new(problem, space), &settings.aug_lag);
    let m = merit.ev.num_constraints();
    let mut s0 = vec![0.0; n];
    space.to_scaled(x0, &mut s0);
    space.project(&mut s0);
    let p0 = merit.value(&s0);
    let c0 = merit.constraints().to_vec();
    let transform = BoxTransform {
        lo: space.lower_scaled(),
        hi: space.upper_scaled(),
    };
    let mut z0 = vec![0.0; n];
    transform.to_z(&s0, &mut z0);
    let vertex = |z: Vec<f64>, p, c: Vec<f64>| Vertex { z, p, c };
    let mut nm = Simplex {
        space,
        settings,
        max_iterations: settings.max_iterations.unwrap_or(200 * n),
        max_evaluations: settings.max_evaluations.unwrap_or(200 * n),
        transform,
        s_buf: s0.clone(),
        v: (0..=n)
            .map(|_| vertex(z0.clone(), p0, c0.clone()))
            .collect(),
        trial: [0, 1, 2].map(|_| vertex(z0.clone(), p0, vec![0.0; m])),
        centroid: vec![0.0; n],
        x_phys: vec![0.0; n],
        iterations: 0,
        trace: Vec::new(),
    };
    let first_tol = (settings.tol_x * 1e2).max(settings.tol_x);
    let stop = auglag::run(
        &mut merit,
        &mut nm,
        &settings.aug_lag,
        first_tol,
        settings.tol_x,
    );
    let best = &nm.v[0];
    let mut s_best = vec![0.0; n];
    nm.transform.to_s(&best.z, &mut s_best);
    Ok(auglag::finish(
        merit,
        &s_best,
        best.p,
        &best.c,
        stop,
        nm.iterations,
        nm.trace,
        settings.aug_lag.constraint_tolerance,
    ))
}

#[derive(Debug, Clone)]
struct Vertex {
    /// Unconstrained coordinates.
    z: Vec<f64>,
    p: Point,
    c: Vec<f64>,
}

/// Simplex state; `v[0]` is always the best vertex.
struct Simplex<'a> {
    space: &'a Space,
    settings: &'a NelderMeadSettings,
    transform: BoxTransform<'a>,
    /// Scaled point of the vertex being evaluated.
    s_buf: Vec<f64>,
    max_iterations: usize,
    max_evaluations: usize,
    v: Vec<Vertex>,
    /// Buffers for reflection, expansion and contraction points.
    trial: [Vertex; 3],
    centroid: Vec<f64>,
    x_phys: Vec<f64>,
    iterations: usize,
    trace: Vec<TraceEntry>,
}

impl Simplex<'_> {
    /// Sets `trial[k].z` = x̄ + t (x̄ − x_worst) and evaluates it.
    fn probe<P: Problem + ?Sized>(&mut self, merit: &mut Merit<'_, P>, k: usize, t: f64) -> f64 {
        let worst = &self.v[self.v.len() - 1].z;
        let tr = &mut self.trial[k];
        for ((ti, &ci), &wi) in tr.z.iter_mut().zip(&self.centroid).zip(worst) {
            *ti = ci + t * (ci - wi);
        }
        self.transform.to_s(&tr.z, &mut self.s_buf);
        tr.p = merit.value(&self.s_buf);
        tr.c.copy_from_slice(merit.constraints());
        tr.p.merit
    }

    /// Replaces the worst vertex by `trial[k]`.
    fn accept(&mut self, k: usize) {
        let last = self.v.len() - 1;
        std::mem::swap(&mut self.v[last], &mut self.trial[k]);
    }

    fn sort(&mut self) {
        self.v.sort_by(|a, b| a.p.merit.total_cmp(&b.p.merit));
    }

    /// Builds fminsearch's initial simplex around `v[0]` (evaluates n vertices).
    fn build<P: Problem + ?Sized>(&mut self, merit: &mut Merit<'_, P>) {
        let n = self.centroid.len();
        let vars = self.space.variables();
        let (first, rest) = self.v.split_at_mut(1);
        let base = &first[0];
        self.transform.to_s(&base.z, &mut self.s_buf);
        self.space.to_physical(&self.s_buf, &mut self.x_phys);
        for (j, vert) in rest.iter_mut().enumerate() {
            let xj = self.x_phys[j];
            let mut y = if xj != 0.0 { 1.05 * xj } else { 0.00025 };
            if y > vars[j].upper || y < vars[j].lower {
                y = if xj != 0.0 { 0.95 * xj } else { -0.00025 };
            }
            y = y.clamp(vars[j].lower, vars[j].upper);
            let old = self.x_phys[j];
            self.x_phys[j] = y;
            self.space.to_scaled(&self.x_phys, &mut self.s_buf);
            self.x_phys[j] = old;
            self.space.project(&mut self.s_buf);
            self.transform.to_z(&self.s_buf, &mut vert.z);
            vert.p = merit.value(&self.s_buf);
            vert.c.copy_from_slice(merit.constraints());
        }
        debug_assert_eq!(rest.len(), n);
        self.sort();
    }

    fn simplex_size(&self) -> f64 {
        let best = &self.v[0].z;
        self.v[1..].iter().fold(0.0_f64, |acc, vert| {
            vert.z
                .iter()
                .zip(best)
                .fold(acc, |a, (x, y)| a.max((x - y).abs()))
        })
    }
}

fn eps(x: f64) -> f64 {
    f64::EPSILON * x.abs().max(f64::MIN_POSITIVE)
}

impl InnerSolver for Simplex<'_> {
    fn run_stage<P: Problem + ?Sized>(&mut self, merit: &mut Merit<'_, P>, tol: f64) -> StageStop {
        let n = self.centroid.len();
        let tol_x = tol;
        let tol_f = self.settings.tol_fun * tol / self.settings.tol_x;
        if merit.ev.evals + n > self.max_evaluations {
            return StageStop::MaxEvaluations;
        }
        self.build(merit);
        loop {
            let f1 = self.v[0].p.merit;
            let spread = self.v[1..]
                .iter()
                .fold(0.0_f64, |a, v| a.max((f1 - v.p.merit).abs()));
            let size = self.simplex_size();
            let max_x1 = self.v[0].z.iter().fold(f64::NEG_INFINITY, |a, &x| a.max(x));
            if spread <= tol_f.max(10.0 * eps(f1)) && size <= tol_x.max(10.0 * eps(max_x1)) {
                return StageStop::Converged(Tolerance::Simplex);
            }
            if self.iterations >= self.max_iterations {
                return StageStop::MaxIterations;
            }
            // An iteration needs up to n + 2 evaluations (reflection, contraction, shrink).
            if merit.ev.evals + n + 2 > self.max_evaluations {
                return StageStop::MaxEvaluations;
            }
            self.iterations += 1;
            self.centroid.fill(0.0);
            for vert in &self.v[..n] {
                for (c, &x) in self.centroid.iter_mut().zip(&vert.z) {
                    *c += x / n as f64;
                }
            }
            let f_n = self.v[n - 1].p.merit;
            let f_worst = self.v[n].p.merit;
            let fr = self.probe(merit, 0, 1.0);
            let mut shrink = false;
            if fr < f1 {
                let fe = self.probe(merit, 1, 2.0);
                self.accept(if fe < fr { 1 } else { 0 });
            } else if fr < f_n {
                self.accept(0);
            } else if fr < f_worst {
                let fc = self.probe(merit, 2, 0.5);
                if fc <= fr {
                    self.accept(2)
                } else {
                    shrink = true
                }
            } else {
                let fcc = self.probe(merit, 2, -0.5);
                if fcc < f_worst {
                    self.accept(2)
                } else {
                    shrink = true
                }
            }
            if shrink {
                let (first, rest) = self.v.split_at_mut(1);
                let best = &first[0].z;
                for vert in rest.iter_mut() {
                    for (x, &b) in vert.z.iter_mut().zip(best) {
                        *x = b + 0.5 * (*x - b);
                    }
                    self.transform.to_s(&vert.z, &mut self.s_buf);
                    vert.p = merit.value(&self.s_buf);
                    vert.c.copy_from_slice(merit.constraints());
                }
            }
            self.sort();
            if self.settings.record_trace {
                self.trace.push(TraceEntry {
                    iteration: self.iterations,
                    evaluations: merit.ev.evals,
                    f: self.v[0].p.f,
                    mesh_size: self.simplex_size(),
                    max_violation: self.v[0].p.viol,
                });
            }
        }
    }

    fn incumbent_constraints(&self) -> &[f64] {
        &self.v[0].c
    }

    fn refresh<P: Problem + ?Sized>(&mut self, merit: &Merit<'_, P>) {
        for vert in &mut self.v {
            vert.p = merit.combine(vert.p.f, &vert.c);
        }
        self.sort();
    }
}

/// fminsearchbnd's map between unconstrained z and the scaled box [lo, hi].
struct BoxTransform<'a> {
    lo: &'a [f64],
    hi: &'a [f64],
}

impl BoxTransform<'_> {
    fn to_s(&self, z: &[f64], s: &mut [f64]) {
        for (i, (si, &zi)) in s.iter_mut().zip(z).enumerate() {
            let (a, b) = (self.lo[i], self.hi[i]);
            *si = match (a.is_finite(), b.is_finite()) {
                (true, true) => (a + (b - a) * 0.5 * (zi.sin() + 1.0)).clamp(a, b),
                (true, false) => a + zi * zi,
                (false, true) => b - zi * zi,
                (false, false) => zi,
            };
        }
    }

    fn to_z(&self, s: &[f64], z: &mut [f64]) {
        for (i, (zi, &si)) in z.iter_mut().zip(s).enumerate() {
            let (a, b) = (self.lo[i], self.hi[i]);
            *zi = match (a.is_finite(), b.is_finite()) {
                (true, true) => (2.0 * (si - a) / (b - a) - 1.0).clamp(-1.0, 1.0).asin(),
                (true, false) => (si - a).max(0.0).sqrt(),
                (false, true) => (b - si).max(0.0).sqrt(),
                (false, false) => si,
            };
        }
    }
}
