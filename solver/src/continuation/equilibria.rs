//! Pseudo-arclength continuation of equilibria f(x, p) = 0, their eigenvalues and stability,
//! and the folds, branch points and Hopf points between the computed points.

use nalgebra::{Complex, DMatrix, DVector};

use super::error::{ContinuationError, Stage};
use super::hopf::{HopfPoint, HopfSettings, locate_hopf, newton_error};
use super::linalg::{fd_jacobian, newton, real_null_vector};
use super::system::ParamSystem;
use crate::error::SolverError;
use crate::stability::eigenvalues_dmatrix;

/// Settings of [`continue_equilibria`]. Steps are arclengths in the (x, p) space.
///
/// Defaults: `initial_step` 0.01, `min_step` 1e-8, `max_step` 0.1, `max_points` 1000,
/// `newton_tolerance` 1e-10 (on ‖Δ‖∞ relative to 1 + ‖(x, p)‖∞), `max_newton_iterations` 8,
/// `increasing` true, `locate` true, `max_locate_iterations` 40, `hopf` the defaults of
/// [`HopfSettings`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EquilibriumSettings {
    /// First arclength step.
    pub initial_step: f64,
    /// Smallest step: a failed corrector below it ends the branch.
    pub min_step: f64,
    /// Largest step.
    pub max_step: f64,
    /// Largest number of points on the branch (including the first).
    pub max_points: usize,
    /// Tolerance of the Newton corrector.
    pub newton_tolerance: f64,
    /// Iteration limit of the corrector.
    pub max_newton_iterations: usize,
    /// Start in the direction of increasing p (else decreasing).
    pub increasing: bool,
    /// Locate the special points found between two points.
    pub locate: bool,
    /// Iteration limit of the location of branch points (bisection–secant on the step).
    pub max_locate_iterations: usize,
    /// Settings of the Hopf location.
    pub hopf: HopfSettings,
}

impl Default for EquilibriumSettings {
    fn default() -> Self {
        Self {
            initial_step: 0.01,
            min_step: 1e-8,
            max_step: 0.1,
            max_points: 1000,
            newton_tolerance: 1e-10,
            max_newton_iterations: 8,
            increasing: true,
            locate: true,
            max_locate_iterations: 40,
            hopf: HopfSettings::default(),
        }
    }
}

pub(crate) fn positive(name: &'static str, value: f64) -> Result<(), SolverError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(SolverError::InvalidSetting {
            name,
            value,
            reason: "must be finite and positive",
        })
    }
}

pub(crate) fn at_least(name: &'static str, value: usize, min: usize) -> Result<(), SolverError> {
    if value >= min {
        Ok(())
    } else {
        Err(SolverError::InvalidSetting {
            name,
            value: value as f64,
            reason: "is below its minimum",
        })
    }
}

impl EquilibriumSettings {
    /// Checks the fields.
    pub fn validate(&self) -> Result<(), SolverError> {
        positive("initial_step", self.initial_step)?;
        positive("min_step", self.min_step)?;
        positive("max_step", self.max_step)?;
        positive("newton_tolerance", self.newton_tolerance)?;
        positive("hopf.tolerance", self.hopf.tolerance)?;
        if self.min_step > self.initial_step || self.initial_step > self.max_step {
            return Err(SolverError::InvalidSetting {
                name: "initial_step",
                value: self.initial_step,
                reason: "must lie between min_step and max_step",
            });
        }
        at_least("max_points", self.max_points, 2)?;
        at_least("max_newton_iterations", self.max_newton_iterations, 1)?;
        at_least("max_locate_iterations", self.max_locate_iterations, 1)?;
        at_least("hopf.max_iterations", self.hopf.max_iterations, 1)
    }
}

/// One point of an equilibrium branch.
#[derive(Debug, Clone, PartialEq)]
pub struct EquilibriumPoint {
    /// The parameter p.
    pub param: f64,
    /// The equilibrium x (f(x, p) = 0).
    pub x: Vec<f64>,
    /// Eigenvalues of f_x(x, p), by decreasing real part.
    pub eigenvalues: Vec<Complex<f64>>,
    /// Every eigenvalue has Re λ < 0.
    pub stable: bool,
    /// Number of eigenvalues with Re λ > 0.
    pub unstable: usize,
    /// The unit tangent (ẋ, ṗ) of the branch; `tangent[n]` = ṗ is the fold test function.
    pub tangent: Vec<f64>,
    /// det [f_x f_p; tangentᵀ]: the branch-point test function.
    pub bordered_determinant: f64,
    /// Corrector iterations.
    pub iterations: usize,
}

/// The kind of a special point of equilibria.
#[derive(Debug, Clone, PartialEq)]
pub enum EquilibriumEventKind {
    /// A fold (limit point): ṗ = 0, f_x singular with a one-dimensional null space.
    Fold,
    /// A branch point: the bordered Jacobian is singular.
    BranchPoint,
    /// A located Hopf point: a complex pair crosses the imaginary axis.
    Hopf(Box<HopfPoint>),
    /// The number of unstable complex eigenvalues changed but no Hopf point was located
    /// (e.g. two real eigenvalues met in the right half-plane); `omega` is the interpolated
    /// imaginary part of the critical pair.
    HopfCandidate {
        /// Interpolated Im λ, rad per unit time.
        omega: f64,
    },
}

/// Whether a detected special point was located.
#[derive(Debug, Clone, PartialEq)]
pub enum Location {
    /// Located to the Newton (or bisection) tolerance.
    Located {
        /// Iterations spent.
        iterations: usize,
    },
    /// Only bracketed between two branch points: the location failed with this error; the
    /// point's `param` and `x` are the linear interpolation.
    Bracketed(ContinuationError),
}

/// A special point between `points[after]` and `points[after + 1]`.
#[derive(Debug, Clone, PartialEq)]
pub struct EquilibriumEvent {
    /// Its kind (with the Hopf data).
    pub kind: EquilibriumEventKind,
    /// Index of the branch point before it.
    pub after: usize,
    /// The parameter value.
    pub param: f64,
    /// The equilibrium.
    pub x: Vec<f64>,
    /// Whether it was located.
    pub location: Location,
}

/// How a branch ended.
#[derive(Debug, Clone, PartialEq)]
pub enum BranchStatus {
    /// The branch left the parameter range (its last point is on the boundary).
    ReachedBoundary,
    /// `max_points` points were computed.
    MaxPoints,
    /// The continuation failed: the branch is incomplete.
    Failed(ContinuationError),
}

/// A computed equilibrium branch.
#[derive(Debug, Clone, PartialEq)]
pub struct EquilibriumBranch {
    /// The points in continuation order.
    pub points: Vec<EquilibriumPoint>,
    /// The special points, in continuation order.
    pub events: Vec<EquilibriumEvent>,
    /// How it ended.
    pub status: BranchStatus,
}

struct Ctx<'a> {
    sys: &'a dyn ParamSystem,
    n: usize,
    tol: f64,
    max_iter: usize,
}

impl Ctx<'_> {
    fn jac_fp(&self, y: &[f64]) -> (DMatrix<f64>, Vec<f64>) {
        let n = self.n;
        let mut j = DMatrix::zeros(n, n);
        self.sys.jacobian(&y[..n], y[n], &mut j);
        let mut fp = vec![0.0; n];
        self.sys.dfdp(&y[..n], y[n], &mut fp);
        (j, fp)
    }

    /// [f_x f_p; rowᵀ].
    fn bordered(&self, y: &[f64], row: &[f64]) -> DMatrix<f64> {
        let n = self.n;
        let (j, fp) = self.jac_fp(y);
        let mut m = DMatrix::zeros(n + 1, n + 1);
        m.view_mut((0, 0), (n, n)).copy_from(&j);
        for i in 0..n {
            m[(i, n)] = fp[i];
        }
        for k in 0..=n {
            m[(n, k)] = row[k];
        }
        m
    }

    /// Corrects the predictor y_prev + h·t on f = 0, t·(y − y_prev) = h.
    fn correct(
        &self,
        prev: &[f64],
        t: &[f64],
        h: f64,
    ) -> Result<(Vec<f64>, usize), ContinuationError> {
        let n = self.n;
        let mut z = DVector::from_iterator(n + 1, (0..=n).map(|k| prev[k] + h * t[k]));
        let mut residual = |z: &DVector<f64>, r: &mut DVector<f64>| {
            let mut f = vec![0.0; n];
            self.sys.rhs(&z.as_slice()[..n], z[n], &mut f);
            for i in 0..n {
                r[i] = f[i];
            }
            r[n] = (0..=n).map(|k| t[k] * (z[k] - prev[k])).sum::<f64>() - h;
        };
        let mut jac = |z: &DVector<f64>, _r: &DVector<f64>, m: &mut DMatrix<f64>| {
            *m = self.bordered(z.as_slice(), t);
        };
        let it = newton(&mut z, self.tol, self.max_iter, &mut residual, &mut jac)
            .map_err(|e| newton_error(e, Stage::Equilibrium, prev[n]))?;
        Ok((z.as_slice().to_vec(), it))
    }

    /// The unit tangent at y oriented by t·t_prev > 0: [f_x f_p; t_prevᵀ] t = e_{n+1}.
    fn tangent(&self, y: &[f64], t_prev: &[f64]) -> Result<(Vec<f64>, f64), ContinuationError> {
        let n = self.n;
        let m = self.bordered(y, t_prev);
        let mut rhs = DVector::zeros(n + 1);
        rhs[n] = 1.0;
        let t = m
            .lu()
            .solve(&rhs)
            .filter(|t| t.iter().all(|v| v.is_finite()))
            .ok_or(ContinuationError::SingularJacobian {
                stage: Stage::Equilibrium,
                param: y[n],
            })?;
        let t = &t / t.norm();
        let det = self.bordered(y, t.as_slice()).determinant();
        Ok((t.as_slice().to_vec(), det))
    }

    fn point(
        &self,
        y: Vec<f64>,
        tangent: Vec<f64>,
        det: f64,
        iterations: usize,
    ) -> Result<EquilibriumPoint, ContinuationError> {
        let n = self.n;
        let (j, _) = self.jac_fp(&y);
        let eigenvalues =
            eigenvalues_dmatrix(&j).map_err(|source| ContinuationError::Eigenvalues {
                stage: Stage::Equilibrium,
                param: y[n],
                source,
            })?;
        let unstable = eigenvalues.iter().filter(|z| z.re > 0.0).count();
        let stable = eigenvalues.iter().all(|z| z.re < 0.0);
        Ok(EquilibriumPoint {
            param: y[n],
            x: y[..n].to_vec(),
            eigenvalues,
            stable,
            unstable,
            tangent,
            bordered_determinant: det,
            iterations,
        })
    }
}

fn y_of(pt: &EquilibriumPoint) -> Vec<f64> {
    let mut y = pt.x.clone();
    y.push(pt.param);
    y
}

/// Eigenvalues with Re λ > 0 and Im λ ≠ 0.
fn unstable_complex(pt: &EquilibriumPoint) -> usize {
    pt.eigenvalues
        .iter()
        .filter(|z| z.re > 0.0 && z.im != 0.0)
        .count()
}

/// The complex eigenvalue (Im > 0) nearest the imaginary axis.
fn critical_pair(pt: &EquilibriumPoint) -> Option<Complex<f64>> {
    pt.eigenvalues
        .iter()
        .filter(|z| z.im > 0.0)
        .min_by(|a, b| a.re.abs().total_cmp(&b.re.abs()))
        .copied()
}

/// Continues the equilibria of `sys` from the guess (x0, p0) while p stays in
/// [`range.0`, `range.1`].
///
/// The first point is corrected at fixed p0; an error there (or in the settings) is returned
/// as `Err`. A failure further on ends the branch with [`BranchStatus::Failed`] and keeps the
/// points computed.
pub fn continue_equilibria(
    sys: &dyn ParamSystem,
    x0: &[f64],
    p0: f64,
    range: (f64, f64),
    settings: &EquilibriumSettings,
) -> Result<EquilibriumBranch, ContinuationError> {
    settings.validate()?;
    let n = sys.dim();
    if x0.len() != n {
        return Err(ContinuationError::DimensionMismatch {
            name: "x0",
            expected: n,
            got: x0.len(),
        });
    }
    let (lo, hi) = range;
    if !(lo.is_finite() && hi.is_finite() && lo < hi && p0 >= lo && p0 <= hi) {
        return Err(SolverError::InvalidRange {
            name: "continuation parameter (must contain the start value)",
            lo,
            hi,
        }
        .into());
    }
    let ctx = Ctx {
        sys,
        n,
        tol: settings.newton_tolerance,
        max_iter: settings.max_newton_iterations,
    };
    let (x, iterations) = correct_at_fixed_p(&ctx, x0, p0)?;
    let mut y = x;
    y.push(p0);
    // Initial tangent: the null vector of [f_x f_p] (a zero row makes the matrix square).
    let mut m = ctx.bordered(&y, &vec![0.0; n + 1]);
    for k in 0..=n {
        m[(n, k)] = 0.0;
    }
    let mut t0 = real_null_vector(&m).ok_or(ContinuationError::SingularJacobian {
        stage: Stage::Equilibrium,
        param: p0,
    })?;
    let sign = if settings.increasing { 1.0 } else { -1.0 };
    if t0[n] * sign < 0.0 || (t0[n] == 0.0 && t0[0] < 0.0) {
        t0 = -t0;
    }
    let (t, det) = ctx.tangent(&y, t0.as_slice())?;
    let mut points = vec![ctx.point(y, t, det, iterations)?];
    let mut events = Vec::new();
    let mut h = settings.initial_step;
    let status = loop {
        if points.len() >= settings.max_points {
            break BranchStatus::MaxPoints;
        }
        let prev = points.last().expect("the branch has its first point");
        let yp = y_of(prev);
        let (ynew, it) = match ctx.correct(&yp, &prev.tangent, h) {
            Ok(r) => r,
            Err(e) => {
                h *= 0.5;
                if h < settings.min_step {
                    let _ = e;
                    break BranchStatus::Failed(ContinuationError::StepBelowMinimum {
                        stage: Stage::Equilibrium,
                        param: prev.param,
                        step: h,
                        min_step: settings.min_step,
                    });
                }
                continue;
            }
        };
        let next = ctx
            .tangent(&ynew, &prev.tangent)
            .and_then(|(t, det)| ctx.point(ynew.clone(), t, det, it));
        let mut next = match next {
            Ok(p) => p,
            Err(e) => break BranchStatus::Failed(e),
        };
        let outside = next.param < lo || next.param > hi;
        if outside {
            // End exactly on the boundary when the branch crosses it transversally.
            let bound = if next.param > hi { hi } else { lo };
            let w = (bound - prev.param) / (next.param - prev.param);
            let guess: Vec<f64> = (0..n)
                .map(|i| prev.x[i] + w * (next.x[i] - prev.x[i]))
                .collect();
            match correct_at_fixed_p(&ctx, &guess, bound).and_then(|(x, it)| {
                let mut yb = x;
                yb.push(bound);
                let (t, det) = ctx.tangent(&yb, &prev.tangent)?;
                ctx.point(yb, t, det, it)
            }) {
                Ok(pb) => next = pb,
                Err(e) => break BranchStatus::Failed(e),
            }
        }
        let k = points.len() - 1;
        detect(&ctx, settings, &points[k], &next, k, &mut events);
        points.push(next);
        if outside {
            break BranchStatus::ReachedBoundary;
        }
        h = if it <= 3 {
            (h * 1.5).min(settings.max_step)
        } else if it >= 6 {
            (h * 0.5).max(settings.min_step)
        } else {
            h
        };
    };
    Ok(EquilibriumBranch {
        points,
        events,
        status,
    })
}

fn correct_at_fixed_p(
    ctx: &Ctx,
    x0: &[f64],
    p: f64,
) -> Result<(Vec<f64>, usize), ContinuationError> {
    let n = ctx.n;
    let mut z = DVector::from_column_slice(x0);
    let mut residual =
        |z: &DVector<f64>, r: &mut DVector<f64>| ctx.sys.rhs(z.as_slice(), p, r.as_mut_slice());
    let mut jac = |z: &DVector<f64>, _r: &DVector<f64>, m: &mut DMatrix<f64>| {
        *m = DMatrix::zeros(n, n);
        ctx.sys.jacobian(z.as_slice(), p, m)
    };
    let it = newton(&mut z, ctx.tol, ctx.max_iter, &mut residual, &mut jac)
        .map_err(|e| newton_error(e, Stage::Equilibrium, p))?;
    Ok((z.as_slice().to_vec(), it))
}

fn interpolate(a: &EquilibriumPoint, b: &EquilibriumPoint, w: f64) -> (Vec<f64>, f64) {
    let x = a.x.iter().zip(&b.x).map(|(u, v)| u + w * (v - u)).collect();
    (x, a.param + w * (b.param - a.param))
}

fn detect(
    ctx: &Ctx,
    settings: &EquilibriumSettings,
    a: &EquilibriumPoint,
    b: &EquilibriumPoint,
    after: usize,
    events: &mut Vec<EquilibriumEvent>,
) {
    let n = ctx.n;
    let (ta, tb) = (a.tangent[n], b.tangent[n]);
    if ta * tb < 0.0 {
        let w = ta / (ta - tb);
        let (x, p) = interpolate(a, b, w);
        let (location, x, p) = if settings.locate {
            match locate_fold(ctx, &x, p) {
                Ok((x, p, it)) => (Location::Located { iterations: it }, x, p),
                Err(e) => (Location::Bracketed(e), x, p),
            }
        } else {
            (Location::Bracketed(not_located(Stage::Fold, p)), x, p)
        };
        events.push(EquilibriumEvent {
            kind: EquilibriumEventKind::Fold,
            after,
            param: p,
            x,
            location,
        });
    }
    if a.bordered_determinant * b.bordered_determinant < 0.0 {
        let (x, p) = interpolate(a, b, 0.5);
        let (location, x, p) = if settings.locate {
            match locate_branch_point(ctx, settings, a, b) {
                Ok((x, p, it)) => (Location::Located { iterations: it }, x, p),
                Err(e) => (Location::Bracketed(e), x, p),
            }
        } else {
            (
                Location::Bracketed(not_located(Stage::BranchPoint, p)),
                x,
                p,
            )
        };
        events.push(EquilibriumEvent {
            kind: EquilibriumEventKind::BranchPoint,
            after,
            param: p,
            x,
            location,
        });
    }
    if unstable_complex(a) != unstable_complex(b) {
        let (ca, cb) = (critical_pair(a), critical_pair(b));
        let (w, omega) = match (ca, cb) {
            (Some(u), Some(v)) if u.re != v.re => {
                let w = (u.re / (u.re - v.re)).clamp(0.0, 1.0);
                (w, u.im + w * (v.im - u.im))
            }
            (Some(u), _) | (None, Some(u)) => (0.5, u.im),
            (None, None) => (0.5, 0.0),
        };
        let (x, p) = interpolate(a, b, w);
        let result = if settings.locate {
            locate_hopf(ctx.sys, &x, p, omega, &settings.hopf)
        } else {
            Err(not_located(Stage::Hopf, p))
        };
        match result {
            Ok(h) => events.push(EquilibriumEvent {
                after,
                param: h.param,
                x: h.x.clone(),
                location: Location::Located {
                    iterations: h.iterations,
                },
                kind: EquilibriumEventKind::Hopf(Box::new(h)),
            }),
            Err(e) => {
                // A pair that becomes complex in the right half-plane is no Hopf point; the
                // candidate is recorded as bracketed so that nothing is lost.
                events.push(EquilibriumEvent {
                    kind: EquilibriumEventKind::HopfCandidate { omega },
                    after,
                    param: p,
                    x,
                    location: Location::Bracketed(e),
                })
            }
        }
    }
}

fn not_located(stage: Stage, param: f64) -> ContinuationError {
    ContinuationError::NotLocated { stage, param }
}

/// Newton on the fold system in (x, p, v): f = 0, f_x v = 0, c·v = 1 (2n + 1 unknowns).
fn locate_fold(ctx: &Ctx, x: &[f64], p: f64) -> Result<(Vec<f64>, f64, usize), ContinuationError> {
    let n = ctx.n;
    let mut j = DMatrix::zeros(n, n);
    ctx.sys.jacobian(x, p, &mut j);
    let c = real_null_vector(&j).ok_or(ContinuationError::SingularJacobian {
        stage: Stage::Fold,
        param: p,
    })?;
    let mut z = DVector::zeros(2 * n + 1);
    for i in 0..n {
        z[i] = x[i];
        z[n + 1 + i] = c[i];
    }
    z[n] = p;
    let res = |z: &DVector<f64>, r: &mut DVector<f64>| {
        let xs = &z.as_slice()[..n];
        let mut f = vec![0.0; n];
        ctx.sys.rhs(xs, z[n], &mut f);
        let mut j = DMatrix::zeros(n, n);
        ctx.sys.jacobian(xs, z[n], &mut j);
        let v = DVector::from_column_slice(&z.as_slice()[n + 1..]);
        let jv = j * &v;
        for i in 0..n {
            r[i] = f[i];
            r[n + i] = jv[i];
        }
        r[2 * n] = c.dot(&v) - 1.0;
    };
    let mut r1 = res;
    let mut jac = |z: &DVector<f64>, _r: &DVector<f64>, m: &mut DMatrix<f64>| {
        let mut r2 = res;
        fd_jacobian(&mut r2, z, m)
    };
    let it = newton(&mut z, ctx.tol, 4 * ctx.max_iter, &mut r1, &mut jac)
        .map_err(|e| newton_error(e, Stage::Fold, p))?;
    Ok((z.as_slice()[..n].to_vec(), z[n], it))
}

/// Bisection–secant (Illinois) on the arclength s from `a` along its tangent for a zero of the
/// bordered determinant.
fn locate_branch_point(
    ctx: &Ctx,
    settings: &EquilibriumSettings,
    a: &EquilibriumPoint,
    b: &EquilibriumPoint,
) -> Result<(Vec<f64>, f64, usize), ContinuationError> {
    let n = ctx.n;
    let ya = y_of(a);
    let yb = y_of(b);
    let s_b: f64 = (0..=n).map(|k| a.tangent[k] * (yb[k] - ya[k])).sum();
    let g = |s: f64| -> Result<(Vec<f64>, f64), ContinuationError> {
        let (y, _) = ctx.correct(&ya, &a.tangent, s)?;
        let (_, det) = ctx.tangent(&y, &a.tangent)?;
        Ok((y, det))
    };
    let root = illinois(
        (0.0, a.bordered_determinant),
        (s_b, b.bordered_determinant),
        settings.max_locate_iterations,
        1e-12 * (1.0 + s_b.abs()),
        g,
    )
    .map_err(|e| match e {
        Some(e) => e,
        None => ContinuationError::LocationLimit {
            stage: Stage::BranchPoint,
            param: a.param,
            iterations: settings.max_locate_iterations,
        },
    })?;
    let (y, it) = root;
    Ok((y[..n].to_vec(), y[n], it))
}

/// The Illinois variant of regula falsi on g(s) = (value, test) between two bracketing ends,
/// until the bracket is below `tol`; returns the value at the root and the iterations.
/// `Err(None)` when the iteration limit is reached.
pub(crate) fn illinois<V>(
    a: (f64, f64),
    b: (f64, f64),
    max_iter: usize,
    tol: f64,
    mut g: impl FnMut(f64) -> Result<(V, f64), ContinuationError>,
) -> Result<(V, usize), Option<ContinuationError>> {
    let (mut sa, mut ga) = a;
    let (mut sb, mut gb) = b;
    for it in 1..=max_iter {
        let s = if ga.is_finite() && gb.is_finite() && ga != gb {
            sb - gb * (sb - sa) / (gb - ga)
        } else {
            0.5 * (sa + sb)
        };
        let s = if s > sa.min(sb) && s < sa.max(sb) {
            s
        } else {
            0.5 * (sa + sb)
        };
        let (v, gs) = g(s).map_err(Some)?;
        if !gs.is_finite() {
            return Err(None);
        }
        if gs * gb < 0.0 {
            sa = sb;
            ga = gb;
        } else {
            ga *= 0.5;
        }
        sb = s;
        gb = gs;
        if gs == 0.0 || (sb - sa).abs() < tol {
            return Ok((v, it));
        }
    }
    Err(None)
}
