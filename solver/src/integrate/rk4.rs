//! Classical fixed-step Runge–Kutta 4 with cubic Hermite dense output.
//!
//! ## The method
//! k₁ = f(t, x), k₂ = f(t + h/2, x + h k₁/2), k₃ = f(t + h/2, x + h k₂/2), k₄ = f(t + h, x + h k₃),
//! x₁ = x + h (k₁ + 2k₂ + 2k₃ + k₄)/6: global error O(h⁴).
//!
//! The interval is split into n = ⌈(t_end − t₀)/step⌉ equal steps (so the grid ends exactly at
//! t_end and the step used is at most the one requested).
//!
//! ## Dense output
//! On each step the cubic Hermite interpolant through (x₀, f₀) and (x₁, f₁), with f₁ = f(t₁, x₁)
//! the next step's k₁ (so it costs nothing extra):
//! x(t₀ + θh) = x₀ + θ h f₀ + θ² (3Δ − h(2f₀ + f₁)) + θ³ (h(f₀ + f₁) − 2Δ),  Δ = x₁ − x₀.
//! Its error is O(h⁴) like the method's, and it is C¹ across steps.

use nalgebra::SVector;

use super::dopri5::{check_problem, uniform_steps};
use super::{IntegrationStats, IntegrationStatus, Segment, Trajectory, eval_rhs};
use crate::OdeModel;
use crate::error::{SolverError, first_non_finite};

/// Settings of the fixed-step RK4 integrator.
///
/// Default: `step` = 1e-4 s (5000 steps over the paper's 0.5 s window).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rk4Settings {
    step: f64,
}

impl Default for Rk4Settings {
    fn default() -> Self {
        Self { step: 1e-4 }
    }
}

impl Rk4Settings {
    /// Settings with the given (largest) step, validated: finite and positive.
    pub fn with_step(step: f64) -> Result<Self, SolverError> {
        let s = Self { step };
        s.validate()?;
        Ok(s)
    }

    /// The requested step, s.
    pub fn step(&self) -> f64 {
        self.step
    }

    /// Checks the step.
    pub fn validate(&self) -> Result<(), SolverError> {
        if self.step.is_finite() && self.step > 0.0 {
            Ok(())
        } else {
            Err(SolverError::InvalidSetting {
                name: "step",
                value: self.step,
                reason: "must be finite and positive",
            })
        }
    }
}

/// Integrates x′ = f(t, x) from (t0, x0) to t_end with RK4, handing each step to `on_step` as a
/// dense [`Segment`]. Allocates nothing. Errors with [`SolverError::WindowTooShort`] if the
/// interval is shorter than one step.
pub fn run_rk4<const N: usize, M, F>(
    model: &M,
    t0: f64,
    x0: &SVector<f64, N>,
    t_end: f64,
    settings: &Rk4Settings,
    mut on_step: F,
) -> Result<(IntegrationStatus, IntegrationStats), SolverError>
where
    M: OdeModel<N> + ?Sized,
    F: FnMut(&Segment<N>),
{
    settings.validate()?;
    check_problem(t0, x0, t_end)?;
    let n = uniform_steps(t_end - t0, settings.step)?;
    let h = (t_end - t0) / n as f64;
    let mut stats = IntegrationStats::default();
    let mut y = *x0;
    let mut k1 = SVector::<f64, N>::zeros();
    let mut k2 = SVector::<f64, N>::zeros();
    let mut k3 = SVector::<f64, N>::zeros();
    let mut k4 = SVector::<f64, N>::zeros();
    let mut f1 = SVector::<f64, N>::zeros();
    eval_rhs(model, t0, &y, &mut k1, &mut stats)?;
    for i in 0..n {
        let t = t0 + i as f64 * h;
        let t_next = if i + 1 == n {
            t_end
        } else {
            t0 + (i + 1) as f64 * h
        };
        eval_rhs(
            model,
            t + 0.5 * h,
            &(y + k1 * (0.5 * h)),
            &mut k2,
            &mut stats,
        )?;
        eval_rhs(
            model,
            t + 0.5 * h,
            &(y + k2 * (0.5 * h)),
            &mut k3,
            &mut stats,
        )?;
        eval_rhs(model, t + h, &(y + k3 * h), &mut k4, &mut stats)?;
        let y1 = y + (k1 + (k2 + k3) * 2.0 + k4) * (h / 6.0);
        if let Some(index) = first_non_finite(&y1) {
            return Err(SolverError::NonFiniteState { t: t_next, index });
        }
        eval_rhs(model, t_next, &y1, &mut f1, &mut stats)?;
        let delta = y1 - y;
        let seg = Segment {
            t0: t,
            h,
            coeffs: [
                y,
                k1 * h,
                delta * 3.0 - (k1 * 2.0 + f1) * h,
                (k1 + f1) * h - delta * 2.0,
                SVector::zeros(),
            ],
        };
        stats.accepted_steps += 1;
        on_step(&seg);
        y = y1;
        k1 = f1;
        if let Some(status) = super::divergence(t_next, &y, x0) {
            return Ok((status, stats));
        }
    }
    Ok((IntegrationStatus::Completed, stats))
}

/// Integrates with RK4 and returns the dense [`Trajectory`].
pub fn integrate_rk4<const N: usize, M: OdeModel<N> + ?Sized>(
    model: &M,
    t0: f64,
    x0: &SVector<f64, N>,
    t_end: f64,
    settings: &Rk4Settings,
) -> Result<Trajectory<N>, SolverError> {
    let mut segments = Vec::new();
    let (status, stats) = run_rk4(model, t0, x0, t_end, settings, |s| segments.push(*s))?;
    Ok(Trajectory::new(t0, *x0, segments, status, stats))
}
