//! Optimising the shimmy-suppression device (docs/model.md, "The experiment"):
//!
//! minimise ψ_peak(k, c[, b])  subject to  t_settle ≤ t_max  (and, for †, second peak ≤ bound)
//!
//! over the device values, searched in log coordinates (they span decades). The stages follow
//! the paper, pattern search then Nelder–Mead (its `patternsearch` then `fminsearch`), and add a
//! Clarabel trust-region refinement that never returns a worse or less feasible point: the
//! certified minimax refinement of [`crate::study::certified`] (epigraph form, exact gradients
//! from the model's ∂A/∂p, one QP per step, a KKT certificate in [`NamedOptimum::kkt`]) when
//! the model gives exact ∂A/∂p for every varied parameter, else the finite-difference
//! refinement `solver::optimise::refine`.
//!
//! Scaling: the objective is ψ_peak / 0.015 rad and the constraints are relative,
//! (t_settle − t_max) / t_max and (second peak − bound) / bound, so that the optimisers' unit
//! tolerances mean the same thing for each. A response that never settles inside the window
//! counts as settling at the window's end (a violation, never a silently feasible point).
//!
//! The optimisers accept a constraint value up to their tolerance (1e-6 by default) as
//! satisfied; the constraints they see are therefore offset by [`FEASIBILITY_MARGIN`], so that
//! what they accept is strictly feasible. Each stage's result is then judged on the true
//! constraints, re-evaluated.

use crate::gear::{GearParams, Layout};
use crate::study::certified::{self, CertifiedError, KktReport, Limits};
use crate::study::experiment::{Experiment, ExperimentError, Metrics};
use crate::study::paper;
use solver::optimise::{
    self, MinimaxSettings, NelderMeadSettings, OptimError, PatternSearchSettings, Problem,
    RefineSettings, Space, Variable,
};

/// Added to every relative constraint the optimisers see; larger than their default
/// constraint tolerance of 1e-6 (2e-6 relative is 0.2 µs on t_settle).
pub const FEASIBILITY_MARGIN: f64 = 2e-6;

/// Device values k (N m/rad), c (N m s/rad), b (kg m²) (b is 0 and unused without an inerter).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Device {
    /// Spring.
    pub k: f64,
    /// Damper.
    pub c: f64,
    /// Inerter.
    pub b: f64,
}

impl Device {
    /// The device values of gear parameters `p`.
    pub fn of(p: &GearParams) -> Self {
        Device {
            k: p.k,
            c: p.c,
            b: p.b,
        }
    }

    /// `p` with this device fitted.
    pub fn fitted_to(&self, p: &GearParams) -> GearParams {
        GearParams {
            k: self.k,
            c: self.c,
            b: self.b,
            ..*p
        }
    }
}

/// Settings of a device optimisation; [`DeviceOptSettings::default`] is the paper's problem.
#[derive(Debug, Clone, PartialEq)]
pub struct DeviceOptSettings {
    /// Settling-time limit (s); default 0.110 s.
    pub t_settle_max: f64,
    /// Second-peak bound (rad) for the † problems; default none.
    pub second_peak_max: Option<f64>,
    /// Bounds of k; default [1e3, 1e8] N m/rad.
    pub k_bounds: (f64, f64),
    /// Bounds of c; default [1e2, 1e6] N m s/rad.
    pub c_bounds: (f64, f64),
    /// Bounds of b; default [1, 1e4] kg m².
    pub b_bounds: (f64, f64),
    /// Starting b for S2 when the start device has none; default 10 kg m².
    pub b_start: f64,
    /// Pattern search; default MATLAB's defaults (see `solver::optimise::pattern`).
    pub pattern: PatternSearchSettings,
    /// Nelder–Mead fine-tuning, `None` to skip; default fminsearch's defaults.
    pub nelder_mead: Option<NelderMeadSettings>,
    /// Clarabel refinement, `None` to skip; default `RefineSettings::default()`, the settings of
    /// the finite-difference refinement used for a model without exact ∂A/∂p.
    pub refine: Option<RefineSettings>,
    /// The certified (minimax) refinement's settings, used when `refine` is set and the model
    /// gives exact ∂A/∂p; default `MinimaxSettings::default()` (KKT tolerance 1e-6, ≤ 30 QPs).
    pub minimax: MinimaxSettings,
}

impl Default for DeviceOptSettings {
    fn default() -> Self {
        DeviceOptSettings {
            t_settle_max: paper::T_SETTLE_MAX,
            second_peak_max: None,
            k_bounds: (1e3, 1e8),
            c_bounds: (1e2, 1e6),
            b_bounds: (1.0, 1e4),
            b_start: 10.0,
            pattern: PatternSearchSettings::default(),
            nelder_mead: Some(NelderMeadSettings::default()),
            refine: Some(RefineSettings::default()),
            minimax: MinimaxSettings::default(),
        }
    }
}

/// What one stage of the optimisation reached.
#[derive(Debug, Clone, PartialEq)]
pub struct Stage {
    /// "pattern search", "nelder-mead" or "refine".
    pub name: &'static str,
    /// The point it returned, in the optimisers' variables (k, c[, b]).
    pub x: Vec<f64>,
    /// The device it returned.
    pub device: Device,
    /// ψ_peak there (rad).
    pub psi_peak: f64,
    /// Largest true relative constraint violation there (0 if strictly feasible).
    pub max_violation: f64,
    /// Evaluations the stage used (its optimiser's, plus the one re-evaluation).
    pub evaluations: usize,
    /// How the stage ended, as its optimiser reported it.
    pub status: String,
}

/// The outcome of [`optimise_device`].
#[derive(Debug, Clone, PartialEq)]
pub struct DeviceOptimum {
    /// The layout optimised.
    pub layout: Layout,
    /// The best device found (the best feasible stage result; the least violating if none is).
    pub device: Device,
    /// Its metrics.
    pub metrics: Metrics,
    /// Whether it meets every constraint.
    pub feasible: bool,
    /// Each stage in order.
    pub stages: Vec<Stage>,
    /// Evaluations over all stages.
    pub evaluations: usize,
    /// The certified refinement's status and KKT certificate (None if it did not run).
    pub kkt: Option<KktReport>,
}

/// Why an optimisation could not run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DeviceOptError {
    /// The optimiser rejected its input (bounds, start, settings).
    #[error("optimiser: {0}")]
    Optimiser(#[from] OptimError),
    /// The model could not be evaluated at the result.
    #[error("{0}")]
    Experiment(#[from] ExperimentError),
    /// The list of parameters to vary is empty.
    #[error("no parameter to vary")]
    NothingToVary,
}

/// Optimises the device of `layout` on gear `gear` from device `start` (b from
/// `settings.b_start` when `start` has none): [`optimise_model`] on the layout's preset,
/// varying k and c (and b with an inerter) over the settings' bounds.
pub fn optimise_device(
    gear: &GearParams,
    layout: Layout,
    start: Device,
    experiment: &Experiment,
    settings: &DeviceOptSettings,
) -> Result<DeviceOptimum, DeviceOptError> {
    let mut start = start;
    if layout.has_inerter() && start.b <= 0.0 {
        start.b = settings.b_start;
    }
    let model =
        crate::gear::preset(layout, &start.fitted_to(gear)).map_err(ExperimentError::from)?;
    let mut vary = vec![
        Vary::new("k", settings.k_bounds),
        Vary::new("c", settings.c_bounds),
    ];
    if layout.has_inerter() {
        vary.push(Vary::new("b", settings.b_bounds));
    }
    let r = optimise_model(model.as_ref(), &vary, experiment, settings)?;
    let device = |values: &[(String, f64)]| {
        let at = |n: &str| values.iter().find(|(m, _)| m == n).map_or(0.0, |(_, v)| *v);
        Device {
            k: at("k"),
            c: at("c"),
            b: at("b"),
        }
    };
    Ok(DeviceOptimum {
        layout,
        device: device(&r.values),
        metrics: r.metrics,
        feasible: r.feasible,
        stages: r
            .stages
            .into_iter()
            .map(|s| Stage {
                name: s.name,
                x: s.values.iter().map(|(_, v)| *v).collect(),
                device: device(&s.values),
                psi_peak: s.psi_peak,
                max_violation: s.max_violation,
                evaluations: s.evaluations,
                status: s.status,
            })
            .collect(),
        evaluations: r.evaluations,
        kkt: r.kkt,
    })
}

impl From<CertifiedError> for DeviceOptError {
    fn from(e: CertifiedError) -> Self {
        match e {
            CertifiedError::Experiment(e) => DeviceOptError::Experiment(e),
            CertifiedError::Optimiser(e) => DeviceOptError::Optimiser(e),
        }
    }
}

/// Feasible beats infeasible; among feasible, lower ψ_peak; among infeasible, less violation.
fn better(a: &NamedStage, b: &NamedStage) -> bool {
    match (a.max_violation <= 0.0, b.max_violation <= 0.0) {
        (true, true) => a.psi_peak < b.psi_peak,
        (true, false) => true,
        (false, true) => false,
        (false, false) => a.max_violation < b.max_violation,
    }
}

/// One device parameter the optimiser varies, in log coordinates over `[lo, hi]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Vary {
    /// The parameter's name.
    pub name: String,
    /// Lower bound (> 0).
    pub lo: f64,
    /// Upper bound.
    pub hi: f64,
}

impl Vary {
    /// Parameter `name` over `(lo, hi)`.
    pub fn new(name: &str, (lo, hi): (f64, f64)) -> Self {
        Vary {
            name: name.to_string(),
            lo,
            hi,
        }
    }
}

/// The default range of a device parameter by the element that uses it: the settings'
/// `k_bounds` for a spring, `c_bounds` for a damper, `b_bounds` for an inerter.
pub fn default_vary(
    name: &str,
    element: &model_spec::network::Device,
    settings: &DeviceOptSettings,
) -> Vary {
    use model_spec::network::Device as D;
    let (lo, hi) = match element {
        D::Spring(_) => settings.k_bounds,
        D::Damper(_) => settings.c_bounds,
        _ => settings.b_bounds,
    };
    Vary {
        name: name.to_string(),
        lo,
        hi,
    }
}

/// What one stage of [`optimise_model`] reached.
#[derive(Debug, Clone, PartialEq)]
pub struct NamedStage {
    /// "pattern search", "nelder-mead" or "refine".
    pub name: &'static str,
    /// The values it returned, by parameter name.
    pub values: Vec<(String, f64)>,
    /// ψ_peak there (rad).
    pub psi_peak: f64,
    /// Largest true relative constraint violation there (0 if strictly feasible).
    pub max_violation: f64,
    /// Evaluations the stage used.
    pub evaluations: usize,
    /// How the stage ended.
    pub status: String,
}

/// The outcome of [`optimise_model`].
#[derive(Debug, Clone)]
pub struct NamedOptimum {
    /// The best values found, by name.
    pub values: Vec<(String, f64)>,
    /// Its metrics.
    pub metrics: Metrics,
    /// Whether it meets every constraint.
    pub feasible: bool,
    /// Each stage in order.
    pub stages: Vec<NamedStage>,
    /// Evaluations over all stages.
    pub evaluations: usize,
    /// The certified refinement's status and KKT certificate (None if it did not run: no
    /// refinement, or a model without exact ∂A/∂p).
    pub kkt: Option<KktReport>,
}

struct ModelProblem<'a> {
    model: Box<dyn crate::gear::model::GearModel>,
    names: Vec<String>,
    experiment: &'a Experiment,
    t_settle_max: f64,
    second_peak_max: Option<f64>,
}

impl ModelProblem<'_> {
    fn true_evaluate(&mut self, x: &[f64], c: &mut [f64]) -> f64 {
        let values: Vec<(String, f64)> =
            self.names.iter().cloned().zip(x.iter().copied()).collect();
        let psi = self
            .model
            .set_all(&values)
            .map_err(ExperimentError::from)
            .and_then(|()| self.experiment.psi_of(self.model.as_ref()));
        match psi {
            Ok(m) => {
                let t_settle = m.settling_time().unwrap_or(self.experiment.window);
                c[0] = (t_settle - self.t_settle_max) / self.t_settle_max;
                if let Some(bound) = self.second_peak_max {
                    c[1] = (m.second_peak - bound) / bound;
                }
                m.peak / paper::PSI_PEAK_NOMINAL
            }
            // A device the model rejects is infeasible, never optimal.
            Err(_) => {
                c.iter_mut().for_each(|ci| *ci = f64::INFINITY);
                f64::INFINITY
            }
        }
    }

    fn stage(
        &mut self,
        name: &'static str,
        x: &[f64],
        evaluations: usize,
        status: String,
    ) -> NamedStage {
        let mut c = vec![0.0; self.num_constraints()];
        let f = self.true_evaluate(x, &mut c);
        NamedStage {
            name,
            values: self.names.iter().cloned().zip(x.iter().copied()).collect(),
            psi_peak: f * paper::PSI_PEAK_NOMINAL,
            max_violation: optimise::max_violation(&c),
            evaluations: evaluations + 1,
            status,
        }
    }
}

impl Problem for ModelProblem<'_> {
    fn num_constraints(&self) -> usize {
        1 + usize::from(self.second_peak_max.is_some())
    }

    fn evaluate(&mut self, x: &[f64], c: &mut [f64]) -> f64 {
        let f = self.true_evaluate(x, c);
        c.iter_mut().for_each(|ci| *ci += FEASIBILITY_MARGIN);
        f
    }
}

/// Optimises the parameters `vary` of any gear model, from their current values (clamped
/// into their ranges), with the stages and constraints of [`optimise_device`].
pub fn optimise_model(
    model: &dyn crate::gear::model::GearModel,
    vary: &[Vary],
    experiment: &Experiment,
    settings: &DeviceOptSettings,
) -> Result<NamedOptimum, DeviceOptError> {
    if vary.is_empty() {
        return Err(DeviceOptError::NothingToVary);
    }
    let mut vars = Vec::with_capacity(vary.len());
    let mut x0 = Vec::with_capacity(vary.len());
    for v in vary {
        let Some(value) = model.get(&v.name) else {
            return Err(DeviceOptError::Experiment(ExperimentError::Model(
                crate::gear::model::unknown_param(model, &v.name),
            )));
        };
        vars.push(Variable::log(&v.name, v.lo, v.hi));
        x0.push(if value.is_finite() {
            value.clamp(v.lo, v.hi)
        } else {
            v.lo
        });
    }
    let space = Space::new(vars)?;
    let experiment = &experiment.resolved(&crate::study::experiment::gear_values(model))?;
    let mut problem = ModelProblem {
        model: model.boxed_clone(),
        names: vary.iter().map(|v| v.name.clone()).collect(),
        experiment,
        t_settle_max: settings.t_settle_max,
        second_peak_max: settings.second_peak_max,
    };
    let mut stages = Vec::new();
    let ps = optimise::pattern_search(&mut problem, &space, &x0, &settings.pattern)?;
    let mut best_x = ps.x.clone();
    let mut best = problem.stage(
        "pattern search",
        &ps.x,
        ps.evaluations,
        format!("{:?}", ps.status),
    );
    stages.push(best.clone());
    if let Some(nm) = &settings.nelder_mead {
        let r = optimise::nelder_mead(&mut problem, &space, &best_x, nm)?;
        let s = problem.stage(
            "nelder-mead",
            &r.x,
            r.evaluations,
            format!("{:?}", r.status),
        );
        if better(&s, &best) {
            best = s.clone();
            best_x = r.x.clone();
        }
        stages.push(s);
    }
    let mut kkt = None;
    if let Some(rs) = &settings.refine {
        let limits = Limits {
            t_settle_max: settings.t_settle_max,
            second_peak_max: settings.second_peak_max,
            margin: FEASIBILITY_MARGIN,
        };
        let certified = certified::refine_certified(
            problem.model.as_ref(),
            &problem.names,
            &best_x,
            &space,
            experiment,
            limits,
            &settings.minimax,
        )?;
        let s = if let Some(r) = certified {
            let report = KktReport::of(&r);
            let s = problem.stage("refine", &r.x, r.evaluations, report.summary());
            kkt = Some(report);
            s
        } else {
            let r = optimise::refine(&mut problem, &space, &best_x, rs)?;
            let status = format!(
                "{:?} (last QP: {:?}; KKT {})",
                r.status,
                r.qp_status,
                r.kkt
                    .map(|k| format!(
                        "stationarity {:.2e}, feasibility {:.2e}",
                        k.stationarity, k.feasibility
                    ))
                    .unwrap_or_else(|| "not evaluated".into())
            );
            problem.stage("refine", &r.x, r.evaluations, status)
        };
        if better(&s, &best) {
            best = s.clone();
        }
        stages.push(s);
    }
    let mut fitted = model.boxed_clone();
    fitted
        .set_all(&best.values)
        .map_err(ExperimentError::from)?;
    let metrics = experiment.evaluate_of(fitted.as_ref())?;
    Ok(NamedOptimum {
        values: best.values.clone(),
        metrics,
        feasible: best.max_violation <= 0.0,
        evaluations: stages.iter().map(|s| s.evaluations).sum(),
        stages,
        kkt,
    })
}
