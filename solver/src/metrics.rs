//! Response metrics of a scalar output y = c·x over a window [0, T], located by root-finding on
//! the dense (or exact) solution, never by sampling a grid.
//!
//! ## Outputs
//! Every quantity of interest is linear in the state: ψ, v₁ = σ α, Λ = ½ k_v s (φ + f_a′ η)/F_z0,
//! so an output is a weight vector c and y = c·x, y′ = c·x′. On each step the solution is a
//! polynomial in θ = (t − t₀)/h (see [`crate::poly`]), hence so are y and its derivatives.
//!
//! ## Locating events
//! On each step, with y, y′ and y″ known at both ends:
//! - if neither y′ nor y″ changes sign between the ends, y′ is monotone and keeps its sign, so y
//!   is monotone: no extremum, and a band crossing is decided by the end values alone;
//! - otherwise the step's polynomial is built; an inflection with |y′(0)| > V = Σ_{j≥2} j|pⱼ|
//!   (a rigorous bound on the change of y′ over the step) is dismissed; else the root of y″ (if
//!   bracketed and needed) splits the step into pieces on which y′ is monotone, and each sign
//!   change of y′ on a piece brackets exactly one extremum, refined by safeguarded Newton to
//!   10⁻¹³ s;
//! - the extrema split the step into pieces on which y is monotone, where each band crossing
//!   |y| = b is again a single bracketed root.
//!
//! The sign of y′ is carried across step boundaries, so an extremum that falls on a boundary is
//! found once. This is exact as long as y″ changes sign at most once per step; the exact path's
//! grid rule (no mode turns by more than θ_max = 1 rad per step) and the accuracy-controlled
//! steps of DP5 make that hold for any response that is resolved at all. A pair of extrema
//! closer together than that (a ripple far below the integration error) is not resolved.
//! The step's polynomial is consulted only where something must be located (and on the exact
//! path, which hands over the end values per grid point, only then built):
//! - a step whose y′ changes sign once with y″ of one sign holds one extremum, bounded by the
//!   larger end value and the end tangents' intersection; it is counted, and located only if
//!   those bounds allow it to change the peak or the second peak (or extrema are recorded);
//! - an inflection step whose y″ first drives |y′| up has its smallest |y′| at an end, so no
//!   extremum;
//! - a band exit (|y| > b at a step's start only) is certain from the end values; only the
//!   last one is located, at the end of the run, on the kept step.
//!
//! The located events are the same roots of the same polynomials as if every step were built,
//! so the metrics do not depend on which steps were skipped.
//!
//! ## Definitions (docs/model.md)
//! - peak: max |y| over [0, T], attained at an extremum or at an end of the window;
//! - second peak: the largest |y| among the extrema of the sign opposite to the main peak that
//!   come after it (the overshoot; same-sign wiggles are not peaks; the window end is not an
//!   extremum); 0 with no time if there is none;
//! - settling time for a band ±b: the last time |y| exceeds b, i.e. the last band crossing. If
//!   |y| ≤ b throughout, [`Settling::AlwaysWithinBand`] (settling time 0); if |y| > b at T,
//!   [`Settling::NotSettled`] — never a number that the window does not support.
//!
//! The paper's experiment: T = 0.5 s, b = 10 % of the reference peak 0.015 rad = 0.0015 rad,
//! α(0) = 0.1 rad and all other states 0 ([`ResponseSpec::paper`]).

use nalgebra::SVector;

use crate::LinearModel;
use crate::OdeModel;
use crate::error::SolverError;
use crate::integrate::{
    DenseOutput, Dp5Settings, IntegrationStatus, Rk4Settings, dopri5::run_dp5, rk4::run_rk4,
};
use crate::linear::{ExactPropagator, ExactSettings};
use crate::poly::{Fast, OutputSegment, StepEnd, StepSink, monotone_root_hermite, sign};

/// The paper's window, s.
pub const PAPER_WINDOW: f64 = 0.5;
/// The paper's reference peak ψ*_peak, rad.
pub const PAPER_REFERENCE_PEAK: f64 = 0.015;
/// The settling band as a fraction of the reference peak.
pub const PAPER_BAND_FRACTION: f64 = 0.1;
/// The paper's settling band, rad (10 % of 0.015 rad).
pub const PAPER_BAND: f64 = PAPER_BAND_FRACTION * PAPER_REFERENCE_PEAK;
/// The paper's initial tyre deflection angle α(0), rad.
pub const PAPER_INITIAL_ALPHA: f64 = 0.1;

/// What to simulate and measure: initial state, output weights, window and settling band.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ResponseSpec<const N: usize> {
    /// Initial state x(0).
    pub x0: SVector<f64, N>,
    /// Output weights c of y = c·x.
    pub output: SVector<f64, N>,
    /// Window end T, s (the window is [0, T]).
    pub window: f64,
    /// Half-width b of the settling band ±b (same unit as y).
    pub band: f64,
}

impl<const N: usize> ResponseSpec<N> {
    /// The paper's experiment: α(0) = 0.1 rad at index `alpha`, output ψ at index `psi`,
    /// T = 0.5 s, b = 0.0015 rad. Indices out of range give an error naming them.
    pub fn paper(psi: usize, alpha: usize) -> Result<Self, SolverError> {
        for (name, i) in [("psi index", psi), ("alpha index", alpha)] {
            if i >= N {
                return Err(SolverError::InvalidSetting {
                    name,
                    value: i as f64,
                    reason: "state index out of range",
                });
            }
        }
        let mut x0 = SVector::zeros();
        x0[alpha] = PAPER_INITIAL_ALPHA;
        let mut output = SVector::zeros();
        output[psi] = 1.0;
        Ok(Self {
            x0,
            output,
            window: PAPER_WINDOW,
            band: PAPER_BAND,
        })
    }

    /// Checks that every number is finite, the window positive and the band non-negative.
    pub fn validate(&self) -> Result<(), SolverError> {
        crate::error::check_initial_state(&self.x0)?;
        if let Some(i) = crate::error::first_non_finite(&self.output) {
            return Err(SolverError::NonFiniteParameter {
                name: "output weights",
                value: self.output[i],
            });
        }
        crate::error::check_finite("window", self.window)?;
        if self.window <= 0.0 {
            return Err(SolverError::InvalidRange {
                name: "window [0, T]",
                lo: 0.0,
                hi: self.window,
            });
        }
        if !(self.band.is_finite() && self.band >= 0.0) {
            return Err(SolverError::InvalidSetting {
                name: "band",
                value: self.band,
                reason: "must be finite and non-negative",
            });
        }
        Ok(())
    }
}

/// Kind of an extremum.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ExtremumKind {
    /// A local maximum (y′ goes from + to −).
    Maximum,
    /// A local minimum (y′ goes from − to +).
    Minimum,
}

/// A local extremum of the output.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Extremum {
    /// Its time, s.
    pub t: f64,
    /// The output there.
    pub value: f64,
    /// Maximum or minimum.
    pub kind: ExtremumKind,
}

/// Whether and when the output settles into the band ±b.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Settling {
    /// |y| ≤ b over the whole window (settling time 0).
    AlwaysWithinBand,
    /// |y| ≤ b from `time` to the end of the window; `time` is the last band crossing.
    Settled {
        /// The last band crossing, s.
        time: f64,
    },
    /// |y| > b at the end of the window: no settling time within it (also reported when the
    /// integration stopped before its first step).
    NotSettled,
}

impl Settling {
    /// The settling time, if the output settles within the window (0 if always within band).
    pub fn time(&self) -> Option<f64> {
        match self {
            Self::AlwaysWithinBand => Some(0.0),
            Self::Settled { time } => Some(*time),
            Self::NotSettled => None,
        }
    }
}

/// The metrics of one output over the window.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ResponseMetrics {
    /// max |y| over the window.
    pub peak: f64,
    /// Time of the peak, s.
    pub peak_time: f64,
    /// Signed y at the peak.
    pub peak_value: f64,
    /// |y| of the largest opposite-sign extremum after the peak; 0 if none.
    pub second_peak: f64,
    /// Its time, s (None if there is no second peak).
    pub second_peak_time: Option<f64>,
    /// Settling into ±band.
    pub settling: Settling,
    /// The band half-width used.
    pub band: f64,
    /// y at the end of the covered window.
    pub final_value: f64,
    /// End of the covered window, s (T, or earlier if the integration stopped early).
    pub t_end: f64,
    /// Number of extrema in the window.
    pub extremum_count: usize,
    /// How the integration ended (always `Completed` on the exact path). If it stopped early,
    /// the metrics describe [0, t_end] only.
    pub status: IntegrationStatus,
}

impl ResponseMetrics {
    /// True if the metrics cover the whole window (the integration completed). Metrics of a
    /// run that stopped early describe [0, `t_end`] only: never present them as complete.
    pub fn is_complete(&self) -> bool {
        self.status.is_complete()
    }

    /// The settling time, if any (see [`Settling::time`]).
    pub fn settling_time(&self) -> Option<f64> {
        self.settling.time()
    }
}

/// Metrics together with the ordered list of extrema.
#[derive(Debug, Clone, PartialEq)]
pub struct ResponseAnalysis {
    /// The metrics.
    pub metrics: ResponseMetrics,
    /// Every extremum in time order.
    pub extrema: Vec<Extremum>,
}

/// Streaming computation of the metrics from the output polynomials of consecutive steps.
#[derive(Debug, Clone)]
pub(crate) struct MetricsAccumulator {
    band: f64,
    started: bool,
    /// Sign of y′ just before the current position (0 until a non-zero slope is seen).
    slope_sign: i8,
    peak: f64,
    peak_time: f64,
    peak_value: f64,
    second_peak: f64,
    second_peak_time: Option<f64>,
    /// Last time |y| > band (None: never).
    last_outside: Option<f64>,
    final_value: f64,
    final_outside: bool,
    t_end: f64,
    extremum_count: usize,
    record: bool,
    extrema: Vec<Extremum>,
    /// A step whose band crossing is certain but not yet located: the last crossing so far.
    /// Its time is found only if no later step decides `last_outside` (see [`Self::push_lazy`]).
    pending: Option<PendingBand>,
    /// The polynomial of the pending step, when [`Self::push`] had it at hand.
    kept: Option<OutputSegment>,
}

/// A step that crosses out of the band ±b for certain (|y| > b at its start, ≤ b at its end),
/// whose crossing time is located only if it turns out to be the last one.
#[derive(Debug, Clone, Copy)]
struct PendingBand {
    t0: f64,
    h: f64,
    start: StepEnd,
    end: StepEnd,
    /// Whether the step holds one (counted, unlocated) extremum between its ends.
    extremum: bool,
}

/// Relative margin by which an extremum's bound must clear the peak (or second peak) so far
/// for the extremum to be left unlocated: far above the round-off of the bound (~10⁻¹⁶).
const BOUND_MARGIN: f64 = 1e-9;

/// Bounds [lo, hi] of y at the one extremum of a step with y′ monotone (y″ of one sign), from
/// the values and slopes (d/dθ) at its ends: y lies below both end tangents if concave (a
/// maximum, `sa` > 0 > `sb`) and above them if convex, so the extremum lies between the larger
/// end value and the tangents' intersection.
#[inline(always)]
fn extremum_bounds(start: StepEnd, end: StepEnd, maximum: bool) -> (f64, f64) {
    let flip = if maximum { 1.0 } else { -1.0 };
    let (ya, yb, sa, sb) = (flip * start.y, flip * end.y, flip * start.dy, flip * end.dy);
    let lower = ya.max(yb);
    // Tangents ya + sa θ and yb + sb (θ − 1) meet at θc (clamped: round-off only).
    let theta = ((yb - ya - sb) / (sa - sb)).clamp(0.0, 1.0);
    let upper = (ya + sa * theta).max(lower);
    if maximum {
        (lower, upper)
    } else {
        (-upper, -lower)
    }
}

impl MetricsAccumulator {
    pub(crate) fn new(band: f64, record: bool) -> Self {
        Self {
            band,
            started: false,
            slope_sign: 0,
            peak: -1.0,
            peak_time: 0.0,
            peak_value: 0.0,
            second_peak: 0.0,
            second_peak_time: None,
            last_outside: None,
            final_value: 0.0,
            final_outside: false,
            t_end: 0.0,
            extremum_count: 0,
            record,
            extrema: Vec::new(),
            pending: None,
            kept: None,
        }
    }

    /// The last band exit so far is at `t`, located: it supersedes any pending one.
    #[inline(always)]
    fn set_outside(&mut self, t: f64) {
        self.last_outside = Some(t);
        self.pending = None;
    }

    /// Whether an extremum with y in [lo, hi] could change the peak or the second peak (or
    /// must be recorded): if not, it is counted without being located.
    #[inline(always)]
    fn extremum_matters(&self, lo: f64, hi: f64) -> bool {
        let most = lo.abs().max(hi.abs()) * (1.0 + BOUND_MARGIN);
        let main_sign = sign(self.peak_value);
        let may_oppose = match main_sign {
            1 => lo < 0.0,
            -1 => hi > 0.0,
            _ => false,
        };
        self.record || most >= self.peak || (may_oppose && most >= self.second_peak)
    }

    /// A candidate for the main peak (an extremum or a window end).
    fn peak_candidate(&mut self, t: f64, y: f64) {
        if y.abs() > self.peak {
            self.peak = y.abs();
            self.peak_time = t;
            self.peak_value = y;
            // The overshoot is measured after the main peak: start again.
            self.second_peak = 0.0;
            self.second_peak_time = None;
        }
    }

    fn extremum(&mut self, t: f64, y: f64, kind: ExtremumKind) {
        self.extremum_count += 1;
        if self.record {
            self.extrema.push(Extremum { t, value: y, kind });
        }
        let main_sign = sign(self.peak_value);
        self.peak_candidate(t, y);
        if t > self.peak_time
            && sign(y) == -main_sign
            && main_sign != 0
            && y.abs() > self.second_peak
        {
            self.second_peak = y.abs();
            self.second_peak_time = Some(t);
        }
    }

    /// Band bookkeeping on a piece [a, b] of the step on which y is monotone, with y(a) = ya,
    /// y(b) = yb and slopes dy/dθ `sa`, `sb` there; the polynomial is only needed (and built)
    /// if the piece crosses the band.
    fn band_piece<F: Fn() -> OutputSegment>(
        &mut self,
        t0: f64,
        h: f64,
        (a, b): (f64, f64),
        (ya, yb): (f64, f64),
        (sa, sb): (f64, f64),
        poly: &F,
    ) {
        if yb.abs() > self.band {
            self.set_outside(t0 + b * h);
        } else if ya.abs() > self.band {
            let level = self.band.copysign(ya);
            let theta =
                monotone_root_hermite(&poly(), level, (a, ya - level, sa), (b, yb - level, sb));
            self.set_outside(t0 + theta * h);
        }
    }

    /// Processes the output polynomial of the next step.
    pub(crate) fn push(&mut self, p: &OutputSegment) {
        let c = p.coeffs();
        let coeff = |j: usize| c.get(j).copied().unwrap_or(0.0);
        let start = StepEnd {
            y: coeff(0),
            dy: coeff(1),
            ddy: 2.0 * coeff(2),
        };
        let mut end = StepEnd::default();
        for (j, &cj) in c.iter().enumerate() {
            let jf = j as f64;
            end.y += cj;
            end.dy += jf * cj;
            end.ddy += jf * (jf - 1.0) * cj;
        }
        if self.push_lazy(p.t0(), p.h(), start, end, || *p) {
            self.kept = Some(*p);
        }
    }

    /// Processes the next step from y, dy/dθ and d²y/dθ² at its two ends; `poly` builds the
    /// step's polynomial and is called only on the few steps where something must be located.
    ///
    /// Returns true if the step's band exit is left pending: the caller must then keep what
    /// `poly` needs and hand the polynomial of the last such step to [`Self::finish_kept`]
    /// (an exit is located only if no later step decides the settling time).
    ///
    /// - If neither y′ nor y″ changes sign between the ends, y′ is monotone and keeps its sign
    ///   (given at most one root of y″ per step, see the module docs), so y is monotone on the
    ///   step and there is nothing to solve. The same holds if y″ changes sign but first
    ///   drives |y′| up: y′ is then unimodal with its smallest |y′| at an end.
    /// - If y′ changes sign once and y″ does not (one extremum, y concave or convex), the
    ///   extremum lies between the larger end value and the end tangents' intersection; it is
    ///   located only if those bounds allow it to change the peak or the second peak (or
    ///   extrema are recorded), and otherwise just counted.
    /// - A band exit (|y| > b at the start, ≤ b at the end, on a step with no located
    ///   extremum) is certain from the end values; it is left pending.
    #[must_use]
    #[inline(always)]
    pub(crate) fn push_lazy<F: Fn() -> OutputSegment>(
        &mut self,
        t0: f64,
        h: f64,
        start: StepEnd,
        end: StepEnd,
        poly: F,
    ) -> bool {
        match self.fast(t0, h, start, end) {
            Fast::Done => false,
            Fast::Keep => true,
            Fast::Locate => self.located(t0, h, start, end, &poly),
        }
    }

    /// Band bookkeeping of a step whose positions inside are not needed: |y| > b at the end
    /// decides the last exit (the step's end); an exit (|y| > b at the start only) becomes the
    /// pending one (returns true); a step within the band changes nothing. `extremum` says
    /// whether the step holds one unlocated extremum, for [`Self::resolve_pending`]; such a
    /// step may only come here if its extremum is known to stay within the band when both
    /// ends do.
    #[inline(always)]
    fn band_lazy(&mut self, t0: f64, h: f64, start: StepEnd, end: StepEnd, extremum: bool) -> bool {
        if end.y.abs() > self.band {
            self.set_outside(t0 + h);
            false
        } else if start.y.abs() > self.band {
            self.pending = Some(PendingBand {
                t0,
                h,
                start,
                end,
                extremum,
            });
            true
        } else {
            false
        }
    }

    /// Locates the pending band exit on its step's polynomial `p`, exactly as an eagerly
    /// processed step would have (the same extremum root, the same crossing root).
    fn resolve_pending(&mut self, p: &OutputSegment) {
        let Some(PendingBand {
            t0,
            h,
            start,
            end,
            extremum,
        }) = self.pending.take()
        else {
            return;
        };
        let mut ext = [(0.0, 0.0); 1];
        let n_ext = if extremum {
            let d1 = p.derivative();
            let theta =
                monotone_root_hermite(&d1, 0.0, (0.0, start.dy, start.ddy), (1.0, end.dy, end.ddy));
            ext[0] = (theta, p.value(theta));
            1
        } else {
            0
        };
        self.band_pieces(t0, h, start, end, &ext[..n_ext], || *p);
    }

    /// Band bookkeeping on the pieces between consecutive extrema (θ, y) of the step.
    fn band_pieces<F: Fn() -> OutputSegment>(
        &mut self,
        t0: f64,
        h: f64,
        start: StepEnd,
        end: StepEnd,
        ext: &[(f64, f64)],
        poly: F,
    ) {
        // The slope is start.dy at θ = 0, zero at an extremum and end.dy at θ = 1.
        let (mut a, mut ya, mut sa) = (0.0, start.y, start.dy);
        for &(theta, y) in ext {
            self.band_piece(t0, h, (a, theta), (ya, y), (sa, 0.0), &poly);
            (a, ya, sa) = (theta, y, 0.0);
        }
        self.band_piece(t0, h, (a, 1.0), (ya, end.y), (sa, end.dy), &poly);
    }

    #[inline(always)]
    fn finish_step(&mut self, t0: f64, h: f64, end: StepEnd) {
        self.final_value = end.y;
        self.final_outside = end.y.abs() > self.band;
        self.t_end = t0 + h;
    }

    /// Finds the extrema of the step's polynomial `p` (sign changes of y′ against the carried
    /// slope sign), records them and appends (θ, y) to `ext`.
    #[allow(clippy::too_many_arguments)]
    fn locate_extrema(
        &mut self,
        p: &OutputSegment,
        t0: f64,
        h: f64,
        start: StepEnd,
        end: StepEnd,
        inflects: bool,
        ext: &mut [(f64, f64); 2],
        n_ext: &mut usize,
    ) {
        let d1 = p.derivative();

        // One flip of y′ between the ends with at most one turn of y′ is one root, bracketed
        // by [0, 1]; otherwise split the step at the root of y″ so y′ is monotone on each piece.
        let single_flip = self.slope_sign != 0
            && sign(start.dy) == self.slope_sign
            && sign(end.dy) == -self.slope_sign;
        let mut cuts = [0.0, 1.0, 1.0];
        // y″ (d²y/dθ²) at each cut: known at the ends, zero at the root of y″.
        let mut curv = [start.ddy, end.ddy, end.ddy];
        let mut n_cuts = 2;
        if inflects && !single_flip {
            let d2 = d1.derivative();
            // y‴ at the ends for the Hermite start: 6c₃ at θ = 0, Σ j(j−1)(j−2)cⱼ at θ = 1.
            let c = p.coeffs();
            let s0 = 6.0 * c.get(3).copied().unwrap_or(0.0);
            let s1: f64 = c
                .iter()
                .enumerate()
                .skip(3)
                .map(|(j, cj)| (j * (j - 1) * (j - 2)) as f64 * cj)
                .sum();
            cuts[1] = monotone_root_hermite(&d2, 0.0, (0.0, start.ddy, s0), (1.0, end.ddy, s1));
            curv = [start.ddy, 0.0, end.ddy];
            n_cuts = 3;
        }
        // Extrema: sign changes of y′ against the slope sign carried so far.
        for (i, w) in cuts[..n_cuts].windows(2).enumerate() {
            let (a, b) = (w[0], w[1]);
            let (sa, sb) = (curv[i], curv[i + 1]);
            let fa = if a == 0.0 { start.dy } else { d1.value(a) };
            let fb = if b == 1.0 { end.dy } else { d1.value(b) };
            if self.slope_sign == 0 {
                // Before the first non-zero slope: y′(a) = 0 at the start is no extremum.
                self.slope_sign = if fa != 0.0 { sign(fa) } else { sign(fb) };
                if fa == 0.0 {
                    continue;
                }
            }
            if sign(fb) == -self.slope_sign {
                let theta = if sign(fa) == -self.slope_sign {
                    a // The sign flipped at the boundary itself.
                } else {
                    monotone_root_hermite(&d1, 0.0, (a, fa, sa), (b, fb, sb))
                };
                let kind = if self.slope_sign > 0 {
                    ExtremumKind::Maximum
                } else {
                    ExtremumKind::Minimum
                };
                let y = p.value(theta);
                if *n_ext < ext.len() {
                    ext[*n_ext] = (theta, y);
                    *n_ext += 1;
                }
                self.extremum(t0 + theta * h, y, kind);
                self.slope_sign = sign(fb);
            }
        }
    }

    /// The metrics, after the steps pushed by [`Self::push`] (which keeps what it needs).
    pub(crate) fn finish(self, status: IntegrationStatus) -> ResponseAnalysis {
        self.finish_kept(status, None)
    }

    /// The metrics, with `kept` the polynomial of the last step for which
    /// [`Self::push_lazy`] returned true (None if it never did).
    pub(crate) fn finish_kept(
        mut self,
        status: IntegrationStatus,
        kept: Option<OutputSegment>,
    ) -> ResponseAnalysis {
        if let Some(p) = kept.or(self.kept.take()) {
            self.resolve_pending(&p);
        }
        // Every caller hands the kept step back; should one not, the pending step's end
        // bounds its exit from above (a later, never an earlier, settling time).
        debug_assert!(
            self.pending.is_none(),
            "a pending band exit was not resolved"
        );
        if let Some(pb) = self.pending.take() {
            self.last_outside = Some(pb.t0 + pb.h);
        }
        let (t_end, y_end) = (self.t_end, self.final_value);
        if self.started {
            self.peak_candidate(t_end, y_end);
        }
        // With no step at all (a step budget spent before the first accepted step) nothing is
        // known about the band: report it as not settled rather than "always within".
        let settling = if self.final_outside || !self.started {
            Settling::NotSettled
        } else {
            match self.last_outside {
                None => Settling::AlwaysWithinBand,
                Some(time) => Settling::Settled { time },
            }
        };
        ResponseAnalysis {
            metrics: ResponseMetrics {
                peak: self.peak.max(0.0),
                peak_time: self.peak_time,
                peak_value: self.peak_value,
                second_peak: self.second_peak,
                second_peak_time: self.second_peak_time,
                settling,
                band: self.band,
                final_value: y_end,
                t_end,
                extremum_count: self.extremum_count,
                status,
            },
            extrema: self.extrema,
        }
    }
}

impl StepSink for MetricsAccumulator {
    /// The part of [`Self::push_lazy`] that needs no polynomial: [`Fast::Locate`] if the step
    /// must go to [`StepSink::located`] (nothing is changed then), otherwise the step is done
    /// ([`Fast::Keep`]: and left pending).
    #[inline(always)]
    fn fast(&mut self, t0: f64, h: f64, start: StepEnd, end: StepEnd) -> Fast {
        let slope = f64::from(self.slope_sign);
        // d0, d1 > 0: y′ has the carried sign at the start (the end).
        let (d0, d1) = (start.dy * slope, end.dy * slope);
        if !(self.started && d0 > 0.0) {
            return Fast::Locate;
        }
        let inflects = start.ddy * end.ddy < 0.0;
        // y′ keeps its sign: y′ is monotone (no inflection), or unimodal with its largest
        // |y′| inside (y″ first drives y′ away from zero, then back, once), so its smallest
        // |y′| is at an end.
        let extremum = if d1 > 0.0 && (!inflects || start.ddy * slope > 0.0) {
            false
        } else if d1 < 0.0 && !inflects {
            let (lo, hi) = extremum_bounds(start, end, slope > 0.0);
            let within = lo.abs().max(hi.abs()) <= self.band && start.y.abs() <= self.band;
            let exits = end.y.abs() <= self.band && start.y.abs() > self.band;
            // Left unlocated when it cannot change the peaks and the band bookkeeping needs
            // no position either: |y| stays above the band at the end, never leaves it, or
            // leaves it for certain (pending).
            if self.extremum_matters(lo, hi) || !(end.y.abs() > self.band || within || exits) {
                return Fast::Locate;
            }
            self.extremum_count += 1;
            self.slope_sign = -self.slope_sign;
            true
        } else {
            return Fast::Locate;
        };
        let keep = self.band_lazy(t0, h, start, end, extremum);
        self.finish_step(t0, h, end);
        if keep { Fast::Keep } else { Fast::Done }
    }

    /// [`Self::push_lazy`] on a step where something must be located on the polynomial.
    #[inline(never)]
    fn located(
        &mut self,
        t0: f64,
        h: f64,
        start: StepEnd,
        end: StepEnd,
        poly: &dyn Fn() -> OutputSegment,
    ) -> bool {
        if !self.started {
            self.started = true;
            self.peak_candidate(t0, start.y);
            if start.y.abs() > self.band {
                self.set_outside(t0);
            }
        }
        let flips = |slope: i8, v: f64| slope != 0 && sign(v) == -slope;
        let inflects = start.ddy * end.ddy < 0.0;
        let needs_roots = inflects
            || self.slope_sign == 0
            || flips(self.slope_sign, start.dy)
            || flips(self.slope_sign, end.dy);
        let mut ext = [(0.0, 0.0); 2];
        let mut n_ext = 0;
        let boundary_flip = flips(self.slope_sign, start.dy);
        if needs_roots {
            let p = poly();
            // An inflection with y′ far from zero is no extremum: |y′(θ) − y′(0)| ≤ V on [0, 1]
            // with V = Σ_{j≥2} j|c_j| (in dy/dθ units), so |y′(0)| > V proves y′ keeps its sign.
            let y_prime_bounded_away = self.slope_sign != 0 && !boundary_flip && {
                let c = p.coeffs();
                let v: f64 = c
                    .iter()
                    .enumerate()
                    .skip(2)
                    .map(|(j, cj)| j as f64 * cj.abs())
                    .sum();
                start.dy.abs() > v
            };
            if !y_prime_bounded_away {
                self.locate_extrema(&p, t0, h, start, end, inflects, &mut ext, &mut n_ext);
            }
            self.band_pieces(t0, h, start, end, &ext[..n_ext], || p);
            self.finish_step(t0, h, end);
            return false;
        }
        let keep = self.band_lazy(t0, h, start, end, false);
        self.finish_step(t0, h, end);
        keep
    }
}

fn check_band(band: f64) -> Result<(), SolverError> {
    if band.is_finite() && band >= 0.0 {
        Ok(())
    } else {
        Err(SolverError::InvalidSetting {
            name: "band",
            value: band,
            reason: "must be finite and non-negative",
        })
    }
}

/// Metrics and extrema of the output y = c·x of any dense solution over its whole interval.
///
/// `status` is reported unchanged in the metrics (pass the integration's status).
pub fn analyse<const N: usize, T: DenseOutput<N> + ?Sized>(
    trajectory: &T,
    weights: &SVector<f64, N>,
    band: f64,
    status: IntegrationStatus,
) -> Result<ResponseAnalysis, SolverError> {
    check_band(band)?;
    if let Some(i) = crate::error::first_non_finite(weights) {
        return Err(SolverError::NonFiniteParameter {
            name: "output weights",
            value: weights[i],
        });
    }
    let mut acc = MetricsAccumulator::new(band, true);
    trajectory.visit_output_segments(weights, &mut |s| acc.push(s));
    Ok(acc.finish(status))
}

/// The output y = c·x and its derivative at the given times.
pub fn sample_output<const N: usize, T: DenseOutput<N> + ?Sized>(
    trajectory: &T,
    weights: &SVector<f64, N>,
    times: &[f64],
) -> Result<Vec<(f64, f64, f64)>, SolverError> {
    times
        .iter()
        .map(|&t| {
            let x = trajectory.state(t)?;
            let dx = trajectory.derivative(t)?;
            Ok((t, weights.dot(&x), weights.dot(&dx)))
        })
        .collect()
}

/// How to compute a response.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Method {
    /// Exact propagation e^{At} (linear models only).
    Exact(ExactSettings),
    /// Adaptive Dormand–Prince 5(4).
    Dp5(Dp5Settings),
    /// Fixed-step RK4.
    Rk4(Rk4Settings),
}

impl Default for Method {
    /// Exact propagation with default settings.
    fn default() -> Self {
        Self::Exact(ExactSettings::default())
    }
}

/// The metrics of the response of x′ = A x: exact path, the optimisers' hot call.
///
/// Builds the propagator (balancing, grid, Φ) once, then streams the steps through the metrics
/// without storing them; allocates only inside the one-off matrix exponential.
pub fn evaluate_response_exact<const N: usize>(
    a: &nalgebra::SMatrix<f64, N, N>,
    spec: &ResponseSpec<N>,
    settings: &ExactSettings,
) -> Result<ResponseMetrics, SolverError> {
    spec.validate()?;
    let prop = ExactPropagator::new(a, spec.window, settings)?;
    evaluate_output_exact(&prop, &spec.x0, &spec.output, spec.band)
}

/// The metrics of one output from a prebuilt propagator (its window is the window), so that
/// several outputs (ψ, v₁, Λ) or initial states share one balancing and one Φ.
pub fn evaluate_output_exact<const N: usize>(
    prop: &ExactPropagator<N>,
    x0: &SVector<f64, N>,
    output: &SVector<f64, N>,
    band: f64,
) -> Result<ResponseMetrics, SolverError> {
    check_band(band)?;
    let mut acc = MetricsAccumulator::new(band, false);
    let kept = prop.run_output_lazy(x0, output, &mut acc)?;
    Ok(acc.finish_kept(IntegrationStatus::Completed, kept).metrics)
}

/// The metrics of the response of any ODE model by DP5 or RK4 (streamed, nothing stored).
/// [`Method::Exact`] gives [`SolverError::ExactNeedsLinearModel`]; use [`evaluate_response`].
pub fn evaluate_response_ode<const N: usize, M: OdeModel<N> + ?Sized>(
    model: &M,
    spec: &ResponseSpec<N>,
    method: &Method,
) -> Result<ResponseMetrics, SolverError> {
    spec.validate()?;
    let mut acc = MetricsAccumulator::new(spec.band, false);
    let w = spec.output;
    let (status, _) = match method {
        Method::Exact(_) => return Err(SolverError::ExactNeedsLinearModel),
        Method::Dp5(s) => run_dp5(model, 0.0, &spec.x0, spec.window, s, |seg| {
            acc.push(&seg.output(&w))
        })?,
        Method::Rk4(s) => run_rk4(model, 0.0, &spec.x0, spec.window, s, |seg| {
            acc.push(&seg.output(&w))
        })?,
    };
    Ok(acc.finish(status).metrics)
}

/// The metrics of the response of a linear model by any method: one call, all metrics.
pub fn evaluate_response<const N: usize, M: LinearModel<N> + ?Sized>(
    model: &M,
    spec: &ResponseSpec<N>,
    method: &Method,
) -> Result<ResponseMetrics, SolverError> {
    match method {
        Method::Exact(s) => evaluate_response_exact(&model.state_matrix(), spec, s),
        _ => evaluate_response_ode(model, spec, method),
    }
}
