//! Stability of any gear model: the eigenvalues and modes of its state matrix A at its own
//! speed, the least-damped mode against the speed V (every crossing of Re λ = 0, or of a
//! damping-ratio margin ζ_min, located by the solver's adaptive scan), and max Re λ over a
//! grid of device damping c × speed V. A speed or damping the model rejects gives a NaN
//! matrix, which the solver refuses as non-finite: it is never read as a result.

use crate::gear::model::{FixedLinear, GearModel, ModelError};
use crate::gear::{GearParams, Layout};
use nalgebra::SMatrix;
use serde::Serialize;
use solver::stability;
use solver::{ScanSettings, ScanStatus};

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
    /// Neutral modes: eigenvalues zero at every speed (a free coordinate of the device), left
    /// out of the verdict (`solver::scan`, *Neutral modes*); the intervals then judge the
    /// other modes.
    pub neutral_modes: usize,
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

/// Why a stability scan or map could not run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StabilityError {
    /// The solver's stability analysis failed.
    #[error("{0}")]
    Solver(#[from] solver::SolverError),
    /// The model's state matrix could not be formed along a scan.
    #[error("{0}")]
    Model(#[from] ModelError),
    /// The speed range is not increasing and positive.
    #[error(
        "stability: speed range {lo}:{hi} must be increasing and positive (Ω = V / r needs V > 0)"
    )]
    SpeedRange {
        /// Its lower end (m/s).
        lo: f64,
        /// Its upper end (m/s).
        hi: f64,
    },
    /// A value of a stability map's grid is not positive and finite.
    #[error("stability map: damping and speed values must be positive, got {0}")]
    MapValue(f64),
    /// The model has no parameter to scan.
    #[error("{model} has no {what} parameter '{name}' to scan")]
    NoScanParameter {
        /// The model's name.
        model: String,
        /// What the parameter means (speed, damping).
        what: &'static str,
        /// The parameter's name.
        name: &'static str,
    },
}

/// The least-damped mode of the built-in gear's `layout` preset at `gear` against speed over
/// `range`, and the critical speed.
pub fn stability_scan(
    gear: &GearParams,
    layout: Layout,
    range: (f64, f64),
) -> Result<StabilityScan, StabilityError> {
    stability_scan_margin(gear, layout, range, 0.0)
}

/// [`stability_scan`] judged by a damping-ratio margin ζ_min ∈ [0, 1): unstable where some
/// mode's damping ratio is below it.
pub fn stability_scan_margin(
    gear: &GearParams,
    layout: Layout,
    range: (f64, f64),
    margin: f64,
) -> Result<StabilityScan, StabilityError> {
    check_speed_range(range)?;
    let model = crate::gear::preset(layout, gear).map_err(StabilityError::Model)?;
    stability_scan_of_margin(model.as_ref(), range, margin)
}

/// max Re λ of the built-in gear's `layout` preset at `gear` over device damping `c` × speed
/// `speed` (see [`stability_map_of`]).
pub fn stability_map(
    gear: &GearParams,
    layout: Layout,
    c: &[f64],
    speed: &[f64],
) -> Result<StabilityMapData, StabilityError> {
    let model = crate::gear::preset(layout, gear).map_err(StabilityError::Model)?;
    stability_map_of(model.as_ref(), c, speed)
}

/// max Re λ of any gear model over its damping parameter `c` × its speed `V` (its other
/// parameters as they are).
pub fn stability_map_of(
    model: &dyn GearModel,
    c: &[f64],
    speed: &[f64],
) -> Result<StabilityMapData, StabilityError> {
    if let Some(bad) = c
        .iter()
        .chain(speed)
        .find(|v| !(v.is_finite() && **v > 0.0))
    {
        return Err(StabilityError::MapValue(*bad));
    }
    for (what, name) in [("damping", "c"), ("speed", "V")] {
        if model.get(name).is_none() {
            return Err(StabilityError::NoScanParameter {
                model: model.name(),
                what,
                name,
            });
        }
    }
    crate::with_state_count!(model.state_count(), N => {
        let a_of = |c: f64, v: f64| {
            let mut m = model.boxed_clone();
            state_matrix_or_nan::<N>(
                m.set_all(&[("c".to_string(), c), ("V".to_string(), v)]).map(|()| m.as_ref()),
            )
        };
        let map = stability::stability_map(a_of, c, speed)?;
        Ok(StabilityMapData {
            speed: map.p2,
            c: map.p1,
            max_real_part: map.max_real_part,
        })
    })
}

/// The state matrix of a model that was set, or NaN where it could not be: callers validate
/// the swept values first, and a NaN matrix is rejected by the solver as non-finite, never
/// used as a result.
fn state_matrix_or_nan<const N: usize>(
    model: Result<&dyn GearModel, ModelError>,
) -> SMatrix<f64, N, N> {
    model
        .and_then(FixedLinear::<N>::of)
        .map(|l| l.a)
        .unwrap_or_else(|_| SMatrix::from_element(f64::NAN))
}

/// The stability scan of any gear model over the speed `V` in `range`; the modes and
/// eigenvalues are those at the model's own speed.
pub fn stability_scan_of(
    model: &dyn GearModel,
    range: (f64, f64),
) -> Result<StabilityScan, StabilityError> {
    stability_scan_of_margin(model, range, 0.0)
}

/// [`stability_scan_of`] judged by a damping-ratio margin ζ_min ∈ [0, 1).
pub fn stability_scan_of_margin(
    model: &dyn GearModel,
    range: (f64, f64),
    margin: f64,
) -> Result<StabilityScan, StabilityError> {
    check_speed_range(range)?;
    if model.get("V").is_none() {
        return Err(StabilityError::NoScanParameter {
            model: model.name(),
            what: "speed",
            name: "V",
        });
    }
    crate::with_state_count!(model.state_count(), N => {
        let nominal = FixedLinear::<N>::of(model).map_err(StabilityError::Model)?.a;
        let a_at = |v: f64| {
            let mut m = model.boxed_clone();
            state_matrix_or_nan::<N>(m.set("V", v).map(|()| m.as_ref()))
        };
        scan_with(a_at, &nominal, range, margin)
    })
}

fn scan_with<const N: usize>(
    a_at: impl Fn(f64) -> SMatrix<f64, N, N>,
    nominal: &SMatrix<f64, N, N>,
    range: (f64, f64),
    margin: f64,
) -> Result<StabilityScan, StabilityError> {
    let settings = ScanSettings::builder().min_damping_ratio(margin).build()?;
    let search = solver::scan_stability(&a_at, range.0, range.1, &settings)?;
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
    let neutral = search.neutral_modes;
    let samples: Vec<(f64, f64)> = search.samples.clone();
    let search = SpeedSamples {
        scan: samples,
        stable_intervals: search.stable_intervals(),
        unstable_intervals: search.unstable_intervals(),
    };
    let mut min_damping_ratio = Vec::new();
    for &(v, _) in &search.scan {
        // The neutral modes' damping ratio is round-off (±1 or 0): left out, as in the scan.
        let spec = solver::without_neutral(&stability::eigenvalues(&a_at(v))?, neutral);
        min_damping_ratio.push(
            spec.iter()
                .map(|&z| stability::Mode::from_eigenvalue(z).damping_ratio)
                .fold(f64::INFINITY, f64::min),
        );
    }
    let eigenvalues = stability::eigenvalues(nominal)?
        .iter()
        .map(|z| [z.re, z.im])
        .collect();
    let modes = stability::modes(nominal)?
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
                    stability::eigenvalues(&a_at(v))
                        .map(|s| {
                            solver::without_neutral(&s, neutral)
                                .iter()
                                .map(|z| z.re)
                                .fold(f64::NEG_INFINITY, f64::max)
                        })
                        .unwrap_or(f64::NAN)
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
        neutral_modes: neutral,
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
    match scan.neutral_modes {
        0 => {}
        1 => s.push_str(
            "; neutral mode (zero eigenvalue) present at every speed: the device has a free coordinate (left out of the verdict)",
        ),
        k => s.push_str(&format!(
            "; {k} neutral modes (zero eigenvalues) present at every speed: the device has a free coordinate (left out of the verdict)"
        )),
    }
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

fn check_speed_range(range: (f64, f64)) -> Result<(), StabilityError> {
    if range.0 > 0.0 && range.0 < range.1 && range.1.is_finite() {
        Ok(())
    } else {
        Err(StabilityError::SpeedRange {
            lo: range.0,
            hi: range.1,
        })
    }
}
