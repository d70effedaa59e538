//! A stability scan over one parameter p (the speed) that finds every crossing: adaptive
//! sampling of the spectrum of A(p) with step control, Brent's method at each sign change, and
//! the result as stable and unstable intervals.
//!
//! ## The indicator
//! For a damping-ratio margin ζ_min ∈ [0, 1) let S = {λ : Re λ ≤ −ζ_min |λ|} (the sector of
//! eigenvalues with damping ratio ≥ ζ_min; S is the closed left half-plane for ζ_min = 0), and
//!
//! s(λ) = √(1 − ζ_min²) · Re λ + ζ_min · |Im λ|,   g(p) = max over λ ∈ spec A(p) of s(λ).
//!
//! s is the signed distance from λ to the boundary line of S (on the side of λ's half-plane),
//! positive exactly when ζ(λ) < ζ_min, and 1-Lipschitz in λ. So g(p) < 0 iff every mode of A(p)
//! has damping ratio above ζ_min (for ζ_min = 0: g = max Re λ, and g < 0 iff A(p) is
//! asymptotically stable). A crossing is a zero of g.
//!
//! ## Sampling and step control
//! The range is first split at `initial_samples` points, spaced evenly in log p when the range
//! spans a decade or more of positive values and evenly in p otherwise. Every sub-interval
//! [a, b] without a sign change of g is then *accepted* only if its spectra pass the test
//!
//! - stable (g(a), g(b) < 0): every eigenvalue μ of A(a) lies within θ · |s(μ)| of the nearest
//!   eigenvalue of A(b), and every eigenvalue of A(b) within θ · |s| of the nearest of A(a);
//! - unstable (g(a), g(b) > 0): the eigenvalue μ* of A(a) that maximises s (s(μ*) > 0) lies
//!   within θ · s(μ*) of the nearest eigenvalue of A(b), or the same from b;
//!
//! (θ = `step_fraction`, default 1/2) and is otherwise halved (geometric midpoint on a log
//! scale) and retried. This is continuation of the eigenvalues with the step controlled by
//! their motion relative to their distance from the stability boundary: far-from-critical
//! modes may move a lot, near-critical ones only a little.
//!
//! An interval with a sign change is handed to Brent's method ([`crate::stability`]), which
//! returns a root r to the tolerance τ; the cell [r − 2τ, r + 2τ] is evaluated and the two
//! pieces beside it are scanned like any other interval (so two crossings closer together than
//! the initial spacing are still separated, down to the tolerance).
//!
//! ## Guarantee
//! Assume (A): on every accepted interval [a, b], each eigenvalue branch λ(p) that starts at an
//! eigenvalue μ of A(a) (or of A(b)) stays, for p ∈ [a, b], within 1/θ times the distance from
//! μ to the nearest eigenvalue of the other end — the spectrum does not make an excursion more
//! than 1/θ (= 2 by default) times larger than its net motion between two accepted samples.
//! Then g keeps its sign on every accepted interval (the branch cannot reach the boundary of S
//! because it stays closer to μ than μ's distance |s(μ)| to it), so the reported crossings are
//! all the zeros of g in the range, each located to the tolerance, and the intervals between
//! them are correctly labelled. What can be missed: a band in which an eigenvalue leaves and
//! returns between two accepted samples by more than 1/θ times its net motion (lower θ to
//! tighten (A)), and a pair of crossings within one Brent cell (width 4τ). Intervals that fail
//! the test even at the resolution τ/16 (a near-tangency of g to zero) are not assumed: they
//! are listed in [`StabilityScan::unresolved`] and mark their interval as not certified.
//!
//! ## Neutral modes
//! An eigenvalue that is zero at every speed — a free coordinate, e.g. the node between
//! `damper(c) + inerter(b)`, whose position no equation depends on — has no sign: round-off
//! makes its computed real part flip between about ±1e-15, which would read as thousands of
//! crossings and defeat the step control. Such a mode is **neutral**: an eigenvalue λ with
//! |λ| ≤ [`NEUTRAL_TOLERANCE`] · ρ (ρ the spectral radius of A(p), the spectrum's scale) is
//! near zero, and the neutral count k₀ is the least number of near-zero eigenvalues over the
//! initial samples (a mode that moves with p is near zero at one sample at most, a structural
//! zero at all). At every sample the k₀ eigenvalues of least modulus are left out of g and of
//! the step control; the scan reports k₀ ([`StabilityScan::neutral_modes`]), and its stable
//! intervals are then stable apart from those modes (marginally stable as a whole). The
//! tolerance 1e-7 is above the round-off of a simple zero (≈ 1e-16 ρ) and of a double one
//! (≈ √ε ρ ≈ 1.5e-8 ρ), and a mode below it at every sample has a time constant above
//! 10⁷ / ρ — far beyond any window of interest.
//!
//! ## Bounded work
//! At most `max_evaluations` spectra are computed outside Brent (default 20 000), plus at most
//! `brent_iterations + 2` per crossing; reaching the cap is the status
//! [`ScanStatus::MaxEvaluationsReached`] and the intervals then cover only the range scanned.
//! A matrix that cannot be used (non-finite, out of the [`crate::guard`] scale, QR failure)
//! ends the scan with [`ScanStatus::MatrixUnusable`], likewise covering the range before it.

use std::cell::Cell;
use std::fmt;

use nalgebra::{Complex, SMatrix};

use crate::error::SolverError;
use crate::stability::{BrentOutcome, CriticalSpeedSettings, brent, eigenvalues};

/// An eigenvalue λ of A with |λ| ≤ `NEUTRAL_TOLERANCE` · ρ(A) is near zero (see the module
/// docs, *Neutral modes*).
pub const NEUTRAL_TOLERANCE: f64 = 1e-7;

/// The number of eigenvalues of `spec` near zero relative to its spectral radius.
pub fn near_zero_count(spec: &[Complex<f64>]) -> usize {
    let rho = spec.iter().map(|z| z.norm()).fold(0.0, f64::max);
    spec.iter()
        .filter(|z| z.norm() <= NEUTRAL_TOLERANCE * rho)
        .count()
}

/// `spec` without its `neutral` eigenvalues of least modulus (the neutral modes), in the
/// order given.
pub fn without_neutral(spec: &[Complex<f64>], neutral: usize) -> Vec<Complex<f64>> {
    if neutral == 0 {
        return spec.to_vec();
    }
    let mut by_size: Vec<usize> = (0..spec.len()).collect();
    by_size.sort_by(|&i, &j| spec[i].norm().total_cmp(&spec[j].norm()));
    let drop = &by_size[..neutral.min(spec.len())];
    spec.iter()
        .enumerate()
        .filter(|(i, _)| !drop.contains(i))
        .map(|(_, z)| *z)
        .collect()
}

/// How the initial samples are spaced.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Spacing {
    /// Logarithmic when lo > 0 and hi/lo ≥ 10, linear otherwise (the default).
    #[default]
    Auto,
    /// Evenly in p.
    Linear,
    /// Evenly in log p (needs lo > 0).
    Logarithmic,
}

/// Settings of [`scan_stability`]; build them with [`ScanSettings::builder`].
///
/// Defaults: 32 initial samples, [`Spacing::Auto`], step fraction θ = 0.5, relative tolerance
/// 1e-10 on each crossing, 200 Brent iterations, at most 20 000 spectra, margin ζ_min = 0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScanSettings {
    initial_samples: usize,
    spacing: Spacing,
    step_fraction: f64,
    tolerance: f64,
    brent_iterations: usize,
    max_evaluations: usize,
    min_damping_ratio: f64,
}

impl Default for ScanSettings {
    fn default() -> Self {
        Self {
            initial_samples: 32,
            spacing: Spacing::Auto,
            step_fraction: 0.5,
            tolerance: 1e-10,
            brent_iterations: 200,
            max_evaluations: 20_000,
            min_damping_ratio: 0.0,
        }
    }
}

impl ScanSettings {
    /// A builder starting from the defaults.
    pub fn builder() -> ScanSettingsBuilder {
        ScanSettingsBuilder {
            settings: Self::default(),
        }
    }

    /// Number of initial samples (≥ 2).
    pub fn initial_samples(&self) -> usize {
        self.initial_samples
    }
    /// Spacing of the initial samples.
    pub fn spacing(&self) -> Spacing {
        self.spacing
    }
    /// θ of the step-control test.
    pub fn step_fraction(&self) -> f64 {
        self.step_fraction
    }
    /// Relative tolerance on a crossing.
    pub fn tolerance(&self) -> f64 {
        self.tolerance
    }
    /// Brent iteration cap per crossing.
    pub fn brent_iterations(&self) -> usize {
        self.brent_iterations
    }
    /// Cap on spectra computed outside Brent.
    pub fn max_evaluations(&self) -> usize {
        self.max_evaluations
    }
    /// The damping-ratio margin ζ_min.
    pub fn min_damping_ratio(&self) -> f64 {
        self.min_damping_ratio
    }

    /// Checks every field.
    pub fn validate(&self) -> Result<(), SolverError> {
        let bad = |name, value: f64, reason| {
            Err(SolverError::InvalidSetting {
                name,
                value,
                reason,
            })
        };
        if self.initial_samples < 2 {
            return bad(
                "initial_samples",
                self.initial_samples as f64,
                "must be at least 2",
            );
        }
        if !(self.step_fraction > 0.0 && self.step_fraction < 1.0) {
            return bad("step_fraction", self.step_fraction, "must be in (0, 1)");
        }
        if !(self.tolerance.is_finite() && self.tolerance >= 1e-15 && self.tolerance <= 0.1) {
            return Err(SolverError::InvalidTolerance {
                name: "tolerance",
                value: self.tolerance,
                reason: "must be in [1e-15, 0.1]",
            });
        }
        if self.brent_iterations == 0 {
            return bad("brent_iterations", 0.0, "must be at least 1");
        }
        if self.max_evaluations < self.initial_samples {
            return bad(
                "max_evaluations",
                self.max_evaluations as f64,
                "must be at least initial_samples",
            );
        }
        if !(self.min_damping_ratio >= 0.0 && self.min_damping_ratio < 1.0) {
            return bad(
                "min_damping_ratio",
                self.min_damping_ratio,
                "must be in [0, 1) (a damping-ratio margin)",
            );
        }
        Ok(())
    }
}

/// Builder of [`ScanSettings`]; [`ScanSettingsBuilder::build`] validates.
#[derive(Debug, Clone, Copy)]
pub struct ScanSettingsBuilder {
    settings: ScanSettings,
}

impl ScanSettingsBuilder {
    /// Number of initial samples, ≥ 2 (default 32).
    pub fn initial_samples(mut self, v: usize) -> Self {
        self.settings.initial_samples = v;
        self
    }
    /// Spacing of the initial samples (default [`Spacing::Auto`]).
    pub fn spacing(mut self, v: Spacing) -> Self {
        self.settings.spacing = v;
        self
    }
    /// θ ∈ (0, 1) of the step-control test (default 0.5; smaller is safer and slower).
    pub fn step_fraction(mut self, v: f64) -> Self {
        self.settings.step_fraction = v;
        self
    }
    /// Relative tolerance on each crossing, in [1e-15, 0.1] (default 1e-10).
    pub fn tolerance(mut self, v: f64) -> Self {
        self.settings.tolerance = v;
        self
    }
    /// Brent iteration cap per crossing (default 200).
    pub fn brent_iterations(mut self, v: usize) -> Self {
        self.settings.brent_iterations = v;
        self
    }
    /// Cap on spectra computed outside Brent (default 20 000).
    pub fn max_evaluations(mut self, v: usize) -> Self {
        self.settings.max_evaluations = v;
        self
    }
    /// Damping-ratio margin ζ_min ∈ [0, 1) (default 0: plain asymptotic stability).
    pub fn min_damping_ratio(mut self, v: f64) -> Self {
        self.settings.min_damping_ratio = v;
        self
    }
    /// Validates and returns the settings.
    pub fn build(self) -> Result<ScanSettings, SolverError> {
        self.settings.validate()?;
        Ok(self.settings)
    }
}

/// A zero of the indicator g: the least-damped mode crosses the margin.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Crossing {
    /// The parameter value of the crossing.
    pub at: f64,
    /// True if stable below and unstable above.
    pub becomes_unstable: bool,
    /// False if Brent's iteration cap was reached (`at` is then the middle of its bracket).
    pub converged: bool,
}

/// A maximal interval of one stability verdict.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StabilityInterval {
    /// Lower end.
    pub lo: f64,
    /// Upper end.
    pub hi: f64,
    /// Every mode has damping ratio above the margin inside (g < 0).
    pub stable: bool,
    /// False if a sub-interval failed the step-control test at the resolution (see
    /// [`StabilityScan::unresolved`]): the verdict there rests on its end points only.
    pub certified: bool,
}

/// How a scan ended.
#[derive(Debug, Clone, PartialEq)]
pub enum ScanStatus {
    /// The whole range was scanned.
    Complete,
    /// The evaluation cap was reached; the intervals cover [lo, `covered_to`] only.
    MaxEvaluationsReached {
        /// End of the range scanned.
        covered_to: f64,
    },
    /// A(`at`) could not be used; the intervals cover [lo, `covered_to`] only.
    MatrixUnusable {
        /// The parameter value at which A failed.
        at: f64,
        /// End of the range scanned.
        covered_to: f64,
        /// Why.
        error: SolverError,
    },
}

impl fmt::Display for ScanStatus {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Complete => write!(f, "complete"),
            Self::MaxEvaluationsReached { covered_to } => write!(
                f,
                "cut short: evaluation cap reached, scanned only up to {covered_to}"
            ),
            Self::MatrixUnusable {
                at,
                covered_to,
                error,
            } => write!(
                f,
                "cut short at {at}: {error}; scanned only up to {covered_to}"
            ),
        }
    }
}

/// The result of [`scan_stability`].
#[derive(Debug, Clone, PartialEq)]
pub struct StabilityScan {
    /// The requested range.
    pub range: (f64, f64),
    /// Consecutive intervals covering [lo, hi] (or the part scanned, see `status`).
    pub intervals: Vec<StabilityInterval>,
    /// Every crossing found, in increasing p.
    pub crossings: Vec<Crossing>,
    /// Sub-intervals of width ≤ the resolution that failed the step-control test.
    pub unresolved: Vec<(f64, f64)>,
    /// How the scan ended.
    pub status: ScanStatus,
    /// Spectra computed (samples and Brent).
    pub evaluations: usize,
    /// (p, g(p)) at lo and at the right end of every accepted sub-interval, in increasing p
    /// (g in 1/s); Brent's evaluations are not included.
    pub samples: Vec<(f64, f64)>,
    /// The neutral modes (eigenvalues zero at every sample) left out of g (module docs).
    pub neutral_modes: usize,
}

impl StabilityScan {
    /// True if the whole range was scanned.
    pub fn is_complete(&self) -> bool {
        self.status == ScanStatus::Complete
    }

    /// The unstable intervals as [lo, hi] pairs (for `"unstable_intervals"` in JSON).
    pub fn unstable_intervals(&self) -> Vec<[f64; 2]> {
        self.of_verdict(false)
    }

    /// The stable intervals as [lo, hi] pairs.
    pub fn stable_intervals(&self) -> Vec<[f64; 2]> {
        self.of_verdict(true)
    }

    fn of_verdict(&self, stable: bool) -> Vec<[f64; 2]> {
        self.intervals
            .iter()
            .filter(|i| i.stable == stable)
            .map(|i| [i.lo, i.hi])
            .collect()
    }
}

/// One evaluated sample: p, g(p) and the spectrum.
#[derive(Debug, Clone)]
struct Sample {
    p: f64,
    g: f64,
    spec: Vec<Complex<f64>>,
}

enum Work {
    Interval(Sample, Sample),
    Crossing(Crossing),
}

/// The signed distance s(λ) to the margin's boundary (see the module docs).
fn signed_distance(z: Complex<f64>, zeta: f64) -> f64 {
    (1.0 - zeta * zeta).sqrt() * z.re + zeta * z.im.abs()
}

fn nearest(z: Complex<f64>, spec: &[Complex<f64>]) -> f64 {
    spec.iter()
        .map(|w| (z - w).norm())
        .fold(f64::INFINITY, f64::min)
}

/// The step-control test of the module docs for an interval without a sign change.
fn accepted(a: &Sample, b: &Sample, theta: f64, zeta: f64) -> bool {
    let near = |from: &Sample, to: &Sample| {
        from.spec
            .iter()
            .all(|&z| nearest(z, &to.spec) < theta * signed_distance(z, zeta).abs())
    };
    let witness = |from: &Sample, to: &Sample| {
        from.spec
            .iter()
            .copied()
            .max_by(|x, y| signed_distance(*x, zeta).total_cmp(&signed_distance(*y, zeta)))
            .is_some_and(|z| {
                let s = signed_distance(z, zeta);
                s > 0.0 && nearest(z, &to.spec) < theta * s
            })
    };
    if a.g < 0.0 && b.g < 0.0 {
        near(a, b) && near(b, a)
    } else if a.g > 0.0 && b.g > 0.0 {
        witness(a, b) || witness(b, a)
    } else {
        false
    }
}

/// Scans p ∈ [lo, hi] for every crossing of the margin by the modes of A(p) (see the module
/// docs for the method, the guarantee and the bounds on work).
///
/// Errors: invalid settings, a range that is not finite, reversed or of zero width, or
/// logarithmic spacing with lo ≤ 0. A matrix that cannot be used at some p is a status.
pub fn scan_stability<const N: usize, F>(
    a_of: F,
    lo: f64,
    hi: f64,
    settings: &ScanSettings,
) -> Result<StabilityScan, SolverError>
where
    F: Fn(f64) -> SMatrix<f64, N, N>,
{
    settings.validate()?;
    if !(lo.is_finite() && hi.is_finite() && lo < hi) {
        return Err(SolverError::InvalidRange {
            name: "stability scan",
            lo,
            hi,
        });
    }
    let log = match settings.spacing {
        Spacing::Linear => false,
        Spacing::Logarithmic if lo <= 0.0 => {
            return Err(SolverError::InvalidRange {
                name: "stability scan with logarithmic spacing (needs lo > 0)",
                lo,
                hi,
            });
        }
        Spacing::Logarithmic => true,
        Spacing::Auto => lo > 0.0 && hi / lo >= 10.0,
    };
    let zeta = settings.min_damping_ratio;
    let theta = settings.step_fraction;
    let evaluations = Cell::new(0usize);
    let n = settings.initial_samples;
    let grid: Vec<f64> = (0..n)
        .map(|i| {
            let f = i as f64 / (n - 1) as f64;
            match i {
                0 => lo,
                _ if i + 1 == n => hi,
                _ if log => (lo.ln() + (hi.ln() - lo.ln()) * f).exp(),
                _ => lo + (hi - lo) * f,
            }
        })
        .collect();
    let raw = |p: f64| {
        evaluations.set(evaluations.get() + 1);
        eigenvalues(&a_of(p))
    };
    // The initial samples first (within the cap, which is at least their number): the neutral
    // count is the least number of near-zero eigenvalues over them.
    let initial: Vec<Result<Vec<Complex<f64>>, SolverError>> =
        grid.iter().map(|&p| raw(p)).collect();
    let neutral = initial
        .iter()
        .filter_map(|r| r.as_ref().ok())
        .map(|s| near_zero_count(s))
        .min()
        .unwrap_or(0);
    let sample = |p: f64, all: Vec<Complex<f64>>| {
        let spec = without_neutral(&all, neutral);
        let g = spec
            .iter()
            .map(|&z| signed_distance(z, zeta))
            .fold(f64::NEG_INFINITY, f64::max);
        Sample { p, g, spec }
    };
    let spectrum = |p: f64| -> Result<Sample, SolverError> { raw(p).map(|s| sample(p, s)) };
    let mut initial = grid
        .iter()
        .zip(initial)
        .map(|(&p, r)| r.map(|s| sample(p, s)));
    let g_only = |p: f64| spectrum(p).map(|s| s.g);
    let brent_settings =
        CriticalSpeedSettings::new(2, settings.tolerance, settings.brent_iterations)?;
    let tol_abs =
        |p: f64| 2.0 * f64::EPSILON * p.abs() + 0.5 * settings.tolerance * p.abs().max(1.0);
    let midpoint = |a: f64, b: f64| {
        if log { (a * b).sqrt() } else { 0.5 * (a + b) }
    };

    let mut out = Collector::new(lo, hi, neutral);
    let unusable = |at: f64, covered_to: f64, error| ScanStatus::MatrixUnusable {
        at,
        covered_to,
        error,
    };
    let mut left = match initial.next().expect("at least two initial samples") {
        Ok(s) => s,
        Err(e) => return Ok(out.finish(unusable(lo, lo, e), evaluations.get(), None)),
    };
    let first_stable = left.g < 0.0;
    out.samples.push((left.p, left.g));
    let mut stack: Vec<Work> = Vec::new();
    for (&p, right) in grid[1..].iter().zip(initial) {
        let right = match right {
            Ok(s) => s,
            Err(e) => {
                let status = unusable(p, left.p, e);
                return Ok(out.finish(status, evaluations.get(), Some(first_stable)));
            }
        };
        let next_left = right.clone();
        stack.push(Work::Interval(left, right));
        while let Some(work) = stack.pop() {
            let (a, b) = match work {
                Work::Crossing(c) => {
                    out.crossing(c);
                    continue;
                }
                Work::Interval(a, b) => (a, b),
            };
            if evaluations.get() >= settings.max_evaluations {
                let status = ScanStatus::MaxEvaluationsReached { covered_to: a.p };
                return Ok(out.finish(status, evaluations.get(), Some(first_stable)));
            }
            let same_sign = (a.g < 0.0) == (b.g < 0.0);
            if same_sign {
                if accepted(&a, &b, theta, zeta) {
                    out.samples.push((b.p, b.g));
                    continue;
                }
                let m = midpoint(a.p, b.p);
                // Resolution τ/16 (see the module docs): below it, report instead of refining.
                if !(m > a.p && m < b.p) || b.p - a.p <= tol_abs(m) / 16.0 {
                    out.unresolved.push((a.p, b.p));
                    out.samples.push((b.p, b.g));
                    continue;
                }
                let mid = match spectrum(m) {
                    Ok(s) => s,
                    Err(e) => {
                        let status = unusable(m, a.p, e);
                        return Ok(out.finish(status, evaluations.get(), Some(first_stable)));
                    }
                };
                stack.push(Work::Interval(mid.clone(), b));
                stack.push(Work::Interval(a, mid));
                continue;
            }
            // A sign change: Brent, then the cell [r − 2τ, r + 2τ] and the pieces beside it.
            let becomes_unstable = a.g < 0.0;
            let (r, converged) = match brent(&g_only, a.p, b.p, a.g, b.g, &brent_settings) {
                Ok(BrentOutcome::Root(r)) => (r, true),
                Ok(BrentOutcome::MaxIterations(x, y)) => (0.5 * (x + y), false),
                Err(e) => {
                    let status = unusable(a.p, a.p, e);
                    return Ok(out.finish(status, evaluations.get(), Some(first_stable)));
                }
            };
            let d = 2.0 * tol_abs(r);
            let (cl, cr) = ((r - d).max(a.p), (r + d).min(b.p));
            let cell = |p: f64, end: &Sample| {
                if p <= a.p || p >= b.p {
                    Ok(end.clone())
                } else {
                    spectrum(p)
                }
            };
            let (sl, sr) = match (cell(cl, &a), cell(cr, &b)) {
                (Ok(l), Ok(r)) => (l, r),
                (Err(e), _) | (_, Err(e)) => {
                    let status = unusable(a.p, a.p, e);
                    return Ok(out.finish(status, evaluations.get(), Some(first_stable)));
                }
            };
            let right_piece = (sr.p < b.p).then(|| Work::Interval(sr.clone(), b));
            if (sl.g < 0.0) != (sr.g < 0.0) {
                // The cell brackets the crossing.
                if let Some(w) = right_piece {
                    stack.push(w);
                }
                stack.push(Work::Crossing(Crossing {
                    at: r,
                    becomes_unstable,
                    converged,
                }));
                if sl.p > a.p {
                    stack.push(Work::Interval(a, sl));
                }
            } else {
                // Brent's point is not a simple crossing at this resolution; the sign change
                // is in one of the pieces, which are scanned as usual.
                if let Some(w) = right_piece {
                    stack.push(w);
                }
                stack.push(Work::Interval(sl.clone(), sr));
                if sl.p > a.p {
                    stack.push(Work::Interval(a, sl));
                }
            }
        }
        left = next_left;
    }
    Ok(out.finish(ScanStatus::Complete, evaluations.get(), Some(first_stable)))
}

/// Gathers the scan's output in increasing p.
struct Collector {
    range: (f64, f64),
    crossings: Vec<Crossing>,
    unresolved: Vec<(f64, f64)>,
    samples: Vec<(f64, f64)>,
    neutral_modes: usize,
}

impl Collector {
    fn new(lo: f64, hi: f64, neutral_modes: usize) -> Self {
        Self {
            range: (lo, hi),
            crossings: Vec::new(),
            unresolved: Vec::new(),
            samples: Vec::new(),
            neutral_modes,
        }
    }

    fn crossing(&mut self, c: Crossing) {
        self.crossings.push(c);
    }

    fn finish(
        self,
        status: ScanStatus,
        evaluations: usize,
        first_stable: Option<bool>,
    ) -> StabilityScan {
        let covered_to = match &status {
            ScanStatus::Complete => self.range.1,
            ScanStatus::MaxEvaluationsReached { covered_to }
            | ScanStatus::MatrixUnusable { covered_to, .. } => *covered_to,
        };
        let mut intervals = Vec::new();
        if let Some(mut stable) = first_stable {
            let mut start = self.range.0;
            let ends = self
                .crossings
                .iter()
                .map(|c| (c.at.min(covered_to), Some(c.becomes_unstable)))
                .chain(std::iter::once((covered_to, None)));
            for (end, flip) in ends {
                if end > start {
                    let certified = !self.unresolved.iter().any(|&(a, b)| b > start && a < end);
                    intervals.push(StabilityInterval {
                        lo: start,
                        hi: end,
                        stable,
                        certified,
                    });
                }
                start = end;
                if let Some(up) = flip {
                    stable = !up;
                }
            }
        }
        StabilityScan {
            range: self.range,
            intervals,
            crossings: self.crossings,
            unresolved: self.unresolved,
            status,
            evaluations,
            samples: self.samples,
            neutral_modes: self.neutral_modes,
        }
    }
}
