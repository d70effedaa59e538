//! Adaptive Dormand–Prince 5(4) with PI step-size control and dense output.
//!
//! ## The method
//! The explicit seven-stage pair of Dormand and Prince (1980), in the FSAL form of Hairer,
//! Nørsett and Wanner, *Solving ODEs I*, §II.4–II.6 (code DOPRI5): the 5th-order solution is
//! propagated (local extrapolation) and the embedded 4th-order one only estimates the error.
//! The local error estimate is measured in the mixed norm
//!
//! err = √( (1/N) Σᵢ (ĥeᵢ / skᵢ)² ),   skᵢ = atol + rtol · max(|xᵢ(t)|, |xᵢ(t + h)|),
//!
//! and a step is accepted when err ≤ 1.
//!
//! ## Step-size control
//! The PI controller of Gustafsson as used in DOPRI5:
//! h_new = h · clamp( safety · err^(−(1/5 − 0.75 β)) · err_prev^β, 1/fac_max … 1/fac_min )
//! with β = 0.04 by default (the stabilising integral term), safety 0.9, fac_min 0.2,
//! fac_max 10; after a rejection the step may not grow. The first step is Hairer's estimate
//! from ‖f(t₀, x₀)‖ and a second-derivative probe unless set explicitly.
//!
//! ## Dense output
//! The standard 4th-order continuous extension of DOPRI5 (Hairer's `contd5`, coefficients d₁…d₇
//! of Shampine 1986):
//! x(t₀ + θh) = x₀ + θ(r₂ + (1−θ)(r₃ + θ(r₄ + (1−θ) r₅))), with r₂ = x₁ − x₀, r₃ = h k₁ − r₂,
//! r₄ = r₂ − h k₇ − r₃, r₅ = h Σ dᵢ kᵢ. It is stored in monomial form (see [`Segment`]); its
//! derivative equals k₁ at θ = 0 and k₇ = f(t₁, x₁) at θ = 1, so the interpolant is C¹ across steps.
//!
//! ## Defaults
//! rtol = 10⁻⁶, atol = 10⁻⁹ (suitable for states of order 10⁻²…1 such as the gear's angles in
//! rad), at most 100 000 steps, no maximum step.

use nalgebra::SVector;

use super::{IntegrationStats, IntegrationStatus, SEGMENT_COEFFS, Segment, Trajectory, eval_rhs};
use crate::OdeModel;
use crate::error::{SolverError, check_finite, check_initial_state, first_non_finite};

// Butcher tableau of Dormand–Prince 5(4).
const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const A71: f64 = 35.0 / 384.0;
const A73: f64 = 500.0 / 1113.0;
const A74: f64 = 125.0 / 192.0;
const A75: f64 = -2187.0 / 6784.0;
const A76: f64 = 11.0 / 84.0;
// Error coefficients: 5th-order minus embedded 4th-order weights.
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;
// Dense-output coefficients (Shampine 1986, as in DOPRI5).
const D1: f64 = -12715105075.0 / 11282082432.0;
const D3: f64 = 87487479700.0 / 32700410799.0;
const D4: f64 = -10690763975.0 / 1880347072.0;
const D5: f64 = 701980252875.0 / 199316789632.0;
const D6: f64 = -1453857185.0 / 822651844.0;
const D7: f64 = 69997945.0 / 29380423.0;

/// Settings of the adaptive DP5 integrator; build them with [`Dp5Settings::builder`].
///
/// Defaults: `rtol` 1e-6, `atol` 1e-9, `max_steps` 100 000, `initial_step` automatic,
/// `max_step` unbounded, `safety` 0.9, `beta` 0.04, `fac_min` 0.2, `fac_max` 10.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dp5Settings {
    rtol: f64,
    atol: f64,
    max_steps: usize,
    initial_step: Option<f64>,
    max_step: f64,
    safety: f64,
    beta: f64,
    fac_min: f64,
    fac_max: f64,
}

impl Default for Dp5Settings {
    fn default() -> Self {
        Self {
            rtol: 1e-6,
            atol: 1e-9,
            max_steps: 100_000,
            initial_step: None,
            max_step: f64::INFINITY,
            safety: 0.9,
            beta: 0.04,
            fac_min: 0.2,
            fac_max: 10.0,
        }
    }
}

impl Dp5Settings {
    /// A builder starting from the defaults.
    pub fn builder() -> Dp5SettingsBuilder {
        Dp5SettingsBuilder {
            settings: Self::default(),
        }
    }

    /// Shorthand for the defaults with the given tolerances, validated.
    pub fn with_tolerances(rtol: f64, atol: f64) -> Result<Self, SolverError> {
        Self::builder().rtol(rtol).atol(atol).build()
    }

    /// Relative tolerance.
    pub fn rtol(&self) -> f64 {
        self.rtol
    }
    /// Absolute tolerance.
    pub fn atol(&self) -> f64 {
        self.atol
    }
    /// Step budget (accepted + rejected).
    pub fn max_steps(&self) -> usize {
        self.max_steps
    }
    /// First step, if set.
    pub fn initial_step(&self) -> Option<f64> {
        self.initial_step
    }
    /// Largest step allowed.
    pub fn max_step(&self) -> f64 {
        self.max_step
    }

    /// Checks every field (the builder calls this; so does every integration).
    pub fn validate(&self) -> Result<(), SolverError> {
        // Below ~100 ulps the error estimate is round-off and the controller cannot meet it.
        if !(self.rtol.is_finite() && self.rtol >= 100.0 * f64::EPSILON) {
            return Err(SolverError::InvalidTolerance {
                name: "rtol",
                value: self.rtol,
                reason: "must be finite and at least 100 machine epsilons (2.2e-14)",
            });
        }
        // atol > 0 keeps the weights positive for states that start at exactly zero.
        if !(self.atol.is_finite() && self.atol > 0.0) {
            return Err(SolverError::InvalidTolerance {
                name: "atol",
                value: self.atol,
                reason: "must be finite and positive",
            });
        }
        if self.max_steps == 0 {
            return Err(SolverError::InvalidSetting {
                name: "max_steps",
                value: 0.0,
                reason: "must be at least 1",
            });
        }
        if let Some(h) = self.initial_step
            && !(h.is_finite() && h > 0.0)
        {
            return Err(SolverError::InvalidSetting {
                name: "initial_step",
                value: h,
                reason: "must be finite and positive",
            });
        }
        if self.max_step.is_nan() || self.max_step <= 0.0 {
            return Err(SolverError::InvalidSetting {
                name: "max_step",
                value: self.max_step,
                reason: "must be positive (infinity allowed)",
            });
        }
        if !(self.safety > 0.0 && self.safety < 1.0) {
            return Err(SolverError::InvalidSetting {
                name: "safety",
                value: self.safety,
                reason: "must be in (0, 1)",
            });
        }
        if !(self.beta >= 0.0 && self.beta <= 0.1) {
            return Err(SolverError::InvalidSetting {
                name: "beta",
                value: self.beta,
                reason: "must be in [0, 0.1]",
            });
        }
        if !(self.fac_min > 0.0 && self.fac_min < 1.0) {
            return Err(SolverError::InvalidSetting {
                name: "fac_min",
                value: self.fac_min,
                reason: "must be in (0, 1)",
            });
        }
        if !(self.fac_max > 1.0 && self.fac_max.is_finite()) {
            return Err(SolverError::InvalidSetting {
                name: "fac_max",
                value: self.fac_max,
                reason: "must be finite and greater than 1",
            });
        }
        Ok(())
    }
}

/// Builder of [`Dp5Settings`]; [`Dp5SettingsBuilder::build`] validates.
#[derive(Debug, Clone, Copy)]
pub struct Dp5SettingsBuilder {
    settings: Dp5Settings,
}

impl Dp5SettingsBuilder {
    /// Relative tolerance (default 1e-6).
    pub fn rtol(mut self, v: f64) -> Self {
        self.settings.rtol = v;
        self
    }
    /// Absolute tolerance (default 1e-9).
    pub fn atol(mut self, v: f64) -> Self {
        self.settings.atol = v;
        self
    }
    /// Step budget, accepted plus rejected (default 100 000).
    pub fn max_steps(mut self, v: usize) -> Self {
        self.settings.max_steps = v;
        self
    }
    /// First step size (default: Hairer's automatic estimate).
    pub fn initial_step(mut self, v: f64) -> Self {
        self.settings.initial_step = Some(v);
        self
    }
    /// Largest step size (default unbounded).
    pub fn max_step(mut self, v: f64) -> Self {
        self.settings.max_step = v;
        self
    }
    /// Safety factor of the controller (default 0.9).
    pub fn safety(mut self, v: f64) -> Self {
        self.settings.safety = v;
        self
    }
    /// PI stabilisation exponent β (default 0.04; 0 gives the plain I controller).
    pub fn beta(mut self, v: f64) -> Self {
        self.settings.beta = v;
        self
    }
    /// Smallest step ratio h_new/h (default 0.2).
    pub fn fac_min(mut self, v: f64) -> Self {
        self.settings.fac_min = v;
        self
    }
    /// Largest step ratio h_new/h (default 10).
    pub fn fac_max(mut self, v: f64) -> Self {
        self.settings.fac_max = v;
        self
    }
    /// Validates and returns the settings.
    pub fn build(self) -> Result<Dp5Settings, SolverError> {
        self.settings.validate()?;
        Ok(self.settings)
    }
}

/// The stages of one attempted step.
struct Attempt<const N: usize> {
    y1: SVector<f64, N>,
    k3: SVector<f64, N>,
    k4: SVector<f64, N>,
    k5: SVector<f64, N>,
    k6: SVector<f64, N>,
    k7: SVector<f64, N>,
}

/// Whether a non-finite value met inside a step is an overflow of a too-large step (retry
/// with a smaller one) rather than a fault of the model: the stage state had already left the
/// range of any bounded response, or was itself non-finite.
fn is_overflow(e: &SolverError, stage_state_amax: f64) -> bool {
    match e {
        SolverError::NonFiniteState { .. } => true,
        SolverError::NonFiniteDerivative { .. } => {
            !stage_state_amax.is_finite() || stage_state_amax > super::DIVERGENCE_BOUND
        }
        _ => false,
    }
}

/// One DP5 step from (t, y) with k1 = f(t, y); returns the stages and the 5th-order solution.
#[inline]
fn attempt<const N: usize, M: OdeModel<N> + ?Sized>(
    model: &M,
    t: f64,
    y: &SVector<f64, N>,
    k1: &SVector<f64, N>,
    h: f64,
    stats: &mut IntegrationStats,
) -> Result<Attempt<N>, SolverError> {
    let mut amax = 0.0f64;
    attempt_stages(model, t, y, k1, h, stats, &mut amax).map_err(|e| {
        if is_overflow(&e, amax) {
            // Marked so that the adaptive loop retries with a smaller step.
            SolverError::NonFiniteState {
                t: t + h,
                index: match e {
                    SolverError::NonFiniteState { index, .. }
                    | SolverError::NonFiniteDerivative { index, .. } => index,
                    _ => 0,
                },
            }
        } else {
            e
        }
    })
}

/// ‖ys‖∞, or ∞ if a component is not finite.
fn stage_scale<const N: usize>(ys: &SVector<f64, N>) -> f64 {
    if first_non_finite(ys).is_some() {
        f64::INFINITY
    } else {
        ys.amax()
    }
}

#[inline]
fn attempt_stages<const N: usize, M: OdeModel<N> + ?Sized>(
    model: &M,
    t: f64,
    y: &SVector<f64, N>,
    k1: &SVector<f64, N>,
    h: f64,
    stats: &mut IntegrationStats,
    amax: &mut f64,
) -> Result<Attempt<N>, SolverError> {
    let mut k2 = SVector::<f64, N>::zeros();
    let mut k3 = SVector::<f64, N>::zeros();
    let mut k4 = SVector::<f64, N>::zeros();
    let mut k5 = SVector::<f64, N>::zeros();
    let mut k6 = SVector::<f64, N>::zeros();
    let mut k7 = SVector::<f64, N>::zeros();
    let ys = y + k1 * (h * A21);
    *amax = stage_scale(&ys);
    eval_rhs(model, t + C2 * h, &ys, &mut k2, stats)?;
    let ys = y + (k1 * A31 + k2 * A32) * h;
    *amax = amax.max(stage_scale(&ys));
    eval_rhs(model, t + C3 * h, &ys, &mut k3, stats)?;
    let ys = y + (k1 * A41 + k2 * A42 + k3 * A43) * h;
    *amax = amax.max(stage_scale(&ys));
    eval_rhs(model, t + C4 * h, &ys, &mut k4, stats)?;
    let ys = y + (k1 * A51 + k2 * A52 + k3 * A53 + k4 * A54) * h;
    *amax = amax.max(stage_scale(&ys));
    eval_rhs(model, t + C5 * h, &ys, &mut k5, stats)?;
    let ys = y + (k1 * A61 + k2 * A62 + k3 * A63 + k4 * A64 + k5 * A65) * h;
    *amax = amax.max(stage_scale(&ys));
    eval_rhs(model, t + h, &ys, &mut k6, stats)?;
    let y1 = y + (k1 * A71 + k3 * A73 + k4 * A74 + k5 * A75 + k6 * A76) * h;
    if let Some(index) = first_non_finite(&y1) {
        return Err(SolverError::NonFiniteState { t: t + h, index });
    }
    eval_rhs(model, t + h, &y1, &mut k7, stats)?;
    Ok(Attempt {
        y1,
        k3,
        k4,
        k5,
        k6,
        k7,
    })
}

/// The dense-output segment of an accepted step, in monomial form.
#[inline]
fn dense_segment<const N: usize>(
    t: f64,
    h: f64,
    y: &SVector<f64, N>,
    k1: &SVector<f64, N>,
    s: &Attempt<N>,
) -> Segment<N> {
    let r2 = s.y1 - y;
    let r3 = k1 * h - r2;
    let r4 = r2 - s.k7 * h - r3;
    let r5 = (k1 * D1 + s.k3 * D3 + s.k4 * D4 + s.k5 * D5 + s.k6 * D6 + s.k7 * D7) * h;
    // x0 + θ r2 + θ(1−θ) r3 + θ²(1−θ) r4 + θ²(1−θ)² r5 expanded in powers of θ.
    let coeffs: [SVector<f64, N>; SEGMENT_COEFFS] = [*y, r2 + r3, r4 + r5 - r3, -r4 - r5 * 2.0, r5];
    Segment { t0: t, h, coeffs }
}

/// The weighted RMS norm of the error estimate.
#[inline]
fn error_norm<const N: usize>(
    h: f64,
    y: &SVector<f64, N>,
    k1: &SVector<f64, N>,
    s: &Attempt<N>,
    rtol: f64,
    atol: f64,
) -> f64 {
    let e = (k1 * E1 + s.k3 * E3 + s.k4 * E4 + s.k5 * E5 + s.k6 * E6 + s.k7 * E7) * h;
    let mut sum = 0.0;
    for i in 0..N {
        let sk = atol + rtol * y[i].abs().max(s.y1[i].abs());
        let r = e[i] / sk;
        sum += r * r;
    }
    (sum / N.max(1) as f64).sqrt()
}

/// Hairer's estimate of a first step (DOPRI5 `hinit`, order 5).
fn initial_step<const N: usize, M: OdeModel<N> + ?Sized>(
    model: &M,
    t: f64,
    y: &SVector<f64, N>,
    f0: &SVector<f64, N>,
    settings: &Dp5Settings,
    stats: &mut IntegrationStats,
) -> Result<f64, SolverError> {
    let sk = y.map(|v| settings.atol + settings.rtol * v.abs());
    let dnf: f64 = f0.component_div(&sk).norm_squared();
    let dny: f64 = y.component_div(&sk).norm_squared();
    let mut h = if dnf <= 1e-10 || dny <= 1e-10 {
        1e-6
    } else {
        (dny / dnf).sqrt() * 0.01
    };
    h = h.min(settings.max_step);
    let y1 = y + f0 * h;
    let mut f1 = SVector::<f64, N>::zeros();
    eval_rhs(model, t + h, &y1, &mut f1, stats)?;
    let der2 = (f1 - f0).component_div(&sk).norm() / h;
    let der12 = der2.abs().max(dnf.sqrt());
    let h1 = if der12 <= 1e-15 {
        (h * 1e-3).max(1e-6)
    } else {
        (0.01 / der12).powf(1.0 / 5.0)
    };
    Ok((100.0 * h).min(h1).min(settings.max_step))
}

/// Checks the interval and the initial state shared by every integrator.
pub(crate) fn check_problem<const N: usize>(
    t0: f64,
    x0: &SVector<f64, N>,
    t_end: f64,
) -> Result<(), SolverError> {
    check_finite("t0", t0)?;
    check_finite("t_end", t_end)?;
    if t_end <= t0 {
        return Err(SolverError::InvalidRange {
            name: "integration interval [t0, t_end]",
            lo: t0,
            hi: t_end,
        });
    }
    check_initial_state(x0)
}

/// Integrates x′ = f(t, x) from (t0, x0) to t_end with adaptive DP5, handing every accepted step
/// to `on_step` as a dense [`Segment`], in time order. Allocates nothing.
///
/// Returns how the integration ended and its cost. It stops early, with a status rather than
/// an error, when the step budget runs out ([`IntegrationStatus::MaxStepsReached`]), the step
/// underflows ([`IntegrationStatus::StepSizeUnderflow`]) or the response grows without bound
/// ([`IntegrationStatus::Diverged`]); an overflow inside a step (a stage or the new state not
/// finite, or a non-finite derivative at a stage state beyond the divergence bound) only
/// rejects that step. A non-finite derivative at a moderate state is a fault of the model and
/// stays the error [`SolverError::NonFiniteDerivative`].
pub fn run_dp5<const N: usize, M, F>(
    model: &M,
    t0: f64,
    x0: &SVector<f64, N>,
    t_end: f64,
    settings: &Dp5Settings,
    mut on_step: F,
) -> Result<(IntegrationStatus, IntegrationStats), SolverError>
where
    M: OdeModel<N> + ?Sized,
    F: FnMut(&Segment<N>),
{
    settings.validate()?;
    check_problem(t0, x0, t_end)?;
    let mut stats = IntegrationStats::default();
    let mut t = t0;
    let mut y = *x0;
    let mut k1 = SVector::<f64, N>::zeros();
    eval_rhs(model, t, &y, &mut k1, &mut stats)?;

    let mut h = match settings.initial_step {
        Some(h) => h.min(settings.max_step),
        None => initial_step(model, t, &y, &k1, settings, &mut stats)?,
    };
    let expo = 0.2 - settings.beta * 0.75;
    let (inv_fac_min, inv_fac_max) = (1.0 / settings.fac_min, 1.0 / settings.fac_max);
    let mut err_old: f64 = 1e-4;
    let mut last_rejected = false;

    loop {
        if stats.accepted_steps + stats.rejected_steps >= settings.max_steps {
            return Ok((IntegrationStatus::MaxStepsReached { t_reached: t }, stats));
        }
        // Land exactly on t_end rather than leave a sliver of a step.
        let last = t + 1.01 * h >= t_end;
        if last {
            h = t_end - t;
        }
        if 0.1 * h <= t.abs() * f64::EPSILON || h < f64::MIN_POSITIVE {
            let status = IntegrationStatus::StepSizeUnderflow {
                t_reached: t,
                step: h,
            };
            return Ok((status, stats));
        }
        let s = match attempt(model, t, &y, &k1, h, &mut stats) {
            Ok(s) => s,
            // An overflow inside the step: the step was far too large; retry with the
            // smallest allowed ratio (bounded by the step budget and the underflow check).
            Err(SolverError::NonFiniteState { .. }) => {
                stats.rejected_steps += 1;
                last_rejected = true;
                h *= settings.fac_min;
                continue;
            }
            Err(e) => return Err(e),
        };
        let err = error_norm(h, &y, &k1, &s, settings.rtol, settings.atol);
        let fac11 = err.powf(expo);
        if err <= 1.0 {
            stats.accepted_steps += 1;
            on_step(&dense_segment(t, h, &y, &k1, &s));
            // PI controller: the err_old^β factor damps oscillations of the step size.
            let fac = (fac11 / err_old.powf(settings.beta) / settings.safety)
                .clamp(inv_fac_max, inv_fac_min);
            let mut h_new = h / fac;
            err_old = err.max(1e-4);
            t = if last { t_end } else { t + h };
            y = s.y1;
            k1 = s.k7;
            if let Some(status) = super::divergence(t, &y, x0) {
                return Ok((status, stats));
            }
            if last {
                return Ok((IntegrationStatus::Completed, stats));
            }
            if last_rejected {
                h_new = h_new.min(h);
            }
            last_rejected = false;
            h = h_new.min(settings.max_step);
        } else {
            stats.rejected_steps += 1;
            last_rejected = true;
            h /= (fac11 / settings.safety).min(inv_fac_min);
        }
    }
}

/// Integrates with adaptive DP5 and returns the dense [`Trajectory`].
pub fn integrate_dp5<const N: usize, M: OdeModel<N> + ?Sized>(
    model: &M,
    t0: f64,
    x0: &SVector<f64, N>,
    t_end: f64,
    settings: &Dp5Settings,
) -> Result<Trajectory<N>, SolverError> {
    let mut segments = Vec::new();
    let (status, stats) = run_dp5(model, t0, x0, t_end, settings, |s| segments.push(*s))?;
    Ok(Trajectory::new(t0, *x0, segments, status, stats))
}

/// The number of equal steps of at most `step` that cover `span`, validated.
pub(crate) fn uniform_steps(span: f64, step: f64) -> Result<usize, SolverError> {
    if !(step.is_finite() && step > 0.0) {
        return Err(SolverError::InvalidSetting {
            name: "step",
            value: step,
            reason: "must be finite and positive",
        });
    }
    if span < step {
        return Err(SolverError::WindowTooShort { window: span, step });
    }
    // A step that divides the span up to round-off counts as dividing it.
    let n = (span / step * (1.0 - 1e-12)).ceil();
    if n > 1e9 {
        return Err(SolverError::InvalidSetting {
            name: "step",
            value: step,
            reason: "needs more than 10^9 steps for this interval",
        });
    }
    Ok(n.max(1.0) as usize)
}

/// DP5 without step control: equal steps h = (t_end − t0)/n with n = ⌈(t_end − t0)/step⌉, each
/// the 5th-order solution with dense output. For convergence studies and as a cross-check.
pub fn integrate_dp5_fixed<const N: usize, M: OdeModel<N> + ?Sized>(
    model: &M,
    t0: f64,
    x0: &SVector<f64, N>,
    t_end: f64,
    step: f64,
) -> Result<Trajectory<N>, SolverError> {
    check_problem(t0, x0, t_end)?;
    let n = uniform_steps(t_end - t0, step)?;
    let h = (t_end - t0) / n as f64;
    let mut stats = IntegrationStats::default();
    let mut segments = Vec::with_capacity(n);
    let mut y = *x0;
    let mut k1 = SVector::<f64, N>::zeros();
    eval_rhs(model, t0, &y, &mut k1, &mut stats)?;
    for i in 0..n {
        let t = t0 + i as f64 * h;
        let s = attempt(model, t, &y, &k1, h, &mut stats)?;
        segments.push(dense_segment(t, h, &y, &k1, &s));
        stats.accepted_steps += 1;
        y = s.y1;
        k1 = s.k7;
    }
    Ok(Trajectory::new(
        t0,
        *x0,
        segments,
        IntegrationStatus::Completed,
        stats,
    ))
}
