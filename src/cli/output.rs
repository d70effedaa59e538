//! Output helpers shared by the subcommands: numbers for text, JSON and lines to the output
//! stream, the stability verdict's lines, and time histories as CSV through
//! [`crate::report`].

use super::options::CliError;
use crate::report;
use crate::study::StabilityScan;
use crate::study::device_opt::NamedStage;
use crate::study::experiment::{Metrics, TimeHistory};
use std::io::Write;
use std::path::Path;

/// A number for text output: plain decimals for ordinary magnitudes, scientific notation
/// beyond them (never a 300-digit decimal).
pub fn num(v: f64, decimals: usize) -> String {
    if v == 0.0 || (1e-4..1e7).contains(&v.abs()) {
        format!("{v:.decimals$}")
    } else {
        format!("{v:.4e}")
    }
}

/// Writes `value` as pretty JSON and a newline.
pub fn print_json(out: &mut dyn Write, value: &serde_json::Value) -> Result<(), CliError> {
    let text = serde_json::to_string_pretty(value).map_err(CliError::from)?;
    writeln!(out, "{text}").map_err(CliError::from)
}

/// Writes `line` and a newline.
pub fn write_line(out: &mut dyn Write, line: &str) -> Result<(), CliError> {
    writeln!(out, "{line}").map_err(CliError::from)
}

/// The scan's verdict: the stable and unstable intervals, then one line per crossing speed.
pub fn write_scan(
    out: &mut dyn Write,
    range: (f64, f64),
    scan: &StabilityScan,
) -> Result<(), CliError> {
    write_line(
        out,
        &format!(
            "speed range {}..{} m/s: {}",
            num(range.0, 3),
            num(range.1, 3),
            scan.status
        ),
    )?;
    for c in &scan.crossings {
        write_line(
            out,
            &format!(
                "  crossing at {} m/s ({})",
                num(c.speed, 6),
                if c.becomes_unstable {
                    "unstable above"
                } else {
                    "stable above"
                }
            ),
        )?;
    }
    Ok(())
}

/// Writes `h` (t and every state) as CSV.
pub fn write_csv(h: &TimeHistory, path: &Path) -> Result<(), CliError> {
    report::csv::write_file(h, path).map_err(CliError::from)
}

/// The stability verdict at speed `v` for any model: one JSON object (`keys` first, then the
/// scan's), or the modes under "modes at V = .. m/s (`label`):" and the scan's lines.
pub fn report_stability(
    out: &mut dyn Write,
    json: bool,
    keys: serde_json::Value,
    label: &str,
    v: f64,
    range: (f64, f64),
    scan: &StabilityScan,
) -> Result<(), CliError> {
    if json {
        let mut j = serde_json::json!({
            "speed": v,
            "eigenvalues": scan.eigenvalues,
            "modes": scan.modes,
            "critical_speed": scan.critical_speed,
            "status": scan.status,
            "scan": { "speed": scan.speed, "max_real_part": scan.max_real_part, "min_damping_ratio": scan.min_damping_ratio },
            "min_damping": scan.margin,
            "unstable_intervals": scan.unstable_intervals,
            "stable_intervals": scan.stable_intervals,
            "crossings": scan.crossings,
            "complete": scan.complete,
        });
        merge_keys(&mut j, keys);
        return print_json(out, &j);
    }
    write_line(out, &format!("modes at V = {} m/s ({label}):", num(v, 3)))?;
    for md in &scan.modes {
        write_line(
            out,
            &format!(
                "  {:>9} Hz   damping ratio {:>8}   Re {:>10} 1/s",
                num(md.frequency_hz, 3),
                num(md.damping_ratio, 4),
                num(md.real_part, 3)
            ),
        )?;
    }
    write_scan(out, range, scan)
}

/// Adds the keys of the object `from` to the object `into`.
pub fn merge_keys(into: &mut serde_json::Value, from: serde_json::Value) {
    if let (Some(a), serde_json::Value::Object(b)) = (into.as_object_mut(), from) {
        a.extend(b);
    }
}

/// One optimisation stage as printed.
#[derive(Debug, Clone)]
pub struct StageRow {
    /// The stage's name.
    pub name: &'static str,
    /// The values it returned, by name.
    pub values: Vec<(String, f64)>,
    /// ψ_peak there.
    pub psi_peak: f64,
    /// Its largest true relative constraint violation.
    pub max_violation: f64,
    /// Its evaluations.
    pub evaluations: usize,
    /// How it ended.
    pub status: String,
}

/// An optimisation's result as every `optimise` path prints it.
#[derive(Debug, Clone)]
pub struct OptimumView<'a> {
    /// What was optimised: the layout, `device '<expr>'` or the spec's model name.
    pub label: String,
    /// The unit of ψ (" rad", or "" for a spec file's output coordinate).
    pub unit: &'static str,
    /// Also give the device values k, c, b as top-level JSON keys (null where absent).
    pub flat_device: bool,
    /// The device values printed (every device parameter, varied or not).
    pub values: Vec<(String, f64)>,
    /// The optimum's metrics.
    pub metrics: &'a Metrics,
    /// Whether it meets the constraints.
    pub feasible: bool,
    /// Evaluations over all stages.
    pub evaluations: usize,
    /// The stages.
    pub stages: Vec<StageRow>,
    /// The constraints, as printed.
    pub constraints: String,
    /// The second-peak bound, if any.
    pub bound: Option<f64>,
    /// The settling-time limit (s).
    pub t_settle_max: f64,
}

fn values_json(values: &[(String, f64)]) -> serde_json::Value {
    serde_json::Value::Object(
        values
            .iter()
            .map(|(n, v)| (n.clone(), serde_json::json!(v)))
            .collect(),
    )
}

fn flat_device_json(values: &[(String, f64)]) -> serde_json::Value {
    let at = |n: &str| values.iter().find(|(m, _)| m == n).map(|(_, v)| *v);
    serde_json::json!({ "k": at("k"), "c": at("c"), "b": at("b") })
}

/// Prints an optimisation's result (JSON with `keys` first, or text) and returns
/// [`CliError::Infeasible`] after printing a result that meets no constraint, so that it
/// exits with code 2, marked INFEASIBLE wherever shown.
pub fn report_optimum(
    out: &mut dyn Write,
    json: bool,
    keys: serde_json::Value,
    v: &OptimumView<'_>,
) -> Result<(), CliError> {
    let m = v.metrics;
    let unit = v.unit;
    if json {
        let stages: Vec<serde_json::Value> = v
            .stages
            .iter()
            .map(|s| {
                let mut j = serde_json::json!({
                    "name": s.name, "device": values_json(&s.values),
                    "psi_peak": s.psi_peak, "max_violation": s.max_violation,
                    "evaluations": s.evaluations, "status": s.status,
                });
                if v.flat_device {
                    merge_keys(&mut j, flat_device_json(&s.values));
                }
                j
            })
            .collect();
        let mut j = serde_json::json!({
            "status": if v.feasible { "feasible" } else { "infeasible" },
            "feasible": v.feasible,
            "device": values_json(&v.values),
            "psi_peak": m.psi_peak,
            "t_settle": m.t_settle,
            "second_peak": m.second_peak,
            "second_peak_bound": v.bound,
            "t_settle_max": v.t_settle_max,
            "evaluations": v.evaluations,
            "stages": stages,
        });
        if v.flat_device {
            merge_keys(&mut j, flat_device_json(&v.values));
        }
        merge_keys(&mut j, keys);
        print_json(out, &j)?;
    } else {
        if !v.feasible {
            write_line(
                out,
                &format!(
                    "INFEASIBLE ({}): no device met {}; the best point found is not an optimum",
                    v.label, v.constraints
                ),
            )?;
        }
        for s in &v.stages {
            write_line(
                out,
                &format!(
                    "{:15} psi_peak {}{unit}  violation {:.2e}  {:4} evaluations  {}",
                    s.name,
                    num(s.psi_peak, 6),
                    s.max_violation,
                    s.evaluations,
                    s.status
                ),
            )?;
        }
        let shown: Vec<String> = v
            .values
            .iter()
            .map(|(n, x)| format!("{n} = {x:.4e}"))
            .collect();
        write_line(
            out,
            &format!(
                "{} ({}): {}",
                if v.feasible {
                    "optimum"
                } else {
                    "least-violating point (INFEASIBLE)"
                },
                v.label,
                shown.join(", ")
            ),
        )?;
        write_line(
            out,
            &format!(
                "psi_peak {}{unit}, t_settle {}, second peak {}{unit}; {}",
                num(m.psi_peak, 6),
                m.t_settle
                    .map_or("not settled".into(), |t| format!("{t:.5} s")),
                num(m.second_peak, 6),
                if v.feasible {
                    format!("feasible ({})", v.constraints)
                } else {
                    format!("INFEASIBLE: violates {}", v.constraints)
                }
            ),
        )?;
    }
    if v.feasible {
        Ok(())
    } else {
        Err(CliError::Infeasible {
            what: v.label.clone(),
            constraints: v.constraints.clone(),
        })
    }
}

/// The constraints of an optimisation as printed: `t_settle <= .. s[, second peak <= .. rad]`.
pub fn constraints_text(t_settle_max: f64, bound: Option<f64>) -> String {
    format!(
        "t_settle <= {} s{}",
        num(t_settle_max, 5),
        bound.map_or(String::new(), |b| format!(
            ", second peak <= {} rad",
            num(b, 6)
        ))
    )
}

/// The stages of a named optimum as printed.
pub fn stage_rows(stages: &[NamedStage]) -> Vec<StageRow> {
    stages
        .iter()
        .map(|s| StageRow {
            name: s.name,
            values: s.values.clone(),
            psi_peak: s.psi_peak,
            max_violation: s.max_violation,
            evaluations: s.evaluations,
            status: s.status.clone(),
        })
        .collect()
}
