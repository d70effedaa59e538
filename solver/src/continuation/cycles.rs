//! Continuation of periodic orbits by orthogonal collocation, their Floquet multipliers and
//! bifurcations (see the module docs for the maths).

use nalgebra::{Complex, DVector};

use super::collocation::{Linearised, Scheme};
use super::equilibria::{BranchStatus, Location, at_least, illinois, positive};
use super::error::{ContinuationError, Stage};
use super::hopf::{Criticality, HopfPoint};
use super::system::ParamSystem;
use crate::error::SolverError;
use crate::stability::eigenvalues_dmatrix;

/// Settings of the periodic-orbit computations. Steps are arclengths in the inner product of
/// the module docs.
///
/// Defaults: `intervals` (NTST) 40, `collocation_points` (NCOL) 4, `initial_step` 0.01,
/// `min_step` 1e-8, `max_step` 0.2, `max_points` 200, `newton_tolerance` 1e-9,
/// `max_newton_iterations` 12, `increasing` true, `hopf_amplitude` 0.01,
/// `trivial_multiplier_tolerance` 1e-6, `amplitude_samples` 32, `locate` true,
/// `max_locate_iterations` 40, `adapt_every` 3 (AUTO's IAD).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CycleSettings {
    /// Mesh intervals NTST (≥ 2).
    pub intervals: usize,
    /// Gauss points per interval NCOL (1..=7).
    pub collocation_points: usize,
    /// First arclength step.
    pub initial_step: f64,
    /// Smallest step: a failed corrector below it ends the branch.
    pub min_step: f64,
    /// Largest step.
    pub max_step: f64,
    /// Largest number of points on a branch.
    pub max_points: usize,
    /// Tolerance of the Newton corrector (‖Δ‖∞ relative to 1 + ‖u‖∞).
    pub newton_tolerance: f64,
    /// Iteration limit of the corrector.
    pub max_newton_iterations: usize,
    /// For [`periodic_orbit`]: orient the tangent towards increasing p (else decreasing).
    pub increasing: bool,
    /// For [`cycles_from_hopf`]: the amplitude 2|z| (state units) of the first guess.
    pub hopf_amplitude: f64,
    /// Largest |μ₁ − 1| of the trivial multiplier for which a stability verdict is given.
    pub trivial_multiplier_tolerance: f64,
    /// Samples per mesh interval for the amplitudes.
    pub amplitude_samples: usize,
    /// Locate the cycle bifurcations detected between two points.
    pub locate: bool,
    /// Iteration limit of the location (regula falsi on the step).
    pub max_locate_iterations: usize,
    /// Adapt the mesh before every `adapt_every`-th step (0: keep the uniform mesh).
    pub adapt_every: usize,
}

impl Default for CycleSettings {
    fn default() -> Self {
        Self {
            intervals: 40,
            collocation_points: 4,
            initial_step: 0.01,
            min_step: 1e-8,
            max_step: 0.2,
            max_points: 200,
            newton_tolerance: 1e-9,
            max_newton_iterations: 12,
            increasing: true,
            hopf_amplitude: 0.01,
            trivial_multiplier_tolerance: 1e-6,
            amplitude_samples: 32,
            locate: true,
            max_locate_iterations: 40,
            adapt_every: 3,
        }
    }
}

impl CycleSettings {
    /// Checks the fields.
    pub fn validate(&self) -> Result<(), SolverError> {
        at_least("intervals", self.intervals, 2)?;
        at_least("collocation_points", self.collocation_points, 1)?;
        if self.collocation_points > 7 {
            return Err(SolverError::InvalidSetting {
                name: "collocation_points",
                value: self.collocation_points as f64,
                reason: "must be at most 7",
            });
        }
        positive("initial_step", self.initial_step)?;
        positive("min_step", self.min_step)?;
        positive("max_step", self.max_step)?;
        positive("newton_tolerance", self.newton_tolerance)?;
        positive("hopf_amplitude", self.hopf_amplitude)?;
        positive(
            "trivial_multiplier_tolerance",
            self.trivial_multiplier_tolerance,
        )?;
        if self.min_step > self.initial_step || self.initial_step > self.max_step {
            return Err(SolverError::InvalidSetting {
                name: "initial_step",
                value: self.initial_step,
                reason: "must lie between min_step and max_step",
            });
        }
        at_least("max_points", self.max_points, 1)?;
        at_least("max_newton_iterations", self.max_newton_iterations, 1)?;
        at_least("amplitude_samples", self.amplitude_samples, 1)?;
        at_least("max_locate_iterations", self.max_locate_iterations, 1)
    }
}

/// The stability verdict of a periodic orbit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CycleStability {
    /// Every multiplier but the trivial one has |μ| < 1.
    Stable,
    /// `outside` nontrivial multipliers have |μ| > 1.
    Unstable {
        /// Their number.
        outside: usize,
    },
    /// No verdict: the trivial multiplier is further from 1 than the tolerance, so the
    /// multipliers are not trusted.
    Undetermined {
        /// |μ₁ − 1|.
        trivial_multiplier_error: f64,
    },
}

/// One periodic orbit.
#[derive(Debug, Clone, PartialEq)]
pub struct CyclePoint {
    /// The parameter p.
    pub param: f64,
    /// The period T.
    pub period: f64,
    /// The node values of the collocation polynomial: state c of node g at `profile[g·n + c]`;
    /// node g = j·NCOL + i is at τ = τⱼ + (i/NCOL)(τⱼ₊₁ − τⱼ) of the period ([`CyclePoint::mesh`]).
    pub profile: Vec<f64>,
    /// NTST.
    pub intervals: usize,
    /// The mesh τ₀ = 0 < … < τ_NTST = 1 (fractions of the period).
    pub mesh: Vec<f64>,
    /// NCOL.
    pub collocation_points: usize,
    /// max over the orbit of |xᵢ|, per state.
    pub max_abs: Vec<f64>,
    /// max xᵢ − min xᵢ over the orbit, per state.
    pub peak_to_peak: Vec<f64>,
    /// The Floquet multipliers, by decreasing modulus.
    pub multipliers: Vec<Complex<f64>>,
    /// |μ₁ − 1| for the multiplier μ₁ nearest 1.
    pub trivial_multiplier_error: f64,
    /// The verdict.
    pub stability: CycleStability,
    /// The unit tangent (profile, T, p) of the branch; its last component ṗ is the fold test.
    pub tangent: Vec<f64>,
    /// Corrector iterations.
    pub iterations: usize,
}

impl CyclePoint {
    /// The state at time t = τT of the orbit, τ ∈ [0, 1) (periodic beyond).
    pub fn state_at(&self, tau: f64) -> Vec<f64> {
        self.scheme().state_at(&self.profile, tau)
    }

    fn scheme(&self) -> Scheme {
        Scheme::with_mesh(
            self.mesh.clone(),
            self.collocation_points,
            self.max_abs.len(),
        )
    }

    fn unknowns(&self) -> Vec<f64> {
        let mut u = self.profile.clone();
        u.push(self.period);
        u.push(self.param);
        u
    }
}

/// The kind of a bifurcation of periodic orbits.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CycleBifurcationKind {
    /// Fold (limit point) of cycles: ṗ = 0, a second multiplier at 1.
    FoldOfCycles,
    /// Period doubling (flip): a real multiplier through −1.
    PeriodDoubling,
    /// Torus (Neimark–Sacker): a complex pair through |μ| = 1.
    Torus,
}

/// A cycle bifurcation between `points[after]` and `points[after + 1]`.
#[derive(Debug, Clone, PartialEq)]
pub struct CycleBifurcation {
    /// Its kind.
    pub kind: CycleBifurcationKind,
    /// Index of the branch point before it.
    pub after: usize,
    /// The orbit at the located point (or the later bracketing orbit when not located).
    pub point: CyclePoint,
    /// Whether it was located.
    pub location: Location,
}

/// A computed branch of periodic orbits.
#[derive(Debug, Clone, PartialEq)]
pub struct CycleBranch {
    /// The orbits in continuation order.
    pub points: Vec<CyclePoint>,
    /// The bifurcations, in continuation order.
    pub events: Vec<CycleBifurcation>,
    /// How it ended ([`BranchStatus::ReachedBoundary`]: the next orbit left the range and
    /// is not kept).
    pub status: BranchStatus,
}

struct Ctx<'a> {
    sys: &'a dyn ParamSystem,
    scheme: Scheme,
    weights: Vec<f64>,
    settings: CycleSettings,
}

fn err_at(stage: Stage, param: f64) -> ContinuationError {
    ContinuationError::SingularJacobian { stage, param }
}

impl Ctx<'_> {
    fn new<'a>(sys: &'a dyn ParamSystem, settings: &CycleSettings) -> Ctx<'a> {
        let scheme = Scheme::new(settings.intervals, settings.collocation_points, sys.dim());
        let weights = scheme.inner_weights();
        Ctx {
            sys,
            scheme,
            weights,
            settings: *settings,
        }
    }

    fn row(&self, t: &[f64]) -> Vec<f64> {
        t.iter().zip(&self.weights).map(|(a, w)| a * w).collect()
    }

    fn profile_of<'b>(&self, u: &'b [f64]) -> &'b [f64] {
        &u[..u.len() - 2]
    }

    /// Newton on the collocation system with the last row `row·(u − u0) = h`, from `guess`
    /// (‖Δ‖∞ ≤ tol·(1 + ‖u‖∞), at most `max_newton_iterations`).
    fn solve(
        &self,
        guess: Vec<f64>,
        dref: &[f64],
        row: &[f64],
        u0: &[f64],
        h: f64,
    ) -> Result<(Vec<f64>, usize), ContinuationError> {
        let len = self.scheme.len();
        let mut u = DVector::from_vec(guess);
        let mut r = DVector::zeros(len);
        let mut correction = f64::INFINITY;
        for it in 1..=self.settings.max_newton_iterations {
            let param = u[len - 1];
            self.scheme
                .residual(self.sys, u.as_slice(), dref, row, u0, h, &mut r);
            if r.iter().any(|v| !v.is_finite()) {
                return Err(ContinuationError::NonFinite {
                    stage: Stage::Cycle,
                    param,
                });
            }
            let du = self
                .scheme
                .linearise(self.sys, u.as_slice(), dref, row)
                .and_then(|lin| lin.solve(&r))
                .ok_or_else(|| err_at(Stage::Cycle, param))?;
            u -= &du;
            correction = du.amax();
            if correction <= self.settings.newton_tolerance * (1.0 + u.amax()) {
                if u[len - 2] <= 0.0 {
                    break;
                }
                return Ok((u.as_slice().to_vec(), it));
            }
        }
        Err(ContinuationError::NoConvergence {
            stage: Stage::Cycle,
            param: u[len - 1],
            iterations: self.settings.max_newton_iterations,
            correction,
        })
    }

    /// The unit tangent at u, oriented along `t_prev`, and the linearisation there.
    fn tangent(
        &self,
        u: &[f64],
        dref: &[f64],
        t_prev: &[f64],
    ) -> Result<(Vec<f64>, Linearised), ContinuationError> {
        let len = self.scheme.len();
        let row = self.row(t_prev);
        let lin = self
            .scheme
            .linearise(self.sys, u, dref, &row)
            .ok_or_else(|| err_at(Stage::Cycle, u[len - 1]))?;
        let mut e = DVector::zeros(len);
        e[len - 1] = 1.0;
        let t = lin
            .solve(&e)
            .ok_or_else(|| err_at(Stage::Cycle, u[len - 1]))?;
        let norm = t
            .iter()
            .zip(&self.weights)
            .map(|(a, w)| w * a * a)
            .sum::<f64>()
            .sqrt();
        Ok((t.iter().map(|a| a / norm).collect(), lin))
    }

    fn point(
        &self,
        u: Vec<f64>,
        (tangent, lin): (Vec<f64>, Linearised),
        iterations: usize,
    ) -> Result<CyclePoint, ContinuationError> {
        let (n, len) = (self.scheme.n, self.scheme.len());
        let param = u[len - 1];
        let mono = lin.monodromy().ok_or_else(|| err_at(Stage::Cycle, param))?;
        let mut multipliers =
            eigenvalues_dmatrix(&mono).map_err(|source| ContinuationError::Eigenvalues {
                stage: Stage::Cycle,
                param,
                source,
            })?;
        multipliers.sort_by(|a, b| b.norm().total_cmp(&a.norm()).then(b.im.total_cmp(&a.im)));
        let trivial = (0..multipliers.len())
            .min_by(|&a, &b| {
                (multipliers[a] - 1.0)
                    .norm()
                    .total_cmp(&(multipliers[b] - 1.0).norm())
            })
            .expect("n >= 1");
        let trivial_multiplier_error = (multipliers[trivial] - 1.0).norm();
        let outside = multipliers
            .iter()
            .enumerate()
            .filter(|&(k, z)| k != trivial && z.norm() > 1.0)
            .count();
        let stability = if trivial_multiplier_error > self.settings.trivial_multiplier_tolerance {
            CycleStability::Undetermined {
                trivial_multiplier_error,
            }
        } else if outside == 0 {
            CycleStability::Stable
        } else {
            CycleStability::Unstable { outside }
        };
        // Amplitudes from the collocation polynomials sampled on every interval, each extreme
        // sample refined by the vertex of the parabola through it and its neighbours (error
        // O(Δτ⁴) instead of O(Δτ²)).
        let profile = self.profile_of(&u);
        let total = self.scheme.ntst * self.settings.amplitude_samples;
        let samples: Vec<Vec<f64>> = (0..total)
            .map(|s| self.scheme.state_at(profile, s as f64 / total as f64))
            .collect();
        let (mut lo, mut hi) = (vec![0.0; n], vec![0.0; n]);
        for c in 0..n {
            let y = |k: usize| samples[k % total][c];
            let vertex = |k: usize| {
                let (ym, y0, yp) = (y(k + total - 1), y(k), y(k + 1));
                let curv = ym - 2.0 * y0 + yp;
                if curv == 0.0 {
                    y0
                } else {
                    y0 - (yp - ym) * (yp - ym) / (8.0 * curv)
                }
            };
            let kmax = (0..total)
                .max_by(|&i, &j| y(i).total_cmp(&y(j)))
                .expect("samples");
            let kmin = (0..total)
                .min_by(|&i, &j| y(i).total_cmp(&y(j)))
                .expect("samples");
            hi[c] = vertex(kmax).max(y(kmax));
            lo[c] = vertex(kmin).min(y(kmin));
        }
        Ok(CyclePoint {
            param,
            period: u[len - 2],
            profile: profile.to_vec(),
            intervals: self.scheme.ntst,
            mesh: self.scheme.mesh.clone(),
            collocation_points: self.scheme.ncol,
            max_abs: (0..n).map(|c| lo[c].abs().max(hi[c].abs())).collect(),
            peak_to_peak: (0..n).map(|c| hi[c] - lo[c]).collect(),
            multipliers,
            trivial_multiplier_error,
            stability,
            tangent,
            iterations,
        })
    }

    /// The next point at arclength `h` from `a` along its tangent.
    fn step(&self, a: &CyclePoint, h: f64) -> Result<CyclePoint, ContinuationError> {
        let ua = a.unknowns();
        let dref = self.scheme.gauss_derivatives(&a.profile);
        let guess: Vec<f64> = ua.iter().zip(&a.tangent).map(|(u, t)| u + h * t).collect();
        let row = self.row(&a.tangent);
        let (u, it) = self.solve(guess, &dref, &row, &ua, h)?;
        let dref_new = self.scheme.gauss_derivatives(self.profile_of(&u));
        let t = self.tangent(&u, &dref_new, &a.tangent)?;
        self.point(u, t, it)
    }
}

fn check_dim(
    sys: &dyn ParamSystem,
    name: &'static str,
    got: usize,
) -> Result<(), ContinuationError> {
    if got != sys.dim() {
        return Err(ContinuationError::DimensionMismatch {
            name,
            expected: sys.dim(),
            got,
        });
    }
    Ok(())
}

fn check_range(range: (f64, f64), p: f64) -> Result<(), ContinuationError> {
    let (lo, hi) = range;
    if !(lo.is_finite() && hi.is_finite() && lo < hi && p >= lo && p <= hi) {
        return Err(SolverError::InvalidRange {
            name: "continuation parameter (must contain the start value)",
            lo,
            hi,
        }
        .into());
    }
    Ok(())
}

/// The periodic orbit of `sys` at fixed p near the guess x(τ) = `guess(τ)` (τ ∈ [0, 1) the
/// fraction of the period) with period `period`, with its tangent oriented by
/// `settings.increasing`.
pub fn periodic_orbit(
    sys: &dyn ParamSystem,
    guess: &dyn Fn(f64) -> Vec<f64>,
    period: f64,
    p: f64,
    settings: &CycleSettings,
) -> Result<CyclePoint, ContinuationError> {
    settings.validate()?;
    positive("period", period)?;
    let ctx = Ctx::new(sys, settings);
    let (n, len) = (sys.dim(), ctx.scheme.len());
    let nodes = ctx.scheme.nodes();
    let mut u0 = Vec::with_capacity(len);
    for g in 0..nodes {
        let x = guess(ctx.scheme.node_time(g));
        check_dim(sys, "guess", x.len())?;
        u0.extend(x);
    }
    u0.push(period);
    u0.push(p);
    let _ = n;
    let dref = ctx.scheme.gauss_derivatives(ctx.profile_of(&u0));
    let mut row = vec![0.0; len];
    row[len - 1] = 1.0;
    let (u, it) = ctx.solve(u0.clone(), &dref, &row, &u0, 0.0)?;
    let mut dir = vec![0.0; len];
    dir[len - 1] = if settings.increasing { 1.0 } else { -1.0 };
    let dref_new = ctx.scheme.gauss_derivatives(ctx.profile_of(&u));
    let t = ctx.tangent(&u, &dref_new, &dir)?;
    ctx.point(u, t, it)
}

/// The branch of periodic orbits born at the Hopf point `hopf` (start as in the module docs).
pub fn cycles_from_hopf(
    sys: &dyn ParamSystem,
    hopf: &HopfPoint,
    range: (f64, f64),
    settings: &CycleSettings,
) -> Result<CycleBranch, ContinuationError> {
    settings.validate()?;
    check_dim(sys, "hopf.x", hopf.x.len())?;
    check_dim(sys, "hopf.q", hopf.q.len())?;
    check_range(range, hopf.param)?;
    if !(hopf.omega.is_finite() && hopf.omega > 0.0) {
        return Err(ContinuationError::ZeroFrequency {
            param: hopf.param,
            omega: hopf.omega,
        });
    }
    let mut ctx = Ctx::new(sys, settings);
    let (n, len, nodes) = (sys.dim(), ctx.scheme.len(), ctx.scheme.nodes());
    let z = 0.5 * settings.hopf_amplitude;
    let dp = match hopf.criticality {
        Criticality::Degenerate => 0.0,
        _ if hopf.transversality.abs() > 0.0 => (-z * z * hopf.omega * hopf.first_lyapunov
            / hopf.transversality)
            .clamp(-settings.max_step, settings.max_step),
        _ => 0.0,
    };
    let period = 2.0 * std::f64::consts::PI / hopf.omega;
    let mut guess = Vec::with_capacity(len);
    let mut base = Vec::with_capacity(len);
    for g in 0..nodes {
        let e = Complex::from_polar(1.0, 2.0 * std::f64::consts::PI * ctx.scheme.node_time(g));
        for c in 0..n {
            guess.push(hopf.x[c] + 2.0 * z * (hopf.q[c] * e).re);
            base.push(hopf.x[c]);
        }
    }
    guess.extend([period, hopf.param + dp]);
    base.extend([period, hopf.param]);
    let d: Vec<f64> = guess.iter().zip(&base).map(|(a, b)| a - b).collect();
    let h0 = d
        .iter()
        .zip(&ctx.weights)
        .map(|(a, w)| w * a * a)
        .sum::<f64>()
        .sqrt();
    let t0: Vec<f64> = d.iter().map(|a| a / h0).collect();
    let dref = ctx.scheme.gauss_derivatives(ctx.profile_of(&guess));
    let row = ctx.row(&t0);
    let (u, it) = ctx.solve(guess, &dref, &row, &base, h0)?;
    let dref_new = ctx.scheme.gauss_derivatives(ctx.profile_of(&u));
    let t = ctx.tangent(&u, &dref_new, &t0)?;
    let start = ctx.point(u, t, it)?;
    run(&mut ctx, start, range)
}

/// Continues the branch of periodic orbits through `start` (from [`periodic_orbit`] or a
/// previous branch, computed with the same mesh) along its tangent, while p stays in `range`.
pub fn continue_cycles(
    sys: &dyn ParamSystem,
    start: &CyclePoint,
    range: (f64, f64),
    settings: &CycleSettings,
) -> Result<CycleBranch, ContinuationError> {
    settings.validate()?;
    check_dim(sys, "start.max_abs", start.max_abs.len())?;
    check_range(range, start.param)?;
    if start.intervals != settings.intervals
        || start.collocation_points != settings.collocation_points
    {
        return Err(SolverError::InvalidSetting {
            name: "intervals",
            value: settings.intervals as f64,
            reason: "the start orbit was computed on another mesh",
        }
        .into());
    }
    let mut ctx = Ctx::new(sys, settings);
    ctx.scheme = start.scheme();
    run(&mut ctx, start.clone(), range)
}

fn count_flip(pt: &CyclePoint) -> usize {
    pt.multipliers
        .iter()
        .filter(|z| z.im == 0.0 && z.re < -1.0)
        .count()
}

fn count_torus(pt: &CyclePoint) -> usize {
    pt.multipliers
        .iter()
        .filter(|z| z.im != 0.0 && z.norm() > 1.0)
        .count()
}

fn flip_test(pt: &CyclePoint) -> f64 {
    pt.multipliers
        .iter()
        .filter(|z| z.im == 0.0 && z.re < 0.0)
        .map(|z| z.norm() - 1.0)
        .min_by(|a, b| a.abs().total_cmp(&b.abs()))
        .unwrap_or(f64::NAN)
}

fn torus_test(pt: &CyclePoint) -> f64 {
    pt.multipliers
        .iter()
        .filter(|z| z.im != 0.0)
        .map(|z| z.norm() - 1.0)
        .min_by(|a, b| a.abs().total_cmp(&b.abs()))
        .unwrap_or(f64::NAN)
}

/// A scalar test function of a cycle bifurcation.
type TestFunction = fn(&CyclePoint) -> f64;

fn fold_test(pt: &CyclePoint) -> f64 {
    *pt.tangent.last().expect("tangent has T and p")
}

/// `a` with its profile and tangent interpolated onto a mesh adapted to its profile.
fn remeshed(a: &CyclePoint) -> (CyclePoint, Scheme) {
    let old = a.scheme();
    let new = Scheme::with_mesh(old.adapted_mesh(&a.profile), old.ncol, old.n);
    let mut b = a.clone();
    b.profile = old.interpolate(&a.profile, &new);
    let len = a.tangent.len();
    let mut t = old.interpolate(&a.tangent[..len - 2], &new);
    t.extend_from_slice(&a.tangent[len - 2..]);
    b.tangent = t;
    b.mesh = new.mesh.clone();
    (b, new)
}

fn run(
    ctx: &mut Ctx,
    start: CyclePoint,
    range: (f64, f64),
) -> Result<CycleBranch, ContinuationError> {
    let s = ctx.settings;
    let mut points = vec![start];
    let mut events = Vec::new();
    let mut h = s.initial_step;
    let mut base = points[0].clone();
    let status = loop {
        if points.len() >= s.max_points {
            break BranchStatus::MaxPoints;
        }
        if s.adapt_every > 0 && (points.len() - 1) % s.adapt_every == 0 {
            let last = points.last().expect("the branch has its first point");
            let (b, scheme) = remeshed(last);
            base = b;
            ctx.scheme = scheme;
        }
        let a = &base;
        let b = match ctx.step(a, h) {
            Ok(b) => b,
            Err(_) => {
                h *= 0.5;
                if h < s.min_step {
                    break BranchStatus::Failed(ContinuationError::StepBelowMinimum {
                        stage: Stage::Cycle,
                        param: a.param,
                        step: h,
                        min_step: s.min_step,
                    });
                }
                continue;
            }
        };
        if b.param < range.0 || b.param > range.1 {
            break BranchStatus::ReachedBoundary;
        }
        let k = points.len() - 1;
        let tests: [(CycleBifurcationKind, bool, TestFunction); 3] = [
            (
                CycleBifurcationKind::FoldOfCycles,
                fold_test(a) * fold_test(&b) < 0.0,
                fold_test,
            ),
            (
                CycleBifurcationKind::PeriodDoubling,
                count_flip(a) != count_flip(&b),
                flip_test,
            ),
            (
                CycleBifurcationKind::Torus,
                count_torus(a) != count_torus(&b),
                torus_test,
            ),
        ];
        for (kind, found, test) in tests {
            if found {
                events.push(locate(ctx, a, &b, k, kind, test));
            }
        }
        let it = b.iterations;
        base = b.clone();
        points.push(b);
        h = if it <= 3 {
            (h * 1.5).min(s.max_step)
        } else if it >= 7 {
            (h * 0.5).max(s.min_step)
        } else {
            h
        };
    };
    Ok(CycleBranch {
        points,
        events,
        status,
    })
}

fn locate(
    ctx: &Ctx,
    a: &CyclePoint,
    b: &CyclePoint,
    after: usize,
    kind: CycleBifurcationKind,
    test: TestFunction,
) -> CycleBifurcation {
    let bracketed = |e| CycleBifurcation {
        kind,
        after,
        point: b.clone(),
        location: Location::Bracketed(e),
    };
    if !ctx.settings.locate {
        return bracketed(ContinuationError::NotLocated {
            stage: Stage::CycleBifurcation,
            param: b.param,
        });
    }
    let (ua, ub) = (a.unknowns(), b.unknowns());
    let s_b: f64 = (0..ua.len())
        .map(|q| ctx.weights[q] * a.tangent[q] * (ub[q] - ua[q]))
        .sum();
    let result = illinois(
        (0.0, test(a)),
        (s_b, test(b)),
        ctx.settings.max_locate_iterations,
        1e-10 * (1.0 + s_b.abs()),
        |s| {
            let pt = ctx.step(a, s)?;
            let g = test(&pt);
            Ok((pt, g))
        },
    );
    match result {
        Ok((point, iterations)) => CycleBifurcation {
            kind,
            after,
            point,
            location: Location::Located { iterations },
        },
        Err(Some(e)) => bracketed(e),
        Err(None) => bracketed(ContinuationError::LocationLimit {
            stage: Stage::CycleBifurcation,
            param: b.param,
            iterations: ctx.settings.max_locate_iterations,
        }),
    }
}
