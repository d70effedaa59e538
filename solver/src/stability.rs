//! Linear stability: eigenvalues, modal frequencies and damping ratios of a state matrix, the
//! critical value of a swept parameter, and stability maps over two parameters.
//!
//! ## Modes
//! For each eigenvalue λ = σ + iω of A: natural frequency ωₙ = |λ| (rad/s), damped frequency |ω|
//! (rad/s) and |ω|/2π (Hz), damping ratio ζ = −σ/|λ| (1 for a stable real root, −1 for an unstable
//! one; ζ = 0 for λ = 0, which is marginal). The system is asymptotically stable iff
//! max Re λ < 0; the least-damped mode is the one with the largest Re λ.
//!
//! Eigenvalues come from the real Schur form (Francis QR, nalgebra) of the balanced matrix
//! D⁻¹AD, which has the same eigenvalues and better-conditioned ones; the iteration count is
//! capped, and non-convergence is an error rather than a hang.
//!
//! ## Critical speed
//! g(p) = max Re λ(A(p)) is continuous in p (eigenvalues depend continuously on the matrix) but
//! only piecewise smooth (the maximising branch can change). It is scanned on an even grid over
//! [p_lo, p_hi]; the first sign change is refined by Brent's method (inverse quadratic
//! interpolation with bisection safeguard, which needs continuity only) to the tolerance.
//! No sign change on the grid is a status, not an error. A pair of crossings closer than the
//! scan spacing is not seen: the number of scan points is a setting.

use nalgebra::{Complex, DMatrix, SMatrix};

use crate::error::{SolverError, check_finite};

/// One eigenvalue of A with its frequencies and damping ratio.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mode {
    /// The eigenvalue λ, 1/s.
    pub eigenvalue: Complex<f64>,
    /// Natural frequency ωₙ = |λ|, rad/s.
    pub natural_frequency: f64,
    /// Damped frequency |Im λ|, rad/s.
    pub damped_frequency: f64,
    /// Damped frequency |Im λ|/2π, Hz.
    pub frequency_hz: f64,
    /// Damping ratio ζ = −Re λ/|λ| (0 for λ = 0).
    pub damping_ratio: f64,
}

impl Mode {
    /// The mode of eigenvalue `lambda`.
    pub fn from_eigenvalue(lambda: Complex<f64>) -> Self {
        let wn = lambda.norm();
        let damping_ratio = if wn > 0.0 { -lambda.re / wn } else { 0.0 };
        Self {
            eigenvalue: lambda,
            natural_frequency: wn,
            damped_frequency: lambda.im.abs(),
            frequency_hz: lambda.im.abs() / (2.0 * std::f64::consts::PI),
            damping_ratio,
        }
    }
}

/// The eigenvalues of A, sorted by decreasing real part (then decreasing imaginary part).
pub fn eigenvalues<const N: usize>(
    a: &SMatrix<f64, N, N>,
) -> Result<Vec<Complex<f64>>, SolverError> {
    eigenvalues_dmatrix(&DMatrix::from_column_slice(N, N, a.as_slice()))
}

/// [`eigenvalues`] of a square matrix whose size is known at run time.
pub fn eigenvalues_dmatrix(a: &DMatrix<f64>) -> Result<Vec<Complex<f64>>, SolverError> {
    let n = a.nrows();
    if a.ncols() != n {
        return Err(SolverError::InvalidSetting {
            name: "matrix columns",
            value: a.ncols() as f64,
            reason: "an eigenvalue problem needs a square matrix",
        });
    }
    crate::guard::check_dmatrix_scale(a)?;
    if n == 0 {
        return Ok(Vec::new());
    }
    let mut m = a.clone();
    nalgebra::linalg::balancing::balance_parlett_reinsch(&mut m);
    // 100 QR sweeps per eigenvalue is far beyond what Francis iteration needs (~2–4).
    let schur = nalgebra::linalg::Schur::try_new(m, f64::EPSILON, 100 * n)
        .ok_or(SolverError::EigenvalueNoConvergence { dim: n })?;
    let mut ev: Vec<Complex<f64>> = schur.complex_eigenvalues().iter().copied().collect();
    if ev.iter().any(|z| !(z.re.is_finite() && z.im.is_finite())) {
        return Err(SolverError::EigenvalueNoConvergence { dim: n });
    }
    ev.sort_by(|x, y| y.re.total_cmp(&x.re).then(y.im.total_cmp(&x.im)));
    Ok(ev)
}

/// The modes of A: one per real eigenvalue and one per complex-conjugate pair (the member with
/// Im λ > 0), sorted by decreasing real part (least damped first).
pub fn modes<const N: usize>(a: &SMatrix<f64, N, N>) -> Result<Vec<Mode>, SolverError> {
    Ok(eigenvalues(a)?
        .into_iter()
        .filter(|z| z.im >= 0.0)
        .map(Mode::from_eigenvalue)
        .collect())
}

/// max Re λ(A): negative iff A is asymptotically stable.
pub fn max_real_part<const N: usize>(a: &SMatrix<f64, N, N>) -> Result<f64, SolverError> {
    Ok(eigenvalues(a)?.first().map_or(f64::NEG_INFINITY, |z| z.re))
}

/// The smallest damping ratio over all modes of A (+∞ for N = 0).
pub fn min_damping_ratio<const N: usize>(a: &SMatrix<f64, N, N>) -> Result<f64, SolverError> {
    Ok(eigenvalues(a)?
        .into_iter()
        .map(|z| Mode::from_eigenvalue(z).damping_ratio)
        .fold(f64::INFINITY, f64::min))
}

/// Settings of [`critical_speed`].
///
/// Defaults: 101 scan points, tolerance 1e-10 relative to max(1, |p|), 200 Brent iterations.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CriticalSpeedSettings {
    scan_points: usize,
    tolerance: f64,
    max_iterations: usize,
}

impl Default for CriticalSpeedSettings {
    fn default() -> Self {
        Self {
            scan_points: 101,
            tolerance: 1e-10,
            max_iterations: 200,
        }
    }
}

impl CriticalSpeedSettings {
    /// Settings with the given scan points (≥ 2), relative tolerance (≥ 1e-15) and Brent
    /// iterations (≥ 1), validated.
    pub fn new(
        scan_points: usize,
        tolerance: f64,
        max_iterations: usize,
    ) -> Result<Self, SolverError> {
        let s = Self {
            scan_points,
            tolerance,
            max_iterations,
        };
        s.validate()?;
        Ok(s)
    }

    /// Number of scan points.
    pub fn scan_points(&self) -> usize {
        self.scan_points
    }

    /// Relative tolerance on the crossing.
    pub fn tolerance(&self) -> f64 {
        self.tolerance
    }

    /// Brent iteration cap.
    pub fn max_iterations(&self) -> usize {
        self.max_iterations
    }

    /// Checks the fields.
    pub fn validate(&self) -> Result<(), SolverError> {
        if self.scan_points < 2 {
            return Err(SolverError::InvalidSetting {
                name: "scan_points",
                value: self.scan_points as f64,
                reason: "must be at least 2",
            });
        }
        if !(self.tolerance.is_finite() && self.tolerance >= 1e-15) {
            return Err(SolverError::InvalidTolerance {
                name: "tolerance",
                value: self.tolerance,
                reason: "must be finite and at least 1e-15",
            });
        }
        if self.max_iterations == 0 {
            return Err(SolverError::InvalidSetting {
                name: "max_iterations",
                value: 0.0,
                reason: "must be at least 1",
            });
        }
        Ok(())
    }
}

/// The outcome of a critical-speed search.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CriticalSpeedStatus {
    /// max Re λ changes sign at `speed` (the first change in increasing parameter).
    Found {
        /// The parameter value where max Re λ = 0.
        speed: f64,
        /// True if the system is stable below and unstable above `speed`.
        becomes_unstable: bool,
    },
    /// Brent's iteration cap was hit; the crossing is inside the bracket.
    MaxIterationsReached {
        /// Lower end of the final bracket.
        lo: f64,
        /// Upper end of the final bracket.
        hi: f64,
    },
    /// max Re λ < 0 at every scan point: no crossing in the range.
    StableThroughout,
    /// max Re λ > 0 at every scan point: no crossing in the range.
    UnstableThroughout,
}

/// A critical-speed search: its status and the scan it was based on.
#[derive(Debug, Clone, PartialEq)]
pub struct CriticalSpeed {
    /// What was found.
    pub status: CriticalSpeedStatus,
    /// The scan: (parameter, max Re λ) at each grid point.
    pub scan: Vec<(f64, f64)>,
}

/// Locates the parameter value in [lo, hi] where the least-damped mode of A(p) crosses the
/// imaginary axis (max Re λ = 0), by scanning and Brent's method.
pub fn critical_speed<const N: usize, F>(
    a_of: F,
    lo: f64,
    hi: f64,
    settings: &CriticalSpeedSettings,
) -> Result<CriticalSpeed, SolverError>
where
    F: Fn(f64) -> SMatrix<f64, N, N>,
{
    settings.validate()?;
    if !(lo.is_finite() && hi.is_finite() && lo < hi) {
        return Err(SolverError::InvalidRange {
            name: "critical speed search",
            lo,
            hi,
        });
    }
    let g = |p: f64| max_real_part(&a_of(p));
    let n = settings.scan_points;
    let mut scan = Vec::with_capacity(n);
    for i in 0..n {
        let p = if i + 1 == n {
            hi
        } else {
            lo + (hi - lo) * i as f64 / (n - 1) as f64
        };
        scan.push((p, g(p)?));
    }
    let mut status = if scan.iter().all(|&(_, v)| v < 0.0) {
        CriticalSpeedStatus::StableThroughout
    } else {
        CriticalSpeedStatus::UnstableThroughout
    };
    for w in scan.windows(2) {
        let ((a, ga), (b, gb)) = (w[0], w[1]);
        if ga == 0.0 {
            status = CriticalSpeedStatus::Found {
                speed: a,
                becomes_unstable: gb > 0.0,
            };
            break;
        }
        if ga * gb <= 0.0 {
            status = match brent(&g, a, b, ga, gb, settings)? {
                BrentOutcome::Root(speed) => CriticalSpeedStatus::Found {
                    speed,
                    becomes_unstable: ga < 0.0,
                },
                BrentOutcome::MaxIterations(lo, hi) => {
                    CriticalSpeedStatus::MaxIterationsReached { lo, hi }
                }
            };
            break;
        }
    }
    Ok(CriticalSpeed { status, scan })
}

pub(crate) enum BrentOutcome {
    Root(f64),
    MaxIterations(f64, f64),
}

/// Brent's method on [a, b] with f(a) f(b) ≤ 0 (after Brent 1973, `zero`).
pub(crate) fn brent<G>(
    f: &G,
    a: f64,
    b: f64,
    fa: f64,
    fb: f64,
    settings: &CriticalSpeedSettings,
) -> Result<BrentOutcome, SolverError>
where
    G: Fn(f64) -> Result<f64, SolverError>,
{
    let (mut a, mut b, mut fa, mut fb) = (a, b, fa, fb);
    if fb == 0.0 {
        return Ok(BrentOutcome::Root(b));
    }
    let (mut c, mut fc) = (a, fa);
    let mut d = b - a;
    let mut e = d;
    for _ in 0..settings.max_iterations {
        if fb * fc > 0.0 {
            c = a;
            fc = fa;
            d = b - a;
            e = d;
        }
        if fc.abs() < fb.abs() {
            a = b;
            b = c;
            c = a;
            fa = fb;
            fb = fc;
            fc = fa;
        }
        let tol = 2.0 * f64::EPSILON * b.abs() + 0.5 * settings.tolerance * b.abs().max(1.0);
        let m = 0.5 * (c - b);
        if m.abs() <= tol || fb == 0.0 {
            return Ok(BrentOutcome::Root(b));
        }
        if e.abs() >= tol && fa.abs() > fb.abs() {
            let s = fb / fa;
            let (mut p, mut q);
            if a == c {
                p = 2.0 * m * s;
                q = 1.0 - s;
            } else {
                let qa = fa / fc;
                let r = fb / fc;
                p = s * (2.0 * m * qa * (qa - r) - (b - a) * (r - 1.0));
                q = (qa - 1.0) * (r - 1.0) * (s - 1.0);
            }
            if p > 0.0 {
                q = -q;
            } else {
                p = -p;
            }
            if 2.0 * p < (3.0 * m * q - (tol * q).abs()).min((e * q).abs()) {
                e = d;
                d = p / q;
            } else {
                d = m;
                e = m;
            }
        } else {
            d = m;
            e = m;
        }
        a = b;
        fa = fb;
        b += if d.abs() > tol { d } else { tol.copysign(m) };
        fb = f(b)?;
    }
    Ok(BrentOutcome::MaxIterations(b.min(c), b.max(c)))
}

/// A stability map over two parameters: max Re λ and the minimum damping ratio on a grid.
#[derive(Debug, Clone, PartialEq)]
pub struct StabilityMap {
    /// Values of the first parameter (rows).
    pub p1: Vec<f64>,
    /// Values of the second parameter (columns).
    pub p2: Vec<f64>,
    /// max Re λ at (`p1[i]`, `p2[j]`), stored row-major at i · p2.len() + j, 1/s.
    pub max_real_part: Vec<f64>,
    /// Minimum damping ratio at (`p1[i]`, `p2[j]`), same layout.
    pub min_damping_ratio: Vec<f64>,
}

impl StabilityMap {
    /// max Re λ at (`p1[i]`, `p2[j]`).
    pub fn max_real_part_at(&self, i: usize, j: usize) -> Option<f64> {
        self.index(i, j).map(|k| self.max_real_part[k])
    }

    /// Minimum damping ratio at (`p1[i]`, `p2[j]`).
    pub fn min_damping_ratio_at(&self, i: usize, j: usize) -> Option<f64> {
        self.index(i, j).map(|k| self.min_damping_ratio[k])
    }

    fn index(&self, i: usize, j: usize) -> Option<usize> {
        (i < self.p1.len() && j < self.p2.len()).then(|| i * self.p2.len() + j)
    }
}

/// Evaluates max Re λ and the minimum damping ratio of A(p1, p2) on the grid p1 × p2.
pub fn stability_map<const N: usize, F>(
    a_of: F,
    p1: &[f64],
    p2: &[f64],
) -> Result<StabilityMap, SolverError>
where
    F: Fn(f64, f64) -> SMatrix<f64, N, N>,
{
    for &v in p1 {
        check_finite("p1", v)?;
    }
    for &v in p2 {
        check_finite("p2", v)?;
    }
    let mut max_re = Vec::with_capacity(p1.len() * p2.len());
    let mut min_zeta = Vec::with_capacity(p1.len() * p2.len());
    for &x in p1 {
        for &y in p2 {
            let ev = eigenvalues(&a_of(x, y))?;
            max_re.push(ev.first().map_or(f64::NEG_INFINITY, |z| z.re));
            min_zeta.push(
                ev.iter()
                    .map(|&z| Mode::from_eigenvalue(z).damping_ratio)
                    .fold(f64::INFINITY, f64::min),
            );
        }
    }
    Ok(StabilityMap {
        p1: p1.to_vec(),
        p2: p2.to_vec(),
        max_real_part: max_re,
        min_damping_ratio: min_zeta,
    })
}
