//! Two-parameter continuation of Hopf points (the "shimmy map"): the curve of (p, q) where a
//! complex pair of f_x(x, p, q) sits on the imaginary axis.

use nalgebra::{Complex, DMatrix, DVector};

use super::equilibria::{BranchStatus, at_least, positive};
use super::error::{ContinuationError, Stage};
use super::hopf::{Criticality, HopfPoint, HopfSettings, hopf_data, locate_hopf};
use super::linalg::{fd_jacobian, newton};
use super::system::ParamSystem;
use crate::error::SolverError;

/// A system x′ = f(x, p, q) with two parameters, for [`continue_hopf_curve`].
pub trait TwoParamSystem {
    /// Number of states n.
    fn dim(&self) -> usize;
    /// Writes f(x, p, q) into `out`.
    fn rhs(&self, x: &[f64], p: f64, q: f64, out: &mut [f64]);
}

/// The one-parameter system p ↦ f(·, p, q) at fixed q (its derivatives are the defaults).
struct Frozen<'a> {
    sys: &'a dyn TwoParamSystem,
    q: f64,
}

impl ParamSystem for Frozen<'_> {
    fn dim(&self) -> usize {
        self.sys.dim()
    }
    fn rhs(&self, x: &[f64], p: f64, out: &mut [f64]) {
        self.sys.rhs(x, p, self.q, out)
    }
}

/// Settings of [`continue_hopf_curve`]; steps are arclengths in (x, p, q, ω, v, w).
///
/// Defaults: `initial_step` 0.01, `min_step` 1e-8, `max_step` 0.1, `max_points` 500,
/// `newton_tolerance` 1e-10, `max_newton_iterations` 10, `increasing_q` true.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HopfCurveSettings {
    /// First step.
    pub initial_step: f64,
    /// Smallest step.
    pub min_step: f64,
    /// Largest step.
    pub max_step: f64,
    /// Largest number of points.
    pub max_points: usize,
    /// Newton tolerance (‖Δ‖∞ relative to 1 + ‖z‖∞).
    pub newton_tolerance: f64,
    /// Newton iteration limit.
    pub max_newton_iterations: usize,
    /// Start towards increasing q (else decreasing).
    pub increasing_q: bool,
}

impl Default for HopfCurveSettings {
    fn default() -> Self {
        Self {
            initial_step: 0.01,
            min_step: 1e-8,
            max_step: 0.1,
            max_points: 500,
            newton_tolerance: 1e-10,
            max_newton_iterations: 10,
            increasing_q: true,
        }
    }
}

impl HopfCurveSettings {
    /// Checks the fields.
    pub fn validate(&self) -> Result<(), SolverError> {
        positive("initial_step", self.initial_step)?;
        positive("min_step", self.min_step)?;
        positive("max_step", self.max_step)?;
        positive("newton_tolerance", self.newton_tolerance)?;
        if self.min_step > self.initial_step || self.initial_step > self.max_step {
            return Err(SolverError::InvalidSetting {
                name: "initial_step",
                value: self.initial_step,
                reason: "must lie between min_step and max_step",
            });
        }
        at_least("max_points", self.max_points, 2)?;
        at_least("max_newton_iterations", self.max_newton_iterations, 1)
    }
}

/// One point of a Hopf curve: the Hopf point in p at this q, with its l₁.
#[derive(Debug, Clone, PartialEq)]
pub struct HopfCurvePoint {
    /// The second parameter q.
    pub q: f64,
    /// The Hopf point in p at fixed q (with ω, l₁, criticality).
    pub hopf: HopfPoint,
}

/// A generalised Hopf (Bautin) point: l₁ changes sign between two curve points; the values
/// are the linear interpolation of l₁ = 0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BautinPoint {
    /// Index of the curve point before it.
    pub after: usize,
    /// p at l₁ = 0 (interpolated).
    pub p: f64,
    /// q at l₁ = 0 (interpolated).
    pub q: f64,
}

/// A computed Hopf curve.
#[derive(Debug, Clone, PartialEq)]
pub struct HopfCurve {
    /// The points in continuation order.
    pub points: Vec<HopfCurvePoint>,
    /// Sign changes of l₁ between resolved (non-degenerate) neighbours.
    pub bautin: Vec<BautinPoint>,
    /// How it ended ([`BranchStatus::ReachedBoundary`]: the next point left the rectangle).
    pub status: BranchStatus,
}

/// The residual in z = (x, p, q, ω, v, w): f = 0, A v + ω w = 0, A w − ω v = 0,
/// vₖ·v + wₖ·w = |vₖ|² + |wₖ|², vₖ·w − wₖ·v = 0 (qₖᴴ q = ‖qₖ‖², fixing the scale and phase
/// of q = v + iw against the previous point's qₖ), and the arclength tₖ·(z − zₖ) = h.
fn residual(
    sys: &dyn TwoParamSystem,
    n: usize,
    zk: &[f64],
    tk: &[f64],
    h: f64,
    z: &DVector<f64>,
    r: &mut DVector<f64>,
) {
    let xs = &z.as_slice()[..n];
    let (p, q, w) = (z[n], z[n + 1], z[n + 2]);
    let v = DVector::from_column_slice(&z.as_slice()[n + 3..2 * n + 3]);
    let ww = DVector::from_column_slice(&z.as_slice()[2 * n + 3..]);
    let frozen = Frozen { sys, q };
    let mut f = vec![0.0; n];
    frozen.rhs(xs, p, &mut f);
    let mut a = DMatrix::zeros(n, n);
    frozen.jacobian(xs, p, &mut a);
    let av = &a * &v + &ww * w;
    let aw = &a * &ww - &v * w;
    let vk = &zk[n + 3..2 * n + 3];
    let wk = &zk[2 * n + 3..];
    for i in 0..n {
        r[i] = f[i];
        r[n + i] = av[i];
        r[2 * n + i] = aw[i];
    }
    let dotk = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
    r[3 * n] = dotk(vk, v.as_slice()) + dotk(wk, ww.as_slice()) - dotk(vk, vk) - dotk(wk, wk);
    r[3 * n + 1] = dotk(vk, ww.as_slice()) - dotk(wk, v.as_slice());
    r[3 * n + 2] = tk
        .iter()
        .zip(z.iter().zip(zk))
        .map(|(t, (a, b))| t * (a - b))
        .sum::<f64>()
        - h;
}

fn z_of(pt: &HopfCurvePoint) -> Vec<f64> {
    let h = &pt.hopf;
    let mut z = h.x.clone();
    z.extend([h.param, pt.q, h.omega]);
    z.extend(h.q.iter().map(|c| c.re));
    z.extend(h.q.iter().map(|c| c.im));
    z
}

/// Continues the Hopf point found near (x, p) at fixed q0 (guess ω) in both parameters while
/// (p, q) stays in the rectangle `p_range` × `q_range`.
#[allow(clippy::too_many_arguments)]
pub fn continue_hopf_curve(
    sys: &dyn TwoParamSystem,
    x: &[f64],
    p: f64,
    q0: f64,
    omega: f64,
    p_range: (f64, f64),
    q_range: (f64, f64),
    settings: &HopfCurveSettings,
) -> Result<HopfCurve, ContinuationError> {
    settings.validate()?;
    for (name, (lo, hi), v) in [("p", p_range, p), ("q", q_range, q0)] {
        if !(lo.is_finite() && hi.is_finite() && lo < hi && v >= lo && v <= hi) {
            return Err(SolverError::InvalidRange { name, lo, hi }.into());
        }
    }
    let n = sys.dim();
    let hopf_settings = HopfSettings {
        tolerance: settings.newton_tolerance,
        max_iterations: 2 * settings.max_newton_iterations,
    };
    let first = locate_hopf(&Frozen { sys, q: q0 }, x, p, omega, &hopf_settings)?;
    let mut points = vec![HopfCurvePoint { q: q0, hopf: first }];
    let len = 3 * n + 3;
    // The first tangent: the null vector of the residual's Jacobian without the arclength row,
    // oriented towards increasing (or decreasing) q.
    let mut t = vec![0.0; len];
    t[n + 1] = if settings.increasing_q { 1.0 } else { -1.0 };
    t = tangent(sys, n, &z_of(&points[0]), &t)?;
    let mut h = settings.initial_step;
    let mut bautin = Vec::new();
    let status = loop {
        if points.len() >= settings.max_points {
            break BranchStatus::MaxPoints;
        }
        let prev = points.last().expect("first point");
        let zk = z_of(prev);
        let mut z = DVector::from_iterator(len, (0..len).map(|k| zk[k] + h * t[k]));
        let mut res = |z: &DVector<f64>, r: &mut DVector<f64>| residual(sys, n, &zk, &t, h, z, r);
        let mut jac = |z: &DVector<f64>, _r: &DVector<f64>, m: &mut DMatrix<f64>| {
            let mut res =
                |z: &DVector<f64>, r: &mut DVector<f64>| residual(sys, n, &zk, &t, h, z, r);
            fd_jacobian(&mut res, z, m)
        };
        let it = match newton(
            &mut z,
            settings.newton_tolerance,
            settings.max_newton_iterations,
            &mut res,
            &mut jac,
        ) {
            Ok(it) => it,
            Err(_) => {
                h *= 0.5;
                if h < settings.min_step {
                    break BranchStatus::Failed(ContinuationError::StepBelowMinimum {
                        stage: Stage::Hopf,
                        param: prev.hopf.param,
                        step: h,
                        min_step: settings.min_step,
                    });
                }
                continue;
            }
        };
        let (pn, qn, wn) = (z[n], z[n + 1], z[n + 2]);
        if pn < p_range.0 || pn > p_range.1 || qn < q_range.0 || qn > q_range.1 {
            break BranchStatus::ReachedBoundary;
        }
        if wn.abs() < 1e-8 * (1.0 + prev.hopf.omega.abs()) {
            break BranchStatus::Failed(ContinuationError::ZeroFrequency {
                param: pn,
                omega: wn,
            });
        }
        let qv: Vec<Complex<f64>> = (0..n)
            .map(|i| Complex::new(z[n + 3 + i], z[2 * n + 3 + i]))
            .collect();
        let frozen = Frozen { sys, q: qn };
        let hopf = match hopf_data(&frozen, z.as_slice()[..n].to_vec(), pn, wn.abs(), qv, it) {
            Ok(hp) => hp,
            Err(e) => break BranchStatus::Failed(e),
        };
        let next = HopfCurvePoint { q: qn, hopf };
        let (la, lb) = (prev.hopf.first_lyapunov, next.hopf.first_lyapunov);
        let resolved = |c: Criticality| c != Criticality::Degenerate;
        if la * lb < 0.0 && resolved(prev.hopf.criticality) && resolved(next.hopf.criticality) {
            let s = la / (la - lb);
            bautin.push(BautinPoint {
                after: points.len() - 1,
                p: prev.hopf.param + s * (pn - prev.hopf.param),
                q: prev.q + s * (qn - prev.q),
            });
        }
        // The next step starts from the stored point (q renormalised to ‖q‖ = 1).
        let znew = z_of(&next);
        t = match tangent(sys, n, &znew, &t) {
            Ok(t) => t,
            Err(e) => break BranchStatus::Failed(e),
        };
        points.push(next);
        h = if it <= 3 {
            (h * 1.5).min(settings.max_step)
        } else {
            h
        };
    };
    Ok(HopfCurve {
        points,
        bautin,
        status,
    })
}

/// The unit tangent at z oriented along `t_prev`: [G_z; t_prevᵀ] t = e_last, G the residual
/// without its arclength row (taken against z itself).
fn tangent(
    sys: &dyn TwoParamSystem,
    n: usize,
    z: &[f64],
    t_prev: &[f64],
) -> Result<Vec<f64>, ContinuationError> {
    let len = 3 * n + 3;
    let zv = DVector::from_column_slice(z);
    let mut m = DMatrix::zeros(len, len);
    let mut res = |y: &DVector<f64>, r: &mut DVector<f64>| residual(sys, n, z, t_prev, 0.0, y, r);
    fd_jacobian(&mut res, &zv, &mut m);
    let mut e = DVector::zeros(len);
    e[len - 1] = 1.0;
    let t = m
        .lu()
        .solve(&e)
        .filter(|t| t.iter().all(|v| v.is_finite()))
        .ok_or(ContinuationError::SingularJacobian {
            stage: Stage::Hopf,
            param: z[n],
        })?;
    let norm = t.norm();
    Ok(t.iter().map(|v| v / norm).collect())
}
