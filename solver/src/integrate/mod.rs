//! Time integrators for any [`OdeModel`](crate::OdeModel): adaptive Dormand–Prince 5(4)
//! ([`dopri5`]) and classical fixed-step Runge–Kutta 4 ([`rk4`]).
//!
//! Both produce a [`Trajectory`]: one [`Segment`] per accepted step, each a polynomial in the
//! step's normalised time θ = (t − t₀)/h whose coefficients are state vectors,
//! x(t₀ + θh) ≈ Σⱼ cⱼ θʲ (degree ≤ 4). The trajectory can therefore be evaluated, with its time
//! derivative x′(t) = Σⱼ j cⱼ θʲ⁻¹ / h, at any t it covers, and the response metrics find events
//! as roots of these polynomials instead of sampling.
//!
//! The stepping loops work on `SVector<f64, N>` on the stack and allocate nothing per step; the
//! streaming entry points ([`dopri5::run_dp5`], [`rk4::run_rk4`]) hand each step to a callback,
//! so a caller that only needs metrics never stores the trajectory.

pub mod dopri5;
pub mod rk4;

use nalgebra::SVector;

use crate::error::SolverError;
use crate::poly::{MAX_COEFFS, OutputSegment};

pub use dopri5::{Dp5Settings, Dp5SettingsBuilder, integrate_dp5, integrate_dp5_fixed, run_dp5};
pub use rk4::{Rk4Settings, integrate_rk4, run_rk4};

/// Number of polynomial coefficients per step of a [`Segment`] (degree 4 + 1).
pub const SEGMENT_COEFFS: usize = 5;

/// The dense solution on one step [t₀, t₀ + h]: x(t₀ + θh) = Σⱼ `coeffs[j]` θʲ, θ ∈ [0, 1].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Segment<const N: usize> {
    /// Start of the step, s.
    pub t0: f64,
    /// Length of the step, s.
    pub h: f64,
    /// Monomial coefficients in θ (state vectors).
    pub coeffs: [SVector<f64, N>; SEGMENT_COEFFS],
}

impl<const N: usize> Segment<N> {
    /// End of the step, s.
    pub fn t1(&self) -> f64 {
        self.t0 + self.h
    }

    /// The state at time `t` (extrapolates outside the step).
    pub fn state(&self, t: f64) -> SVector<f64, N> {
        let theta = (t - self.t0) / self.h;
        let mut acc = self.coeffs[SEGMENT_COEFFS - 1];
        for j in (0..SEGMENT_COEFFS - 1).rev() {
            acc = acc * theta + self.coeffs[j];
        }
        acc
    }

    /// The time derivative of the dense solution at time `t`.
    pub fn derivative(&self, t: f64) -> SVector<f64, N> {
        let theta = (t - self.t0) / self.h;
        let mut acc = self.coeffs[SEGMENT_COEFFS - 1] * (SEGMENT_COEFFS - 1) as f64;
        for j in (1..SEGMENT_COEFFS - 1).rev() {
            acc = acc * theta + self.coeffs[j] * j as f64;
        }
        acc / self.h
    }

    /// The output y = c·x on this step as a scalar polynomial in θ.
    pub fn output(&self, weights: &SVector<f64, N>) -> OutputSegment {
        let mut c = [0.0; MAX_COEFFS];
        for (cj, v) in c.iter_mut().zip(self.coeffs.iter()) {
            *cj = weights.dot(v);
        }
        OutputSegment::from_array(self.t0, self.h, c, SEGMENT_COEFFS)
    }
}

/// How an integration ended. Every variant but `Completed` means the run stopped early: the
/// trajectory (and any metrics computed from it) covers [t₀, `t_reached`] only and must not be
/// presented as a complete result.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum IntegrationStatus {
    /// The end time was reached.
    Completed,
    /// The step budget ran out first; the trajectory ends at `t_reached`.
    MaxStepsReached {
        /// The time reached, s.
        t_reached: f64,
    },
    /// The step needed fell below the resolution of the time itself (a finite-time blow-up
    /// or an extremely stiff model); the trajectory ends at `t_reached`.
    StepSizeUnderflow {
        /// The time reached, s.
        t_reached: f64,
        /// The step that was too small, s.
        step: f64,
    },
    /// The response grows without bound: a state component passed [`DIVERGENCE_BOUND`] times
    /// the initial scale (the model is unstable); the trajectory ends at `t_reached`.
    Diverged {
        /// The time reached, s.
        t_reached: f64,
        /// The component that grew.
        index: usize,
        /// Its value there.
        value: f64,
    },
}

/// Growth factor at which a response counts as diverged: ‖x‖∞ > 10¹⁰⁰ · max(‖x₀‖∞, 1).
/// No bounded response of a physical model comes near it, and it stays far enough below the
/// f64 overflow (10³⁰⁸) that one more step cannot overflow before it is detected.
pub const DIVERGENCE_BOUND: f64 = 1e100;

impl IntegrationStatus {
    /// True if the end time was reached.
    pub fn is_complete(&self) -> bool {
        matches!(self, Self::Completed)
    }

    /// The time reached if the run stopped early.
    pub fn stopped_at(&self) -> Option<f64> {
        match *self {
            Self::Completed => None,
            Self::MaxStepsReached { t_reached }
            | Self::StepSizeUnderflow { t_reached, .. }
            | Self::Diverged { t_reached, .. } => Some(t_reached),
        }
    }
}

impl std::fmt::Display for IntegrationStatus {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match *self {
            Self::Completed => write!(f, "completed"),
            Self::MaxStepsReached { t_reached } => write!(
                f,
                "stopped early at t = {t_reached:.4e} s: the step budget ran out (partial result)"
            ),
            Self::StepSizeUnderflow { t_reached, step } => write!(
                f,
                "stopped early at t = {t_reached:.4e} s: the step size underflowed ({step:e} s); \
                 the model is too stiff or blows up (partial result)"
            ),
            Self::Diverged {
                t_reached, value, ..
            } => write!(
                f,
                "stopped early at t = {t_reached:.4e} s: the response grows without bound \
                 (a state reached {value:e}); the model is unstable (partial result)"
            ),
        }
    }
}

/// The divergence status if `y` has grown past [`DIVERGENCE_BOUND`] · max(‖x₀‖∞, 1).
pub(crate) fn divergence<const N: usize>(
    t: f64,
    y: &SVector<f64, N>,
    x0: &SVector<f64, N>,
) -> Option<IntegrationStatus> {
    let limit = DIVERGENCE_BOUND * x0.amax().max(1.0);
    y.iter()
        .position(|v| v.abs() > limit)
        .map(|index| IntegrationStatus::Diverged {
            t_reached: t,
            index,
            value: y[index],
        })
}

/// Work counters of an integration.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct IntegrationStats {
    /// Accepted steps.
    pub accepted_steps: usize,
    /// Rejected steps (adaptive methods only).
    pub rejected_steps: usize,
    /// Right-hand-side evaluations.
    pub rhs_evaluations: usize,
}

/// A solution that can be evaluated at any time it covers, with its time derivative.
pub trait DenseOutput<const N: usize> {
    /// First time covered, s.
    fn t_start(&self) -> f64;

    /// Last time covered, s.
    fn t_end(&self) -> f64;

    /// The state x(t); an error if `t` is outside [t_start, t_end] or not finite.
    fn state(&self, t: f64) -> Result<SVector<f64, N>, SolverError>;

    /// The time derivative x′(t) of the dense solution; same domain as [`Self::state`].
    fn derivative(&self, t: f64) -> Result<SVector<f64, N>, SolverError>;

    /// Calls `visit` with the output y = c·x of every step, in time order.
    fn visit_output_segments(
        &self,
        weights: &SVector<f64, N>,
        visit: &mut dyn FnMut(&OutputSegment),
    );

    /// The states at the given times.
    fn sample(&self, times: &[f64]) -> Result<Vec<SVector<f64, N>>, SolverError> {
        times.iter().map(|&t| self.state(t)).collect()
    }

    /// `n ≥ 2` equally spaced times from t_start to t_end with the states there (for CSV and
    /// plots); `n < 2` gives the two end points.
    fn sample_uniform(&self, n: usize) -> Vec<(f64, SVector<f64, N>)> {
        let n = n.max(2);
        let (a, b) = (self.t_start(), self.t_end());
        (0..n)
            .filter_map(|i| {
                let t = if i + 1 == n {
                    b
                } else {
                    a + (b - a) * i as f64 / (n - 1) as f64
                };
                self.state(t).ok().map(|x| (t, x))
            })
            .collect()
    }
}

/// Checks that `t` is finite and inside [start, end].
pub(crate) fn check_time(t: f64, start: f64, end: f64) -> Result<(), SolverError> {
    if t.is_finite() && t >= start && t <= end {
        Ok(())
    } else {
        Err(SolverError::TimeOutOfRange { t, start, end })
    }
}

/// The dense solution of an integration: its steps, how it ended and what it cost.
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory<const N: usize> {
    t_start: f64,
    x_start: SVector<f64, N>,
    segments: Vec<Segment<N>>,
    status: IntegrationStatus,
    stats: IntegrationStats,
}

impl<const N: usize> Trajectory<N> {
    pub(crate) fn new(
        t_start: f64,
        x_start: SVector<f64, N>,
        segments: Vec<Segment<N>>,
        status: IntegrationStatus,
        stats: IntegrationStats,
    ) -> Self {
        Self {
            t_start,
            x_start,
            segments,
            status,
            stats,
        }
    }

    /// The steps, in time order.
    pub fn segments(&self) -> &[Segment<N>] {
        &self.segments
    }

    /// How the integration ended.
    pub fn status(&self) -> IntegrationStatus {
        self.status
    }

    /// What the integration cost.
    pub fn stats(&self) -> IntegrationStats {
        self.stats
    }

    /// The state at the end of the trajectory.
    pub fn final_state(&self) -> SVector<f64, N> {
        match self.segments.last() {
            Some(s) => s.state(s.t1()),
            None => self.x_start,
        }
    }

    /// The step containing `t` (the later one at a step boundary).
    fn segment_at(&self, t: f64) -> Result<&Segment<N>, SolverError> {
        check_time(t, self.t_start, self.t_end())?;
        let i = self.segments.partition_point(|s| s.t0 <= t);
        // i ≥ 1 because segments[0].t0 = t_start ≤ t; clamp to the last step at t_end.
        Ok(&self.segments[i.saturating_sub(1).min(self.segments.len() - 1)])
    }
}

impl<const N: usize> DenseOutput<N> for Trajectory<N> {
    fn t_start(&self) -> f64 {
        self.t_start
    }

    fn t_end(&self) -> f64 {
        self.segments.last().map_or(self.t_start, |s| s.t1())
    }

    fn state(&self, t: f64) -> Result<SVector<f64, N>, SolverError> {
        if self.segments.is_empty() {
            check_time(t, self.t_start, self.t_start)?;
            return Ok(self.x_start);
        }
        Ok(self.segment_at(t)?.state(t))
    }

    fn derivative(&self, t: f64) -> Result<SVector<f64, N>, SolverError> {
        if self.segments.is_empty() {
            // No step was taken: nothing is known about x′.
            return Err(SolverError::TimeOutOfRange {
                t,
                start: self.t_start,
                end: self.t_start,
            });
        }
        Ok(self.segment_at(t)?.derivative(t))
    }

    fn visit_output_segments(
        &self,
        weights: &SVector<f64, N>,
        visit: &mut dyn FnMut(&OutputSegment),
    ) {
        for s in &self.segments {
            visit(&s.output(weights));
        }
    }
}

/// Evaluates f(t, x) and checks the result is finite.
#[inline]
pub(crate) fn eval_rhs<const N: usize, M: crate::OdeModel<N> + ?Sized>(
    model: &M,
    t: f64,
    x: &SVector<f64, N>,
    dx: &mut SVector<f64, N>,
    stats: &mut IntegrationStats,
) -> Result<(), SolverError> {
    model.rhs(t, x, dx);
    stats.rhs_evaluations += 1;
    match crate::error::first_non_finite(dx) {
        Some(index) => Err(SolverError::NonFiniteDerivative { t, index }),
        None => Ok(()),
    }
}
