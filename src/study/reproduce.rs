//! The paper's study on the Fokker 100 gear, as data (rendered by [`crate::report`]):
//!
//! 1. the default system's ψ_peak, t_settle and Λ_max;
//! 2. the paper's reported devices evaluated on our gear (how well the model reproduces it);
//! 3. the geometry sweeps: ψ_peak with the wheel distance s and the trail e scaled by
//!    t_s*, t_e* ∈ [0.5, 1.5], plus the trail removed (t_e* = 0, the paper's "up to 14 %");
//! 4. S1 and S2 optimised from the default device under t_settle ≤ 0.110 s; S1† and S2† with
//!    the second peak also bounded — by the second peak that the paper's reported † device has
//!    on this gear (the paper prints no bound);
//! 5. the tyre deflection v₁ of the default, S1† and S2†;
//! 6. stability: the least-damped mode against speed and the critical speed.
//!
//! Improvements are quoted against our default's computed ψ_peak (the paper quotes them
//! against its printed 0.015 rad), so that they compare like with like on the same gear.

use super::device_opt::{self, Device, DeviceOptSettings, DeviceOptimum};
use super::experiment::{Experiment, ExperimentError, Metrics, TimeHistory};
use super::paper::{self, Case};
use super::stability::{
    StabilityError, StabilityMapData, StabilityScan, stability_map, stability_scan,
};
use crate::gear::model::ModelError;
use crate::gear::{GearParams, Layout};
use serde::Serialize;

/// One case of Tables 2 and 3, ours beside the paper's.
#[derive(Debug, Clone, Serialize)]
pub struct CaseResult {
    /// The key (`default`, `s1`, `s2`, `s1_dagger`, `s2_dagger`).
    pub key: &'static str,
    /// The paper's label.
    pub label: &'static str,
    /// Our ψ_peak (rad).
    pub psi_peak: f64,
    /// Its time (s).
    pub t_psi_peak: f64,
    /// Our t_settle (s) (null if not settled in the window).
    pub t_settle: Option<f64>,
    /// Our second peak (rad).
    pub second_peak: f64,
    /// Our Λ_max (fraction).
    pub lambda_max: f64,
    /// Our improvement over our default's ψ_peak (%).
    pub improvement_percent: f64,
    /// Our device spring (N m/rad).
    pub k: f64,
    /// Our device damper (N m s/rad).
    pub c: f64,
    /// Our device inerter (kg m²).
    pub b: f64,
    /// Whether our device meets the case's constraints.
    pub feasible: bool,
    /// The second-peak bound used (for † cases) (rad).
    pub second_peak_bound: Option<f64>,
    /// Evaluations the optimisation used (0 for the default).
    pub evaluations: usize,
    /// The optimisation's stages: (name, ψ_peak, max violation, evaluations, status).
    pub stages: Vec<(String, f64, f64, usize, String)>,
    /// The paper's numbers for this case.
    pub paper: PaperCase,
    /// The paper's reported device evaluated on our gear.
    pub paper_device: Evaluated,
}

/// The paper's row.
#[derive(Debug, Clone, Serialize)]
pub struct PaperCase {
    /// ψ_peak (rad).
    pub psi_peak: f64,
    /// t_settle (s).
    pub t_settle: f64,
    /// Improvement (%).
    pub improvement_percent: f64,
    /// Device spring.
    pub k: f64,
    /// Device damper.
    pub c: f64,
    /// Device inerter.
    pub b: f64,
}

/// A device's metrics on our gear.
#[derive(Debug, Clone, Serialize)]
pub struct Evaluated {
    /// ψ_peak (rad).
    pub psi_peak: f64,
    /// t_settle (s).
    pub t_settle: Option<f64>,
    /// Second peak (rad).
    pub second_peak: f64,
}

/// A geometry sweep.
#[derive(Debug, Clone, Serialize)]
pub struct Sweep {
    /// The scaled parameter (`s` or `e`).
    pub parameter: &'static str,
    /// The scale factors t*.
    pub scale: Vec<f64>,
    /// ψ_peak at each (rad).
    pub psi_peak: Vec<f64>,
    /// t_settle at each (s).
    pub t_settle: Vec<Option<f64>>,
    /// Improvement over t* = 1 (%).
    pub improvement_percent: Vec<f64>,
}

/// Everything `reproduce` computes.
#[derive(Debug, Clone, Serialize)]
pub struct StudyResults {
    /// The cases, in the paper's order.
    pub cases: Vec<CaseResult>,
    /// t_s* sweep.
    pub sweep_s: Sweep,
    /// t_e* sweep.
    pub sweep_e: Sweep,
    /// ψ_peak with the trail removed (t_e* = 0) (rad).
    pub psi_peak_e_removed: f64,
    /// Stability of the default system over speed.
    pub stability: StabilityScan,
    /// Stability of the default layout over speed × device damping.
    pub stability_map: StabilityMapData,
    /// The settling band half-width used (rad).
    pub band: f64,
    /// Time histories for the figures, by name (`psi_default`, ..., `ts_0.5`, ...).
    #[serde(skip)]
    pub histories: Vec<(String, Layout, TimeHistory)>,
}

/// Why the study could not run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StudyError {
    /// A response could not be evaluated.
    #[error("{0}")]
    Experiment(#[from] ExperimentError),
    /// An optimisation could not run.
    #[error("{0}")]
    Optimisation(#[from] device_opt::DeviceOptError),
    /// A stability scan or map failed.
    #[error("stability: {0}")]
    Stability(#[from] StabilityError),
    /// The model could not be built or evaluated.
    #[error(transparent)]
    Model(#[from] ModelError),
}

/// Samples per time history (0.5 s at 1 ms).
pub const HISTORY_SAMPLES: usize = 501;

/// Runs the whole study on gear `gear`; `progress` is told what is being done.
pub fn reproduce(
    gear: &GearParams,
    experiment: &Experiment,
    progress: &mut dyn FnMut(&str),
) -> Result<StudyResults, StudyError> {
    // Every case runs on this gear: resolve the band reference once.
    let experiment = &experiment.resolved(gear)?;
    let band = experiment.band(gear)?;
    let default_device = paper_device(Case::Default);
    let default_gear = default_device.fitted_to(gear);
    progress("default system");
    let default = experiment.evaluate(&default_gear, Layout::Default)?;
    let reference = default.psi_peak;

    let mut cases = vec![case_result(
        Case::Default,
        default_device,
        &default,
        reference,
        None,
        None,
        experiment,
        gear,
    )?];
    let mut histories = vec![(
        "default".to_string(),
        Layout::Default,
        experiment.time_history(&default_gear, Layout::Default, HISTORY_SAMPLES)?,
    )];
    for case in [Case::S1, Case::S2, Case::S1Dagger, Case::S2Dagger] {
        progress(&format!("optimising {}", case.label()));
        let bound = if case.is_dagger() {
            Some(
                experiment
                    .psi(&paper_device(case).fitted_to(gear), case.layout())?
                    .second_peak,
            )
        } else {
            None
        };
        let settings = DeviceOptSettings {
            second_peak_max: bound,
            ..Default::default()
        };
        let opt = device_opt::optimise_device(
            gear,
            case.layout(),
            default_device,
            experiment,
            &settings,
        )?;
        histories.push((
            case.key().to_string(),
            case.layout(),
            experiment.time_history(&opt.device.fitted_to(gear), case.layout(), HISTORY_SAMPLES)?,
        ));
        cases.push(case_result(
            case,
            opt.device,
            &opt.metrics,
            reference,
            bound,
            Some(&opt),
            experiment,
            gear,
        )?);
    }

    progress("geometry sweeps");
    let scale: Vec<f64> = (0..=20).map(|i| 0.5 + 0.05 * i as f64).collect();
    let sweep_s = sweep("s", &scale, &default_gear, experiment)?;
    let sweep_e = sweep("e", &scale, &default_gear, experiment)?;
    for ts in [0.5, 1.5] {
        let p = GearParams {
            s: gear.s * ts,
            ..default_gear
        };
        histories.push((
            format!("ts_{ts}"),
            Layout::Default,
            experiment.time_history(&p, Layout::Default, HISTORY_SAMPLES)?,
        ));
    }
    let psi_peak_e_removed = experiment
        .psi(
            &GearParams {
                e: 0.0,
                ..default_gear
            },
            Layout::Default,
        )?
        .peak;

    progress("stability scan");
    let stability = stability_scan(&default_gear, Layout::Default, (1.0, 150.0))?;
    let speed: Vec<f64> = (0..40).map(|i| 5.0 + 145.0 * i as f64 / 39.0).collect();
    let c: Vec<f64> = (0..30)
        .map(|i| 10f64.powf(2.5 + 2.5 * i as f64 / 29.0))
        .collect();
    let stability_map = stability_map(&default_gear, Layout::Default, &c, &speed)?;

    Ok(StudyResults {
        cases,
        sweep_s,
        sweep_e,
        psi_peak_e_removed,
        stability,
        stability_map,
        band,
        histories,
    })
}

/// The paper's reported device of `case`.
pub fn paper_device(case: Case) -> Device {
    let r = paper::reported(case);
    Device {
        k: r.k,
        c: r.c,
        b: r.b,
    }
}

#[allow(clippy::too_many_arguments)]
fn case_result(
    case: Case,
    device: Device,
    m: &Metrics,
    reference: f64,
    bound: Option<f64>,
    opt: Option<&DeviceOptimum>,
    experiment: &Experiment,
    gear: &GearParams,
) -> Result<CaseResult, StudyError> {
    let r = paper::reported(case);
    let theirs = experiment.psi(&paper_device(case).fitted_to(gear), case.layout())?;
    Ok(CaseResult {
        key: case.key(),
        label: case.label(),
        psi_peak: m.psi_peak,
        t_psi_peak: m.t_psi_peak,
        t_settle: m.t_settle,
        second_peak: m.second_peak,
        lambda_max: m.lambda_max,
        improvement_percent: 100.0 * (reference - m.psi_peak) / reference,
        k: device.k,
        c: device.c,
        b: device.b,
        feasible: opt.is_none_or(|o| o.feasible),
        second_peak_bound: bound,
        evaluations: opt.map_or(0, |o| o.evaluations),
        stages: opt.map_or_else(Vec::new, |o| {
            o.stages
                .iter()
                .map(|s| {
                    (
                        s.name.to_string(),
                        s.psi_peak,
                        s.max_violation,
                        s.evaluations,
                        s.status.clone(),
                    )
                })
                .collect()
        }),
        paper: PaperCase {
            psi_peak: r.psi_peak.value,
            t_settle: r.t_settle.value,
            improvement_percent: r.improvement_percent,
            k: r.k,
            c: r.c,
            b: r.b,
        },
        paper_device: Evaluated {
            psi_peak: theirs.peak,
            t_settle: theirs.settling_time(),
            second_peak: theirs.second_peak,
        },
    })
}

/// ψ_peak with parameter `name` (`s` or `e`) of the default system scaled by each factor.
pub fn sweep(
    name: &'static str,
    scale: &[f64],
    default_gear: &GearParams,
    experiment: &Experiment,
) -> Result<Sweep, StudyError> {
    let nominal = default_gear.get(name).unwrap_or(f64::NAN);
    let base = experiment.psi(default_gear, Layout::Default)?.peak;
    let mut psi_peak = Vec::new();
    let mut t_settle = Vec::new();
    for &t in scale {
        let mut p = *default_gear;
        p.set(name, nominal * t);
        let m = experiment.psi(&p, Layout::Default)?;
        psi_peak.push(m.peak);
        t_settle.push(m.settling_time());
    }
    Ok(Sweep {
        parameter: name,
        scale: scale.to_vec(),
        improvement_percent: psi_peak.iter().map(|v| 100.0 * (base - v) / base).collect(),
        psi_peak,
        t_settle,
    })
}
