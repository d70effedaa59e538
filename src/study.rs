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

use crate::device_opt::{self, Device, DeviceOptSettings, DeviceOptimum};
use crate::experiment::{Experiment, ExperimentError, Metrics, TimeHistory};
use crate::fokker::{self, GearBuild};
use crate::gear::model::{FixedLinear, GearModel, ModelError};
use crate::gear::{GearParams, Layout};
use crate::paper::{self, Case};
use nalgebra::SMatrix;
use serde::Serialize;
use solver::LinearModel;
use solver::stability;
use solver::{ScanSettings, ScanStatus};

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

/// The least-damped mode against speed.
#[derive(Debug, Clone, Serialize)]
pub struct StabilityScan {
    /// Speeds (m/s).
    pub speed: Vec<f64>,
    /// max Re λ at each (1/s).
    pub max_real_part: Vec<f64>,
    /// Minimum damping ratio at each.
    pub min_damping_ratio: Vec<f64>,
    /// The critical speed in the range (m/s): the lowest speed at which the least-damped mode
    /// crosses the margin into instability, if it does in the range.
    pub critical_speed: Option<f64>,
    /// What the search found, in words.
    pub status: String,
    /// The damping-ratio margin the intervals are judged by (0: the imaginary axis).
    pub margin: f64,
    /// Speed intervals (m/s) in which every mode's damping ratio exceeds the margin.
    pub stable_intervals: Vec<[f64; 2]>,
    /// Speed intervals (m/s) in which some mode's damping ratio is below the margin.
    pub unstable_intervals: Vec<[f64; 2]>,
    /// Every crossing speed (m/s), in increasing order, with its direction.
    pub crossings: Vec<CrossingSummary>,
    /// False if the scan was cut short or a sub-interval could not be certified (see `status`).
    pub complete: bool,
    /// Eigenvalues [re, im] at the nominal speed.
    pub eigenvalues: Vec<[f64; 2]>,
    /// The modes at the nominal speed (one per real eigenvalue or conjugate pair), least
    /// damped first.
    pub modes: Vec<ModeSummary>,
}

/// A speed at which the least-damped mode crosses the margin.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct CrossingSummary {
    /// The speed (m/s).
    pub speed: f64,
    /// True if stable below and unstable above.
    pub becomes_unstable: bool,
}

/// One mode of the state matrix, from `solver::stability::modes`.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct ModeSummary {
    /// Damped frequency (Hz).
    pub frequency_hz: f64,
    /// Damping ratio ζ = −Re λ / |λ|.
    pub damping_ratio: f64,
    /// Re λ (1/s).
    pub real_part: f64,
}

/// max Re λ of the default layout over speed × device damping c.
#[derive(Debug, Clone, Serialize)]
pub struct StabilityMapData {
    /// Speeds V (m/s) (columns).
    pub speed: Vec<f64>,
    /// Device damping c (N m s/rad) (rows).
    pub c: Vec<f64>,
    /// max Re λ (1/s) at (c(i), speed(j)), row-major at i · speed.len() + j.
    pub max_real_part: Vec<f64>,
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
    /// The stability analysis failed.
    #[error("stability: {0}")]
    Stability(String),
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

/// The least-damped mode of `layout` against speed over `range`, and the critical speed.
pub fn stability_scan(
    gear: &GearParams,
    layout: Layout,
    range: (f64, f64),
) -> Result<StabilityScan, StudyError> {
    stability_scan_margin(gear, layout, range, 0.0)
}

/// [`stability_scan`] judged by a damping-ratio margin ζ_min ∈ [0, 1): unstable where some
/// mode's damping ratio is below it.
pub fn stability_scan_margin(
    gear: &GearParams,
    layout: Layout,
    range: (f64, f64),
    margin: f64,
) -> Result<StabilityScan, StudyError> {
    check_speed_range(range)?;
    let model =
        fokker::build(gear, layout, fokker::Backend::Generated).map_err(StudyError::Stability)?;
    crate::with_gear_model!(&model, m => scan_model(m, gear, range, margin))
}

/// max Re λ of `layout` over device damping `c` × speed `speed` (other parameters of `gear`).
pub fn stability_map(
    gear: &GearParams,
    layout: Layout,
    c: &[f64],
    speed: &[f64],
) -> Result<StabilityMapData, StudyError> {
    if let Some(bad) = c
        .iter()
        .chain(speed)
        .find(|v| !(v.is_finite() && **v > 0.0))
    {
        return Err(StudyError::Stability(format!(
            "stability map: damping and speed values must be positive, got {bad}"
        )));
    }
    let model =
        fokker::build(gear, layout, fokker::Backend::default()).map_err(StudyError::Stability)?;
    crate::with_gear_model!(&model, m => map_model(m, gear, c, speed))
}

fn map_model<const N: usize, M: GearBuild + LinearModel<N>>(
    _m: &M,
    gear: &GearParams,
    c: &[f64],
    speed: &[f64],
) -> Result<StabilityMapData, StudyError> {
    let a_of = |c: f64, v: f64| state_matrix_of::<N, M>(&GearParams { c, V: v, ..*gear });
    let map = stability::stability_map(a_of, c, speed)
        .map_err(|e| StudyError::Stability(e.to_string()))?;
    Ok(StabilityMapData {
        speed: map.p2,
        c: map.p1,
        max_real_part: map.max_real_part,
    })
}

/// The state matrix of model type `M` at `p`. Callers validate the swept values first, so the
/// model builds; if it did not, the NaN matrix returned is rejected by the solver as non-finite,
/// never used.
fn state_matrix_of<const N: usize, M: GearBuild + LinearModel<N>>(
    p: &GearParams,
) -> SMatrix<f64, N, N> {
    M::build(p)
        .map(|m| m.state_matrix())
        .unwrap_or_else(|_| SMatrix::from_element(f64::NAN))
}

fn scan_model<const N: usize, M: GearBuild + LinearModel<N>>(
    m: &M,
    gear: &GearParams,
    range: (f64, f64),
    margin: f64,
) -> Result<StabilityScan, StudyError> {
    let a_at = |v: f64| state_matrix_of::<N, M>(&GearParams { V: v, ..*gear });
    scan_with(a_at, &m.state_matrix(), range, margin)
}

/// The stability scan of any gear model over the speed `V` in `range`; the modes and
/// eigenvalues are those at the model's own speed.
pub fn stability_scan_of(
    model: &dyn GearModel,
    range: (f64, f64),
) -> Result<StabilityScan, StudyError> {
    stability_scan_of_margin(model, range, 0.0)
}

/// [`stability_scan_of`] judged by a damping-ratio margin ζ_min ∈ [0, 1).
pub fn stability_scan_of_margin(
    model: &dyn GearModel,
    range: (f64, f64),
    margin: f64,
) -> Result<StabilityScan, StudyError> {
    check_speed_range(range)?;
    if model.get("V").is_none() {
        return Err(StudyError::Stability(format!(
            "{} has no speed parameter 'V' to scan",
            model.name()
        )));
    }
    let err = |e: ModelError| StudyError::Stability(e.to_string());
    crate::with_state_count!(model.state_count(), N => {
        let nominal = FixedLinear::<N>::of(model).map_err(err)?.a;
        let a_at = |v: f64| {
            let mut m = model.boxed_clone();
            // A speed the model rejects gives a NaN matrix, which the solver rejects as
            // non-finite (never used as a result).
            m.set("V", v)
                .and_then(|()| FixedLinear::<N>::of(m.as_ref()))
                .map(|l| l.a)
                .unwrap_or_else(|_| SMatrix::from_element(f64::NAN))
        };
        scan_with(a_at, &nominal, range, margin)
    })
}

fn scan_with<const N: usize>(
    a_at: impl Fn(f64) -> SMatrix<f64, N, N>,
    nominal: &SMatrix<f64, N, N>,
    range: (f64, f64),
    margin: f64,
) -> Result<StabilityScan, StudyError> {
    let err = |e: solver::SolverError| StudyError::Stability(e.to_string());
    let settings = ScanSettings::builder()
        .min_damping_ratio(margin)
        .build()
        .map_err(err)?;
    let search = solver::scan_stability(&a_at, range.0, range.1, &settings).map_err(err)?;
    let crossings: Vec<CrossingSummary> = search
        .crossings
        .iter()
        .map(|c| CrossingSummary {
            speed: c.at,
            becomes_unstable: c.becomes_unstable,
        })
        .collect();
    let critical_speed = crossings
        .iter()
        .find(|c| c.becomes_unstable)
        .map(|c| c.speed);
    let complete = search.is_complete() && search.unresolved.is_empty();
    let status = scan_status(&search, margin);
    let samples: Vec<(f64, f64)> = search.samples.clone();
    let search = SpeedSamples {
        scan: samples,
        stable_intervals: search.stable_intervals(),
        unstable_intervals: search.unstable_intervals(),
    };
    let mut min_damping_ratio = Vec::new();
    for &(v, _) in &search.scan {
        min_damping_ratio.push(stability::min_damping_ratio(&a_at(v)).map_err(err)?);
    }
    let eigenvalues = stability::eigenvalues(nominal)
        .map_err(err)?
        .iter()
        .map(|z| [z.re, z.im])
        .collect();
    let modes = stability::modes(nominal)
        .map_err(err)?
        .iter()
        .map(|md| ModeSummary {
            frequency_hz: md.frequency_hz,
            damping_ratio: md.damping_ratio,
            real_part: md.eigenvalue.re,
        })
        .collect();
    Ok(StabilityScan {
        speed: search.scan.iter().map(|s| s.0).collect(),
        max_real_part: search
            .scan
            .iter()
            .map(|&(v, g)| {
                // For the zero margin the scan's indicator is max Re λ itself.
                if margin == 0.0 {
                    g
                } else {
                    stability::max_real_part(&a_at(v)).unwrap_or(f64::NAN)
                }
            })
            .collect(),
        min_damping_ratio,
        critical_speed,
        status,
        margin,
        stable_intervals: search.stable_intervals,
        unstable_intervals: search.unstable_intervals,
        crossings,
        complete,
        eigenvalues,
        modes,
    })
}

/// The scan's samples and verdicts, detached from the solver's type.
struct SpeedSamples {
    scan: Vec<(f64, f64)>,
    stable_intervals: Vec<[f64; 2]>,
    unstable_intervals: Vec<[f64; 2]>,
}

/// The scan's verdict in words: the intervals with their crossing speeds, and whether the
/// scan was cut short.
fn scan_status(scan: &solver::StabilityScan, margin: f64) -> String {
    let what = if margin > 0.0 {
        format!("damping ratio above {margin}")
    } else {
        "stable".to_string()
    };
    let not = if margin > 0.0 {
        format!("damping ratio below {margin}")
    } else {
        "unstable".to_string()
    };
    let parts: Vec<String> = scan
        .intervals
        .iter()
        .map(|i| {
            format!(
                "{} from {} to {} m/s{}",
                if i.stable { &what } else { &not },
                fmt_speed(i.lo),
                fmt_speed(i.hi),
                if i.certified { "" } else { " (not certified)" }
            )
        })
        .collect();
    let mut s = parts.join("; ");
    if scan.status != ScanStatus::Complete {
        s.push_str(&format!("; {}", scan.status));
    }
    s
}

/// A speed to 6 significant digits, without trailing noise from the root finder.
fn fmt_speed(v: f64) -> String {
    let s = format!("{v:.6e}");
    // Plain decimals only for ordinary magnitudes: 1e-31 must not print 31 zeros.
    match s.parse::<f64>() {
        Ok(x) if x == 0.0 || (1e-4..1e7).contains(&x.abs()) => format!("{x}"),
        _ => s,
    }
}

fn check_speed_range(range: (f64, f64)) -> Result<(), StudyError> {
    if range.0 > 0.0 && range.0 < range.1 && range.1.is_finite() {
        Ok(())
    } else {
        Err(StudyError::Stability(format!(
            "speed range {}:{} must be increasing and positive (Ω = V / r needs V > 0)",
            range.0, range.1
        )))
    }
}
