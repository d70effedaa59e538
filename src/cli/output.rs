//! The subcommands' results and their output: one `#[derive(Serialize)]` struct per result
//! ([`SimulateReport`], [`StabilityReport`], [`OptimiseReport`]), which `--json` prints through
//! serde_json and whose `write_text` prints the text output from the same fields; numbers for
//! text; and time histories as CSV through [`crate::report`].
//!
//! Every report starts with the keys of its [`Subject`] (what was run: `layout`, and for a
//! run-time device or a spec file `expression`, `device`, `spec`, `model`, `output`), flattened
//! into the same JSON object. Values by name ([`Values`]) are one JSON object in the model's
//! order; a non-finite number is `null` (serde_json's rule).

use super::options::CliError;
use crate::report;
use crate::study::StabilityScan;
use crate::study::certified::KktReport;
use crate::study::device_opt::NamedStage;
use crate::study::experiment::{Metrics, TimeHistory};
use crate::study::stability::{CrossingSummary, ModeSummary};
use serde::Serialize;
use serde::ser::{SerializeMap, Serializer};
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
pub fn print_json<T: Serialize + ?Sized>(out: &mut dyn Write, value: &T) -> Result<(), CliError> {
    let text = serde_json::to_string_pretty(value).map_err(CliError::from)?;
    writeln!(out, "{text}").map_err(CliError::from)
}

/// Writes `line` and a newline.
pub fn write_line(out: &mut dyn Write, line: &str) -> Result<(), CliError> {
    writeln!(out, "{line}").map_err(CliError::from)
}

/// Writes `h` (t and every state) as CSV.
pub fn write_csv(h: &TimeHistory, path: &Path) -> Result<(), CliError> {
    report::csv::write_file(h, path).map_err(CliError::from)
}

/// Values by name, in the model's order; one JSON object (`{"k": 1.85e5, "c": 7400.0}`).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Values(pub Vec<(String, f64)>);

impl Values {
    /// The value of `name`, if present.
    pub fn get(&self, name: &str) -> Option<f64> {
        self.0.iter().find(|(n, _)| n == name).map(|(_, v)| *v)
    }

    /// The values as text: `k = 1.8500e5, c = 7.4000e3`.
    pub fn text(&self) -> String {
        self.0
            .iter()
            .map(|(n, v)| format!("{n} = {v:.4e}"))
            .collect::<Vec<_>>()
            .join(", ")
    }
}

impl Serialize for Values {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let mut map = serializer.serialize_map(Some(self.0.len()))?;
        for (name, value) in &self.0 {
            map.serialize_entry(name, value)?;
        }
        map.end()
    }
}

/// The device values `k`, `c`, `b` as top-level keys, `null` where the device has none (the
/// built-in layouts' names, kept beside `device` for scripts written against them).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FlatDevice {
    /// The spring stiffness k (N m/rad).
    pub k: Option<f64>,
    /// The damping c (N m s/rad).
    pub c: Option<f64>,
    /// The inertance b (kg m²).
    pub b: Option<f64>,
}

impl FlatDevice {
    /// `k`, `c`, `b` of `values`.
    pub fn of(values: &Values) -> Self {
        FlatDevice {
            k: values.get("k"),
            c: values.get("c"),
            b: values.get("b"),
        }
    }
}

/// What a command ran on: the first keys of its JSON object.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct Subject {
    /// The layout's name, `device` (a `--device` expression) or `spec` (a `--spec` file).
    pub layout: String,
    /// The `--device` expression.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub expression: Option<String>,
    /// The device's values (where the result is not itself a device).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub device: Option<Values>,
    /// The device values as top-level `k`, `c`, `b` (where the result is not itself a device).
    #[serde(flatten)]
    pub flat: Option<FlatDevice>,
    /// The `--spec` file, as given.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub spec: Option<String>,
    /// The spec file's model name.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub model: Option<String>,
    /// The spec file's measured coordinate.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub output: Option<String>,
}

impl Subject {
    /// A built-in layout (or `device`/`spec`, to be completed by the caller).
    pub fn layout(name: &str) -> Self {
        Subject {
            layout: name.to_string(),
            ..Default::default()
        }
    }
}

/// `shimmy simulate`'s result: the metrics of one response and the eigenvalues.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SimulateReport {
    /// What was simulated.
    #[serde(flatten)]
    pub subject: Subject,
    /// ψ_peak (rad, or the spec file output's unit).
    pub psi_peak: f64,
    /// Time of ψ_peak (s).
    pub t_psi_peak: f64,
    /// t_settle (s); `None` if not settled in the window.
    pub t_settle: Option<f64>,
    /// The settling band's half-width.
    pub band: f64,
    /// The second peak.
    pub second_peak: f64,
    /// `complete`, or `partial` for a DP5/RK4 run that stopped early.
    pub status: &'static str,
    /// How the run ended, in words.
    pub status_detail: String,
    /// Where a partial run stopped (s).
    pub t_reached: Option<f64>,
    /// The state matrix's eigenvalues, as `[re, im]` pairs (1/s).
    pub eigenvalues: Vec<[f64; 2]>,
    /// Λ_max as a fraction, where the model defines Λ.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lambda_max: Option<f64>,
    /// max |v₁| (m), where the model defines v₁.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub v1_max: Option<f64>,
    /// The text output's first line (what was simulated, with its device values).
    #[serde(skip)]
    pub header: String,
    /// The unit of ψ in text (" rad", or "" for a spec file's output coordinate).
    #[serde(skip)]
    pub unit: &'static str,
}

impl SimulateReport {
    /// The report of a response with metrics `m`.
    pub fn new(
        subject: Subject,
        m: &Metrics,
        lambda_max: Option<f64>,
        v1_max: Option<f64>,
        eigenvalues: Vec<[f64; 2]>,
    ) -> Self {
        SimulateReport {
            subject,
            psi_peak: m.psi_peak,
            t_psi_peak: m.t_psi_peak,
            t_settle: m.t_settle,
            band: m.band,
            second_peak: m.second_peak,
            status: if m.is_complete() {
                "complete"
            } else {
                "partial"
            },
            status_detail: m.status.to_string(),
            t_reached: m.status.stopped_at(),
            eigenvalues,
            lambda_max,
            v1_max,
            header: String::new(),
            unit: " rad",
        }
    }

    /// Whether the run covered the whole window.
    pub fn is_complete(&self) -> bool {
        self.status == "complete"
    }

    /// The text output.
    pub fn write_text(&self, out: &mut dyn Write) -> Result<(), CliError> {
        let unit = self.unit;
        let status = if self.is_complete() {
            "complete".to_string()
        } else {
            format!("PARTIAL: {}", self.status_detail)
        };
        write_line(out, &self.header)?;
        write_line(out, &format!("status      {status}"))?;
        write_line(
            out,
            &format!(
                "psi_peak    {}{unit} at {} s",
                num(self.psi_peak, 6),
                num(self.t_psi_peak, 4)
            ),
        )?;
        write_line(
            out,
            &format!(
                "t_settle    {} (band ±{}{unit})",
                match (self.is_complete(), self.t_settle) {
                    (false, _) => "unknown (the run stopped early)".to_string(),
                    (true, None) => "not settled in the window".to_string(),
                    (true, Some(t)) => format!("{t:.5} s"),
                },
                num(self.band, 5)
            ),
        )?;
        write_line(
            out,
            &format!("second peak {}{unit}", num(self.second_peak, 6)),
        )?;
        if let Some(l) = self.lambda_max {
            write_line(out, &format!("lambda_max  {} %", num(100.0 * l, 3)))?;
        }
        if let Some(x) = self.v1_max {
            write_line(out, &format!("v1_max      {} m", num(x, 6)))?;
        }
        let max_re = self
            .eigenvalues
            .iter()
            .map(|z| z[0])
            .fold(f64::NEG_INFINITY, f64::max);
        write_line(
            out,
            &format!(
                "max Re(eigenvalue) {} 1/s ({})",
                num(max_re, 3),
                if max_re < 0.0 { "stable" } else { "UNSTABLE" }
            ),
        )
    }
}

/// The curve of a stability scan: the least-damped mode against speed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ScanCurve {
    /// Speeds (m/s).
    pub speed: Vec<f64>,
    /// max Re λ at each (1/s).
    pub max_real_part: Vec<f64>,
    /// Minimum damping ratio at each.
    pub min_damping_ratio: Vec<f64>,
}

/// `shimmy stability`'s result: the modes at the model's speed and the scan over the range.
#[derive(Debug, Clone, Serialize)]
pub struct StabilityReport {
    /// What was scanned.
    #[serde(flatten)]
    pub subject: Subject,
    /// The model's speed V, where the modes are (m/s).
    pub speed: f64,
    /// Eigenvalues `[re, im]` at `speed` (1/s).
    pub eigenvalues: Vec<[f64; 2]>,
    /// The modes at `speed`, least damped first.
    pub modes: Vec<ModeSummary>,
    /// The lowest speed at which the least-damped mode crosses the margin into instability.
    pub critical_speed: Option<f64>,
    /// What the scan found, in words.
    pub status: String,
    /// The scanned curve.
    pub scan: ScanCurve,
    /// The damping-ratio margin ζ_min the intervals are judged by.
    pub min_damping: f64,
    /// Speed intervals (m/s) in which some mode's damping ratio is below the margin.
    pub unstable_intervals: Vec<[f64; 2]>,
    /// Speed intervals (m/s) in which every mode's damping ratio exceeds the margin.
    pub stable_intervals: Vec<[f64; 2]>,
    /// Every crossing speed, in increasing order, with its direction.
    pub crossings: Vec<CrossingSummary>,
    /// False if the scan was cut short or a sub-interval could not be certified.
    pub complete: bool,
    /// The modes' label in text, e.g. the layout.
    #[serde(skip)]
    pub label: String,
    /// The speed range scanned (m/s).
    #[serde(skip)]
    pub range: (f64, f64),
}

impl StabilityReport {
    /// The report of `scan` over `range`, with the modes at speed `v` labelled `label`.
    pub fn new(
        subject: Subject,
        label: &str,
        v: f64,
        range: (f64, f64),
        scan: StabilityScan,
    ) -> Self {
        StabilityReport {
            subject,
            speed: v,
            eigenvalues: scan.eigenvalues,
            modes: scan.modes,
            critical_speed: scan.critical_speed,
            status: scan.status,
            scan: ScanCurve {
                speed: scan.speed,
                max_real_part: scan.max_real_part,
                min_damping_ratio: scan.min_damping_ratio,
            },
            min_damping: scan.margin,
            unstable_intervals: scan.unstable_intervals,
            stable_intervals: scan.stable_intervals,
            crossings: scan.crossings,
            complete: scan.complete,
            label: label.to_string(),
            range,
        }
    }

    /// The text output: the modes under "modes at V = .. m/s (label):", then the verdict.
    pub fn write_text(&self, out: &mut dyn Write) -> Result<(), CliError> {
        write_line(
            out,
            &format!("modes at V = {} m/s ({}):", num(self.speed, 3), self.label),
        )?;
        for md in &self.modes {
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
        write_verdict(out, self.range, &self.status, &self.crossings)
    }

    /// Prints the report, as JSON or as text, and returns [`CliError::Incomplete`] after
    /// printing a scan that was cut short or left an interval uncertified (`complete` false,
    /// the status says why), so that it exits with code 2.
    pub fn print(&self, out: &mut dyn Write, json: bool) -> Result<(), CliError> {
        if json {
            print_json(out, self)?;
        } else {
            self.write_text(out)?;
            if !self.complete {
                write_line(
                    out,
                    "INCOMPLETE: the scan did not cover or certify the whole range",
                )?;
            }
        }
        if self.complete {
            Ok(())
        } else {
            Err(CliError::Incomplete {
                what: format!("the stability scan of {}", self.label),
                why: incomplete_scan_reason(&self.status),
            })
        }
    }
}

/// Why a scan whose status is `status` is incomplete, in a few words: its "cut short ..."
/// part, else the uncertified intervals (the status itself lists every interval).
pub fn incomplete_scan_reason(status: &str) -> String {
    match status.rsplit("; ").next() {
        Some(last) if last.starts_with("cut short") => last.to_string(),
        _ => "an interval could not be certified (marked 'not certified')".to_string(),
    }
}

/// The stability verdict: the stable and unstable intervals, then one line per crossing speed.
pub fn write_verdict(
    out: &mut dyn Write,
    range: (f64, f64),
    status: &str,
    crossings: &[CrossingSummary],
) -> Result<(), CliError> {
    write_line(
        out,
        &format!(
            "speed range {}..{} m/s: {status}",
            num(range.0, 3),
            num(range.1, 3),
        ),
    )?;
    for c in crossings {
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

/// The stages of an optimisation. Each is one JSON object `{name, device, [k, c, b,]
/// psi_peak, max_violation, evaluations, status}` (the flat `k`, `c`, `b` where the report
/// has them).
#[derive(Debug, Clone, PartialEq)]
pub struct Stages {
    /// The stages, in the order they ran.
    pub list: Vec<NamedStage>,
    /// Also give each stage's `k`, `c`, `b` as keys of its own.
    pub flat_device: bool,
}

impl Serialize for Stages {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        #[derive(Serialize)]
        struct Stage<'a> {
            name: &'a str,
            device: Values,
            #[serde(flatten)]
            flat: Option<FlatDevice>,
            psi_peak: f64,
            max_violation: f64,
            evaluations: usize,
            status: &'a str,
        }
        serializer.collect_seq(self.list.iter().map(|s| {
            let device = Values(s.values.clone());
            Stage {
                name: s.name,
                flat: self.flat_device.then(|| FlatDevice::of(&device)),
                device,
                psi_peak: s.psi_peak,
                max_violation: s.max_violation,
                evaluations: s.evaluations,
                status: &s.status,
            }
        }))
    }
}

/// `shimmy optimise`'s result, whatever the model (a layout, `--device`, `--spec`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct OptimiseReport {
    /// What was optimised.
    #[serde(flatten)]
    pub subject: Subject,
    /// `feasible` or `infeasible`.
    pub status: &'static str,
    /// Whether the optimum meets the constraints.
    pub feasible: bool,
    /// The device values at the optimum (every device parameter, varied or not).
    pub device: Values,
    /// The device values as top-level `k`, `c`, `b` (the layouts and `--device`).
    #[serde(flatten)]
    pub flat: Option<FlatDevice>,
    /// ψ_peak at the optimum.
    pub psi_peak: f64,
    /// t_settle at the optimum (s).
    pub t_settle: Option<f64>,
    /// The second peak at the optimum.
    pub second_peak: f64,
    /// The second-peak bound, if any (rad).
    pub second_peak_bound: Option<f64>,
    /// The settling-time limit (s).
    pub t_settle_max: f64,
    /// Evaluations over all stages.
    pub evaluations: usize,
    /// The stages.
    pub stages: Stages,
    /// The certified refinement's KKT certificate (`null` where the refinement was the
    /// finite-difference fallback or did not run).
    pub kkt: Option<KktReport>,
    /// What was optimised, in text: the layout, `device '<expr>'` or the spec's model name.
    #[serde(skip)]
    pub label: String,
    /// The unit of ψ in text (" rad", or "" for a spec file's output coordinate).
    #[serde(skip)]
    pub unit: &'static str,
    /// The constraints, as printed.
    #[serde(skip)]
    pub constraints: String,
}

impl OptimiseReport {
    /// The report of an optimum with device `values` and metrics `m` under `t_settle_max` and
    /// `bound`; `flat_device` also gives `k`, `c`, `b` as keys of their own.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        subject: Subject,
        label: String,
        values: Values,
        m: &Metrics,
        feasible: bool,
        evaluations: usize,
        stages: Vec<NamedStage>,
        t_settle_max: f64,
        bound: Option<f64>,
        flat_device: bool,
    ) -> Self {
        OptimiseReport {
            subject,
            status: if feasible { "feasible" } else { "infeasible" },
            feasible,
            flat: flat_device.then(|| FlatDevice::of(&values)),
            device: values,
            psi_peak: m.psi_peak,
            t_settle: m.t_settle,
            second_peak: m.second_peak,
            second_peak_bound: bound,
            t_settle_max,
            evaluations,
            stages: Stages {
                list: stages,
                flat_device,
            },
            kkt: None,
            label,
            unit: " rad",
            constraints: constraints_text(t_settle_max, bound),
        }
    }

    /// The text output: INFEASIBLE first if so, one line per stage, the optimum and its
    /// metrics.
    pub fn write_text(&self, out: &mut dyn Write) -> Result<(), CliError> {
        let unit = self.unit;
        if !self.feasible {
            write_line(
                out,
                &format!(
                    "INFEASIBLE ({}): no device met {}; the best point found is not an optimum",
                    self.label, self.constraints
                ),
            )?;
        }
        for s in &self.stages.list {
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
        write_line(
            out,
            &format!(
                "{} ({}): {}",
                if self.feasible {
                    "optimum"
                } else {
                    "least-violating point (INFEASIBLE)"
                },
                self.label,
                self.device.text()
            ),
        )?;
        write_line(
            out,
            &format!(
                "psi_peak {}{unit}, t_settle {}, second peak {}{unit}; {}",
                num(self.psi_peak, 6),
                self.t_settle
                    .map_or("not settled".into(), |t| format!("{t:.5} s")),
                num(self.second_peak, 6),
                if self.feasible {
                    format!("feasible ({})", self.constraints)
                } else {
                    format!("INFEASIBLE: violates {}", self.constraints)
                }
            ),
        )
    }

    /// Prints the report (JSON or text) and returns [`CliError::Infeasible`] after printing a
    /// result that meets no constraint, so that it exits with code 2, marked INFEASIBLE
    /// wherever shown.
    pub fn print(&self, out: &mut dyn Write, json: bool) -> Result<(), CliError> {
        if json {
            print_json(out, self)?;
        } else {
            self.write_text(out)?;
        }
        if self.feasible {
            Ok(())
        } else {
            Err(CliError::Infeasible {
                what: self.label.clone(),
                constraints: self.constraints.clone(),
            })
        }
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
