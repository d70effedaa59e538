//! One device over the speed grid: ψ_peak and t_settle at every grid speed, the two
//! stability scans, and the problem's four relative constraints (≤ 0 when met):
//!
//! - c₀ = (t_settle(V_d) − t_max) / t_max at the design speed V_d;
//! - c₁ = maxᵢ (t_settle(V_i) − t_ref,i) / t_ref,i over the other grid speeds at which the
//!   default device settles, t_ref,i its t_settle there (raised to t_max by default, see
//!   `RobustSettings::settle_floor_at_limit`);
//! - c₂ = g_max / G, g_max the largest margin indicator the scan sampled over the range
//!   (g = max over the spectrum of √(1 − ζ_min²) Re λ + ζ_min |Im λ|, positive exactly where a
//!   mode's damping ratio is below ζ_min; see `solver::scan`), G = [`INDICATOR_SCALE`];
//! - c₃ the same for the degraded device with ζ_min = 0 (g = max Re λ).
//!
//! A response that does not settle in the window counts as settling at the window's end. A
//! scan that found an interval below the margin makes its constraint at least
//! [`INTERVAL_VIOLATION`] even if no sample lies inside it; a scan cut short or not certified
//! makes it at least 1: such a device is never feasible.

use super::settings::RobustSettings;
use crate::gear::model::{FixedLinear, GearModel, ModelError};
use crate::study::experiment::Experiment;
use nalgebra::SMatrix;
use serde::Serialize;
use solver::ScanSettings;

/// The indicator g (1/s) that counts as relative violation 1: a shimmy mode near 10 Hz
/// (|λ| ≈ 60 1/s) with a damping-ratio deficit of about 0.15.
pub const INDICATOR_SCALE: f64 = 10.0;
/// Least violation of a scan that found an interval below the margin.
pub const INTERVAL_VIOLATION: f64 = 1e-3;

/// ψ's metrics at one speed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SpeedPoint {
    /// The speed (m/s).
    #[serde(rename = "V")]
    pub speed: f64,
    /// ψ_peak (rad); +∞ if the response could not be computed.
    pub psi_peak: f64,
    /// t_settle (s); `None` if not settled in the window.
    pub t_settle: Option<f64>,
}

/// A stability scan's verdict over the range.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ScanVerdict {
    /// The damping-ratio margin judged by.
    pub margin: f64,
    /// Intervals (m/s) with some mode below the margin.
    pub unstable_intervals: Vec<[f64; 2]>,
    /// Every crossing speed (m/s) of the margin, increasing.
    pub crossings: Vec<f64>,
    /// The scan covered the whole range and certified every interval.
    pub complete: bool,
    /// The largest sampled indicator g (1/s).
    pub indicator_max: f64,
    /// Why the scan is incomplete, if it is.
    pub note: Option<String>,
    /// Spectra the scan computed (its samples; Brent's few refinements not counted): its
    /// share of the work budget.
    pub spectra: usize,
}

impl ScanVerdict {
    /// The relative constraint value of this verdict (see the module docs).
    pub fn violation(&self) -> f64 {
        let mut c = self.indicator_max / INDICATOR_SCALE;
        if !self.unstable_intervals.is_empty() {
            c = c.max(INTERVAL_VIOLATION);
        }
        if !self.complete {
            c = c.max(1.0);
        }
        if c.is_nan() { f64::INFINITY } else { c }
    }

    fn failed(margin: f64, why: String) -> Self {
        ScanVerdict {
            margin,
            unstable_intervals: Vec::new(),
            crossings: Vec::new(),
            complete: false,
            indicator_max: f64::INFINITY,
            note: Some(why),
            spectra: 0,
        }
    }
}

/// One device evaluated over the grid.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DeviceEvaluation {
    /// ψ_peak and t_settle at every grid speed.
    pub by_speed: Vec<SpeedPoint>,
    /// The largest ψ_peak over the grid (rad).
    pub worst_psi_peak: f64,
    /// Where it occurs (m/s).
    pub worst_speed: f64,
    /// The metrics at the design speed.
    pub design: SpeedPoint,
    /// The scan with the margin ζ_min.
    pub margin_scan: ScanVerdict,
    /// The scan of the degraded device (ζ ≥ 0), if asked for.
    pub degraded_scan: Option<ScanVerdict>,
    /// c₀ … c₃ (relative, ≤ 0 when met; c₃ = −∞ without a degraded check).
    pub constraints: [f64; 4],
    /// Every constraint met.
    pub feasible: bool,
}

impl DeviceEvaluation {
    /// Spectra its stability scans computed.
    pub fn spectra(&self) -> usize {
        self.margin_scan.spectra + self.degraded_scan.as_ref().map_or(0, |d| d.spectra)
    }

    /// max(0, maxᵢ cᵢ).
    pub fn max_violation(&self) -> f64 {
        self.constraints.iter().fold(
            0.0,
            |m, &c| if c.is_nan() { f64::INFINITY } else { m.max(c) },
        )
    }

    /// Feasible beats infeasible; among feasible, the lower worst ψ_peak; among infeasible,
    /// the smaller violation.
    pub fn better_than(&self, other: &DeviceEvaluation) -> bool {
        match (self.feasible, other.feasible) {
            (true, true) => self.worst_psi_peak < other.worst_psi_peak,
            (true, false) => true,
            (false, true) => false,
            (false, false) => self.max_violation() < other.max_violation(),
        }
    }
}

/// What every evaluation shares: the grid, the design speed, the default device's settling
/// times, the experiment and the settings.
#[derive(Debug, Clone)]
pub struct Context {
    /// Grid speeds (m/s), increasing.
    pub grid: Vec<f64>,
    /// The design speed (m/s).
    pub design_speed: f64,
    /// The settling limit at each grid speed: the default device's t_settle (raised to t_max
    /// when `settle_floor_at_limit`); `None` where the default device does not settle.
    pub reference: Vec<Option<f64>>,
    /// The experiment, its band resolved.
    pub experiment: Experiment,
    /// The settings.
    pub settings: RobustSettings,
}

impl Context {
    /// The context for the gear of `default_device` (the paper's default damper on the same
    /// gear): the grid from `settings` and the design speed `design_speed`, and the default
    /// device's settling times on it.
    pub fn new(
        default_device: &dyn GearModel,
        design_speed: f64,
        experiment: &Experiment,
        settings: &RobustSettings,
    ) -> Result<Self, super::RobustError> {
        settings.validate()?;
        let experiment =
            experiment.resolved(&crate::study::experiment::gear_values(default_device))?;
        let grid = settings.grid(design_speed);
        let mut m = default_device.boxed_clone();
        let mut reference = Vec::with_capacity(grid.len());
        for &v in &grid {
            m.set("V", v)?;
            let t = experiment.psi_of(m.as_ref())?.settling_time();
            reference.push(if settings.settle_floor_at_limit {
                t.map(|t| t.max(settings.t_settle_max))
            } else {
                t
            });
        }
        Ok(Context {
            grid,
            design_speed,
            reference,
            experiment,
            settings: settings.clone(),
        })
    }
}

/// The exact-propagation steps one [`evaluate`] of `model` (its current device values) costs:
/// the solver's own step count n = ⌈T ‖B‖₁ / θ_max⌉ (B: A balanced) at every grid speed and
/// the design speed. A speed whose matrix the propagator refuses costs nothing (it fails at
/// once); a method other than exact propagation counts one step per response.
pub fn exact_steps(model: &dyn GearModel, ctx: &Context) -> f64 {
    let solver::Method::Exact(settings) = ctx.experiment.method else {
        return (ctx.grid.len() + 1) as f64;
    };
    let window = ctx.experiment.window;
    let speeds = ctx
        .grid
        .iter()
        .copied()
        .chain((!ctx.grid.contains(&ctx.design_speed)).then_some(ctx.design_speed));
    let mut m = model.boxed_clone();
    speeds
        .map(|v| {
            let steps: Result<f64, ModelError> = m.set("V", v).and_then(|()| {
                crate::with_state_count!(m.state_count(), N => {
                    let a = FixedLinear::<N>::of(m.as_ref())?.a;
                    Ok(solver::ExactPropagator::new(&a, window, &settings)
                        .map_or(0.0, |p| p.steps() as f64))
                })
            });
            steps.unwrap_or(0.0)
        })
        .sum()
}

/// ψ's metrics of `model` at speed `v` (+∞ and unsettled if it cannot be computed: such a
/// device is infeasible, never optimal).
fn at_speed(model: &mut dyn GearModel, v: f64, experiment: &Experiment) -> SpeedPoint {
    match model
        .set("V", v)
        .map_err(crate::study::experiment::ExperimentError::from)
        .and_then(|()| experiment.psi_of(model))
    {
        Ok(m) if m.peak.is_finite() => SpeedPoint {
            speed: v,
            psi_peak: m.peak,
            t_settle: m.settling_time(),
        },
        _ => SpeedPoint {
            speed: v,
            psi_peak: f64::INFINITY,
            t_settle: None,
        },
    }
}

/// Evaluates `model` (its current device values) over the grid; `dampers` are the parameters
/// scaled for the degraded check.
pub fn evaluate(model: &dyn GearModel, dampers: &[String], ctx: &Context) -> DeviceEvaluation {
    let window = ctx.experiment.window;
    let t_max = ctx.settings.t_settle_max;
    let mut m = model.boxed_clone();
    let by_speed: Vec<SpeedPoint> = ctx
        .grid
        .iter()
        .map(|&v| at_speed(m.as_mut(), v, &ctx.experiment))
        .collect();
    let design = match ctx.grid.iter().position(|&v| v == ctx.design_speed) {
        Some(i) => by_speed[i],
        None => at_speed(m.as_mut(), ctx.design_speed, &ctx.experiment),
    };
    let (worst_psi_peak, worst_speed) = by_speed
        .iter()
        .chain(std::iter::once(&design))
        .map(|p| (p.psi_peak, p.speed))
        .fold(
            (f64::NEG_INFINITY, f64::NAN),
            |a, b| if b.0 > a.0 { b } else { a },
        );
    let settle = |p: &SpeedPoint| p.t_settle.unwrap_or(window);
    let c0 = (settle(&design) - t_max) / t_max;
    let c1 = by_speed
        .iter()
        .zip(&ctx.reference)
        .filter(|(p, _)| p.speed != ctx.design_speed)
        .filter_map(|(p, r)| r.map(|r| (settle(p) - r) / r))
        .fold(f64::NEG_INFINITY, f64::max);
    let computable = worst_psi_peak.is_finite();
    let range = ctx.settings.speed_range;
    let initial = ctx.settings.scan_initial_samples;
    let margin_scan = if computable {
        scan(model, range, ctx.settings.min_damping, initial)
    } else {
        ScanVerdict::failed(
            ctx.settings.min_damping,
            "a response could not be computed".into(),
        )
    };
    let degraded_scan = ctx.settings.degraded.map(|factor| {
        if !computable {
            return ScanVerdict::failed(0.0, "a response could not be computed".into());
        }
        match degraded(model, dampers, factor) {
            Ok(d) => scan(d.as_ref(), range, 0.0, initial),
            Err(e) => ScanVerdict::failed(0.0, e.to_string()),
        }
    });
    let c2 = margin_scan.violation();
    let c3 = degraded_scan
        .as_ref()
        .map_or(f64::NEG_INFINITY, ScanVerdict::violation);
    let constraints = [
        if computable { c0 } else { f64::INFINITY },
        if computable { c1 } else { f64::INFINITY },
        c2,
        c3,
    ];
    let feasible = computable && constraints.iter().all(|&c| c <= 0.0);
    DeviceEvaluation {
        by_speed,
        worst_psi_peak,
        worst_speed,
        design,
        margin_scan,
        degraded_scan,
        constraints,
        feasible,
    }
}

/// A copy of `model` with every parameter in `dampers` scaled by `factor`.
pub fn degraded(
    model: &dyn GearModel,
    dampers: &[String],
    factor: f64,
) -> Result<Box<dyn GearModel>, ModelError> {
    let mut d = model.boxed_clone();
    for name in dampers {
        let v = d
            .get(name)
            .ok_or_else(|| crate::gear::model::unknown_param(model, name))?;
        d.set(name, v * factor)?;
    }
    Ok(d)
}

/// The adaptive scan of `model` over the speed `range` with margin `margin`.
pub fn scan(model: &dyn GearModel, range: (f64, f64), margin: f64, initial: usize) -> ScanVerdict {
    let run = || -> Result<ScanVerdict, ModelError> {
        let settings = ScanSettings::builder()
            .initial_samples(initial)
            .min_damping_ratio(margin)
            .build();
        let settings = match settings {
            Ok(s) => s,
            Err(e) => return Ok(ScanVerdict::failed(margin, e.to_string())),
        };
        crate::with_state_count!(model.state_count(), N => {
            let a_of = |v: f64| -> SMatrix<f64, N, N> {
                let mut m = model.boxed_clone();
                // A speed the model rejects gives a NaN matrix, which the scan reports as
                // unusable (a status, never a verdict).
                m.set("V", v)
                    .and_then(|()| FixedLinear::<N>::of(m.as_ref()))
                    .map(|l| l.a)
                    .unwrap_or_else(|_| SMatrix::from_element(f64::NAN))
            };
            Ok(match solver::scan_stability(a_of, range.0, range.1, &settings) {
                Ok(s) => {
                    let complete = s.is_complete() && s.unresolved.is_empty();
                    ScanVerdict {
                        margin,
                        unstable_intervals: s.unstable_intervals(),
                        crossings: s.crossings.iter().map(|c| c.at).collect(),
                        complete,
                        indicator_max: s
                            .samples
                            .iter()
                            .map(|&(_, g)| g)
                            .fold(f64::NEG_INFINITY, f64::max),
                        note: (!complete).then(|| s.status.to_string()),
                        spectra: s.samples.len(),
                    }
                }
                Err(e) => ScanVerdict::failed(margin, e.to_string()),
            })
        })
    };
    run().unwrap_or_else(|e| ScanVerdict::failed(margin, e.to_string()))
}
