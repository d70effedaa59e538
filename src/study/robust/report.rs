//! The robust optimisation's outputs: the table by speed, the JSON document and the figure of
//! ψ_peak against speed.

use super::RobustError;
use super::objective::{DeviceEvaluation, ScanVerdict, SpeedPoint};
use super::optimise::{Dp5Check, RobustOptimum, RobustStatus, StageSummary};
use crate::report::svg::{Plot, Series};
use serde::Serialize;
use std::collections::BTreeMap;
use std::io::Write;

/// A device shown beside the robust optimum.
#[derive(Debug, Clone)]
pub struct Compared {
    /// Its JSON key, e.g. `paper_s2`.
    pub key: String,
    /// Its label in the table and figure, e.g. `paper S2`.
    pub label: String,
    /// Its device values, by name.
    pub values: Vec<(String, f64)>,
    /// Its evaluation under the robust problem's constraints.
    pub evaluation: DeviceEvaluation,
}

fn settle(t: Option<f64>) -> String {
    t.map_or("—".into(), |t| format!("{t:.4}"))
}

fn device_text(values: &[(String, f64)]) -> String {
    values
        .iter()
        .map(|(n, v)| format!("{n} = {v:.4e}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The table: one row per grid speed, ψ_peak (rad) and t_settle (s) of every device; then
/// each device's worst case, constraint verdict and values.
pub fn write_table(
    out: &mut dyn Write,
    rows: &[&Compared],
    design_speed: f64,
) -> std::io::Result<()> {
    write!(out, "{:>8}", "V (m/s)")?;
    for r in rows {
        write!(out, " | {:^21}", r.label)?;
    }
    writeln!(out)?;
    write!(out, "{:>8}", "")?;
    for _ in rows {
        write!(out, " | {:>10} {:>10}", "psi_peak", "t_settle")?;
    }
    writeln!(out)?;
    let n = rows.first().map_or(0, |r| r.evaluation.by_speed.len());
    for i in 0..n {
        let v = rows[0].evaluation.by_speed[i].speed;
        let mark = if v == design_speed { "*" } else { " " };
        write!(out, "{v:>7.2}{mark}")?;
        for r in rows {
            let p = &r.evaluation.by_speed[i];
            write!(out, " | {:>10.6} {:>10}", p.psi_peak, settle(p.t_settle))?;
        }
        writeln!(out)?;
    }
    writeln!(out, "(* design speed; — not settled in the window)")?;
    for r in rows {
        let e = &r.evaluation;
        writeln!(
            out,
            "{:<18} worst psi_peak {:.6} rad at {:.2} m/s; {}; {}",
            r.label,
            e.worst_psi_peak,
            e.worst_speed,
            if e.feasible {
                "meets the robust constraints".to_string()
            } else {
                format!(
                    "violates the robust constraints (by {:.3e})",
                    e.max_violation()
                )
            },
            device_text(&r.values)
        )?;
    }
    Ok(())
}

/// The critical speeds line of a scan: every crossing, or "none in the range".
pub fn crossings_text(speeds: &[f64]) -> String {
    if speeds.is_empty() {
        "none in the range".into()
    } else {
        speeds
            .iter()
            .map(|v| format!("{v:.4} m/s"))
            .collect::<Vec<_>>()
            .join(", ")
    }
}

/// Values by name as one JSON object, in the order given.
fn by_name<S: serde::Serializer>(values: &&[(String, f64)], s: S) -> Result<S::Ok, S::Error> {
    s.collect_map(values.iter().map(|(n, v)| (n, v)))
}

/// A device's evaluation as JSON.
#[derive(Debug, Serialize)]
pub struct EvaluationJson<'a> {
    /// The device values, by name.
    #[serde(serialize_with = "by_name")]
    pub device: &'a [(String, f64)],
    /// The worst ψ_peak over the grid (rad).
    pub worst_psi_peak: f64,
    /// Where it is (m/s).
    pub worst_speed: f64,
    /// Every grid speed.
    pub by_speed: &'a [SpeedPoint],
    /// The design speed.
    pub design: &'a SpeedPoint,
    /// Whether every constraint holds.
    pub feasible: bool,
    /// The constraint values (> 0: violated).
    pub constraints: ConstraintsJson,
    /// The damping-margin scan over the range.
    pub margin_scan: &'a ScanVerdict,
    /// The degraded-damper scan, if checked.
    pub degraded_scan: &'a Option<ScanVerdict>,
}

/// The four robust constraints by name (`degraded` null when not checked).
#[derive(Debug, Serialize)]
pub struct ConstraintsJson {
    /// Settling at the design speed.
    pub design_settle: f64,
    /// Settling over the grid against the default device.
    pub grid_settle: f64,
    /// The damping margin over the range.
    pub margin: f64,
    /// Stability with degraded dampers.
    pub degraded: Option<f64>,
}

impl<'a> EvaluationJson<'a> {
    fn of(values: &'a [(String, f64)], e: &'a DeviceEvaluation) -> Self {
        EvaluationJson {
            device: values,
            worst_psi_peak: e.worst_psi_peak,
            worst_speed: e.worst_speed,
            by_speed: &e.by_speed,
            design: &e.design,
            feasible: e.feasible,
            constraints: ConstraintsJson {
                design_settle: e.constraints[0],
                grid_settle: e.constraints[1],
                margin: e.constraints[2],
                degraded: e.constraints[3].is_finite().then_some(e.constraints[3]),
            },
            margin_scan: &e.margin_scan,
            degraded_scan: &e.degraded_scan,
        }
    }
}

/// The JSON document (`robust.json` and `--json`): the robust optimum's fields at the top
/// level, the run's settings, the other devices under `"compared"` by key.
#[derive(Debug, Serialize)]
pub struct Document<'a, H: Serialize> {
    /// The robust optimum's evaluation.
    #[serde(flatten)]
    pub optimum: EvaluationJson<'a>,
    /// The optimised model's name.
    pub model: &'a str,
    /// The optimum's status.
    pub status: RobustStatus,
    /// Its critical speeds at the margin.
    pub critical_speeds: &'a [f64],
    /// Its speed intervals below the margin.
    pub unstable_intervals: &'a [[f64; 2]],
    /// Evaluations used.
    pub evaluations: usize,
    /// Exact-propagation steps spent by the optimisation.
    pub exact_steps: f64,
    /// Spectra its stability scans computed.
    pub spectra: usize,
    /// Whether its work budget ran out (then `status` is `cut_short`).
    pub budget_exhausted: bool,
    /// The optimiser's stages.
    pub stages: &'a [StageSummary],
    /// The DP5 re-check.
    pub dp5_check: &'a Dp5Check,
    /// The run's settings.
    pub settings: &'a H,
    /// The compared devices, by key.
    pub compared: BTreeMap<&'a str, EvaluationJson<'a>>,
}

/// The document of `optimum` of `model` beside `compared`, with the run's `settings`.
pub fn document<'a, H: Serialize>(
    model: &'a str,
    optimum: &'a RobustOptimum,
    compared: &'a [Compared],
    settings: &'a H,
) -> Document<'a, H> {
    let e = &optimum.evaluation;
    Document {
        optimum: EvaluationJson::of(&optimum.values, e),
        model,
        status: optimum.status,
        critical_speeds: &e.margin_scan.crossings,
        unstable_intervals: &e.margin_scan.unstable_intervals,
        evaluations: optimum.evaluations,
        exact_steps: optimum.exact_steps,
        spectra: optimum.spectra,
        budget_exhausted: optimum.budget_exhausted,
        stages: &optimum.stages,
        dp5_check: &optimum.dp5,
        settings,
        compared: compared
            .iter()
            .map(|c| (c.key.as_str(), EvaluationJson::of(&c.values, &c.evaluation)))
            .collect(),
    }
}

/// `value` as pretty JSON and a newline (the text of `robust.json`).
pub fn json_text<T: Serialize>(value: &T) -> Result<String, RobustError> {
    serde_json::to_string_pretty(value)
        .map(|t| t + "\n")
        .map_err(|e| RobustError::Input(e.to_string()))
}

/// The figure's SVG text: ψ_peak against speed for every device (points that could not be
/// computed are left out), the design speed marked.
pub fn figure_svg(rows: &[&Compared], design_speed: f64) -> Result<String, RobustError> {
    let mut plot = Plot::new()
        .title("Peak torsional angle over the roll-out")
        .x_label("V (m/s)")
        .y_label("ψ_peak (rad)")
        .vline(design_speed, Some("design speed"));
    for r in rows {
        let (x, y): (Vec<f64>, Vec<f64>) = r
            .evaluation
            .by_speed
            .iter()
            .filter(|p| p.psi_peak.is_finite())
            .map(|p| (p.speed, p.psi_peak))
            .unzip();
        if !x.is_empty() {
            plot.push_series(Series::line_markers(r.label.clone(), x, y));
        }
    }
    plot.to_svg()
        .map_err(|e| RobustError::Input(format!("the figure: {e}")))
}
