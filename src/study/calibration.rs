//! Identifying the parameters the paper never prints (docs/model.md, "Unknown parameters").
//!
//! Fifteen values come from a source that is not available; they are fitted to the paper's
//! reported numbers by bounded nonlinear least squares: each residual is a reported number's
//! misfit in half-units of its last printed digit,
//!
//! rᵢ = (oursᵢ − paperᵢ) / (½ · resolutionᵢ),   minimise ½ Σ rᵢ²,
//!
//! so |rᵢ| ≤ 1 means "rounds to the printed value". The targets: ψ_peak and t_settle of the five
//! reported devices, Λ_max of the default, and ψ_peak of the default device with the wheel
//! distance halved (t_s* = 0.5 → 0.0145 rad, "3.33 %") and with the trail removed (t_e* = 0 →
//! 0.0129 rad, "up to 14.0 %"). The unknowns are searched in log coordinates within docs/model.md's
//! physical bounds; f_a stays at 1 because (f_a, f_a′, m_f) → (λ f_a, λ f_a′, λ² m_f) leaves
//! the equations unchanged. The steps are Levenberg–Marquardt steps solved as Clarabel QPs
//! (`solver::optimise::least_squares`).

use crate::gear::{GearParams, Layout};
use crate::progress::{Progress, Silent};
use crate::study::experiment::Experiment;
use crate::study::paper::{self, Case, Reported};
use solver::optimise::{
    self, LeastSquaresSettings, OptimError, PatternSearchSettings, PollMode, Residuals, Space,
    Variable,
};

/// A parameter to identify, with docs/model.md's physical bounds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Unknown {
    /// Its docs/model.md name.
    pub name: &'static str,
    /// Lower bound.
    pub lower: f64,
    /// Upper bound.
    pub upper: f64,
}

/// docs/model.md's fifteen unknowns and their bounds (f_a is among them but held at 1, see the
/// module docs).
pub const UNKNOWNS: [Unknown; 15] = [
    Unknown {
        name: "I_psi_tot",
        lower: 20.0,
        upper: 400.0,
    },
    Unknown {
        name: "m1",
        lower: 150.0,
        upper: 1000.0,
    },
    Unknown {
        name: "e",
        lower: 0.005,
        upper: 0.2,
    },
    Unknown {
        name: "s",
        lower: 0.4,
        upper: 1.1,
    },
    Unknown {
        name: "f_a",
        lower: 0.5,
        upper: 1.5,
    },
    Unknown {
        name: "f_a1",
        lower: 0.2,
        upper: 4.0,
    },
    Unknown {
        name: "I_phi",
        lower: 10.0,
        upper: 400.0,
    },
    Unknown {
        name: "m_f",
        lower: 150.0,
        upper: 3000.0,
    },
    Unknown {
        name: "I_yb",
        lower: 5.0,
        upper: 60.0,
    },
    Unknown {
        name: "r",
        lower: 0.40,
        upper: 0.56,
    },
    Unknown {
        name: "C_Fa",
        lower: 2e5,
        upper: 3e6,
    },
    Unknown {
        name: "C_Ma",
        lower: 1e3,
        upper: 8e4,
    },
    Unknown {
        name: "sigma",
        lower: 0.15,
        upper: 1.0,
    },
    Unknown {
        name: "a",
        lower: 0.08,
        upper: 0.25,
    },
    Unknown {
        name: "F_z0",
        lower: 4e4,
        upper: 1.6e5,
    },
];

/// What a target measures.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Quantity {
    /// ψ_peak (rad).
    PsiPeak,
    /// t_settle (s) (the window's end if the response does not settle).
    TSettle,
    /// Λ_max (fraction).
    LambdaMax,
    /// The second peak (rad).
    SecondPeak,
}

/// One configuration of the gear on which a target is measured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Config {
    /// The device layout.
    pub layout: Layout,
    /// Device values (k, c, b).
    pub device: (f64, f64, f64),
    /// Scale of the wheel distance s (t_s*).
    pub s_scale: f64,
    /// Scale of the trail e (t_e*).
    pub e_scale: f64,
}

impl Config {
    /// A reported case's device on the nominal geometry.
    pub fn case(case: Case) -> Self {
        let r = paper::reported(case);
        Config {
            layout: case.layout(),
            device: (r.k, r.c, r.b),
            s_scale: 1.0,
            e_scale: 1.0,
        }
    }

    /// `p` in this configuration.
    pub fn apply(&self, p: &GearParams) -> GearParams {
        GearParams {
            k: self.device.0,
            c: self.device.1,
            b: self.device.2,
            s: p.s * self.s_scale,
            e: p.e * self.e_scale,
            ..*p
        }
    }
}

/// A number to fit.
#[derive(Debug, Clone, PartialEq)]
pub struct Target {
    /// A label for reports, e.g. "S1 psi_peak".
    pub label: String,
    /// Where it is measured.
    pub config: Config,
    /// What is measured.
    pub quantity: Quantity,
    /// The value to fit and its printed resolution.
    pub reported: Reported,
}

/// The paper's thirteen reported numbers as targets (see the module docs).
pub fn paper_targets() -> Vec<Target> {
    let mut t = Vec::new();
    for row in paper::REPORTED {
        let config = Config::case(row.case);
        t.push(Target {
            label: format!("{} psi_peak", row.case.label()),
            config,
            quantity: Quantity::PsiPeak,
            reported: row.psi_peak,
        });
        t.push(Target {
            label: format!("{} t_settle", row.case.label()),
            config,
            quantity: Quantity::TSettle,
            reported: row.t_settle,
        });
    }
    let default = Config::case(Case::Default);
    t.push(Target {
        label: "Default lambda_max".into(),
        config: default,
        quantity: Quantity::LambdaMax,
        reported: paper::LAMBDA_MAX,
    });
    t.push(Target {
        label: "t_s*=0.5 psi_peak".into(),
        config: Config {
            s_scale: 0.5,
            ..default
        },
        quantity: Quantity::PsiPeak,
        // 3.33 % below 0.015 rad, printed to the same digit as the table's peaks.
        reported: Reported {
            value: 0.0145,
            resolution: 0.0001,
        },
    });
    t.push(Target {
        label: "t_e*=0 psi_peak".into(),
        config: Config {
            e_scale: 0.0,
            ..default
        },
        quantity: Quantity::PsiPeak,
        // "up to 14.0 %" below 0.015 rad.
        reported: Reported {
            value: 0.0129,
            resolution: 0.0001,
        },
    });
    t
}

/// The value of `target`'s quantity on gear `p`; `None` if the model rejects the parameters.
pub fn measure(p: &GearParams, target: &Target, experiment: &Experiment) -> Option<f64> {
    let q = target.config.apply(p);
    match target.quantity {
        Quantity::LambdaMax => experiment
            .evaluate(&q, target.config.layout)
            .ok()
            .map(|m| m.lambda_max),
        quantity => {
            let m = experiment.psi(&q, target.config.layout).ok()?;
            Some(match quantity {
                Quantity::PsiPeak => m.peak,
                Quantity::TSettle => m.settling_time().unwrap_or(experiment.window),
                Quantity::SecondPeak => m.second_peak,
                Quantity::LambdaMax => unreachable!("handled above"),
            })
        }
    }
}

/// One target's fit.
#[derive(Debug, Clone, PartialEq)]
pub struct Fit {
    /// The target's label.
    pub label: String,
    /// The reported value.
    pub paper: f64,
    /// Ours (NaN never: `None` if the model rejected the parameters).
    pub ours: Option<f64>,
    /// The misfit in half-units of the last printed digit.
    pub misfit: Option<f64>,
}

/// The fit of every target on gear `p`.
pub fn fits(p: &GearParams, targets: &[Target], experiment: &Experiment) -> Vec<Fit> {
    let resolved = experiment.resolved(p);
    let experiment = resolved.as_ref().unwrap_or(experiment);
    targets
        .iter()
        .map(|t| {
            let ours = measure(p, t, experiment);
            Fit {
                label: t.label.clone(),
                paper: t.reported.value,
                ours,
                misfit: ours.map(|v| t.reported.misfit(v)),
            }
        })
        .collect()
}

/// Σ misfit² over `fits` (∞ if any target could not be evaluated).
pub fn total_squared_misfit(fits: &[Fit]) -> f64 {
    fits.iter()
        .map(|f| f.misfit.map_or(f64::INFINITY, |m| m * m))
        .sum()
}

/// What to fit and how.
#[derive(Debug, Clone, PartialEq)]
pub struct CalibrationSettings {
    /// The parameters to identify (a subset of [`UNKNOWNS`], or any parameter with bounds).
    pub unknowns: Vec<Unknown>,
    /// The targets.
    pub targets: Vec<Target>,
    /// Levenberg–Marquardt settings.
    pub least_squares: LeastSquaresSettings,
}

impl Default for CalibrationSettings {
    /// Every unknown but f_a, on the paper's targets.
    fn default() -> Self {
        CalibrationSettings {
            unknowns: UNKNOWNS
                .iter()
                .copied()
                .filter(|u| u.name != "f_a")
                .collect(),
            targets: paper_targets(),
            least_squares: LeastSquaresSettings::default(),
        }
    }
}

/// Least-squares settings with a global start: pattern search with a complete poll, initial
/// mesh 0.02 (of each unknown's log range), mesh tolerance 1e-7 and at most `evaluations`
/// misfit evaluations, then Levenberg–Marquardt with 2 · `evaluations` in all.
pub fn global_settings(evaluations: usize) -> Result<LeastSquaresSettings, OptimError> {
    let pattern = PatternSearchSettings::builder()
        .initial_mesh_size(0.02)
        .mesh_tolerance(1e-7)
        .max_evaluations(evaluations)
        .max_iterations(evaluations)
        .poll(PollMode::Complete)
        .build()?;
    LeastSquaresSettings::builder()
        .global_start(pattern)
        .max_evaluations(2 * evaluations.max(1000))
        .build()
}

/// The outcome of [`calibrate`].
#[derive(Debug, Clone, PartialEq)]
pub struct Calibration {
    /// The identified parameters (the start with the unknowns replaced).
    pub params: GearParams,
    /// Fits at the start.
    pub start_fits: Vec<Fit>,
    /// Fits at the result.
    pub fits: Vec<Fit>,
    /// The least-squares run's status, iterations and evaluations, as reported.
    pub status: String,
    /// Whether the least-squares run met one of its convergence tests (gradient, step or cost);
    /// `false` when it stopped on its iteration or evaluation cap or failed, so that the
    /// parameters are only the best point reached.
    pub converged: bool,
    /// Residual evaluations used.
    pub evaluations: usize,
    /// Singular values of the residual Jacobian at the result (identifiability).
    pub singular_values: Vec<f64>,
}

/// Why a calibration could not run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CalibrationError {
    /// An unknown that is no parameter of the model.
    #[error("unknown parameter '{0}' cannot be calibrated")]
    UnknownParameter(String),
    /// A start value outside its bounds.
    #[error("start value of '{name}' = {value} is outside its bounds [{lower}, {upper}]")]
    StartOutOfBounds {
        /// The parameter.
        name: String,
        /// Its start value.
        value: f64,
        /// Lower bound.
        lower: f64,
        /// Upper bound.
        upper: f64,
    },
    /// The optimiser rejected its input.
    #[error("optimiser: {0}")]
    Optimiser(#[from] OptimError),
}

struct TargetResiduals<'a> {
    start: GearParams,
    unknowns: &'a [Unknown],
    targets: &'a [Target],
    experiment: &'a Experiment,
    /// Residual evaluations so far, reported to `progress` out of `budget`.
    evaluations: u64,
    budget: u64,
    progress: &'a dyn Progress,
}

impl TargetResiduals<'_> {
    fn params(&self, x: &[f64]) -> GearParams {
        let mut p = self.start;
        for (u, v) in self.unknowns.iter().zip(x) {
            p.set(u.name, *v);
        }
        p
    }
}

impl Residuals for TargetResiduals<'_> {
    fn num_residuals(&self) -> usize {
        self.targets.len()
    }

    fn residuals(&mut self, x: &[f64], r: &mut [f64]) {
        self.evaluations += 1;
        // The optimiser may pass its budget by one Jacobian; the bar stops at its end.
        self.progress.update(self.evaluations.min(self.budget));
        let p = self.params(x);
        // The band reference belongs to the nominal gear p: resolved once for all targets. A
        // rejected parameter set is infinitely far from every target.
        let Ok(experiment) = self.experiment.resolved(&p) else {
            r.iter_mut().for_each(|ri| *ri = f64::INFINITY);
            return;
        };
        for (ri, t) in r.iter_mut().zip(self.targets) {
            *ri = measure(&p, t, &experiment).map_or(f64::INFINITY, |v| t.reported.misfit(v));
        }
    }
}

/// Fits `settings.unknowns` of `start` to `settings.targets`.
pub fn calibrate(
    start: &GearParams,
    experiment: &Experiment,
    settings: &CalibrationSettings,
) -> Result<Calibration, CalibrationError> {
    calibrate_with(start, experiment, settings, &Silent)
}

/// [`calibrate`], reporting to `progress` one stage, `"calibration"`, whose units are residual
/// evaluations out of the least-squares budget (`max_evaluations`, by default 100 (2N + 1)
/// for N unknowns; the global start's evaluations count against it).
pub fn calibrate_with(
    start: &GearParams,
    experiment: &Experiment,
    settings: &CalibrationSettings,
    progress: &dyn Progress,
) -> Result<Calibration, CalibrationError> {
    let mut x0 = Vec::new();
    let mut vars = Vec::new();
    for u in &settings.unknowns {
        let value = start
            .get(u.name)
            .ok_or_else(|| CalibrationError::UnknownParameter(u.name.into()))?;
        if !(u.lower..=u.upper).contains(&value) {
            return Err(CalibrationError::StartOutOfBounds {
                name: u.name.into(),
                value,
                lower: u.lower,
                upper: u.upper,
            });
        }
        x0.push(value);
        vars.push(Variable::log(u.name, u.lower, u.upper));
    }
    let space = Space::new(vars)?;
    let n = settings.unknowns.len();
    let budget = settings
        .least_squares
        .max_evaluations
        .unwrap_or(100 * (2 * n + 1)) as u64;
    progress.start("calibration", budget);
    let mut res = TargetResiduals {
        start: *start,
        unknowns: &settings.unknowns,
        targets: &settings.targets,
        experiment,
        evaluations: 0,
        budget,
        progress,
    };
    let r = optimise::least_squares(&mut res, &space, &x0, &settings.least_squares)?;
    let params = res.params(&r.x);
    Ok(Calibration {
        params,
        start_fits: fits(start, &settings.targets, experiment),
        fits: fits(&params, &settings.targets, experiment),
        status: format!("{:?} after {} iterations", r.status, r.iterations),
        converged: matches!(
            r.status,
            optimise::LeastSquaresStatus::Gradient
                | optimise::LeastSquaresStatus::Step
                | optimise::LeastSquaresStatus::Cost
        ),
        evaluations: r.evaluations,
        singular_values: r.singular_values,
    })
}
