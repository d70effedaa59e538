//! The subcommands of the `shimmy` CLI, as library functions (so tests can call them).
//!
//! Every failure is a [`CliError`]: one line for the user, exit code 2 from `main`.
//!
//! Parameters are checked before any work: the physical domains the spec declares
//! ([`fokker::check_domains`]), the layout's names (`b` only for S2), and the scale of the state
//! matrix ([`solver::guard::check_matrix_scale`]: no entry beyond 1e±100, where nalgebra's
//! balancing and exponentiation stop being reliable). A scale failure is attributed to
//! parameters by resetting each one the user changed to its default, one at a time: those whose
//! reset alone brings A back into range are named; if no single reset does, every changed
//! parameter of extreme magnitude (beyond 1e±20), or else every changed one, is named.
//!
//! Results that are not what was asked for exit with code 2 too, after printing them marked:
//! a DP5/RK4 run that stopped early (PARTIAL, unless `--allow-partial`) and an optimisation that
//! found no feasible device (INFEASIBLE on the first line).

use crate::calibration::{self, CalibrationSettings};
use crate::cli::{
    CalibrateArgs, Command, LayoutArg, MethodArg, OptimiseArgs, ParamArgs, SimulateArgs,
    StabilityArgs,
};
use crate::device_opt::{self, Device, DeviceOptSettings};
use crate::experiment::{BandReference, Experiment, ExperimentError};
use crate::fokker;
use crate::hand::{GearParams, Layout};
use crate::paper::Case;
use crate::params_io;
use crate::study;
use nalgebra::SMatrix;
use serde_json::json;
use solver::integrate::{Dp5Settings, Rk4Settings};
use solver::metrics::Method;
use std::io::Write;

/// A user-facing failure: printed as one line, exit code 2.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct CliError(pub String);

impl CliError {
    /// The error with `e`'s message.
    pub fn msg<E: std::fmt::Display>(e: E) -> Self {
        CliError(e.to_string())
    }
}

/// Runs one subcommand, writing its output to `out`.
pub fn run(command: Command, out: &mut dyn Write) -> Result<(), CliError> {
    match command {
        Command::Reproduce(a) => crate::reproduce::run(&a, out),
        Command::Simulate(a) => simulate(&a, out),
        Command::Optimise(a) => optimise(&a, out),
        Command::Stability(a) => stability(&a, out),
        Command::Calibrate(a) => calibrate(&a, out),
    }
}

/// The layout a command-line name stands for.
pub fn layout(arg: LayoutArg) -> Layout {
    match arg {
        LayoutArg::Default => Layout::Default,
        LayoutArg::S1 => Layout::S1,
        LayoutArg::S2 => Layout::S2,
    }
}

/// The device a layout starts with: the default damper for `default` and `s1`, the paper's
/// S2 device for `s2` (S2 needs an inerter, b > 0).
pub fn layout_device(layout: Layout) -> Device {
    match layout {
        Layout::Default | Layout::S1 => study::paper_device(Case::Default),
        Layout::S2 => study::paper_device(Case::S2),
    }
}

/// Gear parameters from the defaults, the layout's device, `--params FILE` and `--set`s, in
/// that order.
pub fn gear_params(args: &ParamArgs, layout: Layout) -> Result<GearParams, CliError> {
    let mut p = layout_device(layout).fitted_to(&GearParams::default());
    let known = GearParams::NAMES;
    let mut values = match &args.params {
        Some(path) => params_io::load_file(path, &known).map_err(CliError::msg)?,
        None => Vec::new(),
    };
    let sets = params_io::parse_sets(&args.set, &known).map_err(CliError::msg)?;
    params_io::apply_overrides(&mut values, &sets);
    if !layout.has_inerter() && values.iter().any(|(n, _)| n == "b") {
        return Err(CliError(format!(
            "parameter 'b' (inertance) is not in layout '{layout}': its device has no inerter (use --layout s2)"
        )));
    }
    for (name, value) in values {
        // Every name was checked against `known` by params_io.
        if !p.set(&name, value) {
            return Err(CliError(format!("unknown parameter '{name}'")));
        }
    }
    fokker::check_domains(&p, layout).map_err(CliError)?;
    p.validate(layout).map_err(CliError::msg)?;
    check_scale(&p, layout, "")?;
    Ok(p)
}

/// The scale guard's verdict on the state matrix of `p` (`None`: computable).
fn scale_error(p: &GearParams, layout: Layout) -> Option<String> {
    let a = match crate::hand::state_matrix(p, layout) {
        Ok(a) => a,
        Err(e) => return Some(e.to_string()),
    };
    let verdict = match layout {
        Layout::Default | Layout::S1 => solver::guard::check_matrix_scale(
            &SMatrix::<f64, 8, 8>::from_iterator(a.iter().copied()),
        ),
        Layout::S2 => solver::guard::check_matrix_scale(&SMatrix::<f64, 9, 9>::from_iterator(
            a.iter().copied(),
        )),
    };
    verdict.err().map(|e| e.to_string())
}

/// Why exact propagation of `p` would be too slow (`None`: within [`EXACT_STEP_BUDGET`]).
fn step_budget_error(p: &GearParams, layout: Layout) -> Option<String> {
    let mut b = crate::hand::state_matrix(p, layout).ok()?;
    // Exact propagation takes window · ‖B‖₁ steps (B: A balanced, θ_max = 1 per step); past
    // the budget a run takes seconds, and the modes it would resolve are far above any gear's.
    // Balancing terminates here: the scale check has passed.
    nalgebra::linalg::balancing::balance_parlett_reinsch(&mut b);
    let norm = b
        .column_iter()
        .map(|c| c.iter().map(|x| x.abs()).sum::<f64>())
        .fold(0.0, f64::max);
    let steps = solver::metrics::PAPER_WINDOW * norm;
    (steps > EXACT_STEP_BUDGET).then(|| {
        format!(
            "its fastest dynamics (balanced norm {norm:.3e} 1/s) need {steps:.2e} exact steps over the window, above the budget {EXACT_STEP_BUDGET:e}"
        )
    })
}

/// Refuses parameters whose exact propagation would exceed [`EXACT_STEP_BUDGET`], naming the
/// parameters responsible (commands that propagate exactly call it; DP5/RK4 have their own
/// step bounds and report a partial run instead).
pub fn check_step_budget(p: &GearParams, layout: Layout) -> Result<(), CliError> {
    match step_budget_error(p, layout) {
        None => Ok(()),
        Some(why) => Err(blame_by(p, layout, &why, "", |q| {
            step_budget_error(q, layout).is_some()
        })),
    }
}

/// Exact steps a command may spend on one response: 5e5 steps resolve modes up to about
/// 1e6 1/s over the 0.5 s window (a real gear's fastest are below 1e4 1/s) and take well
/// under a second; beyond it a run would take many seconds.
pub const EXACT_STEP_BUDGET: f64 = 5e5;

/// Refuses parameters whose state matrix is out of the computable range, naming the
/// parameters responsible (see the module docs); `context` prefixes the message.
pub fn check_scale(p: &GearParams, layout: Layout, context: &str) -> Result<(), CliError> {
    match scale_error(p, layout) {
        None => Ok(()),
        Some(why) => Err(blame(p, layout, &why, context)),
    }
}

/// The error for a state matrix out of range (`why`), naming the parameters responsible.
fn blame(p: &GearParams, layout: Layout, why: &str, context: &str) -> CliError {
    blame_by(p, layout, why, context, |q| {
        scale_error(q, layout).is_some()
    })
}

/// The error `why`, naming the changed parameters whose reset alone makes `fails` false.
fn blame_by(
    p: &GearParams,
    layout: Layout,
    why: &str,
    context: &str,
    fails: impl Fn(&GearParams) -> bool,
) -> CliError {
    let base = layout_device(layout).fitted_to(&GearParams::default());
    let changed: Vec<(&str, f64, f64)> = p
        .values()
        .into_iter()
        .filter_map(|(n, v)| base.get(n).filter(|d| *d != v).map(|d| (n, v, d)))
        .collect();
    let mut named: Vec<(&str, f64)> = changed
        .iter()
        .filter(|(n, _, d)| {
            let mut q = *p;
            q.set(n, *d);
            !fails(&q)
        })
        .map(|(n, v, _)| (*n, *v))
        .collect();
    if named.is_empty() {
        named = changed
            .iter()
            .filter(|(_, v, _)| *v != 0.0 && !(1e-20..=1e20).contains(&v.abs()))
            .map(|(n, v, _)| (*n, *v))
            .collect();
    }
    if named.is_empty() {
        named = changed.iter().map(|(n, v, _)| (*n, *v)).collect();
    }
    let list = named
        .iter()
        .map(|(n, v)| format!("'{n}' = {v:e}"))
        .collect::<Vec<_>>()
        .join(", ");
    let who = match named.len() {
        0 => "the parameters".to_string(),
        1 => format!("parameter {list}"),
        _ => format!("parameters {list}"),
    };
    CliError(format!(
        "{context}{who} out of the range the model can be computed in ({why})"
    ))
}

/// A number for text output: plain decimals for ordinary magnitudes, scientific notation
/// beyond them (never a 300-digit decimal).
pub fn num(v: f64, decimals: usize) -> String {
    if v == 0.0 || (1e-4..1e7).contains(&v.abs()) {
        format!("{v:.decimals$}")
    } else {
        format!("{v:.4e}")
    }
}

/// The experiment the parameter options ask for.
pub fn experiment(args: &ParamArgs) -> Result<Experiment, CliError> {
    let band_reference = match args.band_ref.as_str() {
        "paper" => BandReference::Paper,
        "computed" => BandReference::ComputedDefault,
        other => match other.parse::<f64>() {
            Ok(v) if v.is_finite() && v > 0.0 => BandReference::Value(v),
            _ => {
                return Err(CliError(format!(
                    "--band-ref '{other}' is neither 'paper', 'computed' nor a positive amplitude in rad"
                )));
            }
        },
    };
    Ok(Experiment {
        band_reference,
        ..Default::default()
    })
}

fn method(arg: MethodArg) -> Method {
    match arg {
        MethodArg::Exact => Method::default(),
        MethodArg::Dp5 => Method::Dp5(Dp5Settings::default()),
        // 10 µs steps: RK4's error is then ~1e-10 of the response (see tests/fokker_solver.rs).
        MethodArg::Rk4 => Method::Rk4(Rk4Settings::with_step(1e-5).unwrap_or_default()),
    }
}

fn print_json(out: &mut dyn Write, value: &serde_json::Value) -> Result<(), CliError> {
    let text = serde_json::to_string_pretty(value).map_err(CliError::msg)?;
    writeln!(out, "{text}").map_err(CliError::msg)
}

fn write_line(out: &mut dyn Write, line: &str) -> Result<(), CliError> {
    writeln!(out, "{line}").map_err(CliError::msg)
}

/// `shimmy simulate`.
pub fn simulate(a: &SimulateArgs, out: &mut dyn Write) -> Result<(), CliError> {
    let layout = layout(a.layout);
    let p = gear_params(&a.params, layout)?;
    let exp = Experiment {
        method: method(a.method),
        ..experiment(&a.params)?
    };
    if a.method == MethodArg::Exact {
        check_step_budget(&p, layout)?;
    }
    let m = exp
        .evaluate(&p, layout)
        .map_err(|e| diverging_wording(e, &p, layout))?;
    let status = if m.is_complete() {
        "complete".to_string()
    } else {
        format!("PARTIAL: {}", m.status)
    };
    let scan = study::stability_scan(&p, layout, (p.V * 0.999, p.V * 1.001))
        .map_err(|e| diverging_wording(ExperimentError::Params(e.to_string()), &p, layout))?;
    if let Some(path) = &a.csv {
        let h = exp
            .time_history(&p, layout, study::HISTORY_SAMPLES)
            .map_err(CliError::msg)?;
        crate::reproduce::write_csv(&h, path)?;
    }
    if a.json {
        print_json(
            out,
            &json!({
                "layout": layout.name(),
                "k": p.k, "c": p.c, "b": if layout.has_inerter() { p.b } else { 0.0 },
                "psi_peak": m.psi_peak,
                "t_psi_peak": m.t_psi_peak,
                "t_settle": m.t_settle,
                "band": m.band,
                "second_peak": m.second_peak,
                "lambda_max": m.lambda_max,
                "v1_max": m.v1_max,
                "status": if m.is_complete() { "complete" } else { "partial" },
                "status_detail": m.status.to_string(),
                "t_reached": m.status.stopped_at(),
                "eigenvalues": scan.eigenvalues,
            }),
        )?;
    } else {
        write_line(
            out,
            &format!(
                "layout {layout}: k = {:.4e}, c = {:.4e}{}",
                p.k,
                p.c,
                if layout.has_inerter() {
                    format!(", b = {:.4e}", p.b)
                } else {
                    String::new()
                }
            ),
        )?;
        write_line(out, &format!("status      {status}"))?;
        write_line(
            out,
            &format!(
                "psi_peak    {} rad at {} s",
                num(m.psi_peak, 6),
                num(m.t_psi_peak, 4)
            ),
        )?;
        write_line(
            out,
            &format!(
                "t_settle    {} (band ±{} rad)",
                match (m.is_complete(), m.t_settle) {
                    (false, _) => "unknown (the run stopped early)".to_string(),
                    (true, None) => "not settled in the window".to_string(),
                    (true, Some(t)) => format!("{t:.5} s"),
                },
                num(m.band, 5)
            ),
        )?;
        write_line(out, &format!("second peak {} rad", num(m.second_peak, 6)))?;
        write_line(
            out,
            &format!("lambda_max  {} %", num(100.0 * m.lambda_max, 3)),
        )?;
        let max_re = scan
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
        )?;
    }
    if m.is_complete() || a.allow_partial {
        Ok(())
    } else {
        Err(CliError(format!(
            "the integration {} (pass --allow-partial to accept it, or use --method exact)",
            m.status
        )))
    }
}

/// A solver failure on a response, worded for the user: a non-finite state of a gear whose
/// eigenvalues say it is unstable is the instability itself, not an internal fault.
fn diverging_wording(e: ExperimentError, p: &GearParams, layout: Layout) -> CliError {
    // `text` is dropped below when the eigenvalues explain it better.
    let text = e.to_string();
    // The generated model's matrix can leave the range where the reference's (checked up
    // front) did not, near the limits; the error still names the parameters.
    if text.contains("state matrix") {
        return blame(p, layout, &text, "");
    }
    if text.contains("not finite") || text.contains("without bound") {
        if let Ok(scan) = study::stability_scan(p, layout, (p.V * 0.999, p.V * 1.001)) {
            let max_re = scan
                .eigenvalues
                .iter()
                .map(|z| z[0])
                .fold(f64::NEG_INFINITY, f64::max);
            if max_re >= 0.0 {
                return CliError(format!(
                    "the gear is unstable for these parameters (max Re(eigenvalue) = {} 1/s): \
                     its response grows past what can be computed",
                    num(max_re, 3)
                ));
            }
        }
    }
    CliError(text)
}

/// `shimmy optimise`.
pub fn optimise(a: &OptimiseArgs, out: &mut dyn Write) -> Result<(), CliError> {
    let layout = layout(a.layout);
    if layout == Layout::Default {
        return Err(CliError(
            "layout 'default' has fixed device values; optimise 's1' or 's2'".into(),
        ));
    }
    let gear = gear_params(&a.params, layout)?;
    check_step_budget(&gear, layout)?;
    let exp = experiment(&a.params)?;
    if !(a.t_settle_max.is_finite() && a.t_settle_max > 0.0) {
        return Err(CliError(format!(
            "--t-settle-max must be a positive time in s, got {}",
            a.t_settle_max
        )));
    }
    let bound = match a.second_peak.as_deref() {
        None => None,
        Some("paper") => {
            let case = if layout == Layout::S1 {
                Case::S1Dagger
            } else {
                Case::S2Dagger
            };
            let p = study::paper_device(case).fitted_to(&gear);
            Some(exp.psi(&p, layout).map_err(CliError::msg)?.second_peak)
        }
        Some(v) => match v.parse::<f64>() {
            Ok(x) if x.is_finite() && x > 0.0 => Some(x),
            _ => {
                return Err(CliError(format!(
                    "--second-peak '{v}' is not a positive amplitude in rad"
                )));
            }
        },
    };
    let settings = DeviceOptSettings {
        t_settle_max: a.t_settle_max,
        second_peak_max: bound,
        ..Default::default()
    };
    let start = study::paper_device(Case::Default);
    let r = device_opt::optimise_device(&gear, layout, start, &exp, &settings)
        .map_err(CliError::msg)?;
    let constraints = format!(
        "t_settle <= {} s{}",
        num(a.t_settle_max, 5),
        bound.map_or(String::new(), |b| format!(
            ", second peak <= {} rad",
            num(b, 6)
        ))
    );
    if a.json {
        print_json(
            out,
            &json!({
                "layout": layout.name(),
                "status": if r.feasible { "feasible" } else { "infeasible" },
                "feasible": r.feasible,
                "k": r.device.k, "c": r.device.c, "b": r.device.b,
                "psi_peak": r.metrics.psi_peak,
                "t_settle": r.metrics.t_settle,
                "second_peak": r.metrics.second_peak,
                "second_peak_bound": bound,
                "t_settle_max": a.t_settle_max,
                "evaluations": r.evaluations,
                "stages": r.stages.iter().map(|s| json!({
                    "name": s.name, "k": s.device.k, "c": s.device.c, "b": s.device.b,
                    "psi_peak": s.psi_peak, "max_violation": s.max_violation,
                    "evaluations": s.evaluations, "status": s.status,
                })).collect::<Vec<_>>(),
            }),
        )?;
    } else {
        if !r.feasible {
            write_line(
                out,
                &format!(
                    "INFEASIBLE ({layout}): no device met {constraints}; the best point found is not an optimum"
                ),
            )?;
        }
        for s in &r.stages {
            write_line(
                out,
                &format!(
                    "{:15} psi_peak {} rad  violation {:.2e}  {:4} evaluations  {}",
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
                "{} ({}): k = {:.4e}, c = {:.4e}{}",
                if r.feasible {
                    "optimum"
                } else {
                    "least-violating point (INFEASIBLE)"
                },
                layout,
                r.device.k,
                r.device.c,
                if layout.has_inerter() {
                    format!(", b = {:.4e}", r.device.b)
                } else {
                    String::new()
                }
            ),
        )?;
        write_line(
            out,
            &format!(
                "psi_peak {} rad, t_settle {}, second peak {} rad; {}",
                num(r.metrics.psi_peak, 6),
                r.metrics
                    .t_settle
                    .map_or("not settled".into(), |t| format!("{t:.5} s")),
                num(r.metrics.second_peak, 6),
                if r.feasible {
                    format!("feasible ({constraints})")
                } else {
                    format!("INFEASIBLE: violates {constraints}")
                }
            ),
        )?;
    }
    if r.feasible {
        Ok(())
    } else {
        Err(CliError(format!(
            "INFEASIBLE: no {layout} device met {constraints} (the printed point is not an optimum)"
        )))
    }
}

/// Parses `A:B` into an increasing pair of positive speeds.
pub fn speed_range(text: &str) -> Result<(f64, f64), CliError> {
    let bad = || {
        CliError(format!(
            "--speed-range '{text}' is not A:B with 0 < A < B (two positive speeds in m/s)"
        ))
    };
    let (a, b) = text.split_once(':').ok_or_else(bad)?;
    let (a, b): (f64, f64) = (
        a.trim().parse().map_err(|_| bad())?,
        b.trim().parse().map_err(|_| bad())?,
    );
    if a > 0.0 && a < b && b.is_finite() {
        Ok((a, b))
    } else {
        Err(bad())
    }
}

/// `shimmy stability`.
pub fn stability(a: &StabilityArgs, out: &mut dyn Write) -> Result<(), CliError> {
    let layout = layout(a.layout);
    let gear = gear_params(&a.params, layout)?;
    let range = speed_range(&a.speed_range)?;
    for (end, v) in [("lower", range.0), ("upper", range.1)] {
        let at = GearParams { V: v, ..gear };
        check_scale(&at, layout, &format!("--speed-range {end} end {v:e} m/s: "))?;
    }
    let scan = study::stability_scan(&gear, layout, range)
        .map_err(|e| diverging_wording(ExperimentError::Params(e.to_string()), &gear, layout))?;
    if a.json {
        print_json(
            out,
            &json!({
                "layout": layout.name(),
                "speed": gear.V,
                "eigenvalues": scan.eigenvalues,
                "modes": scan.modes,
                "critical_speed": scan.critical_speed,
                "status": scan.status,
                "scan": { "speed": scan.speed, "max_real_part": scan.max_real_part, "min_damping_ratio": scan.min_damping_ratio },
            }),
        )
    } else {
        write_line(
            out,
            &format!("modes at V = {} m/s ({layout}):", num(gear.V, 3)),
        )?;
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
        write_line(
            out,
            &format!(
                "speed range {}..{} m/s: {}",
                num(range.0, 3),
                num(range.1, 3),
                scan.status
            ),
        )
    }
}

/// `shimmy calibrate`.
pub fn calibrate(a: &CalibrateArgs, out: &mut dyn Write) -> Result<(), CliError> {
    let start = gear_params(&a.params, Layout::Default)?;
    let exp = experiment(&a.params)?;
    let mut settings = CalibrationSettings::default();
    if let Some(n) = a.global {
        settings.least_squares = calibration::global_settings(n).map_err(CliError::msg)?;
    }
    let c = calibration::calibrate(&start, &exp, &settings).map_err(CliError::msg)?;
    let fits_json = |fits: &[calibration::Fit]| {
        fits.iter()
            .map(|f| json!({"target": f.label, "paper": f.paper, "ours": f.ours, "misfit_half_units": f.misfit}))
            .collect::<Vec<_>>()
    };
    let unknowns: serde_json::Map<String, serde_json::Value> = settings
        .unknowns
        .iter()
        .map(|u| (u.name.to_string(), json!(c.params.get(u.name))))
        .collect();
    let report = json!({
        "params": unknowns,
        "provenance": "shimmy calibrate: bounded Levenberg-Marquardt (Clarabel QP steps) on the paper's reported numbers, misfits in half-units of each number's last printed digit",
        "status": c.status,
        "evaluations": c.evaluations,
        "total_squared_misfit_start": calibration::total_squared_misfit(&c.start_fits),
        "total_squared_misfit": calibration::total_squared_misfit(&c.fits),
        "fits": fits_json(&c.fits),
        "singular_values": c.singular_values,
    });
    if let Some(path) = &a.write {
        let text = serde_json::to_string_pretty(&report).map_err(CliError::msg)?;
        std::fs::write(path, text + "\n")
            .map_err(|e| CliError(format!("cannot write {}: {e}", path.display())))?;
    }
    if a.json {
        return print_json(out, &report);
    }
    write_line(
        out,
        &format!("{} ({} evaluations)", c.status, c.evaluations),
    )?;
    write_line(
        out,
        &format!(
            "{:22} {:>10} {:>10} {:>8} {:>10} {:>8}",
            "target", "paper", "start", "misfit", "fitted", "misfit"
        ),
    )?;
    for (s, f) in c.start_fits.iter().zip(&c.fits) {
        write_line(
            out,
            &format!(
                "{:22} {:>10.5} {:>10.5} {:>+8.2} {:>10.5} {:>+8.2}",
                f.label,
                f.paper,
                s.ours.unwrap_or(f64::NAN),
                s.misfit.unwrap_or(f64::NAN),
                f.ours.unwrap_or(f64::NAN),
                f.misfit.unwrap_or(f64::NAN)
            ),
        )?;
    }
    write_line(
        out,
        &format!(
            "total squared misfit: start {:.4}, fitted {:.4}",
            calibration::total_squared_misfit(&c.start_fits),
            calibration::total_squared_misfit(&c.fits)
        ),
    )?;
    for u in &settings.unknowns {
        write_line(
            out,
            &format!(
                "  {:10} {:.6e}",
                u.name,
                c.params.get(u.name).unwrap_or(f64::NAN)
            ),
        )?;
    }
    Ok(())
}
