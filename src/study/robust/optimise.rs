//! The robust scheme: seeded global stage, pattern search from the best starts, Nelder–Mead
//! from the best of those; the best point ever evaluated (judged on the true constraints) is
//! returned, then re-checked by DP5 at every grid speed.
//!
//! Status: [`RobustStatus::CutShort`] when the work budget
//! ([`super::RobustSettings::step_budget`]) ran out (the evaluations past it were not run) or
//! the final local stage stopped on its evaluation cap rather than on its tolerance;
//! otherwise [`RobustStatus::Infeasible`] when no evaluated point met every constraint, else
//! [`RobustStatus::Converged`].

use super::RobustError;
use super::objective::{Context, DeviceEvaluation, evaluate, exact_steps};
use crate::gear::model::GearModel;
use crate::study::experiment::Experiment;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;
use solver::Method;
use solver::integrate::Dp5Settings;
use solver::optimise::{
    self, NelderMeadSettings, PatternSearchSettings, Problem, Space, Status, Variable,
};

/// Added to every relative constraint the optimisers see: larger than their constraint
/// tolerance of 1e-6, so that what they accept is strictly feasible.
pub const FEASIBILITY_MARGIN: f64 = 2e-6;

/// Largest deviation of the DP5 re-check from the exact propagator that counts as agreement.
pub const DP5_AGREEMENT: f64 = 1e-6;

/// One varied device parameter, searched in log coordinates over `[lo, hi]`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Bounded {
    /// The parameter's name.
    pub name: String,
    /// Lower bound (> 0).
    pub lo: f64,
    /// Upper bound.
    pub hi: f64,
}

/// How the optimisation ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum RobustStatus {
    /// The final local stage met its tolerance at a feasible point.
    Converged,
    /// Stopped on a budget: the work budget ran out, or the final local stage stopped on its
    /// evaluation cap (the point may be infeasible: see `feasible`).
    CutShort,
    /// No evaluated point met every constraint.
    Infeasible,
}

impl std::fmt::Display for RobustStatus {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Self::Converged => "converged",
            Self::CutShort => "CUT SHORT (work budget or evaluation cap reached)",
            Self::Infeasible => "INFEASIBLE",
        })
    }
}

/// What one stage reached.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StageSummary {
    /// "global", "pattern search" or "nelder-mead".
    pub name: String,
    /// Worst ψ_peak of its best point (rad).
    pub worst_psi_peak: f64,
    /// Its largest relative violation (0: feasible).
    pub max_violation: f64,
    /// Evaluations it used.
    pub evaluations: usize,
    /// How its optimiser ended.
    pub status: String,
}

/// The DP5 re-check of the optimum at every grid speed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Dp5Check {
    /// Largest relative deviation: |Δψ_peak|/ψ_peak and |Δt_settle|/t_max (1 if only one
    /// settled), over the grid.
    pub max_deviation: f64,
    /// The speed of the largest deviation (m/s).
    pub at_speed: f64,
    /// max_deviation ≤ [`DP5_AGREEMENT`].
    pub agrees: bool,
}

/// The result of [`robust_optimise`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RobustOptimum {
    /// The device values, by name.
    pub values: Vec<(String, f64)>,
    /// Their evaluation over the grid.
    pub evaluation: DeviceEvaluation,
    /// How it ended.
    pub status: RobustStatus,
    /// Each stage.
    pub stages: Vec<StageSummary>,
    /// Evaluations over all stages (those skipped past the work budget included).
    pub evaluations: usize,
    /// Exact-propagation steps spent ([`super::objective::exact_steps`]).
    pub exact_steps: f64,
    /// Spectra the stability scans computed.
    pub spectra: usize,
    /// Whether the work budget ran out (evaluations past it were not run).
    pub budget_exhausted: bool,
    /// The DP5 re-check.
    pub dp5: Dp5Check,
}

struct RobustProblem<'a> {
    model: Box<dyn GearModel>,
    names: Vec<String>,
    dampers: &'a [String],
    ctx: &'a Context,
    evaluations: usize,
    /// Exact steps and scan spectra spent so far, and whether an evaluation was skipped for
    /// the budget.
    steps: f64,
    spectra: usize,
    budget_exhausted: bool,
    best: Option<(Vec<f64>, DeviceEvaluation)>,
    progress: &'a dyn Fn(usize),
}

impl RobustProblem<'_> {
    fn true_evaluate(&mut self, x: &[f64]) -> DeviceEvaluation {
        self.evaluations += 1;
        (self.progress)(self.evaluations);
        let set = self
            .names
            .iter()
            .zip(x)
            .try_for_each(|(n, v)| self.model.set(n, *v));
        let e = match set {
            Ok(()) => {
                let cost = exact_steps(self.model.as_ref(), self.ctx);
                let budget = &self.ctx.settings;
                if self.budget_exhausted
                    || self.steps + cost > budget.step_budget
                    || self.spectra >= budget.spectrum_budget
                {
                    // Past the budget nothing more is computed: the optimisers run out their
                    // caps on these cheap answers and the result is cut short.
                    self.budget_exhausted = true;
                    infeasible_evaluation(self.ctx, "the work budget ran out before this point")
                } else {
                    self.steps += cost;
                    let e = evaluate(self.model.as_ref(), self.dampers, self.ctx);
                    self.spectra += e.spectra();
                    e
                }
            }
            // A device the model rejects is infeasible, never optimal.
            Err(_) => infeasible_evaluation(self.ctx, "the model rejected the device values"),
        };
        if self.best.as_ref().is_none_or(|(_, b)| e.better_than(b)) {
            self.best = Some((x.to_vec(), e.clone()));
        }
        e
    }
}

fn infeasible_evaluation(ctx: &Context, why: &str) -> DeviceEvaluation {
    let none = |v| super::SpeedPoint {
        speed: v,
        psi_peak: f64::INFINITY,
        t_settle: None,
    };
    let failed = super::objective::ScanVerdict {
        margin: ctx.settings.min_damping,
        unstable_intervals: Vec::new(),
        crossings: Vec::new(),
        complete: false,
        indicator_max: f64::INFINITY,
        note: Some(why.into()),
        spectra: 0,
    };
    DeviceEvaluation {
        by_speed: ctx.grid.iter().map(|&v| none(v)).collect(),
        worst_psi_peak: f64::INFINITY,
        worst_speed: f64::NAN,
        design: none(ctx.design_speed),
        margin_scan: failed,
        degraded_scan: None,
        constraints: [f64::INFINITY; 4],
        feasible: false,
    }
}

impl Problem for RobustProblem<'_> {
    fn num_constraints(&self) -> usize {
        4
    }

    fn evaluate(&mut self, x: &[f64], c: &mut [f64]) -> f64 {
        let e = self.true_evaluate(x);
        for (ci, v) in c.iter_mut().zip(e.constraints) {
            *ci = v + FEASIBILITY_MARGIN;
        }
        e.worst_psi_peak / crate::study::paper::PSI_PEAK_NOMINAL
    }
}

fn stage(name: &str, e: &DeviceEvaluation, evaluations: usize, status: String) -> StageSummary {
    StageSummary {
        name: name.to_string(),
        worst_psi_peak: e.worst_psi_peak,
        max_violation: e.max_violation(),
        evaluations,
        status,
    }
}

/// Minimises the worst ψ_peak of `model` over the grid of `ctx` by varying `vary`, from the
/// `seeds` (points in `vary`'s order, clamped into the bounds) and the settings' seeded
/// starts; `dampers` are the parameters the degraded check scales. `progress` is called with
/// the evaluation count after every evaluation.
pub fn robust_optimise(
    model: &dyn GearModel,
    vary: &[Bounded],
    dampers: &[String],
    seeds: &[Vec<f64>],
    ctx: &Context,
    progress: &dyn Fn(usize),
) -> Result<RobustOptimum, RobustError> {
    let settings = &ctx.settings;
    if vary.is_empty() {
        return Err(RobustError::Setting {
            option: "--device",
            value: model.name(),
            why: "has no device parameter to vary".into(),
        });
    }
    let space = Space::new(
        vary.iter()
            .map(|v| Variable::log(&v.name, v.lo, v.hi))
            .collect(),
    )?;
    let mut problem = RobustProblem {
        model: model.boxed_clone(),
        names: vary.iter().map(|v| v.name.clone()).collect(),
        dampers,
        ctx,
        evaluations: 0,
        steps: 0.0,
        spectra: 0,
        budget_exhausted: false,
        best: None,
        progress,
    };

    // Global stage: the seeds, then log-uniform points from a fixed seed.
    let clamp = |x: &[f64]| -> Vec<f64> {
        x.iter()
            .zip(vary)
            .map(|(v, b)| {
                if v.is_finite() {
                    v.clamp(b.lo, b.hi)
                } else {
                    b.lo
                }
            })
            .collect()
    };
    let mut starts: Vec<Vec<f64>> = seeds.iter().map(|s| clamp(s)).collect();
    let mut rng = ChaCha8Rng::seed_from_u64(settings.seed);
    for _ in 0..settings.starts {
        starts.push(
            vary.iter()
                .map(|b| (b.lo.ln() + rng.random::<f64>() * (b.hi / b.lo).ln()).exp())
                .collect(),
        );
    }
    let mut evaluated: Vec<(Vec<f64>, DeviceEvaluation)> = starts
        .into_iter()
        .map(|x| {
            let e = problem.true_evaluate(&x);
            (x, e)
        })
        .collect();
    evaluated.sort_by(|a, b| {
        if a.1.better_than(&b.1) {
            std::cmp::Ordering::Less
        } else if b.1.better_than(&a.1) {
            std::cmp::Ordering::Greater
        } else {
            std::cmp::Ordering::Equal
        }
    });
    let mut stages = Vec::new();
    if let Some((_, e)) = evaluated.first() {
        stages.push(stage("global", e, problem.evaluations, "evaluated".into()));
    }

    // Local stage: pattern search from the best distinct starts.
    let pattern = PatternSearchSettings {
        mesh_tolerance: settings.mesh_tolerance,
        step_tolerance: settings.mesh_tolerance,
        max_evaluations: Some(settings.pattern_evaluations),
        record_trace: false,
        ..Default::default()
    };
    let mut chosen: Vec<Vec<f64>> = Vec::new();
    for (x, _) in &evaluated {
        if chosen.len() == settings.local_starts {
            break;
        }
        if !chosen.contains(x) {
            chosen.push(x.clone());
        }
    }
    for x0 in &chosen {
        let before = problem.evaluations;
        let r = optimise::pattern_search(&mut problem, &space, x0, &pattern)?;
        let e = problem.true_evaluate(&r.x);
        stages.push(stage(
            "pattern search",
            &e,
            problem.evaluations - before,
            format!("{:?}", r.status),
        ));
    }

    // Nelder–Mead from the best point so far.
    let from = problem
        .best
        .as_ref()
        .map(|(x, _)| x.clone())
        .unwrap_or_default();
    let nm = NelderMeadSettings {
        max_evaluations: Some(settings.nelder_mead_evaluations),
        record_trace: false,
        ..Default::default()
    };
    let before = problem.evaluations;
    let r = optimise::nelder_mead(&mut problem, &space, &from, &nm)?;
    let e = problem.true_evaluate(&r.x);
    stages.push(stage(
        "nelder-mead",
        &e,
        problem.evaluations - before,
        format!("{:?}", r.status),
    ));
    let (x, evaluation) = problem
        .best
        .clone()
        .ok_or_else(|| RobustError::Infeasible("nothing was evaluated".into()))?;
    let status = if problem.budget_exhausted {
        RobustStatus::CutShort
    } else if !evaluation.feasible {
        RobustStatus::Infeasible
    } else if matches!(r.status, Status::MaxEvaluations | Status::MaxIterations) {
        RobustStatus::CutShort
    } else {
        RobustStatus::Converged
    };
    let values: Vec<(String, f64)> = problem.names.iter().cloned().zip(x).collect();
    let mut fitted = model.boxed_clone();
    fitted.set_all(&values)?;
    let dp5 = dp5_check(fitted.as_ref(), &evaluation, ctx)?;
    Ok(RobustOptimum {
        values,
        evaluation,
        status,
        stages,
        evaluations: problem.evaluations,
        exact_steps: problem.steps,
        spectra: problem.spectra,
        budget_exhausted: problem.budget_exhausted,
        dp5,
    })
}

/// Re-evaluates ψ at every grid speed by DP5 at tolerances well below [`DP5_AGREEMENT`] and
/// compares with the exact propagator's `exact`.
pub fn dp5_check(
    model: &dyn GearModel,
    exact: &DeviceEvaluation,
    ctx: &Context,
) -> Result<Dp5Check, RobustError> {
    let dp5 = Dp5Settings::builder()
        .rtol(1e-11)
        .atol(1e-14)
        .max_steps(2_000_000)
        .build()
        .map_err(crate::study::experiment::ExperimentError::from)?;
    let e = Experiment {
        method: Method::Dp5(dp5),
        ..ctx.experiment
    };
    let mut m = model.boxed_clone();
    let mut worst = (0.0_f64, f64::NAN);
    for p in &exact.by_speed {
        if !p.psi_peak.is_finite() {
            worst = (f64::INFINITY, p.speed);
            break;
        }
        m.set("V", p.speed)?;
        let r = e.psi_of(m.as_ref())?;
        let dt = match (r.settling_time(), p.t_settle) {
            (Some(a), Some(b)) => (a - b).abs() / ctx.settings.t_settle_max,
            (None, None) => 0.0,
            _ => 1.0,
        };
        let d = ((r.peak - p.psi_peak).abs() / p.psi_peak.max(f64::MIN_POSITIVE)).max(dt);
        let d = if r.is_complete() { d } else { f64::INFINITY };
        if d.is_nan() || d > worst.0 {
            worst = (d, p.speed);
        }
    }
    Ok(Dp5Check {
        max_deviation: worst.0,
        at_speed: worst.1,
        agrees: worst.0 <= DP5_AGREEMENT,
    })
}
